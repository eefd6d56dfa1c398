//! The only module that knows on-disk formats: atomic writes, CSV and Parquet
//! tables (through polars), JSON records, the run cache (Arrow IPC through
//! polars) and provenance. Figure logic, physics and plotting are left to others.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

use polars::prelude::*;
use serde::{de::DeserializeOwned, Serialize};
use sha2::{Digest, Sha256};
use thiserror::Error;

use crate::ledger::Provenance;
use crate::sim::{Minimum, Opening, Peak, RunSpec, RunStats, Sample, Snapshot, Trace};
use crate::table::{Column as TColumn, Table};

#[derive(Debug, Error)]
pub enum StoreError {
    #[error("cannot write {path}: {source}")]
    Write {
        path: String,
        source: std::io::Error,
    },
    #[error("cannot read {path}: {source}")]
    Read {
        path: String,
        source: std::io::Error,
    },
    #[error("malformed {path}: {message}")]
    Format { path: String, message: String },
    #[error("table error for {path}: {message}")]
    Table { path: String, message: String },
}

fn werr(path: &Path, source: std::io::Error) -> StoreError {
    StoreError::Write {
        path: path.display().to_string(),
        source,
    }
}

/// This machine's name as it appears in temporary file names: letters, digits
/// and `-` only, so that the name parses back unambiguously.
fn host_tag() -> &'static str {
    static HOST: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    HOST.get_or_init(|| {
        let raw = std::fs::read_to_string("/proc/sys/kernel/hostname")
            .or_else(|_| std::env::var("HOSTNAME"))
            .unwrap_or_default();
        let tag: String = raw
            .trim()
            .chars()
            .map(|c| if c.is_ascii_alphanumeric() { c } else { '-' })
            .collect();
        if tag.is_empty() {
            "host".into()
        } else {
            tag
        }
    })
}

/// Write `bytes` to `path` atomically: a temporary file beside it, flushed, then
/// renamed over it, so a reader (or a killed run) never sees half a file. The
/// temporary name `.<name>.<host>.<pid>.<n>.tmp` is created exclusively, so
/// threads and processes (on several machines of a shared filesystem) writing
/// the same file at once never share one; the last rename wins, and every
/// writer of a cache file writes the same bytes.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), StoreError> {
    write_atomic_with(path, bytes, true)
}

/// [`write_atomic`], flushing the file to the disk before the rename only if
/// `sync`: a cache file needs no flush, since a file damaged by a crash fails
/// its checksum and is simulated again.
fn write_atomic_with(path: &Path, bytes: &[u8], sync: bool) -> Result<(), StoreError> {
    static SEQ: AtomicU64 = AtomicU64::new(0);
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| werr(path, e))?;
    }
    let name = path
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let (tmp, mut f) = loop {
        let n = SEQ.fetch_add(1, Ordering::Relaxed);
        let tmp = path.with_file_name(format!(
            ".{name}.{}.{}.{n}.tmp",
            host_tag(),
            std::process::id()
        ));
        match std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)
        {
            Ok(f) => break (tmp, f),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
            Err(e) => return Err(werr(path, e)),
        }
    };
    let result = (|| {
        f.write_all(bytes)?;
        if sync {
            f.sync_all()?;
        }
        drop(f);
        std::fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(werr(path, e));
    }
    Ok(())
}

/// A temporary file of [`write_atomic`] whose writer is gone: its process no
/// longer runs on this machine, or (written elsewhere, or by an older version)
/// it is a day old. A live writer's temporary is never touched.
fn is_orphan_temporary(path: &Path, name: &str) -> bool {
    let Some(stem) = name.strip_prefix('.').and_then(|n| n.strip_suffix(".tmp")) else {
        return false;
    };
    let mut parts = stem.rsplitn(4, '.');
    let (_seq, pid, host) = (parts.next(), parts.next(), parts.next());
    let pid: Option<u32> = pid.and_then(|p| p.parse().ok());
    if let (Some(pid), Some(host)) = (pid, host) {
        let live = Path::new("/proc").join(pid.to_string()).exists();
        if host == host_tag() && Path::new("/proc/self").exists() {
            return !live;
        }
    }
    written_before(std::fs::metadata(path).ok().as_ref(), A_DAY)
}

/// A day: how old a file of another writer or version must be before it is
/// swept ([`remove_temporaries`], [`Cache::remove_stale`]).
const A_DAY: std::time::Duration = std::time::Duration::from_secs(24 * 3600);

/// Whether a file whose metadata is `meta` was last written more than `age`
/// ago (not when its metadata or time cannot be read).
fn written_before(meta: Option<&std::fs::Metadata>, age: std::time::Duration) -> bool {
    let since = meta.and_then(|m| m.modified().ok());
    since
        .and_then(|t| t.elapsed().ok())
        .is_some_and(|a| a > age)
}

/// Remove the temporary files [`write_atomic`] leaves behind when a process is
/// killed between creating and renaming them; those of live writers stay.
pub fn remove_temporaries(dir: &Path) {
    if let Ok(entries) = std::fs::read_dir(dir) {
        for e in entries.flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            if is_orphan_temporary(&e.path(), &name) {
                let _ = std::fs::remove_file(e.path());
            }
        }
    }
}

/// What [`Cache::remove_stale`] removed.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Swept {
    pub files: u64,
    pub bytes: u64,
}

/// Whether `s` is `len` lowercase hex digits.
fn is_hex(s: &str, len: usize) -> bool {
    s.len() == len
        && s.bytes()
            .all(|b| b.is_ascii_digit() || (b'a'..=b'f').contains(&b))
}

/// Whether `name` is a cache file that a simulator with source tag `tag`
/// can never read: `run-<other tag>-<key>.arrow` (another simulator source),
/// or the layouts before the tag, `run-<key>.arrow` and `run-<key>.json`.
fn is_stale_cache_file(name: &str, tag: &str) -> bool {
    let Some(rest) = name.strip_prefix("run-") else {
        return false;
    };
    if let Some(stem) = rest.strip_suffix(".json") {
        return is_hex(stem, KEY_LEN);
    }
    let Some(stem) = rest.strip_suffix(".arrow") else {
        return false;
    };
    if is_hex(stem, KEY_LEN) {
        return true;
    }
    match stem.split_once('-') {
        Some((t, key)) => is_hex(t, TAG_LEN) && is_hex(key, KEY_LEN) && t != tag,
        None => false,
    }
}

/// Hex digits of a cache key.
const KEY_LEN: usize = 32;
/// Hex digits of the simulator source tag in a cache file's name.
const TAG_LEN: usize = 12;
/// How long a cache file another simulator wrote is kept after it was last
/// written: a day, so that runs of two versions side by side (a Slurm array
/// of one while the other runs `figures`, or a bisection) keep each other's
/// files, while a folder left behind by older versions is emptied.
pub const STALE_AFTER: std::time::Duration = A_DAY;

