//! The `granchain` command line: parses arguments, validates them, and calls the
//! library (simulate, figure stages, report, ledger). All physics, analysis and
//! file formats live in the library; this file only wires them to the shell.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{bail, Context, Result};
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};

use granchain::figures::Mode;
use granchain::ledger::{FigureMeta, Ledger, Verdict};
use granchain::pipeline::{self, Options, Progress};
use granchain::sim::{self, RunSpec};
use granchain::store;

#[derive(Parser)]
#[command(
    name = "granchain",
    version,
    about = "Pulse dynamics in a chain of granules with friction: simulator and reproduction"
)]
struct Cli {
    #[command(subcommand)]
    command: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Simulate one chain and write what it records as Parquet: the time
    /// series, and the snapshots, events and peaks its spec asks for.
    #[command(after_help = SIMULATE_EXAMPLES)]
    Simulate(SimulateArgs),
    /// Run figure stages: simulations, analysis, plots, ledger entries.
    #[command(
        after_help = "Example:\n  granchain figures\n  granchain figures --only fig01,fig04\n  granchain figures --quick --out target/quick\n  granchain figures --cache /scratch/granchain-cache"
    )]
    Figures {
        /// Comma-separated stage ids (fig01, ...); all when absent.
        #[arg(long, value_delimiter = ',')]
        only: Vec<String>,
        /// Quick mode (CI): shorter runs at the same time steps; the ledger's
        /// provenance lists what it changes (mode_notes).
        #[arg(long)]
        quick: bool,
        /// Output root for data/, figures/ and report/.
        #[arg(long, default_value = ".")]
        out: PathBuf,
        /// Tiny mode: runs that only exercise the plumbing (tests); wins over --quick.
        #[arg(long, hide = true)]
        tiny: bool,
        /// The run cache folder, shared by any number of processes (default:
        /// data/cache under --out; the GRANCHAIN_CACHE variable sets it too).
        #[arg(long, value_name = "DIR")]
        cache: Option<PathBuf>,
        /// Keep the cache files of other versions of the simulator; by
        /// default those last written a day ago or more are removed, since
        /// no key of this version can name them.
        #[arg(long)]
        keep_stale_cache: bool,
    },
    /// Write report/index.html from data/claims.json and the figure metadata.
    #[command(after_help = "Example:\n  granchain report\n  granchain report --out target/quick")]
    Report {
        #[arg(long, default_value = ".")]
        out: PathBuf,
    },
    /// The CI gate: compare the ledger and the figure residuals with the expected
    /// values and check every file the report links, or update the expected values.
    #[command(
        after_help = "Example:\n  granchain check --out target/quick --expected tests/expected/quick.json\n  granchain check --out target/quick --expected tests/expected/quick.json --update --why \"new ejection reading\""
    )]
    Check(CheckArgs),
    /// Time the reproduction from a fresh cache, then warm: runs against the bare
    /// kernel, the schedule against its bound, wall times, cache size.
    #[command(
        after_help = "Example:\n  granchain bench-figures\n  granchain bench-figures --quick\n  granchain bench-figures --cache /scratch"
    )]
    BenchFigures {
        #[arg(long)]
        quick: bool,
        /// Put the fresh caches in a new folder inside DIR (removed afterwards)
        /// instead of the system's temporary folder; GRANCHAIN_CACHE sets it too.
        #[arg(long, value_name = "DIR")]
        cache: Option<PathBuf>,
    },
    /// Run the same chains in LAMMPS and granchain and compare them (installs
    /// Debian's lammps package if `lmp` is missing).
    #[command(
        after_help = "Example:\n  granchain crosscheck\n  granchain crosscheck --short --out target/crosscheck"
    )]
    Crosscheck {
        /// The test suite's short version (t_end = 200 instead of 1000).
        #[arg(long)]
        short: bool,
        /// Output root for data/crosscheck.json and figures/crosscheck.*.
        #[arg(long, default_value = ".")]
        out: PathBuf,
    },
    /// Write the runs the selected stages need as a plan (JSON lines, longest
    /// first) for `granchain run` or `granchain slurm`.
    #[command(
        after_help = "Example:\n  granchain plan --out sweep.jsonl --cache /scratch/granchain-cache\n  granchain plan --only fig05 --quick --out quick.jsonl"
    )]
    Plan(cli_cluster::PlanArgs),
    /// Run plan entries into the cache (one after the other; cached ones are skipped).
    #[command(
        after_help = "Example:\n  granchain run --plan sweep.jsonl --index 0\n  granchain run --plan sweep.jsonl --index 3-7,12"
    )]
    Run(cli_cluster::RunArgs),
    /// Write a plan's Slurm array job (PLAN.sbatch) for the entries not yet
    /// cached; submit it, wait, and report what is missing or failed.
    #[command(
        after_help = "Example:\n  granchain slurm --plan sweep.jsonl\n  granchain slurm --plan sweep.jsonl --partition short --max-parallel 50 --submit --wait"
    )]
    Slurm(cli_cluster::SlurmArgs),
    /// Print the claims ledger as a table.
    #[command(after_help = "Example:\n  granchain claims\n  granchain claims --out target/quick")]
    Claims {
        #[arg(long, default_value = ".")]
        out: PathBuf,
    },
}

