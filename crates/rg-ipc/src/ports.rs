//! Port set-up: the one place that fixes each service's settings, so that whichever process
//! comes first creates the service the others expect.
//!
//! Every process calls [`open_node`] (which first removes what dead nodes left behind, e.g.
//! after `kill -9`) and then [`Services::open`]. Ports are `ipc::Service` ports: single-threaded
//! (not `Send`), so create them on the thread that uses them; they take no lock per call.
//!
//! | service | payload | publishers | subscribers | buffer per subscriber | history |
//! |---|---|---|---|---|---|
//! | `rg/<i>/setpoint` | [`Setpoint`] | 3 + P | 5 + P | [`Services::SETPOINT_BUFFER`] | 1 |
//! | `rg/<i>/reference` | [`JointReference`] | **1** (one controller per instance) | 5 + P | [`Services::RECORD_BUFFER`] | 1 |
//! | `rg/<i>/state` | [`JointState`] | **1** (one plant or driver) | 5 + P | [`Services::RECORD_BUFFER`] | 1 |
//! | `rg/<i>/telemetry` | [`ControllerTelemetry`] | 1 | 5 + P | [`Services::RECORD_BUFFER`] | 0 |
//! | `rg/<i>/setpoint_ready` | event | 3 + P | 5 + P listeners | – | – |
//! | `rg/<i>/reference_ready` | event | 1 | 5 + P listeners | – | – |
//!
//! Every service holds at most 8 + P nodes. `P` is the number of foreign peers
//! ([`Capacity::peers`], `[services] peers` in a system config, 4 by default): the 5 fixed
//! subscribers are the plant or servo driver (or the controller, on `state` and `setpoint`),
//! the harness, the monitor, the tunnel and a recorder; the 3 fixed setpoint publishers the
//! planner, a second source and the tunnel. With `P = 4` the three record services' data segments take
//! 9 × 4098 samples each, about 25 MB of shared memory in all (crates/rg-ipc/README.md, "Services of instance").
//!
//! iceoryx2 opens an existing service only if it has at least the room asked for, so the
//! process that creates the services (whichever starts first) must ask for the largest `P`:
//! give every process of an instance the same `[services] peers`, and a foreign peer the same
//! number (the Python package's `Instance(..., peers=)`).
//!
//! All publish-subscribe services overwrite the oldest sample when a subscriber's buffer is
//! full (`safe_overflow`): a slow reader never blocks the controller. A reader that wants only
//! the newest sample drains its subscriber (see [`newest`]). The large buffers let a recorder
//! (the harness) survive a stall of a few seconds of its own without losing a sample.
//!
//! The events are the wake-up path: the harness notifies `setpoint_ready` after each setpoint
//! (the controller's `triggered` mode blocks on it); the controller notifies `reference_ready`
//! after each reference, so a driver or recorder can block instead of polling.
use iceoryx2::node::{Node, NodeBuilder, NodeCreationFailure, NodeListFailure};
use iceoryx2::port::listener::{Listener, ListenerCreateError};
use iceoryx2::port::notifier::{Notifier, NotifierCreateError};
use iceoryx2::port::publisher::{Publisher, PublisherCreateError};
use iceoryx2::port::subscriber::{Subscriber, SubscriberCreateError};
use iceoryx2::prelude::*;
use iceoryx2::service::builder::event::EventOpenOrCreateError;
use iceoryx2::service::builder::publish_subscribe::PublishSubscribeOpenOrCreateError;
use iceoryx2::service::port_factory::{event, publish_subscribe};

use crate::{ControllerTelemetry, JointReference, JointState, ServiceNames, Setpoint};

/// The service type of every port: inter-process, single-threaded ports.
pub type Ipc = ipc::Service;
/// A publish-subscribe service of this project.
pub type PubSub<T> = publish_subscribe::PortFactory<Ipc, T, ()>;
/// An event service of this project.
pub type Event = event::PortFactory<Ipc>;

