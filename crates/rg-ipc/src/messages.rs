//! The messages, `#[repr(C)]`, fixed size, no pointers: what a C or C++ peer (iceoryx2's C/C++
//! bindings) must lay out byte for byte. `crates/rg-ipc/include/rg_ipc.h` is the same contract
//! for C and C++ (with the `IOX2_TYPE_NAME` members iceoryx2's C++ binding matches), compiled and
//! compared field by field against these types by `tests/c_header.rs`. Little-endian, natural alignment, no implicit padding
//! (every gap is an explicit `_reserved` field, written as zero).
//!
//! Common rules:
//! * `layout_version` is [`LAYOUT_VERSION`]; a receiver refuses any other value.
//! * Counts (`task_dim`, `joint_count`) say how many leading array entries are valid; the rest
//!   are zero.
//! * `seq` starts at 1 and increases by one per message of that publisher.
//! * Times are CLOCK_MONOTONIC nanoseconds of the machine (shared memory means one machine).
//! * Joint angles are the robot model's joint coordinates in radians (for a planar arm in the
//!   paper's absolute angles; see `rg_core::planar`).
//! * **Task coordinates** (`Setpoint::target`), SI units in the robot's base frame:
//!   * pose task (`task_dim = 6`): `[x, y, z, rx, ry, rz]` of the tool frame, metres and a
//!     rotation **vector** (axis × angle, radians), the convention of Universal Robots' RTDE.
//!     Any norm is accepted (it names the rotation `exp([r]×)`; `|r| > π` is the same rotation as
//!     `r (1 − 2π/|r|)`);
//!   * position task (`task_dim = 3`): `[x, y, z]`, metres;
//!   * planar arm (`task_dim = 2`): `[x, y]` in the arm's length unit.
//! * Task errors: `JointReference::task_error` is the position error (metres, or the planar
//!   arm's unit) and `orientation_error` the rotation error (rad; 0 for position tasks).
//!
//! Byte offsets (tested below):
//!
//! | message | field | offset | type |
//! |---|---|---|---|
//! | `Setpoint` (136 B) | layout_version | 0 | u32 |
//! | | task_dim | 4 | u32 |
//! | | seq | 8 | u64 |
//! | | stamp_ns | 16 | u64 |
//! | | flags | 24 | u32 ([`Setpoint::FLAG_FEED_FORWARD`], [`Setpoint::FLAG_RESET`], [`Setpoint::FLAG_RELEASE`]) |
//! | | source_id | 28 | u32 (0: none; see `setpoint_source`) |
//! | | target | 32 | [f64; 6] |
//! | | feed_forward | 80 | [f64; 6] (task velocity: m/s and rad/s, base frame) |
//! | | _reserved2 | 128 | u64 |
//! | `JointReference` (168 B) | layout_version | 0 | u32 |
//! | | joint_count | 4 | u32 |
//! | | seq | 8 | u64 |
//! | | setpoint_seq | 16 | u64 (0: none yet) |
//! | | setpoint_stamp_ns | 24 | u64 |
//! | | cycle_start_ns | 32 | u64 |
//! | | publish_ns | 40 | u64 |
//! | | status | 48 | u32 (bits, [`status`]) |
//! | | basis_mask | 52 | u32 (bit i: joint i is basic) |
//! | | objective | 56 | f64 |
//! | | task_error | 64 | f64 (position error) |
//! | | q_ref | 72 | [f64; 8] |
//! | | setpoint_check | 136 | u32 ([`setpoint_check`]: why the newest setpoint was refused or limited) |
//! | | fault | 140 | u32 ([`fault`]: the latched fault, 0: none) |
//! | | orientation_error | 144 | f64 (rad) |
//! | | step_done_ns | 152 | u64 (when the cycle's computation ended, before publishing) |
//! | | inputs_ns | 160 | u64 (when the cycle had taken in its setpoints and state; 0: not stamped) |
//! | `JointState` (112 B) | layout_version | 0 | u32 |
//! | | joint_count | 4 | u32 |
//! | | seq | 8 | u64 |
//! | | stamp_ns | 16 | u64 |
//! | | reference_seq | 24 | u64 (the reference this state reflects) |
//! | | q | 32 | [f64; 8] |
//! | | status | 96 | u32 ([`drive_status`]; non-zero latches [`fault::DRIVE`]) |
//! | | _reserved | 100 | u32 |
//! | | reference_received_ns | 104 | u64 (when that reference was taken in; 0: none) |
//! | `ControllerTelemetry` (112 B) | layout_version | 0 | u32 |
//! | | status | 4 | u32 |
//! | | cycle | 8 | u64 |
//! | | cycle_start_ns | 16 | u64 |
//! | | wakeup_lateness_ns | 24 | i64 |
//! | | compute_ns | 32 | u64 |
//! | | overruns | 40 | u64 (periods skipped so far) |
//! | | allocations | 48 | u64 (allocations inside steady-state cycles so far) |
//! | | setpoint_age_ns | 56 | u64 |
//! | | guard_trips | 64 | u64 |
//! | | connection_allocations | 72 | u64 (allocations made by iceoryx2 when a peer (re)connected) |
//! | | longest_skip | 80 | u64 (most periods skipped at once) |
//! | | setpoint_check | 88 | u32 (as in `JointReference`) |
//! | | fault | 92 | u32 (as in `JointReference`) |
//! | | refused_setpoints | 96 | u64 (setpoints refused so far, every code) |
//! | | other_source_setpoints | 104 | u64 (of those, refused as [`setpoint_check::OTHER_SOURCE`]) |
use bytemuck::{Pod, Zeroable};
use iceoryx2::prelude::ZeroCopySend;

