//! `rg-core`: redundancy resolution for robot arms with the Reduced Gradient (RG) method of
//! De Luca & Oriolo, "The reduced gradient method for solving redundancy in robot arms" (1991),
//! plus the Projected Gradient (PG, eq 6) and plain pseudo-inverse (PS) baselines.
//!
//! Everything here is `no_std`, allocation-free and sized at compile time: `N` joints, `M` task
//! coordinates and, for RG, `R = N − M` free joints (checked at compile time).
//!
//! **Model and data**, as in Pinocchio: a model (a kinematics, an objective, a resolver's
//! settings) is immutable; what one posture gives is the model's per-step data
//! ([`kinematics::Kinematics::Data`]: a chain's frames), filled once by
//! [`kinematics::Kinematics::forward`] and read by the Jacobian, the task error and the
//! objectives, `f(model, data, input)`. A step is `resolver.step(kin, &mut data, objective,
//! input)`.
//!
//! * [`kinematics::Kinematics`]: forward kinematics into the per-step data, the task Jacobian
//!   and the task error.
//! * [`planar::Planar`]: the paper's planar arm (absolute joint angles, eq 24).
//! * [`chain::Chain`]: spatial serial chains (DH, modified DH), FK + geometric Jacobian; Panda, iiwa 14.
//! * `urdf` (feature `urdf`, std, start-up only): a [`chain::Chain`] from a URDF file.
//! * [`task`]: position (M = 3) and pose (M = 6, rotation log map) tasks on a chain.
//! * [`objective`]: the objective trait and H1 (eq 25), H2 (eq 26), H3 (eq 27); for spatial
//!   chains manipulability `√det(J Jᵀ)` and capsule–sphere clearance, all with analytic gradients.
//! * [`linalg`]: the small `M×M` solves (closed form for 2×2 and 3×3, fixed-size pivoted LU above).
//! * [`limits`]: the one joint limiter (position, velocity, acceleration, jerk, room to stop), and
//!   the box of steps the limits allow a period, which the RG step keeps to.
//! * [`smooth_target`]: the task target the resolver tracks, following the setpoints' goal
//!   under task-space velocity, acceleration and jerk bounds.
//! * [`basis`]: choice of the basic joints `q_a` (best-conditioned `J_a`, with hysteresis).
//! * [`resolver`]: [`resolver::ReducedGradient`], [`resolver::ProjectedGradient`],
//!   [`resolver::PseudoInverse`], one trait, same inputs and diagnostics.
//! * [`sincos`]: the sines and cosines of all joints at once (a vectorisable kernel).
//! * [`snapshot`]: a resolver's mutable state saved to words and restored bit for bit (for
//!   the controller's black-box replay).
#![cfg_attr(not(test), no_std)]
#![deny(missing_docs)]

#[cfg(feature = "urdf")]
extern crate std;

pub mod basis;
pub mod chain;
#[cfg(test)]
mod golden;
pub mod kinematics;
pub mod limits;
pub mod linalg;
pub(crate) mod math;
pub mod objective;
pub mod planar;
pub mod resolver;
pub mod sincos;
pub mod smooth_target;
pub mod snapshot;
pub mod task;
#[cfg(feature = "urdf")]
pub mod urdf;

pub use nalgebra;

/// Column vector of `D` f64 values.
pub type Vector<const D: usize> = nalgebra::SVector<f64, D>;
/// `R×C` f64 matrix, stored on the stack.
pub type Matrix<const R: usize, const C: usize> = nalgebra::SMatrix<f64, R, C>;
