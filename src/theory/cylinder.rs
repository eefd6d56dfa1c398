//! Cylinders (n = 2): the Hinch & Saint-Jean pulse f(xi) = N int_xi^inf Ai^2(2^{1/3} y) dy,
//! its normalisation constants, the backscattering velocity with and without friction,
//! and the scale factors of the paper's collapse plots. Fitting these to simulated
//! chains, and choosing the shift s in xi, is left to the analysis modules.
//!
//! Normalisation (the paper's implicit assumption, made explicit here): the ansatz
//! `eq:assume` is x(k, t) = b f((k - t)/lambda) with b = t^{1/6} and lambda = t^{1/3}
//! exactly, no extra constants. Then b^2/lambda = 1, the pulse energy is N^2 int Ai^4
//! (`eq:normalization`), and the velocity is -(b/lambda) f'(xi) = N Ai^2(2^{1/3} xi)
//! t^{-1/6}. The factor 2^{1/3} inside Ai fixes lambda: with lambda = t^{1/3} the moving
//! frame equation x_tt - 2 x_{t nu} = x_{nu nu nu nu}/12 (the paper's `eq:wavehinchmove`
//! prints the mixed term without its factor 2) gives exactly `eq:fz2`, whose decaying
//! solution is Ai^2(2^{1/3} xi). The figure stages test this normalisation against
//! simulation.

use super::special::{
    airy_ai, airy_first_zero, integrate_pieces, integrate_to_infinity, riemann_zeta,
};
use super::{finite, non_negative, positive, TheoryResult};
use serde::Serialize;

/// 2^{1/3}, the argument scale of Ai in `eq:airy`.
pub const CBRT_2: f64 = 1.259_921_049_894_873_2;

/// xi_0 = a_1 / 2^{1/3}, where a_1 is the first zero of Ai (`eq:normalization`): the
/// rear edge of the pulse's leading lobe, below which the integrals are cut.
pub fn cyl_xi0() -> f64 {
    airy_first_zero() / CBRT_2
}

/// int_{xi_0}^inf Ai^2(2^{1/3} y) dy by tanh-sinh on the mapped half line (`eq:ntilde`):
/// the ratio N~/N, i.e. the forward momentum per unit N of the pulse.
pub fn cyl_ai2_integral() -> TheoryResult<f64> {
    integrate_to_infinity(
        "int Ai^2 from xi_0",
        |y| airy_ai(CBRT_2 * y).powi(2),
        cyl_xi0(),
    )
}

/// int_{xi_0}^inf Ai^4(2^{1/3} y) dy by tanh-sinh on the mapped half line
/// (`eq:normalization`): the pulse energy per unit N^2.
pub fn cyl_ai4_integral() -> TheoryResult<f64> {
    integrate_to_infinity(
        "int Ai^4 from xi_0",
        |y| airy_ai(CBRT_2 * y).powi(4),
        cyl_xi0(),
    )
}

/// The cylinder constants of `eq:normalization`, `eq:ntilde`, `eq:vsubb` and the energy
/// balance E = E_p + E_b that follows it, for a given total energy E.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CylinderConstants {
    /// Total energy E of the chain (1/2 for the unit impulse).
    pub total_energy: f64,
    /// xi_0 = a_1 / 2^{1/3}.
    pub xi0: f64,
    /// int_{xi_0}^inf Ai^2(2^{1/3} y) dy.
    pub ai2_integral: f64,
    /// int_{xi_0}^inf Ai^4(2^{1/3} y) dy.
    pub ai4_integral: f64,
    /// N / sqrt(E_p) = (int Ai^4)^{-1/2} (paper 3.533).
    pub n_over_sqrt_ep: f64,
    /// N~ / sqrt(E_p) = int Ai^2 / (int Ai^4)^{1/2} (paper 1.379).
    pub ntilde_over_sqrt_ep: f64,
    /// E_b / E_p = (1/2) (N~/6)^2 zeta(5/3) / E_p (paper 0.056); independent of E.
    pub backscatter_over_pulse_energy: f64,
    /// E_p / E = 1 / (1 + E_b/E_p) (paper 0.947).
    pub pulse_energy_fraction: f64,
    /// E_p for this total energy.
    pub pulse_energy: f64,
    /// N for this total energy (paper 2.431 at E = 1/2).
    pub n_norm: f64,
    /// N~ for this total energy (paper 0.949 at E = 1/2).
    pub n_tilde: f64,
    /// c = N~/6, the prefactor of the backscattering law v_b = -c k^{-5/6} (paper 0.158).
    pub c: f64,
}