/// Version of this layout; bumped on any change to it (2: `setpoint_check` and `fault` took
/// reserved space in `JointReference` and `ControllerTelemetry`; 3: `orientation_error` took
/// reserved space in `JointReference`, `task_error` became the position error; 4: the setpoint
/// stream — `Setpoint::source_id` took reserved space, `FLAG_RELEASE`, telemetry 112 B with the
/// refusal counts).
pub const LAYOUT_VERSION: u32 = 4;
/// Capacity of the joint arrays.
pub const MAX_JOINTS: usize = 8;
/// Capacity of the task arrays.
pub const MAX_TASK: usize = 6;

/// Status bits of [`JointReference::status`] and [`ControllerTelemetry::status`].
pub mod status {
    /// The step was regular.
    pub const OK: u32 = 0;
    /// No setpoint received yet: holding the start posture.
    pub const NO_SETPOINT: u32 = 1 << 0;
    /// The newest setpoint is older than the configured timeout: holding.
    pub const STALE: u32 = 1 << 1;
    /// The setpoint was refused (non-finite, wrong layout or counts, unreachable, a jump).
    pub const SETPOINT_REJECTED: u32 = 1 << 2;
    /// The arm is singular for the task: damped least-squares step.
    pub const DEGENERATE: u32 = 1 << 3;
    /// The change of the reference was scaled down to respect a joint velocity limit.
    pub const VELOCITY_LIMITED: u32 = 1 << 4;
    /// A joint reference was clamped to its hard limit.
    pub const POSITION_CLAMPED: u32 = 1 << 5;
    /// No joint state within the timeout (closed loop): integrating the own reference.
    pub const PLANT_LOST: u32 = 1 << 6;
    /// The output guard refused the computed reference; the previous one was repeated.
    pub const GUARD_TRIPPED: u32 = 1 << 7;
    /// Periods were skipped before this cycle.
    pub const OVERRUN: u32 = 1 << 8;
    /// Latched fault: holding until reset.
    pub const FAULT: u32 = 1 << 9;
    /// The controller is shutting down; this is its last reference.
    pub const SHUTDOWN: u32 = 1 << 10;
    /// The goal is not where the task bounds let the target be this cycle (a jump, a stall's
    /// catch-up, a path faster than `max_task_*` / `max_rotation_*` allow): the target
    /// approaches it within those bounds.
    pub const TARGET_LIMITED: u32 = 1 << 11;
    /// The resolver's own per-step bound (`[resolver] max_joint_step`) scaled its step down.
    pub const STEP_BOUNDED: u32 = 1 << 12;
    /// The joint acceleration bound (or the room to stop before a position limit) changed the
    /// step.
    pub const ACCELERATION_LIMITED: u32 = 1 << 13;
    /// Holding (no setpoint, stale, fault, shutting down): the reference decelerates to rest
    /// within the velocity, acceleration and jerk bounds, each joint on its own (a jerk-limited
    /// brake); clear once it is at rest.
    pub const BRAKING: u32 = 1 << 14;
    /// The target is extrapolated past the newest setpoint (or stands at the end of the
    /// extrapolation): the stream is late.
    pub const EXTRAPOLATING: u32 = 1 << 15;
    /// The joint jerk bound (`[joint_limits] jerk`, `max_joint_jerk`) changed the step: the
    /// reference's third difference was scaled down. A new bit in the status word, so the layout
    /// is unchanged; a peer that does not know it may ignore it.
    pub const JERK_LIMITED: u32 = 1 << 16;
    /// The step needed limiting, and the resolver's self-motion (the spare joints' climb of
    /// `H`) gave way first: it was scaled down, the task's motion kept. With
    /// `VELOCITY_LIMITED`, `ACCELERATION_LIMITED` or `JERK_LIMITED` as well, the task's motion
    /// alone exceeded the bounds and was limited with no self-motion.
    pub const SELF_MOTION_LIMITED: u32 = 1 << 17;
    /// A joint's step would have left the steps its limits allow this period (position, room to
    /// stop, velocity, acceleration, jerk): the Reduced Gradient step held it at that bound, out
    /// of the basis, and kept the task with the other joints. Informational: the task is kept.
    pub const BOUND_HELD: u32 = 1 << 18;
    /// The joints' bounds leave fewer joints able to move than the task has coordinates: the step
    /// is the one within the bounds that comes closest to the target, and the task error grows
    /// (reported in telemetry).
    pub const TASK_INFEASIBLE: u32 = 1 << 19;