/// Why a node could not be created.
#[derive(Debug, thiserror::Error)]
pub enum NodeError {
    /// The node name is not a valid iceoryx2 node name.
    #[error("invalid node name {0:?}")]
    Name(String),
    /// iceoryx2 refused to create the node.
    #[error("cannot create the iceoryx2 node: {0:?}")]
    Create(NodeCreationFailure),
    /// The node list could not be read during the dead-node clean-up.
    #[error("cannot list iceoryx2 nodes: {0:?}")]
    List(NodeListFailure),
}

/// Why a service could not be opened or created.
#[derive(Debug, thiserror::Error)]
pub enum ServiceError {
    /// The service name was refused.
    #[error("invalid service name {0:?}")]
    Name(String),
    /// A publish-subscribe service exists with other settings or payload, or cannot be made.
    #[error("service {service}: {source:?}")]
    PubSub {
        /// The service name.
        service: String,
        /// iceoryx2's reason.
        source: PublishSubscribeOpenOrCreateError,
    },
    /// An event service exists with other settings, or cannot be made.
    #[error("service {service}: {source:?}")]
    Event {
        /// The service name.
        service: String,
        /// iceoryx2's reason.
        source: EventOpenOrCreateError,
    },
}

/// Why a port could not be created.
#[derive(Debug, thiserror::Error)]
pub enum PortError {
    /// No publisher: usually the service's publisher limit is reached (e.g. a second
    /// controller on the same instance).
    #[error("cannot create a publisher on {service}: {source:?} (is another process already publishing there?)")]
    Publisher {
        /// The service name.
        service: String,
        /// iceoryx2's reason.
        source: PublisherCreateError,
    },
    /// No subscriber.
    #[error("cannot create a subscriber on {service}: {source:?}")]
    Subscriber {
        /// The service name.
        service: String,
        /// iceoryx2's reason.
        source: SubscriberCreateError,
    },
    /// No notifier.
    #[error("cannot create a notifier on {service}: {source:?}")]
    Notifier {
        /// The service name.
        service: String,
        /// iceoryx2's reason.
        source: NotifierCreateError,
    },
    /// No listener.
    #[error("cannot create a listener on {service}: {source:?}")]
    Listener {
        /// The service name.
        service: String,
        /// iceoryx2's reason.
        source: ListenerCreateError,
    },
}

/// iceoryx2 logs warnings and up by default, at length; keep errors only unless the
/// `IOX2_LOG_LEVEL` environment variable says otherwise (`Trace` … `Fatal`).
pub fn quiet_logs() {
    set_log_level_from_env_or(LogLevel::Error);
}

/// Remove the resources of dead nodes (processes that were killed); returns how many nodes
/// were cleaned and how many could not be.
pub fn cleanup_dead_nodes() -> (u64, u64) {
    let state = Node::<Ipc>::try_cleanup_dead_nodes(iceoryx_config());
    (state.cleanups, state.failed_cleanups)
}

static DOMAIN: std::sync::OnceLock<Config> = std::sync::OnceLock::new();

/// The longest domain name.
pub const MAX_DOMAIN: usize = 32;

/// Why a domain name is refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum DomainError {
    /// Not 1–32 ASCII letters, digits or `-`.
    #[error("{0:?}: a domain is 1 to {MAX_DOMAIN} ASCII letters, digits or '-' (or empty for iceoryx2's default)")]
    Name(String),
    /// Another domain was set before in this process.
    #[error("the domain is set once per process, before the first node (it was {0:?})")]
    AlreadySet(String),
}

/// Whether `domain` may name a domain (empty: iceoryx2's default).
pub fn check_domain(domain: &str) -> Result<(), DomainError> {
    let ok = |c: char| c.is_ascii_alphanumeric() || c == '-';
    if domain.len() <= MAX_DOMAIN && domain.chars().all(ok) {
        Ok(())
    } else {
        Err(DomainError::Name(domain.to_owned()))
    }
}

