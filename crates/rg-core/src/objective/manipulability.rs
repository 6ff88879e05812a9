//! H3, the manipulability index of the paper's planar arm (eq 27).
//!
//! For a planar arm with unit links, `det(J Jᵀ) = Σ_{i<j} sin²(q_j − q_i)` (Cauchy–Binet on eq 24).
//! The paper maximises instead `H3 = Σ_{i=1..N−1} sin²(q_{i+1} − q_i)`, the consecutive pairs only.
//! With the end effector at the origin (fig 6) the four unit links close a rhombus,
//! `q_3 = q_1 + π`, `q_4 = q_2 + π`, and both reduce to multiples of `sin²(q_2 − q_1)`
//! (3× and 4×), which is the sense in which H3 is "equivalent"; both peak at
//! `(−45°, 45°, 135°, −135°)`, where `H3 = 3`.
//!
//! [`Manipulability`] is Yoshikawa's `w = √det(J Jᵀ)` of a spatial chain's task rows, with its
//! exact gradient `∂w/∂q_k = w · ⟨(J Jᵀ)⁻¹ J, ∂J/∂q_k⟩` (from `d log det A = tr(A⁻¹ dA)`), where
//! `∂J/∂q_k` comes from `J` itself (the geometric Jacobian's derivative, e.g. Haviland & Corke
//! 2023): for column `i`, with `J_v,i`, `z_i` its linear and angular parts,
//! * linear: `z_k × J_v,i` when `k ≤ i` (joint `k` turns the whole column), `z_i × J_v,k` when
//!   `k > i` (only the end point moves);
//! * angular: `z_k × z_i` when `k < i`, else 0.
//!
//! The same formulas hold with prismatic joints when `z_k`, `z_i` are read from the angular
//! rows (0 for a prismatic column): a translation turns no axis, and a prismatic column's
//! linear part is its axis, which a revolute joint `k < i` turns (`z_k × z_i`).
use super::Objective;
use crate::chain::Frames;
use crate::linalg::SmallCholesky;
use crate::math::sin_cos;
use crate::{Matrix, Vector};

/// `H3 = Σ_{i=1..N−1} sin²(q_{i+1} − q_i)` on absolute angles (eq 27).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PlanarManipulability;

impl PlanarManipulability {
    /// `H3(q)`.
    pub fn value<const N: usize>(&self, q: &Vector<N>) -> f64 {
        let mut h = 0.0;
        for i in 1..N {
            let (s, _) = sin_cos(q[i] - q[i - 1]);
            h += s * s;
        }
        h
    }