/// Make sure `dir` is a folder this process can write into (creating it if
/// needed), before any work starts.
pub fn prepare_dir(dir: &Path) -> Result<(), StoreError> {
    if dir.exists() && !dir.is_dir() {
        return Err(werr(dir, std::io::Error::other("it is not a folder")));
    }
    std::fs::create_dir_all(dir).map_err(|e| werr(dir, e))?;
    let probe = dir.join(format!(
        ".granchain-probe.{}.{}.0.tmp",
        host_tag(),
        std::process::id()
    ));
    std::fs::File::create(&probe).map_err(|e| werr(dir, e))?;
    let _ = std::fs::remove_file(&probe);
    Ok(())
}

/// Check that `path` can be written (its folder exists or can be made, and is
/// writable) before any work starts.
pub fn check_writable(path: &Path) -> Result<(), StoreError> {
    let dir = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    if path.is_dir() {
        return Err(werr(path, std::io::Error::other("is a directory")));
    }
    if !dir.exists() {
        return Err(werr(
            path,
            std::io::Error::other("its folder does not exist"),
        ));
    }
    let probe = dir.join(format!(".granchain-probe-{}", std::process::id()));
    std::fs::File::create(&probe).map_err(|e| werr(path, e))?;
    let _ = std::fs::remove_file(&probe);
    Ok(())
}

pub fn write_json<T: Serialize>(path: &Path, value: &T) -> Result<(), StoreError> {
    let mut s = serde_json::to_string_pretty(value).map_err(|e| StoreError::Format {
        path: path.display().to_string(),
        message: e.to_string(),
    })?;
    s.push('\n');
    write_atomic(path, s.as_bytes())
}

pub fn read_json<T: DeserializeOwned>(path: &Path) -> Result<T, StoreError> {
    let text = std::fs::read_to_string(path).map_err(|e| StoreError::Read {
        path: path.display().to_string(),
        source: e,
    })?;
    serde_json::from_str(&text).map_err(|e| StoreError::Format {
        path: path.display().to_string(),
        message: e.to_string(),
    })
}

fn to_frame(table: &Table, path: &Path) -> Result<DataFrame, StoreError> {
    let cols: Vec<polars::prelude::Column> = table
        .columns
        .iter()
        .map(|(name, c)| match c {
            TColumn::F64(v) => polars::prelude::Column::new(name.as_str().into(), v),
            TColumn::Str(v) => polars::prelude::Column::new(name.as_str().into(), v),
        })
        .collect();
    DataFrame::new_infer_height(cols).map_err(|e| StoreError::Table {
        path: path.display().to_string(),
        message: e.to_string(),
    })
}

