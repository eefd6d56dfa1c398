//! The I/O edge of `granchain figures` and `granchain report`: collects the
//! runs the selected stages need, runs or loads them (rayon, cached), builds
//! each stage, renders its plot, and writes tables, images, metadata, the
//! claims ledger and the report. Physics and analysis are left to the stages.

use std::collections::HashSet;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::cost;
use crate::figures::{self, FigureError, Mode, RunSet};
use crate::ledger::{self, Claim, FigureMeta, Ledger};
use crate::plot::{self, PlotError};
use crate::report::{self, ReportError, ReportInput};
use crate::sim::{self, RunSpec, SimError, Trace};
use crate::store::{self, Cache, Lookup, StoreError};

#[derive(Debug, Error)]
pub enum PipelineError {
    #[error(transparent)]
    Figure(#[from] FigureError),
    #[error("run n = {n}, gamma = {gamma}, dt = {dt}: {source}")]
    Sim {
        n: f64,
        gamma: f64,
        dt: f64,
        source: SimError,
    },
    #[error(transparent)]
    Store(#[from] StoreError),
    #[error("plot {id}: {source}")]
    Plot { id: String, source: PlotError },
    #[error(transparent)]
    Report(#[from] ReportError),
}

/// The figures of the paper, in order: the report flags any that is missing.
pub const PAPER_FIGURES: [&str; 10] = [
    "fig01", "fig02", "fig03", "fig04", "fig05", "fig06", "fig07", "fig08", "fig09", "fig10",
];

/// The stages that reproduce the paper: its figures and the theory stage. Every
/// other registered stage is an extension, with a budget of its own
/// (`bench-figures` times the paper's stages apart from the whole set).
pub const PAPER_STAGES: [&str; 11] = [
    "fig01", "fig02", "fig03", "fig04", "fig05", "fig06", "fig07", "fig08", "fig09", "fig10",
    "theory",
];

/// Whether stage `id` is one of the paper's (else an extension).
pub fn is_paper_stage(id: &str) -> bool {
    PAPER_STAGES.contains(&id)
}

/// The ids of the registered paper stages, in registry order.
pub fn paper_stage_ids() -> Vec<String> {
    figures::registry()
        .iter()
        .map(|s| s.id())
        .filter(|id| is_paper_stage(id))
        .map(String::from)
        .collect()
}

/// The environment variable that moves the run cache (`--cache` wins over it).
pub const CACHE_ENV: &str = "GRANCHAIN_CACHE";

/// Where and how to run.
#[derive(Debug, Clone)]
pub struct Options {
    /// Output root: `data/`, `figures/` and `report/` go below it.
    pub root: PathBuf,
    /// Stage ids to run (all when empty).
    pub only: Vec<String>,
    /// Full reproduction, quick (CI) or tiny (plumbing tests).
    pub mode: Mode,
    /// The command line, recorded in provenance.
    pub command: String,
    /// The run cache folder; `None`: `data/cache` under `root`.
    pub cache: Option<PathBuf>,
    /// Keep the cache files of other simulator sources; by default those a
    /// day old are removed ([`Cache::remove_stale`]).
    pub keep_stale_cache: bool,
}

impl Options {
    /// The run cache folder these options use.
    pub fn cache_dir(&self) -> PathBuf {
        self.cache
            .clone()
            .unwrap_or_else(|| data_dir(&self.root).join("cache"))
    }
}

/// What happened to one run.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RunRecord {
    pub n: f64,
    pub gamma: f64,
    pub dt: f64,
    pub t_end: f64,
    pub granules: usize,
    pub particle_steps: u64,
    pub cached: bool,
    /// From start to finish: the look-up, then the simulation and the saving.
    pub wall_seconds: f64,
    /// The simulation alone (0 when cached).
    #[serde(default)]
    pub sim_seconds: f64,
    /// The estimate the schedule ordered it by (`cost::particle_steps`).
    #[serde(default)]
    pub estimated_particle_steps: f64,
    /// When it started, in seconds after the runs began.
    #[serde(default)]
    pub start_seconds: f64,
}

/// Throughput and timing of one `figures` invocation (`data/runs.json`).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RunSummary {
    pub runs: Vec<RunRecord>,
    pub runs_wall_seconds: f64,
    pub particle_steps_simulated: u64,
    pub stage_walls: Vec<(String, f64)>,
    pub total_wall_seconds: f64,
    /// Runs side by side (the thread pool's size).
    #[serde(default)]
    pub threads: usize,
}

/// How close a schedule came to its lower bound: no schedule of these runs on
/// `threads` threads ends before the longest run, nor before the total run time
/// divided by the threads.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScheduleBound {
    /// Wall time from the first run's start to the last run's end.
    pub makespan: f64,
    /// The longest run, and its index in `RunSummary::runs`.
    pub critical: f64,
    pub critical_run: usize,
    /// The sum of the runs' wall times.
    pub total: f64,
    pub threads: usize,
    /// max(critical, total / threads).
    pub bound: f64,
}

