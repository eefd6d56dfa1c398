//! Energy-budget quantities of a run: the energy compensated by a theory decay,
//! the times at which the pulse energy collapses or is overtaken by the
//! backscattered energy, the local decay rate of a part of the energy, and
//! the state of the chain behind the pulse in a snapshot (its wake). The
//! split itself is defined in `sim::observe`.

use crate::sim::observe::pulse_split;
use crate::sim::{Sample, Snapshot};

/// The pulse/backscatter split of the energy samples (computed by
/// `sim::observe::pulse_split`; docs/model.md), in the words every claim
/// measured on it quotes.
pub const SPLIT_DEFINITION: &str = "forward pulse = the contiguous run of granules with positive velocity that contains the velocity maximum, with every contact from the one joining it to the granule behind; backscattered = everything behind it";

/// `E(t) e^{rate gamma t} / E0` at each sample: 1 where the energy decays
/// exactly as `e^{-rate gamma t}`.
pub fn compensated(samples: &[Sample], gamma: f64, rate: f64, e0: f64) -> Vec<(f64, f64)> {
    samples
        .iter()
        .map(|s| (s.t, s.energy * (rate * gamma * s.t).exp() / e0))
        .collect()
}

/// Largest `|E e^{rate gamma t}/E0 - 1|` over `gamma t <= gt_max`.
pub fn max_deviation(samples: &[Sample], gamma: f64, rate: f64, e0: f64, gt_max: f64) -> f64 {
    compensated(samples, gamma, rate, e0)
        .into_iter()
        .filter(|(t, _)| gamma * t <= gt_max + 1e-12)
        .map(|(_, c)| (c - 1.0).abs())
        .fold(0.0, f64::max)
}

/// Linear interpolation of `f(sample)` at time `t`, between the first
/// sample at or after `t` and the one before it (samples in time order, as a
/// run records them; `None` past the last one or for a NaN `t`).
pub fn at_time(samples: &[Sample], t: f64, f: impl Fn(&Sample) -> f64) -> Option<f64> {
    // A binary search finds the index a scan for the first `s.t >= t` would.
    let i = samples.partition_point(|s| s.t < t);
    if !samples.get(i).is_some_and(|s| s.t >= t) {
        return None;
    }
    if i == 0 {
        return Some(f(&samples[0]));
    }
    let (a, b) = (&samples[i - 1], &samples[i]);
    let w = (t - a.t) / (b.t - a.t);
    Some(f(a) * (1.0 - w) + f(b) * w)
}

/// The first time (in units of 1/gamma) at which the pulse energy's decay rate,
/// averaged over a window of width `1/gamma` centred on it, exceeds twice the
/// theory rate `rate gamma`: the "abrupt", faster-than-exponential drop.
pub fn t_abrupt_drop(samples: &[Sample], gamma: f64, rate: f64) -> Option<f64> {
    let half = 0.5 / gamma;
    let t_last = samples.last()?.t;
    let t_first = samples.first()?.t + half;
    let step = 0.01 / gamma;
    // Each window's centre from its index (no accumulated rounding), up to
    // the window that ends at the last sample.
    let windows = ((t_last - half - t_first) / step + 1e-9).floor();
    for i in 0..=(windows.max(-1.0) as i64) {
        let t = t_first + i as f64 * step;
        let lo = at_time(samples, t - half, |s| s.pulse_energy)?;
        let hi = at_time(samples, t + half, |s| s.pulse_energy)?;
        if lo > 0.0 && hi > 0.0 {
            let local = -(hi.ln() - lo.ln()) / (2.0 * half);
            if local > 2.0 * rate * gamma {
                return Some(t * gamma);
            }
        } else if lo > 0.0 {
            return Some(t * gamma);
        }
    }
    None
}

/// The first time (in units of 1/gamma) at which the backscattered energy
/// exceeds the pulse energy, interpolated between samples.
pub fn t_backscatter_exceeds_pulse(samples: &[Sample], gamma: f64) -> Option<f64> {
    let d = |s: &Sample| s.back_energy - s.pulse_energy;
    let i = samples.iter().position(|s| d(s) > 0.0)?;
    if i == 0 {
        return Some(samples[0].t * gamma);
    }
    let (a, b) = (&samples[i - 1], &samples[i]);
    let w = -d(a) / (d(b) - d(a));
    Some((a.t + w * (b.t - a.t)) * gamma)
}

/// The mean decay rate of `f(sample)` between times `t0 < t1`,
/// -(ln f(t1) - ln f(t0))/(t1 - t0), from values interpolated between
/// samples; `None` past the samples or where `f` is not positive.
pub fn decay_rate(samples: &[Sample], (t0, t1): (f64, f64), f: fn(&Sample) -> f64) -> Option<f64> {
    let (a, b) = (at_time(samples, t0, f)?, at_time(samples, t1, f)?);
    (a > 0.0 && b > 0.0 && t1 > t0).then(|| -(b.ln() - a.ln()) / (t1 - t0))
}

/// The chain behind the forward pulse in a snapshot, with the split of
/// [`SPLIT_DEFINITION`]: the granules before the pulse's first granule and
/// the contacts between them (the contact joining the last of them to the
/// pulse belongs to the pulse). Contact energy d^n/n for an overlap d > 0
/// (the Hertz law of exponent n).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wake {
    /// Granules behind the pulse.
    pub granules: usize,
    /// Contacts between them.
    pub contacts: usize,
    /// Of those, contacts with a positive overlap.
    pub closed: usize,
    /// Of those, contacts being compressed: v_k > v_(k+1).
    pub closing: usize,
    /// The energy of those contacts and the kinetic energy of those granules.
    pub contact_energy: f64,
    pub kinetic: f64,
    /// Kinetic plus contact energy of the whole snapshot.
    pub total: f64,
}

/// The wake of snapshot `s` of a chain with Hertz exponent `n`; `None` for an
/// empty snapshot.
pub fn wake(s: &Snapshot, n: f64) -> Option<Wake> {
    let len = s.v.len().min(s.x.len());
    if len == 0 {
        return None;
    }
    let (_, tail) = pulse_split(&s.v[..len], len - 1);
    let overlap = |k: usize| s.x[k] - s.x[k + 1];
    let energy = |k: usize| overlap(k).max(0.0).powf(n) / n;
    let behind = 0..tail.saturating_sub(1);
    Some(Wake {
        granules: tail,
        contacts: behind.len(),
        closed: behind.clone().filter(|&k| overlap(k) > 0.0).count(),
        closing: behind.clone().filter(|&k| s.v[k] > s.v[k + 1]).count(),
        contact_energy: behind.map(energy).sum(),
        kinetic: s.v[..tail].iter().map(|v| 0.5 * v * v).sum(),
        total: s.v[..len].iter().map(|v| 0.5 * v * v).sum::<f64>()
            + (0..len - 1).map(energy).sum::<f64>(),
    })
}
