//! The portable kernel: one step of the scheme (`sim::scheme`) over the window,
//! in blocks of eight granules that the compiler vectorises without
//! reassociating anything, then the front of the window granule by granule.
//! It runs wherever the AVX-512 kernel (`sim::simd`) cannot, and it is the
//! definition that kernel is tested against, bit for bit. It never allocates
//! except to record a rare event. It is compiled once for the uniform chain
//! and once for a heterogeneous one (`scheme::Granules`).

use super::events::{opening, Crossing, Own, Recorder, StepEvents};
use super::ftz;
use super::law::Law;
use super::scheme::{
    behind_front, lanes_of, scalar_tail, weighted_square, Carry, Granules, StepContext, Window, B,
    SQUARE_FRONT,
};

/// One step of granules `0..=win.end`. Returns `sum w^2` over them (see
/// `sim::scheme`; weighted for a heterogeneous chain). With `EVENTS`, contact
/// openings, velocity peaks and minima go to `rec`.
#[inline(always)]
pub fn step_portable<L: Law, G: Granules, const EVENTS: bool>(
    (law, chain): (L, G),
    ctx: &StepContext,
    win: &mut Window,
    rec: &mut Recorder,
) -> f64 {
    win.check_with(&chain);
    let c = &ctx.coeffs;
    let (h, hh, q2) = (c.h, c.half_h, c.q2);
    let mut ev = rec.for_step(ctx.index, win.x.len());
    let (x, u, end) = (&mut *win.x, &mut *win.u, win.end);
    let p = chain.params();
    let mut acc = [0.0f64; B];
    let mut g_prev = 0.0f64;
    let mut k = 0usize;
    // All B overlaps are computed from the old positions before any of the B
    // granules moves, and the reduction runs in B independent lanes, so the
    // block vectorises without reassociation.
    while behind_front(k, end) {
        let xs: &[f64; B + 1] = x[k..k + B + 1].try_into().expect("block");
        let us: &[f64; B + 1] = u[k..k + B + 1].try_into().expect("block");
        let d: [f64; B] = std::array::from_fn(|j| xs[j] - xs[j + 1]);
        let g = law.force_block(&d);
        let g: [f64; B] = match p {
            None => g,
            Some(p) => {
                let pre: [f64; B] = lanes_of(&p.prefactor, k);
                std::array::from_fn(|j| pre[j] * g[j])
            }
        };
        let a: [f64; B] = std::array::from_fn(|j| {
            if j == 0 {
                g_prev - g[0]
            } else {
                g[j - 1] - g[j]
            }
        });
        let ha: [f64; B] = match p {
            None => std::array::from_fn(|j| hh * a[j]),
            Some(p) => {
                let hh_m: [f64; B] = lanes_of(&p.half_h_over_mass, k);
                std::array::from_fn(|j| hh_m[j] * a[j])
            }
        };
        let w: [f64; B] = std::array::from_fn(|j| us[j] + ha[j]);
        if EVENTS {
            block_events(k, &Block { d, us, w, a }, (p, ctx), &mut ev);
        }
        let q2s: [f64; B] = match p {
            None => [q2; B],
            Some(p) => lanes_of(&p.q2, k),
        };
        let un: [f64; B] = std::array::from_fn(|j| q2s[j] * w[j] + ha[j]);
        accumulate(
            &mut acc,
            &w,
            p.map(|p| lanes_of(&p.step_loss, k)),
            k + SQUARE_FRONT > end,
        );
        let xo: [f64; B] = std::array::from_fn(|j| xs[j] + h * un[j]);
        u[k..k + B].copy_from_slice(&un);
        x[k..k + B].copy_from_slice(&xo);
        g_prev = g[B - 1];
        k += B;
    }
    scalar_tail::<L, G, EVENTS>((law, chain), ctx, win, (Carry { k, g_prev }, acc), &mut ev)
}

/// Adds a block's `w^2` to the lanes of `acc`: plain squares, or masked ones
/// at the front (`masked`, see `scheme::SQUARE_FRONT`); for a heterogeneous
/// chain weighted by `loss`, `m_k (1 - q_k^4)/2` (masked as
/// `scheme::weighted_square`).
#[inline(always)]
fn accumulate(acc: &mut [f64; B], w: &[f64; B], loss: Option<[f64; B]>, masked: bool) {
    match (loss, masked) {
        (None, true) => {
            for j in 0..B {
                acc[j] += ftz::square(w[j]);
            }
        }
        (None, false) => {
            for j in 0..B {
                acc[j] += w[j] * w[j];
            }
        }
        (Some(loss), true) => {
            for j in 0..B {
                acc[j] += weighted_square(loss[j], w[j]);
            }
        }
        (Some(loss), false) => {
            for j in 0..B {
                acc[j] += loss[j] * (w[j] * w[j]);
            }
        }
    }
}

/// One block's values that event detection reads.
struct Block<'a> {
    /// Overlaps at t_n.
    d: [f64; B],
    /// Half-step velocities of the block and the granule after it.
    us: &'a [f64; B + 1],
    w: [f64; B],
    /// Net contact forces.
    a: [f64; B],
}

/// Contact openings and velocity peaks and minima in the block starting at
/// granule `k`.
#[inline(always)]
fn block_events(
    k: usize,
    b: &Block,
    (p, ctx): (Option<&super::scheme::HeteroArrays>, &StepContext),
    ev: &mut StepEvents,
) {
    let c = &ctx.coeffs;
    for j in 0..B {
        // The overlap at t_{n-1}, from the drift that led to x_n.
        let d_prev = b.d[j] - c.h * (b.us[j] - b.us[j + 1]);
        if d_prev > 0.0 && b.d[j] <= 0.0 {
            let cross = Crossing {
                d_prev,
                d: b.d[j],
                w: b.w[j],
                a: b.a[j],
            };
            ev.openings
                .record(k + j, || opening(k + j, cross, Own::of(p, c, k + j), ctx));
        }
        if let Some(t) = ev.tracker.as_mut() {
            t.track(k + j, b.w[j], Own::of(p, c, k + j).q, ctx);
        }
    }
}
