//! The simulator tested by the laws it must obey: energy budget, the discrete
//! momentum law, force = -dV/d(overlap), second-order convergence, exact
//! skipping of granules at rest, and agreement with a plain scalar reference
//! integrator written here. (The two kernels are compared bit for bit in the
//! library's own unit tests, src/sim/tests.rs, which see the portable kernel.)

use granchain::sim::law::{
    Harmonic, HertzGeneral, HertzLinear, HertzQuadratic, HertzThreeHalves, Law,
};
use granchain::sim::{simulate, ForceLaw, RunSpec, SimError};

/// The scalar reference path: the scheme of `sim::scheme` written the plain way
/// (separate passes, every granule every step, `powf` for every exponent), in
/// flush-to-zero arithmetic throughout (`sim::ftz`), to check the fast kernels
/// against.
mod reference {
    use granchain::sim::ftz::{add, flush, mul, sub};
    use granchain::sim::{ForceLaw, RunSpec, SimError};

    fn force(law: ForceLaw, n: f64, d: f64) -> f64 {
        match law {
            ForceLaw::Harmonic => d,
            ForceLaw::Hertz if d > 0.0 => flush(d.powf(n - 1.0)),
            ForceLaw::Hertz => 0.0,
        }
    }

    fn accelerations(spec: &RunSpec, x: &[f64], a: &mut [f64]) {
        a.fill(0.0);
        for k in 0..x.len() - 1 {
            let g = force(spec.law, spec.n, sub(x[k], x[k + 1]));
            a[k] = sub(a[k], g);
            a[k + 1] = add(a[k + 1], g);
        }
    }

    /// Positions and velocities at `t_end`, integrating every granule every
    /// step with the leapfrog form of D(h/2) K(h/2) X(h) K(h/2) D(h/2).
    pub fn integrate(spec: &RunSpec) -> Result<(Vec<f64>, Vec<f64>), SimError> {
        spec.validate()?;
        let l = spec.granules();
        let (h, hh) = (spec.dt, 0.5 * spec.dt);
        let q = (-0.5 * spec.gamma * h).exp();
        let q2 = q * q;
        let mut x = vec![0.0; l];
        // u holds the half-step velocities u_{n-1/2}; a_0 = 0 at the start.
        let mut u = vec![0.0; l];
        let mut a = vec![0.0; l];
        u[spec.struck - 1] = spec.v0 / q;
        for _ in 0..spec.steps() {
            accelerations(spec, &x, &mut a);
            for k in 0..l {
                let w = add(u[k], mul(hh, a[k]));
                u[k] = add(mul(q2, w), mul(hh, a[k]));
            }
            for k in 0..l {
                x[k] = add(x[k], mul(h, u[k]));
            }
        }
        accelerations(spec, &x, &mut a);
        let v = (0..l).map(|k| mul(q, add(u[k], mul(hh, a[k])))).collect();
        Ok((x, v))
    }
}

/// Every double of the form m 2^e for the mantissas and the exponents around
/// the subnormal range that flush-to-zero arithmetic must get right.
fn near_the_subnormal_range() -> Vec<f64> {
    let mut out = vec![0.0, -0.0, 1.0, -3.5, f64::MIN_POSITIVE, -f64::MIN_POSITIVE];
    for e in (-1080..-940).chain(-560..-480).chain([-100, -1, 0, 7]) {
        for m in [1.0, 1.25, 1.5, 1.999_999_999_999_999_8] {
            let v = m * 2f64.powi(e / 2) * 2f64.powi(e - e / 2);
            if v != 0.0 && v.abs() >= f64::MIN_POSITIVE {
                out.extend([v, -v]);
            }
        }
    }
    out
}

/// An operation, and the same operation with its result scaled by `s` (a power
/// of two), formed where it is far from the subnormal range.
type Op = (fn(f64, f64) -> f64, fn(f64, f64, f64) -> f64);

const OPS: [(&str, Op); 4] = [
    ("add", (|a, b| a + b, |a, b, s| a * s + b * s)),
    ("sub", (|a, b| a - b, |a, b, s| a * s - b * s)),
    (
        "mul",
        (
            |a, b| a * b,
            |a, b, s| {
                if a.abs() <= b.abs() {
                    (a * s) * b
                } else {
                    a * (b * s)
                }
            },
        ),
    ),
    ("div", (|a, b| a / b, |a, b, s| (a * s) / b)),
];

