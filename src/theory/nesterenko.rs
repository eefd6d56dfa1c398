//! Granules with n > 2 (spheres: n = 5/2): Nesterenko's solitary wave
//! -dx/dxi = A sin^{2/(n-2)}(alpha xi) on 0 <= alpha xi <= pi, its constants fixed by the
//! energy, its slow decay under weak friction, and the backscattering velocity of every
//! granule it leaves. Measuring these on simulated chains is left to other modules.

use super::special::{beta_fn, ln_gamma};
use super::{finite, non_negative, positive, TheoryError, TheoryResult};
use serde::Serialize;
use std::f64::consts::PI;

/// Hertz exponent check shared by every entry point: `eq:constants` needs n > 2.
fn hertz_n(n: f64) -> TheoryResult<f64> {
    finite("n", n)?;
    if n > 2.0 {
        Ok(n)
    } else {
        Err(TheoryError::OutOfRange {
            name: "n",
            value: n,
            allowed: "hertz exponent must be > 2 (n = 2 is the cylinder theory)",
        })
    }
}

/// Exponent of the integrals I(l) of `eq:int`, l > -1 (where int_0^pi sin^l converges).
fn wallis_l(l: f64) -> TheoryResult<f64> {
    finite("l", l)?;
    if l > -1.0 {
        Ok(l)
    } else {
        Err(TheoryError::OutOfRange {
            name: "l",
            value: l,
            allowed: "must be > -1",
        })
    }
}

/// I(l) = int_0^pi sin^l(theta) d theta in the Wallis form
/// sqrt(pi) Gamma((l+1)/2) / Gamma(l/2 + 1) = Beta(1/2, (l+1)/2) (`eq:int`). By Legendre's
/// duplication formula this equals the paper's printed 2^l Gamma^2((l+1)/2)/Gamma(l+1);
/// the Beta form is used because it does not overflow for large l (n close to 2).
pub fn wallis_integral(l: f64) -> TheoryResult<f64> {
    wallis_l(l)?;
    Ok(beta_fn(0.5, 0.5 * (l + 1.0)))
}

/// I(l) exactly as printed in `eq:int`: 2^l Gamma^2((l+1)/2) / Gamma(l+1) (direct Gamma
/// for l <= 160, where nothing overflows; logarithms of Gamma beyond). The printed form is
/// correct; it is kept to test that claim.
pub fn wallis_integral_printed(l: f64) -> TheoryResult<f64> {
    wallis_l(l)?;
    let h = 0.5 * (l + 1.0);
    if l <= 160.0 {
        let g = super::special::gamma_fn(h);
        Ok(2f64.powf(l) * g * g / super::special::gamma_fn(l + 1.0))
    } else {
        Ok((l * 2f64.ln() + 2.0 * ln_gamma(h) - ln_gamma(l + 1.0)).exp())
    }
}

/// m = 2/(n - 2), the power of the sine in `eq:soliton` (`eq:constants`).
pub fn nesterenko_m(n: f64) -> TheoryResult<f64> {
    hertz_n(n)?;
    Ok(2.0 / (n - 2.0))
}

/// alpha = sqrt(6 (n-2)^2 / (n (n-1))), the wave number of `eq:soliton` (`eq:constants`);
/// the pulse width is pi/alpha.
pub fn nesterenko_alpha(n: f64) -> TheoryResult<f64> {
    hertz_n(n)?;
    Ok((6.0 * (n - 2.0).powi(2) / (n * (n - 1.0))).sqrt())
}

/// c0 = sqrt(2/n) A0^{(n-2)/2}, the speed of the solitary wave of amplitude A0
/// (`eq:constants`).
pub fn nesterenko_c0(n: f64, a0: f64) -> TheoryResult<f64> {
    hertz_n(n)?;
    non_negative("a0", a0)?;
    Ok((2.0 / n).sqrt() * a0.powf(0.5 * (n - 2.0)))
}

/// K/U = n/2 from the generalised equipartition (virial) theorem, as used before
/// `eq:int` to split the energy.
pub fn virial_kinetic_potential_ratio(n: f64) -> TheoryResult<f64> {
    hertz_n(n)?;
    Ok(0.5 * n)
}

/// K/U of the sin^m profile itself, with K = (1/2) sum x'^2 and U = (1/n) sum (-dx/dk)^n
/// in the continuum limit: I(4/(n-2)) / I(2n/(n-2)) = 2n/(n+2) (`eq:int` recursion
/// I(l)/I(l+2) = (l+2)/(l+1)). It differs from the virial n/2 used before `eq:int`
/// (10/9 vs 5/4 at n = 5/2): the continuum wave is not an exact wave of the chain.
pub fn profile_kinetic_potential_ratio(n: f64) -> TheoryResult<f64> {
    hertz_n(n)?;
    Ok(2.0 * n / (n + 2.0))
}

