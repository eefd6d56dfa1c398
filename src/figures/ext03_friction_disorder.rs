//! ext03, beyond the paper: random friction, gamma_k = gamma (1 + sigma
//! xi_k) with xi_k uniform in [-1, 1] (so <gamma_k> = gamma), in a uniform
//! chain of spheres (n = 5/2); ensembles of seeded chains. Does the mean
//! energy still follow the paper's law E0 e^{-(10/9) <gamma> t}, and the
//! backscattering velocity its eq:vbhertz with <gamma>? And is v_b set by
//! the friction of the granule ejected (a local law, v_b ~ gamma_k) or by
//! the mean, or by the friction of the granules the pulse occupies?
//!
//! Claims (docs/claims.md): `ext03.energy.sigma<100 sigma>` (the uniform
//! chain too, sigma00), `ext03.vb.sigma<..>`, `ext03.vb_local.sigma<..>`,
//! `ext03.vb_pulse.sigma<..>`.

use std::sync::Arc;

use serde::Serialize;

use super::ext_common::{self as ec, predicted, MeanSe, Seeds};
use super::judge::Measure;
use super::sph_common as sc;
use super::{
    base_meta, layout, runs, stage_basics, FigureError, Judge, Mode, PerMode, RunSet, Stage,
    StageOutput,
};
use crate::analysis::{energy, fit, sphere};
use crate::ledger::{Claim, Equation, FigureMeta};
use crate::plot::{Figure, Panel, Series, Style};
use crate::sim::{ChainMakeup, FrictionProfile, RunSpec, Trace};
use crate::table::{LongTable, Table};
use crate::theory;

#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Params {
    /// The friction disorder strengths (the uniform chain, sigma = 0, too).
    pub sigmas: &'static [f64],
    /// <gamma_k>.
    pub gamma: f64,
    pub seeds: Seeds,
    /// Runs last to gamma t = this.
    pub gamma_t_end: f64,
    /// v_b is compared at gamma t = this ...
    pub gamma_t_vb: f64,
    /// ... and the local law fitted on the ejections in this range of gamma t.
    pub gamma_t_local: (f64, f64),
}

/// Full scale; quick mode runs it too (the stage costs seconds).
const FULL: Params = Params {
    sigmas: &[0.5, 1.0],
    gamma: 0.02,
    seeds: Seeds {
        first: 0,
        count: 64,
    },
    gamma_t_end: 4.0,
    gamma_t_vb: 2.0,
    gamma_t_local: (1.0, 3.5),
};

pub const PARAMS: PerMode<Params> = PerMode {
    full: FULL,
    quick: FULL,
    tiny: Params {
        sigmas: &[1.0],
        gamma: 0.05,
        seeds: Seeds { first: 0, count: 4 },
        gamma_t_end: 2.0,
        gamma_t_vb: 1.0,
        gamma_t_local: (0.5, 1.8),
    },
};

const STAGE: &str = "ext03";

fn all_sigmas(p: &Params) -> Vec<f64> {
    std::iter::once(0.0)
        .chain(p.sigmas.iter().copied())
        .collect()
}

fn seeds_of(sigma: f64, p: &Params) -> Vec<u64> {
    if sigma > 0.0 {
        p.seeds.list()
    } else {
        vec![0]
    }
}

fn spec(sigma: f64, seed: u64, dt: f64, p: &Params) -> RunSpec {
    let mut s = RunSpec::new(ec::N, p.gamma, p.gamma_t_end / p.gamma);
    s.record_events = true;
    s.record_minima = true;
    if sigma > 0.0 {
        s.chain = ChainMakeup {
            friction: FrictionProfile::Random { sigma },
            seed: Some(seed),
            ..ChainMakeup::default()
        };
    }
    ec::at_step(s, dt, 0.02 / p.gamma)
}

fn steps(p: &Params, mode: Mode) -> (f64, f64) {
    ec::time_steps(&spec(0.0, 0, mode.dt(), p), mode)
}

/// What one chain gives.
#[derive(Debug, Clone, Copy)]
struct One {
    /// E(t_end) / (E0 e^{-(10/9) gamma t_end}).
    energy: f64,
    /// v_b(t_vb) / eq:vbhertz(<gamma>, t_vb).
    vb: f64,
    /// Slope over mean of y_k = v_b,k / eq:vbhertz(<gamma>, t_k) against
    /// x_k = gamma_k / <gamma>, on the ejections in the local window.
    local: f64,
    /// The same against the friction of the pulse: gamma_j / <gamma>
    /// averaged over the `width` granules k+1..=k+width ahead of the ejected
    /// one (the pulse's width pi/alpha, rounded).
    pulse: f64,
}