/// Write a table as CSV, preceded by `# ` comment lines saying how it was made.
pub fn write_csv(path: &Path, table: &Table, header: &[String]) -> Result<(), StoreError> {
    let mut df = to_frame(table, path)?;
    let mut buf = Vec::new();
    for line in header {
        buf.extend_from_slice(format!("# {line}\n").as_bytes());
    }
    CsvWriter::new(&mut buf)
        .finish(&mut df)
        .map_err(|e| StoreError::Table {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
    write_atomic(path, &buf)
}

/// Write a table as Parquet with `metadata` as file-level key/value pairs.
pub fn write_parquet(
    path: &Path,
    table: &Table,
    metadata: Vec<(String, String)>,
) -> Result<(), StoreError> {
    let mut df = to_frame(table, path)?;
    let mut buf = Vec::new();
    ParquetWriter::new(&mut buf)
        .with_key_value_metadata(Some(KeyValueMetadata::from_static(metadata)))
        .finish(&mut df)
        .map_err(|e| StoreError::Table {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
    write_atomic(path, &buf)
}

/// Read back a CSV written by [`write_csv`] (comment lines skipped): column
/// names and the numeric columns as f64 (text columns are dropped).
pub fn read_csv_numeric(path: &Path) -> Result<Vec<(String, Vec<f64>)>, StoreError> {
    let fail = |m: String| StoreError::Table {
        path: path.display().to_string(),
        message: m,
    };
    let df = CsvReadOptions::default()
        .with_parse_options(CsvParseOptions::default().with_comment_prefix(Some("#")))
        .try_into_reader_with_file_path(Some(path.to_path_buf()))
        .map_err(|e| fail(e.to_string()))?
        .finish()
        .map_err(|e| fail(e.to_string()))?;
    let mut out = Vec::new();
    for col in df.columns() {
        if let Ok(ca) = col.cast(&DataType::Float64) {
            if col.dtype().is_primitive_numeric() {
                let v: Vec<f64> = ca
                    .f64()
                    .map_err(|e| fail(e.to_string()))?
                    .into_no_null_iter()
                    .collect();
                out.push((col.name().to_string(), v));
            }
        }
    }
    Ok(out)
}

/// Every file under `src/sim/`, as (path relative to the package root, e.g.
/// `src/sim/kernel.rs`, contents), in path order. The list is generated by
/// `build.rs`, which walks the directory, so no file can be left out of
/// [`sim_source_hash`].
pub fn sim_sources() -> &'static [(&'static str, &'static str)] {
    include!(concat!(env!("OUT_DIR"), "/sim_sources.rs"))
}

/// Hash of the simulator's own source (every path and its contents, see
/// [`sim_sources`]): a change in `src/sim/` changes every cache key, a change
/// anywhere else (plotting, analysis) does not.
pub fn sim_source_hash() -> String {
    let mut h = Sha256::new();
    for (path, text) in sim_sources() {
        h.update(path.as_bytes());
        h.update([0u8]);
        h.update(text.as_bytes());
        h.update([0u8]);
    }
    hex(&h.finalize())
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// The run cache: one Arrow IPC file per run under `dir` (see [`encode_trace`]),
/// named by a key of the full run specification and the simulator's source.
/// Many processes may share one folder: every file is written to a temporary
/// name of its own and renamed into place, and a file is only ever read as a
/// run once its content checksum matches.
#[derive(Debug, Clone)]
pub struct Cache {
    pub dir: PathBuf,
    source_hash: String,
}

/// What a look-up in the cache found.
#[derive(Debug)]
// A lookup is made once per run and its hit moved out at once: boxing the
// trace would buy nothing.
#[allow(clippy::large_enum_variant)]
pub enum Lookup {
    Hit(Trace),
    Missing,
    /// A file is there but is not a complete run of this spec (truncated,
    /// corrupted, another format): the run is simulated again and the file
    /// replaced.
    Rejected {
        path: PathBuf,
        reason: String,
    },
}

impl Cache {
    pub fn new(dir: impl Into<PathBuf>) -> Self {
        Cache {
            dir: dir.into(),
            source_hash: sim_source_hash(),
        }
    }

    pub fn key(&self, spec: &RunSpec) -> String {
        let mut h = Sha256::new();
        h.update(self.source_hash.as_bytes());
        h.update(
            serde_json::to_string(spec)
                .expect("run spec serialises")
                .as_bytes(),
        );
        hex(&h.finalize())[..KEY_LEN].to_string()
    }

    /// The simulator's source hash this cache's keys are made with.
    pub fn source_hash(&self) -> &str {
        &self.source_hash
    }

    /// `run-<tag>-<key>.arrow`, the tag being the first digits of the
    /// simulator's source hash: so that the files another simulator wrote,
    /// which no key of this one can name, are known by their names alone
    /// ([`Cache::remove_stale`]).
    pub fn path(&self, spec: &RunSpec) -> PathBuf {
        self.dir
            .join(format!("run-{}-{}.arrow", self.tag(), self.key(spec)))
    }

    fn tag(&self) -> &str {
        &self.source_hash[..TAG_LEN]
    }

    /// Removes the cache files this simulator can never read (those of
    /// another simulator source, and of the layouts before the source tag)
    /// once they were last written more than [`STALE_AFTER`] ago, so that the
    /// folder does not grow by a full cache with every change of the
    /// simulator. Other files, and temporaries, are left alone.
    pub fn remove_stale(&self) -> Swept {
        let mut swept = Swept::default();
        let Ok(entries) = std::fs::read_dir(&self.dir) else {
            return swept;
        };
        for e in entries.flatten() {
            if !is_stale_cache_file(&e.file_name().to_string_lossy(), self.tag()) {
                continue;
            }
            let meta = e.metadata().ok();
            if written_before(meta.as_ref(), STALE_AFTER) && std::fs::remove_file(e.path()).is_ok()
            {
                swept.files += 1;
                swept.bytes += meta.map_or(0, |m| m.len());
            }
        }
        swept
    }

    /// The cached trace of exactly this spec, if a complete and intact one is there.
    pub fn lookup(&self, spec: &RunSpec) -> Lookup {
        let path = self.path(spec);
        let bytes = match std::fs::read(&path) {
            Ok(b) => b,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Lookup::Missing,
            Err(e) => {
                return Lookup::Rejected {
                    path,
                    reason: e.to_string(),
                }
            }
        };
        match decode_trace(&bytes) {
            Ok(t) if t.spec == *spec => Lookup::Hit(t),
            Ok(_) => Lookup::Rejected {
                path,
                reason: "it holds another run spec".into(),
            },
            Err(reason) => Lookup::Rejected { path, reason },
        }
    }

    /// [`Cache::lookup`], a hit or nothing.
    pub fn load(&self, spec: &RunSpec) -> Option<Trace> {
        match self.lookup(spec) {
            Lookup::Hit(t) => Some(t),
            _ => None,
        }
    }

    pub fn save(&self, trace: &Trace) -> Result<(), StoreError> {
        let path = self.path(&trace.spec);
        let bytes =
            encode_trace(trace, &self.source_hash).map_err(|message| StoreError::Table {
                path: path.display().to_string(),
                message,
            })?;
        write_atomic_with(&path, &bytes, false)
    }
}

// ---- the cache file format ----
//
// One Arrow IPC file (Feather v2) per run, its buffers zstd-compressed. The
// table has a row per record field of the run, in a fixed order: the samples
// (`sample.*`), the snapshots (`snapshot.t`, `snapshot.len`, and their profiles
// concatenated in `snapshot.x` and `snapshot.v`), the contact openings
// (`opening.*`), the velocity minima (`minimum.*`) and the velocity peaks
// (`peak.*`). Its three columns are `field` (that name), `codec` and `data`:
// the field's values as 64-bit words (an f64's bits; counts, steps and granule
// numbers as integers), little-endian, laid out as eight byte planes (every
// word's lowest byte, then every word's second byte, ...). Codec `delta` first
// replaces each word by its wrapping difference from the one before (the first
// from 0); `residual` by its XOR with the word of what the sampling computes
// the field from (`sample.energy` = kinetic + potential, `sample.back_energy` =
// energy - pulse_energy, see [`PREDICTIONS`]), zero while that holds; `plain`
// keeps the words as they are. So every f64 keeps its bits and every integer
// its value, and the bytes that vary slowly along a field (signs, exponents,
// the upper bits of a smooth series) sit next to each other, where zstd finds
// them. One row per field and one buffer for all of them keep a small run's
// file small; a record list with no records has rows whose data is empty.
// Encoding and decoding are a pass over the words, besides the compressor. The
// schema metadata holds the format tag, the spec and run statistics (JSON),
// where the file came from, and a SHA-256 of the whole file, computed with its
// own 64 hex digits as zeros and then written into place (see [`seal`]). A file
// is parsed only once that checksum matches, so a truncated or damaged file
// never reaches the decoder; it is read as a run only if its tag, spec and
// every field agree.

/// Format tag of the cache files; a file with another tag is not read.
/// (3: the velocity peaks, `peak.*`, added. 4: one row per field, byte
/// planes, the `delta` and `residual` codecs.)
const TRACE_FORMAT: &str = "granchain-trace/4";

/// How a field's words are stored (see the format note above).
#[derive(Clone, Copy, Debug, PartialEq)]
enum Codec {
    Plain,
    Delta,
    Residual,
}

impl Codec {
    fn name(self) -> &'static str {
        match self {
            Codec::Plain => "plain",
            Codec::Delta => "delta",
            Codec::Residual => "residual",
        }
    }

    fn parse(name: &str) -> Result<Codec, String> {
        match name {
            "plain" => Ok(Codec::Plain),
            "delta" => Ok(Codec::Delta),
            "residual" => Ok(Codec::Residual),
            other => Err(format!("unknown codec {other}")),
        }
    }

    /// The codec a field is written with: the residual of a field with a
    /// [`Prediction`]; else differences, which shrink every field of a run
    /// (measured) except two whose successive values are unrelated: the
    /// granule and velocity of contact openings, which follow each other in
    /// time order from all over the chain.
    fn for_field(field: &str) -> Codec {
        match field {
            _ if PREDICTIONS.iter().any(|p| p.field == field) => Codec::Residual,
            "opening.granule" | "opening.v" => Codec::Plain,
            _ => Codec::Delta,
        }
    }
}

/// A field the sampling computes from two others (`sim::observe`): stored as
/// the XOR of its words with those of `op(from)` (codec `residual`), all
/// zeros while the identity holds and exact whatever the values: an f64 sum
/// or difference is rounded the same on every machine, so writer and reader
/// predict the same words; a NaN prediction counts as 0, since the bits of a
/// NaN result may differ between machines.
struct Prediction {
    field: &'static str,
    from: [&'static str; 2],
    op: fn(f64, f64) -> f64,
}

/// The predicted fields, in the order they are resolved: each is predicted
/// only from fields already known.
const PREDICTIONS: [Prediction; 2] = [
    Prediction {
        field: "sample.energy",
        from: ["sample.kinetic", "sample.potential"],
        op: |kinetic, potential| kinetic + potential,
    },
    Prediction {
        field: "sample.back_energy",
        from: ["sample.energy", "sample.pulse_energy"],
        op: |energy, pulse_energy| energy - pulse_energy,
    },
];

/// `words` XOR the words `p` predicts for its field from the fields `known`
/// gives (by name): values to residuals and back (see [`Prediction`]).
fn xor_prediction<'a>(
    words: &[u64],
    p: &Prediction,
    known: impl Fn(&str) -> Option<&'a [u64]>,
) -> Result<Vec<u64>, String> {
    let input = |name: &str| match known(name) {
        Some(w) if w.len() == words.len() => Ok(w),
        Some(_) => Err(format!("field {} and {name} differ in length", p.field)),
        None => Err(format!(
            "field {} is predicted from {name}, not known",
            p.field
        )),
    };
    let (a, b) = (input(p.from[0])?, input(p.from[1])?);
    let guess = |a: u64, b: u64| {
        let v = (p.op)(f64::from_bits(a), f64::from_bits(b));
        if v.is_nan() {
            0
        } else {
            v.to_bits()
        }
    };
    let rows = words.iter().zip(a).zip(b);
    Ok(rows.map(|((&w, &a), &b)| w ^ guess(a, b)).collect())
}

/// Replace the values of every predicted field among `fields` by their
/// residuals, each predicted from the values of the others.
fn to_residuals(fields: &mut [(&'static str, Vec<u64>)]) -> Result<(), String> {
    let value = |name: &str| {
        let f = fields.iter().find(|(n, _)| *n == name);
        f.map(|(_, w)| w.as_slice())
    };
    let mut residuals = Vec::new();
    for p in &PREDICTIONS {
        if let Some(i) = fields.iter().position(|(n, _)| *n == p.field) {
            residuals.push((i, xor_prediction(&fields[i].1, p, value)?));
        }
    }
    for (i, r) in residuals {
        fields[i].1 = r;
    }
    Ok(())
}

/// Turn the residuals among decoded `fields` (name, codec, words) back into
/// values, in the order of [`PREDICTIONS`]; a residual left over has no
/// prediction, an error.
fn resolve_residuals(fields: &mut [(String, Codec, Vec<u64>)]) -> Result<(), String> {
    for p in &PREDICTIONS {
        let is_residual =
            |(n, c, _): &(String, Codec, Vec<u64>)| n == p.field && *c == Codec::Residual;
        let Some(i) = fields.iter().position(is_residual) else {
            continue;
        };
        let known = |name: &str| {
            let f = fields
                .iter()
                .find(|(n, c, _)| n == name && *c != Codec::Residual);
            f.map(|(_, _, w)| w.as_slice())
        };
        let values = xor_prediction(&fields[i].2, p, known)?;
        fields[i].1 = Codec::Plain;
        fields[i].2 = values;
    }
    match fields.iter().find(|(_, c, _)| *c == Codec::Residual) {
        Some((name, ..)) => Err(format!("field {name} is a residual of no prediction")),
        None => Ok(()),
    }
}

/// The trace's record fields as named words, in the file's order.
fn trace_fields(t: &Trace) -> Vec<(&'static str, Vec<u64>)> {
    fn f<T>(rows: &[T], get: impl Fn(&T) -> f64) -> Vec<u64> {
        rows.iter().map(|r| get(r).to_bits()).collect()
    }
    fn u<T>(rows: &[T], get: impl Fn(&T) -> u64) -> Vec<u64> {
        rows.iter().map(get).collect()
    }
    let s = &t.samples;
    let snaps = &t.snapshots;
    let o = &t.openings;
    let m = &t.minima;
    let concat = |get: fn(&Snapshot) -> &Vec<f64>| -> Vec<u64> {
        let profiles = snaps.iter().flat_map(|sn| get(sn).iter());
        profiles.map(|x| x.to_bits()).collect()
    };
    vec![
        ("sample.t", f(s, |r| r.t)),
        ("sample.energy", f(s, |r| r.energy)),
        ("sample.kinetic", f(s, |r| r.kinetic)),
        ("sample.potential", f(s, |r| r.potential)),
        ("sample.dissipated", f(s, |r| r.dissipated)),
        ("sample.pulse_energy", f(s, |r| r.pulse_energy)),
        ("sample.back_energy", f(s, |r| r.back_energy)),
        ("sample.k_max", u(s, |r| r.k_max as u64)),
        ("sample.v_max", f(s, |r| r.v_max)),
        ("sample.width", f(s, |r| r.width)),
        ("sample.pulse_tail", u(s, |r| r.pulse_tail as u64)),
        ("sample.momentum", f(s, |r| r.momentum)),
        ("snapshot.t", f(snaps, |r| r.t)),
        ("snapshot.len", u(snaps, |r| r.x.len() as u64)),
        ("snapshot.x", concat(|sn| &sn.x)),
        ("snapshot.v", concat(|sn| &sn.v)),
        ("opening.granule", u(o, |r| r.granule as u64)),
        ("opening.step", u(o, |r| r.step)),
        ("opening.t", f(o, |r| r.t)),
        ("opening.v", f(o, |r| r.v)),
        ("minimum.granule", u(m, |r| r.granule as u64)),
        ("minimum.t", f(m, |r| r.t)),
        ("minimum.v", f(m, |r| r.v)),
        ("peak.granule", u(&t.peaks, |r| r.granule as u64)),
        ("peak.t", f(&t.peaks, |r| r.t)),
        ("peak.v", f(&t.peaks, |r| r.v)),
    ]
}

/// The bytes of `words` under `codec`: (differences of) the words as eight
/// byte planes.
fn encode_words(words: &[u64], codec: Codec) -> Vec<u8> {
    let diffs;
    let words = match codec {
        Codec::Plain | Codec::Residual => words,
        Codec::Delta => {
            let before = std::iter::once(0).chain(words.iter().copied());
            diffs = words
                .iter()
                .zip(before)
                .map(|(&w, prev)| w.wrapping_sub(prev))
                .collect::<Vec<u64>>();
            &diffs
        }
    };
    let n = words.len();
    let mut out = vec![0u8; 8 * n];
    for (k, plane) in out.chunks_mut(n.max(1)).enumerate() {
        for (b, &w) in plane.iter_mut().zip(words) {
            *b = (w >> (8 * k)) as u8;
        }
    }
    out
}

/// The words [`encode_words`] turned into `bytes`.
fn decode_words(bytes: &[u8], codec: Codec) -> Result<Vec<u64>, String> {
    if !bytes.len().is_multiple_of(8) {
        return Err(format!("{} bytes are not whole words", bytes.len()));
    }
    let n = bytes.len() / 8;
    let [p0, p1, p2, p3, p4, p5, p6, p7]: [&[u8]; 8] =
        std::array::from_fn(|k| &bytes[k * n..(k + 1) * n]);
    let mut words: Vec<u64> = (0..n)
        .map(|i| u64::from_le_bytes([p0[i], p1[i], p2[i], p3[i], p4[i], p5[i], p6[i], p7[i]]))
        .collect();
    if codec == Codec::Delta {
        let mut prev = 0u64;
        for w in &mut words {
            prev = prev.wrapping_add(*w);
            *w = prev;
        }
    }
    Ok(words)
}

/// The key of the whole-file checksum and the prefix of its value.
const CHECKSUM_KEY: &str = "granchain.sha256";
const CHECKSUM_PREFIX: &[u8] = b"sha256:";
/// The placeholder the checksum is computed over, then replaced by.
const CHECKSUM_ZEROS: [u8; 64] = [b'0'; 64];
/// The Arrow IPC file magic, at both ends of the file.
const ARROW_MAGIC: &[u8] = b"ARROW1";
/// The schema metadata, where the checksum sits, is in the footer (an IPC
/// writer may also write it near the start): the checksum is looked for this
/// far from either end.
const SCHEMA_REACH: usize = 1 << 16;

/// Where the 64 hex digits of the checksum sit in a cache file: every copy
/// of the schema metadata, near either end of the file.
fn checksum_spans(bytes: &[u8]) -> Result<Vec<std::ops::Range<usize>>, String> {
    let n = bytes.len();
    if n < 2 * ARROW_MAGIC.len() || !bytes.starts_with(ARROW_MAGIC) || !bytes.ends_with(ARROW_MAGIC)
    {
        return Err("not a complete Arrow IPC file".into());
    }
    let head = 0..n.min(SCHEMA_REACH);
    let tail = n.saturating_sub(SCHEMA_REACH).max(head.end)..n;
    let mut spans = Vec::new();
    for region in [head, tail] {
        let mut at = region.start;
        while let Some(i) = bytes[at..region.end]
            .windows(CHECKSUM_PREFIX.len())
            .position(|w| w == CHECKSUM_PREFIX)
        {
            let start = at + i + CHECKSUM_PREFIX.len();
            if start + 64 <= n {
                spans.push(start..start + 64);
            }
            at = start;
        }
    }
    if spans.is_empty() {
        return Err("no checksum in the file".into());
    }
    Ok(spans)
}

/// SHA-256 of `bytes` with the checksum's own digits taken as zeros.
fn file_digest(bytes: &[u8], spans: &[std::ops::Range<usize>]) -> String {
    let mut h = Sha256::new();
    let mut at = 0;
    for span in spans {
        h.update(&bytes[at..span.start]);
        h.update(CHECKSUM_ZEROS);
        at = span.end;
    }
    h.update(&bytes[at..]);
    hex(&h.finalize())
}

/// Write the whole-file checksum into its placeholders.
fn seal(bytes: &mut [u8]) -> Result<(), String> {
    let spans = checksum_spans(bytes)?;
    if spans.iter().any(|s| bytes[s.clone()] != CHECKSUM_ZEROS) {
        return Err("the checksum placeholder is not where it was written".into());
    }
    let digest = file_digest(bytes, &spans);
    for span in spans {
        bytes[span].copy_from_slice(digest.as_bytes());
    }
    Ok(())
}

/// Check the whole-file checksum before anything parses the file.
fn verify_seal(bytes: &[u8]) -> Result<(), String> {
    let spans = checksum_spans(bytes)?;
    let digest = file_digest(bytes, &spans);
    if spans.iter().any(|s| bytes[s.clone()] != *digest.as_bytes()) {
        return Err("checksum mismatch: the file is damaged or incomplete".into());
    }
    Ok(())
}

/// Where a cache file came from, for someone who finds one on disk.
fn cache_provenance(source_hash: &str) -> String {
    static COMMIT: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    let commit =
        COMMIT.get_or_init(|| git(&["rev-parse", "HEAD"]).unwrap_or_else(|| "unknown".into()));
    format!(
        "granchain {} (commit {commit}), simulator source {source_hash}",
        env!("CARGO_PKG_VERSION")
    )
}

/// The table of a cache file: a row per field, its name, codec and bytes.
/// Each field's words are dropped once encoded, so that the trace, its
/// encoded copy and one field at a time are all the memory it takes.
fn fields_frame(trace: &Trace) -> Result<DataFrame, String> {
    let mut fields = trace_fields(trace);
    to_residuals(&mut fields)?;
    let (mut names, mut codecs) = (Vec::new(), Vec::new());
    let mut data = BinaryChunkedBuilder::new("data".into(), fields.len());
    for (name, words) in fields {
        let codec = Codec::for_field(name);
        data.append_value(encode_words(&words, codec));
        names.push(name);
        codecs.push(codec.name());
    }
    let cols = vec![
        polars::prelude::Column::new("field".into(), names),
        polars::prelude::Column::new("codec".into(), codecs),
        data.finish().into_series().into(),
    ];
    DataFrame::new_infer_height(cols).map_err(|e| e.to_string())
}

/// The bytes of a cache file for `trace` (see the format note above).
pub fn encode_trace(trace: &Trace, source_hash: &str) -> Result<Vec<u8>, String> {
    let mut df = fields_frame(trace)?;
    let spec_json = serde_json::to_string(&trace.spec).map_err(|e| e.to_string())?;
    let stats_json = serde_json::to_string(&trace.stats).map_err(|e| e.to_string())?;
    let placeholder = format!(
        "{}{}",
        String::from_utf8_lossy(CHECKSUM_PREFIX),
        String::from_utf8_lossy(&CHECKSUM_ZEROS)
    );
    let metadata: BTreeMap<PlSmallStr, PlSmallStr> = [
        ("granchain.format", TRACE_FORMAT.to_string()),
        ("granchain.spec", spec_json),
        ("granchain.stats", stats_json),
        ("granchain.provenance", cache_provenance(source_hash)),
        (CHECKSUM_KEY, placeholder),
    ]
    .into_iter()
    .map(|(k, v)| (k.into(), v.into()))
    .collect();
    let mut buf = Vec::new();
    // Binary and text columns are written as polars holds them (Arrow's
    // views, the default): plain binary would be 1 % smaller but take a
    // third copy of the run's data to write.
    let mut writer = IpcWriter::new(&mut buf)
        .with_compression(Some(IpcCompression::ZSTD(Default::default())))
        .with_parallel(false);
    writer.set_custom_schema_metadata(Arc::new(metadata));
    writer.finish(&mut df).map_err(|e| e.to_string())?;
    seal(&mut buf)?;
    Ok(buf)
}

/// The column `name` of the fields table, with no value missing.
fn frame_column<'a>(df: &'a DataFrame, name: &str) -> Result<&'a polars::prelude::Column, String> {
    let col = df
        .column(name)
        .map_err(|_| format!("column {name} is missing"))?;
    if col.null_count() != 0 {
        return Err(format!("column {name} has missing values"));
    }
    Ok(col)
}

/// The fields of a decoded table, by name, as words.
fn fields_from(df: &DataFrame) -> Result<Vec<(String, Vec<u64>)>, String> {
    if df.width() != 3 {
        return Err(format!(
            "{} columns, expected field, codec, data",
            df.width()
        ));
    }
    let not = |name: &str, what: &str| format!("column {name} is not {what}");
    let field = frame_column(df, "field")?;
    let field = field.str().map_err(|_| not("field", "text"))?;
    let codec = frame_column(df, "codec")?;
    let codec = codec.str().map_err(|_| not("codec", "text"))?;
    let data = frame_column(df, "data")?;
    let data = data.binary().map_err(|_| not("data", "binary"))?;
    let rows = field.iter().zip(codec.iter()).zip(data.iter());
    rows.map(|((name, codec), bytes)| {
        let (name, codec, bytes) = (
            name.unwrap_or(""),
            codec.unwrap_or(""),
            bytes.unwrap_or(&[]),
        );
        let codec = Codec::parse(codec).map_err(|e| format!("field {name}: {e}"))?;
        let words = decode_words(bytes, codec).map_err(|e| format!("field {name}: {e}"))?;
        Ok((name.to_string(), codec, words))
    })
    .collect::<Result<Vec<_>, String>>()
    .and_then(|mut fields| {
        resolve_residuals(&mut fields)?;
        Ok(fields.into_iter().map(|(n, _, w)| (n, w)).collect())
    })
}

/// Read a cache file back; any mismatch (truncation, a flipped bit, another
/// format) is an error naming what is wrong, never a trace.
pub fn decode_trace(bytes: &[u8]) -> Result<Trace, String> {
    verify_seal(bytes)?;
    let mut reader = IpcReader::new(std::io::Cursor::new(bytes));
    let metadata = reader
        .custom_metadata()
        .map_err(|e| format!("not a readable Arrow IPC file: {e}"))?
        .ok_or("the file has no metadata")?;
    let meta = |key: &str| {
        metadata
            .get(key)
            .map(|v| v.to_string())
            .ok_or_else(|| format!("metadata {key} is missing"))
    };
    let format = meta("granchain.format")?;
    if format != TRACE_FORMAT {
        return Err(format!("format {format}, expected {TRACE_FORMAT}"));
    }
    let spec: RunSpec =
        serde_json::from_str(&meta("granchain.spec")?).map_err(|e| e.to_string())?;
    let stats: RunStats =
        serde_json::from_str(&meta("granchain.stats")?).map_err(|e| e.to_string())?;
    let df = reader
        .finish()
        .map_err(|e| format!("unreadable columns: {e}"))?;
    let mut table = Columns(fields_from(&df)?);
    let trace = Trace {
        spec,
        samples: samples_from(&mut table)?,
        snapshots: snapshots_from(&mut table)?,
        openings: openings_from(&mut table)?,
        minima: minima_from(&mut table)?,
        peaks: peaks_from(&mut table)?,
        stats,
    };
    if let Some((name, _)) = table.0.first() {
        return Err(format!("unexpected or repeated field {name}"));
    }
    Ok(trace)
}

/// Decoded fields, each as words, taken out as the records are rebuilt (an
/// f64 field turns into floats in place), so that a field no record reads, or
/// one given twice, is left over.
struct Columns(Vec<(String, Vec<u64>)>);

impl Columns {
    fn u(&mut self, name: &str) -> Result<Vec<u64>, String> {
        let i = self.0.iter().position(|(n, _)| n == name);
        let i = i.ok_or_else(|| format!("field {name} is missing"))?;
        Ok(self.0.swap_remove(i).1)
    }
    fn f(&mut self, name: &str) -> Result<Vec<f64>, String> {
        Ok(self.u(name)?.into_iter().map(f64::from_bits).collect())
    }
}

fn same_len(lens: &[usize], list: &str) -> Result<usize, String> {
    match lens.first() {
        Some(&l) if lens.iter().all(|&x| x == l) => Ok(l),
        Some(_) => Err(format!("the {list} columns differ in length")),
        None => Ok(0),
    }
}

fn samples_from(c: &mut Columns) -> Result<Vec<Sample>, String> {
    let (t, energy, kinetic, potential) = (
        c.f("sample.t")?,
        c.f("sample.energy")?,
        c.f("sample.kinetic")?,
        c.f("sample.potential")?,
    );
    let (dissipated, pulse_energy, back_energy, k_max) = (
        c.f("sample.dissipated")?,
        c.f("sample.pulse_energy")?,
        c.f("sample.back_energy")?,
        c.u("sample.k_max")?,
    );
    let (v_max, width, pulse_tail, momentum) = (
        c.f("sample.v_max")?,
        c.f("sample.width")?,
        c.u("sample.pulse_tail")?,
        c.f("sample.momentum")?,
    );
    let n = same_len(
        &[
            t.len(),
            energy.len(),
            kinetic.len(),
            potential.len(),
            dissipated.len(),
            pulse_energy.len(),
            back_energy.len(),
            k_max.len(),
            v_max.len(),
            width.len(),
            pulse_tail.len(),
            momentum.len(),
        ],
        "sample",
    )?;
    Ok((0..n)
        .map(|i| Sample {
            t: t[i],
            energy: energy[i],
            kinetic: kinetic[i],
            potential: potential[i],
            dissipated: dissipated[i],
            pulse_energy: pulse_energy[i],
            back_energy: back_energy[i],
            k_max: k_max[i] as usize,
            v_max: v_max[i],
            width: width[i],
            pulse_tail: pulse_tail[i] as usize,
            momentum: momentum[i],
        })
        .collect())
}

fn snapshots_from(c: &mut Columns) -> Result<Vec<Snapshot>, String> {
    let (t, lens, x, v) = (
        c.f("snapshot.t")?,
        c.u("snapshot.len")?,
        c.f("snapshot.x")?,
        c.f("snapshot.v")?,
    );
    same_len(&[t.len(), lens.len()], "snapshot")?;
    let total: u64 = lens.iter().sum();
    if same_len(&[x.len(), v.len()], "snapshot profile")? as u64 != total {
        return Err("snapshot lengths do not add up to the profiles".into());
    }
    let mut at = 0usize;
    Ok(t.iter()
        .zip(&lens)
        .map(|(&t, &len)| {
            let r = at..at + len as usize;
            at += len as usize;
            Snapshot {
                t,
                x: x[r.clone()].to_vec(),
                v: v[r].to_vec(),
            }
        })
        .collect())
}

fn openings_from(c: &mut Columns) -> Result<Vec<Opening>, String> {
    let (granule, step, t, v) = (
        c.u("opening.granule")?,
        c.u("opening.step")?,
        c.f("opening.t")?,
        c.f("opening.v")?,
    );
    let n = same_len(&[granule.len(), step.len(), t.len(), v.len()], "opening")?;
    Ok((0..n)
        .map(|i| Opening {
            granule: granule[i] as usize,
            step: step[i],
            t: t[i],
            v: v[i],
        })
        .collect())
}

fn minima_from(c: &mut Columns) -> Result<Vec<Minimum>, String> {
    let (granule, t, v) = (
        c.u("minimum.granule")?,
        c.f("minimum.t")?,
        c.f("minimum.v")?,
    );
    let n = same_len(&[granule.len(), t.len(), v.len()], "minimum")?;
    Ok((0..n)
        .map(|i| Minimum {
            granule: granule[i] as usize,
            t: t[i],
            v: v[i],
        })
        .collect())
}

fn peaks_from(c: &mut Columns) -> Result<Vec<Peak>, String> {
    let (granule, t, v) = (c.u("peak.granule")?, c.f("peak.t")?, c.f("peak.v")?);
    let n = same_len(&[granule.len(), t.len(), v.len()], "peak")?;
    Ok((0..n)
        .map(|i| Peak {
            granule: granule[i] as usize,
            t: t[i],
            v: v[i],
        })
        .collect())
}

/// `git args` in the current folder or, outside a checkout (a cluster job's
/// folder), at the top of the checkout this program's binary was built in.
fn git(args: &[&str]) -> Option<String> {
    let run = |dir: Option<&Path>, args: &[&str]| {
        let mut c = Command::new("git");
        if let Some(d) = dir {
            c.arg("-C").arg(d);
        }
        let out = c.args(args).output().ok()?;
        out.status
            .success()
            .then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
    };
    run(None, args).or_else(|| {
        let exe = std::env::current_exe().ok()?;
        let top = run(exe.parent(), &["rev-parse", "--show-toplevel"])?;
        run(Some(Path::new(&top)), args)
    })
}

/// Versions of the crates that matter, read from Cargo.lock at compile time.
pub fn crate_versions() -> Vec<(String, String)> {
    const LOCK: &str = include_str!("../Cargo.lock");
    const WANTED: [&str; 9] = [
        "polars",
        "plotters",
        "tera",
        "rayon",
        "serde",
        "spec_math",
        "quadrature",
        "clap",
        "dejavu",
    ];
    let mut out = Vec::new();
    let mut name: Option<&str> = None;
    for line in LOCK.lines() {
        if let Some(n) = line.strip_prefix("name = ") {
            name = Some(n.trim_matches('"'));
        } else if let (Some(v), Some(n)) = (line.strip_prefix("version = "), name) {
            if WANTED.contains(&n) {
                out.push((n.to_string(), v.trim_matches('"').to_string()));
            }
            name = None;
        }
    }
    out
}

fn machine() -> String {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|s| s.trim().to_string())
        })
        .unwrap_or_else(|| "unknown cpu".into());
    let cores = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1);
    format!(
        "{cpu}, {cores} cores, {} {}",
        std::env::consts::OS,
        std::env::consts::ARCH
    )
}

