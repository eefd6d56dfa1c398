//! The hand-vectorised AVX-512 kernel: the same step as `kernel::step_body`,
//! eight granules per register, for the laws that have a vector form (n = 2,
//! n = 5/2, harmonic). It computes the same IEEE operations in the same order
//! as the portable kernel (separate multiplies and adds, never fused), so the
//! two agree to the last bit; a test checks it. Event detection is vectorised
//! as masks and only the rare events themselves are handled one by one. The
//! choice of kernel is made once per step in `kernel::step`.

#![cfg(target_arch = "x86_64")]

use std::arch::x86_64::*;

use super::kernel::{opening, scalar_tail, vertex, Coeffs, Law, LawKind, Recorder};

const B: usize = 8;

#[inline(always)]
unsafe fn force<L: Law>(d: __m512d) -> __m512d {
    let zero = _mm512_setzero_pd();
    match L::KIND {
        LawKind::Linear => _mm512_max_pd(d, zero),
        LawKind::ThreeHalves => {
            let dm = _mm512_max_pd(d, zero);
            // Skip the square roots when every contact of the block is open.
            if _mm512_cmp_pd_mask::<_CMP_GT_OQ>(dm, zero) == 0 {
                zero
            } else {
                _mm512_mul_pd(dm, _mm512_sqrt_pd(dm))
            }
        }
        LawKind::Harmonic => d,
        LawKind::Other => unreachable!("no vector kernel for this law"),
    }
}

#[inline(always)]
fn lanes(v: __m512d) -> [f64; B] {
    let mut out = [0.0; B];
    // SAFETY: `out` holds eight doubles.
    unsafe { _mm512_storeu_pd(out.as_mut_ptr(), v) };
    out
}

