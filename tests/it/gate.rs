//! The CI gate: a drift beyond the tolerance fails with a message naming the
//! claim or residual, both values and the tolerance; within it, nothing is
//! reported. So does a changed verdict, a missing or an extra claim, residual
//! or figure. `granchain check` runs the gate and also fails on a file the
//! report links that does not exist.

use std::path::{Path, PathBuf};
use std::process::Command;

use granchain::gate::{
    drifts, expected_from, residual_tolerance, ExpectedLedger, Measured, Update,
};
use granchain::ledger::{Claim, FigureMeta, Ledger, Provenance, Residual, Verdict};

fn claim(id: &str, value: f64) -> Claim {
    Claim {
        id: id.into(),
        figure: "fig02".into(),
        paper: Some(1.0),
        value: Some(value),
        tolerance: Some(1e-3),
        verdict: Verdict::Reproduces,
        definition: "d".into(),
        dt: Some(0.01),
        value_dt2: Some(value),
        dt2: Some(0.02),
        judgement: "j".into(),
        finding: None,
        tolerance_parts: Vec::new(),
    }
}

fn ledger(value: f64) -> Ledger {
    Ledger {
        provenance: Provenance {
            tool: "granchain".into(),
            version: "0".into(),
            git_commit: "x".into(),
            git_dirty: false,
            date: "d".into(),
            command: "c".into(),
            quick: true,
            machine: "m".into(),
            threads: 1,
            crates: vec![],
            mode_notes: vec![],
        },
        claims: vec![claim("cyl.pulse_speed", value)],
    }
}

fn residual(name: &str, value: f64, value_dt2: Option<f64>) -> Residual {
    Residual {
        name: name.into(),
        value,
        value_dt2,
        definition: "d".into(),
    }
}

/// fig02 with a residual whose dt difference is 0.002, and one without a dt2 value.
fn figures(collapse: f64, shift: f64) -> Vec<FigureMeta> {
    let mut f = FigureMeta::files_of("fig02", true);
    f.source = "src/figures/fig02_scaling.rs".into();
    f.residuals = vec![
        residual("collapse residual", collapse, Some(0.072)),
        residual("best shift", shift, None),
    ];
    vec![f]
}

fn update(why: &str) -> Update {
    Update {
        date: "d".into(),
        commit: "c".into(),
        why: why.into(),
    }
}

/// The expected values of the baseline run: claim 0.995, residuals 0.074, 1.146.
fn baseline() -> ExpectedLedger {
    let (l, f) = (ledger(0.995), figures(0.074, 1.146));
    let run = Measured {
        ledger: &l,
        figures: &f,
    };
    expected_from(run, None, update("test"))
}

fn check(l: &Ledger, f: &[FigureMeta]) -> Vec<String> {
    drifts(
        Measured {
            ledger: l,
            figures: f,
        },
        &baseline(),
    )
}

#[test]
fn drift_beyond_tolerance_is_named_with_both_values() {
    let f = figures(0.074, 1.146);
    assert!(
        check(&ledger(0.9955), &f).is_empty(),
        "within the claim's own tolerance"
    );
    let d = check(&ledger(0.9990), &f);
    assert_eq!(d.len(), 1);
    assert!(
        d[0].contains("cyl.pulse_speed")
            && d[0].contains("0.999")
            && d[0].contains("0.995")
            && d[0].contains("1.000e-3"),
        "{}",
        d[0]
    );
    let nan = check(&ledger(f64::NAN), &f);
    assert!(!nan.is_empty(), "a NaN must never pass the gate");
    let exp = baseline();
    assert_eq!(exp.history.len(), 1);
    assert_eq!(exp.history[0].why, "test");
}

#[test]
fn changed_verdict_fails() {
    let mut l = ledger(0.995);
    l.claims[0].verdict = Verdict::Differs;
    let d = check(&l, &figures(0.074, 1.146));
    assert_eq!(d.len(), 1, "{d:?}");
    assert!(
        d[0].contains("cyl.pulse_speed") && d[0].contains("verdict Differs, expected Reproduces"),
        "{}",
        d[0]
    );
}

