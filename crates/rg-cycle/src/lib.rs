//! `rg-cycle`: the controller's cycle, apart from any transport — the code `rg-controller` runs
//! once per period and `rg-harness replay` re-runs on a recording.
//!
//! * [`cycle`]: the control cycle's mathematics, allocation-free, for any arm `rg_config::model`
//!   builds (planar, Panda, iiwa 14, URDF; position or pose task). A
//!   [`cycle::Controller`] is its immutable [`cycle::ControllerModel`] and one state value,
//!   [`cycle::ControllerState`]; it works in the typed status, fault and setpoint-check values
//!   of `rg_ipc::messages` and writes their codes only into the wire structs.
//! * [`safety`]: setpoint checks, the target's speed limit, overrun faults.
//! * [`stream`]: the accepted setpoints and the per-cycle target made of them.
//! * [`recording`]: the black box: a preallocated ring of every cycle's inputs and outputs with
//!   snapshots of the controller's state, its file format, and the replay.
//!
//! A library of its own because two processes need it: the controller runs it, the harness
//! replays it (a process crate never imports another).
#![deny(missing_docs)]

pub mod cycle;
pub mod recording;
pub mod safety;
pub mod stream;
