//! `rg-harness run`: the three processes for real.
//!
//! The harness opens the services and its subscribers *first* (so it sees every reference from
//! `seq 1`), spawns `rg-controller` and `rg-plant` (the binaries next to its own executable, or
//! in `$RG_BIN_DIR`), waits until both are connected, then streams the scenario's path as
//! setpoints: one path sample per setpoint at `harness.setpoint_rate_hz`, forth and back
//! (a continuous target, no jump at the end of a leg), for `duration_s` or `passes` legs. With
//! `lock_step` it sends a setpoint only after the reference answering the previous one
//! arrived (use it with the controller's `triggered` mode: one step per sample, exactly the
//! offline scheme). Between setpoints it blocks on the controller's `reference_ready` event and
//! drains references, joint states and telemetry, stamping each reference on receipt. At the
//! end it sends SIGTERM to both children, collects the controller's final (`SHUTDOWN`)
//! reference, checks both exit codes and writes the report.
//!
//! The children get `PR_SET_PDEATHSIG = SIGTERM`: if the harness itself dies (even by
//! SIGKILL) they stop cleanly instead of running on. With `--attach` the harness spawns nothing
//! and streams to a controller and plant already running on the instance (or a servo driver);
//! with `--inject` it replaces setpoints by bad ones on a schedule ([`inject`]).
use std::path::{Path, PathBuf};
use std::process::{Child, Command};
use std::time::{Duration, Instant};

use anyhow::{bail, Context as _};
use iceoryx2::service::port_factory::PortFactory as _;
use rg_config::{Mode, SystemConfig};
use rg_ipc::ports::{self, Services};
use rg_ipc::{ControllerTelemetry, JointReference, JointState, Setpoint};
use rg_rt::clock::monotonic_ns;

pub mod inject;
mod report;
pub use report::{histograms, samples, table, Histograms, LiveReport};

/// What `rg-harness run` was asked to do.
#[derive(Debug, Clone)]
pub struct LiveOptions {
    /// System configuration file.
    pub config: PathBuf,
    /// Output directory.
    pub out: PathBuf,
    /// Override `harness.duration_s`.
    pub duration_s: Option<f64>,
    /// Override `instance` (for parallel runs).
    pub instance: Option<String>,
    /// Where `rg-controller` and `rg-plant` are (default: next to this executable).
    pub bin_dir: Option<PathBuf>,
    /// Spawn nothing: stream to the controller and plant already running on the instance.
    pub attach: bool,
    /// Fault-injection schedule ([`inject`]).
    pub inject: Option<String>,
}

/// Everything received during a run.
#[derive(Debug, Default)]
pub struct Recording {
    /// References with their receive time, in arrival order.
    pub references: Vec<(JointReference, u64)>,
    /// Joint states.
    pub states: Vec<JointState>,
    /// Telemetry.
    pub telemetry: Vec<ControllerTelemetry>,
    /// Setpoints sent.
    pub setpoints_sent: u64,
    /// When the first of them was sent (CLOCK_MONOTONIC ns; 0: none): references answering an
    /// earlier setpoint (another harness's, before an attach) are not this run's.
    pub first_setpoint_ns: u64,
    /// Setpoint periods the harness itself skipped (it was late by more than a period).
    pub setpoint_periods_skipped: u64,
}

/// The path sample of setpoint `n` (n ≥ 1): forth and back along the scenario's samples.
pub fn sample_index(n: u64, samples: usize) -> usize {
    let leg = (samples.max(2) - 1) as u64;
    let i = n % (2 * leg);
    (if i <= leg { i } else { 2 * leg - i }) as usize
}

fn bin_dir(opts: &LiveOptions) -> anyhow::Result<PathBuf> {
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
    match profile {
        "release" => {
            cmd.arg("--release");
        }
        "debug" => {}
        _ => return Ok(()),
    }
    let status =
        cmd.current_dir(manifest_dir).status().context("running cargo build for rg-controller and rg-plant")?;
    if !status.success() {
        bail!("cargo build -p rg-controller -p rg-plant failed ({status})");
    }
    Ok(())
}

