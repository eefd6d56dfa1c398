//! Fig. 4 of the paper (`fig:backscaling`), cylinders (n = 2): the backward
//! velocity of the last ejected granule against time (a, log-log) for gamma =
//! 0, 0.001, 0.005, 0.007, 0.01 with a slope -5/6 line, and (b) the same divided
//! by (1 + 5/2 gamma t) (`eq:larger`) with (N~/6) t^{-5/6} (`eq:vsubb`). The
//! unexpanded `eq:vfsubb` is compared too. Ejection is the first opening of the
//! contact (k, k+1), located inside the time step.
//!
//! Claims: `cyl.backscatter_c`, `cyl.vb_friction_ratio`, `cyl.vb_enhancement`.

use super::{judge, runs, Criterion, FigureError, Mode, RunSet, Stage, StageOutput};
use crate::analysis::ejection::{self, Ejection, Reading};
use crate::ledger::{Claim, Equation, FigureMeta, Residual};
use crate::plot::{Figure, Marker, Panel, Series, Style};
use crate::sim::{RunSpec, Trace};
use crate::table::LongTable;
use crate::theory;

/// The paper's friction coefficients.
pub const GAMMAS: [f64; 5] = [0.0, 0.001, 0.005, 0.007, 0.01];
/// `cyl.backscatter_c` is fitted over these granules (quick mode: up to the end of its run).
pub const FIT_K: (usize, usize) = (100, 1900);
/// The friction claims use this gamma at gamma t = 2 (ratio) and gamma t = 1 (enhancement).
pub const GAMMA_CLAIM: f64 = 0.01;
pub const GAMMA_T_RATIO: f64 = 2.0;
pub const GAMMA_T_ENHANCE: f64 = 1.0;
/// Theory comparisons start once the pulse is formed ("after this early period").
pub const T_FORMED: f64 = 100.0;
/// ... and end where first-order theory is meant to hold.
pub const GAMMA_T_MAX: f64 = 2.0;

const READING: Reading = Reading::ContactOpening;

/// The friction claims' gamma; tiny mode (runs to t = 150) needs a larger one.
fn claim_gamma(mode: Mode) -> f64 {
    if mode.tiny {
        0.05
    } else {
        GAMMA_CLAIM
    }
}

pub struct Fig04;

fn ej(tr: &Trace) -> Vec<Ejection> {
    ejection::ejections(tr, READING)
}

/// c in v_b = -c k^{-5/6}, least squares through the origin over granules in
/// `range`, with its standard error.
pub fn fit_c(ejs: &[Ejection], range: (usize, usize)) -> Option<(f64, f64)> {
    let pts: Vec<(f64, f64)> = ejs
        .iter()
        .filter(|e| e.granule >= range.0 && e.granule <= range.1)
        .map(|e| ((e.granule as f64).powf(-5.0 / 6.0), -e.v))
        .collect();
    if pts.len() < 3 {
        return None;
    }
    let sxx: f64 = pts.iter().map(|p| p.0 * p.0).sum();
    let c = pts.iter().map(|p| p.0 * p.1).sum::<f64>() / sxx;
    let ssr: f64 = pts.iter().map(|p| (p.1 - c * p.0).powi(2)).sum();
    Some((c, (ssr / (pts.len() - 1) as f64 / sxx).sqrt()))
}

/// rms of (v_b / theory(t) - 1) over ejections with t in [t0, t1].
fn rel_rms(ejs: &[Ejection], (t0, t1): (f64, f64), theory: &dyn Fn(f64) -> f64) -> f64 {
    let r: Vec<f64> = ejs
        .iter()
        .filter(|e| e.t >= t0 && e.t <= t1)
        .map(|e| e.v / theory(e.t) - 1.0)
        .collect();
    if r.is_empty() {
        return f64::NAN;
    }
    (r.iter().map(|x| x * x).sum::<f64>() / r.len() as f64).sqrt()
}

