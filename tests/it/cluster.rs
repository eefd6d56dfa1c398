//! Plans, plan entries and the Slurm array script, without Slurm: a plan's
//! lines round-trip and are longest first; a damaged, cut or stale plan is a
//! named error; entry selections; chunking packs every entry once within its
//! budget; the requests carry their margins; the script says where it came
//! from and runs exactly the entries not cached; many `granchain run`
//! processes fill one cache at once, bit for bit; and `figures` afterwards
//! simulates nothing and writes the local ledger. (The real Slurm test is
//! `slurm.rs`.)

use std::path::{Path, PathBuf};
use std::process::Command;

use granchain::cluster::sbatch::{self, Request, Task};
use granchain::cluster::slurm::{self as cslurm, EntryState, Submission};
use granchain::cluster::{self, parse_selection, run, ClusterError, Plan, PlanMeta, PlanPaths};
use granchain::figures::Mode;
use granchain::pipeline::{self, Options, RunSummary};
use granchain::sim::simulate;
use granchain::store::{self, Cache, Lookup};

use super::figures::temp_root;

pub fn granchain() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_granchain"));
    c.env_remove(pipeline::CACHE_ENV);
    c
}

/// The ledger of an output root with what differs between two invocations
/// left out (date, command line, machine, thread count): the claims, every
/// number by its shortest round-trip decimal, the mode notes, version and
/// commit.
pub fn ledger_bits(root: &Path) -> String {
    let text = std::fs::read_to_string(root.join("data/claims.json")).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let prov = v["provenance"].as_object_mut().unwrap();
    for k in ["date", "command", "machine", "threads"] {
        assert!(prov.remove(k).is_some(), "provenance has no {k}");
    }
    serde_json::to_string(&v).unwrap()
}

/// How many runs the `figures` of `root` simulated (`data/runs.json`).
pub fn simulated_runs(root: &Path) -> usize {
    let s: RunSummary = store::read_json(&root.join("data/runs.json")).unwrap();
    s.runs.iter().filter(|r| !r.cached).count()
}

fn tiny_plan(only: &[&str], cache: &Path) -> Plan {
    let opts = Options {
        root: PathBuf::from("."),
        only: only.iter().map(|s| s.to_string()).collect(),
        mode: Mode::Tiny,
        command: "test".into(),
        cache: Some(cache.to_path_buf()),
        keep_stale_cache: false,
    };
    let specs = pipeline::planned_runs(&opts).unwrap();
    let meta = PlanMeta {
        provenance: store::provenance("test", true),
        mode: "tiny".into(),
        stages: opts.only.clone(),
        cache: cache.to_path_buf(),
    };
    Plan::new(specs, &Cache::new(cache), meta)
}

#[test]
fn a_plan_round_trips_and_lists_each_run_once_longest_first() {
    let cache = PathBuf::from("/nonexistent/cache");
    let plan = tiny_plan(&["fig05", "fig06"], &cache);
    assert!(plan.entries.len() > 5);
    let text = plan.to_jsonl();
    assert_eq!(text.lines().count(), plan.entries.len() + 1);
    assert_eq!(Plan::parse(&text, "p").unwrap(), plan);
    let c = Cache::new(&cache);
    let mut keys: Vec<&str> = plan.entries.iter().map(|e| e.key.as_str()).collect();
    for (i, e) in plan.entries.iter().enumerate() {
        assert_eq!(e.index, i);
        assert_eq!(e.key, c.key(&e.spec));
        let est = granchain::cost::estimate(&e.spec);
        assert_eq!(
            (e.particle_steps, e.memory_bytes, e.wall_seconds),
            (est.particle_steps, est.memory_bytes, est.wall_seconds)
        );
    }
    assert!(plan
        .entries
        .windows(2)
        .all(|w| w[0].wall_seconds >= w[1].wall_seconds));
    keys.sort();
    keys.dedup();
    assert_eq!(keys.len(), plan.entries.len(), "a run is listed twice");
    assert_eq!(plan.header.entries, plan.entries.len());
    assert_eq!(plan.header.sim_source_hash, store::sim_source_hash());
    let sum: f64 = plan.entries.iter().map(|e| e.wall_seconds).sum();
    assert_eq!(plan.header.wall_seconds, sum);
}

