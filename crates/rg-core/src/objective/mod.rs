//! Objectives `H(q)` to be *maximised* by the spare degrees of freedom (eq 3).
//!
//! Every objective gives its value and its analytic gradient `∇_q H` (no finite differences in
//! the cycle); tests check each gradient against central differences.
//!
//! **Model and data.** An objective is an immutable model (its parameters: limits, radii,
//! obstacles); what it reads of the posture comes as `(q, &data)`, the per-step data one
//! forward kinematics filled at `q` ([`Kinematics::forward`], Pinocchio's split). `D` is that
//! data's type: a chain's [`Frames`] for the objectives of a chain (manipulability,
//! clearance), which then run no kinematics of their own; any `D` for those that read only `q`
//! (joint range, the planar arm's), `()` by default.
//!
//! [`Kinematics::forward`]: crate::kinematics::Kinematics::forward
//! [`Frames`]: crate::chain::Frames
use crate::Vector;

mod clearance;
mod joint_range;
mod manipulability;
mod obstacle;

pub use clearance::{CapsuleClearance, Sphere};
pub use joint_range::{JointCoordinates, JointRange};
pub use manipulability::{jacobian_derivative, Manipulability, PlanarManipulability};
pub use obstacle::PlanarLinkLineDistance;

/// A scalar criterion of the joint configuration, to be maximised, reading the per-step data
/// `D` at `q` (see the module docs).
pub trait Objective<const N: usize, D = ()> {
    /// `H(q)` and `∇_q H(q)` (a column, the paper's `(∂H/∂q)ᵀ`), from `data` filled at `q`.
    fn value_gradient(&self, q: &Vector<N>, data: &D) -> (f64, Vector<N>);

    /// `H(q)` alone; override when it costs less than the gradient.
    #[inline]
    fn value(&self, q: &Vector<N>, data: &D) -> f64 {
        self.value_gradient(q, data).0
    }
}

/// `H = 0`: no optimisation (what the plain pseudo-inverse does).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Zero;

impl<const N: usize, D> Objective<N, D> for Zero {
    #[inline]
    fn value_gradient(&self, _q: &Vector<N>, _data: &D) -> (f64, Vector<N>) {
        (0.0, Vector::zeros())
    }
    #[inline]
    fn value(&self, _q: &Vector<N>, _data: &D) -> f64 {
        0.0
    }
}

/// `H = Σ w_k H_k`, over borrowed terms (no allocation: the caller owns the slice), all reading
/// the same data.
#[derive(Clone, Copy)]
pub struct WeightedSum<'a, const N: usize, D = ()> {
    /// `(w_k, H_k)` pairs.
    pub terms: &'a [(f64, &'a dyn Objective<N, D>)],
}

impl<const N: usize, D> Objective<N, D> for WeightedSum<'_, N, D> {
    fn value_gradient(&self, q: &Vector<N>, data: &D) -> (f64, Vector<N>) {
        let mut v = 0.0;
        let mut g = Vector::zeros();
        for (w, h) in self.terms {
            let (hv, hg) = h.value_gradient(q, data);
            v += w * hv;
            g += hg * *w;
        }
        (v, g)
    }
    fn value(&self, q: &Vector<N>, data: &D) -> f64 {
        self.terms.iter().map(|(w, h)| w * h.value(q, data)).sum()
    }
}

impl<const N: usize, D, T: Objective<N, D> + ?Sized> Objective<N, D> for &T {
    #[inline]
    fn value_gradient(&self, q: &Vector<N>, data: &D) -> (f64, Vector<N>) {
        (**self).value_gradient(q, data)
    }
    #[inline]
    fn value(&self, q: &Vector<N>, data: &D) -> f64 {
        (**self).value(q, data)
    }
}

#[cfg(test)]
pub(crate) mod fd {
    //! Central finite differences for gradient tests.
    use super::Objective;
    use crate::Vector;

    /// Largest |analytic − numeric| over the components of the gradient at `q`, with the data
    /// at each posture from `data`.
    pub fn gradient_error<const N: usize, D>(
        h: &dyn Objective<N, D>,
        q: &Vector<N>,
        data: impl Fn(&Vector<N>) -> D,
    ) -> f64 {
        let g = h.value_gradient(q, &data(q)).1;
        let eps = 1e-6;
        let mut worst: f64 = 0.0;
        for i in 0..N {
            let mut qp = *q;
            let mut qm = *q;
            qp[i] += eps;
            qm[i] -= eps;
            let num = (h.value(&qp, &data(&qp)) - h.value(&qm, &data(&qm))) / (2.0 * eps);
            worst = worst.max((num - g[i]).abs());
        }
        worst
    }

    /// No data: for the objectives that read only `q`.
    pub fn none<const N: usize>(_q: &Vector<N>) {}
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::chain::Frames;

    #[test]
    fn weighted_sum_gradient() {
        let h1 = JointRange::<4>::symmetric([1.5; 4], JointCoordinates::PlanarRelative);
        let h3 = PlanarManipulability;
        let terms: [(f64, &dyn Objective<4>); 2] = [(2.0, &h1), (0.5, &h3)];
        let sum = WeightedSum { terms: &terms };
        let q = Vector::<4>::new(0.1, 0.7, -0.4, 1.9);
        assert!(fd::gradient_error(&sum, &q, fd::none) < 1e-8);
        let (v, g) = sum.value_gradient(&q, &());
        assert!((v - (2.0 * h1.value(&q) + 0.5 * h3.value(&q))).abs() < 1e-15);
        assert!((g - (h1.gradient(&q) * 2.0 + h3.gradient(&q) * 0.5)).norm() < 1e-15);
        assert_eq!(v, sum.value(&q, &()));
    }

    /// The spatial objectives sum like the planar ones: H1 + manipulability + clearance on the
    /// Panda, all reading the chain's frames.
    #[test]
    fn spatial_weighted_sum_gradient() {
        let chain = crate::chain::panda();
        let h1 = JointRange::of_chain(&chain);
        let w = Manipulability::<7, 6>::new();
        let clear =
            CapsuleClearance { link_radii: [0.06; 7], obstacles: [Sphere { centre: [0.45, 0.2, 0.5], radius: 0.1 }] };
        let terms: [(f64, &dyn Objective<7, Frames<7>>); 3] = [(1.0, &h1), (0.5, &w), (2.0, &clear)];
        let sum = WeightedSum { terms: &terms };
        let q = Vector::<7>::from_column_slice(&[0.1, -0.4, 0.3, -1.8, 0.2, 1.5, 0.7]);
        assert!(fd::gradient_error(&sum, &q, |q| chain.frames(q)) < 1e-6);
    }
}
