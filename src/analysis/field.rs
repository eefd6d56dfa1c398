//! The space-time field of a run: the contact overlaps of its snapshots on a
//! grid of (time, granule) cells, and, per snapshot, what the chain behind
//! the forward pulse holds (`energy::wake`): its share of the energy and the
//! fractions of its contacts that are open and compressed. Pure.

use super::energy;
use crate::sim::Snapshot;

/// Contact overlaps on a grid: one column per snapshot, one row per bin of
/// `bin` consecutive contacts (row 0 holds contacts 1..=bin; contact k joins
/// granules k and k+1, numbered from 1).
#[derive(Debug, Clone, PartialEq)]
pub struct OverlapGrid {
    pub times: Vec<f64>,
    pub bin: usize,
    pub rows: usize,
    /// Row-major, row 0 first: `values[row * times.len() + col]`, each the
    /// overlap of largest magnitude in the bin, with its sign (positive:
    /// compressed; negative: open).
    pub values: Vec<f64>,
}

/// The overlap x_k - x_(k+1) of contact k (numbered from 1) in `s`; a
/// contact beyond the snapshot joins granules at rest, overlap 0.
pub fn overlap(s: &Snapshot, k: usize) -> f64 {
    let len = s.x.len().min(s.v.len());
    if k == 0 || k + 1 > len {
        return 0.0;
    }
    s.x[k - 1] - s.x[k]
}

/// The grid of the first `contacts` contacts of each snapshot, in bins of
/// `bin` (at least 1; the last bin may be partial).
pub fn overlap_grid(snaps: &[&Snapshot], contacts: usize, bin: usize) -> OverlapGrid {
    let bin = bin.max(1);
    let rows = contacts.div_ceil(bin);
    let cols = snaps.len();
    let mut values = vec![0.0; rows * cols];
    for (col, s) in snaps.iter().enumerate() {
        for row in 0..rows {
            let ks = row * bin + 1..=((row + 1) * bin).min(contacts);
            let d = ks
                .map(|k| overlap(s, k))
                .fold(0.0f64, |m, d| if d.abs() > m.abs() { d } else { m });
            values[row * cols + col] = d;
        }
    }
    OverlapGrid {
        times: snaps.iter().map(|s| s.t).collect(),
        bin,
        rows,
        values,
    }
}

/// What the chain behind the pulse holds in one snapshot. A contact behind
/// the pulse is open when its overlap is below `-tolerance`, compressed when
/// it is above `tolerance`, and touching (|overlap| <= `tolerance`)
/// between.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WakeState {
    pub t: f64,
    /// Kinetic plus contact energy behind the pulse over the snapshot's total.
    pub energy_share: f64,
    /// Contacts behind the pulse, and how many are open or compressed.
    pub contacts: usize,
    pub open: usize,
    pub compressed: usize,
}

impl WakeState {
    /// Open contacts over all contacts behind the pulse.
    pub fn open_fraction(&self) -> f64 {
        self.open as f64 / self.contacts as f64
    }

    /// Compressed contacts over all contacts behind the pulse.
    pub fn compressed_fraction(&self) -> f64 {
        self.compressed as f64 / self.contacts as f64
    }
}

/// The wake state of `s` in a chain of exponent `n`, with overlaps within
/// `tolerance` of 0 counted as touching; `None` for an empty snapshot, one
/// with no contact behind the pulse, or one without energy.
pub fn wake_state(s: &Snapshot, n: f64, tolerance: f64) -> Option<WakeState> {
    let w = energy::wake(s, n)?;
    if w.contacts == 0 || w.total.is_nan() || w.total <= 0.0 {
        return None;
    }
    // energy::wake's contacts behind the pulse are contacts 1..=w.contacts.
    let d: Vec<f64> = (1..=w.contacts).map(|k| overlap(s, k)).collect();
    Some(WakeState {
        t: s.t,
        energy_share: (w.contact_energy + w.kinetic) / w.total,
        contacts: w.contacts,
        open: d.iter().filter(|&&x| x < -tolerance).count(),
        compressed: d.iter().filter(|&&x| x > tolerance).count(),
    })
}

/// The snapshot of `snaps` nearest to `t`, within `tol`.
pub fn snapshot_at<'a>(snaps: &[&'a Snapshot], t: f64, tol: f64) -> Option<&'a Snapshot> {
    snaps
        .iter()
        .filter(|s| (s.t - t).abs() <= tol)
        .min_by(|a, b| (a.t - t).abs().total_cmp(&(b.t - t).abs()))
        .copied()
}

/// `f` of the snapshot at `t` (nearest within `tol`) and its largest change
/// over the snapshots within `t +- half`: the value read at one instant and
/// how much it moves over that stretch of time. `None` where there is no
/// snapshot at `t` or `f` has no value there.
pub fn value_and_spread(
    snaps: &[&Snapshot],
    (t, tol, half): (f64, f64, f64),
    f: impl Fn(&Snapshot) -> Option<f64>,
) -> Option<(f64, f64)> {
    let v = f(snapshot_at(snaps, t, tol)?)?;
    let spread = snaps
        .iter()
        .filter(|s| (s.t - t).abs() <= half + tol)
        .filter_map(|s| f(s))
        .map(|x| (x - v).abs())
        .fold(0.0, f64::max);
    Some((v, spread))
}
