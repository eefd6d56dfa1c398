//! The view model handed to the template: plain records of strings (numbers
//! already formatted), one per thing the page shows. The ledger table, the
//! findings and each figure's claim table show the same cells of a claim
//! ([`ClaimCells`]); each row type adds what only its table needs.

use serde::Serialize;

use super::format::{fmt_distinct, fmt_num, fmt_opt, fmt_seconds, verdict_str};
use super::links::claim_anchor;
use super::sections::Section;
use super::summary::{Summary, TocEntry};
use super::ReportInput;
use crate::ledger::{Claim, Provenance};

/// The whole page.
#[derive(Serialize)]
pub(super) struct Page<'a> {
    pub generator: String,
    pub comment: String,
    pub tool: String,
    pub quick: bool,
    /// What the run's mode changes (from its provenance), for the quick banner.
    pub mode_notes: &'a [String],
    pub quick_figures: Vec<Link>,
    pub summary: Summary,
    pub toc: Vec<TocEntry>,
    pub findings: Vec<ClaimRow>,
    /// The figure shown in the findings section ([`super::FINDINGS_PICTURE`]),
    /// when the run made it.
    pub findings_picture: Option<FindingsPicture>,
    pub sections: Vec<Section>,
    pub ledger: Vec<ClaimRow>,
    pub provenance: ProvenanceView<'a>,
    pub beyond: Beyond,
}

/// The verdicts of the claims beyond the paper (stages `ext*`), which test
/// predictions (their "paper" column holds the prediction).
#[derive(Serialize, Default)]
pub(super) struct Beyond {
    pub stages: usize,
    pub claims: usize,
    pub reproduces: usize,
    pub differs: usize,
    pub not_tested: usize,
}

impl Beyond {
    pub fn of(claims: &[Claim], sections: &[Section], prefix: &str) -> Beyond {
        let mine: Vec<&Claim> = claims
            .iter()
            .filter(|c| c.figure.starts_with(prefix))
            .collect();
        let count = |v: crate::ledger::Verdict| mine.iter().filter(|c| c.verdict == v).count();
        Beyond {
            stages: sections
                .iter()
                .filter(|s| s.present && s.id.starts_with(prefix))
                .count(),
            claims: mine.len(),
            reproduces: count(crate::ledger::Verdict::Reproduces),
            differs: count(crate::ledger::Verdict::Differs),
            not_tested: count(crate::ledger::Verdict::NotTested),
        }
    }
}

/// The cells every claim row shows, whatever the table.
#[derive(Serialize)]
pub(super) struct ClaimCells {
    pub id: String,
    pub anchor: String,
    pub paper: String,
    pub value: String,
    pub tolerance: String,
    pub verdict: &'static str,
    pub dt: String,
    pub dt2: String,
    pub value_dt2: String,
    pub delta_dt: String,
}

impl ClaimCells {
    pub fn of(c: &Claim) -> ClaimCells {
        ClaimCells {
            id: c.id.clone(),
            anchor: claim_anchor(&c.id),
            paper: fmt_opt(c.paper),
            value: fmt_opt(c.value),
            tolerance: fmt_opt(c.tolerance),
            verdict: verdict_str(c.verdict),
            dt: fmt_opt(c.dt),
            dt2: fmt_opt(c.dt2),
            value_dt2: fmt_opt(c.value_dt2),
            delta_dt: fmt_opt(delta(c.value, c.value_dt2)),
        }
    }

    /// A claim a figure lists but the ledger lacks: dashes, flagged.
    pub fn not_in_ledger(id: &str) -> ClaimCells {
        let dash = || "—".to_string();
        ClaimCells {
            id: id.to_string(),
            anchor: claim_anchor(id),
            paper: dash(),
            value: dash(),
            tolerance: dash(),
            verdict: "not-in-ledger",
            dt: dash(),
            dt2: dash(),
            value_dt2: dash(),
            delta_dt: dash(),
        }
    }
}

fn delta(a: Option<f64>, b: Option<f64>) -> Option<f64> {
    Some(b? - a?)
}

