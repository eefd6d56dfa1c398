//! ext02, beyond the paper: random masses (i.i.d. uniform in [1 - sigma,
//! 1 + sigma], the struck granule at mass 1) in a chain of spheres
//! (n = 5/2), ensembles of seeded chains without friction and with one
//! gamma. Ensemble means with standard-error bands of the pulse's peak
//! velocity against granule k and of the pulse energy against the pulse's
//! position; whether disorder and friction factorise,
//! E_p(t; sigma, gamma) = E_p(t; sigma, 0) e^{-r gamma t} with r = 2n/(n+2)
//! = 10/9, the paper's decay rate of the pulse energy (`eq:timedep`); and
//! the backscattered energy.
//!
//! Claims (docs/claims.md): `ext02.pulse_rate.sigma<100 sigma>` (the uniform
//! chain too, sigma00), `ext02.backscatter.sigma<..>`,
//! `ext02.attenuation.sigma<..>`.

use std::sync::Arc;

use serde::Serialize;

use super::ext_common::{self as ec, predicted, MeanSe, Seeds};
use super::{
    base_meta, layout, runs, stage_basics, FigureError, Judge, Mode, PerMode, RunSet, Stage,
    StageOutput,
};
use crate::analysis::energy;
use crate::ledger::{Claim, Equation, FigureMeta};
use crate::plot::{Panel, Series, Style};
use crate::sim::{ChainMakeup, MassProfile, RunSpec, Sample, Trace};
use crate::table::{LongTable, Table};
use crate::theory;

#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Params {
    /// The disorder strengths (the uniform chain, sigma = 0, is run besides).
    pub sigmas: &'static [f64],
    pub gamma: f64,
    pub seeds: Seeds,
    pub t_end: f64,
    /// Peak velocities are measured at granules 1..=k_probe (the pulse has
    /// passed them by t_end).
    pub k_probe: usize,
}

/// Full scale; quick mode runs it too (the stage costs seconds).
const FULL: Params = Params {
    sigmas: &[0.1, 0.3],
    gamma: 0.01,
    seeds: Seeds {
        first: 0,
        count: 64,
    },
    t_end: 60.0,
    k_probe: 40,
};

pub const PARAMS: PerMode<Params> = PerMode {
    full: FULL,
    quick: FULL,
    tiny: Params {
        sigmas: &[0.3],
        gamma: 0.01,
        seeds: Seeds { first: 0, count: 4 },
        t_end: 20.0,
        k_probe: 10,
    },
};

const STAGE: &str = "ext02";

/// The run of chain (sigma, seed) at friction gamma, without its time step.
fn base(sigma: f64, seed: u64, gamma: f64, p: &Params) -> RunSpec {
    let mut s = RunSpec::new(ec::N, gamma, p.t_end);
    s.record_peaks = true;
    if sigma > 0.0 {
        s.chain = ChainMakeup {
            masses: MassProfile::Random { sigma },
            seed: Some(seed),
            ..ChainMakeup::default()
        };
    }
    s
}

/// The chains of an ensemble: every seed, or the one uniform chain.
fn seeds_of(sigma: f64, p: &Params) -> Vec<u64> {
    if sigma > 0.0 {
        p.seeds.list()
    } else {
        vec![0]
    }
}

fn all_sigmas(p: &Params) -> Vec<f64> {
    std::iter::once(0.0)
        .chain(p.sigmas.iter().copied())
        .collect()
}

/// One pair of time steps for the whole stage: the smallest any chain needs.
fn steps(p: &Params, mode: Mode) -> (f64, f64) {
    let mut best = (f64::INFINITY, f64::INFINITY);
    for &sigma in &all_sigmas(p) {
        for seed in seeds_of(sigma, p) {
            let s = ec::time_steps(&base(sigma, seed, 0.0, p), mode);
            if s.0 < best.0 {
                best = s;
            }
        }
    }
    best
}

fn spec(sigma: f64, seed: u64, gamma: f64, dt: f64, p: &Params) -> RunSpec {
    let mut s = ec::at_step(base(sigma, seed, gamma, p), dt, 0.5);
    if sigma == 0.0 {
        s.chain = ChainMakeup::default();
    }
    s
}