/// The flush-to-zero rule as x86 processors apply it: the result rounded
/// with unbounded exponent (here: formed at a scale of 2^600), a zero of its
/// sign where that is below the smallest normal.
fn ftz_of((op, scaled): Op, a: f64, b: f64) -> f64 {
    let ieee = op(a, b);
    if ieee.is_nan() || ieee.abs() >= 2f64.powi(-1000) {
        return ieee;
    }
    let s = 2f64.powi(600);
    let r = scaled(a, b, s);
    if r.abs() < f64::MIN_POSITIVE * s {
        0.0f64.copysign(r)
    } else {
        r / s
    }
}

#[test]
fn flush_to_zero_operations_are_ieee_with_subnormals_set_to_zero() {
    use granchain::sim::ftz;
    let vals = near_the_subnormal_range();
    let mut flushed = 0;
    for &a in &vals {
        for &b in &vals {
            let got = [
                ftz::add(a, b),
                ftz::sub(a, b),
                ftz::mul(a, b),
                ftz::div(a, b),
            ];
            for ((name, op), got) in OPS.into_iter().zip(got) {
                let want = ftz_of(op, a, b);
                // Same bits (NaN only where IEEE gives NaN), never a subnormal.
                assert!(
                    got.to_bits() == want.to_bits() || (got.is_nan() && want.is_nan()),
                    "{name}({a:e}, {b:e}) = {got:e}, flush-to-zero gives {want:e}"
                );
                flushed += usize::from(op.0(a, b) != 0.0 && want == 0.0);
            }
        }
        let sq = ftz::square(a);
        let want = ftz_of(OPS[2].1, a, a).abs();
        assert_eq!(sq.to_bits(), want.to_bits(), "square({a:e})");
    }
    // The grid does reach into the subnormal range.
    assert!(flushed > 1000, "only {flushed} results were flushed");
}

fn spec(n: f64, gamma: f64, t_end: f64, dt: f64) -> RunSpec {
    let mut s = RunSpec::new(n, gamma, t_end);
    s.dt = dt;
    s.sample_interval = 0.5;
    s
}

/// Largest |E + W - E0| over the samples of a run.
fn budget_error(s: &RunSpec) -> f64 {
    let tr = simulate(s).unwrap();
    let e0 = s.initial_energy();
    tr.samples
        .iter()
        .map(|r| (r.energy + r.dissipated - e0).abs())
        .fold(0.0, f64::max)
}

#[test]
fn energy_is_conserved_without_friction_to_order_dt2() {
    for n in [2.0, 2.5] {
        let e1 = budget_error(&spec(n, 0.0, 200.0, 0.04));
        let e2 = budget_error(&spec(n, 0.0, 200.0, 0.02));
        // Verlet's energy error is bounded and O(dt^2): at dt = 0.04 it is of
        // order (omega dt)^2 / 8 ~ 1e-3 of E0 at worst; halving dt divides it by
        // 4 (3 to 5 allows for the error's own oscillation).
        assert!(e1 < 2e-3, "n={n}: energy error {e1} at dt=0.04");
        let ratio = e1 / e2;
        assert!(
            (3.0..5.0).contains(&ratio),
            "n={n}: error ratio {ratio} under dt halving ({e1} -> {e2})"
        );
    }
}

#[test]
fn energy_budget_closes_with_friction_to_order_dt2() {
    for n in [2.0, 2.5] {
        let e1 = budget_error(&spec(n, 0.05, 100.0, 0.04));
        let e2 = budget_error(&spec(n, 0.05, 100.0, 0.02));
        assert!(e1 < 2e-3, "n={n}: budget error {e1}");
        let ratio = e1 / e2;
        assert!(
            (3.0..5.0).contains(&ratio),
            "n={n}: budget ratio {ratio} ({e1} -> {e2})"
        );
    }
}

#[test]
fn friction_removes_energy_with_the_right_sign() {
    let tr = simulate(&spec(2.0, 0.02, 100.0, 0.02)).unwrap();
    let last = tr.samples.last().unwrap();
    assert!(last.dissipated > 0.0 && last.energy < 0.5);
    // At small gamma t the energy follows e^{-gamma t} to O(gamma t) corrections
    // only through the pulse shape: within 5 % at gamma t = 2.
    let ratio = last.energy / (0.5 * (-0.02f64 * 100.0).exp());
    assert!((ratio - 1.0).abs() < 0.05, "E e^(gamma t)/E0 = {ratio}");
}