fn parse_err(text: &str) -> String {
    Plan::parse(text, "bad.jsonl").unwrap_err().to_string()
}

#[test]
fn a_damaged_cut_or_foreign_plan_is_a_named_error() {
    let plan = tiny_plan(&["fig05"], Path::new("/c"));
    let text = plan.to_jsonl();
    let lines: Vec<&str> = text.lines().collect();
    assert!(parse_err("").contains("bad.jsonl, line 1: the file is empty"));
    let e = parse_err("{\"format\":\"other/1\"}\n");
    assert!(
        e.contains("not a granchain plan") && e.contains("other/1"),
        "{e}"
    );
    let cut = lines[..lines.len() - 1].join("\n");
    let e = parse_err(&cut);
    assert!(e.contains("announces") && e.contains("cut short"), "{e}");
    let mut swapped = lines.clone();
    swapped.swap(1, 2);
    let e = parse_err(&swapped.join("\n"));
    assert!(e.contains("line 2") && e.contains("out of order"), "{e}");
    let garbled = text.replacen("\"t_end\"", "\"t_ende\"", 1);
    let e = parse_err(&garbled);
    assert!(e.contains("line 2: invalid entry"), "{e}");
    // A key made by another simulator: the plan is stale, not silently run.
    let mut stale = plan.clone();
    stale.entries[1].key = "0".repeat(32);
    let e = stale
        .check_keys(&Cache::new("/c"), "old.jsonl")
        .unwrap_err();
    assert!(matches!(e, ClusterError::StalePlan { index: 1, .. }), "{e}");
    assert!(plan.check_keys(&Cache::new("/c"), "p").is_ok());
}

#[test]
fn entry_selections_are_indices_ranges_and_lists_within_the_plan() {
    assert_eq!(parse_selection("3", 5).unwrap(), vec![3]);
    assert_eq!(parse_selection("0-2,4", 5).unwrap(), vec![0, 1, 2, 4]);
    assert_eq!(parse_selection("4,1-2,2", 5).unwrap(), vec![4, 1, 2]);
    for bad in ["5", "3-1", "a", "", "1,", "-1", "0-9"] {
        let e = parse_selection(bad, 5).unwrap_err().to_string();
        assert!(
            e.starts_with(&format!("invalid --index {bad}:")) && e.contains("0 to 4"),
            "{bad}: {e}"
        );
    }
    assert!(parse_selection("0", 0)
        .unwrap_err()
        .to_string()
        .contains("no entries"));
}

fn entries(walls: &[f64]) -> Vec<cluster::PlanEntry> {
    let plan = tiny_plan(&["fig05"], Path::new("/c"));
    walls
        .iter()
        .enumerate()
        .map(|(i, &w)| {
            let mut e = plan.entries[0].clone();
            e.index = i;
            e.wall_seconds = w;
            e.memory_bytes = 1e6 * (i + 1) as f64;
            e
        })
        .collect()
}

