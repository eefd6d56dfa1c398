//! Fig. 6 of the paper (`fig:vbgamma`): the backscattering velocity at
//! ejection against the friction coefficient for spheres (n = 5/2) at the
//! times of [`PARAMS`] (t = 10, 15, 20, 40 and 100), from `eq:vbhertz`
//! (theory only in the paper). |v_b| = gamma sqrt(5/2) pi A0/6 e^{-4 gamma t/9}
//! is largest at gamma* = 9/(4t) = (n+2)/(2t); simulated points are added here
//! at gammas gamma* x `factors` for each t, each the ejection velocity of the
//! granule ejected at t (interpolated in time between the two ejections around
//! it) in the reading prescribed for its run (docs/model.md, the two ejection
//! readings). Points whose ejected granule is closer than `k_formed` to the
//! struck end (where the solitary wave has not formed yet) are drawn as
//! crosses and named in a note, not as data. The runs are short, so every
//! mode runs the same points (at its own time steps).
//!
//! Claim (docs/claims.md): `sph.vb_gamma_deviation`, the largest relative
//! deviation of the formed simulated points from eq:vbhertz; residuals:
//! simulation over theory at the theory minimum gamma* of each t.

use serde::Serialize;

use super::runs;
use super::sph_common as sc;
use super::{
    base_meta, layout, stage_basics, FigureError, Judge, Mode, PerMode, RunSet, Stage, StageOutput,
};
use crate::analysis::ejection::{self, Reading};
use crate::analysis::sphere;
use crate::ledger::{Claim, Equation, FigureMeta, Residual};
use crate::plot::{Figure, Marker, Panel, Series, Style};
use crate::sim::RunSpec;
use crate::table::LongTable;
use crate::theory;

/// The parameters of fig06.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Params {
    /// The paper's times.
    pub times: [f64; 5],
    /// Simulated gammas, as multiples of each curve's minimum gamma* = 9/(4t).
    pub factors: [f64; 8],
    /// A point counts only if the granule ejected at t is at least this far
    /// from the struck end: two pulse widths (2 pi/alpha = 9.9 granules).
    /// Nearer, the frictionless start-up transient alone backscatters
    /// granules too; the figure's note measures how much against the
    /// crossed points (`transient_note`).
    pub k_formed: usize,
    /// The theory curves span this range of gamma.
    pub gamma_range: (f64, f64),
}

pub const PARAMS: PerMode<Params> = PerMode::all(Params {
    times: [10.0, 15.0, 20.0, 40.0, 100.0],
    factors: [0.25, 0.5, 0.75, 1.0, 1.5, 2.0, 3.0, 4.0],
    k_formed: 10,
    gamma_range: (0.004, 1.2),
});

/// Line styles of the paper: t = 10 thick, 15 dotted, 20 dashed, 40 dot-dashed, 100 thin.
const STYLES: [Style; 5] = [
    Style::Thick,
    Style::Dotted,
    Style::Dashed,
    Style::DashDot,
    Style::Thin,
];

pub struct Fig06;

fn gamma_star(t: f64) -> Result<f64, FigureError> {
    Ok(theory::gamma_of_strongest_backscatter(runs::N_SPHERE, t)?)
}

/// The simulated gammas at time `t`.
fn gammas_at(t: f64, p: &Params) -> Result<Vec<f64>, FigureError> {
    let gs = gamma_star(t)?;
    // Rounded to 6 significant digits so the spec (and CSV) reads cleanly.
    Ok(p.factors
        .iter()
        .map(|f| format!("{:.5e}", gs * f).parse::<f64>().unwrap_or(gs * f))
        .collect())
}

/// The run behind the point (t, gamma): to 1.5 t (at least t + 10).
fn spec(t: f64, gamma: f64, dt: f64) -> RunSpec {
    runs::hertz_short(runs::N_SPHERE, gamma, dt, (1.5 * t).max(t + 10.0))
}

/// What the simulated points of one time give.
#[derive(Default)]
struct Points {
    /// Pulse formed / not formed.
    good: Vec<(f64, f64)>,
    bad: Vec<(f64, f64)>,
    /// The ejected granule and v_b of each point of `bad`.
    bad_granules: Vec<(usize, f64)>,
    /// Simulation over theory at the formed points.
    ratios: Vec<sc::Ratio>,
    residual: Option<Residual>,
    any_opening: bool,
}

