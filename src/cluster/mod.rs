//! Runs beyond one process: a plan of the runs some stages need
//! (`granchain plan`), running plan entries into the shared run cache
//! (`granchain run`), and a Slurm job array of them (`granchain slurm`).
//! Every run is independent and the cache is content-addressed, so nothing
//! here merges results: after the array, `granchain figures` finds every run
//! in the cache. Pure parts (plan lines, chunking, the sbatch script) are
//! apart from the I/O edges (running entries, sbatch and squeue).

pub mod plan;
pub mod run;
pub mod sbatch;
pub mod slurm;

use std::path::{Path, PathBuf};

use thiserror::Error;

use crate::pipeline::PipelineError;
use crate::store::StoreError;

pub use plan::{parse_selection, Plan, PlanEntry, PlanHeader, PlanMeta, PLAN_FORMAT};

/// Why a plan, a run of its entries or a Slurm submission failed.
#[derive(Debug, Error)]
pub enum ClusterError {
    #[error("invalid {name} {value}: {allowed}")]
    InvalidOption {
        name: &'static str,
        value: String,
        allowed: String,
    },
    #[error("cannot read plan {path}: {source}")]
    ReadPlan {
        path: String,
        source: std::io::Error,
    },
    #[error("{path} is not a granchain plan: its first line's format is {found:?}, expected {PLAN_FORMAT:?}")]
    NotAPlan { path: String, found: String },
    #[error("malformed plan {path}, line {line}: {message}")]
    PlanLine {
        path: String,
        line: usize,
        message: String,
    },
    #[error("plan {path} was made for another simulator (entry {index}'s key differs; sim source hash {plan_hash} in the plan, {this_hash} here): make a new plan with this granchain")]
    StalePlan {
        path: String,
        index: usize,
        plan_hash: String,
        this_hash: String,
    },
    #[error("{failed} of {total} plan entries failed, first entry {index}: {message}")]
    EntriesFailed {
        failed: usize,
        total: usize,
        index: usize,
        message: String,
    },
    #[error("cannot run {program}: {message}")]
    Slurm { program: String, message: String },
    #[error(transparent)]
    Store(#[from] StoreError),
    #[error(transparent)]
    Pipeline(#[from] PipelineError),
}

/// The files that belong to one plan, beside it: for `<plan>.jsonl`,
/// `<plan>.sbatch`, `<plan>.logs/` (one log per array task), `<plan>.status/`
/// (one outcome record per entry) and `<plan>.submitted.json` (the last
/// submission: its job id and which entries each task ran).
#[derive(Debug, Clone, PartialEq)]
pub struct PlanPaths {
    pub plan: PathBuf,
    pub sbatch: PathBuf,
    pub logs: PathBuf,
    pub status: PathBuf,
    pub submitted: PathBuf,
}

impl PlanPaths {
    pub fn of(plan: &Path) -> PlanPaths {
        let stem = plan
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "plan".into());
        let beside = |suffix: &str| plan.with_file_name(format!("{stem}{suffix}"));
        PlanPaths {
            plan: plan.to_path_buf(),
            sbatch: beside(".sbatch"),
            logs: beside(".logs"),
            status: beside(".status"),
            submitted: beside(".submitted.json"),
        }
    }

    /// The outcome record of entry `index`.
    pub fn status_of(&self, index: usize) -> PathBuf {
        self.status.join(format!("entry-{index}.json"))
    }

    /// The log of task `task` of array job `job` (the sbatch's `--output`).
    pub fn log_of(&self, job: &str, task: usize) -> PathBuf {
        self.logs.join(format!("{job}_{task}.log"))
    }
}

/// Read and check a plan file: its format, its entries, and that its keys are
/// this simulator's.
pub fn read_plan(path: &Path) -> Result<Plan, ClusterError> {
    let name = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|source| ClusterError::ReadPlan {
        path: name.clone(),
        source,
    })?;
    let plan = Plan::parse(&text, &name)?;
    plan.check_keys(&crate::store::Cache::new(&plan.header.cache), &name)?;
    Ok(plan)
}
