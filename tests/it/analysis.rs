//! The analysis behind the headline verdicts on synthetic input with known
//! answers, edge cases included (the event never happens; it happens at the
//! last sample): the collapse shift, the collapse times of the energy split,
//! the split itself and the half-maximum width (through `sim::observe`'s
//! public functions), the contact census and the wake behind the pulse, the
//! fits and their fit-window sensitivity, and the judge's findings.

use granchain::analysis::ejection::{self, Ejection};
use granchain::analysis::fit::{self, Axis, Window};
use granchain::analysis::{energy, profile, sphere};
use granchain::figures::{fig04_backscatter, Judge, Mode};
use granchain::ledger::Verdict;
use granchain::sim::observe::{half_max_width, pulse_split};
use granchain::sim::{Opening, RunSpec, RunStats, Sample, Snapshot, Trace};

/// A sample at time `t` with the given pulse and backscattered energies.
fn sample(t: f64, pulse: f64, back: f64) -> Sample {
    Sample {
        t,
        energy: pulse + back,
        kinetic: 0.0,
        potential: 0.0,
        dissipated: 0.0,
        pulse_energy: pulse,
        back_energy: back,
        k_max: 1,
        v_max: 0.0,
        width: 0.0,
        pulse_tail: 1,
        momentum: 0.0,
    }
}

/// Samples every `step` from 0 to `t_end` (both included).
fn samples(t_end: f64, step: f64, f: impl Fn(f64) -> (f64, f64)) -> Vec<Sample> {
    let n = (t_end / step).round() as usize;
    (0..=n)
        .map(|i| {
            let t = i as f64 * step;
            let (p, b) = f(t);
            sample(t, p, b)
        })
        .collect()
}

