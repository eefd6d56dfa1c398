//! The figure stages, registered in paper order, and what they share: the
//! stage interface, the modes and per-mode parameters (`mode`), the claim
//! judge (`judge`), the run builders that let several figures use one
//! simulation (`runs`, `sph_common`), the energy-decay figure of fig01 and
//! fig07 (`energy_decay`) and plot layouts (`layout`). A stage is pure: it
//! receives finished traces and returns a table, a plot description, its
//! metadata and its claims; `pipeline` runs the simulations and writes the
//! files.
//!
//! A stage states its parameters once, as a `Params` struct with its full,
//! quick and tiny values (`PerMode`); `Stage::params` serialises the mode's
//! values, which the pipeline records in the figure metadata and the CSV
//! header, and [`mode_notes`] derives what a mode changes from them.

pub mod energy_decay;
pub mod ext01_taper;
pub mod ext02_mass_disorder;
pub mod ext03_friction_disorder;
pub mod ext_common;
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
pub mod judge;
pub mod layout;
pub mod mode;
pub mod runs;
pub mod spacetime;
pub mod sph_common;
pub mod theory_stage;

use std::collections::HashMap;
use std::sync::Arc;

use thiserror::Error;

pub use judge::Judge;
pub use mode::{Mode, PerMode};

use crate::ledger::{Claim, FigureMeta};
use crate::plot::Figure;
use crate::sim::{RunSpec, Trace};
use crate::table::Table;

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

impl FigureError {
    /// An analysis error of `stage`.
    pub fn analysis(stage: &str, message: impl Into<String>) -> Self {
        FigureError::Analysis {
            stage: stage.into(),
            message: message.into(),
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
}

impl StageOutput {
    /// A stage's output; the metadata lists the ids of `claims`.
    pub fn new(table: Table, figure: Figure, mut meta: FigureMeta, claims: Vec<Claim>) -> Self {
        meta.claims = claims.iter().map(|c| c.id.clone()).collect();
        StageOutput {
            table,
            figure: Some(figure),
            meta,
            claims,
        }
    }
}

/// `id` and `params` of a stage: `stage_basics!("fig01", PARAMS)` in its
/// `impl Stage`, where `PARAMS` is its `PerMode<Params>`.
macro_rules! stage_basics {
    ($id:literal, $params:expr) => {
        fn id(&self) -> &'static str {
            $id
        }
        fn params(&self, mode: Mode) -> serde_json::Value {
            super::mode::value(&$params.of(mode))
        }
    };
}
pub(crate) use stage_basics;

/// One figure of the paper.
pub trait Stage: Sync {
    /// `fig01`.
    fn id(&self) -> &'static str;
    /// Its parameters in `mode` (its `Params` struct, serialised): recorded,
    /// with the mode and its time steps, in the metadata and the CSV header.
    fn params(&self, mode: Mode) -> serde_json::Value;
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
        &spacetime::SpaceTime,
        &theory_stage::TheoryStage,
        // Beyond the paper.
        &ext01_taper::Ext01,
        &ext02_mass_disorder::Ext02,
        &ext03_friction_disorder::Ext03,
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

/// The metadata every stage starts from: its files and command
/// (`FigureMeta::files_of`), its source file (pass `file!()`), the mode's
/// time steps and quick flag.
pub fn base_meta(id: &str, source: &str, mode: Mode) -> FigureMeta {
    FigureMeta {
        source: source.into(),
        dt: mode.dt(),
        dt2: mode.dt2(),
        ..FigureMeta::files_of(id, mode.is_reduced())
    }
}

/// What the pipeline records of `stage`'s parameters in `mode`: the mode,
/// its time steps and the stage's own values ([`mode::record`]).
pub fn recorded_params(stage: &dyn Stage, mode: Mode) -> serde_json::Value {
    mode::record(mode, &stage.params(mode))
}

/// The field of a stage's parameters that holds the shared run durations;
/// [`mode_notes`] states those once, not per stage.
pub const SHARED_RUNS_FIELD: &str = "runs";

/// What `mode` changes, in words computed from the parameters: how long the
/// shared runs last and the time steps, then every stage parameter whose
/// value differs from the full mode's (`fig01: gamma_collapse = 0.01 (full:
/// 0.001)`). For the provenance of the ledger, and the report's banner.
pub fn mode_notes(mode: Mode) -> Vec<String> {
    let d = runs::DURATIONS.of(mode);
    let mut notes = vec![
        format!("frictionless runs to t = {}", d.t_frictionless),
        match d.t_cap {
            Some(cap) => format!(
                "friction runs to gamma t = {}, capped at t = {cap}",
                d.gamma_t_end
            ),
            None => format!("friction runs to gamma t = {}", d.gamma_t_end),
        },
        format!("time steps dt = {} and {}", mode.dt(), mode.dt2()),
    ];
    for st in registry() {
        let here = st.params(mode);
        let full = st.params(Mode::Full);
        for d in mode::differences(&here, &full, &[SHARED_RUNS_FIELD]) {
            notes.push(format!("{}: {d}", st.id()));
        }
    }
    notes
}