/// A row of the ledger table, or an entry of the findings.
#[derive(Serialize)]
pub(super) struct ClaimRow {
    #[serde(flatten)]
    pub cells: ClaimCells,
    pub figure: String,
    /// `#<figure>` when that figure's section is on the page, else empty.
    pub figure_href: String,
    pub definition: String,
    pub judgement: String,
    pub finding: String,
    /// What the tolerance contains (the ledger table shows it beneath it).
    pub tolerance_parts: Vec<TolerancePartCell>,
}

/// One part of a claim's tolerance: its name (the source up to the first
/// colon), its size, and the whole source for the cell's title.
#[derive(Serialize)]
pub(super) struct TolerancePartCell {
    pub name: String,
    pub value: String,
    pub source: String,
}

impl ClaimRow {
    pub fn of(c: &Claim, figure_href: String) -> ClaimRow {
        ClaimRow {
            cells: ClaimCells::of(c),
            figure: c.figure.clone(),
            figure_href,
            definition: c.definition.clone(),
            judgement: c.judgement.clone(),
            finding: c.finding.clone().unwrap_or_default(),
            tolerance_parts: c
                .tolerance_parts
                .iter()
                .map(|p| TolerancePartCell {
                    name: p.source.split(':').next().unwrap_or_default().into(),
                    value: fmt_num(p.value),
                    source: p.source.clone(),
                })
                .collect(),
        }
    }
}

/// A row of a figure's claim and convergence tables.
#[derive(Serialize)]
pub(super) struct FigureClaimRow {
    #[serde(flatten)]
    pub cells: ClaimCells,
    pub in_ledger: bool,
}

#[derive(Serialize)]
pub(super) struct Link {
    pub href: String,
    pub label: String,
}

/// A figure shown beside the findings: its first image and a link to its section.
#[derive(Serialize)]
pub(super) struct FindingsPicture {
    pub anchor: String,
    pub id: String,
    pub title: String,
    pub src: String,
    pub alt: String,
}

#[derive(Serialize)]
pub(super) struct Img {
    pub src: String,
    pub alt: String,
}

#[derive(Serialize)]
pub(super) struct ResidualRow {
    pub name: String,
    pub value: String,
    pub value_dt2: String,
    pub definition: String,
}

/// The run's provenance as recorded, with the crate versions as rows and the
/// time steps and wall times formatted.
#[derive(Serialize)]
pub(super) struct ProvenanceView<'a> {
    #[serde(flatten)]
    pub run: &'a Provenance,
    pub crate_versions: Vec<Pair>,
    pub figure_dts: String,
    pub figure_dt2s: String,
    pub claim_dts: String,
    pub claim_dt2s: String,
    pub stage_walls: Vec<Pair>,
    pub total_wall: String,
}

#[derive(Serialize)]
pub(super) struct Pair {
    pub name: String,
    pub value: String,
}

impl<'a> ProvenanceView<'a> {
    pub fn of(input: &'a ReportInput) -> ProvenanceView<'a> {
        let prov = &input.ledger.provenance;
        let claims = &input.ledger.claims;
        let pair = |name: &str, value: String| Pair {
            name: name.to_string(),
            value,
        };
        let total_wall: f64 = input.stage_walls.iter().map(|(_, s)| *s).sum();
        ProvenanceView {
            run: prov,
            crate_versions: prov
                .crates
                .iter()
                .map(|(n, v)| pair(n, v.clone()))
                .collect(),
            figure_dts: fmt_distinct(input.figures.iter().map(|f| f.dt)),
            figure_dt2s: fmt_distinct(input.figures.iter().map(|f| f.dt2)),
            claim_dts: fmt_distinct(claims.iter().filter_map(|c| c.dt)),
            claim_dt2s: fmt_distinct(claims.iter().filter_map(|c| c.dt2)),
            stage_walls: input
                .stage_walls
                .iter()
                .map(|(n, s)| pair(n, fmt_seconds(*s)))
                .collect(),
            total_wall: fmt_seconds(total_wall),
        }
    }
}
