//! The theory stage (not a figure of the paper): the `theory.*` ledger entries
//! computed by `theory/` beside the paper's printed values, and the harmonic
//! chain `eq:discrete` simulated with a two-sided linear force law and set
//! beside its Bessel solution `eq:bessel`, to test the paper's claims that this
//! pulse keeps a constant displacement amplitude and that its energy falls as
//! t^{-1/3} (`theory.harmonic_amplitude_exponent`, `theory.harmonic_energy_exponent`).

use super::{judge, Criterion, FigureError, Mode, RunSet, Stage, StageOutput};
use crate::analysis::fit;
use crate::ledger::{Claim, Equation, FigureMeta, Residual, Verdict};
use crate::plot::{Figure, Marker, Panel, Series, Style};
use crate::sim::{ForceLaw, RunSpec, Trace};
use crate::table::LongTable;
use crate::theory;

/// End time of the harmonic-chain run, and the times of its snapshots.
pub const T_HARMONIC: f64 = 400.0;
pub const SNAPSHOTS: [f64; 5] = [25.0, 50.0, 100.0, 200.0, 400.0];
/// Fits of the amplitude and energy exponents start here (pulse formed).
pub const T_FIT_FROM: f64 = 25.0;

pub struct TheoryStage;

fn t_end(mode: Mode) -> f64 {
    if mode.tiny {
        100.0
    } else {
        T_HARMONIC
    }
}

fn harmonic(dt: f64, mode: Mode) -> RunSpec {
    let t = t_end(mode);
    let mut s = RunSpec::new(2.0, 0.0, t);
    s.law = ForceLaw::Harmonic;
    s.dt = dt;
    s.sample_interval = (0.5 / dt).round() * dt;
    s.snapshot_times = SNAPSHOTS.iter().copied().filter(|&x| x <= t).collect();
    s
}

/// Points (t, value) of a time series.
type Points = Vec<(f64, f64)>;

/// (t, max_k x_k) from the snapshots and (t, pulse energy) from the samples.
fn amplitude_and_energy(tr: &Trace) -> (Points, Points) {
    let amp = tr
        .snapshots
        .iter()
        .map(|s| (s.t, s.x.iter().fold(f64::MIN, |m, &x| m.max(x))))
        .collect();
    let en = tr
        .samples
        .iter()
        .filter(|s| s.t >= T_FIT_FROM)
        .map(|s| (s.t, s.pulse_energy))
        .collect();
    (amp, en)
}

fn exponent(pts: &[(f64, f64)]) -> Option<(f64, f64)> {
    exponent_from(pts, T_FIT_FROM)
}

fn exponent_from(pts: &[(f64, f64)], t0: f64) -> Option<(f64, f64)> {
    let (x, y): (Vec<f64>, Vec<f64>) = pts.iter().filter(|p| p.0 >= t0).copied().unzip();
    fit::power_law(&x, &y).map(|(_, p, _, se)| (p, se))
}

