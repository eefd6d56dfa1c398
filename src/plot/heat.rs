//! Colour maps: a field on a regular grid drawn under a panel's series, on a
//! symmetric-log colour scale, with its colour key beside the plot area.
//!
//! The field is rasterised to the plot area's pixels (each pixel takes the
//! cell under its centre). The PNG draws those pixels; the SVG embeds them as
//! one PNG `<image>` (a vector rectangle per cell would make the file
//! megabytes), so both show the same pixels.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use serde::{Deserialize, Serialize};

use super::{draw_err, format_value, PlotError, PxRect, FONT, TICK_PX};

/// A field on a regular grid of `cols x rows` cells covering `x_range` x
/// `y_range` (data units, linear axes), drawn on a [`SymLog`] scale.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Heatmap {
    pub x_range: (f64, f64),
    pub y_range: (f64, f64),
    pub cols: usize,
    pub rows: usize,
    /// Row-major from the bottom row (`y_range.0`) up: `values[row * cols + col]`.
    pub values: Vec<f64>,
    pub scale: SymLog,
    /// The colour key's title: what the colour shows.
    pub label: String,
}

/// A symmetric-log colour scale: white for |v| <= `linthresh`; beyond it the
/// colour deepens with log10(|v| / linthresh) up to `vmax` (and stays there
/// above), red for positive values and blue for negative ones.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SymLog {
    pub linthresh: f64,
    pub vmax: f64,
}

/// ColorBrewer RdBu from its second shade outwards, with white at the centre.
const REDS: [(u8, u8, u8); 4] = [
    (255, 255, 255),
    (253, 219, 199),
    (214, 96, 77),
    (103, 0, 31),
];
const BLUES: [(u8, u8, u8); 4] = [
    (255, 255, 255),
    (209, 229, 240),
    (67, 147, 195),
    (5, 48, 97),
];

/// Pixels the colour key takes right of the plot area.
pub(super) const KEY_W: u32 = 96;
const BAR_W: i32 = 16;

impl SymLog {
    /// Position of `v` on the scale: 0 at |v| <= linthresh, +-1 at |v| >=
    /// vmax, log-linear between; `None` for a value that is not finite.
    pub fn position(&self, v: f64) -> Option<f64> {
        if !v.is_finite() {
            return None;
        }
        let a = v.abs();
        if a <= self.linthresh {
            return Some(0.0);
        }
        let u = ((a / self.linthresh).log10() / (self.vmax / self.linthresh).log10()).min(1.0);
        Some(u.copysign(v))
    }

    /// The colour of `v`; light grey for a value that is not finite.
    pub fn color(&self, v: f64) -> (u8, u8, u8) {
        match self.position(v) {
            None => (190, 190, 190),
            Some(u) => ramp(if u < 0.0 { &BLUES } else { &REDS }, u.abs()),
        }
    }

    /// Whether the scale is usable: 0 < linthresh < vmax, both finite.
    pub fn is_valid(&self) -> bool {
        self.linthresh.is_finite()
            && self.vmax.is_finite()
            && self.linthresh > 0.0
            && self.vmax > self.linthresh
    }

    /// The decades the key labels: linthresh, 10 x, ..., up to vmax.
    fn decades(&self) -> Vec<f64> {
        let n = (self.vmax / self.linthresh).log10().floor() as i32;
        (0..=n)
            .map(|i| self.linthresh * 10f64.powi(i))
            .chain(
                (f64::from(n) < (self.vmax / self.linthresh).log10() - 1e-9).then_some(self.vmax),
            )
            .collect()
    }
}

