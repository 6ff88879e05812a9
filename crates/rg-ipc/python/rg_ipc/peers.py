"""What a planner and a servo driver do on the contract, in a few lines each."""
import math
import time

from .messages import LAYOUT_VERSION, JointState, setpoint
from .ports import Instance, receive_all


def monotonic_ns():
    """CLOCK_MONOTONIC in ns: the clock every stamp of the contract uses."""
    return time.clock_gettime_ns(time.CLOCK_MONOTONIC)


class Ticker:
    """A fixed-rate clock with absolute deadlines, what a driver's loop ticks on: `wait()`
    sleeps until the next deadline, one period after the last; when that is already past (the
    loop ran late) it returns at once and the deadlines start again from now, skipping the
    periods missed rather than running a burst."""

    def __init__(self, rate):
        self.period = 1.0 / rate
        self.deadline = time.monotonic()

    def wait(self):
        self.deadline += self.period
        pause = self.deadline - time.monotonic()
        if pause > 0:
            time.sleep(pause)
        else:
            self.deadline = time.monotonic()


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
        self.newest_telemetry = None  # the newest telemetry sample read (current_pose)
        self.goal = None  # the last move_to's goal (wait_reached, reset)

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
        samples = receive_all(self.telemetry)
        if samples:
            self.newest_telemetry = samples[-1]
        return samples

    # The goal API: where the arm is, a straight move to a goal, waiting for it, a reset.

    def current_pose(self, measured=False, timeout=5.0):
        """Where the end effector is, from the newest telemetry: the reference's pose (or, with
        `measured`, the newest joint state's), the task's coordinates ([x, y, z, rx, ry, rz] for
        a pose task). Waits up to `timeout` s for a first telemetry sample; None without one."""
        until = time.monotonic() + timeout
        while True:
            self.read_telemetry()
            t = self.newest_telemetry
            if t is not None and (not measured or t.pose_measured_ns > 0):
                pose = t.pose_measured if measured else t.pose_reference
                return list(pose[: t.task_dim])
            if time.monotonic() >= until:
                return None
            time.sleep(0.002)

    def move_to(self, pose, speed, rate=100.0, angular_speed=1.0):
        """Stream a straight line from where the reference stands to `pose` at `speed` (m/s for
        the translation; the rotation of a pose task turns about one axis at `angular_speed`
        rad/s), one setpoint per 1/`rate` s with the line's velocity as feed-forward, ending at
        rest on `pose`. Blocks for the line's duration. The controller's own bounds still apply."""
        start = self.current_pose()
        if start is None:
            raise RuntimeError("no telemetry from the controller: is it running on this instance?")
        pose = [float(v) for v in pose]
        if len(pose) != len(start):
            raise ValueError(f"the task has {len(start)} coordinates, the goal {len(pose)}")
        rotating = len(pose) == 6
        d = [b - a for a, b in zip(start[:3], pose[:3])] if len(pose) >= 3 else [pose[0] - start[0], pose[1] - start[1]]
        turn = _rotation_delta(start[3:], pose[3:]) if rotating else [0.0, 0.0, 0.0]
        length, angle = math.sqrt(sum(v * v for v in d)), math.sqrt(sum(v * v for v in turn))
        duration = max(length / speed, angle / angular_speed, 1.0 / rate)
        steps = max(1, math.ceil(duration * rate))
        self.goal = pose
        t0 = monotonic_ns()
        for k in range(1, steps + 1):
            s = k / steps
            target = [a + s * v for a, v in zip(start, d)]
            if rotating:
                target += _rotate(start[3:], [s * v for v in turn])
            ff = None if k == steps else [v / duration for v in d] + ([v / duration for v in turn] if rotating else [])
            self.send(target, feed_forward=ff, stamp_ns=t0 + int(k * 1e9 / rate))
            pause = (t0 + k * 1e9 / rate - monotonic_ns()) / 1e9
            if pause > 0:
                time.sleep(pause)

    def wait_reached(self, tolerance, timeout, rate=100.0, hold=1):
        """Until the measured pose is within `tolerance` of the last goal (m for the position;
        the same number in rad for a pose task's rotation) in `hold` looks in a row, sending the
        goal at `rate` meanwhile. `hold` > 1 waits for the arm to settle there, not to pass
        through (an arm catching up after a stall can overshoot and come back). True when
        reached within `timeout` s."""
        if self.goal is None:
            raise RuntimeError("no goal: call move_to first")
        until = time.monotonic() + timeout
        within = 0
        while time.monotonic() < until:
            now = self.current_pose(measured=True, timeout=0.0)
            within = within + 1 if now is not None and _pose_error(now, self.goal) <= tolerance else 0
            if within >= hold:
                return True
            self.send(self.goal)
            time.sleep(1.0 / rate)
        return False

    def reset(self):
        """Clear a latched fault (`fault_reset = "command"`): the last goal, or where the
        reference stands, with FLAG_RESET."""
        from .messages import FLAG_RESET

        target = self.goal or self.current_pose()
        return self.send(target, flags=FLAG_RESET)