impl Stage for TheoryStage {
    fn id(&self) -> &'static str {
        "theory"
    }

    fn runs(&self, mode: Mode) -> Vec<RunSpec> {
        vec![harmonic(mode.dt(), mode), harmonic(mode.dt2(), mode)]
    }

    fn build(&self, set: &RunSet, mode: Mode) -> Result<StageOutput, FigureError> {
        let id = self.id();
        let (dt, dt2) = (mode.dt(), mode.dt2());
        let mut claims: Vec<Claim> = theory::ledger_entries()
            .into_iter()
            .map(|v| {
                let band = 0.5 * 10f64.powi(-(v.printed_digits as i32));
                let ok = (v.value - v.paper).abs() <= band;
                Claim {
                    id: v.id.into(),
                    figure: id.into(),
                    paper: Some(v.paper),
                    value: Some(v.value),
                    tolerance: Some(1e-12),
                    verdict: if ok { Verdict::Reproduces } else { Verdict::Differs },
                    definition: format!("{} ({})", v.definition, v.equation),
                    dt: None,
                    value_dt2: None,
                    dt2: None,
                    judgement: format!("reproduces if the computed value rounds to the printed one: |value - paper| <= {band:e}; quadrature and special functions are good to 1e-12"),
                    finding: (!ok).then(|| format!("computed {:.6} against the printed {}: off by {:.2e}", v.value, v.paper, v.value - v.paper)),
                }
            })
            .collect();

        // The harmonic chain.
        let tr = set.get(id, &harmonic(dt, mode))?;
        let tr2 = set.get(id, &harmonic(dt2, mode))?;
        let (amp, en) = amplitude_and_energy(&tr);
        let (amp2, en2) = amplitude_and_energy(&tr2);
        let none = || FigureError::Analysis {
            stage: id.into(),
            message: "too few points for a power-law fit".into(),
        };
        let (pa, pa_se) = exponent(&amp).ok_or_else(none)?;
        let (pa2, _) = exponent(&amp2).ok_or_else(none)?;
        let (pe, pe_se) = exponent(&en).ok_or_else(none)?;
        let (pe2, _) = exponent(&en2).ok_or_else(none)?;
        let t_last = t_end(mode);
        claims.push(judge(
            "theory.harmonic_amplitude_exponent",
            id,
            &format!("exponent of a power-law fit of the largest displacement max_k x_k(t) over the snapshots t = {T_FIT_FROM}..{t_last}, simulated free-end harmonic chain (eq:discrete, two-sided linear springs)"),
            (pa, pa2),
            pa_se,
            (dt, dt2),
            Criterion::Near { paper: 0.0, band: 0.01 },
            "'constant amplitude': an exponent within 0.01 of 0",
        ));
        claims.push(judge(
            "theory.harmonic_energy_exponent",
            id,
            &format!("exponent of a power-law fit of the pulse energy (the positive-velocity run around the peak, with its contacts) over t = {T_FIT_FROM}..{t_last}, simulated free-end harmonic chain"),
            (pe, pe2),
            pe_se,
            (dt, dt2),
            Criterion::Near { paper: -1.0 / 3.0, band: 0.01 },
            "an asymptotic exponent fitted over a finite range of t: 0.01",
        ));

        // Profile comparison at the last snapshot: simulated vs free-end image sum vs eq:bessel.
        let snap = tr.snapshots.last().ok_or_else(none)?;
        let mut table = LongTable::new(&["t", "k", "v_sim", "v_free_end", "v_eq_bessel"]);
        let mut sim_pts = Vec::new();
        let mut free = Vec::new();
        let mut bessel = Vec::new();
        let (mut err_free, mut err_bessel) = (0.0f64, 0.0f64);
        for (i, &v) in snap.v.iter().enumerate() {
            let k = (i + 1) as u32;
            let vf = theory::harmonic_free_end_velocity(k, snap.t)?;
            let vb = theory::harmonic_velocity(k, snap.t)?;
            table.push("profile", &[snap.t, k as f64, v, vf, vb]);
            err_free = err_free.max((v - vf).abs());
            err_bessel = err_bessel.max((v - vb).abs());
            let kk = k as f64;
            if (snap.t - 60.0..=snap.t + 30.0).contains(&kk) {
                sim_pts.push((kk, v));
                free.push((kk, vf));
                bessel.push((kk, vb));
            }
        }
        let late_from = 4.0 * T_FIT_FROM;
        let mut residuals = vec![
            Residual {
                name: format!("max |v_sim - v_free_end| at t = {}", snap.t),
                value: err_free,
                value_dt2: None,
                definition: "largest difference between the simulated free-end harmonic chain and the image-sum solution J_{2k-2}(2t) + J_{2k}(2t)".into(),
            },
            Residual {
                name: format!("max |v_sim - J_(2k-2)(2t)| at t = {}", snap.t),
                value: err_bessel,
                value_dt2: None,
                definition: "largest difference between the simulated free-end chain and eq:bessel, which solves the doubly infinite chain struck at k = 1 (its k = 1 equation is x_1'' = 2(x_2 - x_1))".into(),
            },
        ];
        if let (Some((l1, _)), Some((l2, _))) = (
            exponent_from(&en, late_from),
            exponent_from(&en2, late_from),
        ) {
            residuals.push(Residual {
                name: format!("pulse energy exponent fitted from t = {late_from}"),
                value: l1,
                value_dt2: Some(l2),
                definition: "as theory.harmonic_energy_exponent over the later part of the run only: how the exponent approaches -1/3".into(),
            });
        }
        if let (Some(c), Some((l1, _))) = (
            claims
                .iter_mut()
                .find(|c| c.id == "theory.harmonic_energy_exponent"),
            exponent_from(&en, late_from),
        ) {
            if let Some(f) = c.finding.as_mut() {
                f.push_str(&format!("; fitted from t = {late_from} only it is {l1:.4}: the exponent approaches -1/3 slowly, the claim holds asymptotically"));
            }
        }
        let p1 = Panel {
            title: format!("(a) harmonic chain, t = {}", snap.t),
            x_label: "k".into(),
            y_label: "x_k'".into(),
            series: vec![
                Series {
                    label: "simulation (free end)".into(),
                    points: sim_pts,
                    style: Style::Points(Marker::Circle),
                    color: 0,
                },
                Series {
                    label: "J_(2k-2)(2t) + J_(2k)(2t)".into(),
                    points: free,
                    style: Style::Line,
                    color: 1,
                },
                Series {
                    label: "eq:bessel, J_(2k-2)(2t)".into(),
                    points: bessel,
                    style: Style::Dashed,
                    color: 2,
                },
            ],
            ..Panel::default()
        };
        let p2 = Panel {
            title: "(b) pulse energy and amplitude".into(),
            x_label: "t".into(),
            y_label: "".into(),
            x_log: true,
            y_log: true,
            series: vec![
                Series {
                    label: "pulse energy".into(),
                    points: en.clone(),
                    style: Style::Line,
                    color: 0,
                },
                Series {
                    label: "t^(-1/3)".into(),
                    points: en
                        .iter()
                        .map(|&(t, _)| (t, en[0].1 * (t / en[0].0).powf(-1.0 / 3.0)))
                        .collect(),
                    style: Style::Dashed,
                    color: 3,
                },
                Series {
                    label: "max_k x_k".into(),
                    points: amp.clone(),
                    style: Style::LinePoints(Marker::Square),
                    color: 1,
                },
            ],
            notes: vec![format!(
                "energy exponent {pe:.4}, amplitude exponent {pa:.4}"
            )],
            ..Panel::default()
        };
        let meta = FigureMeta {
            id: id.into(),
            title: "Theory constants and the harmonic chain (not a figure of the paper)".into(),
            caption: "The paper's closed forms computed beside its printed values, and the harmonic chain eq:discrete simulated with two-sided linear springs beside its Bessel solution.".into(),
            equations: vec![
                Equation { label: "eq:discrete".into(), text: "x_k'' = x_(k+1) + x_(k-1) - 2 x_k".into() },
                Equation { label: "eq:bessel".into(), text: "x_k(t) = int_0^t J_(2k-2)(2t') dt'".into() },
                Equation { label: "eq:normalization".into(), text: "N = [E_p / int_xi0^inf Ai^4(2^(1/3) y) dy]^(1/2)".into() },
                Equation { label: "eq:ntilde".into(), text: "N~ = N int_xi0^inf Ai^2(2^(1/3) y) dy".into() },
                Equation { label: "eq:numbers".into(), text: "c0 = 0.836, A0 = 0.765 (n = 5/2, E = 1/2)".into() },
            ],
            residuals,
            claims: claims.iter().map(|c| c.id.clone()).collect(),
            source: "src/figures/theory_stage.rs (closed forms in src/theory/)".into(),
            dt,
            dt2,
            notes: vec![
                "eq:bessel solves the doubly infinite chain struck at k = 1, not the chain with an open end at k = 1 that the paper's granular chain has; the free-end chain is solved by the image sum J_(2k-2)(2t) + J_(2k)(2t) (a slip of the paper, found by the theory module's tests).".into(),
            ],
            ..FigureMeta::files_of(id, mode.quick)
        };
        Ok(StageOutput {
            table: table.finish(),
            figure: Some(Figure { panels: vec![p1, p2], rows: 1, cols: 2, width: 1500, height: 650, footer: None }),
            meta,
            claims,
            params: format!("harmonic chain, t_end = {t_last}, dt = {dt} and {dt2}; theory constants at E = 1/2"),
        })
    }
}
