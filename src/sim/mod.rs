//! The chain simulator: `RunSpec -> Trace`, pure (no files, no plots, no
//! printing). It integrates `eq:motion_rescaled` (or the harmonic chain
//! `eq:discrete`) with the split velocity-Verlet scheme of `scheme`, skips the
//! granules ahead of the disturbance exactly, and hands synchronised views to
//! observers at stop steps. What the records mean is left to `analysis/`.
//!
//! Layout: `spec` (what a run is), `makeup` (the chain's masses, prefactors
//! and friction coefficients), `law` (force laws), `scheme` (the step's
//! arithmetic, shared by both kernels), `ftz` (flush-to-zero arithmetic for
//! the front of the window), `kernel` and `simd` (the portable and the AVX-512
//! kernel; `sqrt`, the latter's software square root), `step` (which of them
//! runs), `events` (openings, peaks and minima), `observe` (observers and the
//! trace), this file (the driver).
//!
//! The uniform chain (the paper's) runs the kernels' uniform path, which
//! reads no per-granule parameters; any other make-up runs their
//! heterogeneous path (`scheme::Granules`).

pub mod bench;
mod events;
pub mod ftz;
mod kernel;
pub mod law;
pub mod makeup;
pub mod observe;
mod scheme;
mod simd;
pub mod spec;
mod sqrt;
mod step;
#[cfg(test)]
mod tests;

pub use events::{Events, Minimum, Opening, Peak};
pub use makeup::{ChainArrays, ChainMakeup, Direction, FrictionProfile, MassProfile};
pub use observe::{
    EnergySeries, Observer, RunStats, Sample, Snapshot, Snapshots, Totals, Trace, View,
};
pub use spec::{ForceLaw, RunSpec, SimError};
pub use step::has_avx512;

use events::{OpenMargin, Recorder};
use law::{with_law, Law, WithLaw};
use scheme::{
    synchronise, AlignedBuf, Coeffs, Granules, HeteroArrays, StepContext, Synced, Uniform, Window,
};

/// Called at stops with (steps done, steps in all).
pub type Progress<'a> = &'a (dyn Fn(u64, u64) + Sync);

/// Run `spec` with the standard observers and return what they recorded.
pub fn simulate(spec: &RunSpec) -> Result<Trace, SimError> {
    simulate_with_progress(spec, None)
}

/// [`simulate`] with a progress callback.
pub fn simulate_with_progress(
    spec: &RunSpec,
    progress: Option<Progress>,
) -> Result<Trace, SimError> {
    spec.validate()?;
    simulate_valid(spec, progress)
}

/// [`simulate`] without validating `spec` first: only for tests of the run-time
/// checks (non-finite state, a moving far end), which validation would
/// otherwise never let a run reach.
#[cfg(test)]
fn simulate_unchecked(spec: &RunSpec, progress: Option<Progress>) -> Result<Trace, SimError> {
    simulate_valid(spec, progress)
}

fn simulate_valid(spec: &RunSpec, progress: Option<Progress>) -> Result<Trace, SimError> {
    let mut energy = EnergySeries::default();
    let mut snaps = Snapshots::new(&spec.snapshot_times, spec.dt);
    let extra: Vec<u64> = snaps.steps().to_vec();
    let (stats, events) = {
        let mut obs: [&mut dyn Observer; 2] = [&mut energy, &mut snaps];
        run_unvalidated(spec, &mut obs, &extra, progress)?
    };
    // The recorder tracks velocities for peaks or minima alike and records
    // openings whenever it runs: keep what the spec asks for.
    let minima = keep(spec.record_events && spec.record_minima, events.minima);
    Ok(Trace {
        spec: spec.clone(),
        samples: energy.samples,
        snapshots: snaps.snapshots,
        openings: keep(spec.record_events, events.openings),
        minima,
        peaks: keep(spec.record_peaks, events.peaks),
        stats,
    })
}

/// Run `spec`, calling every observer at each stop: every `sample_interval`
/// (flagged `is_sample`), at t = 0 and t_end, and at the steps in `extra_stops`.
/// Returns the work counts and the events recorded (empty unless
/// `spec.record_events` or `spec.record_peaks`).
pub fn run(
    spec: &RunSpec,
    observers: &mut [&mut dyn Observer],
    extra_stops: &[u64],
    progress: Option<Progress>,
) -> Result<(RunStats, Events), SimError> {
    spec.validate()?;
    run_unvalidated(spec, observers, extra_stops, progress)
}

fn run_unvalidated(
    spec: &RunSpec,
    observers: &mut [&mut dyn Observer],
    extra_stops: &[u64],
    progress: Option<Progress>,
) -> Result<(RunStats, Events), SimError> {
    let drive = Drive {
        spec,
        observers,
        extra_stops,
        progress,
    };
    with_law(spec.law, spec.n, drive)
}

