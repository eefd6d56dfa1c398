//! The comparison maths, pure: trajectories as frames, their deviations, the
//! energy series that the project's own observers measure on any trajectory
//! (LAMMPS's included), convergence orders, and the bounds that say how far
//! apart two trajectories may be for a known reason. Nothing here runs a
//! program or touches a file.

use crate::analysis::{energy, fit};
use crate::sim::observe::Totals;
use crate::sim::{EnergySeries, Observer, Sample, View};

/// Positions (displacements from rest) and velocities of every granule at
/// sample times.
#[derive(Debug, Clone, PartialEq)]
pub struct Frames {
    pub dt: f64,
    pub len: usize,
    pub t: Vec<f64>,
    pub x: Vec<Vec<f64>>,
    pub v: Vec<Vec<f64>>,
}

impl Frames {
    pub fn new(dt: f64, len: usize) -> Self {
        Frames {
            dt,
            len,
            t: Vec::new(),
            x: Vec::new(),
            v: Vec::new(),
        }
    }

    pub fn push(&mut self, t: f64, x: Vec<f64>, v: Vec<f64>) {
        self.t.push(t);
        self.x.push(x);
        self.v.push(v);
    }

    pub fn count(&self) -> usize {
        self.t.len()
    }
}

/// An observer that keeps every sample of a simulator run as a frame.
pub struct FrameRecorder {
    pub frames: Frames,
}

impl FrameRecorder {
    pub fn new(dt: f64, len: usize) -> Self {
        FrameRecorder {
            frames: Frames::new(dt, len),
        }
    }
}

impl Observer for FrameRecorder {
    fn observe(&mut self, view: &View) {
        if view.is_sample {
            let len = self.frames.len;
            self.frames
                .push(view.t, view.x[..len].to_vec(), view.v[..len].to_vec());
        }
    }
}

/// Why two sets of frames cannot be compared.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CompareError {
    #[error("frames differ in {what}: {a} against {b}")]
    Mismatch {
        what: &'static str,
        a: String,
        b: String,
    },
    #[error("too few points to {0}")]
    TooFew(&'static str),
}

fn mismatch(what: &'static str, a: impl ToString, b: impl ToString) -> CompareError {
    CompareError::Mismatch {
        what,
        a: a.to_string(),
        b: b.to_string(),
    }
}

/// Whether two sample times are the same instant (both are step * dt).
fn same_time(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(1.0)
}

fn check_aligned(a: &Frames, b: &Frames) -> Result<(), CompareError> {
    if a.len != b.len {
        return Err(mismatch("chain length", a.len, b.len));
    }
    if a.count() != b.count() {
        return Err(mismatch("number of frames", a.count(), b.count()));
    }
    if let Some(i) = (0..a.count()).find(|&i| !same_time(a.t[i], b.t[i])) {
        return Err(mismatch("sample time", a.t[i], b.t[i]));
    }
    Ok(())
}

/// The largest difference between two trajectories over every granule and
/// sample time.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Deviation {
    /// max |x_a - x_b|.
    pub x: f64,
    /// max |v_a - v_b|.
    pub v: f64,
    /// Where the position deviation is largest: time and granule (from 1).
    pub t_at: f64,
    pub granule_at: usize,
}

/// Per-frame largest deviations `(t, max_k |dx|, max_k |dv|)`.
pub fn deviation_series(a: &Frames, b: &Frames) -> Result<Vec<(f64, f64, f64)>, CompareError> {
    check_aligned(a, b)?;
    Ok((0..a.count())
        .map(|i| {
            let dx = max_abs_diff(&a.x[i], &b.x[i]);
            let dv = max_abs_diff(&a.v[i], &b.v[i]);
            (a.t[i], dx, dv)
        })
        .collect())
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(p, q)| (p - q).abs())
        .fold(0.0, f64::max)
}

/// The largest deviation between two trajectories.
pub fn deviation(a: &Frames, b: &Frames) -> Result<Deviation, CompareError> {
    deviation_within(a, b, (f64::NEG_INFINITY, f64::INFINITY))
}

/// The largest deviation over the samples with `window.0 <= t <= window.1`.
pub fn deviation_within(
    a: &Frames,
    b: &Frames,
    window: (f64, f64),
) -> Result<Deviation, CompareError> {
    check_aligned(a, b)?;
    let mut d = Deviation::default();
    for i in (0..a.count()).filter(|&i| a.t[i] >= window.0 && a.t[i] <= window.1) {
        for k in 0..a.len {
            let dx = (a.x[i][k] - b.x[i][k]).abs();
            if dx > d.x {
                d.x = dx;
                d.t_at = a.t[i];
                d.granule_at = k + 1;
            }
            d.v = d.v.max((a.v[i][k] - b.v[i][k]).abs());
        }
    }
    Ok(d)
}

