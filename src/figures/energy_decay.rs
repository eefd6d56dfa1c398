//! The energy-decay figure shared by fig01 (cylinders, n = 2) and fig07
//! (spheres, n = 5/2): total energy against time on a log scale with the
//! theory E0 e^{-rate gamma t} (panel a), the pulse/backscatter split at the
//! collapse gamma against gamma t (panel b, not in the paper), and the five
//! energy claims `<prefix>.energy_early`, `.energy_late`, `.pulse_energy_late`,
//! `.t_abrupt_drop` and `.t_backscatter_exceeds_pulse` (docs/claims.md). What
//! differs between the two figures is stated in [`EnergyDecay`]. The
//! findings of the claims quote only what is measured here ([`Facts`]): the
//! energy budget at gamma t = 10, the decay rate of the backscattered energy
//! there and, from a snapshot at that time, the state of the chain behind
//! the pulse ([`energy::Wake`]).

use super::judge::{self, Judge};
use super::layout::{self, push};
use super::runs::{self, Pair};
use super::{FigureError, Mode, RunSet, StageOutput};
use crate::analysis::energy::{self, Wake, SPLIT_DEFINITION};
use crate::analysis::pulse;
use crate::ledger::{Claim, FigureMeta, Residual};
use crate::plot::{Panel, Series, Style};
use crate::sim::{RunSpec, Sample, Trace};
use crate::table::{LongTable, Table};

/// `energy_early` is the largest deviation from the law over gamma t <= this.
pub const GAMMA_T_EARLY: f64 = 5.0;
/// `energy_late` and `pulse_energy_late` are measured at this gamma t.
pub const GAMMA_T_LATE: f64 = 10.0;
/// The total energy "leaves the law" where it is off by this fraction.
pub const DEPARTURE: f64 = 0.1;
/// The decay rate of the backscattered energy is measured over gamma t =
/// [`GAMMA_T_LATE`] +- this.
pub const GAMMA_T_RATE_HALF: f64 = 1.0;

/// A decay law E0 e^{-rate gamma t}, with the words for it.
#[derive(Debug, Clone, Copy)]
pub struct Law {
    /// In units of gamma.
    pub rate: f64,
    /// The rate as text: "gamma", "(10/9) gamma".
    pub rate_text: &'static str,
    /// The exponent that compensates the decay, as text: "gamma t", "10 gamma t/9".
    pub exponent: &'static str,
    /// The theory curve's legend.
    pub label: &'static str,
}

impl Law {
    /// e^{-rate gamma t} as text.
    pub fn decay(&self) -> String {
        format!("e^{{-{} t}}", self.rate_text)
    }
}

/// How the paper states what the claims test.
#[derive(Debug, Clone, Copy)]
pub struct PaperEnergy {
    /// The collapse times, in units of 1/gamma.
    pub t_drop: f64,
    pub t_cross: f64,
    /// How the paper states the early decay, e.g. "'about 0'".
    pub early: &'static str,
    /// How long the paper says the exponential decay holds.
    pub late: &'static str,
    /// Where the pulse-energy law comes from.
    pub pulse: &'static str,
}

/// One energy-decay figure.
#[derive(Debug, Clone)]
pub struct EnergyDecay {
    pub stage: &'static str,
    /// Claim id prefix: "cyl", "sph".
    pub prefix: &'static str,
    /// The chain, for panel titles: "cylinders (n = 2)".
    pub chain: &'static str,
    /// The exponent n as text: "2", "5/2".
    pub n: &'static str,
    /// The run at (gamma, dt, mode).
    pub spec: fn(f64, f64, Mode) -> RunSpec,
    pub law: Law,
    /// The gammas of panel (a), as run.
    pub gammas: Vec<f64>,
    /// The gammas (as run) of `energy_early`, of `energy_late` and
    /// `pulse_energy_late`, and of the collapse times (panel b).
    pub gamma_early: f64,
    pub gamma_late: f64,
    pub gamma_collapse: f64,
    pub paper: PaperEnergy,
    /// About this many markers per curve in panel (a).
    pub markers: usize,
}

/// The energy budget of a run at one time.
#[derive(Debug, Clone, Copy)]
pub struct Budget {
    pub total: f64,
    pub potential: f64,
    pub kinetic: f64,
    pub pulse: f64,
    pub back: f64,
}

