//! Fig. 1 of the paper (`fig:energy`): total energy of the cylinder chain
//! (n = 2) against time on a log scale, for gamma = 0.001, 0.005, 0.007, with
//! the theory E0 e^{-gamma t} (from `eq:assumef`/`eq:energy`). A second panel,
//! not in the paper, shows the split into forward pulse and backscattered
//! energy that the claims `cyl.t_abrupt_drop` and
//! `cyl.t_backscatter_exceeds_pulse` are measured on.
//!
//! Claims: `cyl.energy_early`, `cyl.energy_late`, `cyl.t_abrupt_drop`,
//! `cyl.t_backscatter_exceeds_pulse`.

use super::{absent, judge, runs, Criterion, FigureError, Mode, RunSet, Stage, StageOutput};
use crate::analysis::energy;
use crate::ledger::{Equation, FigureMeta, Residual};
use crate::plot::{Figure, Panel, Series, Style};
use crate::sim::RunSpec;
use crate::table::LongTable;
use crate::theory;

/// The paper's friction coefficients for this figure.
pub const GAMMAS: [f64; 3] = [0.001, 0.005, 0.007];
/// Quick mode: friction strong enough that gamma t = 10..20 is reached by t = 2000.
pub const QUICK_GAMMAS: [f64; 3] = [0.005, 0.007, 0.01];
/// `cyl.energy_early` is measured at this gamma over gamma t <= 5.
pub const GAMMA_EARLY: f64 = 0.005;
pub const GAMMA_T_EARLY: f64 = 5.0;
/// `cyl.energy_late` is measured at this gamma at gamma t = 10.
pub const GAMMA_LATE: f64 = 0.01;
pub const GAMMA_T_LATE: f64 = 10.0;
/// The collapse times are measured at this gamma (paper: 8.6/gamma and 15.7/gamma).
pub const GAMMA_DROP: f64 = 0.001;
pub const QUICK_GAMMA_DROP: f64 = 0.01;
pub const PAPER_T_DROP: f64 = 8.6;
pub const PAPER_T_CROSS: f64 = 15.7;

/// Tiny mode (plumbing tests): friction strong enough for runs of t <= 150.
pub const TINY_GAMMAS: [f64; 3] = [0.05, 0.07, 0.1];

pub struct Fig01;

fn gammas(mode: Mode) -> &'static [f64] {
    match (mode.quick, mode.tiny) {
        (_, true) => &TINY_GAMMAS,
        (true, false) => &QUICK_GAMMAS,
        (false, false) => &GAMMAS,
    }
}

fn gamma_drop(mode: Mode) -> f64 {
    match (mode.quick, mode.tiny) {
        (_, true) => TINY_GAMMAS[2],
        (true, false) => QUICK_GAMMA_DROP,
        (false, false) => GAMMA_DROP,
    }
}

fn gamma_early(mode: Mode) -> f64 {
    if mode.tiny {
        TINY_GAMMAS[0]
    } else {
        GAMMA_EARLY
    }
}

fn gamma_late(mode: Mode) -> f64 {
    if mode.tiny {
        TINY_GAMMAS[2]
    } else {
        GAMMA_LATE
    }
}

/// Every gamma this stage needs runs for.
fn all_gammas(mode: Mode) -> Vec<f64> {
    let mut g: Vec<f64> = gammas(mode).to_vec();
    for extra in [gamma_early(mode), gamma_late(mode), gamma_drop(mode)] {
        if !g.contains(&extra) {
            g.push(extra);
        }
    }
    g
}

const DEF_SPLIT: &str = "forward pulse = the contiguous run of granules with positive velocity that contains the velocity maximum, with every contact from the one joining it to the granule behind; backscattered = everything behind it";

