//! The process `rg-controller --config FILE`: the fixed-rate (or setpoint-triggered)
//! controller. The binary (`src/main.rs`) is this module's [`main`] and the counting allocator.
//!
//! Start-up (allocation allowed): load and check the configuration (exit 2 on a bad file,
//! before any shared memory is created), clean dead iceoryx2 nodes, create the node and the
//! ports, take the start posture (`start = "measured"`, the default: wait for the plant's or
//! servo driver's first joint state and start exactly there, publishing nothing before it; no
//! state within `start_timeout_ms` exits 3; `start = "scenario"`: the scenario's posture, for
//! a run with no plant), build the
//! resolver, preallocate histograms, pre-fault the stack, pin, raise the priority, lock memory.
//! Then the loop, [`Runner::pass`] until SIGINT/SIGTERM — the same code
//! `tests/alloc_free.rs` counts allocations around — which allocates nothing in steady state.
//!
//! **Allocations.** The global allocator counts per thread; the runner sorts each cycle's
//! allocations into connection and steady-state ones (see [`crate::runner`]). Both are
//! in the telemetry and the exit summary.
//!
//! SIGINT/SIGTERM: the arm brakes to rest (at most 2 s), a final reference and telemetry with
//! the `SHUTDOWN` bit are published, the black box is written (`record_seconds > 0`), a summary
//! is printed, exit code 0. SIGUSR1: write the black box now ([`crate::recorder`]).
use std::path::PathBuf;
use std::time::Duration;

use crate::recorder::{Recorder, Target};
use crate::runner::{ControllerPorts, FirstState, Pass, PassHook, Runner};
use anyhow::Context as _;
use clap::Parser;
use rg_config::model::ModelVisitor;
use rg_config::system::StartPosture;
use rg_config::{ConfigError, SystemConfig};
use rg_core::kinematics::Kinematics;
use rg_core::objective::Objective;
use rg_cycle::cycle::Controller;
use rg_cycle::recording::Provenance;
use rg_ipc::ports::{self, Services};
use rg_ipc::ServiceNames;
use rg_model::Model;

#[derive(Parser)]
#[command(name = "rg-controller", version, about = "Fixed-rate Reduced Gradient controller over iceoryx2")]
struct Cli {
    /// System configuration file.
    #[arg(long, default_value = "config/default.toml")]
    config: PathBuf,
    /// Override the configuration's `instance` (service names `rg/<instance>/…`).
    #[arg(long)]
    instance: Option<String>,
    /// Override `controller.record_dir`: where the black box writes its recordings.
    #[arg(long)]
    record_dir: Option<PathBuf>,
}

/// Exit code when no joint state came within `start_timeout_ms` (nothing was published).
const EXIT_NO_JOINT_STATE: i32 = 3;

/// Start-up found no plant or servo driver publishing the robot's posture.
#[derive(Debug, thiserror::Error)]
#[error(
    "no valid joint state on instance {instance:?} within start_timeout_ms ({timeout_ms} ms): start the plant or servo driver (it publishes the robot's posture first), or set [controller] start = \"scenario\" for a run with no plant; nothing was published"
)]
struct NoJointState {
    instance: String,
    timeout_ms: f64,
}

/// The process `rg-controller`: parse the command line, run, exit with the code the errors
/// name (2 a bad config, 3 no joint state; module docs).
pub fn main() {
    main_with(None)
}

/// [`main`], with `pass_hook` called once in every pass of the loop, inside the region whose
/// allocations are counted ([`Runner::with_pass_hook`]). `rg-controller` passes `None`; only
/// the test build `examples/planted.rs` passes a hook (one that allocates), so the fault
/// injection is never in the shipped binary.
pub fn main_with(pass_hook: Option<PassHook>) {
    let cli = Cli::parse();
    match run(&cli, pass_hook) {
        Ok(()) => {}
        Err(e) => {
            eprintln!("rg-controller: error: {e:#}");
            let code = if e.downcast_ref::<NoJointState>().is_some() {
                EXIT_NO_JOINT_STATE
            } else {
                ConfigError::exit_code(&e)
            };
            std::process::exit(code);
        }
    }
}

