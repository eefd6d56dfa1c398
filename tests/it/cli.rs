//! Bad input at the command line: each case exits non-zero with one line that
//! names the parameter and what is allowed, and leaves no file behind.

use std::path::{Path, PathBuf};
use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_granchain"))
}

fn scratch(name: &str) -> PathBuf {
    let p = std::env::temp_dir().join(format!("granchain-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&p);
    std::fs::create_dir_all(&p).unwrap();
    p
}

fn files_in(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .map(|r| {
            r.filter_map(|e| e.ok())
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

/// Run with `args` in a fresh folder; assert failure, a one-line message
/// containing every `needles`, and an untouched folder (but for `keep`).
fn fails(name: &str, args: &[&str], keep: &[&str], needles: &[&str]) {
    let dir = scratch(name);
    for k in keep {
        if let Some((file, text)) = k.split_once('=') {
            std::fs::write(dir.join(file), text).unwrap();
        }
    }
    let before = files_in(&dir);
    let out = bin().args(args).current_dir(&dir).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{name}: succeeded; stderr: {err}");
    let lines: Vec<&str> = err.lines().filter(|l| !l.trim().is_empty()).collect();
    assert_eq!(lines.len(), 1, "{name}: expected one line, got: {err}");
    for n in needles {
        assert!(
            lines[0].contains(n),
            "{name}: {:?} does not mention {n:?}",
            lines[0]
        );
    }
    assert_eq!(files_in(&dir), before, "{name}: files were left behind");
    let _ = std::fs::remove_dir_all(&dir);
}

const SIM: [&str; 1] = ["simulate"];

fn sim(extra: &[&'static str]) -> Vec<&'static str> {
    let mut v = SIM.to_vec();
    v.extend_from_slice(extra);
    v
}

#[test]
fn bad_exponent() {
    fails(
        "n-low",
        &sim(&["--n", "1.5", "--t-end", "10", "--out", "r.parquet"]),
        &[],
        &["invalid n = 1.5", ">= 2"],
    );
    fails(
        "n-nan",
        &sim(&["--n", "NaN", "--t-end", "10", "--out", "r.parquet"]),
        &[],
        &["invalid n = NaN", "finite"],
    );
}

#[test]
fn bad_gamma() {
    fails(
        "gamma",
        &sim(&[
            "--n",
            "2",
            "--gamma=-0.1",
            "--t-end",
            "10",
            "--out",
            "r.parquet",
        ]),
        &[],
        &["invalid gamma = -0.1", ">= 0"],
    );
}

#[test]
fn bad_time_step() {
    fails(
        "dt-zero",
        &sim(&[
            "--n",
            "2",
            "--t-end",
            "10",
            "--dt",
            "0",
            "--out",
            "r.parquet",
        ]),
        &[],
        &["invalid dt = 0", "> 0"],
    );
    fails(
        "dt-large",
        &sim(&[
            "--n",
            "2.5",
            "--t-end",
            "10",
            "--dt",
            "0.9",
            "--out",
            "r.parquet",
        ]),
        &[],
        &["invalid dt = 0.9", "stability"],
    );
}

#[test]
fn bad_end_time() {
    fails(
        "t-neg",
        &sim(&["--n", "2", "--t-end=-5", "--out", "r.parquet"]),
        &[],
        &["invalid t_end = -5", "> 0"],
    );
    fails(
        "t-inf",
        &sim(&["--n", "2", "--t-end", "inf", "--out", "r.parquet"]),
        &[],
        &["invalid t_end = inf", "finite"],
    );
}

#[test]
fn chain_too_short_and_struck_out_of_range() {
    fails(
        "short",
        &sim(&[
            "--n",
            "2",
            "--t-end",
            "100",
            "--granules",
            "50",
            "--out",
            "r.parquet",
        ]),
        &[],
        &["invalid n_granules = 50", "too short"],
    );
    fails(
        "struck",
        &sim(&[
            "--n",
            "2",
            "--t-end",
            "10",
            "--granules",
            "500",
            "--struck",
            "900",
            "--out",
            "r.parquet",
        ]),
        &[],
        &["invalid struck = 900"],
    );
    fails(
        "struck0",
        &sim(&[
            "--n",
            "2",
            "--t-end",
            "10",
            "--struck",
            "0",
            "--out",
            "r.parquet",
        ]),
        &[],
        &["invalid struck = 0"],
    );
}

#[test]
fn unknown_figure_and_unknown_flag() {
    fails(
        "fig",
        &["figures", "--only", "fig99"],
        &[],
        &["unknown figure id \"fig99\"", "fig01"],
    );
    fails(
        "flag",
        &sim(&["--n", "2", "--t-end", "10", "--bogus", "--out", "r.parquet"]),
        &[],
        &["--bogus"],
    );
}

#[test]
fn malformed_or_unknown_keys_in_a_run_spec() {
    fails(
        "toml-bad",
        &sim(&["--spec", "run.toml", "--out", "r.parquet"]),
        &["run.toml=n = 2\nt_end = \n"],
        &["invalid run spec run.toml"],
    );
    fails(
        "toml-key",
        &sim(&["--spec", "run.toml", "--out", "r.parquet"]),
        &["run.toml=n = 2\nt_end = 10\ngama = 0.1\n"],
        &["invalid run spec run.toml", "gama"],
    );
    fails(
        "toml-value",
        &sim(&["--spec", "run.toml", "--out", "r.parquet"]),
        &["run.toml=n = 2\nt_end = 10\ngamma = -1.0\n"],
        &["invalid gamma = -1"],
    );
}

#[test]
fn unwritable_output() {
    fails(
        "out-dir",
        &sim(&[
            "--n",
            "2",
            "--t-end",
            "10",
            "--out",
            "no/such/dir/r.parquet",
        ]),
        &[],
        &["cannot write no/such/dir/r.parquet"],
    );
    fails(
        "out-ext",
        &sim(&["--n", "2", "--t-end", "10", "--out", "r.csv"]),
        &[],
        &["invalid --out r.csv", ".parquet"],
    );
}

#[test]
fn a_good_run_writes_parquet_with_provenance() {
    let dir = scratch("good");
    std::fs::write(
        dir.join("run.toml"),
        "n = 2.5\ngamma = 0.01\nt_end = 20.0\ndt = 0.01\n",
    )
    .unwrap();
    let out = bin()
        .args(["simulate", "--spec", "run.toml", "--out", "run.parquet"])
        .current_dir(&dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let bytes = std::fs::read(dir.join("run.parquet")).unwrap();
    assert_eq!(&bytes[..4], b"PAR1");
    let text = String::from_utf8_lossy(&bytes);
    assert!(
        text.contains("granchain.provenance")
            && text.contains("git_commit")
            && text.contains("\"gamma\":0.01")
    );
    assert_eq!(
        files_in(&dir),
        vec!["run.parquet".to_string(), "run.toml".to_string()]
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn every_subcommand_help_shows_an_example() {
    for sub in [
        "simulate",
        "figures",
        "report",
        "claims",
        "check",
        "bench-figures",
    ] {
        let out = bin().args([sub, "--help"]).output().unwrap();
        assert!(out.status.success());
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(
            text.contains("Example:") && text.contains(&format!("granchain {sub}")),
            "{sub} --help: {text}"
        );
    }
}

#[test]
fn a_run_larger_than_memory_is_refused_before_allocating() {
    // 1e11 granules: 3 TB of state. Refused with what it needs and what the
    // machine has, instead of an out-of-memory abort.
    fails(
        "granules-huge",
        &sim(&[
            "--n",
            "2",
            "--t-end",
            "10",
            "--granules",
            "100000000000",
            "--out",
            "r.parquet",
        ]),
        &[],
        &[
            "needs about 2.9 TiB",
            "state 2.9 TiB",
            "available",
            "n_granules",
        ],
    );
}

#[test]
fn bounds_are_printed_with_every_digit() {
    // The largest time step at n = 1e10 is 7.07e-11: it used to print as 0.0000.
    let dir = scratch("dt-digits");
    let out = bin()
        .args(sim(&["--n", "1e10", "--t-end", "10", "--out", "r.parquet"]))
        .current_dir(&dir)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{err}");
    let bound = err
        .split("must be <= ")
        .nth(1)
        .and_then(|rest| rest.split(' ').next())
        .unwrap_or_else(|| panic!("no bound in {err:?}"));
    let max_dt = granchain::sim::RunSpec::new(1e10, 0.0, 10.0).max_dt();
    assert_eq!(bound.parse::<f64>().ok(), Some(max_dt), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
    // An exponent so large that the stability bound overflows names n.
    fails(
        "n-huge",
        &sim(&["--n", "1e308", "--t-end", "10", "--out", "r.parquet"]),
        &[],
        &["invalid n = 1e308", "too large", "overflows"],
    );
}

#[test]
fn a_run_estimated_at_hours_says_so_before_it_starts() {
    use std::io::{BufRead, BufReader};
    let dir = scratch("hours");
    // 1e8 steps over a million granules: about a day on one core.
    let mut child = bin()
        .args(sim(&["--n", "2", "--t-end", "1e6", "--out", "r.parquet"]))
        .current_dir(&dir)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let stderr = child.stderr.take().unwrap();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let mut first = String::new();
        let _ = BufReader::new(stderr).read_line(&mut first);
        let _ = tx.send(first);
    });
    // The note comes before any work; without one, the run would go on for hours.
    let first = rx.recv_timeout(std::time::Duration::from_secs(60));
    // Stop the run we started, by its id.
    child.kill().unwrap();
    child.wait().unwrap();
    let first = first.unwrap_or_else(|_| "nothing on stderr within 60 s".to_string());
    assert!(
        first.starts_with("note: this run is estimated at about") && first.contains("hours"),
        "{first:?}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_forward_taper_that_reaches_zero_mass_is_refused() {
    fails(
        "taper-q",
        &sim(&[
            "--n",
            "2.5",
            "--t-end",
            "10",
            "--granules",
            "50",
            "--masses",
            "mass-taper",
            "--direction",
            "forward",
            "--q",
            "1",
            "--out",
            "r.parquet",
        ]),
        &[],
        &["chain.masses.q", "q < 1"],
    );
    fails(
        "taper-neg-q",
        &sim(&[
            "--n",
            "2.5",
            "--t-end",
            "10",
            "--masses",
            "radius-taper",
            "--direction",
            "backward",
            "--q=-0.1",
            "--out",
            "r.parquet",
        ]),
        &[],
        &["chain.masses.q", ">= 0"],
    );
}

#[test]
fn random_masses_need_sigma_below_one_and_a_seed() {
    let args = |sigma: &'static str, seed: &'static str| {
        let mut v = sim(&["--n", "2.5", "--t-end", "10", "--masses", "random"]);
        v.extend(["--mass-sigma", sigma, "--out", "r.parquet"]);
        if !seed.is_empty() {
            v.extend(["--seed", seed]);
        }
        v
    };
    fails(
        "mass-sigma",
        &args("1", "3"),
        &[],
        &["chain.masses.sigma", "sigma < 1"],
    );
    fails(
        "mass-seed",
        &args("0.2", ""),
        &[],
        &["chain.seed", "needs a seed"],
    );
}

#[test]
fn random_friction_that_would_make_a_gamma_k_negative_is_refused() {
    fails(
        "friction-sigma",
        &sim(&[
            "--n",
            "2.5",
            "--gamma",
            "0.1",
            "--t-end",
            "10",
            "--friction",
            "random",
            "--friction-sigma",
            "1.5",
            "--seed",
            "1",
            "--out",
            "r.parquet",
        ]),
        &[],
        &["chain.friction.sigma", "gamma_k", ">= 0"],
    );
}

#[test]
fn a_chain_option_its_profile_does_not_take_is_refused() {
    fails(
        "q-uniform",
        &sim(&[
            "--n",
            "2.5",
            "--t-end",
            "10",
            "--q",
            "0.1",
            "--out",
            "r.parquet",
        ]),
        &[],
        &["--q", "--masses mass-taper or radius-taper"],
    );
    fails(
        "seed-uniform",
        &sim(&[
            "--n",
            "2.5",
            "--t-end",
            "10",
            "--seed",
            "4",
            "--out",
            "r.parquet",
        ]),
        &[],
        &["chain.seed", "only random profiles"],
    );
    fails(
        "taper-direction",
        &sim(&[
            "--n",
            "2.5",
            "--t-end",
            "10",
            "--masses",
            "mass-taper",
            "--q",
            "0.1",
            "--out",
            "r.parquet",
        ]),
        &[],
        &["--direction", "forward", "backward"],
    );
}

#[test]
fn a_bad_chain_in_toml_is_refused_naming_the_key() {
    let spec = "spec.toml=n = 2.5\nt_end = 10.0\n[chain]\nmasses = { profile = \"random\", sigma = 1.2 }\nseed = 3\n";
    fails(
        "toml-sigma",
        &sim(&["--spec", "spec.toml", "--out", "r.parquet"]),
        &[spec],
        &["chain.masses.sigma"],
    );
    let spec = "spec.toml=n = 2.5\nt_end = 10.0\n[chain]\nmasses = { profile = \"cone\" }\n";
    fails(
        "toml-profile",
        &sim(&["--spec", "spec.toml", "--out", "r.parquet"]),
        &[spec],
        &["invalid run spec", "cone"],
    );
}
