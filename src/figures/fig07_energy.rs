//! Fig. 7 of the paper (`fig:energyhertz`): total energy of the sphere chain
//! (n = 5/2) against time on a log scale for gamma = 0.010, 0.012, ..., 0.020,
//! with the theory E0 e^{-(10/9) gamma t} (`eq:timedep` and the text after
//! it: the pulse energy decays as e^{-2n gamma t/(n+2)}). A second panel, not
//! in the paper, shows the split into forward pulse and backscattered energy
//! at gamma = 0.01, on which `sph.t_abrupt_drop` and
//! `sph.t_backscatter_exceeds_pulse` are measured. Quick mode runs the same
//! gammas to the same gamma t = 20 (all end by t = 2000), at the coarser steps.
//!
//! Claims: `sph.energy_early`, `sph.energy_late`, `sph.t_abrupt_drop`,
//! `sph.t_backscatter_exceeds_pulse`, and (added) `sph.pulse_energy_late`.

use super::sph_common::{self as sc, push};
use super::{absent, judge, Criterion, FigureError, Mode, RunSet, Stage, StageOutput};
use crate::analysis::energy;
use crate::ledger::{Equation, FigureMeta, Residual};
use crate::plot::{Figure, Panel, Series, Style};
use crate::sim::{RunSpec, Sample, Trace};
use crate::table::LongTable;
use crate::theory;

/// `sph.energy_early`, `sph.energy_late` and the collapse times are measured at this gamma.
pub const GAMMA_CLAIMS: f64 = 0.01;
pub const GAMMA_T_EARLY: f64 = 5.0;
pub const GAMMA_T_LATE: f64 = 10.0;
pub const PAPER_T_DROP: f64 = 8.3;
pub const PAPER_T_CROSS: f64 = 16.2;

const DEF_SPLIT: &str = "forward pulse = the contiguous run of granules with positive velocity that contains the velocity maximum, with every contact from the one joining it to the granule behind; backscattered = everything behind it (the split of fig01)";

pub struct Fig07;

fn rate() -> Result<f64, FigureError> {
    Ok(theory::energy_decay_rate(2.5)?)
}