    /// Every bit with its name, in bit order.
    pub const NAMES: [(u32, &str); 20] = [
        (NO_SETPOINT, "no_setpoint"),
        (STALE, "stale"),
        (SETPOINT_REJECTED, "setpoint_rejected"),
        (DEGENERATE, "degenerate"),
        (VELOCITY_LIMITED, "velocity_limited"),
        (POSITION_CLAMPED, "position_clamped"),
        (PLANT_LOST, "plant_lost"),
        (GUARD_TRIPPED, "guard_tripped"),
        (OVERRUN, "overrun"),
        (FAULT, "fault"),
        (SHUTDOWN, "shutdown"),
        (TARGET_LIMITED, "target_limited"),
        (STEP_BOUNDED, "step_bounded"),
        (ACCELERATION_LIMITED, "acceleration_limited"),
        (BRAKING, "braking"),
        (EXTRAPOLATING, "extrapolating"),
        (JERK_LIMITED, "jerk_limited"),
        (SELF_MOTION_LIMITED, "self_motion_limited"),
        (BOUND_HELD, "bound_held"),
        (TASK_INFEASIBLE, "task_infeasible"),
    ];

    /// The names of the bits set in `bits`, in bit order.
    pub fn names(bits: u32) -> impl Iterator<Item = &'static str> {
        NAMES.into_iter().filter(move |(b, _)| bits & b != 0).map(|(_, n)| n)
    }
}

/// Codes of `setpoint_check`: what the controller found wrong with the newest setpoint it
/// received (0 while the newest one was fine). With a refusal the previous target is held.
pub mod setpoint_check {
    /// Accepted as it is.
    pub const OK: u32 = 0;
    /// `layout_version` is not [`super::LAYOUT_VERSION`]: refused.
    pub const WRONG_VERSION: u32 = 1;
    /// `task_dim` is not the task's M: refused.
    pub const WRONG_DIMENSION: u32 = 2;
    /// A target entry is NaN or infinite: refused.
    pub const NON_FINITE: u32 = 3;
    /// The target lies outside the arm's reachable workspace: refused.
    pub const UNREACHABLE: u32 = 4;
    /// The target cannot be reached this period within the task bounds (farther than the task
    /// speed allows, or needing more acceleration or jerk): accepted, approached within them
    /// (`TARGET_LIMITED`).
    pub const JUMP: u32 = 5;
    /// `seq` did not increase, or the setpoint's time did not, within its source: refused (a
    /// replayed or duplicated message never moves the arm).
    pub const OUT_OF_ORDER: u32 = 6;
    /// Another publisher commands (or `source_id` is not the configured one): refused.
    pub const OTHER_SOURCE: u32 = 7;
    /// `stamp_ns` lies further in the future than the setpoint timeout: refused.
    pub const BAD_STAMP: u32 = 8;