#[derive(clap::Args)]
struct CheckArgs {
    /// Output root of the run (data/, figures/).
    #[arg(long, default_value = ".")]
    out: PathBuf,
    /// The expected values (tests/expected/quick.json).
    #[arg(long)]
    expected: PathBuf,
    /// Repository root: the stage sources the report links are looked up there.
    #[arg(long, default_value = ".")]
    repo: PathBuf,
    /// Write the run's claims and residuals as the new expected values.
    #[arg(long, requires = "why")]
    update: bool,
    /// Why the expected values change (recorded in the file's history).
    #[arg(long)]
    why: Option<String>,
}

const SIMULATE_EXAMPLES: &str = "Example:
  granchain simulate --n 2.5 --gamma 0.01 --t-end 500 --out run.parquet
  granchain simulate --spec run.toml --out run.parquet

  A forward radius taper (R_k = 0.995^(k-1), lighter granules ahead; its length must be given):
  granchain simulate --n 2.5 --t-end 100 --granules 250 --masses radius-taper --direction forward --q 0.005 --out taper.parquet

  Random masses in [0.7, 1.3] and random friction gamma_k = 0.01 (1 + 0.5 xi_k), seeded:
  granchain simulate --n 2.5 --gamma 0.01 --t-end 300 --masses random --mass-sigma 0.3 --friction random --friction-sigma 0.5 --seed 42 --out random.parquet

  With snapshots, events and peaks (run.snapshots.parquet, run.events.parquet, run.peaks.parquet):
  granchain simulate --n 2 --t-end 100 --snapshot-times 50,100 --record-events --record-minima --record-peaks --out run.parquet

  The same chains in TOML (--spec), under [chain]:
    n = 2.5
    t_end = 100.0
    n_granules = 250
    [chain]
    masses = { profile = \"radius-taper\", direction = \"forward\", q = 0.005 }
  or
    [chain]
    masses = { profile = \"random\", sigma = 0.3 }
    friction = { profile = \"random\", sigma = 0.5 }
    seed = 42";

/// The chain's mass profile on the command line.
#[derive(Clone, Copy, PartialEq, clap::ValueEnum)]
enum MassesArg {
    Uniform,
    MassTaper,
    RadiusTaper,
    Random,
}

/// The friction profile on the command line.
#[derive(Clone, Copy, PartialEq, clap::ValueEnum)]
enum FrictionArg {
    Uniform,
    Random,
}

/// A taper's direction on the command line.
#[derive(Clone, Copy, PartialEq, clap::ValueEnum)]
enum DirectionArg {
    Forward,
    Backward,
}

/// The chain's make-up on the command line (`[chain]` in TOML).
#[derive(clap::Args)]
struct ChainArgs {
    /// Masses: uniform (the paper's chain), mass-taper (m_k = r^(k-1)),
    /// radius-taper (R_k = r^(k-1), m_k = R_k^3, Hertz prefactors), random
    /// (uniform in [1-sigma, 1+sigma], the struck granule 1).
    #[arg(long, value_enum, default_value = "uniform", conflicts_with = "spec")]
    masses: MassesArg,
    /// A taper's direction: forward (r = 1 - q, lighter ahead) or backward
    /// (r = 1 + q).
    #[arg(long, value_enum, conflicts_with = "spec")]
    direction: Option<DirectionArg>,
    /// A taper's q (chain.masses.q): 0 <= q, and q < 1 forward.
    #[arg(long, conflicts_with = "spec")]
    q: Option<f64>,
    /// Random masses' sigma (chain.masses.sigma): 0 <= sigma < 1.
    #[arg(long, conflicts_with = "spec")]
    mass_sigma: Option<f64>,
    /// Friction: uniform (gamma_k = gamma) or random (gamma_k = gamma (1 +
    /// sigma xi_k), xi_k uniform in [-1, 1]).
    #[arg(long, value_enum, default_value = "uniform", conflicts_with = "spec")]
    friction: FrictionArg,
    /// Random friction's sigma (chain.friction.sigma): 0 <= sigma <= 1, so
    /// that no gamma_k is negative.
    #[arg(long, conflicts_with = "spec")]
    friction_sigma: Option<f64>,
    /// The seed of random masses or friction (chain.seed).
    #[arg(long, conflicts_with = "spec")]
    seed: Option<u64>,
}

#[derive(clap::Args)]
struct SimulateArgs {
    /// Exponent of the contact potential d^n/n (n >= 2).
    #[arg(long, conflicts_with = "spec")]
    n: Option<f64>,
    /// Friction coefficient (>= 0).
    #[arg(long, default_value_t = 0.0, conflicts_with = "spec")]
    gamma: f64,
    /// End time (> 0).
    #[arg(long, conflicts_with = "spec")]
    t_end: Option<f64>,
    /// Time step.
    #[arg(long, default_value_t = 0.01, conflicts_with = "spec")]
    dt: f64,
    /// Chain length (default: long enough for t_end).
    #[arg(long, conflicts_with = "spec")]
    granules: Option<usize>,
    /// The struck granule, from 1.
    #[arg(long, default_value_t = 1, conflicts_with = "spec")]
    struck: usize,
    /// Time between samples.
    #[arg(long, default_value_t = 1.0, conflicts_with = "spec")]
    sample_interval: f64,
    /// Times of full snapshots (x and v of every granule), comma-separated.
    #[arg(long, value_delimiter = ',', conflicts_with = "spec")]
    snapshot_times: Vec<f64>,
    /// Record contact openings (the events table).
    #[arg(long, conflicts_with = "spec")]
    record_events: bool,
    /// With --record-events, keep only the first N openings of each contact
    /// (default: every opening, reopenings included).
    #[arg(
        long,
        value_name = "N",
        requires = "record_events",
        conflicts_with = "spec"
    )]
    openings_per_contact: Option<u32>,
    /// With --record-events, also each granule's first velocity minimum.
    #[arg(long, requires = "record_events", conflicts_with = "spec")]
    record_minima: bool,
    /// Record each granule's first velocity peak and its time (the peaks table).
    #[arg(long, conflicts_with = "spec")]
    record_peaks: bool,
    #[command(flatten)]
    chain: ChainArgs,
    /// A TOML run specification (keys as in RunSpec: n, gamma, dt, t_end, ...,
    /// and the chain's make-up under [chain]).
    #[arg(long)]
    spec: Option<PathBuf>,
    /// Output Parquet file.
    #[arg(long)]
    out: PathBuf,
}

pub(crate) fn command_line() -> String {
    std::env::args().collect::<Vec<_>>().join(" ")
}

fn load_spec(args: &SimulateArgs) -> Result<RunSpec> {
    if let Some(path) = &args.spec {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read run spec {}", path.display()))?;
        return toml::from_str::<RunSpec>(&text).map_err(|e| {
            let msg = e.message().replace('\n', " ");
            anyhow::anyhow!("invalid run spec {}: {}", path.display(), msg.trim())
        });
    }
    let Some(n) = args.n else {
        bail!("missing --n: the exponent n >= 2 is required (or give --spec FILE)")
    };
    let Some(t_end) = args.t_end else {
        bail!("missing --t-end: the end time > 0 is required (or give --spec FILE)")
    };
    let mut s = RunSpec::new(n, args.gamma, t_end);
    s.dt = args.dt;
    s.n_granules = args.granules;
    s.struck = args.struck;
    s.sample_interval = args.sample_interval;
    s.snapshot_times = args.snapshot_times.clone();
    s.record_events = args.record_events;
    s.openings_per_contact = args.openings_per_contact;
    s.record_minima = args.record_minima;
    s.record_peaks = args.record_peaks;
    s.chain = chain_makeup(&args.chain)?;
    Ok(s)
}

/// The make-up the chain options give; an option that the chosen profiles
/// do not take is an error.
fn chain_makeup(a: &ChainArgs) -> Result<sim::ChainMakeup> {
    use sim::{Direction, FrictionProfile, MassProfile};
    let taper = matches!(a.masses, MassesArg::MassTaper | MassesArg::RadiusTaper);
    if !taper && (a.q.is_some() || a.direction.is_some()) {
        bail!(
            "invalid --q/--direction: they set a taper, give --masses mass-taper or radius-taper"
        );
    }
    if a.masses != MassesArg::Random && a.mass_sigma.is_some() {
        bail!("invalid --mass-sigma: it sets random masses, give --masses random");
    }
    if a.friction != FrictionArg::Random && a.friction_sigma.is_some() {
        bail!("invalid --friction-sigma: it sets random friction, give --friction random");
    }
    let need = |v: Option<f64>, name: &str, what: &str| {
        v.ok_or_else(|| anyhow::anyhow!("missing {name}: {what}"))
    };
    let masses = match a.masses {
        MassesArg::Uniform => MassProfile::Uniform,
        MassesArg::MassTaper | MassesArg::RadiusTaper => {
            let direction = match a.direction {
                Some(DirectionArg::Forward) => Direction::Forward,
                Some(DirectionArg::Backward) => Direction::Backward,
                None => bail!("missing --direction: a taper runs forward (r = 1 - q, lighter granules ahead) or backward (r = 1 + q)"),
            };
            let q = need(
                a.q,
                "--q",
                "a taper needs q >= 0 (r = 1 - q forward, 1 + q backward)",
            )?;
            if a.masses == MassesArg::MassTaper {
                MassProfile::MassTaper { direction, q }
            } else {
                MassProfile::RadiusTaper { direction, q }
            }
        }
        MassesArg::Random => {
            let what = "random masses need 0 <= sigma < 1";
            MassProfile::Random {
                sigma: need(a.mass_sigma, "--mass-sigma", what)?,
            }
        }
    };
    let friction = match a.friction {
        FrictionArg::Uniform => FrictionProfile::Uniform,
        FrictionArg::Random => {
            let what = "random friction needs 0 <= sigma <= 1";
            FrictionProfile::Random {
                sigma: need(a.friction_sigma, "--friction-sigma", what)?,
            }
        }
    };
    Ok(sim::ChainMakeup {
        masses,
        friction,
        seed: a.seed,
    })
}

fn bar(len: u64, what: &str) -> ProgressBar {
    let pb = ProgressBar::new(len);
    pb.set_style(
        ProgressStyle::with_template("{spinner} {msg} [{bar:30}] {pos}/{len} ({elapsed})")
            .expect("template")
            .progress_chars("=> "),
    );
    pb.set_message(what.to_string());
    pb
}

/// The memory the system can give a new process without swapping
/// (MemAvailable in /proc/meminfo), if this system says.
fn memory_available() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

/// A run estimated at a minute or more says so, and how long, before it starts.
fn announce_duration(spec: &RunSpec) {
    let cost = granchain::cost::estimate(spec);
    let secs = cost.wall_seconds;
    if secs < 60.0 {
        return;
    }
    let (value, unit) = if secs >= 3600.0 {
        (secs / 3600.0, "hours")
    } else {
        (secs / 60.0, "minutes")
    };
    eprintln!(
        "note: this run is estimated at about {value:.1} {unit} on one core ({:.1e} particle-steps); Ctrl-C stops it",
        cost.particle_steps
    );
}

fn simulate(args: &SimulateArgs) -> Result<()> {
    let spec = load_spec(args)?;
    spec.validate()?;
    if args.out.extension().and_then(|e| e.to_str()) != Some("parquet") {
        bail!(
            "invalid --out {}: the output must be a .parquet file",
            args.out.display()
        );
    }
    store::check_writable(&args.out)?;
    // Before anything is allocated: a run the machine cannot hold is refused.
    if let Some(available) = memory_available() {
        spec.check_memory(available)?;
    }
    announce_duration(&spec);
    let pb = bar(spec.steps(), "simulating");
    let progress = |done: u64, _total: u64| pb.set_position(done);
    let trace = sim::simulate_with_progress(&spec, Some(&progress))?;
    pb.finish_and_clear();
    let prov = store::provenance(&command_line(), false);
    let files = store::write_run(&args.out, &trace, &prov)?;
    let names: Vec<String> = files.iter().map(|p| p.display().to_string()).collect();
    eprintln!(
        "wrote {} ({} samples, {} snapshots, {} events, {} peaks; {} granules, {} particle-steps)",
        names.join(", "),
        trace.samples.len(),
        trace.snapshots.len(),
        trace.openings.len() + trace.minima.len(),
        trace.peaks.len(),
        spec.granules(),
        trace.stats.particle_steps
    );
    Ok(())
}

/// The mode the `--quick` and `--tiny` flags ask for.
pub(crate) fn mode_of(quick: bool, tiny: bool) -> Mode {
    match (quick, tiny) {
        (_, true) => Mode::Tiny,
        (true, false) => Mode::Quick,
        (false, false) => Mode::Full,
    }
}

/// The cache folder chosen on the command line (`--cache`) or else by
/// `GRANCHAIN_CACHE` (empty counts as unset), checked to be a writable folder;
/// `None`: the default under the output root.
pub(crate) fn cache_choice(flag: Option<PathBuf>) -> Result<Option<PathBuf>> {
    let env = std::env::var_os(pipeline::CACHE_ENV).filter(|v| !v.is_empty());
    let (dir, name) = match (flag, env) {
        (Some(d), _) => (d, "--cache".to_string()),
        (None, Some(v)) => (PathBuf::from(v), pipeline::CACHE_ENV.to_string()),
        (None, None) => return Ok(None),
    };
    store::prepare_dir(&dir).with_context(|| {
        format!(
            "invalid {name} {}: the run cache must be a folder this process can write",
            dir.display()
        )
    })?;
    Ok(Some(dir))
}

/// What `figures` shows of the pipeline's progress on `pb`.
fn show_progress(pb: &ProgressBar, p: Progress) {
    match p {
        Progress::Planned { runs } => {
            pb.set_draw_target(indicatif::ProgressDrawTarget::stderr());
            pb.set_length(runs as u64);
            pb.set_style(
                ProgressStyle::with_template(
                    "{spinner} runs [{bar:30}] {pos}/{len} ({elapsed}) {msg}",
                )
                .expect("template")
                .progress_chars("=> "),
            );
        }
        Progress::RunDone { spec, cached } => {
            pb.inc(1);
            pb.set_message(format!(
                "n={} gamma={} dt={}{}",
                spec.n,
                spec.gamma,
                spec.dt,
                if cached { " (cached)" } else { "" }
            ));
        }
        Progress::StageDone { id } => pb.set_message(format!("stage {id} done")),
        // Before the runs are planned: the bar is not drawn yet.
        Progress::CacheSwept { dir, swept } => eprintln!("{}", swept_line(dir, swept)),
        Progress::CacheRejected { path, reason } => pb.println(format!(
            "warning: cache file {} is not a complete run ({reason}): simulating it again",
            path.display()
        )),
    }
}

/// What `figures` says of the cache files it removed.
fn swept_line(dir: &Path, swept: granchain::store::Swept) -> String {
    let files = match swept.files {
        1 => "1 file".to_string(),
        n => format!("{n} files"),
    };
    format!(
        "cache: removed {files} ({:.1} MB) that only other simulator versions read, \
         a day old or older, from {} (--keep-stale-cache keeps them)",
        swept.bytes as f64 / 1e6,
        dir.display()
    )
}

/// What `granchain figures` was asked for.
struct FiguresCmd {
    only: Vec<String>,
    mode: Mode,
    out: PathBuf,
    cache: Option<PathBuf>,
    keep_stale_cache: bool,
}

fn figures(cmd: FiguresCmd) -> Result<()> {
    granchain::figures::select(&cmd.only)?;
    std::fs::create_dir_all(&cmd.out)
        .with_context(|| format!("cannot create output folder {}", cmd.out.display()))?;
    let opts = Options {
        root: cmd.out,
        only: cmd.only,
        mode: cmd.mode,
        command: command_line(),
        cache: cache_choice(cmd.cache)?,
        keep_stale_cache: cmd.keep_stale_cache,
    };
    let pb = ProgressBar::hidden();
    let progress = |p: Progress| show_progress(&pb, p);
    let summary = pipeline::run_figures(&opts, &progress)?;
    pb.finish_and_clear();
    let simulated = summary.runs.iter().filter(|r| !r.cached).count();
    eprintln!(
        "figures: {} runs ({} simulated, {} cached), {:.3e} particle-steps, {:.1} s",
        summary.runs.len(),
        simulated,
        summary.runs.len() - simulated,
        summary.particle_steps_simulated as f64,
        summary.total_wall_seconds
    );
    Ok(())
}

fn fmt(v: Option<f64>) -> String {
    v.map(|x| format!("{x:.4}")).unwrap_or_else(|| "-".into())
}

fn claims(out: &Path) -> Result<()> {
    use std::io::Write;
    let path = out.join("data/claims.json");
    let ledger: Ledger =
        store::read_json(&path).with_context(|| "run `granchain figures` first".to_string())?;
    let mut w = std::io::stdout().lock();
    let mut print = || -> std::io::Result<()> {
        writeln!(
            w,
            "{:<38} {:>10} {:>10} {:>10}  {:<12} figure",
            "id", "paper", "value", "tolerance", "verdict"
        )?;
        for c in &ledger.claims {
            let verdict = match c.verdict {
                Verdict::Reproduces => "reproduces",
                Verdict::Differs => "differs",
                Verdict::NotTested => "not-tested",
            };
            let tol = c
                .tolerance
                .map(|x| format!("{x:.2e}"))
                .unwrap_or_else(|| "-".into());
            writeln!(
                w,
                "{:<38} {:>10} {:>10} {:>10}  {:<12} {}",
                c.id,
                fmt(c.paper),
                fmt(c.value),
                tol,
                verdict,
                c.figure
            )?;
        }
        Ok(())
    };
    match print() {
        // A closed pipe (`granchain claims | head`) is not an error.
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        r => r.context("cannot print the ledger"),
    }
}

/// The CI gate: the ledger's claims and the figures' residuals against the
/// expected values, and every file the report links against the disk; or,
/// with `--update`, the run's values written as the new expected ones.
fn check(args: CheckArgs) -> Result<()> {
    use granchain::gate;
    let ledger: Ledger = store::read_json(&args.out.join("data/claims.json"))
        .context("run `granchain figures` first")?;
    let figures = read_figure_metas(&args.out.join("data"))?;
    let run = gate::Measured {
        ledger: &ledger,
        figures: &figures,
    };
    let expected = &args.expected;
    if args.update {
        // The history is the point of the file: never drop it silently.
        let old: Option<gate::ExpectedLedger> = if expected.exists() {
            Some(store::read_json(expected).context("cannot keep its history")?)
        } else {
            None
        };
        let prov = store::provenance(&command_line(), ledger.provenance.quick);
        let upd = gate::Update {
            date: prov.date,
            commit: prov.git_commit,
            why: args.why.unwrap_or_default(),
        };
        let new = gate::expected_from(run, old.as_ref(), upd);
        store::write_json(expected, &new)?;
        let residuals: usize = new.residuals.values().map(|r| r.len()).sum();
        eprintln!(
            "wrote {} ({} claims, {} residuals)",
            expected.display(),
            new.claims.len(),
            residuals
        );
        return Ok(());
    }
    let exp: gate::ExpectedLedger = store::read_json(expected)?;
    let drifts = gate::drifts(run, &exp);
    for d in &drifts {
        eprintln!("drift: {d}");
    }
    let broken = missing_links(&figures, &args.out, &args.repo)?;
    for b in &broken {
        eprintln!("broken link: {b}");
    }
    if !drifts.is_empty() {
        bail!("{} values drifted from {} (if the change is intended: granchain check --update --why ...)", drifts.len(), expected.display());
    }
    if !broken.is_empty() {
        bail!("{} files the report links do not exist", broken.len());
    }
    let residuals: usize = exp.residuals.values().map(|r| r.len()).sum();
    println!(
        "check: {} claims and {} residuals match {}; every file the report links exists",
        exp.claims.len(),
        residuals,
        expected.display()
    );
    Ok(())
}

/// The metadata of every figure in `data` (`*.meta.json`), by file name.
fn read_figure_metas(data: &Path) -> Result<Vec<FigureMeta>> {
    let entries =
        std::fs::read_dir(data).with_context(|| format!("cannot list {}", data.display()))?;
    let mut paths: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.ends_with(".meta.json"))
        })
        .collect();
    paths.sort();
    paths
        .iter()
        .map(|p| store::read_json(p).map_err(Into::into))
        .collect()
}

