//! The plot module: a Figure description rendered to PNG and SVG, checked on the
//! pixels (size, ink, dashes, clipping) and on the SVG text (labels, legend, escaping),
//! the tick choice of linear and log axes, and where the legend and notes go.

use granchain::plot::{
    axis_ticks, format_value, layout, palette_color, render_png, render_svg, BoxKind, Figure,
    Marker, Panel, PlotError, Series, Style, GRID_2X2_SIZE, SINGLE_SIZE,
};

// ---- helpers --------------------------------------------------------------

fn sine(n: usize, color: usize, style: Style, label: &str) -> Series {
    let pts = (0..n)
        .map(|i| {
            let x = i as f64 * 0.01;
            (x, (x + color as f64).sin())
        })
        .collect();
    Series::new(label, pts, style, color)
}

fn simple_panel() -> Panel {
    Panel::new("Pulse front", "granule index n", "velocity v_n")
        .with_series(sine(200, 0, Style::Line, "v(t)"))
        .with_note("gamma = 0.1")
}

/// Width and height from the IHDR chunk, after checking the signature.
fn png_header(png: &[u8]) -> (u32, u32) {
    assert!(png.len() > 33, "png too short: {} bytes", png.len());
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "png signature");
    assert_eq!(&png[12..16], b"IHDR", "first chunk must be IHDR");
    let w = u32::from_be_bytes(png[16..20].try_into().unwrap());
    let h = u32::from_be_bytes(png[20..24].try_into().unwrap());
    (w, h)
}

fn decode(png: &[u8]) -> image::RgbImage {
    image::load_from_memory(png).expect("png decodes").to_rgb8()
}

/// Text content of every `<text>` element.
fn svg_texts(svg: &str) -> Vec<String> {
    svg.split("<text")
        .skip(1)
        .filter_map(|chunk| {
            let start = chunk.find('>')? + 1;
            let end = chunk.find("</text>")?;
            Some(chunk[start..end].trim().to_string())
        })
        .collect()
}

fn count_color(img: &image::RgbImage, rgb: (u8, u8, u8), rows: std::ops::Range<u32>) -> usize {
    let mut n = 0;
    for y in rows {
        for x in 0..img.width() {
            let p = img.get_pixel(x, y).0;
            if (i32::from(p[0]) - i32::from(rgb.0)).abs() <= 12
                && (i32::from(p[1]) - i32::from(rgb.1)).abs() <= 12
                && (i32::from(p[2]) - i32::from(rgb.2)).abs() <= 12
            {
                n += 1;
            }
        }
    }
    n
}

// ---- PNG ------------------------------------------------------------------

#[test]
fn png_single_panel_has_default_size() {
    let fig = Figure::single(simple_panel());
    assert_eq!((fig.width, fig.height), SINGLE_SIZE);
    assert_eq!(SINGLE_SIZE, (900, 650));
    let png = render_png(&fig).unwrap();
    assert_eq!(png_header(&png), (900, 650));
    let img = decode(&png);
    assert_eq!(img.dimensions(), (900, 650));
}

#[test]
fn png_2x2_has_default_size() {
    let panels = (0..4).map(|_| simple_panel()).collect();
    let fig = Figure::new(panels, 2, 2);
    assert_eq!(GRID_2X2_SIZE, (1200, 900));
    let png = render_png(&fig).unwrap();
    assert_eq!(png_header(&png), (1200, 900));
}

#[test]
fn png_is_not_blank_and_has_title_text() {
    let png = render_png(&Figure::single(simple_panel())).unwrap();
    let img = decode(&png);
    let mut colors = std::collections::HashSet::new();
    for p in img.pixels() {
        colors.insert(p.0);
    }
    assert!(colors.len() > 20, "only {} distinct colours", colors.len());

    // The title sits centred in the top ~40 px: antialiased dark glyph pixels.
    let (w, _) = img.dimensions();
    let mut dark = 0;
    for y in 0..40 {
        for x in w / 3..2 * w / 3 {
            let p = img.get_pixel(x, y).0;
            if p.iter().map(|&c| u32::from(c)).sum::<u32>() < 200 {
                dark += 1;
            }
        }
    }
    assert!(dark > 30, "no title text pixels ({dark})");
}

