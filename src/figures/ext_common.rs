//! What the extension stages (ext01 tapered chains, ext02 mass disorder,
//! ext03 friction disorder) share: the time steps of a heterogeneous chain,
//! the seeds of an ensemble, ensemble means with their standard errors, the
//! wording of a claim that tests a prediction (not a paper value), the
//! mean-and-band series of the plots and the budget line of a stage.

use serde::Serialize;

use super::{layout, Mode};
use crate::ledger::Claim;
use crate::plot::{Panel, Series, Style};
use crate::sim::{RunSpec, Trace};

/// The sphere exponent of every extension stage.
pub const N: f64 = 2.5;

/// The seeds of an ensemble: `first`, `first + 1`, ..., `count` of them.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Seeds {
    pub first: u64,
    pub count: usize,
}

impl Seeds {
    pub fn list(&self) -> Vec<u64> {
        (0..self.count as u64).map(|i| self.first + i).collect()
    }

    /// "0..=63", as the CSVs list them.
    pub fn text(&self) -> String {
        match self.count {
            0 => "none".into(),
            c => format!("{}..={}", self.first, self.first + c as u64 - 1),
        }
    }
}

/// The time steps of `spec`: the mode's pair, halved until the larger is
/// within the chain's stability bound (`RunSpec::max_dt`: a light granule of
/// a forward taper needs a smaller step than the uniform chain).
pub fn time_steps(spec: &RunSpec, mode: Mode) -> (f64, f64) {
    let ratio = mode.dt2() / mode.dt();
    let mut dt = mode.dt();
    let max = spec.max_dt();
    while ratio * dt > max {
        dt *= 0.5;
    }
    (dt, ratio * dt)
}

/// `spec` at time step `dt`, sampled about every `interval` time units on
/// the step grid.
pub fn at_step(mut spec: RunSpec, dt: f64, interval: f64) -> RunSpec {
    spec.dt = dt;
    spec.sample_interval = (interval / dt).round().max(1.0) * dt;
    spec
}

/// Mean, standard error of the mean and count of the finite values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeanSe {
    pub mean: f64,
    pub se: f64,
    pub count: usize,
}

/// The ensemble mean of the finite `values` and its standard error
/// (sample standard deviation / sqrt(count); NaN with fewer than two).
pub fn mean_se(values: impl IntoIterator<Item = f64>) -> MeanSe {
    let xs: Vec<f64> = values.into_iter().filter(|x| x.is_finite()).collect();
    let n = xs.len();
    if n == 0 {
        return MeanSe {
            mean: f64::NAN,
            se: f64::NAN,
            count: 0,
        };
    }
    let mean = xs.iter().sum::<f64>() / n as f64;
    let se = if n < 2 {
        f64::NAN
    } else {
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        (var / n as f64).sqrt()
    };
    MeanSe { mean, se, count: n }
}

/// Granule k's first velocity peak (time, velocity), k from 1; NaN where the
/// run recorded none.
pub fn peak(trace: &Trace, k: usize) -> (f64, f64) {
    trace
        .peaks
        .iter()
        .find(|p| p.granule == k)
        .map_or((f64::NAN, f64::NAN), |p| (p.t, p.v))
}

/// A claim that tests a prediction, not a paper value: its definition names
/// the prediction's source, and its finding speaks of the prediction.
pub fn predicted(mut claim: Claim, source: &str) -> Claim {
    claim.definition = format!("{} Prediction: {source}.", claim.definition);
    if let Some(f) = claim.finding.as_mut() {
        *f = f.replace("against the paper's", "against the prediction");
    }
    claim
}

/// Adds to `panel` the ensemble mean of a family as a line with markers and
/// its standard-error band as two thin lines of the same colour.
pub fn push_band(panel: &mut Panel, label: &str, points: &[(f64, MeanSe)], color: usize) {
    let mean = points.iter().map(|(x, m)| (*x, m.mean)).collect();
    let lo = points.iter().map(|(x, m)| (*x, m.mean - m.se)).collect();
    let hi = points.iter().map(|(x, m)| (*x, m.mean + m.se)).collect();
    let marker = layout::marker(color);
    layout::push(
        panel,
        Series::new(label, mean, Style::LinePoints(marker), color),
    );
    layout::push(panel, Series::new("", lo, Style::Thin, color));
    layout::push(panel, Series::new("", hi, Style::Thin, color));
}

/// The work of a stage's runs and what a larger study would take: one
/// sentence computed from the run specifications (`cost::estimate`: the
/// particle-steps and the wall time on one core, both estimates).
pub fn budget(stage_runs: &[RunSpec], full_scale: &[(usize, RunSpec)], what: &str) -> String {
    let here: f64 = stage_runs.iter().map(crate::cost::particle_steps).sum();
    let runs: usize = full_scale.iter().map(|(c, _)| c).sum();
    let steps: f64 = full_scale
        .iter()
        .map(|(c, s)| *c as f64 * crate::cost::particle_steps(s))
        .sum();
    let secs: f64 = full_scale
        .iter()
        .map(|(c, s)| *c as f64 * crate::cost::estimate(s).wall_seconds)
        .sum();
    let head = format!(
        "Budget: this stage ran {} runs, about {:.2e} particle-steps (estimated).",
        stage_runs.len(),
        here
    );
    if full_scale.is_empty() {
        return head;
    }
    format!(
        "{head} {what} would need {runs} runs, about {steps:.2e} particle-steps: about {} of one core at the kernel's measured speed with the pipeline's overhead allowance, {} on 2 cores.",
        duration(secs),
        duration(secs / 2.0)
    )
}

/// A duration in words: seconds, minutes or hours.
pub fn duration(secs: f64) -> String {
    if secs < 120.0 {
        format!("{secs:.0} s")
    } else if secs < 7200.0 {
        format!("{:.0} min", secs / 60.0)
    } else {
        format!("{:.1} h", secs / 3600.0)
    }
}

/// "m +- se" of an ensemble, "m" for a single chain (no standard error).
pub fn pm(m: &MeanSe) -> String {
    if m.se.is_finite() {
        format!("{} +- {}", sig3(m.mean), sig2(m.se))
    } else {
        sig3(m.mean)
    }
}

/// `x` to 3 decimals, for findings.
pub fn sig3(x: f64) -> String {
    format!("{x:.3}")
}

/// `x` to 2 significant figures (a standard error: "0.00034", not "0.000").
pub fn sig2(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let decimals = (1 - x.abs().log10().floor() as i64).max(0) as usize;
    format!("{x:.decimals$}")
}