/// The files the report links for `figures` that are not there: outputs under
/// `out`, stage sources under `repo`.
fn missing_links(figures: &[FigureMeta], out: &Path, repo: &Path) -> Result<Vec<String>> {
    let links = granchain::report::file_links(figures)?;
    Ok(links
        .iter()
        .filter(|l| !l.location(out, repo).is_file())
        .map(|l| {
            format!(
                "{}: its {} {:?} is not a file ({})",
                l.figure,
                l.what,
                l.path,
                l.location(out, repo).display()
            )
        })
        .collect())
}

fn crosscheck(short: bool, out: &Path) -> Result<()> {
    use granchain::crosscheck;
    let opts = crosscheck::Options {
        root: out.to_path_buf(),
        short,
        command: command_line(),
    };
    let log = |m: &str| eprintln!("{m}");
    let record = crosscheck::run(&opts, &log)?;
    for c in &record.checks {
        let mark = if c.pass { "ok  " } else { "FAIL" };
        eprintln!(
            "{mark} {:<40} {:>11.3e} <= {:>11.3e}",
            c.id, c.value, c.tolerance
        );
    }
    let failed = record.failed();
    eprintln!(
        "crosscheck ({} mode, {}): {} checks, {} failed, {:.1} s; wrote {} and {}",
        record.mode,
        record.lammps_version,
        record.checks.len(),
        failed.len(),
        record.wall_seconds,
        out.join(crosscheck::RECORD_PATH).display(),
        out.join(crosscheck::IMAGE_PATHS[0]).display()
    );
    if let Some(c) = failed.first() {
        bail!(
            "{} of {} cross-checks failed, first {}: {:.3e} > {:.3e} ({})",
            failed.len(),
            record.checks.len(),
            c.id,
            c.value,
            c.tolerance,
            c.contains
        );
    }
    Ok(())
}