    /// The code's name (`unknown` for a code not defined here).
    pub fn name(code: u32) -> &'static str {
        match code {
            OK => "ok",
            WRONG_VERSION => "wrong_version",
            WRONG_DIMENSION => "wrong_dimension",
            NON_FINITE => "non_finite",
            UNREACHABLE => "unreachable",
            JUMP => "jump",
            OUT_OF_ORDER => "out_of_order",
            OTHER_SOURCE => "other_source",
            BAD_STAMP => "bad_stamp",
            _ => "unknown",
        }
    }
}

/// Codes of `fault`: why the controller latched [`status::FAULT`]. While latched it holds
/// its posture; a setpoint with [`Setpoint::FLAG_RESET`] clears the latch once the cause is
/// gone (or only a restart does, as configured).
pub mod fault {
    /// No fault.
    pub const NONE: u32 = 0;
    /// The joint state stayed away for the configured number of cycles: in closed loop from the
    /// start, in the other modes once a first state had arrived.
    pub const PLANT_LOST: u32 = 1;
    /// Overruns skipped more periods in a burst than the configured limit.
    pub const OVERRUNS: u32 = 2;
    /// The servo driver reported a non-zero `JointState::status` ([`super::drive_status`]).
    pub const DRIVE: u32 = 3;
    /// A joint's measured position stayed farther from the reference than `[controller]
    /// following_error` for `following_error_cycles` cycles in a row: the robot is not where it
    /// was told to be (blocked, not tracking, or another posture than the controller's).
    pub const FOLLOWING_ERROR: u32 = 4;

    /// The code's name (`unknown` for a code not defined here).
    pub fn name(code: u32) -> &'static str {
        match code {
            NONE => "none",
            PLANT_LOST => "plant_lost",
            OVERRUNS => "overruns",
            DRIVE => "drive",
            FOLLOWING_ERROR => "following_error",
            _ => "unknown",
        }
    }
}

/// Bits of `JointState::status`, set by the servo driver. Any non-zero status (these bits, or
/// driver-specific ones in bits 16–31; bits 4–15 are reserved, zero) latches [`fault::DRIVE`]:
/// the controller brakes to rest and holds until a setpoint with `FLAG_RESET` arrives while the
/// driver reports 0 again (with `fault_reset = "command"`).
pub mod drive_status {
    /// All well.
    pub const OK: u32 = 0;
    /// The drive reports a fault.
    pub const DRIVE_FAULT: u32 = 1 << 0;
    /// The emergency stop is pressed.
    pub const EMERGENCY_STOP: u32 = 1 << 1;
    /// The drives are not enabled (brakes on, not in the commanded mode).
    pub const NOT_ENABLED: u32 = 1 << 2;
    /// The driver refused a reference (out of its own limits).
    pub const REFERENCE_REFUSED: u32 = 1 << 3;

    /// Every defined bit with its name.
    pub const NAMES: [(u32, &str); 4] = [
        (DRIVE_FAULT, "drive_fault"),
        (EMERGENCY_STOP, "emergency_stop"),
        (NOT_ENABLED, "not_enabled"),
        (REFERENCE_REFUSED, "reference_refused"),
    ];
}

