//! The kinematic model a resolver works on: `p = f(q)` (eq 1) and `J(q)` (eq 2).
use crate::{Matrix, Vector};

/// Forward kinematics and task Jacobian of a chain with `N` joints and an `M`-dimensional task.
///
/// The joint coordinates are whatever the implementor documents (the planar arm uses the
/// paper's *absolute* angles); objectives and resolvers only need them to be consistent.
pub trait Kinematics<const N: usize, const M: usize> {
    /// Task coordinates `p = f(q)` (eq 1).
    fn task(&self, q: &Vector<N>) -> Vector<M>;

    /// Task coordinates and the `M×N` task Jacobian `J = ∂f/∂q` (eq 2), in one pass.
    fn task_jacobian(&self, q: &Vector<N>) -> (Vector<M>, Matrix<M, N>);

    /// Displacement in task space that takes `from` to `to`; plain subtraction by default.
    ///
    /// Tasks whose coordinates are not a vector space (orientation) override this.
    #[inline]
    fn task_delta(&self, from: &Vector<M>, to: &Vector<M>) -> Vector<M> {
        to - from
    }
}
