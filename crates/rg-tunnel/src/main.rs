//! `rg-tunnel --config FILE --side controller|remote (--listen E | --connect E)`: carry a
//! controller's setpoints, references and telemetry between two hosts on iceoryx2's own tunnel
//! service with its Zenoh backend (`iceoryx2-services-tunnel`,
//! `iceoryx2-integrations-zenoh-tunnel-backend` 0.9.3). No network layer of our own.
//!
//! **Two worlds per host.** The tunnel library carries *every* service it discovers in its
//! iceoryx2 world, both ways, and opens a publisher and a subscriber on each. Pointed at the
//! controller's own services it would carry the joint-state loop and let a remote process
//! publish references to the servo driver — and it cannot even open a publisher on the
//! single-publisher reference service (that is why nothing came back when the CLI was tried:
//! each discovery failed there). So the tunnel runs in a world of its own (the domain
//! beside it: iceoryx2's file prefix `rg<domain>.t_`) holding only the three
//! carried services ([`rg_ipc::ports::Crossing`]), and this process bridges them to the real
//! ones, each in one direction only:
//!
//! | side | from | to |
//! |---|---|---|
//! | `controller` (the controller's host) | `reference`, `telemetry` | the tunnel |
//! | `controller` | the tunnel's `setpoint` | `setpoint` (+ `setpoint_ready`), re-stamped |
//! | `remote` (the planner's or operator's host) | the tunnel's `reference`, `telemetry` | `reference` (+ `reference_ready`), `telemetry` |
//! | `remote` | `setpoint` | the tunnel |
//!
//! Joint states never cross, nothing a remote host publishes reaches the servo driver, and the
//! controller sees remote setpoints from one publisher (this bridge), so its source rules hold.
//! **Clocks differ between hosts**: a remote setpoint's `stamp_ns` is replaced by its arrival
//! time on the controller's host (`CLOCK_MONOTONIC` there); the controller's interpolation delay
//! smooths the tunnel's jitter.
//!
//! Each pass: sleep `--poll-us`, let the tunnel discover (every `--discovery-ms`) and
//! propagate, copy what arrived. SIGINT/SIGTERM end it with a summary.
// Its own workspace: `.ci/run` lints it during its one build (clippy-driver as the wrapper).
#![deny(warnings, clippy::all)]
use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::{anyhow, Context as _};
use clap::{Parser, ValueEnum};
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::ZeroCopySend;
use iceoryx2_integrations_zenoh_tunnel_backend::ZenohBackend;
use iceoryx2_services_tunnel::Tunnel;
use rg_config::SystemConfig;
use rg_ipc::ports::{self, Crossing, Event, Ipc, PubSub, Services};
use rg_ipc::{ControllerTelemetry, JointReference, Setpoint};
use rg_rt::clock::monotonic_ns;

#[derive(Parser)]
#[command(
    name = "rg-tunnel",
    version,
    about = "Carry a controller's setpoints, references and telemetry between hosts"
)]
struct Cli {
    /// System configuration (its instance and domain).
    #[arg(long, default_value = "config/default.toml")]
    config: PathBuf,
    /// Override the configuration's `instance`.
    #[arg(long)]
    instance: Option<String>,
    /// Which host this is.
    #[arg(long, value_enum)]
    side: Side,
    /// Zenoh endpoint to listen on, e.g. `tcp/0.0.0.0:7447` (repeatable).
    #[arg(long)]
    listen: Vec<String>,
    /// Zenoh endpoint to connect to, e.g. `tcp/controller-host:7447` (repeatable).
    #[arg(long)]
    connect: Vec<String>,
    /// Sleep between passes, µs (the tunnel polls: this is its added latency and its CPU cost).
    #[arg(long, default_value_t = 1000)]
    poll_us: u64,
    /// How often the tunnel looks for new services, ms.
    #[arg(long, default_value_t = 100)]
    discovery_ms: u64,
}

/// Which host a tunnel serves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Side {
    /// The controller's host: references and telemetry out, setpoints in.
    Controller,
    /// A planner's or operator's host: setpoints out, references and telemetry in (read-only).
    Remote,
}

