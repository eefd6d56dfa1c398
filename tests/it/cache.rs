//! The run cache: a trace comes back bit for bit; a truncated or corrupted
//! file is simulated again, never read as a result; many writers of one key
//! at once never expose a partial file; the folder is chosen by `--cache`,
//! then `GRANCHAIN_CACHE`; the files of other simulator versions are swept;
//! the cost estimate that orders the runs follows measured particle-steps;
//! runs are handed out longest first.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use granchain::cost;
use granchain::figures::Mode;
use granchain::pipeline::{self, Options, RunRecord, RunSummary};
use granchain::sim::{
    simulate, ForceLaw, Minimum, Opening, Peak, RunSpec, RunStats, Sample, Snapshot, Trace,
};
use granchain::store::{self, Cache, Lookup};

use super::figures::temp_root;
use super::robust::claims_of;

/// Every number of a trace as raw bits, integers as themselves: equal lists
/// mean a bit-for-bit round trip (f64 `==` would let -0.0 pass for 0.0).
fn bits(t: &Trace) -> Vec<u64> {
    let mut out = Vec::new();
    for s in &t.samples {
        let Sample {
            t,
            energy,
            kinetic,
            potential,
            dissipated,
            pulse_energy,
            back_energy,
            k_max,
            v_max,
            width,
            pulse_tail,
            momentum,
        } = *s;
        for x in [
            t,
            energy,
            kinetic,
            potential,
            dissipated,
            pulse_energy,
            back_energy,
            v_max,
            width,
            momentum,
        ] {
            out.push(x.to_bits());
        }
        out.extend([k_max as u64, pulse_tail as u64]);
    }
    for Snapshot { t, x, v } in &t.snapshots {
        out.push(t.to_bits());
        out.push(x.len() as u64);
        out.extend(x.iter().chain(v).map(|x| x.to_bits()));
    }
    for &Opening {
        granule,
        step,
        t,
        v,
    } in &t.openings
    {
        out.extend([granule as u64, step, t.to_bits(), v.to_bits()]);
    }
    for &Minimum { granule, t, v } in &t.minima {
        out.extend([granule as u64, t.to_bits(), v.to_bits()]);
    }
    for &Peak { granule, t, v } in &t.peaks {
        out.extend([granule as u64, t.to_bits(), v.to_bits()]);
    }
    // The lengths, so that records moved from one list to the next differ.
    out.extend(
        [
            t.samples.len(),
            t.snapshots.len(),
            t.openings.len(),
            t.minima.len(),
            t.peaks.len(),
        ]
        .map(|n| n as u64),
    );
    let RunStats {
        steps,
        particle_steps,
        reached,
    } = t.stats;
    out.extend([steps, particle_steps, reached as u64]);
    out
}

/// A short frictionless sphere run with every record list filled: samples,
/// snapshots, contact openings, velocity minima and peaks.
fn eventful_run() -> Trace {
    let mut s = RunSpec::new(2.5, 0.0, 80.0);
    s.dt = 0.02;
    s.record_events = true;
    s.record_minima = true;
    s.record_peaks = true;
    s.snapshot_times = vec![10.0, 40.0, 80.0];
    let t = simulate(&s).unwrap();
    assert!(
        !t.samples.is_empty()
            && t.snapshots.len() == 3
            && !t.openings.is_empty()
            && !t.minima.is_empty()
            && !t.peaks.is_empty(),
        "the test run must fill every list"
    );
    t
}

/// The same trace with the values a format could get wrong, in every record
/// list: signed zeros, subnormals, extremes, infinities, NaNs with payloads
/// (quiet, signalling, negative), signs that alternate (differences that
/// wrap), and integers beyond 2^53 that an f64 would round.
fn awkward(mut t: Trace) -> Trace {
    let floats = [
        -0.0,
        0.0,
        f64::from_bits(1),
        -f64::from_bits(1),
        f64::MIN_POSITIVE,
        f64::MAX,
        -f64::MAX,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::from_bits(0x7ff8_dead_beef_0001),
        f64::from_bits(0xfff0_0000_0000_0001),
        f64::NAN,
        1.0 / 3.0,
        -2.5,
    ];
    let mut i = 0;
    let mut next = || {
        i += 1;
        floats[i % floats.len()]
    };
    for (k, s) in t.samples.iter_mut().enumerate() {
        (s.energy, s.kinetic, s.potential) = (next(), next(), next());
        (s.pulse_energy, s.back_energy, s.momentum) = (next(), next(), next());
        s.width = -0.0;
        s.k_max = (1usize << 53) + 1 + k;
        s.pulse_tail = if k % 2 == 0 { usize::MAX } else { 0 };
    }
    for o in t.openings.iter_mut().take(40) {
        (o.t, o.v) = (next(), next());
    }
    t.openings[0].step = u64::MAX;
    t.openings[0].granule = usize::MAX;
    for m in t.minima.iter_mut() {
        (m.t, m.v) = (next(), next());
    }
    t.minima[0].granule = (1usize << 60) + 3;
    for p in t.peaks.iter_mut() {
        (p.t, p.v) = (next(), next());
    }
    t.peaks[1].granule = usize::MAX;
    t.snapshots[0].v[0] = -0.0;
    t.snapshots[1].x[2] = next();
    t.snapshots[2].t = f64::NAN;
    t.stats.particle_steps = u64::MAX - 1;
    t
}

