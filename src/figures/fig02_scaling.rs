//! Fig. 2 of the paper (`fig:scaling`), cylinders (n = 2): the scaled velocity
//! x_k' t^{1/6} e^{gamma t/2} against xi = (k - t - 0.25)/t^{1/3}, several times
//! in each panel, for gamma = 0, 0.001, 0.01, 0.02 (panels a-d), with the theory
//! f' of `eq:airy` (as velocity: N Ai^2(2^{1/3} xi), N = 2.431 for E = 1/2,
//! `eq:normalization`, from `eq:velocityf`). Also the shared implementation of
//! Fig. 3, which divides the ordinate by the amplitude correction
//! (1 + 27 gamma^3 t) of b(t) = t^{1/6}(1 + 27 gamma^3 t).
//!
//! Claims: `cyl.collapse_shift` (here), `cyl.amplitude_correction_improves` (Fig. 3).

use super::{judge, runs, Criterion, FigureError, Mode, RunSet, Stage, StageOutput};
use crate::analysis::{fit, profile};
use crate::ledger::{Claim, Equation, FigureMeta, Residual};
use crate::plot::{Figure, Panel, Series, Style};
use crate::sim::RunSpec;
use crate::table::LongTable;
use crate::theory;

/// The paper's panels.
pub const GAMMAS: [f64; 4] = [0.0, 0.001, 0.01, 0.02];
/// The paper's shift in k - t.
pub const PAPER_SHIFT: f64 = 0.25;
/// The theory's pulse region: from the first zero of Ai(2^{1/3} xi), xi_0 =
/// -1.856, to where the profile has fallen below 1e-4 of its peak.
pub const WINDOW: (f64, f64) = (-1.8558, 3.0);

/// Time range of the frictionless power-law and speed fits (FIGURES.md: t = 125..2000).
pub const T_FIT: (f64, f64) = (125.0, 2000.0);
pub const QUICK_T_FIT: (f64, f64) = (125.0, 1000.0);
pub const TINY_T_FIT: (f64, f64) = (20.0, 150.0);
/// Hinch & Saint-Jean's numerical pulse energy fraction, quoted by the paper.
pub const HSJ_PULSE_FRACTION: f64 = 0.962;

pub struct Fig02;

fn t_fit(mode: Mode) -> (f64, f64) {
    match (mode.quick, mode.tiny) {
        (_, true) => TINY_T_FIT,
        (true, false) => QUICK_T_FIT,
        (false, false) => T_FIT,
    }
}

