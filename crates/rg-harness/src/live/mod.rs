//! `rg-harness run`: the three processes for real.
//!
//! The harness opens the services and its subscribers *first* (so it sees every reference from
//! `seq 1`), spawns `rg-controller` and `rg-plant` (the binaries next to its own executable, or
//! in `$RG_BIN_DIR`), waits until both are connected, then streams the scenario's path as
//! setpoints, for `duration_s` or `passes` legs of the path, forth and back:
//! * streaming: a leg takes `(samples − 1) / harness.setpoint_rate_hz` seconds on a cosine time
//!   law (at rest at both ends of every leg, as a planner's trajectory is), sampled at the
//!   stream rate (`--setpoint-rate`, default `harness.setpoint_rate_hz`, at most the
//!   controller's rate) — so every rate streams the same motion. Setpoint `n` is stamped with
//!   its nominal time `t0 + n / rate` and sent then, plus a uniform random delay up to
//!   `--stream-jitter-us`; with `--feed-forward` it carries the path's velocity there
//!   (`FLAG_FEED_FORWARD`);
//! * with `lock_step`: one path sample per setpoint, sent only after the reference answering the
//!   previous one arrived (use it with the controller's `triggered` mode: one step per sample,
//!   exactly the offline scheme).
//!
//! Between setpoints it blocks on the controller's `reference_ready` event and
//! drains references, joint states and telemetry, stamping each reference on receipt. At the
//! end it sends SIGTERM to both children, collects the controller's final (`SHUTDOWN`)
//! reference, checks both exit codes and writes the report.
//!
//! The children get `PR_SET_PDEATHSIG = SIGTERM`: if the harness itself dies (even by
//! SIGKILL) they stop cleanly instead of running on. With `--attach` the harness spawns nothing
//! and streams to a controller and plant already running on the instance (or a servo driver);
//! with `--inject` it replaces setpoints by bad ones on a schedule ([`inject`]).
use std::ffi::OsStr;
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
pub use report::{first_answers, histograms, samples, table, Histograms, LiveReport};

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
    /// The controller runs on another host, reached through `rg-tunnel` (implies `attach`):
    /// ready when its first reference arrives (no joint state crosses); references lost on the
    /// way are reported, not a failure.
    pub remote: bool,
    /// Fault-injection schedule ([`inject`]).
    pub inject: Option<String>,
    /// How the setpoints are streamed.
    pub stream: StreamOptions,
}

/// Command-line choices of the setpoint stream.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StreamOptions {
    /// Setpoints per second (default `harness.setpoint_rate_hz`); the motion is the same.
    pub setpoint_rate_hz: Option<f64>,
    /// Send the path's velocity with `FLAG_FEED_FORWARD`.
    pub feed_forward: bool,
    /// Each setpoint is sent up to this much after its nominal time (uniform), µs.
    pub jitter_us: f64,
}

/// The streamed path's clock: streaming began at `t0_ns`; a leg takes `leg_s`; the stream
/// ends at `end_s`, slowing to rest over its last `ramp_s` (so a run cut mid-leg still ends at
/// rest, as a planner's trajectory does).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathClock {
    /// CLOCK_MONOTONIC ns of time 0.
    pub t0_ns: u64,
    /// Seconds per leg.
    pub leg_s: f64,
    /// When the stream ends, s.
    pub end_s: f64,
    /// The slow-down before the end, s (0: none; the last leg ends at rest by itself).
    pub ramp_s: f64,
}

impl PathClock {
    /// The path's own time at `tau_s` and its rate `dτ'/dτ`: τ itself until the ramp, then
    /// slowing as `(1 + cos πx)/2` to rest at `end_s`, after which it stands.
    fn warp(&self, tau_s: f64) -> (f64, f64) {
        let start = self.end_s - self.ramp_s;
        if self.ramp_s <= 0.0 || tau_s <= start {
            return (tau_s.min(self.end_s), if tau_s <= self.end_s { 1.0 } else { 0.0 });
        }
        let pi = core::f64::consts::PI;
        let x = ((tau_s - start) / self.ramp_s).min(1.0);
        (start + self.ramp_s * (x / 2.0 + (pi * x).sin() / (2.0 * pi)), 0.5 * (1.0 + (pi * x).cos()))
    }

