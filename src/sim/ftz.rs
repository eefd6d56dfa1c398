//! Flush-to-zero arithmetic in software: each operation gives the IEEE result
//! rounded to nearest, except that a result below the smallest normal double
//! (2.2e-308) in magnitude becomes a zero of its sign, which is what the x86
//! flush-to-zero mode does in hardware. Done here in the arithmetic, it gives
//! the same bits on every platform, and no operation ever forms a subnormal on
//! the way: on x86 cores an operation whose result is subnormal costs about
//! 100 ns of microcode, against a fraction of a nanosecond.
//!
//! Each operation first reads the operands' exponents: almost always they show
//! that the result is normal (or zero), and the plain operation runs. Only near
//! the subnormal range is the operation formed at a scale of 2^64, where its
//! result is normal, and flushed or scaled back exactly (powers of two).

/// 2^64 and 2^-64: exact scalings that keep results near the subnormal range
/// normal.
const UP: f64 = 18_446_744_073_709_551_616.0;
const DOWN: f64 = 1.0 / UP;
/// The smallest normal double, at the scale of `UP`.
const MIN_UP: f64 = f64::MIN_POSITIVE * UP;
const SIGN: u64 = 1 << 63;

/// The biased exponent field (0 for zeros and subnormals, 2047 for
/// infinities and NaN).
#[inline(always)]
fn exponent(v: f64) -> i64 {
    ((v.to_bits() >> 52) & 0x7ff) as i64
}

/// `v`, or a zero of its sign when `|v|` is below the smallest normal.
#[inline(always)]
pub fn flush(v: f64) -> f64 {
    if v.abs() < f64::MIN_POSITIVE {
        f64::from_bits(v.to_bits() & SIGN)
    } else {
        v
    }
}

/// A value formed at the scale `UP`, flushed and scaled back.
#[inline(always)]
fn unscale(scaled: f64) -> f64 {
    if scaled.abs() < MIN_UP {
        f64::from_bits(scaled.to_bits() & SIGN)
    } else {
        scaled * DOWN
    }
}

/// `a + b`. A nonzero sum below the smallest normal needs both terms below
/// 2^-969 (otherwise it is a multiple of 2^-1022).
#[inline]
pub fn add(a: f64, b: f64) -> f64 {
    if exponent(a).max(exponent(b)) >= 54 {
        a + b
    } else {
        unscale(a * UP + b * UP)
    }
}

/// `a - b`.
#[inline]
pub fn sub(a: f64, b: f64) -> f64 {
    add(a, -b)
}

/// `a * b`. With biased exponents summing to `e`, `|a b|` lies in
/// `[2^(e-2046), 2^(e-2044))`: normal from `e = 1024` on, below the smallest
/// normal up to `e = 1021`.
#[inline]
pub fn mul(a: f64, b: f64) -> f64 {
    let e = exponent(a) + exponent(b);
    if e >= 1024 {
        a * b
    } else if e <= 1021 {
        f64::from_bits((a.to_bits() ^ b.to_bits()) & SIGN)
    } else {
        unscale((a * UP) * b)
    }
}

/// `a / b`. With biased exponents `ea`, `eb` and `e = ea - eb`, `|a / b|` lies
/// in `(2^(e-1), 2^(e+1))`: normal from `e = -1021` on, below the smallest normal
/// from `e = -1024` down.
#[inline]
pub fn div(a: f64, b: f64) -> f64 {
    let (ea, eb) = (exponent(a), exponent(b));
    let e = ea - eb;
    if e >= -1021 || ea == 2047 || eb == 2047 {
        a / b
    } else if e <= -1024 {
        f64::from_bits((a.to_bits() ^ b.to_bits()) & SIGN)
    } else {
        unscale((a * UP) / b)
    }
}

/// `v * v` when that is normal, else 0: exact flush-to-zero of a square
/// (`|v| >= 2^-511` exactly when `v^2 >= 2^-1022`), without forming a
/// subnormal. NaN and infinities pass. The AVX-512 kernel squares with the
/// same rule, testing [`SQUARE_NORMAL`] bits.
#[inline(always)]
pub fn square(v: f64) -> f64 {
    let s = above(v, SQUARE_MIN);
    s * s
}

/// 2^-511, the smallest magnitude whose square is normal.
pub const SQUARE_MIN: f64 = f64::from_bits(512 << 52);

/// The exponent bits of 512 and 1024: a double whose biased exponent has
/// either set (biased exponent >= 512, `|v| >= 2^-511`) has a normal square.
pub const SQUARE_NORMAL: u64 = 0x6000_0000_0000_0000;

/// `v`, or 0 when `|v|` is below `min`: the operand of a square or an energy
/// that would be negligible, so that forming it never makes a subnormal. NaN
/// passes.
#[inline(always)]
pub fn above(v: f64, min: f64) -> f64 {
    if v.abs() < min {
        0.0
    } else {
        v
    }
}
