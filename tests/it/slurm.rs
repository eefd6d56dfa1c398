//! The cluster path on a real Slurm: a one-node cluster of the test's own
//! (its own munged on its own socket and key, its own slurm.conf through
//! SLURM_CONF with free ports, state, spool and log folders, no cgroups, no
//! systemd), Debian's slurm-wlm installed if missing. The quick plan runs as
//! an array; every run must arrive, `figures --quick` must then simulate
//! nothing and write the local quick run's ledger, and a rerun after two runs
//! are lost must submit exactly those two. The daemons it started are stopped
//! by their process ids. Where Slurm cannot be installed (no apt, not root)
//! the test says so on stderr and passes, unless GRANCHAIN_REQUIRE_SLURM=1.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use granchain::cluster::{self, PlanPaths};
use granchain::store::{Cache, Lookup};
use granchain::system::{apt_get, is_root};

use super::cluster::{granchain, ledger_bits, script_tasks, simulated_runs};
use super::figures::temp_root;

const PROGRAMS: [&str; 6] = ["slurmctld", "slurmd", "sbatch", "squeue", "sinfo", "munged"];

/// Skip loudly: straight to the process's stderr, past the test harness's
/// capture, so that `make test` shows it.
fn skip(reason: &str) {
    if std::env::var("GRANCHAIN_REQUIRE_SLURM").as_deref() == Ok("1") {
        panic!("the Slurm test cannot run and GRANCHAIN_REQUIRE_SLURM=1: {reason}");
    }
    let banner = "#".repeat(72);
    let _ = writeln!(
        std::io::stderr(),
        "\n{banner}\n# SKIPPED: the real Slurm test did not run: {reason}\n{banner}\n"
    );
}

fn find(program: &str) -> Option<PathBuf> {
    let path = std::env::var_os("PATH").unwrap_or_default();
    let extra = ["/usr/sbin", "/sbin", "/usr/bin"].map(PathBuf::from);
    std::env::split_paths(&path)
        .chain(extra)
        .map(|d| d.join(program))
        .find(|p| p.is_file())
}

/// Debian's slurm-wlm (slurmctld, slurmd, the client commands, munge), through
/// apt-get if any program is missing. Err: why it cannot be had.
fn ensure_slurm() -> Result<(), String> {
    if !is_root() {
        return Err("a one-node cluster needs root (slurmd launches the jobs)".into());
    }
    if PROGRAMS.iter().all(|p| find(p).is_some()) {
        return Ok(());
    }
    if find("apt-get").is_none() {
        return Err("slurm-wlm is not installed and there is no apt-get".into());
    }
    let _ = writeln!(
        std::io::stderr(),
        "slurm test: installing Debian's slurm-wlm (apt-get)"
    );
    for args in [
        &["update", "-qq"][..],
        &["install", "-y", "-qq", "slurm-wlm"],
    ] {
        apt_get(args)?;
    }
    match PROGRAMS.iter().find(|p| find(p).is_none()) {
        Some(p) => Err(format!("slurm-wlm installed but {p} is not there")),
        None => Ok(()),
    }
}

/// Two different ports no one listens on now: the OS picks them while both
/// are held, so they cannot be the same one.
fn free_ports() -> (u16, u16) {
    let bind = || std::net::TcpListener::bind("0.0.0.0:0").unwrap();
    let (a, b) = (bind(), bind());
    let port = |l: &std::net::TcpListener| l.local_addr().unwrap().port();
    (port(&a), port(&b))
}

fn short_hostname() -> String {
    let h = std::fs::read_to_string("/proc/sys/kernel/hostname").unwrap();
    h.trim().split('.').next().unwrap().to_string()
}

/// RealMemory a little below the machine's, in MiB.
fn real_memory_mib() -> u64 {
    let info = std::fs::read_to_string("/proc/meminfo").unwrap();
    let kib: u64 = info
        .lines()
        .find_map(|l| l.strip_prefix("MemTotal:"))
        .and_then(|v| v.split_whitespace().next()?.parse().ok())
        .unwrap();
    (kib / 1024).saturating_sub(512).max(1024)
}

