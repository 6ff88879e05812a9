//! `rg-harness`: scenarios, measurement and reports for the reduced-gradient controller.
//!
//! * [`paper`]: the paper's section-5 scenarios run offline (no IPC), with CSV, JSON and plots.
//! * [`plot`]: PNG figures in the style of the paper's.
#![deny(missing_docs)]

pub mod error;
pub mod paper;
pub mod plot;

pub use error::ConfigError;