impl CylinderConstants {
    /// Computes the constants of `eq:normalization`, `eq:ntilde` and the energy split after
    /// `eq:vsubb` for total energy `total_energy` (> 0). E_b sums the ejection energies
    /// (1/2) v_b(k)^2 over k = 1..inf, hence zeta(5/3).
    pub fn new(total_energy: f64) -> TheoryResult<Self> {
        positive("total_energy", total_energy)?;
        let xi0 = cyl_xi0();
        let ai2 = cyl_ai2_integral()?;
        let ai4 = cyl_ai4_integral()?;
        let n_over = 1.0 / ai4.sqrt();
        let nt_over = ai2 * n_over;
        let ratio = 0.5 * (nt_over / 6.0).powi(2) * riemann_zeta(5.0 / 3.0);
        let fraction = 1.0 / (1.0 + ratio);
        let ep = fraction * total_energy;
        let n_norm = n_over * ep.sqrt();
        let n_tilde = nt_over * ep.sqrt();
        Ok(Self {
            total_energy,
            xi0,
            ai2_integral: ai2,
            ai4_integral: ai4,
            n_over_sqrt_ep: n_over,
            ntilde_over_sqrt_ep: nt_over,
            backscatter_over_pulse_energy: ratio,
            pulse_energy_fraction: fraction,
            pulse_energy: ep,
            n_norm,
            n_tilde,
            c: n_tilde / 6.0,
        })
    }
}

/// The displacement profile f(xi) = N int_xi^inf Ai^2(2^{1/3} y) dy of `eq:airy`, by
/// quadrature. Left of xi_0 the integrand oscillates, so [xi, xi_0] is cut into pieces of
/// length <= 1/2, which hold at most ~1 period of Ai^2 for xi >= -30 (the tanh-sinh budget
/// of ~350 points resolves that easily).
pub fn cyl_profile(xi: f64, n_norm: f64) -> TheoryResult<f64> {
    finite("xi", xi)?;
    finite("n_norm", n_norm)?;
    let integrand = |y: f64| airy_ai(CBRT_2 * y).powi(2);
    let xi0 = cyl_xi0();
    let integral = if xi >= xi0 {
        integrate_to_infinity("profile f(xi)", integrand, xi)?
    } else {
        integrate_pieces("profile f(xi)", integrand, xi, xi0, 0.5)?
            + integrate_to_infinity("profile f(xi)", integrand, xi0)?
    };
    Ok(n_norm * integral)
}

/// f'(xi) = -N Ai^2(2^{1/3} xi), the derivative of `eq:airy`. NaN in, NaN out.
pub fn cyl_profile_derivative(xi: f64, n_norm: f64) -> f64 {
    -n_norm * airy_ai(CBRT_2 * xi).powi(2)
}

/// The scaled velocity N Ai^2(2^{1/3} xi) = -f'(xi) of `eq:airy`, which the collapse
/// figures plot against xi = (k - t - s)/t^{1/3}: with b = t^{1/6}, lambda = t^{1/3}
/// exactly (see the module note), x_k' t^{1/6} e^{gamma t/2} -> N Ai^2(2^{1/3} xi)
/// (`eq:velocityf`). NaN in, NaN out.
pub fn scaled_velocity_profile(xi: f64, n_norm: f64) -> f64 {
    n_norm * airy_ai(CBRT_2 * xi).powi(2)
}

