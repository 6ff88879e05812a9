//! `rg-harness`: scenarios, measurement and reports for the reduced-gradient controller.
//!
//! * [`paper`]: the paper's section-5 scenarios run offline (no IPC), with CSV, JSON and plots.
//! * [`live`]: `rg-harness run`, the three processes over iceoryx2, and its report.
//! * [`plot`]: PNG figures in the style of the paper's.
//! * [`replay`]: `rg-harness replay`, the controller's cycle re-run on a black-box recording.
//! * [`render`]: `rg-harness render`, a live run drawn by MuJoCo offscreen.
#![deny(missing_docs)]

pub mod bench;
pub mod live;
pub mod monitor;
pub mod paper;
pub mod plot;
pub mod render;
pub mod replay;
pub mod streams;
pub mod venv;

pub use rg_config::ConfigError;
