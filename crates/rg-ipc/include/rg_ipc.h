/*
 * rg_ipc.h: the reduced-gradient controller's shared-memory contract for C and C++ peers
 * (servo drivers, planners), layout version 5. It mirrors crates/rg-ipc/src/messages.rs, whose
 * documentation is the reference: units (SI, base frame; a pose is [x, y, z, rx, ry, rz], a
 * rotation vector in rad), counts, sequence numbers, CLOCK_MONOTONIC stamps.
 *
 * Written by hand, not generated: the C++ type-name member iceoryx2's C++ binding reads and the
 * static assertions are not what a generator writes. crates/rg-ipc/tests/c_header.rs compiles
 * this header with the machine's C and C++ compilers and fails if any size, offset or constant
 * differs from the Rust definitions.
 *
 * Little-endian, natural alignment, no implicit padding: every gap is an explicit _reserved
 * field, written as zero.
 */
#ifndef RG_IPC_H
#define RG_IPC_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define RG_LAYOUT_VERSION 6u
#define RG_MAX_JOINTS 8
#define RG_MAX_TASK 6

/* Indices of RgControllerTelemetry.phase_ns: the phases of a cycle, in the order they run
 * (crates/rg-ipc/src/messages.rs, module phase). */
#define RG_PHASE_SETPOINTS 0
#define RG_PHASE_STATE 1
#define RG_PHASE_TARGET 2
#define RG_PHASE_STEP 3
#define RG_PHASE_LIMITS 4
#define RG_PHASE_PUBLISH 5
#define RG_PHASE_HISTOGRAMS 6
#define RG_PHASE_TELEMETRY 7
#define RG_PHASE_RECORD 8
#define RG_PHASE_COUNT 9

/* Status bits of RgJointReference.status and RgControllerTelemetry.status. */
#define RG_STATUS_OK 0u
#define RG_STATUS_NO_SETPOINT (1u << 0)
#define RG_STATUS_STALE (1u << 1)
#define RG_STATUS_SETPOINT_REJECTED (1u << 2)
#define RG_STATUS_DEGENERATE (1u << 3)
#define RG_STATUS_VELOCITY_LIMITED (1u << 4)
#define RG_STATUS_POSITION_CLAMPED (1u << 5)
#define RG_STATUS_PLANT_LOST (1u << 6)
#define RG_STATUS_GUARD_TRIPPED (1u << 7)
#define RG_STATUS_OVERRUN (1u << 8)
#define RG_STATUS_FAULT (1u << 9)
#define RG_STATUS_SHUTDOWN (1u << 10)
#define RG_STATUS_TARGET_LIMITED (1u << 11)
#define RG_STATUS_STEP_BOUNDED (1u << 12)
#define RG_STATUS_ACCELERATION_LIMITED (1u << 13)
#define RG_STATUS_BRAKING (1u << 14)
#define RG_STATUS_EXTRAPOLATING (1u << 15)
#define RG_STATUS_JERK_LIMITED (1u << 16)
#define RG_STATUS_SELF_MOTION_LIMITED (1u << 17)
#define RG_STATUS_BOUND_HELD (1u << 18)
#define RG_STATUS_TASK_INFEASIBLE (1u << 19)

/* setpoint_check codes: why the newest setpoint was refused or limited. */
#define RG_CHECK_OK 0u
#define RG_CHECK_WRONG_VERSION 1u
#define RG_CHECK_WRONG_DIMENSION 2u
#define RG_CHECK_NON_FINITE 3u
#define RG_CHECK_UNREACHABLE 4u
#define RG_CHECK_JUMP 5u
#define RG_CHECK_OUT_OF_ORDER 6u
#define RG_CHECK_OTHER_SOURCE 7u
#define RG_CHECK_BAD_STAMP 8u

/* fault codes: why FAULT is latched. */
#define RG_FAULT_NONE 0u
#define RG_FAULT_PLANT_LOST 1u
#define RG_FAULT_OVERRUNS 2u
#define RG_FAULT_DRIVE 3u
#define RG_FAULT_FOLLOWING_ERROR 4u

/* RgJointState.status bits (any non-zero status latches RG_FAULT_DRIVE). */
#define RG_DRIVE_STATUS_OK 0u
#define RG_DRIVE_STATUS_DRIVE_FAULT (1u << 0)
#define RG_DRIVE_STATUS_EMERGENCY_STOP (1u << 1)
#define RG_DRIVE_STATUS_NOT_ENABLED (1u << 2)
#define RG_DRIVE_STATUS_REFERENCE_REFUSED (1u << 3)