/// A fresh, empty cache folder for one bench measurement.
fn fresh_dir(parent: &Path, name: &str) -> Result<PathBuf> {
    let dir = parent.join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
    Ok(dir)
}

fn dir_size(dir: &Path) -> (u64, usize) {
    std::fs::read_dir(dir)
        .map(|r| {
            r.flatten()
                .filter_map(|e| e.metadata().ok())
                .filter(|m| m.is_file())
                .fold((0, 0), |(b, n), m| (b + m.len(), n + 1))
        })
        .unwrap_or((0, 0))
}

fn run_label(r: &pipeline::RunRecord) -> String {
    label_of(r.n, r.gamma, r.dt, r.t_end)
}

/// How the bench lines name a run.
fn label_of(n: f64, gamma: f64, dt: f64, t_end: f64) -> String {
    format!("n={n} gamma={gamma} dt={dt} t_end={t_end}")
}

/// Each simulated run's wall time per particle-step against the bare kernel's
/// at the same n: the worst run overall, and the worst of the runs above 1e8
/// particle-steps (where the schedule's time goes).
fn print_kernel_ratios(cold: &pipeline::RunSummary) {
    let mut bare: Vec<(f64, f64)> = Vec::new();
    let mut bare_ns = |n: f64| {
        if let Some(&(_, ns)) = bare.iter().find(|(m, _)| *m == n) {
            return ns;
        }
        let ns = granchain::sim::bench::bare_kernel_ns(n);
        bare.push((n, ns));
        ns
    };
    let mut ratios: Vec<(f64, f64, &pipeline::RunRecord)> = cold
        .runs
        .iter()
        .filter(|r| !r.cached && r.particle_steps > 0)
        .map(|r| {
            let ns = r.sim_seconds * 1e9 / r.particle_steps as f64;
            let b = bare_ns(r.n);
            (ns / b, b, r)
        })
        .collect();
    ratios.sort_by(|a, b| b.0.total_cmp(&a.0));
    let line = |what: &str, x: Option<&(f64, f64, &pipeline::RunRecord)>| {
        match x {
        Some((ratio, b, r)) => println!(
            "{what}: ratio={ratio:.2} {} ({:.3} s for {:.3e} particle-steps = {:.3} ns each; bare kernel at n={}: {b:.3} ns)",
            run_label(r),
            r.sim_seconds,
            r.particle_steps as f64,
            r.sim_seconds * 1e9 / r.particle_steps as f64,
            r.n
        ),
        None => println!("{what}: no simulated runs"),
    }
    };
    line("worst run vs bare kernel", ratios.first());
    line(
        "worst run above 1e8 particle-steps vs bare kernel",
        ratios.iter().find(|x| x.2.particle_steps as f64 > 1e8),
    );
}