#[test]
fn chunking_packs_every_entry_once_within_its_budget() {
    let es = entries(&[50.0, 9.0, 8.0, 5.0, 4.0, 3.0, 1.0, 1.0]);
    let refs: Vec<_> = es.iter().collect();
    let tasks = sbatch::chunk(&refs, 10.0).unwrap();
    // The budget is the longest entry (50 s > 10 s).
    let mut seen: Vec<usize> = tasks.iter().flat_map(|t| t.entries.clone()).collect();
    seen.sort();
    assert_eq!(seen, (0..8).collect::<Vec<_>>());
    for t in &tasks {
        let sum: f64 = t.entries.iter().map(|&i| es[i].wall_seconds).sum();
        assert_eq!(t.wall_seconds, sum);
        assert!(sum <= 50.0, "{t:?}");
        let mem = t
            .entries
            .iter()
            .map(|&i| es[i].memory_bytes)
            .fold(0.0, f64::max);
        assert_eq!(t.memory_bytes, mem);
    }
    assert_eq!(
        tasks[0].entries,
        vec![0],
        "nothing fits beside the 50 s entry"
    );
    assert_eq!(tasks.len(), 2, "31 s of small entries make one 50 s task");
    // A budget of 10 s for entries of 10 s or less: no task is over it.
    let small = entries(&[6.0, 6.0, 4.0, 4.0, 3.0]);
    let refs: Vec<_> = small.iter().collect();
    let tasks = sbatch::chunk(&refs, 10.0).unwrap();
    assert_eq!(
        tasks.iter().map(|t| t.entries.clone()).collect::<Vec<_>>(),
        vec![vec![0, 2], vec![1, 3], vec![4]]
    );
    // More tasks than Slurm's array size: the budget grows until they fit.
    let many = entries(&vec![1.0; 2500]);
    let refs: Vec<_> = many.iter().collect();
    let tasks = sbatch::chunk(&refs, 1.0).unwrap();
    assert!(tasks.len() <= sbatch::MAX_ARRAY_TASKS, "{}", tasks.len());
    assert_eq!(tasks.iter().map(|t| t.entries.len()).sum::<usize>(), 2500);
    for bad in [0.0, -1.0, f64::NAN] {
        let e = sbatch::chunk(&refs, bad).unwrap_err().to_string();
        assert!(e.starts_with("invalid --chunk-seconds"), "{e}");
    }
}

#[test]
fn requests_are_the_estimates_with_their_stated_margins() {
    let task = |wall: f64, mem: f64| Task {
        entries: vec![0],
        wall_seconds: wall,
        memory_bytes: mem,
    };
    // 60 s: 4 x 60 + 120 = 360 s = 6 min; 100 MB x 1.5 is under the 256 MiB floor.
    assert_eq!(
        Request::of(&task(60.0, 100e6)),
        Request {
            minutes: 6,
            mem_mib: 256
        }
    );
    // 1000 s: 4120 s, rounded up to 69 min; 1 GiB x 1.5 = 1536 MiB.
    let gib = 1024.0 * 1024.0 * 1024.0;
    let r = Request::of(&task(1000.0, gib));
    assert_eq!((r.minutes, r.mem_mib), (69, 1536));
    let both = Request::of_array(&[task(1000.0, 1e6), task(1.0, gib)]);
    assert_eq!((both.minutes, both.mem_mib), (69, 1536));
    assert_eq!(sbatch::slurm_time(6), "0-00:06:00");
    assert_eq!(sbatch::slurm_time(1500), "1-01:00:00");
}

fn script_for(tasks: &[Task], partition: Option<&str>, max_parallel: Option<usize>) -> String {
    let prov = store::provenance("granchain slurm --plan p.jsonl", true);
    sbatch::render(&sbatch::Script {
        plan: PathBuf::from("/scratch/p.jsonl"),
        plan_sha256: "ab".repeat(32),
        plan_entries: 9,
        mode: "quick".into(),
        stages: vec!["fig01".into(), "fig05".into()],
        provenance: &prov,
        tasks,
        partition,
        max_parallel,
        granchain: PathBuf::from("/opt/it's/granchain"),
        cache: PathBuf::from("/scratch/cache"),
        logs: PathBuf::from("/scratch/p.logs"),
    })
}

/// The entry lists of a script's `TASKS=( ... )` table.
pub fn script_tasks(script: &str) -> Vec<Vec<usize>> {
    let start = script.find("TASKS=(\n").expect("a task table") + 8;
    let end = start + script[start..].find("\n)").unwrap();
    script[start..end]
        .lines()
        .map(|l| {
            let list = l.trim().split('\'').nth(1).unwrap();
            list.split(',').map(|i| i.parse().unwrap()).collect()
        })
        .collect()
}

