//! Fig. 9a-d of the paper (`fig:nestscaling`): the scaled velocity pulse
//! against scaled position for spheres (n = 5/2) at gamma = 0, 0.010, 0.016,
//! 0.020 (`sph_common::GAMMAS_PROFILE`), following `eq:with` and
//! `eq:xiprime`: x_k'/(c(t) A(t)) against alpha xi(k, t), xi = k - int_0^t c
//! (`eq:xinest`), with c(t), A(t) of `eq:timedep` and the computed c0, A0;
//! drawn with sin^{2/(n-2)}(alpha xi) over one period (`eq:soliton`). Several
//! times per panel: the snapshots of `runs::SPHERE_SNAPSHOTS` (gamma t = 1, 2,
//! 4, 6, 8 with friction; fractions of the end time and the end without,
//! the end as `runs::DURATIONS` says). Each panel reports the rms residual
//! against the sine power, with xi as the paper defines it and, separately,
//! with each profile moved onto its own crest (shape alone).
//!
//! The frictionless run also carries the solitary-wave claims (docs/claims.md),
//! measured on dense snapshots over its last `SPHERE_SNAPSHOTS.window` time
//! units (about two periods of the discrete wave): `sph.max_overlap`,
//! `sph.wave_energy_fraction`, `sph.kinetic_potential_ratio`,
//! `sph.backscattered_granules`.

use std::f64::consts::PI;

use serde::Serialize;

use super::layout::push;
use super::runs::{self, Durations, Pair, SPHERE_SNAPSHOTS};
use super::sph_common as sc;
use super::{
    base_meta, layout, stage_basics, FigureError, Judge, Mode, PerMode, RunSet, Stage, StageOutput,
};
use super::{energy_decay, fig08_kmax};
use crate::analysis::energy::SPLIT_DEFINITION;
use crate::analysis::sphere;
use crate::ledger::{Claim, Equation, FigureMeta, Residual};
use crate::plot::{Panel, Series, Style};
use crate::sim::{RunSpec, Snapshot, Trace};
use crate::table::LongTable;
use crate::theory::{self, NesterenkoConstants};

/// The parameters of fig09.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Params {
    /// The paper's gammas, one panel each.
    pub gammas: [f64; 4],
    /// Multiplies every paper gamma before it is run (`sph_common::GAMMA_SCALE`).
    pub gamma_scale: f64,
    /// Scaled positions drawn: alpha xi in this range.
    pub xi_range: (f64, f64),
    /// The wave region for the solitary-wave energies: granules within this
    /// many of the crest (four pulse widths in all).
    pub wave_half: usize,
    /// `sph.backscattered_granules` counts granules moving back faster than this.
    pub back_threshold: f64,
    pub runs: Durations,
}

const fn params(gamma_scale: f64, runs: Durations) -> Params {
    Params {
        gammas: sc::GAMMAS_PROFILE,
        gamma_scale,
        xi_range: (-2.0, PI + 2.0),
        wave_half: 10,
        back_threshold: 0.01,
        runs,
    }
}

pub const PARAMS: PerMode<Params> = PerMode {
    full: params(sc::GAMMA_SCALE.full, runs::DURATIONS.full),
    quick: params(sc::GAMMA_SCALE.quick, runs::DURATIONS.quick),
    tiny: params(sc::GAMMA_SCALE.tiny, runs::DURATIONS.tiny),
};

pub struct Fig09;

/// The paper's amplitude of the solitary wave (`eq:numbers`).
pub const PAPER_A0: f64 = 0.765;

/// Start of the dense end window of a frictionless run (infinite with friction).
fn window_start(t: &Trace) -> f64 {
    if t.spec.gamma == 0.0 {
        t.spec.t_end - SPHERE_SNAPSHOTS.window - 1e-9
    } else {
        f64::INFINITY
    }
}

/// Snapshots used for the profiles: all but the dense end window, plus its last one.
fn profile_snaps(t: &Trace) -> Vec<&Snapshot> {
    let w0 = window_start(t);
    let mut v: Vec<&Snapshot> = t.snapshots.iter().filter(|s| s.t < w0).collect();
    if t.spec.gamma == 0.0 {
        if let Some(last) = t.snapshots.last() {
            v.push(last);
        }
    }
    v
}