pub fn now_utc() -> String {
    Command::new("date")
        .args(["-u", "+%Y-%m-%dT%H:%M:%SZ"])
        .output()
        .ok()
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_else(|| "unknown".into())
}

/// Where this invocation's outputs come from.
pub fn provenance(command: &str, quick: bool) -> Provenance {
    let commit = git(&["rev-parse", "HEAD"]).unwrap_or_else(|| "unknown".into());
    // Generated outputs (data/, figures/, report/) do not make the code dirty.
    let dirty = git(&[
        "status",
        "--porcelain",
        "--untracked-files=no",
        "--",
        ".",
        ":!data",
        ":!figures",
        ":!report",
    ])
    .map(|s| !s.is_empty())
    .unwrap_or(false);
    Provenance {
        tool: "granchain".into(),
        version: env!("CARGO_PKG_VERSION").into(),
        git_commit: commit,
        git_dirty: dirty,
        date: now_utc(),
        command: command.into(),
        quick,
        machine: machine(),
        threads: rayon::current_num_threads(),
        crates: crate_versions(),
        mode_notes: Vec::new(),
    }
}

/// The comment lines every generated CSV starts with.
pub fn provenance_header(p: &Provenance, params: &str) -> Vec<String> {
    vec![
        format!(
            "generated by {} {} (commit {}{}) on {}",
            p.tool,
            p.version,
            p.git_commit,
            if p.git_dirty { ", dirty" } else { "" },
            p.date
        ),
        format!("command: {}", p.command),
        format!("parameters: {params}"),
    ]
}