/// The least-squares slope of `ys` against `xs`, divided by the mean of `ys`.
fn slope_over_mean(xs: &[f64], ys: &[f64]) -> f64 {
    let mean_y = ec::mean_se(ys.iter().copied()).mean;
    fit::line(xs, ys).map_or(f64::NAN, |f| f.slope / mean_y)
}

/// gamma_j / <gamma> averaged over granules k+1..=k+width (those the chain has).
fn ahead(gammas: &[f64], k: usize, width: usize, gamma: f64) -> f64 {
    let end = (k + width).min(gammas.len());
    ec::mean_se(gammas[k.min(end)..end].iter().map(|g| g / gamma)).mean
}

fn one(t: &Trace, p: &Params, a0: f64, width: usize) -> Result<One, FigureError> {
    let rate = theory::energy_decay_rate(ec::N)?;
    let t_end = t.spec.t_end;
    let e = energy::at_time(&t.samples, t_end, |s| s.energy).unwrap_or(f64::NAN);
    let law = runs::E0 * (-rate * p.gamma * t_end).exp();
    let (_, ejections, _) = sc::ejections(t);
    let t_vb = p.gamma_t_vb / p.gamma;
    let vb = sphere::vb_at(&ejections, t_vb).map_or(f64::NAN, |(v, _)| v)
        / theory::sph_vb_hertz(p.gamma, t_vb, a0)?;
    let gammas = t.spec.chain_arrays().gammas;
    let (lo, hi) = (p.gamma_t_local.0 / p.gamma, p.gamma_t_local.1 / p.gamma);
    let mut xs = Vec::new();
    let mut xs_pulse = Vec::new();
    let mut ys = Vec::new();
    for ej in ejections.iter().filter(|e| e.t >= lo && e.t <= hi) {
        xs.push(gammas[ej.granule - 1] / p.gamma);
        xs_pulse.push(ahead(&gammas, ej.granule, width, p.gamma));
        ys.push(ej.v / theory::sph_vb_hertz(p.gamma, ej.t, a0)?);
    }
    Ok(One {
        energy: e / law,
        vb,
        local: slope_over_mean(&xs, &ys),
        pulse: slope_over_mean(&xs_pulse, &ys),
    })
}

struct Ensemble {
    sigma: f64,
    traces: Vec<Arc<Trace>>,
    ones: Vec<One>,
}

impl Ensemble {
    fn stat(&self, f: impl Fn(&One) -> f64) -> MeanSe {
        ec::mean_se(self.ones.iter().map(f))
    }
}

fn ensemble(set: &RunSet, sigma: f64, dt: f64, p: &Params) -> Result<Ensemble, FigureError> {
    let c = sc::constants()?;
    let (a0, width) = (c.a0, c.width.round() as usize);
    let traces: Vec<Arc<Trace>> = seeds_of(sigma, p)
        .into_iter()
        .map(|seed| set.get(STAGE, &spec(sigma, seed, dt, p)))
        .collect::<Result<_, _>>()?;
    let ones = traces
        .iter()
        .map(|t| one(t, p, a0, width))
        .collect::<Result<_, _>>()?;
    Ok(Ensemble {
        sigma,
        traces,
        ones,
    })
}

fn tag(sigma: f64) -> String {
    format!("sigma{:02}", (sigma * 100.0).round() as i64)
}

pub struct Ext03;

impl Stage for Ext03 {
    stage_basics!("ext03", PARAMS);

    fn runs(&self, mode: Mode) -> Vec<RunSpec> {
        let p = PARAMS.of(mode);
        let (dt, dt2) = steps(&p, mode);
        all_sigmas(&p)
            .iter()
            .flat_map(|&sigma| {
                seeds_of(sigma, &p)
                    .into_iter()
                    .map(move |seed| (sigma, seed))
            })
            .flat_map(|(sigma, seed)| [spec(sigma, seed, dt, &p), spec(sigma, seed, dt2, &p)])
            .collect()
    }