/// The same trace with no records in `which` of its lists (all of them for
/// every bit set).
fn emptied(mut t: Trace, which: u32) -> Trace {
    let empty = |bit: u32| which & (1 << bit) != 0;
    if empty(0) {
        t.samples.clear();
    }
    if empty(1) {
        t.snapshots.clear();
    }
    if empty(2) {
        t.openings.clear();
    }
    if empty(3) {
        t.minima.clear();
    }
    if empty(4) {
        t.peaks.clear();
    }
    t
}

/// The same trace with a snapshot of no granule and one of a single granule.
fn thin_snapshots(mut t: Trace) -> Trace {
    t.snapshots[0].x.clear();
    t.snapshots[0].v.clear();
    t.snapshots[1].x.truncate(1);
    t.snapshots[1].v.truncate(1);
    t
}

fn cache_in(name: &str) -> (PathBuf, Cache) {
    let dir = temp_root(name).join("cache");
    (dir.clone(), Cache::new(dir))
}

#[test]
fn a_trace_round_trips_bit_for_bit() {
    let (dir, cache) = cache_in("roundtrip");
    let run = eventful_run();
    let mut traces = vec![run.clone(), awkward(run.clone())];
    traces.extend([0b1_1111, 0b0_0001, 0b1_0110, 0b0_1000].map(|w| emptied(run.clone(), w)));
    traces.push(thin_snapshots(emptied(run.clone(), 0b1_0100)));
    for trace in traces {
        cache.save(&trace).unwrap();
        let back = match cache.lookup(&trace.spec) {
            Lookup::Hit(t) => t,
            other => panic!("expected a hit, got {other:?}"),
        };
        assert_eq!(back.spec, trace.spec);
        assert_eq!(bits(&back), bits(&trace));
    }
    // One file per run, Arrow IPC, nothing else left.
    let names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names.len(), 1, "{names:?}");
    assert!(names[0].starts_with("run-") && names[0].ends_with(".arrow"));
    let _ = std::fs::remove_dir_all(dir.parent().unwrap());
}

#[test]
fn the_predicted_energies_are_what_the_sampling_computes() {
    // The cache stores sample.energy and sample.back_energy as their XOR
    // with kinetic + potential and energy - pulse_energy: exact whatever the
    // values (the awkward round trip above), and nearly free only while the
    // sampling computes them so. If this fails, update the store's
    // predictions, or the cache grows by about an eighth.
    let t = eventful_run();
    for s in &t.samples {
        assert_eq!(s.energy.to_bits(), (s.kinetic + s.potential).to_bits());
        assert_eq!(
            s.back_energy.to_bits(),
            (s.energy - s.pulse_energy).to_bits()
        );
    }
}

#[test]
fn the_cache_file_says_where_it_came_from() {
    let t = eventful_run();
    let bytes = store::encode_trace(&t, "source-hash-of-the-test").unwrap();
    let text = String::from_utf8_lossy(&bytes);
    // Arrow IPC magic at both ends; the provenance in the schema metadata.
    assert!(bytes.starts_with(b"ARROW1") && bytes.ends_with(b"ARROW1"));
    for needle in [
        "granchain.provenance",
        "source-hash-of-the-test",
        env!("CARGO_PKG_VERSION"),
        "granchain.spec",
    ] {
        assert!(text.contains(needle), "no {needle} in the file");
    }
}

