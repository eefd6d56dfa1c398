//! The axes of a panel: tick sets that fit the axis length, plotters'
//! coordinate type over our own ticks, and the chart (label areas, mesh) on
//! a drawing area. Building a chart draws nothing; `draw_mesh` does.

use plotters::coord::ranged1d::{KeyPointHint, NoDefaultFormatting, Ranged, ValueFormatter};
use plotters::coord::Shift;
use plotters::prelude::*;

use super::{
    axis_ticks, draw_err, text::max_text_width, PlotError, PreparedPanel, Ticks, AXIS_LABEL_PX,
    FONT, TICK_PX,
};

pub(super) type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<AxisSpec, AxisSpec>>;

/// One axis in axis space with our own ticks. (plotters' `WithKeyPoints`
/// over `f64` cannot be used with `configure_mesh`: it has no value
/// formatter.)
pub(super) struct AxisSpec {
    lo: f64,
    hi: f64,
    ticks: Ticks,
}

impl Ranged for AxisSpec {
    type FormatOption = NoDefaultFormatting;
    type ValueType = f64;

    fn map(&self, v: &f64, limit: (i32, i32)) -> i32 {
        let frac = (v - self.lo) / (self.hi - self.lo);
        let len = f64::from(limit.1 - limit.0);
        // Clamp far-off values so the i32 conversion stays sane (lines are
        // clipped before they get here).
        let px = (len * frac.clamp(-10.0, 11.0)).round();
        limit.0 + px as i32
    }

    fn key_points<H: KeyPointHint>(&self, hint: H) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            self.ticks.minor.clone()
        } else {
            self.ticks.major.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.lo..self.hi
    }
}

impl ValueFormatter<f64> for AxisSpec {
    fn format_ext(&self, v: &f64) -> String {
        label_for(&self.ticks, *v)
    }
}

/// Ticks for an axis of about `length` pixels whose labels need
/// `per_label(ticks)` pixels each along the axis: the densest tick set whose
/// closest pair of labels is still that far apart.
fn fit_ticks(
    lo: f64,
    hi: f64,
    log: bool,
    length: f64,
    mut per_label: impl FnMut(&Ticks) -> Result<f64, PlotError>,
) -> Result<Ticks, PlotError> {
    let px_per_unit = length.max(1.0) / (hi - lo);
    let mut max = 10;
    loop {
        let t = axis_ticks(lo, hi, log, max);
        let min_gap = t
            .major
            .windows(2)
            .map(|w| (w[1] - w[0]) * px_per_unit)
            .fold(f64::INFINITY, f64::min);
        if min_gap >= per_label(&t)? || max <= 3 {
            return Ok(t);
        }
        max -= 1;
    }
}

fn label_for(ticks: &Ticks, v: f64) -> String {
    ticks
        .major
        .iter()
        .position(|&t| (t - v).abs() < 1e-9 * (1.0 + t.abs()))
        .map(|i| ticks.labels[i].clone())
        .unwrap_or_default()
}

/// The chart of `p` filling `area` (title and margins already taken off):
/// label areas sized for the ticks that fit, nothing drawn yet.
pub(super) fn build_chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    p: &PreparedPanel<'_>,
) -> Result<Chart<'a, DB>, PlotError> {
    let (panel, r) = (p.panel, p.rect);
    let (w, h) = area.dim_in_pixel();
    let desc = |label: &str, px: u32| if label.is_empty() { 0 } else { px };
    let x_area = TICK_PX as u32 + 14 + desc(&panel.x_label, AXIS_LABEL_PX as u32 + 10);
    let yt = fit_ticks(
        r.y0,
        r.y1,
        panel.y_log,
        f64::from(h) - f64::from(x_area),
        |_| Ok(TICK_PX * 1.8),
    )?;
    let y_area = max_text_width(area, &yt.labels, TICK_PX)?
        + 14
        + desc(&panel.y_label, AXIS_LABEL_PX as u32 + 12);
    let xt = fit_ticks(
        r.x0,
        r.x1,
        panel.x_log,
        f64::from(w) - f64::from(y_area),
        |t| Ok(f64::from(max_text_width(area, &t.labels, TICK_PX)?) + 24.0),
    )?;
    let spec = |lo, hi, ticks| AxisSpec { lo, hi, ticks };
    ChartBuilder::on(area)
        .x_label_area_size(x_area)
        .y_label_area_size(y_area)
        .build_cartesian_2d(spec(r.x0, r.x1, xt), spec(r.y0, r.y1, yt))
        .map_err(draw_err)
}

/// Grid, axes, tick labels and axis labels of `chart`.
pub(super) fn draw_mesh<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    p: &PreparedPanel<'_>,
) -> Result<(), PlotError> {
    let mut mesh = chart.configure_mesh();
    mesh.label_style((FONT, TICK_PX))
        .axis_desc_style((FONT, AXIS_LABEL_PX))
        .bold_line_style(RGBColor(210, 210, 210))
        .light_line_style(RGBColor(238, 238, 238))
        .axis_style(BLACK);
    if p.panel.heatmap.is_some() {
        // Grid lines would draw over the colour map's pixels.
        mesh.disable_mesh();
    }
    if !p.panel.x_label.is_empty() {
        mesh.x_desc(p.panel.x_label.as_str());
    }
    if !p.panel.y_label.is_empty() {
        mesh.y_desc(p.panel.y_label.as_str());
    }
    mesh.draw().map_err(draw_err)
}