fn points_at(
    set: &RunSet,
    mode: Mode,
    t: f64,
    p: &Params,
    a0: f64,
    table: &mut LongTable,
) -> Result<Points, FigureError> {
    let mut out = Points::default();
    let gs = gamma_star(t)?;
    for gm in gammas_at(t, p)? {
        let mut vals = [f64::NAN; 2];
        let mut formed = false;
        let mut granule = 0;
        for (j, d) in [mode.dt(), mode.dt2()].into_iter().enumerate() {
            let tr = set.get("fig06", &spec(t, gm, d))?;
            let (reading, ej, _) = sc::ejections(&tr);
            out.any_opening |= reading == Reading::ContactOpening;
            if let Some((v, k)) = sphere::vb_at(&ej, t) {
                vals[j] = v;
                let f = k >= p.k_formed;
                if j == 0 {
                    formed = f;
                    granule = k;
                }
                table.push(
                    "simulation",
                    &[t, gm, v, d, k as f64, if f { 1.0 } else { 0.0 }],
                );
            }
        }
        let th = theory::sph_vb_hertz(gm, t, a0)?;
        if vals[0].is_finite() {
            if formed { &mut out.good } else { &mut out.bad }.push((gm, vals[0]));
            if !formed {
                out.bad_granules.push((granule, vals[0]));
            }
        }
        if vals[0].is_finite() && formed {
            out.ratios.push(sc::Ratio {
                point: format!("t = {t}, gamma = {gm}"),
                dt: vals[0] / th,
                dt2: vals[1] / th,
            });
        }
        if (gm / gs - 1.0).abs() < 1e-4 {
            out.residual = Some(Residual {
                name: format!("simulated v_b / eq:vbhertz at gamma* = {gm:.4}, t = {t}"),
                value: vals[0] / th,
                value_dt2: Some(vals[1] / th),
                definition: format!("at the theory's strongest backscatter gamma* = 9/(4t); pulse formed (ejected granule >= {}): {formed}", p.k_formed),
            });
        }
    }
    Ok(out)
}

/// The paper: "as n increases the position of the minimum is shifted to
/// larger gamma and the absolute value of the minimum decreases". Checked on
/// |v_b(gamma*)| of eq:sphback at fixed t, on a grid of n.
fn minimum_note() -> Result<String, FigureError> {
    let mut prev = f64::NAN;
    let mut rising = Vec::new();
    let mut nn = 2.05;
    while nn <= 12.0 {
        let c = theory::NesterenkoConstants::new(nn, runs::E0)?;
        let gs_n = theory::gamma_of_strongest_backscatter(nn, 100.0)?;
        let v = c.backscatter_velocity(100.0, gs_n)?.abs();
        if v > prev {
            rising.push(nn);
        }
        prev = v;
        nn += 0.01;
    }
    Ok(match (rising.first(), rising.last()) {
        (Some(a), Some(b)) => format!("The paper says the |minimum| of v_b(gamma) decreases as n increases; on eq:sphback it increases with n for about {a:.2} < n < {b:.2} (grid 0.01, any fixed t) and decreases elsewhere in 2.05..12."),
        _ => "On eq:sphback the |minimum| of v_b(gamma) decreases with n over 2.05..12, as the paper says.".into(),
    })
}

/// The figure's data: theory curves and simulated points of every time.
struct Curves {
    table: LongTable,
    panel: Panel,
    residuals: Vec<Residual>,
    /// The times with points whose pulse had not formed.
    unformed: Vec<String>,
    /// The ejected granule and v_b of every such point.
    unformed_points: Vec<(usize, f64)>,
    /// Simulation over theory at every formed point.
    ratios: Vec<sc::Ratio>,
    /// Whether any run supports the contact-opening reading.
    any_opening: bool,
}

