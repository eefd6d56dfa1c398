//! The shared simulations: one definition of each chain run that several
//! figures use, so that each is computed once, the durations of those runs in
//! each mode ([`DURATIONS`]), and a run's pair of time steps ([`Pair`]).

use std::sync::Arc;

use serde::Serialize;

use super::{FigureError, Mode, PerMode, RunSet};
use crate::sim::{RunSpec, Trace};

/// The total energy of every figure run: the struck granule's velocity is 1.
pub const E0: f64 = 0.5;

/// How long the shared runs last.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Durations {
    /// End time of the frictionless runs.
    pub t_frictionless: f64,
    /// Friction runs last until gamma t = this (the pulse is gone well before) ...
    pub gamma_t_end: f64,
    /// ... but not past this time, where there is a cap.
    pub t_cap: Option<f64>,
    /// Snapshot times of the cylinder runs (the scaled profiles of figures 2
    /// and 3); times past the end of a run are left out.
    pub cylinder_snapshots: &'static [f64],
}

/// The durations in each mode. Quick mode (CI) shortens the runs and keeps the
/// time steps (`mode::TIME_STEPS`); tiny mode ends every run by its cap.
pub const DURATIONS: PerMode<Durations> = PerMode {
    full: Durations {
        t_frictionless: 2000.0,
        gamma_t_end: 20.0,
        t_cap: None,
        cylinder_snapshots: &[125.0, 250.0, 500.0, 1000.0, 2000.0],
    },
    quick: Durations {
        t_frictionless: 1000.0,
        gamma_t_end: 20.0,
        t_cap: Some(4000.0),
        cylinder_snapshots: &[125.0, 250.0, 500.0, 1000.0],
    },
    tiny: Durations {
        t_frictionless: 150.0,
        gamma_t_end: 20.0,
        t_cap: Some(150.0),
        cylinder_snapshots: &[40.0, 80.0, 150.0],
    },
};

impl Durations {
    /// End time of a run with friction `gamma`.
    pub fn t_end(&self, gamma: f64) -> f64 {
        if gamma == 0.0 {
            return self.t_frictionless;
        }
        let t = self.gamma_t_end / gamma;
        self.t_cap.map_or(t, |cap| t.min(cap))
    }

    /// What these durations mean for runs at `gammas`, in one sentence
    /// computed from the values (for a figure's notes).
    pub fn note(&self, gammas: &[f64]) -> String {
        let mut s = format!("Friction runs to gamma t = {}", self.gamma_t_end);
        if let Some(cap) = self.t_cap {
            // Capped: the cap cuts more than rounding off gamma t = gamma_t_end.
            let short: Vec<String> = gammas
                .iter()
                .filter(|&&g| g > 0.0 && self.gamma_t_end / g > cap * (1.0 + 1e-9))
                .map(|&g| format!("gamma = {g} only to gamma t = {}", round6(cap * g)))
                .collect();
            s.push_str(&format!(", capped at t = {cap}"));
            if short.is_empty() {
                s.push_str(&format!(
                    " (every run here reaches gamma t = {})",
                    self.gamma_t_end
                ));
            } else {
                s.push_str(&format!(" ({})", short.join(", ")));
            }
        }
        if gammas.contains(&0.0) {
            s.push_str(&format!(
                "; the frictionless run to t = {}",
                self.t_frictionless
            ));
        }
        s.push('.');
        s
    }
}

/// `x` rounded to 6 decimals, for prose.
fn round6(x: f64) -> f64 {
    (x * 1e6).round() / 1e6
}

/// End time of a shared run with friction `gamma` in `mode`.
pub fn t_end(gamma: f64, mode: Mode) -> f64 {
    DURATIONS.of(mode).t_end(gamma)
}

/// The standard run of a chain struck at granule 1: n, gamma, dt, t_end, with
/// about 4000 samples of the energy series, contact openings (the first two
/// of each contact) and velocity minima recorded and snapshots at `snapshots` (those up to t_end). Stages
/// that need the same physics build the same spec, so the run is shared and
/// computed once.
pub fn chain_run(n: f64, gamma: f64, dt: f64, t_end: f64, snapshots: &[f64]) -> RunSpec {
    let mut s = RunSpec::new(n, gamma, t_end);
    s.dt = dt;
    // About 4000 samples per run, on the time-step grid.
    let steps_per_sample = ((t_end / 4000.0) / dt).round().max(1.0);
    s.sample_interval = steps_per_sample * dt;
    s.record_events = true;
    // The stages read each contact's first opening and whether it reopened
    // (`analysis::ejection`): the first two openings say both.
    s.openings_per_contact = Some(2);
    s.record_minima = true;
    s.snapshot_times = snapshots.iter().copied().filter(|&t| t <= t_end).collect();
    s
}

