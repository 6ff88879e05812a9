//! The paper's planar arm: `N` revolute joints in a plane, task = end-effector position (M = 2).
//!
//! **Coordinates.** Every method here takes *absolute* angles `q_i`, measured from the x-axis,
//! as the paper does (eqs 16, 24). A real servo reports *relative* angles
//! `θ_i = q_i − q_{i−1}` (with `q_0 = 0`); convert with [`to_relative`] and [`to_absolute`].
use crate::kinematics::Kinematics;
use crate::sincos::sin_cos_lanes;
use crate::{Matrix, Vector};

/// A planar serial arm with `N` links of the given lengths.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Planar<const N: usize> {
    /// Link lengths `l_i`.
    pub lengths: [f64; N],
}

impl<const N: usize> Planar<N> {
    /// An arm with the given link lengths.
    pub const fn new(lengths: [f64; N]) -> Self {
        Self { lengths }
    }

    /// An arm whose links all have unit length (the paper's 4R arm of section 5).
    pub const fn unit() -> Self {
        Self { lengths: [1.0; N] }
    }

    /// The reachable workspace ignoring joint limits: the annulus `r_min ≤ |p| ≤ r_max` about
    /// the base, with `r_max = Σ l_i` and `r_min = max(0, 2·max l_i − Σ l_i)` (the longest link
    /// folded back against all the others). Returns `(r_min, r_max)`.
    pub fn reach(&self) -> (f64, f64) {
        reach(&self.lengths)
    }

    /// [`Planar::reach`] as a [`crate::kinematics::Reach`] about the base.
    pub fn workspace(&self) -> crate::kinematics::Reach {
        let (r_min, r_max) = self.reach();
        crate::kinematics::Reach { centre: [0.0; 3], r_min, r_max }
    }

    /// Positions of the base, every joint and the end effector: `points[0]` is the base (origin),
    /// `points[i]` the far end of link `i` (1-based), `points[N]` the end effector.
    /// `N + 1` points are written into `out`, which must hold at least that many.
    pub fn points(&self, q: &Vector<N>, out: &mut [[f64; 2]]) {
        let mut x = 0.0;
        let mut y = 0.0;
        out[0] = [0.0, 0.0];
        let (s, c) = sin_cos_lanes(&q.data.0[0]);
        for i in 0..N {
            x += self.lengths[i] * c[i];
            y += self.lengths[i] * s[i];
            out[i + 1] = [x, y];
        }
    }
}

impl<const N: usize> Kinematics<N, 2> for Planar<N> {
    crate::vector_space_target!(N, 2);

    /// None: the planar objectives read only `q`.
    type Data = ();

    #[inline]
    fn forward(&self, _q: &Vector<N>, _data: &mut ()) {}

    /// `p = Σ l_i (cos q_i, sin q_i)` (eq 16 for N = 3).
    #[inline]
    fn task(&self, q: &Vector<N>) -> Vector<2> {
        let mut p = Vector::<2>::zeros();
        let (s, c) = sin_cos_lanes(&q.data.0[0]);
        for i in 0..N {
            p[0] += self.lengths[i] * c[i];
            p[1] += self.lengths[i] * s[i];
        }
        p
    }

    /// Column `i` of `J` is `l_i (−sin q_i, cos q_i)` (eq 24).
    #[inline]
    fn task_jacobian(&self, q: &Vector<N>) -> (Vector<2>, Matrix<2, N>) {
        let mut p = Vector::<2>::zeros();
        let mut j = Matrix::<2, N>::zeros();
        let (s, c) = sin_cos_lanes(&q.data.0[0]);
        for i in 0..N {
            let (s, c) = (s[i], c[i]);
            let l = self.lengths[i];
            p[0] += l * c;
            p[1] += l * s;
            j[(0, i)] = -l * s;
            j[(1, i)] = l * c;
        }
        (p, j)
    }
}

/// [`Planar::reach`] of an arm with the given link lengths, for callers without a const `N`.
pub fn reach(lengths: &[f64]) -> (f64, f64) {
    let mut sum = 0.0;
    let mut longest: f64 = 0.0;
    for &l in lengths {
        let l = l.abs();
        sum += l;
        longest = longest.max(l);
    }
    ((2.0 * longest - sum).max(0.0), sum)
}

/// Relative angles `θ_i = q_i − q_{i−1}` (with `q_0 = 0`) from absolute angles `q`.
pub fn to_relative<const N: usize>(q: &Vector<N>) -> Vector<N> {
    let mut theta = *q;
    for i in 1..N {
        theta[i] = q[i] - q[i - 1];
    }
    theta
}

/// Absolute angles `q_i = θ_1 + … + θ_i` from relative angles `θ`.
pub fn to_absolute<const N: usize>(theta: &Vector<N>) -> Vector<N> {
    let mut q = *theta;
    for i in 1..N {
        q[i] = q[i - 1] + theta[i];
    }
    q
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reach_is_the_annulus() {
        assert_eq!(Planar::<4>::unit().reach(), (0.0, 4.0));
        assert_eq!(Planar::new([3.0, 1.0, 0.5]).reach(), (1.5, 4.5));
        // The extremes are attained: stretched, and the long link folded back.
        let arm = Planar::new([3.0, 1.0, 0.5]);
        let stretched = arm.task(&Vector::<3>::zeros()).norm();
        let folded = arm.task(&Vector::<3>::new(0.0, core::f64::consts::PI, core::f64::consts::PI)).norm();
        assert!((stretched - 4.5).abs() < 1e-12 && (folded - 1.5).abs() < 1e-12);
    }

    #[test]
    fn relative_absolute_round_trip() {
        let q = Vector::<4>::new(0.3, -0.2, 1.0, 2.5);
        let back = to_absolute(&to_relative(&q));
        assert!((back - q).norm() < 1e-15);
    }

    #[test]
    fn paper_start_points() {
        // fig2 start: (15°, −15°, 0°, 90°) absolute gives (2.93, 1.00).
        let arm = Planar::<4>::unit();
        let q = Vector::<4>::new(15f64, -15.0, 0.0, 90.0).map(f64::to_radians);
        let p = arm.task(&q);
        assert!((p[0] - 2.93).abs() < 0.005 && (p[1] - 1.0).abs() < 1e-12);
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        let arm = Planar::new([1.0, 0.7, 1.3]);
        let q = Vector::<3>::new(0.4, -1.1, 2.0);
        let (_, j) = arm.task_jacobian(&q);
        let h = 1e-6;
        for i in 0..3 {
            let mut qp = q;
            let mut qm = q;
            qp[i] += h;
            qm[i] -= h;
            let col = (arm.task(&qp) - arm.task(&qm)) / (2.0 * h);
            assert!((col - j.column(i)).norm() < 1e-8);
        }
    }
}
