//! A plan: the runs some stages need, as JSON lines, so that another process
//! (a Slurm array task, another machine) can run any of them into a shared
//! cache. Line 1 is the header (where the plan came from, which simulator it
//! is keyed for, which cache it fills); every further line is one entry: its
//! index, cache key, full run spec and estimated cost, longest first. Pure:
//! text in, text out (the files are written through `store`).

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use super::ClusterError;
use crate::cost;
use crate::ledger::Provenance;
use crate::sim::RunSpec;
use crate::store::Cache;

/// Format tag of the header line; a file with another tag is not read.
pub const PLAN_FORMAT: &str = "granchain-plan/1";

/// Line 1 of a plan.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanHeader {
    /// [`PLAN_FORMAT`].
    pub format: String,
    /// Who wrote the plan: version, commit, date, command line.
    pub provenance: Provenance,
    /// The mode of the stages (full, quick, tiny).
    pub mode: String,
    /// The selected stage ids, in registry order.
    pub stages: Vec<String>,
    /// The simulator's source hash the keys are made with (`store::sim_source_hash`).
    pub sim_source_hash: String,
    /// The cache folder the entries are run into (absolute).
    pub cache: PathBuf,
    /// The number of entry lines that follow.
    pub entries: usize,
    /// Sums over the entries.
    pub particle_steps: f64,
    pub wall_seconds: f64,
    /// The kernel speeds the wall times are estimated from (ns per
    /// particle-step: hand-vectorised, portable) and the whole-run overhead.
    pub kernel_ns_vector: f64,
    pub kernel_ns_portable: f64,
    pub run_overhead: f64,
}

/// One run of a plan.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanEntry {
    /// Its position among the entries, from 0 (`granchain run --index`).
    pub index: usize,
    /// Its cache key (`store::Cache::key`): the file `run-<tag>-<key>.arrow`.
    pub key: String,
    pub spec: RunSpec,
    /// Estimates from `cost::estimate`.
    pub particle_steps: f64,
    pub memory_bytes: f64,
    pub wall_seconds: f64,
}

/// A whole plan.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    pub header: PlanHeader,
    pub entries: Vec<PlanEntry>,
}

/// What a plan is made for, besides its runs.
pub struct PlanMeta {
    pub provenance: Provenance,
    pub mode: String,
    pub stages: Vec<String>,
    pub cache: PathBuf,
}

impl Plan {
    /// A plan of `specs` (each once) keyed for `cache`'s simulator, longest
    /// estimated wall time first (ties keep the given order).
    pub fn new(specs: Vec<RunSpec>, cache: &Cache, meta: PlanMeta) -> Plan {
        let mut entries: Vec<PlanEntry> = specs
            .into_iter()
            .map(|spec| {
                let c = cost::estimate(&spec);
                PlanEntry {
                    index: 0,
                    key: cache.key(&spec),
                    spec,
                    particle_steps: c.particle_steps,
                    memory_bytes: c.memory_bytes,
                    wall_seconds: c.wall_seconds,
                }
            })
            .collect();
        entries.sort_by(|a, b| b.wall_seconds.total_cmp(&a.wall_seconds));
        for (i, e) in entries.iter_mut().enumerate() {
            e.index = i;
        }
        let header = PlanHeader {
            format: PLAN_FORMAT.into(),
            provenance: meta.provenance,
            mode: meta.mode,
            stages: meta.stages,
            sim_source_hash: cache.source_hash().to_string(),
            cache: meta.cache,
            entries: entries.len(),
            particle_steps: entries.iter().map(|e| e.particle_steps).sum(),
            wall_seconds: entries.iter().map(|e| e.wall_seconds).sum(),
            kernel_ns_vector: cost::KERNEL_NS_VECTOR,
            kernel_ns_portable: cost::KERNEL_NS_PORTABLE,
            run_overhead: cost::RUN_OVERHEAD,
        };
        Plan { header, entries }
    }