// ---------------------------------------------------------------------------
// Run tables: everything a run records, as Parquet (`granchain simulate`;
// the columns are documented in the README). Each file carries the run spec
// and the provenance in its key-value metadata. Kept apart from the cache.

/// The key-value metadata keys of a run table: the run spec (JSON), the
/// provenance (JSON) and which table the file holds.
pub const META_SPEC: &str = "granchain.spec";
pub const META_PROVENANCE: &str = "granchain.provenance";
pub const META_TABLE: &str = "granchain.table";

/// One column of a run table, as read back: floats, integers or text.
#[derive(Debug, Clone, PartialEq)]
pub enum RunColumn {
    F64(Vec<f64>),
    I64(Vec<i64>),
    Str(Vec<String>),
}

/// A run table: its columns in order and the file's key-value metadata.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RunTable {
    pub columns: Vec<(String, RunColumn)>,
    pub metadata: Vec<(String, String)>,
}

impl RunTable {
    fn f64(mut self, name: &str, v: impl IntoIterator<Item = f64>) -> Self {
        let col = RunColumn::F64(v.into_iter().collect());
        self.columns.push((name.into(), col));
        self
    }

    fn int(mut self, name: &str, v: impl IntoIterator<Item = usize>) -> Self {
        let col = RunColumn::I64(v.into_iter().map(|k| k as i64).collect());
        self.columns.push((name.into(), col));
        self
    }

