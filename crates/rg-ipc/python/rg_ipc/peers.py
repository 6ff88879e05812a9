"""What a planner and a servo driver do on the contract, in a few lines each."""
import time

from .messages import LAYOUT_VERSION, JointState, setpoint
from .ports import Instance, receive_all


def monotonic_ns():
    """CLOCK_MONOTONIC in ns: the clock every stamp of the contract uses."""
    return time.clock_gettime_ns(time.CLOCK_MONOTONIC)


class SetpointStream:
    """A setpoint publisher: `send(target, feed_forward=None)` stamps and numbers each setpoint
    (seq from 1, stamp = the time the target is for, default now) and notifies setpoint_ready.
    `release()` hands command over (FLAG_RELEASE). Also reads references and telemetry."""

    def __init__(self, instance, source_id=0):
        self.io = instance if isinstance(instance, Instance) else Instance(instance)
        self.publisher = self.io.publisher("setpoint")
        self.ready = self.io.notifier("setpoint_ready")
        self.references = self.io.subscriber("reference")
        self.telemetry = self.io.subscriber("telemetry")
        self.seq = 0
        self.source_id = source_id

    def send(self, target, feed_forward=None, stamp_ns=None, flags=0):
        self.seq += 1
        sp = setpoint(self.seq, stamp_ns or monotonic_ns(), target, feed_forward, flags, self.source_id)
        self.publisher.send_copy(sp)
        self.ready.notify()
        return sp

    def release(self, target):
        from .messages import FLAG_RELEASE

        return self.send(target, flags=FLAG_RELEASE)

    def read_references(self):
        return receive_all(self.references)

    def read_telemetry(self):
        return receive_all(self.telemetry)


class ServoDriver:
    """A joint-state publisher that follows the references: `step(q, status=0)` publishes the
    measured joints; `newest_reference()` drains the reference subscriber (every reference is
    kept in `received` when `keep` is set)."""

    def __init__(self, instance, joints, keep=False):
        self.io = instance if isinstance(instance, Instance) else Instance(instance)
        self.publisher = self.io.publisher("state")
        self.references = self.io.subscriber("reference")
        self.joints = joints
        self.seq = 0
        self.last = None
        self.last_received_ns = 0
        self.keep = keep
        self.received = []

    def newest_reference(self):
        refs = receive_all(self.references)
        if refs:
            self.last = refs[-1]
            self.last_received_ns = monotonic_ns()
            if self.keep:
                self.received.extend(refs)
        return self.last

    def step(self, q, status=0):
        self.seq += 1
        st = JointState(layout_version=LAYOUT_VERSION, joint_count=self.joints, seq=self.seq, stamp_ns=monotonic_ns())
        for i, v in enumerate(q[: self.joints]):
            st.q[i] = v
        st.status = status
        if self.last is not None:
            st.reference_seq = self.last.seq
            st.reference_received_ns = self.last_received_ns
        self.publisher.send_copy(st)
        return st
