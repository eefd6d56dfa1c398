//! The space-time picture of the wake (not a figure of the paper): the
//! overlap d_k = x_k - x_(k+1) of every contact k against time, for cylinders
//! (n = 2) and spheres (n = 5/2), without and with friction, on a
//! symmetric-log colour scale (white within `linthresh` of 0, red for a
//! compressed contact, blue for an open one), so that the wake shows beside
//! the pulse. The runs take snapshots on a coarse time grid (the primary run;
//! the second time step only around the claim time, to keep the run cache
//! small).
//!
//! Its claims are measured on the same field at t = `gamma_t_claim / gamma`
//! (gamma t = 5, inside the paper's t <~ 10/gamma; docs/claims.md): the share of E(t) held behind the pulse with friction
//! (`<chain>.wake_energy_share`), and the fraction of the contacts behind the
//! pulse that are open, without and with friction
//! (`<chain>.open_behind_frictionless`, `<chain>.open_behind_friction`).
//! "Behind the pulse" is the energy split of `analysis::energy::wake`.

use serde::Serialize;

use super::energy_decay::append;
use super::runs::Pair;
use super::{base_meta, stage_basics, FigureError, Judge, Mode, PerMode, RunSet, Stage};
use super::{fig01_energy, fig07_energy, layout, StageOutput};
use crate::analysis::energy::{self, SPLIT_DEFINITION};
use crate::analysis::field::{self, OverlapGrid, WakeState};
use crate::analysis::pulse;
use crate::ledger::{Claim, Equation, FigureMeta, Residual};
use crate::plot::{Heatmap, Panel, Series, Style, SymLog};
use crate::sim::{RunSpec, Snapshot, Trace};
use crate::table::LongTable;
use crate::theory;

/// The parameters of the space-time stage.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Params {
    /// Friction of the friction panels.
    pub gamma: f64,
    /// Every run lasts to t = gamma_t_end / gamma (the frictionless ones too).
    pub gamma_t_end: f64,
    /// Snapshots every this much time (the primary runs).
    pub snapshot_step: f64,
    /// The claims are measured at t = gamma_t_claim / gamma ...
    pub gamma_t_claim: f64,
    /// ... and their snapshot-time sensitivity over t +- this.
    pub claim_half_window: f64,
    /// Energy samples every this much time.
    pub sample_interval: f64,
    /// At most this many granule rows per panel (contacts are binned).
    pub max_rows: usize,
    /// The colour scale: white for |d| <= linthresh, saturated at vmax.
    pub linthresh: f64,
    pub vmax: f64,
    /// A contact behind the pulse with |d| within this of 0 is touching,
    /// neither open nor compressed: far above the round-off of the
    /// positions (about 1e-15 here) and far below the overlaps of a
    /// compressed wake (1e-5 and more in these runs).
    pub touching: f64,
}

const FULL: Params = Params {
    gamma: 0.02,
    gamma_t_end: 11.0,
    snapshot_step: 5.0,
    gamma_t_claim: 5.0,
    claim_half_window: 10.0,
    sample_interval: 1.0,
    max_rows: 320,
    linthresh: 1e-6,
    vmax: 1.0,
    touching: 1e-9,
};

/// Quick mode runs the full stage (it costs about a second); tiny mode runs
/// ten times the friction for a tenth of the time.
pub const PARAMS: PerMode<Params> = PerMode {
    full: FULL,
    quick: FULL,
    tiny: Params {
        gamma: 0.2,
        snapshot_step: 0.5,
        claim_half_window: 1.0,
        sample_interval: 0.1,
        ..FULL
    },
};

/// One chain of the picture.
#[derive(Debug, Clone, Copy)]
struct Chain {
    /// Claim id prefix.
    prefix: &'static str,
    n: f64,
    name: &'static str,
    /// The share of the energy the project reads the paper as leaving
    /// behind the pulse, and where that reading comes from.
    paper_wake: f64,
    paper_wake_why: &'static str,
    /// Whether the paper has only a few granules ejected without friction
    /// (spheres) rather than every one (cylinders).
    few_ejected_frictionless: bool,
    /// The paper's gamma t at which the backscattered energy overtakes the pulse's.
    paper_t_cross: f64,
}