/// `bytes` with every `from` replaced by `to` (of the same length), then sealed
/// again the way the writer seals a file: the SHA-256 of the whole file with
/// the checksum's 64 digits as zeros, written into every copy of them.
fn edited_and_resealed(bytes: &[u8], from: &[u8], to: &[u8]) -> Vec<u8> {
    use sha2::{Digest, Sha256};
    assert_eq!(from.len(), to.len());
    let find_all = |b: &[u8], needle: &[u8]| -> Vec<usize> {
        let w = b.windows(needle.len()).enumerate();
        w.filter(|(_, w)| *w == needle).map(|(i, _)| i).collect()
    };
    let mut out = bytes.to_vec();
    let edits = find_all(&out, from);
    assert!(!edits.is_empty(), "nothing to edit");
    for at in edits {
        out[at..at + to.len()].copy_from_slice(to);
    }
    let digits: Vec<usize> = find_all(&out, b"sha256:").iter().map(|i| i + 7).collect();
    assert!(!digits.is_empty(), "no checksum in the file");
    for &at in &digits {
        out[at..at + 64].fill(b'0');
    }
    let digest: String = Sha256::digest(&out)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect();
    for &at in &digits {
        out[at..at + 64].copy_from_slice(digest.as_bytes());
    }
    out
}

#[test]
fn an_intact_file_of_another_format_is_rejected() {
    let (dir, cache) = cache_in("format");
    let trace = eventful_run();
    cache.save(&trace).unwrap();
    let path = cache.path(&trace.spec);
    let file = std::fs::read(&path).unwrap();
    let tag = b"granchain-trace/4";
    // Resealed unchanged, the file is read: the seal is the writer's.
    std::fs::write(&path, edited_and_resealed(&file, tag, tag)).unwrap();
    assert!(matches!(cache.lookup(&trace.spec), Lookup::Hit(_)));
    // The previous format's tag, with a valid checksum: not read.
    std::fs::write(&path, edited_and_resealed(&file, tag, b"granchain-trace/3")).unwrap();
    match cache.lookup(&trace.spec) {
        Lookup::Rejected { reason, .. } => assert!(reason.contains("format"), "{reason}"),
        other => panic!("a file of format 3 gave {other:?}"),
    }
    let _ = std::fs::remove_dir_all(dir.parent().unwrap());
}

/// Save a run, then write each damaged version of its file in turn: every
/// one must be rejected (a lookup that reads it as a run, or finds no file,
/// fails the test).
fn each_damaged_file_is_rejected(name: &str, damaged: impl Fn(&[u8]) -> Vec<(String, Vec<u8>)>) {
    let (dir, cache) = cache_in(name);
    let trace = eventful_run();
    cache.save(&trace).unwrap();
    let path = cache.path(&trace.spec);
    let full = std::fs::read(&path).unwrap();
    for (what, bytes) in damaged(&full) {
        std::fs::write(&path, &bytes).unwrap();
        match cache.lookup(&trace.spec) {
            Lookup::Rejected { .. } => {}
            other => panic!("{what} of {} bytes gave {other:?}", full.len()),
        }
    }
    let _ = std::fs::remove_dir_all(dir.parent().unwrap());
}

#[test]
fn a_truncated_file_is_rejected_never_read() {
    each_damaged_file_is_rejected("truncated", |full| {
        let n = full.len();
        [0, 4, n / 3, n / 2, n - 9, n - 1]
            .into_iter()
            .map(|keep| (format!("a file cut to {keep}"), full[..keep].to_vec()))
            .collect()
    });
}

#[test]
fn a_flipped_bit_anywhere_is_rejected() {
    // Every 7th byte of the file, a different bit each time, and every byte
    // of the last 2 KB: column data, page headers, the footer's metadata and
    // the checksum itself.
    each_damaged_file_is_rejected("bitflip", |full| {
        let tail = full.len().saturating_sub(2048);
        (0..tail)
            .step_by(7)
            .chain(tail..full.len())
            .map(|pos| {
                let mut bad = full.to_vec();
                bad[pos] ^= 1 << (pos % 8);
                (format!("a flipped bit at byte {pos}"), bad)
            })
            .collect()
    });
}

fn quick_opts(root: &Path, cache: Option<PathBuf>, only: &[&str]) -> Options {
    Options {
        root: root.to_path_buf(),
        only: only.iter().map(|s| s.to_string()).collect(),
        mode: Mode::Tiny,
        command: "it cache".into(),
        cache,
        keep_stale_cache: false,
    }
}

