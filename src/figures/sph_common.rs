//! What the sphere stages (figures 5 to 10, n = 5/2) share: the paper's
//! friction coefficients, the mode scaling, the lookup of a run pair, the
//! ejection reading each run supports, and the Nesterenko constants.

use std::sync::Arc;

use super::{runs, FigureError, Mode, RunSet};
use crate::analysis::ejection::{self, ContactCensus, Ejection, Reading};
use crate::analysis::sphere;
use crate::sim::Trace;
use crate::theory::NesterenkoConstants;

/// The friction coefficients of the paper's sphere runs (fig. 8 lists them all).
pub const GAMMAS: [f64; 10] = [
    0.0, 0.001, 0.005, 0.01, 0.012, 0.014, 0.016, 0.018, 0.02, 0.03,
];
/// Figures 7 and 10: gamma = 0.010, 0.012, ..., 0.020.
pub const GAMMAS_MID: [f64; 6] = [0.01, 0.012, 0.014, 0.016, 0.018, 0.02];
/// Figure 9: gamma = 0, 0.010, 0.016, 0.020.
pub const GAMMAS_PROFILE: [f64; 4] = [0.0, 0.01, 0.016, 0.02];
/// Tiny mode (plumbing only) multiplies every gamma by this, so that the
/// runs of t <= 150 still cover a few 1/gamma.
pub const TINY_GAMMA_SCALE: f64 = 10.0;
/// The total energy: the struck granule's velocity is 1.
pub const E0: f64 = 0.5;

/// The gamma actually run for the paper's `gamma` in this mode.
pub fn g(mode: Mode, gamma: f64) -> f64 {
    if mode.tiny {
        gamma * TINY_GAMMA_SCALE
    } else {
        gamma
    }
}

/// The sphere run at the paper's `gamma` (scaled for the mode), at both time steps.
pub fn pair(
    set: &RunSet,
    stage: &str,
    gamma: f64,
    mode: Mode,
) -> Result<(Arc<Trace>, Arc<Trace>), FigureError> {
    let gm = g(mode, gamma);
    Ok((
        set.get(stage, &runs::sphere(gm, mode.dt(), mode))?,
        set.get(stage, &runs::sphere(gm, mode.dt2(), mode))?,
    ))
}

/// Nesterenko's constants for spheres with E = 1/2 (`eq:constants`, `eq:numbers`).
pub fn constants() -> Result<NesterenkoConstants, FigureError> {
    Ok(NesterenkoConstants::new(runs::N_SPHERE, E0)?)
}

/// The ejections of a run in the reading `FIGURES.md` prescribes for it
/// (contact opening where every contact the pulse passed opened exactly once,
/// else the velocity minimum), with the contact census behind that choice.
pub fn ejections(trace: &Trace) -> (Reading, Vec<Ejection>, ContactCensus) {
    let census = ejection::contact_census(trace, sphere::passed(trace));
    let reading = sphere::prescribed_reading(&census);
    (reading, ejection::ejections(trace, reading), census)
}

/// Short name of a reading for plot notes.
pub fn reading_short(r: Reading) -> &'static str {
    match r {
        Reading::ContactOpening => "v_b at the opening of contact (k, k+1)",
        Reading::VelocityMinimum => {
            "v_b = first velocity minimum after the peak (contacts stay closed)"
        }
    }
}

/// An analysis error of `stage`.
pub fn err(stage: &str, message: impl Into<String>) -> FigureError {
    FigureError::Analysis {
        stage: stage.into(),
        message: message.into(),
    }
}

/// Adds `s` to `panel` only if it has a point the panel can draw (finite, and
/// positive on a log axis): a series with nothing to draw is left out rather
/// than failing the render (tiny mode, or an event that never happened).
pub fn push(panel: &mut crate::plot::Panel, s: crate::plot::Series) {
    let ok = s.points.iter().any(|&(x, y)| {
        x.is_finite() && y.is_finite() && (!panel.x_log || x > 0.0) && (!panel.y_log || y > 0.0)
    });
    if ok {
        panel.series.push(s);
    }
}