fn curves(set: &RunSet, mode: Mode, p: &Params, a0: f64) -> Result<Curves, FigureError> {
    let title = "v_b at ejection vs gamma, spheres (n = 5/2)";
    let mut c = Curves {
        table: LongTable::new(&["t", "gamma", "vb", "dt", "granule", "formed"]),
        panel: Panel::new(title, "gamma", "v_b").with_log_x(),
        residuals: Vec::new(),
        unformed: Vec::new(),
        unformed_points: Vec::new(),
        ratios: Vec::new(),
        any_opening: false,
    };
    // The legend names the first series of formed and of unformed points only.
    let (mut good_named, mut bad_named) = (false, false);
    for (i, &t) in p.times.iter().enumerate() {
        let (lo, hi) = p.gamma_range;
        let curve = layout::log_grid(lo, hi, 300)
            .map(|gm| Ok((gm, theory::sph_vb_hertz(gm, t, a0)?)))
            .collect::<Result<Vec<_>, FigureError>>()?;
        for &(gm, v) in &curve {
            let row = [t, gm, v, f64::NAN, f64::NAN, f64::NAN];
            c.table.push(&format!("theory t={t}"), &row);
        }
        let label = format!("eq:vbhertz, t = {t}");
        layout::push(&mut c.panel, Series::new(label, curve, STYLES[i], i));
        let pts = points_at(set, mode, t, p, a0, &mut c.table)?;
        c.residuals.extend(pts.residual);
        c.ratios.extend(pts.ratios);
        c.any_opening |= pts.any_opening;
        if !pts.bad.is_empty() {
            c.unformed.push(format!("t = {t}"));
        }
        c.unformed_points.extend(pts.bad_granules);
        let good = name_once(
            &mut good_named,
            !pts.good.is_empty(),
            "simulation (pulse formed)",
        );
        let bad_label = format!("not formed (granule < {})", p.k_formed);
        let bad = name_once(&mut bad_named, !pts.bad.is_empty(), &bad_label);
        let (circle, cross) = (Style::Points(Marker::Circle), Style::Points(Marker::Cross));
        layout::push(&mut c.panel, Series::new(good, pts.good, circle, i));
        layout::push(&mut c.panel, Series::new(bad, pts.bad, cross, i));
    }
    Ok(c)
}

/// `sph.vb_gamma_deviation`: the formed simulated points against eq:vbhertz.
fn claim(mode: Mode, p: &Params, ratios: &[sc::Ratio]) -> Claim {
    let def = format!(
        "largest |v_b / eq:vbhertz - 1| over the {} plotted points whose pulse has formed (ejected granule >= {}), at t = {} and gamma = gamma* x {} (gamma* = 9/(4t)), n = 5/2; v_b the velocity of the granule ejected at t, interpolated in time between ejections, in the reading prescribed for each run",
        ratios.len(),
        p.k_formed,
        layout::list(&p.times),
        layout::list(&p.factors)
    );
    sc::curve_claim(
        &Judge::new("fig06", mode),
        "sph.vb_gamma_deviation",
        def,
        ratios,
        "eq:vbhertz",
    )
}

/// What the frictionless run (as long as the first time's runs) says of the
/// crossed points: the velocity at which the start-up transient alone ejects
/// the granules nearer than `k_formed`, and how it compares with the
/// simulated v_b of each crossed point (same granule). Empty without
/// crossed points.
fn transient_note(
    set: &RunSet,
    mode: Mode,
    p: &Params,
    crossed: &[(usize, f64)],
) -> Result<String, FigureError> {
    if crossed.is_empty() {
        return Ok(String::new());
    }
    let tr = set.get("fig06", &spec(p.times[0], 0.0, mode.dt()))?;
    // Without friction the granules near the struck end open their contacts
    // (the velocity minimum is not recorded for them).
    let ej = ejection::ejections(&tr, Reading::ContactOpening);
    let free = |k: usize| ej.iter().find(|e| e.granule == k).map(|e| e.v);
    let near: Vec<(usize, f64)> = (1..p.k_formed)
        .filter_map(|k| Some((k, free(k)?)))
        .collect();
    let ratios: Vec<f64> = crossed
        .iter()
        .filter_map(|&(k, v)| Some((free(k)? / v).abs()))
        .filter(|r| r.is_finite())
        .collect();
    let (Some(first), Some(last)) = (near.first(), near.last()) else {
        return Ok(" The frictionless run ejects none of those granules in its time.".into());
    };
    let lo = ratios.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = ratios.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let verdict = if lo >= 1.0 {
        "the transient alone is larger than the simulated |v_b| at every crossed point"
    } else if hi >= 1.0 {
        "the transient alone is larger than the simulated |v_b| at some crossed points"
    } else {
        "the transient alone is below the simulated |v_b| at every crossed point"
    };
    Ok(format!(
        " Without friction (run to t = {}), the start-up transient alone ejects granules {}..{} (their contacts open) at v = {:.4}..{:.4}; at the crossed points its |v| is {lo:.2} to {hi:.2} times the simulated |v_b| of the same granule: {verdict}.",
        tr.spec.t_end, first.0, last.0, first.1, last.1
    ))
}