/// Runs above this many particle-steps get their recording overhead
/// measured: every paper run that takes more than a few hundredths of a
/// second (the line says what share of the particle-steps they hold).
const OVERHEAD_MIN_PARTICLE_STEPS: f64 = 1e8;
/// Runs above this many are listed one by one (the longest, which decide
/// the makespan); the rest enter the worst ratio and the total.
const OVERHEAD_LIST_PARTICLE_STEPS: f64 = 2e9;

/// How many times a run is timed, as run and bare, interleaved (the best of
/// each counts: on a shared machine the minimum is the run's own cost). The
/// short runs are timed more often, since the worst of many ratios is the
/// one noise inflates most.
fn overhead_repeats(particle_steps: f64) -> usize {
    if particle_steps >= OVERHEAD_LIST_PARTICLE_STEPS {
        2
    } else {
        5
    }
}

/// What recording costs: each run above [`OVERHEAD_MIN_PARTICLE_STEPS`]
/// timed alone on one thread as the stages run it, and integrated bare (no
/// events, no snapshots, one sample at the end), so that both see the same
/// chain states. Unlike the ratio to the bare kernel's standard problem, this
/// separates the recording from the cost of the state itself: behind a sphere
/// pulse with friction every contact stays closed and every block takes its
/// square roots, which the struck standard problem, mostly at rest, does not.
/// The total is the CPU time of all those runs as run against bare, one
/// thread each; the schedule spreads it over the threads.
///
/// Returns the runs integrated bare (the runs below that size timed once),
/// for the pipeline's floor.
fn print_recording_overhead(specs: &[granchain::sim::RunSpec]) -> Result<Bare> {
    let timed = |s: &granchain::sim::RunSpec| -> Result<(f64, u64)> {
        let t = std::time::Instant::now();
        let trace = granchain::sim::simulate(s)?;
        Ok((t.elapsed().as_secs_f64(), trace.stats.particle_steps))
    };
    let all_steps: f64 = specs.iter().map(granchain::cost::particle_steps).sum();
    let mut worst: Option<(f64, String)> = None;
    let (mut all_with, mut all_without, mut covered, mut count) = (0.0, 0.0, 0.0, 0);
    let mut bare_all = Bare::default();
    for spec in specs {
        let cost = granchain::cost::particle_steps(spec);
        let bare = bare_spec(spec);
        if cost < OVERHEAD_MIN_PARTICLE_STEPS {
            bare_all.add(timed(&bare)?.0);
            continue;
        }
        let AsRunAndBare {
            with,
            without,
            steps,
        } = time_as_run_and_bare((spec, &bare), overhead_repeats(cost), &timed)?;
        (all_with, all_without) = (all_with + with, all_without + without);
        bare_all.add(without);
        (covered, count) = (covered + cost, count + 1);
        let ratio = with / without;
        let label = label_of(spec.n, spec.gamma, spec.dt, spec.t_end);
        if cost >= OVERHEAD_LIST_PARTICLE_STEPS {
            println!(
                "recording overhead: ratio={ratio:.3} {label} ({with:.2} s as the stages run it, {without:.2} s bare; {:.3} ns per particle-step bare)",
                without * 1e9 / steps as f64
            );
        }
        if worst.as_ref().is_none_or(|w| ratio > w.0) {
            worst = Some((ratio, label));
        }
    }
    let Some((ratio, label)) = worst else {
        println!(
            "worst recording overhead: no run above {OVERHEAD_MIN_PARTICLE_STEPS:e} particle-steps"
        );
        return Ok(bare_all);
    };
    let share = 100.0 * covered / all_steps;
    println!(
        "worst recording overhead: ratio={ratio:.3} {label} (of the {count} runs above {OVERHEAD_MIN_PARTICLE_STEPS:e} particle-steps, {share:.2} % of the paper's)"
    );
    println!(
        "total recording overhead: ratio={:.3} ({all_with:.2} s as run, {all_without:.2} s bare: CPU time of those {count} runs, one thread each)",
        all_with / all_without
    );
    Ok(bare_all)
}

