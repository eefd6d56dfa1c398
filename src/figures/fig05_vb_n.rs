//! Fig. 5 of the paper (`fig:vb`): the backscattering velocity at ejection
//! divided by gamma, v_b/gamma, against 1/n at gamma t = 1: the full result
//! `eq:sphback` (dark curve) and its large-n asymptote `eq:vb` (dashed). The
//! paper shows theory only; simulated points are added here for n = 2.5, 3,
//! 3.5, 4, 5 and 6 at gamma = 0.01, t = 100 (in every mode but tiny), each the
//! ejection velocity of the granule ejected at t = 100 (interpolated in time
//! between the two ejections around it), in the reading `FIGURES.md`
//! prescribes for its run.
//!
//! Claims: none of the ledger's ids; the residuals give simulation over theory
//! for each n.

use super::sph_common::{self as sc, push};
use super::{runs, FigureError, Mode, RunSet, Stage, StageOutput};
use crate::analysis::ejection::Reading;
use crate::analysis::sphere;
use crate::ledger::{Equation, FigureMeta, Residual};
use crate::plot::{Figure, Marker, Panel, Series, Style};
use crate::sim::RunSpec;
use crate::table::LongTable;
use crate::theory::{self, NesterenkoConstants};

/// Hertz exponents of the simulated points.
pub const NS: [f64; 6] = [2.5, 3.0, 3.5, 4.0, 5.0, 6.0];
/// Friction of the simulated points (the paper's figure is at gamma t = 1 only).
pub const GAMMA: f64 = 0.01;
/// The figure is at gamma t = 1.
pub const GAMMA_T: f64 = 1.0;
/// The runs for n != 5/2 last to gamma t = 1.5, so the ejection at gamma t = 1 is in.
pub const GAMMA_T_RUN: f64 = 1.5;
/// The theory curve spans 1/n in (0, 1/2): n from 2.02 to 200.
pub const INV_N_RANGE: (f64, f64) = (0.005, 0.495);

pub struct Fig05;

fn gamma(mode: Mode) -> f64 {
    sc::g(mode, GAMMA)
}

/// The run behind the point at exponent `n`.
fn spec(n: f64, dt: f64, mode: Mode) -> RunSpec {
    let gm = gamma(mode);
    if n == runs::N_SPHERE {
        runs::sphere(gm, dt, mode)
    } else {
        runs::hertz_short(n, gm, dt, GAMMA_T_RUN / gm)
    }
}

/// v_b/gamma of `eq:sphback` at gamma t = 1 (it depends on gamma t only).
fn theory_vb(n: f64) -> Result<f64, FigureError> {
    let nc = NesterenkoConstants::new(n, sc::E0)?;
    Ok(nc.backscatter_velocity(GAMMA_T, 1.0)?)
}

