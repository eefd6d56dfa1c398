//! Heterogeneous chains (masses, contact prefactors, per-granule friction)
//! tested by the laws they must obey: energy conservation at gamma = 0 to
//! order dt^2, the exact discrete momentum law with per-granule friction, the
//! unit-radius taper giving the uniform chain's bits, and a uniform spec
//! serialising exactly as before chains had a make-up. (The two kernels on
//! heterogeneous chains, force = -dV/d(overlap) with prefactors and the
//! two-granule collision against `theory::bca` are library unit tests,
//! src/sim/tests.rs, which reach the kernel itself.)

use granchain::sim::{
    simulate, ChainMakeup, Direction, FrictionProfile, MassProfile, RunSpec, Snapshot, Trace,
};

fn mass_taper(direction: Direction, q: f64) -> ChainMakeup {
    ChainMakeup {
        masses: MassProfile::MassTaper { direction, q },
        ..ChainMakeup::default()
    }
}

fn radius_taper(direction: Direction, q: f64) -> ChainMakeup {
    ChainMakeup {
        masses: MassProfile::RadiusTaper { direction, q },
        ..ChainMakeup::default()
    }
}

fn random_masses(sigma: f64, seed: u64) -> ChainMakeup {
    ChainMakeup {
        masses: MassProfile::Random { sigma },
        seed: Some(seed),
        ..ChainMakeup::default()
    }
}