fn window_snaps(t: &Trace) -> Vec<&Snapshot> {
    let w0 = t.spec.t_end - SPHERE_SNAPSHOTS.window - 1e-9;
    t.snapshots.iter().filter(|s| s.t >= w0).collect()
}

/// The frictionless wave numbers on one run.
#[derive(Debug, Clone, Copy)]
struct Wave {
    overlap: f64,
    /// Period mean of K over period mean of U.
    ku: f64,
    fraction: f64,
    back: f64,
    /// Mean half-maximum width of the overlap profile over the window, in granules.
    width: f64,
    /// The k_max speed (`fig08_kmax::speed`).
    speed: f64,
}

fn wave_numbers(t: &Trace, p: &Params) -> Wave {
    let w = window_snaps(t);
    let n = t.spec.n;
    let skip = w.first().map_or(0, |s| {
        sphere::crest_index(s).saturating_sub(2 * p.wave_half)
    });
    let overlap = sphere::max_overlap(w.iter().copied(), skip).unwrap_or(f64::NAN);
    let ts: Vec<f64> = w.iter().map(|s| s.t).collect();
    let (ks, us): (Vec<f64>, Vec<f64>) = w
        .iter()
        .map(|s| sphere::wave_energies(s, n, p.wave_half))
        .unzip();
    let speed = fig08_kmax::speed(t).map_or(f64::NAN, |f| f.slope);
    let period = 1.0 / speed;
    let ku = match (
        sphere::period_mean(&ts, &ks, period),
        sphere::period_mean(&ts, &us, period),
    ) {
        (Some(k), Some(u)) if u > 0.0 => k / u,
        _ => f64::NAN,
    };
    let fraction = t
        .samples
        .last()
        .map_or(f64::NAN, |s| s.pulse_energy / t.spec.initial_energy());
    let back = t.snapshots.last().map_or(f64::NAN, |s| {
        sphere::backward_count(s, p.back_threshold) as f64
    });
    let widths: Vec<f64> = w
        .iter()
        .filter_map(|s| sphere::overlap_width(s, skip))
        .collect();
    Wave {
        overlap,
        ku,
        fraction,
        back,
        width: widths.iter().sum::<f64>() / widths.len() as f64,
        speed,
    }
}

/// One panel: the scaled profiles of every snapshot, each aligned on its own
/// crest, with the sine power; and the two residuals (aligned, and with xi of
/// eq:xiprime as the paper defines it).
fn profile_panel(
    letter: &str,
    g: f64,
    pair: &Pair,
    p: &Params,
    nc: &NesterenkoConstants,
    table: &mut LongTable,
) -> Result<(Panel, [Residual; 2]), FigureError> {
    let (lo, hi) = p.xi_range;
    let mut panel = Panel::new(
        format!("({letter}) gamma = {g:.3}"),
        "alpha xi, xi = k - k_crest + pi/(2 alpha)",
        "x_k' / (c(t) A(t))",
    )
    .with_x_range(lo, hi)
    .with_y_range(-0.15, 2.0);
    let mut res = [f64::NAN; 4];
    for (j, (d, t)) in pair.both().into_iter().enumerate() {
        let mut all = Vec::new();
        let mut all_al = Vec::new();
        for (si, s) in profile_snaps(t).into_iter().enumerate() {
            let pts = sphere::scaled_profile(s, nc, g, p.xi_range, false);
            let aligned = sphere::scaled_profile(s, nc, g, p.xi_range, true);
            if j == 0 {
                tabulate(table, g, d, s, &pts, nc)?;
                let label = if g > 0.0 {
                    format!("gamma t = {:.0}", g * s.t)
                } else {
                    format!("t = {:.0}", s.t)
                };
                let style = Style::LinePoints(layout::marker(si));
                push(&mut panel, Series::new(label, aligned.clone(), style, si));
            }
            all.extend(pts);
            all_al.extend(aligned);
        }
        res[j] = sphere::profile_residual(&all, nc);
        res[2 + j] = sphere::profile_residual(&all_al, nc);
    }
    let curve = layout::grid(lo, hi, 300)
        .map(|x| (x, nc.shape(x / nc.alpha)))
        .collect();
    push(
        &mut panel,
        Series::new("sin^4(alpha xi), one period", curve, Style::Thick, 6),
    );
    panel.notes = residual_notes(&res, pair, g, nc);
    let residuals = [
        Residual {
            name: format!("rms of x'/(cA) - sin^4(alpha xi), gamma = {g}"),
            value: res[0],
            value_dt2: Some(res[1]),
            definition: format!("root-mean-square difference over every point with alpha xi in [{lo:.2}, {hi:.2}] (all times of the panel), xi = k - int_0^t c as eq:xiprime with c(t) of eq:timedep and the computed c0 (the paper's xi; not the drawn one)"),
        },
        Residual {
            name: format!("same, each profile aligned on its own crest, gamma = {g}"),
            value: res[2],
            value_dt2: Some(res[3]),
            definition: "as above with xi = k - k_crest + pi/(2 alpha), k_crest the parabolic vertex of the velocity maximum, as drawn: the shape and amplitude alone, without the speed".into(),
        },
    ];
    Ok((panel, residuals))
}

