//! Drawing one panel: the title, the axes, the data, then the legend and the
//! notes where they cover no data. A panel is laid out by the first of four
//! plans that works: both boxes inside the plot area; the notes in a strip
//! below it; the legend there (its entries side by side); both there, the
//! legend above the notes. Inside, a box takes the first free position of
//! `place` (no drawn point or segment under it); a plan that finds none for
//! a box it keeps inside is dropped. The last plan keeps no box inside, so
//! it always works.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::axis::{build_chart, draw_mesh, Chart};
use super::elements::{dash, draw_marker, Px};
use super::place::{place_inside, Drawn, INSET, LEGEND_ORDER, NOTES_ORDER};
use super::text::{draw_legend, draw_notes, Boxes, LegendLayout};
use super::{
    draw_err, heat, marker_of, palette_color, stroke_of, BoxKind, PanelLayout, PlotError,
    PreparedPanel, PxRect, Raster, Rasters, Style, TextBox, FONT, MARKER_R, TITLE_PX,
};

const MARGIN: u32 = 12;

/// Which boxes go outside the plot area.
#[derive(Debug, Clone, Copy)]
struct Plan {
    legend_out: bool,
    notes_out: bool,
}

const fn plan(legend_out: bool, notes_out: bool) -> Plan {
    Plan {
        legend_out,
        notes_out,
    }
}

/// In the order they are tried.
const PLANS: [Plan; 4] = [
    plan(false, false),
    plan(false, true),
    plan(true, false),
    plan(true, true),
];

/// The boxes' rectangles (figure pixels) under a plan that works.
struct Placed {
    plan: Plan,
    legend: Option<PxRect>,
    notes: Option<PxRect>,
}

type Area<DB> = DrawingArea<DB, Shift>;

/// Draws the panel in `cell` and says where its plot area and boxes went.
pub(super) fn draw_panel<DB: DrawingBackend>(
    cell: &Area<DB>,
    p: &PreparedPanel<'_>,
    rasters: &mut Rasters,
) -> Result<PanelLayout, PlotError> {
    let body = cell.margin(MARGIN, MARGIN, MARGIN, MARGIN + 8);
    let body = if p.panel.title.is_empty() {
        body
    } else {
        // Not `.into_font().style(Bold)`: plotters 0.3.7 keeps the regular
        // glyphs then; the 3-tuple loads the bold face.
        let style = (FONT, TITLE_PX, FontStyle::Bold);
        body.titled(&p.panel.title, style).map_err(draw_err)?
    };
    // A colour map's key takes a column right of everything else.
    let (body, key_area) = match &p.panel.heatmap {
        Some(_) => {
            let w = body.dim_in_pixel().0;
            let (main, key) = body.split_horizontally(w.saturating_sub(heat::KEY_W));
            (main, Some(key))
        }
        None => (body, None),
    };
    let boxes = Boxes::measure(&body, p, INSET)?;
    let mut placed = None;
    for plan in PLANS {
        placed = place(&body, p, &boxes, plan)?;
        if placed.is_some() {
            break;
        }
    }
    let placed = placed.expect("the last plan keeps no box inside");
    let (chart_area, _) = split(&body, &boxes, placed.plan);
    let mut chart = build_chart(&chart_area, p)?;
    draw_mesh(&mut chart, p)?;
    draw_heatmap(&chart, p, rasters)?;
    draw_data(&chart, p)?;
    let key = match (&p.panel.heatmap, &key_area) {
        (Some(map), Some(area)) => {
            let plot = plot_rect(&chart);
            Some(heat::draw_key(area, map, (plot.top, plot.bottom))?)
        }
        _ => None,
    };
    if let (Some(r), Some(l)) = (&placed.legend, legend_layout(&boxes, placed.plan)) {
        draw_legend(&body, r, &boxes.entries, l)?;
    }
    if let Some(r) = &placed.notes {
        draw_notes(&body, r, &boxes.notes)?;
    }
    let mut layout = layout_of(&chart, p, &placed);
    layout.boxes.extend(key.map(|rect| TextBox {
        kind: BoxKind::ColourKey,
        rect,
        inside: false,
    }));
    Ok(layout)
}

