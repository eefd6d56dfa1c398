//! The hot loop: contact force laws and one leapfrog step of the whole chain, on
//! struct-of-arrays state. Scheduling, observation and errors are left to
//! `sim::run`; this file never allocates except to record a rare event.
//!
//! The scheme is velocity Verlet with the friction split off and solved exactly
//! (Strang splitting D(h/2) K(h/2) X(h) K(h/2) D(h/2), D the exact flow of
//! `v' = -gamma v`). It is symmetric, so second order in `h` including the
//! friction, and it keeps total momentum on the exact discrete law
//! `P_{n+1} = e^{-gamma h} P_n`, because internal forces cancel in pairs.
//! Merging each step's last D(h/2) K(h/2) with the next step's first pair gives
//! the leapfrog form stored here: with `u = u_{n-1/2}` and `a_n = a(x_n)`,
//!
//! ```text
//! w       = u + h/2 a_n            (= v_n / q, q = e^{-gamma h/2})
//! u'      = q^2 w + h/2 a_n        (= u_{n+1/2})
//! x_{n+1} = x_n + h u'
//! ```
//!
//! The kinetic energy the two half-damping steps remove in one step is
//! `(1 - q^4)/2 * w^2` per granule, so the kernel returns `sum w^2` and the
//! dissipated work is bookkept exactly.

/// A contact force law `g(d)` of the overlap `d = x_k - x_{k+1}`. The choice of
/// law is a type, so it is made once, outside the granule loop.
pub trait Law: Copy + Send + Sync {
    /// Force the contact exerts (pushing granule k back, k+1 forward).
    fn force(self, d: f64) -> f64;
    /// Energy stored in the contact.
    fn potential(self, d: f64) -> f64;
}

/// Hertz with n = 2 (cylinders): `g = max(d, 0)`.
#[derive(Clone, Copy, Debug)]
pub struct HertzLinear;
/// Hertz with n = 5/2 (spheres): `g = d sqrt(d)` for `d > 0`.
#[derive(Clone, Copy, Debug)]
pub struct HertzThreeHalves;
/// Hertz with n = 3: `g = d^2` for `d > 0`.
#[derive(Clone, Copy, Debug)]
pub struct HertzQuadratic;
/// Hertz with any other exponent: `g = d^(n-1)` for `d > 0`.
#[derive(Clone, Copy, Debug)]
pub struct HertzGeneral {
    pub n: f64,
}
/// Two-sided linear spring (`eq:discrete`): `g = d` for either sign.
#[derive(Clone, Copy, Debug)]
pub struct Harmonic;

impl Law for HertzLinear {
    #[inline(always)]
    fn force(self, d: f64) -> f64 {
        d.max(0.0)
    }
    fn potential(self, d: f64) -> f64 {
        let d = d.max(0.0);
        0.5 * d * d
    }
}
impl Law for HertzThreeHalves {
    #[inline(always)]
    fn force(self, d: f64) -> f64 {
        let d = d.max(0.0);
        d * d.sqrt()
    }
    fn potential(self, d: f64) -> f64 {
        let d = d.max(0.0);
        0.4 * d * d * d.sqrt()
    }
}
impl Law for HertzQuadratic {
    #[inline(always)]
    fn force(self, d: f64) -> f64 {
        let d = d.max(0.0);
        d * d
    }
    fn potential(self, d: f64) -> f64 {
        let d = d.max(0.0);
        d * d * d / 3.0
    }
}
impl Law for HertzGeneral {
    #[inline(always)]
    fn force(self, d: f64) -> f64 {
        d.max(0.0).powf(self.n - 1.0)
    }
    fn potential(self, d: f64) -> f64 {
        d.max(0.0).powf(self.n) / self.n
    }
}
impl Law for Harmonic {
    #[inline(always)]
    fn force(self, d: f64) -> f64 {
        d
    }
    fn potential(self, d: f64) -> f64 {
        0.5 * d * d
    }
}

/// Step coefficients, computed once per run.
#[derive(Clone, Copy, Debug)]
pub struct Coeffs {
    /// Time step h.
    pub h: f64,
    /// h / 2.
    pub half_h: f64,
    /// q = e^{-gamma h / 2}.
    pub q: f64,
    /// q^2 = e^{-gamma h}.
    pub q2: f64,
}

impl Coeffs {
    pub fn new(h: f64, gamma: f64) -> Self {
        let q = (-0.5 * gamma * h).exp();
        Coeffs {
            h,
            half_h: 0.5 * h,
            q,
            q2: q * q,
        }
    }
}

/// A contact opening: the overlap of contact (k, k+1) crossed from positive to
/// zero or below inside step `step` (between t_{step-1} and t_step).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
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
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Minimum {
    /// The granule, numbered from 1.
    pub granule: usize,
    pub t: f64,
    pub v: f64,
}

/// What the event-recording kernel records: contact openings and each
/// granule's first velocity minimum after its peak. Per-granule state is
/// struct-of-arrays, sized once per run.
#[derive(Debug, Default)]
pub struct Recorder {
    pub openings: Vec<Opening>,
    pub minima: Vec<Minimum>,
    /// w = v/q of the previous two steps, per granule.
    prev: Vec<f64>,
    prev2: Vec<f64>,
    /// 0: rising towards the peak, 1: falling towards the minimum, 2: done.
    phase: Vec<u8>,
}

impl Recorder {
    pub fn new(len: usize) -> Self {
        Recorder {
            openings: Vec::new(),
            minima: Vec::new(),
            prev: vec![0.0; len],
            prev2: vec![0.0; len],
            phase: vec![0; len],
        }
    }

