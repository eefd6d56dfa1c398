//! The linear (harmonic) chain x_k'' = x_{k+1} + x_{k-1} - 2 x_k (`eq:discrete`) and its
//! Bessel solutions, undamped (`eq:bessel`) and damped to leading order (`eq:besself`).
//! Simulating the linear chain to compare with these is left to the simulation modules.
//!
//! Boundary condition (checked in the tests by finite differences): `eq:bessel`,
//! x_k = int_0^t J_{2k-2}(2t') dt', satisfies `eq:discrete` for every k >= 2, but at k = 1
//! it satisfies x_1'' = 2 (x_2 - x_1), not the free-end equation x_1'' = x_2 - x_1. It is
//! the doubly infinite chain struck at granule 1 (equivalently, the mirror-symmetric chain
//! x_{2-k} = x_k), so granules k >= 1 carry only about half of the energy 1/2. The free-end
//! semi-infinite chain, which is what a simulated chain with an open end at k = 1 is, is
//! solved by the image sum x_k' = J_{2k-2}(2t) + J_{2k}(2t) = (2k - 1) J_{2k-1}(2t) / t:
//! see [`harmonic_free_end_velocity`].

use super::special::{bessel_j, integrate_pieces, ln_gamma};
use super::{non_negative, TheoryError, TheoryResult};

/// Bessel order 2k - 2 of `eq:bessel` for granule k >= 1 (numbered from the struck one).
fn order(k: u32) -> TheoryResult<u32> {
    if k == 0 || k > (u32::MAX / 2) {
        return Err(TheoryError::OutOfRange {
            name: "k",
            value: f64::from(k),
            allowed: "granule index must be >= 1 and < 2^31",
        });
    }
    Ok(2 * k - 2)
}

/// int_0^t J_m(2t') dt' (`eq:bessel`) by tanh-sinh on pieces of length 1 (shorter than the half period
/// pi/2 of J_m(2t')). The head [0, T] is skipped where |J_m(2t')| <= t'^m/m! bounds the
/// integral by T^{m+1}/(m+1)! <= 1e-20: a rigorous bound, not a truncated series, and it
/// saves most of the work for distant granules (m ~ 2t).
fn bessel_integral(m: u32, t: f64) -> TheoryResult<f64> {
    let mp1 = f64::from(m) + 1.0;
    let head = ((1e-20f64).ln() + ln_gamma(mp1 + 1.0)) / mp1;
    let start = head.exp().min(t);
    integrate_pieces(
        "int_0^t J_{2k-2}(2t') dt'",
        |s| bessel_j(m, 2.0 * s),
        start,
        t,
        1.0,
    )
}

/// Velocity x_k'(t) = J_{2k-2}(2t) of the solution `eq:bessel` (granule k >= 1, t >= 0).
pub fn harmonic_velocity(k: u32, t: f64) -> TheoryResult<f64> {
    let m = order(k)?;
    non_negative("t", t)?;
    Ok(bessel_j(m, 2.0 * t))
}

/// Displacement x_k(t) = int_0^t J_{2k-2}(2t') dt' of `eq:bessel`, by quadrature
/// (granule k >= 1, t >= 0). Solves `eq:discrete` for k >= 2; see the module note for k = 1.
pub fn harmonic_displacement(k: u32, t: f64) -> TheoryResult<f64> {
    let m = order(k)?;
    non_negative("t", t)?;
    bessel_integral(m, t)
}

/// Damped displacement x_k(t) = e^{-gamma t/2} int_0^t J_{2k-2}(2t') dt' (`eq:besself`,
/// leading order: it solves `eq:discretef` up to a residual -gamma^2 x_k/4).
pub fn harmonic_displacement_damped(k: u32, t: f64, gamma: f64) -> TheoryResult<f64> {
    non_negative("gamma", gamma)?;
    Ok((-0.5 * gamma * t).exp() * harmonic_displacement(k, t)?)
}

/// Time derivative of `eq:besself`: e^{-gamma t/2} [J_{2k-2}(2t) - (gamma/2) int_0^t J].
pub fn harmonic_velocity_damped(k: u32, t: f64, gamma: f64) -> TheoryResult<f64> {
    non_negative("gamma", gamma)?;
    let v = harmonic_velocity(k, t)?;
    let x = harmonic_displacement(k, t)?;
    Ok((-0.5 * gamma * t).exp() * (v - 0.5 * gamma * x))
}

/// Velocity of the free-end semi-infinite chain, `eq:discrete` for k >= 2 with
/// x_1'' = x_2 - x_1 at k = 1, x_k(0) = 0, x_1'(0) = 1: the image sum
/// J_{2k-2}(2t) + J_{2k}(2t) (mirror k <-> 1 - k). This is not printed in the paper; it is
/// the solution a simulated linear chain with an open end should be compared with.
pub fn harmonic_free_end_velocity(k: u32, t: f64) -> TheoryResult<f64> {
    let m = order(k)?;
    non_negative("t", t)?;
    Ok(bessel_j(m, 2.0 * t) + bessel_j(m + 2, 2.0 * t))
}

/// Displacement of the free-end semi-infinite chain (see [`harmonic_free_end_velocity`]):
/// int_0^t [J_{2k-2}(2t') + J_{2k}(2t')] dt', the sum of two `eq:bessel` terms.
pub fn harmonic_free_end_displacement(k: u32, t: f64) -> TheoryResult<f64> {
    let m = order(k)?;
    non_negative("t", t)?;
    Ok(bessel_integral(m, t)? + bessel_integral(m + 2, t)?)
}
