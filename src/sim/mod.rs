//! The chain simulator: `RunSpec -> Trace`, pure (no files, no plots, no
//! printing). It integrates `eq:motion_rescaled` (or the harmonic chain
//! `eq:discrete`) with the split velocity-Verlet scheme of [`kernel`], skips the
//! granules ahead of the disturbance exactly, and hands synchronised views to
//! observers at stop steps. What the records mean is left to `analysis/`.

pub mod kernel;
pub mod observe;
pub mod reference;
mod simd;
pub mod spec;

pub use kernel::{Minimum, Opening};
pub use observe::{EnergySeries, Observer, RunStats, Sample, Snapshot, Snapshots, Trace, View};
pub use spec::{ForceLaw, RunSpec, SimError};

use kernel::{
    Coeffs, Harmonic, HertzGeneral, HertzLinear, HertzQuadratic, HertzThreeHalves, Law, Recorder,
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
    simulate_unchecked(spec, progress)
}

/// [`simulate`] without validating `spec` first: only for tests of the run-time
/// checks (non-finite state, a moving far end), which validation would
/// otherwise never let a run reach.
#[doc(hidden)]
pub fn simulate_unchecked(spec: &RunSpec, progress: Option<Progress>) -> Result<Trace, SimError> {
    let mut energy = EnergySeries::default();
    let mut snaps = Snapshots::new(&spec.snapshot_times, spec.dt);
    let extra: Vec<u64> = snaps.steps().to_vec();
    let (stats, rec) = {
        let mut obs: [&mut dyn Observer; 2] = [&mut energy, &mut snaps];
        run_unvalidated(spec, &mut obs, &extra, progress)?
    };
    Ok(Trace {
        spec: spec.clone(),
        samples: energy.samples,
        snapshots: snaps.snapshots,
        openings: rec.openings,
        minima: rec.minima,
        stats,
    })
}

/// Run `spec`, calling every observer at each stop: every `sample_interval`
/// (flagged `is_sample`), at t = 0 and t_end, and at the steps in `extra_stops`.
/// Returns the work counts and what the event recorder saw (empty unless
/// `spec.record_events`).
pub fn run(
    spec: &RunSpec,
    observers: &mut [&mut dyn Observer],
    extra_stops: &[u64],
    progress: Option<Progress>,
) -> Result<(RunStats, Recorder), SimError> {
    spec.validate()?;
    run_unvalidated(spec, observers, extra_stops, progress)
}

fn run_unvalidated(
    spec: &RunSpec,
    observers: &mut [&mut dyn Observer],
    extra_stops: &[u64],
    progress: Option<Progress>,
) -> Result<(RunStats, Recorder), SimError> {
    let n = spec.n;
    match spec.law {
        spec::ForceLaw::Harmonic => drive(Harmonic, spec, observers, extra_stops, progress),
        spec::ForceLaw::Hertz if n == 2.0 => {
            drive(HertzLinear, spec, observers, extra_stops, progress)
        }
        spec::ForceLaw::Hertz if n == 2.5 => {
            drive(HertzThreeHalves, spec, observers, extra_stops, progress)
        }
        spec::ForceLaw::Hertz if n == 3.0 => {
            drive(HertzQuadratic, spec, observers, extra_stops, progress)
        }
        spec::ForceLaw::Hertz => drive(HertzGeneral { n }, spec, observers, extra_stops, progress),
    }
}

/// The steps at which observers are called, ascending and unique.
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

fn drive<L: Law>(
    law: L,
    spec: &RunSpec,
    observers: &mut [&mut dyn Observer],
    extra_stops: &[u64],
    progress: Option<Progress>,
) -> Result<(RunStats, Recorder), SimError> {
    if spec.record_events {
        drive_inner::<L, true>(law, spec, observers, extra_stops, progress)
    } else {
        drive_inner::<L, false>(law, spec, observers, extra_stops, progress)
    }
}

fn first_non_finite(x: &[f64], u: &[f64]) -> usize {
    x.iter()
        .zip(u)
        .position(|(a, b)| !a.is_finite() || !b.is_finite())
        .unwrap_or(0)
}

/// Flush-to-zero and denormals-are-zero for the duration of a run, on this
/// thread only. The precursor ahead of the pulse decays to the smallest
/// doubles; subnormal arithmetic there costs up to 2x, for values below 2e-308
/// that no observable can see. The mode is per thread and set the same way for
/// every run, so results stay deterministic and independent of the thread count.
pub(crate) struct FlushDenormals {
    #[cfg(target_arch = "x86_64")]
    saved: u32,
}

