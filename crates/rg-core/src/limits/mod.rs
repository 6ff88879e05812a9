//! Joint limits on the reference: the one limiter every robot uses, and the uniform step scaling
//! the resolvers' own step bound shares with it.
//!
//! A reference's [`Motion`] is the posture `q`, the step that reached it (`Δq`, the velocity
//! times `T`) and the change of that step (`Δ²q`, the acceleration times `T²`).
//! [`JointLimiter::limit`] takes the previous reference's motion and a candidate for the next
//! reference:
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
//!    way so that no `|Δ²q_i|` exceeds `max_step_change_i = a_i T²`.
//! 4. **Jerk.** The change of that change, `Δ²q − Δ²q_prev`, is scaled as a whole so that no
//!    `|Δ³q_i|` exceeds `max_step_jerk_i = j_i T³` (libfranka's `limitRate` also bounds the jerk
//!    first). Each of 3 and 4 is a convex combination of two values within the bound before
//!    it, so the bounds before it still hold; the velocity is checked again in 5.
//! 5. **Room to stop.** The reference must always be able to stop inside the position limits
//!    and within all three bounds. The stop is [`JointLimiter::brake`], each joint's
//!    jerk-limited brake ([`brake`]: jerk, then acceleration at its bound, then the jerk back to
//!    rest). Its *release step* (the step each joint reaches however fast it stops
//!    accelerating) must lie within the velocity bound, and every position it visits, in closed
//!    form ([`brake::stop_range`]), inside the limits. When the step of 4 leaves no room, it is
//!    moved toward the braking step by bisection until it does; the braking step itself
//!    continues a stop that had room, so there is always one.
//! 6. **No overshoot.** When 2–5 cut the step short, it must not leave a joint too fast to
//!    stop at its goal (the candidate, moving by `goal_step` a period): else the next cycles
//!    swing through the goal and back, a limit cycle under the jerk bound. The step is blended
//!    toward braking relative to the goal's motion as far as needed.
//!
//! [`JointLimiter::limit_task_first`] puts the task first: when a candidate needs limiting, its
//! self-motion part (the resolver's null-space motion) is scaled to the largest share the
//! bounds pass unchanged, before the task's motion is touched.
//!
//! The guarantees, per joint and between any four consecutive references, whatever the input:
//! `|Δq_i| ≤ v_i T`, `|Δ²q_i| ≤ a_i T²`, `|Δ³q_i| ≤ j_i T³`, and no joint further outside its
//! limits than before (inside them when the start was inside). Property-tested in
//! `tests/safety_properties.rs`.
//!
//! [`JointLimiter::guard`] is the independent last check of a reference: finite, and within
//! the velocity, acceleration and jerk bounds of the previous motion, and no joint further
//! outside its limits than before.
pub mod brake;
#[cfg(test)]
mod golden;
pub mod step_box;

use crate::chain::JointLimits;
pub use crate::objective::JointCoordinates;
use crate::Vector;
use brake::{brake_change, reach_bound, release_step, stop_range, StepBounds};
pub use step_box::{Excess, StepBox};

/// A reference and how it moves: the posture, the step that reached it and that step's change.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Motion<const N: usize> {
    /// The posture `q_k`.
    pub q: Vector<N>,
    /// `Δq = q_k − q_{k−1}`.
    pub step: Vector<N>,
    /// `Δ²q = Δq_k − Δq_{k−1}`.
    pub change: Vector<N>,
}

impl<const N: usize> Motion<N> {
    /// At rest at `q`.
    pub fn at_rest(q: Vector<N>) -> Self {
        Self { q, step: Vector::zeros(), change: Vector::zeros() }
    }

    /// Whether it is at rest: step and change both zero.
    pub fn is_at_rest(&self) -> bool {
        self.step.iter().chain(self.change.iter()).all(|v| *v == 0.0)
    }

    /// The motion after moving on to `q`.
    pub fn then(&self, q: Vector<N>) -> Self {
        let step = q - self.q;
        Self { q, step, change: step - self.step }
    }
}

/// Per-joint position limits and step bounds of one control period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLimiter<const N: usize> {
    /// Lower position limits, in [`JointLimiter::coordinates`].
    pub lower: [f64; N],
    /// Upper position limits, in [`JointLimiter::coordinates`].
    pub upper: [f64; N],
    /// Largest `|Δq_i|` per period: `velocity_i · T`, in the published joint coordinates.
    pub max_step: [f64; N],
    /// Largest `|Δ²q_i|` per period: `acceleration_i · T²` (`+∞`: none).
    pub max_step_change: [f64; N],
    /// Largest `|Δ³q_i|` per period: `jerk_i · T³` (`+∞`: none).
    pub max_step_jerk: [f64; N],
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
    /// Whether the jerk bound changed the step.
    pub jerk_limited: bool,
    /// The share of the candidate's self-motion kept ([`JointLimiter::limit_task_first`]; 1
    /// from [`JointLimiter::limit`]).
    pub self_motion_scale: f64,
}

