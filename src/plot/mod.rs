//! The shared figure style: renders plain data structs ([`Figure`], [`Panel`],
//! [`Series`]) to PNG bytes or an SVG string, in memory. Nothing here runs a
//! simulation or touches a file.
//!
//! Conventions:
//! - Text is DejaVu Sans (from the `dejavu` crate), registered with plotters
//!   once per process, so rendering needs no system fonts.
//! - Ranges left as `None` come from the data with a 4 % margin (in decades on
//!   a log axis). Only finite points count, and on a log axis only positive
//!   values. A point that cannot be drawn (non-finite, or non-positive on a log
//!   axis) breaks the line there instead of being joined across.
//! - Log axes with fewer than three decades in range get labels on 1, 2, 5 ×
//!   10^k (or every 1..9 × 10^k, or nice linear values for very narrow
//!   ranges); the axis stays logarithmic. See [`axis_ticks`].
//! - Lines are clipped to the plot area, markers outside it are dropped.
//! - The legend (labelled series only) and the notes each go in the corner of
//!   the plot area with the least data under them.
//! - `LinePoints` skips a marker closer than 3 marker radii to the previous
//!   one, so a dense series stays readable; `Points` draws every point.

mod elements;
mod geom;
mod ticks;

pub use ticks::{axis_ticks, format_value, Ticks};

use elements::{dash, draw_marker, Px};
use geom::{clip_polyline, corner_origin, emptiest_corner, sample_polyline, Corner, Rect};
use plotters::coord::ranged1d::{KeyPointHint, NoDefaultFormatting, Ranged, ValueFormatter};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use serde::{Deserialize, Serialize};
use std::sync::OnceLock;

/// A figure: a grid of panels and an optional footer line.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Figure {
    /// Panels in row-major order; at most `rows * cols` of them.
    pub panels: Vec<Panel>,
    pub rows: usize,
    pub cols: usize,
    /// Size in pixels (PNG) or SVG user units.
    pub width: u32,
    pub height: u32,
    /// Small provenance line drawn at the bottom left.
    pub footer: Option<String>,
}

/// One set of axes.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Panel {
    /// Drawn above the panel; empty for none.
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub x_log: bool,
    pub y_log: bool,
    /// `(min, max)` in data units; `None` to fit the data.
    pub x_range: Option<(f64, f64)>,
    pub y_range: Option<(f64, f64)>,
    pub series: Vec<Series>,
    /// Text lines drawn inside the plot area, in a corner that avoids data.
    pub notes: Vec<String>,
}

/// One curve or scatter.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Series {
    /// Legend text; empty to leave the series out of the legend.
    pub label: String,
    pub points: Vec<(f64, f64)>,
    pub style: Style,
    /// Index into [`PALETTE`] (wraps around).
    pub color: usize,
}

/// How a series is drawn.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Style {
    /// Solid, 2 px.
    #[default]
    Line,
    Dashed,
    Dotted,
    DashDot,
    /// Solid, 4 px.
    Thick,
    /// Solid, 1 px.
    Thin,
    /// Markers only, one at every point.
    Points(Marker),
    /// Solid 2 px line with markers (thinned where points crowd).
    LinePoints(Marker),
}

/// Marker shapes (all filled, except the cross).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Marker {
    #[default]
    Circle,
    Square,
    Diamond,
    Triangle,
    Cross,
    Star,
}

/// The order in which figures give markers to successive series.
pub const MARKER_CYCLE: [Marker; 6] = [
    Marker::Circle,
    Marker::Square,
    Marker::Diamond,
    Marker::Triangle,
    Marker::Star,
    Marker::Cross,
];

