//! Tasks on a spatial [`Chain`]: which rows of the geometric Jacobian count, and how task
//! coordinates are differenced.
//!
//! * [`PositionTask`] (M = 3): the end-frame origin; plain vector differences.
//! * [`PoseTask`] (M = 6): `[position; φ]` with `φ = log(R)` the rotation vector. Orientations
//!   are not a vector space, so [`Kinematics::task_delta`] is overridden: the angular part of
//!   `from → to` is `log(R_to · R_fromᵀ)`, the base-frame rotation vector that takes `R_from` to
//!   `R_to` — exactly what the geometric Jacobian's angular rows produce per unit time. The log
//!   map stays well defined near ±π (axis from the symmetric part there).
use crate::chain::{Chain, Frames, Transform};
use crate::kinematics::Kinematics;
use crate::math::{atan2, sqrt};
use crate::sincos::sin_cos_lanes;
use crate::{Matrix, Vector};

/// End-frame position of a chain.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PositionTask<const N: usize> {
    /// The chain.
    pub chain: Chain<N>,
}

/// End-frame pose of a chain: `[x, y, z, φx, φy, φz]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseTask<const N: usize> {
    /// The chain.
    pub chain: Chain<N>,
}

impl<const N: usize> Kinematics<N, 3> for PositionTask<N> {
    crate::vector_space_target!(N, 3);

    fn task(&self, q: &Vector<N>) -> Vector<3> {
        self.chain.pose(q).p
    }

    fn task_jacobian(&self, q: &Vector<N>) -> (Vector<3>, Matrix<3, N>) {
        let frames = self.chain.frames(q);
        (frames.pose.p, linear_rows(&frames))
    }

    /// The chain's frames.
    type Data = Frames<N>;

    #[inline]
    fn forward(&self, q: &Vector<N>, data: &mut Frames<N>) {
        self.chain.frames_into(q, data);
    }

    #[inline]
    fn jacobian_of(&self, _q: &Vector<N>, frames: &Frames<N>) -> Matrix<3, N> {
        linear_rows(frames)
    }

    #[inline]
    fn error_of(&self, _q: &Vector<N>, frames: &Frames<N>, target: &Vector<3>) -> Vector<3> {
        frames.pose.p - target
    }
}

impl<const N: usize> Kinematics<N, 6> for PoseTask<N> {
    /// The target frame: its position and rotation matrix `exp(φ^)`.
    type Target = Transform;

    fn task(&self, q: &Vector<N>) -> Vector<6> {
        let t = self.chain.pose(q);
        stack(&t.p, &log_so3(&t.r))
    }

    fn task_jacobian(&self, q: &Vector<N>) -> (Vector<6>, Matrix<6, N>) {
        let k = self.chain.kinematics(q);
        (stack(&k.pose.p, &log_so3(&k.pose.r)), k.jacobian)
    }

    /// The Jacobian without the coordinates' log map.
    #[inline]
    fn jacobian(&self, q: &Vector<N>) -> Matrix<6, N> {
        self.chain.kinematics(q).jacobian
    }

    /// The chain's frames.
    type Data = Frames<N>;

    #[inline]
    fn forward(&self, q: &Vector<N>, data: &mut Frames<N>) {
        self.chain.frames_into(q, data);
    }

    #[inline]
    fn jacobian_of(&self, _q: &Vector<N>, frames: &Frames<N>) -> Matrix<6, N> {
        frames.jacobian()
    }

    fn task_delta(&self, from: &Vector<6>, to: &Vector<6>) -> Vector<6> {
        self.target_delta(&self.target(from), &self.target(to))
    }

    /// `[p + dp; log(exp(dφ^) R_from)]`: the rotation part turns about the base-frame vector
    /// `dφ`, the inverse of [`Kinematics::task_delta`].
    fn task_step(&self, from: &Vector<6>, delta: &Vector<6>) -> Vector<6> {
        self.target_step(&self.target(from), delta)
    }

    /// [`Kinematics::task_step`] from the prepared frame: `[p + dp; log(exp(dφ^) R_from)]`.
    #[inline]
    fn target_step(&self, from: &Transform, delta: &Vector<6>) -> Vector<6> {
        let r = exp_so3(&rotation_vector(delta)) * from.r;
        stack(&(from.p + delta.fixed_rows::<3>(0)), &log_so3(&r))
    }

    #[inline]
    fn target(&self, p: &Vector<6>) -> Transform {
        target_frame(p, exp_so3(&rotation_vector(p)))
    }

    /// Both rotation matrices from one pass of the sines-and-cosines kernel.
    #[inline]
    fn targets(&self, a: &Vector<6>, b: &Vector<6>) -> (Transform, Transform) {
        let (ra, rb) = exp_so3_pair(&rotation_vector(a), &rotation_vector(b));
        (target_frame(a, ra), target_frame(b, rb))
    }

    /// `[p_to − p_from; log(R_to R_fromᵀ)]`.
    #[inline]
    fn target_delta(&self, from: &Transform, to: &Transform) -> Vector<6> {
        frame_delta(from, to)
    }

