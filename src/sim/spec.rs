//! What a run is: the parameters of one simulation (`RunSpec`), their validation,
//! and the simulator's typed errors. Nothing here integrates anything.

use serde::{Deserialize, Serialize};
use thiserror::Error;

use super::makeup::ChainMakeup;
use super::observe::Sample;

/// The contact force law.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum ForceLaw {
    /// Hertz: force `d^(n-1)` for overlap `d > 0`, none when the granules separate
    /// (`eq:motion_rescaled`).
    #[default]
    Hertz,
    /// Two-sided linear spring with restoring force, `eq:discrete`: force `d` for
    /// either sign of `d` (the harmonic chain; `n` must be 2).
    Harmonic,
}

/// Everything that defines one simulation. Serialised as the cache key (with the
/// simulator's source hash) and as a TOML run file (`granchain simulate --spec`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunSpec {
    /// Exponent of the potential `d^n / n` (2: cylinders, 2.5: spheres).
    pub n: f64,
    /// Friction coefficient in rescaled units.
    #[serde(default)]
    pub gamma: f64,
    /// Time step.
    #[serde(default = "default_dt")]
    pub dt: f64,
    /// End time.
    pub t_end: f64,
    /// Chain length L; `None` picks one long enough for `t_end` (see
    /// [`RunSpec::default_granules`]).
    #[serde(default)]
    pub n_granules: Option<usize>,
    /// The struck granule, numbered from 1 as in the paper.
    #[serde(default = "default_struck")]
    pub struck: usize,
    /// Its initial velocity (the paper's impulse is 1).
    #[serde(default = "default_v0")]
    pub v0: f64,
    #[serde(default)]
    pub law: ForceLaw,
    /// Time between two samples of the energy/peak time series.
    #[serde(default = "default_sample_interval")]
    pub sample_interval: f64,
    /// Times at which full velocity and displacement snapshots are taken.
    #[serde(default)]
    pub snapshot_times: Vec<f64>,
    /// Record contact-opening events (needed for ejection velocities).
    #[serde(default)]
    pub record_events: bool,
    /// With `record_events`, keep at most this many openings of each contact,
    /// its first ones (`None`: every opening, reopenings included). Behind a
    /// frictionless sphere pulse the granules come to rest with overlaps at
    /// the level of rounding, and the test fires on those contacts for the
    /// rest of the run: millions of openings that a reading of the first
    /// opening and of whether a contact reopened never uses.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub openings_per_contact: Option<u32>,
    /// With `record_events`, also track each granule's first velocity minimum
    /// after its peak (the second reading of "moment of ejection").
    #[serde(default)]
    pub record_minima: bool,
    /// Record each granule's first velocity peak (its time and velocity,
    /// located inside the step), as the minima are; off, it costs nothing.
    #[serde(default, skip_serializing_if = "is_false")]
    pub record_peaks: bool,
    /// The chain's masses, contact prefactors and friction coefficients
    /// (`[chain]` in TOML); the uniform default is not serialised, so a
    /// uniform spec reads and hashes as before.
    #[serde(default, skip_serializing_if = "ChainMakeup::is_uniform")]
    pub chain: ChainMakeup,
}

fn is_false(b: &bool) -> bool {
    !*b
}

fn default_dt() -> f64 {
    0.01
}
fn default_struck() -> usize {
    1
}
fn default_v0() -> f64 {
    1.0
}
fn default_sample_interval() -> f64 {
    1.0
}

/// Errors of the simulator: bad parameters, or a run that went wrong.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum SimError {
    #[error("invalid {name} = {value}: {allowed}")]
    InvalidParameter {
        name: &'static str,
        value: String,
        allowed: String,
    },
    #[error("the disturbance reached the far end of the chain (granule {granule}) at t = {t}, step {step}: use more granules (n_granules) or a shorter t_end")]
    FarEndMoved { step: u64, t: f64, granule: usize },
    #[error("non-finite state at step {step}, t = {t}, granule {granule}: the time step is too large or the parameters are out of range")]
    NonFinite { step: u64, t: f64, granule: usize },
    #[error("the run needs about {} of memory ({}) but {} is available: use fewer granules (n_granules), a shorter t_end, fewer snapshot_times or a longer sample_interval", bytes(.needed.total()), .needed, bytes(*.available))]
    NotEnoughMemory {
        needed: MemoryEstimate,
        available: u64,
    },
}

