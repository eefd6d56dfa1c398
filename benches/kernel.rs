//! `make bench`: the kernel's cost on the standard problem of
//! `granchain::sim::bench` (L = 20000, gamma = 0.01, dt = 0.01, 20000 steps,
//! every granule integrated, one thread, best of 3), printed as
//! `kernel n=N ns_per_particle_step=X`, then the same problem on a forward
//! radius taper (the heterogeneous kernel) as
//! `kernel n=2.5 tapered ns_per_particle_step=X`. Whole-reproduction figures are printed
//! by `granchain bench-figures` (see the Makefile).

use granchain::sim::bench::{bare_kernel_ns, tapered_kernel_ns};

fn main() {
    for n in [2.0, 2.5] {
        println!("kernel n={n} ns_per_particle_step={:.3}", bare_kernel_ns(n));
    }
    let ns = tapered_kernel_ns(2.5);
    println!("kernel n=2.5 tapered ns_per_particle_step={ns:.3}");
}
