//! Joint limits on the reference: the one limiter every robot uses, and the uniform step scaling
//! the resolvers' own step bound shares with it.
//!
//! [`JointLimiter::limit`] takes the previous reference and a candidate for the next one:
//!
//! 1. **Position.** The candidate is clamped into `[lower_i, upper_i]`, in the limiter's
//!    [`JointCoordinates`] (a chain's own joints, or the planar arm's relative angles
//!    `θ_i = q_i − q_{i−1}`), each clamped joint reported by a bit. The interval is widened to
//!    include the previous reference, so a posture that already lies outside may stay where it
//!    is or move back in, never further out.
//! 2. **Velocity.** The change from the previous reference is then scaled *as a whole* by
//!    `s = min(1, min_i max_step_i / |Δq_i|)`, so no joint moves more than its velocity limit
//!    allows in one period. The direction is kept (the motion is slowed, not bent) and `s` is
//!    reported.
//!
//! Clamping first keeps both guarantees at once: the limit box is convex in the limited
//! coordinates (for the planar arm's relative angles too, a linear map of `q`) and contains the
//! previous reference, so scaling the change toward that reference stays inside it.
//!
//! [`JointLimiter::guard`] is the independent last check of a reference: finite, no joint faster
//! than its bound, no joint further outside its limits than before.
use crate::chain::JointLimits;
pub use crate::objective::JointCoordinates;
use crate::Vector;

/// Per-joint position limits and step bounds of one control period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLimiter<const N: usize> {
    /// Lower position limits, in [`JointLimiter::coordinates`].
    pub lower: [f64; N],
    /// Upper position limits, in [`JointLimiter::coordinates`].
    pub upper: [f64; N],
    /// Largest `|Δq_i|` per period: `velocity_i · T`, in the published joint coordinates.
    pub max_step: [f64; N],
    /// What the position limits bound.
    pub coordinates: JointCoordinates,
}

/// What [`JointLimiter::limit`] did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limited<const N: usize> {
    /// The limited next posture.
    pub q_next: Vector<N>,
    /// The velocity scale `s ≤ 1` (0 when the candidate was not finite: the posture is held).
    pub scale: f64,
    /// Bit `i` set: joint `i` was clamped at a position limit.
    pub clamped: u32,
}

/// Relative slack of the guard's step check (rounding of the scaling).
const STEP_SLACK: f64 = 1e-9;

/// Scale `dq` as a whole so that no `|dq_i|` exceeds `max_step[i]`; returns the scale (1 when
/// untouched; 0 when `dq` was not finite and has been zeroed).
pub fn scale_into<const N: usize>(dq: &mut Vector<N>, max_step: &[f64; N]) -> f64 {
    if !dq.iter().all(|v| v.is_finite()) {
        *dq = Vector::zeros();
        return 0.0;
    }
    let mut scale: f64 = 1.0;
    for i in 0..N {
        let d = dq[i].abs();
        if d > max_step[i] {
            scale = scale.min(max_step[i] / d);
        }
    }
    if scale < 1.0 {
        *dq *= scale;
    }
    scale
}

impl<const N: usize> JointLimiter<N> {
    const FITS: () = assert!(N <= 32, "JointLimiter reports clamped joints in a u32");

    /// From a chain's limits and the control period `period_s` ([`JointCoordinates::Direct`]).
    pub fn new(limits: &[JointLimits; N], period_s: f64) -> Self {
        #[allow(clippy::let_unit_value)]
        let () = Self::FITS;
        Self {
            lower: core::array::from_fn(|i| limits[i].lower),
            upper: core::array::from_fn(|i| limits[i].upper),
            max_step: core::array::from_fn(|i| limits[i].velocity * period_s),
            coordinates: JointCoordinates::Direct,
        }
    }

    /// Limit the move from the reference `prev` to `candidate` (see the module docs).
    pub fn limit(&self, prev: &Vector<N>, candidate: &Vector<N>) -> Limited<N> {
        if !candidate.iter().all(|v| v.is_finite()) {
            return Limited { q_next: *prev, scale: 0.0, clamped: 0 };
        }
        let theta_prev = self.coordinates.limited(prev);
        let mut theta = self.coordinates.limited(candidate);
        let mut clamped = 0;
        for i in 0..N {
            let (lo, hi) = (self.lower[i].min(theta_prev[i]), self.upper[i].max(theta_prev[i]));
            if theta[i] < lo {
                theta[i] = lo;
                clamped |= 1 << i;
            } else if theta[i] > hi {
                theta[i] = hi;
                clamped |= 1 << i;
            }
        }
        let q = if clamped != 0 { self.coordinates.joints(&theta) } else { *candidate };
        let mut dq = q - prev;
        let scale = scale_into(&mut dq, &self.max_step);
        let q_next = if scale < 1.0 { prev + dq } else { q };
        Limited { q_next, scale, clamped }
    }

