//! The integration scheme, stated once for both kernels (`kernel`, portable,
//! and `simd`, AVX-512): the step context, the window of granules a step
//! updates, the update of one granule, and the synchronisation of velocities at
//! observation times.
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
//! `(1 - q^4)/2 * w^2` per granule, so a step returns `sum w^2` and the
//! dissipated work is bookkept exactly.
//!
//! Both kernels compute the same IEEE operations in the same order (separate
//! multiplies and adds, never fused), so their results agree to the last bit.
//!
//! The precursor ahead of the pulse decays through the smallest doubles at the
//! front of the window. There the arithmetic is flush-to-zero (`sim::ftz`):
//! every result below the smallest normal double (2.2e-308) becomes zero, so
//! the window grows only over granules whose motion is more than rounding, and
//! no subnormal is ever formed (each costs ~100 ns on x86). This is the rule
//! the simulator always followed, once through the processor's flush-to-zero
//! mode; done in the arithmetic it gives the same bits on every platform and
//! with either kernel. It applies to the last [`FRONT`] granules of the window:
//! behind them the values are normal and plain IEEE arithmetic gives the same
//! results, except for squares (`w^2` and the energies), which are taken only
//! of values whose square is normal. (In every figure run, results below the
//! smallest normal arise only at the last two granules of the window; the 124
//! figure runs give the same bits as under the processor's mode.)

use super::events::{opening, Crossing, StepEvents};
use super::ftz::{self, add, mul};
use super::law::Law;
use super::observe::Totals;

/// Granules per block of the kernels: one AVX-512 register of doubles.
pub const B: usize = 8;

/// The last `FRONT` granules of the window are computed in flush-to-zero
/// arithmetic; the kernels' block loops leave them (and the granules after the
/// last whole block) to [`scalar_tail`].
pub const FRONT: usize = 2;

/// Over the last `SQUARE_FRONT` granules of the window the kernels form `w^2`
/// only where it is normal (`ftz::square`): there the precursor's `w` passes
/// 2^-511, where a plain square would be subnormal and cost ~100 ns (in the
/// figure runs within about 300 granules of the end). Behind it `w` is larger
/// and a plain square is the same. Either way `sum w^2`, a sum that holds the
/// pulse's kinetic energy, has the same bits: this only keeps subnormals out
/// of the arithmetic.
pub const SQUARE_FRONT: usize = 512;

/// Whether the block starting at `k` lies behind the front of a window ending
/// at `end`, so that a kernel may take it in plain arithmetic.
#[inline(always)]
pub fn behind_front(k: usize, end: usize) -> bool {
    k + B + FRONT <= end + 1
}

/// The step coefficients of a run, fixed for all its steps.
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
    /// The friction coefficient.
    pub gamma: f64,
}

impl Coeffs {
    pub fn new(h: f64, gamma: f64) -> Self {
        let q = (-0.5 * gamma * h).exp();
        Coeffs {
            h,
            half_h: 0.5 * h,
            q,
            q2: q * q,
            gamma,
        }
    }
}

/// Everything a step needs besides the state: the run's coefficients, the
/// index `n` of the step (the one from `t_n` to `t_{n+1}`) and `t_n`.
#[derive(Clone, Copy, Debug)]
pub struct StepContext {
    pub coeffs: Coeffs,
    pub index: u64,
    pub t: f64,
}

impl StepContext {
    /// The context of step `index`, at `t_n = index h`.
    pub fn new(coeffs: Coeffs, index: u64) -> Self {
        StepContext {
            coeffs,
            index,
            t: index as f64 * coeffs.h,
        }
    }
}

/// The state a step updates: positions `x_n` and half-step velocities
/// `u_{n-1/2}` of the whole chain, of which only granules `0..=end` (0-based)
/// may be away from rest. Granules beyond `end` are at rest at x = 0 and stay
/// exactly so. (The per-granule parameters of a heterogeneous chain, masses,
/// contact prefactors or friction, would join the window as arrays beside `x`
/// and `u`, read by `granule` and the kernels' blocks; the step context stays
/// what all granules share.)
pub struct Window<'a> {
    pub x: &'a mut [f64],
    pub u: &'a mut [f64],
    pub end: usize,
}

