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
//! * Joint positions are the robot model's joint coordinates: radians for a revolute joint,
//!   metres for a prismatic one (a rail, a lift; `rg_core::chain::JointKind`), and their rates
//!   per second (for a planar arm the paper's absolute angles; see `rg_core::planar`).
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
//! | `ControllerTelemetry` (264 B) | layout_version | 0 | u32 |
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
//! | | pose_reference | 112 | [f64; 6] (`f(q_ref)`, the task coordinates of this reference: `task_dim` of them, the rest 0) |
//! | | pose_measured | 160 | [f64; 6] (`f(q)` of the newest joint state, the same way; 0 before the first) |
//! | | pose_measured_ns | 208 | u64 (when that state arrived; 0: none yet) |
//! | | task_dim | 216 | u32 (M: 2, 3 or 6) |
//! | | _reserved | 220 | u32 |
//! | | phase_ns | 224 | [u32; 9] (how long each phase of the cycle took, ns, [`phase`]) |
//! | | _reserved2 | 260 | u32 |
use bytemuck::{Pod, Zeroable};
#[cfg(feature = "transport")]
use iceoryx2::prelude::ZeroCopySend;

/// Version of this layout; bumped on any change to it (2: `setpoint_check` and `fault` took
/// reserved space in `JointReference` and `ControllerTelemetry`; 3: `orientation_error` took
/// reserved space in `JointReference`, `task_error` became the position error; 4: the setpoint
/// stream — `Setpoint::source_id` took reserved space, `FLAG_RELEASE`, telemetry 112 B with the
/// refusal counts; 5: telemetry 224 B with the end effector's pose at the reference and at the
/// measured state; 6: telemetry 264 B with the duration of each phase of the cycle).
pub const LAYOUT_VERSION: u32 = 6;
/// Capacity of the joint arrays.
pub const MAX_JOINTS: usize = 8;
/// Capacity of the task arrays.
pub const MAX_TASK: usize = 6;

