//! `rg-controller --config FILE`: the fixed-rate (or setpoint-triggered) controller process.
//!
//! Start-up (allocation allowed): load and check the configuration (exit 2 on a bad file,
//! before any shared memory is created), clean dead iceoryx2 nodes, create the node and the
//! ports, take the start posture (the running plant's newest joint state if there is one, so a
//! restarted controller continues from where the robot is; else the scenario's), build the
//! resolver, preallocate histograms, pre-fault the stack, pin, raise the priority, lock memory. Then the cycle, which allocates nothing in steady state:
//! wait for the deadline (or the setpoint event) → newest setpoint → newest joint state → one
//! resolver step → publish the reference (+ notify) → record timing → publish telemetry.
//!
//! **Allocations.** The global allocator counts per thread, and
//! [`rg_rt::alloc_judge`] sorts each cycle's allocations into *connection* and
//! *steady-state* ones. A connection event is a change in the number of ports, or the first
//! setpoint or joint state from a publisher not heard from before. (A peer restarted after
//! `kill -9` removes its dead predecessor's ports and adds its own, possibly between two
//! cycles, so the port counts may not change; its first sample arrives a few cycles later,
//! hence the judge's window looks back as well.) Steady-state must be 0; both are in the
//! telemetry and the exit summary.
//!
//! SIGINT/SIGTERM: the cycle in progress finishes, a final reference and telemetry with the
//! `SHUTDOWN` bit are published, a summary is printed, exit code 0.
use std::path::PathBuf;
use std::time::Duration;

use anyhow::Context as _;
use clap::Parser;
use rg_config::model::{Model, ModelVisitor};
use rg_config::{ConfigError, Mode, SystemConfig};
use rg_controller::cycle::{Controller, Settings};
use rg_core::kinematics::Kinematics;
use rg_core::objective::Objective;
use rg_ipc::ports::{self, Services};
use rg_ipc::{ControllerTelemetry, JointReference, ServiceNames};
use rg_rt::alloc_counter::{thread_allocations, CountingAllocator};
use rg_rt::alloc_judge::AllocationJudge;
use rg_rt::clock::{monotonic_ns, PeriodicClock};
use rg_rt::stats::LatencyHistogram;

#[global_allocator]
static ALLOCATOR: CountingAllocator = CountingAllocator;

#[derive(Parser)]
#[command(name = "rg-controller", version, about = "Fixed-rate Reduced Gradient controller over iceoryx2")]
struct Cli {
    /// System configuration file.
    #[arg(long, default_value = "config/default.toml")]
    config: PathBuf,
    /// Override the configuration's `instance` (service names `rg/<instance>/…`).
    #[arg(long)]
    instance: Option<String>,
}

fn main() {
    let cli = Cli::parse();
    match run(&cli) {
        Ok(()) => {}
        Err(e) => {
            eprintln!("rg-controller: error: {e:#}");
            std::process::exit(ConfigError::exit_code(&e));
        }
    }
}

fn run(cli: &Cli) -> anyhow::Result<()> {
    let (cfg, names) = SystemConfig::load_for(&cli.config, cli.instance.as_deref())?;
    rg_rt::signal::install_termination_handler().context("installing the SIGINT/SIGTERM handler")?;
    ports::quiet_logs();
    cfg.scenario.visit(Run { cfg: &cfg, names: &names })?
}

/// The process for the scenario's model, instantiated per shape by `rg_config::model`.
struct Run<'a> {
    cfg: &'a SystemConfig,
    names: &'a ServiceNames,
}

impl ModelVisitor for Run<'_> {
    type Output = anyhow::Result<()>;
    fn visit<K, O, const N: usize, const M: usize, const R: usize>(self, model: Model<K, O, N, M>) -> Self::Output
    where
        K: Kinematics<N, M> + Copy + std::fmt::Debug + Send + 'static,
        O: Objective<N> + Copy + std::fmt::Debug + Send + 'static,
    {
        run_model::<K, O, N, M, R>(self.cfg, self.names, model)
    }
}

fn warn(what: &str, e: impl std::fmt::Display) {
    eprintln!("rg-controller: warning: {what}: {e} (continuing without it)");
}

