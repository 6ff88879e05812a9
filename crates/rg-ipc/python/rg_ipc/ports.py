"""The services of one instance with exactly the settings of crates/rg-ipc/src/ports.rs (a
peer that opens a service with other settings is refused by iceoryx2), and the ports a Python
planner or servo driver needs.

| service | payload | publishers | subscribers | buffer | history |
|---|---|---|---|---|---|
| rg/<i>/setpoint | Setpoint | 3 + P | 5 + P | 16 | 1 |
| rg/<i>/reference | JointReference | 1 (the controller) | 5 + P | 4096 | 1 |
| rg/<i>/state | JointState | 1 (one plant or driver) | 5 + P | 4096 | 1 |
| rg/<i>/telemetry | ControllerTelemetry | 1 | 5 + P | 4096 | 0 |
| rg/<i>/setpoint_ready | event | 3 + P notifiers | 5 + P listeners | - | - |
| rg/<i>/reference_ready | event | 1 notifier | 5 + P listeners | - | - |

P is the number of foreign peers (`peers`, the system config's `[services] peers`, 4 by
default). Every service: at most 8 + P nodes; publish-subscribe: 2 borrowed samples per
subscriber, safe overflow on. iceoryx2 opens an existing service only if it has at least the
room asked for, so pass the instance's `peers` (the first process creates the services). See
crates/rg-ipc/README.md, "Services of instance `<i>`".
"""
import ctypes

import iceoryx2 as iox2

from .messages import ControllerTelemetry, JointReference, JointState, Setpoint

SETPOINT_BUFFER = 16
RECORD_BUFFER = 4096
# rg_ipc::ports::Capacity: the fixed roles, and the default number of foreign peers.
FIXED_SUBSCRIBERS = 5
FIXED_SETPOINT_PUBLISHERS = 3
FIXED_NODES = 8
DEFAULT_PEERS = 4

# topic: (payload, publishers given P, subscriber buffer, history)
_PUBSUB = {
    "setpoint": (Setpoint, lambda peers: FIXED_SETPOINT_PUBLISHERS + peers, SETPOINT_BUFFER, 1),
    "reference": (JointReference, lambda peers: 1, RECORD_BUFFER, 1),
    "state": (JointState, lambda peers: 1, RECORD_BUFFER, 1),
    "telemetry": (ControllerTelemetry, lambda peers: 1, RECORD_BUFFER, 0),
}
# topic: notifiers given P
_EVENTS = {"setpoint_ready": lambda peers: FIXED_SETPOINT_PUBLISHERS + peers, "reference_ready": lambda peers: 1}


class Instance:
    """The services rg/<instance>/… opened (or created) with the contract's settings."""

    def __init__(self, instance, node_name=None, peers=DEFAULT_PEERS):
        iox2.set_log_level_from_env_or(iox2.LogLevel.Error)
        self.instance = instance
        builder = iox2.NodeBuilder.new()
        if node_name:
            builder = builder.name(iox2.NodeName.new(node_name))
        self.node = builder.create(iox2.ServiceType.Ipc)
        self.services = {}
        subscribers, nodes = FIXED_SUBSCRIBERS + peers, FIXED_NODES + peers
        for topic, (payload, publishers, buffer, history) in _PUBSUB.items():
            self.services[topic] = (
                self.node.service_builder(iox2.ServiceName.new(f"rg/{instance}/{topic}"))
                .publish_subscribe(payload)
                .max_publishers(publishers(peers))
                .max_subscribers(subscribers)
                .max_nodes(nodes)
                .history_size(history)
                .subscriber_max_buffer_size(buffer)
                .subscriber_max_borrowed_samples(2)
                .enable_safe_overflow(True)
                .open_or_create()
            )
        for topic, notifiers in _EVENTS.items():
            self.services[topic] = (
                self.node.service_builder(iox2.ServiceName.new(f"rg/{instance}/{topic}"))
                .event()
                .max_notifiers(notifiers(peers))
                .max_listeners(subscribers)
                .max_nodes(nodes)
                .open_or_create()
            )

    def publisher(self, topic):
        """A publisher on `topic` (2 loans, as the Rust peers)."""
        return self.services[topic].publisher_builder().max_loaned_samples(2).create()

    def subscriber(self, topic, buffer=None):
        """A subscriber on `topic` with a buffer of `buffer` samples (default: the service's)."""
        size = buffer or _PUBSUB[topic][2]
        return self.services[topic].subscriber_builder().buffer_size(size).create()

    def notifier(self, topic):
        return self.services[topic].notifier_builder().create()

    def listener(self, topic):
        return self.services[topic].listener_builder().create()


def receive_all(subscriber):
    """Every sample waiting on `subscriber`, copied out, oldest first."""
    out = []
    while True:
        sample = subscriber.receive()
        if sample is None:
            return out
        value = sample.payload().contents
        copy = type(value)()
        ctypes.memmove(ctypes.byref(copy), ctypes.byref(value), ctypes.sizeof(value))
        out.append(copy)
        sample.delete()
