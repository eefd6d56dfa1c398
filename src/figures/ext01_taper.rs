//! ext01, beyond the paper: tapered chains of spheres (n = 5/2). The peak
//! velocity v_k and its time t_k at granule k, simulated, against the binary
//! collision approximation (`theory::bca`, docs/extension-theory.md): mass
//! and radius tapers, forward (r = 1 - q) and backward (r = 1 + q), several
//! q, without friction and with one gamma (friction force -gamma x', the
//! same gamma on every granule). Also the uniform chain (q = 0), where the
//! BCA's friction loss meets the paper's pulse law e^{-n gamma t/(n+2)}.
//!
//! Claims (docs/claims.md), at the largest q of each taper:
//! `ext01.<taper>.growth` (slope of ln v_k against k, divided by ln g),
//! `.level` (v_k / v_k^BCA at the window's last granule, over the same ratio
//! of the uniform chain), `.clock` (time per granule against the hand-over
//! clock), `.friction` (the friction loss against the BCA's first order, over
//! the same ratio of the uniform chain); `ext01.uniform.friction_bca`,
//! `.friction_paper`.

use serde::Serialize;

use super::ext_common::{self as ec, predicted};
use super::{
    base_meta, layout, stage_basics, FigureError, Judge, Mode, PerMode, RunSet, Stage, StageOutput,
};
use crate::analysis::fit;
use crate::ledger::{Claim, Equation, FigureMeta};
use crate::plot::{Figure, Panel, Series, Style};
use crate::sim::{ChainMakeup, Direction, MassProfile, RunSpec, Trace};
use crate::table::LongTable;
use crate::theory::bca::{BcaPoint, Chain, Taper, TaperKind};

#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Params {
    /// The q of the mass tapers (the claims use the last).
    pub mass_qs: &'static [f64],
    /// The q of the radius tapers (mass ratio r^3 per granule).
    pub radius_qs: &'static [f64],
    /// The friction of the runs with friction.
    pub gamma: f64,
    /// The granules k_lo..=k_hi on which the claims are measured (the pulse
    /// forms over the first few).
    pub window: (usize, usize),
    /// Forward tapers: chain length and end time. Their lightest granules
    /// are at the far end, where the precursor of the pulse arrives early:
    /// a short chain and a short run.
    pub granules_forward: usize,
    pub t_end_forward: f64,
    /// Backward tapers and the uniform chain: end time (length by default).
    pub t_end_backward: f64,
}

const P: Params = Params {
    mass_qs: &[0.05, 0.1],
    radius_qs: &[0.02, 0.035],
    gamma: 0.005,
    window: (3, 11),
    granules_forward: 50,
    t_end_forward: 17.0,
    t_end_backward: 35.0,
};

pub const PARAMS: PerMode<Params> = PerMode::all(P);

const STAGE: &str = "ext01";

/// One chain: a taper (kind, direction, q) or the uniform chain.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Config {
    taper: Option<(TaperKind, Direction, f64)>,
}

impl Config {
    fn uniform() -> Self {
        Config { taper: None }
    }

    fn name(&self) -> String {
        match self.taper {
            None => "uniform".into(),
            Some((k, d, _)) => format!("{}_{}", kind_word(k), dir_word(d)),
        }
    }

    fn label(&self) -> String {
        match self.taper {
            None => "uniform".into(),
            Some((k, d, q)) => format!("{} {} q = {q}", kind_word(k), dir_word(d)),
        }
    }

    fn ratio(&self) -> f64 {
        match self.taper {
            None => 1.0,
            Some((_, Direction::Forward, q)) => 1.0 - q,
            Some((_, Direction::Backward, q)) => 1.0 + q,
        }
    }

    fn q(&self) -> f64 {
        self.taper.map_or(0.0, |t| t.2)
    }

