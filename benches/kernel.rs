//! `make bench`: the kernel's cost on the standard problems of
//! `granchain::sim::bench` (L = 20000, gamma = 0.01, dt = 0.01, 20000 steps,
//! every granule integrated, one thread, best of 3), printed as
//! `kernel n=N ns_per_particle_step=X` for the struck chain, whose n = 5/2
//! contacts are mostly open, `kernel n=2.5 compressed ns_per_particle_step=X`
//! for the precompressed chain, whose every block takes square roots, as
//! behind a sphere pulse, and `kernel n=2.5 tapered ns_per_particle_step=X`
//! for the struck chain as a forward radius taper (the heterogeneous kernel).
//! Whole-reproduction figures are printed by `granchain bench-figures` (see
//! the Makefile).

use granchain::sim::bench::{bare_kernel_ns, kernel_ns, tapered_kernel_ns, Problem};

fn main() {
    for n in [2.0, 2.5] {
        println!("kernel n={n} ns_per_particle_step={:.3}", bare_kernel_ns(n));
    }
    let compressed = kernel_ns(2.5, Problem::Compressed);
    println!("kernel n=2.5 compressed ns_per_particle_step={compressed:.3}");
    let tapered = tapered_kernel_ns(2.5);
    println!("kernel n=2.5 tapered ns_per_particle_step={tapered:.3}");
}