const CHAINS: [Chain; 2] = [
    Chain {
        prefix: "cyl",
        n: 2.0,
        name: "n = 2",
        paper_wake: 0.053,
        paper_wake_why: "the project's reading, not a value the paper gives: the frictionless pulse holds E_p = 0.947 E, and assuming E(t) decays as the pulse energy E_p(t) of eq:energy does (as e^(-gamma t) while b^2/lambda stays constant), 0.053 of E(t) lies behind the pulse at every time",
        few_ejected_frictionless: false,
        paper_t_cross: fig01_energy::PAPER_T_CROSS,
    },
    Chain {
        prefix: "sph",
        n: 2.5,
        name: "n = 5/2",
        paper_wake: 0.003,
        paper_wake_why: "the project's reading, not a value the paper gives: the frictionless solitary wave holds 99.7 % of E (Hinch & Saint-Jean, as quoted), and assuming E(t) decays as the wave's energy does (e^(-10 gamma t/9), from eq:timedep's amplitude and speed), 0.003 of E(t) lies behind it at every time",
        few_ejected_frictionless: true,
        paper_t_cross: fig07_energy::PAPER_T_CROSS,
    },
];

pub struct SpaceTime;

impl Params {
    fn t_end(&self) -> f64 {
        self.gamma_t_end / self.gamma
    }

    fn t_claim(&self) -> f64 {
        self.gamma_t_claim / self.gamma
    }

    /// The snapshot grid: every `snapshot_step` up to the end; only those
    /// within the claim window when `full_grid` is false.
    fn snapshot_times(&self, full_grid: bool) -> Vec<f64> {
        let m = (self.t_end() / self.snapshot_step).round() as usize;
        (1..=m)
            .map(|i| i as f64 * self.snapshot_step)
            .filter(|t| full_grid || (t - self.t_claim()).abs() <= self.claim_half_window + 1e-9)
            .collect()
    }

    /// The run of exponent `n` at friction `gamma` and time step `dt`: the
    /// full snapshot grid at the mode's primary step, the claim window at
    /// the second; no events (the picture needs none).
    fn spec(&self, n: f64, gamma: f64, dt: f64, mode: Mode) -> RunSpec {
        let mut s = RunSpec::new(n, gamma, self.t_end());
        s.dt = dt;
        s.sample_interval = (self.sample_interval / dt).round().max(1.0) * dt;
        s.snapshot_times = self.snapshot_times(dt == mode.dt());
        s
    }

    /// The colour scale of the overlaps.
    fn scale(&self) -> SymLog {
        SymLog {
            linthresh: self.linthresh,
            vmax: self.vmax,
        }
    }
}

/// A run of the picture with what is read off it.
struct Run {
    chain: Chain,
    gamma: f64,
    pair: Pair,
    /// The wake state at the claim time on (primary, second) and the
    /// largest change of each over the claim window on the primary run.
    at_claim: (Option<WakeState>, Option<WakeState>),
    spread: Option<(f64, f64)>,
}

fn snaps(t: &Trace) -> Vec<&Snapshot> {
    t.snapshots.iter().collect()
}

impl Run {
    fn get(set: &RunSet, mode: Mode, chain: Chain, gamma: f64) -> Result<Run, FigureError> {
        let p = PARAMS.of(mode);
        let pair = Pair::get(set, "spacetime", mode, |dt| {
            p.spec(chain.n, gamma, dt, mode)
        })?;
        let tol = 0.5 * mode.dt2();
        let state = |t: &Trace| {
            field::snapshot_at(&snaps(t), p.t_claim(), tol)
                .and_then(|s| field::wake_state(s, chain.n, p.touching))
        };
        let at_claim = pair.map(state);
        let window = (p.t_claim(), tol, p.claim_half_window);
        let spread_of = |f: fn(&WakeState) -> f64| {
            field::value_and_spread(&snaps(&pair.main), window, |s| {
                field::wake_state(s, chain.n, p.touching).map(|w| f(&w))
            })
            .map(|(_, spread)| spread)
        };
        let spread = spread_of(|w| w.energy_share).zip(spread_of(WakeState::open_fraction));
        Ok(Run {
            chain,
            gamma,
            pair,
            at_claim,
            spread,
        })
    }

    /// `f` of the wake state at the claim time, (primary, second); NaN where
    /// it was not measured.
    fn values(&self, f: fn(&WakeState) -> f64) -> (f64, f64) {
        let v = |w: &Option<WakeState>| w.as_ref().map_or(f64::NAN, f);
        (v(&self.at_claim.0), v(&self.at_claim.1))
    }

