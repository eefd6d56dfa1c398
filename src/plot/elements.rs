//! Pixel-space drawing helpers: dash patterns and markers.
//!
//! Everything here works on pixel coordinates of a plot area (origin top
//! left), so the same code draws the data and the legend samples. Dashes are
//! cut by our own code (plotters 0.3.7's `DashedLineSeries` knows only one
//! dash length, not dash-dot), with the pattern phase carried across
//! vertices so dense polylines still look dashed.

use super::{Marker, PlotError};
use plotters::coord::Shift;
use plotters::prelude::*;

pub(crate) type Px = (i32, i32);

/// Cuts a pixel polyline into the "on" pieces of `pattern` (alternating
/// on/off lengths in pixels, starting with on). An empty pattern returns the
/// polyline unchanged.
pub(crate) fn dash(points: &[Px], pattern: &[f64]) -> Vec<Vec<Px>> {
    if pattern.is_empty() {
        return vec![points.to_vec()];
    }
    let to_i = |p: (f64, f64)| (p.0.round() as i32, p.1.round() as i32);
    let mut out = vec![];
    let mut idx = 0; // index into the pattern; even = on
    let mut left = pattern[0]; // pixels left in the current dash or gap
    let mut cur: Vec<Px> = points.first().copied().into_iter().collect();
    for w in points.windows(2) {
        let mut a = (f64::from(w[0].0), f64::from(w[0].1));
        let b = (f64::from(w[1].0), f64::from(w[1].1));
        let mut seg = (b.0 - a.0).hypot(b.1 - a.1);
        while seg > 0.0 {
            let on = idx % 2 == 0;
            if left >= seg {
                left -= seg;
                a = b;
                seg = 0.0;
            } else {
                let t = left / seg;
                a = (a.0 + (b.0 - a.0) * t, a.1 + (b.1 - a.1) * t);
                seg -= left;
                left = 0.0;
            }
            if on {
                cur.push(to_i(a));
            }
            if left <= 0.0 {
                if on {
                    if cur.len() > 1 {
                        out.push(std::mem::take(&mut cur));
                    }
                    cur.clear();
                } else {
                    cur.clear();
                    cur.push(to_i(a));
                }
                idx = (idx + 1) % pattern.len();
                left = pattern[idx];
            }
        }
    }
    if idx % 2 == 0 && cur.len() > 1 {
        out.push(cur);
    }
    out
}

/// Draws one marker centred at `(x, y)` with "radius" `r` pixels.
pub(crate) fn draw_marker<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    (x, y): Px,
    marker: Marker,
    r: i32,
    color: RGBColor,
) -> Result<(), PlotError> {
    let fill = color.filled();
    let poly = |pts: &[(f64, f64)]| -> Vec<Px> {
        pts.iter()
            .map(|&(dx, dy)| {
                (
                    x + (dx * f64::from(r)).round() as i32,
                    y + (dy * f64::from(r)).round() as i32,
                )
            })
            .collect()
    };
    let res = match marker {
        Marker::Circle => area.draw(&Circle::new((x, y), r.max(1), fill)),
        Marker::Square => {
            let h = (f64::from(r) * 0.85).round() as i32;
            area.draw(&Rectangle::new([(x - h, y - h), (x + h, y + h)], fill))
        }
        Marker::Diamond => area.draw(&Polygon::new(
            poly(&[(0.0, -1.25), (1.0, 0.0), (0.0, 1.25), (-1.0, 0.0)]),
            fill,
        )),
        Marker::Triangle => area.draw(&Polygon::new(
            poly(&[(0.0, -1.2), (1.05, 0.75), (-1.05, 0.75)]),
            fill,
        )),
        Marker::Cross => {
            let stroke = color.stroke_width(2);
            area.draw(&PathElement::new(
                vec![(x - r, y - r), (x + r, y + r)],
                stroke,
            ))
            .and_then(|_| {
                area.draw(&PathElement::new(
                    vec![(x - r, y + r), (x + r, y - r)],
                    stroke,
                ))
            })
        }
        Marker::Star => {
            let pts: Vec<(f64, f64)> = (0..10)
                .map(|i| {
                    let a = std::f64::consts::PI * (f64::from(i) / 5.0 - 0.5);
                    let k = if i % 2 == 0 { 1.35 } else { 0.55 };
                    (k * a.cos(), k * a.sin())
                })
                .collect();
            area.draw(&Polygon::new(poly(&pts), fill))
        }
    };
    res.map_err(super::draw_err)
}
