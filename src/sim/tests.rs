//! Unit tests of the simulator's private parts: the AVX-512 and the portable
//! kernel side by side, bit for bit, and the run-time checks that validation
//! never lets a run reach. Everything else is tested through the public API in
//! tests/it/.

use super::events::{Minimum, Opening, Recorder};
use super::kernel::step_portable;
use super::law::{Harmonic, HertzLinear, HertzThreeHalves, Law};
use super::scheme::{Coeffs, StepContext, Window};
use super::step::{has_avx512, step};
use super::{simulate_unchecked, ForceLaw, RunSpec, SimError};

/// What a kernel run produced, as bits (so that -0.0 and 0.0 differ), with the
/// events in the order they were recorded.
#[derive(Debug, PartialEq)]
struct KernelBits {
    x: Vec<u64>,
    u: Vec<u64>,
    sums: Vec<u64>,
    ends: Vec<usize>,
    openings: Vec<(usize, u64, u64, u64)>,
    minima: Vec<(usize, u64, u64)>,
}

fn opening_bits(o: &Opening) -> (usize, u64, u64, u64) {
    (o.granule, o.step, o.t.to_bits(), o.v.to_bits())
}

fn minimum_bits(m: &Minimum) -> (usize, u64, u64) {
    (m.granule, m.t.to_bits(), m.v.to_bits())
}

/// A chain stepped by the dispatched kernel (`vector`) or the portable one. Its
/// lengths are not multiples of 8, so the scalar tail runs too. Without `grow`,
/// 203 granules with two pulses (so that contacts open inside blocks) and the
/// window spans the chain. With `grow`, 403 granules (more than the disturbance
/// reaches) and the window starts at the first two granules and grows as the
/// driver grows it, through block boundaries.
fn kernel_run<L: Law>(law: L, vector: bool, grow: bool, steps: u64) -> KernelBits {
    let len = if grow { 403 } else { 203 };
    let c = Coeffs::new(0.02, 0.03);
    let mut x = vec![0.0; len];
    let mut u = vec![0.0; len];
    u[0] = 1.0 / c.q;
    if !grow {
        u[100] = 0.7 / c.q;
    }
    let mut rec = Recorder::new(len, true);
    let mut win = Window::new(&mut x, &mut u, if grow { 1 } else { len - 1 });
    let (mut sums, mut ends) = (Vec::new(), Vec::new());
    for n in 0..steps {
        let ctx = StepContext::new(c, n);
        let s = if vector {
            step::<L, true>(law, &ctx, &mut win, &mut rec)
        } else {
            step_portable::<L, true>(law, &ctx, &mut win, &mut rec)
        };
        sums.push(s.to_bits());
        if grow && win.last_moved() && win.end + 1 < len {
            win.end += 1;
        }
        ends.push(win.end);
    }
    let bits = |v: &[f64]| v.iter().map(|a| a.to_bits()).collect();
    KernelBits {
        x: bits(&x),
        u: bits(&u),
        sums,
        ends,
        openings: rec.openings.iter().map(opening_bits).collect(),
        minima: rec.minima.iter().map(minimum_bits).collect(),
    }
}

/// Whether the vector kernel runs here; without it, both sides of the
/// comparison take the portable path, which must be said loudly, and is a
/// failure where GRANCHAIN_REQUIRE_AVX512=1 demands the comparison.
fn vector_kernel_available(test: &str) -> bool {
    if has_avx512() {
        return true;
    }
    let required = std::env::var("GRANCHAIN_REQUIRE_AVX512").is_ok_and(|v| v == "1");
    assert!(
        !required,
        "{test}: GRANCHAIN_REQUIRE_AVX512=1 but the AVX-512 kernel is unavailable here (CPU or GRANCHAIN_NO_AVX512)"
    );
    // Straight to stderr: the test harness captures eprintln! of passing tests.
    let line = format!("SKIP {test}: no AVX-512 kernel here, only the portable kernel ran\n");
    let _ = std::io::Write::write_all(&mut std::io::stderr(), line.as_bytes());
    false
}

