//! Unit tests of the simulator's private parts: the AVX-512 and the portable
//! kernel side by side, bit for bit, and the run-time checks that validation
//! never lets a run reach. Everything else is tested through the public API in
//! tests/it/.

use super::events::{Minimum, Opening, Recorder};
use super::kernel::step_portable;
use super::law::{Harmonic, HertzLinear, HertzThreeHalves, Law};
use super::scheme::{Coeffs, StepContext, Window};
use super::step::{has_avx512, step};
use super::{simulate_unchecked, ForceLaw, RunSpec, SimError};

/// What a kernel run produced, as bits (so that -0.0 and 0.0 differ), with the
/// events in the order they were recorded.
#[derive(Debug, PartialEq)]
struct KernelBits {
    x: Vec<u64>,
    u: Vec<u64>,
    sums: Vec<u64>,
    ends: Vec<usize>,
    openings: Vec<(usize, u64, u64, u64)>,
    minima: Vec<(usize, u64, u64)>,
}

fn opening_bits(o: &Opening) -> (usize, u64, u64, u64) {
    (o.granule, o.step, o.t.to_bits(), o.v.to_bits())
}

fn minimum_bits(m: &Minimum) -> (usize, u64, u64) {
    (m.granule, m.t.to_bits(), m.v.to_bits())
}

/// A chain stepped by the dispatched kernel (`vector`) or the portable one. Its
/// lengths are not multiples of 8, so the scalar tail runs too. Without `grow`,
/// 203 granules with two pulses (so that contacts open inside blocks) and the
/// window spans the chain. With `grow`, 403 granules (more than the disturbance
/// reaches) and the window starts at the first two granules and grows as the
/// driver grows it, through block boundaries.
fn kernel_run<L: Law>(law: L, vector: bool, grow: bool, steps: u64) -> KernelBits {
    let len = if grow { 403 } else { 203 };
    let c = Coeffs::new(0.02, 0.03);
    let mut x = vec![0.0; len];
    let mut u = vec![0.0; len];
    u[0] = 1.0 / c.q;
    if !grow {
        u[100] = 0.7 / c.q;
    }
    let mut rec = Recorder::new(len, true);
    let mut win = Window::new(&mut x, &mut u, if grow { 1 } else { len - 1 });
    let (mut sums, mut ends) = (Vec::new(), Vec::new());
    for n in 0..steps {
        let ctx = StepContext::new(c, n);
        let s = if vector {
            step::<L, true>(law, &ctx, &mut win, &mut rec)
        } else {
            step_portable::<L, true>(law, &ctx, &mut win, &mut rec)
        };
        sums.push(s.to_bits());
        if grow && win.last_moved() && win.end + 1 < len {
            win.end += 1;
        }
        ends.push(win.end);
    }
    let bits = |v: &[f64]| v.iter().map(|a| a.to_bits()).collect();
    KernelBits {
        x: bits(&x),
        u: bits(&u),
        sums,
        ends,
        openings: rec.openings.iter().map(opening_bits).collect(),
        minima: rec.minima.iter().map(minimum_bits).collect(),
    }
}

/// Whether the vector kernel runs here; without it, both sides of the
/// comparison take the portable path, which must be said loudly, and is a
/// failure where GRANCHAIN_REQUIRE_AVX512=1 demands the comparison.
fn vector_kernel_available(test: &str) -> bool {
    if has_avx512() {
        return true;
    }
    let required = std::env::var("GRANCHAIN_REQUIRE_AVX512").is_ok_and(|v| v == "1");
    assert!(
        !required,
        "{test}: GRANCHAIN_REQUIRE_AVX512=1 but the AVX-512 kernel is unavailable here (CPU or GRANCHAIN_NO_AVX512)"
    );
    // Straight to stderr: the test harness captures eprintln! of passing tests.
    let line = format!("SKIP {test}: no AVX-512 kernel here, only the portable kernel ran\n");
    let _ = std::io::Write::write_all(&mut std::io::stderr(), line.as_bytes());
    false
}

