//! The processes a run starts: where their binaries are (built first under `cargo run`), a
//! guard that stops a child the harness leaves behind, and what the operating system granted
//! the controller.
use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::{Child, Command};
use std::time::{Duration, Instant};

use anyhow::{bail, Context as _};

use super::LiveOptions;

pub(crate) fn bin_dir(opts: &LiveOptions) -> anyhow::Result<PathBuf> {
    if let Some(d) = &opts.bin_dir {
        return Ok(d.clone());
    }
    if let Some(d) = std::env::var_os("RG_BIN_DIR") {
        return Ok(PathBuf::from(d));
    }
    let exe = std::env::current_exe().context("locating rg-harness")?;
    let dir = exe.parent().map(Path::to_path_buf).unwrap_or_default();
    build_siblings(&dir)?;
    Ok(dir)
}

/// Under `cargo run` (which builds only rg-harness), build rg-controller and rg-plant with the
/// same profile first, so README command one needs nothing else and never runs stale
/// binaries. A no-op when they are up to date; skipped outside cargo.
fn build_siblings(dir: &Path) -> anyhow::Result<()> {
    let (Some(cargo), Some(manifest_dir)) = (std::env::var_os("CARGO"), std::env::var_os("CARGO_MANIFEST_DIR")) else {
        return Ok(());
    };
    let profile = dir.file_name().and_then(|n| n.to_str()).unwrap_or_default();
    let mut cmd = Command::new(cargo);
    cmd.args(["build", "--quiet", "-p", "rg-controller", "-p", "rg-plant"]);
    // Cargo builds profile `p` into `target/p`, except `dev`, into `target/debug`.
    match profile {
        "" => return Ok(()),
        "debug" => {}
        _ => {
            cmd.args(["--profile", profile]);
        }
    }
    let status =
        cmd.current_dir(manifest_dir).status().context("running cargo build for rg-controller and rg-plant")?;
    if !status.success() {
        bail!("cargo build -p rg-controller -p rg-plant failed ({status})");
    }
    Ok(())
}

/// A child that is killed if the harness leaves early.
pub(crate) struct Guard {
    pub(crate) name: &'static str,
    pub(crate) child: Option<Child>,
}

impl Guard {
    /// Start one of the run's processes, `rg-controller` or `rg-plant`, from `dir` on
    /// `config` and `instance`.
    pub(crate) fn spawn(
        name: &'static str,
        dir: &Path,
        config: &Path,
        instance: &str,
        extra: &[&OsStr],
    ) -> anyhow::Result<Self> {
        let exe = dir.join(name);
        let mut cmd = Command::new(&exe);
        cmd.arg("--config").arg(config).arg("--instance").arg(instance).args(extra);
        Self::start(name, cmd)
            .with_context(|| format!("starting {} (build it with `cargo build --release --workspace`)", exe.display()))
    }

    /// Start `cmd` as the child `name`, to receive SIGTERM when the harness dies.
    pub(crate) fn start(name: &'static str, mut cmd: Command) -> anyhow::Result<Self> {
        use std::os::unix::process::CommandExt as _;
        // SAFETY: prctl(2) is async-signal-safe; nothing else runs between fork and exec.
        unsafe {
            cmd.pre_exec(|| {
                if libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGTERM as libc::c_ulong, 0, 0, 0) != 0 {
                    return Err(std::io::Error::last_os_error());
                }
                Ok(())
            });
        }
        Ok(Self { name, child: Some(cmd.spawn()?) })
    }

    pub(crate) fn exited(&mut self) -> Option<std::process::ExitStatus> {
        self.child.as_mut().and_then(|c| c.try_wait().ok().flatten())
    }

    pub(crate) fn terminate(&self) {
        if let Some(c) = &self.child {
            // SAFETY: plain kill(2) on our own child's pid.
            unsafe { libc::kill(c.id() as libc::pid_t, libc::SIGTERM) };
        }
    }

    /// Wait up to `timeout` for the exit code; SIGKILL after that.
    pub(crate) fn wait(mut self, timeout: Duration) -> anyhow::Result<i32> {
        let mut child = self.child.take().context("child already collected")?;
        let start = Instant::now();
        loop {
            if let Some(status) = child.try_wait()? {
                return Ok(status.code().unwrap_or(-1));
            }
            if start.elapsed() > timeout {
                let _ = child.kill();
                let _ = child.wait();
                bail!("{} did not exit within {:?} of SIGTERM; killed", self.name, timeout);
            }
            std::thread::sleep(Duration::from_millis(5));
        }
    }
}

impl Drop for Guard {
    fn drop(&mut self) {
        if let Some(c) = &mut self.child {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

/// What the operating system granted the controller process (read from outside, so it is what
/// the process really got, not what it asked for).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct Granted {
    /// Its scheduling policy is SCHED_FIFO.
    pub fifo: bool,
    /// Its CPU affinity is a single core.
    pub pinned: bool,
    /// It has locked memory (`VmLck > 0`).
    pub memory_locked: bool,
}

impl Granted {
    /// Read for process `pid`.
    pub fn of(pid: u32) -> Self {
        let pid = pid as libc::pid_t;
        // SAFETY: plain queries about another process; the cpu set is a local value.
        let fifo = unsafe { libc::sched_getscheduler(pid) } == libc::SCHED_FIFO;
        let pinned = unsafe {
            let mut set: libc::cpu_set_t = core::mem::zeroed();
            libc::sched_getaffinity(pid, core::mem::size_of::<libc::cpu_set_t>(), &mut set) == 0
                && libc::CPU_COUNT(&set) == 1
        };
        let memory_locked = std::fs::read_to_string(format!("/proc/{pid}/status"))
            .ok()
            .and_then(|s| {
                s.lines()
                    .find(|l| l.starts_with("VmLck:"))
                    .and_then(|l| l.split_whitespace().nth(1)?.parse::<u64>().ok())
            })
            .is_some_and(|kb| kb > 0);
        Self { fifo, pinned, memory_locked }
    }
}
