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
use iceoryx2_integrations_zenoh_tunnel_backend::ZenohBackend;
use iceoryx2_services_tunnel::Tunnel;
use rg_config::SystemConfig;
use rg_ipc::ports::{self, Crossing, Ipc, Services};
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

/// The bridge's ports: the real services of this host and the carried ones.
struct Bridge {
    side: Side,
    local_setpoint_pub: Option<Publisher<Ipc, Setpoint, ()>>,
    local_setpoint_sub: Option<Subscriber<Ipc, Setpoint, ()>>,
    setpoint_ready: Option<Notifier<Ipc>>,
    local_reference_sub: Option<Subscriber<Ipc, JointReference, ()>>,
    local_reference_pub: Option<Publisher<Ipc, JointReference, ()>>,
    reference_ready: Option<Notifier<Ipc>>,
    local_telemetry_sub: Option<Subscriber<Ipc, ControllerTelemetry, ()>>,
    local_telemetry_pub: Option<Publisher<Ipc, ControllerTelemetry, ()>>,
    far_setpoint_pub: Option<Publisher<Ipc, Setpoint, ()>>,
    far_setpoint_sub: Option<Subscriber<Ipc, Setpoint, ()>>,
    far_reference_pub: Option<Publisher<Ipc, JointReference, ()>>,
    far_reference_sub: Option<Subscriber<Ipc, JointReference, ()>>,
    far_telemetry_pub: Option<Publisher<Ipc, ControllerTelemetry, ()>>,
    far_telemetry_sub: Option<Subscriber<Ipc, ControllerTelemetry, ()>>,
    counts: Counts,
}

/// Messages bridged, per kind.
#[derive(Debug, Default)]
struct Counts {
    setpoints: u64,
    references: u64,
    telemetry: u64,
    failed: u64,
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
    let c = &bridge.counts;
    eprintln!(
        "rg-tunnel: stopped · bridged {} setpoints, {} references, {} telemetry samples · {} sends failed",
        c.setpoints, c.references, c.telemetry, c.failed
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
    /// The ports of `side` (see the module docs).
    fn new(side: Side, local: &Services, far: &Crossing) -> anyhow::Result<Self> {
        let controller = side == Side::Controller;
        let mut b = Bridge {
            side,
            local_setpoint_pub: None,
            local_setpoint_sub: None,
            setpoint_ready: None,
            local_reference_sub: None,
            local_reference_pub: None,
            reference_ready: None,
            local_telemetry_sub: None,
            local_telemetry_pub: None,
            far_setpoint_pub: None,
            far_setpoint_sub: None,
            far_reference_pub: None,
            far_reference_sub: None,
            far_telemetry_pub: None,
            far_telemetry_sub: None,
            counts: Counts::default(),
        };
        let ctx = |what: &'static str| move |e: ports::PortError| anyhow!("{what}: {e}");
        if controller {
            b.far_setpoint_sub =
                Some(ports::subscriber(&far.setpoint, Services::SETPOINT_BUFFER).map_err(ctx("setpoints in"))?);
            b.local_setpoint_pub = Some(
                ports::publisher(&local.setpoint)
                    .map_err(ctx("setpoints (both setpoint publishers of this instance are taken)"))?,
            );
            b.setpoint_ready = Some(ports::notifier(&local.setpoint_ready).map_err(ctx("setpoint_ready"))?);
            b.local_reference_sub =
                Some(ports::subscriber(&local.reference, Services::RECORD_BUFFER).map_err(ctx("references"))?);
            b.far_reference_pub = Some(ports::publisher(&far.reference).map_err(ctx("references out"))?);
            b.local_telemetry_sub =
                Some(ports::subscriber(&local.telemetry, Services::RECORD_BUFFER).map_err(ctx("telemetry"))?);
            b.far_telemetry_pub = Some(ports::publisher(&far.telemetry).map_err(ctx("telemetry out"))?);
        } else {
            b.local_setpoint_sub =
                Some(ports::subscriber(&local.setpoint, Services::SETPOINT_BUFFER).map_err(ctx("setpoints"))?);
            b.far_setpoint_pub = Some(ports::publisher(&far.setpoint).map_err(ctx("setpoints out"))?);
            b.far_reference_sub =
                Some(ports::subscriber(&far.reference, Services::RECORD_BUFFER).map_err(ctx("references in"))?);
            b.local_reference_pub = Some(
                ports::publisher(&local.reference)
                    .map_err(ctx("references (a controller runs on this instance here: the remote side has none)"))?,
            );
            b.reference_ready = Some(ports::notifier(&local.reference_ready).map_err(ctx("reference_ready"))?);
            b.far_telemetry_sub =
                Some(ports::subscriber(&far.telemetry, Services::RECORD_BUFFER).map_err(ctx("telemetry in"))?);
            b.local_telemetry_pub = Some(ports::publisher(&local.telemetry).map_err(ctx("telemetry"))?);
        }
        Ok(b)
    }

    /// Copy what arrived, each kind in its one direction.
    fn pass(&mut self) {
        let c = &mut self.counts;
        match self.side {
            Side::Controller => {
                let arrived = copy(&self.far_setpoint_sub, &self.local_setpoint_pub, c, |sp: &mut Setpoint| {
                    // Another host's clock means nothing here: the arrival time stands in.
                    sp.stamp_ns = monotonic_ns();
                });
                c.setpoints += arrived;
                if arrived > 0 {
                    if let Some(n) = &self.setpoint_ready {
                        let _ = n.notify();
                    }
                }
                let references = copy(&self.local_reference_sub, &self.far_reference_pub, c, |_| {});
                let telemetry = copy(&self.local_telemetry_sub, &self.far_telemetry_pub, c, |_| {});
                c.references += references;
                c.telemetry += telemetry;
            }
            Side::Remote => {
                let setpoints = copy(&self.local_setpoint_sub, &self.far_setpoint_pub, c, |_| {});
                c.setpoints += setpoints;
                let arrived = copy(&self.far_reference_sub, &self.local_reference_pub, c, |_| {});
                c.references += arrived;
                if arrived > 0 {
                    if let Some(n) = &self.reference_ready {
                        let _ = n.notify();
                    }
                }
                let telemetry = copy(&self.far_telemetry_sub, &self.local_telemetry_pub, c, |_| {});
                c.telemetry += telemetry;
            }
        }
    }
}

/// Every sample `from` received, `edit`ed, published on `to`; how many.
fn copy<T: core::fmt::Debug + iceoryx2::prelude::ZeroCopySend + Copy + 'static>(
    from: &Option<Subscriber<Ipc, T, ()>>,
    to: &Option<Publisher<Ipc, T, ()>>,
    counts: &mut Counts,
    mut edit: impl FnMut(&mut T),
) -> u64 {
    let (Some(from), Some(to)) = (from, to) else { return 0 };
    let mut n = 0;
    while let Ok(Some(sample)) = from.receive() {
        let mut v = *sample.payload();
        edit(&mut v);
        if ports::send(to, v).is_err() {
            counts.failed += 1;
        }
        n += 1;
    }
    n
}