    fn str(mut self, name: &str, v: impl IntoIterator<Item = &'static str>) -> Self {
        let col = RunColumn::Str(v.into_iter().map(String::from).collect());
        self.columns.push((name.into(), col));
        self
    }

    /// The column `name`, if there is one.
    pub fn column(&self, name: &str) -> Option<&RunColumn> {
        self.columns.iter().find(|(n, _)| n == name).map(|(_, c)| c)
    }

    /// The metadata value of `key`, if there is one.
    pub fn meta(&self, key: &str) -> Option<&str> {
        let kv = self.metadata.iter().find(|(k, _)| k == key);
        kv.map(|(_, v)| v.as_str())
    }
}

/// The tables of a run, by name (`timeseries`, `snapshots`, `events`,
/// `peaks`): the time series always, the others when its spec asks for them
/// (snapshot times, `record_events`, `record_peaks`).
pub fn run_tables(trace: &Trace) -> Vec<(&'static str, RunTable)> {
    let spec = &trace.spec;
    let mut out = vec![("timeseries", timeseries_table(trace))];
    if !spec.snapshot_times.is_empty() {
        out.push(("snapshots", snapshots_table(trace)));
    }
    if spec.record_events {
        out.push(("events", events_table(trace)));
    }
    if spec.record_peaks {
        let p = &trace.peaks;
        let table = RunTable::default()
            .int("granule", p.iter().map(|r| r.granule))
            .f64("t", p.iter().map(|r| r.t))
            .f64("v", p.iter().map(|r| r.v));
        out.push(("peaks", table));
    }
    out
}