#[test]
fn momentum_follows_the_discrete_decay_law_exactly() {
    for n in [2.0, 2.5, 3.0, 3.7] {
        let gamma = 0.03;
        let s = spec(n, gamma, 200.0, 0.01);
        let tr = simulate(&s).unwrap();
        for r in &tr.samples {
            let steps = (r.t / s.dt).round();
            // P_n = q^(2n) P_0 with q^2 = e^{-gamma dt}: internal forces cancel in
            // pairs and the damping is the exact flow. Only rounding is left.
            let exact = s.v0 * (-gamma * s.dt * steps).exp();
            let rel = (r.momentum - exact).abs() / exact;
            assert!(
                rel < 1e-12,
                "n={n} t={}: momentum {} vs {exact} (rel {rel:e})",
                r.t,
                r.momentum
            );
        }
    }
}

fn check_force<L: Law>(law: L, n: f64, two_sided: bool) {
    for &d in &[1e-3, 0.05, 0.3, 0.9, 1.7] {
        let eps = 1e-6 * d;
        let fd = (law.potential(d + eps) - law.potential(d - eps)) / (2.0 * eps);
        let f = law.force(d);
        // Central differences: truncation ~ eps^2 V''' and rounding ~ 1e-16 V/eps.
        assert!(
            (fd - f).abs() <= 1e-7 * f.abs().max(1e-12),
            "n={n} d={d}: -dV/dd {fd} vs force {f}"
        );
        let expected = d.powf(n - 1.0);
        assert!(
            (f - expected).abs() <= 1e-14 * expected,
            "n={n} d={d}: force {f} vs d^(n-1) {expected}"
        );
    }
    let neg = law.force(-0.3);
    if two_sided {
        assert_eq!(neg, -0.3);
    } else {
        assert_eq!(neg, 0.0, "n={n}: an open contact exerts no force");
        assert_eq!(law.potential(-0.3), 0.0);
    }
}

#[test]
fn force_is_minus_the_derivative_of_the_potential() {
    check_force(HertzLinear, 2.0, false);
    check_force(HertzThreeHalves, 2.5, false);
    check_force(HertzQuadratic, 3.0, false);
    check_force(HertzGeneral { n: 3.7 }, 3.7, false);
    check_force(HertzGeneral { n: 2.2 }, 2.2, false);
    check_force(Harmonic, 2.0, true);
}

fn final_state(n: f64, gamma: f64, t_end: f64, dt: f64) -> (Vec<f64>, Vec<f64>) {
    let mut s = spec(n, gamma, t_end, dt);
    s.n_granules = Some(s.default_granules());
    s.snapshot_times = vec![t_end];
    let tr = simulate(&s).unwrap();
    let snap = tr.snapshots.last().unwrap().clone();
    (snap.x, snap.v)
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    let l = a.len().max(b.len());
    (0..l)
        .map(|k| (a.get(k).copied().unwrap_or(0.0) - b.get(k).copied().unwrap_or(0.0)).abs())
        .fold(0.0, f64::max)
}

#[test]
fn second_order_convergence_under_dt_halving() {
    for (n, gamma) in [(2.0, 0.0), (2.0, 0.05), (2.5, 0.0), (2.5, 0.05)] {
        let t_end = 40.0;
        let (x1, v1) = final_state(n, gamma, t_end, 0.02);
        let (x2, v2) = final_state(n, gamma, t_end, 0.01);
        let (x3, v3) = final_state(n, gamma, t_end, 0.005);
        // Positions are compared over the forward pulse. Behind it, in the n = 2
        // wake, granules graze each other again and again, and every contact
        // event through the kink of max(d, 0) adds an error whose sign depends on
        // where in the step it falls: there positions converge irregularly
        // (successive ratios 9.6 then 2.2 at dt = 0.04 .. 0.005), velocities do not.
        let (_, tail) = granchain::sim::observe::pulse_split(&v3, v3.len() - 1);
        let p = |x: &[f64]| x[tail.min(x.len())..].to_vec();
        for (name, a, b, c) in [
            ("v", v1.clone(), v2.clone(), v3.clone()),
            ("x (pulse)", p(&x1), p(&x2), p(&x3)),
        ] {
            let ratio = max_diff(&a, &b) / max_diff(&b, &c);
            // Second order: successive differences shrink by 2^2 = 4; 3.3 to 4.7
            // accepts observed orders 1.7 to 2.2.
            assert!(
                (3.3..4.7).contains(&ratio),
                "n={n} gamma={gamma} {name}: convergence ratio {ratio}"
            );
        }
    }
}

