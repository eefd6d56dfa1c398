//! One step of the chain: the AVX-512 kernel (`sim::simd`) where the CPU and
//! the force law allow it, the portable kernel (`sim::kernel`) otherwise. Both
//! give the same bits, so the choice changes only the speed.

use super::events::Recorder;
use super::kernel::step_portable;
use super::law::{Law, LawKind};
use super::scheme::{Granules, StepContext, Window};

/// One step of granules `0..=win.end` of the chain `chain` (see
/// `sim::scheme`): returns `sum w^2` over them (weighted for a heterogeneous
/// chain); with `EVENTS`, contact openings, velocity peaks and minima go to
/// `rec`.
#[inline]
pub fn step<L: Law, G: Granules, const EVENTS: bool>(
    lc: (L, G),
    ctx: &StepContext,
    win: &mut Window,
    rec: &mut Recorder,
) -> f64 {
    #[cfg(target_arch = "x86_64")]
    if L::KIND != LawKind::Other && has_avx512() {
        // SAFETY: the CPU supports the features the kernel is compiled for.
        return unsafe { super::simd::step_avx512::<L, G, EVENTS>(lc, ctx, win, rec) };
    }
    step_portable::<L, G, EVENTS>(lc, ctx, win, rec)
}

/// Whether the AVX-512 kernel runs here. Set GRANCHAIN_NO_AVX512 to force the
/// portable one (read once per process).
pub fn has_avx512() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        use std::sync::OnceLock;
        static HAS: OnceLock<bool> = OnceLock::new();
        *HAS.get_or_init(|| {
            std::env::var_os("GRANCHAIN_NO_AVX512").is_none()
                && std::is_x86_feature_detected!("avx512f")
                && std::is_x86_feature_detected!("avx512dq")
        })
    }
    #[cfg(not(target_arch = "x86_64"))]
    false
}

/// `$f(x)` for a slice `x` of doubles, with `$f` (an `#[inline(always)]`
/// function returning `$r`) compiled for AVX-512 where the CPU has it: for
/// the passes over the chain at stops (maxima and their positions). The same
/// IEEE operations either way, only the compiler's choice of vector width
/// differs, so the result is the same to the last bit. (A generic wrapper
/// taking `$f` as a value leaves it uninlined, in the portable instructions:
/// measured.)
macro_rules! wide_pass {
    ($f:path, $x:expr, $r:ty) => {{
        let x: &[f64] = $x;
        #[cfg(target_arch = "x86_64")]
        let r: $r = {
            #[target_feature(enable = "avx512f,avx512dq")]
            unsafe fn avx512(x: &[f64]) -> $r {
                $f(x)
            }
            if $crate::sim::step::has_avx512() {
                // SAFETY: the CPU supports the features.
                unsafe { avx512(x) }
            } else {
                $f(x)
            }
        };
        #[cfg(not(target_arch = "x86_64"))]
        let r: $r = $f(x);
        r
    }};
}
pub(super) use wide_pass;