    fn build(&self, set: &RunSet, mode: Mode) -> Result<StageOutput, FigureError> {
        let p = PARAMS.of(mode);
        let dt = steps(&p, mode);
        let ens: Vec<(Ensemble, Ensemble)> = all_sigmas(&p)
            .into_iter()
            .map(|s| Ok((ensemble(set, s, dt.0, &p)?, ensemble(set, s, dt.1, &p)?)))
            .collect::<Result<_, FigureError>>()?;
        let claims = claims(&ens, dt, &p);
        let specs = self.runs(mode);
        let mut notes = findings(&ens, &p);
        notes.push(budget(&p, mode, &specs));
        let meta = FigureMeta {
            title: "Beyond the paper: friction disorder".into(),
            caption: format!("Chains of spheres (n = 5/2) with random friction gamma_k = gamma (1 + sigma xi_k), xi_k uniform in [-1, 1], <gamma_k> = {}, {} seeds per sigma ({}): ensemble means with standard-error bands (thin lines), against the paper's laws with <gamma>. Not in the paper.", p.gamma, p.seeds.count, p.seeds.text()),
            equations: vec![
                Equation { label: "eq:timedep".into(), text: "E(t) = E0 e^{-(10/9) <gamma> t}".into() },
                Equation { label: "eq:vbhertz".into(), text: "v_b = -<gamma> sqrt(5/2) pi A0/6 e^{-4 <gamma> t/9}".into() },
            ],
            notes,
            ..base_meta(self.id(), file!(), mode)
        };
        let meta = FigureMeta {
            dt: dt.0,
            dt2: dt.1,
            ..meta
        };
        Ok(StageOutput::new(
            table(&ens, &p),
            figure(&ens, &p),
            meta,
            claims,
        ))
    }
}

fn claims(ens: &[(Ensemble, Ensemble)], dt: (f64, f64), p: &Params) -> Vec<Claim> {
    let j = Judge::with_steps(STAGE, dt.0, dt.1);
    let mut out = Vec::new();
    for (e1, e2) in ens {
        let sigma = e1.sigma;
        let random = sigma > 0.0;
        let (a, b) = (e1.stat(|o| o.energy), e2.stat(|o| o.energy));
        out.push(predicted(
            with_se(random, j.claim(&format!("ext03.energy.{}", tag(sigma)), format!("sigma = {sigma}: ensemble mean of E(t) / (E0 e^{{-(10/9) <gamma> t}}) at gamma t = {}, <gamma> = {}.", p.gamma_t_end, p.gamma)).values((a.mean, b.mean)), a)
                .near(1.0, 0.05, "the paper's law, read off a log-scale plot: 5 % as for sph.energy_early"),
            "the paper's energy law (eq:timedep and Fig. 7) with gamma = <gamma_k>",
        ));
        out.push(vb_claim(&j, (e1, e2), (&ens[0].0, &ens[0].1), p));
        if random {
            let (a, b) = (e1.stat(|o| o.local), e2.stat(|o| o.local));
            out.push(predicted(
                with_se(random, j.claim(&format!("ext03.vb_local.{}", tag(sigma)), format!("sigma = {sigma}: per chain, the least-squares slope of y_k = v_b,k / eq:vbhertz(<gamma>, t_k) against x_k = gamma_k/<gamma> over the ejections at gamma t in {:?}, divided by the mean of y_k; ensemble mean.", p.gamma_t_local)).values((a.mean, b.mean)), a)
                    .near(1.0, 0.1, "1 if v_b is set by the ejected granule's own gamma_k, 0 if only by <gamma>; acceptance band, a choice: 10 %, a tenth of the distance between the two readings (no prediction of the local law's accuracy is known)"),
                "a local law v_b,k ~ gamma_k (eq:vbhertz read granule by granule)",
            ));
            let (a, b) = (e1.stat(|o| o.pulse), e2.stat(|o| o.pulse));
            out.push(predicted(
                with_se(random, j.claim(&format!("ext03.vb_pulse.{}", tag(sigma)), format!("sigma = {sigma}: as ext03.vb_local.{}, against the friction of the pulse, x_k = gamma_j/<gamma> averaged over the pulse width (pi/alpha, rounded) of granules ahead of the ejected one.", tag(sigma))).values((a.mean, b.mean)), a)
                    .near(1.0, 0.1, "1 if v_b is set by the friction the pulse feels as it leaves granule k, 0 if only by <gamma>; acceptance band, a choice: 10 %, a tenth of the distance between the two readings (no prediction of the pulse law's accuracy is known)"),
                "eq:sphback's derivation, v_b = -P'/c + delta, with the pulse's momentum loss P' = -sum_j gamma_j v_j over the granules the pulse occupies",
            ));
        }
    }
    out
}