    /// The run without its time step.
    fn base(&self, gamma: f64, p: &Params) -> RunSpec {
        let forward = matches!(self.taper, Some((_, Direction::Forward, _)));
        let t_end = if forward {
            p.t_end_forward
        } else {
            p.t_end_backward
        };
        let mut s = RunSpec::new(ec::N, gamma, t_end);
        s.record_peaks = true;
        if forward {
            s.n_granules = Some(p.granules_forward);
        }
        if let Some((kind, direction, q)) = self.taper {
            let masses = match kind {
                TaperKind::Mass => MassProfile::MassTaper { direction, q },
                TaperKind::Radius => MassProfile::RadiusTaper { direction, q },
            };
            s.chain = ChainMakeup {
                masses,
                ..ChainMakeup::default()
            };
        }
        s
    }

    /// The run at both time steps (the frictionless one's, shared by both
    /// gammas so that their ratio compares like with like).
    fn specs(&self, gamma: f64, p: &Params, mode: Mode) -> [RunSpec; 2] {
        let (dt, dt2) = ec::time_steps(&self.base(0.0, p), mode);
        [dt, dt2].map(|h| ec::at_step(self.base(gamma, p), h, 0.5))
    }
}

fn kind_word(k: TaperKind) -> &'static str {
    match k {
        TaperKind::Mass => "mass",
        TaperKind::Radius => "radius",
    }
}

fn dir_word(d: Direction) -> &'static str {
    match d {
        Direction::Forward => "forward",
        Direction::Backward => "backward",
    }
}

fn configs(p: &Params) -> Vec<Config> {
    let mut out = vec![Config::uniform()];
    for (kind, qs) in [
        (TaperKind::Mass, p.mass_qs),
        (TaperKind::Radius, p.radius_qs),
    ] {
        for dir in [Direction::Forward, Direction::Backward] {
            for &q in qs {
                out.push(Config {
                    taper: Some((kind, dir, q)),
                });
            }
        }
    }
    out
}

/// The claims' configurations: the largest q of each taper.
fn claimed(p: &Params) -> Vec<Config> {
    let mut out = Vec::new();
    for (kind, qs) in [
        (TaperKind::Mass, p.mass_qs),
        (TaperKind::Radius, p.radius_qs),
    ] {
        for dir in [Direction::Forward, Direction::Backward] {
            if let Some(&q) = qs.last() {
                out.push(Config {
                    taper: Some((kind, dir, q)),
                });
            }
        }
    }
    out
}

/// What one chain gives at one time step.
#[derive(Debug, Clone)]
struct Measured {
    /// v_k, t_k (k = 1..=k_hi) without and with friction.
    v0: Vec<f64>,
    t0: Vec<f64>,
    vg: Vec<f64>,
    tg: Vec<f64>,
}

fn measure(free: &Trace, damped: &Trace, k_hi: usize) -> Measured {
    let get = |tr: &Trace| -> (Vec<f64>, Vec<f64>) {
        (1..=k_hi)
            .map(|k| ec::peak(tr, k))
            .map(|(t, v)| (v, t))
            .unzip()
    };
    let (v0, t0) = get(free);
    let (vg, tg) = get(damped);
    Measured { v0, t0, vg, tg }
}

/// Slope of ln v_k against k over the window.
fn log_slope(v: &[f64], (lo, hi): (usize, usize)) -> f64 {
    let ks: Vec<f64> = (lo..=hi).map(|k| k as f64).collect();
    let ls: Vec<f64> = (lo..=hi).map(|k| v[k - 1].ln()).collect();
    fit::line(&ks, &ls).map_or(f64::NAN, |f| f.slope)
}

/// The BCA along the damped run's chain (its arrays carry the gammas).
fn bca(damped: &Trace, k_hi: usize) -> Result<Vec<BcaPoint>, FigureError> {
    let a = damped.spec.chain_arrays();
    let chain = Chain {
        n: ec::N,
        masses: &a.masses,
        prefactors: &a.prefactors,
        gammas: &a.gammas,
    };
    Ok(chain.pulse(k_hi)?)
}

/// One chain's runs and measurements at both time steps.
struct ChainResult {
    config: Config,
    dt: (f64, f64),
    m: (Measured, Measured),
    bca: Vec<BcaPoint>,
}