/// A task-space target for the controller.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, Pod, Zeroable)]
#[type_name("rg::Setpoint")]
pub struct Setpoint {
    /// [`LAYOUT_VERSION`].
    pub layout_version: u32,
    /// Valid entries of `target` (the task's M).
    pub task_dim: u32,
    /// Sequence number, from 1.
    pub seq: u64,
    /// The time the target is for, CLOCK_MONOTONIC ns of this machine (0: the controller uses
    /// the arrival time). Must increase within a source.
    pub stamp_ns: u64,
    /// Bits: [`Setpoint::FLAG_FEED_FORWARD`], [`Setpoint::FLAG_RESET`], [`Setpoint::FLAG_RELEASE`].
    pub flags: u32,
    /// The sender's id, matched against the controller's `setpoint_source` when that is set
    /// (0: none).
    pub source_id: u32,
    /// Task target `p`.
    pub target: [f64; MAX_TASK],
    /// Task velocity at `stamp_ns` (valid with `FLAG_FEED_FORWARD`): m/s for positions (the
    /// planar arm: its unit/s), rad/s for a pose's rotation part as an angular velocity, base
    /// frame.
    pub feed_forward: [f64; MAX_TASK],
    /// Zero.
    pub _reserved2: u64,
}

impl Setpoint {
    /// `feed_forward` is valid.
    pub const FLAG_FEED_FORWARD: u32 = 1;
    /// Clear a latched fault (when its cause is gone and the controller allows resets). The
    /// target is used as usual.
    pub const FLAG_RESET: u32 = 2;
    /// Hand over: this setpoint is used, then the sender stops commanding and the next
    /// publisher heard takes over.
    pub const FLAG_RELEASE: u32 = 4;

    /// A setpoint with the given target (its length is `task_dim`; at most [`MAX_TASK`] used).
    pub fn new(seq: u64, stamp_ns: u64, target: &[f64]) -> Self {
        let dim = target.len().min(MAX_TASK);
        let mut t = [0.0; MAX_TASK];
        t[..dim].copy_from_slice(&target[..dim]);
        Self { task_dim: dim as u32, seq, stamp_ns, target: t, ..Self::default() }
    }
}

/// The controller's joint reference for the servos.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, Pod, Zeroable)]
#[type_name("rg::JointReference")]
pub struct JointReference {
    /// [`LAYOUT_VERSION`].
    pub layout_version: u32,
    /// Valid entries of `q_ref`.
    pub joint_count: u32,
    /// Sequence number, from 1 (one per controller cycle).
    pub seq: u64,
    /// The setpoint this reference answers (0: none yet).
    pub setpoint_seq: u64,
    /// That setpoint's `stamp_ns`.
    pub setpoint_stamp_ns: u64,
    /// When the cycle woke, CLOCK_MONOTONIC ns.
    pub cycle_start_ns: u64,
    /// When this was published.
    pub publish_ns: u64,
    /// [`status`] bits.
    pub status: u32,
    /// Bit `i` set: joint `i` is basic (RG).
    pub basis_mask: u32,
    /// `H(q)`.
    pub objective: f64,
    /// Position error of `q_ref` against the target it answers: metres (the planar arm: its
    /// length unit).
    pub task_error: f64,
    /// Joint reference, rad.
    pub q_ref: [f64; MAX_JOINTS],
    /// [`setpoint_check`] code of the newest setpoint received.
    pub setpoint_check: u32,
    /// [`fault`] code of the latched fault (0: none).
    pub fault: u32,
    /// Orientation error of `q_ref` against the target it answers, rad (0 without orientation).
    pub orientation_error: f64,
    /// When the cycle's computation ended (the step, the limits and checks), CLOCK_MONOTONIC
    /// ns: `cycle_start_ns → inputs_ns → step_done_ns → publish_ns` are the controller's hops
    /// of a round trip. For latency figures only (0 from a peer that does not stamp it).
    pub step_done_ns: u64,
    /// When the cycle had taken in every setpoint that arrived (received and checked) and the
    /// newest joint state, CLOCK_MONOTONIC ns, before its computation. For latency figures only
    /// (0 from a peer that does not stamp it; it was a reserved zero word before).
    pub inputs_ns: u64,
}