fn run(cli: &Cli, pass_hook: Option<PassHook>) -> anyhow::Result<()> {
    let (cfg, names) = SystemConfig::load_for(&cli.config, cli.instance.as_deref())?;
    cfg.enter_domain()?;
    rg_rt::signal::install_termination_handler().context("installing the SIGINT/SIGTERM handler")?;
    rg_rt::signal::install_record_request_handler().context("installing the SIGUSR1 handler")?;
    ports::quiet_logs();
    let record_dir = record_dir(cli, &cfg);
    cfg.scenario.visit(Run { cfg: &cfg, names: &names, record_dir, pass_hook })?
}

/// `--record-dir`, else `controller.record_dir`, else `<temp dir>/rg-recordings`.
fn record_dir(cli: &Cli, cfg: &SystemConfig) -> PathBuf {
    match (&cli.record_dir, cfg.controller.record_dir.as_str()) {
        (Some(dir), _) => dir.clone(),
        (None, "") => std::env::temp_dir().join("rg-recordings"),
        (None, dir) => PathBuf::from(dir),
    }
}

/// The process for the scenario's model, instantiated per shape by `rg_config::model`.
struct Run<'a> {
    cfg: &'a SystemConfig,
    names: &'a ServiceNames,
    record_dir: PathBuf,
    pass_hook: Option<PassHook>,
}

impl ModelVisitor for Run<'_> {
    type Output = anyhow::Result<()>;
    fn visit<K, O, const N: usize, const M: usize, const R: usize>(self, model: Model<K, O, N, M>) -> Self::Output
    where
        K: Kinematics<N, M> + Copy + std::fmt::Debug + Send + 'static,
        O: Objective<N, K::Data> + Copy + std::fmt::Debug + Send + 'static,
    {
        run_model::<K, O, N, M, R>(self.cfg, self.names, &self.record_dir, self.pass_hook, model)
    }
}

fn warn(what: &str, e: impl std::fmt::Display) {
    eprintln!("rg-controller: warning: {what}: {e} (continuing without it)");
}

fn run_model<K, O, const N: usize, const M: usize, const R: usize>(
    cfg: &SystemConfig,
    names: &ServiceNames,
    record_dir: &std::path::Path,
    pass_hook: Option<PassHook>,
    model: Model<K, O, N, M>,
) -> anyhow::Result<()>
where
    K: Kinematics<N, M> + Clone,
    O: Objective<N, K::Data> + Clone,
{
    let c = &cfg.controller;
    let node = ports::open_node(&format!("rg-controller.{}", names.instance())).context("creating the node")?;
    let services = Services::open_with(&node, names, cfg.capacity()).context("opening the services")?;
    let ports = ControllerPorts::new(services, c.mode)
        .context("another rg-controller seems to run on this instance (one controller per instance)")?;
    let settings = c.settings(cfg.alpha());
    // The plant or servo driver tells where the robot is: start exactly there.
    let start = match c.start {
        StartPosture::Scenario => None,
        StartPosture::Measured => match ports.wait_for_state(N, Duration::from_secs_f64(c.start_timeout_ms / 1e3)) {
            FirstState::State(s) => Some(rg_core::Vector::<N>::from_fn(|i, _| s.q[i])),
            FirstState::Terminated => {
                eprintln!("rg-controller: stopped before the first joint state; nothing was published");
                return Ok(());
            }
            FirstState::TimedOut => {
                let instance = names.instance().to_string();
                return Err(NoJointState { instance, timeout_ms: c.start_timeout_ms }.into());
            }
        },
    };
    let controller = Controller::<K, O, N, M, R>::new(model, c.method, settings, start);
    let recorder = start_recorder(cfg, names, record_dir, (N, M))?;
    let granted = prepare_thread(c);
    eprintln!(
        "rg-controller: instance {} · {} · {} joints, task {}{} · {} · {} · {} Hz · start {}{}",
        names.instance(),
        cfg.scenario.name,
        N,
        M,
        if R == 0 { " (no redundancy: the objective is unused)" } else { "" },
        c.method.as_str(),
        c.mode.as_str(),
        c.rate_hz,
        if start.is_some() { "at the plant's joint state" } else { "at the scenario's posture" },
        if granted.is_empty() { String::new() } else { format!(" · {}", granted.join(", ")) }
    );
    let period = Duration::from_secs_f64(1.0 / c.rate_hz);
    let mut runner = Runner::new(controller, &settings, period, Duration::from_micros(c.spin_us), &ports)
        .with_event_poll(Duration::from_micros(c.poll_us));
    if let Some(recorder) = recorder {
        runner = runner.with_recorder(recorder);
    }
    if c.warm_up {
        runner = runner.with_warm_up();
    }
    if let Some(hook) = pass_hook {
        runner = runner.with_pass_hook(hook);
    }

    // ---- the cycle: no allocation, no lock, no panic in `pass` ----
    while runner.pass(&ports) != Pass::Stop {}
    // ---- end of the cycle ----
    runner.shut_down(&ports);
    let recordings = runner.take_recorder().map(|r| r.finish(runner.controller.fault().code()));
    summary(&runner, recordings);
    Ok(())
}

