//! H3, the manipulability index of the paper's planar arm (eq 27).
//!
//! For a planar arm with unit links, `det(J Jᵀ) = Σ_{i<j} sin²(q_j − q_i)` (Cauchy–Binet on eq 24).
//! The paper maximises instead `H3 = Σ_{i=1..N−1} sin²(q_{i+1} − q_i)`, the consecutive pairs only.
//! With the end effector at the origin (fig 6) the four unit links close a rhombus,
//! `q_3 = q_1 + π`, `q_4 = q_2 + π`, and both reduce to multiples of `sin²(q_2 − q_1)`
//! (3× and 4×), which is the sense in which H3 is "equivalent"; both peak at
//! `(−45°, 45°, 135°, −135°)`, where `H3 = 3`.
use super::Objective;
use crate::math::sin_cos;
use crate::Vector;

/// `H3 = Σ_{i=1..N−1} sin²(q_{i+1} − q_i)` on absolute angles (eq 27).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PlanarManipulability;

impl<const N: usize> Objective<N> for PlanarManipulability {
    fn value(&self, q: &Vector<N>) -> f64 {
        let mut h = 0.0;
        for i in 1..N {
            let (s, _) = sin_cos(q[i] - q[i - 1]);
            h += s * s;
        }
        h
    }

    /// `∂/∂q_j = sin 2(q_j − q_{j−1}) − sin 2(q_{j+1} − q_j)` (missing terms at the ends).
    fn gradient(&self, q: &Vector<N>) -> Vector<N> {
        let mut g = Vector::zeros();
        for i in 1..N {
            let (s, c) = sin_cos(q[i] - q[i - 1]);
            let d = 2.0 * s * c;
            g[i] += d;
            g[i - 1] -= d;
        }
        g
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::objective::fd::gradient_error;

    #[test]
    fn gradient_matches_finite_differences() {
        let q = Vector::<4>::new(-0.05, 0.05, 3.09, -3.09);
        assert!(gradient_error(&PlanarManipulability, &q) < 1e-8);
        let q = Vector::<5>::new(0.3, -1.2, 2.2, 0.1, 1.0);
        assert!(gradient_error(&PlanarManipulability, &q) < 1e-8);
    }

    #[test]
    fn maximum_posture_of_fig6() {
        let q = Vector::<4>::new(-45f64, 45.0, 135.0, -135.0).map(f64::to_radians);
        assert!((Objective::<4>::value(&PlanarManipulability, &q) - 3.0).abs() < 1e-12);
        assert!(PlanarManipulability.gradient(&q).norm() < 1e-12);
    }
}
