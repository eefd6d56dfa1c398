//! Axis ticks and tick-label formatting.
//!
//! All positions here live in *axis space*: the value itself on a linear axis,
//! `log10(value)` on a logarithmic one. The chart is always built on a linear
//! `f64` coordinate in axis space, so one code path serves both kinds of axis.

/// Tolerance (in axis units, relative to the span) for "this tick is inside
/// the range".
const EDGE_EPS: f64 = 1e-9;

/// Major (labelled) and minor (light grid) tick positions for one axis, in
/// axis space (`log10(value)` for a log axis).
#[derive(Debug, Clone, PartialEq)]
pub struct Ticks {
    /// Labelled ticks, ascending.
    pub major: Vec<f64>,
    /// Unlabelled light grid lines, ascending, none coinciding with a major.
    pub minor: Vec<f64>,
    /// Tick labels, one per major tick.
    pub labels: Vec<String>,
}

/// Computes ticks for an axis covering `[lo, hi]` in axis space.
///
/// `max_major` is the most labels the axis has room for (at least 2 are
/// always produced when the range is valid).
///
/// Log axes (`log == true`): with three or more whole decades in range the
/// labels sit on decades (thinned to fit). With fewer — where plotters itself
/// would show a single label — labels go on every 1..9 × 10^k if at most
/// `max_major` of them fit, else on 1, 2, 5 × 10^k, and for a range too
/// narrow for three of those on "nice" linear values of the data. The axis
/// stays logarithmic in all cases.
pub fn axis_ticks(lo: f64, hi: f64, log: bool, max_major: usize) -> Ticks {
    let max_major = max_major.max(2);
    if !(lo.is_finite() && hi.is_finite() && hi > lo) {
        return Ticks {
            major: vec![],
            minor: vec![],
            labels: vec![],
        };
    }
    if log {
        log_ticks(lo, hi, max_major)
    } else {
        let (step, mantissa) = nice_step(lo, hi, max_major);
        let major = multiples(lo, hi, step);
        let minor_step = if mantissa == 2.0 {
            step / 4.0
        } else {
            step / 5.0
        };
        let minor = without(multiples(lo, hi, minor_step), &major, minor_step);
        let labels = linear_labels(&major, step);
        Ticks {
            major,
            minor,
            labels,
        }
    }
}

/// The smallest step from {1, 2, 2.5, 5} × 10^e that gives at most
/// `max_major` ticks in `[lo, hi]`. Returns the step and its mantissa.
fn nice_step(lo: f64, hi: f64, max_major: usize) -> (f64, f64) {
    let span = hi - lo;
    let rough = span / max_major as f64;
    let mut e = rough.log10().floor() as i32 - 1;
    loop {
        for m in [1.0, 2.0, 2.5, 5.0] {
            let step = m * 10f64.powi(e);
            if multiples(lo, hi, step).len() <= max_major {
                return (step, m);
            }
        }
        e += 1;
    }
}

/// All multiples of `step` inside `[lo, hi]` (with a tiny tolerance).
fn multiples(lo: f64, hi: f64, step: f64) -> Vec<f64> {
    let eps = (hi - lo) * EDGE_EPS;
    let first = ((lo - eps) / step).ceil() as i64;
    let last = ((hi + eps) / step).floor() as i64;
    if last < first || last - first > 10_000 {
        return vec![];
    }
    (first..=last)
        .map(|k| {
            let v = k as f64 * step;
            // Avoid "-0" and 0.30000000000000004-style noise at zero.
            if v.abs() < step * 1e-9 {
                0.0
            } else {
                v
            }
        })
        .collect()
}

/// `candidates` minus anything within `tol/2` of a value in `remove`.
fn without(candidates: Vec<f64>, remove: &[f64], tol: f64) -> Vec<f64> {
    candidates
        .into_iter()
        .filter(|c| remove.iter().all(|r| (r - c).abs() > tol * 0.5))
        .collect()
}

fn log_ticks(lo: f64, hi: f64, max_major: usize) -> Ticks {
    let eps = (hi - lo) * EDGE_EPS;
    let kmin = (lo - eps).ceil() as i64;
    let kmax = (hi + eps).floor() as i64;
    let n_decades = (kmax - kmin + 1).max(0) as usize;
    let inside = |t: f64| t >= lo - eps && t <= hi + eps;

    if n_decades >= 3 {
        let need = n_decades.div_ceil(max_major).max(1);
        let stride = nice_stride(need) as i64;
        let major: Vec<f64> = (kmin..=kmax)
            .filter(|k| k.rem_euclid(stride) == 0)
            .map(|k| k as f64)
            .collect();
        let minor: Vec<f64> = if stride > 1 {
            (kmin..=kmax)
                .filter(|k| k.rem_euclid(stride) != 0)
                .map(|k| k as f64)
                .collect()
        } else if hi - lo <= 8.0 {
            mantissa_positions(lo, hi, &[2, 3, 4, 5, 6, 7, 8, 9])
        } else {
            vec![]
        };
        let labels = major.iter().map(|&t| format_value(10f64.powf(t))).collect();
        return Ticks {
            major,
            minor,
            labels,
        };
    }

    // Fewer than three whole decades: plotters would label a single tick
    // here. Try ever sparser mantissa sets: the first with 3..=max labels
    // wins; failing that (the axis is short), the first with 2..=max.
    let all: Vec<f64> = mantissa_positions(lo, hi, &[1, 2, 3, 4, 5, 6, 7, 8, 9]);
    let sets: [&[u32]; 3] = [&[1, 2, 5], &[1, 3], &[1]];
    let mut candidates = vec![all.clone()];
    candidates.extend(sets.iter().map(|m| mantissa_positions(lo, hi, m)));
    let fits = |c: &&Vec<f64>, min: usize| c.len() >= min && c.len() <= max_major;
    let major = if all.len() < 3 {
        None // narrower than three steps of 1..9 × 10^k
    } else {
        candidates
            .iter()
            .find(|c| fits(c, 3))
            .or_else(|| candidates.iter().find(|c| fits(c, 2)))
            .cloned()
    };
    if let Some(major) = major {
        let minor = without(all, &major, 1e-6);
        let labels = major.iter().map(|&t| format_value(10f64.powf(t))).collect();
        return Ticks {
            major,
            minor,
            labels,
        };
    }

    // Narrower than the gap between 1..9 × 10^k: nice linear values of the
    // data, placed on the log axis.
    let (vlo, vhi) = (10f64.powf(lo), 10f64.powf(hi));
    let (step, _) = nice_step(vlo, vhi, max_major.min(6));
    let values: Vec<f64> = multiples(vlo, vhi, step)
        .into_iter()
        .filter(|&v| v > 0.0)
        .collect();
    let major: Vec<f64> = values
        .iter()
        .map(|v| v.log10())
        .filter(|&t| inside(t))
        .collect();
    let labels = linear_labels(&values, step);
    Ticks {
        major,
        minor: vec![],
        labels,
    }
}