/// The panel's notes: the drawn (aligned) residual, and beside it the
/// residual with the paper's xi and how far the profiles' crests lie from
/// where eq:xiprime puts them (least and most, over the panel's times).
fn residual_notes(res: &[f64; 4], pair: &Pair, g: f64, nc: &NesterenkoConstants) -> Vec<String> {
    let offsets: Vec<f64> = profile_snaps(&pair.main)
        .into_iter()
        .filter_map(|s| sphere::crest_offset(s, nc, g))
        .collect();
    let mut notes = vec![
        format!("rms residual: {:.3} aligned,", res[2]),
        format!("{:.3} with xi of eq:xiprime", res[0]),
    ];
    if let (Some(lo), Some(hi)) = (
        offsets.iter().copied().reduce(f64::min),
        offsets.iter().copied().reduce(f64::max),
    ) {
        notes.push(format!("(crests off it by {lo:+.2} to {hi:+.2})"));
    }
    notes
}

/// How the crest offset from eq:xiprime changes with t in each panel, from
/// the offsets of its profiles in time order: the first and last, and
/// whether it grows at every step, shrinks at every step, or neither.
fn offsets_note(pairs: &[(f64, Pair)], nc: &NesterenkoConstants) -> String {
    let parts: Vec<String> = pairs
        .iter()
        .filter_map(|(g, pair)| {
            let offs: Vec<(f64, f64)> = profile_snaps(&pair.main)
                .into_iter()
                .filter_map(|s| Some((s.t, sphere::crest_offset(s, nc, *g)?)))
                .collect();
            let (first, last) = (offs.first()?, offs.last()?);
            let steps: Vec<f64> = offs.windows(2).map(|w| w[1].1 - w[0].1).collect();
            let trend = if steps.iter().all(|d| *d > 0.0) {
                "grows at every step"
            } else if steps.iter().all(|d| *d < 0.0) {
                "shrinks at every step"
            } else {
                "neither grows nor shrinks at every step"
            };
            Some(format!(
                "gamma = {g}: {:+.2} at t = {} to {:+.2} at t = {} ({trend})",
                first.1, first.0, last.1, last.0
            ))
        })
        .collect();
    format!(
        "Crest offset from eq:xiprime, in alpha xi, over each panel's times: {}.",
        parts.join("; ")
    )
}

/// The table rows of one snapshot's scaled profile.
fn tabulate(
    table: &mut LongTable,
    g: f64,
    d: f64,
    s: &Snapshot,
    pts: &[(f64, f64)],
    nc: &NesterenkoConstants,
) -> Result<(), FigureError> {
    let origin = nc.distance(s.t, g)?;
    for &(x, y) in pts {
        let k = x / nc.alpha + origin;
        let xa = x - nc.alpha * (origin - (sphere::crest_position(s) - 0.5 * nc.width));
        table.push(
            &format!("gamma={g} t={}", s.t),
            &[g, d, s.t, k.round(), x, y, xa],
        );
    }
    Ok(())
}