    /// `∂/∂q_j = sin 2(q_j − q_{j−1}) − sin 2(q_{j+1} − q_j)` (missing terms at the ends).
    pub fn gradient<const N: usize>(&self, q: &Vector<N>) -> Vector<N> {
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

/// H3 reads only `q`, whatever the data.
impl<const N: usize, D> Objective<N, D> for PlanarManipulability {
    #[inline]
    fn value_gradient(&self, q: &Vector<N>, _data: &D) -> (f64, Vector<N>) {
        (PlanarManipulability::value(self, q), PlanarManipulability::gradient(self, q))
    }
    #[inline]
    fn value(&self, q: &Vector<N>, _data: &D) -> f64 {
        PlanarManipulability::value(self, q)
    }
}

/// `w = √det(J_t J_tᵀ)` of a chain, with `J_t` the first `M` rows of the geometric Jacobian:
/// `M = 3` for a position task, `M = 6` for a pose task.
///
/// Zero, with a zero gradient, where `J_t` loses rank (the gradient of `w` does not exist
/// there). It reads the chain's frames at `q` (the step's data: no kinematics of its own) and
/// costs `O(N²)` cross products per evaluation.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Manipulability<const N: usize, const M: usize>;

impl<const N: usize, const M: usize> Manipulability<N, M> {
    const ROWS: () = assert!(M == 3 || M == 6, "Manipulability<N, M>: M is 3 (position) or 6 (pose)");

    /// `w` of the first `M` rows of the Jacobian of the frames it is given.
    pub fn new() -> Self {
        #[allow(clippy::let_unit_value)]
        let () = Self::ROWS;
        Self
    }
}

/// `∂J/∂q_k` of a geometric Jacobian (see the module docs).
pub fn jacobian_derivative<const N: usize>(j: &Matrix<6, N>, k: usize) -> Matrix<6, N> {
    let lin = |i: usize| Vector::<3>::new(j[(0, i)], j[(1, i)], j[(2, i)]);
    let ang = |i: usize| Vector::<3>::new(j[(3, i)], j[(4, i)], j[(5, i)]);
    let zk = ang(k);
    let mut h = Matrix::<6, N>::zeros();
    for i in 0..N {
        let dv = if k <= i { zk.cross(&lin(i)) } else { ang(i).cross(&lin(k)) };
        let dw = if k < i { zk.cross(&ang(i)) } else { Vector::<3>::zeros() };
        for r in 0..3 {
            h[(r, i)] = dv[r];
            h[(r + 3, i)] = dw[r];
        }
    }
    h
}

/// `w` and its gradient from the chain's frames at `q`.
impl<const N: usize, const M: usize> Objective<N, Frames<N>> for Manipulability<N, M> {
    fn value(&self, _q: &Vector<N>, frames: &Frames<N>) -> f64 {
        let j = frames.jacobian().fixed_rows::<M>(0).into_owned();
        SmallCholesky::try_new(&(j * j.transpose())).map_or(0.0, |c| c.sqrt_det())
    }

    fn value_gradient(&self, _q: &Vector<N>, frames: &Frames<N>) -> (f64, Vector<N>) {
        let full = frames.jacobian();
        let j = full.fixed_rows::<M>(0).into_owned();
        let Some(c) = SmallCholesky::try_new(&(j * j.transpose())) else { return (0.0, Vector::zeros()) };
        let w = c.sqrt_det();
        let x = c.solve(&j); // (J Jᵀ)⁻¹ J, so tr(J⁺ H) = ⟨X, H⟩
        let g = Vector::<N>::from_fn(|k, _| {
            let h = jacobian_derivative(&full, k);
            w * x.component_mul(&h.fixed_rows::<M>(0)).sum()
        });
        (w, g)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::objective::fd::{gradient_error, none};

    fn panda_q() -> [Vector<7>; 3] {
        [
            Vector::<7>::from_column_slice(&[0.1, -0.4, 0.3, -1.8, 0.2, 1.5, 0.7]),
            Vector::<7>::from_column_slice(&[-1.2, 0.8, -0.5, -0.9, 1.9, 0.3, -2.0]),
            Vector::<7>::from_column_slice(&[2.5, -1.5, 2.0, -2.8, -2.5, 3.5, 2.8]),
        ]
    }

    /// `∂J/∂q_k` at `q` against central differences of the Jacobian, every `k`.
    fn assert_derivative_matches_finite_differences<const N: usize>(chain: &crate::chain::Chain<N>, q: &Vector<N>) {
        let j = chain.kinematics(q).jacobian;
        for k in 0..N {
            let (mut qp, mut qm) = (*q, *q);
            qp[k] += 1e-6;
            qm[k] -= 1e-6;
            let fd = (chain.kinematics(&qp).jacobian - chain.kinematics(&qm).jacobian) / 2e-6;
            assert!((jacobian_derivative(&j, k) - fd).amax() < 1e-8, "k = {k} at {q:?}");
        }
    }

    /// `∂J/∂q_k` against central differences of the Jacobian, both arms.
    #[test]
    fn jacobian_derivative_matches_finite_differences() {
        for chain in [crate::chain::panda(), crate::chain::iiwa14()] {
            for q in panda_q() {
                assert_derivative_matches_finite_differences(&chain, &q);
            }
        }
    }

    /// With a prismatic joint (the Panda on a rail) the derivative and the gradient hold too.
    #[test]
    fn prismatic_joints_keep_the_derivative_and_the_gradient() {
        let chain = crate::chain::tests::panda_on_rail();
        let frames = |q: &Vector<8>| chain.frames(q);
        for q7 in panda_q() {
            let q = Vector::<8>::from_fn(|i, _| if i == 0 { 0.35 } else { q7[i - 1] });
            assert_derivative_matches_finite_differences(&chain, &q);
            let w = Manipulability::<8, 6>::new().value(&q, &frames(&q));
            assert!(gradient_error(&Manipulability::<8, 6>::new(), &q, frames) < 1e-7 * w.max(1.0));
            assert!(gradient_error(&Manipulability::<8, 3>::new(), &q, frames) < 1e-7);
        }
    }

    #[test]
    fn spatial_manipulability_gradient_matches_finite_differences() {
        let chain = crate::chain::panda();
        let frames = |q: &Vector<7>| chain.frames(q);
        for q in panda_q() {
            let pose = Manipulability::<7, 6>::new();
            let position = Manipulability::<7, 3>::new();
            let (wp, wq) = (pose.value(&q, &frames(&q)), position.value(&q, &frames(&q)));
            assert!(wp > 1e-3 && wq > 1e-3);
            assert!(gradient_error(&pose, &q, frames) < 1e-7 * wp.max(1.0), "pose at {q:?}");
            assert!(gradient_error(&position, &q, frames) < 1e-7 * wq.max(1.0), "position at {q:?}");
            assert_eq!(pose.value(&q, &frames(&q)), pose.value_gradient(&q, &frames(&q)).0);
            let j = chain.kinematics(&q).jacobian;
            assert!((wp - (j * j.transpose()).determinant().sqrt()).abs() < 1e-12);
        }
        // Stretched arm: singular for the pose task, w = 0 and a zero gradient.
        let stretched = Vector::<7>::from_column_slice(&[0.0, 0.0, 0.0, -0.0698, 0.0, 0.0, 0.0]);
        let zero = Vector::<7>::zeros();
        let (w, g) = Manipulability::<7, 6>::new().value_gradient(&zero, &frames(&zero));
        assert!(w < 1e-6 && g.iter().all(|v| v.is_finite()), "{w} {g:?}");
        assert!(Manipulability::<7, 6>::new().value(&stretched, &frames(&stretched)) < 0.05);
    }

    #[test]
    fn gradient_matches_finite_differences() {
        let q = Vector::<4>::new(-0.05, 0.05, 3.09, -3.09);
        assert!(gradient_error(&PlanarManipulability, &q, none) < 1e-8);
        let q = Vector::<5>::new(0.3, -1.2, 2.2, 0.1, 1.0);
        assert!(gradient_error(&PlanarManipulability, &q, none) < 1e-8);
    }

    #[test]
    fn maximum_posture_of_fig6() {
        let q = Vector::<4>::new(-45f64, 45.0, 135.0, -135.0).map(f64::to_radians);
        assert!((PlanarManipulability.value(&q) - 3.0).abs() < 1e-12);
        assert!(PlanarManipulability.gradient(&q).norm() < 1e-12);
    }
}
