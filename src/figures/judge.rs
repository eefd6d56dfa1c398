//! The claim judge: a stage builds one [`Judge`] (its figure id and the mode's
//! two time steps) and states each claim through it:
//!
//! ```text
//! let j = Judge::new("fig01", mode);
//! j.claim("cyl.energy_late", definition).values((v_dt, v_dt2)).near(1.0, 0.1, why)
//! j.claim(id, definition).values(v).fit_window(sensitivity, "t").above(1.0, why)
//! j.claim(id, definition).values(v).absent_if_unseen(finding).near(paper, band, why)
//! j.claim(id, definition).absent(paper, finding)
//! j.not_tested(id, paper, definition, why)
//! ```
//!
//! The tolerance of a measured claim is the quadrature sum of its parts,
//! which the claim lists (`tolerance_parts`): always the time-step difference
//! |value(dt) - value(dt2)|, and for a fitted value the fit-window
//! sensitivity (`analysis::fit::Window`: the largest change when the window
//! is shifted and shrunk by 25 %). The band of a criterion has its reason
//! (`why`), which goes into the judgement.

use super::Mode;
use crate::analysis::fit::Sensitivity;
use crate::ledger::{Claim, TolerancePart, Verdict};

/// Judges the claims of one stage.
#[derive(Debug, Clone)]
pub struct Judge {
    figure: String,
    dt: f64,
    dt2: f64,
}

impl Judge {
    /// The judge of stage `figure` run in `mode`.
    pub fn new(figure: &str, mode: Mode) -> Judge {
        Judge {
            figure: figure.into(),
            dt: mode.dt(),
            dt2: mode.dt2(),
        }
    }

    /// The judge of stage `figure` whose runs use the time steps `dt` and
    /// `dt2` (the extension stages: a heterogeneous chain may need a smaller
    /// step than the mode's).
    pub fn with_steps(figure: &str, dt: f64, dt2: f64) -> Judge {
        Judge {
            figure: figure.into(),
            dt,
            dt2,
        }
    }

    /// Starts the claim `id`, measured as `definition` says.
    pub fn claim(&self, id: &str, definition: impl Into<String>) -> Measure<'_> {
        Measure {
            judge: self,
            id: id.into(),
            definition: definition.into(),
            values: (f64::NAN, f64::NAN),
            parts: Vec::new(),
            unseen: None,
        }
    }

    /// A claim that could not be measured on these runs, with the reason.
    pub fn not_tested(&self, id: &str, paper: Option<f64>, definition: &str, why: &str) -> Claim {
        Claim {
            id: id.into(),
            figure: self.figure.clone(),
            paper,
            value: None,
            tolerance: None,
            verdict: Verdict::NotTested,
            definition: definition.into(),
            dt: None,
            value_dt2: None,
            dt2: None,
            judgement: why.into(),
            finding: None,
            tolerance_parts: Vec::new(),
        }
    }

    /// The time-step part of every measured claim's tolerance.
    fn time_step_part(&self, (value, value_dt2): (f64, f64)) -> TolerancePart {
        TolerancePart {
            source: format!(
                "time step: |value(dt = {}) - value(dt = {})|",
                self.dt, self.dt2
            ),
            value: (value - value_dt2).abs(),
        }
    }
}

/// A claim being stated: its values at the two time steps, and how it is judged.
#[derive(Debug, Clone)]
pub struct Measure<'j> {
    judge: &'j Judge,
    id: String,
    definition: String,
    values: (f64, f64),
    /// Tolerance parts besides the time step.
    parts: Vec<TolerancePart>,
    unseen: Option<String>,
}

/// How a measured value is judged.
#[derive(Debug, Clone, Copy)]
enum Criterion {
    /// Reproduces when |value - paper| <= band + 2 tolerance.
    Near { paper: f64, band: f64 },
    /// Reproduces when value - 2 tolerance > threshold.
    Above { threshold: f64 },
    /// Reproduces when value + 2 tolerance < threshold.
    Below { threshold: f64 },
}

