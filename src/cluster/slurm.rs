//! The I/O edge of `granchain slurm`: find which plan entries the cache still
//! lacks, write the array job for them (`sbatch::render`), submit it with
//! `sbatch`, wait for it by polling `squeue` (Slurm's accounting may be off),
//! and report every entry that is still missing or failed, with its spec and
//! its task's log. Run again, it does only what is missing.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use super::run::{self, Outcome};
use super::sbatch::{self, Script, Task};
use super::{ClusterError, Plan, PlanPaths};
use crate::sim::RunSpec;
use crate::store::{self, Cache};

/// What `granchain slurm` was asked to do.
pub struct SlurmOptions {
    pub plan: PathBuf,
    /// The cache to fill; `None`: the plan's.
    pub cache: Option<PathBuf>,
    pub partition: Option<String>,
    pub max_parallel: Option<usize>,
    pub chunk_seconds: f64,
    pub submit: bool,
    pub wait: bool,
    /// The command line, recorded in the script.
    pub command: String,
    /// How often `--wait` asks `squeue`.
    pub poll: Duration,
}

/// The last submission of a plan's array (`PlanPaths::submitted`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Submission {
    pub job_id: String,
    pub date: String,
    pub sbatch: PathBuf,
    /// The plan entries of each array task, by task id.
    pub tasks: Vec<Vec<usize>>,
}

/// Where an entry stands.
#[derive(Debug, Clone, PartialEq)]
pub enum EntryState {
    /// Its run is in the cache, complete.
    Done,
    /// Its task ran and reported a failure, or ended without finishing it.
    Failed { why: String, log: Option<PathBuf> },
    /// Not in the cache and no task of the last submission ran it.
    Missing { why: String, log: Option<PathBuf> },
}

/// One entry that is not done, for the report.
#[derive(Debug, Clone, PartialEq)]
pub struct EntryReport {
    pub index: usize,
    pub key: String,
    pub spec: RunSpec,
    pub state: EntryState,
}

impl std::fmt::Display for EntryReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let (what, why, log) = match &self.state {
            EntryState::Done => ("done", "", &None),
            EntryState::Failed { why, log } => ("FAILED", why.as_str(), log),
            EntryState::Missing { why, log } => ("missing", why.as_str(), log),
        };
        let spec = serde_json::to_string(&self.spec).unwrap_or_default();
        write!(f, "entry {} {what} ({why}): key {}", self.index, self.key)?;
        if let Some(l) = log {
            write!(f, ", log {}", l.display())?;
        }
        write!(f, ", spec {spec}")
    }
}

/// What `granchain slurm` did.
#[derive(Debug, Clone, PartialEq)]
pub struct SlurmSummary {
    pub entries: usize,
    /// Entries in the cache before anything was submitted.
    pub cached_before: usize,
    /// The script written (none when every entry was cached).
    pub sbatch: Option<PathBuf>,
    pub tasks: usize,
    pub job_id: Option<String>,
    /// After `--wait` (or when nothing was left to run): the entries that are
    /// not done.
    pub not_done: Option<Vec<EntryReport>>,
}

/// Check, write, and (as asked) submit and wait.
pub fn slurm(opts: &SlurmOptions, log: &dyn Fn(&str)) -> Result<SlurmSummary, ClusterError> {
    if let Some(p) = &opts.partition {
        sbatch::check_partition(p)?;
    }
    let plan_path = absolute(&opts.plan, "--plan")?;
    let plan = super::read_plan(&plan_path)?;
    let paths = PlanPaths::of(&plan_path);
    check_sbatch_path(&paths.logs)?;
    let cache = Cache::new(opts.cache.clone().unwrap_or(plan.header.cache.clone()));
    let pending = pending_entries(&plan, &cache);
    let mut summary = SlurmSummary {
        entries: plan.entries.len(),
        cached_before: plan.entries.len() - pending.len(),
        sbatch: None,
        tasks: 0,
        job_id: None,
        not_done: None,
    };
    if pending.is_empty() {
        log(&format!(
            "all {} entries of {} are cached in {}: nothing to run",
            plan.entries.len(),
            plan_path.display(),
            cache.dir.display()
        ));
        summary.not_done = Some(Vec::new());
        return Ok(summary);
    }
    let todo: Vec<_> = pending.iter().map(|&i| &plan.entries[i]).collect();
    let tasks = sbatch::chunk(&todo, opts.chunk_seconds)?;
    write_script(opts, &plan, &paths, &cache, &tasks)?;
    summary.sbatch = Some(paths.sbatch.clone());
    summary.tasks = tasks.len();
    log(&format!(
        "wrote {}: {} array tasks for the {} of {} entries not cached",
        paths.sbatch.display(),
        tasks.len(),
        pending.len(),
        plan.entries.len()
    ));
    if !opts.submit {
        return Ok(summary);
    }
    let job = submit(&paths, &tasks)?;
    log(&format!("submitted array job {job}"));
    summary.job_id = Some(job.clone());
    if opts.wait {
        wait(&job, opts.poll, log)?;
        summary.not_done = Some(report(&plan, &paths, &cache));
    }
    Ok(summary)
}

