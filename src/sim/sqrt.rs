//! The correctly rounded square root of eight lanes without `vsqrtpd`, for the
//! n = 5/2 force `d sqrt(d)` of the AVX-512 kernel (`sim::simd`): the same
//! bits as `f64::sqrt` (IEEE, rounded to nearest), which the portable kernel
//! uses, for every `x` in `[MIN, MAX]`. Behind a sphere pulse every contact
//! stays closed and every block needs its square roots; `vsqrtpd` on eight
//! lanes has a reciprocal throughput of about 20 cycles there, against some
//! 8 for the thirteen multiplies, fused multiply-adds and simple operations
//! of [`sqrt_in_range`], which share the FMA ports with the rest of the step.
//!
//! # The algorithm
//!
//! With `s = sqrt(x)`, `u = 2^-53`, all operations rounded to nearest except
//! the one marked RD (rounded down, by the instruction's own rounding mode):
//!
//! ```text
//! y0 = rsqrt14(x)                      y0 = (1 + eps) / s, |eps| < 2^-14
//! g0 = x y0,  hh = y0 / 2              (hh exact)
//! e  = fma(-g0, hh, 1/2)               one Goldschmidt step:
//! g1 = fma(g0, e, g0)                    g1 = s (1 + delta)
//! h1 = fma(hh, e, hh)                    h1 = (1 + eta) / (2 s)
//! r  = fma(-g1, g1, x)                 Newton's step on g1, with the
//! g  = RD(fma(r, h1, g1))                residual r = x - g1^2
//! n  = the double after g              (the integer bits of g plus one)
//! sqrt = n if fma(-g, n, x) > 0 else g (Tuckerman's test)
//! ```
//!
//! # Why it rounds correctly
//!
//! 1. *The first steps.* `vrsqrt14pd` has a relative error below 2^-14
//!    (Intel's specification; a test measures it). Writing each rounding as a
//!    factor `(1 + a)`, `|a| <= u`: `g0 = s (1+eps)(1+a0)`, and `e` is
//!    `(1 - (1+eps)^2 (1+a0)) / 2` rounded, so that
//!    `(1+eps)(1+e) = 1 - 3/2 eps^2 - 1/2 eps^3 + O(u)`. Hence
//!    `|delta|, |eta| <= 3/2 eps^2 + 3u < 1.51 * 2^-28` (each is that
//!    product with two or three more rounding factors).
//! 2. *Newton's step.* `r = -s^2 (2 delta + delta^2)(1 + theta)`,
//!    `|theta| <= u` (r is normal: a nonzero `x - g1^2` is a multiple of
//!    `ulp(g1)^2 >= 2^-1006` in the range, above 2^-1022). The fused
//!    `t = g1 + h1 r` is exact before its one rounding, and
//!    `t / s - 1 = -delta^2 / 2 - (eta + theta + eta theta) delta (1 + delta/2)`.
//!    With the bounds of 1: `t / s - 1 >= -(delta^2 / 2 + |eta| |delta| (1 + ...))
//!    >= -(1.14 + 2.29) * 2^-56 > -0.86 * 2^-54`, and
//!    `t / s - 1 <= (|eta| + 2u)^2 / 2 < 2^-55`.
//! 3. *Round down, then one neighbour.* `g = RD(t)` is the largest double
//!    `<= t`, `n` the next one, so `g <= t < n`.
//!    - `RN(s) >= g`: if `s >= g` by monotonicity; else `g - s <= t - s <
//!      2^-55 s`, less than half the gap below `g` (at least `2^-53 g`), so `g`
//!      is the double nearest `s`.
//!    - `RN(s) <= n`: `s <= t / (1 - 0.86 * 2^-54) < n (1 + 2^-54)`, and the
//!      gap above `n` exceeds `2^-53 n`, so `s` lies below the midpoint after `n`.
//!
//!    So `RN(s)` is `g` or `n`, and it is `n` exactly when `s` lies above
//!    their midpoint `g + U/2` (`U = n - g = ulp(g)`; the midpoint itself has
//!    54 significant bits, its square more than 53, so it is never `s`).
//! 4. *Tuckerman's test.* `s > g + U/2` iff `x > (g + U/2)^2 = g n + U^2/4`.
//!    `g` and `n` are multiples of `U`, and `x`, whose exponent is at least
//!    twice `g`'s less one, is a multiple of `U^2`; so is `x - g n`, which is
//!    therefore `> U^2/4` exactly when it is `> 0`. The fused `fma(-g, n, x)`
//!    rounds `x - g n` once, which keeps its sign: a nonzero value here is at
//!    least `U^2 >= 2^-1006` (normal, never rounded to zero) and an exact zero
//!    gives +0, which is not `> 0`.
//!
//! # The range
//!
//! [`MIN`] = 2^-900 and [`MAX`] = 2^900 keep every intermediate normal and
//! finite (`y0` within 2^-450..2^451, residuals at least 2^-1006), as the proof
//! needs, and keep subnormals, which cost ~100 ns each on x86, out of the
//! arithmetic. The kernel takes `vsqrtpd` for a block with a lane outside
//! (zeros, open contacts, the tiny overlaps at the very front, infinities and
//! NaN), so the force is the same function of `d` everywhere.