impl Measure<'_> {
    /// The value at the primary and at the second time step (NaN where not
    /// measured: a claim with a NaN value is not tested).
    pub fn values(mut self, (value, value_dt2): (f64, f64)) -> Self {
        self.values = (value, value_dt2);
        self
    }

    /// The fit-window sensitivity of the value (on the primary run), added
    /// in quadrature to the time-step difference; `var` names the window's
    /// variable ("t", "gamma t"). Without one (too few points to refit), the
    /// tolerance is unknown and the claim is not tested.
    pub fn fit_window(mut self, sensitivity: Option<&Sensitivity>, var: &str) -> Self {
        self.parts.push(match sensitivity {
            Some(s) => TolerancePart {
                source: s.describe(var),
                value: s.change,
            },
            None => TolerancePart {
                source: "fit window: the fit could not be repeated on a shifted or shrunk window (too few points)".into(),
                value: f64::NAN,
            },
        });
        self
    }

    /// A further part of the tolerance, added in quadrature to the others;
    /// `source` says what it contains. A value that is not finite leaves
    /// the claim not tested, with `source` named in the judgement.
    pub fn part(mut self, source: impl Into<String>, value: f64) -> Self {
        self.parts.push(TolerancePart {
            source: source.into(),
            value,
        });
        self
    }

    /// The ensemble standard error of the value (over `seeds` realisations),
    /// added in quadrature to the time-step difference.
    pub fn ensemble(self, standard_error: f64, seeds: usize) -> Self {
        self.part(
            format!("ensemble: standard error of the mean over {seeds} seeds"),
            standard_error,
        )
    }

    /// For an event the paper reports: when it was seen at neither time step
    /// (both values NaN), the claim is [`Measure::absent`] with this finding
    /// instead of being judged.
    pub fn absent_if_unseen(mut self, finding: impl Into<String>) -> Self {
        self.unseen = Some(finding.into());
        self
    }

    /// Reproduces when |value - paper| <= band + 2 tolerance.
    pub fn near(self, paper: f64, band: f64, why: &str) -> Claim {
        self.judged(Criterion::Near { paper, band }, why)
    }

    /// Reproduces when value - 2 tolerance > threshold.
    pub fn above(self, threshold: f64, why: &str) -> Claim {
        self.judged(Criterion::Above { threshold }, why)
    }

    /// Reproduces when value + 2 tolerance < threshold.
    pub fn below(self, threshold: f64, why: &str) -> Claim {
        self.judged(Criterion::Below { threshold }, why)
    }

    /// The event the paper reports did not happen in the runs: the paper's
    /// value is not reproduced, and there is no number to put beside it.
    pub fn absent(self, paper: f64, finding: impl Into<String>) -> Claim {
        Claim {
            id: self.id,
            figure: self.judge.figure.clone(),
            paper: Some(paper),
            value: None,
            tolerance: None,
            verdict: Verdict::Differs,
            definition: self.definition,
            dt: Some(self.judge.dt),
            value_dt2: None,
            dt2: Some(self.judge.dt2),
            judgement: "the event the paper reports must occur within the runs".into(),
            finding: Some(finding.into()),
            tolerance_parts: Vec::new(),
        }
    }

    fn judged(mut self, criterion: Criterion, why: &str) -> Claim {
        let (value, value2) = self.values;
        if value.is_nan() && value2.is_nan() {
            if let (Some(finding), Criterion::Near { paper, .. }) = (self.unseen.take(), &criterion)
            {
                return self.absent(*paper, finding);
            }
        }
        let mut parts = vec![self.judge.time_step_part((value, value2))];
        parts.append(&mut self.parts);
        let tolerance = parts.iter().map(|p| p.value.powi(2)).sum::<f64>().sqrt();
        let (paper, ok, mut rule) = criterion.rule(value, tolerance, why);
        // A part that could not be measured: named in the judgement, not kept.
        for p in parts.iter().filter(|p| !p.value.is_finite()) {
            rule.push_str(&format!("; not tested: {}", p.source));
        }
        parts.retain(|p| p.value.is_finite());
        let finite = value.is_finite() && value2.is_finite();
        let verdict = if !finite || !tolerance.is_finite() {
            Verdict::NotTested
        } else if ok {
            Verdict::Reproduces
        } else {
            Verdict::Differs
        };
        let finding = (verdict == Verdict::Differs).then(|| match paper {
            Some(p) => off_by(value, tolerance, p),
            None => format!("measured {value:.4} +- {tolerance:.2e}: {rule}"),
        });
        Claim {
            id: self.id,
            figure: self.judge.figure.clone(),
            paper,
            value: finite.then_some(value),
            tolerance: (finite && tolerance.is_finite()).then_some(tolerance),
            verdict,
            definition: self.definition,
            dt: Some(self.judge.dt),
            value_dt2: value2.is_finite().then_some(value2),
            dt2: Some(self.judge.dt2),
            judgement: rule,
            finding,
            tolerance_parts: if finite { parts } else { Vec::new() },
        }
    }
}

impl Criterion {
    /// The paper's value (for `Near`), whether `value` with `tolerance`
    /// meets the criterion, and the rule in words with the band's reason.
    fn rule(self, value: f64, tolerance: f64, why: &str) -> (Option<f64>, bool, String) {
        match self {
            Criterion::Near { paper, band } => (
                Some(paper),
                (value - paper).abs() <= band + 2.0 * tolerance,
                format!("reproduces if |value - {paper}| <= {band} + 2 x tolerance; band: {why}"),
            ),
            Criterion::Above { threshold } => (
                None,
                value - 2.0 * tolerance > threshold,
                format!("reproduces if value - 2 x tolerance > {threshold}; {why}"),
            ),
            Criterion::Below { threshold } => (
                None,
                value + 2.0 * tolerance < threshold,
                format!("reproduces if value + 2 x tolerance < {threshold}; {why}"),
            ),
        }
    }
}

/// "measured 1.0300 +- 1.00e-4 against the paper's 1: off by 0.030 (+3.0 %)";
/// against a paper value of 0, the difference alone (no percentage of 0).
pub fn off_by(value: f64, tolerance: f64, paper: f64) -> String {
    let head = format!("measured {value:.4} +- {tolerance:.2e} against the paper's {paper}");
    if paper == 0.0 {
        format!("{head}: off by {value:.3e}")
    } else {
        format!(
            "{head}: off by {:.3} ({:+.1} %)",
            value - paper,
            100.0 * (value - paper) / paper
        )
    }
}

/// The verdict as the ledger writes it: "reproduces", "differs", "not-tested".
pub fn verdict_word(v: Verdict) -> String {
    serde_json::to_value(v)
        .ok()
        .and_then(|x| x.as_str().map(String::from))
        .unwrap_or_default()
}