def _matrix(r):
    """The rotation matrix of rotation vector `r` (Rodrigues)."""
    a = math.sqrt(sum(v * v for v in r))
    if a < 1e-12:
        return [[1.0, -r[2], r[1]], [r[2], 1.0, -r[0]], [-r[1], r[0], 1.0]]
    x, y, z = (v / a for v in r)
    c, s, t = math.cos(a), math.sin(a), 1.0 - math.cos(a)
    return [
        [c + x * x * t, x * y * t - z * s, x * z * t + y * s],
        [y * x * t + z * s, c + y * y * t, y * z * t - x * s],
        [z * x * t - y * s, z * y * t + x * s, c + z * z * t],
    ]


def _vector(m):
    """The rotation vector of rotation matrix `m` (|r| ≤ π)."""
    c = max(-1.0, min(1.0, (m[0][0] + m[1][1] + m[2][2] - 1.0) / 2.0))
    a = math.acos(c)
    w = [m[2][1] - m[1][2], m[0][2] - m[2][0], m[1][0] - m[0][1]]
    if a < 1e-9:
        return [v / 2.0 for v in w]
    if math.pi - a < 1e-3:  # near a half turn the skew part vanishes: the axis from the diagonal
        axis = [math.sqrt(max(0.0, (m[i][i] - c) / (1.0 - c))) for i in range(3)]
        k = max(range(3), key=lambda i: axis[i])
        if w[k] < 0.0:
            axis[k] = -axis[k]
        for i in range(3):
            if i != k:
                axis[i] = math.copysign(axis[i], (m[k][i] + m[i][k]) * axis[k])
        return [a * v for v in axis]
    return [a * v / (2.0 * math.sin(a)) for v in w]


def _mul(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)] for i in range(3)]


def _transpose(a):
    return [[a[j][i] for j in range(3)] for i in range(3)]


def _rotation_delta(r0, r1):
    """The rotation vector in the base frame turning `r0` into `r1`: log(R1 R0ᵀ)."""
    return _vector(_mul(_matrix(r1), _transpose(_matrix(r0))))


def _rotate(r0, w):
    """`r0` turned by rotation vector `w` (base frame): log(exp(w) R0)."""
    return _vector(_mul(_matrix(w), _matrix(r0)))


def _pose_error(now, goal):
    """The larger of the position error (m) and, for a pose, the rotation angle between them."""
    n = min(len(now), 3)
    e = math.sqrt(sum((a - b) ** 2 for a, b in zip(now[:n], goal[:n])))
    if len(now) == 6:
        turn = _rotation_delta(now[3:], goal[3:])
        e = max(e, math.sqrt(sum(v * v for v in turn)))
    return e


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
