//! The command line of `granchain plan`, `run` and `slurm`: arguments, their
//! checks, and what is printed; the work is in `granchain::cluster`.

use std::path::PathBuf;
use std::time::Duration;

use anyhow::{bail, Context, Result};

use granchain::cluster::{self, run, sbatch, slurm, Plan, PlanMeta, PlanPaths};
use granchain::pipeline::{self, Options};
use granchain::store::{self, Cache};

use crate::{cache_choice, command_line, mode_of};

#[derive(clap::Args)]
pub struct PlanArgs {
    /// Comma-separated stage ids (fig01, ...); all when absent.
    #[arg(long, value_delimiter = ',')]
    only: Vec<String>,
    /// Quick mode (as `figures --quick`).
    #[arg(long)]
    quick: bool,
    /// Tiny mode (tests).
    #[arg(long, hide = true)]
    tiny: bool,
    /// The plan file to write (.jsonl).
    #[arg(long)]
    out: PathBuf,
    /// The cache the entries are to be run into (default: data/cache here;
    /// GRANCHAIN_CACHE sets it too); on a cluster, a shared folder.
    #[arg(long, value_name = "DIR")]
    cache: Option<PathBuf>,
}

#[derive(clap::Args)]
pub struct RunArgs {
    /// A plan written by `granchain plan`.
    #[arg(long)]
    plan: PathBuf,
    /// The entries to run, from 0: I, A-B, or a comma list of both.
    #[arg(long)]
    index: String,
    /// Another cache than the plan's (GRANCHAIN_CACHE sets it too).
    #[arg(long, value_name = "DIR")]
    cache: Option<PathBuf>,
}

#[derive(clap::Args)]
pub struct SlurmArgs {
    /// A plan written by `granchain plan`; PLAN.sbatch is written beside it.
    #[arg(long)]
    plan: PathBuf,
    /// The Slurm partition (default: the cluster's default one).
    #[arg(long)]
    partition: Option<String>,
    /// At most this many array tasks at once (`--array=...%N`).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
    max_parallel: Option<u64>,
    /// Pack entries into tasks of about this many estimated seconds (a longer
    /// entry gets a task of its own).
    #[arg(long, default_value_t = sbatch::DEFAULT_CHUNK_SECONDS)]
    chunk_seconds: f64,
    /// Submit the script with sbatch.
    #[arg(long)]
    submit: bool,
    /// Wait until the array ends, then report what is missing or failed.
    #[arg(long)]
    wait: bool,
    /// Another cache than the plan's (GRANCHAIN_CACHE sets it too).
    #[arg(long, value_name = "DIR")]
    cache: Option<PathBuf>,
}

pub fn plan(args: PlanArgs) -> Result<()> {
    let stages = granchain::figures::select(&args.only)?;
    if args.out.extension().and_then(|e| e.to_str()) != Some("jsonl") {
        bail!(
            "invalid --out {}: a plan is a .jsonl file",
            args.out.display()
        );
    }
    store::check_writable(&args.out)?;
    let cache = match cache_choice(args.cache)? {
        Some(dir) => dir,
        None => PathBuf::from("data/cache"),
    };
    let cache = std::path::absolute(&cache)
        .with_context(|| format!("invalid cache folder {}", cache.display()))?;
    let mode = mode_of(args.quick, args.tiny);
    let opts = Options {
        root: PathBuf::from("."),
        only: args.only,
        mode,
        command: command_line(),
        cache: Some(cache.clone()),
        keep_stale_cache: false,
    };
    let specs = pipeline::planned_runs(&opts)?;
    let meta = PlanMeta {
        provenance: store::provenance(&opts.command, mode.is_reduced()),
        mode: mode.name().to_string(),
        stages: stages.iter().map(|s| s.id().to_string()).collect(),
        cache: cache.clone(),
    };
    let plan = Plan::new(specs, &Cache::new(&cache), meta);
    store::write_atomic(&args.out, plan.to_jsonl().as_bytes())?;
    let longest = plan.entries.first().map(|e| e.wall_seconds).unwrap_or(0.0);
    eprintln!(
        "wrote {}: {} runs, {:.3e} particle-steps, estimated {:.1} s on one core (longest {:.1} s); cache {}",
        args.out.display(),
        plan.entries.len(),
        plan.header.particle_steps,
        plan.header.wall_seconds,
        longest,
        cache.display()
    );
    Ok(())
}

pub fn run(args: RunArgs) -> Result<()> {
    let plan = cluster::read_plan(&args.plan)?;
    let indices = cluster::parse_selection(&args.index, plan.entries.len())?;
    let dir = cache_choice(args.cache)?.unwrap_or(plan.header.cache.clone());
    let cache = Cache::new(dir);
    let paths = PlanPaths::of(&args.plan);
    let req = run::RunRequest {
        plan: &plan,
        paths: &paths,
        indices: &indices,
        cache: &cache,
    };
    let statuses = run::run_entries(&req, &|m| eprintln!("{m}"))?;
    let simulated = statuses
        .iter()
        .filter(|s| s.outcome == run::Outcome::Simulated)
        .count();
    eprintln!(
        "run: {} entries ({simulated} simulated, {} already cached) into {}",
        statuses.len(),
        statuses.len() - simulated,
        cache.dir.display()
    );
    Ok(())
}

pub fn slurm(args: SlurmArgs) -> Result<()> {
    if args.wait && !args.submit {
        bail!("invalid --wait without --submit: --wait follows the array that --submit submits");
    }
    let opts = slurm::SlurmOptions {
        plan: args.plan.clone(),
        cache: cache_choice(args.cache)?,
        partition: args.partition,
        max_parallel: args.max_parallel.map(|n| n as usize),
        chunk_seconds: args.chunk_seconds,
        submit: args.submit,
        wait: args.wait,
        command: command_line(),
        poll: Duration::from_secs(2),
    };
    let summary = slurm::slurm(&opts, &|m| eprintln!("{m}"))?;
    if let (Some(sbatch), false) = (&summary.sbatch, args.submit) {
        eprintln!(
            "submit it with `sbatch {}`, or run this again with --submit",
            sbatch.display()
        );
    }
    let Some(not_done) = summary.not_done else {
        return Ok(());
    };
    for e in &not_done {
        eprintln!("{e}");
    }
    if !not_done.is_empty() {
        bail!(
            "{} of {} entries are missing or failed (listed above); `granchain slurm --plan {} --submit` again runs only those",
            not_done.len(),
            summary.entries,
            args.plan.display()
        );
    }
    eprintln!(
        "slurm: all {} entries of {} are in the cache",
        summary.entries,
        args.plan.display()
    );
    Ok(())
}