/// Why a figure could not be rendered.
/// Series are named by their label, or `#k` (1-based) when the label is
/// empty; panels by their title.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlotError {
    #[error("invalid layout: {0}")]
    Layout(String),
    #[error("invalid figure size {width}x{height}")]
    Size { width: u32, height: u32 },
    #[error("panel '{panel}': series '{series}' has no finite points")]
    EmptySeries { panel: String, series: String },
    #[error("panel '{panel}': series '{series}' has no positive finite {axis} values for the log {axis} axis")]
    NonPositiveLog {
        panel: String,
        series: String,
        axis: &'static str,
    },
    #[error("panel '{panel}': invalid {axis} range ({lo}, {hi}): {reason}")]
    InvalidRange {
        panel: String,
        axis: &'static str,
        lo: f64,
        hi: f64,
        reason: &'static str,
    },
    #[error("panel '{panel}': no data to set the {axis} range from; give the range explicitly")]
    NoData { panel: String, axis: &'static str },
    #[error("font registration failed: {0}")]
    Font(String),
    #[error("drawing failed: {0}")]
    Draw(String),
    #[error("png encoding failed: {0}")]
    Encode(String),
}

/// The colour-blind-safe palette (Okabe & Ito), most distinct first; yellow
/// is last because it is faint on white.
pub const PALETTE: [(u8, u8, u8); 8] = [
    (0, 114, 178),   // blue
    (213, 94, 0),    // vermillion
    (0, 158, 115),   // bluish green
    (204, 121, 167), // reddish purple
    (230, 159, 0),   // orange
    (86, 180, 233),  // sky blue
    (0, 0, 0),       // black
    (240, 228, 66),  // yellow
];

/// Default size of a single-panel figure.
pub const SINGLE_SIZE: (u32, u32) = (900, 650);
/// Default size of a 2x2 figure.
pub const GRID_2X2_SIZE: (u32, u32) = (1200, 900);

const FONT: &str = "sans-serif";
const TITLE_PX: f64 = 19.0;
const AXIS_LABEL_PX: f64 = 16.0;
const TICK_PX: f64 = 13.0;
const LEGEND_PX: f64 = 14.0;
const FOOTER_PX: f64 = 12.0;
const FOOTER_H: u32 = 24;
const MAX_SIDE: u32 = 16_384;

impl Figure {
    /// A grid of panels at the default size for that grid
    /// ([`Figure::default_size`]).
    pub fn new(panels: Vec<Panel>, rows: usize, cols: usize) -> Self {
        let (width, height) = Self::default_size(rows, cols);
        Figure {
            panels,
            rows,
            cols,
            width,
            height,
            footer: None,
        }
    }

    /// One panel at 900x650.
    pub fn single(panel: Panel) -> Self {
        Self::new(vec![panel], 1, 1)
    }

    /// 900x650 for 1x1, 1200x900 for 2x2, 1400x600 for 1x2, 900x1100 for
    /// 2x1, and 600x450 per cell otherwise.
    pub fn default_size(rows: usize, cols: usize) -> (u32, u32) {
        match (rows, cols) {
            (1, 1) => SINGLE_SIZE,
            (2, 2) => GRID_2X2_SIZE,
            (1, 2) => (1400, 600),
            (2, 1) => (900, 1100),
            (r, c) => (
                (600 * c.max(1)).min(MAX_SIDE as usize) as u32,
                (450 * r.max(1)).min(MAX_SIDE as usize) as u32,
            ),
        }
    }

    pub fn with_footer(mut self, footer: impl Into<String>) -> Self {
        self.footer = Some(footer.into());
        self
    }

    pub fn with_size(mut self, width: u32, height: u32) -> Self {
        self.width = width;
        self.height = height;
        self
    }
}

impl Panel {
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Self {
        Panel {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            ..Panel::default()
        }
    }

    pub fn with_log_x(mut self) -> Self {
        self.x_log = true;
        self
    }

    pub fn with_log_y(mut self) -> Self {
        self.y_log = true;
        self
    }

    pub fn with_x_range(mut self, lo: f64, hi: f64) -> Self {
        self.x_range = Some((lo, hi));
        self
    }

    pub fn with_y_range(mut self, lo: f64, hi: f64) -> Self {
        self.y_range = Some((lo, hi));
        self
    }

    pub fn with_series(mut self, series: Series) -> Self {
        self.series.push(series);
        self
    }

