//! Unit tests of the simulator's private parts: the AVX-512 and the portable
//! kernel side by side, bit for bit, and the run-time checks that validation
//! never lets a run reach. Everything else is tested through the public API in
//! tests/it/.

use super::events::{Minimum, Opening, Peak, Recorder};
use super::kernel::step_portable;
use super::law::{Harmonic, HertzLinear, HertzThreeHalves, Law};
use super::makeup::{ChainArrays, ChainMakeup, Direction, FrictionProfile, MassProfile};
use super::scheme::{
    synchronise, Coeffs, Granules, HeteroArrays, StepContext, Synced, Uniform, Window,
};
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
    peaks: Vec<(usize, u64, u64)>,
}

fn opening_bits(o: &Opening) -> (usize, u64, u64, u64) {
    (o.granule, o.step, o.t.to_bits(), o.v.to_bits())
}

fn minimum_bits(m: &Minimum) -> (usize, u64, u64) {
    (m.granule, m.t.to_bits(), m.v.to_bits())
}

fn peak_bits(m: &Peak) -> (usize, u64, u64) {
    (m.granule, m.t.to_bits(), m.v.to_bits())
}

/// The time step and friction of the kernel runs.
const H: f64 = 0.02;
const GAMMA: f64 = 0.03;

fn chain_len(grow: bool) -> usize {
    if grow {
        403
    } else {
        203
    }
}

/// The step factors of a chain of the kernel runs' length with `makeup`.
fn hetero(makeup: ChainMakeup, grow: bool) -> HeteroArrays {
    let arrays = makeup.arrays(chain_len(grow), 1, GAMMA);
    HeteroArrays::new(&arrays, H)
}