/// A Slurm program run against the cluster of `conf` (SLURM_CONF).
fn slurm_command(conf: &Path, program: &str) -> Command {
    let mut c = Command::new(find(program).unwrap());
    c.env("SLURM_CONF", conf);
    c
}

/// The node's hardware as `slurmd -C` detects it (CPUs, boards, sockets,
/// cores, threads), so that the node is not drained for a mismatch on a
/// machine with hyper-threads; RealMemory a little below the machine's.
fn node_hardware() -> String {
    let detected = Command::new(find("slurmd").unwrap())
        .arg("-C")
        .output()
        .map(|o| String::from_utf8_lossy(&o.stdout).into_owned())
        .unwrap_or_default();
    let first = detected.lines().next().unwrap_or("");
    let fields: Vec<&str> = first
        .split_whitespace()
        .filter(|f| !f.starts_with("NodeName=") && !f.starts_with("RealMemory="))
        .collect();
    let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
    let hw = if fields.iter().any(|f| f.starts_with("CPUs=")) {
        fields.join(" ")
    } else {
        format!("CPUs={cpus}")
    };
    format!("{hw} RealMemory={}", real_memory_mib())
}

/// The one-node cluster: its folder, config, and the daemons it started.
struct TestCluster {
    dir: PathBuf,
    conf: PathBuf,
    daemons: Vec<(&'static str, Child)>,
}

impl TestCluster {
    fn start(dir: &Path) -> TestCluster {
        let d = |p: &str| {
            let p = dir.join(p);
            std::fs::create_dir_all(&p).unwrap();
            p
        };
        let (key, sock, state, spool, log) =
            (d("key"), d("sock"), d("state"), d("spool"), d("log"));
        use std::os::unix::fs::PermissionsExt;
        let mode = |p: &Path, m: u32| {
            std::fs::set_permissions(p, std::fs::Permissions::from_mode(m)).unwrap()
        };
        // munged wants its key private and its socket folder open to all.
        mode(&key, 0o700);
        mode(&sock, 0o755);
        let mut bytes = vec![0u8; 1024];
        use std::io::Read;
        std::fs::File::open("/dev/urandom")
            .unwrap()
            .read_exact(&mut bytes)
            .unwrap();
        std::fs::write(key.join("munge.key"), &bytes).unwrap();
        mode(&key.join("munge.key"), 0o600);
        let socket = sock.join("munge.socket");
        let host = short_hostname();
        let conf = dir.join("slurm.conf");
        let (ctld, slurmd) = free_ports();
        let text = format!(
            "ClusterName=granchaintest\n\
             SlurmctldHost={host}(127.0.0.1)\n\
             SlurmctldPort={ctld}\n\
             SlurmdPort={slurmd}\n\
             SlurmUser=root\n\
             SlurmdUser=root\n\
             AuthType=auth/munge\n\
             CredType=cred/munge\n\
             AuthInfo=socket={socket}\n\
             StateSaveLocation={state}\n\
             SlurmdSpoolDir={spool}\n\
             SlurmctldPidFile={state}/slurmctld.pid\n\
             SlurmdPidFile={spool}/slurmd.pid\n\
             SlurmctldLogFile={log}/slurmctld.log\n\
             SlurmdLogFile={log}/slurmd.log\n\
             ProctrackType=proctrack/linuxproc\n\
             TaskPlugin=task/none\n\
             JobAcctGatherType=jobacct_gather/none\n\
             AccountingStorageType=accounting_storage/none\n\
             MpiDefault=none\n\
             SwitchType=switch/none\n\
             SelectType=select/cons_tres\n\
             SelectTypeParameters=CR_Core\n\
             SchedulerType=sched/backfill\n\
             ReturnToService=2\n\
             NodeName=granchainnode NodeAddr=127.0.0.1 {hardware} State=UNKNOWN\n\
             PartitionName=test Nodes=granchainnode Default=YES MaxTime=INFINITE State=UP\n",
            socket = socket.display(),
            state = state.display(),
            spool = spool.display(),
            log = log.display(),
            hardware = node_hardware(),
        );
        std::fs::write(&conf, text).unwrap();
        let mut c = TestCluster {
            dir: dir.to_path_buf(),
            conf,
            daemons: Vec::new(),
        };
        c.spawn(
            "munged",
            &[
                "-F".into(),
                format!("--socket={}", socket.display()),
                format!("--key-file={}", key.join("munge.key").display()),
                format!("--pid-file={}", sock.join("munged.pid").display()),
                format!("--log-file={}", log.join("munged.log").display()),
                format!("--seed-file={}", key.join("munged.seed").display()),
            ],
        );
        c.wait_for("munged's socket", || socket.exists());
        c.spawn("slurmctld", &["-D".into(), "-c".into()]);
        c.spawn(
            "slurmd",
            &["-D".into(), "-N".into(), "granchainnode".into()],
        );
        let conf = c.conf.clone();
        c.wait_for("the node to be idle", || {
            slurm_command(&conf, "sinfo")
                .args(["-h", "-o", "%T"])
                .output()
                .map(|o| String::from_utf8_lossy(&o.stdout).trim() == "idle")
                .unwrap_or(false)
        });
        c
    }