/// One run's inputs, handed to the driver once the force law is chosen.
struct Drive<'a, 'b> {
    spec: &'a RunSpec,
    observers: &'a mut [&'b mut dyn Observer],
    extra_stops: &'a [u64],
    progress: Option<Progress<'a>>,
}

impl WithLaw for Drive<'_, '_> {
    type Output = Result<(RunStats, Events), SimError>;
    fn call<L: Law>(self, law: L) -> Self::Output {
        let spec = self.spec;
        let events = spec.record_events || spec.record_peaks;
        if spec.chain.is_uniform() {
            return with_events(events, (law, Uniform), self);
        }
        let arrays = spec.chain_arrays();
        let params = HeteroArrays::new(&arrays, spec.dt);
        with_events(events, (law, &params), self)
    }
}

/// `v` if `on`, else nothing.
fn keep<T>(on: bool, v: Vec<T>) -> Vec<T> {
    if on {
        v
    } else {
        Vec::new()
    }
}

/// [`drive`] with events recorded or not.
fn with_events<L: Law, G: Granules>(
    events: bool,
    lc: (L, G),
    run: Drive,
) -> Result<(RunStats, Events), SimError> {
    if events {
        drive::<L, G, true>(lc, run)
    } else {
        drive::<L, G, false>(lc, run)
    }
}

/// The steps at which observers are called, ascending and unique, and the
/// sampling stride.
fn stop_steps(spec: &RunSpec, extra: &[u64]) -> (Vec<u64>, u64) {
    let total = spec.steps();
    let stride = ((spec.sample_interval / spec.dt).round() as u64).max(1);
    let mut stops: Vec<u64> = (0..=total).step_by(stride as usize).collect();
    stops.push(total);
    stops.extend(extra.iter().copied().filter(|&s| s <= total));
    stops.sort_unstable();
    stops.dedup();
    (stops, stride)
}

/// The chain's state over a run: positions `x_n` and half-step velocities
/// `u_{n-1/2}`, cache-line aligned, and the last granule reached.
struct State {
    x: AlignedBuf,
    u: AlignedBuf,
    end: usize,
}

impl State {
    fn new<G: Granules>(spec: &RunSpec, c: &Coeffs, chain: &G) -> Self {
        let len = spec.granules();
        let x = AlignedBuf::zeros(len);
        let mut u = AlignedBuf::zeros(len);
        let struck = spec.struck - 1;
        // Virtual u_{-1/2} chosen so that synchronising at t = 0 gives v0: no contact
        // is compressed at t = 0, so a_0 = 0 and v_0 = q u_{-1/2}.
        let q = chain.params().map_or(c.q, |p| p.q[struck]);
        u.as_mut_slice()[struck] = spec.v0 / q;
        State {
            x,
            u,
            end: (struck + 1).min(len - 1),
        }
    }
}

/// What the run adds up across steps: the friction work and the work done.
struct Account {
    /// `(1 - q^4)/2`: the share of `w^2` one step's damping removes.
    full_step_loss: f64,
    /// `(1 - q^2)/2`: the share one half-damping removes.
    half_step_loss: f64,
    dissipated_steps: f64,
    /// `sum w^2` at the first stop (t = 0).
    s0: Option<f64>,
    particle_steps: u64,
}

impl Account {
    /// A heterogeneous chain's sums of `w^2` carry the per-granule shares
    /// already (`scheme::HeteroArrays`), so their factors here are 1.
    fn new<G: Granules>(c: &Coeffs, chain: &G) -> Self {
        let (full_step_loss, half_step_loss) = match chain.params() {
            None => (0.5 * (1.0 - c.q2 * c.q2), 0.5 * (1.0 - c.q2)),
            Some(_) => (1.0, 1.0),
        };
        Account {
            full_step_loss,
            half_step_loss,
            dissipated_steps: 0.0,
            s0: None,
            particle_steps: 0,
        }
    }

    /// The friction work up to a stop whose synchronised `sum w^2` is `s_n`.
    fn dissipated(&mut self, s_n: f64) -> f64 {
        let s0 = *self.s0.get_or_insert(s_n);
        // The first half-damping of step 0 acts before t = 0 on the virtual
        // velocity: its share (1-q^2)/2 S_0 is not work done in the run.
        self.dissipated_steps + self.half_step_loss * (s_n - s0)
    }
}