    /// Whether `q` may follow the reference `prev`: finite, no `|Δq_i|` above `max_step_i`, and
    /// no joint further outside its limits than it was at `prev`.
    pub fn guard(&self, prev: &Vector<N>, q: &Vector<N>) -> bool {
        if !q.iter().all(|v| v.is_finite()) {
            return false;
        }
        if (0..N).any(|i| (q[i] - prev[i]).abs() > self.max_step[i] * (1.0 + STEP_SLACK)) {
            return false;
        }
        let (theta, theta_prev) = (self.coordinates.limited(q), self.coordinates.limited(prev));
        let excess = |t: f64, i: usize| (self.lower[i] - t).max(t - self.upper[i]).max(0.0);
        (0..N).all(|i| excess(theta[i], i) <= excess(theta_prev[i], i) + 1e-12)
    }

    /// The smallest distance of `q` to a limit, over the joints (negative: outside).
    pub fn margin(&self, q: &Vector<N>) -> f64 {
        let theta = self.coordinates.limited(q);
        (0..N).map(|i| (theta[i] - self.lower[i]).min(self.upper[i] - theta[i])).fold(f64::INFINITY, f64::min)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn limiter() -> JointLimiter<3> {
        let l = |lower, upper, velocity| JointLimits { lower, upper, velocity };
        JointLimiter::new(&[l(-1.0, 1.0, 2.0), l(-1.0, 1.0, 1.0), l(-0.5, 0.5, 4.0)], 0.01)
    }

    #[test]
    fn scales_uniformly_to_the_slowest_joint() {
        let q = Vector::<3>::zeros();
        // Joint 1 asks for 0.03 with 0.01 allowed: everything is scaled by 1/3.
        let l = limiter().limit(&q, &Vector::<3>::new(0.01, 0.03, -0.02));
        assert!((l.scale - 1.0 / 3.0).abs() < 1e-15);
        assert!((l.q_next - Vector::<3>::new(0.01, 0.03, -0.02) / 3.0).norm() < 1e-15);
        assert_eq!(l.clamped, 0);
        assert!(limiter().guard(&q, &l.q_next));
        assert!(!limiter().guard(&q, &Vector::<3>::new(0.01, 0.03, -0.02)));
        let l = limiter().limit(&q, &Vector::<3>::new(f64::NAN, 0.0, 0.0));
        assert_eq!((l.scale, l.q_next), (0.0, q));
        assert!(!limiter().guard(&q, &Vector::<3>::new(f64::NAN, 0.0, 0.0)), "the guard refuses NaN");
        assert!(!limiter().guard(&q, &Vector::<3>::new(0.0, 0.0, f64::INFINITY)));
        let mut bad = Vector::<3>::new(f64::INFINITY, 0.0, 0.0);
        assert_eq!(scale_into(&mut bad, &[1.0; 3]), 0.0);
        assert_eq!(bad, Vector::<3>::zeros());
    }

    #[test]
    fn clamps_and_never_moves_further_out() {
        let l = limiter().limit(&Vector::<3>::new(0.995, 0.0, 0.49), &Vector::<3>::new(1.005, 0.0, 0.51));
        assert_eq!(l.q_next, Vector::<3>::new(1.0, 0.0, 0.5));
        assert_eq!(l.clamped, 0b101);
        // Already outside: holding is allowed, going further out is not, going back in is.
        let out = Vector::<3>::new(1.2, 0.0, 0.0);
        let lim = limiter();
        assert_eq!(lim.limit(&out, &Vector::<3>::new(1.21, 0.0, 0.0)).q_next[0], 1.2);
        assert!((lim.limit(&out, &Vector::<3>::new(1.19, 0.0, 0.0)).q_next[0] - 1.19).abs() < 1e-15);
        assert!(!lim.guard(&out, &Vector::<3>::new(1.205, 0.0, 0.0)));
        assert!(lim.guard(&out, &Vector::<3>::new(1.195, 0.0, 0.0)));
        assert!((lim.margin(&out) + 0.2).abs() < 1e-15);
    }

    /// The planar arm's limits bound the relative angles; clamping there, then scaling, keeps
    /// both the step bound and the limits.
    #[test]
    fn planar_relative_limits_are_clamped_in_theta() {
        let r = 90f64.to_radians();
        let lim = JointLimiter {
            lower: [-r; 4],
            upper: [r; 4],
            max_step: [0.01; 4],
            coordinates: JointCoordinates::PlanarRelative,
        };
        let prev = Vector::<4>::new(0.0, 0.0, 0.0, r - 0.002);
        let l = lim.limit(&prev, &(prev + Vector::<4>::new(0.0, 0.0, 0.0, 0.008)));
        assert_eq!(l.clamped, 0b1000);
        assert!((l.q_next[3] - r).abs() < 1e-15);
        assert!(lim.guard(&prev, &l.q_next));
        // θ2 = q2 − q1: moving joint 1 alone past nothing, joint 2's relative angle past its limit.
        let prev = Vector::<4>::new(0.5, 0.5 + r - 0.001, 0.5 + r - 0.001, 0.5 + r - 0.001);
        let l = lim.limit(&prev, &(prev + Vector::<4>::new(-0.005, 0.0, 0.0, 0.0)));
        assert_ne!(l.clamped & 0b10, 0);
        assert!(lim.guard(&prev, &l.q_next));
        assert!(lim.margin(&l.q_next) >= -1e-12);
    }
}
