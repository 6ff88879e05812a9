"""The services of one instance with exactly the settings of crates/rg-ipc/src/ports.rs (a
peer that opens a service with other settings is refused by iceoryx2), and the ports a Python
planner or servo driver needs.

| service | payload | publishers | subscribers | buffer | history |
|---|---|---|---|---|---|
| rg/<i>/setpoint | Setpoint | 2 | 4 | 16 | 1 |
| rg/<i>/reference | JointReference | 1 (the controller) | 4 | 4096 | 1 |
| rg/<i>/state | JointState | 1 (one plant or driver) | 4 | 4096 | 1 |
| rg/<i>/telemetry | ControllerTelemetry | 1 | 4 | 4096 | 0 |
| rg/<i>/setpoint_ready | event | 2 notifiers | 4 listeners | - | - |
| rg/<i>/reference_ready | event | 1 notifier | 4 listeners | - | - |

Every publish-subscribe service: at most 16 nodes, 2 borrowed samples per subscriber, safe
overflow on. Events: at most 16 nodes. See the README section "Peers in other languages".
"""
import ctypes

import iceoryx2 as iox2

from .messages import ControllerTelemetry, JointReference, JointState, Setpoint

SETPOINT_BUFFER = 16
RECORD_BUFFER = 4096
MAX_SUBSCRIBERS = 4
MAX_NODES = 16
MAX_LISTENERS = 4

_PUBSUB = {
    "setpoint": (Setpoint, 2, SETPOINT_BUFFER, 1),
    "reference": (JointReference, 1, RECORD_BUFFER, 1),
    "state": (JointState, 1, RECORD_BUFFER, 1),
    "telemetry": (ControllerTelemetry, 1, RECORD_BUFFER, 0),
}
_EVENTS = {"setpoint_ready": 2, "reference_ready": 1}


class Instance:
    """The services rg/<instance>/… opened (or created) with the contract's settings."""

    def __init__(self, instance, node_name=None):
        iox2.set_log_level_from_env_or(iox2.LogLevel.Error)
        self.instance = instance
        builder = iox2.NodeBuilder.new()
        if node_name:
            builder = builder.name(iox2.NodeName.new(node_name))
        self.node = builder.create(iox2.ServiceType.Ipc)
        self.services = {}
        for topic, (payload, publishers, buffer, history) in _PUBSUB.items():
            self.services[topic] = (
                self.node.service_builder(iox2.ServiceName.new(f"rg/{instance}/{topic}"))
                .publish_subscribe(payload)
                .max_publishers(publishers)
                .max_subscribers(MAX_SUBSCRIBERS)
                .max_nodes(MAX_NODES)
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
                .max_notifiers(notifiers)
                .max_listeners(MAX_LISTENERS)
                .max_nodes(MAX_NODES)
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