/// The colour map's pixels over the plot area: drawn, or collected to be
/// embedded (`Rasters`).
fn draw_heatmap<DB: DrawingBackend>(
    chart: &Chart<'_, DB>,
    p: &PreparedPanel<'_>,
    rasters: &mut Rasters,
) -> Result<(), PlotError> {
    let Some(map) = &p.panel.heatmap else {
        return Ok(());
    };
    let area = chart.plotting_area().strip_coord_spec();
    let size = area.dim_in_pixel();
    let rgb = heat::raster(map, size, (p.rect.x0, p.rect.x1), (p.rect.y0, p.rect.y1));
    match rasters {
        Rasters::Draw => {
            for (i, px) in rgb.chunks_exact(3).enumerate() {
                if px != [255, 255, 255] {
                    let (x, y) = ((i as u32 % size.0) as i32, (i as u32 / size.0) as i32);
                    area.draw_pixel((x, y), &RGBColor(px[0], px[1], px[2]))
                        .map_err(draw_err)?;
                }
            }
        }
        Rasters::Collect(out) => out.push(Raster {
            origin: area.get_base_pixel(),
            size,
            rgb,
        }),
    }
    Ok(())
}

/// The legend's layout under `plan`: stacked inside, flowed below.
fn legend_layout<'b>(boxes: &'b Boxes<'_>, plan: Plan) -> Option<&'b LegendLayout> {
    if plan.legend_out {
        boxes.flowed.as_ref()
    } else {
        boxes.stacked.as_ref()
    }
}

/// The boxes `plan` puts in the strip below the plot area, top to bottom.
fn strip_boxes(boxes: &Boxes<'_>, plan: Plan) -> Vec<(f64, f64)> {
    let legend = legend_layout(boxes, plan).filter(|_| plan.legend_out);
    let notes = boxes.notes_size.filter(|_| plan.notes_out);
    legend.map(|l| l.size).into_iter().chain(notes).collect()
}

/// The chart area and, when `plan` puts a box there, the strip below it.
fn split<DB: DrawingBackend>(
    body: &Area<DB>,
    boxes: &Boxes<'_>,
    plan: Plan,
) -> (Area<DB>, Option<Area<DB>>) {
    let stacked = strip_boxes(boxes, plan);
    if stacked.is_empty() {
        return (body.clone(), None);
    }
    let height: f64 = stacked.iter().map(|b| b.1 + INSET).sum::<f64>() + INSET;
    let h = body.dim_in_pixel().1;
    let (chart, strip) = body.split_vertically(h.saturating_sub(height as u32));
    (chart, Some(strip))
}

/// Where the boxes go under `plan`, or `None` if a box it keeps inside
/// finds no free position.
fn place<DB: DrawingBackend>(
    body: &Area<DB>,
    p: &PreparedPanel<'_>,
    boxes: &Boxes<'_>,
    plan: Plan,
) -> Result<Option<Placed>, PlotError> {
    let (chart_area, strip) = split(body, boxes, plan);
    let chart = build_chart(&chart_area, p)?;
    let plot = plot_rect(&chart);
    let drawn = drawn(&chart, p);
    // Below the plot area: at its left edge (or as far left as the box
    // needs to fit the panel), stacked from the strip's top.
    let (bx, _) = body.get_base_pixel();
    let right = f64::from(bx) + f64::from(body.dim_in_pixel().0);
    let mut below = strip.map(|s| f64::from(s.get_base_pixel().1) + INSET);
    let mut outside = |size: (f64, f64)| {
        let y = below.as_mut().expect("a box outside has a strip");
        let x = plot.left.min(right - size.0).max(f64::from(bx));
        let r = PxRect::at((x, *y), size);
        *y += size.1 + INSET;
        r
    };
    let legend = match legend_layout(boxes, plan) {
        None => None,
        Some(l) if plan.legend_out => Some(outside(l.size)),
        Some(l) => match place_inside(&plot, l.size, &drawn, &LEGEND_ORDER, &[]) {
            None => return Ok(None),
            r => r,
        },
    };
    let notes = match boxes.notes_size {
        None => None,
        Some(size) if plan.notes_out => Some(outside(size)),
        Some(size) => {
            let taken: Vec<PxRect> = legend
                .iter()
                .copied()
                .filter(|_| !plan.legend_out)
                .collect();
            match place_inside(&plot, size, &drawn, &NOTES_ORDER, &taken) {
                None => return Ok(None),
                r => r,
            }
        }
    };
    Ok(Some(Placed {
        plan,
        legend,
        notes,
    }))
}

