//! `make bench`: the kernel's cost on the standard comparison problem (L = 20000,
//! gamma = 0.01, dt = 0.01, 20000 steps, every granule integrated, one thread),
//! printed as `kernel n=N ns_per_particle_step=X`. Whole-reproduction figures
//! are printed by `granchain bench-figures` (see the Makefile).

use std::time::Instant;

use granchain::sim::kernel::{self, Coeffs, HertzLinear, HertzThreeHalves, Law};

const L: usize = 20_000;
const STEPS: u64 = 20_000;
const GAMMA: f64 = 0.01;
const DT: f64 = 0.01;

fn run<Lw: Law>(law: Lw) -> (f64, f64) {
    let c = Coeffs::new(DT, GAMMA);
    let mut xb = kernel::AlignedBuf::zeros(L);
    let mut ub = kernel::AlignedBuf::zeros(L);
    let (x, u) = (xb.as_mut_slice(), ub.as_mut_slice());
    u[0] = 1.0 / c.q;
    let mut rec = kernel::Recorder::default();
    let start = Instant::now();
    let mut s = 0.0;
    for n in 0..STEPS {
        s += kernel::step::<Lw, false>(law, &c, x, u, L - 1, n, n as f64 * DT, GAMMA, &mut rec);
    }
    let secs = start.elapsed().as_secs_f64();
    (secs * 1e9 / (L as f64 * STEPS as f64), s)
}

fn best<Lw: Law>(law: Lw) -> f64 {
    // Best of three: the machine is shared, the minimum is the kernel's cost.
    (0..3).map(|_| run(law).0).fold(f64::INFINITY, f64::min)
}

fn main() {
    println!("kernel n=2 ns_per_particle_step={:.3}", best(HertzLinear));
    println!(
        "kernel n=2.5 ns_per_particle_step={:.3}",
        best(HertzThreeHalves)
    );
}