impl RunSummary {
    /// The schedule of the runs against its lower bound (`None` without runs).
    pub fn schedule(&self) -> Option<ScheduleBound> {
        let (critical_run, longest) = self
            .runs
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.wall_seconds.total_cmp(&b.1.wall_seconds))?;
        let total: f64 = self.runs.iter().map(|r| r.wall_seconds).sum();
        let threads = self.threads.max(1);
        let critical = longest.wall_seconds;
        Some(ScheduleBound {
            makespan: self.runs_wall_seconds,
            critical,
            critical_run,
            total,
            threads,
            bound: critical.max(total / threads as f64),
        })
    }
}

/// Events for a progress display.
pub enum Progress<'a> {
    Planned {
        runs: usize,
    },
    RunDone {
        spec: &'a RunSpec,
        cached: bool,
    },
    /// Cache files of another simulator source, removed before the runs.
    CacheSwept {
        dir: &'a Path,
        swept: store::Swept,
    },
    /// A cache file that is not a complete run of its spec; the run is simulated again.
    CacheRejected {
        path: &'a Path,
        reason: &'a str,
    },
    StageDone {
        id: &'a str,
    },
}

fn data_dir(root: &Path) -> PathBuf {
    root.join("data")
}

/// Run `work` on every item with one worker per thread of the current rayon
/// pool, handing the items out strictly in the order given (a shared index),
/// so that the first items start first: with the items sorted longest first
/// this is the LPT schedule, whose makespan is within 4/3 of the best one and
/// approaches max(longest item, total / threads). (`par_iter` would split the
/// list in halves, so the second-longest item could start last.) Results come
/// back in the items' order; after an error no further item is started, and
/// the error of the first failing item is returned.
pub fn run_in_order<T, R, E>(
    items: &[T],
    work: impl Fn(&T) -> Result<R, E> + Sync,
) -> Result<Vec<R>, E>
where
    T: Sync,
    R: Send,
    E: Send,
{
    let next = AtomicUsize::new(0);
    let failed = AtomicBool::new(false);
    let slots: Vec<Mutex<Option<Result<R, E>>>> = items.iter().map(|_| Mutex::new(None)).collect();
    let workers = rayon::current_num_threads().clamp(1, items.len().max(1));
    rayon::scope(|s| {
        for _ in 0..workers {
            s.spawn(|_| loop {
                if failed.load(Ordering::Relaxed) {
                    break;
                }
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some(item) = items.get(i) else { break };
                let r = work(item);
                if r.is_err() {
                    failed.store(true, Ordering::Relaxed);
                }
                *slots[i].lock().expect("a worker panicked") = Some(r);
            });
        }
    });
    let mut out = Vec::with_capacity(items.len());
    for slot in slots {
        match slot.into_inner().expect("a worker panicked") {
            Some(Ok(r)) => out.push(r),
            Some(Err(e)) => return Err(e),
            // Not started because an earlier item failed: that error comes first.
            None => continue,
        }
    }
    Ok(out)
}

/// The runs `figures` with these options needs, longest first (see
/// [`collect_runs`]): what a cluster plan lists.
pub fn planned_runs(opts: &Options) -> Result<Vec<RunSpec>, PipelineError> {
    let stages = figures::select(&opts.only)?;
    collect_runs(&stages, opts.mode, &Cache::new(opts.cache_dir()))
}

/// Every run the stages need, once, validated, longest first (estimated
/// particle-steps; ties keep the stages' order).
pub fn collect_runs(
    stages: &[&dyn figures::Stage],
    mode: Mode,
    cache: &Cache,
) -> Result<Vec<RunSpec>, PipelineError> {
    let mut seen = HashSet::new();
    let mut specs: Vec<(f64, RunSpec)> = Vec::new();
    for st in stages {
        for s in st.runs(mode) {
            s.validate().map_err(|source| PipelineError::Sim {
                n: s.n,
                gamma: s.gamma,
                dt: s.dt,
                source,
            })?;
            if seen.insert(cache.key(&s)) {
                specs.push((cost::particle_steps(&s), s));
            }
        }
    }
    specs.sort_by(|a, b| b.0.total_cmp(&a.0));
    Ok(specs.into_iter().map(|(_, s)| s).collect())
}

