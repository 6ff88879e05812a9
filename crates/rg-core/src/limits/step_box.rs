//! The steps the joint limits allow this period: the box a bounded resolver step keeps to.
//!
//! [`JointLimiter::limit`] clamps a candidate into the position limits and blends it toward
//! braking when it leaves no room to stop before them; each is a condition on one joint's step
//! `d_i` alone (for a chain; the planar arm's limits bind the relative angles, two joints at a
//! time), so the steps they pass form a box: [`JointLimiter::step_box`]. The Reduced Gradient
//! step holds a joint that would leave it at the box's face and lets the other joints keep the
//! task ([`crate::resolver::ReducedGradient`]), where clamping one joint after the step would
//! cost the task its accuracy.
//!
//! The velocity, acceleration and jerk bounds are not in the box. They bound how fast the
//! reference moves, and a step that exceeds them is slowed *as a whole* by the limiter, its
//! direction kept: the task lags and catches up, on its path. Holding one joint at its velocity
//! bound instead would make the others go faster still (a path too fast for one joint is too
//! fast for the arm), and the acceleration and jerk bounds allow a change of a few µrad a period
//! (a Panda's jerk at 1 kHz: 7.5 µrad), which a step from a measured, lagging posture cannot
//! meet by holding joints. The room to stop is in the box: it is where a joint must start
//! braking before a limit, a position bound.
//!
//! For the planar arm the box is on the relative angles' steps `dθ`; the room to stop before
//! their limits, which couples two joints, is left to the limiter.
use super::brake::{brake_change, stop_range, StepBounds};
use super::{JointCoordinates, JointLimiter, Motion, BISECTIONS, ROOM_SLACK};
use crate::Vector;

/// What each joint's face of the box is kept inside by, rad: rounding of the step's sum with
/// `q` must not carry a step on a face past the limiter's exact comparisons.
const INSET: f64 = 2e-12;
/// How far past a face a step still counts as inside, rad: rounding (a step that should be 0
/// at a limit comes out 1e-17), which the limiter's clamp takes away unseen by the task.
pub const SLACK: f64 = 1e-12;

/// The share of a joint's acceleration and jerk bounds its approach to a position limit brakes
/// with. A joint held at its limit hands its motion over to the others, which must take it up
/// within their own bounds: braking with a quarter of the joint's capability starts the handover
/// earlier and makes it four times as gentle. A joint already too close for it brakes with all
/// of it.
pub const APPROACH: f64 = 0.25;

/// The steps `dq` from a step's start that the limiter passes this period
/// ([`JointLimiter::step_box`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepBox<const N: usize> {
    /// Each joint's lowest step `dq_i` (`−∞` for the planar arm, whose limits are on `dθ`).
    pub lower: Vector<N>,
    /// Each joint's highest step `dq_i` (`+∞` for the planar arm).
    pub upper: Vector<N>,
    /// The lowest step of each relative angle `dθ_i` ([`JointCoordinates::PlanarRelative`];
    /// `−∞` for a chain, whose position limits are in `lower`).
    pub relative_lower: Vector<N>,
    /// The highest step of each relative angle `dθ_i` (`+∞` for a chain).
    pub relative_upper: Vector<N>,
    /// What the position limits bound.
    pub coordinates: JointCoordinates,
}

/// A coordinate of a step outside its box: which, and the face it crossed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Excess {
    /// The joint (`relative`: the relative angle `θ_joint = q_joint − q_{joint−1}`).
    pub joint: usize,
    /// Whether the relative angle crossed its face rather than the joint's own step.
    pub relative: bool,
    /// The face crossed: the value to hold the coordinate at.
    pub face: f64,
    /// How far outside, rad.
    pub by: f64,
}

impl<const N: usize> StepBox<N> {
    /// No bound at all.
    pub fn unbounded(coordinates: JointCoordinates) -> Self {
        let (lo, hi) = (Vector::repeat(f64::NEG_INFINITY), Vector::repeat(f64::INFINITY));
        Self { lower: lo, upper: hi, relative_lower: lo, relative_upper: hi, coordinates }
    }