impl<'a> Window<'a> {
    pub fn new(x: &'a mut [f64], u: &'a mut [f64], end: usize) -> Self {
        let w = Window { x, u, end };
        w.check();
        w
    }

    /// The window's invariants, which the vector kernel's pointer accesses rely on.
    #[inline]
    pub fn check(&self) {
        assert!(
            self.u.len() == self.x.len() && self.end < self.x.len(),
            "kernel: window out of range"
        );
    }

    /// Whether the last granule of the window has left rest (so the window must
    /// grow before the next step).
    #[inline]
    pub fn last_moved(&self) -> bool {
        self.x[self.end] != 0.0 || self.u[self.end] != 0.0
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

/// Where a kernel's block loop stopped: the first granule it left undone and
/// the force of the contact just before it.
#[derive(Clone, Copy, Debug)]
pub struct Carry {
    pub k: usize,
    pub g_prev: f64,
}

/// The arithmetic of an update: plain IEEE behind the front, flush-to-zero at
/// it. The update is written once, over `A: Arith`.
trait Arith {
    fn add(a: f64, b: f64) -> f64;
    fn mul(a: f64, b: f64) -> f64;
    fn force<L: Law>(law: L, d: f64) -> f64;
    fn potential<L: Law>(law: L, d: f64) -> f64;
    /// `v^2 / 2`.
    fn kinetic(v: f64) -> f64;
    #[inline(always)]
    fn sub(a: f64, b: f64) -> f64 {
        Self::add(a, -b)
    }
}

struct Plain;
struct Ftz;

impl Arith for Plain {
    #[inline(always)]
    fn add(a: f64, b: f64) -> f64 {
        a + b
    }
    #[inline(always)]
    fn mul(a: f64, b: f64) -> f64 {
        a * b
    }
    #[inline(always)]
    fn force<L: Law>(law: L, d: f64) -> f64 {
        law.force(d)
    }
    /// The energies' rule for negligible values, as in the blocks.
    #[inline(always)]
    fn potential<L: Law>(law: L, d: f64) -> f64 {
        law.energy_block(&[d])[0]
    }
    #[inline(always)]
    fn kinetic(v: f64) -> f64 {
        let v = ftz::above(v, KINETIC_MIN);
        0.5 * v * v
    }
}

impl Arith for Ftz {
    #[inline(always)]
    fn add(a: f64, b: f64) -> f64 {
        add(a, b)
    }
    #[inline(always)]
    fn mul(a: f64, b: f64) -> f64 {
        mul(a, b)
    }
    #[inline(always)]
    fn force<L: Law>(law: L, d: f64) -> f64 {
        law.force_ftz(d)
    }
    #[inline(always)]
    fn potential<L: Law>(law: L, d: f64) -> f64 {
        law.potential_ftz(d)
    }
    #[inline(always)]
    fn kinetic(v: f64) -> f64 {
        mul(mul(0.5, v), v)
    }
}

/// Whether granule `k` of a window ending at `end` is one of the last
/// [`FRONT`], which take flush-to-zero arithmetic.
#[inline(always)]
fn at_front(k: usize, end: usize) -> bool {
    k + FRONT > end
}

/// One granule `k` of a step after the blocks, in arithmetic `A`: updates
/// `u[k]`, `x[k]`, records its events, and returns its contact's force and `w`.
#[inline(always)]
fn granule<A: Arith, L: Law, const EVENTS: bool>(
    law: L,
    ctx: &StepContext,
    (x, u): (&mut [f64], &mut [f64]),
    (k, g_prev): (usize, f64),
    ev: &mut StepEvents,
) -> (f64, f64) {
    let c = &ctx.coeffs;
    let (d, g) = if k + 1 < x.len() {
        let d = A::sub(x[k], x[k + 1]);
        (d, A::force(law, d))
    } else {
        (0.0, 0.0)
    };
    let a = A::sub(g_prev, g);
    let ha = A::mul(c.half_h, a);
    let w = A::add(u[k], ha);
    if EVENTS && k + 1 < x.len() {
        let d_prev = A::sub(d, A::mul(c.h, A::sub(u[k], u[k + 1])));
        if d_prev > 0.0 && d <= 0.0 {
            let cross = Crossing { d_prev, d, w, a };
            ev.openings.push(opening(k, cross, ctx));
        }
    }
    if EVENTS {
        if let Some(t) = ev.tracker.as_mut() {
            t.track(k, w, ctx);
        }
    }
    let un = A::add(A::mul(c.q2, w), ha);
    u[k] = un;
    x[k] = A::add(x[k], A::mul(c.h, un));
    (g, w)
}

/// Granules `carry.k..=end` one by one, after the last block: plain arithmetic,
/// then flush-to-zero for the last [`FRONT`]. Shared by both kernels, so both
/// end a step identically. `acc` holds the blocks' `sum w^2` per lane; returns
/// the step's `sum w^2`. Its order is fixed: lane `j` sums the granules
/// `8i + j` of every whole block of eight in the window, then the lanes are
/// added in order, then the granules after the last whole block.
#[inline(always)]
pub fn scalar_tail<L: Law, const EVENTS: bool>(
    law: L,
    ctx: &StepContext,
    win: &mut Window,
    (carry, mut acc): (Carry, [f64; B]),
    ev: &mut StepEvents,
) -> f64 {
    let end = win.end;
    let whole_blocks = end / B * B;
    let Carry { mut k, mut g_prev } = carry;
    let mut tail = 0.0;
    while k <= end {
        let xu = (&mut *win.x, &mut *win.u);
        let (g, w) = if at_front(k, end) {
            granule::<Ftz, L, EVENTS>(law, ctx, xu, (k, g_prev), ev)
        } else {
            granule::<Plain, L, EVENTS>(law, ctx, xu, (k, g_prev), ev)
        };
        if k < whole_blocks {
            acc[k % B] += ftz::square(w);
        } else {
            tail += ftz::square(w);
        }
        g_prev = g;
        k += 1;
    }
    let mut s = 0.0;
    for lane in acc {
        s += lane;
    }
    s + tail
}

/// 2^-510: from here on a kinetic energy `v^2 / 2` is normal.
const KINETIC_MIN: f64 = f64::from_bits(513 << 52);

/// The chain synchronised at an observation time `t_n`, per granule (0 beyond
/// the window).
pub struct Synced {
    /// `v_n`.
    pub v: Vec<f64>,
    /// Energy of contact (k, k+1); 0 for the last granule, which has none.
    pub contact: Vec<f64>,
    /// Kinetic energy `v^2 / 2`.
    pub kinetic: Vec<f64>,
    /// `w^2`, for the friction work.
    w2: Vec<f64>,
}

impl Synced {
    pub fn zeros(len: usize) -> Self {
        Synced {
            v: vec![0.0; len],
            contact: vec![0.0; len],
            kinetic: vec![0.0; len],
            w2: vec![0.0; len],
        }
    }
}

/// Synchronises granules `0..=end`: `v_n = q (u_{n-1/2} + h/2 a_n)`, the same
/// `w` the next step computes, with each contact's and granule's energy, into
/// `out`; then forms the sums the standard observers need, each in granule
/// order from the first granule (so in the bits a pass per sum gives). The
/// front of the window is synchronised in flush-to-zero arithmetic, as the
/// step takes it. Returns `sum w^2` (for the friction work) and the sums.
pub fn synchronise<L: Law>(
    law: L,
    c: &Coeffs,
    (x, u): (&[f64], &[f64]),
    end: usize,
    out: &mut Synced,
) -> (f64, Totals) {
    #[cfg(target_arch = "x86_64")]
    if super::step::has_avx512() {
        // SAFETY: the CPU has the features; the code is the same, only the
        // compiler's choice of vector instructions differs (never fused).
        unsafe { synchronise_avx512(law, c, (x, u), end, out) };
        return sums(out, end);
    }
    synchronise_granules(law, c, (x, u), end, out);
    sums(out, end)
}

/// [`synchronise_granules`] compiled for AVX-512.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512dq")]
unsafe fn synchronise_avx512<L: Law>(
    law: L,
    c: &Coeffs,
    xu: (&[f64], &[f64]),
    end: usize,
    out: &mut Synced,
) {
    synchronise_granules(law, c, xu, end, out)
}

/// The per-granule part of [`synchronise`]: blocks behind the front, then the
/// front in flush-to-zero arithmetic.
#[inline(always)]
fn synchronise_granules<L: Law>(
    law: L,
    c: &Coeffs,
    (x, u): (&[f64], &[f64]),
    end: usize,
    out: &mut Synced,
) {
    let mut g_prev = 0.0;
    let mut k = 0;
    while behind_front(k, end) {
        g_prev = synchronise_block(law, c, (x, u), k, g_prev, out);
        k += B;
    }
    while k <= end {
        g_prev = if at_front(k, end) {
            synchronise_granule::<Ftz, L>(law, c, (x, u), (k, g_prev), out)
        } else {
            synchronise_granule::<Plain, L>(law, c, (x, u), (k, g_prev), out)
        };
        k += 1;
    }
}

/// Granule `k` after the blocks, in arithmetic `A`; returns its contact's
/// force.
#[inline(always)]
fn synchronise_granule<A: Arith, L: Law>(
    law: L,
    c: &Coeffs,
    (x, u): (&[f64], &[f64]),
    (k, g_prev): (usize, f64),
    out: &mut Synced,
) -> f64 {
    let (g, e) = if k + 1 < x.len() {
        let d = A::sub(x[k], x[k + 1]);
        (A::force(law, d), A::potential(law, d))
    } else {
        (0.0, 0.0)
    };
    let w = A::add(u[k], A::mul(c.half_h, A::sub(g_prev, g)));
    let v = A::mul(c.q, w);
    (out.v[k], out.contact[k]) = (v, e);
    out.kinetic[k] = A::kinetic(v);
    out.w2[k] = ftz::square(w);
    g
}

/// The block of granules `k..k+B` behind the front: returns the force of its
/// last contact.
#[inline(always)]
fn synchronise_block<L: Law>(
    law: L,
    c: &Coeffs,
    (x, u): (&[f64], &[f64]),
    k: usize,
    g_prev: f64,
    out: &mut Synced,
) -> f64 {
    let xs: &[f64; B + 1] = x[k..k + B + 1].try_into().expect("block");
    let us: &[f64; B] = u[k..k + B].try_into().expect("block");
    let d: [f64; B] = std::array::from_fn(|j| xs[j] - xs[j + 1]);
    let g = law.force_block(&d);
    let w: [f64; B] = std::array::from_fn(|j| {
        let gp = if j == 0 { g_prev } else { g[j - 1] };
        us[j] + c.half_h * (gp - g[j])
    });
    let v: [f64; B] = std::array::from_fn(|j| c.q * w[j]);
    out.contact[k..k + B].copy_from_slice(&law.energy_block(&d));
    out.v[k..k + B].copy_from_slice(&v);
    // Exact for |v| >= 2^-510, whose kinetic energy is normal; zero below
    // (such a term never changes an energy sum that holds the pulse's).
    let kinetic: [f64; B] = std::array::from_fn(|j| {
        let vj = ftz::above(v[j], KINETIC_MIN);
        0.5 * vj * vj
    });
    let w2: [f64; B] = std::array::from_fn(|j| ftz::square(w[j]));
    out.kinetic[k..k + B].copy_from_slice(&kinetic);
    out.w2[k..k + B].copy_from_slice(&w2);
    g[B - 1]
}

/// The sums over granules `0..=end` of what [`synchronise`] wrote.
fn sums(out: &Synced, end: usize) -> (f64, Totals) {
    let mut w2 = 0.0;
    // Iterator sums of f64 start from -0.0; these do the same.
    let mut t = Totals {
        kinetic: -0.0,
        potential: -0.0,
        momentum: -0.0,
        k_max: 0,
        v_max: f64::NEG_INFINITY,
    };
    let n = end + 1;
    let rows = out.w2[..n]
        .iter()
        .zip(&out.kinetic[..n])
        .zip(&out.contact[..n])
        .zip(&out.v[..n]);
    for (k, (((&ww, &kin), &e), &vk)) in rows.enumerate() {
        w2 += ww;
        t.kinetic += kin;
        t.potential += e;
        t.momentum += vk;
        if vk > t.v_max {
            t.v_max = vk;
            t.k_max = k;
        }
    }
    (w2, t)
}