fn assert_kernels_agree<L: Law>(law: L, name: &str, grow: bool) {
    let v = kernel_run(law, true, grow, 3000);
    let p = kernel_run(law, false, grow, 3000);
    assert!(
        !v.openings.is_empty() && !v.minima.is_empty(),
        "{name}: no events to compare"
    );
    if grow {
        // The window crossed many block boundaries without reaching the chain's
        // end, and events were recorded beyond the first blocks.
        let last = *v.ends.last().unwrap();
        assert!(
            v.ends[0] < 8 && last > 40 && last + 1 < 403,
            "{name}: window from {} to {last}",
            v.ends[0]
        );
        // (Behind a sphere pulse only the first contacts open, but every granule
        // it passes leaves a minimum.)
        assert!(
            v.minima.iter().any(|m| m.0 > 24),
            "{name}: no minimum past block 3"
        );
    }
    assert_eq!(v.ends, p.ends, "{name}: windows differ");
    assert_eq!(v.openings, p.openings, "{name}: openings differ");
    assert_eq!(v.minima, p.minima, "{name}: minima differ");
    assert_eq!(v.sums, p.sums, "{name}: sum w^2 differs");
    assert_eq!(v, p, "{name}: state differs");
}

#[test]
fn vector_and_portable_kernels_agree_to_the_last_bit() {
    if !vector_kernel_available("vector_and_portable_kernels_agree_to_the_last_bit") {
        return;
    }
    for grow in [false, true] {
        assert_kernels_agree(HertzLinear, "n = 2", grow);
        assert_kernels_agree(HertzThreeHalves, "n = 5/2", grow);
        assert_kernels_agree(Harmonic, "harmonic", grow);
    }
}

#[test]
fn the_update_flushes_values_below_the_smallest_normal() {
    // Far ahead of the pulse the precursor decays to the smallest doubles: every
    // stored value is either exactly 0 or normal, with either kernel.
    for vector in [false, true] {
        let r = kernel_run(HertzLinear, vector, true, 3000);
        for bits in r.x.iter().chain(&r.u) {
            let v = f64::from_bits(*bits);
            assert!(
                v == 0.0 || v.abs() >= f64::MIN_POSITIVE,
                "subnormal {v:e} stored"
            );
        }
        // The front did decay that far, so the rule was exercised.
        let x: Vec<f64> = r.x.iter().map(|b| f64::from_bits(*b)).collect();
        let end = *r.ends.last().unwrap();
        assert!(x[end - 1].abs() < 1e-290, "front {:e}", x[end - 1]);
    }
}

#[test]
fn a_diverging_run_stops_naming_step_time_and_granule() {
    let mut s = RunSpec::new(2.0, 0.0, 5000.0);
    s.law = ForceLaw::Harmonic;
    s.dt = 2.5; // omega_max dt = 5 > 2: Verlet is unstable and overflows
    s.sample_interval = 5000.0;
    match simulate_unchecked(&s, None) {
        Err(e @ SimError::NonFinite { step, t, granule }) => {
            assert!(step > 1 && (t - step as f64 * s.dt).abs() < 1e-9 && granule >= 1);
            let msg = e.to_string();
            assert!(
                msg.contains(&format!("step {step}"))
                    && msg.contains(&format!("granule {granule}")),
                "{msg}"
            );
        }
        other => panic!("expected NonFinite, got {other:?}"),
    }
}

#[test]
fn a_chain_whose_far_end_moves_stops_with_an_error() {
    let mut s = RunSpec::new(2.0, 0.0, 50.0);
    s.n_granules = Some(30);
    assert!(s.validate().is_err());
    match simulate_unchecked(&s, None) {
        Err(SimError::FarEndMoved { granule, .. }) => assert_eq!(granule, 30),
        other => panic!("expected FarEndMoved, got {other:?}"),
    }
}

// ---------------------------------------------------------------------------
// The AVX-512 kernel's square root (`sim::sqrt`) and n = 5/2 force against
// `f64::sqrt` and the portable law, bit for bit.
#[cfg(target_arch = "x86_64")]
mod fast_sqrt {
    use super::*;

    /// SplitMix64: a fixed stream of random bits, so that every run tests the same
    /// values.
    struct Bits(u64);

