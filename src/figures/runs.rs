//! The shared simulations: one definition of each chain run that several
//! figures use, so that each is computed once. Durations follow the issues:
//! frictionless runs to t = 2000, friction runs to gamma t = 20; quick mode
//! (CI) shortens both and coarsens the time steps.

use super::{chain_run, Mode};
use crate::sim::RunSpec;

/// End time of the frictionless runs.
pub const T_FRICTIONLESS: f64 = 2000.0;
/// Friction runs last until gamma t = 20 (the pulse is gone well before).
pub const GAMMA_T_END: f64 = 20.0;
/// Quick mode: frictionless runs end here and friction runs at most here.
pub const QUICK_T_FRICTIONLESS: f64 = 1000.0;
pub const QUICK_T_CAP: f64 = 4000.0;

/// Snapshot times of the cylinder runs (the scaled-profile figures 2 and 3).
pub const CYL_SNAPSHOTS: [f64; 5] = [125.0, 250.0, 500.0, 1000.0, 2000.0];
pub const QUICK_CYL_SNAPSHOTS: [f64; 4] = [125.0, 250.0, 500.0, 1000.0];
pub const TINY_CYL_SNAPSHOTS: [f64; 3] = [40.0, 80.0, 150.0];

/// Tiny mode: every run ends by this time.
pub const TINY_T_CAP: f64 = 150.0;

/// End time of a run with friction `gamma`.
pub fn t_end(gamma: f64, mode: Mode) -> f64 {
    if mode.tiny {
        return if gamma == 0.0 {
            TINY_T_CAP
        } else {
            (GAMMA_T_END / gamma).min(TINY_T_CAP)
        };
    }
    match (gamma == 0.0, mode.quick) {
        (true, false) => T_FRICTIONLESS,
        (true, true) => QUICK_T_FRICTIONLESS,
        (false, false) => GAMMA_T_END / gamma,
        (false, true) => (GAMMA_T_END / gamma).min(QUICK_T_CAP),
    }
}

/// Snapshot times of the cylinder runs in `mode`.
pub fn cylinder_snapshots(mode: Mode) -> &'static [f64] {
    match (mode.quick, mode.tiny) {
        (_, true) => &TINY_CYL_SNAPSHOTS,
        (true, false) => &QUICK_CYL_SNAPSHOTS,
        (false, false) => &CYL_SNAPSHOTS,
    }
}

/// The cylinder (n = 2) run at friction `gamma` and time step `dt`.
///
/// The cylinder stages use the contact-opening reading of ejection (every
/// contact behind the n = 2 pulse opens; fig04 counts them), so these runs do
/// not track velocity minima, which would cost a third more on the longest runs.
pub fn cylinder(gamma: f64, dt: f64, mode: Mode) -> RunSpec {
    let mut s = chain_run(2.0, gamma, dt, t_end(gamma, mode), cylinder_snapshots(mode));
    s.record_minima = false;
    s
}

/// Both time steps of the cylinder run at `gamma`.
pub fn cylinder_pair(gamma: f64, mode: Mode) -> [RunSpec; 2] {
    [
        cylinder(gamma, mode.dt(), mode),
        cylinder(gamma, mode.dt2(), mode),
    ]
}

/// The sphere exponent (`sec:sphere`).
pub const N_SPHERE: f64 = 2.5;
/// Snapshot times of the sphere runs with friction, in units of 1/gamma (the
/// scaled-profile figure 9), up to gamma t = 8 where the paper's theory is
/// meant to hold.
pub const SPH_SNAPSHOT_GT: [f64; 5] = [1.0, 2.0, 4.0, 6.0, 8.0];
/// Snapshot times of the frictionless sphere run, as fractions of its end time.
pub const SPH_SNAPSHOT_FRAC0: [f64; 4] = [0.0625, 0.125, 0.25, 0.5];
/// The frictionless sphere run also takes dense snapshots over the last
/// `SPH_WINDOW` time units, every `SPH_WINDOW_STEP`: about two periods of the
/// discrete wave (1/c0 = 1.2), for the period-averaged K/U and the crest overlap.
pub const SPH_WINDOW: f64 = 2.5;
pub const SPH_WINDOW_STEP: f64 = 0.05;

/// The snapshot times of the sphere run at `gamma` ending at `t_end`.
pub fn sphere_snapshots(gamma: f64, t_end: f64) -> Vec<f64> {
    if gamma == 0.0 {
        let mut s: Vec<f64> = SPH_SNAPSHOT_FRAC0.iter().map(|f| f * t_end).collect();
        let m = (SPH_WINDOW / SPH_WINDOW_STEP).round() as usize;
        s.extend((0..=m).map(|i| (t_end - SPH_WINDOW + i as f64 * SPH_WINDOW_STEP).min(t_end)));
        s
    } else {
        SPH_SNAPSHOT_GT
            .iter()
            .map(|gt| gt / gamma)
            .filter(|&t| t <= t_end)
            .collect()
    }
}

/// The sphere (n = 5/2) run at friction `gamma` and time step `dt`: to t = 2000
/// without friction, to gamma t = 20 with it (quick and tiny mode: capped as
/// [`t_end`] says). Every sphere figure uses this one spec per (gamma, dt).
pub fn sphere(gamma: f64, dt: f64, mode: Mode) -> RunSpec {
    let t = t_end(gamma, mode);
    chain_run(N_SPHERE, gamma, dt, t, &sphere_snapshots(gamma, t))
}

/// Both time steps of the sphere run at `gamma`.
pub fn sphere_pair(gamma: f64, mode: Mode) -> [RunSpec; 2] {
    [
        sphere(gamma, mode.dt(), mode),
        sphere(gamma, mode.dt2(), mode),
    ]
}

/// A short run of exponent `n` at friction `gamma` to `t_end`, without
/// snapshots (the simulated points of figures 5 and 6). The sphere runs of
/// [`sphere`] are used instead wherever n = 5/2 and gamma is one of theirs.
pub fn hertz_short(n: f64, gamma: f64, dt: f64, t_end: f64) -> RunSpec {
    chain_run(n, gamma, dt, t_end, &[])
}