fn drive<L: Law, G: Granules, const EVENTS: bool>(
    lc: (L, G),
    run: Drive,
) -> Result<(RunStats, Events), SimError> {
    let spec = run.spec;
    let c = Coeffs::new(spec.dt, spec.gamma);
    let len = spec.granules();
    let mut state = State::new(spec, &c, &lc.1);
    let mut rec = if EVENTS {
        let minima = spec.record_events && spec.record_minima;
        let mut rec = Recorder::new(len, minima, spec.record_peaks);
        rec.keep_openings(spec.openings_per_contact);
        rec
    } else {
        Recorder::default()
    };
    let mut margin = open_margin(spec, &lc.1);
    let mut account = Account::new(&c, &lc.1);
    let mut synced = Synced::zeros(len);
    let (stops, stride) = stop_steps(spec, run.extra_stops);
    let total = spec.steps();
    let mut cur = 0u64;
    for &stop in &stops {
        if EVENTS {
            margin = margin.checked(max_abs(&state.x.as_slice()[..=state.end]));
            rec.set_open_margin(margin);
        }
        let steps = cur..stop;
        advance::<L, G, EVENTS>(lc, &c, &mut state, steps, (&mut rec, &mut account))?;
        cur = stop;
        let (x, u) = (state.x.as_slice(), state.u.as_slice());
        let (s_n, totals) = synchronise(lc, &c, (x, u), state.end, &mut synced);
        let view = View {
            step: cur,
            t: cur as f64 * spec.dt,
            x,
            v: &synced.v,
            end: state.end,
            contact_energy: &synced.contact,
            kinetic_energy: &synced.kinetic,
            dissipated: account.dissipated(s_n),
            is_sample: cur.is_multiple_of(stride) || cur == total,
            totals,
        };
        for o in run.observers.iter_mut() {
            o.observe(&view);
        }
        if let Some(p) = run.progress {
            p(cur, total);
        }
    }
    let stats = RunStats {
        steps: total,
        particle_steps: account.particle_steps,
        reached: state.end + 1,
    };
    Ok((stats, rec.into_events()))
}

/// The margin of the opening filter of a run (`events::OpenMargin`).
fn open_margin<G: Granules>(spec: &RunSpec, chain: &G) -> OpenMargin {
    let min_mass = chain.params().map_or(1.0, |p| {
        p.mass.iter().copied().fold(f64::INFINITY, f64::min)
    });
    OpenMargin::new(spec.t_end, spec.initial_energy(), min_mass)
}

/// The largest `|x|` (NaN if there is a NaN: the filter's premise then fails).
/// One vector pass, in which a NaN counts as +inf; only a pass that found
/// +inf looks again to tell the two apart.
fn max_abs(x: &[f64]) -> f64 {
    let top = step::wide_pass!(max_abs_nan_as_inf, x, f64);
    if top == f64::INFINITY && x.iter().any(|v| v.is_nan()) {
        return f64::NAN;
    }
    top
}

/// The largest `|x|`, a NaN counting as +inf (+0 for no values).
#[inline(always)]
fn max_abs_nan_as_inf(x: &[f64]) -> f64 {
    let abs = |v: f64| if v.is_nan() { f64::INFINITY } else { v.abs() };
    observe::lanewise_max(x, abs).max(0.0)
}

/// Steps `steps` (indices `n`, each from `t_n` to `t_{n+1}`), growing the
/// window as the disturbance reaches further; stops at a non-finite state or a
/// disturbance at the far end.
fn advance<L: Law, G: Granules, const EVENTS: bool>(
    lc: (L, G),
    c: &Coeffs,
    state: &mut State,
    steps: std::ops::Range<u64>,
    (rec, account): (&mut Recorder, &mut Account),
) -> Result<(), SimError> {
    let mut win = Window::new(state.x.as_mut_slice(), state.u.as_mut_slice(), state.end);
    let len = win.x.len();
    for index in steps {
        let ctx = StepContext::new(*c, index);
        let s = step::step::<L, G, EVENTS>(lc, &ctx, &mut win, rec);
        let (done, t) = (index + 1, (index + 1) as f64 * c.h);
        if !s.is_finite() {
            let granule = first_non_finite(win.x, win.u) + 1;
            return Err(SimError::NonFinite {
                step: done,
                t,
                granule,
            });
        }
        account.dissipated_steps += account.full_step_loss * s;
        account.particle_steps += win.end as u64 + 1;
        if win.last_moved() {
            if win.end + 1 == len {
                return Err(SimError::FarEndMoved {
                    step: done,
                    t,
                    granule: len,
                });
            }
            win.end += 1;
        }
    }
    state.end = win.end;
    Ok(())
}

fn first_non_finite(x: &[f64], u: &[f64]) -> usize {
    x.iter()
        .zip(u)
        .position(|(a, b)| !a.is_finite() || !b.is_finite())
        .unwrap_or(0)
}
