//! Fig. 9a-d of the paper (`fig:nestscaling`): the scaled velocity pulse
//! against scaled position for spheres (n = 5/2) at gamma = 0, 0.010, 0.016,
//! 0.020, following `eq:with` and `eq:xiprime`: x_k'/(c(t) A(t)) against
//! alpha xi(k, t), xi = k - int_0^t c (`eq:xinest`), with c(t), A(t) of
//! `eq:timedep` and the computed c0, A0; drawn with sin^{2/(n-2)}(alpha xi)
//! over one period (`eq:soliton`). Several times per panel: gamma t = 1, 2, 4,
//! 6, 8 with friction; t_end/16, /8, /4, /2 and t_end without (t_end = 2000;
//! quick mode 400). Each panel reports the rms residual against the sine
//! power, with xi as the paper defines it and, separately, with each profile
//! moved onto its own crest (shape alone).
//!
//! The frictionless run also carries the solitary-wave claims, measured on
//! dense snapshots over its last 2.5 time units (about two periods of the
//! discrete wave): `sph.max_overlap`, `sph.wave_energy_fraction`,
//! `sph.kinetic_potential_ratio`, `sph.backscattered_granules`.

use super::fig08_kmax;
use super::sph_common::{self as sc, push};
use super::{judge, runs, Criterion, FigureError, Mode, RunSet, Stage, StageOutput};
use crate::analysis::sphere;
use crate::ledger::{Equation, FigureMeta, Residual};
use crate::plot::{Figure, Panel, Series, Style};
use crate::sim::{RunSpec, Snapshot, Trace};
use crate::table::LongTable;
use crate::theory;
use std::f64::consts::PI;

/// Scaled positions drawn: alpha xi in this range.
pub const XI_RANGE: (f64, f64) = (-2.0, PI + 2.0);
/// The wave region for the solitary-wave energies: granules within this many
/// of the crest (four pulse widths in all).
pub const WAVE_HALF: usize = 10;
/// `sph.backscattered_granules` counts granules moving back faster than this.
pub const BACK_THRESHOLD: f64 = 0.01;

pub struct Fig09;

/// Snapshots used for the profiles: all but the dense end window, plus its last one.
fn profile_snaps(t: &Trace) -> Vec<&Snapshot> {
    let end = t.spec.t_end;
    let w0 = if t.spec.gamma == 0.0 {
        end - runs::SPH_WINDOW - 1e-9
    } else {
        f64::INFINITY
    };
    let mut v: Vec<&Snapshot> = t.snapshots.iter().filter(|s| s.t < w0).collect();
    if t.spec.gamma == 0.0 {
        if let Some(last) = t.snapshots.last() {
            v.push(last);
        }
    }
    v
}

fn window_snaps(t: &Trace) -> Vec<&Snapshot> {
    let w0 = t.spec.t_end - runs::SPH_WINDOW - 1e-9;
    t.snapshots.iter().filter(|s| s.t >= w0).collect()
}

/// The frictionless wave numbers on one run: (max overlap, K/U period mean,
/// wave energy fraction, backscattered granules).
fn wave_numbers(t: &Trace) -> (f64, f64, f64, f64) {
    let w = window_snaps(t);
    let n = t.spec.n;
    let skip = w
        .first()
        .map_or(0, |s| sphere::crest_index(s).saturating_sub(2 * WAVE_HALF));
    let overlap = sphere::max_overlap(w.iter().copied(), skip).unwrap_or(f64::NAN);
    let ts: Vec<f64> = w.iter().map(|s| s.t).collect();
    let (ks, us): (Vec<f64>, Vec<f64>) = w
        .iter()
        .map(|s| sphere::wave_energies(s, n, WAVE_HALF))
        .unzip();
    let period = fig08_kmax::speed(t).map_or(f64::NAN, |f| 1.0 / f.slope);
    let ku = match (
        sphere::period_mean(&ts, &ks, period),
        sphere::period_mean(&ts, &us, period),
    ) {
        (Some(k), Some(u)) if u > 0.0 => k / u,
        _ => f64::NAN,
    };
    let frac = t
        .samples
        .last()
        .map_or(f64::NAN, |s| s.pulse_energy / t.spec.initial_energy());
    let back = t.snapshots.last().map_or(f64::NAN, |s| {
        sphere::backward_count(s, BACK_THRESHOLD) as f64
    });
    (overlap, ku, frac, back)
}