fn assert_kernels_agree<L: Law>(law: L, name: &str, grow: bool) {
    let v = kernel_run(law, true, grow, 3000);
    let p = kernel_run(law, false, grow, 3000);
    assert!(
        !v.openings.is_empty() && !v.minima.is_empty(),
        "{name}: no events to compare"
    );
    if grow {
        // The window crossed many block boundaries without reaching the chain's
        // end, and events were recorded beyond the first blocks.
        let last = *v.ends.last().unwrap();
        assert!(
            v.ends[0] < 8 && last > 40 && last + 1 < 403,
            "{name}: window from {} to {last}",
            v.ends[0]
        );
        // (Behind a sphere pulse only the first contacts open, but every granule
        // it passes leaves a minimum.)
        assert!(
            v.minima.iter().any(|m| m.0 > 24),
            "{name}: no minimum past block 3"
        );
    }
    assert_eq!(v.ends, p.ends, "{name}: windows differ");
    assert_eq!(v.openings, p.openings, "{name}: openings differ");
    assert_eq!(v.minima, p.minima, "{name}: minima differ");
    assert_eq!(v.sums, p.sums, "{name}: sum w^2 differs");
    assert_eq!(v, p, "{name}: state differs");
}

#[test]
fn vector_and_portable_kernels_agree_to_the_last_bit() {
    if !vector_kernel_available("vector_and_portable_kernels_agree_to_the_last_bit") {
        return;
    }
    for grow in [false, true] {
        assert_kernels_agree(HertzLinear, "n = 2", grow);
        assert_kernels_agree(HertzThreeHalves, "n = 5/2", grow);
        assert_kernels_agree(Harmonic, "harmonic", grow);
    }
}

#[test]
fn the_update_flushes_values_below_the_smallest_normal() {
    // Far ahead of the pulse the precursor decays to the smallest doubles: every
    // stored value is either exactly 0 or normal, with either kernel.
    for vector in [false, true] {
        let r = kernel_run(HertzLinear, vector, true, 3000);
        for bits in r.x.iter().chain(&r.u) {
            let v = f64::from_bits(*bits);
            assert!(
                v == 0.0 || v.abs() >= f64::MIN_POSITIVE,
                "subnormal {v:e} stored"
            );
        }
        // The front did decay that far, so the rule was exercised.
        let x: Vec<f64> = r.x.iter().map(|b| f64::from_bits(*b)).collect();
        let end = *r.ends.last().unwrap();
        assert!(x[end - 1].abs() < 1e-290, "front {:e}", x[end - 1]);
    }
}

#[test]
fn a_diverging_run_stops_naming_step_time_and_granule() {
    let mut s = RunSpec::new(2.0, 0.0, 5000.0);
    s.law = ForceLaw::Harmonic;
    s.dt = 2.5; // omega_max dt = 5 > 2: Verlet is unstable and overflows
    s.sample_interval = 5000.0;
    match simulate_unchecked(&s, None) {
        Err(e @ SimError::NonFinite { step, t, granule }) => {
            assert!(step > 1 && (t - step as f64 * s.dt).abs() < 1e-9 && granule >= 1);
            let msg = e.to_string();
            assert!(
                msg.contains(&format!("step {step}"))
                    && msg.contains(&format!("granule {granule}")),
                "{msg}"
            );
        }
        other => panic!("expected NonFinite, got {other:?}"),
    }
}

#[test]
fn a_chain_whose_far_end_moves_stops_with_an_error() {
    let mut s = RunSpec::new(2.0, 0.0, 50.0);
    s.n_granules = Some(30);
    assert!(s.validate().is_err());
    match simulate_unchecked(&s, None) {
        Err(SimError::FarEndMoved { granule, .. }) => assert_eq!(granule, 30),
        other => panic!("expected FarEndMoved, got {other:?}"),
    }
}