/// What the stage's findings may quote, measured on the primary runs.
#[derive(Debug, Clone, Copy)]
pub struct Facts {
    /// At gamma t = [`GAMMA_T_LATE`], gamma = `gamma_late`.
    pub late: Budget,
    /// The pulse energy there, compensated by the law (`pulse_energy_late`).
    pub pulse_late: f64,
    /// The decay rate of the backscattered energy over gamma t =
    /// GAMMA_T_LATE +- GAMMA_T_RATE_HALF, in units of gamma.
    pub back_rate: Option<f64>,
    /// The chain behind the pulse in the snapshot at gamma t = GAMMA_T_LATE
    /// (its time, and the wake).
    pub wake: Option<(f64, Wake)>,
    /// Where the total energy at `gamma_collapse` first leaves the law by
    /// [`DEPARTURE`]: (gamma t, above the law).
    pub departure: Option<(f64, bool)>,
    /// The collapse times at `gamma_collapse` (NaN where not seen).
    pub t_drop: f64,
    pub t_cross: f64,
}

/// The five energy claims.
pub struct EnergyClaims {
    pub early: Claim,
    pub late: Claim,
    pub pulse_late: Claim,
    pub drop: Claim,
    pub cross: Claim,
}

impl EnergyClaims {
    pub fn into_vec(self) -> Vec<Claim> {
        vec![
            self.early,
            self.late,
            self.pulse_late,
            self.drop,
            self.cross,
        ]
    }
}

/// What the shared part of an energy figure produces.
pub struct EnergyFigure {
    pub table: Table,
    pub panel_a: Panel,
    pub panel_b: Panel,
    pub residuals: Vec<Residual>,
    pub claims: EnergyClaims,
    pub facts: Facts,
    /// The figure's notes: the split and the runs.
    pub notes: Vec<String>,
}

impl EnergyFigure {
    /// The stage's output: `meta` (the stage's title, caption and
    /// equations on its `base_meta`) gets the residuals and notes, and the
    /// two panels sit side by side.
    pub fn into_output(self, meta: FigureMeta) -> StageOutput {
        let meta = FigureMeta {
            residuals: self.residuals,
            notes: self.notes,
            ..meta
        };
        let figure = layout::side_by_side(self.panel_a, self.panel_b);
        StageOutput::new(self.table, figure, meta, self.claims.into_vec())
    }
}

/// Appends `text` to the finding of `claim`, if it has one.
pub fn append(claim: &mut Claim, text: &str) {
    if let Some(f) = claim.finding.as_mut() {
        f.push_str(text);
    }
}

impl EnergyDecay {
    /// Every gamma this figure needs runs for: panel (a)'s, then the claims'.
    pub fn all_gammas(&self) -> Vec<f64> {
        let mut g = self.gammas.clone();
        for extra in [self.gamma_early, self.gamma_late, self.gamma_collapse] {
            if !g.contains(&extra) {
                g.push(extra);
            }
        }
        g
    }

    pub fn runs(&self, mode: Mode) -> Vec<RunSpec> {
        let spec = self.spec;
        let mut specs: Vec<RunSpec> = self
            .all_gammas()
            .into_iter()
            .flat_map(|g| runs::both(mode, |dt| spec(g, dt, mode)))
            .collect();
        specs.extend(self.late_runs(mode));
        specs
    }

    /// The runs of [`EnergyDecay::late_spec`], at both time steps.
    pub fn late_runs(&self, mode: Mode) -> [RunSpec; 2] {
        runs::both(mode, |dt| self.late_spec(dt, mode))
    }

    /// The run of `gamma_late` with a snapshot at gamma t = [`GAMMA_T_LATE`]
    /// (the wake). Where the shared run has none there, this is a run of its
    /// own; taking a snapshot does not change a run, so its samples, and the
    /// claims on them, are those of the shared run.
    fn late_spec(&self, dt: f64, mode: Mode) -> RunSpec {
        let mut s = (self.spec)(self.gamma_late, dt, mode);
        let t = GAMMA_T_LATE / self.gamma_late;
        if t <= s.t_end && !s.snapshot_times.contains(&t) {
            s.snapshot_times.push(t);
            s.snapshot_times.sort_by(f64::total_cmp);
        }
        s
    }

    fn pair(&self, set: &RunSet, mode: Mode, gamma: f64) -> Result<Pair, FigureError> {
        let spec = self.spec;
        Pair::get(set, self.stage, mode, |dt| spec(gamma, dt, mode))
    }

    /// E0 e^{-rate gamma t}.
    fn theory(&self, t: f64, gamma: f64) -> f64 {
        runs::E0 * (-self.law.rate * gamma * t).exp()
    }