#[test]
fn a_corrupt_cache_file_is_simulated_again_with_the_same_ledger() {
    let root = temp_root("resimulate");
    let opts = quick_opts(&root, None, &["fig05"]);
    let first = pipeline::run_figures(&opts, &|_| {}).unwrap();
    let want = claims_of(&root);
    let cache = Cache::new(opts.cache_dir());
    let specs = pipeline::planned_runs(&opts).unwrap();
    assert_eq!(specs.len(), first.runs.len());
    // Cut one file short, flip a bit in the middle of another.
    let cut = cache.path(&specs[0]);
    let bytes = std::fs::read(&cut).unwrap();
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let flip = cache.path(&specs[1]);
    let mut bytes = std::fs::read(&flip).unwrap();
    let mid = bytes.len() / 2;
    bytes[mid] ^= 0x10;
    std::fs::write(&flip, &bytes).unwrap();
    let rejected = Mutex::new(Vec::new());
    let again = pipeline::run_figures(&opts, &|p| {
        if let pipeline::Progress::CacheRejected { path, .. } = p {
            rejected.lock().unwrap().push(path.to_path_buf());
        }
    })
    .unwrap();
    let mut rejected = rejected.into_inner().unwrap();
    rejected.sort();
    let mut expected = vec![cut.clone(), flip.clone()];
    expected.sort();
    assert_eq!(rejected, expected);
    let simulated: Vec<&RunRecord> = again.runs.iter().filter(|r| !r.cached).collect();
    assert_eq!(simulated.len(), 2, "exactly the two damaged runs");
    assert_eq!(claims_of(&root), want);
    // Both files were replaced by intact ones.
    assert!(matches!(cache.lookup(&specs[0]), Lookup::Hit(_)));
    assert!(matches!(cache.lookup(&specs[1]), Lookup::Hit(_)));
    let _ = std::fs::remove_dir_all(&root);
}

/// The temporary files (`*.tmp`) in `dir`.
pub fn temporaries(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .map(|r| {
            r.flatten()
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .filter(|n| n.ends_with(".tmp"))
                .collect()
        })
        .unwrap_or_default()
}

#[test]
fn concurrent_writers_of_one_key_never_expose_a_partial_file() {
    let (dir, cache) = cache_in("concurrent");
    let trace = eventful_run();
    let want = bits(&trace);
    let writers_left = AtomicUsize::new(6);
    let (hits, misses) = (AtomicUsize::new(0), AtomicUsize::new(0));
    std::thread::scope(|s| {
        for _ in 0..6 {
            s.spawn(|| {
                for _ in 0..15 {
                    cache.save(&trace).unwrap();
                }
                writers_left.fetch_sub(1, Ordering::SeqCst);
            });
        }
        for _ in 0..3 {
            // Each reader looks at least once more after the writers are
            // done, so it sees the file however the threads are scheduled.
            s.spawn(|| loop {
                let writing = writers_left.load(Ordering::SeqCst) > 0;
                match cache.lookup(&trace.spec) {
                    Lookup::Hit(t) => {
                        assert_eq!(bits(&t), want);
                        hits.fetch_add(1, Ordering::Relaxed);
                    }
                    Lookup::Missing => {
                        misses.fetch_add(1, Ordering::Relaxed);
                    }
                    Lookup::Rejected { reason, .. } => {
                        panic!("a reader saw a partial file: {reason}")
                    }
                }
                if !writing {
                    break;
                }
            });
        }
    });
    assert!(
        hits.load(Ordering::Relaxed) > 0,
        "the readers never saw the file"
    );
    assert!(temporaries(&dir).is_empty(), "{:?}", temporaries(&dir));
    let files = std::fs::read_dir(&dir).unwrap().count();
    assert_eq!(files, 1);
    let _ = std::fs::remove_dir_all(dir.parent().unwrap());
}

fn granchain() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_granchain"));
    c.env_remove(pipeline::CACHE_ENV);
    c
}

fn figures_cmd(out: &Path) -> Command {
    let mut c = granchain();
    c.args(["figures", "--tiny", "--quick", "--only", "fig05", "--out"])
        .arg(out);
    c
}

fn run_files(dir: &Path) -> usize {
    std::fs::read_dir(dir)
        .map(|r| {
            r.flatten()
                .filter(|e| e.file_name().to_string_lossy().ends_with(".arrow"))
                .count()
        })
        .unwrap_or(0)
}