fn result(set: &RunSet, c: Config, p: &Params, mode: Mode) -> Result<ChainResult, FigureError> {
    let k_hi = p.window.1;
    let free = c.specs(0.0, p, mode);
    let damped = c.specs(p.gamma, p, mode);
    let get = |s: &RunSpec| set.get(STAGE, s);
    let (f1, f2, d1, d2) = (
        get(&free[0])?,
        get(&free[1])?,
        get(&damped[0])?,
        get(&damped[1])?,
    );
    Ok(ChainResult {
        config: c,
        dt: (free[0].dt, free[1].dt),
        m: (measure(&f1, &d1, k_hi), measure(&f2, &d2, k_hi)),
        bca: bca(&d1, k_hi)?,
    })
}

/// The paper's velocity law of the pulse, e^{-n gamma t/(n+2)} (`eq:timedep`:
/// the velocity scales as A c).
fn paper_factor(gamma: f64, t: f64) -> f64 {
    (-ec::N / (ec::N + 2.0) * gamma * t).exp()
}

pub struct Ext01;

impl Stage for Ext01 {
    stage_basics!("ext01", PARAMS);

    fn runs(&self, mode: Mode) -> Vec<RunSpec> {
        let p = PARAMS.of(mode);
        configs(&p)
            .iter()
            .flat_map(|c| [0.0, p.gamma].map(|g| c.specs(g, &p, mode)))
            .flatten()
            .collect()
    }

    fn build(&self, set: &RunSet, mode: Mode) -> Result<StageOutput, FigureError> {
        let p = PARAMS.of(mode);
        let results: Vec<ChainResult> = configs(&p)
            .into_iter()
            .map(|c| result(set, c, &p, mode))
            .collect::<Result<_, _>>()?;
        let mut claims = Vec::new();
        for c in claimed(&p) {
            let r = results
                .iter()
                .find(|r| r.config == c)
                .expect("claimed is in configs");
            claims.extend(taper_claims(r, &results[0], &p)?);
        }
        claims.extend(uniform_claims(&results[0], &p));
        let table = table(&results, p.gamma);
        let figure = figure(&results, &p);
        let specs = self.runs(mode);
        let meta = FigureMeta {
            title: "Beyond the paper: tapered chains against the binary collision approximation".into(),
            caption: "Peak velocity v_k and its time t_k at granule k along mass and radius tapers of spheres (n = 5/2), forward (r = 1 - q, lighter ahead) and backward (r = 1 + q), simulated (symbols) and in the binary collision approximation (lines), without friction and with friction. Not in the paper.".into(),
            equations: vec![
                Equation { label: "eq:ext-velocity".into(), text: "v_{k+1} = 2 m_k v_k / (m_k + m_{k+1}); taper: v_k = g^{k-1}, g = 2/(1+s), s = r (mass) or r^3 (radius)".into() },
                Equation { label: "eq:ext-arrival".into(), text: "t_k = sum_{j<k} tau_j / 2 (hand-over clock); sequential clock sum_{j<k} tau_j".into() },
                Equation { label: "eq:ext-chain-fric".into(), text: "v_{k+1} = g_k (1 - epsilon_k) v_k, epsilon = (tau/2)[(gamma_1+gamma_2)/M + n c/(n+2)]".into() },
            ],
            notes: notes(&results, &p, &specs),
            ..base_meta(self.id(), file!(), mode)
        };
        Ok(StageOutput::new(table, figure, meta, claims))
    }
}

/// `a / b` at both time steps.
fn over(a: (f64, f64), b: (f64, f64)) -> (f64, f64) {
    (a.0 / b.0, a.1 / b.1)
}

/// Both time steps of a number.
fn both(r: &ChainResult, f: impl Fn(&Measured) -> f64) -> (f64, f64) {
    (f(&r.m.0), f(&r.m.1))
}

const BCA_SOURCE: &str =
    "binary collision approximation, theory::bca (docs/extension-theory.md; Harbola, Rosas, Esposito & Lindenberg, PRE 80, 031303 (2009))";

/// The uniform chain's v_k / v_k^BCA and friction loss sim/BCA at granule
/// `hi`, at both time steps: the references of a taper's `level` and
/// `friction` claims.
fn uniform_refs(u: &ChainResult, hi: usize) -> ((f64, f64), (f64, f64)) {
    let b = &u.bca[hi - 1];
    let bca_loss = 1.0 - b.velocity_friction / b.velocity;
    let level = |m: &Measured| m.v0[hi - 1] / b.velocity;
    let friction = |m: &Measured| (1.0 - m.vg[hi - 1] / m.v0[hi - 1]) / bca_loss;
    (both(u, level), both(u, friction))
}

