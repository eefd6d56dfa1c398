//! Fig. 10 of the paper (`fig:back`): the backscattering velocity at ejection
//! against time for spheres (n = 5/2) at gamma = 0.010, 0.012, ..., 0.020,
//! with `eq:vbhertz` v_b = -gamma sqrt(5/2) pi A0/6 e^{-4 gamma t/9}. Drawn as
//! |v_b| on a log axis (v_b < 0). Each point is one granule's ejection, in the
//! reading `FIGURES.md` prescribes for its run: the contact opening where
//! every contact the pulse passed opened exactly once, else the granule's
//! first velocity minimum after its velocity peak. Quick mode runs the same
//! gammas to the same gamma t = 20 (all end by t = 2000).
//!
//! Claims: `sph.vb_decay_rate`, `sph.vb_prefactor_ratio`, `sph.contacts_opened`,
//! and (added) `sph.t_pulse_stops`.

use super::sph_common::{self as sc, push};
use super::{judge, Criterion, FigureError, Mode, RunSet, Stage, StageOutput};
use crate::analysis::ejection::{ContactCensus, Reading};
use crate::analysis::sphere;
use crate::ledger::{Equation, FigureMeta, Residual};
use crate::plot::{Figure, Panel, Series, Style};
use crate::sim::{RunSpec, Trace};
use crate::table::LongTable;
use crate::theory;

/// The fit of `sph.vb_decay_rate` and `sph.vb_prefactor_ratio`: gamma = 0.01,
/// over gamma t = 1..8.
pub const GAMMA_FIT: f64 = 0.01;
pub const GT_FIT: (f64, f64) = (1.0, 8.0);
pub const PAPER_RATE: f64 = 4.0 / 9.0;

pub struct Fig10;

fn reading_name(r: Reading) -> &'static str {
    match r {
        Reading::ContactOpening => "contact opening",
        Reading::VelocityMinimum => "velocity minimum",
    }
}