#[test]
fn footer_text_is_drawn() {
    // Bottom-left strip: empty without a footer (the x label is centred).
    let ink = |img: &image::RgbImage| {
        let h = img.height();
        (h - 22..h)
            .flat_map(|y| (0..250).map(move |x| (x, y)))
            .filter(|&(x, y)| img.get_pixel(x, y).0 != [255, 255, 255])
            .count()
    };
    let plain = decode(&render_png(&Figure::single(simple_panel())).unwrap());
    let fig = Figure::single(simple_panel()).with_footer("granchain abc123 seed 7");
    let with = decode(&render_png(&fig).unwrap());
    assert_eq!(ink(&plain), 0);
    assert!(ink(&with) > 50, "footer ink {}", ink(&with));
}

#[test]
fn dashed_line_draws_fewer_pixels_than_solid() {
    let flat = |style| {
        let s = Series::new("", vec![(0.0, 0.5), (1.0, 0.5)], style, 1);
        let fig = Figure::single(Panel::new("", "", "").with_y_range(0.0, 1.0).with_series(s));
        let img = decode(&render_png(&fig).unwrap());
        let h = img.height();
        count_color(&img, (213, 94, 0), 0..h)
    };
    let solid = flat(Style::Line);
    assert!(solid > 500, "solid line not drawn ({solid} px)");
    for style in [Style::Dashed, Style::Dotted, Style::DashDot] {
        let n = flat(style);
        assert!(
            n > solid / 5 && n < solid * 4 / 5,
            "{style:?}: {n} px vs solid {solid} px"
        );
    }
    assert!(flat(Style::Thick) > solid * 3 / 2);
}

#[test]
fn lines_are_clipped_to_a_fixed_range() {
    // Without clipping the spike to y = 100 would cross the title band.
    let s = Series::new(
        "",
        vec![(0.0, 0.0), (1.0, 100.0), (2.0, 0.0)],
        Style::Thick,
        1,
    );
    let fig = Figure::single(
        Panel::new("", "x", "y")
            .with_y_range(-1.0, 1.0)
            .with_series(s),
    );
    let img = decode(&render_png(&fig).unwrap());
    assert_eq!(count_color(&img, (213, 94, 0), 0..10), 0);
    assert!(count_color(&img, (213, 94, 0), 0..img.height()) > 100);
}

#[test]
fn every_style_and_marker_renders() {
    let markers = [
        Marker::Circle,
        Marker::Square,
        Marker::Diamond,
        Marker::Triangle,
        Marker::Cross,
        Marker::Star,
    ];
    let mut styles = vec![
        Style::Line,
        Style::Dashed,
        Style::Dotted,
        Style::DashDot,
        Style::Thick,
        Style::Thin,
    ];
    styles.extend(markers.iter().map(|&m| Style::Points(m)));
    styles.extend(markers.iter().map(|&m| Style::LinePoints(m)));
    let mut panel = Panel::new("styles", "x", "y");
    for (i, &style) in styles.iter().enumerate() {
        let pts = (0..30)
            .map(|k| (k as f64, i as f64 + 0.02 * k as f64))
            .collect();
        panel = panel.with_series(Series::new(format!("s{i}"), pts, style, i));
    }
    let fig = Figure::single(panel);
    render_png(&fig).unwrap();
    let texts = svg_texts(&render_svg(&fig).unwrap());
    for i in 0..styles.len() {
        assert!(
            texts.contains(&format!("s{i}")),
            "legend entry s{i} missing"
        );
    }
}

#[test]
fn large_2x2_figure_renders() {
    let panels = (0..4)
        .map(|k| {
            Panel::new(format!("panel {k}"), "t", "E")
                .with_series(sine(2000, k, Style::Line, "a"))
                .with_series(sine(2000, k + 1, Style::Dashed, "b"))
        })
        .collect();
    let fig = Figure::new(panels, 2, 2).with_footer("provenance");
    let png = render_png(&fig).unwrap();
    assert_eq!(png_header(&png), (1200, 900));
    assert!(render_svg(&fig).unwrap().contains("panel 3"));
}