    pub fn with_note(mut self, note: impl Into<String>) -> Self {
        self.notes.push(note.into());
        self
    }
}

impl Series {
    pub fn new(
        label: impl Into<String>,
        points: Vec<(f64, f64)>,
        style: Style,
        color: usize,
    ) -> Self {
        Series {
            label: label.into(),
            points,
            style,
            color,
        }
    }
}

/// The palette colour for index `i` (wrapping).
pub fn palette_color(i: usize) -> RGBColor {
    let (r, g, b) = PALETTE[i % PALETTE.len()];
    RGBColor(r, g, b)
}

/// Renders the figure to encoded PNG bytes (8-bit RGB).
pub fn render_png(fig: &Figure) -> Result<Vec<u8>, PlotError> {
    let prepared = prepare_figure(fig)?;
    let (w, h) = (fig.width, fig.height);
    let mut rgb = vec![0u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        draw_figure(&root, fig, &prepared)?;
        root.present().map_err(draw_err)?;
    }
    let mut png = Vec::with_capacity(rgb.len() / 8);
    use image::ImageEncoder;
    image::codecs::png::PngEncoder::new(&mut png)
        .write_image(&rgb, w, h, image::ColorType::Rgb8)
        .map_err(|e| PlotError::Encode(e.to_string()))?;
    Ok(png)
}

/// Renders the figure to an SVG document. Text stays text (`<text>`
/// elements, font-family sans-serif).
pub fn render_svg(fig: &Figure) -> Result<String, PlotError> {
    let prepared = prepare_figure(fig)?;
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, (fig.width, fig.height)).into_drawing_area();
        draw_figure(&root, fig, &prepared)?;
        root.present().map_err(draw_err)?;
    }
    Ok(out)
}

pub(crate) fn draw_err<E: std::error::Error + Send + Sync>(
    e: plotters::drawing::DrawingAreaErrorKind<E>,
) -> PlotError {
    PlotError::Draw(e.to_string())
}

fn ensure_fonts() -> Result<(), PlotError> {
    static FONTS: OnceLock<Result<(), String>> = OnceLock::new();
    FONTS
        .get_or_init(|| {
            use plotters::style::{register_font, FontStyle};
            register_font(FONT, FontStyle::Normal, dejavu::sans::regular())
                .map_err(|_| "dejavu sans regular is not a valid font".to_string())?;
            register_font(FONT, FontStyle::Bold, dejavu::sans::bold())
                .map_err(|_| "dejavu sans bold is not a valid font".to_string())
        })
        .clone()
        .map_err(PlotError::Font)
}

// ---------------------------------------------------------------------------
// Preparation: validation, ranges and clipping, all before any pixel is drawn.

struct PreparedSeries<'a> {
    series: &'a Series,
    /// Clipped line pieces in axis space.
    pieces: Vec<Vec<(f64, f64)>>,
    /// Marker positions inside the plot range, in axis space.
    marks: Vec<(f64, f64)>,
}

struct PreparedPanel<'a> {
    panel: &'a Panel,
    rect: Rect,
    series: Vec<PreparedSeries<'a>>,
}

fn prepare_figure(fig: &Figure) -> Result<Vec<PreparedPanel<'_>>, PlotError> {
    ensure_fonts()?;
    if fig.width < 100 || fig.height < 100 || fig.width > MAX_SIDE || fig.height > MAX_SIDE {
        return Err(PlotError::Size {
            width: fig.width,
            height: fig.height,
        });
    }
    if fig.rows == 0 || fig.cols == 0 {
        return Err(PlotError::Layout(format!(
            "a {}x{} grid has no cells",
            fig.rows, fig.cols
        )));
    }
    if fig.panels.is_empty() {
        return Err(PlotError::Layout("the figure has no panels".into()));
    }
    if fig.panels.len() > fig.rows * fig.cols {
        return Err(PlotError::Layout(format!(
            "{} panels do not fit a {}x{} grid",
            fig.panels.len(),
            fig.rows,
            fig.cols
        )));
    }
    fig.panels.iter().map(prepare_panel).collect()
}

