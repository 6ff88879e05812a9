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
//! end it sends SIGTERM to the controller, collects its final (`SHUTDOWN`) reference, then
//! stops the plant, checks both exit codes and writes the report.
//!
//! The children get `PR_SET_PDEATHSIG = SIGTERM`: if the harness itself dies (even by
//! SIGKILL) they stop cleanly instead of running on. With `--attach` the harness spawns nothing
//! and streams to a controller and plant already running on the instance (or a servo driver);
//! with `--inject` it replaces setpoints by bad ones on a schedule ([`inject`]).
use std::ffi::OsStr;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::{bail, Context as _};
use iceoryx2::service::port_factory::PortFactory as _;
use rg_config::{Mode, SystemConfig};
use rg_ipc::ports;
use rg_ipc::Setpoint;
use rg_rt::clock::monotonic_ns;

mod children;
mod delays;
pub mod inject;
pub mod joint_tracking;
mod message_log;
pub mod mujoco;
mod options;
mod own_ports;
mod path_clock;
mod report;
use children::bin_dir;
pub use children::Granted;
pub(crate) use children::Guard;
use delays::SendDelays;
pub use joint_tracking::JointTracking;
pub use message_log::{MessageLog, Sent};
pub use options::{LiveOptions, StreamOptions};
use own_ports::Ports;
pub use path_clock::{sample_index, PathClock};
pub use report::{first_answers, histograms, samples, table, Histograms, LiveReport, NotClean, Problem, Verdict};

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
    pub recording: MessageLog,
    /// The configuration as run.
    pub config: SystemConfig,
    /// What the controller process was granted (`None` with `--attach`).
    pub granted: Option<Granted>,
}

/// [`run`], keeping the recording.
pub fn run_recorded(opts: &LiveOptions) -> anyhow::Result<Finished> {
    let (mut cfg, names) = SystemConfig::load_for(&opts.config, opts.instance.as_deref())?;
    if cfg.deployment {
        return Err(rg_config::ConfigError::Invalid {
            path: cfg.path.clone(),
            key: "robot".into(),
            message: "makes this a deployment config, with no scenario path to stream: run rg-controller (and your \
                      driver) with it and stream from your planner; `rg-harness run` takes a config naming a scenario"
                .into(),
        }
        .into());
    }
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
    let p = Ports::open(&node, &names, cfg.capacity(), schedule.has(inject::Kind::SecondSource))?;

    let config_path = std::fs::canonicalize(&cfg.path).unwrap_or_else(|_| cfg.path.clone());
    let mut children = Vec::new();
    let mujoco = !attach && cfg.plant.model == rg_config::system::PlantModel::Mujoco;
    let plant_summary = opts.out.join("plant.json");
    if !attach {
        // MuJoCo's environment first: the controller waits for a first state only so long.
        let python = if mujoco { Some(mujoco::python()?) } else { None };
        std::fs::create_dir_all(&opts.out).with_context(|| format!("creating {}", opts.out.display()))?;
        let _ = std::fs::remove_file(&plant_summary);
        // The controller's black box writes into the run's directory.
        let record_dir = opts.out.join("recordings");
        let record = [OsStr::new("--record-dir"), record_dir.as_os_str()];
        children.push(Guard::spawn("rg-controller", &dir, &config_path, names.instance(), &record)?);
        match &python {
            Some(py) => {
                let max_s = cfg.harness.duration_s + 120.0;
                children.push(mujoco::spawn(py, &cfg, names.instance(), &plant_summary, max_s)?);
            }
            None => children.push(Guard::spawn("rg-plant", &dir, &config_path, names.instance(), &[])?),
        }
    }

    let mut rec = MessageLog::default();
    wait_until_ready(&cfg, opts, &p, &mut rec, &mut children)?;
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

    settle(&cfg, &p, &mut rec);
    let (controller_exit, plant_exit) = if attach { (None, None) } else { stop_children(&p, &mut rec, children)? };
    p.drain(&mut rec, Duration::ZERO);

    let mut report = report::build(&cfg, &rec, streamed_s, controller_exit, plant_exit);
    if mujoco {
        let text = std::fs::read_to_string(&plant_summary)
            .with_context(|| format!("the MuJoCo plant left no summary in {}", plant_summary.display()))?;
        let summary: serde_json::Value = serde_json::from_str(&text).context("the MuJoCo plant's summary")?;
        eprintln!("rg-harness: {}", mujoco::console_line(&summary));
        report.plant_summary = Some(summary);
    }
    report::write(&report, &cfg, &rec, &opts.out)?;
    Ok(Finished { report, recording: rec, config: cfg, granted })
}

