//! Fig. 8 of the paper (`fig:kmaxhertz`): the granule with the largest
//! velocity, k_max, against time for spheres (n = 5/2) at gamma = 0, 0.001,
//! 0.005, 0.01, 0.012, ..., 0.02, 0.03, with `eq:kmax`
//! k_max = pi/(2 alpha) + (9 c0/gamma)(1 - e^{-gamma t/9}) (c0 t at gamma = 0),
//! c0 = 0.836 as the paper uses it. Log-log axes, so that the ten curves, from
//! t = 1 to 20000, are all visible. Quick mode caps the runs at t = 2000 and
//! the frictionless one at t = 400; `sph.kmax_lead` is then measured at
//! gamma = 0.005 (whose gamma t = 10 is t = 2000) instead of 0.001.
//!
//! Claims: `sph.pulse_speed`, `sph.pulse_speed_hsj` (added: the same speed
//! against the numerics of Hinch & Saint-Jean), `sph.kmax_lead`.

use super::sph_common::{self as sc, push};
use super::{judge, runs, Criterion, FigureError, Mode, RunSet, Stage, StageOutput};
use crate::analysis::{energy, fit};
use crate::ledger::{Equation, FigureMeta, Residual};
use crate::plot::{Figure, Panel, Series, Style};
use crate::sim::{RunSpec, Trace};
use crate::table::LongTable;
use crate::theory::NesterenkoConstants;

/// The paper's pulse speed (`eq:numbers`), used in its `eq:kmax` lines.
pub const PAPER_C0: f64 = 0.836;
/// Hinch & Saint-Jean's numerical speed, quoted by the paper.
pub const HSJ_C0: f64 = 0.84;
/// `sph.kmax_lead` is measured at this gamma at gamma t = 10.
pub const GAMMA_LEAD: f64 = 0.001;
pub const QUICK_GAMMA_LEAD: f64 = 0.005;
pub const GAMMA_T_LEAD: f64 = 10.0;
/// The speed is fitted on k_max(t) over t in [FIT_FROM x t_end, t_end].
pub const FIT_FROM: f64 = 0.25;

pub struct Fig08;

fn gamma_lead(mode: Mode) -> f64 {
    if mode.quick && !mode.tiny {
        QUICK_GAMMA_LEAD
    } else {
        GAMMA_LEAD
    }
}

/// eq:kmax with the pulse speed `c0` (the alpha of eq:constants).
fn kmax_theory(nc: &NesterenkoConstants, c0: f64, t: f64, g: f64) -> Result<f64, FigureError> {
    let d = nc.distance(t, g)? * c0 / nc.c0;
    Ok(0.5 * nc.width + d)
}

/// The speed of the k_max staircase: least-squares slope over the last 3/4 of the run.
pub fn speed(t: &Trace) -> Option<fit::LineFit> {
    let from = FIT_FROM * t.spec.t_end;
    let (xs, ys): (Vec<f64>, Vec<f64>) = t
        .samples
        .iter()
        .filter(|s| s.t >= from)
        .map(|s| (s.t, s.k_max as f64))
        .unzip();
    fit::line(&xs, &ys)
}

