//! Observers: what a run records, without the integrator knowing about figures.
//! The driver calls each observer at the stop steps with a synchronised view of
//! the chain; the standard observers fill a [`Trace`]. Analysis of what they
//! recorded is left to `analysis/`.

use serde::{Deserialize, Serialize};

use super::events::{Minimum, Opening, Peak};
use super::spec::RunSpec;

/// A synchronised view of the chain at time `t`: positions and velocities at
/// the same instant. Only granules `0..=end` can be non-zero.
pub struct View<'a> {
    pub step: u64,
    pub t: f64,
    pub x: &'a [f64],
    pub v: &'a [f64],
    /// Last granule (0-based) that may be away from rest.
    pub end: usize,
    /// Energy stored in each contact (k, k+1), k = 0..end (0-based).
    pub contact_energy: &'a [f64],
    /// Kinetic energy of each granule, `v^2 / 2`.
    pub kinetic_energy: &'a [f64],
    /// Work done by friction from t = 0 to `t`.
    pub dissipated: f64,
    /// Whether this stop is on the sampling grid (`sample_interval`).
    pub is_sample: bool,
    /// Sums over granules `0..=end`, formed while synchronising.
    pub totals: Totals,
}

/// Sums over the synchronised chain that the standard observers need; each is
/// summed in granule order from the first granule.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Totals {
    /// Kinetic energy, sum of v^2 / 2.
    pub kinetic: f64,
    /// Energy stored in the contacts.
    pub potential: f64,
    /// Sum of velocities.
    pub momentum: f64,
    /// The granule with the largest velocity (the first of equals), 0-based.
    pub k_max: usize,
    pub v_max: f64,
}

impl Totals {
    /// The sums of a state given from outside a run (a trajectory read from
    /// another code, say): kinetic energy from `v`, contact energies as given,
    /// summed in granule order over `0..=end` like the driver's own.
    pub fn of(v: &[f64], contact_energy: &[f64], end: usize) -> Totals {
        let mut t = Totals {
            kinetic: -0.0,
            potential: -0.0,
            momentum: -0.0,
            k_max: 0,
            v_max: f64::NEG_INFINITY,
        };
        for (k, (&vk, &e)) in v[..=end].iter().zip(&contact_energy[..=end]).enumerate() {
            t.kinetic += 0.5 * vk * vk;
            t.potential += e;
            t.momentum += vk;
            if vk > t.v_max {
                t.v_max = vk;
                t.k_max = k;
            }
        }
        t
    }
}

/// Something that records data from a run.
pub trait Observer {
    fn observe(&mut self, view: &View);
}

/// One row of the energy and peak time series.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Sample {
    pub t: f64,
    /// Kinetic plus contact energy, E(t).
    pub energy: f64,
    pub kinetic: f64,
    pub potential: f64,
    /// Work done by friction, W(t): E(t) + W(t) = E0.
    pub dissipated: f64,
    /// Energy of the forward pulse (see [`pulse_split`]).
    pub pulse_energy: f64,
    /// Energy behind the forward pulse: E - pulse_energy.
    pub back_energy: f64,
    /// Granule with the largest velocity, numbered from 1.
    pub k_max: usize,
    pub v_max: f64,
    /// Full width at half maximum of the velocity pulse around `k_max`, in
    /// granules (half-maximum crossings interpolated linearly).
    pub width: f64,
    /// First granule of the forward pulse, numbered from 1.
    pub pulse_tail: usize,
    /// Total momentum, sum of velocities.
    pub momentum: f64,
}

/// Full displacement and velocity profiles at one time (granules 1..=len).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Snapshot {
    pub t: f64,
    pub x: Vec<f64>,
    pub v: Vec<f64>,
}

/// The forward pulse is the contiguous run of granules with positive velocity
/// that contains the velocity maximum `k_max`, together with every contact from
/// the one joining it to the granule behind it onwards. The backscattered part
/// is everything behind it. Returns `(k_max, first granule of the pulse)`, both
/// 0-based.
pub fn pulse_split(v: &[f64], end: usize) -> (usize, usize) {
    let mut k_max = 0;
    let mut v_max = f64::NEG_INFINITY;
    for (k, &vk) in v[..=end].iter().enumerate() {
        if vk > v_max {
            v_max = vk;
            k_max = k;
        }
    }
    (k_max, pulse_tail(v, k_max))
}

