//! `rg-config`: what the three processes and the offline runner share, apart from the wire
//! contract (`rg-ipc`): the system configuration, the scenarios and the models built from them.
//!
//! * [`system`]: the system configuration file (`config/default.toml`): instance, scenario,
//!   `[controller]`, `[plant]`, `[harness]`.
//! * [`scenario`]: scenarios, planar (`config/paper/*.toml`) or spatial (`config/robots/*.toml`).
//! * [`robot`]: the Panda, the iiwa 14 and URDF chains, tools and limit overrides.
//! * [`model`]: the [`rg_model::Model`] of a scenario, and the one dispatch from run-time
//!   shapes to the compile-time `N`, `M`, `R`.
//!
//! The values it builds (models, settings, the enums a file names) are rg-model's, so the
//! real-time crates use them without TOML or serde; this crate parses and validates.
//!
//! Every error names the file and the dotted key, with the allowed values ([`ConfigError`]).
#![deny(missing_docs)]

pub mod error;
pub mod model;
pub mod robot;
pub mod scenario;
pub mod system;

pub use error::ConfigError;
pub use model::{Evaluate, ModelVisitor};
pub use scenario::{Method, Scenario};
pub use system::{Mode, SystemConfig};
