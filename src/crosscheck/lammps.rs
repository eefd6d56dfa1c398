//! The I/O edge of an external program: finding (or installing) LAMMPS,
//! running it on rendered inputs, and reading what it writes (log, thermo
//! table, dump frames, `pair_write` tables). The readers are pure functions of
//! the text, so they are tested on synthetic input.

use std::path::{Path, PathBuf};
use std::process::Command;

use thiserror::Error;

use super::compare::Frames;

/// Why LAMMPS could not be used or what it wrote could not be read.
#[derive(Debug, Error)]
pub enum LammpsError {
    #[error(
        "LAMMPS (`lmp`) is not installed and installing Debian's `lammps` package failed: {0}"
    )]
    Install(String),
    #[error("cannot start {program}: {source}")]
    Start {
        program: String,
        source: std::io::Error,
    },
    #[error("LAMMPS run {run} failed (exit status {status}): {message}")]
    Run {
        run: String,
        status: String,
        message: String,
    },
    #[error("cannot read LAMMPS output {what}: {message}")]
    Parse { what: String, message: String },
    #[error("cannot use the work folder {path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
}

fn parse_err(what: &str, message: impl Into<String>) -> LammpsError {
    LammpsError::Parse {
        what: what.to_string(),
        message: message.into(),
    }
}

/// The `lmp` on PATH, if any.
pub fn find_lmp() -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .map(|d| d.join("lmp"))
        .find(|p| p.is_file())
}

/// Run `apt-get args` (`system::apt_get`).
fn apt_get(args: &[&str]) -> Result<(), LammpsError> {
    crate::system::apt_get(args).map_err(LammpsError::Install)
}

/// The `lmp` binary: the one on PATH, or Debian's `lammps` package installed
/// with apt-get (through sudo when not root), as a fresh CI machine needs.
pub fn ensure_installed(log: &dyn Fn(&str)) -> Result<PathBuf, LammpsError> {
    if let Some(p) = find_lmp() {
        return Ok(p);
    }
    log("crosscheck: installing Debian's lammps package (apt-get)");
    apt_get(&["update", "-qq"])?;
    apt_get(&["install", "-y", "-qq", "lammps"])?;
    find_lmp()
        .ok_or_else(|| LammpsError::Install("the package installed but no `lmp` is on PATH".into()))
}

/// What one LAMMPS run wrote.
#[derive(Debug, Clone)]
pub struct RunOutput {
    pub log: String,
    pub dump: String,
    pub pair_write: Option<String>,
}

/// One LAMMPS run: its name (file stem), input script and the files it reads.
pub struct Job {
    pub name: String,
    pub input: String,
    /// The dump file the input writes (relative to the work folder).
    pub dump_file: String,
    pub pair_write_file: Option<String>,
}

fn io_err(path: &Path, source: std::io::Error) -> LammpsError {
    LammpsError::Io {
        path: path.display().to_string(),
        source,
    }
}

/// Write a file of the work folder (inputs, tables, data files).
pub fn write_work_file(dir: &Path, name: &str, text: &str) -> Result<(), LammpsError> {
    let p = dir.join(name);
    std::fs::write(&p, text).map_err(|e| io_err(&p, e))
}

/// Run `lmp` on one job inside `dir` (serial, one OpenMP thread) and wait for
/// it; its log, dump and pair table are read back and deleted.
pub fn run_job(lmp: &Path, dir: &Path, job: &Job) -> Result<RunOutput, LammpsError> {
    let input = format!("in.{}", job.name);
    let log = format!("log.{}", job.name);
    write_work_file(dir, &input, &job.input)?;
    let out = Command::new(lmp)
        .args(["-in", &input, "-log", &log, "-screen", "none", "-nocite"])
        .current_dir(dir)
        .env("OMP_NUM_THREADS", "1")
        .output()
        .map_err(|e| LammpsError::Start {
            program: lmp.display().to_string(),
            source: e,
        })?;
    let read = |name: &str| {
        let p = dir.join(name);
        let text = std::fs::read_to_string(&p).map_err(|e| io_err(&p, e));
        let _ = std::fs::remove_file(&p);
        text
    };
    let log_text = read(&log).unwrap_or_default();
    if !out.status.success() {
        let stdout = String::from_utf8_lossy(&out.stdout);
        let message = error_line(&log_text)
            .or_else(|| error_line(&stdout))
            .unwrap_or_else(|| "no ERROR line in its log".into());
        return Err(LammpsError::Run {
            run: job.name.clone(),
            status: out.status.to_string(),
            message,
        });
    }
    let _ = std::fs::remove_file(dir.join(&input));
    Ok(RunOutput {
        log: log_text,
        dump: read(&job.dump_file)?,
        pair_write: job.pair_write_file.as_deref().map(read).transpose()?,
    })
}

/// The first `ERROR...` line of a LAMMPS log or screen output.
pub fn error_line(text: &str) -> Option<String> {
    text.lines()
        .find(|l| l.trim_start().starts_with("ERROR"))
        .map(|l| l.trim().to_string())
}

/// The version LAMMPS prints on its first line, e.g. `LAMMPS (29 Sep 2021 - Update 2)`.
pub fn parse_version(log: &str) -> Option<String> {
    log.lines()
        .map(str::trim)
        .find(|l| l.starts_with("LAMMPS ("))
        .map(str::to_string)
}