/// A run's best time as the stages run it (`with`) and integrated bare
/// (`without`), and its particle-steps.
struct AsRunAndBare {
    with: f64,
    without: f64,
    steps: u64,
}

/// `spec` and its bare form timed `repeats` times each, interleaved; the
/// best of each counts.
fn time_as_run_and_bare(
    (spec, bare): (&granchain::sim::RunSpec, &granchain::sim::RunSpec),
    repeats: usize,
    timed: &impl Fn(&granchain::sim::RunSpec) -> Result<(f64, u64)>,
) -> Result<AsRunAndBare> {
    let mut best = AsRunAndBare {
        with: f64::INFINITY,
        without: f64::INFINITY,
        steps: 0,
    };
    for _ in 0..repeats {
        let (w, n) = timed(spec)?;
        (best.with, best.steps) = (best.with.min(w), n);
        best.without = best.without.min(timed(bare)?.0);
    }
    Ok(best)
}

/// CPU seconds of runs integrated bare: how many, their total and the
/// longest.
#[derive(Default, Clone, Copy)]
struct Bare {
    runs: usize,
    total: f64,
    longest: f64,
}

impl Bare {
    fn add(&mut self, seconds: f64) {
        self.runs += 1;
        self.total += seconds;
        self.longest = self.longest.max(seconds);
    }
}