impl Stage for Fig08 {
    fn id(&self) -> &'static str {
        "fig08"
    }

    fn runs(&self, mode: Mode) -> Vec<RunSpec> {
        sc::GAMMAS
            .iter()
            .flat_map(|&g| runs::sphere_pair(sc::g(mode, g), mode))
            .collect()
    }

    fn build(&self, set: &RunSet, mode: Mode) -> Result<StageOutput, FigureError> {
        let (dt, dt2) = (mode.dt(), mode.dt2());
        let nc = sc::constants()?;
        let mut table = LongTable::new(&["gamma", "dt", "t", "k_max", "theory_c0_paper"]);
        let mut panel = Panel::new("k_max(t), spheres (n = 5/2)", "t", "k_max")
            .with_log_x()
            .with_log_y();
        let markers = crate::plot::MARKER_CYCLE;
        let mut residuals = Vec::new();
        for (i, &gp) in sc::GAMMAS.iter().enumerate() {
            let g = sc::g(mode, gp);
            let (tr, tr2) = sc::pair(set, self.id(), gp, mode)?;
            for (d, t) in [(dt, &tr), (dt2, &tr2)] {
                for s in &t.samples {
                    table.push(
                        &format!("gamma={g}"),
                        &[
                            g,
                            d,
                            s.t,
                            s.k_max as f64,
                            kmax_theory(&nc, PAPER_C0, s.t, g)?,
                        ],
                    );
                }
            }
            // Markers evenly spaced in log t.
            let mut pts = Vec::new();
            let mut next = 1.0f64;
            for s in &tr.samples {
                if s.t >= next {
                    pts.push((s.t, s.k_max as f64));
                    next = s.t * 1.25;
                }
            }
            push(
                &mut panel,
                Series::new(
                    format!("gamma = {g}"),
                    pts,
                    Style::Points(markers[i % markers.len()]),
                    i,
                ),
            );
            let line: Vec<(f64, f64)> = tr
                .samples
                .iter()
                .filter(|s| s.t >= 1.0)
                .map(|s| Ok((s.t, kmax_theory(&nc, PAPER_C0, s.t, g)?)))
                .collect::<Result<_, FigureError>>()?;
            push(
                &mut panel,
                Series::new(
                    if i == 0 { "eq:kmax, c0 = 0.836" } else { "" },
                    line,
                    Style::Thin,
                    i,
                ),
            );
            let dev = |t: &Trace| -> Result<f64, FigureError> {
                let t_max = if g > 0.0 {
                    GAMMA_T_LEAD / g
                } else {
                    f64::INFINITY
                };
                let mut m: f64 = 0.0;
                for s in t.samples.iter().filter(|s| s.t <= t_max && s.t >= 10.0) {
                    m = m.max((s.k_max as f64 - kmax_theory(&nc, PAPER_C0, s.t, g)?).abs());
                }
                Ok(m)
            };
            residuals.push(Residual {
                name: format!("max |k_max - eq:kmax| over 10 <= t <= 10/gamma, gamma = {g}"),
                value: dev(&tr)?,
                value_dt2: Some(dev(&tr2)?),
                definition: "largest distance in granules between the simulated k_max and eq:kmax with c0 = 0.836, up to gamma t = 10".into(),
            });
        }

        // Pulse speed, frictionless.
        let (t0, t02) = sc::pair(set, self.id(), 0.0, mode)?;
        let (f1, f2) = (speed(&t0), speed(&t02));
        let (v1, v2) = (
            f1.map_or(f64::NAN, |f| f.slope),
            f2.map_or(f64::NAN, |f| f.slope),
        );
        let se = f1.map_or(0.0, |f| f.slope_se);
        let def_speed = format!(
            "least-squares slope of k_max(t) (granule with the largest velocity, from the energy samples) over {:.0} <= t <= {:.0}, gamma = 0, n = 5/2",
            FIT_FROM * t0.spec.t_end,
            t0.spec.t_end
        );
        let c_speed = judge(
            "sph.pulse_speed",
            "fig08",
            &def_speed,
            (v1, v2),
            se,
            (dt, dt2),
            Criterion::Near {
                paper: PAPER_C0,
                band: 0.0005,
            },
            "the paper prints c0 = 0.836 to three digits: half a unit of the last digit",
        );
        let mut c_speed = c_speed;
        if let Some(f) = c_speed.finding.as_mut() {
            f.push_str("; it agrees with Hinch & Saint-Jean's numerical 0.84 (sph.pulse_speed_hsj): the continuum theory's c0 is about 0.5 % slow for the discrete chain");
        }
        let c_speed_hsj = judge(
            "sph.pulse_speed_hsj",
            "fig08",
            &def_speed,
            (v1, v2),
            se,
            (dt, dt2),
            Criterion::Near { paper: HSJ_C0, band: 0.005 },
            "Hinch & Saint-Jean's 0.84 as quoted by the paper, two digits: half a unit of the last digit",
        );

        // k_max lead at gamma t = 10.
        let gl = sc::g(mode, gamma_lead(mode));
        let (tl, tl2) = (
            set.get(self.id(), &runs::sphere(gl, dt, mode))?,
            set.get(self.id(), &runs::sphere(gl, dt2, mode))?,
        );
        let t_lead = GAMMA_T_LEAD / gl;
        let th_lead = kmax_theory(&nc, PAPER_C0, t_lead, gl)?;
        let lead = |t: &Trace| {
            if t.samples.last().is_some_and(|s| s.t >= t_lead - 1e-9) {
                energy::at_time(&t.samples, t_lead, |s| s.k_max as f64)
                    .map_or(f64::NAN, |k| k - th_lead)
            } else {
                f64::NAN
            }
        };
        let c_lead = judge(
            "sph.kmax_lead",
            "fig08",
            &format!("k_max (granule with the largest velocity, sample at t = {t_lead}) minus eq:kmax with c0 = 0.836 at gamma t = 10, gamma = {gl}, n = 5/2, in granules (eq:kmax there: {th_lead:.1})"),
            (lead(&tl), lead(&tl2)),
            0.0,
            (dt, dt2),
            Criterion::Near { paper: 0.0, band: 0.01 * th_lead },
            "the paper calls the agreement 'clearly excellent' on a plot of k_max: 1 % of k_max, about a symbol's size",
        );

        let computed_c0 = nc.c0;
        panel.notes = vec![
            "lines: eq:kmax with c0 = 0.836 (paper)".into(),
            format!("computed c0 = {computed_c0:.4}; fitted speed (gamma = 0) = {v1:.4}"),
        ];
        let claims = vec![c_speed, c_speed_hsj, c_lead];
        let meta = FigureMeta {
            id: "fig08".into(),
            title: "Granule with the maximum velocity against time, spheres".into(),
            caption: "Grain with the maximum velocity as a function of time. The symbols are simulation results, and the lines are Eq. (kmax). From top to bottom gamma = 0, 0.001, 0.005, 0.01, 0.012, 0.014, 0.016, 0.018, 0.02, 0.03. The gamma=0 curve is k_max=(pi/2 alpha)+c0 t.".into(),
            equations: vec![
                Equation { label: "eq:kmax".into(), text: "k_max = pi/(2 alpha) + (c0/gamma)(n+2)/(n-2)(1 - e^{-(n-2) gamma t/(n+2)}) = sqrt(5/2) pi/2 + (9 c0/gamma)(1 - e^{-gamma t/9})".into() },
                Equation { label: "eq:numbers".into(), text: "c0 = 0.836, A0 = 0.765 (n = 5/2, E = 1/2)".into() },
            ],
            residuals,
            claims: claims.iter().map(|c| c.id.clone()).collect(),
            source: "src/figures/fig08_kmax.rs".into(),
            dt,
            dt2,
            notes: vec![
                format!("Lines: eq:kmax with c0 = {PAPER_C0} as in the paper; the theory module's c0 from eq:constants with E = 1/2 is {computed_c0:.5}."),
                format!("Runs: gamma = 0 to t = {}, the others to gamma t = 20{}.", t0.spec.t_end, if mode.quick { format!(" capped at t = {}; sph.kmax_lead at gamma = {gl}", runs::QUICK_T_CAP) } else { String::new() }),
                format!("pi/(2 alpha) = {:.4} granules.", 0.5 * nc.width),
            ],
            ..FigureMeta::files_of("fig08", mode.quick)
        };
        Ok(StageOutput {
            table: table.finish(),
            figure: Some(Figure::single(panel)),
            meta,
            claims,
            params: format!(
                "n = 5/2, gamma = {:?}, dt = {dt} and {dt2}",
                sc::GAMMAS.map(|g| sc::g(mode, g))
            ),
        })
    }
}