/// `ext03.vb.<tag>`: the uniform chain (sigma00) against eq:vbhertz; a
/// random chain against the uniform chain of the same run (does disorder
/// change v_b at fixed <gamma>?), the ratio of ensemble means with the
/// ensemble standard error scaled by the uniform chain's value.
fn vb_claim(
    j: &Judge,
    (e1, e2): (&Ensemble, &Ensemble),
    (u1, u2): (&Ensemble, &Ensemble),
    p: &Params,
) -> Claim {
    let sigma = e1.sigma;
    let (a, b) = (e1.stat(|o| o.vb), e2.stat(|o| o.vb));
    let id = format!("ext03.vb.{}", tag(sigma));
    if sigma == 0.0 {
        return predicted(
            j.claim(&id, format!("sigma = 0: v_b(t) / eq:vbhertz(gamma, t) at gamma t = {} (v_b interpolated between the ejections around t, in the prescribed reading).", p.gamma_t_vb))
                .values((a.mean, b.mean))
                .near(1.0, 0.05, "acceptance band, a choice: 5 %, as for sph.vb_prefactor_ratio (the closed form's own accuracy is not known)"),
            "the paper's eq:vbhertz",
        );
    }
    let (r0, r0b) = (u1.stat(|o| o.vb).mean, u2.stat(|o| o.vb).mean);
    let ratio = MeanSe {
        mean: a.mean / r0,
        se: a.se / r0.abs(),
        count: a.count,
    };
    predicted(
        j.claim(&id, format!("sigma = {sigma}: ensemble mean of v_b(t) divided by v_b(t) of the uniform chain (sigma = 0, same <gamma> = {}, same time step) at gamma t = {} (v_b interpolated between the ejections around t, in the prescribed reading); does disorder change v_b at fixed <gamma>? (The ratio to eq:vbhertz with <gamma> is a note.)", p.gamma, p.gamma_t_vb))
            .values((ratio.mean, b.mean / r0b))
            .ensemble(ratio.se, ratio.count)
            .near(1.0, 0.0, "none: the tolerance holds only the time-step difference and the ensemble standard error (the uniform chain is one deterministic run)"),
        "v_b unchanged by friction disorder at fixed <gamma> (eq:vbhertz depends on <gamma> only)",
    )
}