    fn label(&self) -> String {
        format!("{}, gamma = {}", self.chain.name, self.gamma)
    }

    /// gamma t at which the backscattered energy first exceeds the pulse's,
    /// over the samples before the split loses the pulse.
    fn t_cross(&self) -> Option<f64> {
        let samples = pulse::identified(&self.pair.main.samples);
        energy::t_backscatter_exceeds_pulse(samples, self.gamma)
    }

    /// E(t) e^{rate gamma t}/E0 at the claim time.
    fn compensated(&self, p: &Params) -> Result<f64, FigureError> {
        let rate = decay_rate(self.chain.n)?;
        let tr = &self.pair.main;
        let e = energy::at_time(&tr.samples, p.t_claim(), |s| s.energy).unwrap_or(f64::NAN);
        Ok(e * (rate * self.gamma * p.t_claim()).exp() / tr.spec.initial_energy())
    }
}

/// The theory's decay rate of E(t) in units of gamma: 1 for cylinders
/// (eq:energy), 10/9 for spheres (eq:timedep).
fn decay_rate(n: f64) -> Result<f64, FigureError> {
    if n == 2.0 {
        Ok(1.0)
    } else {
        Ok(theory::energy_decay_rate(n)?)
    }
}

/// How many contacts a chain's panels show: a tenth more than the furthest
/// crest of its frictionless run (the pulse goes furthest there).
fn contacts_shown(frictionless: &Trace) -> usize {
    let k = frictionless
        .samples
        .iter()
        .map(|s| s.k_max)
        .max()
        .unwrap_or(1);
    (1.1 * k as f64).ceil() as usize + 10
}

/// One panel: the overlap field of the primary run with the claim time
/// (and, with friction, the backscatter crossing) marked; its table rows.
fn panel(
    letter: &str,
    run: &Run,
    contacts: usize,
    p: &Params,
    table: &mut LongTable,
) -> Result<Panel, FigureError> {
    let tr = &run.pair.main;
    let all = snaps(tr);
    let bin = contacts.div_ceil(p.max_rows).max(1);
    let grid = field::overlap_grid(&all, contacts, bin);
    tabulate(table, run, &grid);
    let half = 0.5 * p.snapshot_step;
    let (t0, t1) = match (grid.times.first(), grid.times.last()) {
        (Some(a), Some(b)) => (a - half, b + half),
        _ => {
            return Err(FigureError::analysis(
                "spacetime",
                "a run without snapshots",
            ))
        }
    };
    let top = (grid.rows * bin) as f64 + 0.5;
    let map = Heatmap {
        x_range: (t0, t1),
        y_range: (0.5, top),
        cols: grid.times.len(),
        rows: grid.rows,
        values: grid.values,
        scale: p.scale(),
        label: "overlap d_k".into(),
    };
    let title = format!("({letter}) {}", run.label());
    let mut panel = Panel::new(title, "t", "contact k (granules k, k+1)")
        .with_x_range(t0, t1)
        .with_y_range(0.5, top)
        .with_heatmap(map);
    let vline = |t: f64, label: String, style, color| {
        Series::new(label, vec![(t, 0.5), (t, top)], style, color)
    };
    panel.series.push(vline(
        p.t_claim(),
        format!("t = {}: measured here", p.t_claim()),
        Style::Dashed,
        6,
    ));
    if run.gamma > 0.0 {
        if let Some(gt) = run.t_cross() {
            let label = format!("backscattered energy > pulse's (gamma t = {gt:.2})");
            panel
                .series
                .push(vline(gt / run.gamma, label, Style::Dotted, 2));
        }
    }
    panel.notes = panel_notes(run, p, bin)?;
    Ok(panel)
}

/// What the panel's numbers are, each measured on its run.
fn panel_notes(run: &Run, p: &Params, bin: usize) -> Result<Vec<String>, FigureError> {
    let mut notes = Vec::new();
    if let Some(w) = run.at_claim.0 {
        notes.push(format!(
            "t = {}: of {} contacts behind the pulse, {} open, {} compressed, {} touching (|d| <= {:e})",
            w.t,
            w.contacts,
            w.open,
            w.compressed,
            w.contacts - w.open - w.compressed,
            p.touching
        ));
        notes.push(format!(
            "{:.1} % of E(t) behind the pulse",
            100.0 * w.energy_share
        ));
    }
    if run.gamma > 0.0 {
        let c = run.compensated(p)?;
        let dir = if c > 1.0 { "above" } else { "below" };
        notes.push(format!(
            "E(t) e^({})/E0 = {c:.2} at gamma t = {}: {dir} the law's 1",
            rate_text(run.chain.n),
            p.gamma_t_claim
        ));
    }
    if bin > 1 {
        notes.push(format!("each row: the largest |d_k| of {bin} contacts"));
    }
    Ok(notes)
}