#[test]
fn the_script_says_where_it_came_from_and_runs_each_task_s_entries() {
    let tasks = vec![
        Task {
            entries: vec![0],
            wall_seconds: 100.0,
            memory_bytes: 5e8,
        },
        Task {
            entries: vec![1, 2, 5],
            wall_seconds: 90.0,
            memory_bytes: 1e8,
        },
    ];
    let s = script_for(&tasks, Some("short"), Some(7));
    let prov = store::provenance("x", true);
    assert!(s.starts_with("#!/bin/bash\n# generated by granchain "));
    assert!(s.contains(&format!(
        "granchain {} (commit {}",
        prov.version, prov.git_commit
    )));
    assert!(s.contains(&format!(
        "/scratch/p.jsonl (sha256 {}, 9 entries, quick mode, stages fig01,fig05)",
        "ab".repeat(32)
    )));
    assert!(s.contains("# command: granchain slurm --plan p.jsonl\n"));
    let req = Request::of_array(&tasks);
    for line in [
        "#SBATCH --array=0-1%7".to_string(),
        format!("#SBATCH --time={}", sbatch::slurm_time(req.minutes)),
        format!("#SBATCH --mem={}M", req.mem_mib),
        "#SBATCH --cpus-per-task=1".into(),
        "#SBATCH --output=/scratch/p.logs/%A_%a.log".into(),
        "#SBATCH --partition=short".into(),
    ] {
        assert!(s.lines().any(|l| l == line), "no line {line:?} in\n{s}");
    }
    // Every #SBATCH line comes before the first command (sbatch stops reading
    // them there).
    let first_cmd = s.lines().position(|l| l == "set -euo pipefail").unwrap();
    let lines: Vec<&str> = s.lines().collect();
    let last_directive = lines
        .iter()
        .rposition(|l| l.starts_with("#SBATCH"))
        .unwrap();
    assert!(last_directive < first_cmd);
    assert_eq!(script_tasks(&s), vec![vec![0], vec![1, 2, 5]]);
    assert!(s.contains(
        "exec '/opt/it'\\''s/granchain' run --plan '/scratch/p.jsonl' --cache '/scratch/cache' --index \"${TASKS[$SLURM_ARRAY_TASK_ID]}\""
    ));
    let plain = script_for(&tasks, None, None);
    assert!(plain.lines().any(|l| l == "#SBATCH --array=0-1"));
    assert!(!plain.contains("--partition"));
    for bad in ["a b", "x\n#SBATCH --mem=1", ""] {
        let e = sbatch::check_partition(bad).unwrap_err().to_string();
        assert!(e.starts_with("invalid --partition"), "{e}");
    }
    assert!(sbatch::check_partition("gpu-a100.long_2").is_ok());
}

fn ok(out: std::process::Output) -> String {
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "{err}");
    err
}

/// `granchain plan --tiny` of `only` into `dir/plan.jsonl`, filling `dir/cache`.
fn write_tiny_plan(dir: &Path, only: &str) -> (PathBuf, Plan) {
    let path = dir.join("plan.jsonl");
    ok(granchain()
        .args(["plan", "--tiny", "--only", only, "--out"])
        .arg(&path)
        .arg("--cache")
        .arg(dir.join("cache"))
        .output()
        .unwrap());
    let plan = cluster::read_plan(&path).unwrap();
    (path, plan)
}