    impl Bits {
        fn next(&mut self) -> u64 {
            self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            z ^ (z >> 31)
        }
        /// A double with biased exponent `e` and a random significand.
        fn with_exponent(&mut self, e: u64) -> f64 {
            f64::from_bits(e << 52 | self.next() >> 12)
        }
        /// A double uniform in (0, 1].
        fn unit(&mut self) -> f64 {
            ((self.next() >> 11) + 1) as f64 / (1u64 << 53) as f64
        }
    }

    /// The double `k` steps from positive `x` (negative `k`: below).
    fn step_by(x: f64, k: i64) -> f64 {
        f64::from_bits((x.to_bits() as i64 + k) as u64)
    }

    fn biased_exponent(x: f64) -> u64 {
        x.to_bits() >> 52 & 0x7ff
    }

    /// `sim::sqrt` on `xs` (each in its range) against `f64::sqrt`, bit for bit;
    /// returns how many values were compared.
    fn check_sqrt(xs: &[f64], what: &str) -> usize {
        for block in xs.chunks(8) {
            let mut x = [1.0; 8];
            x[..block.len()].copy_from_slice(block);
            // SAFETY: the caller checked that the CPU has AVX-512.
            let got = unsafe { crate::sim::sqrt::sqrt_lanes(&x) };
            for (xj, gj) in x.iter().zip(got) {
                assert!(
                    gj.to_bits() == xj.sqrt().to_bits(),
                    "{what}: sqrt({xj:e}) = {gj:e}, f64::sqrt gives {:e}",
                    xj.sqrt()
                );
            }
        }
        xs.len()
    }

    /// Values near the hard cases of rounding a square root: the squares `m^2` of
    /// doubles `m` (exact for a short `m`), and the squares of midpoints `m + U/2`
    /// (`U` the gap after `m`), whose roots come closest to a midpoint; each with
    /// the doubles up to `reach` steps on either side.
    fn near_squares_and_midpoints(rng: &mut Bits, count: usize, reach: i64) -> Vec<f64> {
        let (lo, hi) = (
            biased_exponent(crate::sim::sqrt::MIN.sqrt()) + 1,
            biased_exponent(crate::sim::sqrt::MAX.sqrt()) - 1,
        );
        let mut out = Vec::new();
        for i in 0..count {
            let e = lo + rng.next() % (hi - lo);
            let mut m = rng.with_exponent(e);
            if i % 2 == 0 {
                // 26 significant bits: m^2 is exact.
                m = f64::from_bits(m.to_bits() & !((1u64 << 27) - 1));
            }
            let gap = step_by(m, 1) - m;
            // (m + U/2)^2 = m^2 + m U + U^2/4; m U is exact.
            for centre in [m * m, m.mul_add(m, m * gap)] {
                out.extend((-reach..=reach).map(|k| step_by(centre, k)));
            }
        }
        out
    }

    /// The doubles whose square roots come closest to a midpoint between two
    /// doubles, the hardest cases of rounding a square root. In `[1, 4)`, with
    /// `U = 2^-52` the gap of the roots `[1, 2)`, a midpoint is `N U / 2` for an
    /// odd `N` in `(2^53, 2^54)`, and a double is `K 2^(Q - 106)` for `K` in
    /// `[2^52, 2^53)` (`Q = 54` in `[1, 2)`, 55 in `[2, 4)`). So `x = K 2^(Q-106)`
    /// with `K 2^Q - N^2 = D` for a small `D` has a root within `|D| 2^-55 U` of
    /// the midpoint `N U / 2`: `N` is a square root of `-D` modulo `2^Q`, found by
    /// Hensel lifting (one exists for `-D = 1 mod 8`). Every `D` with
    /// `|D| < 2^12`, both signs; then each such `x` times powers of 4 across the
    /// range (exact, and the same rounding problem).
    fn near_midpoints_exactly() -> Vec<f64> {
        use crate::sim::sqrt::{MAX, MIN};
        let mut unit = Vec::new();
        for q in [54u32, 55] {
            let modulus = 1u128 << q;
            for d in (-(1i64 << 12)..(1 << 12)).filter(|d| (-d).rem_euclid(8) == 1) {
                let a = (-(d as i128)).rem_euclid(modulus as i128) as u128;
                // r^2 = a modulo 2^(i+1) after step i.
                let mut r: u128 = 1;
                for i in 3..q {
                    if (r * r).wrapping_sub(a) >> i & 1 == 1 {
                        r += 1 << (i - 1);
                    }
                }
                let half = modulus / 2;
                let roots = [
                    r,
                    modulus - r,
                    (r + half) % modulus,
                    (modulus + half - r) % modulus,
                ];
                for n in roots {
                    if !(n > 1 << 53 && n < 1 << 54 && n % 2 == 1) {
                        continue;
                    }
                    let sq = (n * n) as i128 + d as i128;
                    assert_eq!(sq % modulus as i128, 0, "D = {d}: not a root");
                    let k = (sq / modulus as i128) as u64;
                    if (1 << 52..1 << 53).contains(&k) {
                        unit.push(k as f64 * 2f64.powi(q as i32 - 106));
                    }
                }
            }
        }
        assert!(unit.len() > 1000, "only {} hard cases", unit.len());
        let mut out = Vec::new();
        for &x in &unit {
            let mut p = x;
            while p / 4.0 >= MIN {
                p /= 4.0;
            }
            while p <= MAX {
                out.push(p);
                p *= 4.0 * 4.0 * 4.0;
            }
        }
        out
    }

