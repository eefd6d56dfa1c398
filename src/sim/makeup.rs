//! The chain's make-up: the mass `m_k` of every granule, the prefactor `a_k`
//! of every contact (potential `a_k d^n / n`) and the friction coefficient
//! `gamma_k` of every granule (friction force `-gamma_k x_k'`), given by
//! presets (docs/model.md, "Heterogeneous chains"):
//!
//! - masses: uniform (the paper's chain, the default), a mass taper
//!   `m_k = r^(k-1)`, a radius taper `R_k = r^(k-1)`, `m_k = R_k^3`,
//!   `a_k = sqrt(2 R_k R_{k+1} / (R_k + R_{k+1}))`, or random masses i.i.d.
//!   uniform in `[1 - sigma, 1 + sigma]` with the struck granule at mass 1;
//!   for the tapers `r = 1 - q` is forward (lighter granules ahead) and
//!   `r = 1 + q` backward;
//! - friction: uniform (`gamma_k = gamma`) or random,
//!   `gamma_k = gamma (1 + sigma xi_k)` with `xi_k` uniform in `[-1, 1]`,
//!   combinable with any mass profile.
//!
//! Masses are relative to granule 1 (`m_1 = 1` in the tapers); the struck
//! granule, if not granule 1, has the mass its profile gives it, and the
//! initial energy is `m_struck v0^2 / 2`.
//!
//! Random chains come from ChaCha20 (the `chacha20` crate) keyed by the
//! chain's seed, one stream for the masses and one for the friction; each
//! variate is formed here from a raw `u64` (its top 53 bits), so that no
//! change of a distribution algorithm can move it, and granule k's value
//! depends only on the seed and k (not on the chain's length). Tapers are
//! formed by repeated multiplication, so every array has the same bits on
//! every platform.

use chacha20::rand_core::{Rng, SeedableRng};
use chacha20::ChaCha20Rng;
use serde::{Deserialize, Serialize};

use super::spec::{invalid, invalid_count, num, SimError};

/// Which way a taper runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Direction {
    /// `r = 1 - q`: lighter (smaller) granules ahead.
    Forward,
    /// `r = 1 + q`: heavier (larger) granules ahead.
    Backward,
}

/// The masses (and, for the radius taper, the contact prefactors) of a chain.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(tag = "profile", rename_all = "kebab-case", deny_unknown_fields)]
pub enum MassProfile {
    /// Every `m_k = 1`, every `a_k = 1`: the paper's chain.
    #[default]
    Uniform,
    /// `m_k = r^(k-1)`, every `a_k = 1`.
    MassTaper { direction: Direction, q: f64 },
    /// `R_k = r^(k-1)`, `m_k = R_k^3`, `a_k = sqrt(2 R_k R_{k+1} / (R_k + R_{k+1}))`
    /// (the Hertz prefactor of two spheres, 1 for unit radii).
    RadiusTaper { direction: Direction, q: f64 },
    /// `m_k` i.i.d. uniform in `[1 - sigma, 1 + sigma]`, the struck granule 1;
    /// every `a_k = 1`.
    Random { sigma: f64 },
}

/// The friction coefficients of a chain's granules.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(tag = "profile", rename_all = "kebab-case", deny_unknown_fields)]
pub enum FrictionProfile {
    /// Every `gamma_k = gamma`.
    #[default]
    Uniform,
    /// `gamma_k = gamma (1 + sigma xi_k)`, `xi_k` i.i.d. uniform in `[-1, 1]`.
    Random { sigma: f64 },
}

/// The chain's make-up (see the module note). The default is the uniform
/// chain, which a run spec does not serialise at all, so that a uniform spec
/// reads and hashes exactly as before heterogeneous chains existed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct ChainMakeup {
    #[serde(default, skip_serializing_if = "MassProfile::is_uniform")]
    pub masses: MassProfile,
    #[serde(default, skip_serializing_if = "FrictionProfile::is_uniform")]
    pub friction: FrictionProfile,
    /// The seed of the random profiles (required by them, refused without one).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
}