/// What a run allocates, in bytes, by what it is for (see
/// [`RunSpec::memory_estimate`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MemoryEstimate {
    /// Positions, velocities and their synchronised copies.
    pub state: u64,
    /// Per-granule event state (velocity-minimum history, block bits); the
    /// events themselves are not counted.
    pub recorder: u64,
    /// Full profiles at the snapshot times.
    pub snapshots: u64,
    /// The time series and the list of stops.
    pub samples: u64,
}

impl MemoryEstimate {
    pub fn total(&self) -> u64 {
        self.state
            .saturating_add(self.recorder)
            .saturating_add(self.snapshots)
            .saturating_add(self.samples)
    }
}

impl std::fmt::Display for MemoryEstimate {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        write!(
            f,
            "state {}, event recorder {}, snapshots {}, samples {}",
            bytes(self.state),
            bytes(self.recorder),
            bytes(self.snapshots),
            bytes(self.samples)
        )
    }
}

/// A byte count for people: `1.5 GiB`.
pub fn bytes(n: u64) -> String {
    const UNITS: [&str; 5] = ["B", "KiB", "MiB", "GiB", "TiB"];
    let mut v = n as f64;
    let mut unit = 0;
    while v >= 1024.0 && unit + 1 < UNITS.len() {
        v /= 1024.0;
        unit += 1;
    }
    if unit == 0 {
        format!("{n} B")
    } else {
        format!("{v:.1} {}", UNITS[unit])
    }
}

