//! `rg-controller`: the fixed-rate redundancy-resolution controller's cycle and safety layer.
//!
//! * [`cycle`]: the control cycle's mathematics, transport-free and allocation-free, for any
//!   arm `rg_config::model` builds (planar, Panda, iiwa 14, URDF; position or pose task).
//! * [`safety`]: setpoint checks, the target's speed limit, overrun faults.
//! * [`runner`]: the loop over iceoryx2 the binary runs, one allocation-free pass per wake-up.
//!
//! The configuration it reads is `rg-config`'s; the binary `rg-controller` wires the cycle to
//! iceoryx2 (see `src/main.rs`).
#![deny(missing_docs)]

pub mod cycle;
pub mod runner;
pub mod safety;
pub mod stream;