    fn spawn(&mut self, name: &'static str, args: &[String]) {
        let out = std::fs::File::create(self.dir.join(format!("log/{name}.out"))).unwrap();
        let child = slurm_command(&self.conf, name)
            .args(args)
            .stdin(Stdio::null())
            .stdout(out.try_clone().unwrap())
            .stderr(out)
            .spawn()
            .unwrap_or_else(|e| panic!("cannot start {name}: {e}"));
        self.daemons.push((name, child));
    }

    /// Wait up to 30 s for `ready`; fail with the daemons' logs if it never is
    /// or a daemon exits.
    fn wait_for(&mut self, what: &str, ready: impl Fn() -> bool) {
        let start = Instant::now();
        while !ready() {
            let exited = self
                .daemons
                .iter_mut()
                .find_map(|(name, child)| Some((*name, child.try_wait().ok()??)));
            if let Some((name, status)) = exited {
                panic!(
                    "{name} exited ({status}) while waiting for {what}:\n{}",
                    self.logs()
                );
            }
            if start.elapsed() > Duration::from_secs(120) {
                panic!("timed out waiting for {what}:\n{}", self.logs());
            }
            std::thread::sleep(Duration::from_millis(200));
        }
    }

    /// The tails of every log in the cluster's log folder.
    fn logs(&self) -> String {
        let mut out = String::new();
        for e in std::fs::read_dir(self.dir.join("log")).unwrap().flatten() {
            let text = std::fs::read_to_string(e.path()).unwrap_or_default();
            let tail: Vec<&str> = text.lines().rev().take(15).collect();
            out.push_str(&format!("--- {}\n", e.path().display()));
            for l in tail.iter().rev() {
                out.push_str(l);
                out.push('\n');
            }
        }
        out
    }
}

impl Drop for TestCluster {
    /// Stop the daemons this test started, newest first, by process id:
    /// SIGTERM, then SIGKILL after 15 s.
    fn drop(&mut self) {
        while let Some((name, mut child)) = self.daemons.pop() {
            let pid = child.id().to_string();
            let _ = Command::new("kill").args(["-TERM", &pid]).status();
            let start = Instant::now();
            loop {
                match child.try_wait() {
                    Ok(Some(_)) => break,
                    Ok(None) if start.elapsed() < Duration::from_secs(15) => {
                        std::thread::sleep(Duration::from_millis(100))
                    }
                    _ => {
                        let _ = writeln!(
                            std::io::stderr(),
                            "slurm test: {name} ({pid}) ignored SIGTERM; killing it"
                        );
                        let _ = child.kill();
                        let _ = child.wait();
                        break;
                    }
                }
            }
        }
    }
}

/// Run `granchain slurm` on this cluster; at most `limit`, else it is killed
/// (by its pid) and the test fails with the cluster's logs.
fn slurm_submit(cluster: &TestCluster, plan: &Path, limit: Duration) -> String {
    let mut child = granchain()
        .env("SLURM_CONF", &cluster.conf)
        .args(["slurm", "--plan"])
        .arg(plan)
        .args([
            "--chunk-seconds",
            "0.3",
            "--max-parallel",
            "2",
            "--submit",
            "--wait",
        ])
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("granchain slurm took over {limit:?}:\n{}", cluster.logs());
        }
        std::thread::sleep(Duration::from_millis(200));
    }
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(
        out.status.success(),
        "granchain slurm failed:\n{err}\n{}",
        cluster.logs()
    );
    err
}

