//! The Slurm array job of a plan, as text: which entries each array task runs
//! (small entries packed together, so that no task is mostly scheduling
//! overhead), the time and memory each task asks for, and the sbatch script.
//! Pure: nothing here runs Slurm or touches a file.

use std::fmt::Write as _;
use std::path::PathBuf;

use super::{ClusterError, PlanEntry};
use crate::ledger::Provenance;

/// The requests are the estimates with a margin: `TIME_FACTOR` times the
/// task's estimated wall time plus `TIME_FLOOR_SECONDS`, and `MEMORY_FACTOR`
/// times its largest entry's estimated memory, at least `MEMORY_FLOOR_BYTES`.
/// The time estimate assumes the hand-vectorised AVX-512 kernel; the portable
/// kernel (a node without AVX-512) took 2.4 times the CPU time of the quick
/// reproduction (3.4 times its simulation time on a loaded machine), and a
/// factor of 4 leaves room for a slower or shared node.
/// The floor covers starting the process and writing the cache file to a
/// shared filesystem.
pub const TIME_FACTOR: f64 = 4.0;
pub const TIME_FLOOR_SECONDS: f64 = 120.0;
pub const MEMORY_FACTOR: f64 = 1.5;
pub const MEMORY_FLOOR_BYTES: f64 = 256.0 * 1024.0 * 1024.0;

/// Entries are packed into tasks of up to this many estimated seconds (or the
/// longest entry, if longer): Slurm starts tasks seconds apart, so a task of a
/// few seconds would be mostly waiting.
pub const DEFAULT_CHUNK_SECONDS: f64 = 600.0;
/// Slurm's default `MaxArraySize` is 1001 (task ids 0 to 1000).
pub const MAX_ARRAY_TASKS: usize = 1000;

/// One array task: the plan entries it runs, in order, and their estimates.
#[derive(Debug, Clone, PartialEq)]
pub struct Task {
    pub entries: Vec<usize>,
    /// The sum of the entries' estimated wall times.
    pub wall_seconds: f64,
    /// The largest entry's estimated memory (they run one after the other).
    pub memory_bytes: f64,
}

/// Pack `entries` (longest first) into tasks of at most
/// `max(chunk_seconds, longest entry)` estimated seconds, first fit: each
/// entry goes into the first task it fits in. If that makes more than
/// [`MAX_ARRAY_TASKS`] tasks, the budget doubles until it does not.
pub fn chunk(entries: &[&PlanEntry], chunk_seconds: f64) -> Result<Vec<Task>, ClusterError> {
    if !(chunk_seconds.is_finite() && chunk_seconds > 0.0) {
        return Err(ClusterError::InvalidOption {
            name: "--chunk-seconds",
            value: chunk_seconds.to_string(),
            allowed: "a number of seconds > 0".into(),
        });
    }
    let longest = entries.iter().map(|e| e.wall_seconds).fold(0.0, f64::max);
    let mut budget = chunk_seconds.max(longest);
    loop {
        let tasks = pack(entries, budget);
        if tasks.len() <= MAX_ARRAY_TASKS {
            return Ok(tasks);
        }
        budget *= 2.0;
    }
}

fn pack(entries: &[&PlanEntry], budget: f64) -> Vec<Task> {
    let mut tasks: Vec<Task> = Vec::new();
    for e in entries {
        let fits = tasks
            .iter_mut()
            .find(|t| t.wall_seconds + e.wall_seconds <= budget);
        match fits {
            Some(t) => {
                t.entries.push(e.index);
                t.wall_seconds += e.wall_seconds;
                t.memory_bytes = t.memory_bytes.max(e.memory_bytes);
            }
            None => tasks.push(Task {
                entries: vec![e.index],
                wall_seconds: e.wall_seconds,
                memory_bytes: e.memory_bytes,
            }),
        }
    }
    tasks
}

/// What one task asks Slurm for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Request {
    /// `--time`, in whole minutes.
    pub minutes: u64,
    /// `--mem`, in MiB.
    pub mem_mib: u64,
}

impl Request {
    pub fn of(task: &Task) -> Request {
        let seconds = TIME_FACTOR * task.wall_seconds + TIME_FLOOR_SECONDS;
        let bytes = (MEMORY_FACTOR * task.memory_bytes).max(MEMORY_FLOOR_BYTES);
        Request {
            minutes: (seconds / 60.0).ceil() as u64,
            mem_mib: (bytes / (1024.0 * 1024.0)).ceil() as u64,
        }
    }

    /// One array has one request: the largest of its tasks'.
    pub fn of_array(tasks: &[Task]) -> Request {
        tasks.iter().map(Request::of).fold(
            Request {
                minutes: 0,
                mem_mib: 0,
            },
            |a, b| Request {
                minutes: a.minutes.max(b.minutes),
                mem_mib: a.mem_mib.max(b.mem_mib),
            },
        )
    }
}