/// `spec` integrated bare: no events, no snapshots, one sample at the end.
fn bare_spec(spec: &granchain::sim::RunSpec) -> granchain::sim::RunSpec {
    let mut bare = spec.clone();
    bare.record_events = false;
    bare.record_minima = false;
    bare.record_peaks = false;
    bare.snapshot_times.clear();
    bare.sample_interval = bare.t_end;
    bare
}

/// What the paper's stages cold could take at best with this kernel: every
/// run integrated bare (nothing recorded) on the best schedule, at least
/// max(longest run, total / threads), plus what the cold run spent outside
/// its runs (planning, the stages' analysis and plots, their files).
fn print_floor(cold: &pipeline::RunSummary, bare: Bare) {
    let threads = cold.threads.max(1) as f64;
    let outside = (cold.total_wall_seconds - cold.runs_wall_seconds).max(0.0);
    let floor = bare.longest.max(bare.total / threads) + outside;
    println!(
        "paper stages floor, recording nothing: wall_s={floor:.2} (max(longest run {:.2} s, bare CPU of all {} runs {:.2} s / {} threads), plus the cold run's {outside:.2} s outside its runs); cold/floor={:.3}",
        bare.longest,
        bare.runs,
        bare.total,
        cold.threads,
        cold.total_wall_seconds / floor
    );
}

fn bench_figures(quick: bool, cache: Option<PathBuf>) -> Result<()> {
    let parent = match cache_choice(cache)? {
        Some(dir) => dir,
        None => std::env::temp_dir(),
    };
    let root = fresh_dir(&parent, &format!("granchain-bench-{}", std::process::id()))?;
    let result = bench_in(&root, quick);
    let _ = std::fs::remove_dir_all(&root);
    result
}

/// How many times `bench-figures` runs the paper's stages cold.
const COLD_REPEATS: usize = 2;

