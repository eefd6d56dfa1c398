//! The HTML report: one self-contained page (`report/index.html`) that shows every
//! figure beside the paper's caption and theory, the claims ledger with measured
//! values, the findings (claims that differ) and the provenance of the run.
//!
//! Pure: [`render`] turns a [`ReportInput`] into an HTML string and does no I/O.
//! The caller writes it (atomically) to `report/index.html`; every path in the
//! input is relative to the repository root and is linked as `../<path>`
//! (`links`).
//!
//! By concern: `format` makes every number a string ([`fmt_num`], [`fmt_opt`],
//! [`fmt_seconds`]); `model` holds the records handed to the template and
//! their rows; `sections` builds one section per figure; `summary` the
//! counts and contents at the head. All text from the data is HTML-escaped by
//! Tera's autoescaping (the template is registered as `index.html`, and
//! escaping is switched on for that suffix explicitly).

mod format;
mod links;
mod model;
mod sections;
mod summary;

pub mod crosscheck;

use std::collections::{BTreeSet, HashMap, HashSet};

use serde::Serialize;

pub use format::{fmt_num, fmt_opt, fmt_seconds, verdict_str};
pub use links::{claim_anchor, file_links, repo_href, FileLink, LinkBase};

use crate::ledger::{Claim, FigureMeta, Ledger, Verdict};
use format::comment_safe;
use links::sanitize_id;
use model::{ClaimRow, FindingsPicture, Link, Page, ProvenanceView};

/// The figure the findings section shows: the space-time picture of the wake
/// that the energy and ejection findings rest on.
pub const FINDINGS_PICTURE: &str = "spacetime";

const TEMPLATE_NAME: &str = "index.html";
const TEMPLATE: &str = include_str!("index.html.tera");

/// Everything the report is made from.
#[derive(Debug, Clone, Serialize)]
pub struct ReportInput<'a> {
    /// The claims ledger (`data/claims.json`), including its provenance (and the
    /// crate versions, in `ledger.provenance.crates`).
    pub ledger: &'a Ledger,
    /// Metadata of the figures that exist (`data/figNN.meta.json`), in paper order.
    pub figures: Vec<FigureMeta>,
    /// Ids of the figures that should exist (`fig01` .. `fig10`), in paper order.
    /// An id here with no entry in `figures` is shown as missing.
    pub expected_figures: Vec<String>,
    /// Wall time of each pipeline stage in seconds, in run order.
    pub stage_walls: Vec<(String, f64)>,
    /// Whether the run was in quick mode (shows a banner).
    pub quick: bool,
}

/// Why the report could not be rendered.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    #[error("template error: {0}")]
    Template(#[from] tera::Error),
    #[error("duplicate claim id in the ledger: {0}")]
    DuplicateClaim(String),
    #[error("duplicate figure id in the figure metadata: {0}")]
    DuplicateFigure(String),
    #[error("path is not relative to the repository root: {0:?}")]
    NotRelative(String),
}

/// Render the report page.
pub fn render(input: &ReportInput) -> Result<String, ReportError> {
    render_with_crosscheck(input, &Ok(None))
}

/// Render the report page with the LAMMPS cross-check section filled from
/// `data/crosscheck.json` as it was read (`Ok(None)`: the section says how to
/// produce it; an error: it says why the record could not be read).
pub fn render_with_crosscheck(
    input: &ReportInput,
    cross: &crosscheck::Loaded,
) -> Result<String, ReportError> {
    let page = build_page(input)?;
    let mut tera = tera::Tera::default();
    // Escaping is what keeps data from becoming markup: do not rely on the default.
    tera.autoescape_on([".html"]);
    tera.add_raw_template(TEMPLATE_NAME, TEMPLATE)?;
    let mut context = tera::Context::from_serialize(&page)?;
    context.insert("crosscheck", &crosscheck::view(cross)?);
    Ok(tera.render(TEMPLATE_NAME, &context)?)
}

