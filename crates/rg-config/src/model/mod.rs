//! The [`rg_model::Model`] a scenario describes, and the one place that turns a joint count and
//! a task size known at run time into the compile-time `N`, `M`, `R = N − M` the cycle needs.
//!
//! [`Scenario::visit`](crate::Scenario::visit) builds the model (kinematics, objective, start,
//! joint bounds, reach, path) and hands it to a [`ModelVisitor`], monomorphised for each
//! supported shape:
//!
//! | arm | N | task | M | R |
//! |---|---|---|---|---|
//! | planar (paper) | 3–6 | position in the plane | 2 | N − 2 |
//! | chain (Panda, iiwa 14, UR5e, URDF) | 6–8 | pose | 6 | N − 6 |
//! | chain | 3–8 | position | 3 | N − 3 |
//!
//! R = 0 (N = M) is a non-redundant arm: RG's basis is every joint, the step is `J⁻¹ dp` and the
//! objective moves nothing.
//!
//! Code off the hot path (reports, the plant, the harness's streams) uses the same models through
//! [`Scenario::evaluator`](crate::Scenario::evaluator), a `dyn` view with slices in and out.
//!
//! One idea per module: the models built from a scenario and the shape dispatch (`build`), the
//! slice view (`evaluate`). The model itself, its objectives and the resolver dispatch are
//! rg-model's, which parses nothing.
mod build;
mod evaluate;

pub use build::{ModelVisitor, Unsupported};
pub use evaluate::Evaluate;