/// One granule's displacement over time, `(t, x_k)`, k from 1.
pub fn track(f: &Frames, k: usize) -> Vec<(f64, f64)> {
    f.t.iter().zip(&f.x).map(|(&t, x)| (t, x[k - 1])).collect()
}

/// The largest |a(t) - b(t)| of two time series on the same sample times.
pub fn series_deviation(a: &[(f64, f64)], b: &[(f64, f64)]) -> Result<f64, CompareError> {
    if a.len() != b.len() {
        return Err(mismatch("number of samples", a.len(), b.len()));
    }
    let mut worst = 0.0f64;
    for (p, q) in a.iter().zip(b) {
        if !same_time(p.0, q.0) {
            return Err(mismatch("sample time", p.0, q.0));
        }
        worst = worst.max((p.1 - q.1).abs());
    }
    Ok(worst)
}

/// Contact energy `d^n/n` of overlap d (none when open).
pub fn contact_energy(n: f64, d: f64) -> f64 {
    let d = d.max(0.0);
    d.powf(n) / n
}

/// Contact force `d^(n-1)` of overlap d (none when open).
pub fn contact_force(n: f64, d: f64) -> f64 {
    d.max(0.0).powf(n - 1.0)
}

/// The project's energy series measured on any trajectory: each frame becomes
/// a `sim::View` (every granule may move; contact energies from the law
/// `d^n/n`) and is fed to `sim::EnergySeries`, which computes the energy
/// budget and the pulse split exactly as in a simulator run. A frame dump does
/// not record the work done by friction, so the views carry NaN for it (a
/// quadrature on unit-spaced frames would be aliased by the pulse's
/// granule-passing oscillation); nothing here reads it.
pub fn energy_samples(f: &Frames, n: f64) -> Vec<Sample> {
    let mut series = EnergySeries::default();
    let mut contact = vec![0.0; f.len];
    let mut kinetic = vec![0.0; f.len];
    for i in 0..f.count() {
        let (x, v) = (&f.x[i], &f.v[i]);
        for k in 0..f.len {
            contact[k] = if k + 1 < f.len {
                contact_energy(n, x[k] - x[k + 1])
            } else {
                0.0
            };
        }
        for (kin, &vk) in kinetic.iter_mut().zip(v) {
            *kin = 0.5 * vk * vk;
        }
        let view = View {
            step: (f.t[i] / f.dt).round() as u64,
            t: f.t[i],
            x,
            v,
            end: f.len - 1,
            contact_energy: &contact,
            kinetic_energy: &kinetic,
            dissipated: f64::NAN,
            is_sample: true,
            totals: Totals::of(v, &contact, f.len - 1),
        };
        series.observe(&view);
    }
    series.samples
}

/// A convergence order fitted in log-log space, with the local (two-point)
/// slopes between successive time steps.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct OrderFit {
    pub order: f64,
    pub order_se: f64,
    /// `ln(e_i/e_{i+1}) / ln(dt_i/dt_{i+1})` for dt in decreasing order.
    pub local: Vec<f64>,
}

/// Fit `err = C dt^p` over the points.
pub fn order_fit(dts: &[f64], errs: &[f64]) -> Result<OrderFit, CompareError> {
    let (_, p, _, se) = fit::power_law(dts, errs).ok_or(CompareError::TooFew("fit an order"))?;
    let local = dts
        .windows(2)
        .zip(errs.windows(2))
        .map(|(d, e)| (e[0] / e[1]).ln() / (d[0] / d[1]).ln())
        .collect();
    Ok(OrderFit {
        order: p,
        order_se: se,
        local,
    })
}

/// The paper's observables on one energy series.
#[derive(Debug, Clone, PartialEq)]
pub struct Observables {
    /// Least-squares slope of k_max(t) over the fit window, granules per unit time.
    pub speed: f64,
    /// Pulse energy over total energy at the last sample.
    pub fraction: f64,
    /// `(t, E(t) e^{gamma t} / E0)`.
    pub compensated: Vec<(f64, f64)>,
}

