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
/// Which laws have a hand-vectorised kernel (see `sim::simd`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LawKind {
    Linear,
    ThreeHalves,
    Harmonic,
    Other,
}

pub trait Law: Copy + Send + Sync {
    /// Which vector kernel computes this law, if any.
    const KIND: LawKind = LawKind::Other;
    /// Force the contact exerts (pushing granule k back, k+1 forward).
    fn force(self, d: f64) -> f64;
    /// Energy stored in the contact.
    fn potential(self, d: f64) -> f64;
    /// The force of a block of contacts; a law may skip work for a block whose
    /// contacts are all open (the result is the same: zero force).
    #[inline(always)]
    fn force_block<const N: usize>(self, d: &[f64; N]) -> [f64; N] {
        std::array::from_fn(|j| self.force(d[j]))
    }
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
    const KIND: LawKind = LawKind::Linear;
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
    const KIND: LawKind = LawKind::ThreeHalves;
    #[inline(always)]
    fn force(self, d: f64) -> f64 {
        let d = d.max(0.0);
        d * d.sqrt()
    }
    /// Skips the square roots when every contact of the block is open.
    #[inline(always)]
    fn force_block<const N: usize>(self, d: &[f64; N]) -> [f64; N] {
        if d.iter().all(|&x| x <= 0.0) {
            [0.0; N]
        } else {
            std::array::from_fn(|j| self.force(d[j]))
        }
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
    const KIND: LawKind = LawKind::Harmonic;
    #[inline(always)]
    fn force(self, d: f64) -> f64 {
        d
    }
    fn potential(self, d: f64) -> f64 {
        0.5 * d * d
    }
}

/// A zeroed buffer of doubles whose start is aligned to a 64-byte cache line,
/// so that the vector kernel's blocks of eight never straddle two lines.
pub struct AlignedBuf {
    chunks: Vec<Line>,
    len: usize,
}

#[derive(Clone, Copy)]
#[repr(C, align(64))]
struct Line([f64; 8]);

impl AlignedBuf {
    pub fn zeros(len: usize) -> Self {
        AlignedBuf {
            chunks: vec![Line([0.0; 8]); len.div_ceil(8)],
            len,
        }
    }
    pub fn as_slice(&self) -> &[f64] {
        // SAFETY: `chunks` holds at least `len` contiguous, initialised f64s
        // (`Line` is repr(C) over [f64; 8]).
        unsafe { std::slice::from_raw_parts(self.chunks.as_ptr() as *const f64, self.len) }
    }
    pub fn as_mut_slice(&mut self) -> &mut [f64] {
        // SAFETY: as in `as_slice`, and `&mut self` makes the borrow unique.
        unsafe { std::slice::from_raw_parts_mut(self.chunks.as_mut_ptr() as *mut f64, self.len) }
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
    pub(super) prev: Vec<f64>,
    pub(super) prev2: Vec<f64>,
    /// Per block of eight granules (bit j: granule 8b + j): still rising
    /// towards the velocity peak ...
    pub(super) seek_peak: Vec<u8>,
    /// ... or falling towards the first minimum after it. Neither: done.
    pub(super) seek_min: Vec<u8>,
    /// Whether minima are tracked at all.
    pub(super) minima_on: bool,
}

impl Recorder {
    /// A recorder for a chain of `len` granules; `minima` turns on the
    /// velocity-minimum tracking.
    pub fn new(len: usize, minima: bool) -> Self {
        Recorder {
            minima_on: minima,
            openings: Vec::new(),
            minima: Vec::new(),
            prev: vec![0.0; len],
            prev2: vec![0.0; len],
            seek_peak: vec![0xff; len.div_ceil(8)],
            seek_min: vec![0; len.div_ceil(8)],
        }
    }