    /// Whether `dq` lies inside, to [`SLACK`] (a non-finite `dq` does not).
    #[inline]
    pub fn contains(&self, dq: &Vector<N>) -> bool {
        let mut inside = (0..N).all(|i| dq[i] >= self.lower[i] - SLACK && dq[i] <= self.upper[i] + SLACK);
        if inside && self.coordinates == JointCoordinates::PlanarRelative {
            inside = (0..N).all(|i| {
                let d = self.relative(dq, i);
                d >= self.relative_lower[i] - SLACK && d <= self.relative_upper[i] + SLACK
            });
        }
        inside
    }

    /// `dθ_i` of `dq` (the planar arm's relative angle; `dq_i` for a chain).
    #[inline]
    fn relative(&self, dq: &Vector<N>, i: usize) -> f64 {
        match self.coordinates {
            JointCoordinates::PlanarRelative if i > 0 => dq[i] - dq[i - 1],
            _ => dq[i],
        }
    }

    /// Coordinate `i` of `dq` outside the box (by more than [`SLACK`]): the joint's own step
    /// first, then its relative angle.
    pub fn excess(&self, dq: &Vector<N>, i: usize) -> Option<Excess> {
        let outside = |d: f64, lo: f64, hi: f64, relative: bool| {
            if d < lo - SLACK {
                Some(Excess { joint: i, relative, face: lo, by: lo - d })
            } else if d > hi + SLACK {
                Some(Excess { joint: i, relative, face: hi, by: d - hi })
            } else {
                None
            }
        };
        outside(dq[i], self.lower[i], self.upper[i], false).or_else(|| {
            if self.coordinates == JointCoordinates::PlanarRelative {
                // θ_0 = q_0: the joint's own step, as a chain's.
                outside(self.relative(dq, i), self.relative_lower[i], self.relative_upper[i], i > 0)
            } else {
                None
            }
        })
    }

    /// The shares `λ` for which `task + λ·motion` lies inside: each face bounds `λ` on one side
    /// (`(lo, hi)` with `lo > hi` when none does). The limiter's
    /// [`JointLimiter::limit_task_first`] takes the largest share up to 1 when there is one.
    pub fn shares(&self, task: &Vector<N>, motion: &Vector<N>) -> (f64, f64) {
        let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
        let mut fit = |t: f64, m: f64, lower: f64, upper: f64| {
            if m == 0.0 {
                if t < lower || t > upper || t.is_nan() {
                    (lo, hi) = (f64::INFINITY, f64::NEG_INFINITY);
                }
            } else {
                let (a, b) = ((lower - t) / m, (upper - t) / m);
                let (a, b) = if m > 0.0 { (a, b) } else { (b, a) };
                lo = lo.max(a);
                hi = hi.min(b);
            }
        };
        for i in 0..N {
            fit(task[i], motion[i], self.lower[i], self.upper[i]);
            if self.coordinates == JointCoordinates::PlanarRelative {
                fit(self.relative(task, i), self.relative(motion, i), self.relative_lower[i], self.relative_upper[i]);
            }
        }
        (lo, hi)
    }

    /// `dq` moved into the joints' own intervals (`lower`, `upper`), coordinate by coordinate.
    pub fn clamp(&self, dq: &Vector<N>) -> Vector<N> {
        Vector::<N>::from_fn(|i, _| dq[i].max(self.lower[i]).min(self.upper[i]))
    }
}

/// `[lo, hi]` pulled in by [`INSET`], but never past standing still: staying at `prev.q` is
/// always inside (the limits are widened to include it).
fn inset(lo: f64, hi: f64) -> (f64, f64) {
    let by = INSET.min(0.5 * (hi - lo).max(0.0));
    ((lo + by).min(0.0f64.max(lo)), (hi - by).max(0.0f64.min(hi)))
}