#[test]
fn skipping_granules_at_rest_is_exact_and_matches_the_reference() {
    for (n, gamma) in [(2.0, 0.01), (2.5, 0.02), (3.0, 0.0), (2.7, 0.01)] {
        let t_end = 60.0;
        let mut s = spec(n, gamma, t_end, 0.02);
        s.n_granules = Some(s.default_granules());
        s.snapshot_times = vec![t_end];
        let tr = simulate(&s).unwrap();
        let snap = tr.snapshots.last().unwrap();
        let (xr, vr) = reference::integrate(&s).unwrap();
        let scale = vr.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let dx = max_diff(&snap.x, &xr);
        let dv = max_diff(&snap.v, &vr);
        // Same scheme, different evaluation order: only rounding differs.
        assert!(
            dx < 1e-12 && dv < 1e-12 * scale,
            "n={n}: fast vs reference dx={dx:e} dv={dv:e}"
        );
        // Granules never reached are exactly at rest.
        assert!(xr[snap.x.len()..].iter().all(|&v| v == 0.0));
    }
}

fn rel_l2(a: &[f64], b: &[f64]) -> f64 {
    let l = a.len().max(b.len());
    let get = |v: &[f64], k: usize| v.get(k).copied().unwrap_or(0.0);
    let num: f64 = (0..l).map(|k| (get(a, k) - get(b, k)).powi(2)).sum();
    let den: f64 = (0..l).map(|k| get(b, k).powi(2)).sum();
    (num / den).sqrt()
}

#[test]
fn fast_kernel_agrees_with_reference_over_a_long_run() {
    for n in [2.0, 2.5] {
        let mut s = spec(n, 0.01, 400.0, 0.02);
        s.n_granules = Some(s.default_granules());
        s.snapshot_times = vec![400.0];
        let tr = simulate(&s).unwrap();
        let snap = tr.snapshots.last().unwrap();
        let (xr, vr) = reference::integrate(&s).unwrap();
        let dx = rel_l2(&snap.x, &xr);
        let dv = rel_l2(&snap.v, &vr);
        // 20000 steps of the same scheme in another evaluation order: relative
        // rounding differences stay below 1e-12 in the l2 norm.
        assert!(
            dx < 1e-12 && dv < 1e-12,
            "n={n}: relative l2 differences dx={dx:e} dv={dv:e}"
        );
    }
}

#[test]
fn a_chain_too_short_is_rejected_and_the_shortest_legal_one_never_feels_its_end() {
    let mut s = spec(2.0, 0.0, 100.0, 0.02);
    s.n_granules = Some(50);
    match s.validate() {
        Err(SimError::InvalidParameter { name, .. }) => assert_eq!(name, "n_granules"),
        other => panic!("expected a length error, got {other:?}"),
    }
    // The harmonic chain's precursor reaches furthest. At the shortest length
    // validation accepts, the run must neither stop with FarEndMoved nor feel
    // the far end: it gives the same bits as on a chain twice as long.
    let mut h = spec(2.0, 0.0, 30.0, 0.02);
    h.law = ForceLaw::Harmonic;
    h.snapshot_times = vec![30.0];
    h.n_granules = Some(h.min_granules());
    let short = simulate(&h).expect("the shortest legal chain runs to t_end");
    h.n_granules = Some(2 * h.min_granules());
    let long = simulate(&h).unwrap();
    assert!(short.stats.reached < h.min_granules());
    assert_eq!(short.stats, long.stats);
    let bits = |tr: &granchain::sim::Trace| -> Vec<u64> {
        let snap = &tr.snapshots[0];
        let e = tr.samples.iter().map(|r| r.energy);
        snap.x
            .iter()
            .chain(&snap.v)
            .copied()
            .chain(e)
            .map(f64::to_bits)
            .collect()
    };
    assert_eq!(bits(&short), bits(&long));
}

#[test]
fn contact_openings_are_located_inside_the_step() {
    let mut s = spec(2.0, 0.0, 100.0, 0.01);
    s.record_events = true;
    let tr = simulate(&s).unwrap();
    assert!(!tr.openings.is_empty());
    for o in &tr.openings {
        let t_step = o.step as f64 * s.dt;
        assert!(
            o.t > t_step - s.dt && o.t <= t_step + 1e-12,
            "opening at {} outside step {}",
            o.t,
            o.step
        );
    }
    // The first granule is ejected backwards.
    let first = tr.openings.iter().find(|o| o.granule == 1).unwrap();
    assert!(first.v < 0.0);
}

