//! What a run will cost before it runs: particle-steps, memory and wall time,
//! estimated from its specification alone. The pipeline orders runs by it
//! (longest first); a cluster job takes its time and memory requests from it.
//! Pure: nothing here simulates, reads or writes.
//!
//! The work of a run is the number of granule updates, `sum over steps of the
//! window`, where the window is every granule the disturbance has reached
//! (granules ahead of it are skipped exactly, see `sim`). The window is the
//! struck granule, plus how far the pulse has travelled, plus a leading edge:
//! - n = 2 (and the harmonic chain): the pulse moves at the linear sound speed
//!   1 whatever its amplitude, and the linear precursor ahead of it reaches
//!   (before it drops below the smallest double) a distance that grows like the
//!   Airy front, t^(1/3);
//! - n > 2: the pulse is Nesterenko's solitary wave, whose speed decays with
//!   friction as c0 e^(-(n-2) gamma t/(n+2)) (`theory::nesterenko`); its
//!   precursor decays faster than exponentially, so the edge is a fixed number
//!   of granules.
//!
//! The two edge constants are fitted to the particle-steps measured in the
//! full reproduction (`data/runs.json`); the tests hold the estimate to those
//! measurements and to fresh runs.

use crate::sim::{ForceLaw, RunSpec};
use crate::theory::nesterenko::NesterenkoConstants;

/// n = 2: the window's lead over the pulse is `EDGE_OFFSET_LINEAR + EDGE_GROWTH_LINEAR t^(1/3)`
/// granules (least-squares fit to the n = 2 runs of the full reproduction,
/// t_end = 400 to 20000: every estimate within 0.5 %).
pub const EDGE_OFFSET_LINEAR: f64 = 19.3;
pub const EDGE_GROWTH_LINEAR: f64 = 50.5;
/// n > 2: the window's lead over the distance the continuum wave has travelled,
/// in granules (fit to the n = 5/2 runs, t_end = 20 to 20000: the lead is 11 to
/// 15 granules up to t = 4000 and 37 at t = 20000, where the discrete pulse,
/// 0.5 % faster than the continuum wave, has gained on it).
pub const EDGE_OFFSET_HERTZ: f64 = 13.0;

/// Wall-clock cost of one granule update by the kernel alone, in ns, one
/// thread, measured by `make bench` (the hand-vectorised kernel, n = 2 and
/// 5/2: 0.31-0.33 ns).
pub const KERNEL_NS_VECTOR: f64 = 0.33;
/// The same for the portable kernel (any other n): measured on the standard
/// problem at n = 3.5 (`granchain::sim::kernel::step`, `HertzGeneral`).
pub const KERNEL_NS_PORTABLE: f64 = 2.0;
/// What a whole run costs per granule update relative to the bare kernel
/// (observers, events, sampling): the pipeline's target of 1.3.
pub const RUN_OVERHEAD: f64 = 1.3;

/// Contact openings per particle-step, which decide the memory of runs with
/// `record_events`: frictionless chains with n > 2 keep rattling behind the
/// pulse (0.014-0.017 measured, at dt = 0.01 and 0.02); every other run of the
/// reproduction above 1e7 particle-steps stays below 2.3e-5.
pub const OPENINGS_RATTLING: f64 = 0.02;
pub const OPENINGS_DAMPED: f64 = 5e-5;

/// Bytes a process needs besides the run itself (binary, allocator, the
/// table library), a round upper figure.
pub const BASE_MEMORY_BYTES: f64 = 64e6;

/// The estimated cost of one run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunCost {
    /// Granule updates: the sum over steps of the window of reached granules.
    pub particle_steps: f64,
    /// Peak memory of the process simulating it and writing its cache file.
    pub memory_bytes: f64,
    /// Wall-clock seconds on one thread at the kernel's measured speed times
    /// [`RUN_OVERHEAD`].
    pub wall_seconds: f64,
}

/// How far the front of the disturbance is ahead of the struck granule at
/// time `t`, in granules, the edge included.
fn lead(spec: &RunSpec, pulse: Option<&NesterenkoConstants>, t: f64) -> f64 {
    match pulse {
        Some(c) => {
            // `distance` fails only for a negative or non-finite argument.
            let travelled = c.distance(t, spec.gamma).unwrap_or(f64::NAN);
            travelled + EDGE_OFFSET_HERTZ
        }
        None => t + EDGE_OFFSET_LINEAR + EDGE_GROWTH_LINEAR * t.cbrt(),
    }
}