fn taper_claims(r: &ChainResult, u: &ChainResult, p: &Params) -> Result<Vec<Claim>, FigureError> {
    let (kind, dir, q) = r.config.taper.expect("a taper");
    let j = Judge::with_steps(STAGE, r.dt.0, r.dt.1);
    let (lo, hi) = p.window;
    let name = r.config.name();
    let what = format!("{} {} taper, q = {q}", kind_word(kind), dir_word(dir));
    let g = Taper::new(kind, r.config.ratio(), ec::N)?.velocity_ratio();
    let b = &r.bca;
    let (u_level, u_friction) = uniform_refs(u, hi);
    let growth = j
        .claim(&format!("ext01.{name}.growth"), format!("{what}, gamma = 0: slope of ln v_k against k over granules {lo}..={hi}, divided by ln g = ln(2/(1+s)) of the BCA."))
        .values(both(r, |m| log_slope(&m.v0, p.window) / g.ln()))
        .near(1.0, 0.1, "acceptance band, a choice: 10 %, for a pulse still forming over the window (the BCA's stated accuracy is not known)");
    let level = j
        .claim(
            &format!("ext01.{name}.level"),
            format!("{what}, gamma = 0: v_k / v_k^BCA at granule k = {hi}, divided by the same ratio of the uniform chain (q = 0, same k): how the BCA's error in the level changes with the taper."),
        )
        .values(over(both(r, |m| m.v0[hi - 1] / b[hi - 1].velocity), u_level))
        .near(
            1.0,
            0.05,
            "acceptance band, a choice: 5 % (the BCA is reported to be quantitatively accurate, with no stated accuracy); the tolerance holds the time-step difference of the ratio",
        );
    let bca_dt = b[hi - 1].arrival_time - b[lo - 1].arrival_time;
    let clock = j
        .claim(&format!("ext01.{name}.clock"), format!("{what}, gamma = 0: (t_{hi} - t_{lo}) of the velocity peaks, divided by the BCA's hand-over clock sum tau_j/2 over the same granules (the sequential clock is twice it)."))
        .values(both(r, |m| (m.t0[hi - 1] - m.t0[lo - 1]) / bca_dt))
        .near(1.0, 0.05, "acceptance band, a choice: 5 %, as for the level (the BCA's stated accuracy for its clock is not known)");
    let bca_loss = 1.0 - b[hi - 1].velocity_friction / b[hi - 1].velocity;
    let friction = j
        .claim(&format!("ext01.{name}.friction"), format!("{what}: friction loss 1 - v_k(gamma)/v_k(0) at granule k = {hi}, gamma = {}, divided by the BCA's first-order loss 1 - v_k^BCA(gamma)/v_k^BCA(0), divided by the same ratio of the uniform chain (q = 0, same k, same gamma): how the BCA's error in the friction loss changes with the taper.", p.gamma))
        .values(over(both(r, |m| (1.0 - m.vg[hi - 1] / m.v0[hi - 1]) / bca_loss), u_friction))
        .near(1.0, 0.1, "acceptance band, a choice: 10 % (the accuracy of the BCA's first-order friction correction is not stated); the tolerance holds the time-step difference of the ratio");
    Ok([growth, level, clock, friction]
        .into_iter()
        .map(|c| predicted(c, BCA_SOURCE))
        .collect())
}