/// The `WARNING` lines of a log (LAMMPS goes on after them; the record keeps them).
pub fn warnings(log: &str) -> Vec<String> {
    log.lines()
        .map(str::trim)
        .filter(|l| l.starts_with("WARNING"))
        .map(str::to_string)
        .collect()
}

/// One row of the thermo table of `thermo_style custom step time pe ke etotal`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Thermo {
    pub step: u64,
    pub t: f64,
    pub potential: f64,
    pub kinetic: f64,
    pub energy: f64,
}

/// The thermo rows of a log: the table under the `Step Time PotEng KinEng
/// TotEng` header, up to the `Loop time` line.
pub fn parse_thermo(log: &str) -> Result<Vec<Thermo>, LammpsError> {
    let what = "log (thermo table)";
    let mut lines = log.lines();
    let header = ["Step", "Time", "PotEng", "KinEng", "TotEng"];
    lines
        .by_ref()
        .find(|l| l.split_whitespace().eq(header.iter().copied()))
        .ok_or_else(|| parse_err(what, "no `Step Time PotEng KinEng TotEng` header"))?;
    let mut rows = Vec::new();
    for line in lines {
        let f: Vec<&str> = line.split_whitespace().collect();
        if f.first().is_some_and(|w| w.starts_with("Loop")) {
            return Ok(rows);
        }
        if f.len() != 5 {
            return Err(parse_err(what, format!("malformed row {line:?}")));
        }
        let num = |s: &str| {
            s.parse::<f64>()
                .map_err(|_| parse_err(what, format!("not a number: {s:?}")))
        };
        rows.push(Thermo {
            step: f[0]
                .parse()
                .map_err(|_| parse_err(what, format!("not a step: {:?}", f[0])))?,
            t: num(f[1])?,
            potential: num(f[2])?,
            kinetic: num(f[3])?,
            energy: num(f[4])?,
        });
    }
    Err(parse_err(
        what,
        "the table has no `Loop time` line after it",
    ))
}

/// The frames of a `dump custom ... id x vx` sorted by id, as displacements
/// from the rest positions and velocities; t = step * dt.
pub fn parse_dump(
    text: &str,
    layout: &super::setup::Layout,
    dt: f64,
) -> Result<Frames, LammpsError> {
    let what = "dump";
    let len = layout.n_granules;
    let mut frames = Frames::new(dt, len);
    let mut lines = text.lines();
    while let Some(line) = lines.next() {
        if line.trim().is_empty() {
            continue;
        }
        if line.trim() != "ITEM: TIMESTEP" {
            return Err(parse_err(
                what,
                format!("expected `ITEM: TIMESTEP`, found {line:?}"),
            ));
        }
        let mut next = |expect: &str| -> Result<&str, LammpsError> {
            lines
                .next()
                .ok_or_else(|| parse_err(what, format!("truncated frame (expected {expect})")))
        };
        let step: u64 = next("a step")?
            .trim()
            .parse()
            .map_err(|_| parse_err(what, "malformed step"))?;
        next("ITEM: NUMBER OF ATOMS")?;
        let count: usize = next("the atom count")?
            .trim()
            .parse()
            .map_err(|_| parse_err(what, "malformed atom count"))?;
        if count != len {
            return Err(parse_err(
                what,
                format!("frame at step {step} has {count} atoms, expected {len}"),
            ));
        }
        for _ in 0..4 {
            next("the box bounds")?;
        }
        let atoms = next("ITEM: ATOMS id x vx")?;
        if atoms.split_whitespace().collect::<Vec<_>>() != ["ITEM:", "ATOMS", "id", "x", "vx"] {
            return Err(parse_err(what, format!("unexpected columns {atoms:?}")));
        }
        let mut x = vec![0.0; len];
        let mut v = vec![0.0; len];
        for k in 0..len {
            let row = next("an atom row")?;
            let mut f = row.split_whitespace();
            let bad = || parse_err(what, format!("malformed atom row {row:?} at step {step}"));
            let id: usize = f.next().and_then(|s| s.parse().ok()).ok_or_else(bad)?;
            if id != k + 1 {
                return Err(parse_err(
                    what,
                    format!("atoms not sorted by id at step {step} (dump_modify sort id)"),
                ));
            }
            let xx: f64 = f.next().and_then(|s| s.parse().ok()).ok_or_else(bad)?;
            v[k] = f.next().and_then(|s| s.parse().ok()).ok_or_else(bad)?;
            x[k] = xx - layout.rest(k + 1);
        }
        frames.push(step as f64 * dt, x, v);
    }
    Ok(frames)
}

/// The (r, force) rows of a `pair_write` table file.
pub fn parse_pair_write(text: &str) -> Result<Vec<(f64, f64)>, LammpsError> {
    let what = "pair_write table";
    let mut rows = Vec::new();
    let mut body = false;
    for line in text.lines() {
        let f: Vec<&str> = line.split_whitespace().collect();
        if f.first() == Some(&"N") {
            body = true;
            continue;
        }
        if !body || f.is_empty() {
            continue;
        }
        if f.len() != 4 {
            return Err(parse_err(what, format!("malformed row {line:?}")));
        }
        let num = |s: &str| {
            s.parse::<f64>()
                .map_err(|_| parse_err(what, format!("not a number: {s:?}")))
        };
        rows.push((num(f[1])?, num(f[3])?));
    }
    if rows.is_empty() {
        return Err(parse_err(what, "no rows after the `N ...` line"));
    }
    Ok(rows)
}
