//! The bare kernel's cost, one definition for `make bench` (benches/kernel.rs)
//! and `granchain bench-figures`: the standard problem is a chain of
//! [`GRANULES`] granules, every one integrated from the first step (no
//! window, no events, no observers), [`STEPS`] steps of [`DT`] at friction
//! [`GAMMA`], on one thread; the best of [`REPEATS`] runs is taken, since on a
//! shared machine the minimum is the kernel's own cost.
//!
//! Two problems start from that chain ([`Problem`]): the chain at rest, struck
//! at its first granule, where for n = 5/2 most contacts stay open and whole
//! blocks skip the square root (the best case), and the same chain
//! precompressed, every contact closed, as behind a sphere pulse in the figure
//! runs, where every block takes its square roots. The tapered problem is the
//! struck one on a forward radius taper ([`TAPER_Q`]), which runs the kernels'
//! heterogeneous path (per-granule masses, prefactors and friction).

use std::time::Instant;

use super::events::Recorder;
use super::law::{with_law, Law, WithLaw};
use super::makeup::{ChainMakeup, Direction, MassProfile};
use super::scheme::{AlignedBuf, Coeffs, Granules, HeteroArrays, StepContext, Uniform, Window};
use super::spec::ForceLaw;
use super::step::step;

pub const GRANULES: usize = 20_000;
pub const STEPS: u64 = 20_000;
pub const GAMMA: f64 = 0.01;
pub const DT: f64 = 0.01;
pub const REPEATS: usize = 3;
/// The overlap of every contact of the compressed problem at t = 0. Over the
/// run the release travels some 200 granules in from either free end (the
/// speed of sound there is below 1 granule per unit time), so the rest of the
/// chain stays closed.
pub const PRECOMPRESSION: f64 = 0.01;
/// The tapered problem's q: a forward radius taper, `R_k = (1 - q)^(k-1)`,
/// whose last granule has mass `e^(-0.6)` (the cost does not depend on the
/// values, only on the per-granule arrays being read).
pub const TAPER_Q: f64 = 1e-5;

/// The kernel's standard problems.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Problem {
    /// The chain at rest, struck at granule 1 (velocity 1).
    Struck,
    /// The chain struck likewise, with every contact closed by
    /// [`PRECOMPRESSION`] at t = 0.
    Compressed,
}

/// Wall nanoseconds per particle-step of the kernel for the Hertz law of
/// exponent `n` on the struck problem (best of [`REPEATS`]).
pub fn bare_kernel_ns(n: f64) -> f64 {
    kernel_ns(n, Problem::Struck)
}

/// Wall nanoseconds per particle-step of the kernel for the Hertz law of
/// exponent `n` on `problem` (best of [`REPEATS`]).
pub fn kernel_ns(n: f64, problem: Problem) -> f64 {
    best_of(n, problem, None)
}

/// [`bare_kernel_ns`] on the tapered problem (see [`TAPER_Q`]).
pub fn tapered_kernel_ns(n: f64) -> f64 {
    let taper = ChainMakeup {
        masses: MassProfile::RadiusTaper {
            direction: Direction::Forward,
            q: TAPER_Q,
        },
        ..ChainMakeup::default()
    };
    let params = HeteroArrays::new(&taper.arrays(GRANULES, 1, GAMMA), DT);
    best_of(n, Problem::Struck, Some(&params))
}

fn best_of(n: f64, problem: Problem, chain: Option<&HeteroArrays>) -> f64 {
    (0..REPEATS)
        .map(|_| with_law(ForceLaw::Hertz, n, Bare { problem, chain }))
        .fold(f64::INFINITY, f64::min)
}

/// One timed run of a standard problem, on the uniform chain or the
/// heterogeneous one given.
struct Bare<'a> {
    problem: Problem,
    chain: Option<&'a HeteroArrays>,
}

impl WithLaw for Bare<'_> {
    type Output = f64;
    fn call<L: Law>(self, law: L) -> f64 {
        match self.chain {
            None => timed((law, Uniform), self.problem),
            Some(p) => timed((law, p), self.problem),
        }
    }
}

fn timed<L: Law, G: Granules>(lc: (L, G), problem: Problem) -> f64 {
    let c = Coeffs::new(DT, GAMMA);
    let q0 = lc.1.params().map_or(c.q, |p| p.q[0]);
    let mut x = AlignedBuf::zeros(GRANULES);
    let mut u = AlignedBuf::zeros(GRANULES);
    if problem == Problem::Compressed {
        for (k, xk) in x.as_mut_slice().iter_mut().enumerate() {
            *xk = -PRECOMPRESSION * k as f64;
        }
    }
    u.as_mut_slice()[0] = 1.0 / q0;
    let mut win = Window::new(x.as_mut_slice(), u.as_mut_slice(), GRANULES - 1);
    let mut rec = Recorder::default();
    let start = Instant::now();
    let mut s = 0.0;
    for index in 0..STEPS {
        s += step::<L, G, false>(lc, &StepContext::new(c, index), &mut win, &mut rec);
    }
    let secs = start.elapsed().as_secs_f64();
    std::hint::black_box(s);
    secs * 1e9 / (GRANULES as f64 * STEPS as f64)
}