    /// The path parameter `s ∈ [0, 1]` at `tau_s` seconds and `ds/dτ`: forth and back, each leg
    /// on the cosine law `s = (1 − cos πφ)/2`, in the path's own time ([`PathClock::warp`]).
    pub fn parameter(&self, tau_s: f64) -> (f64, f64) {
        let (tau_s, rate) = self.warp(tau_s);
        let (s, ds) = self.leg_parameter(tau_s);
        (s, ds * rate)
    }

    fn leg_parameter(&self, tau_s: f64) -> (f64, f64) {
        let x = (tau_s / self.leg_s).max(0.0);
        let leg = x.floor();
        let phi = x - leg;
        let u = 0.5 * (1.0 - (core::f64::consts::PI * phi).cos());
        let du = 0.5 * core::f64::consts::PI * (core::f64::consts::PI * phi).sin() / self.leg_s;
        if leg as u64 % 2 == 0 {
            (u, du)
        } else {
            (1.0 - u, -du)
        }
    }

    /// The path point at `tau_s` and the task velocity there (`task_delta` units per second).
    pub fn point(&self, model: &dyn rg_config::model::Evaluate, tau_s: f64) -> (Vec<f64>, Vec<f64>) {
        let (s, ds) = self.parameter(tau_s);
        let p = model.path_point(s);
        let h = 1e-6;
        let (a, b) = ((s - h).max(0.0), (s + h).min(1.0));
        let d = model.task_delta(&model.path_point(a), &model.path_point(b));
        let v = d.iter().map(|x| x / (b - a) * ds).collect();
        (p, v)
    }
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
    /// Per setpoint sent, its `stamp_ns` and when it was really handed to iceoryx2 (a streamed
    /// setpoint is stamped with its nominal time and sent once the harness woke, later).
    pub sent_ns: Vec<(u64, u64)>,
    /// When the first of them was sent (CLOCK_MONOTONIC ns; 0: none): references answering an
    /// earlier setpoint (another harness's, before an attach) are not this run's.
    pub first_setpoint_ns: u64,
    /// Setpoint periods the harness itself skipped (it was late by more than a period).
    pub setpoint_periods_skipped: u64,
    /// The streamed path's clock (`None` in lock step).
    pub path_clock: Option<PathClock>,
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
struct Guard {
    name: &'static str,
    child: Option<Child>,
}

impl Guard {
    fn spawn(name: &'static str, dir: &Path, config: &Path, instance: &str, extra: &[&OsStr]) -> anyhow::Result<Self> {
        use std::os::unix::process::CommandExt as _;
        let exe = dir.join(name);
        let mut cmd = Command::new(&exe);
        cmd.arg("--config").arg(config).arg("--instance").arg(instance).args(extra);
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
    /// A second commanding source, for `--inject second_source`.
    second_pub: Option<iceoryx2::port::publisher::Publisher<ports::Ipc, Setpoint, ()>>,
    setpoint_ready: iceoryx2::port::notifier::Notifier<ports::Ipc>,
    reference_sub: iceoryx2::port::subscriber::Subscriber<ports::Ipc, JointReference, ()>,
    state_sub: iceoryx2::port::subscriber::Subscriber<ports::Ipc, JointState, ()>,
    telemetry_sub: iceoryx2::port::subscriber::Subscriber<ports::Ipc, ControllerTelemetry, ()>,
    reference_ready: iceoryx2::port::listener::Listener<ports::Ipc>,
}

impl Ports {
    /// Wait up to `timeout` for a reference event, then take everything that arrived.
    fn drain(&self, rec: &mut Recording, timeout: Duration) {
        // Precise to µs (iceoryx2 0.9.3's `timed_wait_all` overslept by milliseconds here, which
        // delayed every setpoint of a triggered run, where no reference comes between two).
        ports::wait_for_event(&self.reference_ready, timeout);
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

    fn send_second(&self, sp: Setpoint) -> anyhow::Result<()> {
        if let Some(p) = &self.second_pub {
            ports::send(p, sp).context("publishing a second source's setpoint")?;
            let _ = self.setpoint_ready.notify();
        }
        Ok(())
    }

    fn send_raw(&self, rec: &mut Recording, sp: Setpoint) -> anyhow::Result<()> {
        if rec.first_setpoint_ns == 0 {
            rec.first_setpoint_ns = sp.stamp_ns;
        }
        rec.setpoints_sent += 1;
        rec.sent_ns.push((sp.stamp_ns, monotonic_ns()));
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
    cfg.enter_domain()?;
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
    let attach = opts.attach || opts.remote;
    let dir = if attach { PathBuf::new() } else { bin_dir(opts)? };
    ports::quiet_logs();
    let _ = rg_rt::sched::set_timer_slack_ns(1);

    let node = ports::open_node(&format!("rg-harness.{}", names.instance())).context("creating the node")?;
    let services = Services::open(&node, &names).context("opening the services")?;
    let p = Ports {
        setpoint_pub: ports::publisher(&services.setpoint)?,
        second_pub: if schedule.has(inject::Kind::SecondSource) {
            Some(ports::publisher(&services.setpoint)?)
        } else {
            None
        },
        setpoint_ready: ports::notifier(&services.setpoint_ready)?,
        reference_sub: ports::subscriber(&services.reference, Services::RECORD_BUFFER)?,
        state_sub: ports::subscriber(&services.state, Services::RECORD_BUFFER)?,
        telemetry_sub: ports::subscriber(&services.telemetry, Services::RECORD_BUFFER)?,
        reference_ready: ports::listener(&services.reference_ready)?,
        services,
    };

    let config_path = std::fs::canonicalize(&cfg.path).unwrap_or_else(|_| cfg.path.clone());
    let mut children = Vec::new();
    if !attach {
        // The controller's black box writes into the run's directory.
        let record_dir = opts.out.join("recordings");
        let record = [OsStr::new("--record-dir"), record_dir.as_os_str()];
        children.push(Guard::spawn("rg-controller", &dir, &config_path, names.instance(), &record)?);
        children.push(Guard::spawn("rg-plant", &dir, &config_path, names.instance(), &[])?);
    }

    // Ready: the controller subscribed to setpoints and publishes references; the plant publishes states.
    let ready_by = Instant::now() + Duration::from_secs(20);
    let mut rec = Recording::default();
    loop {
        let sp = p.services.setpoint.dynamic_config();
        let rf = p.services.reference.dynamic_config();
        let st = p.services.state.dynamic_config();
        // A clocked controller is up once it publishes: with `start = "measured"` it waits for
        // the plant's first state, and a stream begun before would meet it mid-path, a jump.
        // A triggered one cycles on setpoints only.
        let cycling = cfg.controller.mode == Mode::Triggered || !rec.references.is_empty();
        let reachable = if opts.remote {
            !rec.references.is_empty()
        } else {
            rf.number_of_publishers() >= 1 && st.number_of_publishers() >= 1 && cycling
        };
        if sp.number_of_subscribers() >= 1 && reachable {
            break;
        }
        for g in children.iter_mut() {
            if let Some(status) = g.exited() {
                bail!("{} exited during start-up with {status}", g.name);
            }
        }
        if Instant::now() > ready_by {
            if opts.remote {
                bail!("no reference came through the tunnel within 20 s (is rg-tunnel running on both hosts?)");
            }
            bail!("rg-controller and rg-plant did not connect within 20 s");
        }
        p.drain(&mut rec, Duration::from_millis(2));
    }
    eprintln!(
        "rg-harness: instance {} ready{}; streaming {}",
        names.instance(),
        if opts.remote {
            " (remote, through the tunnel)"
        } else if attach {
            " (attached)"
        } else {
            ""
        },
        cfg.scenario.name
    );

    let started = Instant::now();
    let mut refs: Vec<&mut Guard> = children.iter_mut().collect();
    stream(&cfg, &opts.stream, &p, &mut rec, &mut refs, &schedule)?;
    let streamed_s = started.elapsed().as_secs_f64();
    // Read at the end of streaming: the controller asks for these after creating its ports.
    let granted = children.first().and_then(|g| g.child.as_ref()).map(|c| Granted::of(c.id()));

    // Let the last references arrive, then stop the children.
    let settle = Instant::now() + Duration::from_millis(50);
    while Instant::now() < settle {
        p.drain(&mut rec, Duration::from_millis(5));
    }
    let (mut controller_exit, mut plant_exit) = (None, None);
    if !attach {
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
    opts: &StreamOptions,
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
    let rate = opts.setpoint_rate_hz.unwrap_or(h.setpoint_rate_hz);
    if !(rate.is_finite() && rate > 0.0 && rate <= cfg.controller.rate_hz.max(h.setpoint_rate_hz)) {
        bail!(
            "--setpoint-rate must be > 0 and at most the controller's rate ({} Hz), got {rate}",
            cfg.controller.rate_hz
        );
    }
    if !(opts.jitter_us.is_finite() && opts.jitter_us >= 0.0) {
        bail!("--stream-jitter-us must be ≥ 0, got {}", opts.jitter_us);
    }
    let leg_s = (sc.samples.max(2) - 1) as f64 / h.setpoint_rate_hz;
    let total = match (h.lock_step, h.passes) {
        (true, Some(passes)) => u64::from(passes) * (sc.samples.max(2) - 1) as u64,
        (false, Some(passes)) => (f64::from(passes) * leg_s * rate).round().max(1.0) as u64,
        (_, None) => (h.duration_s * rate).round().max(1.0) as u64,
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
    let progress_every = (rate * 5.0).max(1.0) as u64;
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
    let period_ns = (1e9 / rate) as u64;
    let t0 = monotonic_ns();
    let end_s = total as f64 / rate;
    // A run cut mid-leg slows to rest over its last half second (at most a quarter of it).
    let mid_leg = h.passes.is_none() && (end_s / leg_s - (end_s / leg_s).round()).abs() > 1e-9;
    let clock = PathClock { t0_ns: t0, leg_s, end_s, ramp_s: if mid_leg { (end_s / 4.0).min(0.5) } else { 0.0 } };
    rec.path_clock = Some(clock);
    let mut jitter = Jitter::new(t0);
    let mut deferred: Vec<Setpoint> = Vec::new();
    let mut second_seq = 0;
    let mut nominal = t0 + period_ns;
    let mut send_at = nominal + jitter.next_ns(opts.jitter_us);
    let mut n = 0;
    while n < total {
        let now = monotonic_ns();
        if now >= send_at {
            n += 1;
            let tau = (nominal - t0) as f64 * 1e-9;
            let (point, velocity) = clock.point(model.as_ref(), tau);
            let mut regular = Setpoint::new(n, nominal, &point);
            if opts.feed_forward {
                regular.flags |= Setpoint::FLAG_FEED_FORWARD;
                regular.feed_forward[..velocity.len()].copy_from_slice(&velocity);
            }
            let action = schedule.apply(tau, regular, &reach);
            if !matches!(action, inject::Action::Defer(_)) {
                for sp in deferred.drain(..) {
                    p.send_raw(rec, sp)?;
                }
            }
            match action {
                inject::Action::Send(sp) => p.send_raw(rec, sp)?,
                inject::Action::Skip => {}
                inject::Action::SendAlso(sp, mut other) => {
                    p.send_raw(rec, sp)?;
                    second_seq += 1;
                    other.seq = second_seq;
                    p.send_second(other)?;
                }
                inject::Action::Defer(sp) => deferred.push(sp),
            }
            // One setpoint per period: if the harness fell behind by whole periods it skips
            // them (counted) rather than sending a burst.
            let (next, skipped) = rg_rt::clock::advance(nominal, monotonic_ns(), period_ns);
            nominal = next;
            rec.setpoint_periods_skipped += skipped.saturating_sub(1);
            send_at = nominal + jitter.next_ns(opts.jitter_us);
            if n % progress_every == 0 {
                eprintln!("rg-harness: {:.0} s of {:.0} s", n as f64 / rate, h.duration_s);
                check_children(children)?;
            }
        } else {
            p.drain(rec, Duration::from_nanos(send_at - now));
        }
    }
    check_children(children)
}

/// Uniform random send delays for `--stream-jitter-us` (splitmix64: reproducible per start
/// time, and not worth a dependency).
struct Jitter(u64);

impl Jitter {
    fn new(seed: u64) -> Self {
        Self(seed)
    }

    /// A delay in `[0, max_us]` µs, in ns.
    fn next_ns(&mut self, max_us: f64) -> u64 {
        if max_us <= 0.0 {
            return 0;
        }
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        ((z >> 11) as f64 / (1u64 << 53) as f64 * max_us * 1e3) as u64
    }
}