/// Value to axis space: `log10` on a log axis; `None` if it can't be drawn.
fn to_axis(v: f64, log: bool) -> Option<f64> {
    match (v.is_finite(), log) {
        (false, _) => None,
        (true, false) => Some(v),
        (true, true) if v > 0.0 => Some(v.log10()),
        _ => None,
    }
}

fn prepare_panel(panel: &Panel) -> Result<PreparedPanel<'_>, PlotError> {
    let fixed_x = fixed_range(panel, panel.x_range, panel.x_log, "x")?;
    let fixed_y = fixed_range(panel, panel.y_range, panel.y_log, "y")?;

    let mut converted = Vec::with_capacity(panel.series.len());
    for (i, s) in panel.series.iter().enumerate() {
        let name = if s.label.is_empty() {
            format!("#{}", i + 1)
        } else {
            s.label.clone()
        };
        let pts: Vec<Option<(f64, f64)>> = s
            .points
            .iter()
            .map(|&(x, y)| Some((to_axis(x, panel.x_log)?, to_axis(y, panel.y_log)?)))
            .collect();
        if pts.iter().all(Option::is_none) {
            let finite: Vec<_> = s
                .points
                .iter()
                .filter(|p| p.0.is_finite() && p.1.is_finite())
                .collect();
            if finite.is_empty() {
                return Err(PlotError::EmptySeries {
                    panel: panel.title.clone(),
                    series: name,
                });
            }
            let axis = if panel.y_log && finite.iter().all(|p| p.1 <= 0.0) {
                "y"
            } else {
                "x"
            };
            return Err(PlotError::NonPositiveLog {
                panel: panel.title.clone(),
                series: name,
                axis,
            });
        }
        converted.push(pts);
    }

    let all = || converted.iter().flatten().flatten();
    let (x0, x1) = match fixed_x {
        Some(r) => r,
        None => auto_range(all().map(|p| p.0), panel.x_log).ok_or_else(|| no_data(panel, "x"))?,
    };
    let (y0, y1) = match fixed_y {
        Some(r) => r,
        None => auto_range(all().map(|p| p.1), panel.y_log).ok_or_else(|| no_data(panel, "y"))?,
    };
    let rect = Rect { x0, x1, y0, y1 };

    let series = panel
        .series
        .iter()
        .zip(&converted)
        .map(|(s, pts)| {
            let pieces = if stroke_of(s.style).is_some() {
                clip_polyline(pts, &rect)
            } else {
                vec![]
            };
            let marks = if marker_of(s.style).is_some() {
                pts.iter()
                    .flatten()
                    .copied()
                    .filter(|&p| rect.contains(p))
                    .collect()
            } else {
                vec![]
            };
            PreparedSeries {
                series: s,
                pieces,
                marks,
            }
        })
        .collect();
    Ok(PreparedPanel {
        panel,
        rect,
        series,
    })
}

fn no_data(panel: &Panel, axis: &'static str) -> PlotError {
    PlotError::NoData {
        panel: panel.title.clone(),
        axis,
    }
}

fn fixed_range(
    panel: &Panel,
    range: Option<(f64, f64)>,
    log: bool,
    axis: &'static str,
) -> Result<Option<(f64, f64)>, PlotError> {
    let Some((lo, hi)) = range else {
        return Ok(None);
    };
    let bad = |reason| PlotError::InvalidRange {
        panel: panel.title.clone(),
        axis,
        lo,
        hi,
        reason,
    };
    if !(lo.is_finite() && hi.is_finite()) {
        return Err(bad("bounds must be finite"));
    }
    if lo >= hi {
        return Err(bad("min must be below max"));
    }
    if log && lo <= 0.0 {
        return Err(bad("a log axis needs positive bounds"));
    }
    Ok(Some(if log {
        (lo.log10(), hi.log10())
    } else {
        (lo, hi)
    }))
}