/// Slurm's `D-HH:MM:SS` for a number of minutes.
pub fn slurm_time(minutes: u64) -> String {
    let (d, h, m) = (minutes / 1440, (minutes / 60) % 24, minutes % 60);
    format!("{d}-{h:02}:{m:02}:00")
}

/// Everything the script says and does.
pub struct Script<'a> {
    /// The plan file (absolute) and its summary.
    pub plan: PathBuf,
    pub plan_sha256: String,
    pub plan_entries: usize,
    pub mode: String,
    pub stages: Vec<String>,
    /// Who writes the script.
    pub provenance: &'a Provenance,
    pub tasks: &'a [Task],
    pub partition: Option<&'a str>,
    pub max_parallel: Option<usize>,
    /// The granchain binary the tasks run, the cache they fill, the folder of
    /// their logs (all absolute).
    pub granchain: PathBuf,
    pub cache: PathBuf,
    pub logs: PathBuf,
}

/// Check a partition name: Slurm's are letters, digits, `_`, `-` and `.`
/// (it goes on an `#SBATCH` line, where a space or newline would break it).
pub fn check_partition(p: &str) -> Result<(), ClusterError> {
    let ok = !p.is_empty()
        && p.chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'));
    if ok {
        Ok(())
    } else {
        Err(ClusterError::InvalidOption {
            name: "--partition",
            value: format!("{p:?}"),
            allowed: "a partition name of letters, digits, '_', '-' and '.'".into(),
        })
    }
}

/// Quote `s` for bash (single quotes).
fn quote(s: &str) -> String {
    format!("'{}'", s.replace('\'', r"'\''"))
}

fn path_str(p: &std::path::Path) -> String {
    quote(&p.display().to_string())
}

/// The sbatch script: a header saying where it came from, the `#SBATCH`
/// lines, the task-to-entries table, and one `granchain run` per task.
pub fn render(s: &Script) -> String {
    let p = s.provenance;
    let req = Request::of_array(s.tasks);
    let total: f64 = s.tasks.iter().map(|t| t.wall_seconds).sum();
    let mut out = String::new();
    let w = &mut out;
    let _ = writeln!(w, "#!/bin/bash");
    let _ = writeln!(
        w,
        "# generated by {} {} (commit {}{}) on {}",
        p.tool,
        p.version,
        p.git_commit,
        if p.git_dirty { ", dirty" } else { "" },
        p.date
    );
    let _ = writeln!(w, "# command: {}", p.command);
    let _ = writeln!(
        w,
        "# plan: {} (sha256 {}, {} entries, {} mode, stages {})",
        s.plan.display(),
        s.plan_sha256,
        s.plan_entries,
        s.mode,
        s.stages.join(",")
    );
    let entries: usize = s.tasks.iter().map(|t| t.entries.len()).sum();
    let _ = writeln!(
        w,
        "# {} tasks run the {entries} entries not yet cached (estimated {total:.1} s in all, one CPU each)",
        s.tasks.len()
    );
    let _ = writeln!(
        w,
        "# requests: the largest task's estimate times {TIME_FACTOR} plus {TIME_FLOOR_SECONDS} s, \
         and its largest entry's memory times {MEMORY_FACTOR} (at least {} MiB)",
        MEMORY_FLOOR_BYTES / (1024.0 * 1024.0)
    );
    let _ = writeln!(w, "#SBATCH --job-name=granchain");
    let throttle = s.max_parallel.map(|n| format!("%{n}")).unwrap_or_default();
    let _ = writeln!(w, "#SBATCH --array=0-{}{throttle}", s.tasks.len() - 1);
    let _ = writeln!(w, "#SBATCH --ntasks=1");
    let _ = writeln!(w, "#SBATCH --cpus-per-task=1");
    let _ = writeln!(w, "#SBATCH --time={}", slurm_time(req.minutes));
    let _ = writeln!(w, "#SBATCH --mem={}M", req.mem_mib);
    let _ = writeln!(w, "#SBATCH --output={}/%A_%a.log", s.logs.display());
    if let Some(part) = s.partition {
        let _ = writeln!(w, "#SBATCH --partition={part}");
    }
    let _ = writeln!(w, "set -euo pipefail");
    let _ = writeln!(
        w,
        "# task -> plan entries (estimated seconds, largest memory)"
    );
    let _ = writeln!(w, "TASKS=(");
    for (i, t) in s.tasks.iter().enumerate() {
        let list: Vec<String> = t.entries.iter().map(|e| e.to_string()).collect();
        let _ = writeln!(
            w,
            "  {}  # task {i}: {:.1} s, {:.0} MB",
            quote(&list.join(",")),
            t.wall_seconds,
            t.memory_bytes / 1e6
        );
    }
    let _ = writeln!(w, ")");
    let _ = writeln!(
        w,
        "exec {} run --plan {} --cache {} --index \"${{TASKS[$SLURM_ARRAY_TASK_ID]}}\"",
        path_str(&s.granchain),
        path_str(&s.plan),
        path_str(&s.cache)
    );
    out
}