#[test]
fn missing_and_extra_claims_fail() {
    let f = figures(0.074, 1.146);
    let mut missing = ledger(0.995);
    missing.claims.clear();
    let d = check(&missing, &f);
    assert_eq!(d.len(), 1, "{d:?}");
    assert!(d[0].contains("cyl.pulse_speed: expected in the ledger but missing"));

    let mut extra = ledger(0.995);
    extra.claims.push(claim("cyl.new_claim", 0.5));
    let d = check(&extra, &f);
    assert_eq!(d.len(), 1, "{d:?}");
    assert!(d[0].contains("cyl.new_claim: in the ledger but has no expected value"));

    // A value that vanishes is a drift too.
    let mut none = ledger(0.995);
    none.claims[0].value = None;
    assert_eq!(check(&none, &f).len(), 1);
}

#[test]
fn residual_tolerance_is_its_own_dt_difference_with_the_claims_floor() {
    let r = residual("r", 0.074, Some(0.072));
    assert!((residual_tolerance(&r) - 0.002).abs() < 1e-15);
    // No dt2 value, or the same value at dt2: only the 1e-9 relative floor.
    assert_eq!(residual_tolerance(&residual("r", 2.0, None)), 2e-9);
    assert_eq!(residual_tolerance(&residual("r", 2.0, Some(2.0))), 2e-9);
    assert_eq!(residual_tolerance(&residual("r", 0.0, None)), 1e-15);
}

#[test]
fn drifting_residual_fails() {
    let l = ledger(0.995);
    assert!(
        check(&l, &figures(0.0755, 1.146)).is_empty(),
        "within 0.002"
    );
    let d = check(&l, &figures(0.0765, 1.146));
    assert_eq!(d.len(), 1, "{d:?}");
    assert!(
        d[0].contains("fig02 residual \"collapse residual\"")
            && d[0].contains("0.0765")
            && d[0].contains("0.074")
            && d[0].contains("2.000e-3"),
        "{}",
        d[0]
    );
    // Without a dt2 value the residual may move only by the floor.
    let d = check(&l, &figures(0.074, 1.146 * (1.0 + 1e-8)));
    assert_eq!(d.len(), 1, "{d:?}");
    assert!(d[0].contains("\"best shift\""), "{}", d[0]);
    assert!(check(&l, &figures(0.074, 1.146 * (1.0 + 1e-10))).is_empty());
    assert!(!check(&l, &figures(f64::NAN, 1.146)).is_empty());
}

#[test]
fn missing_extra_and_duplicate_residuals_fail() {
    let l = ledger(0.995);
    let mut f = figures(0.074, 1.146);
    f[0].residuals.remove(1);
    let d = check(&l, &f);
    assert_eq!(d.len(), 1, "{d:?}");
    assert!(d[0].contains("\"best shift\": expected in the metadata but missing"));

    let mut f = figures(0.074, 1.146);
    f[0].residuals.push(residual("new residual", 1.0, None));
    let d = check(&l, &f);
    assert_eq!(d.len(), 1, "{d:?}");
    assert!(d[0].contains("\"new residual\": in the metadata but has no expected value"));

    let mut f = figures(0.074, 1.146);
    f[0].residuals.push(residual("best shift", 1.146, None));
    let d = check(&l, &f);
    assert!(d.iter().any(|x| x.contains("more than once")), "{d:?}");

    // A figure that vanishes, or one the expected file does not know.
    assert_eq!(check(&l, &[]).len(), 1);
    let mut f = figures(0.074, 1.146);
    f.push(FigureMeta::files_of("fig05", true));
    let d = check(&l, &f);
    assert_eq!(d.len(), 1, "{d:?}");
    assert!(d[0].contains("fig05: figure metadata has no expected residuals"));
}

