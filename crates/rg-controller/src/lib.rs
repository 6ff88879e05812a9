//! `rg-controller`: the fixed-rate redundancy-resolution controller's loop over iceoryx2.
//!
//! * [`runner`]: the loop the binary runs, one allocation-free pass per wake-up around
//!   `rg_cycle`'s cycle.
//! * [`process`]: the process around it (command line, start-up, shut-down, exit codes), which
//!   the binary `rg-controller` runs.
//! * [`recorder`]: the black box's writer thread.
//!
//! The cycle itself (mathematics, safety layer, setpoint stream, black-box recording) is the
//! library `rg-cycle`, which the harness's replay runs too; the configuration it reads is
//! `rg-config`'s; this crate wires the cycle to iceoryx2.
#![deny(missing_docs)]

pub mod process;
pub mod recorder;
pub mod runner;