/// The exponent that compensates the theory's decay: "gamma t" (n = 2),
/// "10 gamma t/9" (n = 5/2).
fn rate_text(n: f64) -> &'static str {
    if n == 2.0 {
        "gamma t"
    } else {
        "10 gamma t/9"
    }
}

/// The table rows of a panel: one per cell.
fn tabulate(table: &mut LongTable, run: &Run, grid: &OverlapGrid) {
    let series = run.label();
    let cols = grid.times.len();
    for (col, &t) in grid.times.iter().enumerate() {
        for row in 0..grid.rows {
            let first = (row * grid.bin + 1) as f64;
            let last = ((row + 1) * grid.bin) as f64;
            let d = grid.values[row * cols + col];
            table.push(&series, &[run.chain.n, run.gamma, t, first, last, d]);
        }
    }
}

/// The wake share and the open and compressed fractions of a run as gated
/// residuals.
fn residuals(run: &Run, p: &Params) -> Vec<Residual> {
    let at = format!("t = {}, {}", p.t_claim(), run.label());
    let res = |name: &str, f: fn(&WakeState) -> f64, definition: &str| {
        let (v, v2) = run.values(f);
        Residual {
            name: format!("{name}, {at}"),
            value: v,
            value_dt2: v2.is_finite().then_some(v2),
            definition: definition.into(),
        }
    };
    vec![
        res(
            "share of E(t) behind the pulse",
            |w| w.energy_share,
            "kinetic energy of the granules behind the pulse plus the energy of their contacts, over the snapshot's energy",
        ),
        res(
            "open fraction of the contacts behind the pulse",
            WakeState::open_fraction,
            "contacts behind the pulse with overlap below -touching (the stage's parameter), over all contacts behind the pulse",
        ),
        res(
            "compressed fraction of the contacts behind the pulse",
            WakeState::compressed_fraction,
            "contacts behind the pulse with overlap above touching, over all contacts behind the pulse",
        ),
    ]
}

/// The snapshot-time part of a claim's tolerance.
fn spread_source(p: &Params) -> String {
    format!(
        "snapshot time: the largest change of the value over the snapshots within t = {} +- {} (the field is read at one instant)",
        p.t_claim(),
        p.claim_half_window
    )
}

/// The three claims of one chain: the wake's share of E(t) with friction
/// and the open fraction without and with it.
fn claims(j: &Judge, free: &Run, damped: &Run, p: &Params) -> Result<Vec<Claim>, FigureError> {
    let c = free.chain;
    let t = p.t_claim();
    let g = damped.gamma;
    let spread = |r: &Run, i: usize| {
        r.spread
            .map_or(f64::NAN, |(a, b)| if i == 0 { a } else { b })
    };
    let (free_share, _) = free.values(|w| w.energy_share);
    let band = (free_share - c.paper_wake).abs();
    let why = format!(
        "the split's offset on the frictionless run at the same t, which leaves {free_share:.4} of E behind the pulse: |{free_share:.4} - {}| = {band:.4}; the value {} is {}",
        c.paper_wake, c.paper_wake, c.paper_wake_why
    );
    let mut share = j
        .claim(
            &format!("{}.wake_energy_share", c.prefix),
            format!("share of E(t) behind the forward pulse (kinetic energy of the granules behind it and energy of their contacts, over the total) in the snapshot at t = {t} (gamma t = {}), gamma = {g}, {}; {SPLIT_DEFINITION}", p.gamma_t_claim, c.name),
        )
        .values(damped.values(|w| w.energy_share));
    share = share.part(spread_source(p), spread(damped, 0));
    if !band.is_finite() {
        share = share.part(
            "band: the frictionless run's share (not measured)",
            f64::NAN,
        );
    }
    let mut share = share.near(c.paper_wake, band, &why);
    append(&mut share, &wake_context(damped, p)?);
    Ok(vec![
        share,
        open_claim(j, free, p, spread(free, 1)),
        open_claim(j, damped, p, spread(damped, 1)),
    ])
}