/// See `kernel::step`. Caller guarantees AVX-512F/DQ support.
#[target_feature(enable = "avx512f,avx512dq")]
#[allow(clippy::too_many_arguments)]
pub(super) unsafe fn step_avx512<L: Law, const EVENTS: bool>(
    law: L,
    c: &Coeffs,
    x: &mut [f64],
    u: &mut [f64],
    end: usize,
    step_index: u64,
    t_n: f64,
    gamma: f64,
    rec: &mut Recorder,
) -> f64 {
    let len = x.len();
    assert!(u.len() == len && end < len, "kernel: window out of range");
    if EVENTS {
        assert!(
            rec.prev.len() == len && rec.seek_peak.len() * 8 >= len,
            "kernel: recorder sized for another chain"
        );
    }
    let (h, hh, q2) = (c.h, c.half_h, c.q2);
    let (vh, vhh, vq2) = (_mm512_set1_pd(h), _mm512_set1_pd(hh), _mm512_set1_pd(q2));
    let xp = x.as_mut_ptr();
    let up = u.as_mut_ptr();
    let mut acc = _mm512_setzero_pd();
    let mut g_prev = _mm512_setzero_pd();
    let mut k = 0usize;
    // SAFETY (all pointer accesses below): k + B <= end < len, so indices
    // k..=k+B are inside x and u (and inside the recorder's arrays, sized len).
    // Each block's positions are loaded once: x_{k+1..k+8} is this block's
    // x_{k..k+7} shifted by one lane with the next block's first lane, which
    // avoids a second, cache-line-splitting load.
    let (mut x0, mut u0) = if k + B <= end {
        (_mm512_loadu_pd(xp), _mm512_loadu_pd(up))
    } else {
        (_mm512_setzero_pd(), _mm512_setzero_pd())
    };
    while k + B <= end {
        let rest = len - (k + B);
        let x_next = if rest >= B {
            _mm512_loadu_pd(xp.add(k + B))
        } else {
            // Only the lanes inside the chain are read (rest >= 1 since k + B <= end < len).
            _mm512_maskz_loadu_pd(((1u32 << rest) - 1) as __mmask8, xp.add(k + B))
        };
        // The velocities likewise (still the old ones: only k..k+7 are stored).
        let u_next = if rest >= B {
            _mm512_loadu_pd(up.add(k + B))
        } else {
            _mm512_maskz_loadu_pd(((1u32 << rest) - 1) as __mmask8, up.add(k + B))
        };
        let x1 = _mm512_castsi512_pd(_mm512_alignr_epi64::<1>(
            _mm512_castpd_si512(x_next),
            _mm512_castpd_si512(x0),
        ));
        let d = _mm512_sub_pd(x0, x1);
        let g = force::<L>(d);
        // [g_{k-1}, g_k, ..., g_{k+6}]: the last lane of the previous block
        // followed by the first seven of this one.
        let gp = _mm512_castsi512_pd(_mm512_alignr_epi64::<7>(
            _mm512_castpd_si512(g),
            _mm512_castpd_si512(g_prev),
        ));
        let a = _mm512_sub_pd(gp, g);
        let ha = _mm512_mul_pd(vhh, a);
        let w = _mm512_add_pd(u0, ha);
        if EVENTS {
            let u1 = _mm512_castsi512_pd(_mm512_alignr_epi64::<1>(
                _mm512_castpd_si512(u_next),
                _mm512_castpd_si512(u0),
            ));
            let d_prev = _mm512_sub_pd(d, _mm512_mul_pd(vh, _mm512_sub_pd(u0, u1)));
            let opened = _mm512_cmp_pd_mask::<_CMP_GT_OQ>(d_prev, _mm512_setzero_pd())
                & _mm512_cmp_pd_mask::<_CMP_LE_OQ>(d, _mm512_setzero_pd());
            if opened != 0 {
                let (dl, dpl, wl, al) = (lanes(d), lanes(d_prev), lanes(w), lanes(a));
                for j in 0..B {
                    if opened & (1 << j) != 0 {
                        rec.openings.push(opening(
                            k + j,
                            dpl[j],
                            dl[j],
                            wl[j],
                            al[j],
                            c,
                            step_index,
                            t_n,
                            gamma,
                        ));
                    }
                }
            }
            let b = k >> 3;
            let (sp, sm) = (rec.seek_peak[b], rec.seek_min[b]);
            // Blocks whose granules all found their minimum need no tracking
            // (most of the wake behind the pulse).
            if rec.minima_on && sp | sm != 0 {
                let pp = rec.prev.as_mut_ptr();
                let pp2 = rec.prev2.as_mut_ptr();
                let p1 = _mm512_loadu_pd(pp.add(k));
                let p2 = _mm512_loadu_pd(pp2.add(k));
                let dec = _mm512_cmp_pd_mask::<_CMP_LT_OQ>(w, p1);
                let inc = _mm512_cmp_pd_mask::<_CMP_GT_OQ>(w, p1);
                let to_min = sp & dec;
                let done = sm & inc;
                rec.seek_peak[b] = sp & !to_min;
                rec.seek_min[b] = (sm | to_min) & !done;
                if done != 0 {
                    let (l1, l2, wl) = (lanes(p1), lanes(p2), lanes(w));
                    for j in 0..B {
                        if done & (1 << j) != 0 {
                            rec.minima.push(vertex(k + j, l2[j], l1[j], wl[j], c, t_n));
                        }
                    }
                }
                _mm512_storeu_pd(pp2.add(k), p1);
                _mm512_storeu_pd(pp.add(k), w);
            }
        }
        acc = _mm512_add_pd(acc, _mm512_mul_pd(w, w));
        let un = _mm512_add_pd(_mm512_mul_pd(vq2, w), ha);
        _mm512_storeu_pd(up.add(k), un);
        _mm512_storeu_pd(xp.add(k), _mm512_add_pd(x0, _mm512_mul_pd(vh, un)));
        g_prev = g;
        x0 = x_next;
        u0 = u_next;
        k += B;
    }
    // The remaining granules one by one, exactly as the portable kernel does.
    let g_last = lanes(g_prev)[B - 1];
    let tail = scalar_tail::<L, EVENTS>(law, c, x, u, k, end, g_last, step_index, t_n, gamma, rec);
    let mut s = 0.0;
    for lane in lanes(acc) {
        s += lane;
    }
    s + tail
}
