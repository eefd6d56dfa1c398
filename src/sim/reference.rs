//! The scalar reference path: the same split velocity-Verlet scheme as
//! [`super::kernel`], written the plain way (separate passes, every granule
//! every step, `powf` for every exponent). It exists to check the fast kernel
//! against; nothing else should call it.

use super::spec::{ForceLaw, RunSpec, SimError};

fn force(law: ForceLaw, n: f64, d: f64) -> f64 {
    match law {
        ForceLaw::Harmonic => d,
        ForceLaw::Hertz => {
            if d > 0.0 {
                d.powf(n - 1.0)
            } else {
                0.0
            }
        }
    }
}

fn accelerations(spec: &RunSpec, x: &[f64], a: &mut [f64]) {
    let l = x.len();
    for v in a.iter_mut() {
        *v = 0.0;
    }
    for k in 0..l - 1 {
        let g = force(spec.law, spec.n, x[k] - x[k + 1]);
        a[k] -= g;
        a[k + 1] += g;
    }
}

/// Positions and velocities at `t_end`, integrating every granule every step
/// with the leapfrog form of D(h/2) K(h/2) X(h) K(h/2) D(h/2): separate force,
/// velocity and position passes, no blocking, no skipping, `powf` throughout.
pub fn integrate(spec: &RunSpec) -> Result<(Vec<f64>, Vec<f64>), SimError> {
    spec.validate()?;
    // The same floating-point mode as the fast path (flush subnormals to zero).
    let _modes = super::FlushDenormals::new();
    let l = spec.granules();
    let h = spec.dt;
    let q = (-0.5 * spec.gamma * h).exp();
    let q2 = q * q;
    let mut x = vec![0.0; l];
    // u holds the half-step velocities u_{n-1/2}; a_0 = 0 at the start.
    let mut u = vec![0.0; l];
    let mut a = vec![0.0; l];
    u[spec.struck - 1] = spec.v0 / q;
    for _ in 0..spec.steps() {
        accelerations(spec, &x, &mut a);
        for k in 0..l {
            let w = u[k] + 0.5 * h * a[k];
            u[k] = q2 * w + 0.5 * h * a[k];
        }
        for k in 0..l {
            x[k] += h * u[k];
        }
    }
    accelerations(spec, &x, &mut a);
    let v = (0..l).map(|k| q * (u[k] + 0.5 * h * a[k])).collect();
    Ok((x, v))
}
