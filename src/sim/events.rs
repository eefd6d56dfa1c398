//! Events the kernels record while they step: contact openings, each
//! granule's first velocity peak, and its first velocity minimum after that
//! peak. Both kernels detect them in the same arithmetic and hand each one to
//! [`Recorder`], so the records are the same, in the same order, whichever
//! kernel ran.

use serde::{Deserialize, Serialize};

use super::ftz::{add, div, mul, sub};
use super::scheme::{Coeffs, HeteroArrays, StepContext};

/// A contact opening: the overlap of contact (k, k+1) crossed from positive to
/// zero or below inside step `step` (between t_{step-1} and t_step).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Opening {
    /// The left granule of the contact, numbered from 1.
    pub granule: usize,
    /// The step at whose end the contact was found open.
    pub step: u64,
    /// The crossing time, by linear interpolation of the overlap (exact for the
    /// drift, along which positions are linear in time).
    pub t: f64,
    /// The left granule's velocity at the crossing time (second order).
    pub v: f64,
}

/// A granule's first velocity minimum after its velocity peak: the velocity it
/// keeps once the pulse has passed it (the second reading of "moment of
/// ejection"). Located inside the step by the parabola through the three
/// synchronised velocities around the minimum.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Minimum {
    /// The granule, numbered from 1.
    pub granule: usize,
    pub t: f64,
    pub v: f64,
}

/// A granule's first velocity peak: the velocity the pulse gives it and when
/// (what the binary collision approximation predicts, `theory::bca`). Located
/// inside the step by the parabola through the three synchronised velocities
/// around the peak; the struck granule's is its initial velocity at t = 0.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Peak {
    /// The granule, numbered from 1.
    pub granule: usize,
    pub t: f64,
    pub v: f64,
}

/// What a contact looked like in the step that found it open: the overlap at
/// the start of the step before (`d_prev`) and now (`d`), and the left
/// granule's `w = v/q` and net contact force now (its acceleration times its
/// mass).
#[derive(Clone, Copy, Debug)]
pub struct Crossing {
    pub d_prev: f64,
    pub d: f64,
    pub w: f64,
    pub a: f64,
}

/// Three successive values of a granule's `w = v/q`, the middle one the lowest:
/// the steps before last, last, and now.
#[derive(Clone, Copy, Debug)]
pub struct Dip {
    pub w2: f64,
    pub w1: f64,
    pub w0: f64,
}

/// A granule's own factors of the step, which the events need: `q_k`, the
/// friction rate `gamma_k / m_k` and `1 / m_k` (`None`: the uniform chain's
/// unit mass, so that no multiplication changes its bits).
#[derive(Clone, Copy, Debug)]
pub struct Own {
    pub q: f64,
    pub rate: f64,
    pub inv_mass: Option<f64>,
}

impl Own {
    /// Granule k's factors: the run's coefficients for the uniform chain,
    /// the arrays of a heterogeneous one.
    #[inline(always)]
    pub fn of(params: Option<&HeteroArrays>, c: &Coeffs, k: usize) -> Own {
        match params {
            None => Own {
                q: c.q,
                rate: c.gamma,
                inv_mass: None,
            },
            Some(p) => Own {
                q: p.q[k],
                rate: p.rate[k],
                inv_mass: Some(p.inv_mass[k]),
            },
        }
    }
}

/// What a run's event recording saw (empty unless `RunSpec::record_events`
/// or `RunSpec::record_peaks`).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Events {
    /// Every contact opening (re-openings included), in time order.
    pub openings: Vec<Opening>,
    /// Each granule's first velocity minimum after its peak, in time order.
    pub minima: Vec<Minimum>,
    /// Each granule's first velocity peak, in time order.
    pub peaks: Vec<Peak>,
}

/// What the event-recording kernels record, and the per-granule state they need
/// for it (struct of arrays, sized once per run).
#[derive(Debug, Default)]
pub struct Recorder {
    pub openings: OpeningLog,
    pub minima: Vec<Minimum>,
    pub peaks: Vec<Peak>,
    /// `w` of the last two steps, per granule: `history[i & 1]` holds the value
    /// of step `i`, so a step reads the other array and overwrites the older one
    /// (one load and one store per tracked granule).
    history: [Vec<f64>; 2],
    /// Per block of eight granules (bit j: granule 8b + j): still rising
    /// towards the velocity peak ...
    seek_peak: Vec<u8>,
    /// ... or falling towards the first minimum after it. Neither: done.
    seek_min: Vec<u8>,
    /// Per block of eight contacts (bit j: contact 8b + j): whether the
    /// contact may have been closed at the previous step, see
    /// [`OpenMargin`]; all set until a block's overlaps are first known.
    maybe_closed: Vec<u8>,
    /// `-tau`, the margin of `maybe_closed` ([`OpenMargin`]).
    neg_margin: f64,
    /// Whether velocities are tracked at all (for minima or peaks) ...
    minima_on: bool,
    /// ... and whether the peaks are recorded.
    peaks_on: bool,
}