impl Stage for Fig07 {
    fn id(&self) -> &'static str {
        "fig07"
    }

    fn runs(&self, mode: Mode) -> Vec<RunSpec> {
        sc::GAMMAS_MID
            .iter()
            .flat_map(|&g| super::runs::sphere_pair(sc::g(mode, g), mode))
            .collect()
    }

    fn build(&self, set: &RunSet, mode: Mode) -> Result<StageOutput, FigureError> {
        let (dt, dt2) = (mode.dt(), mode.dt2());
        let r = rate()?;
        let e0 = sc::E0;
        let th = |t: f64, g: f64| e0 * (-r * g * t).exp();
        let mut table = LongTable::new(&[
            "gamma",
            "dt",
            "t",
            "energy",
            "pulse_energy",
            "back_energy",
            "theory",
        ]);
        let mut panel_a =
            Panel::new("(a) total energy, spheres (n = 5/2)", "t", "E(t)").with_log_y();
        let markers = crate::plot::MARKER_CYCLE;
        let mut residuals = Vec::new();
        for (i, &gp) in sc::GAMMAS_MID.iter().enumerate() {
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
                            s.energy,
                            s.pulse_energy,
                            s.back_energy,
                            th(s.t, g),
                        ],
                    );
                }
            }
            let stride = (tr.samples.len() / 40).max(1);
            push(
                &mut panel_a,
                Series::new(
                    format!("gamma = {g}"),
                    tr.samples
                        .iter()
                        .step_by(stride)
                        .map(|s| (s.t, s.energy))
                        .collect(),
                    Style::Points(markers[i % markers.len()]),
                    i,
                ),
            );
            push(
                &mut panel_a,
                Series::new(
                    if i == 0 {
                        "E0 exp(-(10/9) gamma t)"
                    } else {
                        ""
                    },
                    tr.samples.iter().map(|s| (s.t, th(s.t, g))).collect(),
                    Style::Line,
                    i,
                ),
            );
            let dev = |t: &Trace| energy::max_deviation(&t.samples, g, r, e0, GAMMA_T_EARLY);
            residuals.push(Residual {
                name: format!("max |E e^(10 gamma t/9)/E0 - 1|, gamma t <= 5, gamma = {g}"),
                value: dev(&tr),
                value_dt2: Some(dev(&tr2)),
                definition:
                    "largest relative deviation from the exponential law over the early times"
                        .into(),
            });
        }

        let gc = sc::g(mode, GAMMA_CLAIMS);
        let (tc, tc2) = sc::pair(set, self.id(), GAMMA_CLAIMS, mode)?;
        let early = |t: &Trace| energy::max_deviation(&t.samples, gc, r, e0, GAMMA_T_EARLY);
        let c_early = judge(
            "sph.energy_early",
            "fig07",
            &format!("max over gamma t <= 5 of |E(t) e^{{10 gamma t/9}}/E0 - 1| at gamma = {gc}, n = 5/2, from the energy samples"),
            (early(&tc), early(&tc2)),
            0.0,
            (dt, dt2),
            Criterion::Near { paper: 0.0, band: 0.05 },
            "the paper says the decay is e^{-(10/9) gamma t}, read off a log-scale plot on which 5 % is about the smallest visible deviation",
        );
        let late = |t: &Trace| {
            let tt = GAMMA_T_LATE / gc;
            energy::at_time(&t.samples, tt, |s| s.energy)
                .filter(|_| t.samples.last().is_some_and(|s| s.t >= tt))
                .map_or(f64::NAN, |e| e * (r * gc * tt).exp() / e0)
        };
        let c_late = judge(
            "sph.energy_late",
            "fig07",
            &format!("E(t) e^{{10 gamma t/9}}/E0 at gamma t = 10, gamma = {gc}, n = 5/2, interpolated between energy samples"),
            (late(&tc), late(&tc2)),
            0.0,
            (dt, dt2),
            Criterion::Near { paper: 1.0, band: 0.1 },
            "the paper says the decay is exponential 'within a time range of O(10/gamma)', read off a log-scale plot: 10 %",
        );
        let drop = |t: &Trace| {
            (
                energy::t_abrupt_drop(&t.samples, gc, r).unwrap_or(f64::NAN),
                energy::t_backscatter_exceeds_pulse(&t.samples, gc).unwrap_or(f64::NAN),
            )
        };
        let (a1, b1) = drop(&tc);
        let (a2, b2) = drop(&tc2);
        let end_gt = tc.spec.t_end * gc;
        let def_drop = format!("gamma t at which the pulse energy's decay rate, averaged over a window of width 1/gamma, first exceeds twice the theory rate (10/9) gamma; gamma = {gc}, n = 5/2; {DEF_SPLIT}");
        let c_drop = if a1.is_nan() && a2.is_nan() {
            absent("sph.t_abrupt_drop", "fig07", PAPER_T_DROP, &def_drop,
                format!("no faster-than-exponential drop of the pulse energy up to gamma t = {end_gt} at either time step"), (dt, dt2))
        } else {
            judge("sph.t_abrupt_drop", "fig07", &def_drop, (a1, a2), 0.0, (dt, dt2),
                Criterion::Near { paper: PAPER_T_DROP, band: 0.05 * PAPER_T_DROP },
                "the paper gives '~8.3' without defining 'abrupt'; 5 % allows for the choice of definition")
        };
        let def_cross = format!("first gamma t at which the backscattered energy exceeds the pulse energy; gamma = {gc}, n = 5/2; {DEF_SPLIT}");
        let c_cross = if b1.is_nan() && b2.is_nan() {
            absent("sph.t_backscatter_exceeds_pulse", "fig07", PAPER_T_CROSS, &def_cross,
                format!("the backscattered energy never exceeds the pulse energy up to gamma t = {end_gt} at either time step"), (dt, dt2))
        } else {
            judge("sph.t_backscatter_exceeds_pulse", "fig07", &def_cross, (b1, b2), 0.0, (dt, dt2),
                Criterion::Near { paper: PAPER_T_CROSS, band: 0.05 * PAPER_T_CROSS },
                "the paper gives '~16.2' without defining the split; 5 % allows for the choice of split")
        };

        // Added: the pulse energy alone at gamma t = 10, and where the total
        // energy leaves the exponential law (and in which direction).
        let pulse_late = |t: &Trace| {
            let tt = GAMMA_T_LATE / gc;
            energy::at_time(&t.samples, tt, |s| s.pulse_energy)
                .filter(|_| t.samples.last().is_some_and(|s| s.t >= tt))
                .map_or(f64::NAN, |e| e * (r * gc * tt).exp() / e0)
        };
        let c_pulse_late = judge(
            "sph.pulse_energy_late",
            "fig07",
            &format!("forward-pulse energy times e^{{10 gamma t/9}}/E0 at gamma t = 10, gamma = {gc}, n = 5/2, interpolated between energy samples; {DEF_SPLIT}"),
            (pulse_late(&tc), pulse_late(&tc2)),
            0.0,
            (dt, dt2),
            Criterion::Near { paper: 1.0, band: 0.1 },
            "eq:timedep gives the pulse energy e^{-(10/9) gamma t}; 10 % as for sph.energy_late",
        );
        let departs = energy::compensated(&tc.samples, gc, r, e0)
            .into_iter()
            .find(|(_, c)| (c - 1.0).abs() > 0.1);
        let at10 = |f: &dyn Fn(&Sample) -> f64| {
            energy::at_time(&tc.samples, GAMMA_T_LATE / gc, f).unwrap_or(f64::NAN)
        };
        let why_total = format!(
            "at gamma t = 10 the pulse energy is {:.3} of the law (sph.pulse_energy_late) but the backscattered energy, {:.2e}, no longer decays: it levels off (panel b). The chain's contact energy is then {:.2e} and its kinetic energy {:.2e}: the granules behind the pulse stay in contact (sph.contacts_opened), and compressed contacts with Hertz stiffness ~ d^(1/2) relax only slowly under friction",
            pulse_late(&tc),
            at10(&|s| s.back_energy),
            at10(&|s| s.potential),
            at10(&|s| s.kinetic)
        );
        let mut c_late = c_late;
        if let Some(f) = c_late.finding.as_mut() {
            f.push_str(&format!("; {why_total}"));
        }
        let mut c_cross = c_cross;
        if let Some(f) = c_cross.finding.as_mut() {
            f.push_str(&format!("; the pulse energy itself follows the law (sph.pulse_energy_late): the crossing comes early because {why_total}"));
        }
        let mut c_drop = c_drop;
        if let (Some(f), Some((td, cd))) = (c_drop.finding.as_mut(), departs) {
            f.push_str(&format!(
                "; the total energy leaves e^{{-(10/9) gamma t}} by 10 % at gamma t = {:.2}, {} the law: {why_total}",
                td * gc,
                if cd > 1.0 { "above (slower decay), not below" } else { "below" }
            ));
        }

        // Panel (b): the split at the claims' gamma against gamma t.
        let stride = (tc.samples.len() / 400).max(1);
        let pts = |f: &dyn Fn(&Sample) -> f64| -> Vec<(f64, f64)> {
            tc.samples
                .iter()
                .step_by(stride)
                .map(|s| (gc * s.t, f(s)))
                .collect()
        };
        let mut panel_b = Panel::new(
            format!("(b) pulse and backscattered energy, gamma = {gc}"),
            "gamma t",
            "energy",
        )
        .with_log_y();
        push(
            &mut panel_b,
            Series::new("total E(t)", pts(&|s| s.energy), Style::Line, 0),
        );
        push(
            &mut panel_b,
            Series::new("forward pulse", pts(&|s| s.pulse_energy), Style::Dashed, 1),
        );
        push(
            &mut panel_b,
            Series::new("backscattered", pts(&|s| s.back_energy), Style::Dotted, 2),
        );
        push(
            &mut panel_b,
            Series::new(
                "E0 exp(-(10/9) gamma t)",
                pts(&|s| th(s.t, gc)),
                Style::Thin,
                3,
            ),
        );
        panel_b.notes = vec![
            format!("abrupt drop at gamma t = {a1:.2} (paper 8.3)"),
            format!("backscatter > pulse at gamma t = {b1:.2} (paper 16.2)"),
        ];

        let claims = vec![c_early, c_late, c_pulse_late, c_drop, c_cross];
        let meta = FigureMeta {
            id: "fig07".into(),
            title: "Total energy decay, spheres (n = 5/2)".into(),
            caption: "Total energy decay as a function of time. Within a time range of O(10 gamma^{-1}) the energy decays exponentially as e^{-(10/9) gamma t}, drawn as lines. The symbols are numerical simulation results. From top to bottom the curves are for gamma = 0.010, 0.012, 0.014, 0.016, 0.018, and 0.020.".into(),
            equations: vec![
                Equation { label: "eq:timedep".into(), text: "A(t) = A0 e^{-2 gamma t/(n+2)}, c(t) = sqrt(2/n) A0^{(n-2)/2} e^{-(n-2) gamma t/(n+2)}; pulse energy ~ e^{-2n gamma t/(n+2)} = e^{-(10/9) gamma t} at n = 5/2".into() },
            ],
            residuals,
            claims: claims.iter().map(|c| c.id.clone()).collect(),
            source: "src/figures/fig07_energy.rs".into(),
            dt,
            dt2,
            notes: vec![
                format!("Energy split: {DEF_SPLIT}."),
                "Runs to gamma t = 20 (in quick mode too: every gamma here ends by t = 2000).".into(),
            ],
            ..FigureMeta::files_of("fig07", mode.quick)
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
                "n = 5/2, gamma = {:?}, dt = {dt} and {dt2}, t_end = 20/gamma",
                sc::GAMMAS_MID.map(|g| sc::g(mode, g))
            ),
        })
    }
}
