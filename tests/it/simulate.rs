//! `granchain simulate` as a user runs it: the chain options on the command
//! line and in TOML, the examples its `--help` shows, and every table its
//! spec asks for written as Parquet and read back through polars
//! (`store::read_run_table`), against the same run made in the library.

use std::path::{Path, PathBuf};
use std::process::Command;

use granchain::ledger::Provenance;
use granchain::sim::{simulate, RunSpec, Trace};
use granchain::store::{self, RunColumn, RunTable};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_granchain"))
}

fn scratch(name: &str) -> PathBuf {
    let p = std::env::temp_dir().join(format!("granchain-sim-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&p);
    std::fs::create_dir_all(&p).unwrap();
    p
}

/// Run `simulate` with `args` in `dir`; panics with its stderr on failure.
fn run(dir: &Path, args: &[&str]) {
    let out = bin()
        .arg("simulate")
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "simulate {args:?} failed: {err}");
}

fn help() -> String {
    let out = bin().args(["simulate", "--help"]).output().unwrap();
    assert!(out.status.success());
    String::from_utf8(out.stdout).unwrap()
}

#[test]
fn the_help_shows_a_taper_and_a_seeded_example_and_every_example_runs() {
    let help = help();
    let examples: Vec<&str> = help
        .lines()
        .map(str::trim)
        .filter(|l| l.starts_with("granchain simulate --n"))
        .collect();
    assert!(
        examples.iter().any(|l| l.contains("--masses radius-taper")),
        "no taper example: {help}"
    );
    assert!(
        examples
            .iter()
            .any(|l| l.contains("--masses random") && l.contains("--seed")),
        "no seeded example: {help}"
    );
    assert!(help.contains("[chain]"), "no TOML example: {help}");
    let dir = scratch("examples");
    for line in &examples {
        let args: Vec<&str> = line.split_whitespace().skip(2).collect();
        run(&dir, &args);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// The spec a run table's metadata holds.
fn spec_of(table: &RunTable) -> RunSpec {
    serde_json::from_str(table.meta(store::META_SPEC).expect("spec in the metadata")).unwrap()
}

#[test]
fn the_chain_in_toml_is_the_chain_of_the_command_line_options() {
    let dir = scratch("toml");
    let toml = "n = 2.5\ngamma = 0.01\nt_end = 60.0\n\n[chain]\nseed = 42\nmasses = { profile = \"random\", sigma = 0.3 }\n\n[chain.friction]\nprofile = \"random\"\nsigma = 0.5\n";
    std::fs::write(dir.join("run.toml"), toml).unwrap();
    run(&dir, &["--spec", "run.toml", "--out", "a.parquet"]);
    let flags = "--n 2.5 --gamma 0.01 --t-end 60 --masses random --mass-sigma 0.3 --friction random --friction-sigma 0.5 --seed 42 --out b.parquet";
    run(&dir, &flags.split(' ').collect::<Vec<_>>());
    let a = store::read_run_table(&dir.join("a.parquet")).unwrap();
    let b = store::read_run_table(&dir.join("b.parquet")).unwrap();
    let spec = spec_of(&a);
    assert_eq!(spec, spec_of(&b));
    assert!(!spec.chain.is_uniform() && spec.chain.seed == Some(42));
    // The same chain, so the same numbers.
    assert_eq!(a.columns, b.columns);
    let _ = std::fs::remove_dir_all(&dir);
}

fn f64s<'a>(t: &'a RunTable, name: &str) -> &'a [f64] {
    match t.column(name) {
        Some(RunColumn::F64(v)) => v,
        other => panic!("column {name} is not a float column: {other:?}"),
    }
}

fn ints<'a>(t: &'a RunTable, name: &str) -> &'a [i64] {
    match t.column(name) {
        Some(RunColumn::I64(v)) => v,
        other => panic!("column {name} is not an integer column: {other:?}"),
    }
}

fn names(t: &RunTable) -> Vec<&str> {
    t.columns.iter().map(|(n, _)| n.as_str()).collect()
}

/// Each table carries the run spec, the provenance (version, commit) and
/// its own name.
fn check_metadata(t: &RunTable, spec: &RunSpec, name: &str) {
    assert_eq!(&spec_of(t), spec, "{name}: spec");
    assert_eq!(t.meta(store::META_TABLE), Some(name));
    let prov: Provenance = serde_json::from_str(t.meta(store::META_PROVENANCE).unwrap()).unwrap();
    assert_eq!(prov.version, env!("CARGO_PKG_VERSION"));
    // The commit of the source tree the binary was built from, even though
    // it ran in a scratch folder outside the repository.
    let here = store::provenance("", false);
    assert_eq!(prov.git_commit, here.git_commit);
    assert!(prov.command.contains("simulate"));
}