fn main() {
    let cli = Cli::parse();
    if let Err(e) = run(&cli) {
        eprintln!("rg-tunnel: error: {e:#}");
        std::process::exit(rg_config::ConfigError::exit_code(&e));
    }
}

/// One direction of the bridge: every sample `from` receives, published on `to` (then `ready`
/// notified, if any).
struct Pipe<T: core::fmt::Debug + ZeroCopySend + Copy + 'static> {
    from: Subscriber<Ipc, T, ()>,
    to: Publisher<Ipc, T, ()>,
    ready: Option<Notifier<Ipc>>,
    bridged: u64,
    failed: u64,
}

impl<T: core::fmt::Debug + ZeroCopySend + Copy + 'static> Pipe<T> {
    /// From `from` (a subscriber with `buffer` samples) to `to`, notifying `ready`; `what` names
    /// it in errors.
    fn new(from: &PubSub<T>, buffer: usize, to: &PubSub<T>, ready: Option<&Event>, what: &str) -> anyhow::Result<Self> {
        let port = |e: ports::PortError| anyhow!("{what}: {e}");
        Ok(Self {
            from: ports::subscriber(from, buffer).map_err(port)?,
            to: ports::publisher(to).map_err(port)?,
            ready: ready.map(ports::notifier).transpose().map_err(port)?,
            bridged: 0,
            failed: 0,
        })
    }

    /// Copy what arrived, each sample `edit`ed.
    fn pass(&mut self, mut edit: impl FnMut(&mut T)) {
        let mut arrived = 0;
        while let Ok(Some(sample)) = self.from.receive() {
            let mut v = *sample.payload();
            edit(&mut v);
            if ports::send(&self.to, v).is_err() {
                self.failed += 1;
            }
            arrived += 1;
        }
        self.bridged += arrived;
        if let (true, Some(n)) = (arrived > 0, &self.ready) {
            let _ = n.notify();
        }
    }
}

/// The bridge: setpoints, references and telemetry, each in its one direction for `side`.
struct Bridge {
    side: Side,
    setpoints: Pipe<Setpoint>,
    references: Pipe<JointReference>,
    telemetry: Pipe<ControllerTelemetry>,
}

fn run(cli: &Cli) -> anyhow::Result<()> {
    if cli.listen.is_empty() && cli.connect.is_empty() {
        anyhow::bail!("give --listen ENDPOINT on one host and --connect ENDPOINT on the other");
    }
    let (cfg, names) = SystemConfig::load_for(&cli.config, cli.instance.as_deref())?;
    cfg.enter_domain()?;
    rg_rt::signal::install_termination_handler().context("installing the SIGINT/SIGTERM handler")?;
    ports::quiet_logs();
    let node_name = format!("rg-tunnel.{}", names.instance());
    let local_node = ports::open_node(&node_name).context("creating the node")?;
    let local = Services::open(&local_node, &names).context("opening the services")?;
    // The tunnel's own world, beside this domain's (file prefix `rg<domain>.t_`).
    let tunnel_config = ports::world_config(&cfg.domain, "t")?;
    let far_node = ports::open_node_in(&node_name, &tunnel_config).context("creating the tunnel world's node")?;
    let far = Crossing::open(&far_node, &names).context("opening the carried services")?;
    let mut bridge = Bridge::new(cli.side, &local, &far)?;
    let zenoh = zenoh_config(cli)?;
    let mut tunnel = Tunnel::<Ipc, ZenohBackend<Ipc>>::create(&Default::default(), &tunnel_config, &zenoh)
        .map_err(|e| anyhow!("creating the tunnel: {e}"))?;
    eprintln!(
        "rg-tunnel: instance {} · side {:?} · listen {:?} · connect {:?} · poll {} µs",
        names.instance(),
        cli.side,
        cli.listen,
        cli.connect,
        cli.poll_us
    );
    let (poll, discovery) = (Duration::from_micros(cli.poll_us), Duration::from_millis(cli.discovery_ms));
    let mut discovered_at: Option<Instant> = None;
    let mut warned_at: Option<Instant> = None;
    while !rg_rt::signal::termination_requested() {
        if discovered_at.is_none_or(|t| t.elapsed() >= discovery) {
            discovered_at = Some(Instant::now());
            if let Err(e) = tunnel.discover() {
                warn_sometimes(&mut warned_at, &format!("discovery: {e}"));
            }
        }
        if let Err(e) = tunnel.propagate() {
            warn_sometimes(&mut warned_at, &format!("propagation: {e}"));
        }
        bridge.pass();
        // Samples the bridge just handed to the tunnel leave in this pass, not the next.
        if let Err(e) = tunnel.propagate() {
            warn_sometimes(&mut warned_at, &format!("propagation: {e}"));
        }
        std::thread::sleep(poll);
    }
    eprintln!(
        "rg-tunnel: stopped · bridged {} setpoints, {} references, {} telemetry samples · {} sends failed",
        bridge.setpoints.bridged,
        bridge.references.bridged,
        bridge.telemetry.bridged,
        bridge.failed()
    );
    Ok(())
}