fn timeseries_table(trace: &Trace) -> RunTable {
    let s = &trace.samples;
    let col = |f: fn(&crate::sim::Sample) -> f64| s.iter().map(f).collect::<Vec<f64>>();
    RunTable::default()
        .f64("t", col(|r| r.t))
        .f64("energy", col(|r| r.energy))
        .f64("kinetic", col(|r| r.kinetic))
        .f64("potential", col(|r| r.potential))
        .f64("dissipated", col(|r| r.dissipated))
        .f64("pulse_energy", col(|r| r.pulse_energy))
        .f64("back_energy", col(|r| r.back_energy))
        .int("k_max", s.iter().map(|r| r.k_max))
        .f64("v_max", col(|r| r.v_max))
        .f64("width", col(|r| r.width))
        .int("pulse_tail", s.iter().map(|r| r.pulse_tail))
        .f64("momentum", col(|r| r.momentum))
}

/// One row per granule per snapshot (the granules the disturbance had
/// reached, and the one after them; every other granule is at rest at 0).
fn snapshots_table(trace: &Trace) -> RunTable {
    let rows = || {
        let snaps = trace.snapshots.iter().enumerate();
        snaps.flat_map(|(i, s)| (0..s.x.len()).map(move |k| (i, s, k)))
    };
    RunTable::default()
        .int("snapshot", rows().map(|(i, _, _)| i))
        .f64("t", rows().map(|(_, s, _)| s.t))
        .int("granule", rows().map(|(_, _, k)| k + 1))
        .f64("x", rows().map(|(_, s, k)| s.x[k]))
        .f64("v", rows().map(|(_, s, k)| s.v[k]))
}

