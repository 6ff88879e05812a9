//! The loop's settings: which resolver ([`Method`]), how the loop closes ([`Mode`]), how a
//! fault clears ([`FaultReset`]), and everything else of `[controller]` in cycle units
//! ([`Settings`]). rg-config parses and validates them; the cycle only reads them.
use rg_core::smooth_target::TaskBounds;
use rg_ipc::time::Duration;

use crate::model::JointCaps;

/// Which resolver to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "lowercase"))]
pub enum Method {
    /// Plain pseudo-inverse.
    Ps,
    /// Projected Gradient (eq 6).
    Pg,
    /// Reduced Gradient (eqs 10–15).
    Rg,
}

impl Method {
    /// All three, in the paper's order of presentation.
    pub const ALL: [Method; 3] = [Method::Ps, Method::Pg, Method::Rg];

    /// `ps`, `pg` or `rg`.
    pub fn as_str(self) -> &'static str {
        match self {
            Method::Ps => "ps",
            Method::Pg => "pg",
            Method::Rg => "rg",
        }
    }
}

/// How the controller closes its loop and when it cycles.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum Mode {
    /// The paper's kinematic scheme: `q^{k+1} = q^k + dq^k` on the controller's own reference.
    OpenLoop,
    /// `q^k` is the plant's newest measured state (own reference while none is fresh).
    ClosedLoop,
    /// Open loop, but one cycle per arriving setpoint instead of on the clock (for latency
    /// benchmarking and lock-step runs).
    Triggered,
}

impl Mode {
    /// `open_loop`, `closed_loop` or `triggered`.
    pub fn as_str(self) -> &'static str {
        match self {
            Mode::OpenLoop => "open_loop",
            Mode::ClosedLoop => "closed_loop",
            Mode::Triggered => "triggered",
        }
    }
}

/// How a latched fault is cleared.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum FaultReset {
    /// A setpoint carrying `Setpoint::FLAG_RESET`, once the cause is gone.
    Command,
    /// Only a restart of the controller.
    Restart,
}

/// The setpoint stream's settings.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StreamSettings {
    /// `interpolation_delay_ms`.
    pub delay: Duration,
    /// `max_extrapolation_ms`.
    pub max_extrapolation: Duration,
    /// Silence after which another source may take over (the setpoint timeout).
    pub handover: Duration,
    /// `setpoint_source` (0: any).
    pub source_id: u32,
}

/// The controller's settings, in cycle units (from `[controller]` and the rate; rg-config's
/// `ControllerConfig::settings` builds them).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    /// Loop mode.
    pub mode: Mode,
    /// Gradient step per cycle.
    pub alpha: f64,
    /// Period, s.
    pub period_s: f64,
    /// Closed loop: a joint state older than this is not used.
    pub state_timeout: Duration,
    /// Consecutive `PLANT_LOST` cycles that latch a fault.
    pub plant_lost_cycles: u32,
    /// Largest `|q_ref_i − q_measured_i|` before the following-error count starts, rad
    /// (`+∞`: off).
    pub following_error: f64,
    /// Consecutive cycles over [`Settings::following_error`] that latch a fault.
    pub following_error_cycles: u32,
    /// No valid setpoint for this long: hold.
    pub setpoint_timeout: Duration,
    /// The target's bounds per cycle, translation and rotation apart
    /// ([`rg_core::smooth_target`]).
    pub task: TaskBounds,
    /// The caps on every joint's velocity, acceleration and jerk, per joint kind (rad/s, rad/s²,
    /// rad/s³ on revolute joints; m/s, m/s², m/s³ on prismatic ones).
    pub caps: JointCaps,
    /// The setpoint stream's interpolation, extrapolation and source.
    pub stream: StreamSettings,
    /// Overrun-burst limit in periods (0: off).
    pub overrun_fault_periods: u64,
    /// How a fault is cleared.
    pub fault_reset: FaultReset,
}