/// The cylinder (n = 2) run at friction `gamma` and time step `dt`.
///
/// The cylinder stages use the contact-opening reading of ejection (every
/// contact behind the n = 2 pulse opens; fig04 counts them), so these runs do
/// not track velocity minima, which would cost a third more on the longest runs.
pub fn cylinder(gamma: f64, dt: f64, mode: Mode) -> RunSpec {
    let d = DURATIONS.of(mode);
    let mut s = chain_run(2.0, gamma, dt, d.t_end(gamma), d.cylinder_snapshots);
    s.record_minima = false;
    s
}

/// The sphere exponent (`sec:sphere`).
pub const N_SPHERE: f64 = 2.5;

/// Snapshot times of the sphere runs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SphereSnapshots {
    /// With friction, in units of 1/gamma (the scaled profiles of figure 9),
    /// up to gamma t = 8 where the paper's theory is meant to hold.
    pub gamma_t: [f64; 5],
    /// Without friction, as fractions of the run's end time.
    pub fractions_frictionless: [f64; 4],
    /// The frictionless run also takes dense snapshots over its last
    /// `window` time units, every `window_step`: about two periods of the
    /// discrete wave (1/c0 = 1.2), for the period-averaged K/U and the crest
    /// overlap.
    pub window: f64,
    pub window_step: f64,
}

pub const SPHERE_SNAPSHOTS: SphereSnapshots = SphereSnapshots {
    gamma_t: [1.0, 2.0, 4.0, 6.0, 8.0],
    fractions_frictionless: [0.0625, 0.125, 0.25, 0.5],
    window: 2.5,
    window_step: 0.05,
};

/// The snapshot times of the sphere run at `gamma` ending at `t_end`.
pub fn sphere_snapshots(gamma: f64, t_end: f64) -> Vec<f64> {
    let p = SPHERE_SNAPSHOTS;
    if gamma == 0.0 {
        let mut s: Vec<f64> = p.fractions_frictionless.iter().map(|f| f * t_end).collect();
        let m = (p.window / p.window_step).round() as usize;
        s.extend((0..=m).map(|i| (t_end - p.window + i as f64 * p.window_step).min(t_end)));
        s
    } else {
        p.gamma_t
            .iter()
            .map(|gt| gt / gamma)
            .filter(|&t| t <= t_end)
            .collect()
    }
}

/// The sphere (n = 5/2) run at friction `gamma` and time step `dt`, as long
/// as [`DURATIONS`] says. Every sphere figure uses this one spec per (gamma, dt).
pub fn sphere(gamma: f64, dt: f64, mode: Mode) -> RunSpec {
    let t = t_end(gamma, mode);
    chain_run(N_SPHERE, gamma, dt, t, &sphere_snapshots(gamma, t))
}

/// A short run of exponent `n` at friction `gamma` to `t_end`, without
/// snapshots (the simulated points of figures 5 and 6). The sphere runs of
/// [`sphere`] are used instead wherever n = 5/2 and gamma is one of theirs.
pub fn hertz_short(n: f64, gamma: f64, dt: f64, t_end: f64) -> RunSpec {
    chain_run(n, gamma, dt, t_end, &[])
}

/// Both time steps of the run `spec(dt)` in `mode`.
pub fn both(mode: Mode, spec: impl Fn(f64) -> RunSpec) -> [RunSpec; 2] {
    [spec(mode.dt()), spec(mode.dt2())]
}

/// One run at the primary and at the second time step.
#[derive(Clone)]
pub struct Pair {
    pub main: Arc<Trace>,
    pub second: Arc<Trace>,
}

impl Pair {
    /// The finished pair of `spec(dt)` in `mode` from `set`.
    pub fn get(
        set: &RunSet,
        stage: &str,
        mode: Mode,
        spec: impl Fn(f64) -> RunSpec,
    ) -> Result<Pair, FigureError> {
        Ok(Pair {
            main: set.get(stage, &spec(mode.dt()))?,
            second: set.get(stage, &spec(mode.dt2()))?,
        })
    }

    /// The two traces with their time steps, primary first.
    pub fn both(&self) -> [(f64, &Trace); 2] {
        [
            (self.main.spec.dt, &self.main),
            (self.second.spec.dt, &self.second),
        ]
    }

    /// `f` on both traces: (primary, second).
    pub fn map<T>(&self, f: impl Fn(&Trace) -> T) -> (T, T) {
        (f(&self.main), f(&self.second))
    }

    /// `f` on both traces, failing if either fails.
    pub fn try_map<T>(
        &self,
        f: impl Fn(&Trace) -> Result<T, FigureError>,
    ) -> Result<(T, T), FigureError> {
        Ok((f(&self.main)?, f(&self.second)?))
    }
}

/// The cylinder runs at `gammas`, both time steps each.
pub fn cylinder_specs(gammas: &[f64], mode: Mode) -> Vec<RunSpec> {
    gammas
        .iter()
        .flat_map(|&g| both(mode, |dt| cylinder(g, dt, mode)))
        .collect()
}

/// The finished cylinder run at `gamma`, both time steps.
pub fn cylinder_pair(
    set: &RunSet,
    stage: &str,
    gamma: f64,
    mode: Mode,
) -> Result<Pair, FigureError> {
    Pair::get(set, stage, mode, |dt| cylinder(gamma, dt, mode))
}