/// What one step records to, borrowed from the recorder once per step so that
/// the kernels' loops hold plain slices.
pub struct StepEvents<'a> {
    pub openings: &'a mut OpeningLog,
    /// The recorder's `maybe_closed` bits: read and rewritten by the vector
    /// kernel's blocks, set by the granules it leaves to the scalar tail.
    pub maybe_closed: &'a mut [u8],
    /// `-tau` ([`OpenMargin`]).
    pub neg_margin: f64,
    /// `None` when minima are not tracked.
    pub tracker: Option<Tracker<'a>>,
}

/// The velocity-minimum state of one step.
pub struct Tracker<'a> {
    /// `w` of the step before (read) and of the step before that (overwritten
    /// with this step's).
    pub last: &'a [f64],
    pub older: &'a mut [f64],
    pub seek_peak: &'a mut [u8],
    pub seek_min: &'a mut [u8],
    pub minima: &'a mut Vec<Minimum>,
    /// `None` when peaks are not recorded.
    pub peaks: Option<&'a mut Vec<Peak>>,
}

impl Recorder {
    /// A recorder for a chain of `len` granules; `minima` turns on the
    /// velocity tracking and the minima, `peaks` the tracking and the peaks.
    /// It keeps every opening; see [`Recorder::keep_openings`].
    pub fn new(len: usize, minima: bool, peaks: bool) -> Self {
        let minima = minima || peaks;
        let blocks = len.div_ceil(8);
        let history = if minima {
            [vec![0.0; len], vec![0.0; len]]
        } else {
            [Vec::new(), Vec::new()]
        };
        Recorder {
            maybe_closed: vec![0xff; blocks],
            neg_margin: f64::NEG_INFINITY,
            minima_on: minima,
            peaks_on: peaks,
            openings: OpeningLog::every(len),
            minima: Vec::new(),
            peaks: Vec::new(),
            history,
            seek_peak: vec![if minima { 0xff } else { 0 }; blocks],
            seek_min: vec![0; blocks],
        }
    }

    /// Keeps only the first `per_contact` openings of each contact from now
    /// on (`None`: all).
    pub fn keep_openings(&mut self, per_contact: Option<u32>) {
        self.openings.limit = per_contact.unwrap_or(u32::MAX);
    }

    /// The events recorded.
    pub fn into_events(self) -> Events {
        Events {
            openings: self.openings.list,
            minima: self.minima,
            peaks: self.peaks,
        }
    }

    /// Sets the margin of the opening test's filter ([`OpenMargin`]): `tau`
    /// is at least 0 (the vector kernel relies on it; `OpenMargin::new` and
    /// `OFF` give such margins).
    pub fn set_open_margin(&mut self, margin: OpenMargin) {
        assert!(
            margin.tau >= 0.0,
            "opening filter: a margin below 0 or NaN ({})",
            margin.tau
        );
        self.neg_margin = -margin.tau;
    }

    /// What step `index` of a chain of `len` granules records to.
    pub fn for_step(&mut self, index: u64, len: usize) -> StepEvents<'_> {
        assert!(
            self.maybe_closed.is_empty() || self.maybe_closed.len() * 8 >= len,
            "kernel: recorder sized for another chain"
        );
        if !self.minima_on {
            return StepEvents {
                openings: &mut self.openings,
                maybe_closed: &mut self.maybe_closed,
                neg_margin: self.neg_margin,
                tracker: None,
            };
        }
        assert!(
            self.history[0].len() == len && self.seek_peak.len() * 8 >= len,
            "kernel: recorder sized for another chain"
        );
        let [even, odd] = &mut self.history;
        let (older, last) = if index & 1 == 0 {
            (even, odd)
        } else {
            (odd, even)
        };
        let tracker = Tracker {
            last,
            older,
            seek_peak: &mut self.seek_peak,
            seek_min: &mut self.seek_min,
            minima: &mut self.minima,
            peaks: if self.peaks_on {
                Some(&mut self.peaks)
            } else {
                None
            },
        };
        StepEvents {
            openings: &mut self.openings,
            maybe_closed: &mut self.maybe_closed,
            neg_margin: self.neg_margin,
            tracker: Some(tracker),
        }
    }
}