/// Put every node of this process into the iceoryx2 world `domain` ([`world_config`]), so
/// processes of different domains on one host never see each other's services (two "hosts"
/// on one machine, joined only by a tunnel). Empty: iceoryx2's own configuration. Call once,
/// before [`open_node`].
pub fn set_domain(domain: &str) -> Result<(), DomainError> {
    if domain.is_empty() {
        return Ok(());
    }
    let config = world_config(domain, "")?;
    let wanted = config.global.prefix;
    let set = DOMAIN.get_or_init(|| config);
    if set.global.prefix == wanted {
        Ok(())
    } else {
        Err(DomainError::AlreadySet(set.global.prefix.to_string()))
    }
}

/// The iceoryx2 configuration of the world of `domain` (or of the one `beside` it, see
/// [`domain_prefix`]): iceoryx2's global configuration with that file prefix.
pub fn world_config(domain: &str, beside: &str) -> Result<Config, DomainError> {
    check_domain(domain)?;
    // Reading iceoryx2's global configuration warns when no config file exists (ours use none).
    quiet_logs();
    let mut config = Config::global_config().clone();
    config.global.prefix =
        domain_prefix(domain, beside).as_str().try_into().map_err(|_| DomainError::Name(domain.to_owned()))?;
    Ok(config)
}

/// The iceoryx2 file prefix of `domain` and of a world `beside` it (`""`: the domain itself):
/// `rg<domain>_`, and `rg<domain>.<beside>_` (the tunnel's world is `beside = "t"`).
///
/// iceoryx2 lists nodes by their files' prefix and panics on a name it cannot parse, so no
/// prefix may start with another: none starts with iceoryx2's own `iox2_`, and a domain has
/// no `_` or `.` (its `_` or `.` ends it).
pub fn domain_prefix(domain: &str, beside: &str) -> String {
    if beside.is_empty() {
        format!("rg{domain}_")
    } else {
        format!("rg{domain}.{beside}_")
    }
}

/// The iceoryx2 configuration every node of this process uses ([`set_domain`]).
pub fn iceoryx_config() -> &'static Config {
    DOMAIN.get().unwrap_or_else(|| Config::global_config())
}

/// A node named `name` (e.g. `rg-controller/<instance>`), after cleaning dead nodes.
///
/// iceoryx2's own signal handling is turned off: the binaries install their own
/// SIGINT/SIGTERM flag (`rg_rt::signal`) so the cycle decides when to stop.
pub fn open_node(name: &str) -> Result<Node<Ipc>, NodeError> {
    open_node_in(name, iceoryx_config())
}

/// A node named `name` in the iceoryx2 world of `config` ([`open_node`] for this process's
/// own; another, for a bridge between two: `rg-tunnel`), after cleaning that world's dead
/// nodes.
pub fn open_node_in(name: &str, config: &Config) -> Result<Node<Ipc>, NodeError> {
    Node::<Ipc>::try_cleanup_dead_nodes(config);
    let node_name: NodeName = name.try_into().map_err(|_| NodeError::Name(name.to_owned()))?;
    NodeBuilder::new()
        .name(&node_name)
        .config(config)
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<Ipc>()
        .map_err(NodeError::Create)
}

/// The services of one instance.
#[derive(Debug)]
pub struct Services {
    /// The instance's names.
    pub names: ServiceNames,
    /// Setpoints.
    pub setpoint: PubSub<Setpoint>,
    /// Joint references.
    pub reference: PubSub<JointReference>,
    /// Joint states.
    pub state: PubSub<JointState>,
    /// Telemetry.
    pub telemetry: PubSub<ControllerTelemetry>,
    /// "A setpoint was published."
    pub setpoint_ready: Event,
    /// "A reference was published."
    pub reference_ready: Event,
    /// The room they were opened with.
    pub capacity: Capacity,
}

/// Which services [`Services::open`] works on (for messages).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Setpoint,
    Record { history: usize, max_publishers: usize },
}

/// The room every service of an instance has: the fixed roles and `peers` foreign peers (see
/// the module docs' table).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Capacity {
    /// Foreign peers beyond the fixed roles: each may subscribe to every service, publish
    /// setpoints and listen to both events.
    pub peers: usize,
}

impl Default for Capacity {
    fn default() -> Self {
        Self::DEFAULT
    }
}

