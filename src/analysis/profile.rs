//! Scaled velocity profiles of the n = 2 pulse (figures 2 and 3): the
//! snapshot's velocities on the paper's scaling axes, their residual against a
//! theory curve, and the shift in k - t that best collapses them.

use crate::sim::Snapshot;

/// `(xi, scaled velocity)` for every granule of a snapshot, with
/// `xi = (k - t - shift)/t^{1/3}` (k from 1) and the velocity multiplied by `scale`.
pub fn scaled(snap: &Snapshot, shift: f64, scale: f64) -> Vec<(f64, f64)> {
    let t = snap.t;
    let w = t.cbrt();
    snap.v
        .iter()
        .enumerate()
        .map(|(i, &v)| (((i + 1) as f64 - t - shift) / w, v * scale))
        .collect()
}

/// Root-mean-square of `y - theory(xi)` over the points with `xi` in `window`,
/// divided by the theory's largest value there: 0 for a perfect collapse.
pub fn residual(points: &[(f64, f64)], theory: &dyn Fn(f64) -> f64, window: (f64, f64)) -> f64 {
    // Each point with the theory's value there, evaluated once (the shift
    // search calls this hundreds of times per snapshot).
    let inside: Vec<(f64, f64)> = points
        .iter()
        .filter(|(x, _)| *x >= window.0 && *x <= window.1)
        .map(|&(x, y)| (y, theory(x)))
        .collect();
    if inside.is_empty() {
        return f64::NAN;
    }
    let peak = inside.iter().map(|&(_, th)| th).fold(0.0f64, f64::max);
    let ms = inside.iter().map(|&(y, th)| (y - th).powi(2)).sum::<f64>() / inside.len() as f64;
    ms.sqrt() / peak
}

/// [`best_shift`] searches shifts in [-SHIFT_RANGE, SHIFT_RANGE].
pub const SHIFT_RANGE: f64 = 3.0;

/// The shift s in `xi = (k - t - s)/t^{1/3}` minimising the squared residual
/// against `theory` over `window`: a grid over [-3, 3] in steps of 0.01, then
/// golden-section refinement to 1e-6. `None` when the grid's minimum lies at
/// either end of the grid (the minimiser may lie outside it) or no shift puts
/// a granule inside the window.
pub fn best_shift(
    snap: &Snapshot,
    scale: f64,
    theory: &dyn Fn(f64) -> f64,
    window: (f64, f64),
) -> Option<f64> {
    let cost = |s: f64| {
        let r = residual(&scaled(snap, s, scale), theory, window);
        if r.is_finite() {
            r
        } else {
            f64::INFINITY
        }
    };
    let mut best = (f64::INFINITY, 0.0);
    let mut s = -SHIFT_RANGE;
    while s <= SHIFT_RANGE + 1e-12 {
        let c = cost(s);
        if c < best.0 {
            best = (c, s);
        }
        s += 0.01;
    }
    if !best.0.is_finite() || (best.1.abs() - SHIFT_RANGE).abs() < 1e-6 {
        return None;
    }
    let (mut a, mut b) = (best.1 - 0.01, best.1 + 0.01);
    let g = 0.5 * (5f64.sqrt() - 1.0);
    while b - a > 1e-6 {
        let c1 = b - g * (b - a);
        let c2 = a + g * (b - a);
        if cost(c1) < cost(c2) {
            b = c2;
        } else {
            a = c1;
        }
    }
    Some(0.5 * (a + b))
}