/// An ensemble's traces at one time step.
struct Ensemble {
    sigma: f64,
    gamma: f64,
    traces: Vec<Arc<Trace>>,
}

fn ensemble(
    set: &RunSet,
    sigma: f64,
    gamma: f64,
    dt: f64,
    p: &Params,
) -> Result<Ensemble, FigureError> {
    let traces = seeds_of(sigma, p)
        .into_iter()
        .map(|seed| set.get(STAGE, &spec(sigma, seed, gamma, dt, p)))
        .collect::<Result<_, _>>()?;
    Ok(Ensemble {
        sigma,
        gamma,
        traces,
    })
}

impl Ensemble {
    /// The mean and standard error of `f` over the chains.
    fn stat(&self, f: impl Fn(&Trace) -> f64) -> MeanSe {
        ec::mean_se(self.traces.iter().map(|t| f(t)))
    }

    /// `f` of the samples, averaged over the chains at each sample time
    /// (every chain has the same sample times).
    fn series(&self, f: impl Fn(&Sample) -> f64) -> Vec<(f64, MeanSe)> {
        let len = self
            .traces
            .iter()
            .map(|t| t.samples.len())
            .min()
            .unwrap_or(0);
        (0..len)
            .map(|i| {
                let t = self.traces[0].samples[i].t;
                (
                    t,
                    ec::mean_se(self.traces.iter().map(|tr| f(&tr.samples[i]))),
                )
            })
            .collect()
    }

    fn peaks(&self, k_probe: usize) -> Vec<(f64, MeanSe)> {
        (1..=k_probe)
            .map(|k| (k as f64, self.stat(|t| ec::peak(t, k).1)))
            .collect()
    }

    fn label(&self) -> String {
        format!("sigma = {}, gamma = {}", self.sigma, self.gamma)
    }
}

fn final_value(t: &Trace, f: impl Fn(&Sample) -> f64) -> f64 {
    energy::at_time(&t.samples, t.spec.t_end, f).unwrap_or(f64::NAN)
}

/// The pulse-energy decay rate r of the factorisation at one time step:
/// -ln <E_p(t_end; sigma, gamma) / E_p(t_end; sigma, 0)> / (gamma t_end),
/// the ratio taken chain by chain (same seed), with its standard error.
fn pulse_rate(free: &Ensemble, damped: &Ensemble, p: &Params) -> MeanSe {
    let ratios = free
        .traces
        .iter()
        .zip(&damped.traces)
        .map(|(f, d)| final_value(d, |s| s.pulse_energy) / final_value(f, |s| s.pulse_energy));
    let m = ec::mean_se(ratios);
    let gt = p.gamma * p.t_end;
    MeanSe {
        mean: -m.mean.ln() / gt,
        se: m.se / (m.mean * gt),
        count: m.count,
    }
}

/// Every ensemble at both time steps: [sigma index][gamma index] = (main, second).
struct All {
    dt: (f64, f64),
    ens: Vec<[(Ensemble, Ensemble); 2]>,
}

fn all(set: &RunSet, p: &Params, mode: Mode) -> Result<All, FigureError> {
    let dt = steps(p, mode);
    let mut ens = Vec::new();
    for &sigma in &all_sigmas(p) {
        let pair = |g: f64| -> Result<(Ensemble, Ensemble), FigureError> {
            Ok((
                ensemble(set, sigma, g, dt.0, p)?,
                ensemble(set, sigma, g, dt.1, p)?,
            ))
        };
        ens.push([pair(0.0)?, pair(p.gamma)?]);
    }
    Ok(All { dt, ens })
}

fn tag(sigma: f64) -> String {
    format!("sigma{:02}", (sigma * 100.0).round() as i64)
}

pub struct Ext02;

impl Stage for Ext02 {
    stage_basics!("ext02", PARAMS);