impl Capacity {
    /// Subscribers every service has room for besides the peers: plant or driver (or the
    /// controller), harness, monitor, tunnel, recorder.
    pub const FIXED_SUBSCRIBERS: usize = 5;
    /// Setpoint publishers besides the peers: the planner, a second source and the tunnel.
    pub const FIXED_SETPOINT_PUBLISHERS: usize = 3;
    /// Nodes every service has room for besides the peers.
    pub const FIXED_NODES: usize = 8;
    /// The default: 4 foreign peers.
    pub const DEFAULT: Capacity = Capacity { peers: 4 };
    /// The largest `peers` a config may ask for.
    pub const MAX_PEERS: usize = 16;

    /// Subscribers per publish-subscribe service, listeners per event.
    pub const fn subscribers(&self) -> usize {
        Self::FIXED_SUBSCRIBERS + self.peers
    }

    /// Publishers of `setpoint`, notifiers of `setpoint_ready`.
    pub const fn setpoint_publishers(&self) -> usize {
        Self::FIXED_SETPOINT_PUBLISHERS + self.peers
    }

    /// Nodes per service.
    pub const fn nodes(&self) -> usize {
        Self::FIXED_NODES + self.peers
    }
}

impl Services {
    /// Buffer of each subscriber of `setpoint`.
    pub const SETPOINT_BUFFER: usize = 16;
    /// Buffer of each subscriber of `reference`, `state` and `telemetry` (4 s at 1 kHz).
    pub const RECORD_BUFFER: usize = 4096;

    /// Open (or create) every service of `names` with the default [`Capacity`].
    pub fn open(node: &Node<Ipc>, names: &ServiceNames) -> Result<Self, ServiceError> {
        Self::open_with(node, names, Capacity::DEFAULT)
    }

    /// Open (or create) every service of `names` with room for `capacity` (an existing service
    /// must have at least that room).
    pub fn open_with(node: &Node<Ipc>, names: &ServiceNames, capacity: Capacity) -> Result<Self, ServiceError> {
        let record = |history| Kind::Record { history, max_publishers: 1 };
        Ok(Self {
            setpoint: pubsub(node, names.service(crate::Topic::Setpoint), Kind::Setpoint, capacity)?,
            reference: pubsub(node, names.service(crate::Topic::Reference), record(1), capacity)?,
            state: pubsub(node, names.service(crate::Topic::State), record(1), capacity)?,
            telemetry: pubsub(node, names.service(crate::Topic::Telemetry), record(0), capacity)?,
            setpoint_ready: event(
                node,
                names.event(crate::names::EventTopic::SetpointReady),
                capacity.setpoint_publishers(),
                capacity,
            )?,
            reference_ready: event(node, names.event(crate::names::EventTopic::ReferenceReady), 1, capacity)?,
            names: names.clone(),
            capacity,
        })
    }

    /// Number of ports connected to every service, a cheap fingerprint: when it changes between
    /// two points of a cycle, a peer (re)connected in between.
    pub fn connection_fingerprint(&self) -> usize {
        let d = |a: usize, b: usize| a * 31 + b;
        let s = self.setpoint.dynamic_config();
        let r = self.reference.dynamic_config();
        let j = self.state.dynamic_config();
        let t = self.telemetry.dynamic_config();
        [
            d(s.number_of_publishers(), s.number_of_subscribers()),
            d(r.number_of_publishers(), r.number_of_subscribers()),
            d(j.number_of_publishers(), j.number_of_subscribers()),
            d(t.number_of_publishers(), t.number_of_subscribers()),
        ]
        .iter()
        .fold(0usize, |acc, v| acc.wrapping_mul(1009).wrapping_add(*v))
    }
}

/// The services a tunnel carries between hosts, in the tunnel's own iceoryx2 world (see
/// `rg-tunnel`): setpoints in, references and telemetry out. The same names, payloads and
/// settings as [`Services`] but two publishers each: the bridge's and the tunnel's own (the
/// tunnel opens a publisher and a subscriber on every service it carries).
#[derive(Debug)]
pub struct Crossing {
    /// Setpoints, toward the controller's host.
    pub setpoint: PubSub<Setpoint>,
    /// References, from the controller's host.
    pub reference: PubSub<JointReference>,
    /// Telemetry, from the controller's host.
    pub telemetry: PubSub<ControllerTelemetry>,
}