impl<const N: usize> JointLimiter<N> {
    /// The box of steps from `from` (a step's start: the reference `prev.q`, or the measured
    /// joints in closed loop) that the position limits and the room to stop allow after `prev`
    /// (see the module docs): for a chain each joint's (widened) limits, cut to the steps that
    /// keep room to stop; for the planar arm its relative angles' limits.
    pub fn step_box(&self, prev: &Motion<N>, from: &Vector<N>) -> StepBox<N> {
        let mut bx = StepBox::unbounded(self.coordinates);
        match self.coordinates {
            JointCoordinates::Direct => {
                for i in 0..N {
                    let (lo, hi) = self.joint_interval(i, prev);
                    let shift = from[i] - prev.q[i];
                    bx.lower[i] = lo - shift;
                    bx.upper[i] = hi - shift;
                }
            }
            JointCoordinates::PlanarRelative => {
                let (theta_prev, theta_from) = (self.coordinates.limited(&prev.q), self.coordinates.limited(from));
                for i in 0..N {
                    let t = theta_prev[i];
                    let (lo, hi) = inset(self.lower[i].min(t) - t, self.upper[i].max(t) - t);
                    let shift = theta_from[i] - t;
                    bx.relative_lower[i] = lo - shift;
                    bx.relative_upper[i] = hi - shift;
                }
            }
        }
        bx
    }

    /// A chain's joint `i`: the steps after `prev` within its (widened) position limits that
    /// keep room to stop with the gentle brake ([`APPROACH`]), or with the full one when the
    /// joint is already too close for the gentle one. A side is searched only when its farthest
    /// step the acceleration bound reaches this period leaves no room: from the braking step out
    /// to that step, by bisection; else its face is the position limit.
    fn joint_interval(&self, i: usize, prev: &Motion<N>) -> (f64, f64) {
        let full = self.bounds(i);
        let gentle = StepBounds { step: full.step, change: full.change * APPROACH, jerk: full.jerk * APPROACH };
        let (d, c) = (prev.step[i], prev.change[i]);
        let q = prev.q[i];
        let (mut lo, mut hi) = (self.lower[i].min(q) - q, self.upper[i].max(q) - q);
        let (reach_lo, reach_hi) =
            ((d - full.change).max(-full.step).max(lo), (d + full.change).min(full.step).min(hi));
        // Far from both limits for every stop from a step this period can reach (see
        // `joint_has_room`): the faces are the limits themselves.
        let w = reach_lo.abs().max(reach_hi.abs());
        let far = w * (w / gentle.change + 3.0 * full.change / full.jerk + 4.0);
        if far.is_finite() && q + reach_lo - far >= self.lower[i].min(q) && q + reach_hi + far <= self.upper[i].max(q) {
            return inset(lo, hi);
        }
        let braking = |b: &StepBounds| (d + brake_change(d, c.max(-b.change).min(b.change), b)).max(lo).min(hi);
        let b = if self.joint_has_room(i, prev, braking(&gentle), &gentle) { gentle } else { full };
        let stop = braking(&b);
        if !self.joint_has_room(i, prev, reach_hi, &b) {
            hi = self.room_toward(i, prev, stop.min(reach_hi), reach_hi, &b);
        }
        if !self.joint_has_room(i, prev, reach_lo, &b) {
            lo = self.room_toward(i, prev, stop.max(reach_lo), reach_lo, &b);
        }
        inset(lo, hi)
    }

