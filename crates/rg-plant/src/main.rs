//! `rg-plant --config FILE`: the loopback plant. At the plant's rate it takes the newest joint
//! reference, advances the servo model one period and publishes the joint state, with the
//! reference it reflects and when that reference was taken in. It starts at the running
//! controller's newest reference if there is one (an emulated robot does not move when its
//! driver restarts), else at the scenario's start posture, and holds that until a reference
//! arrives. Exit 2 on a bad configuration; SIGINT/SIGTERM: exit 0.
use std::path::PathBuf;
use std::time::Duration;

use anyhow::Context as _;
use clap::Parser;
use rg_config::{ConfigError, SystemConfig};
use rg_ipc::messages::drive_status;
use rg_ipc::ports::{self, Services};
use rg_ipc::{JointState, LAYOUT_VERSION};
use rg_plant::Servo;
use rg_rt::clock::PeriodicClock;

#[derive(Parser)]
#[command(name = "rg-plant", version, about = "Loopback robot plant over iceoryx2")]
struct Cli {
    /// System configuration file (the `[plant]` table and the scenario's arm).
    #[arg(long, default_value = "config/default.toml")]
    config: PathBuf,
    /// Override the configuration's `instance`.
    #[arg(long)]
    instance: Option<String>,
}

fn main() {
    let cli = Cli::parse();
    if let Err(e) = run(&cli) {
        eprintln!("rg-plant: error: {e:#}");
        std::process::exit(ConfigError::exit_code(&e));
    }
}

fn run(cli: &Cli) -> anyhow::Result<()> {
    let (cfg, names) = SystemConfig::load_for(&cli.config, cli.instance.as_deref())?;
    if cfg.plant.model == rg_config::system::PlantModel::Mujoco {
        anyhow::bail!(
            "{}: plant.model = \"mujoco\" is the MuJoCo plant (crates/rg-plant/python/mujoco_plant.py), which `rg-harness run` starts; rg-plant emulates \"ideal\" and \"servo\"",
            cfg.path.display()
        );
    }
    cfg.enter_domain()?;
    rg_rt::signal::install_termination_handler().context("installing the SIGINT/SIGTERM handler")?;
    ports::quiet_logs();
    let _ = rg_rt::sched::set_timer_slack_ns(1);
    let node = ports::open_node(&format!("rg-plant.{}", names.instance())).context("creating the node")?;
    let services = Services::open_with(&node, &names, cfg.capacity()).context("opening the services")?;
    let reference_sub = ports::subscriber(&services.reference, 4)?;
    let state_pub =
        ports::publisher(&services.state).context("another plant or servo driver seems to publish on this instance")?;
    let n = cfg.scenario.joints();
    let resumed = ports::first_sample(&services.reference, &reference_sub, Duration::from_millis(200)).filter(|r| {
        r.layout_version == LAYOUT_VERSION && r.joint_count as usize == n && r.q_ref[..n].iter().all(|v| v.is_finite())
    });
    let start = match &resumed {
        Some(r) => r.q_ref[..n].to_vec(),
        None => cfg.scenario.start_rad(),
    };
    let model = cfg.scenario.evaluator()?;
    let (_, _, velocity) = model.bounds();
    let acceleration = match &cfg.scenario.arm {
        rg_config::scenario::Arm::Chain(c) => c.model.acceleration.clone().unwrap_or_default(),
        rg_config::scenario::Arm::Planar(_) => Vec::new(),
    };
    let mut servo = Servo::new(&cfg.plant, &start).with_joint_limits(&velocity, &acceleration);
    eprintln!(
        "rg-plant: instance {} · {} · {n} joints · {:?} · {} Hz · start {}",
        names.instance(),
        cfg.scenario.name,
        cfg.plant.model,
        cfg.plant.rate_hz,
        if resumed.is_some() { "at the controller's newest reference" } else { "at the scenario's posture" }
    );

    let mut clock = PeriodicClock::new(Duration::from_secs_f64(1.0 / cfg.plant.rate_hz));
    let mut state = JointState { joint_count: n as u32, ..JointState::default() };
    let mut refused: u64 = 0;
    let mut target = *servo.q();
    while !rg_rt::signal::termination_requested() {
        let tick = clock.wait();
        state.status = 0;
        match ports::newest(&reference_sub) {
            Some(r)
                if r.layout_version == LAYOUT_VERSION
                    && r.joint_count as usize == n
                    && r.q_ref[..n].iter().all(|v| v.is_finite()) =>
            {
                target = r.q_ref;
                state.reference_seq = r.seq;
                state.reference_received_ns = tick.woke_ns;
            }
            Some(_) => {
                refused += 1;
                // The newest reference was refused (layout, count or non-finite).
                state.status = drive_status::REFERENCE_REFUSED;
            }
            None => {}
        }
        // Without a new reference the servo keeps tracking the last one.
        servo.tick(&target);
        state.seq += 1;
        state.stamp_ns = rg_rt::clock::monotonic_ns();
        state.q = *servo.q();
        let _ = ports::send(&state_pub, state);
    }
    eprintln!(
        "rg-plant: stopped after {} ticks · overruns {} · refused references {refused}",
        state.seq,
        clock.overruns()
    );
    Ok(())
}
