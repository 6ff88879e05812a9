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
use super::brake::{brake_change, reach, reach_bound, stop_range, StepBounds};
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
                lo = lo.max(a.min(b));
                hi = hi.min(a.max(b));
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
        let far = reach(reach_lo.abs().max(reach_hi.abs()), &gentle);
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
        // Far from both limits for any stop from `d`: no need of the closed form.
        let reach = reach_bound(d, c, b);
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

    /// A chain's box `[-1, 2] × [-0.5, 0.25]` and a planar one with relative faces `[-0.25,
    /// 0.5]` on `dθ_1 = dq_1 − dq_0`.
    fn boxes() -> (StepBox<2>, StepBox<2>) {
        let mut chain = StepBox::unbounded(JointCoordinates::Direct);
        chain.lower = Vector::<2>::new(-1.0, -0.5);
        chain.upper = Vector::<2>::new(2.0, 0.25);
        let mut planar = StepBox::unbounded(JointCoordinates::PlanarRelative);
        planar.relative_lower[1] = -0.25;
        planar.relative_upper[1] = 0.5;
        (chain, planar)
    }

    /// Each face, to [`SLACK`]: half of it past is inside, twice is outside, reported with
    /// the face and the distance, on the joint's own step first, then on its relative angle
    /// (mutations: each slack's sign or operator, `&&` made `||`, the relative angle's `i >
    /// 0` and its difference, `excess`'s comparisons and distances).
    #[test]
    fn each_face_holds_to_its_slack_and_reports_what_crossed_it() {
        let (chain, planar) = boxes();
        let (half, twice) = (0.5 * SLACK, 2.0 * SLACK);
        for (i, lo, hi) in [(0, -1.0, 2.0), (1, -0.5, 0.25)] {
            let at = |d: f64| Vector::<2>::from_fn(|k, _| if k == i { d } else { 0.0 });
            assert!(chain.contains(&at(lo - half)) && chain.contains(&at(hi + half)));
            assert!(!chain.contains(&at(lo - twice)) && !chain.contains(&at(hi + twice)));
            assert_eq!(chain.excess(&at(lo - half), i), None);
            assert_eq!(chain.excess(&at(hi + half), i), None);
            assert_eq!(chain.excess(&at(lo - 0.5), i), Some(Excess { joint: i, relative: false, face: lo, by: 0.5 }));
            assert_eq!(chain.excess(&at(hi + 0.5), i), Some(Excess { joint: i, relative: false, face: hi, by: 0.5 }));
        }
        assert!(!chain.contains(&Vector::<2>::new(3.0, 0.0)), "a chain has no relative angles to pass it");
        // dθ_1 = dq_1 − dq_0: 0.75 − 0.5 = 0.25 inside; 1.0 − 0.25 = 0.75 past 0.5 by 0.25.
        assert!(planar.contains(&Vector::<2>::new(0.5, 0.75)));
        assert!(
            planar.contains(&Vector::<2>::new(0.5, 0.25 + half))
                && !planar.contains(&Vector::<2>::new(0.5, 0.25 - twice))
        );
        assert!(
            planar.contains(&Vector::<2>::new(0.5, 1.0 + half))
                && !planar.contains(&Vector::<2>::new(0.5, 1.0 + twice))
        );
        let over = Vector::<2>::new(0.25, 1.0);
        assert!(!planar.contains(&over));
        assert_eq!(planar.excess(&over, 1), Some(Excess { joint: 1, relative: true, face: 0.5, by: 0.25 }));
        assert_eq!(
            planar.excess(&Vector::<2>::new(0.5, 0.0), 1),
            Some(Excess { joint: 1, relative: true, face: -0.25, by: 0.25 })
        );
        assert_eq!(planar.excess(&over, 0), None, "θ_0 = q_0 is unbounded here");
        // θ_0 = q_0 is the joint's own step, not a relative angle (mutation: `i > 0` made `>=`).
        let mut first = planar;
        first.relative_upper[0] = 0.125;
        assert_eq!(first.excess(&over, 0), Some(Excess { joint: 0, relative: false, face: 0.125, by: 0.125 }));
    }

    /// The shares `λ` of `task + λ·motion` inside the box, face by face; a coordinate the
    /// motion leaves alone is inside, on its faces too, or empties it (mutations: the constant
    /// answers, `m == 0` made `!=`, its comparisons, a quotient made `%`).
    #[test]
    fn the_shares_are_the_faces_divided_by_the_motion() {
        let (chain, planar) = boxes();
        // Joint 0: −1 ≤ 0.5 + λ ≤ 2 → λ ∈ [−1.5, 1.5]; joint 1: −0.5 ≤ 0 − 0.5 λ ≤ 0.25 → [−0.5, 1].
        assert_eq!(chain.shares(&Vector::<2>::new(0.5, 0.0), &Vector::<2>::new(1.0, -0.5)), (-0.5, 1.0));
        assert_eq!(chain.shares(&Vector::<2>::new(0.5, 0.0), &Vector::<2>::new(0.25, 0.0)), (-6.0, 6.0));
        // A coordinate the motion leaves alone on its face (where a hold puts it) is inside.
        assert_eq!(chain.shares(&Vector::<2>::new(0.5, 0.25), &Vector::<2>::new(0.25, 0.0)), (-6.0, 6.0));
        assert_eq!(chain.shares(&Vector::<2>::new(0.5, -0.5), &Vector::<2>::new(0.25, 0.0)), (-6.0, 6.0));
        let (lo, hi) = chain.shares(&Vector::<2>::new(0.5, 0.5), &Vector::<2>::new(0.25, 0.0));
        assert!(lo > hi, "joint 1's task is outside and the motion leaves it alone: ({lo}, {hi})");
        let (lo, hi) = chain.shares(&Vector::<2>::new(0.5, -0.75), &Vector::<2>::new(0.25, 0.0));
        assert!(lo > hi, "below it too: ({lo}, {hi})");
        let (lo, hi) = chain.shares(&Vector::<2>::new(0.5, f64::NAN), &Vector::<2>::new(0.25, 0.0));
        assert!(lo > hi, "a NaN task is never inside: ({lo}, {hi})");
        // dθ_1 = 0.25 + λ(−0.5) ∈ [−0.25, 0.5] → λ ∈ [−0.5, 1].
        assert_eq!(planar.shares(&Vector::<2>::new(0.0, 0.25), &Vector::<2>::new(0.5, 0.0)), (-0.5, 1.0));
    }

    /// The faces' inset: [`INSET`] off each end, at most half the width, and never past
    /// standing still (mutations: its `0.5 *`, `hi − lo`, `lo + by` and `hi − by` swapped).
    #[test]
    fn the_faces_are_pulled_in_by_the_inset_and_never_past_standing_still() {
        assert_eq!(inset(-1.0, 2.0), (-1.0 + INSET, 2.0 - INSET));
        assert_eq!(inset(-1.0, -0.5), (-1.0 + INSET, -0.5), "0 is outside: the high end stays");
        assert_eq!(inset(0.5, 0.5 + 1e-12), (0.5, 0.5 + 0.5e-12), "half the width, the low end stays");
        assert_eq!(inset(-1e-12, 3e-12), (0.0, 3e-12 - 2e-12));
    }

    /// A step from another start than the reference (closed loop) has the same faces in
    /// position: the box shifts by the start's offset, on a chain's joints and on the planar
    /// arm's relative angles (mutations: each shift's difference made a sum or a quotient).
    #[test]
    fn the_box_from_another_start_shifts_by_its_offset() {
        let lim = limiter();
        let prev = Motion::at_rest(Vector::<3>::new(0.0, 0.3, 0.2));
        let from = prev.q + Vector::<3>::new(0.01, -0.02, 0.03);
        let bx = lim.step_box(&prev, &from);
        for i in 0..3 {
            assert!((bx.lower[i] - (lim.lower[i] + INSET - from[i])).abs() < 1e-15, "joint {i}: {}", bx.lower[i]);
            assert!((bx.upper[i] - (lim.upper[i] - INSET - from[i])).abs() < 1e-15, "joint {i}: {}", bx.upper[i]);
        }
        let planar = JointLimiter { coordinates: JointCoordinates::PlanarRelative, ..lim };
        let bx = planar.step_box(&prev, &from);
        let theta = JointCoordinates::PlanarRelative.limited(&from);
        for i in 0..3 {
            let (lo, hi) = (bx.relative_lower[i], bx.relative_upper[i]);
            assert!((lo - (lim.lower[i] + INSET - theta[i])).abs() < 1e-15, "θ{i}: {lo}");
            assert!((hi - (lim.upper[i] - INSET - theta[i])).abs() < 1e-15, "θ{i}: {hi}");
        }
    }

    /// Moving toward a limit, the face is the last step after which the gentle brake, a
    /// quarter of the joint's acceleration and jerk ([`APPROACH`]), still stops inside: a
    /// step a hair beyond it does not (mutations: the gentle bounds' `* APPROACH` made `/` or
    /// `+`).
    #[test]
    fn the_face_is_the_last_step_the_gentle_brake_stops_from() {
        let lim = limiter();
        let full = lim.bounds(0);
        let gentle = StepBounds { step: full.step, change: 0.25 * full.change, jerk: 0.25 * full.jerk };
        // At 0.67 rad the face still lets the joint speed up; at 0.674 it must slow down.
        for (q, speeding) in [(0.67, true), (0.674, false)] {
            let prev = Motion {
                q: Vector::<3>::new(q, 0.0, 0.0),
                step: Vector::<3>::new(4e-3, 0.0, 0.0),
                change: Vector::zeros(),
            };
            let hi = lim.step_box(&prev, &prev.q).upper[0];
            assert!(hi < prev.step[0] + full.change, "the face cuts the reach: {hi}");
            assert_eq!(hi > prev.step[0], speeding, "{hi}");
            assert!(lim.joint_has_room(0, &prev, hi, &gentle), "{hi}");
            assert!(!lim.joint_has_room(0, &prev, hi + 1e-9, &gentle), "{hi}");
            // The same, period by period: the step, its change as far as the gentle jerk
            // allows from rest (the limiter scales the rest), then the gentle brake to rest
            // (mutations: the change's window `c_prev ∓ j` made `/` or `*`).
            let farthest = |d: f64| {
                let (mut d, mut c, mut q) = (d, (d - prev.step[0]).max(-gentle.jerk).min(gentle.jerk), prev.q[0] + d);
                let mut top = q;
                for _ in 0..10_000 {
                    c = brake_change(d, c, &gentle);
                    d += c;
                    q += d;
                    top = top.max(q);
                }
                assert_eq!((d, c), (0.0, 0.0), "at rest");
                top
            };
            assert!(farthest(hi) <= lim.upper[0] + 1e-12, "{} past the limit", farthest(hi) - lim.upper[0]);
            assert!(farthest(hi + 1e-6) > lim.upper[0], "a step beyond the face would not stop inside");
        }
    }
}