/// The plot area in figure pixels (the pixels of the range's ends).
fn plot_rect<DB: DrawingBackend>(chart: &Chart<'_, DB>) -> PxRect {
    let plot = chart.plotting_area();
    let (x, y) = plot.get_base_pixel();
    let (w, h) = plot.dim_in_pixel();
    PxRect {
        left: f64::from(x),
        top: f64::from(y),
        right: f64::from(x + w as i32 - 1),
        bottom: f64::from(y + h as i32 - 1),
    }
}

/// Each series' clipped line pieces and its markers, in figure pixels.
fn pixels<DB: DrawingBackend>(
    chart: &Chart<'_, DB>,
    s: &super::PreparedSeries<'_>,
) -> (Vec<Vec<Px>>, Vec<Px>) {
    let to_px = |q: &(f64, f64)| chart.backend_coord(q);
    let pieces = s
        .pieces
        .iter()
        .map(|pc| pc.iter().map(to_px).collect())
        .collect();
    (pieces, s.marks.iter().map(to_px).collect())
}

/// Everything the data of `p` draws, for placing the boxes.
fn drawn<DB: DrawingBackend>(chart: &Chart<'_, DB>, p: &PreparedPanel<'_>) -> Drawn {
    let f = |q: &Px| (f64::from(q.0), f64::from(q.1));
    let mut d = Drawn::default();
    for s in &p.series {
        let (pieces, marks) = pixels(chart, s);
        for pc in &pieces {
            d.segments
                .extend(pc.windows(2).map(|w| (f(&w[0]), f(&w[1]))));
        }
        d.marks.extend(marks.iter().map(f));
    }
    if let Some(map) = &p.panel.heatmap {
        let ranges = ((p.rect.x0, p.rect.x1), (p.rect.y0, p.rect.y1));
        d.areas
            .extend(heat::extent(map, &plot_rect(chart), ranges.0, ranges.1));
    }
    d
}

/// The data, then the frame of the plot area.
fn draw_data<DB: DrawingBackend>(
    chart: &Chart<'_, DB>,
    p: &PreparedPanel<'_>,
) -> Result<(), PlotError> {
    let area = chart.plotting_area().strip_coord_spec();
    let base = area.get_base_pixel();
    let local = |q: Px| (q.0 - base.0, q.1 - base.1);
    for s in &p.series {
        let color = palette_color(s.series.color);
        let (pieces, marks) = pixels(chart, s);
        if let Some((width, pattern)) = stroke_of(s.series.style) {
            for piece in pieces {
                let px: Vec<Px> = piece.into_iter().map(local).collect();
                for d in dash(&px, pattern) {
                    area.draw(&PathElement::new(d, color.stroke_width(width)))
                        .map_err(draw_err)?;
                }
            }
        }
        if let Some(marker) = marker_of(s.series.style) {
            // A dense line-with-markers series skips a marker closer than
            // 3 radii to the previous one.
            let min_gap = match s.series.style {
                Style::LinePoints(_) => f64::from(3 * MARKER_R),
                _ => 0.0,
            };
            let mut last: Option<Px> = None;
            for c in marks.into_iter().map(local) {
                if last.is_some_and(|l| f64::from(c.0 - l.0).hypot(f64::from(c.1 - l.1)) < min_gap)
                {
                    continue;
                }
                draw_marker(&area, c, marker, MARKER_R, color)?;
                last = Some(c);
            }
        }
    }
    let (pw, ph) = area.dim_in_pixel();
    area.draw(&Rectangle::new(
        [(0, 0), (pw as i32 - 1, ph as i32 - 1)],
        BLACK.stroke_width(1),
    ))
    .map_err(draw_err)
}

fn layout_of<DB: DrawingBackend>(
    chart: &Chart<'_, DB>,
    p: &PreparedPanel<'_>,
    placed: &Placed,
) -> PanelLayout {
    let boxes = [
        (BoxKind::Legend, placed.legend, placed.plan.legend_out),
        (BoxKind::Notes, placed.notes, placed.plan.notes_out),
    ];
    PanelLayout {
        plot: plot_rect(chart),
        x_range: (p.rect.x0, p.rect.x1),
        y_range: (p.rect.y0, p.rect.y1),
        boxes: boxes
            .into_iter()
            .filter_map(|(kind, rect, out)| {
                rect.map(|rect| TextBox {
                    kind,
                    rect,
                    inside: !out,
                })
            })
            .collect(),
    }
}