fn trace(openings: &[usize]) -> Trace {
    Trace {
        spec: RunSpec::new(2.5, 0.0, 10.0),
        samples: Vec::new(),
        snapshots: Vec::new(),
        openings: openings
            .iter()
            .enumerate()
            .map(|(i, &granule)| Opening {
                granule,
                step: i as u64,
                t: i as f64,
                v: -0.1,
            })
            .collect(),
        minima: Vec::new(),
        peaks: Vec::new(),
        stats: RunStats::default(),
    }
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

// ---------------------------------------------------------------------------
// The collapse shift (cyl.collapse_shift).

/// A triangle of half-width 1.5 around 0: a theory with a single clear lobe.
fn lobe(xi: f64) -> f64 {
    (1.0 - (xi / 1.5).abs()).max(0.0)
}

/// A snapshot at `t` of `lobe` shifted by `shift` in k - t, on `granules` granules.
fn shifted_snapshot(t: f64, shift: f64, granules: usize) -> Snapshot {
    let w = t.cbrt();
    let v = (1..=granules)
        .map(|k| lobe((k as f64 - t - shift) / w))
        .collect();
    Snapshot {
        t,
        x: vec![0.0; granules],
        v,
    }
}

#[test]
fn best_shift_recovers_a_known_shift() {
    let snap = shifted_snapshot(1000.0, 1.146, 1100);
    let s = profile::best_shift(&snap, 1.0, &lobe, (-1.4, 1.4)).unwrap();
    assert!(close(s, 1.146, 1e-4), "{s}");
    // A negative shift, off the grid of 0.01.
    let snap = shifted_snapshot(1000.0, -0.7333, 1100);
    let s = profile::best_shift(&snap, 1.0, &lobe, (-1.4, 1.4)).unwrap();
    assert!(close(s, -0.7333, 1e-4), "{s}");
}

#[test]
fn best_shift_has_no_answer_when_the_minimum_is_outside_its_search_range() {
    // The true shift, 4.5, lies beyond the search range [-3, 3]: the search
    // must not return its edge as if it were the minimum.
    let snap = shifted_snapshot(1000.0, 4.5, 1100);
    assert_eq!(profile::best_shift(&snap, 1.0, &lobe, (-1.4, 1.4)), None);
    // No granule inside the window at any shift: no answer either.
    let empty = shifted_snapshot(1000.0, 0.0, 50);
    assert_eq!(profile::best_shift(&empty, 1.0, &lobe, (-1.4, 1.4)), None);
}

#[test]
fn the_collapse_residual_is_zero_on_the_theory_and_nan_without_points() {
    let pts: Vec<(f64, f64)> = (-20..=20)
        .map(|i| i as f64 * 0.1)
        .map(|x| (x, lobe(x)))
        .collect();
    assert_eq!(profile::residual(&pts, &lobe, (-1.0, 1.0)), 0.0);
    // Off by 0.1 everywhere in the window: rms 0.1 over the peak 1.
    let off: Vec<(f64, f64)> = pts.iter().map(|&(x, y)| (x, y + 0.1)).collect();
    assert!(close(
        profile::residual(&off, &lobe, (-1.0, 1.0)),
        0.1,
        1e-12
    ));
    assert!(profile::residual(&pts, &lobe, (5.0, 6.0)).is_nan());
}

// ---------------------------------------------------------------------------
// The collapse times of the energy split (t_abrupt_drop,
// t_backscatter_exceeds_pulse).

#[test]
fn the_abrupt_drop_is_found_where_the_windowed_rate_doubles() {
    // E_p = e^{-gamma t}, and from t_d on e^{-gamma t - 10 gamma (t - t_d)}:
    // the rate averaged over a window of 1/gamma centred on t exceeds
    // 2 gamma once 1/10 of the window lies past t_d, at t = t_d - 0.4/gamma.
    let (g, t_d) = (0.1, 60.0);
    let s = samples(100.0, 0.05, |t| {
        let extra = 10.0 * g * (t - t_d).max(0.0);
        ((-g * t - extra).exp(), 0.0)
    });
    let gt = energy::t_abrupt_drop(&s, g, 1.0).unwrap();
    assert!(close(gt, g * t_d - 0.4, 0.015), "{gt}");
}

#[test]
fn no_abrupt_drop_on_a_pure_exponential_nor_on_a_pulse_already_gone() {
    let g = 0.1;
    let s = samples(100.0, 0.5, |t| ((-g * t).exp(), 0.0));
    assert_eq!(energy::t_abrupt_drop(&s, g, 1.0), None);
    // At 1.9 times the rate: faster than the law, not twice as fast.
    let s = samples(100.0, 0.5, |t| ((-1.9 * g * t).exp(), 0.0));
    assert_eq!(energy::t_abrupt_drop(&s, g, 1.0), None);
    let gone = samples(100.0, 0.5, |_| (0.0, 0.1));
    assert_eq!(energy::t_abrupt_drop(&gone, g, 1.0), None);
    assert_eq!(energy::t_abrupt_drop(&[], g, 1.0), None);
}

#[test]
fn an_abrupt_drop_at_the_last_sample_is_found() {
    // The pulse energy vanishes at the last sample only, and the samples are
    // as dense as the search (0.01/gamma): only the last window, the one
    // ending exactly at the last sample, sees the drop.
    let g = 0.1;
    let mut s = samples(100.0, 0.1, |t| ((-g * t).exp(), 0.0));
    s.last_mut().unwrap().pulse_energy = 0.0;
    let gt = energy::t_abrupt_drop(&s, g, 1.0).unwrap();
    assert!(close(gt, g * (100.0 - 0.5 / g), 1e-9), "{gt}");
}

#[test]
fn the_backscatter_crossing_is_interpolated_between_samples() {
    // Pulse 1 - t/10, backscatter t/10: equal at t = 5, between samples.
    let s = samples(10.0, 0.3, |t| (1.0 - t / 10.0, t / 10.0));
    let gt = energy::t_backscatter_exceeds_pulse(&s, 0.01).unwrap();
    assert!(close(gt, 0.05, 1e-12), "{gt}");
}

#[test]
fn the_backscatter_crossing_edge_cases() {
    // Never: None. Equal is not exceeding.
    let never = samples(10.0, 0.5, |_| (0.5, 0.5));
    assert_eq!(energy::t_backscatter_exceeds_pulse(&never, 0.01), None);
    // At the last sample only: interpolated inside the last interval.
    let mut s = samples(10.0, 0.5, |_| (0.5, 0.1));
    let last = s.last_mut().unwrap();
    (last.pulse_energy, last.back_energy) = (0.1, 0.5);
    let gt = energy::t_backscatter_exceeds_pulse(&s, 1.0).unwrap();
    assert!(close(gt, 9.75, 1e-12), "{gt}");
    // Already at the first sample: the first sample's time, not 0.
    let late: Vec<Sample> = (0..5).map(|i| sample(3.0 + i as f64, 0.1, 0.2)).collect();
    assert_eq!(energy::t_backscatter_exceeds_pulse(&late, 2.0), Some(6.0));
}

#[test]
fn energy_interpolation_deviation_and_decay_rate_on_an_exponential() {
    let g = 0.01;
    let s = samples(1000.0, 0.5, |t| (0.5 * (-g * t).exp(), 0.0));
    // Linear between the samples at 250 and 250.5.
    let e = energy::at_time(&s, 250.25, |s| s.energy).unwrap();
    let mid = 0.25 * ((-g * 250.0f64).exp() + (-g * 250.5f64).exp());
    assert!(close(e, mid, 1e-15), "{e}");
    // Before the first sample: the first value.
    assert_eq!(energy::at_time(&s, -1.0, |s| s.energy), Some(0.5));
    assert_eq!(energy::at_time(&s, 2000.0, |s| s.energy), None);
    assert_eq!(energy::at_time(&s, f64::NAN, |s| s.energy), None);
    // At a sample's own time, that sample's value; everywhere the value from
    // the first sample at or after t and the one before it.
    assert_eq!(
        energy::at_time(&s, 250.5, |s| s.energy),
        Some(s[501].energy)
    );
    for k in 0..4000 {
        let t = -0.3 + 0.2503 * k as f64;
        let i = s.iter().position(|x| x.t >= t);
        let scan = i.map(|i| {
            let (a, b) = (&s[i.saturating_sub(1)], &s[i]);
            if i == 0 {
                return a.energy;
            }
            let w = (t - a.t) / (b.t - a.t);
            a.energy * (1.0 - w) + b.energy * w
        });
        assert_eq!(energy::at_time(&s, t, |s| s.energy), scan, "t = {t}");
    }
    assert!(energy::max_deviation(&s, g, 1.0, 0.5, 5.0) < 1e-12);
    // At twice the rate the largest deviation over gamma t <= 5 is 1 - e^{-5}.
    let dev = energy::max_deviation(&s, g, 2.0, 0.5, 5.0);
    assert!(close(dev, (5f64).exp() - 1.0, 1e-9), "{dev}");
    let r = energy::decay_rate(&s, (100.0, 300.0), |s| s.pulse_energy).unwrap();
    assert!(close(r, g, 1e-9), "{r}");
    assert_eq!(
        energy::decay_rate(&s, (100.0, 300.0), |s| s.back_energy),
        None
    );
    assert_eq!(energy::decay_rate(&s, (900.0, 1100.0), |s| s.energy), None);
}

// ---------------------------------------------------------------------------
// The pulse/backscatter split and the half-maximum width (sim::observe).

#[test]
fn the_pulse_is_the_positive_run_around_the_maximum() {
    let v = [0.3, -0.1, 0.2, 0.5, 1.0, 0.3, 0.0, 2.0];
    // The maximum within end = 6 is at 4 (0-based); the positive run back from it starts at 2.
    assert_eq!(pulse_split(&v, 6), (4, 2));
    // With every granule in view the maximum is the last one, and the run
    // around it is that granule alone (its neighbour is at rest).
    assert_eq!(pulse_split(&v, 7), (7, 7));
    // A positive run reaching the struck granule: the pulse starts at 0.
    assert_eq!(pulse_split(&[0.1, 0.4, 0.2], 2), (1, 0));
    // Ties: the first maximum.
    assert_eq!(pulse_split(&[0.0, 1.0, 1.0, 0.0], 3), (1, 1));
}

#[test]
fn the_half_maximum_width_of_a_ramp_is_exact() {
    // v_k = max(0, 1 - |k - 10|/3.6): linear between the half-maximum
    // crossings and their neighbours, so interpolation is exact: FWHM = 3.6.
    let v: Vec<f64> = (0..25)
        .map(|k| (1.0 - (k as f64 - 10.0).abs() / 3.6).max(0.0))
        .collect();
    let w = half_max_width(&v, 10, 24);
    assert!(close(w, 3.6, 1e-12), "{w}");
    // One granule alone: its crossings are half a granule either side.
    assert_eq!(half_max_width(&[0.0, 0.0, 1.0, 0.0, 0.0], 2, 4), 1.0);
}

#[test]
fn the_half_maximum_width_stops_at_the_ends_of_the_chain() {
    // Above half maximum up to the first granule: the width counts from it.
    assert_eq!(half_max_width(&[1.0, 0.9, 0.0], 0, 2), 1.0 + 0.4 / 0.9);
    // The maximum at the last granule in view: the width ends there.
    let w = half_max_width(&[0.0, 0.2, 0.8, 1.0], 3, 3);
    assert!(close(w, 3.0 - (1.0 + 0.3 / 0.6), 1e-12), "{w}");
}

// ---------------------------------------------------------------------------
// Contacts behind the pulse (sph.contacts_opened) and the wake.

#[test]
fn the_contact_census_counts_contacts_opened_once_and_again() {
    let t = trace(&[1, 2, 2, 5, 7, 2]);
    let c = ejection::contact_census(&t, 5);
    assert_eq!((c.contacts, c.opened, c.reopened), (5, 3, 1));
    assert_eq!(ejection::last_opened(&t, 5), Some(5));
    assert_eq!(ejection::last_opened(&t, 4), Some(2));
    // Contact 7 is beyond the granules passed: not counted.
    let c = ejection::contact_census(&t, 7);
    assert_eq!((c.contacts, c.opened, c.reopened), (7, 4, 1));
    // No contact opens; no granule passed.
    let none = trace(&[]);
    let c = ejection::contact_census(&none, 10);
    assert_eq!((c.contacts, c.opened, c.reopened), (10, 0, 0));
    assert_eq!(ejection::last_opened(&none, 10), None);
    let c = ejection::contact_census(&t, 0);
    assert_eq!((c.contacts, c.opened, c.reopened), (0, 0, 0));
}

#[test]
fn ejections_take_each_granules_first_event() {
    let mut t = trace(&[3, 1, 3]);
    t.stats.reached = 4;
    let e = ejection::ejections(&t, ejection::Reading::ContactOpening);
    let got: Vec<(usize, f64)> = e.iter().map(|e| (e.granule, e.t)).collect();
    assert_eq!(got, [(1, 1.0), (3, 0.0)]);
}

#[test]
fn the_wake_counts_closed_and_compressed_contacts_behind_the_pulse() {
    // Granules 0..=2 behind the pulse (v <= 0 at 2), the pulse from 3 on.
    // Contacts 0 and 1 are behind it; contact 2 joins it to the pulse.
    let x = vec![0.5, 0.3, 0.3, 0.2, 0.0, 0.0];
    let v = vec![-0.1, -0.3, 0.0, 0.4, 1.0, 0.0];
    let s = Snapshot { t: 7.0, x, v };
    let w = energy::wake(&s, 2.0).unwrap();
    assert_eq!((w.granules, w.contacts, w.closed, w.closing), (3, 2, 1, 1));
    assert!(close(w.contact_energy, 0.5 * 0.2 * 0.2, 1e-15));
    assert!(close(w.kinetic, 0.5 * (0.01 + 0.09), 1e-15));
    let all = 0.5 * (0.01 + 0.09 + 0.16 + 1.0) + 0.5 * (0.04 + 0.01 + 0.04);
    assert!(close(w.total, all, 1e-15), "{}", w.total);
    // The pulse at the struck end: nothing behind it.
    let front = Snapshot {
        t: 1.0,
        x: vec![0.1, 0.0],
        v: vec![1.0, 0.0],
    };
    let w = energy::wake(&front, 2.5).unwrap();
    assert_eq!((w.granules, w.contacts, w.contact_energy), (0, 0, 0.0));
    let empty = Snapshot {
        t: 0.0,
        x: Vec::new(),
        v: Vec::new(),
    };
    assert_eq!(energy::wake(&empty, 2.0), None);
}

#[test]
fn the_overlap_width_is_the_fwhm_of_x_k_minus_x_k_plus_1() {
    // Overlaps 0, 0.25, 1, 0.25, 0 from contact 0: FWHM = 2 * (1/2 + 1/6).
    let x = vec![2.5, 2.5, 2.25, 1.25, 1.0, 1.0];
    let s = Snapshot {
        t: 0.0,
        x,
        v: vec![0.0; 6],
    };
    let w = sphere::overlap_width(&s, 0).unwrap();
    assert!(close(w, 4.0 / 3.0, 1e-12), "{w}");
    // Skipping past every contact: no width.
    assert_eq!(sphere::overlap_width(&s, 5), None);
}

// ---------------------------------------------------------------------------
// Fits and their fit-window sensitivity.

#[test]
fn line_fits_recover_exact_lines_and_refuse_degenerate_input() {
    let xs: Vec<f64> = (0..10).map(|i| i as f64).collect();
    let ys: Vec<f64> = xs.iter().map(|x| 2.0 - 0.5 * x).collect();
    let f = fit::line(&xs, &ys).unwrap();
    assert!(close(f.slope, -0.5, 1e-12) && close(f.intercept, 2.0, 1e-12));
    assert!(f.slope_se < 1e-12 && f.rms < 1e-12);
    assert_eq!(f.points, 10);
    // Residuals +-1 alternating on x = 0..3: slope 0.4 from the least squares.
    let f = fit::line(&[0.0, 1.0, 2.0, 3.0], &[1.0, -1.0, 1.0, -1.0]).unwrap();
    assert!(close(f.slope, -0.4, 1e-12), "{}", f.slope);
    // Non-finite points are left out; fewer than 3, or one x only: none.
    let f = fit::line(&[0.0, 1.0, f64::NAN, 2.0], &[0.0, 1.0, 5.0, 2.0]).unwrap();
    assert_eq!((f.slope, f.points), (1.0, 3));
    assert!(fit::line(&[0.0, 1.0], &[0.0, 1.0]).is_none());
    assert!(fit::line(&[1.0, 1.0, 1.0], &[0.0, 1.0, 2.0]).is_none());
}

#[test]
fn power_law_fits_use_the_magnitude_and_positive_abscissae() {
    let xs = [0.0, 1.0, 2.0, 4.0, 8.0, -1.0];
    let ys: Vec<f64> = xs
        .iter()
        .map(|&x: &f64| -3.0 * x.abs().powf(-0.5))
        .collect();
    let (c, p, _, se) = fit::power_law(&xs, &ys).unwrap();
    assert!(close(c, 3.0, 1e-12) && close(p, -0.5, 1e-12), "{c} {p}");
    assert!(se < 1e-12);
    assert!(fit::power_law(&[1.0, 2.0, 4.0], &[1.0, 0.0, 2.0]).is_none());
}

#[test]
fn fit_windows_shrink_at_either_end_and_shift_within_their_range() {
    let fixed = Window::fixed((100.0, 900.0), Axis::Linear);
    assert_eq!(fixed.variants(), [(300.0, 900.0), (100.0, 700.0)]);
    let free = Window {
        window: (1.0, 8.0),
        range: (0.0, 10.0),
        axis: Axis::Linear,
    };
    // Shifted later to 9.75 <= 10; earlier to -0.75 < 0 is not allowed.
    assert_eq!(free.variants(), [(2.75, 8.0), (1.0, 6.25), (2.75, 9.75)]);
    // In ln t: 25..400 is four octaves, a quarter of them is one.
    let log = Window::fixed((25.0, 400.0), Axis::Log);
    let v = log.variants();
    assert!(
        close(v[0].0, 50.0, 1e-9) && close(v[0].1, 400.0, 1e-9),
        "{v:?}"
    );
    assert!(
        close(v[1].0, 25.0, 1e-9) && close(v[1].1, 200.0, 1e-9),
        "{v:?}"
    );
}

#[test]
fn the_fit_window_sensitivity_is_the_largest_change_of_the_refits() {
    // The fitted value is the window's midpoint: the variants move it by
    // 100 (shrunk) and 200 (shifted by a quarter of 800).
    let w = Window {
        window: (100.0, 900.0),
        range: (-200.0, 2000.0),
        axis: Axis::Linear,
    };
    let s = w.sensitivity(|(a, b)| Some(0.5 * (a + b))).unwrap();
    assert_eq!((s.value, s.change, s.refitted.len()), (500.0, 200.0, 4));
    let words = s.describe("t");
    assert!(
        words.contains("t = 300..900, 100..700, 300..1100, -100..700"),
        "{words}"
    );
    // A variant that cannot be refitted is left out; with none left, or no
    // fit on the window itself, there is no sensitivity.
    let only_full = |(a, _): (f64, f64)| (a == 100.0).then_some(1.0);
    let s = w.sensitivity(only_full).unwrap();
    assert_eq!((s.change, s.refitted.len()), (0.0, 1));
    let full_only = |(a, b): (f64, f64)| (a == 100.0 && b == 900.0).then_some(1.0);
    assert!(w.sensitivity(full_only).is_none());
    assert!(w.sensitivity(|_| None).is_none());
}

#[test]
fn a_straight_line_has_no_fit_window_sensitivity() {
    // k_max = 0.84 t exactly: every window gives the same slope.
    let ts: Vec<f64> = (0..=400).map(|i| i as f64 * 5.0).collect();
    let slope = |(a, b): (f64, f64)| {
        let (x, y): (Vec<f64>, Vec<f64>) = ts
            .iter()
            .filter(|&&t| t >= a && t <= b)
            .map(|&t| (t, 0.84 * t))
            .unzip();
        fit::line(&x, &y).map(|f| f.slope)
    };
    let s = Window::fixed((500.0, 2000.0), Axis::Linear)
        .sensitivity(slope)
        .unwrap();
    assert!(s.change < 1e-12, "{}", s.change);
}

#[test]
fn the_backscatter_coefficient_fit_goes_through_the_origin() {
    let e: Vec<Ejection> = (1..=300)
        .map(|k| Ejection {
            granule: k,
            t: k as f64,
            v: -0.158 * (k as f64).powf(-5.0 / 6.0),
        })
        .collect();
    let (c, se) = fig04_backscatter::fit_c(&e, (100.0, 200.0)).unwrap();
    assert!(close(c, 0.158, 1e-12) && se < 1e-12, "{c} {se}");
    // Fewer than three granules in the range: no fit.
    assert!(fig04_backscatter::fit_c(&e, (299.0, 400.0)).is_none());
}

#[test]
fn exp_fit_leaves_out_zero_velocities_and_needs_three_points() {
    // |v| = 2^(-t/10), and a zero velocity that would break the logarithm.
    let e: Vec<Ejection> = [(1, 10.0, -0.5), (2, 20.0, 0.0), (3, 30.0, -0.125)]
        .iter()
        .map(|&(granule, t, v)| Ejection { granule, t, v })
        .collect();
    // Two non-zero velocities only.
    assert!(sphere::exp_fit(&e, 0.0, 100.0).is_none());
    let mut more = e.clone();
    more.push(Ejection {
        granule: 4,
        t: 50.0,
        v: -0.03125,
    });
    let f = sphere::exp_fit(&more, 0.0, 100.0).unwrap();
    assert!(close(f.rate, 2f64.ln() / 10.0, 1e-12), "{}", f.rate);
    assert!(close(f.prefactor, 1.0, 1e-12), "{}", f.prefactor);
}

#[test]
fn vb_at_the_last_ejection_and_between_simultaneous_ones() {
    let e = [
        Ejection {
            granule: 1,
            t: 10.0,
            v: -1.0,
        },
        Ejection {
            granule: 2,
            t: 20.0,
            v: -2.0,
        },
        Ejection {
            granule: 3,
            t: 20.0,
            v: -4.0,
        },
    ];
    // At the last ejection time: its own value (the later granule of the tie).
    assert_eq!(sphere::vb_at(&e, 20.0), Some((-2.0, 2)));
    assert_eq!(sphere::vb_at(&e, 15.0), Some((-1.5, 2)));
    assert_eq!(sphere::vb_at(&[], 15.0), None);
}

#[test]
fn period_mean_is_exact_for_a_line_over_whole_periods() {
    // y = t on irregular samples over 2.8 time units, period 1: the mean
    // over [0, 2] is 1, the last partial interval cut by interpolation.
    let ts = [0.0, 0.7, 1.4, 2.1, 2.8];
    assert_eq!(sphere::period_mean(&ts, &ts, 1.0), Some(1.0));
    // Exactly one period fits.
    assert_eq!(sphere::period_mean(&ts, &ts, 2.8), Some(1.4));
    assert_eq!(sphere::period_mean(&ts, &ts, f64::NAN), None);
    assert_eq!(sphere::period_mean(&ts, &ts[..4], 1.0), None);
}

// ---------------------------------------------------------------------------
// The judge's findings and tolerance parts.

#[test]
fn a_finding_against_a_paper_value_of_zero_gives_no_percentage() {
    let j = Judge::new("fig99", Mode::Full);
    let c = j
        .claim("x.zero", "d")
        .values((0.15, 0.1499))
        .near(0.0, 0.05, "w");
    assert_eq!(c.verdict, Verdict::Differs);
    let f = c.finding.unwrap();
    assert!(!f.contains('%') && !f.contains("inf"), "{f}");
    assert!(f.contains("off by 1.500e-1"), "{f}");
    // Against a non-zero value, the relative difference too.
    let c = j
        .claim("x.one", "d")
        .values((1.3, 1.3))
        .near(1.0, 0.05, "w");
    assert!(c.finding.unwrap().contains("(+30.0 %)"));
}

#[test]
fn every_judged_claim_lists_what_its_tolerance_contains() {
    let j = Judge::new("fig99", Mode::Full);
    let c = j.claim("x.dt", "d").values((1.0, 1.25)).near(1.0, 0.5, "w");
    assert_eq!(c.tolerance_parts.len(), 1);
    assert!(c.tolerance_parts[0].source.starts_with("time step"));
    assert_eq!(
        (c.tolerance_parts[0].value, c.tolerance),
        (0.25, Some(0.25))
    );
    // A fit whose window cannot be refitted has no known tolerance: not tested.
    let c = j
        .claim("x.fit", "d")
        .values((1.0, 1.0))
        .fit_window(None, "t")
        .near(1.0, 0.5, "w");
    assert_eq!((c.verdict, c.tolerance), (Verdict::NotTested, None));
}

// ---- the space-time field (analysis::field) --------------------------------

mod field_tests {
    use granchain::analysis::field::{
        overlap, overlap_grid, snapshot_at, value_and_spread, wake_state,
    };
    use granchain::sim::Snapshot;

    fn snap(t: f64, x: Vec<f64>, v: Vec<f64>) -> Snapshot {
        Snapshot { t, x, v }
    }

    #[test]
    fn overlaps_are_read_per_contact_and_zero_beyond_the_snapshot() {
        let s = snap(1.0, vec![3.0, 1.0, 1.5, 0.0], vec![0.0; 4]);
        assert_eq!(overlap(&s, 1), 2.0);
        assert_eq!(overlap(&s, 2), -0.5);
        assert_eq!(overlap(&s, 3), 1.5);
        // Contact 4 would join granule 4 to a granule beyond the snapshot.
        assert_eq!(overlap(&s, 4), 0.0);
        assert_eq!(overlap(&s, 0), 0.0);
    }

    #[test]
    fn a_bin_keeps_the_overlap_of_largest_magnitude_with_its_sign() {
        // Overlaps of contacts 1..5: 0.1, -0.3, 0.2, 0.0, 0.05.
        let a = snap(1.0, vec![1.0, 0.9, 1.2, 1.0, 1.0, 0.95], vec![0.0; 6]);
        let b = snap(2.0, vec![0.0; 6], vec![0.0; 6]);
        let g = overlap_grid(&[&a, &b], 5, 2);
        assert_eq!((g.rows, g.bin), (3, 2));
        assert_eq!(g.times, vec![1.0, 2.0]);
        let cols = 2;
        let close = |x: f64, y: f64| (x - y).abs() < 1e-12;
        assert!(close(g.values[0], -0.3), "{:?}", g.values);
        assert!(close(g.values[cols], 0.2));
        // The last bin holds contact 5 alone.
        assert!(close(g.values[2 * cols], 0.05));
        // The second snapshot is at rest everywhere.
        assert!((0..3).all(|r| g.values[r * cols + 1] == 0.0));
        // More contacts than the snapshot has: the rest are at rest.
        let wide = overlap_grid(&[&a], 9, 1);
        assert_eq!(wide.rows, 9);
        assert!(wide.values[5..].iter().all(|&d| d == 0.0));
    }

    /// A chain of 8 granules whose pulse (positive velocities, maximum at
    /// granule 7) starts at granule 6: contacts 1..4 lie behind it.
    fn wake_snapshot(t: f64) -> Snapshot {
        let v = vec![-0.1, -0.05, 0.0, -0.01, -0.02, 0.3, 1.0, 0.2];
        // Overlaps of contacts 1..7: 0.2 (compressed), -0.1 (open),
        // 1e-12 (touching), -1e-12 (touching), then the pulse's.
        let d = [0.2, -0.1, 1e-12, -1e-12, 0.5, 0.7, 0.1];
        let mut x = vec![0.0; 8];
        for k in (0..7).rev() {
            x[k] = x[k + 1] + d[k];
        }
        snap(t, x, v)
    }

    #[test]
    fn the_wake_is_split_into_open_compressed_and_touching_contacts() {
        let w = wake_state(&wake_snapshot(3.0), 2.0, 1e-9).unwrap();
        assert_eq!((w.contacts, w.open, w.compressed), (4, 1, 1));
        assert_eq!(w.open_fraction(), 0.25);
        assert_eq!(w.compressed_fraction(), 0.25);
        // Energy behind: kinetic of granules 1..5 plus d^2/2 of contacts 1..4.
        let kin: f64 = [0.1f64, 0.05, 0.0, 0.01, 0.02]
            .iter()
            .map(|v| 0.5 * v * v)
            .sum();
        let pot = 0.5 * 0.2f64.powi(2) + 0.5 * 1e-24;
        let total_kin: f64 = wake_snapshot(3.0).v.iter().map(|v| 0.5 * v * v).sum();
        let total_pot: f64 = [0.2f64, 1e-12, 0.5, 0.7, 0.1]
            .iter()
            .map(|d| 0.5 * d * d)
            .sum();
        let share = (kin + pot) / (total_kin + total_pot);
        assert!(
            (w.energy_share - share).abs() < 1e-12,
            "{} vs {share}",
            w.energy_share
        );
        // A zero tolerance counts the round-off overlaps by their sign.
        let raw = wake_state(&wake_snapshot(3.0), 2.0, 0.0).unwrap();
        assert_eq!((raw.open, raw.compressed), (2, 2));
    }

    #[test]
    fn a_pulse_at_the_struck_end_leaves_no_wake() {
        let s = snap(1.0, vec![0.5, 0.0, 0.0], vec![1.0, 0.2, 0.0]);
        assert_eq!(wake_state(&s, 2.0, 1e-9), None);
        assert_eq!(wake_state(&snap(0.0, vec![], vec![]), 2.0, 1e-9), None);
    }

    #[test]
    fn the_value_at_a_time_comes_with_its_spread_over_the_window() {
        let snaps: Vec<Snapshot> = (1..=5)
            .map(|i| snap(i as f64, vec![i as f64], vec![0.0]))
            .collect();
        let refs: Vec<&Snapshot> = snaps.iter().collect();
        assert_eq!(snapshot_at(&refs, 3.004, 0.01).map(|s| s.t), Some(3.0));
        assert_eq!(snapshot_at(&refs, 3.5, 0.01), None);
        let f = |s: &Snapshot| Some(s.x[0] * s.x[0]);
        // At t = 3: 9; within +-1: 4 and 16, so the spread is 7.
        assert_eq!(
            value_and_spread(&refs, (3.0, 0.01, 1.0), f),
            Some((9.0, 7.0))
        );
        // At the last snapshot the window holds only the one before.
        assert_eq!(
            value_and_spread(&refs, (5.0, 0.01, 1.0), f),
            Some((25.0, 9.0))
        );
        assert_eq!(value_and_spread(&refs, (6.0, 0.01, 1.0), f), None);
        assert_eq!(
            value_and_spread(&refs, (3.0, 0.01, 1.0), |_| None::<f64>),
            None
        );
    }
}

/// The collapse times are looked for only while the split identifies the
/// pulse (`pulse::identified`): a crossing that happens only after the
/// split's maximum jumped into the wake is not one.
#[test]
fn a_crossing_after_the_pulse_is_lost_is_not_seen() {
    use granchain::analysis::pulse::identified;
    let mut s: Vec<Sample> = (0..6)
        .map(|i| sample(i as f64, 1.0 - 0.1 * i as f64, 0.1 * i as f64))
        .collect();
    for (i, x) in s.iter_mut().enumerate() {
        x.k_max = 10 * (i + 1);
        x.width = 2.0;
    }
    // At t = 5 the maximum jumps back into the wake, where the "pulse" is small.
    s[5].k_max = 3;
    s[5].pulse_energy = 0.1;
    s[5].back_energy = 0.9;
    assert!(energy::t_backscatter_exceeds_pulse(&s, 1.0).is_some());
    assert_eq!(identified(&s).len(), 5);
    assert_eq!(
        energy::t_backscatter_exceeds_pulse(identified(&s), 1.0),
        None
    );
}