    /// Table, panels, residuals, claims and facts from the finished runs.
    pub fn build(&self, set: &RunSet, mode: Mode) -> Result<EnergyFigure, FigureError> {
        let j = Judge::new(self.stage, mode);
        let (table, panel_a, residuals) = self.curves(set, mode)?;
        let collapse = self.pair(set, mode, self.gamma_collapse)?;
        let late = Pair::get(set, self.stage, mode, |dt| self.late_spec(dt, mode))?;
        let mut claims = EnergyClaims {
            early: self.early_claim(&j, &self.pair(set, mode, self.gamma_early)?),
            late: self.late_claim(&j, &late, |s| s.energy, false),
            pulse_late: self.late_claim(&j, &late, |s| s.pulse_energy, true),
            drop: self.drop_claim(&j, &collapse),
            cross: self.cross_claim(&j, &collapse),
        };
        let facts = self.facts(&late.main, &collapse.main);
        self.findings(&mut claims, &facts);
        let notes = vec![
            format!("Energy split: {SPLIT_DEFINITION}."),
            format!("Panel (b) stops the pulse and backscattered curves where {}.", pulse::LOSS_DEFINITION),
            runs::DURATIONS.of(mode).note(&self.all_gammas()),
            format!(
                "Claims: {p}.energy_early at gamma = {}, {p}.energy_late and {p}.pulse_energy_late at gamma = {}, the collapse times (panel b) at gamma = {}.",
                self.gamma_early,
                self.gamma_late,
                self.gamma_collapse,
                p = self.prefix
            ),
        ];
        Ok(EnergyFigure {
            table,
            panel_a,
            panel_b: self.split_panel(&collapse.main, &facts),
            residuals,
            claims,
            facts,
            notes,
        })
    }

    /// The table, panel (a) and the early-deviation residual of every gamma.
    fn curves(
        &self,
        set: &RunSet,
        mode: Mode,
    ) -> Result<(Table, Panel, Vec<Residual>), FigureError> {
        let mut table = LongTable::new(&[
            "gamma",
            "dt",
            "t",
            "energy",
            "pulse_energy",
            "back_energy",
            "theory",
        ]);
        let mut panel =
            Panel::new(format!("(a) total energy, {}", self.chain), "t", "E(t)").with_log_y();
        let mut residuals = Vec::new();
        for (i, &g) in self.gammas.iter().enumerate() {
            let pair = self.pair(set, mode, g)?;
            for (d, tr) in pair.both() {
                for s in &tr.samples {
                    let row = [
                        g,
                        d,
                        s.t,
                        s.energy,
                        s.pulse_energy,
                        s.back_energy,
                        self.theory(s.t, g),
                    ];
                    table.push(&format!("gamma={g}"), &row);
                }
            }
            let samples = &pair.main.samples;
            let points = layout::thinned(samples, self.markers)
                .map(|s| (s.t, s.energy))
                .collect();
            let style = Style::Points(layout::marker(i));
            push(
                &mut panel,
                Series::new(format!("gamma = {g}"), points, style, i),
            );
            let line = samples.iter().map(|s| (s.t, self.theory(s.t, g))).collect();
            let label = layout::first_only(i, self.law.label);
            push(&mut panel, Series::new(label, line, Style::Line, i));
            let (value, value_dt2) = pair.map(|t| self.deviation(t, g));
            residuals.push(Residual {
                name: format!(
                    "max |E e^({})/E0 - 1|, gamma t <= {GAMMA_T_EARLY}, gamma = {g}",
                    self.law.exponent
                ),
                value,
                value_dt2: Some(value_dt2),
                definition:
                    "largest relative deviation from the exponential law over the early times"
                        .into(),
            });
        }
        Ok((table.finish(), panel, residuals))
    }

    /// Largest |E e^{rate gamma t}/E0 - 1| over gamma t <= GAMMA_T_EARLY.
    fn deviation(&self, t: &Trace, gamma: f64) -> f64 {
        energy::max_deviation(&t.samples, gamma, self.law.rate, runs::E0, GAMMA_T_EARLY)
    }

    fn early_claim(&self, j: &Judge, pair: &Pair) -> Claim {
        let g = self.gamma_early;
        let def = format!(
            "max over gamma t <= {GAMMA_T_EARLY} of |E(t) e^{{{}}}/E0 - 1| at gamma = {g}, n = {}, from the energy samples",
            self.law.exponent, self.n
        );
        let why = format!("the paper says {}, read off a log-scale plot on which 5 % is about the smallest visible deviation", self.paper.early);
        j.claim(&format!("{}.energy_early", self.prefix), def)
            .values(pair.map(|t| self.deviation(t, g)))
            .near(0.0, 0.05, &why)
    }

