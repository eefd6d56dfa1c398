//! Where the legend and the notes of a panel go: the first candidate
//! position, along the edges of the plot area, whose box touches no drawn
//! point or segment of the data (in pixels, with a clearance for line width
//! and marker size). A box that finds no free position inside goes outside
//! the plot area (`panel` decides where); text never covers data.

use super::geom::{clip_segment, Rect};
use super::PxRect;

/// Pixels between a box and the plot frame.
pub(crate) const INSET: f64 = 8.0;
/// Pixels kept free between a box and a line's centre: half the widest
/// stroke (4 px) and 2 px of air.
const LINE_CLEARANCE: f64 = 4.0;
/// Pixels kept free between a box and a marker's centre: the largest marker
/// extent (a star, 1.35 x the 4 px radius) and 2 px of air.
const MARK_CLEARANCE: f64 = 8.0;

/// What a panel draws, in figure pixels.
#[derive(Debug, Default)]
pub(crate) struct Drawn {
    /// Line segments (the vertices of every drawn polyline, undashed).
    pub segments: Vec<((f64, f64), (f64, f64))>,
    /// Marker centres.
    pub marks: Vec<(f64, f64)>,
    /// Filled areas (a colour map): no box may touch one.
    pub areas: Vec<PxRect>,
}

/// Fractions (across, down) of the free travel of a box inside the plot
/// area: the legend tries the top right first, the notes the top left; then
/// the other corners, the edge midpoints and the edge quarters.
pub(crate) const LEGEND_ORDER: [(f64, f64); 16] = edge_order(true);
pub(crate) const NOTES_ORDER: [(f64, f64); 16] = edge_order(false);

const fn edge_order(right_first: bool) -> [(f64, f64); 16] {
    let (a, b) = if right_first { (1.0, 0.0) } else { (0.0, 1.0) };
    [
        (a, 0.0),
        (b, 0.0),
        (a, 1.0),
        (b, 1.0),
        (0.5, 0.0),
        (0.5, 1.0),
        (a, 0.5),
        (b, 0.5),
        (0.25, 0.0),
        (0.75, 0.0),
        (0.25, 1.0),
        (0.75, 1.0),
        (a, 0.25),
        (a, 0.75),
        (b, 0.25),
        (b, 0.75),
    ]
}

impl PxRect {
    /// The rectangle of a `size` box with its top left corner at `origin`.
    pub(crate) fn at((x, y): (f64, f64), (w, h): (f64, f64)) -> Self {
        PxRect {
            left: x,
            top: y,
            right: x + w,
            bottom: y + h,
        }
    }

    /// The rectangle grown by `by` pixels on every side.
    pub(crate) fn grown(&self, by: f64) -> PxRect {
        PxRect {
            left: self.left - by,
            top: self.top - by,
            right: self.right + by,
            bottom: self.bottom + by,
        }
    }

    fn rect(&self) -> Rect {
        Rect {
            x0: self.left,
            x1: self.right,
            y0: self.top,
            y1: self.bottom,
        }
    }

    /// Whether the two rectangles share any point.
    pub fn overlaps(&self, o: &PxRect) -> bool {
        self.left <= o.right && o.left <= self.right && self.top <= o.bottom && o.top <= self.bottom
    }
}

/// Whether `r` keeps its clearance from every drawn segment and marker.
pub(crate) fn is_free(r: &PxRect, drawn: &Drawn) -> bool {
    let near_line = r.grown(LINE_CLEARANCE).rect();
    let near_mark = r.grown(MARK_CLEARANCE).rect();
    !drawn.areas.iter().any(|a| a.overlaps(r))
        && !drawn.marks.iter().any(|&m| near_mark.contains(m))
        && !drawn
            .segments
            .iter()
            .any(|&(a, b)| clip_segment(a, b, &near_line).is_some())
}

/// The first position of `order` inside `plot` where a `size` box is free of
/// data and of the boxes in `taken`; `None` if there is none (or the box is
/// larger than the plot area).
pub(crate) fn place_inside(
    plot: &PxRect,
    size: (f64, f64),
    drawn: &Drawn,
    order: &[(f64, f64)],
    taken: &[PxRect],
) -> Option<PxRect> {
    let travel_x = plot.right - plot.left - 2.0 * INSET - size.0;
    let travel_y = plot.bottom - plot.top - 2.0 * INSET - size.1;
    if travel_x < 0.0 || travel_y < 0.0 {
        return None;
    }
    order
        .iter()
        .map(|&(fx, fy)| {
            let x = (plot.left + INSET + fx * travel_x).round();
            let y = (plot.top + INSET + fy * travel_y).round();
            PxRect::at((x, y), size)
        })
        .find(|r| is_free(r, drawn) && !taken.iter().any(|t| t.grown(INSET).overlaps(r)))
}