/// Data extent in axis space plus a 4 % margin each side.
fn auto_range(values: impl Iterator<Item = f64>, log: bool) -> Option<(f64, f64)> {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    if !(lo.is_finite() && hi.is_finite()) {
        return None;
    }
    let span = hi - lo;
    let pad = if span > 0.0 {
        0.04 * span
    } else if log {
        0.5
    } else if lo != 0.0 {
        0.05 * lo.abs()
    } else {
        0.5
    };
    Some((lo - pad, hi + pad))
}

/// Stroke width and dash pattern, `None` for marker-only styles.
fn stroke_of(style: Style) -> Option<(u32, &'static [f64])> {
    match style {
        Style::Line | Style::LinePoints(_) => Some((2, &[])),
        Style::Thick => Some((4, &[])),
        Style::Thin => Some((1, &[])),
        Style::Dashed => Some((2, &[9.0, 5.0])),
        Style::Dotted => Some((2, &[2.0, 4.0])),
        Style::DashDot => Some((2, &[9.0, 4.0, 2.0, 4.0])),
        Style::Points(_) => None,
    }
}

fn marker_of(style: Style) -> Option<Marker> {
    match style {
        Style::Points(m) | Style::LinePoints(m) => Some(m),
        _ => None,
    }
}

const MARKER_R: i32 = 4;

// ---------------------------------------------------------------------------
// Drawing.

fn draw_figure<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    fig: &Figure,
    prepared: &[PreparedPanel<'_>],
) -> Result<(), PlotError> {
    root.fill(&WHITE).map_err(draw_err)?;
    let grid = match &fig.footer {
        Some(text) if !text.is_empty() => {
            let (grid, footer) = root.split_vertically(fig.height - FOOTER_H);
            let style = (FONT, FOOTER_PX)
                .into_font()
                .color(&RGBColor(90, 90, 90))
                .pos(Pos::new(HPos::Left, VPos::Center));
            footer
                .draw(&Text::new(
                    text.as_str(),
                    (10, (FOOTER_H / 2) as i32),
                    style,
                ))
                .map_err(draw_err)?;
            grid
        }
        _ => root.clone(),
    };
    for (cell, p) in grid.split_evenly((fig.rows, fig.cols)).iter().zip(prepared) {
        draw_panel(cell, p)?;
    }
    Ok(())
}

fn text_width<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
    px: f64,
) -> Result<u32, PlotError> {
    let font = (FONT, px).into_text_style(area);
    area.estimate_text_size(text, &font)
        .map(|(w, _)| w)
        .map_err(draw_err)
}