/// Decay rates, in units of gamma, of the damped solitary wave (`eq:timedep` and the text
/// after it; `eq:sphback` for v_b).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DecayRates {
    /// Pulse energy: 2n/(n+2) (10/9 for spheres).
    pub energy: f64,
    /// Amplitude A(t) and backscattering velocity v_b: 2/(n+2) (4/9 for spheres).
    pub amplitude: f64,
    /// Pulse speed c(t): (n-2)/(n+2) (1/9 for spheres).
    pub speed: f64,
    /// Granule velocity c A: n/(n+2) (5/9 for spheres; the paper's "pulse velocity").
    pub granule_velocity: f64,
}

/// The decay rates of `eq:timedep` (with u = n/(n+2)) for Hertz exponent n > 2.
pub fn decay_rates(n: f64) -> TheoryResult<DecayRates> {
    hertz_n(n)?;
    Ok(DecayRates {
        energy: 2.0 * n / (n + 2.0),
        amplitude: 2.0 / (n + 2.0),
        speed: (n - 2.0) / (n + 2.0),
        granule_velocity: n / (n + 2.0),
    })
}

/// Energy decay rate 2n/(n+2) in units of gamma (text after `eq:timedep`).
pub fn energy_decay_rate(n: f64) -> TheoryResult<f64> {
    Ok(decay_rates(n)?.energy)
}

/// The constants of `eq:constants` with A0 fixed by the energy condition before `eq:int`
/// (`eq:numbers` for n = 5/2, E = 1/2).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct NesterenkoConstants {
    /// Hertz exponent n > 2.
    pub n: f64,
    /// Total energy E, all of it assumed in the wave.
    pub total_energy: f64,
    /// m = 2/(n-2).
    pub m: f64,
    /// alpha = sqrt(6(n-2)^2/(n(n-1))).
    pub alpha: f64,
    /// Pulse width pi/alpha, in granules.
    pub width: f64,
    /// Kinetic energy K = E n/(n+2) (virial K/U = n/2).
    pub kinetic_energy: f64,
    /// Amplitude A0 of -dx/dxi (the maximal overlap; paper 0.765 for n = 5/2).
    pub a0: f64,
    /// Pulse speed c0 = sqrt(2/n) A0^{(n-2)/2} (paper 0.836 for n = 5/2).
    pub c0: f64,
}

impl NesterenkoConstants {
    /// Solves K = c0^2 A0^2 I(4/(n-2)) / (2 alpha) = E n/(n+2) (text before `eq:int`) for
    /// A0. With c0^2 = (2/n) A0^{n-2} this is A0^n = n alpha K / I(4/(n-2)), taken in
    /// logarithms so that n -> 2+ and n -> infinity stay finite.
    pub fn new(n: f64, total_energy: f64) -> TheoryResult<Self> {
        hertz_n(n)?;
        positive("total_energy", total_energy)?;
        let m = nesterenko_m(n)?;
        let alpha = nesterenko_alpha(n)?;
        let kinetic = total_energy * n / (n + 2.0);
        let i_kin = wallis_integral(2.0 * m)?;
        let a0 = (((n * alpha * kinetic).ln() - i_kin.ln()) / n).exp();
        let c0 = nesterenko_c0(n, a0)?;
        Ok(Self {
            n,
            total_energy,
            m,
            alpha,
            width: PI / alpha,
            kinetic_energy: kinetic,
            a0,
            c0,
        })
    }

    /// A(t) = A0 e^{-2 gamma t/(n+2)} (`eq:timedep`).
    pub fn amplitude(&self, t: f64, gamma: f64) -> TheoryResult<f64> {
        let x = self.rate_arg(t, gamma)?;
        Ok(self.a0 * (-2.0 * x / (self.n + 2.0)).exp())
    }

    /// c(t) = c0 e^{-(n-2) gamma t/(n+2)} (`eq:timedep`).
    pub fn speed(&self, t: f64, gamma: f64) -> TheoryResult<f64> {
        let x = self.rate_arg(t, gamma)?;
        Ok(self.c0 * (-(self.n - 2.0) * x / (self.n + 2.0)).exp())
    }

    /// int_0^t c(t') dt' = c0 (n+2)/((n-2) gamma) (1 - e^{-(n-2) gamma t/(n+2)})
    /// (`eq:xinest` with u = n/(n+2)), written as c0 t (-expm1(-y))/y so that gamma -> 0
    /// gives c0 t without cancellation.
    pub fn distance(&self, t: f64, gamma: f64) -> TheoryResult<f64> {
        let x = self.rate_arg(t, gamma)?;
        let y = (self.n - 2.0) * x / (self.n + 2.0);
        let factor = if y == 0.0 { 1.0 } else { -(-y).exp_m1() / y };
        Ok(self.c0 * t * factor)
    }

    /// xi(k, t) = k - int_0^t c (`eq:xinest`, `eq:xiprime`).
    pub fn xi(&self, k: f64, t: f64, gamma: f64) -> TheoryResult<f64> {
        finite("k", k)?;
        Ok(k - self.distance(t, gamma)?)
    }

