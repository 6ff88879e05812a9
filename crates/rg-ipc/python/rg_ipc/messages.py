"""The four messages of the contract as ctypes structures, byte for byte the Rust
`#[repr(C)]` types of crates/rg-ipc/src/messages.rs (whose documentation is the reference:
units, frames, counts, sequence numbers), and its constants.

Each structure's `type_name()` is the Rust `#[type_name]`, which iceoryx2 matches; the test
`tests/python_peer.rs` compares every offset and size with Rust's `offset_of!`.
"""
import ctypes

LAYOUT_VERSION = 6
MAX_JOINTS = 8
MAX_TASK = 6
# The phases of a controller cycle, in the order they run: the names of
# ControllerTelemetry.phase_ns's entries (TELEMETRY and RECORD are the previous cycle's).
PHASES = ["setpoints", "state", "target", "step", "limits", "publish", "histograms", "telemetry", "record"]


class Status:
    """Bits of JointReference.status and ControllerTelemetry.status."""

    OK = 0
    NO_SETPOINT = 1 << 0
    STALE = 1 << 1
    SETPOINT_REJECTED = 1 << 2
    DEGENERATE = 1 << 3
    VELOCITY_LIMITED = 1 << 4
    POSITION_CLAMPED = 1 << 5
    PLANT_LOST = 1 << 6
    GUARD_TRIPPED = 1 << 7
    OVERRUN = 1 << 8
    FAULT = 1 << 9
    SHUTDOWN = 1 << 10
    TARGET_LIMITED = 1 << 11
    STEP_BOUNDED = 1 << 12
    ACCELERATION_LIMITED = 1 << 13
    BRAKING = 1 << 14
    EXTRAPOLATING = 1 << 15
    JERK_LIMITED = 1 << 16
    SELF_MOTION_LIMITED = 1 << 17
    BOUND_HELD = 1 << 18
    TASK_INFEASIBLE = 1 << 19

    @classmethod
    def names(cls, bits):
        """The names of the bits set in `bits`, in bit order."""
        named = [(v, k.lower()) for k, v in vars(cls).items() if k.isupper() and v]
        return [n for v, n in sorted(named) if bits & v]


class SetpointCheck:
    """Codes of setpoint_check."""

    OK = 0
    WRONG_VERSION = 1
    WRONG_DIMENSION = 2
    NON_FINITE = 3
    UNREACHABLE = 4
    JUMP = 5
    OUT_OF_ORDER = 6
    OTHER_SOURCE = 7
    BAD_STAMP = 8


class Fault:
    """Codes of fault."""

    NONE = 0
    PLANT_LOST = 1
    OVERRUNS = 2
    DRIVE = 3
    FOLLOWING_ERROR = 4


class DriveStatus:
    """Bits of JointState.status, set by the servo driver; any of them latches Fault.DRIVE."""

    OK = 0
    DRIVE_FAULT = 1 << 0
    EMERGENCY_STOP = 1 << 1
    NOT_ENABLED = 1 << 2
    REFERENCE_REFUSED = 1 << 3


FLAG_FEED_FORWARD = 1
FLAG_RESET = 2
FLAG_RELEASE = 4

_u32, _u64, _i64, _f64 = ctypes.c_uint32, ctypes.c_uint64, ctypes.c_int64, ctypes.c_double


class Setpoint(ctypes.Structure):
    """A task-space target (service rg/<instance>/setpoint), 136 bytes."""

    _fields_ = [
        ("layout_version", _u32),
        ("task_dim", _u32),
        ("seq", _u64),
        ("stamp_ns", _u64),
        ("flags", _u32),
        ("source_id", _u32),
        ("target", _f64 * MAX_TASK),
        ("feed_forward", _f64 * MAX_TASK),
        ("_reserved2", _u64),
    ]

    @staticmethod
    def type_name():
        return "rg::Setpoint"


class JointReference(ctypes.Structure):
    """The controller's joint reference (service rg/<instance>/reference), 168 bytes."""

    _fields_ = [
        ("layout_version", _u32),
        ("joint_count", _u32),
        ("seq", _u64),
        ("setpoint_seq", _u64),
        ("setpoint_stamp_ns", _u64),
        ("cycle_start_ns", _u64),
        ("publish_ns", _u64),
        ("status", _u32),
        ("basis_mask", _u32),
        ("objective", _f64),
        ("task_error", _f64),
        ("q_ref", _f64 * MAX_JOINTS),
        ("setpoint_check", _u32),
        ("fault", _u32),
        ("orientation_error", _f64),
        ("step_done_ns", _u64),
        ("inputs_ns", _u64),
    ]

    @staticmethod
    def type_name():
        return "rg::JointReference"


class JointState(ctypes.Structure):
    """Measured joint state from the plant or servo driver (service rg/<instance>/state), 112 bytes."""

    _fields_ = [
        ("layout_version", _u32),
        ("joint_count", _u32),
        ("seq", _u64),
        ("stamp_ns", _u64),
        ("reference_seq", _u64),
        ("q", _f64 * MAX_JOINTS),
        ("status", _u32),
        ("_reserved", _u32),
        ("reference_received_ns", _u64),
    ]

    @staticmethod
    def type_name():
        return "rg::JointState"


class ControllerTelemetry(ctypes.Structure):
    """Per-cycle timing and health (service rg/<instance>/telemetry), and where the end effector
    is at the reference and at the measured state (the task's coordinates), and how long each
    phase of the cycle took (`phase_ns`, indexed as PHASES), 264 bytes."""

    _fields_ = [
        ("layout_version", _u32),
        ("status", _u32),
        ("cycle", _u64),
        ("cycle_start_ns", _u64),
        ("wakeup_lateness_ns", _i64),
        ("compute_ns", _u64),
        ("overruns", _u64),
        ("allocations", _u64),
        ("setpoint_age_ns", _u64),
        ("guard_trips", _u64),
        ("connection_allocations", _u64),
        ("longest_skip", _u64),
        ("setpoint_check", _u32),
        ("fault", _u32),
        ("refused_setpoints", _u64),
        ("other_source_setpoints", _u64),
        ("pose_reference", _f64 * MAX_TASK),
        ("pose_measured", _f64 * MAX_TASK),
        ("pose_measured_ns", _u64),
        ("task_dim", _u32),
        ("_reserved", _u32),
        ("phase_ns", _u32 * len(PHASES)),
        ("_reserved2", _u32),
    ]

    @staticmethod
    def type_name():
        return "rg::ControllerTelemetry"


MESSAGES = [Setpoint, JointReference, JointState, ControllerTelemetry]


def setpoint(seq, stamp_ns, target, feed_forward=None, flags=0, source_id=0):
    """A Setpoint with `target` (its length is task_dim) and, if given, a feed-forward velocity."""
    s = Setpoint(layout_version=LAYOUT_VERSION, task_dim=len(target), seq=seq, stamp_ns=stamp_ns)
    s.flags = flags
    s.source_id = source_id
    for i, v in enumerate(target):
        s.target[i] = v
    if feed_forward is not None:
        s.flags |= FLAG_FEED_FORWARD
        for i, v in enumerate(feed_forward):
            s.feed_forward[i] = v
    return s