fn max_text_width<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    texts: &[String],
    px: f64,
) -> Result<u32, PlotError> {
    texts
        .iter()
        .try_fold(0, |m, t| Ok(m.max(text_width(area, t, px)?)))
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

fn draw_panel<DB: DrawingBackend>(
    cell: &DrawingArea<DB, Shift>,
    p: &PreparedPanel<'_>,
) -> Result<(), PlotError> {
    let panel = p.panel;
    let r = p.rect;
    let (cw, ch) = cell.dim_in_pixel();
    let margin = 12u32;
    let title_h = if panel.title.is_empty() {
        0.0
    } else {
        TITLE_PX * 1.6
    };
    let x_desc_h = if panel.x_label.is_empty() {
        0
    } else {
        AXIS_LABEL_PX as u32 + 10
    };
    let y_desc_w = if panel.y_label.is_empty() {
        0
    } else {
        AXIS_LABEL_PX as u32 + 12
    };
    let x_area = TICK_PX as u32 + 14 + x_desc_h;

    let est_h = f64::from(ch) - title_h - f64::from(x_area + 2 * margin);
    let yt = fit_ticks(r.y0, r.y1, panel.y_log, est_h, |_| Ok(TICK_PX * 1.8))?;
    let y_area = max_text_width(cell, &yt.labels, TICK_PX)? + 14 + y_desc_w;
    let est_w = f64::from(cw) - f64::from(y_area + 2 * margin + 8);
    let xt = fit_ticks(r.x0, r.x1, panel.x_log, est_w, |t| {
        Ok(f64::from(max_text_width(cell, &t.labels, TICK_PX)?) + 24.0)
    })?;

    let mut builder = ChartBuilder::on(cell);
    builder
        .margin(margin)
        .margin_right(margin + 8)
        .x_label_area_size(x_area)
        .y_label_area_size(y_area);
    if !panel.title.is_empty() {
        // Not `.into_font().style(Bold)`: plotters 0.3.7 keeps the regular
        // glyphs then; the 3-tuple loads the bold face.
        builder.caption(&panel.title, (FONT, TITLE_PX, FontStyle::Bold));
    }
    let xspec = AxisSpec {
        lo: r.x0,
        hi: r.x1,
        ticks: xt,
    };
    let yspec = AxisSpec {
        lo: r.y0,
        hi: r.y1,
        ticks: yt,
    };
    let mut chart = builder.build_cartesian_2d(xspec, yspec).map_err(draw_err)?;
    let mut mesh = chart.configure_mesh();
    mesh.label_style((FONT, TICK_PX))
        .axis_desc_style((FONT, AXIS_LABEL_PX))
        .bold_line_style(RGBColor(210, 210, 210))
        .light_line_style(RGBColor(238, 238, 238))
        .axis_style(BLACK);
    if !panel.x_label.is_empty() {
        mesh.x_desc(panel.x_label.as_str());
    }
    if !panel.y_label.is_empty() {
        mesh.y_desc(panel.y_label.as_str());
    }
    mesh.draw().map_err(draw_err)?;
    draw_contents(&chart, p)?;
    Ok(())
}

type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<AxisSpec, AxisSpec>>;

/// One axis in axis space with our own ticks. (plotters' `WithKeyPoints`
/// over `f64` cannot be used with `configure_mesh`: it has no value
/// formatter.)
struct AxisSpec {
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

fn draw_contents<DB: DrawingBackend>(
    chart: &Chart<'_, DB>,
    p: &PreparedPanel<'_>,
) -> Result<(), PlotError> {
    let plot = chart.plotting_area();
    let base = plot.get_base_pixel();
    let area = plot.strip_coord_spec();
    let (pw, ph) = area.dim_in_pixel();
    let to_px = |q: &(f64, f64)| -> Px {
        let (x, y) = chart.backend_coord(q);
        (x - base.0, y - base.1)
    };

    // Data, and pixel samples of it for placing the legend and notes.
    let mut samples: Vec<(f64, f64)> = vec![];
    for s in &p.series {
        let color = palette_color(s.series.color);
        if let Some((width, pattern)) = stroke_of(s.series.style) {
            let style = color.stroke_width(width);
            for piece in &s.pieces {
                let px: Vec<Px> = piece.iter().map(to_px).collect();
                let fpx: Vec<(f64, f64)> = px
                    .iter()
                    .map(|&(x, y)| (f64::from(x), f64::from(y)))
                    .collect();
                sample_polyline(&fpx, 6.0, &mut samples);
                for d in dash(&px, pattern) {
                    area.draw(&PathElement::new(d, style)).map_err(draw_err)?;
                }
            }
        }
        if let Some(marker) = marker_of(s.series.style) {
            let min_gap = match s.series.style {
                Style::LinePoints(_) => f64::from(3 * MARKER_R),
                _ => 0.0,
            };
            let mut last: Option<Px> = None;
            for q in &s.marks {
                let c = to_px(q);
                if let Some(l) = last {
                    if f64::from(c.0 - l.0).hypot(f64::from(c.1 - l.1)) < min_gap {
                        continue;
                    }
                }
                samples.push((f64::from(c.0), f64::from(c.1)));
                draw_marker(&area, c, marker, MARKER_R, color)?;
                last = Some(c);
            }
        }
    }

    // Frame.
    area.draw(&Rectangle::new(
        [(0, 0), (pw as i32 - 1, ph as i32 - 1)],
        BLACK.stroke_width(1),
    ))
    .map_err(draw_err)?;

    let plot_size = (f64::from(pw), f64::from(ph));
    let inset = 8.0;
    let pad = 8.0;
    let row_h = LEGEND_PX + 6.0;
    let sample_w = 34.0;

    let entries: Vec<&Series> = p
        .series
        .iter()
        .map(|s| s.series)
        .filter(|s| !s.label.is_empty())
        .collect();
    let mut legend_corner = None;
    if !entries.is_empty() {
        let labels: Vec<String> = entries.iter().map(|s| s.label.clone()).collect();
        let tw = f64::from(max_text_width(&area, &labels, LEGEND_PX)?);
        let size = (
            pad + sample_w + 8.0 + tw + pad,
            2.0 * pad + row_h * entries.len() as f64 - 6.0,
        );
        let corner = emptiest_corner(
            &samples,
            plot_size,
            size,
            inset,
            &[
                Corner::TopRight,
                Corner::TopLeft,
                Corner::BottomRight,
                Corner::BottomLeft,
            ],
            None,
        );
        legend_corner = Some(corner);
        let (x0, y0) = corner_origin(corner, plot_size, size, inset);
        draw_box(&area, (x0, y0), size, true)?;
        for (i, s) in entries.iter().enumerate() {
            let cy = (y0 + pad + row_h * i as f64 + (row_h - 6.0) / 2.0).round() as i32;
            let sx0 = (x0 + pad).round() as i32;
            let sx1 = (x0 + pad + sample_w).round() as i32;
            let color = palette_color(s.color);
            if let Some((width, pattern)) = stroke_of(s.style) {
                for d in dash(&[(sx0, cy), (sx1, cy)], pattern) {
                    area.draw(&PathElement::new(d, color.stroke_width(width)))
                        .map_err(draw_err)?;
                }
            }
            if let Some(m) = marker_of(s.style) {
                draw_marker(&area, ((sx0 + sx1) / 2, cy), m, MARKER_R, color)?;
            }
            let style = (FONT, LEGEND_PX)
                .into_font()
                .color(&BLACK)
                .pos(Pos::new(HPos::Left, VPos::Center));
            area.draw(&Text::new(s.label.as_str(), (sx1 + 8, cy), style))
                .map_err(draw_err)?;
        }
    }

    let notes: Vec<String> = p
        .panel
        .notes
        .iter()
        .filter(|n| !n.is_empty())
        .cloned()
        .collect();
    if !notes.is_empty() {
        let tw = f64::from(max_text_width(&area, &notes, LEGEND_PX)?);
        let size = (pad + tw + pad, 2.0 * pad + row_h * notes.len() as f64 - 6.0);
        let corner = emptiest_corner(
            &samples,
            plot_size,
            size,
            inset,
            &[
                Corner::TopLeft,
                Corner::TopRight,
                Corner::BottomLeft,
                Corner::BottomRight,
            ],
            legend_corner,
        );
        let (x0, y0) = corner_origin(corner, plot_size, size, inset);
        draw_box(&area, (x0, y0), size, false)?;
        for (i, n) in notes.iter().enumerate() {
            let cy = (y0 + pad + row_h * i as f64 + (row_h - 6.0) / 2.0).round() as i32;
            let style = (FONT, LEGEND_PX)
                .into_font()
                .color(&BLACK)
                .pos(Pos::new(HPos::Left, VPos::Center));
            area.draw(&Text::new(
                n.as_str(),
                ((x0 + pad).round() as i32, cy),
                style,
            ))
            .map_err(draw_err)?;
        }
    }
    Ok(())
}

fn draw_box<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    (x0, y0): (f64, f64),
    (w, h): (f64, f64),
    border: bool,
) -> Result<(), PlotError> {
    let a = (x0.round() as i32, y0.round() as i32);
    let b = ((x0 + w).round() as i32, (y0 + h).round() as i32);
    area.draw(&Rectangle::new([a, b], WHITE.mix(0.85).filled()))
        .map_err(draw_err)?;
    if border {
        area.draw(&Rectangle::new(
            [a, b],
            RGBColor(170, 170, 170).stroke_width(1),
        ))
        .map_err(draw_err)?;
    }
    Ok(())
}