/// Contact openings, then velocity minima, each in time order.
fn events_table(trace: &Trace) -> RunTable {
    let (o, m) = (&trace.openings, &trace.minima);
    let kinds =
        std::iter::repeat_n("opening", o.len()).chain(std::iter::repeat_n("minimum", m.len()));
    let granules = o
        .iter()
        .map(|e| e.granule)
        .chain(m.iter().map(|e| e.granule));
    let times = o.iter().map(|e| e.t).chain(m.iter().map(|e| e.t));
    let velocities = o.iter().map(|e| e.v).chain(m.iter().map(|e| e.v));
    RunTable::default()
        .str("kind", kinds)
        .int("granule", granules)
        .f64("t", times)
        .f64("v", velocities)
}

/// The file of table `name` of a run written to `base` (the file
/// `simulate --out` names): `base` itself for the time series, and beside it
/// the base's stem, a dot, `name` and the extension `.parquet` for the others.
pub fn run_table_path(base: &Path, name: &str) -> PathBuf {
    if name == "timeseries" {
        return base.to_path_buf();
    }
    let stem = base.file_stem().map(|s| s.to_string_lossy().into_owned());
    base.with_file_name(format!("{}.{name}.parquet", stem.unwrap_or_default()))
}

/// Write every table of `trace` ([`run_tables`]) beside `base`, each with
/// the spec, the provenance and its name in its metadata. Every table is
/// encoded before the first file is written, and each file is written
/// atomically. Returns the files written.
pub fn write_run(
    base: &Path,
    trace: &Trace,
    prov: &Provenance,
) -> Result<Vec<PathBuf>, StoreError> {
    let spec = json_of(base, &trace.spec)?;
    let provenance = json_of(base, prov)?;
    let mut encoded = Vec::new();
    for (name, table) in run_tables(trace) {
        let path = run_table_path(base, name);
        let meta = vec![
            (META_TABLE.to_string(), name.to_string()),
            (META_SPEC.to_string(), spec.clone()),
            (META_PROVENANCE.to_string(), provenance.clone()),
        ];
        let bytes = encode_run_table(&path, &table, meta)?;
        encoded.push((path, bytes));
    }
    for (path, bytes) in &encoded {
        write_atomic(path, bytes)?;
    }
    Ok(encoded.into_iter().map(|(p, _)| p).collect())
}

/// `value` as JSON, for the metadata of the table at `path`.
fn json_of<T: Serialize>(path: &Path, value: &T) -> Result<String, StoreError> {
    serde_json::to_string(value).map_err(|e| StoreError::Format {
        path: path.display().to_string(),
        message: e.to_string(),
    })
}

fn table_error(path: &Path, e: impl std::fmt::Display) -> StoreError {
    StoreError::Table {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

fn encode_run_table(
    path: &Path,
    table: &RunTable,
    metadata: Vec<(String, String)>,
) -> Result<Vec<u8>, StoreError> {
    let cols: Vec<polars::prelude::Column> = table
        .columns
        .iter()
        .map(|(name, c)| {
            let name = name.as_str().into();
            match c {
                RunColumn::F64(v) => polars::prelude::Column::new(name, v),
                RunColumn::I64(v) => polars::prelude::Column::new(name, v),
                RunColumn::Str(v) => polars::prelude::Column::new(name, v),
            }
        })
        .collect();
    let mut df = DataFrame::new_infer_height(cols).map_err(|e| table_error(path, e))?;
    let mut buf = Vec::new();
    ParquetWriter::new(&mut buf)
        .with_key_value_metadata(Some(KeyValueMetadata::from_static(metadata)))
        .finish(&mut df)
        .map_err(|e| table_error(path, e))?;
    Ok(buf)
}

/// Read a run table back (through polars): its float, integer and text
/// columns and its key-value metadata.
pub fn read_run_table(path: &Path) -> Result<RunTable, StoreError> {
    let file = std::fs::File::open(path).map_err(|e| StoreError::Read {
        path: path.display().to_string(),
        source: e,
    })?;
    let mut reader = ParquetReader::new(file);
    let kv = reader.get_metadata().map_err(|e| table_error(path, e))?;
    let metadata = kv
        .key_value_metadata()
        .iter()
        .flatten()
        .map(|p| (p.key.clone(), p.value.clone().unwrap_or_default()))
        .collect();
    let df = reader.finish().map_err(|e| table_error(path, e))?;
    let mut columns = Vec::new();
    for col in df.columns() {
        let fail = |e: PolarsError| table_error(path, e);
        let values = match col.dtype() {
            DataType::Float64 => {
                RunColumn::F64(col.f64().map_err(fail)?.into_no_null_iter().collect())
            }
            DataType::Int64 => {
                RunColumn::I64(col.i64().map_err(fail)?.into_no_null_iter().collect())
            }
            DataType::String => {
                let s = col.str().map_err(fail)?.iter();
                RunColumn::Str(s.map(|v| v.unwrap_or_default().to_string()).collect())
            }
            other => {
                return Err(table_error(
                    path,
                    format!("column {} has type {other}", col.name()),
                ))
            }
        };
        columns.push((col.name().to_string(), values));
    }
    Ok(RunTable { columns, metadata })
}