#[test]
fn update_keeps_the_history_of_an_older_file() {
    // A file written before residuals were gated still reads, and an update
    // appends to its history.
    let old: ExpectedLedger = serde_json::from_str(
        r#"{"rule": "r", "history": [{"date": "d0", "commit": "c0", "why": "first"}],
            "claims": {"cyl.pulse_speed": {"value": 0.995, "verdict": "reproduces", "tolerance": 0.001}}}"#,
    )
    .expect("older expected file");
    assert!(old.residuals.is_empty());
    let (l, f) = (ledger(0.995), figures(0.074, 1.146));
    let run = Measured {
        ledger: &l,
        figures: &f,
    };
    let new = expected_from(run, Some(&old), update("second"));
    let whys: Vec<&str> = new.history.iter().map(|u| u.why.as_str()).collect();
    assert_eq!(whys, ["first", "second"]);
    assert_eq!(new.residuals["fig02"].len(), 2);
}

// ---------------------------------------------------------------------------
// `granchain check` end to end, on a planted output folder.

fn scratch(name: &str) -> PathBuf {
    let p = std::env::temp_dir().join(format!("granchain-gate-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&p);
    std::fs::create_dir_all(p.join("data")).unwrap();
    p
}

/// An output folder with the baseline run and every file its report links.
fn planted_output(dir: &Path) {
    let write = |rel: &str, text: &str| {
        let p = dir.join(rel);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(p, text).unwrap();
    };
    write(
        "data/claims.json",
        &serde_json::to_string(&ledger(0.995)).unwrap(),
    );
    let f = figures(0.074, 1.146);
    write(
        "data/fig02.meta.json",
        &serde_json::to_string(&f[0]).unwrap(),
    );
    for path in f[0].images.iter().chain([&f[0].data]) {
        write(path, "x");
    }
    write(
        "expected.json",
        &serde_json::to_string(&baseline()).unwrap(),
    );
}

fn run_check(dir: &Path) -> (bool, String) {
    let repo = env!("CARGO_MANIFEST_DIR");
    let out = Command::new(env!("CARGO_BIN_EXE_granchain"))
        .args(["check", "--out"])
        .arg(dir)
        .arg("--expected")
        .arg(dir.join("expected.json"))
        .args(["--repo", repo])
        .output()
        .expect("run granchain check");
    let text =
        String::from_utf8_lossy(&out.stdout).into_owned() + &String::from_utf8_lossy(&out.stderr);
    (out.status.success(), text)
}

#[test]
fn check_command_gates_residuals_and_linked_files() {
    let dir = scratch("check");
    planted_output(&dir);
    let (ok, text) = run_check(&dir);
    assert!(ok, "{text}");
    assert!(text.contains("1 claims and 2 residuals match"), "{text}");

    // A residual drifts beyond its dt difference.
    let mut f = figures(0.080, 1.146);
    std::fs::write(
        dir.join("data/fig02.meta.json"),
        serde_json::to_string(&f[0]).unwrap(),
    )
    .unwrap();
    let (ok, text) = run_check(&dir);
    assert!(!ok && text.contains("collapse residual"), "{text}");

    // A linked file is missing: a data table, then a stage source that is no path.
    f = figures(0.074, 1.146);
    f[0].source = "src/figures/fig02_scaling.rs (and more)".into();
    std::fs::write(
        dir.join("data/fig02.meta.json"),
        serde_json::to_string(&f[0]).unwrap(),
    )
    .unwrap();
    std::fs::remove_file(dir.join(&f[0].data)).unwrap();
    let (ok, text) = run_check(&dir);
    assert!(!ok, "{text}");
    assert!(
        text.contains("fig02: its data \"data/fig02.csv\" is not a file"),
        "{text}"
    );
    assert!(
        text.contains("its stage source \"src/figures/fig02_scaling.rs (and more)\""),
        "{text}"
    );
    assert!(
        text.contains("2 files the report links do not exist"),
        "{text}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_rule_describes_the_tolerance_the_gate_uses() {
    let rule = granchain::gate::RULE;
    assert!(rule.contains("tolerance_parts"), "{rule}");
    assert!(rule.contains("fit-window sensitivity"), "{rule}");
    assert!(!rule.contains("fit error"), "{rule}");
}