    /// `[p(q) − p_t; log(R(q) R_tᵀ)]`: one forward kinematics, one log map.
    #[inline]
    fn error(&self, q: &Vector<N>, target: &Transform) -> Vector<6> {
        frame_delta(target, &self.chain.pose(q))
    }

    #[inline]
    fn error_of(&self, _q: &Vector<N>, frames: &Frames<N>, target: &Transform) -> Vector<6> {
        frame_delta(target, &frames.pose)
    }
}

/// The position task's Jacobian: the linear rows of the frames' geometric Jacobian.
#[inline]
fn linear_rows<const N: usize>(frames: &Frames<N>) -> Matrix<3, N> {
    frames.jacobian().fixed_rows::<3>(0).into_owned()
}

#[inline]
fn frame_delta(from: &Transform, to: &Transform) -> Vector<6> {
    stack(&(to.p - from.p), &log_so3(&(to.r * from.r.transpose())))
}

/// The rotation part `φ` of a pose `[x, y, z, φx, φy, φz]`.
#[inline]
fn rotation_vector(p: &Vector<6>) -> Vector<3> {
    p.fixed_rows::<3>(3).into_owned()
}

/// The target frame of pose `p` given its rotation matrix `r = exp(φ^)`.
#[inline]
fn target_frame(p: &Vector<6>, r: Matrix<3, 3>) -> Transform {
    Transform { r, p: p.fixed_rows::<3>(0).into_owned() }
}

fn stack(a: &Vector<3>, b: &Vector<3>) -> Vector<6> {
    Vector::<6>::new(a[0], a[1], a[2], b[0], b[1], b[2])
}

fn hat(w: &Vector<3>) -> Matrix<3, 3> {
    Matrix::<3, 3>::new(0.0, -w[2], w[1], w[2], 0.0, -w[0], -w[1], w[0], 0.0)
}

/// `exp(φ^)`: the rotation by `|φ|` about `φ/|φ|` (Rodrigues, written out elementwise:
/// `R = c I + s [a]× + (1 − c) a aᵀ`). Its sine and cosine come from the lane kernel
/// ([`crate::sincos`]), one lane: half the instructions of the scalar function's branches.
pub fn exp_so3(phi: &Vector<3>) -> Matrix<3, 3> {
    let theta = phi.norm();
    let ([s], [c]) = sin_cos_lanes(&[theta]);
    rodrigues(phi, theta, s, c)
}

/// `(exp(φ^), exp(ψ^))`, the two angles' sines and cosines from one pass of the lane kernel
/// (the same bits as two [`exp_so3`]: the kernel's lanes do not mix).
pub fn exp_so3_pair(phi: &Vector<3>, psi: &Vector<3>) -> (Matrix<3, 3>, Matrix<3, 3>) {
    let (t_phi, t_psi) = (phi.norm(), psi.norm());
    let (s, c) = sin_cos_lanes(&[t_phi, t_psi]);
    (rodrigues(phi, t_phi, s[0], c[0]), rodrigues(psi, t_psi, s[1], c[1]))
}

/// [`exp_so3`] given `θ = |φ|` and its sine and cosine.
#[inline(always)]
fn rodrigues(phi: &Vector<3>, theta: f64, s: f64, c: f64) -> Matrix<3, 3> {
    if theta < 1e-8 {
        let k = hat(phi);
        return Matrix::<3, 3>::identity() + k + k * k * 0.5;
    }
    let a = phi / theta;
    let v = 1.0 - c;
    let (x, y, z) = (a[0], a[1], a[2]);
    let (xs, ys, zs) = (x * s, y * s, z * s);
    let (xyv, xzv, yzv) = (x * y * v, x * z * v, y * z * v);
    Matrix::<3, 3>::new(
        c + x * x * v,
        xyv - zs,
        xzv + ys,
        xyv + zs,
        c + y * y * v,
        yzv - xs,
        xzv - ys,
        yzv + xs,
        c + z * z * v,
    )
}