// ---- SVG ------------------------------------------------------------------

#[test]
fn svg_has_title_axis_labels_legend_notes_footer() {
    let panel = simple_panel().with_series(sine(50, 2, Style::Dashed, ""));
    let svg = render_svg(&Figure::single(panel).with_footer("run 42")).unwrap();
    assert!(svg.starts_with("<svg"), "{}", &svg[..40.min(svg.len())]);
    let texts = svg_texts(&svg);
    for want in [
        "Pulse front",
        "granule index n",
        "velocity v_n",
        "v(t)",
        "gamma = 0.1",
        "run 42",
    ] {
        assert!(
            texts.iter().any(|t| t == want),
            "no <text> {want:?} in {texts:?}"
        );
    }
    // The unlabelled series gets no legend entry (not even an empty one).
    assert_eq!(texts.iter().filter(|t| *t == "v(t)").count(), 1);
    assert_eq!(texts.iter().filter(|t| t.is_empty()).count(), 0);
}

#[test]
fn svg_escapes_markup_in_text() {
    let panel = Panel::new("a < b & c", "x", "y").with_series(sine(10, 0, Style::Line, ""));
    let svg = render_svg(&Figure::single(panel)).unwrap();
    assert!(svg.contains("a &lt; b &amp; c"));
    assert!(!svg.contains("a < b & c"));
}

#[test]
fn no_legend_without_labels() {
    let panel = Panel::new("t", "x", "y").with_series(sine(10, 0, Style::Line, ""));
    let svg = render_svg(&Figure::single(panel)).unwrap();
    // The legend box is the only element drawn with the legend's border grey.
    assert!(!svg.contains("#AAAAAA"));
    let labelled = Panel::new("t", "x", "y").with_series(sine(10, 0, Style::Line, "one"));
    assert!(render_svg(&Figure::single(labelled))
        .unwrap()
        .contains("#AAAAAA"));
}

// ---- log axes -------------------------------------------------------------

#[test]
fn log_axes_over_four_decades() {
    let pts: Vec<(f64, f64)> = (0..=400)
        .map(|i| {
            let x = 10f64.powf(-4.0 + i as f64 / 100.0);
            (x, x)
        })
        .collect();
    let panel = Panel::new("log-log", "t", "E")
        .with_log_x()
        .with_log_y()
        .with_series(Series::new("E = t", pts, Style::Line, 0));
    let fig = Figure::single(panel);
    let png = render_png(&fig).unwrap();
    assert_eq!(png_header(&png), (900, 650));
    let texts = svg_texts(&render_svg(&fig).unwrap());
    for want in ["10⁻⁴", "0.001", "0.01", "0.1", "1"] {
        assert!(
            texts.iter().filter(|t| *t == want).count() >= 2,
            "tick {want:?} not on both axes: {texts:?}"
        );
    }
}

#[test]
fn narrow_log_axis_has_several_labels() {
    let pts: Vec<(f64, f64)> = (0..100)
        .map(|i| (i as f64, 2.0 + 6.0 * i as f64 / 99.0))
        .collect();
    let panel = Panel::new("narrow", "x", "y")
        .with_log_y()
        .with_series(Series::new("", pts, Style::Line, 0));
    let texts = svg_texts(&render_svg(&Figure::single(panel)).unwrap());
    let labelled: Vec<&str> = ["2", "3", "4", "5", "6", "7", "8"]
        .into_iter()
        .filter(|want| texts.iter().any(|t| t == want))
        .collect();
    // x ticks are 0, 20, ...: none of these, so all hits are y labels.
    assert!(labelled.len() >= 3, "y labels {labelled:?} in {texts:?}");
}