/// The telemetry fields every sample carries, the last (`SHUTDOWN`) one included: the
/// reference's status and cycle, and the running counters.
fn health<K, O, const N: usize, const M: usize, const R: usize>(
    t: &mut ControllerTelemetry,
    r: &JointReference,
    now: u64,
    clock: &PeriodicClock,
    allocations: &AllocationJudge,
    controller: &Controller<K, O, N, M, R>,
) where
    K: Kinematics<N, M>,
    O: Objective<N>,
{
    t.status = r.status;
    t.cycle = r.seq;
    t.cycle_start_ns = now;
    t.overruns = clock.overruns();
    t.longest_skip = clock.longest_skip();
    t.allocations = allocations.steady();
    t.connection_allocations = allocations.connection();
    t.guard_trips = controller.guard_trips();
    t.setpoint_check = controller.setpoint_check();
    t.fault = controller.fault();
}

fn run_model<K, O, const N: usize, const M: usize, const R: usize>(
    cfg: &SystemConfig,
    names: &ServiceNames,
    model: Model<K, O, N, M>,
) -> anyhow::Result<()>
where
    K: Kinematics<N, M>,
    O: Objective<N>,
{
    let c = &cfg.controller;
    let node = ports::open_node(&format!("rg-controller.{}", names.instance())).context("creating the node")?;
    let services = Services::open(&node, names).context("opening the services")?;
    let setpoint_sub = ports::subscriber(&services.setpoint, Services::SETPOINT_BUFFER)?;
    let state_sub = ports::subscriber(&services.state, 4)?;
    let reference_pub = ports::publisher(&services.reference)
        .context("another rg-controller seems to run on this instance (one controller per instance)")?;
    let telemetry_pub = ports::publisher(&services.telemetry)?;
    let reference_ready = ports::notifier(&services.reference_ready)?;
    // Only a triggered controller listens (an unread listener would fill up and make the
    // harness's notifications fail).
    let setpoint_ready =
        if c.mode == Mode::Triggered { Some(ports::listener(&services.setpoint_ready)?) } else { None };

    let settings = Settings::new(c, cfg.alpha());
    // A running plant or servo driver tells where the robot is: start there.
    let start = ports::first_sample(&services.state, &state_sub, Duration::from_millis(200))
        .filter(|s| s.layout_version == rg_ipc::LAYOUT_VERSION && s.joint_count as usize == N)
        .map(|s| rg_core::Vector::<N>::from_fn(|i, _| s.q[i]));
    let mut controller = Controller::<K, O, N, M, R>::new(model, &cfg.scenario, c.method, settings, start);
    let mut wakeup = LatencyHistogram::new();
    let mut compute = LatencyHistogram::new();
    let mut setpoint_age = LatencyHistogram::new();

    rg_rt::sched::prefault_stack::<{ 256 * 1024 }>();
    if let Err(e) = rg_rt::sched::set_timer_slack_ns(1) {
        warn("timer slack", e);
    }
    let mut granted = Vec::new();
    if let Some(cpu) = c.cpu {
        match rg_rt::sched::pin_to_core(cpu) {
            Ok(()) => granted.push(format!("pinned to core {cpu}")),
            Err(e) => warn("pinning", e),
        }
    }
    if c.fifo_priority > 0 {
        match rg_rt::sched::set_fifo(c.fifo_priority) {
            Ok(()) => granted.push(format!("SCHED_FIFO {}", c.fifo_priority)),
            Err(e) => warn("real-time priority", e),
        }
    }
    if c.lock_memory {
        match rg_rt::sched::lock_memory() {
            Ok(()) => granted.push("memory locked".into()),
            Err(e) => warn("memory locking", e),
        }
    }
    eprintln!(
        "rg-controller: instance {} · {} · {} joints, task {} · {} · {} · {} Hz · start {}{}",
        names.instance(),
        cfg.scenario.name,
        N,
        M,
        c.method.as_str(),
        c.mode.as_str(),
        c.rate_hz,
        if start.is_some() { "at the plant's joint state" } else { "at the scenario's posture" },
        if granted.is_empty() { String::new() } else { format!(" · {}", granted.join(", ")) }
    );

    let period = Duration::from_secs_f64(1.0 / c.rate_hz);
    let mut clock = PeriodicClock::new(period).with_spin(Duration::from_micros(c.spin_us));
    let mut reference = JointReference::default();
    let mut telemetry = ControllerTelemetry::default();
    let mut allocations = AllocationJudge::new();
    let mut send_failures: u64 = 0;
    let mut fingerprint = services.connection_fingerprint();
    // The publishers the newest setpoint and state came from.
    let (mut setpoint_origin, mut state_origin) = (0u128, 0u128);
    let mut cycles: u64 = 0;
    let mut last_cycle_ns = monotonic_ns();
    // Counted from before the wait, and across idle triggered passes (which publish nothing):
    // each cycle's count holds everything the thread did since the previous cycle's count.
    let mut a0 = thread_allocations();

    // ---- the cycle: no allocation, no lock, no panic from here to the loop's end ----
    loop {
        let (now, lateness, skipped) = if let Some(listener) = &setpoint_ready {
            ports::wait_for_event(listener, Duration::from_millis(10));
            (monotonic_ns(), 0i64, 0u64)
        } else {
            let tick = clock.wait();
            (tick.woke_ns, tick.lateness_ns(), tick.skipped)
        };
        if rg_rt::signal::termination_requested() {
            break;
        }
        let setpoint_in = ports::newest_with_origin(&setpoint_sub);
        let state_in = ports::newest_with_origin(&state_sub);
        let mut new_peer = false;
        if let Some((_, id)) = setpoint_in {
            new_peer |= id != setpoint_origin;
            setpoint_origin = id;
        }
        if let Some((_, id)) = state_in {
            new_peer |= id != state_origin;
            state_origin = id;
        }
        let setpoint = setpoint_in.map(|(v, _)| v);
        let state = state_in.map(|(v, _)| v);
        // Triggered: one cycle per setpoint, and a holding (STALE) cycle when none came for the
        // setpoint timeout, so a reader still sees the controller alive.
        if c.mode == Mode::Triggered
            && setpoint.is_none()
            && now.saturating_sub(last_cycle_ns) <= settings.setpoint_timeout_ns
        {
            continue;
        }
        last_cycle_ns = now;
        let report = controller.cycle(now, skipped, setpoint.as_ref(), state.as_ref(), &mut reference);
        reference.publish_ns = monotonic_ns();
        if ports::send(&reference_pub, reference).is_err() {
            send_failures += 1;
        }
        let compute_ns = reference.publish_ns.saturating_sub(now);
        let _ = reference_ready.notify();
        cycles += 1;
        compute.record(compute_ns);
        if c.mode != Mode::Triggered {
            wakeup.record_signed(lateness);
        }
        let age =
            if controller.setpoint_stamp_ns() > 0 { now.saturating_sub(controller.setpoint_stamp_ns()) } else { 0 };
        if report.new_setpoint {
            setpoint_age.record(age);
        }
        health(&mut telemetry, &reference, now, &clock, &allocations, &controller);
        telemetry.wakeup_lateness_ns = lateness;
        telemetry.compute_ns = compute_ns;
        telemetry.setpoint_age_ns = age;
        if ports::send(&telemetry_pub, telemetry).is_err() {
            send_failures += 1;
        }
        let now_fingerprint = services.connection_fingerprint();
        let event = new_peer || now_fingerprint != fingerprint;
        fingerprint = now_fingerprint;
        let a1 = thread_allocations();
        allocations.record(reference.seq, a1 - a0, event);
        a0 = a1;
    }
    // ---- end of the cycle ----
    allocations.finish();

    let now = monotonic_ns();
    let last = controller.shutdown_reference(now);
    let _ = ports::send(&reference_pub, JointReference { publish_ns: monotonic_ns(), ..last });
    let _ = reference_ready.notify();
    health(&mut telemetry, &last, now, &clock, &allocations, &controller);
    let _ = ports::send(&telemetry_pub, telemetry);

    eprintln!(
        "rg-controller: stopped after {cycles} cycles · overruns {} (longest skip {}) · allocations in steady-state cycles {}, at (re)connections {} · guard trips {} · send failures {send_failures}",
        clock.overruns(),
        clock.longest_skip(),
        allocations.steady(),
        allocations.connection(),
        controller.guard_trips(),
    );
    if let Some(seq) = allocations.first_steady_cycle() {
        eprintln!("rg-controller: first steady-state allocation in cycle {seq}");
    }
    if !wakeup.is_empty() {
        eprintln!("rg-controller: wake-up lateness {}", wakeup.percentiles().line_us());
    }
    eprintln!("rg-controller: compute (wake → published) {}", compute.percentiles().line_us());
    if !setpoint_age.is_empty() {
        eprintln!("rg-controller: setpoint age at use {}", setpoint_age.percentiles().line_us());
    }
    Ok(())
}