fn bench_in(root: &Path, quick: bool) -> Result<()> {
    let paper = pipeline::paper_stage_ids();
    let all: Vec<String> = granchain::figures::registry()
        .iter()
        .map(|s| s.id().to_string())
        .collect();
    let opts = |only: Vec<String>, out: &str, cache: PathBuf| Options {
        root: root.join(out),
        only,
        mode: mode_of(quick, false),
        command: command_line(),
        cache: Some(cache),
        keep_stale_cache: false,
    };
    // Cold: each time from a fresh cache, the best of COLD_REPEATS (the
    // minimum is the pipeline's own cost on a shared machine); the warm runs
    // below reuse the last one's cache.
    let mut colds = Vec::new();
    let mut paper_opts = opts(paper.clone(), "paper", fresh_dir(root, "cache-paper")?);
    for i in 0..COLD_REPEATS {
        if i > 0 {
            paper_opts.cache = Some(fresh_dir(root, &format!("cache-paper-{i}"))?);
        }
        colds.push(pipeline::run_figures(&paper_opts, &|_| {})?);
    }
    let cold_walls: Vec<String> = colds
        .iter()
        .map(|c| format!("{:.2}", c.total_wall_seconds))
        .collect();
    let cold = colds
        .into_iter()
        .min_by(|a, b| a.total_wall_seconds.total_cmp(&b.total_wall_seconds))
        .expect("at least one cold run");
    // Warm: every run cached, every figure redrawn; best of three on a shared
    // machine.
    let mut warm = f64::INFINITY;
    let mut hits = 0;
    for _ in 0..3 {
        let w = pipeline::run_figures(&paper_opts, &|_| {})?;
        warm = warm.min(w.total_wall_seconds);
        hits = w.runs.iter().filter(|r| r.cached).count();
    }
    let extensions = all.len() > paper.len();
    let (whole_wall, whole_cache) = if extensions {
        let whole_opts = opts(all.clone(), "all", fresh_dir(root, "cache-all")?);
        let t = std::time::Instant::now();
        pipeline::run_figures(&whole_opts, &|_| {})?;
        pipeline::write_report(&whole_opts.root)?;
        (t.elapsed().as_secs_f64(), whole_opts.cache_dir())
    } else {
        let t = std::time::Instant::now();
        pipeline::write_report(&paper_opts.root)?;
        (
            cold.total_wall_seconds + t.elapsed().as_secs_f64(),
            paper_opts.cache_dir(),
        )
    };

    print_kernel_ratios(&cold);
    let bare = print_recording_overhead(&pipeline::planned_runs(&paper_opts)?)?;
    if let Some(s) = cold.schedule() {
        println!(
            "makespan: {:.2} s, bound {:.2} s = max(critical run {:.2} s, total {:.2} s / {} threads); makespan/bound={:.3} (critical: {})",
            s.makespan,
            s.bound,
            s.critical,
            s.total,
            s.threads,
            s.makespan / s.bound,
            run_label(&cold.runs[s.critical_run])
        );
    }
    let steps = cold.particle_steps_simulated as f64;
    println!(
        "paper stages cold: wall_s={:.2} (best of {COLD_REPEATS}: {} s; runs={}, particle_steps={:.4e}, particle_steps_per_s={:.3e}, threads={})",
        cold.total_wall_seconds,
        cold_walls.join(", "),
        cold.runs.len(),
        steps,
        steps / cold.runs_wall_seconds,
        cold.threads
    );
    print_floor(&cold, bare);
    println!(
        "make figures cold (all {} stages, then the report): wall_s={:.2}{}",
        all.len(),
        whole_wall,
        if extensions {
            ""
        } else {
            " (no extension stages registered: the paper stages' cold run plus the report)"
        }
    );
    println!(
        "paper stages warm: wall_s={warm:.2} (best of 3; cache hits {hits} of {})",
        cold.runs.len()
    );
    let (bytes, files) = dir_size(&whole_cache);
    println!(
        "cache: size_mb={:.1} files={files} (every run of make figures)",
        bytes as f64 / 1e6
    );
    Ok(())
}

mod cli_cluster;

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) {
                let _ = e.print();
                return ExitCode::SUCCESS;
            }
            // One line naming the offending argument; `--help` has the rest.
            let text = e.to_string();
            let first = text
                .lines()
                .next()
                .unwrap_or("invalid arguments")
                .trim_start_matches("error: ");
            eprintln!("error: {first} (see --help)");
            return ExitCode::from(2);
        }
    };
    let result = match cli.command {
        Cmd::Simulate(args) => simulate(&args),
        Cmd::Figures {
            only,
            quick,
            out,
            tiny,
            cache,
            keep_stale_cache,
        } => figures(FiguresCmd {
            only,
            mode: mode_of(quick, tiny),
            out,
            cache,
            keep_stale_cache,
        }),
        Cmd::Report { out } => pipeline::write_report(&out)
            .map(|p| eprintln!("wrote {}", p.display()))
            .map_err(Into::into),
        Cmd::Claims { out } => claims(&out),
        Cmd::Check(args) => check(args),
        Cmd::BenchFigures { quick, cache } => bench_figures(quick, cache),
        Cmd::Crosscheck { short, out } => crosscheck(short, &out),
        Cmd::Plan(args) => cli_cluster::plan(args),
        Cmd::Run(args) => cli_cluster::run(args),
        Cmd::Slurm(args) => cli_cluster::slurm(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", format!("{e:#}").replace('\n', " "));
            ExitCode::FAILURE
        }
    }
}