    /// Whether a chain's joint `i`, stepping by `d` after `prev`, keeps room to stop with the
    /// brake of bounds `b`: every position it visits inside the limits widened to include
    /// `prev.q` (the per-joint form of the limiter's room check, with its slack). The change of
    /// step is taken as `b` lets it be (the limiter scales it): the room is the position's, the
    /// velocity and its jerk margin are the limiter's to keep.
    fn joint_has_room(&self, i: usize, prev: &Motion<N>, d: f64, b: &StepBounds) -> bool {
        let c_prev = prev.change[i];
        let c = (d - prev.step[i]).max((-b.change).max(c_prev - b.jerk)).min(b.change.min(c_prev + b.jerk));
        let (q_prev, q) = (prev.q[i], prev.q[i] + d);
        let (lower, upper) = ((self.lower[i] - ROOM_SLACK).min(q_prev), (self.upper[i] + ROOM_SLACK).max(q_prev));
        // Far from both limits for any stop from `d`: no need of the closed form. A stop from
        // `w` lasts at most `w/a` periods on the acceleration bound and `3 a/j + 4` on the ramps.
        let w = d.abs();
        let reach = w * (w / b.change + 3.0 * b.change / b.jerk + 4.0);
        if reach.is_finite() && q - reach >= lower && q + reach <= upper {
            return true;
        }
        let (lo, hi) = stop_range(d, c, b);
        q + lo >= lower && q + hi <= upper
    }