    fn runs(&self, mode: Mode) -> Vec<RunSpec> {
        let p = PARAMS.of(mode);
        let (dt, dt2) = steps(&p, mode);
        let mut out = Vec::new();
        for &sigma in &all_sigmas(&p) {
            for seed in seeds_of(sigma, &p) {
                for g in [0.0, p.gamma] {
                    out.push(spec(sigma, seed, g, dt, &p));
                    out.push(spec(sigma, seed, g, dt2, &p));
                }
            }
        }
        out
    }

    fn build(&self, set: &RunSet, mode: Mode) -> Result<StageOutput, FigureError> {
        let p = PARAMS.of(mode);
        let a = all(set, &p, mode)?;
        let claims = claims(&a, &p)?;
        let specs = self.runs(mode);
        let mut notes = findings(&a, &p)?;
        notes.push(budget(&p, mode, &specs));
        let meta = FigureMeta {
            title: "Beyond the paper: mass disorder with friction".into(),
            caption: format!("Chains of spheres (n = 5/2) with random masses, uniform in [1 - sigma, 1 + sigma] (the struck granule at mass 1), {} seeds per sigma ({}), without friction and with gamma = {}: ensemble means with standard-error bands (thin lines). Not in the paper.", p.seeds.count, p.seeds.text(), p.gamma),
            equations: vec![Equation {
                label: "factorisation".into(),
                text: "E_p(t; sigma, gamma) = E_p(t; sigma, 0) e^{-r gamma t}, r = 2n/(n+2) = 10/9 (eq:timedep)".into(),
            }],
            notes,
            ..base_meta(self.id(), file!(), mode)
        };
        let meta = FigureMeta {
            dt: a.dt.0,
            dt2: a.dt.1,
            ..meta
        };
        Ok(StageOutput::new(
            table(&a, &p),
            figure(&a, &p),
            meta,
            claims,
        ))
    }
}

fn claims(a: &All, p: &Params) -> Result<Vec<Claim>, FigureError> {
    let j = Judge::with_steps(STAGE, a.dt.0, a.dt.1);
    let r_pred = theory::energy_decay_rate(ec::N)?;
    let mut out = Vec::new();
    let [u_free, _] = &a.ens[0];
    let back = |e: &Ensemble| e.stat(|t| final_value(t, |s| s.back_energy) / runs::E0);
    let vk = |e: &Ensemble| e.stat(|t| ec::peak(t, p.k_probe).1);
    let u_back = back(&u_free.0).mean;
    let u_peak = vk(&u_free.0).mean;
    for (i, &sigma) in all_sigmas(p).iter().enumerate() {
        let [free, damped] = &a.ens[i];
        let (r1, r2) = (
            pulse_rate(&free.0, &damped.0, p),
            pulse_rate(&free.1, &damped.1, p),
        );
        let u = (
            pulse_rate(&u_free.0, &a.ens[0][1].0, p),
            pulse_rate(&u_free.1, &a.ens[0][1].1, p),
        );
        out.push(rate_claim(
            &j,
            sigma,
            (r1, r2),
            (u.0.mean, u.1.mean),
            r_pred,
            p,
        ));
        if sigma == 0.0 {
            continue;
        }
        let (b1, b2) = (back(&free.0), back(&free.1));
        out.push(predicted(
            j.claim(&format!("ext02.backscatter.{}", tag(sigma)), format!("sigma = {sigma}, gamma = 0: ensemble mean of the backscattered energy E_back(t)/E0 at t = {}.", p.t_end))
                .values((b1.mean, b2.mean))
                .ensemble(b1.se, b1.count)
                .above(u_back, "above the uniform chain's value at the same time (the threshold)"),
            "mass disorder scatters pulse energy backwards: more than the uniform chain of this run (sigma = 0)",
        ));
        let (v1, v2) = (vk(&free.0), vk(&free.1));
        out.push(predicted(
            j.claim(&format!("ext02.attenuation.{}", tag(sigma)), format!("sigma = {sigma}, gamma = 0: ensemble mean of the peak velocity at granule {}, divided by the uniform chain's.", p.k_probe))
                .values((v1.mean / u_peak, v2.mean / vk(&a.ens[0][0].1).mean))
                .ensemble(v1.se / u_peak, v1.count)
                .below(1.0, "below the uniform chain's peak velocity"),
            "disorder attenuates the pulse: a lower peak velocity than in the uniform chain of this run",
        ));
    }
    Ok(out)
}

