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
pub fn cylinder(gamma: f64, dt: f64, mode: Mode) -> RunSpec {
    chain_run(2.0, gamma, dt, t_end(gamma, mode), cylinder_snapshots(mode))
}

/// Both time steps of the cylinder run at `gamma`.
pub fn cylinder_pair(gamma: f64, mode: Mode) -> [RunSpec; 2] {
    [
        cylinder(gamma, mode.dt(), mode),
        cylinder(gamma, mode.dt2(), mode),
    ]
}