#[test]
fn log_ticks_below_a_decade() {
    let t = axis_ticks(2f64.log10(), 8f64.log10(), true, 8);
    assert!(t.major.len() >= 3, "{t:?}");
    assert_eq!(t.major.len(), t.labels.len());
    // Too narrow for 1..9 x 10^k: falls back to nice linear values.
    let t = axis_ticks(2.1f64.log10(), 2.9f64.log10(), true, 8);
    assert!(t.major.len() >= 3, "{t:?}");
    assert!(t.labels.iter().all(|l| l.starts_with('2')), "{t:?}");
    // Many decades: labels on decades only, thinned to fit.
    let t = axis_ticks(-4.2, 0.2, true, 8);
    assert_eq!(t.labels, ["10⁻⁴", "0.001", "0.01", "0.1", "1"]);
    let t = axis_ticks(-20.0, 0.0, true, 6);
    assert!(t.major.len() <= 6 && t.major.len() >= 3, "{t:?}");
}

#[test]
fn linear_ticks_and_number_format() {
    let t = axis_ticks(0.0, 1.0, false, 6);
    assert_eq!(t.labels, ["0", "0.2", "0.4", "0.6", "0.8", "1"]);
    let t = axis_ticks(-1.0e-4, 4.0e-4, false, 6);
    assert!(t.labels.contains(&"2×10⁻⁴".to_string()), "{t:?}");
    assert!(t.labels.contains(&"0".to_string()), "{t:?}");
    assert_eq!(format_value(1e-4), "10⁻⁴");
    assert_eq!(format_value(2.5e7), "2.5×10⁷");
    assert_eq!(format_value(0.001), "0.001");
    assert_eq!(format_value(10f64.powf(2f64.log10())), "2");
}

#[test]
fn all_negative_series_on_log_axis_is_an_error() {
    let neg = Series::new("losses", vec![(1.0, -1.0), (2.0, -0.5)], Style::Line, 0);
    let panel = Panel::new("p", "x", "y").with_log_y().with_series(neg);
    let fig = Figure::single(panel);
    let err = render_png(&fig).unwrap_err();
    assert!(
        matches!(&err, PlotError::NonPositiveLog { series, axis: "y", .. } if series == "losses"),
        "{err:?}"
    );
    assert!(err.to_string().contains("losses"), "{err}");
    assert!(render_svg(&fig).is_err());
}

#[test]
fn unlabelled_bad_series_is_named_by_index() {
    let panel = Panel::new("p", "x", "y")
        .with_log_x()
        .with_series(sine(10, 0, Style::Line, "ok"))
        .with_series(Series::new("", vec![(-1.0, 1.0)], Style::Line, 1));
    let mut fig = Figure::single(panel);
    // sine() starts at x = 0, which a log x axis drops; the rest is positive.
    let err = render_png(&fig).unwrap_err();
    assert!(err.to_string().contains("#2"), "{err}");
    fig.panels[0].series.pop();
    render_png(&fig).unwrap();
}

#[test]
fn mixed_sign_series_on_log_axis_renders() {
    let pts = vec![
        (1.0, -1.0),
        (2.0, 0.0),
        (3.0, 0.1),
        (4.0, 1.0),
        (5.0, -3.0),
        (6.0, 10.0),
    ];
    let panel = Panel::new("p", "x", "y")
        .with_log_y()
        .with_series(Series::new("m", pts, Style::LinePoints(Marker::Circle), 0));
    render_png(&Figure::single(panel)).unwrap();
}

// ---- non-finite data, ranges, layout --------------------------------------

#[test]
fn non_finite_points_are_skipped() {
    let pts = vec![
        (0.0, 1.0),
        (1.0, f64::NAN),
        (2.0, 2.0),
        (f64::INFINITY, 3.0),
        (3.0, f64::NEG_INFINITY),
        (4.0, 4.0),
        (f64::NAN, f64::NAN),
        (5.0, 3.0),
    ];
    let panel = Panel::new("gaps", "x", "y")
        .with_series(Series::new("g", pts.clone(), Style::Line, 0))
        .with_series(Series::new("h", pts, Style::Points(Marker::Square), 1));
    let fig = Figure::single(panel);
    let img = decode(&render_png(&fig).unwrap());
    assert!(count_color(&img, (0, 114, 178), 0..img.height()) > 50);
    // The auto range comes from the finite points only (0..5, 1..4).
    let texts = svg_texts(&render_svg(&fig).unwrap());
    assert!(texts.iter().any(|t| t == "5") && texts.iter().any(|t| t == "4"));
    assert!(!texts
        .iter()
        .any(|t| t.contains("inf") || t.contains("NaN") || t.contains("10⁹")));
}