/// Load `spec` from the cache, or simulate it and save it there.
/// Returns the trace and the seconds spent simulating (`None`: it was cached).
pub fn obtain_run(
    spec: &RunSpec,
    cache: &Cache,
    progress: &(dyn Fn(Progress) + Sync),
) -> Result<(Trace, Option<f64>), PipelineError> {
    match cache.lookup(spec) {
        Lookup::Hit(t) => return Ok((t, None)),
        Lookup::Missing => {}
        Lookup::Rejected { path, reason } => progress(Progress::CacheRejected {
            path: &path,
            reason: &reason,
        }),
    }
    let start = Instant::now();
    let t = sim::simulate(spec).map_err(|source| PipelineError::Sim {
        n: spec.n,
        gamma: spec.gamma,
        dt: spec.dt,
        source,
    })?;
    let sim_seconds = start.elapsed().as_secs_f64();
    cache.save(&t)?;
    Ok((t, Some(sim_seconds)))
}

/// Run or load every spec, longest first, one worker per thread; the result
/// order follows `specs`.
fn obtain_runs(
    specs: &[RunSpec],
    cache: &Cache,
    progress: &(dyn Fn(Progress) + Sync),
) -> Result<Vec<(Arc<Trace>, RunRecord)>, PipelineError> {
    let t0 = Instant::now();
    run_in_order(specs, |spec| {
        let start = Instant::now();
        let start_seconds = start.duration_since(t0).as_secs_f64();
        let (trace, sim_seconds) = obtain_run(spec, cache, progress)?;
        let cached = sim_seconds.is_none();
        progress(Progress::RunDone { spec, cached });
        let rec = RunRecord {
            n: spec.n,
            gamma: spec.gamma,
            dt: spec.dt,
            t_end: spec.t_end,
            granules: spec.granules(),
            particle_steps: trace.stats.particle_steps,
            cached,
            wall_seconds: start.elapsed().as_secs_f64(),
            sim_seconds: sim_seconds.unwrap_or(0.0),
            estimated_particle_steps: cost::particle_steps(spec),
            start_seconds,
        };
        Ok((Arc::new(trace), rec))
    })
}

/// Build one stage and write its table, figure and metadata; its claims and
/// its wall time come back.
fn write_stage(
    st: &dyn figures::Stage,
    set: &RunSet,
    mode: Mode,
    opts: &Options,
    prov: &ledger::Provenance,
) -> Result<(Vec<Claim>, f64), PipelineError> {
    let start = Instant::now();
    let out = st.build(set, mode)?;
    let id = st.id();
    let params = figures::recorded_params(st, mode);
    let header = store::provenance_header(prov, &params.to_string());
    store::write_csv(&opts.root.join(ledger::data_path(id)), &out.table, &header)?;
    if let Some(mut fig) = out.figure {
        fig.footer = Some(format!(
            "granchain {} ({}{}) {}{}",
            prov.version,
            &prov.git_commit[..prov.git_commit.len().min(10)],
            if prov.git_dirty { ", dirty" } else { "" },
            prov.date,
            if mode.is_reduced() {
                format!(", {} mode", mode.name())
            } else {
                String::new()
            }
        ));
        let png = plot::render_png(&fig).map_err(|source| PipelineError::Plot {
            id: id.into(),
            source,
        })?;
        let svg = plot::render_svg(&fig).map_err(|source| PipelineError::Plot {
            id: id.into(),
            source,
        })?;
        let [png_path, svg_path] = ledger::image_paths(id);
        store::write_atomic(&opts.root.join(png_path), &png)?;
        store::write_atomic(&opts.root.join(svg_path), svg.as_bytes())?;
    }
    let mut meta: FigureMeta = out.meta;
    meta.params = params;
    meta.wall_seconds = start.elapsed().as_secs_f64();
    store::write_json(&data_dir(&opts.root).join(format!("{id}.meta.json")), &meta)?;
    Ok((out.claims, meta.wall_seconds))
}

