//! The host system, for the parts of the product that install what they need
//! on a fresh machine (LAMMPS for the cross-check, Slurm for its test):
//! whether we are root, and Debian's apt-get.

use std::process::Command;
use std::time::{Duration, Instant};

/// Whether this process runs as root (`id -u` is 0).
pub fn is_root() -> bool {
    Command::new("id")
        .arg("-u")
        .output()
        .map(|o| String::from_utf8_lossy(&o.stdout).trim() == "0")
        .unwrap_or(false)
}

/// How long [`apt_get`] waits for another apt-get's lock, in all.
const LOCK_WAIT: Duration = Duration::from_secs(300);

/// Runs `apt-get args` non-interactively, through sudo unless root. Another
/// apt-get holding the lock (a test installing its own package at the same
/// moment on a fresh machine) is waited for, up to [`LOCK_WAIT`]. Err: the
/// command and the last line apt-get printed.
pub fn apt_get(args: &[&str]) -> Result<(), String> {
    let start = Instant::now();
    loop {
        let mut cmd = if is_root() {
            Command::new("apt-get")
        } else {
            let mut c = Command::new("sudo");
            c.arg("apt-get");
            c
        };
        let out = cmd
            .args([
                "-o",
                &format!("DPkg::Lock::Timeout={}", LOCK_WAIT.as_secs()),
            ])
            .args(args)
            .env("DEBIAN_FRONTEND", "noninteractive")
            .output()
            .map_err(|e| format!("cannot run apt-get: {e}"))?;
        if out.status.success() {
            return Ok(());
        }
        let err = String::from_utf8_lossy(&out.stderr);
        let locked = err.contains("Could not get lock") || err.contains("Unable to lock");
        if !locked || start.elapsed() > LOCK_WAIT {
            let last = err
                .lines()
                .rev()
                .find(|l| !l.trim().is_empty())
                .unwrap_or("");
            return Err(format!(
                "apt-get {} exited with {}: {}",
                args.join(" "),
                out.status,
                last.trim()
            ));
        }
        std::thread::sleep(Duration::from_secs(2));
    }
}
