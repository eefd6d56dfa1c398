//! The simulated harmonic chain (two-sided linear springs, `eq:discrete`)
//! against its Bessel solutions: the free-end chain against the image sum
//! J_{2k-2}(2t) + J_{2k}(2t), and a chain struck in its middle (effectively
//! doubly infinite) against `eq:bessel`, J_{2k-2}(2t) counted from the struck granule.

use granchain::sim::{simulate, ForceLaw, RunSpec};
use granchain::theory;

fn harmonic_run(t_end: f64, dt: f64, struck: usize, granules: Option<usize>) -> Vec<f64> {
    let mut s = RunSpec::new(2.0, 0.0, t_end);
    s.law = ForceLaw::Harmonic;
    s.dt = dt;
    s.struck = struck;
    s.n_granules = granules;
    s.snapshot_times = vec![t_end];
    simulate(&s).unwrap().snapshots.pop().unwrap().v
}

fn max_err(v: &[f64], f: impl Fn(usize) -> f64) -> f64 {
    v.iter()
        .enumerate()
        .map(|(i, &x)| (x - f(i)).abs())
        .fold(0.0, f64::max)
}

#[test]
fn free_end_harmonic_chain_matches_the_image_sum_to_order_dt2() {
    let t = 30.0;
    let exact = |i: usize| theory::harmonic_free_end_velocity(i as u32 + 1, t).unwrap();
    let e1 = max_err(&harmonic_run(t, 0.02, 1, None), exact);
    let e2 = max_err(&harmonic_run(t, 0.01, 1, None), exact);
    // Verlet's phase error after t = 30 at dt = 0.02 is ~ t (omega dt)^2 / 24 of
    // the amplitude ~ 1e-3; it must fall by 4 when dt halves.
    assert!(e1 < 5e-3, "error {e1}");
    let ratio = e1 / e2;
    assert!(
        (3.5..4.5).contains(&ratio),
        "order ratio {ratio} ({e1} -> {e2})"
    );
}

#[test]
fn a_chain_struck_in_its_middle_follows_eq_bessel() {
    let t = 30.0;
    let m = 300; // struck granule: the front never reaches either end by t = 30
    let v = harmonic_run(t, 0.01, m, Some(2 * m));
    let exact = |i: usize| {
        let j = (i as i64 - (m as i64 - 1)).unsigned_abs() as u32;
        theory::harmonic_velocity(j + 1, t).unwrap()
    };
    let err = max_err(&v, exact);
    assert!(err < 2e-3, "eq:bessel vs the doubly infinite chain: {err}");
    // And eq:bessel is not the free-end chain: at k = 1 they differ at O(1) of the amplitude.
    let free = harmonic_run(t, 0.01, 1, None);
    let diff = (free[0] - theory::harmonic_velocity(1, t).unwrap()).abs();
    assert!(diff > 0.01, "free end vs eq:bessel at k = 1: {diff}");
}