/// The black box and its writer thread (before memory is locked, so its rings are locked too);
/// `None` with `record_seconds = 0`.
fn start_recorder(
    cfg: &SystemConfig,
    names: &ServiceNames,
    dir: &std::path::Path,
    shape: (usize, usize),
) -> anyhow::Result<Option<Recorder>> {
    let c = &cfg.controller;
    if c.record_seconds <= 0.0 {
        return Ok(None);
    }
    let config_path = std::fs::canonicalize(&cfg.path).unwrap_or_else(|_| cfg.path.clone());
    let origin = Provenance {
        config_text: cfg.text.clone(),
        config_path: config_path.display().to_string(),
        instance: names.instance().to_string(),
    };
    let cycles = (c.record_seconds * c.rate_hz).ceil() as usize;
    let target = Target { dir: dir.to_path_buf(), origin, shape };
    Recorder::start(cycles, target)
        .map(Some)
        .with_context(|| format!("starting the recorder in {} (controller.record_dir)", dir.display()))
}

/// Start-up of the cycle thread: pre-fault the stack, timer slack, pinning, SCHED_FIFO,
/// `mlockall` (each refused request a warning); what was granted.
fn prepare_thread(c: &rg_config::system::ControllerConfig) -> Vec<String> {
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
    granted
}

/// The exit summary: cycles, overruns, allocations, guard trips, percentiles.
fn summary<K, O, const N: usize, const M: usize, const R: usize>(
    runner: &Runner<K, O, N, M, R>,
    recordings: Option<(u64, u64)>,
) where
    K: Kinematics<N, M> + Clone,
    O: Objective<N, K::Data> + Clone,
{
    let (clock, allocations, stats) = (runner.clock(), &runner.allocations, &runner.stats);
    eprintln!(
        "rg-controller: stopped after {} cycles · overruns {} (longest skip {}) · allocations in steady-state cycles {}, at (re)connections {} · guard trips {} · send failures {} · receive failures {}",
        runner.cycles(),
        clock.overruns(),
        clock.longest_skip(),
        allocations.steady(),
        allocations.connection(),
        runner.controller.guard_trips(),
        runner.send_failures(),
        runner.receive_failures(),
    );
    if let Some((written, failed)) = recordings {
        eprintln!("rg-controller: recordings written {written}, failed {failed}");
    }
    if let Some(seq) = allocations.first_steady_cycle() {
        eprintln!("rg-controller: first steady-state allocation in cycle {seq}");
    }
    if !stats.wakeup.is_empty() {
        eprintln!("rg-controller: wake-up lateness {}", stats.wakeup.percentiles().line_us());
    }
    eprintln!("rg-controller: compute (wake → published) {}", stats.compute.percentiles().line_us());
    eprintln!("rg-controller: phases of the cycle ({:.0} ns a stamp):", rg_rt::clock::stamp_cost_ns());
    for (name, h) in rg_ipc::messages::phase::NAMES.iter().zip(&stats.phases) {
        if !h.is_empty() {
            eprintln!("rg-controller:   {name:<10} {}", h.percentiles().line_ns());
        }
    }
    if !stats.setpoint_age.is_empty() {
        eprintln!("rg-controller: setpoint age at use {}", stats.setpoint_age.percentiles().line_us());
    }
}
