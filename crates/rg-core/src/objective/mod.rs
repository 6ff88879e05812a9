//! Objectives `H(q)` to be *maximised* by the spare degrees of freedom (eq 3).
//!
//! Every objective gives its value and its analytic gradient `∇_q H` (no finite differences in
//! the cycle); tests check each gradient against central differences.
//!
//! **One forward kinematics per step.** A resolver computes the chain's frames at `q` for the
//! Jacobian anyway ([`Kinematics::jacobian_frames`](crate::kinematics::Kinematics::jacobian_frames)),
//! or is handed them by its caller ([`Resolver::step_prepared`](crate::resolver::Resolver::step_prepared));
//! it hands them to [`Objective::value_gradient_in`], and the objectives that need the chain
//! (manipulability, clearance) read them instead of running their own (Pinocchio's split: the
//! immutable model in the objective, the per-step data passed in).
use crate::chain::Frames;
use crate::Vector;

mod clearance;
mod joint_range;
mod manipulability;
mod obstacle;

pub use clearance::{CapsuleClearance, Sphere};
pub use joint_range::{JointCoordinates, JointRange};
pub use manipulability::{jacobian_derivative, Manipulability, PlanarManipulability};
pub use obstacle::PlanarLinkLineDistance;

/// A scalar criterion of the joint configuration, to be maximised.
pub trait Objective<const N: usize> {
    /// `H(q)`.
    fn value(&self, q: &Vector<N>) -> f64;

    /// `∇_q H(q)` (a column, the paper's `(∂H/∂q)ᵀ`).
    fn gradient(&self, q: &Vector<N>) -> Vector<N>;

    /// Value and gradient together; override when they share work.
    #[inline]
    fn value_gradient(&self, q: &Vector<N>) -> (f64, Vector<N>) {
        (self.value(q), self.gradient(q))
    }

    /// Whether the `_in` methods read the frames: the resolvers ask for the chain's frames
    /// only then (carrying them costs the other objectives a few per cent of a step).
    #[inline]
    fn uses_frames(&self) -> bool {
        false
    }

    /// `H(q)`, given the frames at `q` of the objective's own chain when the caller has them
    /// (see the module docs); the same value as [`Objective::value`].
    #[inline]
    fn value_in(&self, q: &Vector<N>, frames: Option<&Frames<N>>) -> f64 {
        let _ = frames;
        self.value(q)
    }

    /// [`Objective::value_gradient`], given the frames at `q` of the objective's own chain when
    /// the caller has them; objectives of a chain override it to skip their forward kinematics.
    #[inline]
    fn value_gradient_in(&self, q: &Vector<N>, frames: Option<&Frames<N>>) -> (f64, Vector<N>) {
        let _ = frames;
        self.value_gradient(q)
    }
}

/// An objective that runs its own kinematics: it forwards `value`, `gradient` and
/// `value_gradient` and says it reads no frames, so a resolver's frames never reach it. For an
/// objective on a chain other than the task's (the frames a resolver passes are the task's), and
/// to compare a step with and without shared frames.
#[derive(Clone, Copy)]
pub struct OwnKinematics<'a, const N: usize>(pub &'a dyn Objective<N>);

impl<const N: usize> Objective<N> for OwnKinematics<'_, N> {
    fn value(&self, q: &Vector<N>) -> f64 {
        self.0.value(q)
    }
    fn gradient(&self, q: &Vector<N>) -> Vector<N> {
        self.0.gradient(q)
    }
    fn value_gradient(&self, q: &Vector<N>) -> (f64, Vector<N>) {
        self.0.value_gradient(q)
    }
}

/// `H = 0`: no optimisation (what the plain pseudo-inverse does).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Zero;

impl<const N: usize> Objective<N> for Zero {
    #[inline]
    fn value(&self, _q: &Vector<N>) -> f64 {
        0.0
    }
    #[inline]
    fn gradient(&self, _q: &Vector<N>) -> Vector<N> {
        Vector::zeros()
    }
}

/// `H = Σ w_k H_k`, over borrowed terms (no allocation: the caller owns the slice).
#[derive(Clone, Copy)]
pub struct WeightedSum<'a, const N: usize> {
    /// `(w_k, H_k)` pairs.
    pub terms: &'a [(f64, &'a dyn Objective<N>)],
}