fn figures_quick(out: &Path, cache: &Path) {
    let o = granchain()
        .args(["figures", "--quick", "--out"])
        .arg(out)
        .arg("--cache")
        .arg(cache)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn the_quick_plan_as_a_slurm_array_gives_the_local_ledger() {
    if let Err(reason) = ensure_slurm() {
        skip(&reason);
        return;
    }
    let t0 = Instant::now();
    let root = temp_root("slurm");
    let cluster = TestCluster::start(&root.join("cluster"));
    let started = t0.elapsed();
    let plan_path = root.join("quick.jsonl");
    let o = granchain()
        .args(["plan", "--quick", "--out"])
        .arg(&plan_path)
        .arg("--cache")
        .arg(root.join("cache"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let plan = cluster::read_plan(&plan_path).unwrap();
    let n = plan.entries.len();
    let err = slurm_submit(&cluster, &plan_path, Duration::from_secs(240));
    assert!(err.contains(&format!("all {n} entries of")), "{err}");
    let array = t0.elapsed();

    // Every run arrived, complete, and each task left its log.
    let cache = Cache::new(&plan.header.cache);
    for e in &plan.entries {
        assert!(
            matches!(cache.lookup(&e.spec), Lookup::Hit(_)),
            "entry {} did not arrive",
            e.index
        );
    }
    let paths = PlanPaths::of(&plan_path);
    let sub: cluster::slurm::Submission = granchain::store::read_json(&paths.submitted).unwrap();
    assert!(sub.tasks.len() > 1, "one task: the array was not exercised");
    for t in 0..sub.tasks.len() {
        assert!(
            paths.log_of(&sub.job_id, t).is_file(),
            "task {t} left no log"
        );
    }

    // figures on the "login node" simulates nothing and writes the local ledger.
    figures_quick(&root.join("after"), &cache.dir);
    assert_eq!(simulated_runs(&root.join("after")), 0);
    figures_quick(&root.join("local"), &root.join("local-cache"));
    assert_eq!(simulated_runs(&root.join("local")), n);
    assert_eq!(
        ledger_bits(&root.join("after")),
        ledger_bits(&root.join("local"))
    );

    // Two runs lost: the rerun's array holds exactly those two.
    let lost = [1, n / 2];
    for i in lost {
        std::fs::remove_file(cache.path(&plan.entries[i].spec)).unwrap();
    }
    slurm_submit(&cluster, &plan_path, Duration::from_secs(120));
    let script = std::fs::read_to_string(&paths.sbatch).unwrap();
    let mut rerun = script_tasks(&script).concat();
    rerun.sort();
    assert_eq!(rerun, lost.to_vec());
    for i in lost {
        assert!(matches!(
            cache.lookup(&plan.entries[i].spec),
            Lookup::Hit(_)
        ));
    }
    let _ = writeln!(
        std::io::stderr(),
        "slurm test: cluster up in {:.1} s, quick array of {n} runs done at {:.1} s, all done at {:.1} s",
        started.as_secs_f64(),
        array.as_secs_f64(),
        t0.elapsed().as_secs_f64()
    );
    drop(cluster);
    let _ = std::fs::remove_dir_all(&root);
}