#![cfg(target_arch = "x86_64")]

use std::arch::x86_64::*;

/// 2^-900 and 2^900: the inputs [`sqrt_in_range`] is exact for.
pub const MIN: f64 = f64::from_bits((1023 - 900) << 52);
pub const MAX: f64 = f64::from_bits((1023 + 900) << 52);

/// The lanes whose `x` lies in `[MIN, MAX]` (NaN does not).
#[inline(always)]
pub unsafe fn in_range(x: __m512d) -> __mmask8 {
    let above = _mm512_cmp_pd_mask::<_CMP_GE_OQ>(x, _mm512_set1_pd(MIN));
    _mm512_mask_cmp_pd_mask::<_CMP_LE_OQ>(above, x, _mm512_set1_pd(MAX))
}

/// `sqrt(x)` rounded to nearest, lane by lane, for every `x` in
/// `[MIN, MAX]` (see the module's proof); other lanes get meaningless values.
#[inline(always)]
pub unsafe fn sqrt_in_range(x: __m512d) -> __m512d {
    let half = _mm512_set1_pd(0.5);
    let y0 = _mm512_rsqrt14_pd(x);
    let g0 = _mm512_mul_pd(x, y0);
    let hh = _mm512_mul_pd(half, y0);
    let e = _mm512_fnmadd_pd(g0, hh, half);
    let g1 = _mm512_fmadd_pd(g0, e, g0);
    let h1 = _mm512_fmadd_pd(hh, e, hh);
    let r = _mm512_fnmadd_pd(g1, g1, x);
    let g = _mm512_fmadd_round_pd::<{ _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC }>(r, h1, g1);
    let gi = _mm512_castpd_si512(g);
    let n = _mm512_castsi512_pd(_mm512_add_epi64(gi, _mm512_set1_epi64(1)));
    let up = _mm512_cmp_pd_mask::<_CMP_GT_OQ>(_mm512_fnmadd_pd(g, n, x), _mm512_setzero_pd());
    _mm512_mask_blend_pd(up, g, n)
}

/// [`sqrt_in_range`] of eight values, for the tests.
#[cfg(test)]
#[target_feature(enable = "avx512f,avx512dq")]
pub unsafe fn sqrt_lanes(x: &[f64; 8]) -> [f64; 8] {
    let mut out = [0.0; 8];
    _mm512_storeu_pd(out.as_mut_ptr(), sqrt_in_range(_mm512_loadu_pd(x.as_ptr())));
    out
}

/// `vrsqrt14pd` of eight values, for the test of its error bound.
#[cfg(test)]
#[target_feature(enable = "avx512f,avx512dq")]
pub unsafe fn rsqrt14_lanes(x: &[f64; 8]) -> [f64; 8] {
    let mut out = [0.0; 8];
    _mm512_storeu_pd(
        out.as_mut_ptr(),
        _mm512_rsqrt14_pd(_mm512_loadu_pd(x.as_ptr())),
    );
    out
}
