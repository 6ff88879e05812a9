//! Python virtual environments for the peers the harness runs (the MuJoCo plant) and the tests
//! (the Python package, MuJoCo, Pinocchio, Ruckig): made with `python3 -m venv` and filled by
//! pip from PyPI on first use, then reused. A marker file names the packages installed, so a
//! venv made for another list is made again; a lock file keeps two processes from making the
//! same one at once.
use std::os::fd::AsRawFd as _;
use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{bail, Context as _};

/// The project's `target/` directory (the tests' and the harness's venvs live there).
pub fn target_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../target")
}

/// The venv `target/<name>` with exactly `packages` (pip requirement strings), made on first
/// use (said on the console: the first pip install takes tens of seconds); its `python`.
pub fn ensure(name: &str, packages: &[&str]) -> anyhow::Result<PathBuf> {
    let dir = target_dir().join(name);
    std::fs::create_dir_all(target_dir()).with_context(|| format!("creating {}", target_dir().display()))?;
    let lock_path = dir.with_extension("lock");
    let lock = std::fs::File::create(&lock_path).with_context(|| format!("creating {}", lock_path.display()))?;
    // SAFETY: flock(2) on a file descriptor we own; released when `lock` is dropped.
    if unsafe { libc::flock(lock.as_raw_fd(), libc::LOCK_EX) } != 0 {
        bail!("locking {}: {}", lock_path.display(), std::io::Error::last_os_error());
    }
    let python = dir.join("bin/python");
    let ready = dir.join("ready");
    if std::fs::read_to_string(&ready).ok().as_deref() == Some(packages.join(" ").as_str()) {
        return Ok(python);
    }
    eprintln!("rg-harness: making the Python environment {} ({}), once …", dir.display(), packages.join(", "));
    let _ = std::fs::remove_dir_all(&dir);
    let ok = Command::new("python3").args(["-m", "venv"]).arg(&dir).status().context("running python3 -m venv")?;
    if !ok.success() {
        bail!("python3 -m venv {} failed ({ok})", dir.display());
    }
    let ok = Command::new(&python)
        .args(["-m", "pip", "install", "--quiet", "--disable-pip-version-check"])
        .args(packages)
        .status()
        .context("running pip install")?;
    if !ok.success() {
        bail!("pip install {} into {} failed ({ok})", packages.join(" "), dir.display());
    }
    std::fs::write(&ready, packages.join(" ")).with_context(|| format!("writing {}", ready.display()))?;
    Ok(python)
}
