//! The bare kernel's cost, one definition for `make bench` (benches/kernel.rs)
//! and `granchain bench-figures`: the standard problem is a chain of
//! [`GRANULES`] granules, every one integrated from the first step (no
//! window, no events, no observers), [`STEPS`] steps of [`DT`] at friction
//! [`GAMMA`], on one thread; the best of [`REPEATS`] runs is taken, since on a
//! shared machine the minimum is the kernel's own cost.

use std::time::Instant;

use super::events::Recorder;
use super::law::{with_law, Law, WithLaw};
use super::scheme::{AlignedBuf, Coeffs, StepContext, Uniform, Window};
use super::spec::ForceLaw;
use super::step::step;

pub const GRANULES: usize = 20_000;
pub const STEPS: u64 = 20_000;
pub const GAMMA: f64 = 0.01;
pub const DT: f64 = 0.01;
pub const REPEATS: usize = 3;

/// Wall nanoseconds per particle-step of the kernel for the Hertz law of
/// exponent `n` on the standard problem (best of [`REPEATS`]).
pub fn bare_kernel_ns(n: f64) -> f64 {
    (0..REPEATS)
        .map(|_| with_law(ForceLaw::Hertz, n, Bare))
        .fold(f64::INFINITY, f64::min)
}

/// One timed run of the standard problem.
struct Bare;

impl WithLaw for Bare {
    type Output = f64;
    fn call<L: Law>(self, law: L) -> f64 {
        let c = Coeffs::new(DT, GAMMA);
        let mut x = AlignedBuf::zeros(GRANULES);
        let mut u = AlignedBuf::zeros(GRANULES);
        u.as_mut_slice()[0] = 1.0 / c.q;
        let mut win = Window::new(x.as_mut_slice(), u.as_mut_slice(), GRANULES - 1);
        let mut rec = Recorder::default();
        let start = Instant::now();
        let mut s = 0.0;
        for index in 0..STEPS {
            s += step::<L, Uniform, false>(
                (law, Uniform),
                &StepContext::new(c, index),
                &mut win,
                &mut rec,
            );
        }
        let secs = start.elapsed().as_secs_f64();
        std::hint::black_box(s);
        secs * 1e9 / (GRANULES as f64 * STEPS as f64)
    }
}