/// The ensemble part of the tolerance, for a random chain.
fn with_se(random: bool, c: Measure<'_>, m: MeanSe) -> Measure<'_> {
    if random {
        c.ensemble(m.se, m.count)
    } else {
        c
    }
}

fn findings(ens: &[(Ensemble, Ensemble)], p: &Params) -> Vec<String> {
    let mut out = Vec::new();
    for (e, _) in ens {
        let (en, vb) = (e.stat(|o| o.energy), e.stat(|o| o.vb));
        let mut s = format!(
            "sigma = {}: <E>/law at gamma t = {} is {}; <v_b>/eq:vbhertz at gamma t = {} is {}",
            e.sigma,
            p.gamma_t_end,
            ec::pm(&en),
            p.gamma_t_vb,
            ec::pm(&vb)
        );
        if e.sigma > 0.0 {
            let l = e.stat(|o| o.local);
            let q = e.stat(|o| o.pulse);
            s.push_str(&format!(
                "; slope/mean against the own gamma_k {}, against the pulse's gamma {}",
                ec::pm(&l),
                ec::pm(&q)
            ));
        }
        s.push('.');
        out.push(s);
    }
    out
}

fn budget(p: &Params, mode: Mode, specs: &[RunSpec]) -> String {
    let gt_full = runs::DURATIONS.full.gamma_t_end;
    let dt = steps(p, mode).0;
    let big = Params {
        gamma_t_end: gt_full,
        ..*p
    };
    let seeds = 1000;
    let runs = seeds * 2 * p.sigmas.len();
    let sigma = p.sigmas.last().copied().unwrap_or(0.0);
    ec::budget(specs, &[(runs, spec(sigma, 0, dt, &big))], &format!("A study to the paper's gamma t = {gt_full} with {seeds} seeds per sigma, the same sigmas and both time steps"))
}

fn energy_series(e: &Ensemble, p: &Params) -> Result<Vec<(f64, MeanSe)>, FigureError> {
    let rate = theory::energy_decay_rate(ec::N)?;
    let len = e.traces.iter().map(|t| t.samples.len()).min().unwrap_or(0);
    Ok((0..len)
        .map(|i| {
            let t = e.traces[0].samples[i].t;
            let law = runs::E0 * (-rate * p.gamma * t).exp();
            (
                p.gamma * t,
                ec::mean_se(e.traces.iter().map(|tr| tr.samples[i].energy / law)),
            )
        })
        .collect())
}

/// |v_b| of granule k averaged over the chains, at the mean ejection time.
fn vb_series(e: &Ensemble) -> Vec<(f64, MeanSe, MeanSe)> {
    let lists: Vec<_> = e.traces.iter().map(|t| sc::ejections(t).1).collect();
    let k_max = lists
        .iter()
        .filter_map(|l| l.last().map(|x| x.granule))
        .min()
        .unwrap_or(0);
    (1..=k_max)
        .map(|k| {
            let find = |l: &Vec<crate::analysis::ejection::Ejection>| {
                l.iter().find(|x| x.granule == k).copied()
            };
            let t = ec::mean_se(lists.iter().filter_map(find).map(|x| x.t));
            let v = ec::mean_se(lists.iter().filter_map(find).map(|x| x.v.abs()));
            (k as f64, t, v)
        })
        .collect()
}

fn table(ens: &[(Ensemble, Ensemble)], p: &Params) -> Table {
    let mut t = LongTable::new(&["sigma", "x", "mean", "se", "chains"]);
    for (e, _) in ens {
        for (x, m) in energy_series(e, p).unwrap_or_default() {
            t.push(
                "energy_over_law(gamma t)",
                &[e.sigma, x, m.mean, m.se, m.count as f64],
            );
        }
        for (k, tm, v) in vb_series(e) {
            t.push(
                "ejection_time(k)",
                &[e.sigma, k, tm.mean, tm.se, tm.count as f64],
            );
            t.push("abs_vb(k)", &[e.sigma, k, v.mean, v.se, v.count as f64]);
        }
    }
    let t = t.finish();
    let rows = t.rows();
    t.str("seeds", vec![p.seeds.text(); rows])
}

fn figure(ens: &[(Ensemble, Ensemble)], p: &Params) -> Figure {
    let mut pa = Panel::new(
        "(a) mean energy over the <gamma> law",
        "gamma t",
        "<E> / (E0 e^{-(10/9) <gamma> t})",
    );
    let mut pb = Panel::new(
        "(b) backscattering velocity",
        "mean ejection time t",
        "<|v_b|>",
    )
    .with_log_y();
    let mut pc = Panel::new(
        "(c) per granule: v_b,k / eq:vbhertz(<gamma>)",
        "gamma_k / <gamma>",
        "v_b,k / v_b,law",
    );
    for (i, (e, _)) in ens.iter().enumerate() {
        let label = format!("sigma = {}", e.sigma);
        if let Ok(s) = energy_series(e, p) {
            ec::push_band(
                &mut pa,
                &label,
                &layout::thinned(&s, 40).copied().collect::<Vec<_>>(),
                i,
            );
        }
        let vb: Vec<(f64, MeanSe)> = vb_series(e)
            .into_iter()
            .map(|(_, t, v)| (t.mean, v))
            .collect();
        ec::push_band(
            &mut pb,
            &label,
            &layout::thinned(&vb, 40).copied().collect::<Vec<_>>(),
            i,
        );
        if e.sigma > 0.0 {
            let a0 = sc::constants().map(|c| c.a0).unwrap_or(f64::NAN);
            let mut pts = Vec::new();
            for t in e.traces.iter().take(8) {
                let g = t.spec.chain_arrays().gammas;
                for ej in sc::ejections(t).1 {
                    let gt = p.gamma * ej.t;
                    if gt >= p.gamma_t_local.0 && gt <= p.gamma_t_local.1 {
                        if let Ok(law) = theory::sph_vb_hertz(p.gamma, ej.t, a0) {
                            pts.push((g[ej.granule - 1] / p.gamma, ej.v / law));
                        }
                    }
                }
            }
            layout::push(
                &mut pc,
                Series::new(
                    format!("{label} (8 chains)"),
                    pts,
                    Style::Points(layout::marker(i)),
                    i,
                ),
            );
        }
    }
    if let Ok(c) = sc::constants() {
        let law = layout::grid(0.0, p.gamma_t_end / p.gamma, 50)
            .filter_map(|t| {
                theory::sph_vb_hertz(p.gamma, t, c.a0)
                    .ok()
                    .map(|v| (t, v.abs()))
            })
            .collect();
        layout::push(
            &mut pb,
            Series::new("eq:vbhertz, <gamma>", law, Style::Dashed, 9),
        );
    }
    layout::push(
        &mut pc,
        Series::new(
            "local law y = x",
            vec![(0.0, 0.0), (2.0, 2.0)],
            Style::Dashed,
            9,
        ),
    );
    Figure::new(vec![pa, pb, pc], 1, 3).with_size(1900, 650)
}