/// Run the selected stages and write their files and the ledger.
pub fn run_figures(
    opts: &Options,
    progress: &(dyn Fn(Progress) + Sync),
) -> Result<RunSummary, PipelineError> {
    let t0 = Instant::now();
    let stages = figures::select(&opts.only)?;
    let mode = opts.mode;
    let data = data_dir(&opts.root);
    let cache = Cache::new(opts.cache_dir());
    // A killed run leaves its temporary file (never the real one): sweep those
    // of processes that are gone, and the cache files no key of this
    // simulator can name.
    store::remove_temporaries(&data);
    store::remove_temporaries(&cache.dir);
    if !opts.keep_stale_cache {
        let swept = cache.remove_stale();
        if swept.files > 0 {
            progress(Progress::CacheSwept {
                dir: &cache.dir,
                swept,
            });
        }
    }
    let mut prov = store::provenance(&opts.command, mode.is_reduced());
    prov.mode_notes = figures::mode_notes(mode);

    let specs = collect_runs(&stages, mode, &cache)?;
    progress(Progress::Planned { runs: specs.len() });
    let t_runs = Instant::now();
    let results = obtain_runs(&specs, &cache, progress)?;
    let runs_wall = t_runs.elapsed().as_secs_f64();
    let mut set = RunSet::default();
    let mut records = Vec::new();
    for (tr, rec) in results {
        set.insert(tr);
        records.push(rec);
    }

    // The stages are independent given the runs: side by side, in registry
    // order; each result is its own, so the ledger does not depend on which
    // thread built what.
    let built = run_in_order(&stages, |st| {
        let out = write_stage(*st, &set, mode, opts, &prov)?;
        progress(Progress::StageDone { id: st.id() });
        Ok::<_, PipelineError>(out)
    })?;
    let mut new_claims: Vec<Claim> = Vec::new();
    let mut walls = vec![("runs".to_string(), runs_wall)];
    for (st, (claims, wall)) in stages.iter().zip(built) {
        walls.push((st.id().to_string(), wall));
        new_claims.extend(claims);
    }

    // Merge with the ledger already on disk: claims of stages not run this
    // time are kept, provided the ledger is of the same mode.
    let path = data.join("claims.json");
    let mut claims: Vec<Claim> = match store::read_json::<Ledger>(&path) {
        Ok(old) if old.provenance.quick == mode.is_reduced() => {
            let fresh: HashSet<&str> = new_claims.iter().map(|c| c.id.as_str()).collect();
            let run_figs: HashSet<&str> = stages.iter().map(|s| s.id()).collect();
            old.claims
                .into_iter()
                .filter(|c| !fresh.contains(c.id.as_str()) && !run_figs.contains(c.figure.as_str()))
                .collect()
        }
        _ => Vec::new(),
    };
    claims.extend(new_claims);
    let order = |c: &Claim| {
        figures::registry()
            .iter()
            .position(|s| s.id() == c.figure)
            .unwrap_or(usize::MAX)
    };
    claims.sort_by_key(order);
    store::write_json(
        &path,
        &Ledger {
            provenance: prov,
            claims,
        },
    )?;

    let summary = RunSummary {
        particle_steps_simulated: records
            .iter()
            .filter(|r| !r.cached)
            .map(|r| r.particle_steps)
            .sum(),
        runs: records,
        runs_wall_seconds: runs_wall,
        stage_walls: walls,
        total_wall_seconds: t0.elapsed().as_secs_f64(),
        threads: rayon::current_num_threads(),
    };
    store::write_json(&data.join("runs.json"), &summary)?;
    Ok(summary)
}

/// Write `report/index.html` from the ledger and the figure metadata on disk.
pub fn write_report(root: &Path) -> Result<PathBuf, PipelineError> {
    let data = data_dir(root);
    let ledger: Ledger = store::read_json(&data.join("claims.json"))?;
    let mut metas = Vec::new();
    for st in figures::registry() {
        let p = data.join(format!("{}.meta.json", st.id()));
        if p.exists() {
            metas.push(store::read_json::<FigureMeta>(&p)?);
        }
    }
    let walls = store::read_json::<RunSummary>(&data.join("runs.json"))
        .map(|s| s.stage_walls)
        .unwrap_or_default();
    let quick = ledger.provenance.quick;
    let mut expected: Vec<String> = PAPER_FIGURES.iter().map(|s| s.to_string()).collect();
    for st in figures::registry() {
        if !expected.iter().any(|e| e == st.id()) {
            expected.push(st.id().to_string());
        }
    }
    let cross = crate::crosscheck::load_record(root);
    let html = report::render_with_crosscheck(
        &ReportInput {
            ledger: &ledger,
            figures: metas,
            expected_figures: expected,
            stage_walls: walls,
            quick,
        },
        &cross,
    )?;
    let out = root.join("report/index.html");
    store::write_atomic(&out, html.as_bytes())?;
    Ok(out)
}