/// The frictionless pulse claims: speed, width and peak exponents, energy fraction.
fn frictionless_claims(id: &str, set: &RunSet, mode: Mode) -> Result<Vec<Claim>, FigureError> {
    let (dt, dt2) = (mode.dt(), mode.dt2());
    let (t0, t1) = t_fit(mode);
    let series = |dt: f64| -> Result<Vec<crate::sim::Sample>, FigureError> {
        let tr = set.get(id, &runs::cylinder(0.0, dt, mode))?;
        Ok(tr
            .samples
            .iter()
            .filter(|s| s.t >= t0 && s.t <= t1)
            .copied()
            .collect())
    };
    let (s1, s2) = (series(dt)?, series(dt2)?);
    let none = || FigureError::Analysis {
        stage: id.into(),
        message: "too few samples to fit".into(),
    };
    let speed = |s: &[crate::sim::Sample]| {
        fit::line(
            &s.iter().map(|r| r.t).collect::<Vec<_>>(),
            &s.iter().map(|r| r.k_max as f64).collect::<Vec<_>>(),
        )
    };
    let (f1, f2) = (speed(&s1).ok_or_else(none)?, speed(&s2).ok_or_else(none)?);
    let pl = |s: &[crate::sim::Sample], f: fn(&crate::sim::Sample) -> f64| {
        fit::power_law(
            &s.iter().map(|r| r.t).collect::<Vec<_>>(),
            &s.iter().map(f).collect::<Vec<_>>(),
        )
    };
    let (w1, w2) = (
        pl(&s1, |r| r.width).ok_or_else(none)?,
        pl(&s2, |r| r.width).ok_or_else(none)?,
    );
    let (v1, v2) = (
        pl(&s1, |r| r.v_max).ok_or_else(none)?,
        pl(&s2, |r| r.v_max).ok_or_else(none)?,
    );
    let frac = |dt: f64| -> Result<f64, FigureError> {
        let tr = set.get(id, &runs::cylinder(0.0, dt, mode))?;
        let last = tr.samples.last().ok_or_else(none)?;
        Ok(last.pulse_energy / last.energy)
    };
    let t_end = runs::t_end(0.0, mode);
    let mut claims = vec![
        judge(
            "cyl.pulse_speed",
            id,
            &format!("least-squares slope of k_max(t) (the granule with the largest velocity) over t = {t0}..{t1}, gamma = 0, n = 2, granules per unit time"),
            (f1.slope, f2.slope),
            f1.slope_se,
            (dt, dt2),
            Criterion::Near { paper: 1.0, band: 0.01 },
            "the peak sits at xi_peak t^(1/3) behind k = t, which bends k_max(t) by a few tenths of a percent over this range: 1 %",
        ),
        judge(
            "cyl.width_exponent",
            id,
            &format!("exponent of a power-law fit of the velocity pulse's full width at half maximum over t = {t0}..{t1}, gamma = 0, n = 2"),
            (w1.1, w2.1),
            w1.3,
            (dt, dt2),
            Criterion::Near { paper: 1.0 / 3.0, band: 0.01 },
            "an asymptotic exponent fitted over a finite range of t: 0.01",
        ),
        judge(
            "cyl.peak_velocity_exponent",
            id,
            &format!("exponent of a power-law fit of the peak velocity over t = {t0}..{t1}, gamma = 0, n = 2"),
            (v1.1, v2.1),
            v1.3,
            (dt, dt2),
            Criterion::Near { paper: -1.0 / 6.0, band: 0.01 },
            "an asymptotic exponent fitted over a finite range of t: 0.01",
        ),
        judge(
            "cyl.pulse_energy_fraction",
            id,
            &format!("pulse energy / total energy at t = {t_end}, gamma = 0, n = 2; pulse = the contiguous run of positive-velocity granules around the peak, with its contacts"),
            (frac(dt)?, frac(dt2)?),
            0.0,
            (dt, dt2),
            Criterion::Near { paper: 0.947, band: 0.0005 },
            "the paper prints the theory value 0.947: half a unit of its last digit",
        ),
    ];
    let measured = claims[3].value.unwrap_or(f64::NAN);
    if let Some(f) = claims[3].finding.as_mut() {
        f.push_str(&format!(
            "; Hinch & Saint-Jean's numerics gave {HSJ_PULSE_FRACTION}, {:+.4} from this value",
            HSJ_PULSE_FRACTION - measured
        ));
    }
    Ok(claims)
}

pub(crate) fn profile_runs(mode: Mode) -> Vec<RunSpec> {
    GAMMAS
        .iter()
        .flat_map(|&g| runs::cylinder_pair(g, mode))
        .collect()
}

fn scale(t: f64, gamma: f64, corrected: bool) -> Result<f64, FigureError> {
    Ok(if corrected {
        theory::cyl_corrected_velocity_scale(t, gamma)?
    } else {
        theory::cyl_velocity_scale(t, gamma)?
    })
}

/// Mean collapse residual of one run's snapshots (shift 0.25).
fn mean_residual(
    tr: &crate::sim::Trace,
    gamma: f64,
    corrected: bool,
    n_norm: f64,
) -> Result<f64, FigureError> {
    let th = |xi: f64| theory::scaled_velocity_profile(xi, n_norm);
    let mut sum = 0.0;
    for snap in &tr.snapshots {
        let pts = profile::scaled(snap, PAPER_SHIFT, scale(snap.t, gamma, corrected)?);
        sum += profile::residual(&pts, &th, WINDOW);
    }
    Ok(sum / tr.snapshots.len().max(1) as f64)
}