/// A chain's per-granule parameters: `masses[k]` and `gammas[k]` for granule
/// k + 1, `prefactors[k]` for the contact between granules k + 1 and k + 2
/// (one fewer than granules), as `theory::bca::Chain` takes them.
#[derive(Debug, Clone, PartialEq)]
pub struct ChainArrays {
    pub masses: Vec<f64>,
    pub prefactors: Vec<f64>,
    pub gammas: Vec<f64>,
}

/// log2 of the largest and smallest masses a chain may have: within these
/// every mass, its inverse and the step's per-granule factors are normal
/// doubles.
const MASS_LOG2_LIMIT: f64 = 1000.0;

/// The stream of the masses and of the friction coefficients in a seeded
/// generator.
const MASS_STREAM: u64 = 0;
const FRICTION_STREAM: u64 = 1;

impl MassProfile {
    pub fn is_uniform(&self) -> bool {
        *self == MassProfile::Uniform
    }

    /// The taper's ratio r and the power of R_k that the mass is (1 for the
    /// mass taper, 3 for the radius taper); `None` for the other profiles.
    fn taper(&self) -> Option<(f64, f64)> {
        let ratio = |direction: Direction, q: f64| match direction {
            Direction::Forward => 1.0 - q,
            Direction::Backward => 1.0 + q,
        };
        match *self {
            MassProfile::MassTaper { direction, q } => Some((ratio(direction, q), 1.0)),
            MassProfile::RadiusTaper { direction, q } => Some((ratio(direction, q), 3.0)),
            _ => None,
        }
    }
}

impl FrictionProfile {
    pub fn is_uniform(&self) -> bool {
        *self == FrictionProfile::Uniform
    }
}

/// The generator of one random profile: ChaCha20 keyed by the seed (its
/// eight bytes little-endian, the rest of the key zero), on its own stream.
fn generator(seed: u64, stream: u64) -> ChaCha20Rng {
    let mut key = [0u8; 32];
    key[..8].copy_from_slice(&seed.to_le_bytes());
    let mut rng = ChaCha20Rng::from_seed(key);
    rng.set_stream(stream);
    rng
}

/// A variate uniform in `[-1, 1)` from a raw `u64`: its top 53 bits as a
/// multiple of 2^-53 in `[0, 1)`, doubled, less one (all exact).
fn symmetric_unit(raw: u64) -> f64 {
    let u = (raw >> 11) as f64 * f64::from_bits((1023 - 53) << 52);
    2.0 * u - 1.0
}

/// `len` variates uniform in `[-1, 1)`, one per granule in order.
fn symmetric_units(seed: u64, stream: u64, len: usize) -> Vec<f64> {
    let mut rng = generator(seed, stream);
    (0..len).map(|_| symmetric_unit(rng.next_u64())).collect()
}

/// `r^0, r^1, ..., r^(len-1)` by repeated multiplication.
fn powers(r: f64, len: usize) -> Vec<f64> {
    let mut out = Vec::with_capacity(len);
    let mut p = 1.0;
    for _ in 0..len {
        out.push(p);
        p *= r;
    }
    out
}

/// The Hertz prefactor of the contact of spheres of radii `r1`, `r2`,
/// normalised to 1 for unit radii.
fn sphere_prefactor(r1: f64, r2: f64) -> f64 {
    (2.0 * r1 * r2 / (r1 + r2)).sqrt()
}

impl ChainMakeup {
    /// The paper's chain.
    pub fn is_uniform(&self) -> bool {
        *self == ChainMakeup::default()
    }

    /// Whether every mass and every contact prefactor is 1 (the friction may
    /// still vary).
    pub fn uniform_masses(&self) -> bool {
        self.masses.is_uniform()
    }