impl Stage for Fig10 {
    fn id(&self) -> &'static str {
        "fig10"
    }

    fn runs(&self, mode: Mode) -> Vec<RunSpec> {
        sc::GAMMAS_MID
            .iter()
            .flat_map(|&g| super::runs::sphere_pair(sc::g(mode, g), mode))
            .collect()
    }

    fn build(&self, set: &RunSet, mode: Mode) -> Result<StageOutput, FigureError> {
        let (dt, dt2) = (mode.dt(), mode.dt2());
        let nc = sc::constants()?;
        let pref = theory::sph_vb_prefactor(nc.a0)?;
        let mut table = LongTable::new(&[
            "gamma",
            "dt",
            "granule",
            "t",
            "vb",
            "theory",
            "reading_is_opening",
        ]);
        let mut panel =
            Panel::new("|v_b| at ejection vs t, spheres (n = 5/2)", "t", "-v_b").with_log_y();
        let markers = crate::plot::MARKER_CYCLE;
        let mut residuals = Vec::new();
        let mut readings = Vec::new();
        for (i, &gp) in sc::GAMMAS_MID.iter().enumerate() {
            let g = sc::g(mode, gp);
            let (tr, tr2) = sc::pair(set, self.id(), gp, mode)?;
            let mut rates = [f64::NAN; 2];
            for (j, (d, t)) in [(dt, &tr), (dt2, &tr2)].into_iter().enumerate() {
                let (reading, ej, census) = sc::ejections(t);
                for e in &ej {
                    table.push(
                        &format!("gamma={g}"),
                        &[
                            g,
                            d,
                            e.granule as f64,
                            e.t,
                            e.v,
                            theory::sph_vb_hertz(g, e.t, nc.a0)?,
                            if reading == Reading::ContactOpening {
                                1.0
                            } else {
                                0.0
                            },
                        ],
                    );
                }
                if let Some(f) = sphere::exp_fit(&ej, GT_FIT.0 / g, GT_FIT.1 / g) {
                    rates[j] = f.rate / g;
                }
                if j == 0 {
                    readings.push(format!(
                        "gamma = {g}: {} ({} of {} contacts opened, {} more than once)",
                        reading_name(reading),
                        census.opened,
                        census.contacts,
                        census.reopened
                    ));
                    let stride = (ej.len() / 60).max(1);
                    let pts: Vec<(f64, f64)> = ej
                        .iter()
                        .filter(|e| e.v < 0.0)
                        .step_by(stride)
                        .map(|e| (e.t, -e.v))
                        .collect();
                    push(
                        &mut panel,
                        Series::new(
                            format!("gamma = {g}"),
                            pts,
                            Style::Points(markers[i % markers.len()]),
                            i,
                        ),
                    );
                    let t_end = t.spec.t_end;
                    let line: Vec<(f64, f64)> = (0..=200)
                        .map(|k| {
                            let tt = t_end * k as f64 / 200.0;
                            Ok((tt, -theory::sph_vb_hertz(g, tt, nc.a0)?))
                        })
                        .collect::<Result<_, FigureError>>()?;
                    push(
                        &mut panel,
                        Series::new(if i == 0 { "eq:vbhertz" } else { "" }, line, Style::Line, i),
                    );
                }
            }
            residuals.push(Residual {
                name: format!("fitted decay rate of v_b / gamma over gamma t = 1..8, gamma = {g}"),
                value: rates[0],
                value_dt2: Some(rates[1]),
                definition: "least-squares slope of ln|v_b| against ejection time, in units of gamma (eq:vbhertz: 4/9)".into(),
            });
        }

        // The fit claims at gamma = 0.01.
        let gf = sc::g(mode, GAMMA_FIT);
        let (tf, tf2) = sc::pair(set, self.id(), GAMMA_FIT, mode)?;
        let fit_of = |t: &Trace| {
            let (r, ej, c) = sc::ejections(t);
            (r, sphere::exp_fit(&ej, GT_FIT.0 / gf, GT_FIT.1 / gf), c)
        };
        let (r1, f1, census1) = fit_of(&tf);
        let (_, f2, census2) = fit_of(&tf2);
        let rate = |f: Option<sphere::ExpFit>| f.map_or(f64::NAN, |f| f.rate / gf);
        let ratio = |f: Option<sphere::ExpFit>| f.map_or(f64::NAN, |f| f.prefactor / (pref * gf));
        let def_fit = |what: &str| {
            format!(
                "{what}, from a least-squares fit of ln|v_b| = ln(a) - r t to every ejection with {} <= gamma t <= {}, gamma = {gf}, n = 5/2; ejection reading: {} ({})",
                GT_FIT.0, GT_FIT.1, reading_name(r1), r1.describe()
            )
        };
        let c_rate = judge(
            "sph.vb_decay_rate",
            "fig10",
            &def_fit("decay rate r/gamma of v_b"),
            (rate(f1), rate(f2)),
            f1.map_or(0.0, |f| f.rate_se / gf),
            (dt, dt2),
            Criterion::Near { paper: PAPER_RATE, band: 0.05 * PAPER_RATE },
            "the paper calls the agreement with eq:vbhertz 'clearly excellent' on a plot: 5 %, about what such a plot resolves",
        );
        let c_pref = judge(
            "sph.vb_prefactor_ratio",
            "fig10",
            &def_fit(&format!("fitted prefactor a over gamma sqrt(5/2) pi A0/6 = {:.5} gamma (theory.sph_vb_prefactor)", pref)),
            (ratio(f1), ratio(f2)),
            f1.map_or(0.0, |f| f.prefactor_rel_se * f.prefactor / (pref * gf)),
            (dt, dt2),
            Criterion::Near { paper: 1.0, band: 0.05 },
            "the paper calls the agreement with eq:vbhertz 'clearly excellent' on a plot: 5 %, about what such a plot resolves",
        );
        let census_claim = |c1: &ContactCensus, c2: &ContactCensus| {
            judge(
                "sph.contacts_opened",
                "fig10",
                &format!("number of contacts (k, k+1), k = 1..{} (every granule with a velocity minimum after its peak, i.e. passed by the pulse), that ever open (overlap crossing zero), gamma = {gf}, n = 5/2; {} of them open more than once; the paper's 'every granule is ejected' read as all {} contacts opening", c1.contacts, c1.reopened, c1.contacts),
                (c1.opened as f64, c2.opened as f64),
                0.0,
                (dt, dt2),
                Criterion::Near { paper: c1.contacts as f64, band: 0.0 },
                "every contact the pulse passed must open",
            )
        };
        let mut c_open = census_claim(&census1, &census2);
        if let Some(f) = c_open.finding.as_mut() {
            f.push_str(&format!(
                "; only the first contacts open (start-up transient, as without friction); behind the formed pulse every granule does move backwards (v_b < 0, its first velocity minimum), but granule k+1, ejected later, recoils faster than granule k, slowed by friction since, so the backscattered granules stay pressed together: 'ejection' is a velocity reversal, not a separation. {} contacts reopen",
                census1.reopened
            ));
        }
        // Added: when the pulse stops passing granules (paper: about 16.2/gamma).
        let last_ej = |t: &Trace| {
            let (_, ej, _) = sc::ejections(t);
            ej.iter().map(|e| e.t).fold(f64::NAN, f64::max) * gf
        };
        let (s1, s2) = (last_ej(&tf), last_ej(&tf2));
        let end_gt = tf.spec.t_end * gf;
        let def_stop = format!("gamma t of the last ejection (the pulse still passes granules until then), gamma = {gf}, n = 5/2, run to gamma t = {end_gt}; ejection reading: {}", reading_name(r1));
        let c_stop = if s1 >= 0.95 * end_gt {
            super::absent(
                "sph.t_pulse_stops",
                "fig10",
                16.2,
                &def_stop,
                format!("the pulse still ejects granules at gamma t = {s1:.2} ({s2:.2} at dt2), within 5 % of the end of the run (gamma t = {end_gt}): it has not stopped by then, where the paper has it stop at about 16.2/gamma"),
                (dt, dt2),
            )
        } else {
            judge(
                "sph.t_pulse_stops",
                "fig10",
                &def_stop,
                (s1, s2),
                0.0,
                (dt, dt2),
                Criterion::Near { paper: 16.2, band: 0.05 * 16.2 },
                "the paper gives '~16.2' without a definition; 5 % allows for the choice of definition",
            )
        };
        panel.notes = vec![
            format!("ejection reading: {}", sc::reading_short(r1)),
            format!(
                "gamma = {gf}: {} of {} contacts ever open",
                census1.opened, census1.contacts
            ),
            format!(
                "fit gamma t = 1..8: rate {:.4} gamma (4/9 = 0.4444), prefactor ratio {:.4}",
                rate(f1),
                ratio(f1)
            ),
        ];
        let claims = vec![c_rate, c_pref, c_open, c_stop];
        let meta = FigureMeta {
            id: "fig10".into(),
            title: "Backscattering velocity at ejection against time, spheres".into(),
            caption: "Backscattering velocity at the moment of ejection as a function of time for different friction coefficients. The symbols are simulation results and the lines are Eq. (vbhertz). From top to bottom on the right side of the figure gamma = 0.010, 0.012, 0.014, 0.016, 0.018, 0.020.".into(),
            equations: vec![
                Equation { label: "eq:vbhertz".into(), text: "v_b = -gamma sqrt(5/2) pi A0/6 e^{-4 gamma t/9}".into() },
                Equation { label: "eq:sphback".into(), text: "v_b = -P'/c + delta = -2 gamma A0 I(2/(n-2)) e^{-2 gamma t/(n+2)} / (alpha (n+2))".into() },
            ],
            residuals,
            claims: claims.iter().map(|c| c.id.clone()).collect(),
            source: "src/figures/fig10_vb_t.rs".into(),
            dt,
            dt2,
            notes: vec![
                format!("Ejection reading per run (FIGURES.md: the contact opening where it holds for every contact, else the velocity minimum): {}.", readings.join("; ")),
                "Plotted: -v_b on a log axis; every ejection is a point (thinned to about 60 per gamma for the plot, all in the CSV).".into(),
                "Runs to gamma t = 20 (in quick mode too: every gamma here ends by t = 2000).".into(),
            ],
            ..FigureMeta::files_of("fig10", mode.quick)
        };
        Ok(StageOutput {
            table: table.finish(),
            figure: Some(Figure::single(panel)),
            meta,
            claims,
            params: format!(
                "n = 5/2, gamma = {:?}, dt = {dt} and {dt2}, t_end = 20/gamma",
                sc::GAMMAS_MID.map(|g| sc::g(mode, g))
            ),
        })
    }
}
