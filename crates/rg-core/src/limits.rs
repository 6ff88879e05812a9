//! Joint limits on the reference: the one limiter every robot uses, and the uniform step scaling
//! the resolvers' own step bound shares with it.
//!
//! [`JointLimiter::limit`] takes the previous reference `q`, the step that reached it
//! (`Δq_prev`, the reference's velocity times `T`) and a candidate for the next reference:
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
//! 3. **Acceleration.** The change of the step, `Δq − Δq_prev`, is scaled as a whole the same
//!    way so that no `|Δq_i − Δq_prev_i|` exceeds `max_step_change_i = a_i T²`. The result is a
//!    convex combination of two steps within the velocity bound, so it stays within it.
//! 4. **Room to stop.** The reference must always be able to stop inside the position limits
//!    within the acceleration bound. [`JointLimiter::brake`] is the stop: each period the step
//!    shrinks, direction kept, by as much as the tightest joint's acceleration allows, so the
//!    reference comes to rest on a straight line at the *stopping point* `q + Δq + D(Δq)`
//!    ([`JointLimiter::stopping_distance`], exact for that sequence). When the stopping point
//!    of step 3's result lies outside the limits, the step is moved toward the braking step by
//!    bisection until it fits; the braking step itself keeps the previous stopping point, which
//!    fitted, so there is always one.
//!
//! The guarantees, per joint and between any two consecutive references, whatever the input:
//! `|Δq_i| ≤ v_i T`, `|Δq_i − Δq_prev_i| ≤ a_i T²`, and no joint further outside its limits than
//! before (inside them when the start was inside). Property-tested in `tests/safety_properties.rs`.
//!
//! [`JointLimiter::guard`] is the independent last check of a reference: finite, no joint faster
//! than its bound, no joint accelerating more than its bound, no joint further outside its
//! limits than before.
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
    /// Largest `|Δq_i − Δq_prev_i|` per period: `acceleration_i · T²` (`+∞`: none).
    pub max_step_change: [f64; N],
    /// What the position limits bound.
    pub coordinates: JointCoordinates,
}

/// What [`JointLimiter::limit`] did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limited<const N: usize> {
    /// The limited next posture.
    pub q_next: Vector<N>,
    /// The velocity scale `s ≤ 1` (0 when the candidate was not finite: the reference brakes).
    pub scale: f64,
    /// Bit `i` set: joint `i` was clamped at a position limit.
    pub clamped: u32,
    /// Whether the acceleration bound, or the room to stop, changed the step.
    pub accelerating: bool,
}