/* RgSetpoint.flags */
#define RG_SETPOINT_FLAG_FEED_FORWARD 1u
#define RG_SETPOINT_FLAG_RESET 2u
#define RG_SETPOINT_FLAG_RELEASE 4u

/* A task-space target for the controller (service rg/<instance>/setpoint). */
typedef struct RgSetpoint {
#ifdef __cplusplus
    static constexpr const char* IOX2_TYPE_NAME = "rg::Setpoint";
#endif
    uint32_t layout_version; /* RG_LAYOUT_VERSION */
    uint32_t task_dim;       /* valid entries of target: the task's M (2, 3 or 6) */
    uint64_t seq;            /* from 1, +1 per setpoint */
    uint64_t stamp_ns;       /* time the target is for, CLOCK_MONOTONIC ns (0: arrival); increasing */
    uint32_t flags;          /* RG_SETPOINT_FLAG_* */
    uint32_t source_id;      /* sender id, matched against setpoint_source when set (0: none) */
    double target[RG_MAX_TASK];       /* m; pose: [x, y, z, rx, ry, rz], rotation vector in rad */
    double feed_forward[RG_MAX_TASK]; /* m/s, rad/s (angular velocity), base frame (with RG_SETPOINT_FLAG_FEED_FORWARD) */
    uint64_t _reserved2;     /* zero */
} RgSetpoint;

/* The controller's joint reference for the servos (service rg/<instance>/reference). */
typedef struct RgJointReference {
#ifdef __cplusplus
    static constexpr const char* IOX2_TYPE_NAME = "rg::JointReference";
#endif
    uint32_t layout_version;
    uint32_t joint_count;       /* valid entries of q_ref */
    uint64_t seq;               /* from 1, one per controller cycle */
    uint64_t setpoint_seq;      /* the setpoint answered (0: none yet) */
    uint64_t setpoint_stamp_ns; /* that setpoint's stamp_ns */
    uint64_t cycle_start_ns;    /* when the cycle woke */
    uint64_t publish_ns;        /* when this was published */
    uint32_t status;            /* RG_STATUS_* bits */
    uint32_t basis_mask;        /* bit i: joint i is basic (RG) */
    double objective;           /* H(q_ref) */
    double task_error;          /* position error, m (planar arm: its unit) */
    double q_ref[RG_MAX_JOINTS]; /* joint reference, rad (m for a prismatic joint) */
    uint32_t setpoint_check;    /* RG_CHECK_* of the newest setpoint received */
    uint32_t fault;             /* RG_FAULT_* latched (0: none) */
    double orientation_error;   /* rad (0 without orientation) */
    uint64_t step_done_ns;      /* when the cycle's computation ended, before publishing */
    uint64_t inputs_ns;         /* when the cycle had taken in its setpoints and state (0: not stamped) */
} RgJointReference;

/* Measured joint state from the plant or servo driver (service rg/<instance>/state).
 * A driver's lifecycle (crates/rg-ipc/README.md, "The driver's lifecycle"): enable the drives,
 * then publish the measured posture at its own rate before any reference exists; refuse a first
 * reference of a run that is not that posture (RG_DRIVE_STATUS_REFERENCE_REFUSED, do not move);
 * brake and hold when references stop; hold after the reference with the SHUTDOWN status bit
 * and keep publishing; a reference seq lower than the last one begins a new run. */
typedef struct RgJointState {
#ifdef __cplusplus
    static constexpr const char* IOX2_TYPE_NAME = "rg::JointState";
#endif
    uint32_t layout_version;
    uint32_t joint_count;          /* valid entries of q */
    uint64_t seq;                  /* from 1 */
    uint64_t stamp_ns;             /* measurement time (freshness is judged by arrival) */
    uint64_t reference_seq;        /* the newest reference seq applied (0: none) */
    double q[RG_MAX_JOINTS];       /* measured joints, rad (m for a prismatic joint) */
    uint32_t status;               /* RG_DRIVE_STATUS_* (0 = ok; bits 16-31 driver-specific) */
    uint32_t _reserved;            /* zero */
    uint64_t reference_received_ns; /* when reference_seq was taken in (0: none yet) */
} RgJointState;

