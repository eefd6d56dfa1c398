//! The CI gate: compares a run's ledger and figure residuals with the expected
//! values kept in the repository (`tests/expected/quick.json`), and builds a
//! new expected file when someone updates it on purpose. Pure; the command
//! line does the I/O.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::ledger::{Claim, FigureMeta, Ledger, Residual, Verdict};

/// One expected claim.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Expected {
    pub value: Option<f64>,
    pub verdict: Verdict,
    /// The gate's tolerance for this claim.
    pub tolerance: f64,
}

/// One expected residual of a figure's metadata.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExpectedResidual {
    pub value: f64,
    /// The gate's tolerance for this residual.
    pub tolerance: f64,
}

/// Why and when the expected values were last set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Update {
    pub date: String,
    pub commit: String,
    pub why: String,
}

/// `tests/expected/quick.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExpectedLedger {
    /// How the tolerances are chosen.
    pub rule: String,
    /// Every update, newest last.
    pub history: Vec<Update>,
    pub claims: BTreeMap<String, Expected>,
    /// Figure id -> residual name -> expected value (absent in older files).
    #[serde(default)]
    pub residuals: BTreeMap<String, BTreeMap<String, ExpectedResidual>>,
}

/// What a run measured: its ledger and the metadata of every figure it made.
#[derive(Debug, Clone, Copy)]
pub struct Measured<'a> {
    pub ledger: &'a Ledger,
    pub figures: &'a [FigureMeta],
}

/// The reason every gate tolerance has.
pub const RULE: &str = "runs are deterministic (bit-identical at any thread count), so a value changes only when the code does; the gate allows a claim to move by its own tolerance (the quadrature sum of its tolerance_parts: always the time-step difference |value(dt) - value(dt2)|, and where the claim lists it, the fit-window sensitivity, the largest change when the fit window is shifted or shrunk by 25 %, or the snapshot-time sensitivity of a value read from a field at one instant), a figure residual by its own dt vs dt2 difference (|value - value_dt2|; none when the residual has no dt2 value), and either at least 1e-9 relative for harmless floating-point reordering; more than that means the reproduction changed and the expected values must be updated on purpose (granchain check --update --why ...)";

/// The floor every gate tolerance has: 1e-9 relative (floating-point
/// reordering), and 1e-15 absolute so that a zero value has a tolerance.
fn with_floor(tolerance: f64, value: f64) -> f64 {
    tolerance.max(1e-9 * value.abs()).max(1e-15)
}

/// The gate tolerance of a measured claim.
pub fn gate_tolerance(c: &Claim) -> f64 {
    with_floor(c.tolerance.unwrap_or(0.0), c.value.unwrap_or(0.0))
}

/// The gate tolerance of a figure residual: its dt vs dt2 difference.
pub fn residual_tolerance(r: &Residual) -> f64 {
    let dt_difference = r.value_dt2.map_or(0.0, |v2| (r.value - v2).abs());
    with_floor(dt_difference, r.value)
}

/// Expected values from a run, appending `update` to the history of `old`.
pub fn expected_from(
    run: Measured,
    old: Option<&ExpectedLedger>,
    update: Update,
) -> ExpectedLedger {
    let mut history = old.map(|o| o.history.clone()).unwrap_or_default();
    history.push(update);
    let claims = run.ledger.claims.iter().map(|c| {
        let expected = Expected {
            value: c.value,
            verdict: c.verdict,
            tolerance: gate_tolerance(c),
        };
        (c.id.clone(), expected)
    });
    let residuals = run.figures.iter().map(|f| {
        let of_figure = f.residuals.iter().map(|r| {
            let expected = ExpectedResidual {
                value: r.value,
                tolerance: residual_tolerance(r),
            };
            (r.name.clone(), expected)
        });
        (f.id.clone(), of_figure.collect())
    });
    ExpectedLedger {
        rule: RULE.into(),
        history,
        claims: claims.collect(),
        residuals: residuals.collect(),
    }
}

/// Every drift of a run from `expected`, one line each, naming the claim or
/// residual, both values and the tolerance. Empty when the reproduction holds.
pub fn drifts(run: Measured, expected: &ExpectedLedger) -> Vec<String> {
    let mut out = claim_drifts(run.ledger, expected);
    out.extend(residual_drifts(run.figures, expected));
    out
}

/// `what` drifted from `expected` by more than `tolerance` (a NaN always has).
fn value_drift(what: &str, value: f64, expected: f64, tolerance: f64) -> Option<String> {
    let within = (value - expected).abs() <= tolerance;
    (!within).then(|| {
        format!(
            "{what}: value {value} drifted from expected {expected} by {:.3e}, more than the tolerance {tolerance:.3e}",
            (value - expected).abs()
        )
    })
}

fn claim_drifts(ledger: &Ledger, expected: &ExpectedLedger) -> Vec<String> {
    let mut out = Vec::new();
    for (id, e) in &expected.claims {
        let Some(c) = ledger.claims.iter().find(|c| &c.id == id) else {
            out.push(format!("{id}: expected in the ledger but missing"));
            continue;
        };
        match (c.value, e.value) {
            (Some(v), Some(x)) => out.extend(value_drift(id, v, x, e.tolerance)),
            (None, None) => {}
            (v, x) => out.push(format!("{id}: value {v:?}, expected {x:?}")),
        }
        if c.verdict != e.verdict {
            out.push(format!(
                "{id}: verdict {:?}, expected {:?}",
                c.verdict, e.verdict
            ));
        }
    }
    for c in &ledger.claims {
        if !expected.claims.contains_key(&c.id) {
            out.push(format!(
                "{}: in the ledger but has no expected value (run granchain check --update)",
                c.id
            ));
        }
    }
    out
}

fn residual_drifts(figures: &[FigureMeta], expected: &ExpectedLedger) -> Vec<String> {
    let mut out = Vec::new();
    for (id, residuals) in &expected.residuals {
        match figures.iter().find(|f| &f.id == id) {
            Some(f) => out.extend(figure_residual_drifts(f, residuals)),
            None => out.push(format!("{id}: expected figure metadata but missing")),
        }
    }
    for f in figures {
        if !expected.residuals.contains_key(&f.id) {
            out.push(format!(
                "{}: figure metadata has no expected residuals (run granchain check --update)",
                f.id
            ));
        }
    }
    out
}

fn figure_residual_drifts(
    figure: &FigureMeta,
    expected: &BTreeMap<String, ExpectedResidual>,
) -> Vec<String> {
    let id = &figure.id;
    let mut out = Vec::new();
    for (name, e) in expected {
        let what = format!("{id} residual {name:?}");
        let mut found = figure.residuals.iter().filter(|r| &r.name == name);
        match (found.next(), found.next()) {
            (Some(r), None) => out.extend(value_drift(&what, r.value, e.value, e.tolerance)),
            (Some(_), Some(_)) => out.push(format!(
                "{what}: the name appears more than once, the gate cannot tell them apart"
            )),
            (None, _) => out.push(format!("{what}: expected in the metadata but missing")),
        }
    }
    for r in &figure.residuals {
        if !expected.contains_key(&r.name) {
            out.push(format!(
                "{id} residual {:?}: in the metadata but has no expected value (run granchain check --update)",
                r.name
            ));
        }
    }
    out
}
