//! The contact force laws `g(d)` of the overlap `d = x_k - x_{k+1}`, and their
//! potentials. The choice of law is a type, so it is made once per run, outside
//! the granule loop; both kernels (`kernel`, `simd`) are generic over it.
//!
//! Each law is stated twice: in plain IEEE arithmetic (`force`, `potential`,
//! the definitions), and in the flush-to-zero arithmetic of `sim::ftz` that
//! the front of the window uses (`force_ftz`, `potential_ftz`, see
//! `sim::scheme`).

use super::ftz::{self, above, div, mul};
use super::spec::ForceLaw;

/// Which laws have a hand-vectorised kernel (see `sim::simd`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LawKind {
    Linear,
    ThreeHalves,
    Harmonic,
    Other,
}

/// A contact force law `g(d)` of the overlap `d = x_k - x_{k+1}`.
pub trait Law: Copy + Send + Sync {
    /// Which vector kernel computes this law, if any.
    const KIND: LawKind = LawKind::Other;
    /// Force the contact exerts (pushing granule k back, k+1 forward).
    fn force(self, d: f64) -> f64;
    /// Energy stored in the contact.
    fn potential(self, d: f64) -> f64;
    /// [`Law::force`] in flush-to-zero arithmetic.
    fn force_ftz(self, d: f64) -> f64;
    /// [`Law::potential`] in flush-to-zero arithmetic.
    fn potential_ftz(self, d: f64) -> f64;
    /// The force of a block of contacts; a law may skip work for a block whose
    /// contacts are all open (the result is the same: zero force).
    #[inline(always)]
    fn force_block<const N: usize>(self, d: &[f64; N]) -> [f64; N] {
        std::array::from_fn(|j| self.force(d[j]))
    }
    /// The energies of a block of contacts for the energy sums, without forming
    /// a subnormal: [`Law::potential_ftz`], except that a law may set an energy
    /// below about 1e-300 to zero outright (such a term never changes a sum of
    /// energies that holds the pulse's).
    #[inline(always)]
    fn energy_block<const N: usize>(self, d: &[f64; N]) -> [f64; N] {
        std::array::from_fn(|j| self.potential_ftz(d[j]))
    }
}

/// 2^-510: from here on an energy `d^2 / 2` is normal.
pub(super) const ENERGY_MIN_2: f64 = f64::from_bits(513 << 52);
/// 2^-400: from here on an energy `0.4 d^(5/2)` is normal (above 2^-1002).
pub(super) const ENERGY_MIN_5_2: f64 = f64::from_bits(623 << 52);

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
    fn force_ftz(self, d: f64) -> f64 {
        d.max(0.0)
    }
    fn potential_ftz(self, d: f64) -> f64 {
        let d = d.max(0.0);
        mul(mul(0.5, d), d)
    }
    /// Exact for `d >= 2^-510`, whose energy is normal; zero below.
    #[inline(always)]
    fn energy_block<const N: usize>(self, d: &[f64; N]) -> [f64; N] {
        std::array::from_fn(|j| {
            let d = above(d[j].max(0.0), ENERGY_MIN_2);
            0.5 * d * d
        })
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
    fn force_ftz(self, d: f64) -> f64 {
        let d = d.max(0.0);
        mul(d, d.sqrt())
    }
    fn potential_ftz(self, d: f64) -> f64 {
        let d = d.max(0.0);
        mul(mul(mul(0.4, d), d), d.sqrt())
    }
    /// Exact for `d >= 2^-400`; zero below (an energy below 2^-1000).
    #[inline(always)]
    fn energy_block<const N: usize>(self, d: &[f64; N]) -> [f64; N] {
        std::array::from_fn(|j| {
            let d = above(d[j].max(0.0), ENERGY_MIN_5_2);
            0.4 * d * d * d.sqrt()
        })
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
    fn force_ftz(self, d: f64) -> f64 {
        let d = d.max(0.0);
        mul(d, d)
    }
    fn potential_ftz(self, d: f64) -> f64 {
        let d = d.max(0.0);
        div(mul(mul(d, d), d), 3.0)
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
    fn force_ftz(self, d: f64) -> f64 {
        ftz::flush(d.max(0.0).powf(self.n - 1.0))
    }
    fn potential_ftz(self, d: f64) -> f64 {
        div(ftz::flush(d.max(0.0).powf(self.n)), self.n)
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
    fn force_ftz(self, d: f64) -> f64 {
        d
    }
    fn potential_ftz(self, d: f64) -> f64 {
        mul(mul(0.5, d), d)
    }
    /// Exact for `|d| >= 2^-510`; zero below.
    #[inline(always)]
    fn energy_block<const N: usize>(self, d: &[f64; N]) -> [f64; N] {
        std::array::from_fn(|j| {
            let d = above(d[j], ENERGY_MIN_2);
            0.5 * d * d
        })
    }
}

/// A computation generic over the force law, to be run with the law a run
/// names ([`with_law`]).
pub trait WithLaw {
    type Output;
    fn call<L: Law>(self, law: L) -> Self::Output;
}

/// Runs `f` with the law of `law` and exponent `n`: the specialised types for
/// n = 2, 5/2 and 3, [`HertzGeneral`] for any other exponent.
pub fn with_law<F: WithLaw>(law: ForceLaw, n: f64, f: F) -> F::Output {
    match law {
        ForceLaw::Harmonic => f.call(Harmonic),
        ForceLaw::Hertz if n == 2.0 => f.call(HertzLinear),
        ForceLaw::Hertz if n == 2.5 => f.call(HertzThreeHalves),
        ForceLaw::Hertz if n == 3.0 => f.call(HertzQuadratic),
        ForceLaw::Hertz => f.call(HertzGeneral { n }),
    }
}