impl Stage for Fig01 {
    fn id(&self) -> &'static str {
        "fig01"
    }

    fn runs(&self, mode: Mode) -> Vec<RunSpec> {
        all_gammas(mode)
            .into_iter()
            .flat_map(|g| runs::cylinder_pair(g, mode))
            .collect()
    }

    fn build(&self, set: &RunSet, mode: Mode) -> Result<StageOutput, FigureError> {
        let (dt, dt2) = (mode.dt(), mode.dt2());
        let e0 = 0.5;
        let get = |g: f64, dt: f64| set.get(self.id(), &runs::cylinder(g, dt, mode));
        let mut table = LongTable::new(&[
            "gamma",
            "dt",
            "t",
            "energy",
            "pulse_energy",
            "back_energy",
            "theory",
        ]);
        let mut panel_a = Panel {
            title: "(a) total energy, n = 2".into(),
            x_label: "t".into(),
            y_label: "E(t)".into(),
            y_log: true,
            ..Panel::default()
        };
        let markers = crate::plot::MARKER_CYCLE;
        let mut residuals = Vec::new();
        for (i, &g) in gammas(mode).iter().enumerate() {
            let tr = get(g, dt)?;
            let tr2 = get(g, dt2)?;
            for (d, t) in [(dt, &tr), (dt2, &tr2)] {
                for s in &t.samples {
                    let th = theory::cyl_energy(s.t, g, e0)?;
                    table.push(
                        &format!("gamma={g}"),
                        &[g, d, s.t, s.energy, s.pulse_energy, s.back_energy, th],
                    );
                }
            }
            let stride = (tr.samples.len() / 50).max(1);
            panel_a.series.push(Series {
                label: format!("simulation, gamma = {g}"),
                points: tr
                    .samples
                    .iter()
                    .step_by(stride)
                    .map(|s| (s.t, s.energy))
                    .collect(),
                style: Style::Points(markers[i % 3]),
                color: i,
            });
            panel_a.series.push(Series {
                label: if i == 0 {
                    "E0 exp(-gamma t)".into()
                } else {
                    String::new()
                },
                points: tr
                    .samples
                    .iter()
                    .map(|s| Ok((s.t, theory::cyl_energy(s.t, g, e0)?)))
                    .collect::<Result<_, FigureError>>()?,
                style: Style::Line,
                color: i,
            });
            let dev = |t: &crate::sim::Trace| {
                energy::max_deviation(&t.samples, g, 1.0, e0, GAMMA_T_EARLY)
            };
            residuals.push(Residual {
                name: format!("max |E e^(gamma t)/E0 - 1|, gamma t <= 5, gamma = {g}"),
                value: dev(&tr),
                value_dt2: Some(dev(&tr2)),
                definition:
                    "largest relative deviation from the exponential law over the early times"
                        .into(),
            });
        }

        // cyl.energy_early
        let ge = gamma_early(mode);
        let early = |dt: f64| -> Result<f64, FigureError> {
            Ok(energy::max_deviation(
                &get(ge, dt)?.samples,
                ge,
                1.0,
                e0,
                GAMMA_T_EARLY,
            ))
        };
        let c_early = judge(
            "cyl.energy_early",
            "fig01",
            "max over gamma t <= 5 of |E(t) e^{gamma t}/E0 - 1| at gamma = 0.005, n = 2, from the energy samples",
            (early(dt)?, early(dt2)?),
            0.0,
            (dt, dt2),
            Criterion::Near { paper: 0.0, band: 0.05 },
            "the paper says 'about 0', read off a log-scale plot on which 5 % is about the smallest visible deviation",
        );
        // cyl.energy_late
        let late = |dt: f64| -> Result<f64, FigureError> {
            let gl = gamma_late(mode);
            let tr = get(gl, dt)?;
            let t = GAMMA_T_LATE / gl;
            let e = energy::at_time(&tr.samples, t, |s| s.energy).ok_or_else(|| {
                FigureError::Analysis {
                    stage: "fig01".into(),
                    message: format!("no sample at t = {t}"),
                }
            })?;
            Ok(e * (gl * t).exp() / e0)
        };
        let mut c_late = judge(
            "cyl.energy_late",
            "fig01",
            "E(t) e^{gamma t}/E0 at gamma t = 10, gamma = 0.01, n = 2, interpolated between energy samples",
            (late(dt)?, late(dt2)?),
            0.0,
            (dt, dt2),
            Criterion::Near { paper: 1.0, band: 0.1 },
            "the paper says the decay is exponential 'up to about 10/gamma', read off a log-scale plot: 10 %",
        );
        // Where the surplus energy sits, measured on the same run.
        let gl = gamma_late(mode);
        let trl = get(gl, dt)?;
        let tl = GAMMA_T_LATE / gl;
        let at = |f: fn(&crate::sim::Sample) -> f64| {
            energy::at_time(&trl.samples, tl, f).unwrap_or(f64::NAN)
        };
        let (e_tot, e_pot, e_pulse) = (
            at(|s| s.energy),
            at(|s| s.potential),
            at(|s| s.pulse_energy),
        );
        if let Some(f) = c_late.finding.as_mut() {
            f.push_str(&format!(
                "; at gamma t = 10 the pulse holds only {:.0} % of E(t), and {:.0} % of E(t) is contact energy. Our reading (seen in a one-off snapshot of this run at t = 1500, not measured by this stage): the chain behind the pulse stays compressed and nearly at rest, and such long compressed stretches relax slowly under friction (a mode of wavelength l has omega ~ 2 pi/l < gamma/2 and is overdamped), so E(t) falls more slowly than e^(-gamma t) once the pulse energy drops below theirs",
                100.0 * e_pulse / e_tot,
                100.0 * e_pot / e_tot
            ));
        }

        // Collapse times on the pulse/backscatter split.
        let gd = gamma_drop(mode);
        let drop_t = |dt: f64| -> Result<(f64, f64), FigureError> {
            let tr = get(gd, dt)?;
            let a = energy::t_abrupt_drop(&tr.samples, gd, 1.0).unwrap_or(f64::NAN);
            let b = energy::t_backscatter_exceeds_pulse(&tr.samples, gd).unwrap_or(f64::NAN);
            Ok((a, b))
        };
        let (a1, b1) = drop_t(dt)?;
        let (a2, b2) = drop_t(dt2)?;
        let def_drop = format!(
            "gamma t at which the pulse energy's decay rate, averaged over a window of width 1/gamma, first exceeds twice the theory rate gamma; gamma = {gd}, n = 2; {DEF_SPLIT}"
        );
        let c_drop = if a1.is_nan() && a2.is_nan() {
            let end = runs::t_end(gd, mode) * gd;
            absent(
                "cyl.t_abrupt_drop",
                "fig01",
                PAPER_T_DROP,
                &def_drop,
                format!("no faster-than-exponential drop of the pulse energy up to gamma t = {end} (the end of the run) at either time step: the pulse energy keeps decaying at about the theory rate, see panel (b)"),
                (dt, dt2),
            )
        } else {
            judge(
                "cyl.t_abrupt_drop",
                "fig01",
                &def_drop,
                (a1, a2),
                0.0,
                (dt, dt2),
                Criterion::Near { paper: PAPER_T_DROP, band: 0.05 * PAPER_T_DROP },
                "the paper gives '~8.6' without defining 'abrupt'; 5 % allows for the choice of definition",
            )
        };
        let c_cross = judge(
            "cyl.t_backscatter_exceeds_pulse",
            "fig01",
            &format!("first gamma t at which the backscattered energy exceeds the pulse energy; gamma = {gd}, n = 2; {DEF_SPLIT}"),
            (b1, b2),
            0.0,
            (dt, dt2),
            Criterion::Near { paper: PAPER_T_CROSS, band: 0.05 * PAPER_T_CROSS },
            "the paper gives '~15.7' without defining the split; 5 % allows for the choice of split",
        );

        // Panel (b): the split at the collapse gamma, against gamma t.
        let tr = get(gd, dt)?;
        let stride = (tr.samples.len() / 400).max(1);
        let pts = |f: &dyn Fn(&crate::sim::Sample) -> f64| -> Vec<(f64, f64)> {
            tr.samples
                .iter()
                .step_by(stride)
                .filter(|s| f(s) > 0.0)
                .map(|s| (gd * s.t, f(s)))
                .collect()
        };
        let panel_b = Panel {
            title: format!("(b) pulse and backscattered energy, gamma = {gd}"),
            x_label: "gamma t".into(),
            y_label: "energy".into(),
            y_log: true,
            series: vec![
                Series {
                    label: "total E(t)".into(),
                    points: pts(&|s| s.energy),
                    style: Style::Line,
                    color: 0,
                },
                Series {
                    label: "forward pulse".into(),
                    points: pts(&|s| s.pulse_energy),
                    style: Style::Dashed,
                    color: 1,
                },
                Series {
                    label: "backscattered".into(),
                    points: pts(&|s| s.back_energy),
                    style: Style::Dotted,
                    color: 2,
                },
                Series {
                    label: "E0 exp(-gamma t)".into(),
                    points: tr
                        .samples
                        .iter()
                        .step_by(stride)
                        .map(|s| Ok((gd * s.t, theory::cyl_energy(s.t, gd, e0)?)))
                        .collect::<Result<_, FigureError>>()?,
                    style: Style::Thin,
                    color: 3,
                },
            ],
            notes: vec![
                format!("abrupt drop at gamma t = {a1:.2} (paper 8.6)"),
                format!("backscatter > pulse at gamma t = {b1:.2} (paper 15.7)"),
            ],
            ..Panel::default()
        };

        // Added: the pulse energy alone at gamma t = 10 (the paper's theory is
        // about the pulse), and where the total energy leaves e^{-gamma t}.
        let pulse_late = |dt: f64| -> Result<f64, FigureError> {
            let tr = get(gl, dt)?;
            Ok(
                energy::at_time(&tr.samples, tl, |s| s.pulse_energy).unwrap_or(f64::NAN)
                    * (gl * tl).exp()
                    / e0,
            )
        };
        let c_pulse_late = judge(
            "cyl.pulse_energy_late",
            "fig01",
            &format!("forward-pulse energy times e^(gamma t)/E0 at gamma t = 10, gamma = {gl}, n = 2, interpolated between energy samples; {DEF_SPLIT}"),
            (pulse_late(dt)?, pulse_late(dt2)?),
            0.0,
            (dt, dt2),
            Criterion::Near { paper: 1.0, band: 0.1 },
            "eq:energy gives the pulse energy E0 e^(-gamma t) (E_p = 0.947 E0 asymptotically, so about 0.95); 10 % as for cyl.energy_late",
        );
        let mut c_drop = c_drop;
        let trd = get(gd, dt)?;
        let departs = energy::compensated(&trd.samples, gd, 1.0, e0)
            .into_iter()
            .find(|(_, c)| (c - 1.0).abs() > 0.1);
        if let (Some(f), Some((td, cd))) = (c_drop.finding.as_mut(), departs) {
            f.push_str(&format!(
                "; the total energy leaves e^(-gamma t) by 10 % at gamma t = {:.2}, {} the law (see cyl.energy_late for where that energy sits)",
                td * gd,
                if cd > 1.0 { "above it (slower decay), not below" } else { "below" }
            ));
        }
        let claims = vec![c_early, c_late, c_pulse_late, c_drop, c_cross];
        let meta = FigureMeta {
            id: "fig01".into(),
            title: "Total energy decay, cylinders (n = 2)".into(),
            caption: "Total energy decay as a function of time. The energy decays exponentially as e^{-gamma t} (lines). The symbols are the numerical simulations: circles for gamma=0.001, squares for gamma=0.005, diamonds for gamma=0.007.".into(),
            equations: vec![
                Equation { label: "eq:energy".into(), text: "E_p(t) = E_p e^{-gamma t} b^2(t)/lambda(t), with lambda ~ b^2: E(t) = E0 e^{-gamma t}".into() },
                Equation { label: "eq:assumef".into(), text: "x(k,t) = e^{-gamma t/2} b(t) f((k-t)/lambda(t))".into() },
            ],
            residuals,
            claims: claims.iter().map(|c| c.id.clone()).collect(),
            source: "src/figures/fig01_energy.rs".into(),
            dt,
            dt2,
            notes: vec![
                format!("Energy split: {DEF_SPLIT}."),
                if mode.quick {
                    format!("Quick mode: gamma = {:?}, runs capped at t = {}; collapse times at gamma = {gd}.", QUICK_GAMMAS, runs::QUICK_T_CAP)
                } else {
                    "Runs to gamma t = 20.".into()
                },
            ],
            ..FigureMeta::files_of("fig01", mode.quick)
        };
        Ok(StageOutput {
            table: table.finish(),
            figure: Some(Figure {
                panels: vec![panel_a, panel_b],
                rows: 1,
                cols: 2,
                width: 1500,
                height: 650,
                footer: None,
            }),
            meta,
            claims,
            params: format!(
                "n = 2, gamma = {:?}, dt = {dt} and {dt2}, t_end = 20/gamma (quick: capped at {})",
                gammas(mode),
                runs::QUICK_T_CAP
            ),
        })
    }
}
