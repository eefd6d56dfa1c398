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

use super::events::{opening, Crossing, Own, StepEvents};
use super::ftz::{self, add, mul};
use super::law::{Law, LawKind};
use super::makeup::ChainArrays;
use super::observe::{Parts, Totals};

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

/// The per-granule factors of a heterogeneous chain's step (masses `m_k`,
/// contact prefactors `a_k`, friction coefficients `gamma_k`), formed once per
/// run. With them the leapfrog step of granule k is
///
/// ```text
/// F_k = a_k g(d_k)                       (contact (k, k+1))
/// w   = u + h/(2 m_k) (F_{k-1} - F_k)
/// u'  = q_k^2 w + h/(2 m_k) (F_{k-1} - F_k),   q_k = e^{-gamma_k h / (2 m_k)}
/// x' += h u'
/// ```
///
/// and the step removes the kinetic energy `m_k (1 - q_k^4)/2 w^2`. With
/// every m_k = a_k = 1 and gamma_k = gamma these are the uniform chain's
/// operations, bit for bit. The first four arrays are read by every step
/// (aligned, for the vector kernel's blocks), the rest only at observation
/// times and events.
pub struct HeteroArrays {
    /// `h / (2 m_k)`.
    pub half_h_over_mass: AlignedBuf,
    /// `a_k` of contact (k, k+1); 0 for the last granule, which has none.
    pub prefactor: AlignedBuf,
    /// `q_k^2 = e^{-gamma_k h / m_k}`.
    pub q2: AlignedBuf,
    /// `m_k (1 - q_k^4) / 2`: the share of `w^2` a step's damping removes.
    pub step_loss: AlignedBuf,
    /// `q_k`.
    pub q: Vec<f64>,
    pub mass: Vec<f64>,
    pub inv_mass: Vec<f64>,
    /// The friction rate `gamma_k / m_k`.
    pub rate: Vec<f64>,
    /// `m_k (1 - q_k^2) / 2`: the share of `w^2` one half-damping removes.
    pub half_loss: Vec<f64>,
}

impl HeteroArrays {
    /// The factors of the chain `arrays` at time step `h`, computed as the
    /// uniform chain's coefficients are (`Coeffs::new`).
    pub fn new(arrays: &ChainArrays, h: f64) -> Self {
        let len = arrays.masses.len();
        let half_h = 0.5 * h;
        let mut hh_m = AlignedBuf::zeros(len);
        let mut pre = AlignedBuf::zeros(len);
        let mut q2 = AlignedBuf::zeros(len);
        let mut loss = AlignedBuf::zeros(len);
        let mut out = HeteroArrays {
            half_h_over_mass: AlignedBuf::zeros(0),
            prefactor: AlignedBuf::zeros(0),
            q2: AlignedBuf::zeros(0),
            step_loss: AlignedBuf::zeros(0),
            q: Vec::with_capacity(len),
            mass: arrays.masses.clone(),
            inv_mass: Vec::with_capacity(len),
            rate: Vec::with_capacity(len),
            half_loss: Vec::with_capacity(len),
        };
        pre.as_mut_slice()[..len - 1].copy_from_slice(&arrays.prefactors);
        for (k, (&m, &gamma)) in arrays.masses.iter().zip(&arrays.gammas).enumerate() {
            let rate = gamma / m;
            let q = (-0.5 * rate * h).exp();
            let qq = q * q;
            hh_m.as_mut_slice()[k] = half_h / m;
            q2.as_mut_slice()[k] = qq;
            loss.as_mut_slice()[k] = 0.5 * (1.0 - qq * qq) * m;
            out.q.push(q);
            out.inv_mass.push(1.0 / m);
            out.rate.push(rate);
            out.half_loss.push(0.5 * (1.0 - qq) * m);
        }
        out.half_h_over_mass = hh_m;
        out.prefactor = pre;
        out.q2 = q2;
        out.step_loss = loss;
        out
    }

    /// The number of granules.
    pub fn granules(&self) -> usize {
        self.mass.len()
    }
}

/// `N` values of `buf` from index `k`.
#[inline(always)]
pub fn lanes_of<const N: usize>(buf: &AlignedBuf, k: usize) -> [f64; N] {
    buf.as_slice()[k..k + N].try_into().expect("block")
}

/// The chain's per-granule parameters as a step reads them: [`Uniform`],
/// the paper's chain, which reads none and computes exactly the operations
/// it always did, or `&HeteroArrays`. Every use asks `params()`, whose answer
/// is known at compile time for either type, so each kernel is compiled once
/// for each without a branch in its loops.
pub trait Granules: Copy + Send + Sync {
    /// Whether this is `&HeteroArrays` (for the vector kernel's loads).
    const HETERO: bool;
    fn params(&self) -> Option<&HeteroArrays>;
}

