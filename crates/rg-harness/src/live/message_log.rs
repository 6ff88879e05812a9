//! Everything a run received, in arrival order.
use rg_ipc::{ControllerTelemetry, JointReference, JointState};

use super::PathClock;

/// One setpoint the harness sent.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Sent {
    /// Its `stamp_ns` (a streamed setpoint is stamped with its nominal time and sent once the
    /// harness woke, later).
    pub stamp_ns: u64,
    /// When it was handed to iceoryx2 (the round trip's start, `bench::hops`).
    pub sent_ns: u64,
    /// When its send returned: from then on it is visible to the controller's next drain
    /// (`report::AfterHold::behind`).
    pub visible_ns: u64,
}

/// Everything received during a run.
#[derive(Debug, Default)]
pub struct MessageLog {
    /// References with their receive time, in arrival order.
    pub references: Vec<(JointReference, u64)>,
    /// Joint states.
    pub states: Vec<JointState>,
    /// Telemetry.
    pub telemetry: Vec<ControllerTelemetry>,
    /// Setpoints sent.
    pub setpoints_sent: u64,
    /// Every setpoint sent, in order.
    pub sent: Vec<Sent>,
    /// When the first of them was sent (CLOCK_MONOTONIC ns; 0: none): references answering an
    /// earlier setpoint (another harness's, before an attach) are not this run's.
    pub first_setpoint_ns: u64,
    /// Stream periods an injection (`--inject`) changed, per kind name: a setpoint altered, or
    /// none sent (`pause`), held back (`late_burst`), or one more from the second publisher
    /// (`second_source`).
    pub injected: std::collections::BTreeMap<&'static str, u64>,
    /// Setpoint periods the harness itself skipped (it was late by more than a period).
    pub setpoint_periods_skipped: u64,
    /// The streamed path's clock (`None` in lock step).
    pub path_clock: Option<PathClock>,
}