    #[test]
    fn the_fast_square_root_rounds_correctly() {
        if !vector_kernel_available("the_fast_square_root_rounds_correctly") {
            return;
        }
        use crate::sim::sqrt::{MAX, MIN};
        let mut rng = Bits(0x5eed);
        let mut n = 0;
        // Every exponent of the range, random significands and the extreme ones.
        let mut xs = Vec::new();
        for e in biased_exponent(MIN)..=biased_exponent(MAX) {
            xs.extend((0..5000).map(|_| rng.with_exponent(e)));
            for m in [0, 1, 2, (1 << 52) - 2, (1 << 52) - 1] {
                xs.push(f64::from_bits(e << 52 | m));
            }
        }
        n += check_sqrt(&xs, "every exponent");
        // The overlaps of the runs: uniform in (0, 1.5], and log-uniform down to 2^-60.
        let xs: Vec<f64> = (0..1_000_000).map(|_| 1.5 * rng.unit()).collect();
        n += check_sqrt(&xs, "uniform overlaps");
        let xs: Vec<f64> = (0..1_000_000)
            .map(|_| 1.5 * (-60.0 * rng.unit() * std::f64::consts::LN_2).exp())
            .collect();
        n += check_sqrt(&xs, "log-uniform overlaps");
        // Squares, midpoints' squares and their neighbours.
        n += check_sqrt(
            &near_squares_and_midpoints(&mut rng, 200_000, 3),
            "near squares and midpoints",
        );
        n += check_sqrt(&near_midpoints_exactly(), "closest to midpoints");
        // The binade edges of the root (x near 4^k and 2 * 4^k) and the range's ends.
        let mut xs = Vec::new();
        for e in (biased_exponent(MIN)..=biased_exponent(MAX)).step_by(1) {
            let p = f64::from_bits(e << 52);
            xs.extend((-4..=4).map(|k| step_by(p, k)));
        }
        xs.retain(|&x| (MIN..=MAX).contains(&x));
        n += check_sqrt(&xs, "powers of two");
        assert!(n > 10_000_000, "only {n} values compared");
    }