/// `ext02.pulse_rate.<tag>`: the uniform chain's r against the paper's
/// 2n/(n+2); a disordered chain's r(sigma) - r(0) against 0 (factorisation
/// means r does not depend on sigma), r(0) from the uniform chain of this
/// run (one deterministic chain: no standard error of its own).
fn rate_claim(
    j: &Judge,
    sigma: f64,
    (r1, r2): (MeanSe, MeanSe),
    (u1, u2): (f64, f64),
    r_pred: f64,
    p: &Params,
) -> Claim {
    let id = format!("ext02.pulse_rate.{}", tag(sigma));
    let rate = format!("r = -ln <E_p(t; sigma, gamma)/E_p(t; sigma, 0)> / (gamma t) at t = {}, gamma = {}, the ratio taken chain by chain", p.t_end, p.gamma);
    if sigma == 0.0 {
        return predicted(
            j.claim(&id, format!("sigma = 0: {rate} (one chain)."))
                .values((r1.mean, r2.mean))
                .near(r_pred, 0.05 * r_pred, "acceptance band, a choice: 5 % of the prediction (the paper states no accuracy for its first-order law)"),
            "the paper's pulse-energy decay rate r = 2n/(n+2) (eq:timedep)",
        );
    }
    predicted(
        j.claim(&id, format!("sigma = {sigma}: r(sigma) - r(0), {rate} over {} chains, r(0) that of the uniform chain of this run at the same time step.", r1.count))
            .values((r1.mean - u1, r2.mean - u2))
            .ensemble(r1.se, r1.count)
            .near(0.0, 0.0, "none: the tolerance holds only the time-step difference and the ensemble standard error of r(sigma) (the uniform chain is one deterministic run)"),
        "factorisation E_p(t; sigma, gamma) = E_p(t; sigma, 0) e^{-r gamma t} with r independent of sigma, r(sigma) = r(0)",
    )
}

fn findings(a: &All, p: &Params) -> Result<Vec<String>, FigureError> {
    let r_pred = theory::energy_decay_rate(ec::N)?;
    let mut out = vec![format!(
        "Energy split as in the paper's figures (pulse = the forward region around the largest velocity, backscattered = behind it). r = {} is predicted by the paper's pulse law.",
        ec::sig3(r_pred)
    )];
    for (i, &sigma) in all_sigmas(p).iter().enumerate() {
        let [free, damped] = &a.ens[i];
        let r = pulse_rate(&free.0, &damped.0, p);
        let back0 = free.0.stat(|t| final_value(t, |s| s.back_energy));
        let backg = damped.0.stat(|t| final_value(t, |s| s.back_energy));
        let v = free.0.stat(|t| ec::peak(t, p.k_probe).1);
        let of_e0 = |m: MeanSe| MeanSe {
            mean: m.mean / runs::E0,
            se: m.se / runs::E0,
            ..m
        };
        out.push(format!(
            "sigma = {sigma}: measured r = {} (prediction {}); at t = {} the backscattered energy is {} of E0 without friction and {} with friction; the peak velocity at granule {} is {}.",
            ec::pm(&r), ec::sig3(r_pred), p.t_end,
            ec::pm(&of_e0(back0)), ec::pm(&of_e0(backg)),
            p.k_probe, ec::pm(&v)
        ));
    }
    Ok(out)
}

fn budget(p: &Params, mode: Mode, specs: &[RunSpec]) -> String {
    let t_full = runs::DURATIONS.full.t_frictionless;
    let dt = steps(p, mode).0;
    let big = Params {
        t_end: t_full,
        ..*p
    };
    let sigma = p.sigmas.last().copied().unwrap_or(0.0);
    let seeds = 1000;
    let runs = seeds * 2 * 2 * p.sigmas.len();
    let one = spec(sigma, 0, p.gamma, dt, &big);
    ec::budget(specs, &[(runs, one)], &format!("A study at the paper's length (t = {t_full}) with {seeds} seeds per sigma, the same sigmas, both gammas and time steps"))
}