    /// The plan as JSON lines: the header, then one line per entry.
    pub fn to_jsonl(&self) -> String {
        let mut out = serde_json::to_string(&self.header).expect("plan header serialises");
        out.push('\n');
        for e in &self.entries {
            out.push_str(&serde_json::to_string(e).expect("plan entry serialises"));
            out.push('\n');
        }
        out
    }

    /// Read a plan written by [`Plan::to_jsonl`]; `path` names it in errors.
    /// The header's format, the entry count and the indices (0, 1, ... in
    /// order) are checked; blank lines are not allowed.
    pub fn parse(text: &str, path: &str) -> Result<Plan, ClusterError> {
        let bad = |line: usize, message: String| ClusterError::PlanLine {
            path: path.to_string(),
            line,
            message,
        };
        let mut lines = text.lines().enumerate();
        let Some((_, first)) = lines.next() else {
            return Err(bad(1, "the file is empty".into()));
        };
        let tag: serde_json::Value =
            serde_json::from_str(first).map_err(|e| bad(1, format!("not JSON: {e}")))?;
        let found = tag.get("format").and_then(|f| f.as_str()).unwrap_or("");
        if found != PLAN_FORMAT {
            return Err(ClusterError::NotAPlan {
                path: path.to_string(),
                found: found.to_string(),
            });
        }
        let header: PlanHeader =
            serde_json::from_value(tag).map_err(|e| bad(1, format!("invalid header: {e}")))?;
        let mut entries = Vec::with_capacity(header.entries);
        for (i, line) in lines {
            let entry: PlanEntry = serde_json::from_str(line)
                .map_err(|e| bad(i + 1, format!("invalid entry: {e}")))?;
            if entry.index != entries.len() {
                return Err(bad(
                    i + 1,
                    format!(
                        "entry index {} out of order: expected {}",
                        entry.index,
                        entries.len()
                    ),
                ));
            }
            entries.push(entry);
        }
        if entries.len() != header.entries {
            return Err(bad(
                entries.len() + 2,
                format!(
                    "the header announces {} entries but {} follow (the file is cut short?)",
                    header.entries,
                    entries.len()
                ),
            ));
        }
        Ok(Plan { header, entries })
    }

    /// Check that every entry's key is the one `cache` gives its spec: a plan
    /// made by another version of the simulator would fill keys no `figures`
    /// of this version reads.
    pub fn check_keys(&self, cache: &Cache, path: &str) -> Result<(), ClusterError> {
        for e in &self.entries {
            let key = cache.key(&e.spec);
            if key != e.key {
                return Err(ClusterError::StalePlan {
                    path: path.to_string(),
                    index: e.index,
                    plan_hash: self.header.sim_source_hash.clone(),
                    this_hash: cache.source_hash().to_string(),
                });
            }
        }
        Ok(())
    }
}

/// Parse an entry selection: `3`, `0-9`, `1,4,7-9` (indices from 0, ranges
/// inclusive), each below `len`; the result is in the order given, without
/// repeats.
pub fn parse_selection(text: &str, len: usize) -> Result<Vec<usize>, ClusterError> {
    let bad = |why: String| ClusterError::InvalidOption {
        name: "--index",
        value: text.to_string(),
        allowed: why,
    };
    let allowed = if len == 0 {
        "the plan has no entries".to_string()
    } else {
        format!("entries 0 to {} as I, A-B or a comma list", len - 1)
    };
    let number = |s: &str| -> Result<usize, ClusterError> {
        let i: usize = s.trim().parse().map_err(|_| bad(allowed.clone()))?;
        if i >= len {
            return Err(bad(allowed.clone()));
        }
        Ok(i)
    };
    let mut out: Vec<usize> = Vec::new();
    let mut seen = vec![false; len];
    for part in text.split(',') {
        let range = match part.split_once('-') {
            Some((a, b)) => {
                let (a, b) = (number(a)?, number(b)?);
                if a > b {
                    return Err(bad(format!("{allowed} (a range A-B needs A <= B)")));
                }
                a..=b
            }
            None => {
                let i = number(part)?;
                i..=i
            }
        };
        for i in range {
            if !std::mem::replace(&mut seen[i], true) {
                out.push(i);
            }
        }
    }
    Ok(out)
}