/// A sphere chain (n = 5/2) with `chain`'s make-up, of the default length,
/// or for a forward taper (which derives none) the uniform chain's.
fn spec(chain: ChainMakeup, gamma: f64, t_end: f64, dt: f64) -> RunSpec {
    let mut s = RunSpec::new(2.5, gamma, t_end);
    s.dt = dt;
    s.sample_interval = 0.5;
    if chain.forward_taper() {
        s.n_granules = Some(s.default_granules());
    }
    s.chain = chain;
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
fn a_uniform_spec_serialises_and_reads_exactly_as_before_chains_had_a_make_up() {
    // The cache key hashes this string: a uniform spec (the default make-up,
    // no peaks) must give the bytes it gave before `chain` and `record_peaks`
    // existed, so that every cached uniform run keeps its key.
    let mut s = RunSpec::new(2.5, 0.01, 2000.0);
    s.dt = 0.02;
    s.sample_interval = 0.5;
    s.snapshot_times = vec![100.0, 200.0];
    s.record_events = true;
    s.record_minima = true;
    let before = r#"{"n":2.5,"gamma":0.01,"dt":0.02,"t_end":2000.0,"n_granules":null,"struck":1,"v0":1.0,"law":"hertz","sample_interval":0.5,"snapshot_times":[100.0,200.0],"record_events":true,"record_minima":true}"#;
    assert_eq!(serde_json::to_string(&s).unwrap(), before);
    let back: RunSpec = serde_json::from_str(before).unwrap();
    assert_eq!(back, s);
    // A make-up other than the uniform one is part of the key.
    s.chain = random_masses(0.3, 5);
    let json = serde_json::to_string(&s).unwrap();
    assert!(
        json.ends_with(r#""chain":{"masses":{"profile":"random","sigma":0.3},"seed":5}}"#),
        "{json}"
    );
    let back: RunSpec = serde_json::from_str(&json).unwrap();
    assert_eq!(back, s);
}

#[test]
fn energy_is_conserved_on_tapered_and_random_chains_without_friction_to_order_dt2() {
    let chains = [
        (
            "backward radius taper",
            radius_taper(Direction::Backward, 0.02),
        ),
        ("forward mass taper", mass_taper(Direction::Forward, 0.005)),
        ("random masses", random_masses(0.5, 7)),
    ];
    for (name, chain) in chains {
        let e1 = budget_error(&spec(chain, 0.0, 100.0, 0.04));
        let e2 = budget_error(&spec(chain, 0.0, 100.0, 0.02));
        // As for the uniform chain (tests/it/sim.rs): Verlet's energy error is
        // bounded and O(dt^2), of order (omega dt)^2/8 ~ 1e-3 of E0 at dt =
        // 0.04; halving dt divides it by 4 (3 to 5 allows for the error's own
        // oscillation).
        assert!(
            e1 < 2e-3 && e1 > 0.0,
            "{name}: energy error {e1} at dt=0.04"
        );
        let ratio = e1 / e2;
        assert!(
            (3.0..5.0).contains(&ratio),
            "{name}: error ratio {ratio} under dt halving ({e1} -> {e2})"
        );
    }
}

/// `v` of a snapshot at granule k, 0 beyond what it holds (at rest).
fn v_at(s: &Snapshot, k: usize) -> f64 {
    s.v.get(k).copied().unwrap_or(0.0)
}

#[test]
fn momentum_follows_the_exact_discrete_law_with_per_granule_friction() {
    // The scheme's step of granule k, with q_k = e^{-gamma_k dt/(2 m_k)}:
    // m_k v_k(n+1)/q_k = q_k m_k v_k(n) + dt/2 (F_k(n) + F_k(n+1)), F_k the
    // net contact force. Summed over the chain the contact forces cancel in
    // pairs, so sum m_k v_k(n+1)/q_k = sum q_k m_k v_k(n) holds exactly up to
    // rounding, whatever the masses and friction coefficients.
    let chains = [
        (
            "random masses and friction",
            ChainMakeup {
                masses: MassProfile::Random { sigma: 0.6 },
                friction: FrictionProfile::Random { sigma: 0.9 },
                seed: Some(21),
            },
        ),
        (
            "forward radius taper, random friction",
            ChainMakeup {
                masses: MassProfile::RadiusTaper {
                    direction: Direction::Forward,
                    q: 0.004,
                },
                friction: FrictionProfile::Random { sigma: 0.5 },
                seed: Some(2),
            },
        ),
    ];
    for (name, chain) in chains {
        let mut s = spec(chain, 0.05, 60.0, 0.01);
        let times = [10.0, 30.0, 59.0];
        s.snapshot_times = times.iter().flat_map(|&t| [t, t + s.dt]).collect();
        let tr = simulate(&s).unwrap();
        let arrays = s.chain_arrays();
        let q: Vec<f64> = (arrays.gammas.iter().zip(&arrays.masses))
            .map(|(g, m)| (-0.5 * g / m * s.dt).exp())
            .collect();
        let m = &arrays.masses;
        // The friction really differs from granule to granule.
        assert!(q.windows(2).any(|w| w[0] != w[1]));
        for pair in tr.snapshots.chunks(2) {
            let (a, b) = (&pair[0], &pair[1]);
            let len = b.v.len();
            let after: f64 = (0..len).map(|k| m[k] * v_at(b, k) / q[k]).sum();
            let before: f64 = (0..len).map(|k| q[k] * m[k] * v_at(a, k)).sum();
            let scale: f64 = (0..len).map(|k| m[k] * v_at(b, k).abs()).sum();
            // Only the rounding of the sums and of the step is left: a few
            // ulps of the largest terms, times the granules summed.
            let rel = (after - before).abs() / scale;
            assert!(
                rel < 1e-13,
                "{name} t={}: {after} vs {before} (rel {rel:e})",
                a.t
            );
            // Not trivially: friction changes the momentum over the step.
            let p_a: f64 = (0..len).map(|k| m[k] * v_at(a, k)).sum();
            let p_b: f64 = (0..len).map(|k| m[k] * v_at(b, k)).sum();
            assert!((p_b - p_a).abs() > 1e3 * (after - before).abs());
        }
    }
}

/// Every recorded bit of a trace except the friction work.
fn bits_but_dissipated(tr: &Trace) -> Vec<u64> {
    let mut out = Vec::new();
    for r in &tr.samples {
        let row = [
            r.t,
            r.energy,
            r.kinetic,
            r.potential,
            r.pulse_energy,
            r.back_energy,
            r.v_max,
            r.width,
            r.momentum,
        ];
        out.extend(row.iter().map(|v| v.to_bits()));
        out.extend([r.k_max as u64, r.pulse_tail as u64]);
    }
    for s in &tr.snapshots {
        out.extend(s.x.iter().chain(&s.v).map(|v| v.to_bits()));
    }
    for o in &tr.openings {
        out.extend([o.granule as u64, o.step, o.t.to_bits(), o.v.to_bits()]);
    }
    for m in &tr.minima {
        out.extend([m.granule as u64, m.t.to_bits(), m.v.to_bits()]);
    }
    for p in &tr.peaks {
        out.extend([p.granule as u64, p.t.to_bits(), p.v.to_bits()]);
    }
    out
}

#[test]
fn a_radius_taper_of_unit_radii_is_the_uniform_chain_bit_for_bit() {
    // q = 0: every radius 1, mass 1, prefactor sqrt(2*1*1/(1+1)) = 1. The
    // heterogeneous path multiplies by these ones (exact) and must give the
    // uniform path's state, energies, momentum and events to the last bit.
    // The friction work is summed there with per-granule weights (one product
    // per granule) instead of one factor after the sum: the same value up to
    // the rounding of a sum, 0 at gamma = 0.
    for gamma in [0.0, 0.02] {
        let mut uniform = spec(ChainMakeup::default(), gamma, 150.0, 0.01);
        uniform.n_granules = Some(uniform.default_granules());
        uniform.snapshot_times = vec![0.0, 40.0, 150.0];
        uniform.record_events = true;
        uniform.record_minima = true;
        uniform.record_peaks = true;
        for direction in [Direction::Backward, Direction::Forward] {
            let taper = RunSpec {
                chain: radius_taper(direction, 0.0),
                ..uniform.clone()
            };
            let (a, b) = (simulate(&uniform).unwrap(), simulate(&taper).unwrap());
            assert!(!a.openings.is_empty() && !a.minima.is_empty() && !a.peaks.is_empty());
            assert_eq!(a.stats, b.stats);
            assert!(
                bits_but_dissipated(&a) == bits_but_dissipated(&b),
                "gamma {gamma}"
            );
            for (ra, rb) in a.samples.iter().zip(&b.samples) {
                if gamma == 0.0 {
                    assert_eq!(ra.dissipated.to_bits(), rb.dissipated.to_bits());
                } else {
                    let tol = 1e-13 * ra.dissipated.abs() + 1e-300;
                    assert!((ra.dissipated - rb.dissipated).abs() <= tol);
                }
            }
        }
    }
}