    #[inline(always)]
    fn track(&mut self, k: usize, w: f64, c: &Coeffs, t_n: f64) {
        if !self.minima_on {
            return;
        }
        let (p1, p2) = (self.prev[k], self.prev2[k]);
        let (b, bit) = (k >> 3, 1u8 << (k & 7));
        if self.seek_peak[b] & bit != 0 {
            if w < p1 {
                self.seek_peak[b] &= !bit;
                self.seek_min[b] |= bit;
            }
        } else if self.seek_min[b] & bit != 0 && w > p1 {
            self.seek_min[b] &= !bit;
            self.minima.push(vertex(k, p2, p1, w, c, t_n));
        }
        self.prev2[k] = p1;
        self.prev[k] = w;
    }
}

#[cold]
#[inline(never)]
pub(super) fn vertex(k: usize, y0: f64, y1: f64, y2: f64, c: &Coeffs, t_n: f64) -> Minimum {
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

/// Granules per block of the main loop: one AVX-512 register of doubles.
const B: usize = 8;

/// One step of granules `0..=end` (0-based). Granules beyond `end` are at rest
/// at x = 0 and stay exactly so; `end + 1 < x.len()` is their first one.
/// `t_n` is the time of the current positions. Returns `sum w^2` over the updated
/// granules (see the module docs). With `EVENTS`, contact openings and
/// velocity minima go to `rec`.
///
/// On x86-64 with AVX-512, the laws with a vector form run the hand-vectorised
/// kernel of `sim::simd`, chosen at run time. It computes the same IEEE
/// operations in the same order (no fused multiply-add), so the results are
/// bit-identical on either path.
#[allow(clippy::too_many_arguments)]
#[inline]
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
    #[cfg(target_arch = "x86_64")]
    if L::KIND != LawKind::Other && has_avx512() {
        // SAFETY: the CPU supports the features the kernel is compiled for.
        return unsafe {
            super::simd::step_avx512::<L, EVENTS>(law, c, x, u, end, step_index, t_n, gamma, rec)
        };
    }
    step_body::<L, EVENTS>(law, c, x, u, end, step_index, t_n, gamma, rec)
}

/// Whether the AVX-512 kernel can run here (set GRANCHAIN_NO_AVX512 to force
/// the portable one, e.g. to compare them).
#[cfg(target_arch = "x86_64")]
pub fn has_avx512() -> bool {
    use std::sync::OnceLock;
    static HAS: OnceLock<bool> = OnceLock::new();
    *HAS.get_or_init(|| {
        std::env::var_os("GRANCHAIN_NO_AVX512").is_none()
            && std::is_x86_feature_detected!("avx512f")
            && std::is_x86_feature_detected!("avx512dq")
    })
}

/// The portable kernel, whatever the CPU (for tests comparing the two paths).
#[allow(clippy::too_many_arguments)]
pub fn step_portable<L: Law, const EVENTS: bool>(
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
    step_body::<L, EVENTS>(law, c, x, u, end, step_index, t_n, gamma, rec)
}

#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn step_body<L: Law, const EVENTS: bool>(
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
    let mut acc = [0.0f64; B];
    let mut g_prev = 0.0f64;
    let mut k = 0usize;
    // Main part in blocks of B: all B overlaps are computed from the old
    // positions before any of the B granules moves, and the reduction runs in
    // B independent lanes, so the block vectorises without reassociation.
    while k + B <= end {
        let xs: &[f64; B + 1] = x[k..k + B + 1].try_into().expect("block");
        let us: &[f64; B + 1] = u[k..k + B + 1].try_into().expect("block");
        let d: [f64; B] = std::array::from_fn(|j| xs[j] - xs[j + 1]);
        let g = law.force_block(&d);
        let a: [f64; B] = std::array::from_fn(|j| {
            if j == 0 {
                g_prev - g[0]
            } else {
                g[j - 1] - g[j]
            }
        });
        let w: [f64; B] = std::array::from_fn(|j| us[j] + hh * a[j]);
        if EVENTS {
            for j in 0..B {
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
        let un: [f64; B] = std::array::from_fn(|j| q2 * w[j] + hh * a[j]);
        for j in 0..B {
            acc[j] += w[j] * w[j];
        }
        let xo: [f64; B] = std::array::from_fn(|j| xs[j] + h * un[j]);
        u[k..k + B].copy_from_slice(&un);
        x[k..k + B].copy_from_slice(&xo);
        g_prev = g[B - 1];
        k += B;
    }
    let tail = scalar_tail::<L, EVENTS>(law, c, x, u, k, end, g_prev, step_index, t_n, gamma, rec);
    let mut s = 0.0;
    for lane in acc {
        s += lane;
    }
    s + tail
}

#[cold]
#[inline(never)]
#[allow(clippy::too_many_arguments)]
pub(super) fn opening(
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

/// Granules `k..=end` one by one (the part of the window after the last full
/// block), with `g_prev` the force of the contact just before `k`. Shared by
/// the portable and the vector kernel, so both end a step identically.
/// Returns their `sum w^2`.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(super) fn scalar_tail<L: Law, const EVENTS: bool>(
    law: L,
    c: &Coeffs,
    x: &mut [f64],
    u: &mut [f64],
    mut k: usize,
    end: usize,
    mut g_prev: f64,
    step_index: u64,
    t_n: f64,
    gamma: f64,
    rec: &mut Recorder,
) -> f64 {
    let len = x.len();
    let (h, hh, q2) = (c.h, c.half_h, c.q2);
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
    tail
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