/// The input's claims and figures by id (each id once), and the expected ids.
struct Index<'a> {
    claims: HashMap<&'a str, &'a Claim>,
    metas: HashMap<&'a str, &'a FigureMeta>,
    expected: BTreeSet<&'a str>,
}

impl<'a> Index<'a> {
    fn new(input: &'a ReportInput) -> Result<Index<'a>, ReportError> {
        let mut claims = HashMap::new();
        for c in &input.ledger.claims {
            if claims.insert(c.id.as_str(), c).is_some() {
                return Err(ReportError::DuplicateClaim(c.id.clone()));
            }
        }
        let mut metas = HashMap::new();
        for f in &input.figures {
            if metas.insert(f.id.as_str(), f).is_some() {
                return Err(ReportError::DuplicateFigure(f.id.clone()));
            }
        }
        let expected = input.expected_figures.iter().map(String::as_str).collect();
        Ok(Index {
            claims,
            metas,
            expected,
        })
    }
}

fn build_page<'a>(input: &'a ReportInput) -> Result<Page<'a>, ReportError> {
    let index = Index::new(input)?;
    let sections = sections::sections(input, &index)?;
    let shown: HashSet<&str> = sections
        .iter()
        .filter(|s| s.present)
        .map(|s| s.id.as_str())
        .collect();
    let row = |c: &Claim| {
        let href = if shown.contains(c.figure.as_str()) {
            format!("#{}", sanitize_id(&c.figure))
        } else {
            String::new()
        };
        ClaimRow::of(c, href)
    };
    let claims = &input.ledger.claims;
    let findings = claims.iter().filter(|c| c.verdict == Verdict::Differs);
    let (generator, comment) = generator_and_comment(input.ledger);
    Ok(Page {
        generator,
        comment,
        tool: input.ledger.provenance.tool.clone(),
        quick: input.quick,
        mode_notes: &input.ledger.provenance.mode_notes,
        quick_figures: quick_figures(&input.figures),
        summary: summary::summary(input, &index, &sections),
        toc: summary::toc(&sections),
        findings: findings.map(row).collect(),
        findings_picture: findings_picture(&sections),
        ledger: claims.iter().map(row).collect(),
        provenance: ProvenanceView::of(input),
        beyond: model::Beyond::of(claims, &sections, sections::BEYOND_PREFIX),
        sections,
    })
}

/// The [`FINDINGS_PICTURE`] figure's first image, if its section has one.
fn findings_picture(sections: &[sections::Section]) -> Option<FindingsPicture> {
    let s = sections
        .iter()
        .find(|s| s.present && s.id == FINDINGS_PICTURE)?;
    let img = s.images.first()?;
    Some(FindingsPicture {
        anchor: s.anchor.clone(),
        id: s.id.clone(),
        title: s.title.clone(),
        src: img.src.clone(),
        alt: img.alt.clone(),
    })
}

/// The `<meta name="generator">` text and the comment at the top of the page.
fn generator_and_comment(ledger: &Ledger) -> (String, String) {
    let prov = &ledger.provenance;
    let dirty = if prov.git_dirty { ", dirty" } else { "" };
    let generator = format!(
        "{} {} (commit {}{})",
        prov.tool, prov.version, prov.git_commit, dirty
    );
    let comment = comment_safe(&format!(
        "Generated by {generator} on {} from the claims ledger (data/claims.json) and the \
         figure metadata (data/figNN.meta.json), command: {}. Do not edit by hand: \
         regenerate it instead.",
        prov.date, prov.command
    ));
    (generator, comment)
}

/// Links to the figures made in quick mode (for the banner of a mixed run).
fn quick_figures(figures: &[FigureMeta]) -> Vec<Link> {
    figures
        .iter()
        .filter(|f| f.quick)
        .map(|f| Link {
            href: format!("#{}", sanitize_id(&f.id)),
            label: f.id.clone(),
        })
        .collect()
}