/* Per-cycle timing and health of the controller (service rg/<instance>/telemetry). */
typedef struct RgControllerTelemetry {
#ifdef __cplusplus
    static constexpr const char* IOX2_TYPE_NAME = "rg::ControllerTelemetry";
#endif
    uint32_t layout_version;
    uint32_t status;                 /* RG_STATUS_* of this cycle */
    uint64_t cycle;                  /* equals the reference seq */
    uint64_t cycle_start_ns;
    int64_t wakeup_lateness_ns;      /* wake-up minus deadline */
    uint64_t compute_ns;             /* publish minus wake-up */
    uint64_t overruns;               /* periods skipped so far */
    uint64_t allocations;            /* in steady-state cycles so far (stays 0) */
    uint64_t setpoint_age_ns;
    uint64_t guard_trips;
    uint64_t connection_allocations; /* made by iceoryx2 when a peer (re)connected */
    uint64_t longest_skip;
    uint32_t setpoint_check;
    uint32_t fault;
    uint64_t refused_setpoints;      /* setpoints refused so far, every code */
    uint64_t other_source_setpoints; /* of those, RG_CHECK_OTHER_SOURCE */
    double pose_reference[RG_MAX_TASK]; /* f(q_ref): [x, y, z, rx, ry, rz] (pose), [x, y, z], [x, y]; rest 0 */
    double pose_measured[RG_MAX_TASK];  /* f(q) of the newest joint state, the same way (0: none yet) */
    uint64_t pose_measured_ns;       /* when that state arrived (0: none yet) */
    uint32_t task_dim;               /* M */
    uint32_t _reserved;
    uint32_t phase_ns[RG_PHASE_COUNT]; /* ns each phase took, RG_PHASE_*; TELEMETRY and RECORD: the previous cycle's */
    uint32_t _reserved2;
} RgControllerTelemetry;

#ifdef __cplusplus
#define RG_STATIC_ASSERT static_assert
#else
#define RG_STATIC_ASSERT _Static_assert
#endif

RG_STATIC_ASSERT(sizeof(RgSetpoint) == 136, "RgSetpoint size");
RG_STATIC_ASSERT(offsetof(RgSetpoint, task_dim) == 4, "RgSetpoint.task_dim");
RG_STATIC_ASSERT(offsetof(RgSetpoint, seq) == 8, "RgSetpoint.seq");
RG_STATIC_ASSERT(offsetof(RgSetpoint, stamp_ns) == 16, "RgSetpoint.stamp_ns");
RG_STATIC_ASSERT(offsetof(RgSetpoint, flags) == 24, "RgSetpoint.flags");
RG_STATIC_ASSERT(offsetof(RgSetpoint, source_id) == 28, "RgSetpoint.source_id");
RG_STATIC_ASSERT(offsetof(RgSetpoint, target) == 32, "RgSetpoint.target");
RG_STATIC_ASSERT(offsetof(RgSetpoint, feed_forward) == 80, "RgSetpoint.feed_forward");
RG_STATIC_ASSERT(offsetof(RgSetpoint, _reserved2) == 128, "RgSetpoint._reserved2");

RG_STATIC_ASSERT(sizeof(RgJointReference) == 168, "RgJointReference size");
RG_STATIC_ASSERT(offsetof(RgJointReference, joint_count) == 4, "RgJointReference.joint_count");
RG_STATIC_ASSERT(offsetof(RgJointReference, seq) == 8, "RgJointReference.seq");
RG_STATIC_ASSERT(offsetof(RgJointReference, setpoint_seq) == 16, "RgJointReference.setpoint_seq");
RG_STATIC_ASSERT(offsetof(RgJointReference, setpoint_stamp_ns) == 24, "RgJointReference.setpoint_stamp_ns");
RG_STATIC_ASSERT(offsetof(RgJointReference, cycle_start_ns) == 32, "RgJointReference.cycle_start_ns");
RG_STATIC_ASSERT(offsetof(RgJointReference, publish_ns) == 40, "RgJointReference.publish_ns");
RG_STATIC_ASSERT(offsetof(RgJointReference, status) == 48, "RgJointReference.status");
RG_STATIC_ASSERT(offsetof(RgJointReference, basis_mask) == 52, "RgJointReference.basis_mask");
RG_STATIC_ASSERT(offsetof(RgJointReference, objective) == 56, "RgJointReference.objective");
RG_STATIC_ASSERT(offsetof(RgJointReference, task_error) == 64, "RgJointReference.task_error");
RG_STATIC_ASSERT(offsetof(RgJointReference, q_ref) == 72, "RgJointReference.q_ref");
RG_STATIC_ASSERT(offsetof(RgJointReference, setpoint_check) == 136, "RgJointReference.setpoint_check");
RG_STATIC_ASSERT(offsetof(RgJointReference, fault) == 140, "RgJointReference.fault");
RG_STATIC_ASSERT(offsetof(RgJointReference, orientation_error) == 144, "RgJointReference.orientation_error");
RG_STATIC_ASSERT(offsetof(RgJointReference, step_done_ns) == 152, "RgJointReference.step_done_ns");
RG_STATIC_ASSERT(offsetof(RgJointReference, inputs_ns) == 160, "RgJointReference.inputs_ns");

