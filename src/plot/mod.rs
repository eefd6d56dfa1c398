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
//! - The legend (labelled series only) and the notes never cover data: each
//!   goes to the first position along the edges of the plot area where its
//!   box touches no drawn point or segment; when there is none, the legend
//!   goes to a column right of the plot area and the notes to a strip below
//!   it (`panel`, `place`). [`layout`] reports where everything went.
//! - `LinePoints` skips a marker closer than 3 marker radii to the previous
//!   one, so a dense series stays readable; `Points` draws every point.

mod axis;
mod elements;
mod geom;
mod heat;
mod panel;
mod place;
mod text;
mod ticks;

pub use heat::{Heatmap, SymLog};
pub use ticks::{axis_ticks, format_value, Ticks};

use geom::{clip_polyline, Rect};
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
    /// Text lines drawn in a box where it covers no data: inside the plot
    /// area if there is room, else below it.
    pub notes: Vec<String>,
    /// A colour map drawn under the series (linear axes only), with its
    /// colour key right of the plot area; no text box goes over it.
    #[serde(default)]
    pub heatmap: Option<Heatmap>,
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

/// A rectangle in figure pixels (origin top left, y down).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PxRect {
    pub left: f64,
    pub top: f64,
    pub right: f64,
    pub bottom: f64,
}

/// Which text box.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BoxKind {
    Legend,
    Notes,
    /// The colour key of a colour map (always outside the plot area).
    ColourKey,
}

/// A legend or notes box as drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TextBox {
    pub kind: BoxKind,
    pub rect: PxRect,
    /// Inside the plot area (else in the legend column or the notes strip).
    pub inside: bool,
}

/// Where a panel was drawn ([`layout`]).
#[derive(Debug, Clone, PartialEq)]
pub struct PanelLayout {
    /// The plot area. A value at fraction f of `x_range` is drawn at
    /// x = left + f (right - left), one at fraction g of `y_range` at
    /// y = bottom - g (bottom - top), both rounded to whole pixels.
    pub plot: PxRect,
    /// The axis ranges in axis space (log10 of the values on a log axis).
    pub x_range: (f64, f64),
    pub y_range: (f64, f64),
    pub boxes: Vec<TextBox>,
}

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

    pub fn with_heatmap(mut self, map: Heatmap) -> Self {
        self.heatmap = Some(map);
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
        draw_figure(&root, fig, &prepared, &mut Rasters::Draw)?;
        root.present().map_err(draw_err)?;
    }
    encode_png(&rgb, (w, h))
}

/// Where each panel of the figure is drawn (plot area, axis ranges, legend
/// and notes boxes), in panel order: the figure is rendered (to SVG, then
/// dropped) and the layout of that rendering returned.
pub fn layout(fig: &Figure) -> Result<Vec<PanelLayout>, PlotError> {
    let prepared = prepare_figure(fig)?;
    let mut out = String::new();
    let root = SVGBackend::with_string(&mut out, (fig.width, fig.height)).into_drawing_area();
    draw_figure(&root, fig, &prepared, &mut Rasters::Collect(Vec::new()))
}

/// Renders the figure to an SVG document. Text stays text (`<text>`
/// elements, font-family sans-serif); a colour map is one embedded PNG
/// `<image>` per panel, placed under everything else.
pub fn render_svg(fig: &Figure) -> Result<String, PlotError> {
    let prepared = prepare_figure(fig)?;
    let mut out = String::new();
    let mut rasters = Rasters::Collect(Vec::new());
    {
        let root = SVGBackend::with_string(&mut out, (fig.width, fig.height)).into_drawing_area();
        draw_figure(&root, fig, &prepared, &mut rasters)?;
        root.present().map_err(draw_err)?;
    }
    match rasters {
        Rasters::Collect(images) if !images.is_empty() => embed_rasters(&out, &images),
        _ => Ok(out),
    }
}

/// What the renderer does with a colour map's pixels: draws them (PNG), or
/// collects them to embed as images afterwards (SVG).
pub(crate) enum Rasters {
    Draw,
    Collect(Vec<Raster>),
}

/// A colour map's pixels: RGB rows from the top, `size` pixels, with the
/// top left corner at `origin` (figure pixels).
pub(crate) struct Raster {
    pub origin: (i32, i32),
    pub size: (u32, u32),
    pub rgb: Vec<u8>,
}

fn encode_png(rgb: &[u8], (w, h): (u32, u32)) -> Result<Vec<u8>, PlotError> {
    let mut png = Vec::with_capacity(rgb.len() / 8);
    use image::ImageEncoder;
    image::codecs::png::PngEncoder::new(&mut png)
        .write_image(rgb, w, h, image::ColorType::Rgb8)
        .map_err(|e| PlotError::Encode(e.to_string()))?;
    Ok(png)
}

/// `svg` with each raster as an `<image>` right after the background
/// rectangle, so that everything the renderer drew lies over it.
fn embed_rasters(svg: &str, rasters: &[Raster]) -> Result<String, PlotError> {
    use base64::Engine;
    let at = svg
        .find("<rect")
        .and_then(|i| svg[i..].find("/>").map(|j| i + j + 2))
        .ok_or_else(|| PlotError::Draw("svg without a background rectangle".into()))?;
    let mut images = String::new();
    for r in rasters {
        let data = base64::engine::general_purpose::STANDARD.encode(encode_png(&r.rgb, r.size)?);
        images.push_str(&format!(
            "\n<image x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" preserveAspectRatio=\"none\" href=\"data:image/png;base64,{data}\"/>",
            r.origin.0, r.origin.1, r.size.0, r.size.1
        ));
    }
    Ok(format!("{}{images}{}", &svg[..at], &svg[at..]))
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

    check_heatmap(panel)?;
    // The colour map's corners count for the ranges, as data points do.
    let corners: Vec<(f64, f64)> = panel
        .heatmap
        .iter()
        .flat_map(|m| {
            let ((a, b), (c, d)) = (m.x_range, m.y_range);
            [(a, c), (b, d)]
        })
        .collect();
    let all = || converted.iter().flatten().flatten().chain(&corners);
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

/// A colour map must be drawable, on linear axes.
fn check_heatmap(panel: &Panel) -> Result<(), PlotError> {
    let Some(map) = &panel.heatmap else {
        return Ok(());
    };
    let problem = if panel.x_log || panel.y_log {
        Some("a colour map needs linear axes".to_string())
    } else {
        map.problem()
    };
    match problem {
        Some(p) => Err(PlotError::Layout(format!("panel '{}': {p}", panel.title))),
        None => Ok(()),
    }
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
    rasters: &mut Rasters,
) -> Result<Vec<PanelLayout>, PlotError> {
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
    grid.split_evenly((fig.rows, fig.cols))
        .iter()
        .zip(prepared)
        .map(|(cell, p)| panel::draw_panel(cell, p, rasters))
        .collect()
}