/// The rule of a run's open-fraction claim, with its reason: the paper has
/// every granule ejected (cylinders, and spheres with friction) or only the
/// first two or three (spheres without friction); it gives no fraction of
/// open contacts, so the rule is a direction about one half.
fn open_rule(r: &Run) -> (bool, String) {
    if r.gamma == 0.0 && r.chain.few_ejected_frictionless {
        let few = r.at_claim.0.map_or(String::new(), |w| {
            format!(
                "; two or three open contacts would be {:.4} of the {} behind the pulse here, where {} are open",
                3.0 / w.contacts as f64,
                w.contacts,
                w.open
            )
        });
        let why = format!("the paper: without friction only the first two or three granules are scattered backwards and the rest come to rest once the pulse passes (above eq:vbhertz; every granule is ejected only with friction, below it); the paper gives no fraction, and the project reads this as few of the contacts behind the pulse open, fewer than half{few}");
        (false, why)
    } else {
        let cite = if r.chain.few_ejected_frictionless {
            "spheres with friction: below eq:vbhertz"
        } else if r.gamma == 0.0 {
            "cylinders: eq:vsubb"
        } else {
            "cylinders with friction: eq:vfsubb"
        };
        let why = format!("the paper says every granule is ejected ({cite}) and gives no fraction of open contacts; the project reads this as every contact behind the pulse open, and asks only that more than half be");
        (true, why)
    }
}

/// The fraction of the contacts behind the pulse that are open in run `r`,
/// with `spread` its snapshot-time sensitivity.
fn open_claim(j: &Judge, r: &Run, p: &Params, spread: f64) -> Claim {
    let c = r.chain;
    let what = if r.gamma == 0.0 {
        "frictionless"
    } else {
        "friction"
    };
    let measure = j
        .claim(
            &format!("{}.open_behind_{what}", c.prefix),
            format!("fraction of the contacts behind the forward pulse that are open (overlap below -{:e}), in the snapshot at t = {}, gamma = {}, {}; {SPLIT_DEFINITION}", p.touching, p.t_claim(), r.gamma, c.name),
        )
        .values(r.values(WakeState::open_fraction))
        .part(spread_source(p), spread);
    let (most, why) = open_rule(r);
    let mut claim = if most {
        measure.above(0.5, &why)
    } else {
        measure.below(0.5, &why)
    };
    if let Some(w) = r.at_claim.0 {
        append(&mut claim, &format!(
            "; of the {} contacts behind the pulse, {} are open, {} compressed (overlap above {:e}) and {} touching (|overlap| <= {:e})",
            w.contacts, w.open, w.compressed, p.touching, w.contacts - w.open - w.compressed, p.touching
        ));
    }
    claim
}

/// "; at t = T the chain behind ... ; E(t) e^{gamma t}/E0 = X; the
/// backscattered energy exceeds the pulse's from gamma t = Y (the paper:
/// about Z/gamma for every gamma it shows)", from the run.
fn wake_context(run: &Run, p: &Params) -> Result<String, FigureError> {
    let mut s = String::new();
    if let Some(w) = run.at_claim.0 {
        s.push_str(&format!(
            "; there {} of the {} contacts behind the pulse are compressed and {} open",
            w.compressed, w.contacts, w.open
        ));
    }
    let c = run.compensated(p)?;
    s.push_str(&format!(
        "; E(t) e^({})/E0 = {c:.3} at gamma t = {} on this run, {} the law",
        rate_text(run.chain.n),
        p.gamma_t_claim,
        if c > 1.0 {
            "above (slower decay)"
        } else {
            "below"
        }
    ));
    match run.t_cross() {
        Some(gt) => s.push_str(&format!(
            "; the backscattered energy exceeds the pulse's from gamma t = {gt:.2} (the paper: at t about {}/gamma for every gamma it shows)",
            run.chain.paper_t_cross
        )),
        None => s.push_str(&format!(
            "; the backscattered energy does not exceed the pulse's up to gamma t = {}",
            p.gamma_t_end
        )),
    }
    Ok(s)
}

/// "At t = T, the contacts behind the pulse that are open (...): P % for
/// n = 2, gamma = 0, ...", from the runs.
fn comparison_note(runs: &[&Run], p: &Params) -> String {
    let parts: Vec<String> = runs
        .iter()
        .map(|r| {
            let (v, _) = r.values(WakeState::open_fraction);
            format!("{:.1} % for {}", 100.0 * v, r.label())
        })
        .collect();
    format!(
        "At t = {}, the contacts behind the pulse that are open (overlap below -{:e}): {}.",
        p.t_claim(),
        p.touching,
        parts.join(", ")
    )
}