/// The four solitary-wave claims on the frictionless run.
fn wave_claims(j: &Judge, pair: &Pair, p: &Params, nc: &NesterenkoConstants) -> Vec<Claim> {
    let (w1, w2) = pair.map(|t| wave_numbers(t, p));
    let both = |f: fn(&Wave) -> f64| (f(&w1), f(&w2));
    let end = pair.main.spec.t_end;
    let (step, from) = (SPHERE_SNAPSHOTS.window_step, end - SPHERE_SNAPSHOTS.window);
    let mut c_overlap = j
        .claim("sph.max_overlap", format!("largest overlap x_k - x_(k+1) of any contact within {} granules behind the crest or ahead of it, over snapshots every {step} in {from:.1} <= t <= {end} (about two periods of the wave), gamma = 0, n = 5/2", 2 * p.wave_half))
        .values(both(|w| w.overlap))
        .near(PAPER_A0, 0.0005, "the paper prints A0 = 0.765 to three digits: half a unit of the last digit");
    let mut c_frac = j
        .claim("sph.wave_energy_fraction", format!("forward-pulse energy over E0 at t = {end}, gamma = 0, n = 5/2; {SPLIT_DEFINITION}"))
        .values(both(|w| w.fraction))
        .near(0.997, 0.0005, "Hinch & Saint-Jean's 99.7 % as quoted by the paper, three digits: half a unit of the last digit");
    let c_ku = j
        .claim("sph.kinetic_potential_ratio", format!("time average over whole periods (1/speed, speed of sph.pulse_speed) of the kinetic energy of the granules within {} of the crest over the time average of the energy of their contacts, snapshots every {step} in {from:.1} <= t <= {end}, gamma = 0, n = 5/2", p.wave_half))
        .values(both(|w| w.ku))
        .near(1.25, 0.01, "the paper's n/2 is the virial value for a time average; 1 % allows for the trapezoid average of snapshots 1/24 of a period apart");
    let c_back = j
        .claim(
            "sph.backscattered_granules",
            format!(
                "number of granules with velocity below -{} at t = {end}, gamma = 0, n = 5/2",
                p.back_threshold
            ),
        )
        .values(both(|w| w.back))
        .near(
            2.5,
            0.5,
            "the paper says 'the first two or three granules': 2 or 3 reproduce",
        );
    energy_decay::append(&mut c_frac, &fraction_words(&pair.main));
    energy_decay::append(&mut c_overlap, &shape_words(&w1, nc));
    vec![c_overlap, c_frac, c_ku, c_back]
}

/// Where the energy behind the pulse sits at the end of the frictionless run:
/// its share of E0, and the kinetic energy of the granules moving backwards.
fn fraction_words(tr: &Trace) -> String {
    let (Some(sample), Some(snap)) = (tr.samples.last(), tr.snapshots.last()) else {
        return String::new();
    };
    let e0 = tr.spec.initial_energy();
    let recoil: f64 = snap
        .v
        .iter()
        .filter(|v| **v < 0.0)
        .map(|v| 0.5 * v * v)
        .sum();
    format!(
        "; at t = {} the chain behind the pulse holds {:.4} of E0, and the granules moving backwards carry {:.4} of E0 as kinetic energy ({:.0} % of it; granule 1 alone: v = {:.4})",
        sample.t,
        sample.back_energy / e0,
        recoil / e0,
        100.0 * recoil / sample.back_energy,
        snap.v[0]
    )
}

/// How the discrete wave differs from the continuum one of eq:numbers, each
/// direction from the sign of the measured difference.
fn shape_words(w: &Wave, nc: &NesterenkoConstants) -> String {
    let word = |d: f64, more: &'static str, less: &'static str| if d > 0.0 { more } else { less };
    let a_rel = 100.0 * (w.overlap / PAPER_A0 - 1.0);
    let width_th = (PI - 2.0 * 0.5f64.powf(1.0 / nc.m).asin()) / nc.alpha;
    let c_rel = 100.0 * (w.speed / fig08_kmax::PAPER_C0 - 1.0);
    format!(
        "; the discrete wave's largest overlap is {:.1} % {} A0 = {PAPER_A0}, its overlap profile is {} than the continuum A0 sin^4(alpha xi) (half-maximum width {:.3} granules, mean over the window's snapshots, against {width_th:.3}), and its speed (sph.pulse_speed) is {:.2} % {} than c0 = {}: A0 and c0 of eq:numbers are those of the continuum equation",
        a_rel.abs(),
        word(a_rel, "above", "below"),
        word(w.width - width_th, "wider", "narrower"),
        w.width,
        c_rel.abs(),
        word(c_rel, "faster", "slower"),
        fig08_kmax::PAPER_C0
    )
}

