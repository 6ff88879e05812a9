//! `rg-model`: what the controller builds once at start-up and then only reads, apart from
//! how it is configured. Pinocchio's split: this is the immutable model; the per-step data is
//! rg-core's (`Kinematics::Data`), the state rg-cycle's.
//!
//! * [`model`]: a scenario's [`Model`]: kinematics, objective, start, joint bounds, reach,
//!   path, resolver settings; the error split into position and orientation.
//! * [`path`]: the end-effector paths a scenario may run ([`PathSpec`]).
//! * [`objectives`]: the scenarios' objectives (the planar H1–H3, a chain's weighted sum).
//! * [`resolver`]: the one resolver dispatch over [`Method`] ([`AnyResolver`]).
//! * [`settings`]: the loop's [`Settings`] in cycle units, [`Method`], [`Mode`], [`FaultReset`].
//!
//! rg-config parses and validates the files and builds these values; rg-cycle runs on them.
//! Neither TOML nor serde is a dependency: the `serde` feature (which rg-config enables) adds
//! the derives to the enums a file names, so the real-time crate builds without them.
#![deny(missing_docs)]

pub mod model;
pub mod objectives;
pub mod path;
pub mod resolver;
pub mod settings;

pub use model::{split, Caps, JointBounds, JointCaps, Model};
pub use objectives::{ChainObjective, ScenarioObjective, MAX_OBSTACLES};
pub use path::PathSpec;
pub use resolver::AnyResolver;
pub use settings::{FaultReset, Method, Mode, Settings, StreamSettings};