#[test]
fn all_non_finite_series_is_an_error() {
    let panel = Panel::new("p", "x", "y").with_series(Series::new(
        "ghost",
        vec![(f64::NAN, 1.0), (1.0, f64::INFINITY)],
        Style::Line,
        0,
    ));
    let err = render_svg(&Figure::single(panel)).unwrap_err();
    assert!(
        matches!(&err, PlotError::EmptySeries { series, .. } if series == "ghost"),
        "{err:?}"
    );
}

#[test]
fn invalid_ranges_are_errors() {
    let base = || Panel::new("p", "x", "y").with_series(sine(10, 0, Style::Line, "s"));
    for panel in [
        base().with_x_range(1.0, 1.0),
        base().with_y_range(2.0, -2.0),
        base().with_y_range(f64::NAN, 1.0),
        base().with_log_y().with_y_range(0.0, 1.0),
    ] {
        let err = render_png(&Figure::single(panel)).unwrap_err();
        assert!(matches!(err, PlotError::InvalidRange { .. }), "{err:?}");
    }
    // A panel with no series but explicit ranges draws empty axes.
    let empty = Panel::new("empty", "x", "y")
        .with_x_range(0.0, 1.0)
        .with_y_range(0.0, 1.0);
    render_png(&Figure::single(empty)).unwrap();
    let err = render_png(&Figure::single(Panel::new("nothing", "x", "y"))).unwrap_err();
    assert!(matches!(err, PlotError::NoData { .. }), "{err:?}");
}

#[test]
fn layout_errors() {
    let five = (0..5).map(|_| simple_panel()).collect();
    let err = render_png(&Figure::new(five, 2, 2)).unwrap_err();
    assert!(matches!(err, PlotError::Layout(_)), "{err:?}");
    let err = render_png(&Figure::new(vec![simple_panel()], 0, 1)).unwrap_err();
    assert!(matches!(err, PlotError::Layout(_)), "{err:?}");
    let err = render_png(&Figure::single(simple_panel()).with_size(0, 10)).unwrap_err();
    assert!(matches!(err, PlotError::Size { .. }), "{err:?}");
    // 1x2 with one panel leaves the second cell empty.
    let png = render_png(&Figure::new(vec![simple_panel()], 1, 2)).unwrap();
    assert_eq!(png_header(&png), Figure::default_size(1, 2));
}

#[test]
fn error_messages_are_lowercase() {
    let errs = [
        PlotError::Layout("x".into()),
        PlotError::Size {
            width: 0,
            height: 0,
        },
        PlotError::Draw("x".into()),
        PlotError::Encode("x".into()),
        PlotError::Font("x".into()),
    ];
    for e in errs {
        let msg = e.to_string();
        let first = msg.chars().next().unwrap();
        assert!(first.is_lowercase(), "{msg}");
    }
}

#[test]
fn palette_wraps_and_is_distinct() {
    assert_eq!(palette_color(0), palette_color(8));
    assert_ne!(palette_color(0), palette_color(1));
}

// ---- text placement ---------------------------------------------------------

#[test]
fn the_legend_leaves_a_corner_a_line_runs_through() {
    // A diagonal from bottom left to top right runs through the legend's
    // first choice (top right): it must go elsewhere, still inside.
    let line = Series::new("rising", vec![(0.0, 0.0), (1.0, 1.0)], Style::Thick, 0);
    let panel = Panel::new("diagonal", "x", "y")
        .with_series(line)
        .with_note("a note");
    let fig = Figure::single(panel);
    let at = &layout(&fig).unwrap()[0];
    let legend = at.boxes.iter().find(|b| b.kind == BoxKind::Legend).unwrap();
    assert!(legend.inside, "{legend:?}");
    let p = at.plot;
    let at_top_right = legend.rect.right > 0.5 * (p.left + p.right)
        && legend.rect.bottom < 0.5 * (p.top + p.bottom);
    assert!(!at_top_right, "legend {legend:?} in the top right of {p:?}");
    crate::pictures::assert_text_clear_of_data("diagonal", &fig);
}