#[test]
fn many_run_processes_fill_one_cache_at_once_and_figures_then_simulates_nothing() {
    let root = temp_root("cluster-many");
    let (path, plan) = write_tiny_plan(&root, "fig04,fig05,fig06");
    let n = plan.entries.len();
    let all = format!("0-{}", n - 1);
    let reversed: Vec<String> = (0..n).rev().map(|i| i.to_string()).collect();
    let reversed = reversed.join(",");
    // Six writers at once, every one over every entry, in two orders: each
    // key is written by several processes at the same moment.
    let children: Vec<_> = (0..6)
        .map(|i| {
            let sel = if i % 2 == 0 { &all } else { &reversed };
            granchain()
                .args(["run", "--plan"])
                .arg(&path)
                .args(["--index", sel])
                .stderr(std::process::Stdio::piped())
                .spawn()
                .unwrap()
        })
        .collect();
    for c in children {
        ok(c.wait_with_output().unwrap());
    }
    let cache = Cache::new(&plan.header.cache);
    for e in &plan.entries {
        match cache.lookup(&e.spec) {
            Lookup::Hit(t) => {
                let fresh = simulate(&e.spec).unwrap();
                assert_eq!(t, fresh, "entry {}: not the run of its spec", e.index);
            }
            other => panic!("entry {} not cached: {other:?}", e.index),
        }
    }
    assert!(super::cache::temporaries(&cache.dir).is_empty());
    // Once more: every entry already cached, nothing run.
    let err = ok(granchain()
        .args(["run", "--plan"])
        .arg(&path)
        .args(["--index", &all])
        .output()
        .unwrap());
    assert!(
        err.contains(&format!(
            "run: {n} entries (0 simulated, {n} already cached)"
        )),
        "{err}"
    );
    let paths = PlanPaths::of(&path);
    for i in 0..n {
        let s = run::read_status(&paths, i).unwrap();
        assert_eq!(s.outcome, run::Outcome::Cached);
        assert_eq!(s.key, plan.entries[i].key);
    }
    // figures finds every run there and writes the ledger of a local run.
    let fig = |out: &Path, cache: &Path| {
        ok(granchain()
            .args(["figures", "--tiny", "--only", "fig04,fig05,fig06", "--out"])
            .arg(out)
            .arg("--cache")
            .arg(cache)
            .output()
            .unwrap())
    };
    fig(&root.join("after"), &cache.dir);
    assert_eq!(simulated_runs(&root.join("after")), 0);
    fig(&root.join("local"), &root.join("local-cache"));
    assert_eq!(simulated_runs(&root.join("local")), n);
    assert_eq!(
        ledger_bits(&root.join("after")),
        ledger_bits(&root.join("local"))
    );
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn the_script_covers_only_the_entries_not_cached_and_reports_why_the_rest_are_missing() {
    let root = temp_root("cluster-missing");
    let (path, plan) = write_tiny_plan(&root, "fig05");
    let n = plan.entries.len();
    ok(granchain()
        .args(["run", "--plan"])
        .arg(&path)
        .args(["--index", "0,2"])
        .output()
        .unwrap());
    let err = ok(granchain()
        .args(["slurm", "--plan"])
        .arg(&path)
        .args(["--chunk-seconds", "1e-9"])
        .output()
        .unwrap());
    assert!(
        err.contains(&format!("for the {} of {n} entries not cached", n - 2)),
        "{err}"
    );
    let paths = PlanPaths::of(&path);
    let script = std::fs::read_to_string(&paths.sbatch).unwrap();
    let mut listed: Vec<usize> = script_tasks(&script).concat();
    listed.sort();
    let want: Vec<usize> = (0..n).filter(|i| *i != 0 && *i != 2).collect();
    assert_eq!(listed, want);
    assert!(paths.logs.is_dir(), "sbatch needs the log folder to exist");
    // The report after an array: entry 1 failed (its record says so), entry 3
    // ran out of time (its task's log, no record), entry 4 never started.
    let cache = Cache::new(&plan.header.cache);
    let sub = Submission {
        job_id: "77".into(),
        date: "now".into(),
        sbatch: paths.sbatch.clone(),
        tasks: vec![vec![1], vec![3], vec![4]],
    };
    store::write_json(&paths.submitted, &sub).unwrap();
    let failed = run::EntryStatus {
        index: 1,
        key: plan.entries[1].key.clone(),
        outcome: run::Outcome::Failed,
        error: Some("the far end moved".into()),
        wall_seconds: 1.0,
        date: "now".into(),
        host: "node1".into(),
        slurm_job: Some("77".into()),
        slurm_task: Some(0),
    };
    store::write_json(&paths.status_of(1), &failed).unwrap();
    std::fs::write(paths.log_of("77", 1), "CANCELLED DUE TO TIME LIMIT").unwrap();
    let report = cslurm::report(&plan, &paths, &cache);
    assert_eq!(report.len(), n - 2);
    let state = |i: usize| &report.iter().find(|r| r.index == i).unwrap().state;
    assert!(matches!(state(1), EntryState::Failed { why, log: Some(l) }
        if why == "the far end moved" && l == &paths.log_of("77", 0)));
    assert!(
        matches!(state(3), EntryState::Failed { why, .. } if why.contains("ended without finishing"))
    );
    assert!(
        matches!(state(4), EntryState::Missing { why, log: Some(_) } if why.contains("never started"))
    );
    let line = report.iter().find(|r| r.index == 1).unwrap().to_string();
    assert!(
        line.contains("entry 1 FAILED") && line.contains("\"t_end\":"),
        "{line}"
    );
    assert!(
        line.contains(&plan.entries[1].key) && line.contains("77_0.log"),
        "{line}"
    );
    let _ = std::fs::remove_dir_all(&root);
}

/// Run granchain in `dir` with `args`; it must fail with one line naming `needle`.
fn fails_with(dir: &Path, args: &[&str], needle: &str) {
    let out = granchain().args(args).current_dir(dir).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{args:?} succeeded: {err}");
    let lines: Vec<&str> = err.lines().filter(|l| !l.trim().is_empty()).collect();
    assert_eq!(lines.len(), 1, "{args:?}: {err}");
    assert!(
        lines[0].contains(needle),
        "{args:?}: {:?} lacks {needle:?}",
        lines[0]
    );
}

#[test]
fn bad_cluster_input_is_a_named_error() {
    let root = temp_root("cluster-bad");
    let (_, plan) = write_tiny_plan(&root, "fig05");
    let n = plan.entries.len();
    std::fs::write(root.join("notes.jsonl"), "{\"hello\": 1}\n").unwrap();
    fails_with(
        &root,
        &["plan", "--tiny", "--out", "p.txt"],
        "invalid --out p.txt",
    );
    fails_with(
        &root,
        &["plan", "--only", "fig99", "--out", "p.jsonl"],
        "fig99",
    );
    fails_with(
        &root,
        &["run", "--plan", "none.jsonl", "--index", "0"],
        "cannot read plan none.jsonl",
    );
    fails_with(
        &root,
        &["run", "--plan", "notes.jsonl", "--index", "0"],
        "is not a granchain plan",
    );
    fails_with(
        &root,
        &["run", "--plan", "plan.jsonl", "--index", &n.to_string()],
        &format!("invalid --index {n}: entries 0 to {}", n - 1),
    );
    fails_with(
        &root,
        &["slurm", "--plan", "plan.jsonl", "--partition", "a b"],
        "invalid --partition",
    );
    fails_with(
        &root,
        &["slurm", "--plan", "plan.jsonl", "--max-parallel", "0"],
        "--max-parallel",
    );
    fails_with(
        &root,
        &["slurm", "--plan", "plan.jsonl", "--wait"],
        "--submit",
    );
    fails_with(
        &root,
        &["slurm", "--plan", "plan.jsonl", "--chunk-seconds", "0"],
        "invalid --chunk-seconds",
    );
    let spaced = root.join("a folder");
    std::fs::create_dir_all(&spaced).unwrap();
    std::fs::copy(root.join("plan.jsonl"), spaced.join("plan.jsonl")).unwrap();
    fails_with(&spaced, &["slurm", "--plan", "plan.jsonl"], "no spaces");
    assert!(
        !root.join("plan.sbatch").exists(),
        "a failed command wrote a script"
    );
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn an_entry_that_fails_is_recorded_and_does_not_stop_the_others() {
    let root = temp_root("cluster-fail");
    let (path, plan) = write_tiny_plan(&root, "fig05");
    let cache = Cache::new(&plan.header.cache);
    // Entry 1's cache file cannot be written: a folder holds its name.
    std::fs::create_dir_all(cache.path(&plan.entries[1].spec).join("x")).unwrap();
    let out = granchain()
        .args(["run", "--plan"])
        .arg(&path)
        .args(["--index", "0-2"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{err}");
    assert!(
        err.contains("error: 1 of 3 plan entries failed, first entry 1: cannot write"),
        "{err}"
    );
    for i in [0, 2] {
        assert!(matches!(
            cache.lookup(&plan.entries[i].spec),
            Lookup::Hit(_)
        ));
    }
    let paths = PlanPaths::of(&path);
    let s = run::read_status(&paths, 1).unwrap();
    assert_eq!(s.outcome, run::Outcome::Failed);
    assert!(s.error.unwrap().contains("cannot write"));
    assert_eq!(
        run::read_status(&paths, 2).unwrap().outcome,
        run::Outcome::Simulated
    );
    let _ = std::fs::remove_dir_all(&root);
}