impl Stage for Fig09 {
    stage_basics!("fig09", PARAMS);

    fn runs(&self, mode: Mode) -> Vec<RunSpec> {
        sc::specs(&PARAMS.of(mode).gammas, mode)
    }

    fn build(&self, set: &RunSet, mode: Mode) -> Result<StageOutput, FigureError> {
        let p = PARAMS.of(mode);
        let nc = sc::constants()?;
        let mut table = LongTable::new(&[
            "gamma",
            "dt",
            "t",
            "k",
            "alpha_xi",
            "scaled_v",
            "alpha_xi_aligned",
        ]);
        let mut panels = Vec::new();
        let mut residuals = Vec::new();
        let pairs = sc::pairs(set, self.id(), &p.gammas, mode)?;
        for ((g, pair), letter) in pairs.iter().zip(["a", "b", "c", "d"]) {
            let (panel, res) = profile_panel(letter, *g, pair, &p, &nc, &mut table)?;
            panels.push(panel);
            residuals.extend(res);
        }
        let frictionless = sc::pair(set, self.id(), 0.0, mode)?;
        let claims = wave_claims(&Judge::new(self.id(), mode), &frictionless, &p, &nc);
        let end = frictionless.main.spec.t_end;
        let times: Vec<f64> = SPHERE_SNAPSHOTS
            .fractions_frictionless
            .iter()
            .map(|f| f * end)
            .chain([end])
            .collect();
        let ratio_theory = theory::profile_kinetic_potential_ratio(runs::N_SPHERE)?;
        let meta = FigureMeta {
            title: "Scaled velocity pulse against scaled position, spheres".into(),
            caption: "Scaled velocity pulse as a function of scaled position for different friction coefficients. (a) gamma = 0.000, (b) gamma = 0.010, (c) gamma = 0.016, (d) gamma = 0.020.".into(),
            equations: vec![
                Equation { label: "eq:with".into(), text: "-dx/dxi = A(t) sin^{2/(n-2)}(alpha xi(t)); velocity x' = c(t) A(t) sin^{2/(n-2)}(alpha xi)".into() },
                Equation { label: "eq:xiprime".into(), text: "xi(k, t) = k - int_0^t c(t') dt' (eq:xinest: k - 9 c0/gamma (1 - e^{-gamma t/9}) at n = 5/2)".into() },
                Equation { label: "eq:timedep".into(), text: "A(t) = A0 e^{-4 gamma t/9}, c(t) = c0 e^{-gamma t/9} (n = 5/2)".into() },
                Equation { label: "eq:soliton".into(), text: "-dx/dxi = A0 sin^m(alpha xi), m = 4, alpha = sqrt(2/5) at n = 5/2, over one period".into() },
            ],
            residuals,
            notes: vec![
                format!("Scaling with the computed c0 = {:.4}, A0 = {:.4} (eq:constants with E = 1/2). Each profile is drawn aligned on its own crest (xi = k - k_crest + pi/(2 alpha)); each panel states beside that residual the one with xi of eq:xiprime as the paper defines it, and the least and most offset (in alpha xi) of its profiles' crests from where eq:xiprime puts them.", nc.c0, nc.a0),
                offsets_note(&pairs, &nc),
                format!("Times: gamma t = {} with friction; t = {} without.", layout::list(&SPHERE_SNAPSHOTS.gamma_t), layout::list(&times)),
                format!("The continuum profile itself has K/U = 2n/(n+2) = {ratio_theory:.4}, not the virial n/2 = 1.25 the paper uses to fix A0; sph.kinetic_potential_ratio measures the discrete wave's time-averaged K/U."),
            ],
            ..base_meta(self.id(), file!(), mode)
        };
        Ok(StageOutput::new(
            table.finish(),
            layout::two_by_two(panels),
            meta,
            claims,
        ))
    }
}