    /// `f` at gamma t = GAMMA_T_LATE compensated by the law (NaN past the run).
    fn compensated_late(&self, t: &Trace, f: fn(&Sample) -> f64) -> f64 {
        let g = self.gamma_late;
        let tt = GAMMA_T_LATE / g;
        energy::at_time(&t.samples, tt, f)
            .map_or(f64::NAN, |e| e * (self.law.rate * g * tt).exp() / runs::E0)
    }

    /// `energy_late` (the total energy) or `pulse_energy_late` (the pulse).
    fn late_claim(&self, j: &Judge, pair: &Pair, f: fn(&Sample) -> f64, pulse: bool) -> Claim {
        let (g, n, exp) = (self.gamma_late, self.n, self.law.exponent);
        let (id, def, why) = if pulse {
            (
                "pulse_energy_late",
                format!("forward-pulse energy times e^{{{exp}}}/E0 at gamma t = {GAMMA_T_LATE}, gamma = {g}, n = {n}, interpolated between energy samples; {SPLIT_DEFINITION}"),
                format!("{}; 10 % as for {}.energy_late", self.paper.pulse, self.prefix),
            )
        } else {
            (
                "energy_late",
                format!("E(t) e^{{{exp}}}/E0 at gamma t = {GAMMA_T_LATE}, gamma = {g}, n = {n}, interpolated between energy samples"),
                format!("the paper says the decay is exponential {}, read off a log-scale plot: 10 %", self.paper.late),
            )
        };
        j.claim(&format!("{}.{id}", self.prefix), def)
            .values(pair.map(|t| self.compensated_late(t, f)))
            .near(1.0, 0.1, &why)
    }

    /// How far the collapse times are looked for on the primary run, in
    /// words: "gamma t = 20 (the end of the run)" or "gamma t = 18.18
    /// (where the split loses the pulse)".
    fn end_gt(&self, pair: &Pair) -> String {
        scan_end(&pair.main, self.gamma_collapse)
    }

    /// gamma t of the abrupt drop of the pulse energy at `gamma_collapse`,
    /// looked for while the split identifies the pulse.
    fn t_drop(&self, t: &Trace) -> f64 {
        let samples = pulse::identified(&t.samples);
        energy::t_abrupt_drop(samples, self.gamma_collapse, self.law.rate).unwrap_or(f64::NAN)
    }

    /// gamma t at which the backscattered energy overtakes the pulse's,
    /// looked for while the split identifies the pulse.
    fn t_cross(&self, t: &Trace) -> f64 {
        let samples = pulse::identified(&t.samples);
        energy::t_backscatter_exceeds_pulse(samples, self.gamma_collapse).unwrap_or(f64::NAN)
    }

    fn drop_claim(&self, j: &Judge, pair: &Pair) -> Claim {
        let g = self.gamma_collapse;
        let def = format!(
            "gamma t at which the pulse energy's decay rate, averaged over a window of width 1/gamma, first exceeds twice the theory rate {}; gamma = {g}, n = {}; {SPLIT_DEFINITION}",
            self.law.rate_text, self.n
        );
        let unseen = format!(
            "no faster-than-exponential drop of the pulse energy up to {} at either time step",
            self.end_gt(pair)
        );
        let paper = self.paper.t_drop;
        let why = format!("the paper gives '~{paper}' without defining 'abrupt'; 5 % allows for the choice of definition");
        j.claim(&format!("{}.t_abrupt_drop", self.prefix), def)
            .values(pair.map(|t| self.t_drop(t)))
            .absent_if_unseen(unseen)
            .near(paper, 0.05 * paper, &why)
    }

    fn cross_claim(&self, j: &Judge, pair: &Pair) -> Claim {
        let g = self.gamma_collapse;
        let def = format!(
            "first gamma t at which the backscattered energy exceeds the pulse energy; gamma = {g}, n = {}; {SPLIT_DEFINITION}",
            self.n
        );
        let unseen = format!(
            "the backscattered energy never exceeds the pulse energy up to {} at either time step",
            self.end_gt(pair)
        );
        let paper = self.paper.t_cross;
        let why = format!("the paper gives '~{paper}' without defining the split; 5 % allows for the choice of split");
        j.claim(&format!("{}.t_backscatter_exceeds_pulse", self.prefix), def)
            .values(pair.map(|t| self.t_cross(t)))
            .absent_if_unseen(unseen)
            .near(paper, 0.05 * paper, &why)
    }