/// The smallest of 1, 2, 3, 5, 10, 20, 25, 50, 100, ... that is >= `need`.
fn nice_stride(need: usize) -> usize {
    let mut base = 1;
    loop {
        for m in [1, 2, 3, 5, 10] {
            if m * base >= need && !(base > 1 && m == 3) {
                return m * base;
            }
        }
        for m in [20, 25, 50] {
            if m * base >= need {
                return m * base;
            }
        }
        base *= 100;
    }
}

/// log10 of every `m × 10^k` (m in `mantissas`) inside `[lo, hi]`.
fn mantissa_positions(lo: f64, hi: f64, mantissas: &[u32]) -> Vec<f64> {
    let eps = (hi - lo) * EDGE_EPS;
    let kmin = lo.floor() as i64 - 1;
    let kmax = hi.ceil() as i64;
    let mut out = vec![];
    for k in kmin..=kmax {
        for &m in mantissas {
            let t = k as f64 + f64::from(m).log10();
            if t >= lo - eps && t <= hi + eps {
                out.push(t);
            }
        }
    }
    out
}

/// Labels for evenly spaced linear ticks that share one number format.
fn linear_labels(values: &[f64], step: f64) -> Vec<String> {
    let max_abs = values.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let step_exp = step.log10().floor() as i32;
    // 2.5 × 10^e needs one more digit than the step's exponent suggests.
    let extra = i32::from((step / 10f64.powi(step_exp) - 2.5).abs() < 1e-9);
    if max_abs >= 1e5 || (max_abs > 0.0 && max_abs < 1e-3) {
        // m×10ᵏ per label, with as many digits as the step needs.
        values
            .iter()
            .map(|&v| {
                if v.abs() < step * 1e-9 {
                    return "0".to_string();
                }
                let mut k = v.abs().log10().floor() as i32;
                let decimals = (k - step_exp + extra).max(0) as usize;
                let mut m = trim_zeros(format!("{:.*}", decimals, v / 10f64.powi(k)));
                if m == "10" || m == "-10" {
                    k += 1;
                    m = trim_zeros(format!("{:.*}", decimals, v / 10f64.powi(k)));
                }
                match m.as_str() {
                    "1" => format!("10{}", superscript(k)),
                    "-1" => format!("-10{}", superscript(k)),
                    _ => format!("{m}×10{}", superscript(k)),
                }
            })
            .collect()
    } else {
        let decimals = (-step_exp + extra).max(0) as usize;
        values
            .iter()
            .map(|&v| trim_zeros(format!("{:.*}", decimals, v)))
            .collect()
    }
}

/// Formats one value compactly: plain decimals for 1e-3 <= |v| < 1e5,
/// otherwise `m×10ᵏ` (or `10ᵏ` when the mantissa is 1). Four significant
/// digits at most.
pub fn format_value(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return if v.is_nan() {
            "NaN".into()
        } else if v == 0.0 {
            "0".into()
        } else {
            format!("{v}")
        };
    }
    let mut k = v.abs().log10().floor() as i32;
    let mut m = v / 10f64.powi(k);
    // Round the mantissa to 4 significant digits; 9.99996 becomes 10.
    m = (m * 1000.0).round() / 1000.0;
    if m.abs() >= 10.0 {
        m /= 10.0;
        k += 1;
    }
    if (-3..5).contains(&k) {
        let decimals = (3 - k).max(0) as usize;
        trim_zeros(format!("{:.*}", decimals, m * 10f64.powi(k)))
    } else {
        let ms = trim_zeros(format!("{m:.3}"));
        match ms.as_str() {
            "1" => format!("10{}", superscript(k)),
            "-1" => format!("-10{}", superscript(k)),
            _ => format!("{ms}×10{}", superscript(k)),
        }
    }
}

fn trim_zeros(s: String) -> String {
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    if s == "-0" {
        "0".to_string()
    } else {
        s
    }
}

fn superscript(e: i32) -> String {
    e.to_string()
        .chars()
        .map(|c| match c {
            '-' => '⁻',
            '0' => '⁰',
            '1' => '¹',
            '2' => '²',
            '3' => '³',
            '4' => '⁴',
            '5' => '⁵',
            '6' => '⁶',
            '7' => '⁷',
            '8' => '⁸',
            _ => '⁹',
        })
        .collect()
}