impl FlushDenormals {
    #[allow(deprecated)]
    pub(crate) fn new() -> Self {
        #[cfg(target_arch = "x86_64")]
        {
            use std::arch::x86_64::{_mm_getcsr, _mm_setcsr};
            // SAFETY: reading and writing MXCSR only changes this thread's
            // floating-point modes; 0x8040 sets FTZ (bit 15) and DAZ (bit 6).
            let saved = unsafe { _mm_getcsr() };
            unsafe { _mm_setcsr(saved | 0x8040) };
            FlushDenormals { saved }
        }
        #[cfg(not(target_arch = "x86_64"))]
        FlushDenormals {}
    }
}

impl Drop for FlushDenormals {
    #[allow(deprecated)]
    fn drop(&mut self) {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: restores the modes saved in `new`.
        unsafe {
            std::arch::x86_64::_mm_setcsr(self.saved)
        };
    }
}

fn drive_inner<L: Law, const EVENTS: bool>(
    law: L,
    spec: &RunSpec,
    observers: &mut [&mut dyn Observer],
    extra_stops: &[u64],
    progress: Option<Progress>,
) -> Result<(RunStats, Recorder), SimError> {
    let _modes = FlushDenormals::new();
    let len = spec.granules();
    let c = Coeffs::new(spec.dt, spec.gamma);
    // Cache-line aligned, so the vector kernel's blocks never straddle two lines.
    let mut xb = kernel::AlignedBuf::zeros(len);
    let mut ub = kernel::AlignedBuf::zeros(len);
    let (x, u) = (xb.as_mut_slice(), ub.as_mut_slice());
    let struck = spec.struck - 1;
    // Virtual u_{-1/2} chosen so that synchronising at t = 0 gives v0: no contact
    // is compressed at t = 0, so a_0 = 0 and v_0 = q u_{-1/2}.
    u[struck] = spec.v0 / c.q;
    let mut end = (struck + 1).min(len - 1);
    let (stops, stride) = stop_steps(spec, extra_stops);
    let total = spec.steps();
    let full_step_loss = 0.5 * (1.0 - c.q2 * c.q2);
    let half_step_loss = 0.5 * (1.0 - c.q2);
    let mut dissipated_steps = 0.0f64;
    let mut s0 = None;
    let mut rec = if EVENTS {
        Recorder::new(len, spec.record_minima)
    } else {
        Recorder::default()
    };
    let mut stats = RunStats::default();
    let mut v_sync = vec![0.0f64; len];
    let mut a_buf = vec![0.0f64; len];
    let mut contact = vec![0.0f64; len];
    let mut cur = 0u64;
    for &stop in &stops {
        while cur < stop {
            let t_n = cur as f64 * spec.dt;
            let s = kernel::step::<L, EVENTS>(law, &c, x, u, end, cur, t_n, spec.gamma, &mut rec);
            if !s.is_finite() {
                return Err(SimError::NonFinite {
                    step: cur + 1,
                    t: (cur + 1) as f64 * spec.dt,
                    granule: first_non_finite(x, u) + 1,
                });
            }
            dissipated_steps += full_step_loss * s;
            stats.particle_steps += end as u64 + 1;
            cur += 1;
            if x[end] != 0.0 || u[end] != 0.0 {
                if end + 1 == len {
                    return Err(SimError::FarEndMoved {
                        step: cur,
                        t: cur as f64 * spec.dt,
                        granule: len,
                    });
                }
                end += 1;
            }
        }
        // Synchronise: v_n = q (u_{n-1/2} + h/2 a_n).
        kernel::accelerations(law, x, end, &mut a_buf);
        let mut s_n = 0.0;
        for k in 0..=end {
            let w = u[k] + c.half_h * a_buf[k];
            s_n += w * w;
            v_sync[k] = c.q * w;
            contact[k] = if k + 1 < len {
                law.potential(x[k] - x[k + 1])
            } else {
                0.0
            };
        }
        let s0v = *s0.get_or_insert(s_n);
        // The first half-damping of step 0 acts before t = 0 on the virtual
        // velocity: its share (1-q^2)/2 S_0 is not work done in the run.
        let dissipated = dissipated_steps + half_step_loss * (s_n - s0v);
        let view = View {
            step: cur,
            t: cur as f64 * spec.dt,
            x,
            v: &v_sync,
            end,
            contact_energy: &contact,
            dissipated,
            is_sample: cur.is_multiple_of(stride) || cur == total,
        };
        for o in observers.iter_mut() {
            o.observe(&view);
        }
        if let Some(p) = progress {
            p(cur, total);
        }
    }
    stats.steps = total;
    stats.reached = end + 1;
    Ok((stats, rec))
}