/// Relative slack of the guard's step checks (rounding of the scaling).
const STEP_SLACK: f64 = 1e-9;
/// Absolute slack of the guard's position check, rad.
const POSITION_SLACK: f64 = 1e-12;
/// Absolute slack of the stopping-point check (rounding of the clamp), rad: below the guard's.
const ROOM_SLACK: f64 = 1e-13;
/// Bisection steps toward the braking step (the fraction kept is exact to 2⁻³⁰).
const BISECTIONS: u32 = 30;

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

    /// From a chain's limits and the control period `period_s` ([`JointCoordinates::Direct`]),
    /// without an acceleration bound (see [`JointLimiter::with_accelerations`]).
    pub fn new(limits: &[JointLimits; N], period_s: f64) -> Self {
        #[allow(clippy::let_unit_value)]
        let () = Self::FITS;
        Self {
            lower: core::array::from_fn(|i| limits[i].lower),
            upper: core::array::from_fn(|i| limits[i].upper),
            max_step: core::array::from_fn(|i| limits[i].velocity * period_s),
            max_step_change: [f64::INFINITY; N],
            coordinates: JointCoordinates::Direct,
        }
    }

    /// The same limiter with joint `i`'s acceleration bounded by `acceleration[i]` (rad/s²) at
    /// the period `period_s`.
    pub fn with_accelerations(mut self, acceleration: &[f64; N], period_s: f64) -> Self {
        self.max_step_change = core::array::from_fn(|i| acceleration[i] * period_s * period_s);
        self
    }

    /// How many periods of braking the step `dq` needs: `max_i |dq_i| / max_step_change_i`.
    fn braking_periods(&self, dq: &Vector<N>) -> f64 {
        (0..N).map(|i| dq[i].abs() / self.max_step_change[i]).fold(0.0, f64::max)
    }

    /// The step after `dq` when the reference stops as fast as the acceleration bound allows,
    /// direction kept: `dq · max(0, 1 − 1/n)` with `n` the braking periods. A zero step stays
    /// zero; each joint's step changes by at most its bound.
    pub fn brake(&self, dq: &Vector<N>) -> Vector<N> {
        let n = self.braking_periods(dq);
        if !n.is_finite() || n <= 1.0 {
            return Vector::zeros();
        }
        dq * (1.0 - 1.0 / n)
    }

    /// How far the reference still travels after the step `dq` when it then brakes
    /// ([`JointLimiter::brake`] until rest): `dq · (⌊n⌋ n − ⌊n⌋(⌊n⌋ + 1)/2) / n`, the sum of the
    /// braking steps `dq (n − j)/n`, `j = 1…⌊n⌋`.
    pub fn stopping_distance(&self, dq: &Vector<N>) -> Vector<N> {
        let n = self.braking_periods(dq);
        if !n.is_finite() || n <= 1.0 {
            return Vector::zeros();
        }
        let k = crate::math::floor(n);
        dq * ((k * n - k * (k + 1.0) / 2.0) / n)
    }

    /// Whether the posture `q` lies inside the limits (give or take rounding, [`ROOM_SLACK`])
    /// widened to include `prev`'s coordinates `theta_prev` (the box the clamp uses). The slack
    /// is not added to `theta_prev`, so it cannot creep outward cycle by cycle.
    fn inside(&self, theta_prev: &Vector<N>, q: &Vector<N>) -> bool {
        let theta = self.coordinates.limited(q);
        (0..N).all(|i| {
            theta[i] >= (self.lower[i] - ROOM_SLACK).min(theta_prev[i])
                && theta[i] <= (self.upper[i] + ROOM_SLACK).max(theta_prev[i])
        })
    }

    /// Whether after the step `dq` from `prev` the reference can still stop inside the limits.
    fn room_to_stop(&self, theta_prev: &Vector<N>, prev: &Vector<N>, dq: &Vector<N>) -> bool {
        self.inside(theta_prev, &(prev + dq + self.stopping_distance(dq)))
    }

    /// Limit the move from the reference `prev`, reached by the step `prev_step`, to
    /// `candidate` (see the module docs).
    pub fn limit(&self, prev: &Vector<N>, prev_step: &Vector<N>, candidate: &Vector<N>) -> Limited<N> {
        if !candidate.iter().all(|v| v.is_finite()) {
            return Limited { q_next: prev + self.brake(prev_step), scale: 0.0, clamped: 0, accelerating: true };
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
        let mut change = dq - prev_step;
        let accel = scale_into(&mut change, &self.max_step_change);
        if accel < 1.0 {
            dq = prev_step + change;
        }
        let mut accelerating = accel < 1.0;
        if !self.room_to_stop(&theta_prev, prev, &dq) {
            accelerating = true;
            let braking = self.brake(prev_step);
            // The largest fraction of the way from the braking step to `dq` that leaves room.
            let (mut lo, mut hi) = (0.0, 1.0);
            for _ in 0..BISECTIONS {
                let mid = 0.5 * (lo + hi);
                if self.room_to_stop(&theta_prev, prev, &(braking + (dq - braking) * mid)) {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            dq = braking + (dq - braking) * lo;
        }
        let q_next = if scale < 1.0 || accelerating { prev + dq } else { q };
        Limited { q_next, scale, clamped, accelerating }
    }

    /// Whether `q` may follow the reference `prev` reached by `prev_step`: finite, no `|Δq_i|`
    /// above `max_step_i`, no `|Δq_i − Δq_prev_i|` above `max_step_change_i`, and no joint
    /// further outside its limits than it was at `prev`.
    pub fn guard(&self, prev: &Vector<N>, prev_step: &Vector<N>, q: &Vector<N>) -> bool {
        if !q.iter().all(|v| v.is_finite()) {
            return false;
        }
        let over = |d: f64, bound: f64| d.abs() > bound * (1.0 + STEP_SLACK) + POSITION_SLACK;
        if (0..N).any(|i| over(q[i] - prev[i], self.max_step[i])) {
            return false;
        }
        if (0..N).any(|i| over(q[i] - prev[i] - prev_step[i], self.max_step_change[i])) {
            return false;
        }
        let (theta, theta_prev) = (self.coordinates.limited(q), self.coordinates.limited(prev));
        let excess = |t: f64, i: usize| (self.lower[i] - t).max(t - self.upper[i]).max(0.0);
        (0..N).all(|i| excess(theta[i], i) <= excess(theta_prev[i], i) + POSITION_SLACK)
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
        let l = limiter().limit(&q, &Vector::zeros(), &Vector::<3>::new(0.01, 0.03, -0.02));
        assert!((l.scale - 1.0 / 3.0).abs() < 1e-15);
        assert!((l.q_next - Vector::<3>::new(0.01, 0.03, -0.02) / 3.0).norm() < 1e-15);
        assert_eq!(l.clamped, 0);
        assert!(limiter().guard(&q, &Vector::zeros(), &l.q_next));
        assert!(!limiter().guard(&q, &Vector::zeros(), &Vector::<3>::new(0.01, 0.03, -0.02)));
        let l = limiter().limit(&q, &Vector::zeros(), &Vector::<3>::new(f64::NAN, 0.0, 0.0));
        assert_eq!((l.scale, l.q_next), (0.0, q));
        assert!(!limiter().guard(&q, &Vector::zeros(), &Vector::<3>::new(f64::NAN, 0.0, 0.0)), "the guard refuses NaN");
        assert!(!limiter().guard(&q, &Vector::zeros(), &Vector::<3>::new(0.0, 0.0, f64::INFINITY)));
        let mut bad = Vector::<3>::new(f64::INFINITY, 0.0, 0.0);
        assert_eq!(scale_into(&mut bad, &[1.0; 3]), 0.0);
        assert_eq!(bad, Vector::<3>::zeros());
    }

    #[test]
    fn clamps_and_never_moves_further_out() {
        let l =
            limiter().limit(&Vector::<3>::new(0.995, 0.0, 0.49), &Vector::zeros(), &Vector::<3>::new(1.005, 0.0, 0.51));
        assert_eq!(l.q_next, Vector::<3>::new(1.0, 0.0, 0.5));
        assert_eq!(l.clamped, 0b101);
        // Already outside: holding is allowed, going further out is not, going back in is.
        let out = Vector::<3>::new(1.2, 0.0, 0.0);
        let lim = limiter();
        assert_eq!(lim.limit(&out, &Vector::zeros(), &Vector::<3>::new(1.21, 0.0, 0.0)).q_next[0], 1.2);
        assert!((lim.limit(&out, &Vector::zeros(), &Vector::<3>::new(1.19, 0.0, 0.0)).q_next[0] - 1.19).abs() < 1e-15);
        assert!(!lim.guard(&out, &Vector::zeros(), &Vector::<3>::new(1.205, 0.0, 0.0)));
        assert!(lim.guard(&out, &Vector::zeros(), &Vector::<3>::new(1.195, 0.0, 0.0)));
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
            max_step_change: [f64::INFINITY; 4],
            coordinates: JointCoordinates::PlanarRelative,
        };
        let prev = Vector::<4>::new(0.0, 0.0, 0.0, r - 0.002);
        let l = lim.limit(&prev, &Vector::zeros(), &(prev + Vector::<4>::new(0.0, 0.0, 0.0, 0.008)));
        assert_eq!(l.clamped, 0b1000);
        assert!((l.q_next[3] - r).abs() < 1e-15);
        assert!(lim.guard(&prev, &Vector::zeros(), &l.q_next));
        // θ2 = q2 − q1: moving joint 1 alone past nothing, joint 2's relative angle past its limit.
        let prev = Vector::<4>::new(0.5, 0.5 + r - 0.001, 0.5 + r - 0.001, 0.5 + r - 0.001);
        let l = lim.limit(&prev, &Vector::zeros(), &(prev + Vector::<4>::new(-0.005, 0.0, 0.0, 0.0)));
        assert_ne!(l.clamped & 0b10, 0);
        assert!(lim.guard(&prev, &Vector::zeros(), &l.q_next));
        assert!(lim.margin(&l.q_next) >= -1e-12);
    }

    fn accelerating() -> JointLimiter<3> {
        // a T² = 1e-4 per period on every joint.
        limiter().with_accelerations(&[1.0; 3], 0.01)
    }

    #[test]
    fn the_change_of_step_is_scaled_as_a_whole() {
        let lim = accelerating();
        let q = Vector::<3>::zeros();
        let l = lim.limit(&q, &Vector::zeros(), &Vector::<3>::new(0.004, -0.002, 0.0));
        assert!(l.accelerating);
        assert!((l.q_next - Vector::<3>::new(1e-4, -0.5e-4, 0.0)).norm() < 1e-15, "{}", l.q_next);
        assert!(lim.guard(&q, &Vector::zeros(), &l.q_next));
        assert!(
            !lim.guard(&q, &Vector::zeros(), &Vector::<3>::new(0.004, 0.0, 0.0)),
            "the guard checks the acceleration"
        );
        // Already moving at 0.005 per period: slowing to 0.0045 is within the bound, untouched.
        let prev_step = Vector::<3>::new(0.005, 0.0, 0.0);
        let l = lim.limit(&q, &prev_step, &Vector::<3>::new(0.00495, 0.0, 0.0));
        assert!(!l.accelerating);
        assert_eq!(l.q_next, Vector::<3>::new(0.00495, 0.0, 0.0));
    }

    /// Braking shrinks the step by the tightest joint's bound per period; the stopping distance
    /// is what that sequence travels.
    #[test]
    fn braking_stops_where_the_stopping_distance_says() {
        let lim = accelerating();
        let mut dq = Vector::<3>::new(0.00055, -0.0002, 0.0);
        let expected = lim.stopping_distance(&dq);
        let mut travelled = Vector::<3>::zeros();
        let mut periods = 0;
        while dq != Vector::<3>::zeros() {
            let next = lim.brake(&dq);
            assert!((next - dq).amax() <= 1e-4 * (1.0 + 1e-12));
            travelled += next;
            dq = next;
            periods += 1;
        }
        assert_eq!(periods, 6, "5.5 braking periods: 5 shrinking steps, then rest");
        assert!((travelled - expected).norm() < 1e-18, "{travelled} vs {expected}");
        assert_eq!(lim.brake(&Vector::<3>::new(1e-4, 0.0, 0.0)), Vector::<3>::zeros());
        assert_eq!(
            limiter().stopping_distance(&Vector::<3>::new(0.01, 0.0, 0.0)),
            Vector::<3>::zeros(),
            "no bound: no distance"
        );
    }

    /// Moving fast toward a limit, the reference brakes in time and comes to rest inside it,
    /// within both bounds every period; a non-finite candidate brakes too.
    #[test]
    fn the_reference_leaves_itself_room_to_stop() {
        let lim = accelerating();
        let mut q = Vector::<3>::new(0.9, 0.0, 0.0);
        let mut step = Vector::<3>::new(0.004, 0.0, 0.0);
        for _ in 0..400 {
            let target = q + Vector::<3>::new(0.01, 0.0, 0.0);
            let l = lim.limit(&q, &step, &target);
            assert!(lim.guard(&q, &step, &l.q_next), "{q} → {}", l.q_next);
            step = l.q_next - q;
            q = l.q_next;
            assert!(q[0] <= 1.0 + 1e-12, "{q}");
        }
        assert!(q[0] > 1.0 - 1e-3 && step.amax() < 1e-4, "at rest at the limit: {q}, {step}");
        let step = Vector::<3>::new(0.003, 0.0, 0.0);
        let l = lim.limit(&Vector::zeros(), &step, &Vector::<3>::new(f64::NAN, 0.0, 0.0));
        assert_eq!(l.q_next, lim.brake(&step));
    }
}