impl Stage for Fig09 {
    fn id(&self) -> &'static str {
        "fig09"
    }

    fn runs(&self, mode: Mode) -> Vec<RunSpec> {
        sc::GAMMAS_PROFILE
            .iter()
            .flat_map(|&g| runs::sphere_pair(sc::g(mode, g), mode))
            .collect()
    }

    fn build(&self, set: &RunSet, mode: Mode) -> Result<StageOutput, FigureError> {
        let (dt, dt2) = (mode.dt(), mode.dt2());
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
        let letters = ["a", "b", "c", "d"];
        let markers = crate::plot::MARKER_CYCLE;
        for (pi_, &gp) in sc::GAMMAS_PROFILE.iter().enumerate() {
            let g = sc::g(mode, gp);
            let (tr, tr2) = sc::pair(set, self.id(), gp, mode)?;
            let mut panel = Panel::new(
                format!("({}) gamma = {g:.3}", letters[pi_]),
                "alpha xi(k, t)",
                "x_k' / (c(t) A(t))",
            )
            .with_x_range(XI_RANGE.0, XI_RANGE.1)
            .with_y_range(-0.15, 1.6);
            let mut res = [f64::NAN; 4];
            for (j, (d, t)) in [(dt, &tr), (dt2, &tr2)].into_iter().enumerate() {
                let mut all = Vec::new();
                let mut all_al = Vec::new();
                for (si, s) in profile_snaps(t).into_iter().enumerate() {
                    let p = sphere::scaled_profile(s, &nc, g, XI_RANGE, false);
                    let pa = sphere::scaled_profile(s, &nc, g, XI_RANGE, true);
                    if j == 0 {
                        let origin = nc.distance(s.t, g)?;
                        for &(x, y) in &p {
                            let k = x / nc.alpha + origin;
                            let xa = x - nc.alpha
                                * (origin - (sphere::crest_position(s) - 0.5 * nc.width));
                            table.push(
                                &format!("gamma={g} t={}", s.t),
                                &[g, d, s.t, k.round(), x, y, xa],
                            );
                        }
                        let label = if g > 0.0 {
                            format!("gamma t = {:.0}", g * s.t)
                        } else {
                            format!("t = {:.0}", s.t)
                        };
                        push(
                            &mut panel,
                            Series::new(
                                label,
                                p.clone(),
                                Style::LinePoints(markers[si % markers.len()]),
                                si,
                            ),
                        );
                    }
                    all.extend(p);
                    all_al.extend(pa);
                }
                res[j] = sphere::profile_residual(&all, &nc);
                res[2 + j] = sphere::profile_residual(&all_al, &nc);
            }
            let m = 300;
            let curve: Vec<(f64, f64)> = (0..=m)
                .map(|i| {
                    let x = XI_RANGE.0 + (XI_RANGE.1 - XI_RANGE.0) * i as f64 / m as f64;
                    (x, nc.shape(x / nc.alpha))
                })
                .collect();
            push(
                &mut panel,
                Series::new("sin^4(alpha xi), one period", curve, Style::Thick, 6),
            );
            panel.notes.push(format!(
                "rms residual {:.3} (aligned on crest: {:.3})",
                res[0], res[2]
            ));
            residuals.push(Residual {
                name: format!("rms of x'/(cA) - sin^4(alpha xi), gamma = {g}"),
                value: res[0],
                value_dt2: Some(res[1]),
                definition: format!("root-mean-square difference over every drawn point (alpha xi in [{:.2}, {:.2}], all times of the panel), xi = k - int_0^t c as eq:xiprime with c(t) of eq:timedep and the computed c0", XI_RANGE.0, XI_RANGE.1),
            });
            residuals.push(Residual {
                name: format!("same, each profile aligned on its own crest, gamma = {g}"),
                value: res[2],
                value_dt2: Some(res[3]),
                definition: "as above with xi = k - k_crest + pi/(2 alpha), k_crest the parabolic vertex of the velocity maximum: the shape and amplitude alone, without the speed".into(),
            });
            panels.push(panel);
        }

        // Frictionless solitary-wave claims.
        let (t0, t02) = sc::pair(set, self.id(), 0.0, mode)?;
        let (o1, ku1, f1, b1) = wave_numbers(&t0);
        let (o2, ku2, f2, b2) = wave_numbers(&t02);
        let end = t0.spec.t_end;
        let c_overlap = judge(
            "sph.max_overlap",
            "fig09",
            &format!("largest overlap x_k - x_(k+1) of any contact within {} granules behind the crest or ahead of it, over snapshots every {} in {:.1} <= t <= {end} (about two periods of the wave), gamma = 0, n = 5/2", 2 * WAVE_HALF, runs::SPH_WINDOW_STEP, end - runs::SPH_WINDOW),
            (o1, o2),
            0.0,
            (dt, dt2),
            Criterion::Near { paper: 0.765, band: 0.0005 },
            "the paper prints A0 = 0.765 to three digits: half a unit of the last digit",
        );
        let c_frac = judge(
            "sph.wave_energy_fraction",
            "fig09",
            &format!("forward-pulse energy over E0 at t = {end}, gamma = 0, n = 5/2 (pulse = the contiguous run of positive velocities around the velocity maximum and its contacts, the split of fig01/fig07)"),
            (f1, f2),
            0.0,
            (dt, dt2),
            Criterion::Near { paper: 0.997, band: 0.0005 },
            "Hinch & Saint-Jean's 99.7 % as quoted by the paper, three digits: half a unit of the last digit",
        );
        let ratio_theory = theory::profile_kinetic_potential_ratio(2.5)?;
        let c_ku = judge(
            "sph.kinetic_potential_ratio",
            "fig09",
            &format!("time average over whole periods (1/speed, speed of sph.pulse_speed) of the kinetic energy of the granules within {WAVE_HALF} of the crest over the time average of the energy of their contacts, snapshots every {} in {:.1} <= t <= {end}, gamma = 0, n = 5/2", runs::SPH_WINDOW_STEP, end - runs::SPH_WINDOW),
            (ku1, ku2),
            0.0,
            (dt, dt2),
            Criterion::Near { paper: 1.25, band: 0.01 },
            "the paper's n/2 is the virial value for a time average; 1 % allows for the trapezoid average of snapshots 1/24 of a period apart",
        );
        let c_back = judge(
            "sph.backscattered_granules",
            "fig09",
            &format!("number of granules with velocity below -{BACK_THRESHOLD} at t = {end}, gamma = 0, n = 5/2"),
            (b1, b2),
            0.0,
            (dt, dt2),
            Criterion::Near { paper: 2.5, band: 0.5 },
            "the paper says 'the first two or three granules': 2 or 3 reproduce",
        );
        let recoil = t0.snapshots.last().map_or(f64::NAN, |s| {
            s.v.iter()
                .filter(|v| **v < 0.0)
                .map(|v| 0.5 * v * v)
                .sum::<f64>()
                / t0.spec.initial_energy()
        });
        let mut c_frac = c_frac;
        if let Some(f) = c_frac.finding.as_mut() {
            f.push_str(&format!("; granules moving backwards carry {:.4} of E0 at t = {end} (granule 1 alone: v = {:.4}): the start-up recoil takes the rest", recoil, t0.snapshots.last().map_or(f64::NAN, |s| s.v[0])));
        }
        let mut c_overlap = c_overlap;
        if let Some(f) = c_overlap.finding.as_mut() {
            f.push_str("; the discrete wave is narrower in overlap than the continuum profile and faster (sph.pulse_speed, close to Hinch & Saint-Jean): A0 and c0 of eq:numbers are continuum values, not the chain's");
        }
        let claims = vec![c_overlap, c_frac, c_ku, c_back];
        let meta = FigureMeta {
            id: "fig09".into(),
            title: "Scaled velocity pulse against scaled position, spheres".into(),
            caption: "Scaled velocity pulse as a function of scaled position for different friction coefficients. (a) gamma = 0.000, (b) gamma = 0.010, (c) gamma = 0.016, (d) gamma = 0.020.".into(),
            equations: vec![
                Equation { label: "eq:with".into(), text: "-dx/dxi = A(t) sin^{2/(n-2)}(alpha xi(t)); velocity x' = c(t) A(t) sin^{2/(n-2)}(alpha xi)".into() },
                Equation { label: "eq:xiprime".into(), text: "xi(k, t) = k - int_0^t c(t') dt' (eq:xinest: k - 9 c0/gamma (1 - e^{-gamma t/9}) at n = 5/2)".into() },
                Equation { label: "eq:timedep".into(), text: "A(t) = A0 e^{-4 gamma t/9}, c(t) = c0 e^{-gamma t/9} (n = 5/2)".into() },
                Equation { label: "eq:soliton".into(), text: "-dx/dxi = A0 sin^m(alpha xi), m = 4, alpha = sqrt(2/5) at n = 5/2, over one period".into() },
            ],
            residuals,
            claims: claims.iter().map(|c| c.id.clone()).collect(),
            source: "src/figures/fig09_scaling.rs".into(),
            dt,
            dt2,
            notes: vec![
                format!("Scaling with the computed c0 = {:.4}, A0 = {:.4} (eq:constants with E = 1/2). xi follows eq:xiprime literally: a pulse that is faster than c(t) sits to the right of the sine power, and the shift grows with t.", nc.c0, nc.a0),
                format!("Times: gamma t = 1, 2, 4, 6, 8 with friction; t = {:?} without.", runs::SPH_SNAPSHOT_FRAC0.map(|f| f * end).iter().chain([end].iter()).collect::<Vec<_>>()),
                format!("The continuum profile itself has K/U = 2n/(n+2) = {ratio_theory:.4}, not the virial n/2 = 1.25 the paper uses to fix A0; sph.kinetic_potential_ratio measures the discrete wave's time-averaged K/U."),
            ],
            ..FigureMeta::files_of("fig09", mode.quick)
        };
        Ok(StageOutput {
            table: table.finish(),
            figure: Some(Figure::new(panels, 2, 2)),
            meta,
            claims,
            params: format!(
                "n = 5/2, gamma = {:?}, dt = {dt} and {dt2}",
                sc::GAMMAS_PROFILE.map(|g| sc::g(mode, g))
            ),
        })
    }
}