impl Stage for SpaceTime {
    stage_basics!("spacetime", PARAMS);

    fn runs(&self, mode: Mode) -> Vec<RunSpec> {
        let p = PARAMS.of(mode);
        let mut specs = Vec::new();
        for c in CHAINS {
            for g in [0.0, p.gamma] {
                for dt in [mode.dt(), mode.dt2()] {
                    specs.push(p.spec(c.n, g, dt, mode));
                }
            }
        }
        specs
    }

    fn build(&self, set: &RunSet, mode: Mode) -> Result<StageOutput, FigureError> {
        let p = PARAMS.of(mode);
        let j = Judge::new(self.id(), mode);
        let mut table = LongTable::new(&["n", "gamma", "t", "k_first", "k_last", "overlap"]);
        let (mut panels, mut res, mut claims_out, mut all_runs) =
            (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        let letters = [["a", "b"], ["c", "d"]];
        for (c, ls) in CHAINS.into_iter().zip(letters) {
            let free = Run::get(set, mode, c, 0.0)?;
            let damped = Run::get(set, mode, c, p.gamma)?;
            let contacts = contacts_shown(&free.pair.main);
            for (run, l) in [&free, &damped].into_iter().zip(ls) {
                panels.push(panel(l, run, contacts, &p, &mut table)?);
                res.extend(residuals(run, &p));
            }
            claims_out.extend(claims(&j, &free, &damped, &p)?);
            all_runs.extend([free, damped]);
        }
        let run_refs: Vec<&Run> = all_runs.iter().collect();
        let meta = FigureMeta {
            title: "Space-time picture of the wake: contact overlaps against time".into(),
            caption: "Not a figure of the paper. The overlap d_k = x_k - x_(k+1) of each contact k against time t: cylinders (n = 2, top) and spheres (n = 5/2, bottom), without friction (left) and with friction (right). Red: compressed contact; blue: open contact; white: |d_k| within the linear threshold of 0.".into(),
            equations: vec![
                Equation { label: "eq:energy".into(), text: "n = 2: the pulse energy E_p(t) = E_p e^{-gamma t} b^2(t)/lambda(t), with E_p = 0.947 E without friction; if E(t) decays as E_p(t) does (the project's reading), the wake holds 0.053 of E(t) at every time".into() },
                Equation { label: "eq:timedep".into(), text: "n = 5/2: A(t) = A0 e^{-2 gamma t/(n+2)}, c(t) = sqrt(2/n) A0^{(n-2)/2} e^{-(n-2) gamma t/(n+2)}, from which the solitary wave's energy decays as e^{-10 gamma t/9}; it holds 99.7 % of E without friction, so if E(t) decays alike (the project's reading) the wake holds 0.003 of E(t)".into() },
            ],
            residuals: res,
            notes: vec![
                format!("Colour: symmetric-log scale of d_k, white for |d_k| <= {:e} (the linear threshold), deepening log-linearly (one key label per decade) up to |d_k| = {} (saturated above); red compressed, blue open.", p.linthresh, p.vmax),
                format!("Snapshots every {} in t up to t = {} (gamma t = {} with gamma = {}); the second time step's runs take only the snapshots within t = {} +- {}, where the claims and residuals are measured.", p.snapshot_step, p.t_end(), p.gamma_t_end, p.gamma, p.t_claim(), p.claim_half_window),
                format!("Behind the pulse: {SPLIT_DEFINITION}."),
                comparison_note(&run_refs, &p),
            ],
            ..base_meta(self.id(), file!(), mode)
        };
        Ok(StageOutput::new(
            table.finish(),
            layout::two_by_two(panels).with_size(1400, 1150),
            meta,
            claims_out,
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_second_time_step_takes_only_the_claim_window() {
        let p = PARAMS.full;
        let all = p.snapshot_times(true);
        let window = p.snapshot_times(false);
        assert_eq!(all.len(), 110);
        assert_eq!(*all.last().unwrap(), p.t_end());
        assert!(window.iter().all(|t| all.contains(t)));
        assert!(window.contains(&p.t_claim()));
        assert_eq!(window.len(), 5);
    }
}
