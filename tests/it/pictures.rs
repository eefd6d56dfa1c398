//! The figures a reader looks at: the analysis behind where a curve stops
//! (synthetic samples with known answers), and every stage's figure in tiny
//! mode, whose notes and legends must cover no data and whose axes are all
//! labelled.

use std::sync::Arc;

use rayon::prelude::*;

use granchain::analysis::pulse::{identified, pulse_loss, PulseLoss};
use granchain::analysis::sphere::crest_offset;
use granchain::figures::{self, Mode, RunSet};
use granchain::plot::{self, Figure, Panel, PanelLayout, PxRect, Style};
use granchain::sim::{self, RunSpec, Sample, Snapshot, Trace};
use granchain::theory::NesterenkoConstants;

/// A sample at time `t` with the velocity maximum at granule `k_max` and a
/// pulse `width` granules wide.
fn sample(t: f64, k_max: usize, width: f64) -> Sample {
    Sample {
        t,
        energy: 1.0,
        kinetic: 0.5,
        potential: 0.5,
        dissipated: 0.0,
        pulse_energy: 1.0,
        back_energy: 0.0,
        k_max,
        v_max: 1.0,
        width,
        pulse_tail: k_max.saturating_sub(2),
        momentum: 1.0,
    }
}

fn track(ks: &[usize], width: f64) -> Vec<Sample> {
    ks.iter()
        .enumerate()
        .map(|(i, &k)| sample(i as f64, k, width))
        .collect()
}

#[test]
fn a_pulse_that_keeps_moving_forward_is_never_lost() {
    let s = track(&[1, 2, 2, 3, 5, 5, 8, 13], 2.0);
    assert_eq!(pulse_loss(&s), None);
    assert_eq!(identified(&s).len(), s.len());
    assert_eq!(pulse_loss(&[]), None);
    assert!(identified(&[]).is_empty());
}

#[test]
fn a_wobble_within_the_pulse_width_is_not_a_loss() {
    // The maximum steps back by 2 granules inside a pulse 3 wide.
    let s = track(&[10, 11, 12, 10, 13, 14], 3.0);
    assert_eq!(pulse_loss(&s), None);
    // With a width below one granule, one granule back is still allowed,
    // two are not.
    assert_eq!(pulse_loss(&track(&[10, 11, 10, 12], 0.2)), None);
    let l = pulse_loss(&track(&[10, 11, 9, 12], 0.2)).unwrap();
    assert_eq!((l.index, l.k_before, l.k_after), (2, 11, 9));
}

#[test]
fn a_jump_into_the_wake_is_found_at_its_first_sample() {
    let s = track(&[100, 200, 300, 310, 150, 320, 160], 2.0);
    let l = pulse_loss(&s).unwrap();
    assert_eq!(
        l,
        PulseLoss {
            index: 4,
            t: 4.0,
            k_before: 310,
            k_after: 150
        }
    );
    // The curve stops before the first wake sample, even though the
    // maximum comes back to the pulse afterwards.
    assert_eq!(identified(&s).len(), 4);
}

#[test]
fn a_loss_at_the_last_sample_is_found() {
    let s = track(&[5, 6, 7, 8, 1], 1.0);
    let l = pulse_loss(&s).unwrap();
    assert_eq!((l.index, l.t, l.k_after), (4, 4.0, 1));
    assert_eq!(identified(&s).len(), 4);
}

#[test]
fn the_width_is_the_one_recorded_at_the_front() {
    // The front (k = 50) was recorded with width 2; a later, wider sample
    // behind it does not widen the allowance.
    let mut s = track(&[40, 50, 49, 46], 2.0);
    s[2].width = 10.0;
    let l = pulse_loss(&s).unwrap();
    assert_eq!((l.index, l.k_before, l.k_after), (3, 50, 46));
}

/// A velocity profile with a symmetric crest at granule 11 (numbered from
/// 1): its parabolic vertex is exactly 11.
fn crest_at_11(t: f64) -> Snapshot {
    let mut v = vec![0.0; 21];
    v[9] = 0.5;
    v[10] = 1.0;
    v[11] = 0.5;
    Snapshot {
        t,
        x: vec![0.0; 21],
        v,
    }
}