impl Crossing {
    /// Open (or create) the carried services of `names` on `node` (a node of the tunnel's world).
    pub fn open(node: &Node<Ipc>, names: &ServiceNames) -> Result<Self, ServiceError> {
        let record = |history| Kind::Record { history, max_publishers: 2 };
        let c = Capacity::DEFAULT;
        Ok(Self {
            setpoint: pubsub(node, names.service(crate::Topic::Setpoint), Kind::Setpoint, c)?,
            reference: pubsub(node, names.service(crate::Topic::Reference), record(1), c)?,
            telemetry: pubsub(node, names.service(crate::Topic::Telemetry), record(0), c)?,
        })
    }
}

fn pubsub<T: core::fmt::Debug + ZeroCopySend + 'static>(
    node: &Node<Ipc>,
    name: String,
    kind: Kind,
    capacity: Capacity,
) -> Result<PubSub<T>, ServiceError> {
    let service_name: ServiceName = name.as_str().try_into().map_err(|_| ServiceError::Name(name.clone()))?;
    let (buffer, history, max_publishers) = match kind {
        Kind::Setpoint => (Services::SETPOINT_BUFFER, 1, capacity.setpoint_publishers()),
        Kind::Record { history, max_publishers } => (Services::RECORD_BUFFER, history, max_publishers),
    };
    node.service_builder(&service_name)
        .publish_subscribe::<T>()
        .max_publishers(max_publishers)
        .max_subscribers(capacity.subscribers())
        .max_nodes(capacity.nodes())
        .history_size(history)
        .subscriber_max_buffer_size(buffer)
        .subscriber_max_borrowed_samples(2)
        .enable_safe_overflow(true)
        .open_or_create()
        .map_err(|source| ServiceError::PubSub { service: name, source })
}

fn event(node: &Node<Ipc>, name: String, max_notifiers: usize, capacity: Capacity) -> Result<Event, ServiceError> {
    let service_name: ServiceName = name.as_str().try_into().map_err(|_| ServiceError::Name(name.clone()))?;
    node.service_builder(&service_name)
        .event()
        .max_notifiers(max_notifiers)
        .max_listeners(capacity.subscribers())
        .max_nodes(capacity.nodes())
        .open_or_create()
        .map_err(|source| ServiceError::Event { service: name, source })
}

/// A publisher on `service` that may hold 2 loans.
pub fn publisher<T: core::fmt::Debug + ZeroCopySend + 'static>(
    service: &PubSub<T>,
) -> Result<Publisher<Ipc, T, ()>, PortError> {
    service
        .publisher_builder()
        .max_loaned_samples(2)
        .create()
        .map_err(|source| PortError::Publisher { service: service.name().as_str().to_owned(), source })
}

/// A subscriber on `service` with a buffer of `buffer` samples (at most the service's).
pub fn subscriber<T: core::fmt::Debug + ZeroCopySend + 'static>(
    service: &PubSub<T>,
    buffer: usize,
) -> Result<Subscriber<Ipc, T, ()>, PortError> {
    service
        .subscriber_builder()
        .buffer_size(buffer)
        .create()
        .map_err(|source| PortError::Subscriber { service: service.name().as_str().to_owned(), source })
}

/// A notifier on `service`.
pub fn notifier(service: &Event) -> Result<Notifier<Ipc>, PortError> {
    service
        .notifier_builder()
        .create()
        .map_err(|source| PortError::Notifier { service: service.name().as_str().to_owned(), source })
}

/// A listener on `service`.
pub fn listener(service: &Event) -> Result<Listener<Ipc>, PortError> {
    service
        .listener_builder()
        .create()
        .map_err(|source| PortError::Listener { service: service.name().as_str().to_owned(), source })
}

