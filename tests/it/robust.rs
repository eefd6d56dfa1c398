//! Robustness: a killed reproduction resumes to the same ledger with nothing
//! half-written left (that run-time errors name where they happened is tested
//! in src/sim/tests.rs, past validation), results do not
//! depend on the thread count or the order runs are scheduled in, and a
//! property test of the energy budget and the momentum law on random chains.

use std::process::Command;
use std::time::Duration;

use granchain::ledger::Ledger;
use granchain::pipeline::{self, Options};
use granchain::sim::{simulate, RunSpec};
use granchain::store;
use proptest::prelude::*;

use super::cache::temporaries;
use super::figures::temp_root;

/// Every claim's id, value and value at the second time step.
pub fn claims_of(root: &std::path::Path) -> Vec<(String, Option<f64>, Option<f64>)> {
    let l: Ledger = store::read_json(&root.join("data/claims.json")).unwrap();
    l.claims
        .into_iter()
        .map(|c| (c.id, c.value, c.value_dt2))
        .collect()
}

#[test]
fn killing_figures_and_starting_again_gives_the_same_ledger() {
    let reference = temp_root("kill-ref");
    let run = |root: &std::path::Path| {
        Command::new(env!("CARGO_BIN_EXE_granchain"))
            .args(["figures", "--tiny", "--quick", "--out"])
            .arg(root)
            .output()
            .unwrap()
    };
    assert!(run(&reference).status.success());
    let want = claims_of(&reference);
    for (i, delay_ms) in [30u64, 120, 400].into_iter().enumerate() {
        let root = temp_root(&format!("kill-{i}"));
        let mut child = Command::new(env!("CARGO_BIN_EXE_granchain"))
            .args(["figures", "--tiny", "--quick", "--out"])
            .arg(&root)
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(Duration::from_millis(delay_ms));
        let _ = child.kill();
        let _ = child.wait();
        let out = run(&root);
        assert!(
            out.status.success(),
            "resume after kill at {delay_ms} ms: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert_eq!(
            claims_of(&root),
            want,
            "ledger after a kill at {delay_ms} ms differs"
        );
        assert!(
            temporaries(&root.join("data")).is_empty()
                && temporaries(&root.join("data/cache")).is_empty()
        );
        let _ = std::fs::remove_dir_all(&root);
    }
    let _ = std::fs::remove_dir_all(&reference);
}

#[test]
fn results_are_bit_identical_at_one_and_two_threads() {
    let mut ledgers = Vec::new();
    for threads in [1, 2] {
        let root = temp_root(&format!("threads-{threads}"));
        let opts = Options {
            root: root.clone(),
            only: vec![],
            mode: granchain::figures::Mode::Tiny,
            command: "it".into(),
            cache: None,
            keep_stale_cache: false,
        };
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| pipeline::run_figures(&opts, &|_| {}))
            .unwrap();
        ledgers.push(claims_of(&root));
        let _ = std::fs::remove_dir_all(&root);
    }
    // Option<f64> equality is bitwise for these finite values.
    assert_eq!(ledgers[0], ledgers[1]);
}

#[test]
fn runs_give_the_same_bits_whatever_their_order() {
    let specs: Vec<RunSpec> = [(2.0, 0.01), (2.5, 0.0), (3.0, 0.02)]
        .into_iter()
        .map(|(n, g)| {
            let mut s = RunSpec::new(n, g, 60.0);
            s.dt = 0.02;
            s.record_events = true;
            s
        })
        .collect();
    let forward: Vec<_> = specs.iter().map(|s| simulate(s).unwrap()).collect();
    let mut backward: Vec<_> = specs.iter().rev().map(|s| simulate(s).unwrap()).collect();
    backward.reverse();
    assert_eq!(forward, backward);
}

proptest! {
    // A fixed seed: every machine and every CI run draws the same 24 chains,
    // and a failure is reproduced by running the test again (no regressions
    // file is written into the repository).
    #![proptest_config(ProptestConfig {
        cases: 24,
        rng_seed: proptest::test_runner::RngSeed::Fixed(0x6772_616e),
        failure_persistence: None,
        .. ProptestConfig::default()
    })]
    #[test]
    fn random_chains_keep_the_energy_budget_and_the_momentum_law(
        n in 2.0f64..4.0,
        gamma in 0.0f64..0.1,
        struck in 1usize..20,
    ) {
        let mut s = RunSpec::new(n, gamma, 30.0);
        s.dt = 0.02;
        s.struck = struck;
        s.sample_interval = 0.2;
        let tr = simulate(&s).unwrap();
        let e0 = s.initial_energy();
        // Verlet's energy error is bounded by a multiple of (omega_max dt)^2 E0.
        let bound = 0.5 * (s.max_frequency() * s.dt).powi(2) * e0;
        for r in &tr.samples {
            let err = (r.energy + r.dissipated - e0).abs();
            prop_assert!(err <= bound, "t={} budget error {} > {}", r.t, err, bound);
            let exact = s.v0 * (-gamma * s.dt * (r.t / s.dt).round()).exp();
            prop_assert!((r.momentum - exact).abs() <= 1e-12 * exact, "t={} momentum {} vs {}", r.t, r.momentum, exact);
        }
    }
}