fn check_timeseries(t: &RunTable, tr: &Trace) {
    let s = &tr.samples;
    assert_eq!(
        names(t),
        [
            "t",
            "energy",
            "kinetic",
            "potential",
            "dissipated",
            "pulse_energy",
            "back_energy",
            "k_max",
            "v_max",
            "width",
            "pulse_tail",
            "momentum"
        ]
    );
    let k_max: Vec<i64> = s.iter().map(|r| r.k_max as i64).collect();
    assert_eq!(ints(t, "k_max"), k_max);
    let tail: Vec<i64> = s.iter().map(|r| r.pulse_tail as i64).collect();
    assert_eq!(ints(t, "pulse_tail"), tail);
    let energy: Vec<f64> = s.iter().map(|r| r.energy).collect();
    assert_eq!(f64s(t, "energy"), energy);
}

fn check_snapshots(t: &RunTable, tr: &Trace) {
    assert_eq!(names(t), ["snapshot", "t", "granule", "x", "v"]);
    let rows: Vec<(i64, f64, i64, f64, f64)> = (0..ints(t, "snapshot").len())
        .map(|i| {
            let col = |n| f64s(t, n)[i];
            (
                ints(t, "snapshot")[i],
                col("t"),
                ints(t, "granule")[i],
                col("x"),
                col("v"),
            )
        })
        .collect();
    let expected: Vec<(i64, f64, i64, f64, f64)> = (tr.snapshots.iter().enumerate())
        .flat_map(|(i, s)| {
            (0..s.x.len()).map(move |k| (i as i64, s.t, k as i64 + 1, s.x[k], s.v[k]))
        })
        .collect();
    assert_eq!(tr.snapshots.len(), 3);
    assert_eq!(rows, expected);
}

fn check_events(t: &RunTable, tr: &Trace) {
    assert_eq!(names(t), ["kind", "granule", "t", "v"]);
    let Some(RunColumn::Str(kind)) = t.column("kind") else {
        panic!("kind is not text")
    };
    let count = |k: &str| kind.iter().filter(|s| *s == k).count();
    assert!(!tr.openings.is_empty() && !tr.minima.is_empty());
    assert_eq!(count("opening"), tr.openings.len());
    assert_eq!(count("minimum"), tr.minima.len());
    let expected: Vec<(i64, f64)> = (tr.openings.iter().map(|o| (o.granule as i64, o.t)))
        .chain(tr.minima.iter().map(|m| (m.granule as i64, m.t)))
        .collect();
    let rows: Vec<(i64, f64)> = ints(t, "granule")
        .iter()
        .copied()
        .zip(f64s(t, "t").iter().copied())
        .collect();
    assert_eq!(rows, expected);
}

fn check_peaks(t: &RunTable, tr: &Trace) {
    assert_eq!(names(t), ["granule", "t", "v"]);
    assert!(tr.peaks.len() > 10);
    let granules: Vec<i64> = tr.peaks.iter().map(|p| p.granule as i64).collect();
    let v: Vec<f64> = tr.peaks.iter().map(|p| p.v).collect();
    assert_eq!(ints(t, "granule"), granules);
    assert_eq!(f64s(t, "v"), v);
}

#[test]
fn simulate_writes_every_table_its_spec_asks_for_with_the_spec_and_provenance() {
    // The new user's case: snapshots and events asked for in the spec must
    // reach the disk, with integer columns as integers, and the numbers
    // those of the same run in the library.
    let dir = scratch("tables");
    let toml = "n = 2.0\ngamma = 0.01\nt_end = 80.0\nsnapshot_times = [0.0, 40.0, 80.0]\nrecord_events = true\nrecord_minima = true\nrecord_peaks = true\n\n[chain.masses]\nprofile = \"mass-taper\"\ndirection = \"backward\"\nq = 0.01\n";
    std::fs::write(dir.join("run.toml"), toml).unwrap();
    run(&dir, &["--spec", "run.toml", "--out", "run.parquet"]);
    let spec: RunSpec = toml::from_str(toml).unwrap();
    let tr = simulate(&spec).unwrap();
    let read = |name: &str| {
        let path = store::run_table_path(&dir.join("run.parquet"), name);
        let t = store::read_run_table(&path).unwrap();
        check_metadata(&t, &spec, name);
        t
    };
    check_timeseries(&read("timeseries"), &tr);
    check_snapshots(&read("snapshots"), &tr);
    check_events(&read("events"), &tr);
    check_peaks(&read("peaks"), &tr);
    let mut files: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    files.sort();
    let expected = [
        "run.events.parquet",
        "run.parquet",
        "run.peaks.parquet",
        "run.snapshots.parquet",
        "run.toml",
    ];
    assert_eq!(files, expected);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_spec_without_snapshots_or_events_writes_only_the_time_series() {
    let dir = scratch("only");
    run(&dir, &["--n", "2", "--t-end", "20", "--out", "run.parquet"]);
    let files: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(files, ["run.parquet"]);
    let _ = std::fs::remove_dir_all(&dir);
}
