//! Fig. 6 of the paper (`fig:vbgamma`): the backscattering velocity at
//! ejection against the friction coefficient for spheres (n = 5/2) at
//! t = 10, 15, 20, 40 and 100, from `eq:vbhertz` (theory only in the paper).
//! |v_b| = gamma sqrt(5/2) pi A0/6 e^{-4 gamma t/9} is largest at
//! gamma* = 9/(4t) = (n+2)/(2t); simulated points are added here at eight
//! gammas gamma* x (1/4, 1/2, 3/4, 1, 3/2, 2, 3, 4) for each t, each the
//! ejection velocity of the granule ejected at t (interpolated in time between
//! the two ejections around it) in the reading `FIGURES.md` prescribes.
//! Points whose ejected granule is closer than `K_FORMED` to the struck end
//! (where the solitary wave has not formed yet) are drawn as crosses and
//! named in a note, not as data.
//!
//! Claims: none of the ledger's ids; residuals: simulation over theory at the
//! theory minimum gamma* of each t.

use super::sph_common::{self as sc, push};
use super::{runs, FigureError, Mode, RunSet, Stage, StageOutput};
use crate::analysis::ejection::Reading;
use crate::analysis::sphere;
use crate::ledger::{Equation, FigureMeta, Residual};
use crate::plot::{Figure, Marker, Panel, Series, Style};
use crate::sim::RunSpec;
use crate::table::LongTable;
use crate::theory;

/// The paper's times.
pub const TIMES: [f64; 5] = [10.0, 15.0, 20.0, 40.0, 100.0];
/// Simulated gammas, as multiples of each curve's minimum gamma* = 9/(4t).
pub const FACTORS: [f64; 8] = [0.25, 0.5, 0.75, 1.0, 1.5, 2.0, 3.0, 4.0];
/// Line styles of the paper: t = 10 thick, 15 dotted, 20 dashed, 40 dot-dashed, 100 thin.
const STYLES: [Style; 5] = [
    Style::Thick,
    Style::Dotted,
    Style::Dashed,
    Style::DashDot,
    Style::Thin,
];
/// A point counts only if the granule ejected at t is at least this far from
/// the struck end: two pulse widths (2 pi/alpha = 9.9 granules). Nearer, the
/// frictionless start-up transient alone backscatters granules 1..6 at
/// 0.071..0.003, comparable with or larger than the friction effect.
pub const K_FORMED: usize = 10;

pub struct Fig06;

fn gamma_star(t: f64) -> Result<f64, FigureError> {
    Ok(theory::gamma_of_strongest_backscatter(runs::N_SPHERE, t)?)
}

/// The simulated points: (t, gamma) pairs.
fn points() -> Result<Vec<(f64, f64)>, FigureError> {
    let mut v = Vec::new();
    for &t in &TIMES {
        let gs = gamma_star(t)?;
        for f in FACTORS {
            // Rounded to 6 significant digits so the spec (and CSV) reads cleanly.
            let gm = format!("{:.5e}", gs * f).parse::<f64>().unwrap_or(gs * f);
            v.push((t, gm));
        }
    }
    Ok(v)
}

/// The run behind the point (t, gamma): to 1.5 t (at least t + 10).
fn spec(t: f64, gamma: f64, dt: f64) -> RunSpec {
    runs::hertz_short(runs::N_SPHERE, gamma, dt, (1.5 * t).max(t + 10.0))
}