/// The heterogeneous chains the kernels are compared on: a forward mass
/// taper with random friction, a backward radius taper, random masses.
fn hetero_makeups() -> [(&'static str, ChainMakeup); 3] {
    let taper = |direction, q| MassProfile::MassTaper { direction, q };
    [
        (
            "forward mass taper, random friction",
            ChainMakeup {
                masses: taper(Direction::Forward, 0.004),
                friction: FrictionProfile::Random { sigma: 0.8 },
                seed: Some(3),
            },
        ),
        (
            "backward radius taper",
            ChainMakeup {
                masses: MassProfile::RadiusTaper {
                    direction: Direction::Backward,
                    q: 0.003,
                },
                ..ChainMakeup::default()
            },
        ),
        (
            "random masses",
            ChainMakeup {
                masses: MassProfile::Random { sigma: 0.4 },
                seed: Some(11),
                ..ChainMakeup::default()
            },
        ),
    ]
}

/// A chain stepped by the dispatched kernel (`vector`) or the portable one. Its
/// lengths are not multiples of 8, so the scalar tail runs too. Without `grow`,
/// 203 granules with two pulses (so that contacts open inside blocks) and the
/// window spans the chain. With `grow`, 403 granules (more than the disturbance
/// reaches) and the window starts at the first two granules and grows as the
/// driver grows it, through block boundaries.
fn kernel_run<L: Law, G: Granules>(lc: (L, G), vector: bool, grow: bool, steps: u64) -> KernelBits {
    let len = chain_len(grow);
    let c = Coeffs::new(H, GAMMA);
    let q = |k: usize| lc.1.params().map_or(c.q, |p| p.q[k]);
    let mut x = vec![0.0; len];
    let mut u = vec![0.0; len];
    u[0] = 1.0 / q(0);
    if !grow {
        u[100] = 0.7 / q(100);
    }
    let mut rec = Recorder::new(len, true, true);
    let mut win = Window::new(&mut x, &mut u, if grow { 1 } else { len - 1 });
    let (mut sums, mut ends) = (Vec::new(), Vec::new());
    for n in 0..steps {
        let ctx = StepContext::new(c, n);
        let s = if vector {
            step::<L, G, true>(lc, &ctx, &mut win, &mut rec)
        } else {
            step_portable::<L, G, true>(lc, &ctx, &mut win, &mut rec)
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
        peaks: rec.peaks.iter().map(peak_bits).collect(),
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

fn assert_kernels_agree<L: Law, G: Granules>(lc: (L, G), name: &str, grow: bool) {
    let v = kernel_run(lc, true, grow, 3000);
    let p = kernel_run(lc, false, grow, 3000);
    assert!(
        !v.openings.is_empty() && !v.minima.is_empty() && !v.peaks.is_empty(),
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
    assert_eq!(v.peaks, p.peaks, "{name}: peaks differ");
    assert_eq!(v.sums, p.sums, "{name}: sum w^2 differs");
    assert_eq!(v, p, "{name}: state differs");
}

#[test]
fn vector_and_portable_kernels_agree_to_the_last_bit() {
    if !vector_kernel_available("vector_and_portable_kernels_agree_to_the_last_bit") {
        return;
    }
    for grow in [false, true] {
        assert_kernels_agree((HertzLinear, Uniform), "n = 2", grow);
        assert_kernels_agree((HertzThreeHalves, Uniform), "n = 5/2", grow);
        assert_kernels_agree((Harmonic, Uniform), "harmonic", grow);
    }
}

#[test]
fn vector_and_portable_kernels_agree_to_the_last_bit_on_heterogeneous_chains() {
    let test = "vector_and_portable_kernels_agree_to_the_last_bit_on_heterogeneous_chains";
    if !vector_kernel_available(test) {
        return;
    }
    for grow in [false, true] {
        for (name, makeup) in hetero_makeups() {
            let p = hetero(makeup, grow);
            assert_kernels_agree((HertzLinear, &p), &format!("n = 2, {name}"), grow);
            assert_kernels_agree((HertzThreeHalves, &p), &format!("n = 5/2, {name}"), grow);
            assert_kernels_agree((Harmonic, &p), &format!("harmonic, {name}"), grow);
        }
    }
}

#[test]
fn the_heterogeneous_path_with_unit_parameters_gives_the_uniform_bits() {
    // Unit masses and prefactors with one friction coefficient through the
    // heterogeneous path: every operation on positions and velocities is the
    // uniform one (a product with 1 is exact), so the state and the events
    // have the same bits with either kernel. Only the sum of w^2 differs (it
    // carries the weights there).
    let unit = ChainMakeup {
        masses: MassProfile::MassTaper {
            direction: Direction::Forward,
            q: 0.0,
        },
        ..ChainMakeup::default()
    };
    for grow in [false, true] {
        let p = hetero(unit, grow);
        for vector in [false, true] {
            let mut a = kernel_run((HertzThreeHalves, Uniform), vector, grow, 2000);
            let mut b = kernel_run((HertzThreeHalves, &p), vector, grow, 2000);
            assert!(!a.openings.is_empty() && !a.peaks.is_empty());
            a.sums.clear();
            b.sums.clear();
            assert_eq!(a, b, "vector {vector}, grow {grow}");
        }
    }
}

#[test]
fn the_update_flushes_values_below_the_smallest_normal() {
    // Far ahead of the pulse the precursor decays to the smallest doubles: every
    // stored value is either exactly 0 or normal, with either kernel.
    let chains: Vec<Option<HeteroArrays>> = std::iter::once(None)
        .chain(hetero_makeups().map(|(_, m)| Some(hetero(m, true))))
        .collect();
    let runs = chains.iter().flat_map(|chain| {
        [false, true].map(|vector| match chain {
            None => kernel_run((HertzLinear, Uniform), vector, true, 3000),
            Some(p) => kernel_run((HertzLinear, p), vector, true, 3000),
        })
    });
    for r in runs {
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

/// One step of the dispatched kernel (`vector`) or the portable one on a
/// chain given by its arrays, from positions `x` and half-step velocities
/// `u`, with friction `gamma`; returns the new `u`.
fn one_step(arrays: &ChainArrays, (x, u): (&[f64], &[f64]), h: f64, vector: bool) -> Vec<f64> {
    let p = HeteroArrays::new(arrays, h);
    let (mut x, mut u) = (x.to_vec(), u.to_vec());
    let mut rec = Recorder::default();
    let end = x.len() - 1;
    let mut win = Window::new(&mut x, &mut u, end);
    let ctx = StepContext::new(Coeffs::new(h, 0.0), 0);
    if vector {
        step::<HertzThreeHalves, _, false>((HertzThreeHalves, &p), &ctx, &mut win, &mut rec);
    } else {
        step_portable::<HertzThreeHalves, _, false>(
            (HertzThreeHalves, &p),
            &ctx,
            &mut win,
            &mut rec,
        );
    }
    u
}

/// The chain's contact energy `sum a_k d_k^n / n` at positions `x`, as the
/// driver's synchronisation forms it.
fn contact_energy(arrays: &ChainArrays, x: &[f64], h: f64) -> f64 {
    let p = HeteroArrays::new(arrays, h);
    let mut out = Synced::zeros(x.len());
    let u = vec![0.0; x.len()];
    let c = Coeffs::new(h, 0.0);
    let (_, totals) = synchronise((HertzThreeHalves, &p), &c, (x, &u), x.len() - 1, &mut out);
    totals.potential
}

#[test]
fn the_force_on_each_granule_is_minus_the_derivative_of_the_contact_energy() {
    // A backward radius taper of 19 granules (so that a whole block of eight
    // runs in the vector kernel before the scalar front), every contact
    // compressed, at rest, gamma = 0: one step gives u_k = h F_k / m_k exactly
    // up to rounding (w = u + h/(2 m_k) F_k, u' = w + h/(2 m_k) F_k). F_k
    // must be -dU/dx_k of the contact energy U = sum a_k d_k^n / n that the
    // synchronisation reports, with the prefactors a_k != 1 in both.
    let makeup = ChainMakeup {
        masses: MassProfile::RadiusTaper {
            direction: Direction::Backward,
            q: 0.15,
        },
        ..ChainMakeup::default()
    };
    let len = 19;
    let arrays = makeup.arrays(len, 1, 0.0);
    assert!(arrays.prefactors.iter().all(|&a| a > 1.0));
    // Positions decreasing along the chain: overlaps 0.02 .. 0.2.
    let mut x = vec![0.0; len];
    for k in (0..len - 1).rev() {
        x[k] = x[k + 1] + 0.02 + 0.01 * k as f64;
    }
    let u = vec![0.0; len];
    let h = 1e-3;
    for vector in [false, true] {
        let un = one_step(&arrays, (&x, &u), h, vector);
        for k in 0..len {
            let force = arrays.masses[k] * un[k] / h;
            let eps = 1e-6;
            let shifted = |s: f64| {
                let mut y = x.clone();
                y[k] += s;
                contact_energy(&arrays, &y, h)
            };
            let fd = -(shifted(eps) - shifted(-eps)) / (2.0 * eps);
            // Central differences: truncation ~ eps^2 V''' ~ 1e-12 and
            // rounding ~ 1e-16 U / eps ~ 1e-10 (U ~ 0.1); forces are >= 1e-3.
            assert!(
                (fd - force).abs() <= 1e-8 + 1e-7 * force.abs(),
                "vector {vector}, granule {k}: force {force} vs -dU/dx {fd}"
            );
        }
    }
}

/// A collision of granule 1 (mass 1, velocity 1) with granule 2 at rest, as
/// the kernel steps it at time step `h` (no friction): the contact
/// opening's time and both velocities once they separate.
fn two_body(arrays: &ChainArrays, h: f64) -> (f64, [f64; 2]) {
    let p = HeteroArrays::new(arrays, h);
    let c = Coeffs::new(h, 0.0);
    let (mut x, mut u) = (vec![0.0; 2], vec![1.0 / p.q[0], 0.0]);
    let mut rec = Recorder::new(2, false, false);
    let mut win = Window::new(&mut x, &mut u, 1);
    let mut index = 0;
    while rec.openings.is_empty() {
        let ctx = StepContext::new(c, index);
        step::<HertzThreeHalves, _, true>((HertzThreeHalves, &p), &ctx, &mut win, &mut rec);
        index += 1;
        assert!(index < 10_000_000, "the contact never opened");
    }
    let t = rec.openings[0].t;
    let mut out = Synced::zeros(2);
    synchronise((HertzThreeHalves, &p), &c, (&x, &u), 1, &mut out);
    (t, [out.v[0], out.v[1]])
}

#[test]
fn a_two_granule_collision_matches_the_binary_collision_closed_form() {
    use crate::theory::bca::Collision;
    // Unequal masses and a prefactor != 1: a lighter and a heavier granule
    // struck, and the radius taper's own pair (m_2 = 1.4^3, a = sqrt(2.8/2.4)).
    let taper = ChainMakeup {
        masses: MassProfile::RadiusTaper {
            direction: Direction::Backward,
            q: 0.4,
        },
        ..ChainMakeup::default()
    }
    .arrays(2, 1, 0.0);
    let custom = |m2: f64, a: f64| ChainArrays {
        masses: vec![1.0, m2],
        prefactors: vec![a],
        gammas: vec![0.0, 0.0],
    };
    for arrays in [custom(0.6, 1.0), custom(1.7, 0.8), taper] {
        let (m2, a) = (arrays.masses[1], arrays.prefactors[0]);
        let bca = Collision::new(2.5, 1.0, m2, a, 1.0).unwrap();
        let out = bca.velocities();
        let errors = |h: f64| {
            let (t, v) = two_body(&arrays, h);
            [
                (t - bca.duration()).abs() / bca.duration(),
                (v[0] - out.striker).abs(),
                (v[1] - out.struck).abs(),
            ]
        };
        let steps = [0.02, 0.01, 0.005].map(errors);
        for pair in steps.windows(2) {
            // The duration converges cleanly at second order: each halving
            // of h divides its error by 4 (3 to 5).
            let ratio = pair[0][0] / pair[1][0];
            assert!(
                (3.0..5.0).contains(&ratio),
                "m2 = {m2}, a = {a}: duration errors {:e} -> {:e}",
                pair[0][0],
                pair[1][0]
            );
        }
        for (e, h) in steps.iter().zip([0.02, 0.01, 0.005]) {
            // The velocities handed on are second order too, but the step in
            // which the contact opens (a force d^(3/2) switching off) adds an
            // error whose size depends on where in the step the opening falls:
            // measured 0.001 to 0.012 h^2 over h = 0.04 .. 0.0025; the bound
            // 0.02 h^2 is that envelope.
            assert!(
                e[1] < 0.02 * h * h && e[2] < 0.02 * h * h && e[0] < 0.2 * h * h,
                "m2 = {m2}, a = {a}, h = {h}: errors (duration, striker, struck) {e:?}"
            );
        }
    }
}