#[test]
fn text_goes_below_a_plot_its_data_fill() {
    // Markers on a fine grid leave no free position inside: the legend and
    // the notes go below the plot area, which shrinks to make room.
    let grid: Vec<(f64, f64)> = (0..=40)
        .flat_map(|i| (0..=40).map(move |j| (f64::from(i), f64::from(j))))
        .collect();
    let full = |notes: bool| {
        let mut p = Panel::new("full", "x", "y").with_series(Series::new(
            "grid",
            grid.clone(),
            Style::Points(Marker::Circle),
            0,
        ));
        if notes {
            p = p.with_note("first note").with_note("second note");
        }
        Figure::single(p)
    };
    let at = &layout(&full(true)).unwrap()[0];
    assert_eq!(at.boxes.len(), 2);
    for b in &at.boxes {
        assert!(!b.inside && b.rect.top > at.plot.bottom, "{b:?} of {at:?}");
    }
    let legend_only = &layout(&full(false)).unwrap()[0];
    assert!(at.plot.bottom < legend_only.plot.bottom);
    crate::pictures::assert_text_clear_of_data("full", &full(true));
}

// ---- colour maps -----------------------------------------------------------

use granchain::plot::{Heatmap, SymLog};

const SCALE: SymLog = SymLog {
    linthresh: 1e-6,
    vmax: 1.0,
};

/// A 2x2 map over [0, 2] x [0, 2]: +1 bottom left, -1 bottom right, 1e-3
/// top left, 0 (within the threshold) top right.
fn quadrants() -> Heatmap {
    Heatmap {
        x_range: (0.0, 2.0),
        y_range: (0.0, 2.0),
        cols: 2,
        rows: 2,
        values: vec![1.0, -1.0, 1e-3, 0.0],
        scale: SCALE,
        label: "d".into(),
    }
}

#[test]
fn symlog_positions_are_log_linear_beyond_the_threshold() {
    assert_eq!(SCALE.position(0.0), Some(0.0));
    assert_eq!(SCALE.position(-1e-6), Some(0.0));
    assert_eq!(SCALE.position(f64::NAN), None);
    // Six decades from the threshold to vmax: 1e-3 is half way.
    assert!((SCALE.position(1e-3).unwrap() - 0.5).abs() < 1e-12);
    assert!((SCALE.position(-1e-3).unwrap() + 0.5).abs() < 1e-12);
    // Saturated beyond vmax.
    assert_eq!(SCALE.position(20.0), Some(1.0));
    assert_eq!(SCALE.position(-20.0), Some(-1.0));
    assert_eq!(SCALE.color(0.0), (255, 255, 255));
    let (r, _, b) = SCALE.color(0.5);
    assert!(r > b, "positive is red");
    let (r, _, b) = SCALE.color(-0.5);
    assert!(b > r, "negative is blue");
    assert!(!SymLog {
        linthresh: 1.0,
        vmax: 1.0
    }
    .is_valid());
}

#[test]
fn a_cell_is_found_under_a_data_point() {
    let m = quadrants();
    assert_eq!(m.at(0.5, 0.5), Some(1.0));
    assert_eq!(m.at(1.5, 0.5), Some(-1.0));
    assert_eq!(m.at(0.5, 1.5), Some(1e-3));
    assert_eq!(m.at(1.5, 1.5), Some(0.0));
    assert_eq!(m.at(2.5, 0.5), None);
    assert_eq!(m.at(-0.1, 0.5), None);
}

fn map_figure() -> Figure {
    let panel = Panel::new("map", "t", "k")
        .with_heatmap(quadrants())
        .with_series(Series::new(
            "mark",
            vec![(1.0, 0.0), (1.0, 2.0)],
            Style::Dashed,
            6,
        ))
        .with_note("a note");
    Figure::single(panel)
}