fn absolute(p: &Path, name: &'static str) -> Result<PathBuf, ClusterError> {
    std::path::absolute(p).map_err(|e| ClusterError::InvalidOption {
        name,
        value: p.display().to_string(),
        allowed: format!("a path ({e})"),
    })
}

/// The log folder goes on an `#SBATCH --output=` line, which ends at the
/// first space: the plan's folder must have none.
fn check_sbatch_path(logs: &Path) -> Result<(), ClusterError> {
    let s = logs.display().to_string();
    if s.chars().any(|c| c.is_whitespace() || c == '%') {
        return Err(ClusterError::InvalidOption {
            name: "--plan",
            value: s,
            allowed: "a plan in a folder whose path has no spaces or '%' (Slurm's --output cannot hold them)".into(),
        });
    }
    Ok(())
}

/// The entries whose run is not in the cache complete, in plan order.
pub fn pending_entries(plan: &Plan, cache: &Cache) -> Vec<usize> {
    plan.entries
        .iter()
        .filter(|e| cache.load(&e.spec).is_none())
        .map(|e| e.index)
        .collect()
}

fn write_script(
    opts: &SlurmOptions,
    plan: &Plan,
    paths: &PlanPaths,
    cache: &Cache,
    tasks: &[Task],
) -> Result<(), ClusterError> {
    let text = std::fs::read(&paths.plan).map_err(|source| ClusterError::ReadPlan {
        path: paths.plan.display().to_string(),
        source,
    })?;
    let granchain = std::env::current_exe().map_err(|e| ClusterError::Slurm {
        program: "granchain".into(),
        message: format!("cannot find this program's own path: {e}"),
    })?;
    let cache_dir = absolute(&cache.dir, "--cache")?;
    let prov = store::provenance(&opts.command, plan.header.mode != "full");
    let script = sbatch::render(&Script {
        plan: paths.plan.clone(),
        plan_sha256: Sha256::digest(&text)
            .iter()
            .map(|b| format!("{b:02x}"))
            .collect(),
        plan_entries: plan.entries.len(),
        mode: plan.header.mode.clone(),
        stages: plan.header.stages.clone(),
        provenance: &prov,
        tasks,
        partition: opts.partition.as_deref(),
        max_parallel: opts.max_parallel,
        granchain,
        cache: cache_dir,
        logs: paths.logs.clone(),
    });
    store::prepare_dir(&paths.logs)?;
    store::write_atomic(&paths.sbatch, script.as_bytes())?;
    Ok(())
}

fn slurm_err(program: &str, message: impl Into<String>) -> ClusterError {
    ClusterError::Slurm {
        program: program.into(),
        message: message.into(),
    }
}

/// Run a Slurm command; its stdout, or the error naming it.
fn slurm_command(program: &str, args: &[&str]) -> Result<(bool, String, String), ClusterError> {
    let out = Command::new(program).args(args).output().map_err(|e| {
        let hint = if e.kind() == std::io::ErrorKind::NotFound {
            " (not found on PATH: is this a Slurm login node?)"
        } else {
            ""
        };
        slurm_err(program, format!("{e}{hint}"))
    })?;
    Ok((
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    ))
}