#[test]
fn the_crest_offset_is_measured_from_where_eq_xiprime_puts_the_crest() {
    let nc = NesterenkoConstants::new(2.5, 0.5).unwrap();
    // At t = 0, eq:xiprime puts the crest at pi/(2 alpha) = width/2.
    let off = crest_offset(&crest_at_11(0.0), &nc, 0.0).unwrap();
    assert!((off - nc.alpha * (11.0 - 0.5 * nc.width)).abs() < 1e-12);
    // Without friction it moves at c0: a crest that stayed at 11 falls
    // behind by alpha c0 t.
    let late = crest_offset(&crest_at_11(4.0), &nc, 0.0).unwrap();
    assert!((off - late - nc.alpha * nc.c0 * 4.0).abs() < 1e-12);
    // With friction the theory's distance is shorter, so the same crest is
    // less far behind.
    let damped = crest_offset(&crest_at_11(4.0), &nc, 0.1).unwrap();
    assert!(damped > late);
    assert_eq!(crest_offset(&crest_at_11(-1.0), &nc, 0.0), None);
}

// ---- no text over data, every axis labelled --------------------------------

/// The segments and marker centres a panel draws, in figure pixels, mapped
/// here from the panel's data and the reported plot area and ranges (not
/// with the renderer's own geometry).
struct Ink {
    segments: Vec<((f64, f64), (f64, f64))>,
    marks: Vec<(f64, f64)>,
    /// The rectangle a colour map fills (clipped to the plot area).
    filled: Option<PxRect>,
}

fn ink(panel: &Panel, at: &PanelLayout) -> Ink {
    let axis = |v: f64, log: bool| match (v.is_finite(), log) {
        (true, false) => Some(v),
        (true, true) if v > 0.0 => Some(v.log10()),
        _ => None,
    };
    let (p, (x0, x1), (y0, y1)) = (at.plot, at.x_range, at.y_range);
    let px = |&(x, y): &(f64, f64)| -> Option<(f64, f64)> {
        let (fx, fy) = (
            (axis(x, panel.x_log)? - x0) / (x1 - x0),
            (axis(y, panel.y_log)? - y0) / (y1 - y0),
        );
        Some((
            p.left + fx * (p.right - p.left),
            p.bottom - fy * (p.bottom - p.top),
        ))
    };
    let inside = |q: &(f64, f64)| {
        q.0 >= p.left - 0.5 && q.0 <= p.right + 0.5 && q.1 >= p.top - 0.5 && q.1 <= p.bottom + 0.5
    };
    let filled = panel.heatmap.as_ref().and_then(|m| {
        let a = px(&(m.x_range.0, m.y_range.1))?;
        let b = px(&(m.x_range.1, m.y_range.0))?;
        let r = PxRect {
            left: a.0.max(p.left),
            top: a.1.max(p.top),
            right: b.0.min(p.right),
            bottom: b.1.min(p.bottom),
        };
        (r.left < r.right && r.top < r.bottom).then_some(r)
    });
    let mut out = Ink {
        segments: vec![],
        marks: vec![],
        filled,
    };
    for s in &panel.series {
        let pts: Vec<Option<(f64, f64)>> = s.points.iter().map(px).collect();
        if matches!(s.style, Style::Points(_) | Style::LinePoints(_)) {
            out.marks.extend(pts.iter().flatten().filter(|q| inside(q)));
        }
        if !matches!(s.style, Style::Points(_)) {
            for w in pts.windows(2) {
                if let (Some(a), Some(b)) = (w[0], w[1]) {
                    out.segments.push((a, b));
                }
            }
        }
    }
    out
}

/// Whether the segment a-b meets the rectangle (Liang-Barsky).
fn crosses((a, b): ((f64, f64), (f64, f64)), r: &PxRect) -> bool {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [
        (-dx, a.0 - r.left),
        (dx, r.right - a.0),
        (-dy, a.1 - r.top),
        (dy, r.bottom - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return false;
            }
        } else if p < 0.0 {
            t0 = t0.max(q / p);
        } else {
            t1 = t1.min(q / p);
        }
    }
    t0 <= t1
}