    #[inline(always)]
    fn track(&mut self, k: usize, w: f64, c: &Coeffs, t_n: f64) {
        let (p1, p2) = (self.prev[k], self.prev2[k]);
        match self.phase[k] {
            0 if w < p1 => self.phase[k] = 1,
            1 if w > p1 => {
                self.phase[k] = 2;
                self.minima.push(vertex(k, p2, p1, w, c, t_n));
            }
            _ => {}
        }
        self.prev2[k] = p1;
        self.prev[k] = w;
    }
}

#[cold]
#[inline(never)]
fn vertex(k: usize, y0: f64, y1: f64, y2: f64, c: &Coeffs, t_n: f64) -> Minimum {
    let curv = y0 - 2.0 * y1 + y2;
    let (delta, y) = if curv > 0.0 {
        let d = (y0 - y2) / (2.0 * curv);
        (d, y1 - (y2 - y0) * (y2 - y0) / (8.0 * curv))
    } else {
        (0.0, y1)
    };
    Minimum {
        granule: k + 1,
        t: t_n - c.h + delta * c.h,
        v: c.q * y,
    }
}

/// One step of granules `0..=end` (0-based). Granules beyond `end` are at rest
/// at x = 0 and stay exactly so; `end + 1 < x.len()` is their first one.
/// `t_n` is the time of the current positions. Returns `sum w^2` over the updated
/// granules (see the module docs). With `EVENTS`, contact openings and
/// velocity minima go to `rec`.
#[inline(always)]
pub fn step<L: Law, const EVENTS: bool>(
    law: L,
    c: &Coeffs,
    x: &mut [f64],
    u: &mut [f64],
    end: usize,
    step_index: u64,
    t_n: f64,
    gamma: f64,
    rec: &mut Recorder,
) -> f64 {
    let len = x.len();
    assert!(u.len() == len && end < len, "kernel: window out of range");
    let (h, hh, q2) = (c.h, c.half_h, c.q2);
    let mut acc = [0.0f64; 4];
    let mut g_prev = 0.0f64;
    let mut k = 0usize;
    // Main part in blocks of four: all four overlaps are computed from the old
    // positions before any of the four granules moves, and the reduction runs in
    // four independent lanes, so the block vectorises without reassociation.
    while k + 4 <= end {
        let xs = &x[k..k + 5];
        let d = [xs[0] - xs[1], xs[1] - xs[2], xs[2] - xs[3], xs[3] - xs[4]];
        let g = [
            law.force(d[0]),
            law.force(d[1]),
            law.force(d[2]),
            law.force(d[3]),
        ];
        let a = [g_prev - g[0], g[0] - g[1], g[1] - g[2], g[2] - g[3]];
        let us = &u[k..k + 5];
        let w = [
            us[0] + hh * a[0],
            us[1] + hh * a[1],
            us[2] + hh * a[2],
            us[3] + hh * a[3],
        ];
        if EVENTS {
            for j in 0..4 {
                let d_prev = d[j] - h * (us[j] - us[j + 1]);
                if d_prev > 0.0 && d[j] <= 0.0 {
                    rec.openings.push(opening(
                        k + j,
                        d_prev,
                        d[j],
                        w[j],
                        a[j],
                        c,
                        step_index,
                        t_n,
                        gamma,
                    ));
                }
                rec.track(k + j, w[j], c, t_n);
            }
        }
        for j in 0..4 {
            acc[j] += w[j] * w[j];
            let un = q2 * w[j] + hh * a[j];
            u[k + j] = un;
            x[k + j] += h * un;
        }
        g_prev = g[3];
        k += 4;
    }
    let mut tail = 0.0;
    while k <= end {
        let g = if k + 1 < len {
            law.force(x[k] - x[k + 1])
        } else {
            0.0
        };
        let a = g_prev - g;
        let w = u[k] + hh * a;
        if EVENTS && k + 1 < len {
            let d = x[k] - x[k + 1];
            let d_prev = d - h * (u[k] - u[k + 1]);
            if d_prev > 0.0 && d <= 0.0 {
                rec.openings
                    .push(opening(k, d_prev, d, w, a, c, step_index, t_n, gamma));
            }
        }
        if EVENTS {
            rec.track(k, w, c, t_n);
        }
        tail += w * w;
        let un = q2 * w + hh * a;
        u[k] = un;
        x[k] += h * un;
        g_prev = g;
        k += 1;
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

#[cold]
#[inline(never)]
#[allow(clippy::too_many_arguments)]
fn opening(
    k: usize,
    d_prev: f64,
    d: f64,
    w: f64,
    a: f64,
    c: &Coeffs,
    step_index: u64,
    t_n: f64,
    gamma: f64,
) -> Opening {
    let theta = d_prev / (d_prev - d);
    let v_n = c.q * w;
    // Back from t_n to the crossing with the synchronised velocity and the full
    // acceleration at t_n: an O(h^2) error, as the scheme's own.
    let v = v_n - (1.0 - theta) * c.h * (a - gamma * v_n);
    Opening {
        granule: k + 1,
        step: step_index,
        t: t_n - (1.0 - theta) * c.h,
        v,
    }
}

/// Accelerations `a_k` from the positions of granules `0..=end` (0-based), for
/// synchronising velocities at observation times. Writes `a[0..=end]`.
pub fn accelerations<L: Law>(law: L, x: &[f64], end: usize, a: &mut [f64]) {
    let len = x.len();
    let mut g_prev = 0.0;
    for k in 0..=end {
        let g = if k + 1 < len {
            law.force(x[k] - x[k + 1])
        } else {
            0.0
        };
        a[k] = g_prev - g;
        g_prev = g;
    }
}