    /// The step nearest `far` on the way from `near` (which keeps room, as the braking step
    /// does) that keeps room to stop with the brake of bounds `b`, by bisection; `near` when
    /// even it does not.
    fn room_toward(&self, i: usize, prev: &Motion<N>, near: f64, far: f64, b: &StepBounds) -> f64 {
        if !self.joint_has_room(i, prev, near, b) {
            return near;
        }
        let (mut ok, mut bad) = (near, far);
        for _ in 0..BISECTIONS {
            let mid = 0.5 * (ok + bad);
            if self.joint_has_room(i, prev, mid, b) {
                ok = mid;
            } else {
                bad = mid;
            }
        }
        ok
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::chain::JointLimits;

    fn limiter() -> JointLimiter<3> {
        let l = |lower, upper, velocity| JointLimits { lower, upper, velocity };
        JointLimiter::new(&[l(-1.0, 1.0, 2.0), l(-1.0, 1.0, 1.0), l(-0.5, 0.5, 4.0)], 0.01)
            .with_accelerations(&[1.0; 3], 0.01)
            .with_jerks(&[25.0; 3], 0.01)
    }

    /// Every step inside the box that the acceleration and jerk bounds reach is passed unchanged
    /// by the limiter; at rest the faces are the limits; moving toward a limit, the face (the
    /// gentle brake's) comes before the limiter's own.
    #[test]
    fn the_box_is_what_the_limiter_passes() {
        let lim = limiter();
        let states = [
            Motion::at_rest(Vector::<3>::new(0.0, 0.3, -0.2)),
            Motion {
                q: Vector::<3>::new(0.995, 0.0, 0.49),
                step: Vector::<3>::new(2e-4, 0.0, 1e-4),
                change: Vector::zeros(),
            },
            Motion {
                q: Vector::<3>::new(-0.9, 0.5, 0.0),
                step: Vector::<3>::new(-4e-3, 4e-3, 0.0),
                change: Vector::<3>::new(-5e-5, 0.0, 0.0),
            },
        ];
        for prev in states {
            let bx = lim.step_box(&prev, &prev.q);
            // The steps the acceleration and jerk bounds reach, within the box.
            let reach = |sign: f64| {
                Vector::<3>::from_fn(|i, _| {
                    let b = lim.bounds(i);
                    let (d, c) = (prev.step[i], prev.change[i]);
                    let r = if sign > 0.0 {
                        (d + b.change).min(d + c + b.jerk).min(b.step)
                    } else {
                        (d - b.change).max(d + c - b.jerk).max(-b.step)
                    };
                    r.max(bx.lower[i]).min(bx.upper[i])
                })
            };
            let (lo, hi) = (reach(-1.0), reach(1.0));
            // Strictly inside: on a face of the acceleration or jerk bound rounding decides.
            for k in 1..20 {
                let t = k as f64 / 20.0;
                let dq = lo + (hi - lo) * t;
                let l = lim.limit(&prev, &(prev.q + dq), &Vector::zeros());
                assert_eq!(
                    l.q_next,
                    prev.q + dq,
                    "{prev:?}: {dq} at {t}: box {} {} got {}",
                    bx.lower,
                    bx.upper,
                    l.q_next - prev.q
                );
            }
            // At rest far from the limits the faces are the limits themselves.
            if prev.is_at_rest() {
                for i in 0..3 {
                    assert!((bx.upper[i] - (lim.upper[i] - prev.q[i])).abs() < 1e-11, "joint {i}: {}", bx.upper[i]);
                    assert!((bx.lower[i] - (lim.lower[i] - prev.q[i])).abs() < 1e-11, "joint {i}: {}", bx.lower[i]);
                }
            }
        }
        // Moving toward a limit, the face is where the gentle brake must start: before the limit,
        // and no farther than the limiter itself lets the joint go.
        let prev = Motion {
            q: Vector::<3>::new(0.98, 0.0, 0.0),
            step: Vector::<3>::new(4e-3, 0.0, 0.0),
            change: Vector::zeros(),
        };
        let bx = lim.step_box(&prev, &prev.q);
        assert!(bx.upper[0] < lim.upper[0] - prev.q[0] - 1e-3, "{}", bx.upper[0]);
        let full = lim.limit(&prev, &(prev.q + Vector::<3>::new(0.01, 0.0, 0.0)), &Vector::zeros());
        assert!(
            bx.upper[0] <= full.q_next[0] - prev.q[0] + 1e-12,
            "the gentle face is the stricter: {} vs {}",
            bx.upper[0],
            full.q_next[0] - prev.q[0]
        );
    }

    /// The box is from the step's start: in closed loop the measured joints, not the reference.
    #[test]
    fn the_box_moves_with_the_start() {
        let lim = limiter();
        let prev = Motion::at_rest(Vector::<3>::new(0.0, 0.3, -0.2));
        let from = prev.q + Vector::<3>::new(1e-3, -2e-3, 0.0);
        let (a, b) = (lim.step_box(&prev, &prev.q), lim.step_box(&prev, &from));
        assert!((a.lower - b.lower - (from - prev.q)).amax() < 1e-15);
        assert!(b.contains(&(prev.q - from)), "staying at the reference is inside");
    }

    /// The planar arm's relative angles get a box of their own; a step that turns a relative
    /// angle past its limit is outside, with the face reported on that angle.
    #[test]
    fn planar_relative_angles_have_their_own_box() {
        let r = 90f64.to_radians();
        let lim = JointLimiter {
            lower: [-r; 3],
            upper: [r; 3],
            max_step: [0.01; 3],
            max_step_change: [f64::INFINITY; 3],
            max_step_jerk: [f64::INFINITY; 3],
            coordinates: JointCoordinates::PlanarRelative,
        };
        let prev = Motion::at_rest(Vector::<3>::new(0.0, r - 0.002, r - 0.002));
        let bx = lim.step_box(&prev, &prev.q);
        assert!(bx.contains(&Vector::<3>::new(0.0, 0.001, 0.001)));
        let dq = Vector::<3>::new(0.0, 0.004, 0.004);
        assert!(!bx.contains(&dq));
        let e = bx.excess(&dq, 1).expect("θ_1 past its limit");
        assert!(e.relative && (e.face - 0.002).abs() < 1e-9 && (e.by - 0.002).abs() < 1e-9, "{e:?}");
        assert_eq!(bx.excess(&dq, 2), None, "θ_2 = q_2 − q_1 does not move");
        // A relative angle exactly at its limit may stand still (the faces' inset stops there).
        let at = Motion::at_rest(JointCoordinates::PlanarRelative.joints(&Vector::<3>::new(0.0, r, 0.0)));
        assert!(lim.step_box(&at, &at.q).contains(&Vector::zeros()));
    }
}