/// Every legend, notes and colour-key box of `fig` lies clear of the data: no
/// box over a colour map's cells, no marker
/// (with its 4 px radius) and no segment of a line under it (segments are
/// tested whole; the renderer clips them to the plot area, and a box inside
/// the plot area sees only the clipped part); boxes inside the plot area
/// stay within it, boxes outside it do not overlap it, and no two overlap.
pub fn assert_text_clear_of_data(name: &str, fig: &Figure) {
    let layouts = plot::layout(fig).unwrap_or_else(|e| panic!("{name}: {e}"));
    assert_eq!(layouts.len(), fig.panels.len(), "{name}");
    for (panel, at) in fig.panels.iter().zip(&layouts) {
        let ink = ink(panel, at);
        let here = format!("{name}, panel '{}'", panel.title);
        for b in &at.boxes {
            let r = b.rect;
            let grown = PxRect {
                left: r.left - 4.0,
                top: r.top - 4.0,
                right: r.right + 4.0,
                bottom: r.bottom + 4.0,
            };
            let m = ink.marks.iter().find(|m| {
                m.0 >= grown.left && m.0 <= grown.right && m.1 >= grown.top && m.1 <= grown.bottom
            });
            assert!(
                m.is_none(),
                "{here}: {:?} box {r:?} covers the marker at {m:?}",
                b.kind
            );
            if let Some(f) = ink.filled {
                assert!(
                    !r.overlaps(&f),
                    "{here}: {:?} box {r:?} lies over the colour map {f:?}",
                    b.kind
                );
            }
            if b.inside {
                assert!(
                    r.left >= at.plot.left && r.right <= at.plot.right,
                    "{here}: {b:?}"
                );
                assert!(
                    r.top >= at.plot.top && r.bottom <= at.plot.bottom,
                    "{here}: {b:?}"
                );
                let s = ink.segments.iter().find(|s| crosses(**s, &r));
                assert!(
                    s.is_none(),
                    "{here}: {:?} box {r:?} crosses the segment {s:?}",
                    b.kind
                );
            } else {
                assert!(
                    !r.overlaps(&at.plot),
                    "{here}: {b:?} outside overlaps the plot area"
                );
                assert!(r.right <= f64::from(fig.width) && r.bottom <= f64::from(fig.height));
            }
        }
        for (i, a) in at.boxes.iter().enumerate() {
            for b in &at.boxes[i + 1..] {
                assert!(!a.rect.overlaps(&b.rect), "{here}: {a:?} overlaps {b:?}");
            }
        }
    }
}

/// Every stage's figure in tiny mode, built from its runs.
fn tiny_figures() -> Vec<(&'static str, Figure)> {
    let mode = Mode::Tiny;
    let mut specs: Vec<RunSpec> = Vec::new();
    for st in figures::registry() {
        for s in st.runs(mode) {
            if !specs.contains(&s) {
                specs.push(s);
            }
        }
    }
    let traces: Vec<Trace> = specs
        .par_iter()
        .map(|s| sim::simulate(s).unwrap())
        .collect();
    let mut set = RunSet::default();
    for t in traces {
        set.insert(Arc::new(t));
    }
    figures::registry()
        .into_iter()
        .filter_map(|st| {
            let out = st
                .build(&set, mode)
                .unwrap_or_else(|e| panic!("{}: {e}", st.id()));
            out.figure.map(|f| (st.id(), f))
        })
        .collect()
}

#[test]
fn no_figure_has_text_over_its_data_or_an_unlabelled_axis() {
    let figs = tiny_figures();
    assert_eq!(
        figs.len(),
        figures::registry().len(),
        "every stage draws a figure"
    );
    for (id, fig) in &figs {
        for p in &fig.panels {
            assert!(
                !p.x_label.trim().is_empty(),
                "{id}, panel '{}': no x label",
                p.title
            );
            assert!(
                !p.y_label.trim().is_empty(),
                "{id}, panel '{}': no y label",
                p.title
            );
        }
        assert_text_clear_of_data(id, fig);
    }
}