fn uniform_claims(r: &ChainResult, p: &Params) -> Vec<Claim> {
    let j = Judge::with_steps(STAGE, r.dt.0, r.dt.1);
    let hi = p.window.1;
    let b = &r.bca;
    let bca_loss = 1.0 - b[hi - 1].velocity_friction / b[hi - 1].velocity;
    let sim_loss = |m: &Measured| 1.0 - m.vg[hi - 1] / m.v0[hi - 1];
    let what = format!(
        "uniform chain: friction loss 1 - v_k(gamma)/v_k(0) at granule k = {hi}, gamma = {}",
        p.gamma
    );
    let bca = j
        .claim("ext01.uniform.friction_bca", format!("{what}, divided by the BCA's first-order loss (epsilon = gamma tau (n+1)/(n+2) per collision)."))
        .values(both(r, |m| sim_loss(m) / bca_loss))
        .near(1.0, 0.1, "acceptance band, a choice: 10 % (the accuracy of the BCA's first-order friction correction is not stated)");
    let paper = j
        .claim("ext01.uniform.friction_paper", format!("{what}, divided by the paper's 1 - e^{{-n gamma t_k/(n+2)}} at the simulated peak time t_k."))
        .values(both(r, |m| sim_loss(m) / (1.0 - paper_factor(p.gamma, m.t0[hi - 1]))))
        .near(1.0, 0.1, "acceptance band, a choice: 10 % (the paper states no accuracy for its first-order pulse law)");
    vec![
        predicted(bca, BCA_SOURCE),
        predicted(paper, "the paper's pulse law eq:timedep, velocity ~ A c ~ e^{-n gamma t/(n+2)} (Rosas & Lindenberg)"),
    ]
}

fn table(results: &[ChainResult], gamma: f64) -> crate::table::Table {
    let mut t = LongTable::new(&[
        "k",
        "q",
        "gamma",
        "dt",
        "v_sim",
        "t_sim",
        "v_sim_gamma",
        "t_sim_gamma",
        "v_bca",
        "v_bca_gamma",
        "t_bca_handover",
        "t_bca_sequential",
    ]);
    for r in results {
        let m = &r.m.0;
        for (i, b) in r.bca.iter().enumerate() {
            t.push(
                &r.config.name(),
                &[
                    b.k as f64,
                    r.config.q(),
                    gamma,
                    r.dt.0,
                    m.v0[i],
                    m.t0[i],
                    m.vg[i],
                    m.tg[i],
                    b.velocity,
                    b.velocity_friction,
                    b.arrival_time,
                    b.sequential_time,
                ],
            );
        }
    }
    // The gamma column: that of the runs with friction (v_sim_gamma,
    // t_sim_gamma, v_bca_gamma); v_sim, t_sim and v_bca are at gamma = 0.
    t.finish()
}

fn figure(results: &[ChainResult], p: &Params) -> Figure {
    let mut pa = Panel::new(
        "(a) mass tapers, gamma = 0",
        "granule k",
        "peak velocity v_k",
    )
    .with_log_y();
    let mut pb = Panel::new(
        "(b) radius tapers, gamma = 0",
        "granule k",
        "peak velocity v_k",
    )
    .with_log_y();
    let mut pc = Panel::new("(c) peak time, largest q", "granule k", "t_k");
    let mut pd = Panel::new(
        format!("(d) friction factor v_k(gamma)/v_k(0), gamma = {}", p.gamma),
        "granule k",
        "v_k(gamma) / v_k(0)",
    );
    let claimed = claimed(p);
    for (i, r) in results.iter().enumerate() {
        let ks: Vec<f64> = r.bca.iter().map(|b| b.k as f64).collect();
        let m = &r.m.0;
        let pts = |ys: Vec<f64>| ks.iter().copied().zip(ys).collect::<Vec<_>>();
        let bca_v = pts(r.bca.iter().map(|b| b.velocity).collect());
        let panel = match r.config.taper {
            Some((TaperKind::Radius, _, _)) => &mut pb,
            _ => &mut pa,
        };
        layout::push(
            panel,
            Series::new(
                r.config.label(),
                pts(m.v0.clone()),
                Style::Points(layout::marker(i)),
                i,
            ),
        );
        layout::push(panel, Series::new("", bca_v, Style::Dashed, i));
        if r.config.taper.is_none() || claimed.contains(&r.config) {
            layout::push(
                &mut pc,
                Series::new(
                    r.config.label(),
                    pts(m.t0.clone()),
                    Style::Points(layout::marker(i)),
                    i,
                ),
            );
            layout::push(
                &mut pc,
                Series::new(
                    "",
                    pts(r.bca.iter().map(|b| b.arrival_time).collect()),
                    Style::Dashed,
                    i,
                ),
            );
            let f = m.vg.iter().zip(&m.v0).map(|(a, b)| a / b).collect();
            layout::push(
                &mut pd,
                Series::new(
                    r.config.label(),
                    pts(f),
                    Style::Points(layout::marker(i)),
                    i,
                ),
            );
            let fb = r
                .bca
                .iter()
                .map(|b| b.velocity_friction / b.velocity)
                .collect();
            layout::push(&mut pd, Series::new("", pts(fb), Style::Dashed, i));
        }
        if r.config.taper.is_none() {
            let law = m.t0.iter().map(|&t| paper_factor(p.gamma, t)).collect();
            layout::push(
                &mut pd,
                Series::new(
                    "uniform: paper e^{-n gamma t/(n+2)}",
                    pts(law),
                    Style::Dotted,
                    i,
                ),
            );
        }
    }
    for panel in [&mut pa, &mut pb, &mut pc, &mut pd] {
        panel
            .notes
            .push("symbols: simulation; dashed: BCA (c: hand-over clock)".into());
    }
    layout::two_by_two(vec![pa, pb, pc, pd])
}

