//! The CI gate: compares a ledger with the expected values kept in the
//! repository (`tests/expected/quick.json`), and builds a new expected file
//! when someone updates it on purpose. Pure; the command line does the I/O.

use serde::{Deserialize, Serialize};

use crate::ledger::{Claim, Ledger, Verdict};

/// One expected claim.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Expected {
    pub value: Option<f64>,
    pub verdict: Verdict,
    /// The gate's tolerance for this claim.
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
    pub claims: std::collections::BTreeMap<String, Expected>,
}

/// The reason every gate tolerance has.
pub const RULE: &str = "runs are deterministic (bit-identical at any thread count), so a value changes only when the code does; the gate allows a claim to move by its own numerical uncertainty (the dt vs dt2 difference, with any fit error) and at least 1e-9 relative for harmless floating-point reordering; more than that means the reproduction changed and the expected values must be updated on purpose (granchain check --update --why ...)";

/// The gate tolerance of a measured claim.
pub fn gate_tolerance(c: &Claim) -> f64 {
    let floor = 1e-9 * c.value.unwrap_or(0.0).abs();
    c.tolerance.unwrap_or(0.0).max(floor).max(1e-15)
}

/// Expected values from a ledger, appending `update` to the history of `old`.
pub fn expected_from(
    ledger: &Ledger,
    old: Option<&ExpectedLedger>,
    update: Update,
) -> ExpectedLedger {
    let mut history = old.map(|o| o.history.clone()).unwrap_or_default();
    history.push(update);
    ExpectedLedger {
        rule: RULE.into(),
        history,
        claims: ledger
            .claims
            .iter()
            .map(|c| {
                (
                    c.id.clone(),
                    Expected {
                        value: c.value,
                        verdict: c.verdict,
                        tolerance: gate_tolerance(c),
                    },
                )
            })
            .collect(),
    }
}

/// Every drift of `ledger` from `expected`, one line each, naming the claim,
/// both values and the tolerance. Empty when the reproduction holds.
pub fn drifts(ledger: &Ledger, expected: &ExpectedLedger) -> Vec<String> {
    let mut out = Vec::new();
    for (id, e) in &expected.claims {
        let Some(c) = ledger.claims.iter().find(|c| &c.id == id) else {
            out.push(format!("{id}: expected in the ledger but missing"));
            continue;
        };
        match (c.value, e.value) {
            (Some(v), Some(x)) => {
                // A NaN is never within tolerance.
                let within = (v - x).abs() <= e.tolerance;
                if !within {
                    out.push(format!(
                        "{id}: value {v} drifted from expected {x} by {:.3e}, more than the tolerance {:.3e}",
                        (v - x).abs(),
                        e.tolerance
                    ));
                }
            }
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
