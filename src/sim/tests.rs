//! Unit tests of the simulator's private parts: the AVX-512 and the portable
//! kernel side by side, bit for bit, and the run-time checks that validation
//! never lets a run reach. Everything else is tested through the public API in
//! tests/it/.

use super::events::{Minimum, OpenMargin, Opening, Peak, Recorder};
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
    // The driver's filter in front of the vector kernel's opening test, with
    // this run's margin (the portable kernel tests every contact).
    let mass = |k: usize| lc.1.params().map_or(1.0, |p| p.mass[k]);
    let energy = 0.5 * (mass(0) + if grow { 0.0 } else { 0.49 * mass(100) });
    let min_mass = (0..len).map(mass).fold(f64::INFINITY, f64::min);
    rec.set_open_margin(OpenMargin::new(steps as f64 * H, energy, min_mass));
    let mut win = Window::new(&mut x, &mut u, if grow { 1 } else { len - 1 });
    let (mut sums, mut ends) = (Vec::new(), Vec::new());
    for n in 0..steps {
        let s = kernel_step(lc, &StepContext::new(c, n), (&mut win, &mut rec), vector);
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
        openings: rec.openings.list.iter().map(opening_bits).collect(),
        minima: rec.minima.iter().map(minimum_bits).collect(),
        peaks: rec.peaks.iter().map(peak_bits).collect(),
    }
}