/// Figures 2 (`corrected = false`) and 3 (`corrected = true`).
pub(crate) fn build_profiles(
    id: &str,
    set: &RunSet,
    mode: Mode,
    corrected: bool,
) -> Result<StageOutput, FigureError> {
    let (dt, dt2) = (mode.dt(), mode.dt2());
    let consts = theory::CylinderConstants::new(0.5)?;
    let n_norm = consts.n_norm;
    let th = |xi: f64| theory::scaled_velocity_profile(xi, n_norm);
    let mut table = LongTable::new(&["gamma", "t", "k", "xi", "scaled_velocity", "theory"]);
    let mut panels = Vec::new();
    let mut residuals = Vec::new();
    let mut resid_by_gamma = Vec::new();
    let markers = crate::plot::MARKER_CYCLE;
    for (p, &g) in GAMMAS.iter().enumerate() {
        let tr = set.get(id, &runs::cylinder(g, dt, mode))?;
        let tr2 = set.get(id, &runs::cylinder(g, dt2, mode))?;
        let mut panel = Panel {
            title: format!("({}) gamma = {g:.3}", ["a", "b", "c", "d"][p]),
            x_label: "xi = (k - t - 0.25) / t^(1/3)".into(),
            y_label: if corrected {
                "x_k' t^(1/6) e^(gamma t/2) / (1 + 27 gamma^3 t)".into()
            } else {
                "x_k' t^(1/6) e^(gamma t/2)".into()
            },
            x_range: Some((-8.0, 4.0)),
            ..Panel::default()
        };
        for (i, snap) in tr.snapshots.iter().enumerate() {
            let pts = profile::scaled(snap, PAPER_SHIFT, scale(snap.t, g, corrected)?);
            let shown: Vec<(f64, f64)> = pts
                .iter()
                .copied()
                .filter(|(x, _)| (-8.0..=4.0).contains(x))
                .collect();
            for (k, &(x, y)) in pts.iter().enumerate() {
                if (-8.0..=4.0).contains(&x) {
                    table.push(
                        &format!("gamma={g},t={}", snap.t),
                        &[g, snap.t, (k + 1) as f64, x, y, th(x)],
                    );
                }
            }
            panel.series.push(Series {
                label: format!("t = {}", snap.t),
                points: shown,
                style: Style::Points(markers[i % markers.len()]),
                color: i,
            });
        }
        let curve: Vec<(f64, f64)> = (0..=600)
            .map(|i| -8.0 + 12.0 * i as f64 / 600.0)
            .map(|x| (x, th(x)))
            .collect();
        panel.series.push(Series {
            label: "theory N Ai^2(2^(1/3) xi)".into(),
            points: curve,
            style: Style::Thick,
            color: 7,
        });
        let r1 = mean_residual(&tr, g, corrected, n_norm)?;
        let r2 = mean_residual(&tr2, g, corrected, n_norm)?;
        panel.notes.push(format!("collapse residual {r1:.4}"));
        residuals.push(Residual {
            name: format!("collapse residual, gamma = {g}"),
            value: r1,
            value_dt2: Some(r2),
            definition: format!(
                "rms of (scaled velocity - N Ai^2(2^(1/3) xi)) over granules with xi in [{}, {}], divided by the theory's peak, averaged over the snapshot times; shift 0.25",
                WINDOW.0, WINDOW.1
            ),
        });
        resid_by_gamma.push((g, r1, r2));
        panels.push(panel);
    }

    let mut claims: Vec<Claim> = Vec::new();
    if !corrected {
        // cyl.collapse_shift on the frictionless run at its last snapshot.
        let shift = |dt: f64| -> Result<(f64, f64), FigureError> {
            let tr = set.get(id, &runs::cylinder(0.0, dt, mode))?;
            let snap = tr.snapshots.last().ok_or_else(|| FigureError::Analysis {
                stage: id.into(),
                message: "no snapshot".into(),
            })?;
            Ok((
                profile::best_shift(snap, scale(snap.t, 0.0, false)?, &th, WINDOW),
                snap.t,
            ))
        };
        let (s1, t1) = shift(dt)?;
        let (s2, _) = shift(dt2)?;
        let mut c = judge(
            "cyl.collapse_shift",
            id,
            &format!(
                "the shift s minimising the rms residual of x_k' t^(1/6) against N Ai^2(2^(1/3) xi), xi = (k - t - s)/t^(1/3), over xi in [{}, {}] at t = {t1}, gamma = 0, n = 2",
                WINDOW.0, WINDOW.1
            ),
            (s1, s2),
            0.0,
            (dt, dt2),
            Criterion::Near { paper: PAPER_SHIFT, band: 0.005 },
            "the paper prints 0.25: half a unit of its last digit",
        );
        if let Some(f) = c.finding.as_mut() {
            f.push_str(&format!(
                "; granules are numbered from 1 (the struck one), as in the paper: numbered from 0 (k - 1 in place of k) the best shift would be {:.3}",
                s1 - 1.0
            ));
        }
        claims.push(c);
        claims.extend(frictionless_claims(id, set, mode)?);
        let tr0 = set.get(id, &runs::cylinder(0.0, dt, mode))?;
        for snap in &tr0.snapshots {
            residuals.push(Residual {
                name: format!("best shift s at t = {}, gamma = 0", snap.t),
                value: profile::best_shift(snap, scale(snap.t, 0.0, false)?, &th, WINDOW),
                value_dt2: None,
                definition: "least-squares shift (see cyl.collapse_shift), per snapshot: it drifts with t as the O(t^(-2/3)) corrections fade".into(),
            });
        }
        residuals.push(Residual {
            name: "best shift s at the last snapshot, gamma = 0".into(),
            value: s1,
            value_dt2: Some(s2),
            definition: "least-squares shift (see cyl.collapse_shift)".into(),
        });
        // The normalisation itself: peak height and half-maximum width of the
        // scaled profile against the theory's, which has no free parameter.
        let norm = |dt: f64| -> Result<(f64, f64), FigureError> {
            let tr = set.get(id, &runs::cylinder(0.0, dt, mode))?;
            let snap = tr.snapshots.last().ok_or_else(|| FigureError::Analysis {
                stage: id.into(),
                message: "no snapshot".into(),
            })?;
            let pts = profile::scaled(snap, PAPER_SHIFT, scale(snap.t, 0.0, false)?);
            let ys: Vec<f64> = pts.iter().map(|p| p.1).collect();
            let kmax = ys
                .iter()
                .enumerate()
                .fold(0, |b, (i, &y)| if y > ys[b] { i } else { b });
            let w_sim =
                crate::sim::observe::half_max_width(&ys, kmax, ys.len() - 1) / snap.t.cbrt();
            let grid: Vec<f64> = (0..=6000)
                .map(|i| th(-6.0 + 10.0 * i as f64 / 6000.0))
                .collect();
            let gmax = grid
                .iter()
                .enumerate()
                .fold(0, |b, (i, &y)| if y > grid[b] { i } else { b });
            let w_th =
                crate::sim::observe::half_max_width(&grid, gmax, grid.len() - 1) * 10.0 / 6000.0;
            Ok((ys[kmax] / grid[gmax], w_sim / w_th))
        };
        let ((a1, w1), (a2, w2)) = (norm(dt)?, norm(dt2)?);
        residuals.push(Residual {
            name: "peak height / theory peak, last snapshot, gamma = 0".into(),
            value: a1,
            value_dt2: Some(a2),
            definition: "largest x_k' t^(1/6) over the largest N Ai^2(2^(1/3) xi), N = 2.431: tests the amplitude normalisation b = t^(1/6) with E_p = 0.947 E".into(),
        });
        residuals.push(Residual {
            name: "half-maximum width / theory width, last snapshot, gamma = 0".into(),
            value: w1,
            value_dt2: Some(w2),
            definition: "full width at half maximum of the scaled profile (granules / t^(1/3)) over that of N Ai^2(2^(1/3) xi): tests lambda = t^(1/3) with no extra constant".into(),
        });
    } else {
        // Does the amplitude correction improve the collapse? Ratio of the
        // corrected to the uncorrected residual in the strongest-friction panel.
        let g = GAMMAS[3];
        let tr = set.get(id, &runs::cylinder(g, dt, mode))?;
        let tr2 = set.get(id, &runs::cylinder(g, dt2, mode))?;
        let ratio = |tr: &crate::sim::Trace| -> Result<f64, FigureError> {
            Ok(mean_residual(tr, g, true, n_norm)? / mean_residual(tr, g, false, n_norm)?)
        };
        claims.push(judge(
            "cyl.amplitude_correction_improves",
            id,
            "collapse residual with b(t) = t^(1/6)(1 + 27 gamma^3 t) divided by the residual without it, gamma = 0.02 (panel d), averaged over the snapshot times",
            (ratio(&tr)?, ratio(&tr2)?),
            0.0,
            (dt, dt2),
            Criterion::Below { threshold: 1.0 },
            "the paper says the correction improves the collapse: the ratio must be below 1",
        ));
    }

    let fig = if corrected { "3" } else { "2" };
    let meta = FigureMeta {
        id: id.into(),
        title: if corrected {
            "Scaled velocity pulse with the amplitude correction, cylinders".into()
        } else {
            "Scaled velocity pulse, cylinders".into()
        },
        caption: if corrected {
            "Chain of cylindrical granules: velocity pulse corrected for higher order frictional effects as a function of scaled position for different friction coefficients. (a) gamma = 0.000, (b) 0.001, (c) 0.010, (d) 0.020.".into()
        } else {
            "Chain of cylindrical granules: scaled velocity pulse as a function of scaled position for different friction coefficients. (a) gamma = 0.000, (b) 0.001, (c) 0.010, (d) 0.020.".into()
        },
        equations: vec![
            Equation { label: "eq:airy".into(), text: "f(xi) = N int_xi^inf Ai^2(2^(1/3) y) dy, so -f'(xi) = N Ai^2(2^(1/3) xi)".into() },
            Equation { label: "eq:normalization".into(), text: format!("N = [E_p / int_xi0^inf Ai^4(2^(1/3) y) dy]^(1/2) = 3.533 sqrt(E_p); here N = {n_norm:.4}") },
            Equation { label: "eq:velocityf".into(), text: "x'(k,t) = -e^(-gamma t/2) (b/lambda) f'((k-t)/lambda), b = t^(1/6), lambda = t^(1/3)".into() },
        ],
        residuals,
        claims: claims.iter().map(|c| c.id.clone()).collect(),
        source: if corrected { "src/figures/fig03_corrected.rs (shared code in src/figures/fig02_scaling.rs)".into() } else { "src/figures/fig02_scaling.rs".into() },
        dt,
        dt2,
        notes: vec![
            format!("Snapshots at t = {:?} (times past the end of a run are absent); the theory curve has no free parameter.", runs::cylinder_snapshots(mode)),
            "The theory normalisation (b = t^(1/6), lambda = t^(1/3) with no extra constants, E_p = 0.947 E) is the paper's; the residuals test it.".into(),
            format!("Figure {fig} of the paper."),
        ],
        ..FigureMeta::files_of(id, mode.quick)
    };
    Ok(StageOutput {
        table: table.finish(),
        figure: Some(Figure {
            panels,
            rows: 2,
            cols: 2,
            width: 1300,
            height: 1000,
            footer: None,
        }),
        meta,
        claims,
        params: format!("n = 2, gamma = {GAMMAS:?}, shift = {PAPER_SHIFT}, dt = {dt} and {dt2}"),
    })
}

impl Stage for Fig02 {
    fn id(&self) -> &'static str {
        "fig02"
    }
    fn runs(&self, mode: Mode) -> Vec<RunSpec> {
        profile_runs(mode)
    }
    fn build(&self, set: &RunSet, mode: Mode) -> Result<StageOutput, FigureError> {
        build_profiles(self.id(), set, mode, false)
    }
}