/// Measured joint state from the plant or servo driver.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, Pod, Zeroable)]
#[type_name("rg::JointState")]
pub struct JointState {
    /// [`LAYOUT_VERSION`].
    pub layout_version: u32,
    /// Valid entries of `q`.
    pub joint_count: u32,
    /// Sequence number, from 1.
    pub seq: u64,
    /// Measurement time, CLOCK_MONOTONIC ns. For the record and latency figures only: the
    /// controller judges a state's freshness by its *arrival* (its own clock when it took the
    /// state in), so a driver with a wrong or coarse clock cannot make an old state look fresh.
    pub stamp_ns: u64,
    /// The newest reference `seq` applied when this was measured (0: none).
    pub reference_seq: u64,
    /// Measured joints, rad.
    pub q: [f64; MAX_JOINTS],
    /// [`drive_status`] bits (0 = ok); any non-zero value latches [`fault::DRIVE`].
    pub status: u32,
    /// Zero.
    pub _reserved: u32,
    /// When the plant took in reference `reference_seq`, CLOCK_MONOTONIC ns (0: none yet).
    pub reference_received_ns: u64,
}

/// Per-cycle timing and health of the controller.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, Pod, Zeroable)]
#[type_name("rg::ControllerTelemetry")]
pub struct ControllerTelemetry {
    /// [`LAYOUT_VERSION`].
    pub layout_version: u32,
    /// [`status`] bits of this cycle.
    pub status: u32,
    /// Cycle number, from 1 (equals the reference `seq`).
    pub cycle: u64,
    /// When the cycle woke.
    pub cycle_start_ns: u64,
    /// Wake-up minus programmed deadline (what cyclictest measures).
    pub wakeup_lateness_ns: i64,
    /// Publish minus wake-up.
    pub compute_ns: u64,
    /// Periods skipped so far.
    pub overruns: u64,
    /// Allocations inside steady-state cycles so far (must stay 0).
    pub allocations: u64,
    /// Age of the setpoint used, at wake-up.
    pub setpoint_age_ns: u64,
    /// Output-guard trips so far.
    pub guard_trips: u64,
    /// Allocations iceoryx2 made inside cycles in which a peer (re)connected, so far. These
    /// happen once per connection (iceoryx2 maps the new peer's segment) and are counted apart
    /// from `allocations`.
    pub connection_allocations: u64,
    /// The most periods skipped at once so far.
    pub longest_skip: u64,
    /// [`setpoint_check`] code of the newest setpoint received.
    pub setpoint_check: u32,
    /// [`fault`] code of the latched fault (0: none).
    pub fault: u32,
    /// Setpoints refused so far (every [`setpoint_check`] code but `OK` and `JUMP`).
    pub refused_setpoints: u64,
    /// Of those, refused because another source commands.
    pub other_source_setpoints: u64,
}

macro_rules! zeroed {
    ($($t:ty),*) => {$(
        impl Default for $t {
            /// All zero but `layout_version`.
            fn default() -> Self {
                Self { layout_version: LAYOUT_VERSION, ..Zeroable::zeroed() }
            }
        }
    )*};
}
zeroed!(Setpoint, JointReference, JointState, ControllerTelemetry);

#[cfg(test)]
mod tests {
    use core::mem::{align_of, offset_of, size_of};

    use super::*;

    #[test]
    fn setpoint_layout() {
        assert_eq!(size_of::<Setpoint>(), 136);
        assert_eq!(align_of::<Setpoint>(), 8);
        assert_eq!(offset_of!(Setpoint, layout_version), 0);
        assert_eq!(offset_of!(Setpoint, task_dim), 4);
        assert_eq!(offset_of!(Setpoint, seq), 8);
        assert_eq!(offset_of!(Setpoint, stamp_ns), 16);
        assert_eq!(offset_of!(Setpoint, flags), 24);
        assert_eq!(offset_of!(Setpoint, source_id), 28);
        assert_eq!(offset_of!(Setpoint, target), 32);
        assert_eq!(offset_of!(Setpoint, feed_forward), 80);
        assert_eq!(offset_of!(Setpoint, _reserved2), 128);
    }