    /// The premise of `sim::sqrt`'s proof: `vrsqrt14pd` is within 2^-14 of
    /// `1/sqrt(x)`, measured over a fine grid of significands of both exponent
    /// parities (the approximation depends on nothing else). Then the
    /// significands where it is worst are checked at every exponent of the range.
    #[test]
    fn rsqrt14_meets_its_error_bound_and_its_worst_cases_round_correctly() {
        if !vector_kernel_available("rsqrt14_meets_its_error_bound") {
            return;
        }
        use crate::sim::sqrt::{MAX, MIN};
        let grid: Vec<f64> = (0..3u64 << 20)
            .map(|i| 1.0 + i as f64 * (1.0 / (1u64 << 20) as f64))
            .collect();
        let mut worst: Vec<(f64, f64)> = Vec::new();
        for block in grid.chunks(8) {
            let x: [f64; 8] = block.try_into().expect("whole blocks");
            // SAFETY: the CPU has AVX-512 (checked above).
            let y = unsafe { crate::sim::sqrt::rsqrt14_lanes(&x) };
            for (xj, yj) in x.iter().zip(y) {
                // Rounding adds at most 2^-52 to an error near 2^-14.
                let err = (yj * xj.sqrt() - 1.0).abs();
                worst.push((err, *xj));
            }
        }
        worst.sort_by(|a, b| b.0.total_cmp(&a.0));
        let max = worst[0].0;
        assert!(
            max < 2f64.powi(-14),
            "rsqrt14 error {max:e} at {}",
            worst[0].1
        );
        // The approximation is not much better than its bound, so its worst cases
        // are the proof's worst cases.
        assert!(max > 2f64.powi(-15), "rsqrt14 error only {max:e}");
        let mut xs = Vec::new();
        for &(_, x) in &worst[..2000] {
            let mut p = x;
            while p / 4.0 >= MIN {
                p /= 4.0;
            }
            while p <= MAX {
                xs.extend((-2..=2).map(|k| step_by(p, k)));
                p *= 4.0;
            }
        }
        xs.retain(|&x| (MIN..=MAX).contains(&x));
        assert!(check_sqrt(&xs, "rsqrt14's worst significands") > 1_000_000);
    }

    /// The AVX-512 kernel's n = 5/2 force against the portable law, bit for bit,
    /// for blocks that mix every kind of overlap: closed contacts in the fast
    /// square root's range, open ones (negative, zeros of both signs), values at
    /// and beyond the range's ends and the subnormal boundary, subnormals,
    /// infinities and NaN. All exponents, both signs.
    #[test]
    fn the_vector_three_halves_force_matches_the_portable_law() {
        if !vector_kernel_available("the_vector_three_halves_force_matches_the_portable_law") {
            return;
        }
        use crate::sim::sqrt::{MAX, MIN};
        let mut rng = Bits(0xf0ce);
        let special = [
            0.0,
            -0.0,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            -f64::NAN,
            f64::MIN_POSITIVE,
            step_by(f64::MIN_POSITIVE, -1),
            step_by(f64::MIN_POSITIVE, 1),
            f64::from_bits(1),
            f64::MAX,
            MIN,
            step_by(MIN, -1),
            step_by(MIN, 1),
            MAX,
            step_by(MAX, -1),
            step_by(MAX, 1),
            -1.0,
            1.0,
        ];
        let draw = |rng: &mut Bits| -> f64 {
            let (kind, pick) = (rng.next() % 4, rng.next());
            match kind {
                0 => special[(pick % special.len() as u64) as usize],
                1 => -rng.with_exponent(pick % 2047),
                2 => rng.with_exponent(pick % 2047),
                _ => 1.5 * rng.unit(),
            }
        };
        let law = HertzThreeHalves;
        let mut blocks: Vec<[f64; 8]> = (0..200_000)
            .map(|_| std::array::from_fn(|_| draw(&mut rng)))
            .collect();
        // Blocks of one kind only: every lane in the range (the fast path), and
        // every lane open (the skip).
        blocks.extend((0..20_000).map(|_| std::array::from_fn(|_| 1.5 * rng.unit())));
        blocks.extend((0..2047).map(|e| std::array::from_fn(|_| rng.with_exponent(e))));
        blocks.push([-0.5; 8]);
        let mut fast = 0;
        for d in &blocks {
            // SAFETY: the CPU has AVX-512 (checked above).
            let got = unsafe { crate::sim::simd::three_halves_lanes(d) };
            for (dj, gj) in d.iter().zip(got) {
                let want = law.force(*dj);
                assert!(
                    gj.to_bits() == want.to_bits(),
                    "force({dj:e}) = {gj:e}, the portable law gives {want:e}"
                );
            }
            fast += d.iter().all(|x| (MIN..=MAX).contains(x)) as usize;
        }
        assert!(fast > 20_000, "only {fast} blocks took the fast path");
    }
}
