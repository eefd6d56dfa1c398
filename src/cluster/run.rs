//! The I/O edge of `granchain run --plan P --index I`: run plan entries into
//! the cache, one after the other (an array task has one CPU), each skipped if
//! it is already cached, and leave an outcome record per entry beside the
//! plan (`PlanPaths::status`) for `granchain slurm` to report from.

use std::path::Path;
use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::{ClusterError, Plan, PlanPaths};
use crate::pipeline::{self, Progress};
use crate::store::{self, Cache};

/// What happened to one entry.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Outcome {
    /// Already in the cache: nothing was run.
    Cached,
    /// Simulated and saved into the cache.
    Simulated,
    /// The simulation or the saving failed (`error` says why).
    Failed,
}

/// The record `run` leaves for each entry it handled.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EntryStatus {
    pub index: usize,
    pub key: String,
    pub outcome: Outcome,
    #[serde(default)]
    pub error: Option<String>,
    /// Seconds from the look-up to the saved file.
    pub wall_seconds: f64,
    pub date: String,
    pub host: String,
    /// The Slurm array job and task that ran it (`SLURM_ARRAY_JOB_ID`,
    /// `SLURM_ARRAY_TASK_ID`), when it ran in one.
    #[serde(default)]
    pub slurm_job: Option<String>,
    #[serde(default)]
    pub slurm_task: Option<usize>,
}

/// Where the entries run, and what to tell.
pub struct RunRequest<'a> {
    pub plan: &'a Plan,
    pub paths: &'a PlanPaths,
    pub indices: &'a [usize],
    pub cache: &'a Cache,
}

fn env_var(name: &str) -> Option<String> {
    std::env::var(name).ok().filter(|v| !v.is_empty())
}

fn host() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .map(|h| h.trim().to_string())
        .unwrap_or_else(|_| "unknown".into())
}

/// Run (or find cached) every selected entry, in the order given; an entry
/// that fails does not stop the others. The statuses come back in that order;
/// the first failure is the error, after all have been tried.
pub fn run_entries(
    req: &RunRequest,
    log: &(dyn Fn(&str) + Sync),
) -> Result<Vec<EntryStatus>, ClusterError> {
    store::prepare_dir(&req.cache.dir)?;
    store::remove_temporaries(&req.cache.dir);
    let mut statuses = Vec::with_capacity(req.indices.len());
    for &i in req.indices {
        let status = run_one(req, i, log);
        store::write_json(&req.paths.status_of(i), &status)?;
        statuses.push(status);
    }
    let failed: Vec<&EntryStatus> = statuses
        .iter()
        .filter(|s| s.outcome == Outcome::Failed)
        .collect();
    if let Some(first) = failed.first() {
        return Err(ClusterError::EntriesFailed {
            failed: failed.len(),
            total: statuses.len(),
            index: first.index,
            message: first.error.clone().unwrap_or_default(),
        });
    }
    Ok(statuses)
}

fn run_one(req: &RunRequest, index: usize, log: &(dyn Fn(&str) + Sync)) -> EntryStatus {
    let entry = &req.plan.entries[index];
    let start = Instant::now();
    let warn = |p: Progress| {
        if let Progress::CacheRejected { path, reason } = p {
            log(&format!(
                "warning: cache file {} is not a complete run ({reason}): simulating it again",
                path.display()
            ));
        }
    };
    let result = pipeline::obtain_run(&entry.spec, req.cache, &warn);
    let (outcome, error) = match result {
        Ok((_, None)) => (Outcome::Cached, None),
        Ok((_, Some(_))) => (Outcome::Simulated, None),
        Err(e) => (Outcome::Failed, Some(e.to_string())),
    };
    let wall_seconds = start.elapsed().as_secs_f64();
    log(&format!(
        "entry {index} ({}): {}{} in {wall_seconds:.2} s (estimated {:.2} s)",
        entry.key,
        match outcome {
            Outcome::Cached => "already cached",
            Outcome::Simulated => "simulated",
            Outcome::Failed => "FAILED",
        },
        error
            .as_deref()
            .map(|e| format!(": {e}"))
            .unwrap_or_default(),
        entry.wall_seconds
    ));
    EntryStatus {
        index,
        key: entry.key.clone(),
        outcome,
        error,
        wall_seconds,
        date: store::now_utc(),
        host: host(),
        slurm_job: env_var("SLURM_ARRAY_JOB_ID"),
        slurm_task: env_var("SLURM_ARRAY_TASK_ID").and_then(|t| t.parse().ok()),
    }
}

/// The outcome record of entry `index`, if `run` left a readable one.
pub fn read_status(paths: &PlanPaths, index: usize) -> Option<EntryStatus> {
    let p = paths.status_of(index);
    if !Path::new(&p).exists() {
        return None;
    }
    store::read_json(&p).ok()
}