/// One step with events by the dispatched kernel (`vector`) or the portable
/// one.
fn kernel_step<L: Law, G: Granules>(
    lc: (L, G),
    ctx: &StepContext,
    (win, rec): (&mut Window, &mut Recorder),
    vector: bool,
) -> f64 {
    if vector {
        step::<L, G, true>(lc, ctx, win, rec)
    } else {
        step_portable::<L, G, true>(lc, ctx, win, rec)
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

/// A chain of [`MIXED_LEN`] granules stepped with the opening test and no
/// velocity tracking, by the dispatched or the portable kernel: compressed
/// over granules 0..600 (every contact closed, but for the kicks at 127/128
/// and 400/401, which open contacts), apart over 600..900 with velocities that
/// close and reopen gaps (blocks none of whose contacts may have been closed,
/// whose contacts then close), and at rest beyond (touching, zero overlap).
/// Longer than the masked front, so that the blocks behind it are reached.
fn mixed_chain_run<L: Law, G: Granules>(lc: (L, G), vector: bool) -> KernelBits {
    let len = MIXED_LEN;
    let c = Coeffs::new(H, GAMMA);
    let mut x = vec![0.0; len];
    for k in 1..len {
        let d = match k - 1 {
            0..600 => 0.02,
            600..900 => -0.005,
            _ => 0.0,
        };
        x[k] = x[k - 1] - d;
    }
    let mut u: Vec<f64> = (0..len)
        .map(|k| match k {
            0..600 => 1e-3 * (k as f64).sin(),
            600..900 => 0.05 * (0.7 * k as f64).sin(),
            _ => 0.0,
        })
        .collect();
    (u[127], u[128]) = (-0.4, 0.4);
    (u[400], u[401]) = (-0.4, 0.4);
    let mut rec = Recorder::new(len, false, false);
    // The filter's margin as the driver forms it, from this chain's energy
    // and lightest granule (the portable kernel has no filter: a margin too
    // small would show as openings the vector kernel missed).
    let p = lc.1.params();
    let mass = |k: usize| p.map_or(1.0, |p| p.mass[k]);
    let prefactor = |k: usize| p.map_or(1.0, |p| p.prefactor.as_slice()[k]);
    let kinetic: f64 = (0..len).map(|k| 0.5 * mass(k) * u[k] * u[k]).sum();
    let contact: f64 = (0..len - 1)
        .map(|k| prefactor(k) * lc.0.potential(x[k] - x[k + 1]))
        .sum();
    let min_mass = (0..len).map(mass).fold(f64::INFINITY, f64::min);
    let margin = OpenMargin::new(MIXED_STEPS as f64 * H, kinetic + contact, min_mass);
    rec.set_open_margin(margin);
    let mut win = Window::new(&mut x, &mut u, len - 1);
    let mut sums = Vec::new();
    for n in 0..MIXED_STEPS {
        let s = kernel_step(lc, &StepContext::new(c, n), (&mut win, &mut rec), vector);
        sums.push(s.to_bits());
    }
    let bits = |v: &[f64]| v.iter().map(|a| a.to_bits()).collect();
    KernelBits {
        x: bits(&x),
        u: bits(&u),
        sums,
        ends: vec![len - 1],
        openings: rec.openings.list.iter().map(opening_bits).collect(),
        minima: Vec::new(),
        peaks: Vec::new(),
    }
}

/// Longer than the masked front (`scheme::SQUARE_FRONT`) and the chain's
/// three parts, and not a multiple of 8.
const MIXED_LEN: usize = 1503;
const MIXED_STEPS: u64 = 1000;

#[test]
fn the_opening_test_without_tracking_gives_the_portable_bits() {
    if !vector_kernel_available("the_opening_test_without_tracking_gives_the_portable_bits") {
        return;
    }
    let random = ChainMakeup {
        masses: MassProfile::Random { sigma: 0.4 },
        seed: Some(11),
        ..ChainMakeup::default()
    };
    let p = HeteroArrays::new(&random.arrays(MIXED_LEN, 1, GAMMA), H);
    let check = |name: &str, v: KernelBits, w: KernelBits| {
        // Openings at each kick, and of contacts that were apart at first.
        let opened = |lo: usize, hi: usize| v.openings.iter().any(|o| (lo..hi).contains(&o.0));
        assert!(
            opened(122, 132) && opened(395, 405) && opened(620, 880),
            "{name}: openings missing (at 127: {}, at 400: {}, apart at first: {})",
            opened(122, 132),
            opened(395, 405),
            opened(620, 880)
        );
        assert_eq!(v.openings, w.openings, "{name}: openings differ");
        assert_eq!(v.sums, w.sums, "{name}: sum w^2 differs");
        assert_eq!(v, w, "{name}: state differs");
    };
    let cyl = |vector| mixed_chain_run((HertzLinear, Uniform), vector);
    check("n = 2", cyl(true), cyl(false));
    let hetero = |vector| mixed_chain_run((HertzLinear, &p), vector);
    check("n = 2, random masses", hetero(true), hetero(false));
    let sph = |vector| mixed_chain_run((HertzThreeHalves, Uniform), vector);
    check("n = 5/2", sph(true), sph(false));
    let harm = |vector| mixed_chain_run((Harmonic, Uniform), vector);
    check("harmonic", harm(true), harm(false));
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
    while rec.openings.list.is_empty() {
        let ctx = StepContext::new(c, index);
        step::<HertzThreeHalves, _, true>((HertzThreeHalves, &p), &ctx, &mut win, &mut rec);
        index += 1;
        assert!(index < 10_000_000, "the contact never opened");
    }
    let t = rec.openings.list[0].t;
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

// ---------------------------------------------------------------------------
// The AVX-512 code's own forms against the portable ones, bit for bit: the
// square root (`sim::sqrt`) against `f64::sqrt`, the n = 5/2 force against the
// law, the uniform chain's synchronisation against the generic one.
#[cfg(target_arch = "x86_64")]
mod vector_forms {
    use super::*;

    /// SplitMix64: a fixed stream of random bits, so that every run tests the same
    /// values.
    struct Bits(u64);

    impl Bits {
        fn next(&mut self) -> u64 {
            self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            z ^ (z >> 31)
        }
        /// A double with biased exponent `e` and a random significand.
        fn with_exponent(&mut self, e: u64) -> f64 {
            f64::from_bits(e << 52 | self.next() >> 12)
        }
        /// A double uniform in (0, 1].
        fn unit(&mut self) -> f64 {
            ((self.next() >> 11) + 1) as f64 / (1u64 << 53) as f64
        }
    }

    /// The double `k` steps from positive `x` (negative `k`: below).
    fn step_by(x: f64, k: i64) -> f64 {
        f64::from_bits((x.to_bits() as i64 + k) as u64)
    }

    fn biased_exponent(x: f64) -> u64 {
        x.to_bits() >> 52 & 0x7ff
    }

    /// `sim::sqrt` on `xs` (each in its range) against `f64::sqrt`, bit for bit;
    /// returns how many values were compared.
    fn check_sqrt(xs: &[f64], what: &str) -> usize {
        for block in xs.chunks(8) {
            let mut x = [1.0; 8];
            x[..block.len()].copy_from_slice(block);
            // SAFETY: the caller checked that the CPU has AVX-512.
            let got = unsafe { crate::sim::sqrt::sqrt_lanes(&x) };
            for (xj, gj) in x.iter().zip(got) {
                assert!(
                    gj.to_bits() == xj.sqrt().to_bits(),
                    "{what}: sqrt({xj:e}) = {gj:e}, f64::sqrt gives {:e}",
                    xj.sqrt()
                );
            }
        }
        xs.len()
    }

    /// Values near the hard cases of rounding a square root: the squares `m^2` of
    /// doubles `m` (exact for a short `m`), and the squares of midpoints `m + U/2`
    /// (`U` the gap after `m`), whose roots come closest to a midpoint; each with
    /// the doubles up to `reach` steps on either side.
    fn near_squares_and_midpoints(rng: &mut Bits, count: usize, reach: i64) -> Vec<f64> {
        let (lo, hi) = (
            biased_exponent(crate::sim::sqrt::MIN.sqrt()) + 1,
            biased_exponent(crate::sim::sqrt::MAX.sqrt()) - 1,
        );
        let mut out = Vec::new();
        for i in 0..count {
            let e = lo + rng.next() % (hi - lo);
            let mut m = rng.with_exponent(e);
            if i % 2 == 0 {
                // 26 significant bits: m^2 is exact.
                m = f64::from_bits(m.to_bits() & !((1u64 << 27) - 1));
            }
            let gap = step_by(m, 1) - m;
            // (m + U/2)^2 = m^2 + m U + U^2/4; m U is exact.
            for centre in [m * m, m.mul_add(m, m * gap)] {
                out.extend((-reach..=reach).map(|k| step_by(centre, k)));
            }
        }
        out
    }

    /// The doubles whose square roots come closest to a midpoint between two
    /// doubles, the hardest cases of rounding a square root. In `[1, 4)`, with
    /// `U = 2^-52` the gap of the roots `[1, 2)`, a midpoint is `N U / 2` for an
    /// odd `N` in `(2^53, 2^54)`, and a double is `K 2^(Q - 106)` for `K` in
    /// `[2^52, 2^53)` (`Q = 54` in `[1, 2)`, 55 in `[2, 4)`). So `x = K 2^(Q-106)`
    /// with `K 2^Q - N^2 = D` for a small `D` has a root within `|D| 2^-55 U` of
    /// the midpoint `N U / 2`: `N` is a square root of `-D` modulo `2^Q`, found by
    /// Hensel lifting (one exists for `-D = 1 mod 8`). Every `D` with
    /// `|D| < 2^12`, both signs; then each such `x` times powers of 4 across the
    /// range (exact, and the same rounding problem).
    fn near_midpoints_exactly() -> Vec<f64> {
        use crate::sim::sqrt::{MAX, MIN};
        let mut unit = Vec::new();
        for q in [54u32, 55] {
            let modulus = 1u128 << q;
            for d in (-(1i64 << 12)..(1 << 12)).filter(|d| (-d).rem_euclid(8) == 1) {
                let a = (-(d as i128)).rem_euclid(modulus as i128) as u128;
                // r^2 = a modulo 2^(i+1) after step i.
                let mut r: u128 = 1;
                for i in 3..q {
                    if (r * r).wrapping_sub(a) >> i & 1 == 1 {
                        r += 1 << (i - 1);
                    }
                }
                let half = modulus / 2;
                let roots = [
                    r,
                    modulus - r,
                    (r + half) % modulus,
                    (modulus + half - r) % modulus,
                ];
                for n in roots {
                    if !(n > 1 << 53 && n < 1 << 54 && n % 2 == 1) {
                        continue;
                    }
                    let sq = (n * n) as i128 + d as i128;
                    assert_eq!(sq % modulus as i128, 0, "D = {d}: not a root");
                    let k = (sq / modulus as i128) as u64;
                    if (1 << 52..1 << 53).contains(&k) {
                        unit.push(k as f64 * 2f64.powi(q as i32 - 106));
                    }
                }
            }
        }
        assert!(unit.len() > 1000, "only {} hard cases", unit.len());
        let mut out = Vec::new();
        for &x in &unit {
            let mut p = x;
            while p / 4.0 >= MIN {
                p /= 4.0;
            }
            while p <= MAX {
                out.push(p);
                p *= 4.0 * 4.0 * 4.0;
            }
        }
        out
    }

    #[test]
    fn the_fast_square_root_rounds_correctly() {
        if !vector_kernel_available("the_fast_square_root_rounds_correctly") {
            return;
        }
        use crate::sim::sqrt::{MAX, MIN};
        let mut rng = Bits(0x5eed);
        let mut n = 0;
        // Every exponent of the range, random significands and the extreme ones.
        let mut xs = Vec::new();
        for e in biased_exponent(MIN)..=biased_exponent(MAX) {
            xs.extend((0..5000).map(|_| rng.with_exponent(e)));
            for m in [0, 1, 2, (1 << 52) - 2, (1 << 52) - 1] {
                xs.push(f64::from_bits(e << 52 | m));
            }
        }
        n += check_sqrt(&xs, "every exponent");
        // The overlaps of the runs: uniform in (0, 1.5], and log-uniform down to 2^-60.
        let xs: Vec<f64> = (0..1_000_000).map(|_| 1.5 * rng.unit()).collect();
        n += check_sqrt(&xs, "uniform overlaps");
        let xs: Vec<f64> = (0..1_000_000)
            .map(|_| 1.5 * (-60.0 * rng.unit() * std::f64::consts::LN_2).exp())
            .collect();
        n += check_sqrt(&xs, "log-uniform overlaps");
        // Squares, midpoints' squares and their neighbours.
        n += check_sqrt(
            &near_squares_and_midpoints(&mut rng, 200_000, 3),
            "near squares and midpoints",
        );
        n += check_sqrt(&near_midpoints_exactly(), "closest to midpoints");
        // The binade edges of the root (x near 4^k and 2 * 4^k) and the range's ends.
        let mut xs = Vec::new();
        for e in (biased_exponent(MIN)..=biased_exponent(MAX)).step_by(1) {
            let p = f64::from_bits(e << 52);
            xs.extend((-4..=4).map(|k| step_by(p, k)));
        }
        xs.retain(|&x| (MIN..=MAX).contains(&x));
        n += check_sqrt(&xs, "powers of two");
        assert!(n > 10_000_000, "only {n} values compared");
    }

    /// The premise of `sim::sqrt`'s proof: `vrsqrt14pd` is within 2^-14 of
    /// `1/sqrt(x)`, measured over a fine grid of significands of both exponent
    /// parities (the approximation depends on nothing else). Then the
    /// significands where it is worst are checked at every exponent of the range.
    #[test]
    fn rsqrt14_meets_its_error_bound_and_its_worst_cases_round_correctly() {
        if !vector_kernel_available("rsqrt14_meets_its_error_bound") {
            return;
        }
        use crate::sim::sqrt::{MAX, MIN};
        let grid: Vec<f64> = (0..3u64 << 20)
            .map(|i| 1.0 + i as f64 * (1.0 / (1u64 << 20) as f64))
            .collect();
        let mut worst: Vec<(f64, f64)> = Vec::new();
        for block in grid.chunks(8) {
            let x: [f64; 8] = block.try_into().expect("whole blocks");
            // SAFETY: the CPU has AVX-512 (checked above).
            let y = unsafe { crate::sim::sqrt::rsqrt14_lanes(&x) };
            for (xj, yj) in x.iter().zip(y) {
                // Rounding adds at most 2^-52 to an error near 2^-14.
                let err = (yj * xj.sqrt() - 1.0).abs();
                worst.push((err, *xj));
            }
        }
        worst.sort_by(|a, b| b.0.total_cmp(&a.0));
        let max = worst[0].0;
        assert!(
            max < 2f64.powi(-14),
            "rsqrt14 error {max:e} at {}",
            worst[0].1
        );
        // The approximation is not much better than its bound, so its worst cases
        // are the proof's worst cases.
        assert!(max > 2f64.powi(-15), "rsqrt14 error only {max:e}");
        let mut xs = Vec::new();
        for &(_, x) in &worst[..2000] {
            let mut p = x;
            while p / 4.0 >= MIN {
                p /= 4.0;
            }
            while p <= MAX {
                xs.extend((-2..=2).map(|k| step_by(p, k)));
                p *= 4.0;
            }
        }
        xs.retain(|&x| (MIN..=MAX).contains(&x));
        assert!(check_sqrt(&xs, "rsqrt14's worst significands") > 1_000_000);
    }

    /// The AVX-512 kernel's n = 5/2 force against the portable law, bit for bit,
    /// for blocks that mix every kind of overlap: closed contacts in the fast
    /// square root's range, open ones (negative, zeros of both signs), values at
    /// and beyond the range's ends and the subnormal boundary, subnormals,
    /// infinities and NaN. All exponents, both signs. The mask of closed
    /// contacts too, with either test first (`simd::three_halves`).
    #[test]
    fn the_vector_three_halves_force_matches_the_portable_law() {
        if !vector_kernel_available("the_vector_three_halves_force_matches_the_portable_law") {
            return;
        }
        use crate::sim::sqrt::{MAX, MIN};
        let mut rng = Bits(0xf0ce);
        let special = [
            0.0,
            -0.0,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            -f64::NAN,
            f64::MIN_POSITIVE,
            step_by(f64::MIN_POSITIVE, -1),
            step_by(f64::MIN_POSITIVE, 1),
            f64::from_bits(1),
            f64::MAX,
            MIN,
            step_by(MIN, -1),
            step_by(MIN, 1),
            MAX,
            step_by(MAX, -1),
            step_by(MAX, 1),
            -1.0,
            1.0,
        ];
        let draw = |rng: &mut Bits| -> f64 {
            let (kind, pick) = (rng.next() % 4, rng.next());
            match kind {
                0 => special[(pick % special.len() as u64) as usize],
                1 => -rng.with_exponent(pick % 2047),
                2 => rng.with_exponent(pick % 2047),
                _ => 1.5 * rng.unit(),
            }
        };
        let law = HertzThreeHalves;
        let mut blocks: Vec<[f64; 8]> = (0..200_000)
            .map(|_| std::array::from_fn(|_| draw(&mut rng)))
            .collect();
        // Blocks of one kind only: every lane in the range (the fast path), and
        // every lane open (the skip).
        blocks.extend((0..20_000).map(|_| std::array::from_fn(|_| 1.5 * rng.unit())));
        blocks.extend((0..2047).map(|e| std::array::from_fn(|_| rng.with_exponent(e))));
        blocks.push([-0.5; 8]);
        // Closed blocks with one overlap just outside the software root's
        // range, in every lane: they must take `vsqrtpd`.
        let outside = [
            f64::INFINITY,
            f64::MAX,
            step_by(MAX, 1),
            step_by(MIN, -1),
            f64::MIN_POSITIVE,
            f64::from_bits(1),
        ];
        for x in outside {
            blocks.extend((0..8).map(|j| std::array::from_fn(|i| if i == j { x } else { 1.0 })));
        }
        // Closed contacts in the range beside open ones (a frictionless wake),
        // which take `vsqrtpd` in both kinds of block.
        let mixed_at = blocks.len();
        blocks.extend((0..20_000).map(|_| {
            std::array::from_fn(|_| match rng.next() % 3 {
                0 => 1.5 * rng.unit(),
                1 => -1.5 * rng.unit(),
                _ => [0.0, -0.0, f64::NAN, -f64::NAN][(rng.next() % 4) as usize],
            })
        }));
        let mut fast = 0;
        let mut mixed = 0;
        for (i, d) in blocks.iter().enumerate() {
            // Both kinds of block of the kernel, `vsqrtpd` and the software
            // root, with either test first.
            // SAFETY: the CPU has AVX-512 (checked above).
            let got = unsafe {
                use crate::sim::simd::three_halves_lanes as lanes_of;
                [
                    ((false, false), lanes_of::<false, false>(d)),
                    ((true, false), lanes_of::<true, false>(d)),
                    ((false, true), lanes_of::<false, true>(d)),
                    ((true, true), lanes_of::<true, true>(d)),
                ]
            };
            for ((soft, range_first), (lanes, closed)) in got {
                let want_closed = (0..8).fold(0u8, |m, j| m | (u8::from(d[j] > 0.0) << j));
                assert_eq!(
                    closed, want_closed,
                    "closed contacts of {d:?} (software root: {soft}, range test first: {range_first})"
                );
                for (dj, gj) in d.iter().zip(lanes) {
                    let want = law.force(*dj);
                    assert!(
                        gj.to_bits() == want.to_bits(),
                        "force({dj:e}) = {gj:e} (software root: {soft}, range test first: {range_first}), the portable law gives {want:e}"
                    );
                }
            }
            fast += d.iter().all(|x| (MIN..=MAX).contains(x)) as usize;
            let closed = d.iter().filter(|&&x| x > 0.0).count();
            // Open: not closed (NaN included).
            let open = d.len() - closed;
            mixed += (i >= mixed_at && closed > 0 && open > 0) as usize;
        }
        assert!(fast > 20_000, "only {fast} blocks took the fast path");
        assert!(
            mixed > 19_000,
            "only {mixed} blocks mixed closed and open contacts"
        );
    }

    /// The vector synchronisation of the uniform chain (`simd::synchronise_uniform`,
    /// which `synchronise` takes on this CPU) against the generic one, array by
    /// array and bit for bit, for each law with a vector form. Every other
    /// position is 0, so the overlaps take the drawn values and their
    /// negatives exactly: all exponents, each threshold of the energies,
    /// kinetic energy and `w^2` and the doubles either side of it, zeros of
    /// both signs, infinities and NaN (compared as NaN). Where both contacts of a granule are open
    /// and gamma = 0, `v = w = u` exactly, so the velocities' thresholds are hit
    /// too. Chains from one granule up (no block at all) to a thousand.
    #[test]
    fn the_vector_synchronisation_matches_the_generic_one() {
        if !vector_kernel_available("the_vector_synchronisation_matches_the_generic_one") {
            return;
        }
        use crate::sim::ftz::SQUARE_MIN;
        use crate::sim::law::{ENERGY_MIN_2, ENERGY_MIN_5_2};
        use crate::sim::scheme::KINETIC_MIN;
        let mut rng = Bits(0x5e7c);
        let mut special = vec![0.0, -0.0, f64::INFINITY, f64::NAN, 1.0];
        for t in [ENERGY_MIN_2, ENERGY_MIN_5_2, KINETIC_MIN, SQUARE_MIN] {
            special.extend([t, step_by(t, -1), step_by(t, 1)]);
        }
        let draw = |rng: &mut Bits| -> f64 {
            let (kind, pick) = (rng.next() % 8, rng.next());
            let sign = if rng.next() & 1 == 0 { 1.0 } else { -1.0 };
            match kind {
                0 | 1 => sign * special[pick as usize % special.len()],
                2 | 3 => sign * rng.with_exponent(400 + pick % 250),
                _ => sign * rng.unit(),
            }
        };
        for case in 0..80 {
            let len = if case < 24 { case + 1 } else { 1003 };
            let x: Vec<f64> = (0..len)
                .map(|k| if k % 2 == 0 { draw(&mut rng) } else { 0.0 })
                .collect();
            let u: Vec<f64> = (0..len).map(|_| draw(&mut rng)).collect();
            let end = len - 1 - (case % 9).min(len - 1);
            let c = Coeffs::new(0.01, if case % 2 == 0 { 0.0 } else { 0.05 });
            let both = |lc: &dyn Fn(&mut Synced, bool)| {
                let (mut fast, mut generic) = (Synced::zeros(len), Synced::zeros(len));
                lc(&mut fast, true);
                lc(&mut generic, false);
                for (name, a, b) in [
                    ("v", &fast.v, &generic.v),
                    ("contact", &fast.contact, &generic.contact),
                    ("kinetic", &fast.kinetic, &generic.kinetic),
                    ("w2", &fast.w2, &generic.w2),
                ] {
                    for k in 0..=end {
                        // A NaN as a NaN: neither side fixes its sign or payload
                        // (which operand's NaN an add passes on), and a run stops
                        // at a non-finite state.
                        let same =
                            a[k].to_bits() == b[k].to_bits() || a[k].is_nan() && b[k].is_nan();
                        assert!(
                            same,
                            "case {case}: {name}[{k}] = {:e}, the generic synchronisation gives {:e}",
                            a[k],
                            b[k]
                        );
                    }
                }
            };
            fn run<L: Law>(
                law: L,
                c: &Coeffs,
                xu: (&[f64], &[f64]),
                end: usize,
                out: &mut Synced,
                fast: bool,
            ) {
                if fast {
                    synchronise((law, Uniform), c, xu, end, out);
                } else {
                    super::super::scheme::synchronise_granules((law, Uniform), c, xu, end, out);
                }
            }
            both(&|out, fast| run(HertzLinear, &c, (&x, &u), end, out, fast));
            both(&|out, fast| run(HertzThreeHalves, &c, (&x, &u), end, out, fast));
            both(&|out, fast| run(Harmonic, &c, (&x, &u), end, out, fast));
        }
    }
}

/// The opening filter's margin: `2^-44 (4 t_end V + 1)`, `V` the largest
/// speed the initial energy allows, and off once positions leave the premise.
#[test]
fn the_opening_filter_margin_follows_its_bound_and_turns_off_outside_it() {
    let m = OpenMargin::new(1000.0, 0.5, 1.0);
    assert_eq!(m.position_bound, 4001.0);
    assert_eq!(m.tau, 4001.0 * 2f64.powi(-44));
    // Lighter granules move faster: V = sqrt(2 E / m_min).
    let light = OpenMargin::new(1000.0, 0.5, 0.25);
    assert_eq!(light.position_bound, 8001.0);
    assert_eq!(m.checked(2000.0), m, "inside the premise |x| <= X/2");
    assert_eq!(m.checked(2001.0), OpenMargin::OFF, "outside it");
    assert_eq!(m.checked(f64::NAN), OpenMargin::OFF, "a NaN position");
    assert_eq!(OpenMargin::OFF.checked(1e300), OpenMargin::OFF);
    assert_eq!(OpenMargin::new(f64::MAX, 0.5, 1.0), OpenMargin::OFF);
}

/// The fused sums of `observe::Parts` against one plain pass per sum, each
/// from -0.0 as iterator sums are, bit for bit: the pulse's tail at the start,
/// inside and at the end of the chain, unit and given masses, and sums of
/// zeros of both signs.
#[test]
fn the_fused_totals_equal_one_pass_per_sum() {
    use super::observe::{pulse_tail, Parts};
    let n = 97;
    let mut seed = 7u64;
    let mut draw = move || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.3
    };
    let mut cases: Vec<Vec<f64>> = Vec::new();
    // Peak late with a long positive run before it; peak first; peak last.
    cases.push(
        (0..n)
            .map(|k| if k < 10 { -0.1 } else { 0.01 * k as f64 })
            .collect(),
    );
    cases.push((0..n).map(|k| if k == 0 { 2.0 } else { draw() }).collect());
    cases.push((0..n).map(|_| draw()).collect());
    cases.push(vec![-0.0; n]);
    for v in &cases {
        let kinetic: Vec<f64> = v.iter().map(|x| 0.5 * x * x).collect();
        let contact: Vec<f64> = (0..n)
            .map(|k| if k % 3 == 0 { -0.0 } else { draw().abs() })
            .collect();
        let extra: Vec<f64> = (0..n).map(|_| draw().abs()).collect();
        let mass: Vec<f64> = (0..n).map(|_| 1.0 + draw()).collect();
        for (end, masses) in [
            (n - 1, None),
            (n - 1, Some(&mass[..])),
            (40, Some(&mass[..])),
        ] {
            let parts = Parts {
                v,
                kinetic: &kinetic,
                contact: &contact,
                mass: masses,
                extra: Some(&extra),
                end,
            };
            let (x_sum, t) = parts.totals();
            let r = 0..=end;
            let mut k_max = 0;
            for k in r.clone() {
                if v[k] > v[k_max] {
                    k_max = k;
                }
            }
            let tail = pulse_tail(v, k_max);
            let sum = |xs: &[f64]| xs.iter().fold(-0.0, |a, b| a + b);
            let momentum: f64 = r
                .clone()
                .map(|k| masses.map_or(v[k], |m| m[k] * v[k]))
                .fold(-0.0, |a, b| a + b);
            let bits = |x: f64| x.to_bits();
            assert_eq!(t.k_max, k_max);
            assert_eq!(t.pulse_tail, tail);
            assert_eq!(bits(t.v_max), bits(v[k_max]));
            assert_eq!(bits(t.kinetic), bits(sum(&kinetic[r.clone()])));
            assert_eq!(bits(t.potential), bits(sum(&contact[r.clone()])));
            assert_eq!(bits(t.momentum), bits(momentum));
            assert_eq!(bits(t.pulse_kinetic), bits(sum(&kinetic[tail..=end])));
            let from = tail.saturating_sub(1);
            assert_eq!(bits(t.pulse_potential), bits(sum(&contact[from..=end])));
            assert_eq!(
                bits(x_sum),
                bits(extra[r.clone()].iter().fold(0.0, |a, b| a + b))
            );
        }
    }
}

/// Reference values, one plain scan each, for the lane-wise maxima.
fn scan_first_max(v: &[f64]) -> (usize, f64) {
    let (mut k_max, mut v_max) = (0, f64::NEG_INFINITY);
    for (k, &vk) in v.iter().enumerate() {
        if vk > v_max {
            (k_max, v_max) = (k, vk);
        }
    }
    (k_max, v_max)
}

/// Lists with ties, zeros of both signs, infinities and NaN at lengths 1-24,
/// around one and two stretches of 32 and a few long ones; and fixed lists
/// whose first maximum lies only in the values after the last whole stretch
/// of 32, or that hold no value above -inf across whole stretches.
fn maxima_cases() -> Vec<Vec<f64>> {
    let pool = [
        0.0,
        -0.0,
        1.0,
        -1.0,
        2.5,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NAN,
        1e-300,
    ];
    let mut seed = 0x9e37_79b9_7f4a_7c15u64;
    let mut pick = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        seed
    };
    // A zero tie whose lane maximum is +0 and whose first zero is -0 (index 2,
    // lane 2; +0 at index 33, lane 1 of the 32, which the lanes meet first):
    // the value returned must be the first zero's.
    let mut tie = vec![-1.0; 64];
    (tie[2], tie[33]) = (-0.0, 0.0);
    let mut cases = vec![Vec::new(), tie];
    // (length, the maximum's index, its value, every other value)
    let nan = f64::NAN;
    for (len, at, x, rest) in [
        (33, 32, 1.0, -1.0),
        (65, 64, 0.0, -1.0),
        (64, 40, 2.5, nan),
        (70, 69, -0.0, -1.0),
    ] {
        let mut v = vec![rest; len];
        v[at] = x;
        cases.push(v);
    }
    cases.extend([
        vec![f64::NAN; 64],
        vec![f64::NEG_INFINITY; 33],
        vec![-0.0; 40],
    ]);
    for len in (1..=24).chain([31, 32, 33, 63, 64, 65, 100, 1000, 4097]) {
        for _ in 0..200 {
            let narrow = pick() % 4;
            cases.push(
                (0..len)
                    .map(|_| pool[(pick() % (3 + 2 * narrow + 1).min(pool.len() as u64)) as usize])
                    .collect(),
            );
        }
    }
    cases
}

/// `observe::first_max` (lane-wise maximum, then its first occurrence)
/// against one scan that keeps the first value above all before it: the same
/// index and the same bits, `-0.0` or `0.0` as the scan found it.
#[test]
fn the_first_maximum_is_the_scans() {
    for v in maxima_cases() {
        let (k, m) = super::observe::first_max(&v);
        let (k0, m0) = scan_first_max(&v);
        assert_eq!((k, m.to_bits()), (k0, m0.to_bits()), "first_max of {v:?}");
    }
}

/// The driver's `max_abs` against a plain fold of `|x|`, NaN for any NaN.
#[test]
fn the_largest_magnitude_is_the_folds() {
    for v in maxima_cases() {
        let want = if v.iter().any(|x| x.is_nan()) {
            f64::NAN
        } else {
            v.iter().fold(0.0, |m: f64, x| m.max(x.abs()))
        };
        let got = super::max_abs(&v);
        assert!(
            got.to_bits() == want.to_bits() || (got.is_nan() && want.is_nan()),
            "max_abs of {v:?}: {got:e}, the fold gives {want:e}"
        );
    }
}
