//! The only module that knows on-disk formats: atomic writes, CSV and Parquet
//! tables (through polars), JSON records, the run cache and provenance. Figure
//! logic, physics and plotting are left to others.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

use polars::prelude::*;
use serde::{de::DeserializeOwned, Serialize};
use sha2::{Digest, Sha256};
use thiserror::Error;

use crate::ledger::Provenance;
use crate::sim::{RunSpec, Trace};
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

/// Write `bytes` to `path` atomically: a temporary file beside it, flushed, then
/// renamed over it, so a reader (or a killed run) never sees half a file.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), StoreError> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| werr(path, e))?;
    }
    let name = path
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = path.with_file_name(format!(".{name}.{}.tmp", std::process::id()));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(werr(path, e));
    }
    Ok(())
}

/// Remove the temporary files [`write_atomic`] leaves behind when a process is
/// killed between creating and renaming them (`.<name>.<pid>.tmp`).
pub fn remove_temporaries(dir: &Path) {
    if let Ok(entries) = std::fs::read_dir(dir) {
        for e in entries.flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            if name.starts_with('.') && name.ends_with(".tmp") {
                let _ = std::fs::remove_file(e.path());
            }
        }
    }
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

/// The run cache: one JSON file per run under `dir`, keyed by the full run
/// specification and the simulator's source hash.
#[derive(Debug, Clone)]
pub struct Cache {
    pub dir: PathBuf,
    source_hash: String,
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
        hex(&h.finalize())[..32].to_string()
    }

    pub fn path(&self, spec: &RunSpec) -> PathBuf {
        self.dir.join(format!("run-{}.json", self.key(spec)))
    }

    /// A cached trace, if there is a complete one for exactly this spec.
    pub fn load(&self, spec: &RunSpec) -> Option<Trace> {
        let p = self.path(spec);
        let t: Trace = read_json(&p).ok()?;
        (t.spec == *spec).then_some(t)
    }

    pub fn save(&self, trace: &Trace) -> Result<(), StoreError> {
        let text = serde_json::to_vec(trace).map_err(|e| StoreError::Format {
            path: self.path(&trace.spec).display().to_string(),
            message: e.to_string(),
        })?;
        write_atomic(&self.path(&trace.spec), &text)
    }
}

/// `git args` in the source tree this binary was built from (not the
/// current folder, which may be any folder or another repository).
fn git(args: &[&str]) -> Option<String> {
    let tree = env!("CARGO_MANIFEST_DIR");
    let out = Command::new("git")
        .arg("-C")
        .arg(tree)
        .args(args)
        .output()
        .ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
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

fn now_utc() -> String {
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