    fn facts(&self, late: &Trace, collapse: &Trace) -> Facts {
        let g = self.gamma_late;
        let tt = GAMMA_T_LATE / g;
        let at = |f: fn(&Sample) -> f64| energy::at_time(&late.samples, tt, f).unwrap_or(f64::NAN);
        let gc = self.gamma_collapse;
        let departure = energy::compensated(&collapse.samples, gc, self.law.rate, runs::E0)
            .into_iter()
            .find(|(_, c)| (c - 1.0).abs() > DEPARTURE)
            .map(|(t, c)| (t * gc, c > 1.0));
        let span = GAMMA_T_RATE_HALF / g;
        let back_rate =
            energy::decay_rate(&late.samples, (tt - span, tt + span), |s| s.back_energy);
        let wake = late
            .snapshots
            .iter()
            .find(|s| (s.t - tt).abs() <= 0.5 * late.spec.dt)
            .and_then(|s| Some((s.t, energy::wake(s, late.spec.n)?)));
        Facts {
            late: Budget {
                total: at(|s| s.energy),
                potential: at(|s| s.potential),
                kinetic: at(|s| s.kinetic),
                pulse: at(|s| s.pulse_energy),
                back: at(|s| s.back_energy),
            },
            pulse_late: self.compensated_late(late, |s| s.pulse_energy),
            back_rate: back_rate.map(|r| r / g),
            wake,
            departure,
            t_drop: self.t_drop(collapse),
            t_cross: self.t_cross(collapse),
        }
    }

    /// Appends to the findings what the budget at gamma t = GAMMA_T_LATE
    /// shows, each number and direction from `facts`.
    fn findings(&self, c: &mut EnergyClaims, facts: &Facts) {
        let budget = self.budget_text(facts);
        append(&mut c.late, &budget);
        let verdict = judge::verdict_word(c.pulse_late.verdict);
        append(&mut c.cross, &format!(
            "; at gamma t = {GAMMA_T_LATE}, gamma = {}, the pulse energy is {:.3} of the law ({}.pulse_energy_late: {verdict}){}",
            self.gamma_late, facts.pulse_late, self.prefix, self.back_rate_text(facts)
        ));
        let departs = self.departure_text(facts);
        if !departs.is_empty() {
            append(&mut c.drop, &format!("{departs} ({}.energy_late gives the budget at gamma t = {GAMMA_T_LATE}, gamma = {})", self.prefix, self.gamma_late));
        }
    }

    /// The budget, the wake and the backscattered energy's decay at gamma t
    /// = GAMMA_T_LATE, in words.
    fn budget_text(&self, facts: &Facts) -> String {
        let b = facts.late;
        let pct = |x: f64| 100.0 * x / b.total;
        let mut out = format!(
            "; at gamma t = {GAMMA_T_LATE}, gamma = {}, the pulse holds {:.1} % of E(t) and the chain behind it {:.1} %; {:.1} % of E(t) is contact energy",
            self.gamma_late,
            pct(b.pulse),
            pct(b.back),
            pct(b.potential)
        );
        if let Some((t, w)) = facts.wake {
            let share = |x: f64| 100.0 * x / w.total;
            out.push_str(&format!(
                "; in the snapshot at t = {t}, {} of the {} contacts behind the pulse are closed (positive overlap) and hold {:.1} % of the chain's energy, while the {} granules there carry {:.1} % as kinetic energy",
                w.closed,
                w.contacts,
                share(w.contact_energy),
                w.granules,
                share(w.kinetic)
            ));
        }
        out.push_str(&self.back_rate_text(facts));
        out
    }

    /// "; the backscattered energy decays at 0.123 gamma over gamma t = 9..11,
    /// slower than the law's gamma", or empty where not measured.
    fn back_rate_text(&self, facts: &Facts) -> String {
        facts.back_rate.map_or_else(String::new, |r| {
            let dir = if r < self.law.rate { "slower" } else { "faster" };
            format!(
                "; the backscattered energy decays at {r:.3} gamma over gamma t = {}..{}, {dir} than the law's {}",
                GAMMA_T_LATE - GAMMA_T_RATE_HALF,
                GAMMA_T_LATE + GAMMA_T_RATE_HALF,
                self.law.rate_text
            )
        })
    }