/// The uniform chain: unit masses and prefactors, one friction coefficient.
#[derive(Clone, Copy, Debug)]
pub struct Uniform;

impl Granules for Uniform {
    const HETERO: bool = false;
    #[inline(always)]
    fn params(&self) -> Option<&HeteroArrays> {
        None
    }
}

impl Granules for &HeteroArrays {
    const HETERO: bool = true;
    #[inline(always)]
    fn params(&self) -> Option<&HeteroArrays> {
        Some(self)
    }
}

/// The state a step updates: positions `x_n` and half-step velocities
/// `u_{n-1/2}` of the whole chain, of which only granules `0..=end` (0-based)
/// may be away from rest. Granules beyond `end` are at rest at x = 0 and stay
/// exactly so. (A heterogeneous chain's per-granule factors are read beside
/// them, [`HeteroArrays`]; the step context stays what all granules share.)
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

    /// [`Window::check`], and that a heterogeneous chain's factors are this
    /// chain's.
    #[inline]
    pub fn check_with<G: Granules>(&self, chain: &G) {
        self.check();
        if let Some(p) = chain.params() {
            assert!(
                p.granules() == self.x.len(),
                "kernel: chain parameters of another chain"
            );
        }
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

/// `f * x` in arithmetic `A`, or `x` itself for the uniform chain's unit
/// factor (`None`), which is thus never multiplied.
#[inline(always)]
fn times<A: Arith>(f: Option<f64>, x: f64) -> f64 {
    match f {
        None => x,
        Some(f) => A::mul(f, x),
    }
}

/// 2^-450: a heterogeneous chain's `w^2` enters its weighted sums only from
/// here on, so that the product with a weight (at least 2^-100, which
/// `gamma_k h` exceeds in any run of interest) stays normal. A smaller
/// `w^2` (below 2^-900) never changes a sum that holds the pulse's energy.
pub const WEIGHTED_SQUARE_MIN: f64 = f64::from_bits((1023 - 450) << 52);

/// `weight * w^2`, for `|w| >= 2^-450` (see [`WEIGHTED_SQUARE_MIN`]), else 0.
#[inline(always)]
pub fn weighted_square(weight: f64, w: f64) -> f64 {
    let v = ftz::above(w, WEIGHTED_SQUARE_MIN);
    weight * (v * v)
}

/// A granule's step factors: `h/(2 m_k)` and `q_k^2`.
#[inline(always)]
fn kick_and_damping<G: Granules>(chain: &G, c: &Coeffs, k: usize) -> (f64, f64) {
    match chain.params() {
        None => (c.half_h, c.q2),
        Some(p) => (p.half_h_over_mass.as_slice()[k], p.q2.as_slice()[k]),
    }
}

/// One granule `k` of a step after the blocks, in arithmetic `A`: updates
/// `u[k]`, `x[k]`, records its events, and returns its contact's force and `w`.
#[inline(always)]
fn granule<A: Arith, L: Law, G: Granules, const EVENTS: bool>(
    (law, chain): (L, G),
    ctx: &StepContext,
    (x, u): (&mut [f64], &mut [f64]),
    (k, g_prev): (usize, f64),
    ev: &mut StepEvents,
) -> (f64, f64) {
    let c = &ctx.coeffs;
    let p = chain.params();
    let (d, g) = if k + 1 < x.len() {
        let d = A::sub(x[k], x[k + 1]);
        let a_k = p.map(|p| p.prefactor.as_slice()[k]);
        (d, times::<A>(a_k, A::force(law, d)))
    } else {
        (0.0, 0.0)
    };
    let a = A::sub(g_prev, g);
    let (half_h, q2) = kick_and_damping(&chain, c, k);
    let ha = A::mul(half_h, a);
    let w = A::add(u[k], ha);
    if EVENTS && k + 1 < x.len() {
        ev.mark_maybe_closed(k);
        // Only an open contact can have opened: d_prev is formed for those.
        if d <= 0.0 {
            let d_prev = A::sub(d, A::mul(c.h, A::sub(u[k], u[k + 1])));
            if d_prev > 0.0 {
                let cross = Crossing { d_prev, d, w, a };
                ev.openings
                    .record(k, || opening(k, cross, Own::of(p, c, k), ctx));
            }
        }
    }
    if EVENTS {
        if let Some(t) = ev.tracker.as_mut() {
            t.track(k, w, Own::of(p, c, k).q, ctx);
        }
    }
    let un = A::add(A::mul(q2, w), ha);
    u[k] = un;
    x[k] = A::add(x[k], A::mul(c.h, un));
    (g, w)
}

/// Granules `carry.k..=end` one by one, after the last block: plain arithmetic,
/// then flush-to-zero for the last [`FRONT`]. Shared by both kernels, so both
/// end a step identically. `acc` holds the blocks' `sum w^2` per lane (with a
/// heterogeneous chain's weights `m_k (1 - q_k^4)/2`); returns the step's
/// sum. Its order is fixed: lane `j` sums the granules `8i + j` of every whole
/// block of eight in the window, then the lanes are added in order, then the
/// granules after the last whole block.
#[inline(always)]
pub fn scalar_tail<L: Law, G: Granules, const EVENTS: bool>(
    (law, chain): (L, G),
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
            granule::<Ftz, L, G, EVENTS>((law, chain), ctx, xu, (k, g_prev), ev)
        } else {
            granule::<Plain, L, G, EVENTS>((law, chain), ctx, xu, (k, g_prev), ev)
        };
        let ww = match chain.params() {
            None => ftz::square(w),
            Some(p) => weighted_square(p.step_loss.as_slice()[k], w),
        };
        if k < whole_blocks {
            acc[k % B] += ww;
        } else {
            tail += ww;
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
pub(super) const KINETIC_MIN: f64 = f64::from_bits(513 << 52);

/// The chain synchronised at an observation time `t_n`, per granule (0 beyond
/// the window).
pub struct Synced {
    /// `v_n`.
    pub v: Vec<f64>,
    /// Energy of contact (k, k+1); 0 for the last granule, which has none.
    pub contact: Vec<f64>,
    /// Kinetic energy `m v^2 / 2`.
    pub kinetic: Vec<f64>,
    /// `w^2` (with a heterogeneous chain's weights `m_k (1 - q_k^2)/2`), for
    /// the friction work.
    pub(super) w2: Vec<f64>,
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
/// step takes it. Returns `sum w^2` (for the friction work; weighted for a
/// heterogeneous chain, see [`Synced`]) and the sums.
pub fn synchronise<L: Law, G: Granules>(
    (law, chain): (L, G),
    c: &Coeffs,
    (x, u): (&[f64], &[f64]),
    end: usize,
    out: &mut Synced,
) -> (f64, Totals) {
    synchronise_any((law, chain), c, (x, u), end, out);
    sums(&chain, out, end)
}

/// The per-granule part of [`synchronise`], on the fastest path this CPU and
/// chain have; every path gives the same bits.
fn synchronise_any<L: Law, G: Granules>(
    (law, chain): (L, G),
    c: &Coeffs,
    (x, u): (&[f64], &[f64]),
    end: usize,
    out: &mut Synced,
) {
    #[cfg(target_arch = "x86_64")]
    if super::step::has_avx512() {
        if L::KIND != LawKind::Other && chain.params().is_none() {
            // SAFETY: the CPU has the features and the law a vector form; the
            // function checks the window against the arrays.
            let carry = unsafe { super::simd::synchronise_uniform::<L>(c, (x, u), end, out) };
            synchronise_front((law, chain), c, (x, u), (end, carry), out);
        } else {
            // SAFETY: the CPU has the features; the code is the same, only the
            // compiler's choice of vector instructions differs (never fused).
            unsafe { synchronise_avx512((law, chain), c, (x, u), end, out) };
        }
        return;
    }
    synchronise_granules((law, chain), c, (x, u), end, out);
}

/// [`synchronise_granules`] compiled for AVX-512.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512dq")]
unsafe fn synchronise_avx512<L: Law, G: Granules>(
    lc: (L, G),
    c: &Coeffs,
    xu: (&[f64], &[f64]),
    end: usize,
    out: &mut Synced,
) {
    synchronise_granules(lc, c, xu, end, out)
}

/// The per-granule part of [`synchronise`]: blocks behind the front, then the
/// front in flush-to-zero arithmetic.
#[inline(always)]
pub(super) fn synchronise_granules<L: Law, G: Granules>(
    lc: (L, G),
    c: &Coeffs,
    (x, u): (&[f64], &[f64]),
    end: usize,
    out: &mut Synced,
) {
    let mut g_prev = 0.0;
    let mut k = 0;
    while behind_front(k, end) {
        g_prev = match lc.1.params() {
            None => synchronise_block(lc.0, c, (x, u), k, g_prev, out),
            Some(p) => synchronise_block_hetero(lc.0, p, (x, u), k, g_prev, out),
        };
        k += B;
    }
    synchronise_front(lc, c, (x, u), (end, Carry { k, g_prev }), out);
}

/// The granules from `carry.k` to `end`, after the blocks: granule by
/// granule, the front in flush-to-zero arithmetic.
#[inline(always)]
fn synchronise_front<L: Law, G: Granules>(
    lc: (L, G),
    c: &Coeffs,
    (x, u): (&[f64], &[f64]),
    (end, carry): (usize, Carry),
    out: &mut Synced,
) {
    let Carry { mut k, mut g_prev } = carry;
    while k <= end {
        g_prev = if at_front(k, end) {
            synchronise_granule::<Ftz, L, G>(lc, c, (x, u), (k, g_prev), out)
        } else {
            synchronise_granule::<Plain, L, G>(lc, c, (x, u), (k, g_prev), out)
        };
        k += 1;
    }
}

/// Granule `k` after the blocks, in arithmetic `A`; returns its contact's
/// force.
#[inline(always)]
fn synchronise_granule<A: Arith, L: Law, G: Granules>(
    (law, chain): (L, G),
    c: &Coeffs,
    (x, u): (&[f64], &[f64]),
    (k, g_prev): (usize, f64),
    out: &mut Synced,
) -> f64 {
    let p = chain.params();
    let (g, e) = if k + 1 < x.len() {
        let d = A::sub(x[k], x[k + 1]);
        let a_k = p.map(|p| p.prefactor.as_slice()[k]);
        let (g, e) = (A::force(law, d), A::potential(law, d));
        (times::<A>(a_k, g), times::<A>(a_k, e))
    } else {
        (0.0, 0.0)
    };
    let (half_h, _) = kick_and_damping(&chain, c, k);
    let w = A::add(u[k], A::mul(half_h, A::sub(g_prev, g)));
    let v = A::mul(Own::of(p, c, k).q, w);
    (out.v[k], out.contact[k]) = (v, e);
    out.kinetic[k] = times::<A>(p.map(|p| p.mass[k]), A::kinetic(v));
    out.w2[k] = match p {
        None => ftz::square(w),
        Some(p) => weighted_square(p.half_loss[k], w),
    };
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

/// [`synchronise_block`] for a heterogeneous chain: the forces scaled by
/// the prefactors, the kicks by the masses, `q_k` per granule, and the
/// energies weighted (`a_k` for the contacts, `m_k` for the kinetic energy,
/// `m_k (1 - q_k^2)/2` for `w^2`).
#[inline(always)]
fn synchronise_block_hetero<L: Law>(
    law: L,
    p: &HeteroArrays,
    (x, u): (&[f64], &[f64]),
    k: usize,
    g_prev: f64,
    out: &mut Synced,
) -> f64 {
    let xs: &[f64; B + 1] = x[k..k + B + 1].try_into().expect("block");
    let us: &[f64; B] = u[k..k + B].try_into().expect("block");
    let pre: [f64; B] = lanes_of(&p.prefactor, k);
    let hh_m: [f64; B] = lanes_of(&p.half_h_over_mass, k);
    let d: [f64; B] = std::array::from_fn(|j| xs[j] - xs[j + 1]);
    let g0 = law.force_block(&d);
    let g: [f64; B] = std::array::from_fn(|j| pre[j] * g0[j]);
    let w: [f64; B] = std::array::from_fn(|j| {
        let gp = if j == 0 { g_prev } else { g[j - 1] };
        us[j] + hh_m[j] * (gp - g[j])
    });
    let e = law.energy_block(&d);
    for j in 0..B {
        let i = k + j;
        let v = p.q[i] * w[j];
        let vj = ftz::above(v, KINETIC_MIN);
        out.v[i] = v;
        out.contact[i] = pre[j] * e[j];
        out.kinetic[i] = p.mass[i] * (0.5 * vj * vj);
        out.w2[i] = weighted_square(p.half_loss[i], w[j]);
    }
    g[B - 1]
}

/// The sums over granules `0..=end` of what [`synchronise`] wrote (the
/// momentum `sum m_k v_k`), and `sum w^2`.
fn sums<G: Granules>(chain: &G, out: &Synced, end: usize) -> (f64, Totals) {
    let parts = Parts {
        v: &out.v,
        kinetic: &out.kinetic,
        contact: &out.contact,
        mass: chain.params().map(|p| &p.mass[..]),
        extra: Some(&out.w2),
        end,
    };
    parts.totals()
}