/// `sbatch --parsable` the script; the job id, recorded with the tasks.
fn submit(paths: &PlanPaths, tasks: &[Task]) -> Result<String, ClusterError> {
    let script = paths.sbatch.display().to_string();
    let (ok, out, err) = slurm_command("sbatch", &["--parsable", &script])?;
    if !ok {
        return Err(slurm_err("sbatch", err.trim().to_string()));
    }
    // `--parsable` prints `jobid` or `jobid;cluster`.
    let job = out.trim().split(';').next().unwrap_or("").to_string();
    if job.is_empty() || !job.bytes().all(|b| b.is_ascii_digit()) {
        return Err(slurm_err(
            "sbatch",
            format!("unexpected output {:?}: expected a job id", out.trim()),
        ));
    }
    let record = Submission {
        job_id: job.clone(),
        date: store::now_utc(),
        sbatch: paths.sbatch.clone(),
        tasks: tasks.iter().map(|t| t.entries.clone()).collect(),
    };
    store::write_json(&paths.submitted, &record)?;
    Ok(job)
}

/// Block until no task of array job `job` is pending or running. `squeue`
/// lists a job until it ends (then it says the id is invalid, or nothing);
/// a failing `squeue` is retried a few times before it is an error.
pub fn wait(job: &str, poll: Duration, log: &dyn Fn(&str)) -> Result<(), ClusterError> {
    let mut last = String::new();
    let mut failures = 0;
    loop {
        let (ok, out, err) = slurm_command("squeue", &["-h", "-r", "-j", job, "-o", "%T"])?;
        if !ok {
            if err.contains("Invalid job id") {
                return Ok(());
            }
            failures += 1;
            if failures >= 5 {
                return Err(slurm_err("squeue", err.trim().to_string()));
            }
        } else {
            failures = 0;
            let states: Vec<&str> = out.split_whitespace().collect();
            if states.is_empty() {
                return Ok(());
            }
            let now = count_states(&states);
            if now != last {
                log(&format!("array job {job}: {now}"));
                last = now;
            }
        }
        std::thread::sleep(poll);
    }
}

/// `3 PENDING, 2 RUNNING` from `squeue`'s states.
fn count_states(states: &[&str]) -> String {
    let mut counts: Vec<(&str, usize)> = Vec::new();
    for s in states {
        match counts.iter_mut().find(|(n, _)| n == s) {
            Some((_, c)) => *c += 1,
            None => counts.push((s, 1)),
        }
    }
    counts
        .iter()
        .map(|(s, c)| format!("{c} {s}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Every entry that is not complete in the cache, with why (its outcome
/// record, or its task's log, from the last submission).
pub fn report(plan: &Plan, paths: &PlanPaths, cache: &Cache) -> Vec<EntryReport> {
    let submission: Option<Submission> = store::read_json(&paths.submitted).ok();
    pending_entries(plan, cache)
        .into_iter()
        .map(|i| {
            let e = &plan.entries[i];
            EntryReport {
                index: i,
                key: e.key.clone(),
                spec: e.spec.clone(),
                state: state_of(i, paths, submission.as_ref()),
            }
        })
        .collect()
}

fn state_of(index: usize, paths: &PlanPaths, sub: Option<&Submission>) -> EntryState {
    let Some(sub) = sub else {
        return EntryState::Missing {
            why: "not submitted".into(),
            log: None,
        };
    };
    let Some(task) = sub.tasks.iter().position(|t| t.contains(&index)) else {
        return EntryState::Missing {
            why: format!("not in array job {} (cached then?)", sub.job_id),
            log: None,
        };
    };
    let log = paths.log_of(&sub.job_id, task);
    let status = run::read_status(paths, index)
        .filter(|s| s.slurm_job.as_deref() == Some(sub.job_id.as_str()));
    match status {
        Some(s) if s.outcome == Outcome::Failed => EntryState::Failed {
            why: s.error.unwrap_or_default(),
            log: Some(log),
        },
        Some(_) => EntryState::Failed {
            why: format!(
                "task {task} of job {} reported it finished, but the cache holds no complete run (removed, or another cache?)",
                sub.job_id
            ),
            log: Some(log),
        },
        None if log.exists() => EntryState::Failed {
            why: format!(
                "task {task} of job {} ended without finishing it (time or memory limit, or cancelled: see its log)",
                sub.job_id
            ),
            log: Some(log),
        },
        None => EntryState::Missing {
            why: format!("task {task} of job {} never started", sub.job_id),
            log: Some(log),
        },
    }
}