/// One list defines a status word: the wire constants (module `$module`, with `OK = 0` and the
/// name table `NAMES`, for peers that read the `u32`) and the typed value `$Type` (for the
/// controller's own code), both from the same lines.
macro_rules! flags {
    (
        $(#[$mdoc:meta])* mod $module:ident;
        $(#[$tdoc:meta])* struct $Type:ident {
            $( $(#[$doc:meta])* $NAME:ident = $bit:literal, $text:literal; )*
        }
    ) => {
        $(#[$mdoc])*
        pub mod $module {
            /// No bit set.
            pub const OK: u32 = 0;
            $( $(#[$doc])* pub const $NAME: u32 = 1 << $bit; )*

            /// Every bit with its name, in bit order.
            pub const NAMES: [(u32, &str); [$($bit),*].len()] = [$(($NAME, $text)),*];

            /// The names of the bits set in `bits`, in bit order.
            pub fn names(bits: u32) -> impl Iterator<Item = &'static str> {
                NAMES.into_iter().filter(move |(b, _)| bits & b != 0).map(|(_, n)| n)
            }
        }

        $(#[$tdoc])*
        #[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash)]
        pub struct $Type(u32);

        impl $Type {
            /// No bit set.
            pub const OK: Self = Self(0);
            $( $(#[$doc])* pub const $NAME: Self = Self($module::$NAME); )*

            /// The word as the wire carries it.
            pub const fn bits(self) -> u32 {
                self.0
            }

            /// A word read from the wire, every bit kept (defined or not).
            pub const fn from_bits(bits: u32) -> Self {
                Self(bits)
            }

            /// Whether every bit of `other` is set.
            pub const fn contains(self, other: Self) -> bool {
                self.0 & other.0 == other.0
            }

            /// Whether no bit is set.
            pub const fn is_empty(self) -> bool {
                self.0 == 0
            }

            /// The names of the bits set, in bit order.
            pub fn names(self) -> impl Iterator<Item = &'static str> {
                $module::names(self.0)
            }
        }

        impl core::ops::BitOr for $Type {
            type Output = Self;
            fn bitor(self, other: Self) -> Self {
                Self(self.0 | other.0)
            }
        }

        impl core::ops::BitOrAssign for $Type {
            fn bitor_assign(&mut self, other: Self) {
                self.0 |= other.0;
            }
        }
    };
}

/// One list defines a code: the wire constants (module `$module`, with `name(code)` for peers
/// that read the `u32`) and the typed enum `$Enum`, both from the same lines.
macro_rules! codes {
    (
        $(#[$mdoc:meta])* mod $module:ident;
        $(#[$edoc:meta])* enum $Enum:ident {
            $( $(#[$doc:meta])* $Variant:ident = $NAME:ident = $value:literal, $text:literal; )*
        }
    ) => {
        $(#[$mdoc])*
        pub mod $module {
            $( $(#[$doc])* pub const $NAME: u32 = $value; )*

            /// The code's name (`unknown` for a code not defined here).
            pub fn name(code: u32) -> &'static str {
                match super::$Enum::from_code(code) {
                    Some(c) => c.name(),
                    None => "unknown",
                }
            }
        }

        $(#[$edoc])*
        #[repr(u32)]
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        pub enum $Enum {
            $( $(#[$doc])* $Variant = $value, )*
        }

        /// The first code, 0: all well.
        impl Default for $Enum {
            fn default() -> Self {
                Self::ALL[0]
            }
        }

        impl $Enum {
            /// Every code, in order.
            pub const ALL: [Self; [$($value),*].len()] = [$(Self::$Variant),*];

            /// The code as the wire carries it.
            pub const fn code(self) -> u32 {
                self as u32
            }

            /// The code read from the wire (`None`: not one defined here).
            pub const fn from_code(code: u32) -> Option<Self> {
                match code {
                    $( $value => Some(Self::$Variant), )*
                    _ => None,
                }
            }

            /// Its name, as reports and file names spell it.
            pub const fn name(self) -> &'static str {
                match self {
                    $( Self::$Variant => $text, )*
                }
            }
        }
    };
}

flags! {
    /// Status bits of [`JointReference::status`] and [`ControllerTelemetry::status`].
    mod status;
    /// The status word, typed: the bits of [`status`] as one value (the wire field is its
    /// [`Status::bits`]).
    struct Status {
        /// No setpoint received yet: holding the start posture.
        NO_SETPOINT = 0, "no_setpoint";
        /// The newest setpoint is older than the configured timeout: holding.
        STALE = 1, "stale";
        /// The setpoint was refused (non-finite, wrong layout or counts, unreachable, a jump).
        SETPOINT_REJECTED = 2, "setpoint_rejected";
        /// The arm is singular for the task: damped least-squares step.
        DEGENERATE = 3, "degenerate";
        /// The change of the reference was scaled down to respect a joint velocity limit.
        VELOCITY_LIMITED = 4, "velocity_limited";
        /// A joint reference was clamped to its hard limit.
        POSITION_CLAMPED = 5, "position_clamped";
        /// No joint state within the timeout (closed loop): integrating the own reference.
        PLANT_LOST = 6, "plant_lost";
        /// The output guard refused the computed reference; the previous one was repeated.
        GUARD_TRIPPED = 7, "guard_tripped";
        /// Periods were skipped before this cycle.
        OVERRUN = 8, "overrun";
        /// Latched fault: holding until reset.
        FAULT = 9, "fault";
        /// The controller is shutting down; this is its last reference.
        SHUTDOWN = 10, "shutdown";
        /// The goal is not where the task bounds let the target be this cycle (a jump, a stall's
        /// catch-up, a path faster than `max_task_*` / `max_rotation_*` allow): the target
        /// approaches it within those bounds.
        TARGET_LIMITED = 11, "target_limited";
        /// The resolver's own per-step bound (`[resolver] max_joint_step`) scaled its step down.
        STEP_BOUNDED = 12, "step_bounded";
        /// The joint acceleration bound (or the room to stop before a position limit) changed the
        /// step.
        ACCELERATION_LIMITED = 13, "acceleration_limited";
        /// Holding (no setpoint, stale, fault, shutting down): the reference decelerates to rest
        /// within the velocity, acceleration and jerk bounds, each joint on its own (a jerk-limited
        /// brake); clear once it is at rest.
        BRAKING = 14, "braking";
        /// The target is extrapolated past the newest setpoint (or stands at the end of the
        /// extrapolation): the stream is late.
        EXTRAPOLATING = 15, "extrapolating";
        /// The joint jerk bound (`[joint_limits] jerk`, `max_joint_jerk`) changed the step: the
        /// reference's third difference was scaled down. A new bit in the status word, so the layout
        /// is unchanged; a peer that does not know it may ignore it.
        JERK_LIMITED = 16, "jerk_limited";
        /// The step needed limiting, and the resolver's self-motion (the spare joints' climb of
        /// `H`) gave way first: it was scaled down, the task's motion kept. With
        /// `VELOCITY_LIMITED`, `ACCELERATION_LIMITED` or `JERK_LIMITED` as well, the task's motion
        /// alone exceeded the bounds and was limited with no self-motion.
        SELF_MOTION_LIMITED = 17, "self_motion_limited";
        /// A joint's step would have left the steps its limits allow this period (position, room to
        /// stop, velocity, acceleration, jerk): the Reduced Gradient step held it at that bound, out
        /// of the basis, and kept the task with the other joints. Informational: the task is kept.
        BOUND_HELD = 18, "bound_held";
        /// The joints' bounds leave fewer joints able to move than the task has coordinates: the step
        /// is the one within the bounds that comes closest to the target, and the task error grows
        /// (reported in telemetry).
        TASK_INFEASIBLE = 19, "task_infeasible";
    }
}

codes! {
    /// Codes of `setpoint_check`: what the controller found wrong with the newest setpoint it
    /// received (0 while the newest one was fine). With a refusal the previous target is held.
    mod setpoint_check;
    /// The setpoint check, typed: one of [`setpoint_check`]'s codes (the wire field is its
    /// [`SetpointCheck::code`]).
    enum SetpointCheck {
        /// Accepted as it is.
        Ok = OK = 0, "ok";
        /// `layout_version` is not [`crate::messages::LAYOUT_VERSION`]: refused.
        WrongVersion = WRONG_VERSION = 1, "wrong_version";
        /// `task_dim` is not the task's M: refused.
        WrongDimension = WRONG_DIMENSION = 2, "wrong_dimension";
        /// A target entry is NaN or infinite: refused.
        NonFinite = NON_FINITE = 3, "non_finite";
        /// The target lies outside the arm's reachable workspace: refused.
        Unreachable = UNREACHABLE = 4, "unreachable";
        /// The target cannot be reached this period within the task bounds (farther than the task
        /// speed allows, or needing more acceleration or jerk): accepted, approached within them
        /// (`TARGET_LIMITED`).
        Jump = JUMP = 5, "jump";
        /// `seq` did not increase, or the setpoint's time did not, within its source: refused (a
        /// replayed or duplicated message never moves the arm).
        OutOfOrder = OUT_OF_ORDER = 6, "out_of_order";
        /// Another publisher commands (or `source_id` is not the configured one): refused.
        OtherSource = OTHER_SOURCE = 7, "other_source";
        /// `stamp_ns` lies further in the future than the setpoint timeout: refused.
        BadStamp = BAD_STAMP = 8, "bad_stamp";
    }
}

codes! {
    /// Codes of `fault`: why the controller latched [`status::FAULT`]. While latched it holds
    /// its posture; a setpoint with [`Setpoint::FLAG_RESET`] clears the latch once the cause is
    /// gone (or only a restart does, as configured).
    mod fault;
    /// The latched fault, typed: one of [`fault`]'s codes (the wire field is its [`Fault::code`]).
    enum Fault {
        /// No fault.
        None = NONE = 0, "none";
        /// The joint state stayed away for the configured number of cycles: in closed loop from the
        /// start, in the other modes once a first state had arrived.
        PlantLost = PLANT_LOST = 1, "plant_lost";
        /// Overruns skipped more periods in a burst than the configured limit.
        Overruns = OVERRUNS = 2, "overruns";
        /// The servo driver reported a non-zero `JointState::status` ([`crate::messages::drive_status`]).
        Drive = DRIVE = 3, "drive";
        /// A joint's measured position stayed farther from the reference than `[controller]
        /// following_error` for `following_error_cycles` cycles in a row: the robot is not where it
        /// was told to be (blocked, not tracking, or another posture than the controller's).
        FollowingError = FOLLOWING_ERROR = 4, "following_error";
    }
}

/// The phases of a controller cycle, in the order they run, as indices of
/// `ControllerTelemetry::phase_ns`. From the wake-up: the setpoints, the joint state, the
/// cycle's own three (checks and target, resolver step, limits), the reference's publish, then
/// the bookkeeping after it. A holding cycle (no setpoint, stale, fault, braking) has no target
/// or step: its brake counts in `LIMITS`, `TARGET` and `STEP` read 0. Their sum up to `LIMITS`
/// is at most `compute_ns`, which ends when the publish begins.
pub mod phase {
    /// Every setpoint that arrived drained and offered to the stream (the black box's snapshot
    /// and its copy of each included).
    pub const SETPOINTS: usize = 0;
    /// The newest joint state drained.
    pub const STATE: usize = 1;
    /// The cycle's checks and faults, the stream's goal and the smoothed target.
    pub const TARGET: usize = 2;
    /// The resolver's step (RG: eqs 10–15).
    pub const STEP: usize = 3;
    /// The joint limiter and the guard (and the step again when the self-motion gave way), the
    /// error and objective at the new reference, the reference written.
    pub const LIMITS: usize = 4;
    /// The reference published and `reference_ready` notified.
    pub const PUBLISH: usize = 5;
    /// The loop's latency histograms recorded.
    pub const HISTOGRAMS: usize = 6;
    /// The telemetry filled (the end effector's pose: one or two forward kinematics) and sent.
    pub const TELEMETRY: usize = 7;
    /// The black box's copy of the cycle and the allocation count.
    pub const RECORD: usize = 8;
    /// How many.
    pub const COUNT: usize = 9;
    /// Each phase's name, by index.
    pub const NAMES: [&str; COUNT] =
        ["setpoints", "state", "target", "step", "limits", "publish", "histograms", "telemetry", "record"];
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
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
#[cfg_attr(feature = "transport", derive(ZeroCopySend), type_name("rg::Setpoint"))]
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
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
#[cfg_attr(feature = "transport", derive(ZeroCopySend), type_name("rg::JointReference"))]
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
    /// Joint reference, rad (m for a prismatic joint).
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
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
#[cfg_attr(feature = "transport", derive(ZeroCopySend), type_name("rg::JointState"))]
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
    /// Measured joints, rad (m for a prismatic joint).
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
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
#[cfg_attr(feature = "transport", derive(ZeroCopySend), type_name("rg::ControllerTelemetry"))]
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
    /// Where the reference puts the end effector, `f(q_ref)`, in the setpoints' coordinates:
    /// `[x, y, z, rx, ry, rz]` for a pose task (base frame, m and a rotation vector), `[x, y, z]`
    /// for a position task, `[x, y]` for the planar arm; entries past `task_dim` are 0.
    pub pose_reference: [f64; MAX_TASK],
    /// Where the newest joint state puts it, the same way (all 0 before the first state).
    pub pose_measured: [f64; MAX_TASK],
    /// When the state of `pose_measured` arrived (0: none yet).
    pub pose_measured_ns: u64,
    /// The task's coordinates, M.
    pub task_dim: u32,
    /// Zero.
    pub _reserved: u32,
    /// How long each phase of the cycle took, ns, indexed by [`phase`] (saturated at
    /// `u32::MAX`). The phases up to `HISTOGRAMS` are this cycle's; `TELEMETRY` and `RECORD`
    /// come after this sample is sent, so they are the previous cycle's. All zero in a
    /// `SHUTDOWN` sample.
    pub phase_ns: [u32; phase::COUNT],
    /// Zero.
    pub _reserved2: u32,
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
        assert_eq!(size_of::<ControllerTelemetry>(), 264);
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
        assert_eq!(offset_of!(ControllerTelemetry, pose_reference), 112);
        assert_eq!(offset_of!(ControllerTelemetry, pose_measured), 160);
        assert_eq!(offset_of!(ControllerTelemetry, pose_measured_ns), 208);
        assert_eq!(offset_of!(ControllerTelemetry, task_dim), 216);
        assert_eq!(offset_of!(ControllerTelemetry, _reserved), 220);
        assert_eq!(offset_of!(ControllerTelemetry, phase_ns), 224);
        assert_eq!(offset_of!(ControllerTelemetry, _reserved2), 260);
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

    /// The typed values are the wire's codes: each enum round-trips through its code, names
    /// agree with the wire modules' tables, and the status word's constants are its bits.
    #[test]
    fn the_typed_values_are_the_wire_codes() {
        for (i, c) in SetpointCheck::ALL.into_iter().enumerate() {
            assert_eq!((c.code(), SetpointCheck::from_code(c.code())), (i as u32, Some(c)));
            assert_eq!(setpoint_check::name(c.code()), c.name());
        }
        for (i, f) in Fault::ALL.into_iter().enumerate() {
            assert_eq!((f.code(), Fault::from_code(f.code())), (i as u32, Some(f)));
            assert_eq!(fault::name(f.code()), f.name());
        }
        assert_eq!((SetpointCheck::default(), Fault::default()), (SetpointCheck::Ok, Fault::None));
        assert_eq!((Fault::from_code(99), fault::NONE, setpoint_check::JUMP), (None, 0, 5));
        let s = Status::STALE | Status::FAULT;
        assert_eq!(s.bits(), status::STALE | status::FAULT);
        assert!(s.contains(Status::FAULT) && !s.contains(Status::BRAKING) && Status::OK.is_empty());
        assert_eq!(s.names().collect::<Vec<_>>(), ["stale", "fault"]);
        assert_eq!(Status::from_bits(1 << 31).bits(), 1 << 31, "undefined bits are kept");
    }

    #[test]
    fn defaults_carry_the_version() {
        assert_eq!(JointReference::default().layout_version, LAYOUT_VERSION);
        let s = Setpoint::new(3, 10, &[1.0, 2.0]);
        assert_eq!((s.task_dim, s.target[1], s.target[2]), (2, 2.0, 0.0));
    }
}