#[test]
fn processes_sharing_one_cache_agree_and_leave_no_temporaries() {
    let root = temp_root("shared");
    let shared = root.join("shared-cache");
    let children: Vec<_> = (0..3)
        .map(|i| {
            figures_cmd(&root.join(format!("out{i}")))
                .arg("--cache")
                .arg(&shared)
                .stderr(std::process::Stdio::piped())
                .spawn()
                .unwrap()
        })
        .collect();
    for c in children {
        let out = c.wait_with_output().unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let want = claims_of(&root.join("out0"));
    for i in 1..3 {
        assert_eq!(claims_of(&root.join(format!("out{i}"))), want);
    }
    assert!(run_files(&shared) > 0);
    assert!(temporaries(&shared).is_empty());
    // A fourth process finds every run there.
    let out = figures_cmd(&root.join("out3"))
        .arg("--cache")
        .arg(&shared)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("(0 simulated,"), "{err}");
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn the_cache_folder_is_the_flag_then_the_environment_then_the_default() {
    let root = temp_root("where");
    let default = root.join("a/data/cache");
    // Default: under the output root.
    assert!(figures_cmd(&root.join("a")).status().unwrap().success());
    assert!(run_files(&default) > 0);
    // The environment variable moves it.
    let env_dir = root.join("env-cache");
    let st = figures_cmd(&root.join("b"))
        .env(pipeline::CACHE_ENV, &env_dir)
        .status()
        .unwrap();
    assert!(st.success());
    assert!(run_files(&env_dir) > 0 && !root.join("b/data/cache").exists());
    // The flag wins over the variable.
    let flag_dir = root.join("flag-cache");
    let st = figures_cmd(&root.join("c"))
        .env(pipeline::CACHE_ENV, &env_dir)
        .arg("--cache")
        .arg(&flag_dir)
        .status()
        .unwrap();
    assert!(st.success());
    assert!(run_files(&flag_dir) > 0 && !root.join("c/data/cache").exists());
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn a_cache_that_is_not_a_folder_is_a_clear_error() {
    let root = temp_root("notdir");
    let file = root.join("plain-file");
    std::fs::write(&file, "not a folder").unwrap();
    for (how, name) in [("flag", "--cache"), ("env", pipeline::CACHE_ENV)] {
        let mut c = figures_cmd(&root.join("out"));
        if how == "flag" {
            c.arg("--cache").arg(&file);
        } else {
            c.env(pipeline::CACHE_ENV, &file);
        }
        let out = c.output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{how}: succeeded");
        let lines: Vec<&str> = err.lines().filter(|l| !l.trim().is_empty()).collect();
        assert_eq!(lines.len(), 1, "{how}: {err}");
        assert!(
            lines[0].contains(name) && lines[0].contains("not a folder"),
            "{how}: {err}"
        );
        assert!(!root.join("out/data").exists(), "{how}: wrote outputs");
    }
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn only_temporaries_of_gone_writers_are_swept() {
    let root = temp_root("sweep");
    // A process that has exited: its pid is free.
    let mut child = Command::new("true").spawn().unwrap();
    let dead = child.id();
    child.wait().unwrap();
    let host = std::fs::read_to_string("/proc/sys/kernel/hostname")
        .unwrap()
        .trim()
        .replace(|c: char| !c.is_ascii_alphanumeric(), "-");
    let live = std::process::id();
    let orphan = format!(".run-x.arrow.{host}.{dead}.0.tmp");
    let in_flight = format!(".run-y.arrow.{host}.{live}.7.tmp");
    let elsewhere = format!(".run-z.arrow.other-host.{dead}.0.tmp");
    let kept = ["run-0123456789abcdef0123456789abcdef.arrow", "notes.json"];
    for n in [orphan.as_str(), &in_flight, &elsewhere]
        .into_iter()
        .chain(kept)
    {
        std::fs::write(root.join(n), "x").unwrap();
    }
    store::remove_temporaries(&root);
    // The live writer's file and the other machine's recent one stay.
    let mut want: Vec<String> = [in_flight.as_str(), &elsewhere]
        .into_iter()
        .chain(kept)
        .map(String::from)
        .collect();
    want.sort();
    assert_eq!(names_in(&root), want);
    let _ = std::fs::remove_dir_all(&root);
}

/// Writes `bytes` to `path`, last modified `hours` ago.
fn write_aged(path: &Path, bytes: &[u8], hours: u64) {
    std::fs::write(path, bytes).unwrap();
    let when = std::time::SystemTime::now() - std::time::Duration::from_secs(hours * 3600);
    std::fs::File::options()
        .write(true)
        .open(path)
        .unwrap()
        .set_modified(when)
        .unwrap();
}

/// The file names in `dir`, sorted.
fn names_in(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

#[test]
fn cache_files_of_other_simulator_versions_are_swept_and_only_those() {
    let (dir, cache) = cache_in("stale");
    let run = eventful_run();
    cache.save(&run).unwrap();
    let own = cache.path(&run.spec);
    let own_name = own.file_name().unwrap().to_string_lossy().into_owned();
    let tag = &cache.source_hash()[..12];
    assert!(own_name.starts_with(&format!("run-{tag}-")), "{own_name}");
    let key = "0123456789abcdef0123456789abcdef";
    let other = if tag == "000000000000" {
        "111111111111"
    } else {
        "000000000000"
    };
    // What no key of this simulator can name, two days old: another source's
    // files and the two layouts before the source tag.
    let stale = [
        format!("run-{other}-{key}.arrow"),
        format!("run-{key}.arrow"),
        format!("run-{key}.json"),
    ];
    // Everything else stays: this source's files, names that are not cache
    // files (a short tag, capitals, another suffix), temporaries, and a file
    // of another source written within the day (another version's runs in
    // progress beside this one).
    let kept = [
        format!("run-{tag}-{key}.arrow"),
        format!("run-abc-{key}.arrow"),
        format!("run-ABCDEF012345-{key}.arrow"),
        format!("run-{other}-{key}.parquet"),
        format!(".run-{other}-{key}.arrow.host.1.0.tmp"),
        "notes.json".to_string(),
    ];
    for (i, n) in stale.iter().chain(&kept).enumerate() {
        write_aged(&dir.join(n), &vec![b'x'; 10 + i], 48);
    }
    let recent = format!("run-{other}-{}.arrow", "f".repeat(32));
    write_aged(&dir.join(&recent), b"x", 23);
    let swept = cache.remove_stale();
    assert_eq!(
        swept,
        store::Swept {
            files: 3,
            bytes: 10 + 11 + 12
        }
    );
    let mut want: Vec<String> = kept.to_vec();
    want.extend([own_name, recent]);
    want.sort();
    assert_eq!(names_in(&dir), want);
    assert!(matches!(cache.lookup(&run.spec), Lookup::Hit(_)));
    assert_eq!(cache.remove_stale(), store::Swept::default(), "twice");
    let _ = std::fs::remove_dir_all(dir.parent().unwrap());
}

#[test]
fn figures_sweep_stale_cache_files_unless_told_to_keep_them() {
    let root = temp_root("stale-pipeline");
    let key = "0123456789abcdef0123456789abcdef";
    let stale = format!("run-{key}.arrow");
    let mut opts = quick_opts(&root, None, &["fig05"]);
    std::fs::create_dir_all(opts.cache_dir()).unwrap();
    write_aged(&opts.cache_dir().join(&stale), b"x", 48);
    opts.keep_stale_cache = true;
    let swept = Mutex::new(Vec::new());
    let record = |p: pipeline::Progress| {
        if let pipeline::Progress::CacheSwept { swept: s, .. } = p {
            swept.lock().unwrap().push(s.files);
        }
    };
    pipeline::run_figures(&opts, &record).unwrap();
    assert!(opts.cache_dir().join(&stale).exists(), "kept when asked");
    opts.keep_stale_cache = false;
    pipeline::run_figures(&opts, &record).unwrap();
    assert!(!opts.cache_dir().join(&stale).exists(), "swept by default");
    assert_eq!(swept.into_inner().unwrap(), vec![1]);
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn the_command_line_says_what_it_swept() {
    let root = temp_root("stale-cli");
    let cache = root.join("cache");
    std::fs::create_dir_all(&cache).unwrap();
    let stale = cache.join("run-0123456789abcdef0123456789abcdef.arrow");
    write_aged(&stale, b"x", 48);
    let figures = |keep: bool| {
        let mut c = Command::new(env!("CARGO_BIN_EXE_granchain"));
        c.args(["figures", "--tiny", "--only", "theory", "--out"])
            .arg(&root)
            .arg("--cache")
            .arg(&cache);
        if keep {
            c.arg("--keep-stale-cache");
        }
        let out = c.output().unwrap();
        assert!(out.status.success(), "{out:?}");
        String::from_utf8_lossy(&out.stderr).into_owned()
    };
    let kept = figures(true);
    assert!(stale.exists() && !kept.contains("cache: removed"), "{kept}");
    let swept = figures(false);
    assert!(!stale.exists(), "{swept}");
    assert!(
        swept.contains("cache: removed 1 file (0.0 MB) that only other simulator versions read"),
        "{swept}"
    );
    let _ = std::fs::remove_dir_all(&root);
}

/// Measured particle-steps against the estimate, relative error.
fn estimate_error(spec: &RunSpec, measured: u64) -> f64 {
    cost::particle_steps(spec) / measured as f64 - 1.0
}

#[test]
fn the_cost_estimate_follows_fresh_runs() {
    // Short runs of every kind of pulse, at a coarse step (cheap): the
    // estimate's shape, its friction decay and its edge at early times.
    let cases: [(f64, f64, f64, ForceLaw, f64); 7] = [
        (2.0, 0.0, 600.0, ForceLaw::Hertz, 0.01),
        (2.0, 0.02, 600.0, ForceLaw::Hertz, 0.01),
        (2.0, 0.0, 300.0, ForceLaw::Harmonic, 0.01),
        (2.5, 0.0, 800.0, ForceLaw::Hertz, 0.01),
        (2.5, 0.02, 800.0, ForceLaw::Hertz, 0.01),
        (3.0, 0.01, 400.0, ForceLaw::Hertz, 0.06),
        (4.0, 0.0, 300.0, ForceLaw::Hertz, 0.06),
    ];
    for (n, gamma, t_end, law, tol) in cases {
        let mut s = RunSpec::new(n, gamma, t_end);
        s.dt = 0.05;
        s.law = law;
        s.sample_interval = 10.0;
        let measured = simulate(&s).unwrap().stats.particle_steps;
        let err = estimate_error(&s, measured);
        // The tolerance is the model's error at dt = 0.05 (the window does not
        // depend on dt): the edge constants are fitted at n = 2 and 5/2, where
        // it is 0.5 % or less; other n share the sphere's edge (3-4 % here).
        assert!(
            err.abs() < tol,
            "n={n} gamma={gamma} t={t_end} {law:?}: estimate off by {:.1} % (measured {measured})",
            100.0 * err
        );
    }
}

#[test]
fn the_cost_estimate_follows_the_reproductions_runs() {
    // The runs of the full reproduction as measured (data/runs.json, from
    // `make figures`): the estimate must order them as their work does.
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/runs.json");
    let summary: RunSummary = store::read_json(&path).unwrap();
    let mut checked = 0;
    for r in &summary.runs {
        let mut s = RunSpec::new(r.n, r.gamma, r.t_end);
        s.dt = r.dt;
        s.n_granules = Some(r.granules);
        let err = estimate_error(&s, r.particle_steps);
        // Runs above 1e7 particle-steps decide the schedule: 1.5 %; the
        // smallest ones (t_end <= 150, a few hundred granules) are dominated
        // by the edge, which the fit leaves 40 % off at t = 20.
        let tol = if r.particle_steps > 10_000_000 {
            0.015
        } else {
            0.45
        };
        assert!(
            err.abs() < tol,
            "n={} gamma={} dt={} t={}: estimate off by {:.2} %",
            r.n,
            r.gamma,
            r.dt,
            r.t_end,
            100.0 * err
        );
        checked += 1;
    }
    assert!(checked >= 50, "only {checked} runs in {}", path.display());
}

#[test]
fn the_estimate_gives_memory_and_time() {
    let mut quiet = RunSpec::new(2.0, 0.001, 20000.0);
    quiet.record_events = true;
    let mut rattling = RunSpec::new(2.5, 0.0, 20000.0);
    rattling.record_events = true;
    let (q, r) = (cost::estimate(&quiet), cost::estimate(&rattling));
    assert!(q.particle_steps > 2e10 && q.particle_steps < 2.3e10);
    // Wall time: particle-steps at the kernel's speed times the overhead.
    let expect = q.particle_steps * cost::KERNEL_NS_VECTOR * cost::RUN_OVERHEAD * 1e-9;
    assert!((q.wall_seconds - expect).abs() < 1e-9 * expect);
    // A rattling chain records openings without end: it needs more memory
    // than the damped one, although it does less work.
    assert!(r.particle_steps < q.particle_steps && r.memory_bytes > 10.0 * q.memory_bytes);
    assert!(q.memory_bytes > cost::BASE_MEMORY_BYTES);
    // Keeping each contact's first two openings bounds them by the chain.
    let mut first_two = rattling.clone();
    first_two.openings_per_contact = Some(2);
    let f = cost::estimate(&first_two);
    assert!(f.memory_bytes < r.memory_bytes / 10.0 && f.memory_bytes > cost::BASE_MEMORY_BYTES);
}

#[test]
fn runs_are_handed_out_longest_first() {
    let root = temp_root("order");
    let full = Options {
        mode: Mode::Full,
        ..quick_opts(&root, None, &[])
    };
    let specs = pipeline::planned_runs(&full).unwrap();
    let est: Vec<f64> = specs.iter().map(cost::particle_steps).collect();
    assert!(est.windows(2).all(|w| w[0] >= w[1]), "not longest first");
    // The critical run of the reproduction (n = 2, gamma = 0.001, dt = 0.01,
    // t = 20000) comes first, the second-longest right after it.
    assert_eq!(
        (specs[0].n, specs[0].gamma, specs[0].dt),
        (2.0, 0.001, 0.01)
    );
    assert!(est[1] > 0.4 * est[0]);
    // One worker per thread takes them strictly in this order: with one
    // thread the processing order is the list's.
    let seen = Mutex::new(Vec::new());
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let out = one
        .install(|| {
            pipeline::run_in_order(&est, |e| {
                seen.lock().unwrap().push(*e);
                Ok::<f64, ()>(2.0 * e)
            })
        })
        .unwrap();
    assert_eq!(*seen.lock().unwrap(), est);
    assert_eq!(out, est.iter().map(|e| 2.0 * e).collect::<Vec<_>>());
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn the_in_order_pool_returns_in_order_and_stops_after_an_error() {
    let items: Vec<usize> = (0..200).collect();
    let two = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let out = two
        .install(|| pipeline::run_in_order(&items, |&i| Ok::<usize, String>(i * i)))
        .unwrap();
    assert_eq!(out, items.iter().map(|i| i * i).collect::<Vec<_>>());
    // One worker: item 10 fails, so exactly items 0..=10 start.
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let started = AtomicUsize::new(0);
    let err = one.install(|| {
        pipeline::run_in_order(&items, |&i| {
            started.fetch_add(1, Ordering::SeqCst);
            if i == 10 {
                Err(format!("item {i}"))
            } else {
                Ok(i)
            }
        })
    });
    assert_eq!(err, Err("item 10".to_string()));
    assert_eq!(started.load(Ordering::SeqCst), 11);
    // Two workers, made to overlap: item 10 does not return until item 11,
    // on the other worker, has failed too (item 11 is handed out only after
    // item 10, so the worker holding 10 cannot be the one to take it). The
    // error returned is the first failing item's, although item 11 failed
    // first, and each worker stops after its own failure, so exactly items
    // 0..=11 start, however the threads are scheduled.
    let (eleven_failed, wait_for_eleven) = std::sync::mpsc::channel();
    let wait_for_eleven = Mutex::new(wait_for_eleven);
    let started = AtomicUsize::new(0);
    let err = two.install(|| {
        pipeline::run_in_order(&items, |&i| {
            started.fetch_add(1, Ordering::SeqCst);
            match i {
                10 => {
                    // A safeguard against a pool that runs items one at a
                    // time, which would otherwise hang here; not a timing.
                    wait_for_eleven
                        .lock()
                        .unwrap()
                        .recv_timeout(std::time::Duration::from_secs(120))
                        .expect("items 10 and 11 never ran at the same time");
                    Err(format!("item {i}"))
                }
                11 => {
                    eleven_failed.send(()).unwrap();
                    Err(format!("item {i}"))
                }
                _ => Ok(i),
            }
        })
    });
    assert_eq!(err, Err("item 10".to_string()));
    assert_eq!(started.load(Ordering::SeqCst), 12);
}

#[test]
fn the_schedule_is_measured_against_its_bound() {
    let rec = |wall: f64| RunRecord {
        n: 2.0,
        gamma: 0.0,
        dt: 0.01,
        t_end: 1.0,
        granules: 10,
        particle_steps: 1,
        cached: false,
        wall_seconds: wall,
        sim_seconds: wall,
        estimated_particle_steps: 1.0,
        start_seconds: 0.0,
    };
    let summary = RunSummary {
        runs: vec![rec(3.0), rec(10.0), rec(4.0), rec(5.0)],
        runs_wall_seconds: 12.5,
        particle_steps_simulated: 4,
        stage_walls: vec![],
        total_wall_seconds: 13.0,
        threads: 2,
    };
    let s = summary.schedule().unwrap();
    assert_eq!((s.critical, s.critical_run, s.total), (10.0, 1, 22.0));
    assert_eq!(s.bound, 11.0);
    assert_eq!(s.makespan, 12.5);
}