/// The collapse abscissa xi = (k - t - shift)/t^{1/3} of the figures built on
/// `eq:assumef` (the paper uses shift = 0.25). Needs t > 0.
pub fn cyl_scaled_position(k: f64, t: f64, shift: f64) -> TheoryResult<f64> {
    finite("k", k)?;
    positive("t", t)?;
    finite("shift", shift)?;
    Ok((k - t - shift) / t.cbrt())
}

/// The factor t^{1/6} e^{gamma t/2} that turns a velocity x_k' into the ordinate of the
/// uncorrected collapse (`eq:velocityf` with b = t^{1/6}, lambda = t^{1/3}).
pub fn cyl_velocity_scale(t: f64, gamma: f64) -> TheoryResult<f64> {
    non_negative("t", t)?;
    non_negative("gamma", gamma)?;
    Ok(t.powf(1.0 / 6.0) * (0.5 * gamma * t).exp())
}

/// The factor lambda e^{gamma t/2} / b(t) with the corrected amplitude
/// b(t) = t^{1/6}(1 + 27 gamma^3 t) (text before fig:newscaling, in `eq:velocityf`):
/// t^{1/6} e^{gamma t/2} / (1 + 27 gamma^3 t).
pub fn cyl_corrected_velocity_scale(t: f64, gamma: f64) -> TheoryResult<f64> {
    let plain = cyl_velocity_scale(t, gamma)?;
    Ok(plain / (1.0 + 27.0 * gamma.powi(3) * t))
}

/// The empirical amplitude b(t) = t^{1/6}(1 + 27 gamma^3 t) that replaces b in
/// `eq:assumef` (a numerical finding of the paper, text before fig:newscaling).
pub fn cyl_amplitude_corrected(t: f64, gamma: f64) -> TheoryResult<f64> {
    non_negative("t", t)?;
    non_negative("gamma", gamma)?;
    Ok(t.powf(1.0 / 6.0) * (1.0 + 27.0 * gamma.powi(3) * t))
}

/// Total energy E(t) = E0 e^{-gamma t} of the damped cylinder chain (`eq:energy` with
/// b^2/lambda = 1).
pub fn cyl_energy(t: f64, gamma: f64, e0: f64) -> TheoryResult<f64> {
    non_negative("t", t)?;
    non_negative("gamma", gamma)?;
    finite("e0", e0)?;
    Ok(e0 * (-gamma * t).exp())
}

/// Frictionless ejection velocity v_b = -(N~/6) t^{-5/6} (`eq:vsubb`); with unit pulse
/// speed the granule ejected at time t is k = t. Needs t > 0.
pub fn cyl_vb_frictionless(t: f64, n_tilde: f64) -> TheoryResult<f64> {
    positive("t", t)?;
    finite("n_tilde", n_tilde)?;
    Ok(-(n_tilde / 6.0) * t.powf(-5.0 / 6.0))
}

/// Ejection velocity with friction, v_b = -(N~/6) e^{-gamma t/2} t^{-5/6} (1 + 3 gamma t)
/// (`eq:vfsubb`, as printed). Re-derived from P = N~ e^{-gamma t/2} b,
/// delta = -gamma N~ e^{-gamma t/2} b, b = t^{1/6}: v_b = -P' + delta gives the same
/// (1 + 3 gamma t), so there is no second, corrected version.
pub fn cyl_vb_friction(t: f64, gamma: f64, n_tilde: f64) -> TheoryResult<f64> {
    non_negative("gamma", gamma)?;
    let bare = cyl_vb_frictionless(t, n_tilde)?;
    Ok(bare * (-0.5 * gamma * t).exp() * (1.0 + 3.0 * gamma * t))
}

/// First-order form v_b = -(N~/6) t^{-5/6} (1 + (5/2) gamma t) (`eq:larger`): the
/// O(gamma t) expansion of `eq:vfsubb`, which is correct (the next term is
/// -(11/8)(gamma t)^2).
pub fn cyl_vb_first_order(t: f64, gamma: f64, n_tilde: f64) -> TheoryResult<f64> {
    non_negative("gamma", gamma)?;
    let bare = cyl_vb_frictionless(t, n_tilde)?;
    Ok(bare * (1.0 + 2.5 * gamma * t))
}
