//! The portable kernel: one step of the scheme (`sim::scheme`) over the window,
//! in blocks of eight granules that the compiler vectorises without
//! reassociating anything, then the front of the window granule by granule.
//! It runs wherever the AVX-512 kernel (`sim::simd`) cannot, and it is the
//! definition that kernel is tested against, bit for bit. It never allocates
//! except to record a rare event.

use super::events::{opening, Crossing, Recorder, StepEvents};
use super::ftz;
use super::law::Law;
use super::scheme::{behind_front, scalar_tail, Carry, StepContext, Window, B, SQUARE_FRONT};

/// One step of granules `0..=win.end`. Returns `sum w^2` over them (see
/// `sim::scheme`). With `EVENTS`, contact openings and velocity minima go to
/// `rec`.
#[inline(always)]
pub fn step_portable<L: Law, const EVENTS: bool>(
    law: L,
    ctx: &StepContext,
    win: &mut Window,
    rec: &mut Recorder,
) -> f64 {
    win.check();
    let c = &ctx.coeffs;
    let (h, hh, q2) = (c.h, c.half_h, c.q2);
    let mut ev = rec.for_step(ctx.index, win.x.len());
    let (x, u, end) = (&mut *win.x, &mut *win.u, win.end);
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
        let a: [f64; B] = std::array::from_fn(|j| {
            if j == 0 {
                g_prev - g[0]
            } else {
                g[j - 1] - g[j]
            }
        });
        let w: [f64; B] = std::array::from_fn(|j| us[j] + hh * a[j]);
        if EVENTS {
            block_events(k, &Block { d, us, w, a }, ctx, &mut ev);
        }
        let un: [f64; B] = std::array::from_fn(|j| q2 * w[j] + hh * a[j]);
        // Masked squares only at the front (see `scheme::SQUARE_FRONT`).
        if k + SQUARE_FRONT > end {
            for j in 0..B {
                acc[j] += ftz::square(w[j]);
            }
        } else {
            for j in 0..B {
                acc[j] += w[j] * w[j];
            }
        }
        let xo: [f64; B] = std::array::from_fn(|j| xs[j] + h * un[j]);
        u[k..k + B].copy_from_slice(&un);
        x[k..k + B].copy_from_slice(&xo);
        g_prev = g[B - 1];
        k += B;
    }
    scalar_tail::<L, EVENTS>(law, ctx, win, (Carry { k, g_prev }, acc), &mut ev)
}

/// One block's values that event detection reads.
struct Block<'a> {
    /// Overlaps at t_n.
    d: [f64; B],
    /// Half-step velocities of the block and the granule after it.
    us: &'a [f64; B + 1],
    w: [f64; B],
    a: [f64; B],
}

/// Contact openings and velocity minima in the block starting at granule `k`.
#[inline(always)]
fn block_events(k: usize, b: &Block, ctx: &StepContext, ev: &mut StepEvents) {
    let h = ctx.coeffs.h;
    for j in 0..B {
        // The overlap at t_{n-1}, from the drift that led to x_n.
        let d_prev = b.d[j] - h * (b.us[j] - b.us[j + 1]);
        if d_prev > 0.0 && b.d[j] <= 0.0 {
            let cross = Crossing {
                d_prev,
                d: b.d[j],
                w: b.w[j],
                a: b.a[j],
            };
            ev.openings.push(opening(k + j, cross, ctx));
        }
        if let Some(t) = ev.tracker.as_mut() {
            t.track(k + j, b.w[j], ctx);
        }
    }
}