#[test]
fn the_png_shows_each_cell_in_its_colour() {
    let fig = map_figure();
    let img = decode(&render_png(&fig).unwrap());
    let at = &layout(&fig).unwrap()[0];
    let (p, (x0, x1), (y0, y1)) = (at.plot, at.x_range, at.y_range);
    let px = |x: f64, y: f64| {
        let fx = (x - x0) / (x1 - x0);
        let fy = (y - y0) / (y1 - y0);
        let (u, v) = (
            p.left + fx * (p.right - p.left),
            p.bottom - fy * (p.bottom - p.top),
        );
        img.get_pixel(u.round() as u32, v.round() as u32).0
    };
    let rgb = |c: (u8, u8, u8)| [c.0, c.1, c.2];
    assert_eq!(px(0.5, 0.5), rgb(SCALE.color(1.0)));
    assert_eq!(px(1.5, 0.5), rgb(SCALE.color(-1.0)));
    assert_eq!(px(0.5, 1.5), rgb(SCALE.color(1e-3)));
    assert_eq!(px(1.5, 1.5), [255, 255, 255]);
}

#[test]
fn text_never_goes_over_a_colour_map_and_the_key_sits_beside_it() {
    let fig = map_figure();
    let at = &layout(&fig).unwrap()[0];
    let kinds: Vec<BoxKind> = at.boxes.iter().map(|b| b.kind).collect();
    assert!(kinds.contains(&BoxKind::Legend), "{kinds:?}");
    assert!(kinds.contains(&BoxKind::Notes), "{kinds:?}");
    assert!(kinds.contains(&BoxKind::ColourKey), "{kinds:?}");
    for b in &at.boxes {
        assert!(!b.inside, "{b:?} inside a plot area the map fills");
        assert!(!b.rect.overlaps(&at.plot), "{b:?} overlaps the plot area");
    }
    let key = at
        .boxes
        .iter()
        .find(|b| b.kind == BoxKind::ColourKey)
        .unwrap();
    assert!(
        key.rect.left > at.plot.right,
        "the key is right of the plot area"
    );
}

#[test]
fn the_svg_embeds_the_map_once_under_everything_else() {
    let svg = render_svg(&map_figure()).unwrap();
    assert_eq!(svg.matches("<image").count(), 1);
    let image = svg.find("<image").unwrap();
    assert!(image < svg.find("<text").unwrap(), "drawn first");
    assert!(svg[image..].starts_with("<image x="));
    assert!(svg.contains("href=\"data:image/png;base64,"));
    // The key's labels are text: one per decade each side, the threshold once.
    let texts = svg_texts(&svg);
    assert!(texts.iter().any(|t| t == "d"), "{texts:?}");
    assert!(texts.iter().any(|t| t.starts_with('±')), "{texts:?}");
    // Without a map, no image.
    assert!(!render_svg(&Figure::single(simple_panel()))
        .unwrap()
        .contains("<image"));
}

#[test]
fn a_colour_map_that_cannot_be_drawn_is_an_error() {
    let mut m = quadrants();
    m.values.pop();
    let e = render_png(&Figure::single(Panel::new("p", "x", "y").with_heatmap(m)));
    assert!(
        matches!(&e, Err(PlotError::Layout(s)) if s.contains("needs 4 values")),
        "{e:?}"
    );
    let mut m = quadrants();
    m.scale.linthresh = 0.0;
    let e = render_png(&Figure::single(Panel::new("p", "x", "y").with_heatmap(m)));
    assert!(
        matches!(&e, Err(PlotError::Layout(s)) if s.contains("linthresh")),
        "{e:?}"
    );
    let log = Panel::new("p", "x", "y")
        .with_heatmap(quadrants())
        .with_log_y();
    let e = render_png(&Figure::single(log));
    assert!(
        matches!(&e, Err(PlotError::Layout(s)) if s.contains("linear axes")),
        "{e:?}"
    );
}