/// The first granule (0-based) of the contiguous run of positive velocities
/// that ends at `k_max`: the forward pulse's tail (see [`pulse_split`]).
pub fn pulse_tail(v: &[f64], k_max: usize) -> usize {
    let mut tail = k_max;
    while tail > 0 && v[tail - 1] > 0.0 {
        tail -= 1;
    }
    tail
}

/// Full width at half maximum of `v` around its maximum at `k_max` (0-based).
pub fn half_max_width(v: &[f64], k_max: usize, end: usize) -> f64 {
    let half = 0.5 * v[k_max];
    let mut l = k_max;
    while l > 0 && v[l - 1] > half {
        l -= 1;
    }
    let left = if l > 0 {
        let (a, b) = (v[l - 1], v[l]);
        (l - 1) as f64 + (half - a) / (b - a)
    } else {
        0.0
    };
    let mut r = k_max;
    while r < end && v[r + 1] > half {
        r += 1;
    }
    let right = if r < end {
        let (a, b) = (v[r], v[r + 1]);
        r as f64 + (a - half) / (a - b)
    } else {
        end as f64
    };
    right - left
}

/// Records the energy budget, its pulse/backscatter split, the peak and the
/// momentum at every sampling stop.
#[derive(Default)]
pub struct EnergySeries {
    pub samples: Vec<Sample>,
}

impl Observer for EnergySeries {
    fn observe(&mut self, view: &View) {
        if !view.is_sample {
            return;
        }
        let Totals {
            kinetic,
            potential,
            momentum,
            k_max,
            v_max,
        } = view.totals;
        let tail = pulse_tail(view.v, k_max);
        let pulse_kinetic: f64 = view.kinetic_energy[tail..=view.end].iter().sum();
        let from = tail.saturating_sub(1);
        let pulse_potential: f64 = view.contact_energy[from..=view.end].iter().sum();
        let energy = kinetic + potential;
        let pulse_energy = pulse_kinetic + pulse_potential;
        self.samples.push(Sample {
            t: view.t,
            energy,
            kinetic,
            potential,
            dissipated: view.dissipated,
            pulse_energy,
            back_energy: energy - pulse_energy,
            k_max: k_max + 1,
            v_max,
            width: half_max_width(view.v, k_max, view.end),
            pulse_tail: tail + 1,
            momentum,
        });
    }
}

/// Takes full snapshots at requested times (the nearest step).
pub struct Snapshots {
    steps: Vec<u64>,
    pub snapshots: Vec<Snapshot>,
}

impl Snapshots {
    pub fn new(times: &[f64], dt: f64) -> Self {
        Snapshots {
            steps: times.iter().map(|t| (t / dt).round() as u64).collect(),
            snapshots: Vec::new(),
        }
    }
    /// The steps this observer needs a stop at.
    pub fn steps(&self) -> &[u64] {
        &self.steps
    }
}

impl Observer for Snapshots {
    fn observe(&mut self, view: &View) {
        let hits = self.steps.iter().filter(|&&s| s == view.step).count();
        for _ in 0..hits {
            let len = (view.end + 2).min(view.x.len());
            self.snapshots.push(Snapshot {
                t: view.t,
                x: view.x[..len].to_vec(),
                v: view.v[..len].to_vec(),
            });
        }
    }
}

/// Counts of the work done, for throughput figures.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub struct RunStats {
    pub steps: u64,
    /// Granule updates actually performed (granules at rest ahead of the pulse
    /// are skipped exactly).
    pub particle_steps: u64,
    /// Granules the disturbance reached (the active window at the end).
    pub reached: usize,
}

/// What a standard run records.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Trace {
    pub spec: RunSpec,
    pub samples: Vec<Sample>,
    pub snapshots: Vec<Snapshot>,
    /// Every contact opening (re-openings included), in time order.
    pub openings: Vec<Opening>,
    /// Each granule's first velocity minimum after its peak, in time order.
    pub minima: Vec<Minimum>,
    /// Each granule's first velocity peak, in time order (`record_peaks`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub peaks: Vec<Peak>,
    pub stats: RunStats,
}