    /// k_max(t) = pi/(2 alpha) + int_0^t c, the granule at the crest (`eq:kmax`);
    /// gamma = 0 gives pi/(2 alpha) + c0 t.
    pub fn k_max(&self, t: f64, gamma: f64) -> TheoryResult<f64> {
        Ok(0.5 * self.width + self.distance(t, gamma)?)
    }

    /// The scaled pulse sin^{2/(n-2)}(alpha xi) on 0 <= alpha xi <= pi and 0 elsewhere
    /// (`eq:soliton`, `eq:with`): both -dx/dxi / A and x' / (c A). NaN in, NaN out.
    pub fn shape(&self, xi: f64) -> f64 {
        let phase = self.alpha * xi;
        if xi.is_nan() {
            f64::NAN
        } else if (0.0..=PI).contains(&phase) {
            // max(0): sin(pi) rounds to ~1e-16, possibly negative, under a fractional power.
            phase.sin().max(0.0).powf(self.m)
        } else {
            0.0
        }
    }

    /// Granule velocity x'(k, t) = c(t) A(t) sin^{2/(n-2)}(alpha xi(k, t)) inside the pulse,
    /// 0 outside (`eq:with`, velocity line before `eq:int` with `eq:timedep`).
    pub fn velocity(&self, k: f64, t: f64, gamma: f64) -> TheoryResult<f64> {
        let xi = self.xi(k, t, gamma)?;
        Ok(self.speed(t, gamma)? * self.amplitude(t, gamma)? * self.shape(xi))
    }

    /// Pulse energy E e^{-2n gamma t/(n+2)} (text after `eq:timedep`).
    pub fn energy(&self, t: f64, gamma: f64) -> TheoryResult<f64> {
        let x = self.rate_arg(t, gamma)?;
        Ok(self.total_energy * (-2.0 * self.n * x / (self.n + 2.0)).exp())
    }

    /// Forward momentum P = A(t) c(t) I(2/(n-2)) / alpha (line before `eq:sphback`).
    pub fn momentum(&self, t: f64, gamma: f64) -> TheoryResult<f64> {
        let i_m = wallis_integral(self.m)?;
        Ok(self.amplitude(t, gamma)? * self.speed(t, gamma)? * i_m / self.alpha)
    }

    /// v_b = -2 gamma A0 I(2/(n-2)) e^{-2 gamma t/(n+2)} / (alpha (n+2)) (`eq:sphback`):
    /// the velocity of the granule ejected at time t, from -P'/c + delta.
    pub fn backscatter_velocity(&self, t: f64, gamma: f64) -> TheoryResult<f64> {
        let i_m = wallis_integral(self.m)?;
        let a = self.amplitude(t, gamma)?;
        Ok(-2.0 * gamma * a * i_m / (self.alpha * (self.n + 2.0)))
    }

    /// gamma t after validating both (t >= 0, gamma >= 0), the argument of `eq:timedep`.
    fn rate_arg(&self, t: f64, gamma: f64) -> TheoryResult<f64> {
        non_negative("t", t)?;
        non_negative("gamma", gamma)?;
        Ok(gamma * t)
    }
}

/// sqrt(5/2) pi A0 / 6, the coefficient of gamma in `eq:vbhertz` (ledger id
/// theory.sph_vb_prefactor); equal to 2 I(4) / (alpha (n+2)) A0 at n = 5/2.
pub fn sph_vb_prefactor(a0: f64) -> TheoryResult<f64> {
    finite("a0", a0)?;
    Ok(2.5f64.sqrt() * PI * a0 / 6.0)
}

/// Spheres: v_b = -gamma sqrt(5/2) pi A0/6 e^{-4 gamma t/9} (`eq:vbhertz`).
pub fn sph_vb_hertz(gamma: f64, t: f64, a0: f64) -> TheoryResult<f64> {
    non_negative("gamma", gamma)?;
    non_negative("t", t)?;
    Ok(-gamma * sph_vb_prefactor(a0)? * (-4.0 * gamma * t / 9.0).exp())
}

/// Large-n limit v_b = -sqrt(2/3) pi gamma / n of `eq:sphback` (`eq:vb`), with error
/// O(log n / n^2); it assumes E = 1/2 only through A0 -> 1.
pub fn vb_large_n(n: f64, gamma: f64) -> TheoryResult<f64> {
    hertz_n(n)?;
    non_negative("gamma", gamma)?;
    Ok(-(2.0f64 / 3.0).sqrt() * PI * gamma / n)
}

/// The gamma that maximises |v_b| of `eq:sphback` at fixed t: |v_b| ~ gamma
/// e^{-2 gamma t/(n+2)} peaks at gamma = (n+2)/(2t) (A0 does not depend on gamma).
pub fn gamma_of_strongest_backscatter(n: f64, t: f64) -> TheoryResult<f64> {
    hertz_n(n)?;
    positive("t", t)?;
    Ok((n + 2.0) / (2.0 * t))
}