/// A run keeping each contact's first two openings records exactly those of
/// the run that keeps every opening, bit for bit and in the same order, and
/// changes nothing else; zero is refused, naming the parameter. Frictionless
/// spheres: the contacts behind the pulse rattle open and shut, many times.
#[test]
fn keeping_the_first_openings_of_each_contact_keeps_exactly_those() {
    let mut every = spec(2.5, 0.0, 300.0, 0.01);
    every.record_events = true;
    every.record_minima = true;
    let mut first_two = every.clone();
    first_two.openings_per_contact = Some(2);
    let (a, b) = (simulate(&every).unwrap(), simulate(&first_two).unwrap());
    let mut seen = std::collections::HashMap::new();
    let expected: Vec<_> = a
        .openings
        .iter()
        .filter(|o| {
            let c = seen.entry(o.granule).or_insert(0);
            *c += 1;
            *c <= 2
        })
        .map(|o| (o.granule, o.step, o.t.to_bits(), o.v.to_bits()))
        .collect();
    let got: Vec<_> = b
        .openings
        .iter()
        .map(|o| (o.granule, o.step, o.t.to_bits(), o.v.to_bits()))
        .collect();
    assert!(
        a.openings.len() > 4 * got.len() && seen.values().any(|&c| c > 2),
        "the frictionless sphere run should rattle: {} openings of {} contacts",
        a.openings.len(),
        seen.len()
    );
    assert_eq!(got, expected);
    assert_eq!(a.minima, b.minima);
    assert_eq!(a.samples, b.samples);
    let mut zero = every.clone();
    zero.openings_per_contact = Some(0);
    match simulate(&zero) {
        Err(SimError::InvalidParameter { name, .. }) => assert_eq!(name, "openings_per_contact"),
        other => panic!("expected an invalid openings_per_contact, got {other:?}"),
    }
}

/// Right-hand side of eq:motion_rescaled for an independent integrator.
fn rhs(n: f64, gamma: f64, x: &[f64], v: &[f64], dx: &mut [f64], dv: &mut [f64]) {
    let l = x.len();
    for k in 0..l {
        dx[k] = v[k];
        dv[k] = -gamma * v[k];
    }
    for k in 0..l - 1 {
        let d = x[k] - x[k + 1];
        if d > 0.0 {
            let f = d.powf(n - 1.0);
            dv[k] -= f;
            dv[k + 1] += f;
        }
    }
}

/// Classical fourth-order Runge-Kutta, written here only as an independent check.
fn rk4(n: f64, gamma: f64, l: usize, t_end: f64, h: f64) -> (Vec<f64>, Vec<f64>) {
    let mut x = vec![0.0; l];
    let mut v = vec![0.0; l];
    v[0] = 1.0;
    let steps = (t_end / h).round() as usize;
    let (mut k1x, mut k1v, mut k2x, mut k2v) =
        (vec![0.0; l], vec![0.0; l], vec![0.0; l], vec![0.0; l]);
    let (mut k3x, mut k3v, mut k4x, mut k4v) =
        (vec![0.0; l], vec![0.0; l], vec![0.0; l], vec![0.0; l]);
    let (mut xt, mut vt) = (vec![0.0; l], vec![0.0; l]);
    for _ in 0..steps {
        rhs(n, gamma, &x, &v, &mut k1x, &mut k1v);
        for k in 0..l {
            xt[k] = x[k] + 0.5 * h * k1x[k];
            vt[k] = v[k] + 0.5 * h * k1v[k];
        }
        rhs(n, gamma, &xt, &vt, &mut k2x, &mut k2v);
        for k in 0..l {
            xt[k] = x[k] + 0.5 * h * k2x[k];
            vt[k] = v[k] + 0.5 * h * k2v[k];
        }
        rhs(n, gamma, &xt, &vt, &mut k3x, &mut k3v);
        for k in 0..l {
            xt[k] = x[k] + h * k3x[k];
            vt[k] = v[k] + h * k3v[k];
        }
        rhs(n, gamma, &xt, &vt, &mut k4x, &mut k4v);
        for k in 0..l {
            x[k] += h / 6.0 * (k1x[k] + 2.0 * k2x[k] + 2.0 * k3x[k] + k4x[k]);
            v[k] += h / 6.0 * (k1v[k] + 2.0 * k2v[k] + 2.0 * k3v[k] + k4v[k]);
        }
    }
    (x, v)
}