impl Stage for Fig06 {
    fn id(&self) -> &'static str {
        "fig06"
    }

    fn runs(&self, mode: Mode) -> Vec<RunSpec> {
        points()
            .unwrap_or_default()
            .into_iter()
            .flat_map(|(t, g)| [spec(t, g, mode.dt()), spec(t, g, mode.dt2())])
            .collect()
    }

    fn build(&self, set: &RunSet, mode: Mode) -> Result<StageOutput, FigureError> {
        let (dt, dt2) = (mode.dt(), mode.dt2());
        let nc = sc::constants()?;
        let mut table = LongTable::new(&["t", "gamma", "vb", "dt", "granule", "formed"]);
        let mut panel = Panel::new(
            "v_b at ejection vs gamma, spheres (n = 5/2)",
            "gamma",
            "v_b",
        )
        .with_log_x();
        let (g_lo, g_hi) = (0.004f64, 1.2f64);
        let mut residuals = Vec::new();
        let mut unformed = Vec::new();
        let mut any_opening = false;
        for (i, &t) in TIMES.iter().enumerate() {
            // Theory curve.
            let m = 300;
            let curve: Vec<(f64, f64)> = (0..=m)
                .map(|j| {
                    let gm = g_lo * (g_hi / g_lo).powf(j as f64 / m as f64);
                    Ok((gm, theory::sph_vb_hertz(gm, t, nc.a0)?))
                })
                .collect::<Result<_, FigureError>>()?;
            for &(gm, v) in &curve {
                table.push(
                    &format!("theory t={t}"),
                    &[t, gm, v, f64::NAN, f64::NAN, f64::NAN],
                );
            }
            push(
                &mut panel,
                Series::new(format!("eq:vbhertz, t = {t}"), curve, STYLES[i], i),
            );
            // Simulated points.
            let mut good = Vec::new();
            let mut bad = Vec::new();
            let gs = gamma_star(t)?;
            for (tt, gm) in points()? {
                if tt != t {
                    continue;
                }
                let mut vals = [f64::NAN; 2];
                let mut formed = false;
                for (j, d) in [dt, dt2].into_iter().enumerate() {
                    let tr = set.get(self.id(), &spec(t, gm, d))?;
                    let (reading, ej, _) = sc::ejections(&tr);
                    any_opening |= reading == Reading::ContactOpening;
                    if let Some((v, k)) = sphere::vb_at(&ej, t) {
                        vals[j] = v;
                        let f = k >= K_FORMED;
                        if j == 0 {
                            formed = f;
                        }
                        table.push(
                            "simulation",
                            &[t, gm, v, d, k as f64, if f { 1.0 } else { 0.0 }],
                        );
                    }
                }
                if vals[0].is_finite() {
                    if formed {
                        good.push((gm, vals[0]));
                    } else {
                        bad.push((gm, vals[0]));
                    }
                }
                if (gm / gs - 1.0).abs() < 1e-4 {
                    let th = theory::sph_vb_hertz(gm, t, nc.a0)?;
                    residuals.push(Residual {
                        name: format!("simulated v_b / eq:vbhertz at gamma* = {gm:.4}, t = {t}"),
                        value: vals[0] / th,
                        value_dt2: Some(vals[1] / th),
                        definition: format!("at the theory's strongest backscatter gamma* = 9/(4t); pulse formed (ejected granule >= {K_FORMED}): {formed}"),
                    });
                }
            }
            if !bad.is_empty() {
                unformed.push(format!("t = {t}"));
            }
            let first_good = !good.is_empty()
                && !panel
                    .series
                    .iter()
                    .any(|s| s.style == Style::Points(Marker::Circle));
            push(
                &mut panel,
                Series::new(
                    if first_good {
                        "simulation (pulse formed)".to_string()
                    } else {
                        String::new()
                    },
                    good,
                    Style::Points(Marker::Circle),
                    i,
                ),
            );
            let first_cross = !panel_has_cross(&panel);
            push(
                &mut panel,
                Series::new(
                    if first_cross {
                        format!("not formed (granule < {K_FORMED})")
                    } else {
                        String::new()
                    },
                    bad,
                    Style::Points(Marker::Cross),
                    i,
                ),
            );
        }
        panel.notes.push(format!(
            "ejection reading: {}",
            sc::reading_short(if any_opening {
                Reading::ContactOpening
            } else {
                Reading::VelocityMinimum
            })
        ));
        if !unformed.is_empty() {
            panel.notes.push(format!(
                "crosses: pulse not formed yet ({}): granule ejected at t is < {K_FORMED}",
                unformed.join(", ")
            ));
        }
        // The paper: "as n increases the position of the minimum is shifted to
        // larger gamma and the absolute value of the minimum decreases".
        // |v_b(gamma*)| of eq:sphback at fixed t, on a grid of n.
        let mut prev = f64::NAN;
        let mut rising = Vec::new();
        let mut nn = 2.05;
        while nn <= 12.0 {
            let c = theory::NesterenkoConstants::new(nn, sc::E0)?;
            let gs_n = theory::gamma_of_strongest_backscatter(nn, 100.0)?;
            let v = c.backscatter_velocity(100.0, gs_n)?.abs();
            if v > prev {
                rising.push(nn);
            }
            prev = v;
            nn += 0.01;
        }
        let min_note = match (rising.first(), rising.last()) {
            (Some(a), Some(b)) => format!("The paper says the |minimum| of v_b(gamma) decreases as n increases; on eq:sphback it increases with n for about {a:.2} < n < {b:.2} (grid 0.01, any fixed t) and decreases elsewhere in 2.05..12."),
            _ => "On eq:sphback the |minimum| of v_b(gamma) decreases with n over 2.05..12, as the paper says.".into(),
        };
        let meta = FigureMeta {
            id: "fig06".into(),
            title: "Backscattering velocity against gamma at fixed times, spheres".into(),
            caption: "Backscattering velocity at the moment of ejection as a function of the friction parameter for spherical granules at different times as follows: t=10 (thick), 15 (dotted), 20 (dashed), 40 (dot-dashed), and 100 (thin).".into(),
            equations: vec![
                Equation { label: "eq:vbhertz".into(), text: "v_b = -gamma sqrt(5/2) pi A0/6 e^{-4 gamma t/9}".into() },
            ],
            residuals,
            claims: Vec::new(),
            source: "src/figures/fig06_vb_gamma.rs".into(),
            dt,
            dt2,
            notes: vec![
                format!("Simulated points (not in the paper): for each t, gamma = gamma* x {FACTORS:?} with gamma* = 9/(4t) the minimum of eq:vbhertz; each run lasts to max(1.5 t, t + 10); v_b is the ejection velocity of the granule ejected at t, interpolated in time between the two ejections around it."),
                format!("Ejection reading: {}. The contact-opening reading is used for a run only where every contact the pulse passed opened exactly once.", sc::reading_short(if any_opening { Reading::ContactOpening } else { Reading::VelocityMinimum })),
                format!("A point whose ejected granule is < {K_FORMED} (two pulse widths from the struck end) is drawn as a cross: there the solitary wave has not formed and the frictionless start-up transient dominates. Times with such points: {}.", if unformed.is_empty() { "none".to_string() } else { unformed.join(", ") }),
                min_note,
                if mode.quick { "Quick mode: the same points as the full mode (the runs are short), at the coarser time steps.".into() } else { "Full mode.".into() },
            ],
            ..FigureMeta::files_of("fig06", mode.quick)
        };
        Ok(StageOutput {
            table: table.finish(),
            figure: Some(Figure::single(panel)),
            meta,
            claims: Vec::new(),
            params: format!(
                "n = 5/2, t = {TIMES:?}, gamma = 9/(4t) x {FACTORS:?}, dt = {dt} and {dt2}"
            ),
        })
    }
}

fn panel_has_cross(p: &Panel) -> bool {
    p.series
        .iter()
        .any(|s| s.style == Style::Points(Marker::Cross))
}
