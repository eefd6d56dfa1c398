//! What a run is: the parameters of one simulation (`RunSpec`), their validation,
//! and the simulator's typed errors. Nothing here integrates anything.

use serde::{Deserialize, Serialize};
use thiserror::Error;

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
    /// With `record_events`, also track each granule's first velocity minimum
    /// after its peak (the second reading of "moment of ejection"); it costs
    /// about a third more per step.
    #[serde(default)]
    pub record_minima: bool,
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
}

fn invalid(name: &'static str, value: impl ToString, allowed: impl Into<String>) -> SimError {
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
            record_minima: false,
        }
    }

    /// Total initial energy: all kinetic, `v0^2 / 2`.
    pub fn initial_energy(&self) -> f64 {
        0.5 * self.v0 * self.v0
    }

    /// The largest overlap any contact can reach: all the initial energy stored in
    /// one contact, `d^n / n = E0`.
    pub fn max_overlap(&self) -> f64 {
        (self.n * self.initial_energy()).powf(1.0 / self.n)
    }

    /// Largest angular frequency of the linearised chain at the largest overlap:
    /// a granule between two contacts of stiffness `(n-1) d^(n-2)` has
    /// `omega^2 <= 4 (n-1) d^(n-2)`.
    pub fn max_frequency(&self) -> f64 {
        (4.0 * (self.n - 1.0) * self.max_overlap().powf(self.n - 2.0)).sqrt()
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
    pub fn reach(&self) -> usize {
        let t = self.t_end;
        let pulse = self.speed_bound() * t + 8.0 * t.cbrt() + 16.0;
        let floor = -750.0 - self.v0.abs().max(1.0).ln();
        let ln_t = t.max(1.0).ln();
        let mut k = 1.0f64;
        // ln((2k)!) by Stirling with its first correction, a bound of ample accuracy.
        let ln_fact = |m: f64| {
            m * m.ln() - m + 0.5 * (2.0 * std::f64::consts::PI * m).ln() + 1.0 / (12.0 * m)
        };
        while 2.0 * k * ln_t - ln_fact(2.0 * k) > floor {
            k += 1.0;
        }
        pulse.max(k + 4.0).ceil() as usize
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
        if !self.n.is_finite() || self.n < 2.0 {
            return Err(invalid(
                "n",
                self.n,
                "the exponent must be a finite number >= 2",
            ));
        }
        if self.law == ForceLaw::Harmonic && self.n != 2.0 {
            return Err(invalid("n", self.n, "the harmonic force law needs n = 2"));
        }
        if !self.gamma.is_finite() || self.gamma < 0.0 {
            return Err(invalid(
                "gamma",
                self.gamma,
                "friction must be finite and >= 0",
            ));
        }
        if !self.v0.is_finite() || self.v0 <= 0.0 {
            return Err(invalid("v0", self.v0, "the impulse must be finite and > 0"));
        }
        if !self.t_end.is_finite() || self.t_end <= 0.0 {
            return Err(invalid(
                "t_end",
                self.t_end,
                "the end time must be finite and > 0",
            ));
        }
        if !self.dt.is_finite() || self.dt <= 0.0 {
            return Err(invalid(
                "dt",
                self.dt,
                "the time step must be finite and > 0",
            ));
        }
        let max_dt = self.max_dt();
        if self.dt > max_dt {
            return Err(invalid(
                "dt",
                self.dt,
                format!(
                    "must be <= {max_dt:.4} = 1/omega_max, half the Verlet stability limit at the largest overlap (n*E0)^(1/n)"
                ),
            ));
        }
        if self.dt > self.t_end {
            return Err(invalid(
                "dt",
                self.dt,
                format!("must not exceed t_end = {}", self.t_end),
            ));
        }
        if !self.sample_interval.is_finite() || self.sample_interval < self.dt {
            return Err(invalid(
                "sample_interval",
                self.sample_interval,
                format!("must be finite and >= dt = {}", self.dt),
            ));
        }
        if self.struck < 1 {
            return Err(invalid(
                "struck",
                self.struck,
                "granules are numbered from 1",
            ));
        }
        let l = self.granules();
        if l < 2 {
            return Err(invalid(
                "n_granules",
                l,
                "a chain needs at least 2 granules",
            ));
        }
        if self.struck > l {
            return Err(invalid(
                "struck",
                self.struck,
                format!("must be between 1 and n_granules = {l}"),
            ));
        }
        let need = self.min_granules();
        if l < need {
            return Err(invalid(
                "n_granules",
                l,
                format!(
                    "too short for t_end = {}: at least {need} granules are needed (the struck granule plus the reach of the disturbance, see RunSpec::reach)",
                    self.t_end
                ),
            ));
        }
        for &ts in &self.snapshot_times {
            if !ts.is_finite() || ts < 0.0 || ts > self.t_end {
                return Err(invalid(
                    "snapshot_times",
                    ts,
                    format!(
                        "every snapshot time must lie in [0, t_end = {}]",
                        self.t_end
                    ),
                ));
            }
        }
        Ok(())
    }
}