/// `log(R)`: the rotation vector `φ` with `|φ| ∈ [0, π]` and `exp(φ^) = R`.
pub fn log_so3(r: &Matrix<3, 3>) -> Vector<3> {
    // w = sin θ · axis, cos θ from the trace.
    let w = Vector::<3>::new(r[(2, 1)] - r[(1, 2)], r[(0, 2)] - r[(2, 0)], r[(1, 0)] - r[(0, 1)]) * 0.5;
    let c = ((r.trace() - 1.0) * 0.5).clamp(-1.0, 1.0);
    let s2 = w.norm_squared();
    if c > 0.0 && s2 < 1e-4 {
        // θ < 0.01 (errors and per-cycle steps): θ / sin θ = asin(s)/s as a series in s², no
        // atan2 or sqrt; the next term, 35 s⁸/1152, is below 1e-17.
        return w * (1.0 + s2 * (1.0 / 6.0 + s2 * (3.0 / 40.0 + s2 * (5.0 / 112.0))));
    }
    let s = sqrt(s2);
    let theta = atan2(s, c);
    if theta < 1e-8 {
        return w;
    }
    if c > -0.9 {
        return w * (theta / s);
    }
    // Near π, w is tiny and ill-conditioned: the axis from B = (R + Rᵀ)/2 − c·I = (1 − c)·a·aᵀ.
    let b = (r + r.transpose()) * 0.5 - Matrix::<3, 3>::identity() * c;
    let mut k = 0;
    for i in 1..3 {
        if b[(i, i)] > b[(k, k)] {
            k = i;
        }
    }
    let a_k = sqrt((b[(k, k)] / (1.0 - c)).max(0.0));
    let mut axis = b.column(k).into_owned() / ((1.0 - c) * a_k);
    if axis.dot(&w) < 0.0 {
        axis = -axis;
    }
    axis / axis.norm() * theta
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::chain::panda;

    #[test]
    fn log_inverts_exp_everywhere_including_near_pi() {
        let axes =
            [Vector::<3>::new(1.0, 0.0, 0.0), Vector::<3>::new(0.3, -0.5, 0.8), Vector::<3>::new(-0.1, 0.9, 0.2)];
        for a in axes {
            let a = a / a.norm();
            for theta in [
                0.0,
                1e-10,
                1e-5,
                0.003,
                0.00999,
                0.01001,
                0.3,
                1.5,
                2.5,
                3.0,
                core::f64::consts::PI - 1e-7,
                core::f64::consts::PI - 1e-12,
            ] {
                let r = exp_so3(&(a * theta));
                let back = exp_so3(&log_so3(&r));
                assert!((back - r).norm() < 1e-9, "θ = {theta}: {}", (back - r).norm());
                assert!((log_so3(&r).norm() - theta).abs() < 1e-6, "θ = {theta}");
            }
        }
    }

    /// The pair is two single maps, bit for bit, small angles included.
    #[test]
    fn the_pair_is_two_maps() {
        let phis = [
            Vector::<3>::new(0.3, -0.5, 0.8),
            Vector::<3>::new(1e-9, 0.0, -2e-9),
            Vector::<3>::new(-2.9, 0.4, 0.1),
            Vector::<3>::zeros(),
        ];
        for a in phis {
            for b in phis {
                let (ra, rb) = exp_so3_pair(&a, &b);
                assert_eq!((ra, rb), (exp_so3(&a), exp_so3(&b)));
            }
        }
    }

    /// The small-angle series agrees with the closed form to rounding on both sides of its switch.
    #[test]
    fn the_small_angle_log_is_exact_to_rounding() {
        let a = Vector::<3>::new(0.3, -0.5, 0.8).normalize();
        for theta in [1e-6, 1e-3, 5e-3, 0.0099, 0.00999999, 0.0100001, 0.011] {
            let phi = a * theta;
            let err = (log_so3(&exp_so3(&phi)) - phi).norm();
            assert!(err < 4e-16 * theta.max(1e-3), "θ = {theta}: {err:e}");
        }
    }

    /// `task_step` inverts `task_delta`, also across the ±π seam of the rotation vector.
    #[test]
    fn task_step_inverts_task_delta() {
        let pose = PoseTask { chain: panda() };
        let a = Vector::<6>::new(0.3, -0.2, 0.5, 0.1, 3.0, -0.4);
        for b in [Vector::<6>::new(0.1, 0.0, 0.6, -0.2, -3.0, 0.5), Vector::<6>::new(0.3, -0.2, 0.5, 0.0, 0.0, 0.0)] {
            let back = pose.task_step(&a, &pose.task_delta(&a, &b));
            assert!((back.fixed_rows::<3>(0) - b.fixed_rows::<3>(0)).norm() < 1e-12);
            let (rb, rback) =
                (exp_so3(&b.fixed_rows::<3>(3).into_owned()), exp_so3(&back.fixed_rows::<3>(3).into_owned()));
            assert!((rb - rback).norm() < 1e-12, "{back}");
        }
    }

    /// `task_delta(f(q), f(q + h·e_j)) / h` is column j of the task Jacobian, for both tasks.
    #[test]
    fn task_deltas_agree_with_the_jacobians() {
        let q = Vector::<7>::from_column_slice(&[0.4, -0.3, 0.2, -2.0, 0.5, 1.8, -0.6]);
        let pose = PoseTask { chain: panda() };
        let position = PositionTask { chain: panda() };
        let (f, j) = pose.task_jacobian(&q);
        let (fp, jp) = position.task_jacobian(&q);
        let h = 1e-6;
        for c in 0..7 {
            let mut qh = q;
            qh[c] += h;
            let d = pose.task_delta(&f, &pose.task(&qh)) / h;
            assert!((d - j.column(c)).norm() < 1e-5, "pose column {c}");
            let dp = position.task_delta(&fp, &position.task(&qh)) / h;
            assert!((dp - jp.column(c)).norm() < 1e-5, "position column {c}");
        }
    }
}