    #[test]
    fn joint_reference_layout() {
        assert_eq!(size_of::<JointReference>(), 168);
        assert_eq!(offset_of!(JointReference, joint_count), 4);
        assert_eq!(offset_of!(JointReference, seq), 8);
        assert_eq!(offset_of!(JointReference, setpoint_seq), 16);
        assert_eq!(offset_of!(JointReference, setpoint_stamp_ns), 24);
        assert_eq!(offset_of!(JointReference, cycle_start_ns), 32);
        assert_eq!(offset_of!(JointReference, publish_ns), 40);
        assert_eq!(offset_of!(JointReference, status), 48);
        assert_eq!(offset_of!(JointReference, basis_mask), 52);
        assert_eq!(offset_of!(JointReference, objective), 56);
        assert_eq!(offset_of!(JointReference, task_error), 64);
        assert_eq!(offset_of!(JointReference, q_ref), 72);
        assert_eq!(offset_of!(JointReference, setpoint_check), 136);
        assert_eq!(offset_of!(JointReference, fault), 140);
        assert_eq!(offset_of!(JointReference, orientation_error), 144);
        assert_eq!(offset_of!(JointReference, step_done_ns), 152);
        assert_eq!(offset_of!(JointReference, inputs_ns), 160);
    }

    #[test]
    fn joint_state_layout() {
        assert_eq!(size_of::<JointState>(), 112);
        assert_eq!(offset_of!(JointState, seq), 8);
        assert_eq!(offset_of!(JointState, stamp_ns), 16);
        assert_eq!(offset_of!(JointState, reference_seq), 24);
        assert_eq!(offset_of!(JointState, q), 32);
        assert_eq!(offset_of!(JointState, status), 96);
        assert_eq!(offset_of!(JointState, reference_received_ns), 104);
    }

    #[test]
    fn telemetry_layout() {
        assert_eq!(size_of::<ControllerTelemetry>(), 112);
        assert_eq!(offset_of!(ControllerTelemetry, status), 4);
        assert_eq!(offset_of!(ControllerTelemetry, cycle), 8);
        assert_eq!(offset_of!(ControllerTelemetry, cycle_start_ns), 16);
        assert_eq!(offset_of!(ControllerTelemetry, wakeup_lateness_ns), 24);
        assert_eq!(offset_of!(ControllerTelemetry, compute_ns), 32);
        assert_eq!(offset_of!(ControllerTelemetry, overruns), 40);
        assert_eq!(offset_of!(ControllerTelemetry, allocations), 48);
        assert_eq!(offset_of!(ControllerTelemetry, setpoint_age_ns), 56);
        assert_eq!(offset_of!(ControllerTelemetry, guard_trips), 64);
        assert_eq!(offset_of!(ControllerTelemetry, connection_allocations), 72);
        assert_eq!(offset_of!(ControllerTelemetry, longest_skip), 80);
        assert_eq!(offset_of!(ControllerTelemetry, setpoint_check), 88);
        assert_eq!(offset_of!(ControllerTelemetry, fault), 92);
        assert_eq!(offset_of!(ControllerTelemetry, refused_setpoints), 96);
        assert_eq!(offset_of!(ControllerTelemetry, other_source_setpoints), 104);
    }

    #[test]
    fn every_code_has_a_name() {
        assert_eq!(status::names(status::STALE | status::STEP_BOUNDED).collect::<Vec<_>>(), ["stale", "step_bounded"]);
        let all = status::NAMES.iter().fold(0, |a, (b, _)| a | b);
        assert_eq!(all.count_ones() as usize, status::NAMES.len(), "one bit per name");
        assert_eq!(all, (1 << status::NAMES.len()) - 1, "no gaps");
        for code in 0..=setpoint_check::BAD_STAMP {
            assert_ne!(setpoint_check::name(code), "unknown");
        }
        for code in 0..=fault::DRIVE {
            assert_ne!(fault::name(code), "unknown");
        }
        assert_eq!(fault::name(99), "unknown");
    }

    #[test]
    fn defaults_carry_the_version() {
        assert_eq!(JointReference::default().layout_version, LAYOUT_VERSION);
        let s = Setpoint::new(3, 10, &[1.0, 2.0]);
        assert_eq!((s.task_dim, s.target[1], s.target[2]), (2, 2.0, 0.0));
    }
}