/// The pulse speed (`fit::line` on k_max over `window`), the final pulse
/// energy fraction and `E e^{gamma t}/E0` (`energy::compensated`).
pub fn observables(
    samples: &[Sample],
    gamma: f64,
    e0: f64,
    window: (f64, f64),
) -> Result<Observables, CompareError> {
    let (ts, ks): (Vec<f64>, Vec<f64>) = samples
        .iter()
        .filter(|s| s.t >= window.0 && s.t <= window.1)
        .map(|s| (s.t, s.k_max as f64))
        .unzip();
    let line = fit::line(&ts, &ks).ok_or(CompareError::TooFew("fit the pulse speed"))?;
    let last = samples
        .last()
        .ok_or(CompareError::TooFew("read the pulse fraction"))?;
    Ok(Observables {
        speed: line.slope,
        fraction: last.pulse_energy / last.energy,
        compensated: energy::compensated(samples, gamma, 1.0, e0),
    })
}

/// How much the fitted pulse speed can change when every velocity is known
/// only to within `dv`: a sample's k_max can move to any granule whose
/// velocity is within `2 dv` of the largest, and one sample's k_max moving by
/// m changes the least-squares slope by `m |t_i - mean t| / sum (t_j - mean t)^2`.
/// Zero when no sample of the window is that close to a tie.
pub fn speed_flip_bound(f: &Frames, window: (f64, f64), dv: f64) -> f64 {
    let idx: Vec<usize> = (0..f.count())
        .filter(|&i| f.t[i] >= window.0 && f.t[i] <= window.1)
        .collect();
    if idx.len() < 2 {
        return 0.0;
    }
    let mean = idx.iter().map(|&i| f.t[i]).sum::<f64>() / idx.len() as f64;
    let sxx: f64 = idx.iter().map(|&i| (f.t[i] - mean).powi(2)).sum();
    let mut bound = 0.0;
    for &i in &idx {
        let v = &f.v[i];
        let (k1, vmax) =
            v.iter().enumerate().fold(
                (0, f64::NEG_INFINITY),
                |m, (k, &x)| if x > m.1 { (k, x) } else { m },
            );
        let reach = v
            .iter()
            .enumerate()
            .filter(|(_, &x)| x >= vmax - 2.0 * dv)
            .map(|(k, _)| k.abs_diff(k1))
            .max()
            .unwrap_or(0);
        bound += reach as f64 * (f.t[i] - mean).abs() / sxx;
    }
    bound
}

/// First-order bound on the energy difference of two trajectories that differ
/// by at most `dx` in every position and `dv` in every velocity, at one
/// frame of the reference: `|dE| <= sum|v_k| dv + 2 sum F(d_k) dx` plus the
/// second-order terms `L dv^2/2 + 2 L F'_max dx^2` (L granules, F'_max the
/// largest contact stiffness at the frame's overlaps plus 2 dx).
pub fn energy_bound(x: &[f64], v: &[f64], n: f64, dx: f64, dv: f64) -> f64 {
    let l = x.len() as f64;
    let sv: f64 = v.iter().map(|u| u.abs()).sum();
    let mut sf = 0.0;
    let mut d_max = 0.0f64;
    for k in 0..x.len().saturating_sub(1) {
        let d = x[k] - x[k + 1];
        sf += contact_force(n, d + 2.0 * dx);
        d_max = d_max.max(d);
    }
    let stiff = (n - 1.0) * (d_max + 2.0 * dx).max(0.0).powf(n - 2.0);
    sv * dv + 2.0 * sf * dx + 0.5 * l * dv * dv + 2.0 * l * stiff * dx * dx
}

/// The energy that could move across the pulse split when every velocity is
/// known only to within `dv`: the granules next to the split whose velocity
/// could change sign (behind the pulse's first granule, and at its start),
/// with their kinetic energy and the energy of their contacts. Zero when the
/// split is clear.
pub fn split_ambiguity(x: &[f64], v: &[f64], n: f64, dv: f64) -> f64 {
    let (k_max, tail) = crate::sim::observe::pulse_split(v, v.len() - 1);
    let mut unsure = Vec::new();
    let mut k = tail;
    while k > 0 && v[k - 1].abs() <= dv {
        k -= 1;
        unsure.push(k);
    }
    let mut k = tail;
    while k < k_max && v[k] <= dv {
        unsure.push(k);
        k += 1;
    }
    let contact = |k: usize| {
        if k + 1 < x.len() {
            contact_energy(n, x[k] - x[k + 1])
        } else {
            0.0
        }
    };
    unsure
        .into_iter()
        .map(|k| 0.5 * v[k] * v[k] + contact(k) + if k > 0 { contact(k - 1) } else { 0.0 })
        .sum()
}

/// The number of compressed contacts (overlap > 0) of a frame.
pub fn compressed(x: &[f64]) -> usize {
    x.windows(2).filter(|w| w[0] > w[1]).count()
}
