//! `rg-controller`: the fixed-rate redundancy-resolution controller, and the configuration that
//! controller, plant and harness share.
//!
//! * [`config`]: the system configuration file (`config/default.toml`).
//! * [`scenario`]: the paper's scenarios (`config/paper/*.toml`): arm, path, objective.
//! * [`cycle`]: the control cycle's mathematics, transport-free and allocation-free.
//! * [`safety`]: setpoint checks, target and output limits, the output guard, overrun faults.
//! * [`alloc_judge`]: connection vs steady-state allocations of the cycle.
//! * [`stats`]: the preallocated latency histograms the binaries record into.
//!
//! The binary `rg-controller` wires these to iceoryx2 (see `src/main.rs`).
#![deny(missing_docs)]

pub mod alloc_judge;
pub mod config;
pub mod cycle;
pub mod error;
pub mod safety;
pub mod scenario;
pub mod stats;

pub use config::{Mode, SystemConfig};
pub use error::ConfigError;
