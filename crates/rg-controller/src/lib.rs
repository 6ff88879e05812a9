//! `rg-controller`: the fixed-rate redundancy-resolution controller's loop over iceoryx2.
//!
//! * [`runner`]: the loop the binary runs, one allocation-free pass per wake-up around
//!   `rg_cycle`'s cycle.
//!
//! The cycle itself (mathematics, safety layer, setpoint stream, black-box recording) is the
//! library `rg-cycle`, which the harness's replay runs too; the configuration it reads is
//! `rg-config`'s; the binary `rg-controller` wires the cycle to iceoryx2 (see `src/main.rs`).
#![deny(missing_docs)]

pub mod recorder;
pub mod runner;