/// The continuum wave of this run, `None` where the pulse is linear (n = 2,
/// harmonic) or the wave's constants do not exist.
fn pulse_of(spec: &RunSpec) -> Option<NesterenkoConstants> {
    if spec.law == ForceLaw::Harmonic || spec.n <= 2.0 {
        return None;
    }
    NesterenkoConstants::new(spec.n, spec.initial_energy()).ok()
}

/// Granules updated in the step at time `t`: the reached window, at most the
/// chain and at most one more granule per step since the start.
pub fn window(spec: &RunSpec, t: f64) -> f64 {
    Window::new(spec).at(t)
}

/// What the window depends on, worked out once per spec.
struct Window<'a> {
    spec: &'a RunSpec,
    pulse: Option<NesterenkoConstants>,
    granules: f64,
}

impl<'a> Window<'a> {
    fn new(spec: &'a RunSpec) -> Self {
        Window {
            spec,
            pulse: pulse_of(spec),
            // `granules()` sizes the default chain by a bound that costs
            // thousands of logarithms: once, not per point.
            granules: spec.granules() as f64,
        }
    }

    fn at(&self, t: f64) -> f64 {
        let s = self.spec;
        let reached = s.struck as f64 + lead(s, self.pulse.as_ref(), t);
        let by_steps = s.struck as f64 + 1.0 + t / s.dt;
        reached.min(by_steps).min(self.granules)
    }
}

/// Estimated particle-steps: `(1/dt) * integral of the window over [0, t_end]`
/// by Simpson's rule.
pub fn particle_steps(spec: &RunSpec) -> f64 {
    let window = Window::new(spec);
    const INTERVALS: usize = 256;
    let h = spec.t_end / INTERVALS as f64;
    let mut sum = 0.0;
    for i in 0..=INTERVALS {
        let weight = if i == 0 || i == INTERVALS {
            1.0
        } else if i % 2 == 1 {
            4.0
        } else {
            2.0
        };
        sum += weight * window.at(i as f64 * h);
    }
    let integral = sum * h / 3.0;
    integral / spec.dt
}

/// The kernel's cost per granule update for this run's force law, in ns.
pub fn kernel_ns(spec: &RunSpec) -> f64 {
    let vector = spec.law == ForceLaw::Harmonic || spec.n == 2.0 || spec.n == 2.5;
    if vector {
        KERNEL_NS_VECTOR
    } else {
        KERNEL_NS_PORTABLE
    }
}

/// Peak memory: the chain's state arrays, the recorded trace, and its
/// encoded copy while the cache file is written.
pub fn memory_bytes(spec: &RunSpec, particle_steps: f64) -> f64 {
    let granules = spec.granules() as f64;
    // Positions, velocities, synchronised velocities, accelerations, contact
    // energies; with events two more velocity histories.
    let state_arrays = if spec.record_events { 7.0 } else { 5.0 };
    let state = state_arrays * 8.0 * granules;
    let samples = (spec.t_end / spec.sample_interval + 2.0) * 12.0 * 8.0;
    let window = Window::new(spec);
    let snapshots: f64 = spec
        .snapshot_times
        .iter()
        .map(|&t| 2.0 * 8.0 * (window.at(t) + 2.0))
        .sum();
    let events = if spec.record_events {
        let rate = if spec.gamma == 0.0 && spec.n > 2.0 && spec.law == ForceLaw::Hertz {
            OPENINGS_RATTLING
        } else {
            OPENINGS_DAMPED
        };
        // An opening is 4 words, a minimum 3 (at most one per granule); a
        // spec may keep only each contact's first openings.
        let openings = rate * particle_steps;
        let openings = spec
            .openings_per_contact
            .map_or(openings, |k| openings.min(k as f64 * granules));
        openings * 32.0 + granules * 24.0
    } else {
        0.0
    };
    // The trace, its columns and the compressed file are alive at once when
    // the run is saved.
    BASE_MEMORY_BYTES + state + 3.0 * (samples + snapshots + events)
}

/// Everything estimated about one run.
pub fn estimate(spec: &RunSpec) -> RunCost {
    let particle_steps = particle_steps(spec);
    RunCost {
        particle_steps,
        memory_bytes: memory_bytes(spec, particle_steps),
        wall_seconds: particle_steps * kernel_ns(spec) * RUN_OVERHEAD * 1e-9,
    }
}
