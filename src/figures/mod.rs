//! The figure stages, registered in paper order, and what they share: the
//! stage interface, the claim judge, and the run builders that let several
//! figures use one simulation. A stage is pure: it receives finished traces
//! and returns a table, a plot description, its metadata and its claims;
//! `pipeline` runs the simulations and writes the files.

pub mod fig01_energy;
pub mod fig02_scaling;
pub mod fig03_corrected;
pub mod fig04_backscatter;
pub mod fig05_vb_n;
pub mod fig06_vb_gamma;
pub mod fig07_energy;
pub mod fig08_kmax;
pub mod fig09_scaling;
pub mod fig10_vb_t;
pub mod runs;
pub mod sph_common;
pub mod theory_stage;

use std::collections::HashMap;
use std::sync::Arc;

use thiserror::Error;

use crate::ledger::{Claim, FigureMeta, Verdict};
use crate::plot::Figure;
use crate::sim::{RunSpec, Trace};
use crate::table::Table;

/// The primary time step of every figure run.
pub const DT: f64 = 0.01;
/// The second time step: each number is computed at both, and their difference
/// is its numerical uncertainty.
pub const DT2: f64 = 0.02;
/// Time steps in quick mode (CI): the full mode's, so that the dt-convergence
/// numbers CI checks are the reproduction's own; quick mode shortens runs instead.
pub const QUICK_DT: f64 = DT;
pub const QUICK_DT2: f64 = DT2;

#[derive(Debug, Error)]
pub enum FigureError {
    #[error("unknown figure id {0:?}: allowed are {1}")]
    UnknownFigure(String, String),
    #[error("stage {stage}: run missing from the run set (n = {n}, gamma = {gamma}, dt = {dt})")]
    MissingRun {
        stage: String,
        n: f64,
        gamma: f64,
        dt: f64,
    },
    #[error("stage {stage}: {message}")]
    Analysis { stage: String, message: String },
    #[error("theory: {0}")]
    Theory(#[from] crate::theory::TheoryError),
}

/// Time steps of the tiny mode (end-to-end tests of the stages' plumbing).
pub const TINY_DT: f64 = 0.05;
pub const TINY_DT2: f64 = 0.1;

/// How a stage is run: the full reproduction, the quick mode of CI (reduced
/// but meaningful), or the tiny mode of the end-to-end tests (plumbing only:
/// its numbers mean nothing).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mode {
    pub quick: bool,
    pub tiny: bool,
}

impl Mode {
    pub const FULL: Mode = Mode {
        quick: false,
        tiny: false,
    };
    pub const QUICK: Mode = Mode {
        quick: true,
        tiny: false,
    };
    pub const TINY: Mode = Mode {
        quick: true,
        tiny: true,
    };

    pub fn dt(&self) -> f64 {
        match (self.quick, self.tiny) {
            (_, true) => TINY_DT,
            (true, false) => QUICK_DT,
            (false, false) => DT,
        }
    }
    pub fn dt2(&self) -> f64 {
        match (self.quick, self.tiny) {
            (_, true) => TINY_DT2,
            (true, false) => QUICK_DT2,
            (false, false) => DT2,
        }
    }
}

/// Finished runs, looked up by their full specification.
#[derive(Default)]
pub struct RunSet {
    runs: HashMap<String, Arc<Trace>>,
}

fn spec_key(spec: &RunSpec) -> String {
    serde_json::to_string(spec).expect("run spec serialises")
}

impl RunSet {
    pub fn insert(&mut self, trace: Arc<Trace>) {
        self.runs.insert(spec_key(&trace.spec), trace);
    }
    pub fn get(&self, stage: &str, spec: &RunSpec) -> Result<Arc<Trace>, FigureError> {
        self.runs
            .get(&spec_key(spec))
            .cloned()
            .ok_or_else(|| FigureError::MissingRun {
                stage: stage.into(),
                n: spec.n,
                gamma: spec.gamma,
                dt: spec.dt,
            })
    }
}

/// What a stage produces.
pub struct StageOutput {
    /// The data behind the figure (`data/<id>.csv`).
    pub table: Table,
    /// The plot; `None` for a stage without a figure.
    pub figure: Option<Figure>,
    pub meta: FigureMeta,
    pub claims: Vec<Claim>,
    /// The parameters, one line, for the CSV header.
    pub params: String,
}

/// One figure of the paper.
pub trait Stage: Sync {
    /// `fig01`.
    fn id(&self) -> &'static str;
    /// The simulations it needs, at both time steps.
    fn runs(&self, mode: Mode) -> Vec<RunSpec>;
    /// Analysis, plot description and claims from finished runs.
    fn build(&self, runs: &RunSet, mode: Mode) -> Result<StageOutput, FigureError>;
}

