//! `rg-controller --config FILE`: the fixed-rate (or setpoint-triggered) controller process.
//!
//! Start-up (allocation allowed): load and check the configuration (exit 2 on a bad file,
//! before any shared memory is created), clean dead iceoryx2 nodes, create the node and the
//! ports, take the start posture (the running plant's newest joint state if there is one, so a
//! restarted controller continues from where the robot is; else the scenario's), build the
//! resolver, preallocate histograms, pre-fault the stack, pin, raise the priority, lock memory.
//! Then the loop, `rg_controller::runner::Runner::pass` until SIGINT/SIGTERM — the same code
//! `tests/alloc_free.rs` counts allocations around — which allocates nothing in steady state.
//!
//! **Allocations.** The global allocator counts per thread; the runner sorts each cycle's
//! allocations into connection and steady-state ones (see `rg_controller::runner`). Both are
//! in the telemetry and the exit summary.
//!
//! SIGINT/SIGTERM: the cycle in progress finishes, a final reference and telemetry with the
//! `SHUTDOWN` bit are published, a summary is printed, exit code 0.
use std::path::PathBuf;
use std::time::Duration;

use anyhow::Context as _;
use clap::Parser;
use rg_config::model::{Model, ModelVisitor};
use rg_config::{ConfigError, SystemConfig};
use rg_controller::runner::{ControllerPorts, Pass, Runner};
use rg_core::kinematics::Kinematics;
use rg_core::objective::Objective;
use rg_cycle::cycle::{Controller, Settings};
use rg_ipc::ports::{self, Services};
use rg_ipc::ServiceNames;
use rg_rt::alloc_counter::CountingAllocator;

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
    let ports = ControllerPorts::new(services, c.mode)
        .context("another rg-controller seems to run on this instance (one controller per instance)")?;
    let settings = Settings::new(c, cfg.alpha());
    // A running plant or servo driver tells where the robot is: start there.
    let start = ports
        .first_state(Duration::from_millis(200))
        .filter(|s| s.layout_version == rg_ipc::LAYOUT_VERSION && s.joint_count as usize == N)
        .map(|s| rg_core::Vector::<N>::from_fn(|i, _| s.q[i]));
    let controller = Controller::<K, O, N, M, R>::new(model, c.method, settings, start);
    let granted = prepare_thread(c);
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
    let mut runner = Runner::new(controller, &settings, period, Duration::from_micros(c.spin_us), &ports)
        .with_event_poll(Duration::from_micros(c.poll_us));

    // ---- the cycle: no allocation, no lock, no panic in `pass` ----
    while runner.pass(&ports) != Pass::Stop {}
    // ---- end of the cycle ----
    runner.shut_down(&ports);
    summary(&runner);
    Ok(())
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
fn summary<K, O, const N: usize, const M: usize, const R: usize>(runner: &Runner<K, O, N, M, R>)
where
    K: Kinematics<N, M>,
    O: Objective<N>,
{
    let (clock, allocations, stats) = (runner.clock(), &runner.allocations, &runner.stats);
    eprintln!(
        "rg-controller: stopped after {} cycles · overruns {} (longest skip {}) · allocations in steady-state cycles {}, at (re)connections {} · guard trips {} · send failures {}",
        runner.cycles(),
        clock.overruns(),
        clock.longest_skip(),
        allocations.steady(),
        allocations.connection(),
        runner.controller.guard_trips(),
        runner.send_failures(),
    );
    if let Some(seq) = allocations.first_steady_cycle() {
        eprintln!("rg-controller: first steady-state allocation in cycle {seq}");
    }
    if !stats.wakeup.is_empty() {
        eprintln!("rg-controller: wake-up lateness {}", stats.wakeup.percentiles().line_us());
    }
    eprintln!("rg-controller: compute (wake → published) {}", stats.compute.percentiles().line_us());
    if !stats.setpoint_age.is_empty() {
        eprintln!("rg-controller: setpoint age at use {}", stats.setpoint_age.percentiles().line_us());
    }
}