RG_STATIC_ASSERT(sizeof(RgJointState) == 112, "RgJointState size");
RG_STATIC_ASSERT(offsetof(RgJointState, joint_count) == 4, "RgJointState.joint_count");
RG_STATIC_ASSERT(offsetof(RgJointState, seq) == 8, "RgJointState.seq");
RG_STATIC_ASSERT(offsetof(RgJointState, stamp_ns) == 16, "RgJointState.stamp_ns");
RG_STATIC_ASSERT(offsetof(RgJointState, reference_seq) == 24, "RgJointState.reference_seq");
RG_STATIC_ASSERT(offsetof(RgJointState, q) == 32, "RgJointState.q");
RG_STATIC_ASSERT(offsetof(RgJointState, status) == 96, "RgJointState.status");
RG_STATIC_ASSERT(offsetof(RgJointState, _reserved) == 100, "RgJointState._reserved");
RG_STATIC_ASSERT(offsetof(RgJointState, reference_received_ns) == 104, "RgJointState.reference_received_ns");

RG_STATIC_ASSERT(sizeof(RgControllerTelemetry) == 264, "RgControllerTelemetry size");
RG_STATIC_ASSERT(offsetof(RgControllerTelemetry, status) == 4, "RgControllerTelemetry.status");
RG_STATIC_ASSERT(offsetof(RgControllerTelemetry, cycle) == 8, "RgControllerTelemetry.cycle");
RG_STATIC_ASSERT(offsetof(RgControllerTelemetry, cycle_start_ns) == 16, "RgControllerTelemetry.cycle_start_ns");
RG_STATIC_ASSERT(offsetof(RgControllerTelemetry, wakeup_lateness_ns) == 24, "RgControllerTelemetry.wakeup_lateness_ns");
RG_STATIC_ASSERT(offsetof(RgControllerTelemetry, compute_ns) == 32, "RgControllerTelemetry.compute_ns");
RG_STATIC_ASSERT(offsetof(RgControllerTelemetry, overruns) == 40, "RgControllerTelemetry.overruns");
RG_STATIC_ASSERT(offsetof(RgControllerTelemetry, allocations) == 48, "RgControllerTelemetry.allocations");
RG_STATIC_ASSERT(offsetof(RgControllerTelemetry, setpoint_age_ns) == 56, "RgControllerTelemetry.setpoint_age_ns");
RG_STATIC_ASSERT(offsetof(RgControllerTelemetry, guard_trips) == 64, "RgControllerTelemetry.guard_trips");
RG_STATIC_ASSERT(offsetof(RgControllerTelemetry, connection_allocations) == 72, "RgControllerTelemetry.connection_allocations");
RG_STATIC_ASSERT(offsetof(RgControllerTelemetry, longest_skip) == 80, "RgControllerTelemetry.longest_skip");
RG_STATIC_ASSERT(offsetof(RgControllerTelemetry, setpoint_check) == 88, "RgControllerTelemetry.setpoint_check");
RG_STATIC_ASSERT(offsetof(RgControllerTelemetry, fault) == 92, "RgControllerTelemetry.fault");
RG_STATIC_ASSERT(offsetof(RgControllerTelemetry, refused_setpoints) == 96, "RgControllerTelemetry.refused_setpoints");
RG_STATIC_ASSERT(offsetof(RgControllerTelemetry, other_source_setpoints) == 104, "RgControllerTelemetry.other_source_setpoints");
RG_STATIC_ASSERT(offsetof(RgControllerTelemetry, pose_reference) == 112, "RgControllerTelemetry.pose_reference");
RG_STATIC_ASSERT(offsetof(RgControllerTelemetry, pose_measured) == 160, "RgControllerTelemetry.pose_measured");
RG_STATIC_ASSERT(offsetof(RgControllerTelemetry, pose_measured_ns) == 208, "RgControllerTelemetry.pose_measured_ns");
RG_STATIC_ASSERT(offsetof(RgControllerTelemetry, task_dim) == 216, "RgControllerTelemetry.task_dim");
RG_STATIC_ASSERT(offsetof(RgControllerTelemetry, _reserved) == 220, "RgControllerTelemetry._reserved");

#ifdef __cplusplus
}
#endif

#endif /* RG_IPC_H */