    /// Whether the masses decrease along the chain without bound: a forward
    /// taper (see [`super::RunSpec::reach`]).
    pub fn forward_taper(&self) -> bool {
        matches!(
            self.masses,
            MassProfile::MassTaper {
                direction: Direction::Forward,
                ..
            } | MassProfile::RadiusTaper {
                direction: Direction::Forward,
                ..
            }
        )
    }

    fn seed(&self) -> u64 {
        self.seed.expect("validated: a random profile has a seed")
    }

    /// The per-granule parameters of a chain of `len` granules struck at
    /// granule `struck` (from 1) with friction `gamma`. Call on a validated
    /// make-up.
    pub fn arrays(&self, len: usize, struck: usize, gamma: f64) -> ChainArrays {
        let (masses, prefactors) = match self.masses {
            MassProfile::Uniform => (vec![1.0; len], vec![1.0; len - 1]),
            MassProfile::MassTaper { .. } => {
                let (r, _) = self.masses.taper().expect("a taper");
                (powers(r, len), vec![1.0; len - 1])
            }
            MassProfile::RadiusTaper { .. } => {
                let (r, _) = self.masses.taper().expect("a taper");
                let radii = powers(r, len);
                let masses = radii.iter().map(|&rk| rk * rk * rk).collect();
                let pre = radii.windows(2).map(|p| sphere_prefactor(p[0], p[1]));
                (masses, pre.collect())
            }
            MassProfile::Random { sigma } => {
                let xi = symmetric_units(self.seed(), MASS_STREAM, len);
                let mut m: Vec<f64> = xi.iter().map(|&x| 1.0 + sigma * x).collect();
                m[struck - 1] = 1.0;
                (m, vec![1.0; len - 1])
            }
        };
        let gammas = match self.friction {
            FrictionProfile::Uniform => vec![gamma; len],
            FrictionProfile::Random { sigma } => {
                let xi = symmetric_units(self.seed(), FRICTION_STREAM, len);
                xi.iter().map(|&x| gamma * (1.0 + sigma * x)).collect()
            }
        };
        ChainArrays {
            masses,
            prefactors,
            gammas,
        }
    }

    /// The struck granule's mass (1 but in a taper struck beyond granule 1),
    /// with the same bits as [`ChainMakeup::arrays`] gives it.
    pub fn struck_mass(&self, struck: usize) -> f64 {
        match self.masses.taper() {
            None => 1.0,
            Some((r, power)) => {
                let rk = powers(r, struck)[struck - 1];
                if power == 1.0 {
                    rk
                } else {
                    rk * rk * rk
                }
            }
        }
    }

    /// Check the make-up of a chain of `len` granules: every parameter in its
    /// range, the seed present exactly when something is random, and the
    /// masses of a taper within the range of doubles.
    pub fn validate(&self, len: usize) -> Result<(), SimError> {
        self.validate_masses(len)?;
        if let FrictionProfile::Random { sigma } = self.friction {
            if !sigma.is_finite() || !(0.0..=1.0).contains(&sigma) {
                let allowed = "gamma_k = gamma (1 + sigma xi_k) with xi_k in [-1, 1] must stay >= 0: 0 <= sigma <= 1";
                return Err(invalid("chain.friction.sigma", sigma, allowed));
            }
        }
        let random = matches!(self.masses, MassProfile::Random { .. })
            || matches!(self.friction, FrictionProfile::Random { .. });
        match (random, self.seed) {
            (true, None) => Err(SimError::InvalidParameter {
                name: "chain.seed",
                value: "none".into(),
                allowed: "a random chain needs a seed (an integer from 0 to 2^63 - 1)".into(),
            }),
            (false, Some(seed)) => Err(SimError::InvalidParameter {
                name: "chain.seed",
                value: seed.to_string(),
                allowed: "only random profiles (masses or friction) take a seed".into(),
            }),
            _ => Ok(()),
        }
    }

