//! Special functions and quadrature used by the theory: thin wrappers over spec_math
//! (Ai, J_n, Gamma, Beta, zeta) and quadrature's tanh-sinh rule, plus Newton on Ai for
//! its first zero. The physics (which integrals, which constants) is left to the sibling
//! files; nothing here is a hand-written series.

use super::{finite, TheoryError, TheoryResult};

/// Absolute error asked of each tanh-sinh call. Why: every integrand in this module is
/// O(1) or smaller, so 1e-15 is at the level of double-precision rounding of the result.
pub const QUADRATURE_TARGET: f64 = 1e-15;

/// An error estimate above this is reported as non-convergence. Why: the rule stops at
/// about 350 evaluations; beyond 1e-12 the printed 3-4 digit values are still safe but a
/// silent loss of 3 orders of magnitude would mean the integrand was mis-prepared.
pub const QUADRATURE_ACCEPT: f64 = 1e-12;

/// Ai(x), the Airy function of the first kind, from spec_math (used by `eq:airy`).
pub fn airy_ai(x: f64) -> f64 {
    spec_math::cephes64::airy(x).0
}

/// Ai'(x), the derivative of the Airy function, from spec_math (used by `eq:airy` and by
/// the Newton step for its zero).
pub fn airy_ai_prime(x: f64) -> f64 {
    spec_math::cephes64::airy(x).1
}

/// The first (least negative) zero a_1 = -2.33810741... of Ai; 2^{1/3} xi_0 = a_1 in
/// `eq:normalization`. Newton on spec_math's `airy()`: Ai is concave with Ai' > 0 on
/// [a_1, 0], so Newton from x = -2.3 (inside that bracket's neighbourhood) converges
/// quadratically; spec_math has no Airy-zero routine.
pub fn airy_first_zero() -> f64 {
    let mut x = -2.3;
    for _ in 0..60 {
        let (ai, aip, _, _) = spec_math::cephes64::airy(x);
        let step = ai / aip;
        x -= step;
        // Why 4 eps: once the step is at rounding level the iterate only jitters.
        if step.abs() <= 4.0 * f64::EPSILON * x.abs() {
            break;
        }
    }
    x
}

/// J_order(x), Bessel function of the first kind and integer order, from spec_math's
/// `jv` (used by `eq:bessel` and `eq:besself`). Orders up to a few thousand agree with
/// puruspe to ~1e-14 absolute in the oscillatory region.
pub fn bessel_j(order: u32, x: f64) -> f64 {
    spec_math::cephes64::jv(f64::from(order), x)
}

/// Gamma(x), from spec_math (used by `eq:int`).
pub fn gamma_fn(x: f64) -> f64 {
    spec_math::cephes64::gamma(x)
}

/// ln |Gamma(x)|, from spec_math (used by `eq:int` in log form so that large l does not
/// overflow Gamma(l + 1)).
pub fn ln_gamma(x: f64) -> f64 {
    spec_math::cephes64::lgam(x)
}

/// Beta(a, b) = Gamma(a) Gamma(b) / Gamma(a + b), from spec_math, which switches to
/// logarithms for large arguments (used by `eq:int` in its Wallis form).
pub fn beta_fn(a: f64, b: f64) -> f64 {
    spec_math::cephes64::beta(a, b)
}

/// Riemann zeta(x) for x > 1, from spec_math's Hurwitz zeta at q = 1 (used for the
/// backscattered energy sum over k^{-5/3} after `eq:vsubb`).
pub fn riemann_zeta(x: f64) -> f64 {
    spec_math::cephes64::zeta(x, 1.0)
}

/// Integral of `f` over the finite interval [a, b] by tanh-sinh (helper for `eq:airy`,
/// `eq:normalization`, `eq:ntilde`, `eq:bessel`); `what` names the integral in errors.
pub fn integrate_finite<F: Fn(f64) -> f64>(
    what: &'static str,
    f: F,
    a: f64,
    b: f64,
) -> TheoryResult<f64> {
    finite("a", a)?;
    finite("b", b)?;
    if a == b {
        return Ok(0.0);
    }
    let out = quadrature::double_exponential::integrate(f, a, b, QUADRATURE_TARGET);
    if out.error_estimate.is_finite() && out.error_estimate <= QUADRATURE_ACCEPT {
        Ok(out.integral)
    } else {
        Err(TheoryError::Quadrature {
            what,
            estimate: out.error_estimate,
        })
    }
}

/// Integral of `f` over [a, b] split into pieces no longer than `max_piece` (helper for
/// `eq:bessel` and `eq:airy` left of xi_0). Why: the
/// tanh-sinh rule has a fixed budget of ~350 points, so an oscillatory integrand (J_n
/// over many periods, Ai^2 left of its first zero) must be cut into short pieces.
pub fn integrate_pieces<F: Fn(f64) -> f64>(
    what: &'static str,
    f: F,
    a: f64,
    b: f64,
    max_piece: f64,
) -> TheoryResult<f64> {
    finite("a", a)?;
    finite("b", b)?;
    finite("max_piece", max_piece)?;
    if max_piece <= 0.0 {
        return Err(TheoryError::OutOfRange {
            name: "max_piece",
            value: max_piece,
            allowed: "must be > 0",
        });
    }
    let pieces = ((b - a).abs() / max_piece).ceil().max(1.0);
    // Why a cap: more than ~1e7 pieces means a caller error, not a long integral.
    if pieces > 1e7 {
        return Err(TheoryError::OutOfRange {
            name: "max_piece",
            value: max_piece,
            allowed: "must give at most 1e7 pieces of [a, b]",
        });
    }
    let count = pieces as u64;
    let width = (b - a) / pieces;
    let mut total = 0.0;
    for i in 0..count {
        let lo = a + width * i as f64;
        let hi = if i + 1 == count { b } else { lo + width };
        total += integrate_finite(what, &f, lo, hi)?;
    }
    Ok(total)
}

/// Integral of `f` over [a, infinity) by tanh-sinh after the map y = a + s/(1 - s),
/// s in [0, 1), dy = ds/(1 - s)^2 (helper for `eq:airy`, `eq:normalization`,
/// `eq:ntilde`). `f` must decay faster than 1/y.
pub fn integrate_to_infinity<F: Fn(f64) -> f64>(
    what: &'static str,
    f: F,
    a: f64,
) -> TheoryResult<f64> {
    finite("a", a)?;
    integrate_finite(
        what,
        |s| {
            let rest = 1.0 - s;
            if rest <= 0.0 {
                // The endpoint y = infinity, where the integrand has decayed to zero.
                return 0.0;
            }
            let value = f(a + s / rest) / (rest * rest);
            // An overflowing 1/(1-s)^2 times an underflowed f is 0, not NaN.
            if value.is_finite() {
                value
            } else {
                0.0
            }
        },
        0.0,
        1.0,
    )
}