/// Cycles a fixed-rate controller runs after the last setpoint before the children are stopped:
/// the final figures (`final_task_error`, the last status) come this many cycles after the stream,
/// on a loaded machine that skips periods as on a quiet one (50 ms at 1 kHz, the window this count
/// replaces).
const SETTLE_CYCLES: usize = 50;

/// Lets the last references arrive: [`SETTLE_CYCLES`] more of a fixed-rate controller, counted,
/// within 2 s plus four times their nominal time (a controller that stops publishing does not
/// hang the run; the report then counts what is missing); 50 ms for a triggered one, which
/// cycles on setpoints only.
fn settle(cfg: &SystemConfig, p: &Ports, rec: &mut MessageLog) {
    let counted = cfg.controller.mode != Mode::Triggered && !cfg.harness.lock_step;
    let nominal = Duration::from_secs_f64(SETTLE_CYCLES as f64 / cfg.controller.rate_hz);
    let until = Instant::now() + if counted { Duration::from_secs(2) + 4 * nominal } else { Duration::from_millis(50) };
    let wanted = rec.references.len() + SETTLE_CYCLES;
    while Instant::now() < until && !(counted && rec.references.len() >= wanted) {
        p.drain(rec, Duration::from_millis(5));
    }
}

/// Ready: the controller subscribed to setpoints and publishes references; the plant publishes
/// states (remote: the first reference came through the tunnel). What arrives meanwhile is kept.
fn wait_until_ready(
    cfg: &SystemConfig,
    opts: &LiveOptions,
    p: &Ports,
    rec: &mut MessageLog,
    children: &mut [Guard],
) -> anyhow::Result<()> {
    let ready_by = Instant::now() + Duration::from_secs(20);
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
            return Ok(());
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
        p.drain(rec, Duration::from_millis(2));
    }
}

/// SIGTERM to the controller, its last (`SHUTDOWN`) reference collected, then SIGTERM to the
/// plant, and their exit codes: `(controller, plant)`. The plant outlives the controller, as a
/// servo driver does: stopped together, a plant that exits first (the MuJoCo plant, seen) makes
/// the controller's last cycles latch `plant_lost`.
fn stop_children(p: &Ports, rec: &mut MessageLog, children: Vec<Guard>) -> anyhow::Result<(Option<i32>, Option<i32>)> {
    if let Some(controller) = children.first() {
        controller.terminate();
    }
    let deadline = Instant::now() + Duration::from_secs(5);
    while Instant::now() < deadline
        && rec.references.last().is_none_or(|(r, _)| r.status & rg_ipc::messages::status::SHUTDOWN == 0)
    {
        p.drain(rec, Duration::from_millis(5));
    }
    for plant in children.iter().skip(1) {
        plant.terminate();
    }
    let mut it = children.into_iter();
    match (it.next(), it.next()) {
        (Some(c), Some(pl)) => Ok((Some(c.wait(Duration::from_secs(5))?), Some(pl.wait(Duration::from_secs(5))?))),
        _ => Ok((None, None)),
    }
}