    /// "; the total energy leaves the law by 10 % at gamma t = ..., above
    /// it (slower decay)" or "below", from `facts`; empty if it never does.
    pub fn departure_text(&self, facts: &Facts) -> String {
        facts.departure.map_or_else(String::new, |(gt, above)| {
            format!(
                "; the total energy leaves {} by {:.0} % at gamma t = {gt:.2}, {} the law",
                self.law.decay(),
                100.0 * DEPARTURE,
                if above {
                    "above (slower decay), not below"
                } else {
                    "below"
                }
            )
        })
    }

    /// Panel (b): total, pulse and backscattered energy at the collapse gamma
    /// against gamma t, with the law and the two collapse times. The pulse
    /// and backscattered curves stop where the split loses the pulse
    /// ([`pulse::pulse_loss`]), marked by a vertical line.
    fn split_panel(&self, tr: &Trace, facts: &Facts) -> Panel {
        let g = self.gamma_collapse;
        let pts = |samples: &[Sample], f: &dyn Fn(&Sample) -> f64| -> Vec<(f64, f64)> {
            layout::thinned_to_end(samples, 400)
                .filter(|s| f(s) > 0.0)
                .map(|s| (g * s.t, f(s)))
                .collect()
        };
        let (all, kept) = (&tr.samples[..], pulse::identified(&tr.samples));
        let title = format!("(b) pulse and backscattered energy, gamma = {g}");
        let mut panel = Panel::new(title, "gamma t", "energy").with_log_y();
        let series = [
            ("total E(t)", pts(all, &|s| s.energy), Style::Line),
            (
                "forward pulse",
                pts(kept, &|s| s.pulse_energy),
                Style::Dashed,
            ),
            (
                "backscattered",
                pts(kept, &|s| s.back_energy),
                Style::Dotted,
            ),
            (
                self.law.label,
                pts(all, &|s| self.theory(s.t, g)),
                Style::Thin,
            ),
        ];
        for (color, (label, points, style)) in series.into_iter().enumerate() {
            push(&mut panel, Series::new(label, points, style, color));
        }
        // The end of the run in gamma t, to a thousandth (as printed).
        let end_gt = (g * tr.spec.t_end * 1e3).round() / 1e3;
        let end = scan_end(tr, g);
        let loss = pulse::pulse_loss(all);
        if let Some(l) = loss {
            layout::push_vline(
                &mut panel,
                g * l.t,
                "pulse lost by the split",
                Style::DashDot,
                6,
            );
        }
        panel.notes = vec![
            event_note("abrupt drop", facts.t_drop, self.paper.t_drop, &end),
            event_note(
                "backscatter > pulse",
                facts.t_cross,
                self.paper.t_cross,
                &end,
            ),
            loss_note(loss.map(|l| (g * l.t, l)), end_gt),
        ];
        panel
    }
}

/// "abrupt drop at gamma t = 9.68 (paper 8.3)", or "... not seen by gamma t
/// = 20 (the end of the run) (paper 8.3)" when the event never happened
/// (`gt` not finite) up to `end` ([`scan_end`]).
fn event_note(what: &str, gt: f64, paper: f64, end: &str) -> String {
    if gt.is_finite() {
        format!("{what} at gamma t = {gt:.2} (paper {paper})")
    } else {
        format!("{what} not seen by {end} (paper {paper})")
    }
}

/// Up to where the collapse times are looked for on `tr` at friction
/// `gamma`: the end of the run, or the sample where the split loses the
/// pulse (`pulse::pulse_loss`); gamma t to a thousandth, as printed.
fn scan_end(tr: &Trace, gamma: f64) -> String {
    let r = |gt: f64| (gt * 1e3).round() / 1e3;
    match pulse::pulse_loss(&tr.samples) {
        Some(l) => format!(
            "gamma t = {} (where the split loses the pulse)",
            r(gamma * l.t)
        ),
        None => format!(
            "gamma t = {} (the end of the run)",
            r(gamma * tr.spec.t_end)
        ),
    }
}

/// Where the split lost the pulse, at gamma t (the curves stop there), or
/// that it followed it to `end`.
fn loss_note(loss: Option<(f64, pulse::PulseLoss)>, end: f64) -> String {
    match loss {
        Some((gt, l)) => format!(
            "pulse lost by the split at gamma t = {gt:.2}: k_max falls back from {} to {}",
            l.k_before, l.k_after
        ),
        None => format!("the split follows the pulse to gamma t = {end} (end of the run)"),
    }
}