fn table(a: &All, p: &Params) -> Table {
    let mut t = LongTable::new(&["sigma", "gamma", "x", "mean", "se", "chains"]);
    for [free, damped] in &a.ens {
        for e in [&free.0, &damped.0] {
            for (x, m) in e.peaks(p.k_probe) {
                t.push(
                    &format!("peak_velocity {}", e.label()),
                    &[e.sigma, e.gamma, x, m.mean, m.se, m.count as f64],
                );
            }
            for (x, m) in e.series(|s| s.pulse_energy) {
                t.push(
                    &format!("pulse_energy {}", e.label()),
                    &[e.sigma, e.gamma, x, m.mean, m.se, m.count as f64],
                );
            }
            for (x, m) in e.series(|s| s.back_energy) {
                t.push(
                    &format!("back_energy {}", e.label()),
                    &[e.sigma, e.gamma, x, m.mean, m.se, m.count as f64],
                );
            }
        }
    }
    let t = t.finish();
    let rows = t.rows();
    t.str("seeds", vec![p.seeds.text(); rows])
}

fn figure(a: &All, p: &Params) -> crate::plot::Figure {
    let mut pa = Panel::new(
        "(a) peak velocity, gamma = 0 and gamma > 0",
        "granule k",
        "<v_k>",
    )
    .with_log_y();
    let mut pb = Panel::new(
        "(b) pulse energy against pulse position",
        "<k_max(t)>",
        "<E_p>",
    )
    .with_log_y();
    let mut pc = Panel::new(
        "(c) factorisation: E_p(gamma)/E_p(0) (same seed)",
        "t",
        "<E_p(t; gamma) / E_p(t; 0)>",
    )
    .with_log_y();
    let mut pd = Panel::new("(d) backscattered energy", "t", "<E_back> / E0");
    let mut color = 0;
    for [free, damped] in &a.ens {
        for e in [&free.0, &damped.0] {
            ec::push_band(&mut pa, &e.label(), &e.peaks(p.k_probe), color);
            let k = e.series(|s| s.k_max as f64);
            let ep = e.series(|s| s.pulse_energy);
            let pts: Vec<(f64, MeanSe)> = k
                .iter()
                .zip(&ep)
                .map(|((_, k), (_, m))| (k.mean, *m))
                .collect();
            ec::push_band(
                &mut pb,
                &e.label(),
                &layout::thinned(&pts, 40).copied().collect::<Vec<_>>(),
                color,
            );
            let back: Vec<(f64, MeanSe)> = e.series(|s| s.back_energy / runs::E0);
            ec::push_band(
                &mut pd,
                &e.label(),
                &layout::thinned(&back, 40).copied().collect::<Vec<_>>(),
                color,
            );
            color += 1;
        }
        let len = free.0.traces[0]
            .samples
            .len()
            .min(damped.0.traces[0].samples.len());
        let ratio: Vec<(f64, MeanSe)> = (0..len)
            .map(|i| {
                let t = free.0.traces[0].samples[i].t;
                let r = free
                    .0
                    .traces
                    .iter()
                    .zip(&damped.0.traces)
                    .map(|(f, d)| d.samples[i].pulse_energy / f.samples[i].pulse_energy);
                (t, ec::mean_se(r))
            })
            .collect();
        ec::push_band(
            &mut pc,
            &format!("sigma = {}", free.0.sigma),
            &layout::thinned(&ratio, 40).copied().collect::<Vec<_>>(),
            color,
        );
        color += 1;
    }
    if let Ok(r) = theory::energy_decay_rate(ec::N) {
        let law = layout::grid(0.0, p.t_end, 50)
            .map(|t| (t, (-r * p.gamma * t).exp()))
            .collect();
        layout::push(
            &mut pc,
            Series::new("e^{-(10/9) gamma t}", law, Style::Dashed, color),
        );
    }
    layout::two_by_two(vec![pa, pb, pc, pd])
}
