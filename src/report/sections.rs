//! One section per figure: its images, caption, notes, theory, residuals,
//! claims and convergence table, and how to regenerate it; a placeholder for
//! an expected figure whose metadata is missing. The expected figures come
//! first, in their order, then any other figure the run produced.

use std::collections::{HashMap, HashSet};

use serde::Serialize;

use super::format::{fmt_num, fmt_opt, fmt_seconds};
use super::links::{repo_href, sanitize_id};
use super::model::{ClaimCells, FigureClaimRow, Img, Link, ResidualRow};
use super::{Index, ReportError, ReportInput};
use crate::ledger::{Claim, Equation, FigureMeta, Residual};

#[derive(Serialize, Default)]
pub(super) struct Section {
    pub anchor: String,
    pub id: String,
    pub present: bool,
    pub expected: bool,
    pub title: String,
    pub caption: String,
    pub quick: bool,
    pub images: Vec<Img>,
    pub vector_links: Vec<Link>,
    pub equations: Vec<Equation>,
    pub residuals: Vec<ResidualRow>,
    pub claims: Vec<FigureClaimRow>,
    pub command: String,
    pub source: Option<Link>,
    pub data: Option<Link>,
    pub dt: String,
    pub dt2: String,
    pub notes: Vec<String>,
    pub wall: String,
    /// The first stage beyond the paper: the page opens its section here.
    pub beyond: bool,
    /// A stage beyond the paper (its caption is its own, not the paper's).
    pub extension: bool,
}

/// Stages beyond the paper have ids starting with this (`ext01`).
pub(super) const BEYOND_PREFIX: &str = "ext";

/// Flags the first section beyond the paper (they come after the paper's).
fn mark_beyond(sections: &mut [Section]) {
    if let Some(s) = sections
        .iter_mut()
        .find(|s| s.id.starts_with(BEYOND_PREFIX))
    {
        s.beyond = true;
    }
}

/// The sections of the page: the expected figures in order (a placeholder
/// where no metadata came), then every other figure of the input, in its order.
pub(super) fn sections(input: &ReportInput, index: &Index) -> Result<Vec<Section>, ReportError> {
    let mut seen = HashSet::new();
    let mut out = Vec::new();
    for id in &input.expected_figures {
        if !seen.insert(id.as_str()) {
            continue;
        }
        out.push(match index.metas.get(id.as_str()) {
            Some(meta) => figure_section(meta, true, &index.claims)?,
            None => missing_section(id),
        });
    }
    for meta in &input.figures {
        if seen.insert(meta.id.as_str()) {
            let expected = index.expected.contains(meta.id.as_str());
            out.push(figure_section(meta, expected, &index.claims)?);
        }
    }
    mark_beyond(&mut out);
    Ok(out)
}

fn missing_section(id: &str) -> Section {
    Section {
        anchor: sanitize_id(id),
        id: id.to_string(),
        expected: true,
        ..Section::default()
    }
}

fn figure_section(
    meta: &FigureMeta,
    expected: bool,
    claims: &HashMap<&str, &Claim>,
) -> Result<Section, ReportError> {
    let (images, vector_links) = pictures(meta)?;
    Ok(Section {
        anchor: sanitize_id(&meta.id),
        id: meta.id.clone(),
        present: true,
        expected,
        title: meta.title.clone(),
        caption: meta.caption.clone(),
        quick: meta.quick,
        images,
        vector_links,
        equations: meta.equations.clone(),
        residuals: meta.residuals.iter().map(residual_row).collect(),
        claims: meta.claims.iter().map(|id| claim_row(id, claims)).collect(),
        command: meta.command.clone(),
        source: link(&meta.source)?,
        data: link(&meta.data)?,
        dt: fmt_num(meta.dt),
        dt2: fmt_num(meta.dt2),
        notes: meta.notes.clone(),
        wall: fmt_seconds(meta.wall_seconds),
        beyond: false,
        extension: meta.id.starts_with(BEYOND_PREFIX),
    })
}

/// The raster images shown and the vector files linked. A figure with only a
/// vector image still gets a picture.
fn pictures(meta: &FigureMeta) -> Result<(Vec<Img>, Vec<Link>), ReportError> {
    let alt = format!("{}: {}", meta.id, meta.title);
    let mut images = Vec::new();
    let mut vector_links = Vec::new();
    for path in &meta.images {
        let Some(href) = repo_href(path)? else {
            continue;
        };
        if is_vector(path) {
            vector_links.push(Link {
                href,
                label: path.clone(),
            });
        } else {
            images.push(Img {
                src: href,
                alt: alt.clone(),
            });
        }
    }
    if images.is_empty() {
        if let Some(first) = vector_links.first() {
            images.push(Img {
                src: first.href.clone(),
                alt,
            });
        }
    }
    Ok((images, vector_links))
}

fn is_vector(path: &str) -> bool {
    path.to_ascii_lowercase().ends_with(".svg")
}

fn link(path: &str) -> Result<Option<Link>, ReportError> {
    Ok(repo_href(path)?.map(|href| Link {
        href,
        label: path.to_string(),
    }))
}

fn residual_row(r: &Residual) -> ResidualRow {
    ResidualRow {
        name: r.name.clone(),
        value: fmt_num(r.value),
        value_dt2: fmt_opt(r.value_dt2),
        definition: r.definition.clone(),
    }
}

fn claim_row(id: &str, claims: &HashMap<&str, &Claim>) -> FigureClaimRow {
    match claims.get(id) {
        Some(c) => FigureClaimRow {
            cells: ClaimCells::of(c),
            in_ledger: true,
        },
        None => FigureClaimRow {
            cells: ClaimCells::not_in_ledger(id),
            in_ledger: false,
        },
    }
}