/// Wait up to `timeout` for an event on `listener`, then consume every pending event; `true`
/// when at least one arrived. Allocation-free, for the cycle: it `poll(2)`s the listener's file
/// descriptor and then drains with `try_wait_all`. (iceoryx2 0.9.3's `timed_wait_all` and
/// `timed_wait_one` format an error message on every call, one heap allocation per wait, seen
/// by `tests/alloc_free.rs`; `try_wait_all` and `blocking_wait_all` allocate nothing.)
pub fn wait_for_event(listener: &Listener<Ipc>, timeout: core::time::Duration) -> bool {
    // SAFETY: the descriptor is the listener's own, open for the listener's lifetime; poll only
    // reads it.
    let fd = unsafe { listener.file_descriptor().native_handle() };
    let mut pfd = libc::pollfd { fd, events: libc::POLLIN, revents: 0 };
    // ppoll, not poll: its timeout is a timespec, so a wait of a few hundred µs is one, not 0 or
    // a whole millisecond.
    let ts = libc::timespec {
        tv_sec: timeout.as_secs().min(i64::MAX as u64) as libc::time_t,
        tv_nsec: timeout.subsec_nanos() as libc::c_long,
    };
    // SAFETY: one valid pollfd and a valid timespec; no signal mask; EINTR and errors fall
    // through to the non-blocking drain.
    unsafe { libc::ppoll(&mut pfd, 1, &ts, core::ptr::null()) };
    let mut any = false;
    let _ = listener.try_wait_all(|_| any = true);
    any
}

/// [`wait_for_event`] after busy-polling the listener for up to `spin` (`try_wait_all` in a
/// loop, allocation-free): the opt-in low-latency wait for a core of its own. A notification
/// that arrives within `spin` is seen without the scheduler's wake-up; after `spin` the thread
/// blocks as usual. `spin = 0` is exactly [`wait_for_event`].
pub fn wait_for_event_polling(
    listener: &Listener<Ipc>,
    spin: core::time::Duration,
    timeout: core::time::Duration,
) -> bool {
    if !spin.is_zero() {
        let until = std::time::Instant::now() + spin;
        loop {
            let mut any = false;
            let _ = listener.try_wait_all(|_| any = true);
            if any {
                return true;
            }
            if std::time::Instant::now() >= until {
                break;
            }
            core::hint::spin_loop();
        }
    }
    wait_for_event(listener, timeout)
}

/// The newest sample of `service` at start-up, if the service has a publisher: polls `subscriber`
/// for up to `timeout` (a late-joining subscriber gets the history sample, or the publisher's
/// next one). `None` at once when nobody publishes. For start-up only: it sleeps.
pub fn first_sample<T: core::fmt::Debug + ZeroCopySend + Copy + 'static>(
    service: &PubSub<T>,
    subscriber: &Subscriber<Ipc, T, ()>,
    timeout: std::time::Duration,
) -> Option<T> {
    if service.dynamic_config().number_of_publishers() == 0 {
        return None;
    }
    let until = std::time::Instant::now() + timeout;
    loop {
        if let Some(v) = newest(subscriber) {
            return Some(v);
        }
        if std::time::Instant::now() >= until {
            return None;
        }
        std::thread::sleep(std::time::Duration::from_millis(1));
    }
}

/// Drain `subscriber` and copy out the newest sample, if any arrived. Allocation-free; a
/// receive error counts as "nothing new".
#[inline]
pub fn newest<T: core::fmt::Debug + ZeroCopySend + Copy + 'static>(subscriber: &Subscriber<Ipc, T, ()>) -> Option<T> {
    newest_with_origin(subscriber).newest.map(|(v, _)| v)
}

/// What draining a subscriber took: the newest sample with the unique id of the publisher that
/// sent it (a new id means a new peer: iceoryx2 mapped its data segment while receiving), and
/// whether a receive failed (the drain stops at the failure; the samples before it count).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Drained<T> {
    /// The newest sample and its publisher's id, if any arrived.
    pub newest: Option<(T, u128)>,
    /// A receive returned an error.
    pub failed: bool,
}