    fn validate_masses(&self, len: usize) -> Result<(), SimError> {
        match self.masses {
            MassProfile::Uniform => Ok(()),
            MassProfile::Random { sigma } => {
                if !sigma.is_finite() || !(0.0..1.0).contains(&sigma) {
                    let allowed = "the masses 1 - sigma .. 1 + sigma must stay > 0: 0 <= sigma < 1";
                    return Err(invalid("chain.masses.sigma", sigma, allowed));
                }
                Ok(())
            }
            MassProfile::MassTaper { direction, q } | MassProfile::RadiusTaper { direction, q } => {
                if !q.is_finite() || q < 0.0 {
                    let allowed = "the taper's q must be finite and >= 0 (r = 1 - q forward, r = 1 + q backward)";
                    return Err(invalid("chain.masses.q", q, allowed));
                }
                if direction == Direction::Forward && q >= 1.0 {
                    let allowed = "a forward taper needs q < 1: its ratio r = 1 - q would make granule 2's mass zero or negative";
                    return Err(invalid("chain.masses.q", q, allowed));
                }
                self.validate_taper_length(len)
            }
        }
    }

    /// The last granule's mass `r^(power (len-1))` stays within 2^-1000 ..
    /// 2^1000.
    fn validate_taper_length(&self, len: usize) -> Result<(), SimError> {
        let (r, power) = self.masses.taper().expect("a taper");
        let per_granule = power * r.log2().abs();
        if per_granule == 0.0 {
            return Ok(());
        }
        let longest = (MASS_LOG2_LIMIT / per_granule).floor() + 1.0;
        if (len as f64) <= longest {
            return Ok(());
        }
        let allowed = format!(
            "too long for this taper (r = {}): the last granule's mass r^{} would leave the range of doubles (2^-1000 to 2^1000); at most {} granules",
            num(r),
            if power == 1.0 { "(L-1)" } else { "(3(L-1))" },
            longest
        );
        Err(invalid_count("n_granules", len, allowed))
    }

    /// The local Gershgorin bound on the squared frequency of granule k
    /// (numbered from 1) of a chain of `len`: `2 (kappa_{k-1} + kappa_k) / m_k`, with
    /// `kappa(a) = (n-1) a^(2/n) (n E0)^((n-2)/n)` the stiffness of a contact
    /// of prefactor a at the largest overlap it can reach,
    /// `a d^n / n = E0` (closed forms of the profile, see
    /// [`ChainMakeup::max_frequency_squared`]).
    fn local_frequency_squared(&self, k: usize, len: usize, kappa: impl Fn(f64) -> f64) -> f64 {
        let (r, power) = self.masses.taper().expect("a taper");
        let radius = |k: usize| r.powf((k - 1) as f64);
        let mass = radius(k).powf(power);
        let contact = |j: usize| {
            if j == 0 || j >= len {
                0.0
            } else if power == 1.0 {
                kappa(1.0)
            } else {
                kappa(sphere_prefactor(radius(j), radius(j + 1)))
            }
        };
        2.0 * (contact(k - 1) + contact(k)) / mass
    }

    /// A bound on the squared largest frequency of the linearised chain of
    /// `len` granules at the largest overlaps, for a chain with masses:
    /// `max_k 2 (kappa_{k-1} + kappa_k) / m_k` (Gershgorin), `kappa` as in
    /// [`ChainMakeup::local_frequency_squared`]. For a taper the local bound
    /// is geometric in k between the ends, so its largest value is at
    /// granule 1, 2, L-1 or L; for random masses every mass is at least
    /// 1 - sigma.
    pub fn max_frequency_squared(&self, len: usize, kappa: impl Fn(f64) -> f64) -> f64 {
        match self.masses {
            MassProfile::Uniform => 4.0 * kappa(1.0),
            MassProfile::Random { sigma } => 4.0 * kappa(1.0) / (1.0 - sigma),
            MassProfile::MassTaper { .. } | MassProfile::RadiusTaper { .. } => {
                let ends = [1, 2, len.saturating_sub(1).max(1), len];
                ends.iter()
                    .map(|&k| self.local_frequency_squared(k, len, &kappa))
                    .fold(0.0, f64::max)
            }
        }
    }
}