/// Relative slack of the guard's step checks (rounding of the scaling).
const STEP_SLACK: f64 = 1e-9;
/// Absolute slack of the guard's step checks, rad.
const POSITION_SLACK: f64 = 1e-12;
/// Absolute slack of the guard's joint-limit check, rad: the report's judge's (`rg-harness`'s
/// `joint_limit_violations`), well above the rounding of a stop the limiter plans to end at
/// the limit (seen: 1.1e-12 past it tripped the guard when this slack was 1e-12).
const LIMIT_SLACK: f64 = 1e-9;
/// Absolute slack of the stopping-range check (rounding of the clamp and the closed form), rad:
/// below the guard's.
const ROOM_SLACK: f64 = 1e-13;
/// Relative slack of the velocity checks of the room to stop: below the guard's.
const ROOM_STEP_SLACK: f64 = 1e-12;
/// Periods of braking the planar arm's relative angles are followed through before the
/// enclosure is taken instead ([`JointLimiter::relative_stopping_range`]).
const RELATIVE_PERIODS: usize = 400;
/// The share of the admissible interval's width kept off each end (rounding).
const SHARE_INSET: f64 = 1e-6;
/// Bisection steps of the self-motion's share (exact to 2⁻¹⁶).
const SHARE_BISECTIONS: u32 = 16;
/// Bisection steps of the step box's faces (exact to 2⁻²⁴ of the way).
const BISECTIONS: u32 = 24;
/// Bisection steps of [`JointLimiter::limit`]'s blends toward braking (5 and 6), exact to
/// 2⁻¹² of the way: both ends are within one jerk bound of the previous change, so the step
/// kept is within 5·10⁻⁴ jerk bounds of the boundary found. Each step checks every joint's
/// stop, and they set the limiter's tail: 24 steps (2⁻²⁴) took the hot Panda cycle's limits
/// phase to a p99 of 12.0–12.4 µs, 12 steps to 5.2–5.3 µs (issue 34).
const BLEND_BISECTIONS: u32 = 12;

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
    /// without an acceleration or jerk bound (see [`JointLimiter::with_accelerations`]).
    pub fn new(limits: &[JointLimits; N], period_s: f64) -> Self {
        #[allow(clippy::let_unit_value)]
        let () = Self::FITS;
        Self {
            lower: core::array::from_fn(|i| limits[i].lower),
            upper: core::array::from_fn(|i| limits[i].upper),
            max_step: core::array::from_fn(|i| limits[i].velocity * period_s),
            max_step_change: [f64::INFINITY; N],
            max_step_jerk: [f64::INFINITY; N],
            coordinates: JointCoordinates::Direct,
        }
    }

    /// The same limiter with joint `i`'s acceleration bounded by `acceleration[i]` (rad/s²) at
    /// the period `period_s`.
    pub fn with_accelerations(mut self, acceleration: &[f64; N], period_s: f64) -> Self {
        self.max_step_change = core::array::from_fn(|i| acceleration[i] * period_s * period_s);
        self
    }

    /// The same limiter with joint `i`'s jerk bounded by `jerk[i]` (rad/s³) at the period
    /// `period_s` (it takes effect with an acceleration bound).
    pub fn with_jerks(mut self, jerk: &[f64; N], period_s: f64) -> Self {
        self.max_step_jerk = core::array::from_fn(|i| jerk[i] * period_s * period_s * period_s);
        self
    }

    /// Joint `i`'s bounds per period.
    pub fn bounds(&self, i: usize) -> StepBounds {
        StepBounds { step: self.max_step[i], change: self.max_step_change[i], jerk: self.max_step_jerk[i] }
    }

    /// The step after `motion` when the reference stops as fast as the bounds allow, each
    /// joint on its own ([`brake::brake_change`]): zero at rest, each joint's jerk,
    /// acceleration and velocity within its bounds.
    pub fn brake(&self, motion: &Motion<N>) -> Vector<N> {
        Vector::<N>::from_fn(|i, _| {
            let (d, c) = (motion.step[i], motion.change[i]);
            d + brake_change(d, c, &self.bounds(i))
        })
    }

    /// The step after `motion` that slows each joint as much as one period allows: the change
    /// that stops it, within its acceleration bound and, where that window allows, its jerk
    /// bound; it does not plan the stop ahead as [`Self::brake`] does. The guard's second
    /// candidate when it refuses the brake, where repeating the previous reference would
    /// exceed the acceleration bound of a joint that moves.
    pub fn emergency_brake(&self, motion: &Motion<N>) -> Vector<N> {
        Vector::<N>::from_fn(|i, _| {
            let b = self.bounds(i);
            let (d, c) = (motion.step[i], motion.change[i]);
            // max/min, not clamp: clamp panics on a NaN bound, and the cycle panics on nothing.
            let stop = (-d).max(-b.change).min(b.change);
            let (lo, hi) = ((c - b.jerk).max(-b.change), (c + b.jerk).min(b.change));
            d + if lo <= hi { stop.max(lo).min(hi) } else { stop }
        })
    }

    /// Each joint's offsets `(lo, hi)` from `motion.q` that bound every position the brake
    /// visits from `motion` ([`brake::stop_range`]).
    pub fn stopping_range(&self, motion: &Motion<N>) -> (Vector<N>, Vector<N>) {
        let mut lo = Vector::<N>::zeros();
        let mut hi = Vector::<N>::zeros();
        for i in 0..N {
            (lo[i], hi[i]) = stop_range(motion.step[i], motion.change[i], &self.bounds(i));
        }
        (lo, hi)
    }

    /// Whether the step `dq` after `prev` keeps the reference able to stop: each step within
    /// its bound, each release step too, and every position the brake would visit inside the
    /// limits widened to include `prev`'s coordinates `theta_prev` (the box the clamp uses).
    /// The slack is not added to `theta_prev`, so it cannot creep outward cycle by cycle.
    fn room_to_stop(&self, theta_prev: &Vector<N>, prev: &Motion<N>, dq: &Vector<N>) -> bool {
        let mut reach = Vector::<N>::zeros();
        for i in 0..N {
            let b = self.bounds(i);
            let (d, c) = (dq[i], dq[i] - prev.step[i]);
            let v = b.step * (1.0 + ROOM_STEP_SLACK);
            let e = release_step(d, c, &b);
            if d.abs() > v || e.abs() > v {
                return false;
            }
            reach[i] = reach_bound(d, c, &b);
        }
        let theta = self.coordinates.limited(&(prev.q + dq));
        let relative = self.coordinates == JointCoordinates::PlanarRelative;
        let far = (0..N).all(|i| {
            let r = if relative && i > 0 { reach[i] + reach[i - 1] } else { reach[i] };
            r.is_finite() && theta[i] - r >= self.lower[i] && theta[i] + r <= self.upper[i]
        });
        if far {
            return true;
        }
        let (lo, hi) = match self.coordinates {
            JointCoordinates::Direct => {
                self.stopping_range(&Motion { q: prev.q + dq, step: *dq, change: dq - prev.step })
            }
            JointCoordinates::PlanarRelative => self.relative_stopping_range(prev, dq),
        };
        (0..N).all(|i| {
            theta[i] + lo[i] >= (self.lower[i] - ROOM_SLACK).min(theta_prev[i])
                && theta[i] + hi[i] <= (self.upper[i] + ROOM_SLACK).max(theta_prev[i])
        })
    }

    /// The offsets of the relative angles `θ_i = q_i − q_{i−1}` that bound the brake after the
    /// step `dq` from `prev`. Each joint brakes on its own, so the two joints of a `θ_i` need
    /// not reach their ends together: the brake is run period by period, all joints together
    /// (exact), for up to [`RELATIVE_PERIODS`] periods; a longer stop takes the enclosure
    /// `[lo_i − hi_{i−1}, hi_i − lo_{i−1}]` of the joints' own ranges.
    fn relative_stopping_range(&self, prev: &Motion<N>, dq: &Vector<N>) -> (Vector<N>, Vector<N>) {
        let mut m = Motion { q: Vector::zeros(), step: *dq, change: dq - prev.step };
        let (mut lo, mut hi) = (Vector::<N>::zeros(), Vector::<N>::zeros());
        for _ in 0..RELATIVE_PERIODS {
            if m.is_at_rest() {
                return (lo, hi);
            }
            m = m.then(m.q + self.brake(&m));
            let theta = self.coordinates.limited(&m.q);
            lo = lo.inf(&theta);
            hi = hi.sup(&theta);
        }
        let (lo, hi) = self.stopping_range(&Motion { q: prev.q + dq, step: *dq, change: dq - prev.step });
        let lo_theta = Vector::<N>::from_fn(|i, _| if i == 0 { lo[0] } else { lo[i] - hi[i - 1] });
        let hi_theta = Vector::<N>::from_fn(|i, _| if i == 0 { hi[0] } else { hi[i] - lo[i - 1] });
        (lo_theta, hi_theta)
    }

    /// Whether after the step `dq` from `prev` every joint can still come to rest relative to
    /// its goal (moving by `goal_step` a period) without passing it: the brake's range of the
    /// motion relative to the goal lies on the near side of the remaining `gap`.
    fn no_overshoot(&self, prev: &Motion<N>, dq: &Vector<N>, gap: &Vector<N>, goal_step: &Vector<N>) -> bool {
        (0..N).all(|i| {
            let (lo, hi) = stop_range(dq[i] - goal_step[i], dq[i] - prev.step[i], &self.bounds(i));
            if gap[i] >= 0.0 {
                hi <= gap[i] + ROOM_SLACK
            } else {
                lo >= gap[i] - ROOM_SLACK
            }
        })
    }

    /// Limit the move from the reference `prev` to `candidate` (see the module docs), whose
    /// goal moves by `goal_step` a period (the candidate's change from the previous cycle; zero
    /// for a held goal).
    pub fn limit(&self, prev: &Motion<N>, candidate: &Vector<N>, goal_step: &Vector<N>) -> Limited<N> {
        if !candidate.iter().all(|v| v.is_finite()) {
            return Limited {
                q_next: prev.q + self.brake(prev),
                scale: 0.0,
                clamped: 0,
                accelerating: true,
                jerk_limited: true,
                self_motion_scale: 1.0,
            };
        }
        let theta_prev = self.coordinates.limited(&prev.q);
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
        let mut dq = q - prev.q;
        let scale = scale_into(&mut dq, &self.max_step);
        let mut change = dq - prev.step;
        let accel = scale_into(&mut change, &self.max_step_change);
        if accel < 1.0 {
            dq = prev.step + change;
        }
        let mut jerk = dq - prev.step - prev.change;
        let jerk_scale = scale_into(&mut jerk, &self.max_step_jerk);
        if jerk_scale < 1.0 {
            dq = prev.step + prev.change + jerk;
        }
        let mut accelerating = accel < 1.0;
        if !self.room_to_stop(&theta_prev, prev, &dq) {
            accelerating = true;
            let braking = self.brake(prev);
            // The largest fraction of the way from the braking step to `dq` that leaves room
            // (the velocity, acceleration and jerk bounds hold at both ends, so on the way).
            let (mut lo, mut hi) = (0.0, 1.0);
            for _ in 0..BLEND_BISECTIONS {
                let mid = 0.5 * (lo + hi);
                if self.room_to_stop(&theta_prev, prev, &(braking + (dq - braking) * mid)) {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            dq = braking + (dq - braking) * lo;
        }
        // 6. No overshoot: a step the bounds cut short must not leave a joint too fast to stop
        // at its goal, or the next cycles swing through it and back (a limit cycle): blend
        // toward braking relative to the goal's own motion, as far as needed.
        let limited = scale < 1.0 || accelerating || jerk_scale < 1.0;
        let gap = q - prev.q - dq;
        if limited && !self.no_overshoot(prev, &dq, &gap, goal_step) {
            let approach = Vector::<N>::from_fn(|i, _| {
                prev.step[i] + brake_change(prev.step[i] - goal_step[i], prev.change[i], &self.bounds(i))
            });
            if approach.iter().all(|v| v.is_finite()) && self.room_to_stop(&theta_prev, prev, &approach) {
                accelerating = true;
                let (mut lo, mut hi) = (0.0, 1.0);
                for _ in 0..BLEND_BISECTIONS {
                    let mid = 0.5 * (lo + hi);
                    let step = approach + (dq - approach) * mid;
                    let gap = q - prev.q - step;
                    if self.no_overshoot(prev, &step, &gap, goal_step) && self.room_to_stop(&theta_prev, prev, &step) {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                dq = approach + (dq - approach) * lo;
            }
        }
        let jerk_limited = jerk_scale < 1.0;
        let q_next = if scale < 1.0 || accelerating || jerk_limited { prev.q + dq } else { q };
        Limited { q_next, scale, clamped, accelerating, jerk_limited, self_motion_scale: 1.0 }
    }

    /// Whether [`JointLimiter::limit`] would pass `candidate` unchanged: inside the (widened)
    /// limits, within the velocity, acceleration and jerk bounds, with room to stop.
    fn accepts(&self, theta_prev: &Vector<N>, prev: &Motion<N>, candidate: &Vector<N>) -> bool {
        if !candidate.iter().all(|v| v.is_finite()) {
            return false;
        }
        let theta = self.coordinates.limited(candidate);
        let dq = candidate - prev.q;
        (0..N).all(|i| {
            let change = dq[i] - prev.step[i];
            theta[i] >= self.lower[i].min(theta_prev[i])
                && theta[i] <= self.upper[i].max(theta_prev[i])
                && dq[i].abs() <= self.max_step[i]
                && change.abs() <= self.max_step_change[i]
                && (change - prev.change[i]).abs() <= self.max_step_jerk[i]
        }) && self.room_to_stop(theta_prev, prev, &dq)
    }

    /// The shares `λ` for which `task + λ·self_motion` keeps every joint inside the (widened)
    /// limits and within the velocity, acceleration and jerk bounds of `prev`: each bound is
    /// linear in `λ`, so they are an interval (`None`: empty; the velocity bound is finite, so
    /// a self-motion that is not zero bounds it on both sides). The bounds of joints the
    /// self-motion leaves alone are not in it: the caller's `accepts` judges them.
    fn share_interval(
        &self,
        theta_prev: &Vector<N>,
        prev: &Motion<N>,
        task: &Vector<N>,
        self_motion: &Vector<N>,
    ) -> Option<(f64, f64)> {
        let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
        // A bound the self-motion does not move (s = 0) is left to `accepts`, which judges
        // every share before it is taken: a task outside it fails there for any λ.
        let mut fit = |a: f64, s: f64, lower: f64, upper: f64| {
            if s != 0.0 {
                let (l, h) = ((lower - a) / s, (upper - a) / s);
                lo = lo.max(l.min(h));
                hi = hi.min(l.max(h));
            }
        };
        let (theta_task, theta_motion) = (self.coordinates.limited(task), self.coordinates.limited(self_motion));
        for i in 0..N {
            let (a, s) = (task[i] - prev.q[i], self_motion[i]);
            fit(a, s, -self.max_step[i], self.max_step[i]);
            fit(a - prev.step[i], s, -self.max_step_change[i], self.max_step_change[i]);
            fit(a - prev.step[i] - prev.change[i], s, -self.max_step_jerk[i], self.max_step_jerk[i]);
            let (lower, upper) = (self.lower[i].min(theta_prev[i]), self.upper[i].max(theta_prev[i]));
            fit(theta_task[i], theta_motion[i], lower, upper);
        }
        (lo <= hi && lo.is_finite() && hi.is_finite()).then_some((lo, hi))
    }

    /// [`JointLimiter::limit`] with the task first: when the candidate needs limiting, its
    /// `self_motion` part (the resolver's [`crate::resolver::StepOutput::self_motion`]) gives
    /// way first: the candidate becomes `task + λ·self_motion` with the largest share `λ ≤ 1`
    /// the bounds pass unchanged ([`Limited::self_motion_scale`]; `λ` below 0 when the spare
    /// joints' own motion must first slow down). When no share passes, the task's motion alone
    /// exceeds the bounds and the whole candidate is limited.
    pub fn limit_task_first(
        &self,
        prev: &Motion<N>,
        candidate: &Vector<N>,
        self_motion: &Vector<N>,
        goal_step: &Vector<N>,
    ) -> Limited<N> {
        let theta_prev = self.coordinates.limited(&prev.q);
        if self.accepts(&theta_prev, prev, candidate) {
            // What `limit` returns for a candidate it passes unchanged, without doing it again.
            return Limited {
                q_next: *candidate,
                scale: 1.0,
                clamped: 0,
                accelerating: false,
                jerk_limited: false,
                self_motion_scale: 1.0,
            };
        }
        if self_motion.iter().all(|v| *v == 0.0) {
            return self.limit(prev, candidate, goal_step);
        }
        let task = candidate - self_motion;
        let Some((lo, hi)) = self.share_interval(&theta_prev, prev, &task, self_motion) else {
            return self.limit(prev, candidate, goal_step);
        };
        // The ends lie on a bound: pulled in by a hair, so rounding keeps them inside.
        let inset = (hi.min(1.0) - lo).abs() * SHARE_INSET;
        let (lo, top) = (lo + inset, hi.min(1.0) - inset);
        if top < lo {
            return self.limit(prev, candidate, goal_step);
        }
        // The room to stop is not linear in λ: from the top down to the interval's low end.
        let fits = |l: f64| self.accepts(&theta_prev, prev, &(task + self_motion * l));
        let share = if fits(top) {
            top
        } else if lo.is_finite() && fits(lo) {
            let (mut ok, mut bad) = (lo, top);
            for _ in 0..SHARE_BISECTIONS {
                let mid = 0.5 * (ok + bad);
                if fits(mid) {
                    ok = mid;
                } else {
                    bad = mid;
                }
            }
            ok
        } else {
            return self.limit(prev, candidate, goal_step);
        };
        let q_next = task + self_motion * share;
        Limited { q_next, scale: 1.0, clamped: 0, accelerating: false, jerk_limited: false, self_motion_scale: share }
    }

    /// Whether `q` may follow the reference `prev`: finite, no `|Δq_i|` above `max_step_i`, no
    /// `|Δ²q_i|` above `max_step_change_i`, no `|Δ³q_i|` above `max_step_jerk_i`, and no joint
    /// further outside its limits than it was at `prev`.
    pub fn guard(&self, prev: &Motion<N>, q: &Vector<N>) -> bool {
        if !q.iter().all(|v| v.is_finite()) {
            return false;
        }
        let over = |d: f64, bound: f64| d.abs() > bound * (1.0 + STEP_SLACK) + POSITION_SLACK;
        let next = prev.then(*q);
        if (0..N).any(|i| {
            over(next.step[i], self.max_step[i])
                || over(next.change[i], self.max_step_change[i])
                || over(next.change[i] - prev.change[i], self.max_step_jerk[i])
        }) {
            return false;
        }
        let (theta, theta_prev) = (self.coordinates.limited(q), self.coordinates.limited(&prev.q));
        let excess = |t: f64, i: usize| (self.lower[i] - t).max(t - self.upper[i]).max(0.0);
        (0..N).all(|i| excess(theta[i], i) <= excess(theta_prev[i], i) + LIMIT_SLACK)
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

    /// The Panda's joint 2 decelerating at its 7.5 rad/s² bound toward its lower limit, the
    /// numbers of a recording of issue 33's MuJoCo run in closed loop: the brake plans its stop
    /// to end at the limit, and ended 1.1e-12 rad past it, which the guard refused while its
    /// slack was 1e-12 (mutation: `LIMIT_SLACK` = 1e-12 fails the first assertion). Its
    /// fallback then repeated the previous reference, 1.12× the acceleration bound. Were the
    /// brake refused (a joint 1.5 µrad from the limit, constructed), the emergency brake stops
    /// inside within every bound, and the guard takes it.
    #[test]
    fn the_guard_takes_a_stop_at_the_limit_and_the_emergency_brake_one_the_brake_overshoots() {
        let dt = 1e-3;
        let joint = JointLimits { lower: -1.7628, upper: 1.7628, velocity: 2.175 };
        let l = JointLimiter::new(&[joint], dt).with_accelerations(&[7.5], dt).with_jerks(&[3750.0], dt);
        let moving = |q: f64| Motion {
            q: Vector::<1>::new(q),
            step: Vector::<1>::new(-8.379165319372106e-6),
            change: Vector::<1>::new(7.499999999938112e-6),
        };
        let recorded = moving(-1.762797685418439);
        let braked = recorded.q + l.brake(&recorded);
        assert!(braked[0] < -1.7628 && l.guard(&recorded, &braked), "{:e} past the limit", -1.7628 - braked[0]);
        let m = moving(-1.7628 + 1.5e-6);
        let braked = m.q + l.brake(&m);
        assert!(!l.guard(&m, &braked) && braked[0] < -1.7628, "the brake ends past the limit: {braked}");
        let hard = m.q + l.emergency_brake(&m);
        assert!(l.guard(&m, &hard) && hard[0] >= -1.7628, "{hard}");
        // Repeating the previous reference, the last fallback, is over the acceleration bound.
        assert!(!l.guard(&m, &m.q));
        // At rest it stays at rest; with no acceleration bound it stops at once.
        assert_eq!(l.emergency_brake(&Motion::at_rest(m.q)), Vector::<1>::zeros());
        let free = JointLimiter::new(&[joint], dt);
        assert_eq!(free.emergency_brake(&m), Vector::<1>::zeros());
    }

    /// The emergency brake slows each joint as much as one period's jerk allows: a joint
    /// moving at a steady step changes it by one jerk bound against its motion, either way
    /// (mutations: the window's `c − j` made `c / j`, `c + j` made `c · j`, `lo <= hi` made
    /// `>`).
    #[test]
    fn the_emergency_brake_slows_by_one_jerk_bound_a_period() {
        let dt = 1e-3;
        let joint = JointLimits { lower: -1.0, upper: 1.0, velocity: 2.0 };
        let l = JointLimiter::new(&[joint], dt).with_accelerations(&[7.5], dt).with_jerks(&[3750.0], dt);
        let j = l.max_step_jerk[0];
        for d in [8e-6, -8e-6] {
            let m = Motion { q: Vector::<1>::new(0.0), step: Vector::<1>::new(d), change: Vector::<1>::zeros() };
            let step = l.emergency_brake(&m)[0];
            assert!((step - (d - j * d.signum())).abs() < 1e-18, "{d}: {step}");
            assert!(l.guard(&m, &(m.q + Vector::<1>::new(step))));
        }
    }

    pub(super) fn limiter() -> JointLimiter<3> {
        let l = |lower, upper, velocity| JointLimits { lower, upper, velocity };
        JointLimiter::new(&[l(-1.0, 1.0, 2.0), l(-1.0, 1.0, 1.0), l(-0.5, 0.5, 4.0)], 0.01)
    }

    /// A goal that stands still.
    const HELD: Vector<3> = Vector::<3>::new(0.0, 0.0, 0.0);

    fn rest(q: Vector<3>) -> Motion<3> {
        Motion::at_rest(q)
    }

    #[test]
    fn scales_uniformly_to_the_slowest_joint() {
        let q = rest(Vector::<3>::zeros());
        // Joint 1 asks for 0.03 with 0.01 allowed: everything is scaled by 1/3.
        let l = limiter().limit(&q, &Vector::<3>::new(0.01, 0.03, -0.02), &HELD);
        assert!((l.scale - 1.0 / 3.0).abs() < 1e-15);
        assert!((l.q_next - Vector::<3>::new(0.01, 0.03, -0.02) / 3.0).norm() < 1e-15);
        assert_eq!(l.clamped, 0);
        assert!(limiter().guard(&q, &l.q_next));
        assert!(!limiter().guard(&q, &Vector::<3>::new(0.01, 0.03, -0.02)));
        let l = limiter().limit(&q, &Vector::<3>::new(f64::NAN, 0.0, 0.0), &HELD);
        assert_eq!((l.scale, l.q_next), (0.0, q.q));
        assert!(!limiter().guard(&q, &Vector::<3>::new(f64::NAN, 0.0, 0.0)), "the guard refuses NaN");
        assert!(!limiter().guard(&q, &Vector::<3>::new(0.0, 0.0, f64::INFINITY)));
        let mut bad = Vector::<3>::new(f64::INFINITY, 0.0, 0.0);
        assert_eq!(scale_into(&mut bad, &[1.0; 3]), 0.0);
        assert_eq!(bad, Vector::<3>::zeros());
    }

    #[test]
    fn clamps_and_never_moves_further_out() {
        let l = limiter().limit(&rest(Vector::<3>::new(0.995, 0.0, 0.49)), &Vector::<3>::new(1.005, 0.0, 0.51), &HELD);
        assert_eq!(l.q_next, Vector::<3>::new(1.0, 0.0, 0.5));
        assert_eq!(l.clamped, 0b101);
        // Already outside: holding is allowed, going further out is not, going back in is.
        let out = rest(Vector::<3>::new(1.2, 0.0, 0.0));
        let lim = limiter();
        assert_eq!(lim.limit(&out, &Vector::<3>::new(1.21, 0.0, 0.0), &HELD).q_next[0], 1.2);
        assert!((lim.limit(&out, &Vector::<3>::new(1.19, 0.0, 0.0), &HELD).q_next[0] - 1.19).abs() < 1e-15);
        assert!(!lim.guard(&out, &Vector::<3>::new(1.205, 0.0, 0.0)));
        assert!(lim.guard(&out, &Vector::<3>::new(1.195, 0.0, 0.0)));
        assert!((lim.margin(&out.q) + 0.2).abs() < 1e-15);
    }

    /// The lower limits as the upper ones: a candidate below them is clamped onto them; moving
    /// toward either on every joint at once (the room-to-stop check's quick path must not wave
    /// such a step through; mutations: its `theta[i] + r <= upper` made `>`, and `theta[i] <
    /// lo` made `==`), the reference brakes in time and comes to rest inside.
    #[test]
    fn the_lower_limits_clamp_and_brake_as_the_upper_ones() {
        let l =
            limiter().limit(&rest(Vector::<3>::new(-0.995, 0.0, -0.49)), &Vector::<3>::new(-1.005, 0.0, -0.51), &HELD);
        assert_eq!(l.q_next, Vector::<3>::new(-1.0, 0.0, -0.5));
        assert_eq!(l.clamped, 0b101);
        for (lim, sign) in [(accelerating(), -1.0), (jerky(), -1.0), (accelerating(), 1.0), (jerky(), 1.0)] {
            let mut m = Motion {
                q: Vector::<3>::new(0.9, 0.9, 0.4) * sign,
                step: Vector::<3>::repeat(0.004 * sign),
                change: Vector::zeros(),
            };
            for _ in 0..600 {
                let target = m.q + Vector::<3>::repeat(0.01 * sign);
                let l = lim.limit(&m, &target, &m.step);
                assert!(lim.guard(&m, &l.q_next), "{m:?} → {}", l.q_next);
                m = m.then(l.q_next);
                assert!((0..3).all(|i| m.q[i] >= lim.lower[i] - 1e-12 && m.q[i] <= lim.upper[i] + 1e-12), "{m:?}");
            }
            let limit = |i: usize| if sign < 0.0 { lim.lower[i] } else { lim.upper[i] };
            assert!(
                (0..3).all(|i| (m.q[i] - limit(i)).abs() < 1e-3) && m.step.amax() < 1e-4,
                "at rest at the limits: {m:?}"
            );
        }
    }

    /// A candidate exactly on its limits is inside them: passed as it is, nothing reported
    /// clamped (mutations: `theta[i] < lo` → `<=`, `theta[i] > hi` → `>=`).
    #[test]
    fn a_candidate_on_its_limits_is_not_clamped() {
        let lim = limiter();
        let at = Vector::<3>::new(-1.0, 1.0, 0.5);
        let l = lim.limit(&rest(Vector::<3>::new(-0.995, 0.995, 0.495)), &at, &HELD);
        assert_eq!((l.q_next, l.clamped), (at, 0));
    }

    /// A long stop of the planar arm (more than [`RELATIVE_PERIODS`] periods): the enclosure of
    /// the relative angles' range contains every relative angle the brake visits (to 1e-9: the
    /// closed form and 500 periods of the brake differ by 3e-12 after 2.1 rad), and is no
    /// wider than the two joints' ranges together (mutations: either difference of the
    /// enclosure made a sum or a quotient, `i == 0` made `!=`).
    #[test]
    fn the_relative_range_of_a_long_stop_encloses_the_brake() {
        let lim = JointLimiter {
            coordinates: JointCoordinates::PlanarRelative,
            lower: [-100.0; 3],
            upper: [100.0; 3],
            max_step_change: [2e-5; 3],
            max_step_jerk: [2.5e-6; 3],
            ..jerky()
        };
        for (step, change) in [
            ([0.009, 0.004, -0.018], [1e-5, 0.0, -1e-5]),
            ([-0.008, 0.005, 0.019], [0.0, -1e-5, 0.0]),
            ([0.009, -0.0049, 0.0], [-1e-5, 1e-5, 0.0]),
        ] {
            let prev = Motion { q: Vector::zeros(), step: Vector::from(step), change: Vector::zeros() };
            let dq = prev.step + Vector::<3>::from(change);
            let (lo, hi) = lim.relative_stopping_range(&prev, &dq);
            let next = prev.then(dq);
            let (jlo, jhi) = lim.stopping_range(&next);
            let theta0 = lim.coordinates.limited(&next.q);
            let (mut min, mut max) = (Vector::<3>::zeros(), Vector::<3>::zeros());
            let (mut m, mut periods) = (next, 0);
            while !m.is_at_rest() {
                m = m.then(m.q + lim.brake(&m));
                let theta = lim.coordinates.limited(&m.q) - theta0;
                (min, max) = (min.inf(&theta), max.sup(&theta));
                periods += 1;
                assert!(periods < 5000, "the brake comes to rest: {m:?}");
            }
            assert!(periods > RELATIVE_PERIODS, "a long stop: {periods} periods");
            for i in 0..3 {
                let width = if i == 0 { jhi[0] - jlo[0] } else { jhi[i] - jlo[i] + jhi[i - 1] - jlo[i - 1] };
                assert!(
                    lo[i] <= min[i] + 1e-9 && max[i] <= hi[i] + 1e-9 && hi[i] - lo[i] <= width + 1e-9,
                    "θ{i}: [{}, {}] visited, [{}, {}] enclosed, joints' width {width}",
                    min[i],
                    max[i],
                    lo[i],
                    hi[i]
                );
            }
        }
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
            max_step_jerk: [f64::INFINITY; 4],
            coordinates: JointCoordinates::PlanarRelative,
        };
        let prev = Motion::at_rest(Vector::<4>::new(0.0, 0.0, 0.0, r - 0.002));
        let l = lim.limit(&prev, &(prev.q + Vector::<4>::new(0.0, 0.0, 0.0, 0.008)), &Vector::zeros());
        assert_eq!(l.clamped, 0b1000);
        assert!((l.q_next[3] - r).abs() < 1e-15);
        assert!(lim.guard(&prev, &l.q_next));
        // θ2 = q2 − q1: moving joint 1 alone past nothing, joint 2's relative angle past its limit.
        let prev = Motion::at_rest(Vector::<4>::new(0.5, 0.5 + r - 0.001, 0.5 + r - 0.001, 0.5 + r - 0.001));
        let l = lim.limit(&prev, &(prev.q + Vector::<4>::new(-0.005, 0.0, 0.0, 0.0)), &Vector::zeros());
        assert_ne!(l.clamped & 0b10, 0);
        assert!(lim.guard(&prev, &l.q_next));
        assert!(lim.margin(&l.q_next) >= -1e-12);
    }

    pub(super) fn accelerating() -> JointLimiter<3> {
        // a T² = 1e-4 per period on every joint; no jerk bound.
        limiter().with_accelerations(&[1.0; 3], 0.01)
    }

    #[test]
    fn the_change_of_step_is_scaled_as_a_whole() {
        let lim = accelerating();
        let q = rest(Vector::<3>::zeros());
        let l = lim.limit(&q, &Vector::<3>::new(0.004, -0.002, 0.0), &HELD);
        assert!(l.accelerating);
        assert!((l.q_next - Vector::<3>::new(1e-4, -0.5e-4, 0.0)).norm() < 1e-15, "{}", l.q_next);
        assert!(lim.guard(&q, &l.q_next));
        assert!(!lim.guard(&q, &Vector::<3>::new(0.004, 0.0, 0.0)), "the guard checks the acceleration");
        // Already moving at 0.005 per period: slowing to 0.0045 is within the bound, untouched.
        let moving = Motion { q: Vector::zeros(), step: Vector::<3>::new(0.005, 0.0, 0.0), change: Vector::zeros() };
        let l = lim.limit(&moving, &Vector::<3>::new(0.00495, 0.0, 0.0), &HELD);
        assert!(!l.accelerating);
        assert_eq!(l.q_next, Vector::<3>::new(0.00495, 0.0, 0.0));
    }

    pub(super) fn jerky() -> JointLimiter<3> {
        // j T³ = 2.5e-5 per period: the acceleration bound is reached in 4 periods.
        accelerating().with_jerks(&[25.0; 3], 0.01)
    }

    /// From rest the change of step grows by the jerk bound a period, the whole change scaled
    /// together; the guard checks the jerk.
    #[test]
    fn the_change_of_the_change_is_scaled_as_a_whole() {
        let lim = jerky();
        let q = rest(Vector::<3>::zeros());
        let l = lim.limit(&q, &Vector::<3>::new(0.004, -0.002, 0.0), &HELD);
        assert!(l.jerk_limited);
        assert!((l.q_next - Vector::<3>::new(2.5e-5, -1.25e-5, 0.0)).norm() < 1e-18, "{}", l.q_next);
        assert!(lim.guard(&q, &l.q_next));
        assert!(!lim.guard(&q, &Vector::<3>::new(1e-4, 0.0, 0.0)), "within the acceleration, over the jerk");
        assert!(accelerating().guard(&q, &Vector::<3>::new(1e-4, 0.0, 0.0)));
    }

    /// Braking brings each joint to rest exactly, within all three bounds each period, and the
    /// positions it visits are the ones the stopping range gives.
    #[test]
    fn braking_stops_where_the_stopping_range_says() {
        let lim = jerky();
        let mut m = Motion {
            q: Vector::zeros(),
            step: Vector::<3>::new(0.00055, -0.0002, 0.0),
            change: Vector::<3>::new(5e-5, 0.0, -1e-5),
        };
        let (lo, hi) = lim.stopping_range(&m);
        let start = m.q;
        let (mut min, mut max) = (m.q, m.q);
        let mut periods = 0;
        while !m.is_at_rest() {
            let next = m.q + lim.brake(&m);
            assert!(lim.guard(&m, &next), "period {periods}: {m:?} → {next}");
            m = m.then(next);
            min = min.inf(&m.q);
            max = max.sup(&m.q);
            periods += 1;
            assert!(periods < 1000);
        }
        assert!(
            (min - start - lo).amax() < 1e-15 && (max - start - hi).amax() < 1e-15,
            "[{min}, {max}] vs [{lo}, {hi}]"
        );
        let none = limiter();
        assert_eq!(none.brake(&m), Vector::<3>::zeros());
        assert_eq!(
            none.stopping_range(&Motion { step: Vector::repeat(0.01), ..m }),
            (Vector::zeros(), Vector::zeros())
        );
    }

    /// Moving fast toward a limit, the reference brakes in time and comes to rest inside it,
    /// within all three bounds every period; a non-finite candidate brakes too.
    #[test]
    fn the_reference_leaves_itself_room_to_stop() {
        for lim in [accelerating(), jerky()] {
            let mut m = Motion {
                q: Vector::<3>::new(0.9, 0.0, 0.0),
                step: Vector::<3>::new(0.004, 0.0, 0.0),
                change: Vector::zeros(),
            };
            for _ in 0..400 {
                // A goal always 0.01 ahead: it moves with the reference.
                let target = m.q + Vector::<3>::new(0.01, 0.0, 0.0);
                let l = lim.limit(&m, &target, &m.step);
                assert!(lim.guard(&m, &l.q_next), "{m:?} → {}", l.q_next);
                m = m.then(l.q_next);
                assert!(m.q[0] <= 1.0 + 1e-12, "{m:?}");
            }
            assert!(m.q[0] > 1.0 - 1e-3 && m.step.amax() < 1e-4, "at rest at the limit: {m:?}");
            let moving =
                Motion { q: Vector::zeros(), step: Vector::<3>::new(0.003, 0.0, 0.0), change: Vector::zeros() };
            let l = lim.limit(&moving, &Vector::<3>::new(f64::NAN, 0.0, 0.0), &HELD);
            assert_eq!(l.q_next, lim.brake(&moving));
        }
    }

    /// Accelerating toward the velocity bound, the change of step is brought back to 0 in time:
    /// the velocity never exceeds its bound although the jerk bound slows the release.
    #[test]
    fn the_velocity_bound_is_approached_without_overshoot() {
        let lim = JointLimiter { lower: [-100.0; 3], upper: [100.0; 3], ..jerky() };
        let mut m = rest(Vector::zeros());
        let mut top: f64 = 0.0;
        for _ in 0..400 {
            let l = lim.limit(&m, &(m.q + Vector::<3>::new(0.5, 0.0, 0.0)), &m.step);
            assert!(lim.guard(&m, &l.q_next));
            m = m.then(l.q_next);
            top = top.max(m.step[0]);
        }
        assert!(top <= 0.02 * (1.0 + 1e-12) && top > 0.0199, "{top}");
    }

    /// The limiter judged against an independent simulation of the brake: whatever the
    /// candidate, the step it passes can stop inside the limits within every bound (safety);
    /// and a candidate that is within the bounds and can stop inside the limits is passed
    /// exactly as it is (liveness: a limiter that holds back a safe step fails this, as the
    /// mutants of the room-to-stop check did, which the unit tests above did not see).
    pub(super) mod properties {
        use super::*;
        use proptest::prelude::*;

        /// Kind 0: `jerky()`'s bounds on direct joint limits; 1: on the relative angles of a
        /// planar arm (slower joints there, so that every stop is one the exact relative range
        /// follows); 2: `accelerating()`'s, no jerk bound.
        pub(in crate::limits) fn lim(kind: u8) -> JointLimiter<3> {
            match kind {
                0 => jerky(),
                1 => JointLimiter {
                    coordinates: JointCoordinates::PlanarRelative,
                    max_step: [0.01, 0.005, 0.02],
                    ..jerky()
                },
                _ => accelerating(),
            }
        }

        /// Whether `m.q`, and every position of the brake from `m` to rest, lies inside the
        /// limits shrunk by `margin`, or no further out than `from` (the reference before `m`'s
        /// step: the limiter's widened box), and every period of the brake keeps the bounds.
        fn stops_inside(lim: &JointLimiter<3>, from: &Vector<3>, mut m: Motion<3>, margin: f64) -> bool {
            let from = lim.coordinates.limited(from);
            let inside = |q: &Vector<3>| {
                let theta = lim.coordinates.limited(q);
                (0..3).all(|i| {
                    theta[i] >= (lim.lower[i] + margin).min(from[i]) && theta[i] <= (lim.upper[i] - margin).max(from[i])
                })
            };
            for _ in 0..2000 {
                if !inside(&m.q) {
                    return false;
                }
                if m.is_at_rest() {
                    return true;
                }
                let next = m.q + lim.brake(&m);
                if !lim.guard(&m, &next) {
                    return false;
                }
                m = m.then(next);
            }
            false
        }

        /// A motion the limiter itself reached: from rest at `start` (a share of each limit's
        /// range), toward each goal (some beyond the limits) for its number of periods, then
        /// `last` periods toward the final one: fast, near a limit, braking, at rest.
        fn reached(lim: &JointLimiter<3>, start: [f64; 3], goals: &[([f64; 3], usize)], last: usize) -> Motion<3> {
            let q0 = Vector::<3>::from_fn(|i, _| lim.lower[i] + (lim.upper[i] - lim.lower[i]) * start[i]);
            let mut m = Motion::at_rest(lim.coordinates.joints(&q0));
            for (k, (g, periods)) in goals.iter().enumerate() {
                let target = lim.coordinates.joints(&Vector::<3>::from_fn(|i, _| g[i] * 1.5 * lim.upper[i]));
                let periods = if k + 1 == goals.len() { last } else { *periods };
                for _ in 0..periods {
                    m = m.then(lim.limit(&m, &target, &HELD).q_next);
                }
            }
            m
        }

        /// The step from `m` that keeps its step and change and adds `jerk` (shares of each
        /// joint's jerk bound): a candidate within the jerk bound by construction.
        fn continued(lim: &JointLimiter<3>, m: &Motion<3>, jerk: [f64; 3]) -> Vector<3> {
            m.q + m.step + m.change + Vector::<3>::from_fn(|i, _| jerk[i] * lim.max_step_jerk[i])
        }

        /// Whether the limiter must pass `q` after `m` as it is: within the velocity,
        /// acceleration and jerk bounds, and able to brake to rest 1e-9 inside the limits.
        fn can_follow(lim: &JointLimiter<3>, m: &Motion<3>, q: &Vector<3>) -> bool {
            let next = m.then(*q);
            (0..3).all(|i| {
                next.step[i].abs() <= lim.max_step[i]
                    && next.change[i].abs() <= lim.max_step_change[i]
                    && (next.change[i] - m.change[i]).abs() <= lim.max_step_jerk[i]
            }) && stops_inside(lim, &m.q, next, 1e-9)
        }

        /// The limiter's kind ([`lim`]), the start, the goals with their periods, the last
        /// goal's periods: what [`reached`] drives.
        type State = (u8, [f64; 3], Vec<([f64; 3], usize)>, usize);

        fn any_state() -> impl Strategy<Value = State> {
            let goal = ([-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0], 1usize..150);
            (0u8..3, [0.05f64..0.95, 0.05f64..0.95, 0.05f64..0.95], proptest::collection::vec(goal, 0..4), 0usize..150)
        }

        proptest! {
            #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

            #[test]
            fn what_it_passes_can_stop_inside_the_limits(
                (kind, start, goals, last) in any_state(),
                candidate in [-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0],
            ) {
                let lim = lim(kind);
                let m = reached(&lim, start, &goals, last);
                let target = m.q + Vector::<3>::from_fn(|i, _| candidate[i] * 0.1);
                let l = lim.limit(&m, &target, &HELD);
                prop_assert!(lim.guard(&m, &l.q_next), "{m:?} -> {}", l.q_next);
                prop_assert!(stops_inside(&lim, &m.q, m.then(l.q_next), -1e-12), "{m:?} -> {}", l.q_next);
            }

            /// The task first: a candidate `task + self_motion` is limited so that what passes
            /// is safe; a safe candidate passes whole; and when the task's step alone is safe,
            /// the task is kept and only the self-motion's share gives way.
            #[test]
            fn the_task_is_kept_when_it_fits_and_only_the_self_motion_gives_way(
                (kind, start, goals, last) in any_state(),
                jerk in [-0.95f64..0.95, -0.95f64..0.95, -0.95f64..0.95],
                spare in [-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0],
                size in prop_oneof![Just(1e-4), Just(1e-3), Just(1e-2)],
            ) {
                let lim = lim(kind);
                let m = reached(&lim, start, &goals, last);
                let task = continued(&lim, &m, jerk);
                let self_motion = Vector::<3>::from_fn(|i, _| spare[i] * size);
                let candidate = task + self_motion;
                let l = lim.limit_task_first(&m, &candidate, &self_motion, &HELD);
                prop_assert!(lim.guard(&m, &l.q_next), "{m:?} -> {}", l.q_next);
                prop_assert!(stops_inside(&lim, &m.q, m.then(l.q_next), -1e-12), "{m:?} -> {}", l.q_next);
                if can_follow(&lim, &m, &candidate) {
                    prop_assert_eq!(l.q_next, candidate, "a safe candidate passes whole, from {:?}", m);
                    prop_assert_eq!(l.self_motion_scale, 1.0);
                } else if can_follow(&lim, &m, &task) {
                    let share = l.self_motion_scale;
                    prop_assert!(share < 1.0, "limited, so the self-motion gave way: {share}");
                    prop_assert!(
                        (l.q_next - (task + self_motion * share)).amax() <= 1e-15,
                        "the task kept: {} against {} + {share}·{}", l.q_next, task, self_motion
                    );
                }
            }

            #[test]
            fn a_step_that_can_stop_is_passed_as_it_is(
                (kind, start, goals, last) in any_state(),
                jerk in [-0.95f64..0.95, -0.95f64..0.95, -0.95f64..0.95],
            ) {
                let lim = lim(kind);
                let m = reached(&lim, start, &goals, last);
                let candidate = continued(&lim, &m, jerk);
                prop_assume!(can_follow(&lim, &m, &candidate));
                let l = lim.limit(&m, &candidate, &HELD);
                prop_assert_eq!(l.q_next, candidate, "from {:?}", m);
                prop_assert!(l.scale == 1.0 && !l.accelerating && !l.jerk_limited && l.clamped == 0);
            }
        }
    }
}