/// A child that is killed if the harness leaves early.
struct Guard {
    name: &'static str,
    child: Option<Child>,
}

impl Guard {
    fn spawn(name: &'static str, dir: &Path, config: &Path, instance: &str) -> anyhow::Result<Self> {
        use std::os::unix::process::CommandExt as _;
        let exe = dir.join(name);
        let mut cmd = Command::new(&exe);
        cmd.arg("--config").arg(config).arg("--instance").arg(instance);
        // SAFETY: prctl(2) is async-signal-safe; nothing else runs between fork and exec.
        unsafe {
            cmd.pre_exec(|| {
                if libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGTERM as libc::c_ulong, 0, 0, 0) != 0 {
                    return Err(std::io::Error::last_os_error());
                }
                Ok(())
            });
        }
        let child = cmd.spawn().with_context(|| {
            format!("starting {} (build it with `cargo build --release --workspace`)", exe.display())
        })?;
        Ok(Self { name, child: Some(child) })
    }

    fn exited(&mut self) -> Option<std::process::ExitStatus> {
        self.child.as_mut().and_then(|c| c.try_wait().ok().flatten())
    }

    fn terminate(&self) {
        if let Some(c) = &self.child {
            // SAFETY: plain kill(2) on our own child's pid.
            unsafe { libc::kill(c.id() as libc::pid_t, libc::SIGTERM) };
        }
    }

    /// Wait up to `timeout` for the exit code; SIGKILL after that.
    fn wait(mut self, timeout: Duration) -> anyhow::Result<i32> {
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

struct Ports {
    services: Services,
    setpoint_pub: iceoryx2::port::publisher::Publisher<ports::Ipc, Setpoint, ()>,
    setpoint_ready: iceoryx2::port::notifier::Notifier<ports::Ipc>,
    reference_sub: iceoryx2::port::subscriber::Subscriber<ports::Ipc, JointReference, ()>,
    state_sub: iceoryx2::port::subscriber::Subscriber<ports::Ipc, JointState, ()>,
    telemetry_sub: iceoryx2::port::subscriber::Subscriber<ports::Ipc, ControllerTelemetry, ()>,
    reference_ready: iceoryx2::port::listener::Listener<ports::Ipc>,
}

impl Ports {
    /// Wait up to `timeout` for a reference event, then take everything that arrived.
    fn drain(&self, rec: &mut Recording, timeout: Duration) {
        if !timeout.is_zero() {
            let _ = self.reference_ready.timed_wait_all(|_| {}, timeout);
        } else {
            let _ = self.reference_ready.try_wait_all(|_| {});
        }
        while let Ok(Some(s)) = self.reference_sub.receive() {
            rec.references.push((*s, monotonic_ns()));
        }
        while let Ok(Some(s)) = self.state_sub.receive() {
            rec.states.push(*s);
        }
        while let Ok(Some(s)) = self.telemetry_sub.receive() {
            rec.telemetry.push(*s);
        }
    }

    fn send_setpoint(&self, rec: &mut Recording, seq: u64, target: &[f64]) -> anyhow::Result<()> {
        self.send_raw(rec, Setpoint::new(seq, monotonic_ns(), target))
    }

    fn send_raw(&self, rec: &mut Recording, sp: Setpoint) -> anyhow::Result<()> {
        if rec.first_setpoint_ns == 0 {
            rec.first_setpoint_ns = sp.stamp_ns;
        }
        rec.setpoints_sent += 1;
        ports::send(&self.setpoint_pub, sp).context("publishing a setpoint")?;
        let _ = self.setpoint_ready.notify();
        Ok(())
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

/// Run the configured scenario live and write the report into `opts.out`.
pub fn run(opts: &LiveOptions) -> anyhow::Result<LiveReport> {
    run_recorded(opts).map(|r| r.report)
}

/// A finished live run with everything it received.
#[derive(Debug)]
pub struct Finished {
    /// The report (also written to `opts.out`).
    pub report: LiveReport,
    /// Every message received.
    pub recording: Recording,
    /// The configuration as run.
    pub config: SystemConfig,
    /// What the controller process was granted (`None` with `--attach`).
    pub granted: Option<Granted>,
}

/// [`run`], keeping the recording.
pub fn run_recorded(opts: &LiveOptions) -> anyhow::Result<Finished> {
    let (mut cfg, names) = SystemConfig::load_for(&opts.config, opts.instance.as_deref())?;
    if let Some(d) = opts.duration_s {
        if !(d.is_finite() && d > 0.0) {
            bail!("--duration must be > 0 s, got {d}");
        }
        cfg.harness.duration_s = d;
    }
    let schedule = match &opts.inject {
        Some(spec) => inject::Schedule::parse(spec)?,
        None => inject::Schedule::default(),
    };
    if !schedule.is_empty() && cfg.harness.lock_step {
        bail!("--inject needs a streaming run (harness.lock_step = false)");
    }
    let dir = if opts.attach { PathBuf::new() } else { bin_dir(opts)? };
    ports::quiet_logs();
    let _ = rg_rt::sched::set_timer_slack_ns(1);

    let node = ports::open_node(&format!("rg-harness.{}", names.instance())).context("creating the node")?;
    let services = Services::open(&node, &names).context("opening the services")?;
    let p = Ports {
        setpoint_pub: ports::publisher(&services.setpoint)?,
        setpoint_ready: ports::notifier(&services.setpoint_ready)?,
        reference_sub: ports::subscriber(&services.reference, Services::RECORD_BUFFER)?,
        state_sub: ports::subscriber(&services.state, Services::RECORD_BUFFER)?,
        telemetry_sub: ports::subscriber(&services.telemetry, Services::RECORD_BUFFER)?,
        reference_ready: ports::listener(&services.reference_ready)?,
        services,
    };

    let config_path = std::fs::canonicalize(&cfg.path).unwrap_or_else(|_| cfg.path.clone());
    let mut children = Vec::new();
    if !opts.attach {
        children.push(Guard::spawn("rg-controller", &dir, &config_path, names.instance())?);
        children.push(Guard::spawn("rg-plant", &dir, &config_path, names.instance())?);
    }

    // Ready: the controller subscribed to setpoints and publishes references; the plant publishes states.
    let ready_by = Instant::now() + Duration::from_secs(20);
    let mut rec = Recording::default();
    loop {
        let sp = p.services.setpoint.dynamic_config();
        let rf = p.services.reference.dynamic_config();
        let st = p.services.state.dynamic_config();
        if sp.number_of_subscribers() >= 1 && rf.number_of_publishers() >= 1 && st.number_of_publishers() >= 1 {
            break;
        }
        for g in children.iter_mut() {
            if let Some(status) = g.exited() {
                bail!("{} exited during start-up with {status}", g.name);
            }
        }
        if Instant::now() > ready_by {
            bail!("rg-controller and rg-plant did not connect within 20 s");
        }
        p.drain(&mut rec, Duration::from_millis(2));
    }
    eprintln!(
        "rg-harness: instance {} ready{}; streaming {}",
        names.instance(),
        if opts.attach { " (attached)" } else { "" },
        cfg.scenario.name
    );

    let started = Instant::now();
    let mut refs: Vec<&mut Guard> = children.iter_mut().collect();
    stream(&cfg, &p, &mut rec, &mut refs, &schedule)?;
    let streamed_s = started.elapsed().as_secs_f64();
    // Read at the end of streaming: the controller asks for these after creating its ports.
    let granted = children.first().and_then(|g| g.child.as_ref()).map(|c| Granted::of(c.id()));

    // Let the last references arrive, then stop the children.
    let settle = Instant::now() + Duration::from_millis(50);
    while Instant::now() < settle {
        p.drain(&mut rec, Duration::from_millis(5));
    }
    let (mut controller_exit, mut plant_exit) = (None, None);
    if !opts.attach {
        for g in &children {
            g.terminate();
        }
        let deadline = Instant::now() + Duration::from_secs(5);
        while Instant::now() < deadline
            && rec.references.last().is_none_or(|(r, _)| r.status & rg_ipc::messages::status::SHUTDOWN == 0)
        {
            p.drain(&mut rec, Duration::from_millis(5));
        }
        let mut it = children.into_iter();
        if let (Some(c), Some(pl)) = (it.next(), it.next()) {
            controller_exit = Some(c.wait(Duration::from_secs(5))?);
            plant_exit = Some(pl.wait(Duration::from_secs(5))?);
        }
    }
    p.drain(&mut rec, Duration::ZERO);

    let report = report::build(&cfg, &rec, streamed_s, controller_exit, plant_exit);
    report::write(&report, &cfg, &rec, &opts.out)?;
    Ok(Finished { report, recording: rec, config: cfg, granted })
}

fn stream(
    cfg: &SystemConfig,
    p: &Ports,
    rec: &mut Recording,
    children: &mut [&mut Guard],
    schedule: &inject::Schedule,
) -> anyhow::Result<()> {
    let sc = &cfg.scenario;
    let model = sc.evaluator()?;
    let reach = model.reach();
    // The offline runner's path samples, bit for bit.
    let target = |n: u64| -> Vec<f64> { model.target(sample_index(n, sc.samples)) };
    let h = &cfg.harness;
    let total = match h.passes {
        Some(passes) => u64::from(passes) * (sc.samples.max(2) - 1) as u64,
        None => (h.duration_s * h.setpoint_rate_hz).round().max(1.0) as u64,
    };
    let expected = total as usize + 16;
    rec.references.reserve(expected * (cfg.controller.rate_hz / h.setpoint_rate_hz).ceil().max(1.0) as usize);
    let check_children = |children: &mut [&mut Guard]| -> anyhow::Result<()> {
        for g in children.iter_mut() {
            if let Some(status) = g.exited() {
                bail!("{} exited during the run with {status}", g.name);
            }
        }
        Ok(())
    };
    let progress_every = (h.setpoint_rate_hz * 5.0).max(1.0) as u64;
    if h.lock_step {
        if cfg.controller.mode != Mode::Triggered {
            eprintln!("rg-harness: note: lock_step with a clocked controller; use mode = \"triggered\" for one step per sample");
        }
        for n in 1..=total {
            p.send_setpoint(rec, n, &target(n))?;
            let by = Instant::now() + Duration::from_secs(5);
            while rec.references.last().is_none_or(|(r, _)| r.setpoint_seq < n) {
                if Instant::now() > by {
                    check_children(children)?;
                    bail!("no reference answered setpoint {n} within 5 s");
                }
                p.drain(rec, Duration::from_millis(1));
            }
            if n % progress_every == 0 {
                eprintln!("rg-harness: {n}/{total} setpoints");
            }
        }
        return Ok(());
    }
    let period_ns = (1e9 / h.setpoint_rate_hz) as u64;
    let t0 = monotonic_ns();
    let mut deadline = t0 + period_ns;
    let mut n = 0;
    while n < total {
        let now = monotonic_ns();
        if now >= deadline {
            n += 1;
            let regular = Setpoint::new(n, monotonic_ns(), &target(n));
            match schedule.apply((now - t0) as f64 * 1e-9, regular, &reach) {
                inject::Action::Send(sp) => p.send_raw(rec, sp)?,
                inject::Action::Skip => {}
            }
            let (next, skipped) = rg_rt::clock::advance(deadline, monotonic_ns(), period_ns);
            // One setpoint per deadline: if the harness fell behind by whole periods it skips
            // them (counted) rather than sending a burst.
            deadline = next;
            rec.setpoint_periods_skipped += skipped.saturating_sub(1);
            if n % progress_every == 0 {
                eprintln!("rg-harness: {:.0} s of {:.0} s", n as f64 / h.setpoint_rate_hz, h.duration_s);
                check_children(children)?;
            }
        } else {
            p.drain(rec, Duration::from_nanos(deadline - now));
        }
    }
    check_children(children)
}
