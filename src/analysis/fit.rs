//! Ordinary least squares with standard errors, and power-law fits in log-log
//! space. Small enough that a crate would add more than it saves.

/// A straight-line fit `y = intercept + slope x` with the standard errors of
/// both parameters (from the residual variance, n - 2 degrees of freedom).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineFit {
    pub slope: f64,
    pub intercept: f64,
    pub slope_se: f64,
    pub intercept_se: f64,
    /// Root-mean-square residual.
    pub rms: f64,
    pub points: usize,
}

/// Least-squares line through the finite points; `None` with fewer than 3.
pub fn line(xs: &[f64], ys: &[f64]) -> Option<LineFit> {
    let pts: Vec<(f64, f64)> = xs
        .iter()
        .zip(ys)
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .map(|(&x, &y)| (x, y))
        .collect();
    let n = pts.len();
    if n < 3 {
        return None;
    }
    let nf = n as f64;
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / nf;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / nf;
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    if sxx <= 0.0 {
        return None;
    }
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let slope = sxy / sxx;
    let intercept = my - slope * mx;
    let ssr: f64 = pts
        .iter()
        .map(|p| (p.1 - intercept - slope * p.0).powi(2))
        .sum();
    let s2 = ssr / (nf - 2.0);
    Some(LineFit {
        slope,
        intercept,
        slope_se: (s2 / sxx).sqrt(),
        intercept_se: (s2 * (1.0 / nf + mx * mx / sxx)).sqrt(),
        rms: (ssr / nf).sqrt(),
        points: n,
    })
}

/// Fit `|y| = c x^p` by a line in log-log space; returns (c, p, se of ln c, se of p).
pub fn power_law(xs: &[f64], ys: &[f64]) -> Option<(f64, f64, f64, f64)> {
    let (lx, ly): (Vec<f64>, Vec<f64>) = xs
        .iter()
        .zip(ys)
        .filter(|(x, y)| **x > 0.0 && y.abs() > 0.0)
        .map(|(x, y)| (x.ln(), y.abs().ln()))
        .unzip();
    let f = line(&lx, &ly)?;
    Some((f.intercept.exp(), f.slope, f.intercept_se, f.slope_se))
}
