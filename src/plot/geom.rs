//! Geometry in axis space: clipping polylines to the plot rectangle and
//! finding the corner of a panel with the least data in it.

/// A rectangle in axis space.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Rect {
    pub x0: f64,
    pub x1: f64,
    pub y0: f64,
    pub y1: f64,
}

impl Rect {
    pub fn contains(&self, (x, y): (f64, f64)) -> bool {
        x >= self.x0 && x <= self.x1 && y >= self.y0 && y <= self.y1
    }
}

/// Clips the segment `a`–`b` to `r` (Liang–Barsky). Returns the clipped
/// parameters `(t0, t1)` along the segment, or `None` if it misses `r`.
fn clip_segment(a: (f64, f64), b: (f64, f64), r: &Rect) -> Option<(f64, f64)> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let mut t0 = 0.0f64;
    let mut t1 = 1.0f64;
    for (p, q) in [
        (-dx, a.0 - r.x0),
        (dx, r.x1 - a.0),
        (-dy, a.1 - r.y0),
        (dy, r.y1 - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let t = q / p;
            if p < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
            if t0 > t1 {
                return None;
            }
        }
    }
    Some((t0, t1))
}

/// Splits a polyline into the pieces that lie inside `r`. `None` entries are
/// gaps (non-finite points, or non-positive values on a log axis): the line
/// is broken there rather than joined across.
pub(crate) fn clip_polyline(points: &[Option<(f64, f64)>], r: &Rect) -> Vec<Vec<(f64, f64)>> {
    let mut pieces = vec![];
    let mut cur: Vec<(f64, f64)> = vec![];
    let lerp =
        |a: (f64, f64), b: (f64, f64), t: f64| (a.0 + (b.0 - a.0) * t, a.1 + (b.1 - a.1) * t);
    for w in points.windows(2) {
        let (Some(a), Some(b)) = (w[0], w[1]) else {
            if cur.len() > 1 {
                pieces.push(std::mem::take(&mut cur));
            }
            cur.clear();
            continue;
        };
        match clip_segment(a, b, r) {
            None => {
                if cur.len() > 1 {
                    pieces.push(std::mem::take(&mut cur));
                }
                cur.clear();
            }
            Some((t0, t1)) => {
                if t0 > 0.0 || cur.is_empty() {
                    if cur.len() > 1 {
                        pieces.push(std::mem::take(&mut cur));
                    }
                    cur.clear();
                    cur.push(lerp(a, b, t0));
                }
                cur.push(lerp(a, b, t1));
                if t1 < 1.0 {
                    if cur.len() > 1 {
                        pieces.push(std::mem::take(&mut cur));
                    }
                    cur.clear();
                }
            }
        }
    }
    if cur.len() > 1 {
        pieces.push(cur);
    }
    pieces
}

/// One of the four inner corners of a plot area.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Corner {
    TopLeft,
    TopRight,
    BottomLeft,
    BottomRight,
}

/// Counts how many sample points of the drawn data fall inside a box of
/// `size` pixels placed in each corner, and returns the corner with the
/// fewest (ties go to the earliest in `prefer`; corners in `taken` are
/// skipped).
///
/// `samples` are in plot-area pixels, origin top-left.
pub(crate) fn emptiest_corner(
    samples: &[(f64, f64)],
    area: (f64, f64),
    size: (f64, f64),
    inset: f64,
    prefer: &[Corner],
    taken: Option<Corner>,
) -> Corner {
    let mut best = prefer[0];
    let mut best_count = usize::MAX;
    for &c in prefer {
        if Some(c) == taken {
            continue;
        }
        let (x0, y0) = corner_origin(c, area, size, inset);
        let (x1, y1) = (x0 + size.0, y0 + size.1);
        let count = samples
            .iter()
            .filter(|p| p.0 >= x0 && p.0 <= x1 && p.1 >= y0 && p.1 <= y1)
            .count();
        if count < best_count {
            best = c;
            best_count = count;
        }
    }
    best
}

/// Top-left pixel of a `size` box placed in corner `c` of `area`.
pub(crate) fn corner_origin(
    c: Corner,
    area: (f64, f64),
    size: (f64, f64),
    inset: f64,
) -> (f64, f64) {
    let left = inset;
    let right = area.0 - inset - size.0;
    let top = inset;
    let bottom = area.1 - inset - size.1;
    match c {
        Corner::TopLeft => (left, top),
        Corner::TopRight => (right, top),
        Corner::BottomLeft => (left, bottom),
        Corner::BottomRight => (right, bottom),
    }
}

/// Sample points along the pieces (already in pixels), at most `spacing`
/// pixels apart, for [`emptiest_corner`].
pub(crate) fn sample_polyline(piece: &[(f64, f64)], spacing: f64, out: &mut Vec<(f64, f64)>) {
    if let Some(&first) = piece.first() {
        out.push(first);
    }
    for w in piece.windows(2) {
        let (a, b) = (w[0], w[1]);
        let len = (b.0 - a.0).hypot(b.1 - a.1);
        let n = (len / spacing).ceil().clamp(1.0, 1000.0) as usize;
        for i in 1..=n {
            let t = i as f64 / n as f64;
            out.push((a.0 + (b.0 - a.0) * t, a.1 + (b.1 - a.1) * t));
        }
    }
}