/// `label` for the first non-empty series of a kind, then none.
fn name_once(named: &mut bool, non_empty: bool, label: &str) -> String {
    if *named || !non_empty {
        return String::new();
    }
    *named = true;
    label.to_string()
}

impl Stage for Fig06 {
    stage_basics!("fig06", PARAMS);

    fn runs(&self, mode: Mode) -> Vec<RunSpec> {
        let p = PARAMS.of(mode);
        p.times
            .iter()
            .flat_map(|&t| {
                gammas_at(t, &p)
                    .unwrap_or_default()
                    .into_iter()
                    .map(move |g| (t, g))
            })
            .flat_map(|(t, g)| runs::both(mode, |dt| spec(t, g, dt)))
            .chain(runs::both(mode, |dt| spec(p.times[0], 0.0, dt)))
            .collect()
    }

    fn build(&self, set: &RunSet, mode: Mode) -> Result<StageOutput, FigureError> {
        let p = PARAMS.of(mode);
        let Curves {
            table,
            mut panel,
            residuals,
            unformed,
            unformed_points,
            ratios,
            any_opening,
        } = curves(set, mode, &p, sc::constants()?.a0)?;
        let transient = transient_note(set, mode, &p, &unformed_points)?;
        let claim = claim(mode, &p, &ratios);
        let reading = sc::reading_short(if any_opening {
            Reading::ContactOpening
        } else {
            Reading::VelocityMinimum
        });
        panel.notes.push(format!("ejection reading: {reading}"));
        if !unformed.is_empty() {
            panel.notes.push(format!(
                "crosses: pulse not formed yet ({}): granule ejected at t is < {}",
                unformed.join(", "),
                p.k_formed
            ));
        }
        let meta = FigureMeta {
            title: "Backscattering velocity against gamma at fixed times, spheres".into(),
            caption: "Backscattering velocity at the moment of ejection as a function of the friction parameter for spherical granules at different times as follows: t=10 (thick), 15 (dotted), 20 (dashed), 40 (dot-dashed), and 100 (thin).".into(),
            equations: vec![
                Equation { label: "eq:vbhertz".into(), text: "v_b = -gamma sqrt(5/2) pi A0/6 e^{-4 gamma t/9}".into() },
            ],
            residuals,
            notes: vec![
                format!("Simulated points (not in the paper): for each t, gamma = gamma* x {:?} with gamma* = 9/(4t) the minimum of eq:vbhertz; each run lasts to max(1.5 t, t + 10); v_b is the ejection velocity of the granule ejected at t, interpolated in time between the two ejections around it.", p.factors),
                format!("Ejection reading: {reading}. The contact-opening reading is used for a run only where every contact the pulse passed opened exactly once."),
                format!("A point whose ejected granule is < {} (two pulse widths from the struck end) is drawn as a cross: there the solitary wave has not formed. Times with such points: {}.{transient}", p.k_formed, if unformed.is_empty() { "none".to_string() } else { unformed.join(", ") }),
                minimum_note()?,
                format!("The same points in every mode (the runs are short); this is the {} mode, at dt = {} and {}.", mode.name(), mode.dt(), mode.dt2()),
            ],
            ..base_meta(self.id(), file!(), mode)
        };
        Ok(StageOutput::new(
            table.finish(),
            Figure::single(panel),
            meta,
            vec![claim],
        ))
    }
}