/// The run's setpoints: the stream's shape (rate, count) from the configuration and the
/// options, then lock step or a timed stream.
fn stream(
    cfg: &SystemConfig,
    opts: &StreamOptions,
    p: &Ports,
    rec: &mut MessageLog,
    children: &mut [&mut Guard],
    schedule: &inject::Schedule,
) -> anyhow::Result<()> {
    let sc = &cfg.scenario;
    let model = sc.evaluator()?;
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
    let progress_every = (rate * 5.0).max(1.0) as u64;
    let shape = Shape { model: model.as_ref(), rate, leg_s, total, progress_every };
    if h.lock_step {
        return lock_step(cfg, &shape, p, rec, children);
    }
    streamed(cfg, opts, &shape, p, rec, children, schedule)?;
    check_children(children)
}

/// What both ways of streaming take from [`stream`].
struct Shape<'a> {
    model: &'a dyn rg_config::model::Evaluate,
    /// Setpoints per second.
    rate: f64,
    /// Seconds per leg of the path at the configured rate.
    leg_s: f64,
    /// Setpoints to send.
    total: u64,
    /// Setpoints between progress lines.
    progress_every: u64,
}

fn check_children(children: &mut [&mut Guard]) -> anyhow::Result<()> {
    for g in children.iter_mut() {
        if let Some(status) = g.exited() {
            bail!("{} exited during the run with {status}", g.name);
        }
    }
    Ok(())
}

/// One path sample per setpoint, each sent once the reference answering the one before came:
/// the offline runner's samples, bit for bit.
fn lock_step(
    cfg: &SystemConfig,
    shape: &Shape<'_>,
    p: &Ports,
    rec: &mut MessageLog,
    children: &mut [&mut Guard],
) -> anyhow::Result<()> {
    if cfg.controller.mode != Mode::Triggered {
        eprintln!(
            "rg-harness: note: lock_step with a clocked controller; use mode = \"triggered\" for one step per sample"
        );
    }
    let samples = cfg.scenario.samples;
    let total = shape.total;
    for n in 1..=total {
        p.send_setpoint(rec, n, &shape.model.target(sample_index(n, samples)))?;
        let by = Instant::now() + Duration::from_secs(5);
        while rec.references.last().is_none_or(|(r, _)| r.setpoint_seq < n) {
            if Instant::now() > by {
                check_children(children)?;
                bail!("no reference answered setpoint {n} within 5 s");
            }
            p.drain(rec, Duration::from_millis(1));
        }
        if n % shape.progress_every == 0 {
            eprintln!("rg-harness: {n}/{total} setpoints");
        }
    }
    Ok(())
}

/// The path on its clock ([`PathClock`]), a setpoint per period stamped with its nominal time
/// and sent then (plus its random delay), through the fault-injection schedule.
fn streamed(
    cfg: &SystemConfig,
    opts: &StreamOptions,
    shape: &Shape<'_>,
    p: &Ports,
    rec: &mut MessageLog,
    children: &mut [&mut Guard],
    schedule: &inject::Schedule,
) -> anyhow::Result<()> {
    let h = &cfg.harness;
    let Shape { model, rate, leg_s, total, progress_every } = *shape;
    let reach = model.reach();
    let period_ns = (1e9 / rate) as u64;
    let t0 = monotonic_ns();
    let end_s = total as f64 / rate;
    // A run cut mid-leg slows to rest over its last half second (at most a quarter of it).
    let mid_leg = h.passes.is_none() && (end_s / leg_s - (end_s / leg_s).round()).abs() > 1e-9;
    let clock = PathClock { t0_ns: t0, leg_s, end_s, ramp_s: if mid_leg { (end_s / 4.0).min(0.5) } else { 0.0 } };
    rec.path_clock = Some(clock);
    let mut jitter = SendDelays::new(t0);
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
            let (point, velocity) = clock.point(model, tau);
            let mut regular = Setpoint::new(n, nominal, &point);
            if opts.feed_forward {
                regular.flags |= Setpoint::FLAG_FEED_FORWARD;
                regular.feed_forward[..velocity.len()].copy_from_slice(&velocity);
            }
            if let Some(kind) = schedule.active(tau) {
                *rec.injected.entry(kind.name()).or_insert(0) += 1;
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
    Ok(())
}