/// The contact openings a run records: every one, or each contact's first
/// `limit` (a reopening is recorded, or skipped, as it occurs, so the list
/// stays in time order either way).
#[derive(Debug, Default)]
pub struct OpeningLog {
    pub list: Vec<Opening>,
    /// Openings seen per contact (0-based left granule), counted up to the
    /// limit.
    counts: Vec<u32>,
    /// Per block of eight contacts (bit j: contact 8b + j): the contact has had
    /// its share, so its openings need not be looked for.
    exhausted: Vec<u8>,
    limit: u32,
}

impl OpeningLog {
    /// A log that keeps every opening, for a chain of `len` granules.
    fn every(len: usize) -> Self {
        OpeningLog {
            list: Vec::new(),
            counts: vec![0; len],
            exhausted: vec![0; len.div_ceil(8)],
            limit: u32::MAX,
        }
    }

    /// Records the opening of contact (k, k+1) that `make` computes, unless
    /// the contact has had its share; `make` runs only if it is kept.
    #[inline(always)]
    pub fn record(&mut self, k: usize, make: impl FnOnce() -> Opening) {
        if self.limit == u32::MAX {
            self.list.push(make());
            return;
        }
        let seen = &mut self.counts[k];
        if *seen < self.limit {
            *seen += 1;
            self.list.push(make());
            if *seen == self.limit {
                self.exhausted[k >> 3] |= 1 << (k & 7);
            }
        }
    }

    /// Whether the log holds the state of a chain of `len` granules.
    pub fn covers(&self, len: usize) -> bool {
        self.counts.len() == len && self.exhausted.len() * 8 >= len
    }

    /// The contacts of block `b` (bit j: contact 8b + j) that have had their
    /// share (none when every opening is kept).
    ///
    /// # Safety
    /// `b` must be a block of the chain the log was made for.
    #[inline(always)]
    pub unsafe fn exhausted_unchecked(&self, b: usize) -> u8 {
        *self.exhausted.get_unchecked(b)
    }
}

impl StepEvents<'_> {
    /// Marks contact `k` as possibly closed (for a granule the scalar tail
    /// steps, whose overlap the filter does not see).
    #[inline(always)]
    pub fn mark_maybe_closed(&mut self, k: usize) {
        self.maybe_closed[k >> 3] |= 1 << (k & 7);
    }
}

/// The margin `tau` of the filter in front of the vector kernel's opening
/// test. A contact (k, k+1) opens in step n when its overlap at t_{n-1},
/// reconstructed from the overlap `d` at t_n and the drift as
/// `d - h (u_k - u_{k+1})`, is positive and `d <= 0`. The reconstruction
/// differs from the overlap `d'` the step before computed from the positions
/// at t_{n-1} only by rounding. With `u = 2^-53`, `X'` the largest `|x|` at
/// t_{n-1} and t_n and `U` the larger `|u|` of the two granules: the drift of
/// either granule, `x + h u`, rounds by at most `u X'` each, the products
/// `h u` and the difference of velocities by `4 u h U` together, and `d`
/// itself (below `2 h U` in size when the test passes) by `2 u h U`; `d'`,
/// the difference of nearby positions, rounds by at most `u |d'|`. So a
/// passing test means `d' > -(2 u X' + 6 u h U)(1 + u)`, and an opening in
/// step n needs `d' > -tau` for any `tau` above that. The blocks keep that
/// bit per contact from the step before and skip the test where none is set:
/// the recorded openings are those of the test alone.
///
/// `tau = 2^-44 X` with `X = 4 t_end V + 1`: `V = sqrt(2 E0 / m_min)` bounds
/// every speed (no granule can take more than the initial energy E0;
/// friction only removes energy), so `X' <= t_end V <= X / 4` and
/// `h U <= X / 4`, and the bound above is at most `2u X = 2^-52 X`: the
/// margin is 2^8 times it. The driver checks the premise `|x| <= X / 2` at
/// every stop and turns the filter off (`tau = inf`: every block tested) if
/// it ever fails.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OpenMargin {
    pub tau: f64,
    /// `X`.
    pub position_bound: f64,
}

impl OpenMargin {
    /// The margin of a run lasting `t_end` from initial energy `energy`
    /// with smallest mass `min_mass`.
    pub fn new(t_end: f64, energy: f64, min_mass: f64) -> Self {
        let speed = (2.0 * energy / min_mass).sqrt();
        let position_bound = 4.0 * t_end * speed + 1.0;
        let tau = position_bound * 2f64.powi(-44);
        if tau.is_finite() {
            OpenMargin {
                tau,
                position_bound,
            }
        } else {
            OpenMargin::OFF
        }
    }