impl Stage for Fig04 {
    fn id(&self) -> &'static str {
        "fig04"
    }

    fn runs(&self, mode: Mode) -> Vec<RunSpec> {
        let mut g = GAMMAS.to_vec();
        if !g.contains(&claim_gamma(mode)) {
            g.push(claim_gamma(mode));
        }
        g.into_iter()
            .flat_map(|g| runs::cylinder_pair(g, mode))
            .collect()
    }

    fn build(&self, set: &RunSet, mode: Mode) -> Result<StageOutput, FigureError> {
        let id = self.id();
        let (dt, dt2) = (mode.dt(), mode.dt2());
        let nt = theory::CylinderConstants::new(0.5)?.n_tilde;
        let get = |g: f64, dt: f64| set.get(id, &runs::cylinder(g, dt, mode));
        let mut table = LongTable::new(&[
            "gamma",
            "dt",
            "granule",
            "t_ejection",
            "v_b",
            "v_b_scaled",
            "eq_vsubb",
            "eq_vfsubb",
            "eq_larger",
        ]);
        let mut pa = Panel {
            title: "(a) unscaled".into(),
            x_label: "t (ejection time)".into(),
            y_label: "-v_b".into(),
            x_log: true,
            y_log: true,
            ..Panel::default()
        };
        let mut pb = Panel {
            title: "(b) scaled by (1 + 5/2 gamma t)".into(),
            x_label: "t (ejection time)".into(),
            y_label: "-v_b / (1 + 5/2 gamma t)".into(),
            x_log: true,
            y_log: true,
            ..Panel::default()
        };
        let styles = [
            Style::Thick,
            Style::DashDot,
            Style::Dashed,
            Style::Dotted,
            Style::Thin,
        ];
        let mut residuals = Vec::new();
        let mut notes = vec![format!("Ejection reading: {}.", READING.describe())];
        for (i, &g) in GAMMAS.iter().enumerate() {
            let tr = get(g, dt)?;
            let tr2 = get(g, dt2)?;
            let ejs = ej(&tr);
            for (d, t) in [(dt, &tr), (dt2, &tr2)] {
                for e in ej(t) {
                    let sc = e.v / (1.0 + 2.5 * g * e.t);
                    let row = [
                        g,
                        d,
                        e.granule as f64,
                        e.t,
                        e.v,
                        sc,
                        theory::cyl_vb_frictionless(e.t, nt)?,
                        theory::cyl_vb_friction(e.t, g, nt)?,
                        theory::cyl_vb_first_order(e.t, g, nt)?,
                    ];
                    table.push(&format!("gamma={g}"), &row);
                }
            }
            let up = tr.stats.reached.saturating_sub(1);
            let census = ejection::contact_census(&tr, ejs.last().map(|e| e.granule).unwrap_or(up));
            notes.push(format!(
                "gamma = {g}: {} of {} contacts behind the pulse opened, {} opened more than once (the first opening is used).",
                census.opened, census.contacts, census.reopened
            ));
            let pos: Vec<&Ejection> = ejs.iter().filter(|e| e.v < 0.0 && e.t > 1.0).collect();
            pa.series.push(Series {
                label: format!("gamma = {g}"),
                points: pos.iter().map(|e| (e.t, -e.v)).collect(),
                style: styles[i],
                color: i,
            });
            pb.series.push(Series {
                label: format!("gamma = {g}"),
                points: pos
                    .iter()
                    .map(|e| (e.t, -e.v / (1.0 + 2.5 * g * e.t)))
                    .collect(),
                style: styles[i],
                color: i,
            });
            // Residuals against the theory over the formed-pulse range.
            let t_hi = if g > 0.0 {
                (GAMMA_T_MAX / g).min(tr.spec.t_end)
            } else {
                tr.spec.t_end
            };
            let range = (T_FORMED, t_hi);
            let ejs2 = ej(&tr2);
            let mut push = |name: &str, f: &dyn Fn(f64) -> f64| {
                residuals.push(Residual {
                    name: format!("{name}, gamma = {g}"),
                    value: rel_rms(&ejs, range, f),
                    value_dt2: Some(rel_rms(&ejs2, range, f)),
                    definition: format!(
                        "rms of (v_b / theory - 1) over ejections with t in [{}, {:.0}]",
                        range.0, range.1
                    ),
                });
            };
            if g == 0.0 {
                push("v_b vs eq:vsubb", &|t| {
                    theory::cyl_vb_frictionless(t, nt).unwrap_or(f64::NAN)
                });
            } else {
                push("v_b vs eq:vfsubb", &|t| {
                    theory::cyl_vb_friction(t, g, nt).unwrap_or(f64::NAN)
                });
                push("v_b vs eq:larger", &|t| {
                    theory::cyl_vb_first_order(t, g, nt).unwrap_or(f64::NAN)
                });
            }
        }
        let t_max = runs::t_end(0.0, mode);
        let line = |c: f64| -> Vec<(f64, f64)> {
            (0..=40)
                .map(|i| 10f64.powf(i as f64 / 40.0 * t_max.log10()))
                .map(|t| (t, c * t.powf(-5.0 / 6.0)))
                .collect()
        };
        pa.series.push(Series {
            label: "slope -5/6".into(),
            points: line(nt / 6.0),
            style: Style::LinePoints(Marker::Star),
            color: 6,
        });
        pb.series.push(Series {
            label: "(N~/6) t^(-5/6), eq:vsubb".into(),
            points: line(nt / 6.0),
            style: Style::LinePoints(Marker::Star),
            color: 6,
        });

        // cyl.backscatter_c
        let k_hi = FIT_K.1.min((runs::t_end(0.0, mode) * 0.95) as usize);
        let fit = |dt: f64| -> Result<(f64, f64), FigureError> {
            fit_c(&ej(&*get(0.0, dt)?), (FIT_K.0, k_hi)).ok_or_else(|| FigureError::Analysis {
                stage: id.into(),
                message: "too few ejections to fit c".into(),
            })
        };
        let ((c1, se1), (c2, _)) = (fit(dt)?, fit(dt2)?);
        let mut claims: Vec<Claim> = vec![judge(
            "cyl.backscatter_c",
            id,
            &format!(
                "c in v_b = -c k^(-5/6), least squares through the origin over granules {} <= k <= {k_hi}, gamma = 0, n = 2; {}",
                FIT_K.0,
                READING.describe()
            ),
            (c1, c2),
            se1,
            (dt, dt2),
            Criterion::Near { paper: 0.158, band: 0.0005 },
            "the paper prints 0.158: half a unit of its last digit",
        )];

        // cyl.vb_friction_ratio: v_b / eq:vfsubb at gamma t = 2.
        let gc = claim_gamma(mode);
        let ratio = |dt: f64| -> Result<f64, FigureError> {
            let tr = set.get(id, &runs::cylinder(gc, dt, mode))?;
            let t0 = GAMMA_T_RATIO / gc;
            let r: Vec<f64> = ej(&tr)
                .iter()
                .filter(|e| (e.t - t0).abs() <= 10.0)
                .map(|e| Ok(e.v / theory::cyl_vb_friction(e.t, gc, nt)?))
                .collect::<Result<_, FigureError>>()?;
            Ok(r.iter().sum::<f64>() / r.len().max(1) as f64)
        };
        claims.push(judge(
            "cyl.vb_friction_ratio",
            id,
            &format!("mean of v_b / eq:vfsubb over the granules ejected within 10 time units of gamma t = 2, gamma = {gc}, n = 2; {}", READING.describe()),
            (ratio(dt)?, ratio(dt2)?),
            0.0,
            (dt, dt2),
            Criterion::Near { paper: 1.0, band: 0.05 },
            "the paper's lowest-order theory, 'agreement with the theoretical line': 5 %",
        ));

        // cyl.vb_enhancement: same granule, with and without friction.
        let enhance = |dt: f64| -> Result<f64, FigureError> {
            let with = ej(&*set.get(id, &runs::cylinder(gc, dt, mode))?);
            let without = ej(&*get(0.0, dt)?);
            let t0 = GAMMA_T_ENHANCE / gc;
            let e = with
                .iter()
                .min_by(|a, b| (a.t - t0).abs().total_cmp(&(b.t - t0).abs()))
                .ok_or_else(|| FigureError::Analysis {
                    stage: id.into(),
                    message: "no ejection".into(),
                })?;
            let e0 = without
                .iter()
                .find(|x| x.granule == e.granule)
                .ok_or_else(|| FigureError::Analysis {
                    stage: id.into(),
                    message: format!("granule {} not ejected without friction", e.granule),
                })?;
            Ok(e.v / e0.v)
        };
        claims.push(judge(
            "cyl.vb_enhancement",
            id,
            &format!("v_b(gamma = {gc}) / v_b(gamma = 0) for the granule ejected nearest gamma t = 1 (k ~ 100), n = 2; {}", READING.describe()),
            (enhance(dt)?, enhance(dt2)?),
            0.0,
            (dt, dt2),
            Criterion::Above { threshold: 1.0 },
            "the paper: ejected granules move back faster with friction",
        ));

        let meta = FigureMeta {
            id: id.into(),
            title: "Backward velocity of the last ejected granule, cylinders".into(),
            caption: "Backward velocity of the last ejected granule as a function of time. The curves are for gamma=0 (thick line), 0.001 (dashed-dotted line), 0.005 (dashed line), 0.007 (dotted line), and 0.01 (thin line). The line with the star symbols in the second panel has slope -5/6. The slope of the frictionless curve is exactly -5/6, as predicted by HSJ.".into(),
            equations: vec![
                Equation { label: "eq:vsubb".into(), text: "v_b = -(N~/6) t^(-5/6) = -(N~/6) k^(-5/6), N~ = 0.949".into() },
                Equation { label: "eq:vfsubb".into(), text: "v_b = -(N~/6) e^(-gamma t/2) t^(-5/6) (1 + 3 gamma t)".into() },
                Equation { label: "eq:larger".into(), text: "v_b = -(N~/6) t^(-5/6) (1 + 5/2 gamma t)".into() },
            ],
            residuals,
            claims: claims.iter().map(|c| c.id.clone()).collect(),
            source: "src/figures/fig04_backscatter.rs".into(),
            dt,
            dt2,
            notes,
            ..FigureMeta::files_of(id, mode.quick)
        };
        Ok(StageOutput {
            table: table.finish(),
            figure: Some(Figure {
                panels: vec![pa, pb],
                rows: 1,
                cols: 2,
                width: 1500,
                height: 650,
                footer: None,
            }),
            meta,
            claims,
            params: format!("n = 2, gamma = {GAMMAS:?}, dt = {dt} and {dt2}"),
        })
    }
}