/// A number as an error message shows it: every digit needed to read it back
/// (shortest round trip), in exponent form when plain digits would be many.
pub fn num(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 || (1e-4..1e9).contains(&a) || !a.is_finite() {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

pub(super) fn invalid(name: &'static str, value: f64, allowed: impl Into<String>) -> SimError {
    SimError::InvalidParameter {
        name,
        value: num(value),
        allowed: allowed.into(),
    }
}

pub(super) fn invalid_count(
    name: &'static str,
    value: usize,
    allowed: impl Into<String>,
) -> SimError {
    SimError::InvalidParameter {
        name,
        value: value.to_string(),
        allowed: allowed.into(),
    }
}

impl RunSpec {
    /// A frictionless run with defaults for everything but `n` and `t_end`.
    pub fn new(n: f64, gamma: f64, t_end: f64) -> Self {
        RunSpec {
            n,
            gamma,
            dt: default_dt(),
            t_end,
            n_granules: None,
            struck: 1,
            v0: 1.0,
            law: ForceLaw::Hertz,
            sample_interval: default_sample_interval(),
            snapshot_times: Vec::new(),
            record_events: false,
            openings_per_contact: None,
            record_minima: false,
            record_peaks: false,
            chain: ChainMakeup::default(),
        }
    }

    /// Total initial energy: all kinetic, `m v0^2 / 2` with the struck
    /// granule's mass m (1 but in a taper struck beyond granule 1).
    pub fn initial_energy(&self) -> f64 {
        if self.chain.uniform_masses() {
            0.5 * self.v0 * self.v0
        } else {
            0.5 * self.chain.struck_mass(self.struck) * self.v0 * self.v0
        }
    }

    /// The largest overlap any contact can reach: all the initial energy stored in
    /// one contact, `d^n / n = E0`.
    pub fn max_overlap(&self) -> f64 {
        (self.n * self.initial_energy()).powf(1.0 / self.n)
    }

    /// Largest angular frequency of the linearised chain at the largest overlap:
    /// a granule between two contacts of stiffness `(n-1) d^(n-2)` has
    /// `omega^2 <= 4 (n-1) d^(n-2)`. With masses and prefactors, the bound of
    /// `ChainMakeup::max_frequency_squared` over the chain's granules: a
    /// contact of prefactor a reaches at most `a d^n / n = E0`, a stiffness
    /// `(n-1) a^(2/n) (n E0)^((n-2)/n)`, and granule k's frequency is at most
    /// `sqrt(2 (kappa_{k-1} + kappa_k) / m_k)`.
    pub fn max_frequency(&self) -> f64 {
        if self.chain.uniform_masses() {
            return (4.0 * (self.n - 1.0) * self.max_overlap().powf(self.n - 2.0)).sqrt();
        }
        let n = self.n;
        let scale = (n * self.initial_energy()).powf((n - 2.0) / n);
        let kappa = |a: f64| (n - 1.0) * a.powf(2.0 / n) * scale;
        self.chain
            .max_frequency_squared(self.granules(), kappa)
            .sqrt()
    }

    /// The largest time step accepted: half the Verlet stability limit
    /// `2 / omega_max`, i.e. `dt <= 1 / omega_max`.
    pub fn max_dt(&self) -> f64 {
        1.0 / self.max_frequency()
    }

    /// The linear sound speed at the largest overlap, `sqrt((n-1) d^(n-2))`: an
    /// upper bound on the speed of the pulse itself.
    pub fn speed_bound(&self) -> f64 {
        ((self.n - 1.0) * self.max_overlap().powf(self.n - 2.0)).sqrt()
    }

    /// How many granules ahead of the struck one are exactly non-zero by
    /// `t_end`, bounded from above. Two limits: the pulse itself (sound speed
    /// times t plus room for the leading edge, which grows as t^(1/3) for n = 2);
    /// and the precursor ahead of it, which is no physical motion but is not
    /// 0.0 either. In the linear chain that tail is `~ v0 t^(2k)/(2k)!` and it
    /// reaches exactly 0.0 only where that drops below the smallest subnormal
    /// (e^-745), at k ~ (e/2) t plus an offset; a Hertz tail (force d^(n-1) <= d
    /// for d < 1) is smaller still.
    ///
    /// With masses, the same bound at the time `t_end` scaled by the ratio of
    /// the chain's largest frequency to the uniform chain's
    /// ([`RunSpec::max_frequency`]): the chain's lightest, stiffest granules set
    /// how fast anything can spread. (A forward taper's lightest granules are
    /// its last, and reached only by a weakened precursor: there the bound is
    /// far too pessimistic to be enforced, and the run-time check of the far
    /// end, `SimError::FarEndMoved`, is the guard; see `validate_chain`.)
    pub fn reach(&self) -> usize {
        if self.chain.uniform_masses() {
            self.reach_at(self.t_end)
        } else {
            self.reach_at(self.t_end * self.frequency_ratio())
        }
    }

    /// The ratio of the largest frequency of this chain (with masses), at
    /// its given length or the uniform chain's default length, to the uniform
    /// chain's at the same initial energy; 1 if it is not a finite positive
    /// number (invalid parameters, which validation names).
    fn frequency_ratio(&self) -> f64 {
        let len = self.n_granules.unwrap_or_else(|| {
            self.struck + (1.05 * self.reach_at(self.t_end) as f64).ceil() as usize + 32
        });
        let n = self.n;
        let kappa = |a: f64| (n - 1.0) * a.powf(2.0 / n);
        let ratio = (self.chain.max_frequency_squared(len, kappa) / (4.0 * kappa(1.0))).sqrt();
        if ratio.is_finite() && ratio > 0.0 {
            ratio
        } else {
            1.0
        }
    }

    /// [`RunSpec::reach`] of the uniform chain by the time `t`.
    fn reach_at(&self, t: f64) -> usize {
        let pulse = self.speed_bound() * t + 8.0 * t.cbrt() + 16.0;
        let floor = -750.0 - self.v0.abs().max(1.0).ln();
        let ln_t = t.max(1.0).ln();
        // ln((2k)!) by Stirling with its first correction, a bound of ample accuracy.
        let ln_fact = |m: f64| {
            m * m.ln() - m + 0.5 * (2.0 * std::f64::consts::PI * m).ln() + 1.0 / (12.0 * m)
        };
        let above = |k: f64| 2.0 * k * ln_t - ln_fact(2.0 * k) > floor;
        // The first k >= 1 where the tail is below the floor. The log-tail rises
        // to its peak near 2k = t and falls steeply after it, so the first such k
        // lies beyond the peak, where a bisection finds it in O(log t) steps.
        // (Every k up to the peak is above the floor: the tail at k = 1 is.)
        let mut lo = (0.5 * t).floor().max(1.0);
        let mut hi = 2.0 * lo;
        while above(hi) {
            lo = hi;
            hi *= 2.0;
        }
        // above(lo) and not above(hi): narrow down to neighbours.
        while hi - lo > 1.0 {
            let mid = (0.5 * (lo + hi)).floor();
            if above(mid) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        pulse.max(hi + 4.0).ceil() as usize
    }

    /// The fewest granules `t_end` needs: the struck granule plus [`RunSpec::reach`].
    pub fn min_granules(&self) -> usize {
        self.struck + self.reach()
    }

    /// The default chain length: [`RunSpec::min_granules`] with 5 % and 32
    /// granules to spare.
    pub fn default_granules(&self) -> usize {
        self.struck + (1.05 * self.reach() as f64).ceil() as usize + 32
    }

    /// The masses, contact prefactors and friction coefficients of this
    /// run's chain (for a validated spec; see `sim::makeup`).
    pub fn chain_arrays(&self) -> super::makeup::ChainArrays {
        self.chain.arrays(self.granules(), self.struck, self.gamma)
    }

    /// The chain length this run uses.
    pub fn granules(&self) -> usize {
        self.n_granules.unwrap_or_else(|| self.default_granules())
    }

    /// Number of time steps to reach `t_end`.
    pub fn steps(&self) -> u64 {
        (self.t_end / self.dt).round() as u64
    }

    /// Check every parameter before any work starts.
    pub fn validate(&self) -> Result<(), SimError> {
        self.validate_physics()?;
        self.validate_steps()?;
        self.validate_chain()?;
        self.validate_snapshots()
    }

    /// The exponent, friction and impulse.
    fn validate_physics(&self) -> Result<(), SimError> {
        if !self.n.is_finite() || self.n < 2.0 {
            let allowed = "the exponent must be a finite number >= 2";
            return Err(invalid("n", self.n, allowed));
        }
        if self.law == ForceLaw::Harmonic && self.n != 2.0 {
            return Err(invalid("n", self.n, "the harmonic force law needs n = 2"));
        }
        if !self.gamma.is_finite() || self.gamma < 0.0 {
            let allowed = "friction must be finite and >= 0";
            return Err(invalid("gamma", self.gamma, allowed));
        }
        if !self.v0.is_finite() || self.v0 <= 0.0 {
            return Err(invalid("v0", self.v0, "the impulse must be finite and > 0"));
        }
        // Before any bound that depends on the masses.
        self.chain.validate(self.granules())?;
        let max_dt = self.max_dt();
        if !(max_dt.is_finite() && max_dt > 0.0) {
            // The largest frequency overflows a double: blame the exponent if it
            // does so at the paper's impulse already, the impulse otherwise.
            let unit = RunSpec {
                v0: 1.0,
                ..self.clone()
            }
            .max_dt();
            let (name, value) = if unit.is_finite() && unit > 0.0 {
                ("v0", self.v0)
            } else {
                ("n", self.n)
            };
            let allowed = format!(
                "too large: the chain's largest frequency 2 sqrt((n-1) d^(n-2)) at the largest overlap d = (n*E0)^(1/n) overflows a double (1/omega_max = {})",
                num(max_dt)
            );
            return Err(invalid(name, value, allowed));
        }
        Ok(())
    }

    /// The time step, end time and sampling interval.
    fn validate_steps(&self) -> Result<(), SimError> {
        if !self.t_end.is_finite() || self.t_end <= 0.0 {
            let allowed = "the end time must be finite and > 0";
            return Err(invalid("t_end", self.t_end, allowed));
        }
        if !self.dt.is_finite() || self.dt <= 0.0 {
            let allowed = "the time step must be finite and > 0";
            return Err(invalid("dt", self.dt, allowed));
        }
        let max_dt = self.max_dt();
        if self.dt > max_dt {
            let lightest = if self.chain.uniform_masses() {
                ""
            } else {
                " (with masses: at the chain's lightest, most stiffly held granule; a forward taper's last)"
            };
            let allowed = format!(
                "must be <= {} = 1/omega_max, half the Verlet stability limit at the largest overlap (n*E0)^(1/n){lightest}",
                num(max_dt)
            );
            return Err(invalid("dt", self.dt, allowed));
        }
        if self.dt > self.t_end {
            let allowed = format!("must not exceed t_end = {}", num(self.t_end));
            return Err(invalid("dt", self.dt, allowed));
        }
        if !self.sample_interval.is_finite() || self.sample_interval < self.dt {
            let allowed = format!("must be finite and >= dt = {}", num(self.dt));
            return Err(invalid("sample_interval", self.sample_interval, allowed));
        }
        if self.openings_per_contact == Some(0) {
            let allowed = "at least 1 (or absent: every opening)";
            return Err(invalid_count("openings_per_contact", 0, allowed));
        }
        Ok(())
    }

    /// The chain length and the struck granule.
    fn validate_chain(&self) -> Result<(), SimError> {
        if self.struck < 1 {
            let allowed = "granules are numbered from 1";
            return Err(invalid_count("struck", self.struck, allowed));
        }
        let l = self.granules();
        if l < 2 {
            let allowed = "a chain needs at least 2 granules";
            return Err(invalid_count("n_granules", l, allowed));
        }
        if self.struck > l {
            let allowed = format!("must be between 1 and n_granules = {l}");
            return Err(invalid_count("struck", self.struck, allowed));
        }
        if self.chain.forward_taper() {
            // No length is derived (see `reach`): it must be given, and the
            // far end is checked as the run goes.
            if self.n_granules.is_none() {
                let allowed = "a forward taper needs its length given (n_granules): its pulse speeds up along the chain, so no default length is derived; the run stops with an error if the disturbance reaches the far end";
                return Err(invalid_count("n_granules", l, allowed));
            }
            return Ok(());
        }
        let need = self.min_granules();
        if l < need {
            let allowed = format!(
                "too short for t_end = {}: at least {need} granules are needed (the struck granule plus the reach of the disturbance, see RunSpec::reach)",
                num(self.t_end)
            );
            return Err(invalid_count("n_granules", l, allowed));
        }
        Ok(())
    }

    fn validate_snapshots(&self) -> Result<(), SimError> {
        for &ts in &self.snapshot_times {
            if !ts.is_finite() || ts < 0.0 || ts > self.t_end {
                let allowed = format!(
                    "every snapshot time must lie in [0, t_end = {}]",
                    num(self.t_end)
                );
                return Err(invalid("snapshot_times", ts, allowed));
            }
        }
        Ok(())
    }

    /// What the run allocates, before it allocates anything: the state (8
    /// doubles per granule: x, u, their cache-line padding aside, the
    /// synchronised v and contact energies), the event recorder's per-granule
    /// state, the snapshots (x and v of every granule reached, at most all),
    /// and the samples with the list of stops. Saturates rather than overflows.
    pub fn memory_estimate(&self) -> MemoryEstimate {
        let len = self.granules() as u64;
        let per = |bytes: u64| len.saturating_mul(bytes);
        let tracking = (self.record_events && self.record_minima) || self.record_peaks;
        let recorder = match (self.record_events || self.record_peaks, tracking) {
            (false, _) => 0,
            (true, false) => per(1) / 4,
            (true, true) => per(16).saturating_add(per(1) / 4),
        };
        let stride = ((self.sample_interval / self.dt).round() as u64).max(1);
        let stops = (self.steps() / stride)
            .saturating_add(2)
            .saturating_add(self.snapshot_times.len() as u64);
        let sample = std::mem::size_of::<Sample>() as u64 + 8;
        // With masses: the make-up (3 doubles per granule) and the step's
        // per-granule factors (9 doubles, see `sim::scheme::Hetero`).
        let state = if self.chain.is_uniform() {
            per(32)
        } else {
            per(32 + 96)
        };
        MemoryEstimate {
            state,
            recorder,
            snapshots: per(16).saturating_mul(self.snapshot_times.len() as u64),
            samples: stops.saturating_mul(sample),
        }
    }

    /// Refuse a run whose [`RunSpec::memory_estimate`] exceeds `available`
    /// bytes (the caller knows what the machine has; `sim` reads no files).
    pub fn check_memory(&self, available: u64) -> Result<MemoryEstimate, SimError> {
        let needed = self.memory_estimate();
        if needed.total() > available {
            return Err(SimError::NotEnoughMemory { needed, available });
        }
        Ok(needed)
    }
}