impl<const N: usize> Objective<N> for WeightedSum<'_, N> {
    fn value(&self, q: &Vector<N>) -> f64 {
        self.value_in(q, None)
    }
    fn gradient(&self, q: &Vector<N>) -> Vector<N> {
        let mut g = Vector::zeros();
        for (w, h) in self.terms {
            g += h.gradient(q) * *w;
        }
        g
    }
    fn value_gradient(&self, q: &Vector<N>) -> (f64, Vector<N>) {
        self.value_gradient_in(q, None)
    }
    fn uses_frames(&self) -> bool {
        self.terms.iter().any(|(_, h)| h.uses_frames())
    }
    fn value_in(&self, q: &Vector<N>, frames: Option<&Frames<N>>) -> f64 {
        self.terms.iter().map(|(w, h)| w * h.value_in(q, frames)).sum()
    }
    fn value_gradient_in(&self, q: &Vector<N>, frames: Option<&Frames<N>>) -> (f64, Vector<N>) {
        let mut v = 0.0;
        let mut g = Vector::zeros();
        for (w, h) in self.terms {
            let (hv, hg) = h.value_gradient_in(q, frames);
            v += w * hv;
            g += hg * *w;
        }
        (v, g)
    }
}

impl<const N: usize, T: Objective<N> + ?Sized> Objective<N> for &T {
    #[inline]
    fn value(&self, q: &Vector<N>) -> f64 {
        (**self).value(q)
    }
    #[inline]
    fn gradient(&self, q: &Vector<N>) -> Vector<N> {
        (**self).gradient(q)
    }
    #[inline]
    fn value_gradient(&self, q: &Vector<N>) -> (f64, Vector<N>) {
        (**self).value_gradient(q)
    }
    #[inline]
    fn uses_frames(&self) -> bool {
        (**self).uses_frames()
    }
    #[inline]
    fn value_in(&self, q: &Vector<N>, frames: Option<&Frames<N>>) -> f64 {
        (**self).value_in(q, frames)
    }
    #[inline]
    fn value_gradient_in(&self, q: &Vector<N>, frames: Option<&Frames<N>>) -> (f64, Vector<N>) {
        (**self).value_gradient_in(q, frames)
    }
}

#[cfg(test)]
pub(crate) mod fd {
    //! Central finite differences for gradient tests.
    use super::Objective;
    use crate::Vector;

    /// Largest |analytic − numeric| over the components of the gradient at `q`.
    pub fn gradient_error<const N: usize>(h: &dyn Objective<N>, q: &Vector<N>) -> f64 {
        let g = h.gradient(q);
        let eps = 1e-6;
        let mut worst: f64 = 0.0;
        for i in 0..N {
            let mut qp = *q;
            let mut qm = *q;
            qp[i] += eps;
            qm[i] -= eps;
            let num = (h.value(&qp) - h.value(&qm)) / (2.0 * eps);
            worst = worst.max((num - g[i]).abs());
        }
        worst
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weighted_sum_gradient() {
        let h1 = JointRange::<4>::symmetric([1.5; 4], JointCoordinates::PlanarRelative);
        let h3 = PlanarManipulability;
        let terms: [(f64, &dyn Objective<4>); 2] = [(2.0, &h1), (0.5, &h3)];
        let sum = WeightedSum { terms: &terms };
        let q = Vector::<4>::new(0.1, 0.7, -0.4, 1.9);
        assert!(fd::gradient_error(&sum, &q) < 1e-8);
        let (v, g) = sum.value_gradient(&q);
        assert!((v - (2.0 * h1.value(&q) + 0.5 * Objective::<4>::value(&h3, &q))).abs() < 1e-15);
        assert!((g - sum.gradient(&q)).norm() < 1e-15);
    }

    /// The spatial objectives sum like the planar ones: H1 + manipulability + clearance on the Panda.
    #[test]
    fn spatial_weighted_sum_gradient() {
        let chain = crate::chain::panda();
        let h1 = JointRange::of_chain(&chain);
        let w = Manipulability::<7, 6>::new(chain);
        let clear = CapsuleClearance {
            chain,
            link_radii: [0.06; 7],
            obstacles: [Sphere { centre: [0.45, 0.2, 0.5], radius: 0.1 }],
        };
        let terms: [(f64, &dyn Objective<7>); 3] = [(1.0, &h1), (0.5, &w), (2.0, &clear)];
        let sum = WeightedSum { terms: &terms };
        let q = Vector::<7>::from_column_slice(&[0.1, -0.4, 0.3, -1.8, 0.2, 1.5, 0.7]);
        assert!(fd::gradient_error(&sum, &q) < 1e-6);
        // With the step's frames the same value and gradient, bit for bit.
        let frames = chain.frames(&q);
        assert_eq!(sum.value_gradient_in(&q, Some(&frames)), sum.value_gradient(&q));
        assert_eq!(sum.value_in(&q, Some(&frames)), sum.value(&q));
    }
}