fn notes(results: &[ChainResult], p: &Params, specs: &[RunSpec]) -> Vec<String> {
    let mut out = vec![format!(
        "Friction is a force -gamma x' on every granule (docs/extension-theory.md): lighter granules are damped harder. Forward tapers run {} granules to t = {}, the others to t = {}; time steps per chain as listed in the table (halved from the mode's until the chain's stability bound allows them).",
        p.granules_forward, p.t_end_forward, p.t_end_backward
    )];
    let hi = p.window.1;
    for r in results {
        let m = &r.m.0;
        let b = &r.bca[hi - 1];
        out.push(format!(
            "{}: at granule {hi}, v_sim/v_BCA = {}, t_sim/t_BCA(hand-over) = {}, friction loss sim/BCA = {} (dt = {}).",
            r.config.label(),
            ec::sig3(m.v0[hi - 1] / b.velocity),
            ec::sig3(m.t0[hi - 1] / b.arrival_time),
            ec::sig3((1.0 - m.vg[hi - 1] / m.v0[hi - 1]) / (1.0 - b.velocity_friction / b.velocity)),
            r.dt.0
        ));
    }
    if let Some(u) = results.iter().find(|r| r.config.taper.is_none()) {
        out.push(uniform_note(u, p));
    }
    out.push(ec::budget(specs, &[], ""));
    out
}

/// Why the BCA's friction loss and the paper's differ, in numbers of this
/// run: the BCA loses epsilon per collision (duration tau) while the pulse
/// advances one granule per hand-over time tau/2; the paper's pulse decays
/// at n/(n+2) gamma. The factor quoted is the loss ratio BCA/sim at granule
/// `hi`, 1/ext01.uniform.friction_bca.
fn uniform_note(u: &ChainResult, p: &Params) -> String {
    let b = &u.bca[1];
    let per_collision = b.step_loss / (b.sequential_time * p.gamma);
    let per_handover = b.step_loss / (b.arrival_time * p.gamma);
    let paper_rate = ec::N / (ec::N + 2.0);
    let hi = p.window.1;
    let m = &u.m.0;
    let sim_rate = -(m.vg[hi - 1] / m.v0[hi - 1]).ln() / (p.gamma * m.t0[hi - 1]);
    let bh = &u.bca[hi - 1];
    let factor = (1.0 - bh.velocity_friction / bh.velocity) / (1.0 - m.vg[hi - 1] / m.v0[hi - 1]);
    format!(
        "Uniform chain: the BCA's velocity loss per collision is a decay rate of {} gamma per collision time tau, {} gamma on the hand-over clock (tau/2 per granule, the pulse's own speed); the paper's pulse law gives {} gamma; the simulated v_k(gamma)/v_k(0) at granule {hi} gives {} gamma. The BCA's friction loss at granule {hi} is {} the simulated one, by a factor {} (1/ext01.uniform.friction_bca).",
        ec::sig3(per_collision),
        ec::sig3(per_handover),
        ec::sig3(paper_rate),
        ec::sig3(sim_rate),
        if factor > 1.0 { "larger than" } else { "smaller than" },
        ec::sig3(factor)
    )
}