    /// No filter: every block is tested.
    pub const OFF: OpenMargin = OpenMargin {
        tau: f64::INFINITY,
        position_bound: f64::INFINITY,
    };

    /// This margin, or [`OpenMargin::OFF`] once positions reach
    /// `max_abs_x > X / 2`, outside the premise.
    pub fn checked(self, max_abs_x: f64) -> Self {
        if max_abs_x <= 0.5 * self.position_bound {
            self
        } else {
            OpenMargin::OFF
        }
    }
}

impl Tracker<'_> {
    /// One granule's step: `w` is its `w = v/q` now, `q` its `q_k`.
    #[inline(always)]
    pub fn track(&mut self, k: usize, w: f64, q: f64, ctx: &StepContext) {
        let (w1, w2) = (self.last[k], self.older[k]);
        let (b, bit) = (k >> 3, 1u8 << (k & 7));
        if self.seek_peak[b] & bit != 0 {
            if w < w1 {
                self.seek_peak[b] &= !bit;
                self.seek_min[b] |= bit;
                if let Some(peaks) = self.peaks.as_mut() {
                    peaks.push(peak(k, Dip { w2, w1, w0: w }, q, ctx));
                }
            }
        } else if self.seek_min[b] & bit != 0 && w > w1 {
            self.seek_min[b] &= !bit;
            self.minima.push(vertex(k, Dip { w2, w1, w0: w }, q, ctx));
        }
        self.older[k] = w;
    }
}

/// The time (from the start of the step before last, in steps) and value of
/// the extremum of the parabola through the three values of `dip`, if it
/// curves the way `curves` accepts; the middle value and 0 otherwise.
#[inline(always)]
fn parabola(dip: Dip, curves: fn(f64) -> bool) -> (f64, f64) {
    let Dip {
        w2: y0,
        w1: y1,
        w0: y2,
    } = dip;
    let curv = add(sub(y0, mul(2.0, y1)), y2);
    if curves(curv) {
        let d = div(sub(y0, y2), mul(2.0, curv));
        let rise = sub(y2, y0);
        (d, sub(y1, div(mul(rise, rise), mul(8.0, curv))))
    } else {
        (0.0, y1)
    }
}

/// The minimum of granule `k` (0-based) inside the last step, from the
/// parabola through its last three values; `q` is the granule's `q_k`.
/// (Flush-to-zero arithmetic, as the front of the window: events there
/// involve the smallest doubles.)
#[cold]
#[inline(never)]
pub fn vertex(k: usize, dip: Dip, q: f64, ctx: &StepContext) -> Minimum {
    let c = &ctx.coeffs;
    let (delta, y) = parabola(dip, |curv| curv > 0.0);
    Minimum {
        granule: k + 1,
        t: add(sub(ctx.t, c.h), mul(delta, c.h)),
        v: mul(q, y),
    }
}

/// The peak of granule `k` (0-based) inside the last step, as [`vertex`]
/// locates a minimum. A peak found in step 1 is the struck granule's initial
/// velocity at t = 0 (the value before it is no earlier velocity of the run).
#[cold]
#[inline(never)]
pub fn peak(k: usize, dip: Dip, q: f64, ctx: &StepContext) -> Peak {
    let c = &ctx.coeffs;
    let (delta, y) = if ctx.index == 1 {
        (0.0, dip.w1)
    } else {
        parabola(dip, |curv| curv < 0.0)
    };
    Peak {
        granule: k + 1,
        t: add(sub(ctx.t, c.h), mul(delta, c.h)),
        v: mul(q, y),
    }
}

/// The opening of contact (k, k+1) (k 0-based) found in this step, `own` the
/// left granule's factors (flush-to-zero arithmetic, as [`vertex`]).
#[cold]
#[inline(never)]
pub fn opening(k: usize, cross: Crossing, own: Own, ctx: &StepContext) -> Opening {
    let c = &ctx.coeffs;
    let Crossing { d_prev, d, w, a } = cross;
    let theta = div(d_prev, sub(d_prev, d));
    let v_n = mul(own.q, w);
    let acceleration = match own.inv_mass {
        None => a,
        Some(im) => mul(im, a),
    };
    // Back from t_n to the crossing with the synchronised velocity and the full
    // acceleration at t_n: an O(h^2) error, as the scheme's own.
    let back = mul(sub(1.0, theta), c.h);
    let v = sub(v_n, mul(back, sub(acceleration, mul(own.rate, v_n))));
    Opening {
        granule: k + 1,
        step: ctx.index,
        t: sub(ctx.t, back),
        v,
    }
}