/// Drain `subscriber`: [`newest`] with its publisher, and the receive error it met, if any, for
/// the caller to count. Allocates nothing in steady state.
pub fn newest_with_origin<T: core::fmt::Debug + ZeroCopySend + Copy + 'static>(
    subscriber: &Subscriber<Ipc, T, ()>,
) -> Drained<T> {
    let mut newest = None;
    loop {
        match subscriber.receive() {
            Ok(Some(sample)) => newest = Some((*sample.payload(), sample.header().publisher_id().value())),
            Ok(None) => return Drained { newest, failed: false },
            Err(_) => return Drained { newest, failed: true },
        }
    }
}

/// Why a message was not published.
#[derive(Debug, Clone, Copy, thiserror::Error)]
pub enum SendError {
    /// No sample could be loaned (all loaned, or the segment is exhausted).
    #[error("loan failed: {0:?}")]
    Loan(iceoryx2::port::LoanError),
    /// The loaned sample could not be delivered.
    #[error("send failed: {0:?}")]
    Send(iceoryx2::port::SendError),
}

/// Publish `value` by loan → write → send (the path that allocates nothing in iceoryx2 0.9.3);
/// returns the number of subscribers reached.
#[inline]
pub fn send<T: core::fmt::Debug + ZeroCopySend + Copy + 'static>(
    publisher: &Publisher<Ipc, T, ()>,
    value: T,
) -> Result<usize, SendError> {
    let sample = publisher.loan_uninit().map_err(SendError::Loan)?;
    let sample = sample.write_payload(value);
    sample.send().map_err(SendError::Send)
}

#[cfg(test)]
mod tests {
    /// iceoryx2 panics listing nodes whose file name it cannot parse after its prefix: no
    /// domain's prefix (nor the tunnel world's beside it) may start with another's or with
    /// iceoryx2's own `iox2_`.
    #[test]
    fn no_domain_prefix_starts_with_another() {
        let domains = ["", "a", "a1", "a-b", "ab", "t", "b12"];
        let mut prefixes = vec!["iox2_".to_string()];
        for d in domains {
            if !d.is_empty() {
                prefixes.push(domain_prefix(d, ""));
            }
            prefixes.push(domain_prefix(d, "t"));
        }
        for (i, a) in prefixes.iter().enumerate() {
            for (k, b) in prefixes.iter().enumerate() {
                assert!(i == k || !b.starts_with(a.as_str()), "{b} starts with {a}");
            }
        }
        for bad in ["a_b", "a.b", "a b", &"x".repeat(MAX_DOMAIN + 1)] {
            assert!(check_domain(bad).is_err(), "{bad}");
        }
        assert!(check_domain("").is_ok() && check_domain("host-2").is_ok());
    }

    use super::*;

    #[test]
    fn a_reference_round_trips_through_shared_memory() {
        let names = ServiceNames::new(&format!("test_ports_{}", std::process::id())).expect("name");
        let node = open_node("rg-ipc-test").expect("node");
        let services = Services::open(&node, &names).expect("services");
        let sub = subscriber(&services.reference, 8).expect("subscriber");
        let publ = publisher(&services.reference).expect("publisher");
        // A second publisher on the reference service is refused: one controller per instance.
        assert!(matches!(publisher(&services.reference), Err(PortError::Publisher { .. })));
        for seq in 1..=3 {
            let r = JointReference { seq, ..JointReference::default() };
            send(&publ, r).expect("send");
        }
        let mut seen = vec![];
        while let Ok(Some(s)) = sub.receive() {
            seen.push(s.seq);
        }
        assert_eq!(seen, [1, 2, 3]);
        send(&publ, JointReference { seq: 4, ..JointReference::default() }).expect("send");
        send(&publ, JointReference { seq: 5, ..JointReference::default() }).expect("send");
        assert_eq!(newest(&sub).map(|r| r.seq), Some(5));
        assert_eq!(newest(&sub), None);
        let l = listener(&services.reference_ready).expect("listener");
        let n = notifier(&services.reference_ready).expect("notifier");
        n.notify().expect("notify");
        let mut ids = 0;
        l.timed_wait_all(|_| ids += 1, core::time::Duration::from_millis(100)).expect("wait");
        assert_eq!(ids, 1);
    }
}