/// Every stage, in paper order.
pub fn registry() -> Vec<&'static dyn Stage> {
    vec![
        &fig01_energy::Fig01,
        &fig02_scaling::Fig02,
        &fig03_corrected::Fig03,
        &fig04_backscatter::Fig04,
        &fig05_vb_n::Fig05,
        &fig06_vb_gamma::Fig06,
        &fig07_energy::Fig07,
        &fig08_kmax::Fig08,
        &fig09_scaling::Fig09,
        &fig10_vb_t::Fig10,
        &theory_stage::TheoryStage,
    ]
}

/// The stages named in `only` (all when empty), in paper order.
pub fn select(only: &[String]) -> Result<Vec<&'static dyn Stage>, FigureError> {
    let all = registry();
    for id in only {
        if !all.iter().any(|s| s.id() == id) {
            let allowed: Vec<&str> = all.iter().map(|s| s.id()).collect();
            return Err(FigureError::UnknownFigure(id.clone(), allowed.join(", ")));
        }
    }
    Ok(all
        .into_iter()
        .filter(|s| only.is_empty() || only.iter().any(|o| o == s.id()))
        .collect())
}

/// How a measured value is judged against the paper.
pub enum Criterion {
    /// Reproduces when |value - paper| <= band + 2 tolerance.
    Near { paper: f64, band: f64 },
    /// Reproduces when value - 2 tolerance > threshold.
    Above { threshold: f64 },
    /// Reproduces when value + 2 tolerance < threshold.
    Below { threshold: f64 },
}

/// A measured claim: `value` at `dt`, `value2` at `dt2`, plus any fit standard
/// error. The tolerance is |value - value2| combined in quadrature with the fit
/// error; the verdict follows `criterion`, whose band has the reason `why`.
#[allow(clippy::too_many_arguments)]
pub fn judge(
    id: &str,
    figure: &str,
    definition: &str,
    (value, value2): (f64, f64),
    fit_se: f64,
    (dt, dt2): (f64, f64),
    criterion: Criterion,
    why: &str,
) -> Claim {
    let tolerance = ((value - value2).powi(2) + fit_se.powi(2)).sqrt();
    let (paper, ok, rule) = match criterion {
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
    };
    let finite = value.is_finite() && value2.is_finite();
    let verdict = if !finite {
        Verdict::NotTested
    } else if ok {
        Verdict::Reproduces
    } else {
        Verdict::Differs
    };
    let finding = (verdict == Verdict::Differs).then(|| match paper {
        Some(p) => format!(
            "measured {value:.4} +- {tolerance:.2e} against the paper's {p}: off by {:.3} ({:+.1} %)",
            value - p,
            100.0 * (value - p) / p
        ),
        None => format!("measured {value:.4} +- {tolerance:.2e}: {rule}"),
    });
    Claim {
        id: id.into(),
        figure: figure.into(),
        paper,
        value: finite.then_some(value),
        tolerance: finite.then_some(tolerance),
        verdict,
        definition: definition.into(),
        dt: Some(dt),
        value_dt2: value2.is_finite().then_some(value2),
        dt2: Some(dt2),
        judgement: rule,
        finding,
    }
}

/// A claim whose event never happened in the runs: the paper's value is not
/// reproduced, and there is no number to put beside it.
pub fn absent(
    id: &str,
    figure: &str,
    paper: f64,
    definition: &str,
    finding: String,
    (dt, dt2): (f64, f64),
) -> Claim {
    Claim {
        id: id.into(),
        figure: figure.into(),
        paper: Some(paper),
        value: None,
        tolerance: None,
        verdict: Verdict::Differs,
        definition: definition.into(),
        dt: Some(dt),
        value_dt2: None,
        dt2: Some(dt2),
        judgement: "the event the paper reports must occur within the runs".into(),
        finding: Some(finding),
    }
}

/// A claim that could not be measured on these runs, with the reason.
pub fn not_tested(
    id: &str,
    figure: &str,
    paper: Option<f64>,
    definition: &str,
    why: &str,
) -> Claim {
    Claim {
        id: id.into(),
        figure: figure.into(),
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
    }
}

/// The standard run of a chain struck at granule 1: n, gamma, dt, t_end, with
/// `samples` samples of the energy series, contact openings recorded and
/// snapshots at `snapshots`. Stages that need the same physics build the same
/// spec, so the run is shared and computed once.
pub fn chain_run(n: f64, gamma: f64, dt: f64, t_end: f64, snapshots: &[f64]) -> RunSpec {
    let mut s = RunSpec::new(n, gamma, t_end);
    s.dt = dt;
    // About 4000 samples per run, on the time-step grid.
    let steps_per_sample = ((t_end / 4000.0) / dt).round().max(1.0);
    s.sample_interval = steps_per_sample * dt;
    s.record_events = true;
    s.record_minima = true;
    s.snapshot_times = snapshots.iter().copied().filter(|&t| t <= t_end).collect();
    s
}