#[test]
fn the_scheme_converges_to_an_independent_runge_kutta_solution() {
    for (n, gamma) in [(2.0, 0.02), (2.5, 0.02)] {
        let t_end = 40.0;
        let run = |dt: f64| {
            let mut s = spec(n, gamma, t_end, dt);
            s.n_granules = Some(RunSpec::new(n, gamma, t_end).default_granules());
            s.snapshot_times = vec![t_end];
            simulate(&s).unwrap().snapshots.pop().unwrap()
        };
        let l = RunSpec::new(n, gamma, t_end).default_granules();
        // RK4 at dt = 0.0025 is far more accurate than the scheme at 0.01 and
        // 0.005 (fourth order against second), so it serves as the reference.
        let (_, vr) = rk4(n, gamma, l, t_end, 0.0025);
        let vs = vr.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let e1 = max_diff(&run(0.01).v, &vr) / vs;
        let e2 = max_diff(&run(0.005).v, &vr) / vs;
        // The scheme's error against the independent solution must itself be
        // second order (ratio 4 under halving; 3.3 to 4.7 as in the convergence
        // test) and small.
        let ratio = e1 / e2;
        assert!(
            (3.3..4.7).contains(&ratio),
            "n={n}: error ratio {ratio} ({e1:e} -> {e2:e})"
        );
        assert!(
            e2 < 1e-4,
            "n={n}: relative velocity error {e2:e} at dt = 0.005"
        );
    }
}

/// `RunSpec::reach` as first written: a linear scan for the first k whose
/// linear-chain tail bound falls below the smallest double.
fn reach_by_scan(s: &RunSpec) -> usize {
    let t = s.t_end;
    let pulse = s.speed_bound() * t + 8.0 * t.cbrt() + 16.0;
    let floor = -750.0 - s.v0.abs().max(1.0).ln();
    let ln_t = t.max(1.0).ln();
    let ln_fact =
        |m: f64| m * m.ln() - m + 0.5 * (2.0 * std::f64::consts::PI * m).ln() + 1.0 / (12.0 * m);
    let mut k = 1.0f64;
    while 2.0 * k * ln_t - ln_fact(2.0 * k) > floor {
        k += 1.0;
    }
    pulse.max(k + 4.0).ceil() as usize
}

#[test]
fn the_reach_is_found_by_bisection_as_by_the_scan_and_fast_for_any_end_time() {
    for n in [2.0, 2.5, 6.0] {
        for v0 in [1.0, 0.3, 50.0] {
            for t in [
                0.01,
                0.5,
                1.0,
                7.3,
                20.0,
                150.0,
                1000.0,
                2857.142857142857,
                20000.0,
                1e5,
            ] {
                let mut s = RunSpec::new(n, 0.0, t);
                s.v0 = v0;
                assert_eq!(s.reach(), reach_by_scan(&s), "n={n} v0={v0} t={t}");
            }
        }
    }
    // The scan would take ~1e12 steps here; the bisection answers at once, so
    // validation of an absurd end time is immediate.
    let s = RunSpec::new(2.0, 0.0, 1e12);
    assert!(s.reach() as f64 > 1.3e12);
}

#[test]
fn the_memory_estimate_counts_state_recorder_snapshots_and_samples() {
    let mut s = RunSpec::new(2.0, 0.01, 100.0);
    s.n_granules = Some(1_000_000);
    s.snapshot_times = vec![10.0, 50.0, 100.0];
    s.record_events = true;
    s.record_minima = true;
    let m = s.memory_estimate();
    // 8 doubles per granule of state; two history doubles and 2 bits for minima;
    // x and v per snapshot; one sample (and one stop) per time unit.
    assert_eq!(m.state, 32_000_000);
    assert_eq!(m.recorder, 16_250_000);
    assert_eq!(m.snapshots, 48_000_000);
    let per_sample = std::mem::size_of::<granchain::sim::Sample>() as u64 + 8;
    assert_eq!(m.samples, (100 + 2 + 3) * per_sample);
    let total = m.total();
    assert!(s.check_memory(total).is_ok());
    match s.check_memory(total - 1) {
        Err(SimError::NotEnoughMemory { needed, available }) => {
            assert_eq!((needed, available), (m, total - 1));
        }
        other => panic!("expected NotEnoughMemory, got {other:?}"),
    }
}