/// Piecewise-linear interpolation along `stops` at `u` in [0, 1].
fn ramp(stops: &[(u8, u8, u8)], u: f64) -> (u8, u8, u8) {
    let s = u.clamp(0.0, 1.0) * (stops.len() - 1) as f64;
    let i = (s.floor() as usize).min(stops.len() - 2);
    let w = s - i as f64;
    let mix = |a: u8, b: u8| (f64::from(a) + w * (f64::from(b) - f64::from(a))).round() as u8;
    let (a, b) = (stops[i], stops[i + 1]);
    (mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

impl Heatmap {
    /// Why the map cannot be drawn, if it cannot.
    pub(super) fn problem(&self) -> Option<String> {
        let (x0, x1) = self.x_range;
        let (y0, y1) = self.y_range;
        if self.cols == 0 || self.rows == 0 {
            return Some(format!(
                "a {}x{} colour map has no cells",
                self.cols, self.rows
            ));
        }
        if self.values.len() != self.cols * self.rows {
            return Some(format!(
                "a {}x{} colour map needs {} values, it has {}",
                self.cols,
                self.rows,
                self.cols * self.rows,
                self.values.len()
            ));
        }
        if !(x0.is_finite() && x1.is_finite() && y0.is_finite() && y1.is_finite())
            || x0 >= x1
            || y0 >= y1
        {
            return Some(format!(
                "colour map extent {:?} x {:?} is not a finite, non-empty rectangle",
                self.x_range, self.y_range
            ));
        }
        if !self.scale.is_valid() {
            return Some(format!(
                "colour scale linthresh = {}, vmax = {}: needs 0 < linthresh < vmax",
                self.scale.linthresh, self.scale.vmax
            ));
        }
        None
    }

    /// The value of the cell under the data point (x, y), if any.
    pub fn at(&self, x: f64, y: f64) -> Option<f64> {
        let fx = (x - self.x_range.0) / (self.x_range.1 - self.x_range.0);
        let fy = (y - self.y_range.0) / (self.y_range.1 - self.y_range.0);
        if !(0.0..1.0).contains(&fx) || !(0.0..1.0).contains(&fy) {
            return None;
        }
        let col = ((fx * self.cols as f64) as usize).min(self.cols - 1);
        let row = ((fy * self.rows as f64) as usize).min(self.rows - 1);
        Some(self.values[row * self.cols + col])
    }
}

/// The map's pixels over a plot area of `w x h` pixels showing axis ranges
/// `x` and `y` (pixel column i at the data x of its centre): RGB rows from
/// the top, white outside the map.
pub(super) fn raster(map: &Heatmap, (w, h): (u32, u32), x: (f64, f64), y: (f64, f64)) -> Vec<u8> {
    let mut rgb = Vec::with_capacity(w as usize * h as usize * 3);
    for py in 0..h {
        let dy = y.1 - (f64::from(py) + 0.5) / f64::from(h) * (y.1 - y.0);
        for px in 0..w {
            let dx = x.0 + (f64::from(px) + 0.5) / f64::from(w) * (x.1 - x.0);
            let (r, g, b) = map
                .at(dx, dy)
                .map_or((255, 255, 255), |v| map.scale.color(v));
            rgb.extend([r, g, b]);
        }
    }
    rgb
}

/// The pixel rectangle (figure pixels) the map covers inside `plot`, which
/// shows axis ranges `x` and `y`; `None` if it misses the plot area.
pub(super) fn extent(map: &Heatmap, plot: &PxRect, x: (f64, f64), y: (f64, f64)) -> Option<PxRect> {
    let fx = |v: f64| plot.left + (v - x.0) / (x.1 - x.0) * (plot.right - plot.left);
    let fy = |v: f64| plot.bottom - (v - y.0) / (y.1 - y.0) * (plot.bottom - plot.top);
    let r = PxRect {
        left: fx(map.x_range.0).max(plot.left),
        right: fx(map.x_range.1).min(plot.right),
        top: fy(map.y_range.1).max(plot.top),
        bottom: fy(map.y_range.0).min(plot.bottom),
    };
    (r.left < r.right && r.top < r.bottom).then_some(r)
}

/// The colour key in `area` (right of the plot area): the bar beside the
/// plot area's height `top..bottom` (figure pixels), one label per decade of
/// the scale each side of white, and the map's label above. Returns the
/// rectangle it covers.
pub(super) fn draw_key<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    map: &Heatmap,
    (top, bottom): (f64, f64),
) -> Result<PxRect, PlotError> {
    let (bx, by) = area.get_base_pixel();
    let x0 = 10;
    let (t, b) = (
        (top - f64::from(by)) as i32 + 22,
        (bottom - f64::from(by)) as i32,
    );
    let h = (b - t).max(2);
    let steps = h.max(1);
    for i in 0..steps {
        // Top of the bar +1, bottom -1, white in the middle.
        let u = 1.0 - 2.0 * (f64::from(i) + 0.5) / f64::from(steps);
        let (r, g, bl) = if u < 0.0 {
            ramp(&BLUES, -u)
        } else {
            ramp(&REDS, u)
        };
        area.draw(&Rectangle::new(
            [(x0, t + i), (x0 + BAR_W, t + i + 1)],
            RGBColor(r, g, bl).filled(),
        ))
        .map_err(draw_err)?;
    }
    area.draw(&Rectangle::new(
        [(x0, t), (x0 + BAR_W, b)],
        BLACK.stroke_width(1),
    ))
    .map_err(draw_err)?;
    let style = (FONT, TICK_PX)
        .into_font()
        .color(&BLACK)
        .pos(Pos::new(HPos::Left, VPos::Center));
    let s = map.scale;
    let at = |u: f64| t + ((1.0 - u) * 0.5 * f64::from(h)).round() as i32;
    let label = |u: f64, text: String| {
        let y = at(u);
        area.draw(&PathElement::new(
            vec![(x0 + BAR_W, y), (x0 + BAR_W + 4, y)],
            BLACK.stroke_width(1),
        ))
        .and_then(|_| area.draw(&Text::new(text, (x0 + BAR_W + 7, y), style.clone())))
        .map_err(draw_err)
    };
    for d in s.decades() {
        let u = s.position(d).unwrap_or(0.0);
        if u == 0.0 {
            label(0.0, format!("±{}", format_value(d)))?;
        } else {
            label(u, format_value(d))?;
            label(-u, format!("-{}", format_value(d)))?;
        }
    }
    let title = (FONT, TICK_PX)
        .into_font()
        .color(&BLACK)
        .pos(Pos::new(HPos::Left, VPos::Top));
    area.draw(&Text::new(map.label.clone(), (2, t - 20), title))
        .map_err(draw_err)?;
    let (w, _) = area.dim_in_pixel();
    Ok(PxRect {
        left: f64::from(bx),
        top: f64::from(by + t - 20),
        right: f64::from(bx) + f64::from(w) - 1.0,
        bottom: f64::from(by + b),
    })
}