impl Stage for Fig05 {
    fn id(&self) -> &'static str {
        "fig05"
    }

    fn runs(&self, mode: Mode) -> Vec<RunSpec> {
        NS.iter()
            .flat_map(|&n| [spec(n, mode.dt(), mode), spec(n, mode.dt2(), mode)])
            .collect()
    }

    fn build(&self, set: &RunSet, mode: Mode) -> Result<StageOutput, FigureError> {
        let (dt, dt2) = (mode.dt(), mode.dt2());
        let gm = gamma(mode);
        let t_point = GAMMA_T / gm;
        let mut table = LongTable::new(&["inv_n", "n", "vb_over_gamma", "dt", "granule"]);
        let mut panel = Panel::new(
            format!("v_b/gamma at gamma t = 1 (points: gamma = {gm}, t = {t_point})"),
            "1/n",
            "v_b / gamma",
        );
        // Theory: eq:sphback and eq:vb.
        let m = 200;
        let mut full = Vec::new();
        let mut asym = Vec::new();
        for i in 0..=m {
            let inv = INV_N_RANGE.0 + (INV_N_RANGE.1 - INV_N_RANGE.0) * i as f64 / m as f64;
            let n = 1.0 / inv;
            let v = theory_vb(n)?;
            let a = theory::vb_large_n(n, 1.0)?;
            full.push((inv, v));
            asym.push((inv, a));
            table.push("theory eq:sphback", &[inv, n, v, f64::NAN, f64::NAN]);
            table.push("asymptote eq:vb", &[inv, n, a, f64::NAN, f64::NAN]);
        }
        // The paper: "v_b decreases monotonically with n". Checked on the curve.
        let rises: Vec<f64> = full
            .windows(2)
            .filter(|w| w[1].1.abs() > w[0].1.abs())
            .map(|w| 1.0 / w[0].0)
            .collect();
        let monotone_note = if rises.is_empty() || rises.len() == m {
            format!("eq:sphback at gamma t = 1: |v_b| is monotonic in n over n = {:.2}..{:.0}, as the paper says.", 1.0 / INV_N_RANGE.1, 1.0 / INV_N_RANGE.0)
        } else {
            let lo = rises.iter().cloned().fold(f64::INFINITY, f64::min);
            let hi = rises.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
            format!("The paper says v_b 'decreases monotonically with n'; on eq:sphback at gamma t = 1, |v_b| is not monotonic: it grows with n on part of n = {lo:.2}..{hi:.2} (grid of the curve) and falls elsewhere.")
        };
        push(
            &mut panel,
            Series::new("eq:sphback at gamma t = 1", full, Style::Thick, 6),
        );
        push(
            &mut panel,
            Series::new("asymptote eq:vb", asym, Style::Dashed, 1),
        );
        // Simulated points.
        let mut pts = Vec::new();
        let mut residuals = Vec::new();
        let mut readings = Vec::new();
        for &n in &NS {
            let mut vals = [f64::NAN; 2];
            for (j, d) in [dt, dt2].into_iter().enumerate() {
                let tr = set.get(self.id(), &spec(n, d, mode))?;
                let (reading, ej, census) = sc::ejections(&tr);
                if j == 0 {
                    readings.push(format!(
                        "n = {n}: {} ({} of {} contacts opened)",
                        match reading {
                            Reading::ContactOpening => "contact opening",
                            Reading::VelocityMinimum => "velocity minimum",
                        },
                        census.opened,
                        census.contacts
                    ));
                }
                if let Some((v, k)) = sphere::vb_at(&ej, t_point) {
                    vals[j] = v / gm;
                    table.push("simulation", &[1.0 / n, n, v / gm, d, k as f64]);
                }
            }
            if vals[0].is_finite() {
                pts.push((1.0 / n, vals[0]));
            }
            let th = theory_vb(n)?;
            residuals.push(Residual {
                name: format!("simulated v_b / eq:sphback, n = {n}"),
                value: vals[0] / th,
                value_dt2: Some(vals[1] / th),
                definition: format!(
                    "v_b of the granule ejected at t = {t_point} (gamma = {gm}), interpolated in time between ejections, over eq:sphback at gamma t = 1"
                ),
            });
        }
        push(
            &mut panel,
            Series::new(
                format!("simulation, gamma = {gm}, t = {t_point}"),
                pts,
                Style::Points(Marker::Circle),
                0,
            ),
        );
        panel.notes.push(format!(
            "ejection reading: {}",
            sc::reading_short(Reading::VelocityMinimum)
        ));
        panel
            .notes
            .push("(per run: contact opening only where every contact opened once)".into());

        let meta = FigureMeta {
            id: "fig05".into(),
            title: "Backscattering velocity against 1/n at gamma t = 1".into(),
            caption: "Backscattering velocity at the moment of ejection as a function of the power n in the Hertz potential. The dashed line is the asymptote Eq. (vb), which in this representation is independent of gamma and of t. The dark curve is the full result Eq. (vbhertz) for gamma t=1.".into(),
            equations: vec![
                Equation { label: "eq:sphback".into(), text: "v_b = -2 gamma A0 I(2/(n-2)) e^{-2 gamma t/(n+2)} / (alpha (n+2)), I(l) = int_0^pi sin^l".into() },
                Equation { label: "eq:vb".into(), text: "v_b = -sqrt(2/3) pi gamma / n + O(log(n)/n^2)".into() },
                Equation { label: "eq:constants".into(), text: "m = 2/(n-2), alpha = sqrt(6(n-2)^2/(n(n-1))), c0 = sqrt(2/n) A0^{(n-2)/2}, A0 from K = E n/(n+2)".into() },
            ],
            residuals,
            claims: Vec::new(),
            source: "src/figures/fig05_vb_n.rs".into(),
            dt,
            dt2,
            notes: vec![
                "The paper's caption names Eq. (vbhertz) for the dark curve, which holds for n = 5/2 only; the curve drawn is its general-n form eq:sphback, as the text says.".into(),
                format!("Simulated points (not in the paper): gamma = {gm}, each the ejection velocity of the granule ejected at t = {t_point}, interpolated in time between the two ejections around it, divided by gamma. Runs of n != 5/2 last to gamma t = {GAMMA_T_RUN}; n = 5/2 is the shared sphere run."),
                format!("Ejection reading per run: {}.", readings.join("; ")),
                monotone_note,
            ],
            ..FigureMeta::files_of("fig05", mode.quick)
        };
        Ok(StageOutput {
            table: table.finish(),
            figure: Some(Figure::single(panel)),
            meta,
            claims: Vec::new(),
            params: format!(
                "n = {NS:?}, gamma = {gm}, gamma t = 1, dt = {dt} and {dt2}; theory 1/n in {INV_N_RANGE:?}"
            ),
        })
    }
}