fn warn_sometimes(last: &mut Option<Instant>, what: &str) {
    if last.is_none_or(|t| t.elapsed() > Duration::from_secs(5)) {
        *last = Some(Instant::now());
        eprintln!("rg-tunnel: warning: {what}");
    }
}

/// Peer mode, multicast scouting off, the endpoints given.
fn zenoh_config(cli: &Cli) -> anyhow::Result<zenoh::Config> {
    let mut z = zenoh::Config::default();
    let set = |z: &mut zenoh::Config, key: &str, value: String| {
        z.insert_json5(key, &value).map_err(|e| anyhow!("zenoh setting {key} = {value}: {e}"))
    };
    set(&mut z, "mode", "\"peer\"".into())?;
    set(&mut z, "scouting/multicast/enabled", "false".into())?;
    let list = |v: &[String]| format!("[{}]", v.iter().map(|e| format!("{e:?}")).collect::<Vec<_>>().join(","));
    if !cli.listen.is_empty() {
        set(&mut z, "listen/endpoints", list(&cli.listen))?;
    }
    if !cli.connect.is_empty() {
        set(&mut z, "connect/endpoints", list(&cli.connect))?;
    }
    Ok(z)
}

impl Bridge {
    /// The pipes of `side` (see the module docs).
    fn new(side: Side, local: &Services, far: &Crossing) -> anyhow::Result<Self> {
        let (set, rec) = (Services::SETPOINT_BUFFER, Services::RECORD_BUFFER);
        Ok(match side {
            Side::Controller => Bridge {
                side,
                setpoints: Pipe::new(
                    &far.setpoint,
                    set,
                    &local.setpoint,
                    Some(&local.setpoint_ready),
                    "setpoints in (both setpoint publishers of this instance may be taken)",
                )?,
                references: Pipe::new(&local.reference, rec, &far.reference, None, "references out")?,
                telemetry: Pipe::new(&local.telemetry, rec, &far.telemetry, None, "telemetry out")?,
            },
            Side::Remote => Bridge {
                side,
                setpoints: Pipe::new(&local.setpoint, set, &far.setpoint, None, "setpoints out")?,
                references: Pipe::new(
                    &far.reference,
                    rec,
                    &local.reference,
                    Some(&local.reference_ready),
                    "references in (a controller runs on this instance here: the remote side has none)",
                )?,
                telemetry: Pipe::new(&far.telemetry, rec, &local.telemetry, None, "telemetry in")?,
            },
        })
    }

    /// Copy what arrived, each kind in its one direction.
    fn pass(&mut self) {
        let restamp = self.side == Side::Controller;
        self.setpoints.pass(|sp| {
            if restamp {
                // Another host's clock means nothing here: the arrival time stands in.
                sp.stamp_ns = monotonic_ns();
            }
        });
        self.references.pass(|_| {});
        self.telemetry.pass(|_| {});
    }

    /// Sends that failed, in all pipes.
    fn failed(&self) -> u64 {
        self.setpoints.failed + self.references.failed + self.telemetry.failed
    }
}
