//! The task target the resolver tracks: it follows the setpoints' goal under task-space
//! velocity, acceleration and jerk bounds, the linear and angular parts apart, so that the
//! resolver is never asked for the whole gap after a jump, a stall, a new source or a resume.
//!
//! The target moves in the task's own geometry ([`Kinematics::target_delta`] and
//! [`Kinematics::target_step`]): each period the gap to the goal is taken in the chart at the
//! target (a pose: the translation and the base-frame rotation vector `log(R_goal R_targetᵀ)`),
//! the target's motion is its last step and that step's change in the same coordinates, and the
//! new target is the old one stepped by the new step, so a rotation stays on SO(3). The
//! coordinates form two groups, the linear ones and the `rotation_rows` angular ones, each with
//! its own [`StepBounds`] (velocity · T, acceleration · T², jerk · T³). Per group, per period:
//!
//! 1. **Pass through.** When the goal can be reached this period and its own step matched the
//!    next within the bounds (norms of the group's step, change and jerk, the release step of
//!    [`brake`] included; to `1e-9` of the smallest bound, so that the plan's second period is
//!    not refused for rounding), the target *is* the goal, bit for bit: with unbounded limits the
//!    controller equals the offline scheme exactly, and a path within the bounds is followed
//!    without lag.
//! 2. **Straight.** Else, when the goal is at rest and the target moves along the gap (at rest,
//!    after a jump or a stall, or already on such an approach), the approach is one coordinate
//!    along the gap: a translation on the straight line, a rotation on the geodesic, with the
//!    group's bounds on the norm. The line is kept while the goal stays (near the goal the gap's
//!    own direction is mostly rounding); what the target moves across it, at most `1e-9` of the
//!    smallest bound, is dropped and taken out of the jerk bound.
//! 3. **Each coordinate.** Else (the goal moves, or the motion is not along the gap) each
//!    coordinate approaches its goal coordinate apart (or passes through, when its own plan
//!    fits), within the group's bounds scaled by its share of the gap's direction, but never
//!    below the share its own motion and the goal's step need: the group heads for the goal,
//!    not along a diagonal of the box, and the norm stays within `√k` times the bounds (`k` the
//!    group's size). Toward a goal at rest a coordinate's share never shrinks while the approach
//!    lasts: were it to follow the gap's direction as the target passes the goal, it could take
//!    away the bounds the coordinate's brake needs, and the target would circle the goal.
//!
//! One coordinate's approach ([`approach`]) picks each period the largest change of step toward
//! the goal, within the jerk, acceleration and velocity bounds (the release step included),
//! after which the jerk-limited brake relative to the goal (moving on at its step) does not pass
//! it ([`brake::stop_range`], searched by regula falsi from the last change): the discrete form
//! of a time-optimal approach, jerk, acceleration and velocity at their bounds, then the brake. A goal the bounds cannot reach without passing
//! it (it jumped behind a fast target) gets the hardest brake. The rest-to-rest times are within
//! a few periods of Ruckig's (`tests/ruckig_peer.rs`).
use crate::kinematics::Kinematics;
use crate::limits::brake::{self, brake_change, release, release_inverse, StepBounds};
use crate::math::sqrt;
use crate::snapshot::{Reader, Snapshot, SnapshotError, Words};
use crate::Vector;

/// The bounds of the two groups, per period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TaskBounds {
    /// The linear coordinates (m; the planar arm: its length unit).
    pub linear: StepBounds,
    /// The angular coordinates (rad).
    pub angular: StepBounds,
}

impl TaskBounds {
    /// The bounds for a period of `period_s` from velocities, accelerations and jerks per second
    /// (`[linear, angular]` each).
    pub fn per_period(period_s: f64, velocity: [f64; 2], acceleration: [f64; 2], jerk: [f64; 2]) -> Self {
        let t = period_s;
        let of =
            |i: usize| StepBounds { step: velocity[i] * t, change: acceleration[i] * t * t, jerk: jerk[i] * t * t * t };
        Self { linear: of(0), angular: of(1) }
    }
}

/// [`approach`]'s search ends when the bracket is this share of its first width: the change it
/// picks is then within `2e-6 j` of the largest one that does not pass the goal (the short
/// landing this leaves is within what step 1 passes through).
const RESOLUTION: f64 = 1e-6;
/// The most evaluations of the brake the search makes (each a [`brake::stop_range`]).
const SEARCH_STEPS: usize = 40;
/// A motion is along the gap when its part across it is below this share of it.
const ALONG: f64 = 1e-9;

/// The target's state between periods: its last step, that step's change, the goal it had.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SmoothTarget<T, const M: usize> {
    bounds: TaskBounds,
    rotation_rows: usize,
    step: Vector<M>,
    change: Vector<M>,
    /// The previous goal, prepared (`None`: restarted; the goal is taken to be at rest).
    goal: Option<(Vector<M>, T)>,
    /// Each group's direction while on a straight approach (step 2 of the module docs).
    lines: [Option<Vector<M>>; 2],
    /// Each coordinate's share of its group's bounds while it approaches a goal at rest apart
    /// (step 3 of the module docs; 0: not on such an approach). It only grows while the goal
    /// stays, so the brake one period planned is within the next period's bounds too.
    shares: Vector<M>,
}

/// What one period gave.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Next<T, const M: usize> {
    /// The new target.
    pub p: Vector<M>,
    /// The new target, prepared.
    pub prepared: T,
    /// Whether the target is not the goal (a group did not pass through).
    pub limited: bool,
}

impl<T: Copy, const M: usize> SmoothTarget<T, M> {
    /// A target at rest with `bounds`; the last `rotation_rows` coordinates are angular.
    pub fn new(bounds: TaskBounds, rotation_rows: usize) -> Self {
        Self {
            bounds,
            rotation_rows: rotation_rows.min(M),
            step: Vector::zeros(),
            change: Vector::zeros(),
            goal: None,
            lines: [None; 2],
            shares: Vector::zeros(),
        }
    }

    /// Put the target at rest and forget the goal (after a hold: the cycle restarts the target
    /// where the reference stands).
    pub fn restart(&mut self) {
        self.step = Vector::zeros();
        self.change = Vector::zeros();
        self.goal = None;
        self.lines = [None; 2];
        self.shares = Vector::zeros();
    }

    /// Whether the target is at rest with no goal (new, or [`SmoothTarget::restart`]ed): every
    /// period sets the goal, and only a restart clears it, with the motion.
    pub fn restarted(&self) -> bool {
        self.goal.is_none()
    }

    /// One period: from the target `p` (`p_prepared`) toward `goal`, which moves by
    /// `goal_step` a period (as the setpoint stream tells it; `None`: by its change since the
    /// last period).
    pub fn next<K, const N: usize>(
        &mut self,
        kin: &K,
        p: &Vector<M>,
        p_prepared: &T,
        goal: &Vector<M>,
        goal_step: Option<&Vector<M>>,
    ) -> Next<T, M>
    where
        K: Kinematics<N, M, Target = T> + ?Sized,
    {
        let goal_prepared = kin.target(goal);
        let gap = if p == goal { Vector::zeros() } else { kin.target_delta(p_prepared, &goal_prepared) };
        let goal_step = match (goal_step, &self.goal) {
            (Some(step), _) => *step,
            (None, None) => Vector::zeros(),
            (None, Some((g, _))) if g == goal => Vector::zeros(),
            // On the goal last period: its step is the gap, bit for bit.
            (None, Some((g, _))) if g == p => gap,
            (None, Some((_, g))) => kin.target_delta(g, &goal_prepared),
        };
        if !gap.iter().chain(goal_step.iter()).all(|v| v.is_finite()) {
            // Goals are checked before they get here; were one not, the target holds.
            self.restart();
            return Next { p: *p, prepared: *p_prepared, limited: true };
        }
        let linear = M - self.rotation_rows;
        let mut step = gap;
        let mut limited = false;
        let groups = [(0..linear, self.bounds.linear), (linear..M, self.bounds.angular)];
        for ((rows, b), line) in groups.into_iter().zip(self.lines.iter_mut()) {
            if rows.is_empty() {
                continue;
            }
            let g = Group { gap: &gap, goal_step: &goal_step, step: &self.step, change: &self.change, rows };
            limited |= g.next(&b, line, &mut self.shares, &mut step);
        }
        self.change = step - self.step;
        self.step = step;
        self.goal = Some((*goal, goal_prepared));
        if limited {
            let p_next = kin.target_step(p_prepared, &step);
            Next { p: p_next, prepared: kin.target(&p_next), limited }
        } else {
            Next { p: *goal, prepared: goal_prepared, limited }
        }
    }
}

/// One group's rows of the gap, the goal's step and the target's motion.
struct Group<'a, const M: usize> {
    gap: &'a Vector<M>,
    goal_step: &'a Vector<M>,
    step: &'a Vector<M>,
    change: &'a Vector<M>,
    rows: core::ops::Range<usize>,
}

fn norm_of(rows: &core::ops::Range<usize>, f: impl Fn(usize) -> f64) -> f64 {
    sqrt(rows.clone().map(|i| f(i) * f(i)).sum::<f64>())
}

impl<const M: usize> Group<'_, M> {
    /// Write the group's new step into `out`'s rows; whether it is not the gap.
    fn next(&self, b: &StepBounds, line: &mut Option<Vector<M>>, shares: &mut Vector<M>, out: &mut Vector<M>) -> bool {
        if self.passes(b) {
            *line = None;
            self.rows.clone().for_each(|i| shares[i] = 0.0);
            return false;
        }
        if self.straight(b, line, out) {
            self.rows.clone().for_each(|i| shares[i] = 0.0);
        } else {
            self.each_coordinate(b, shares, out);
        }
        true
    }

    /// Step 3 of the module docs. Each coordinate's bounds are the group's scaled by its share of
    /// the gap's direction, so the group heads for the goal rather than along a diagonal of
    /// the box, but never below the share its own motion and the goal's step need: within them
    /// the coordinate can go on, or stop. Toward a goal at rest a share never shrinks (`shares`):
    /// were it to follow the gap's direction as it turns, a coordinate whose brake the last
    /// period planned could lose the bounds for it, and the target would circle the goal.
    fn each_coordinate(&self, b: &StepBounds, shares: &mut Vector<M>, out: &mut Vector<M>) {
        let distance = self.norm(|i| self.gap[i]);
        let at_rest = self.rows.clone().all(|i| self.goal_step[i] == 0.0);
        for i in self.rows.clone() {
            let (g, dg, d, c) = (self.gap[i], self.goal_step[i], self.step[i], self.change[i]);
            let direction = if distance > 0.0 { g.abs() / distance } else { 1.0 };
            let motion = (d.abs() / b.step).max(c.abs() / b.change).max(dg.abs() / b.step);
            let kept = if at_rest { shares[i] } else { 0.0 };
            let share = direction.max(motion).max(kept).min(1.0);
            shares[i] = if share.is_nan() { 0.0 } else { share };
            let bi = if share.is_nan() || share <= 0.0 {
                *b
            } else {
                StepBounds { step: b.step * share, change: b.change * share, jerk: b.jerk * share }
            };
            // A coordinate whose own plan passes takes its gap (the others approach).
            out[i] = if passes_1d(g, dg, d, c, b) { g } else { d + approach(g, dg, d, c, &bi) };
        }
    }

    fn norm(&self, f: impl Fn(usize) -> f64) -> f64 {
        norm_of(&self.rows, f)
    }

    /// Step 1 of the module docs: the gap this period, the goal's step the next, all within the
    /// bounds.
    fn passes(&self, b: &StepBounds) -> bool {
        let (g, dg, d, c) = (self.gap, self.goal_step, self.step, self.change);
        let c1 = |i: usize| g[i] - d[i];
        let c2 = |i: usize| dg[i] - g[i];
        let c1_norm = self.norm(c1);
        let c2_norm = self.norm(c2);
        let release_of = |x: f64| if x > 0.0 { release(x, b.jerk) / x } else { 0.0 };
        let (r1, r2) = (release_of(c1_norm), release_of(c2_norm));
        // The plan's second period is the next one's first: rounding must not refuse it then.
        let tolerance = ALONG * b.step.min(b.change).min(b.jerk);
        let plan = Plan {
            steps: [self.norm(|i| g[i]), self.norm(|i| dg[i])],
            changes: [c1_norm, c2_norm],
            jerks: [self.norm(|i| c1(i) - c[i]), self.norm(|i| c2(i) - c1(i))],
            releases: [self.norm(|i| g[i] + r1 * c1(i)), self.norm(|i| dg[i] + r2 * c2(i))],
        };
        plan.fits(b, tolerance)
    }

    /// Step 2 of the module docs, when it applies: the approach along the gap. `line` is the
    /// group's direction of such an approach (its rows; `None`: not on one). It is taken from the
    /// gap when the approach starts, and kept while the goal stays where it is: near the goal the
    /// gap's own direction is mostly rounding.
    fn straight(&self, b: &StepBounds, line: &mut Option<Vector<M>>, out: &mut Vector<M>) -> bool {
        let (g, dg, d, c) = (self.gap, self.goal_step, self.step, self.change);
        if self.rows.clone().any(|i| dg[i] != 0.0) {
            *line = None;
            return false;
        }
        let along = |v: &Vector<M>, u: &Vector<M>| self.rows.clone().map(|i| v[i] * u[i]).sum::<f64>();
        let across = |v: &Vector<M>, a: f64, u: &Vector<M>| self.norm(|i| v[i] - a * u[i]);
        // The part of the motion across the line is dropped: a share `ALONG` of the smallest
        // bound, kept out of the approach's jerk bound below.
        let tolerance = ALONG * b.step.min(b.change).min(b.jerk);
        let u = match line {
            Some(u) => *u,
            None => {
                // Along the gap; on the goal already, along the motion.
                let (distance, motion) = (self.norm(|i| g[i]), self.norm(|i| d[i]));
                let (v, length) = if distance > 0.0 { (g, distance) } else { (d, motion) };
                if length.is_nan() || length <= 0.0 {
                    return false;
                }
                let mut u = Vector::<M>::zeros();
                for i in self.rows.clone() {
                    u[i] = v[i] / length;
                }
                u
            }
        };
        let (d_a, c_a) = (along(d, &u), along(c, &u));
        if across(d, d_a, &u) > tolerance || across(c, c_a, &u) > tolerance {
            *line = None;
            return false;
        }
        // A motion at its bound projects onto the line with rounding: within the tolerance of
        // it is on, and clamped.
        let within = |x: f64, bound: f64| x.abs() <= bound + tolerance;
        if !within(d_a, b.step) || !within(c_a, b.change) || !within(d_a + release(c_a, b.jerk), b.step) {
            *line = None;
            return false;
        }
        let (d_a, c_a) = (d_a.clamp(-b.step, b.step), c_a.clamp(-b.change, b.change));
        // What the projection and the clamps moved (each at most the tolerance) comes out of the
        // jerk bound.
        let inner = StepBounds { jerk: b.jerk - 4.0 * tolerance, ..*b };
        let c_next = approach(along(g, &u), 0.0, d_a, c_a, &inner);
        for i in self.rows.clone() {
            out[i] = (d_a + c_next) * u[i];
        }
        *line = Some(u);
        true
    }
}

/// Step 1's two-period plan (the gap this period, the goal's step the next), as the sizes of
/// its two steps, their changes, the changes' changes and the release steps ([`release`]).
struct Plan {
    steps: [f64; 2],
    changes: [f64; 2],
    jerks: [f64; 2],
    releases: [f64; 2],
}

impl Plan {
    /// Whether every size is within its bound of `b`, to `tolerance`.
    fn fits(&self, b: &StepBounds, tolerance: f64) -> bool {
        let within = |sizes: &[f64; 2], bound: f64| sizes.iter().all(|&x| x <= bound + tolerance);
        within(&self.steps, b.step)
            && within(&self.changes, b.change)
            && within(&self.jerks, b.jerk)
            && within(&self.releases, b.step)
    }
}

/// [`Group::passes`] for one coordinate, within the bounds exactly.
fn passes_1d(g: f64, dg: f64, d: f64, c: f64, b: &StepBounds) -> bool {
    let (c1, c2) = (g - d, dg - g);
    let plan = Plan {
        steps: [g.abs(), dg.abs()],
        changes: [c1.abs(), c2.abs()],
        jerks: [(c1 - c).abs(), (c2 - c1).abs()],
        releases: [(g + release(c1, b.jerk)).abs(), (dg + release(c2, b.jerk)).abs()],
    };
    plan.fits(b, 0.0)
}

/// One coordinate's next change of step: the coordinate is `gap` short of its goal, which moves
/// by `goal_step` a period; its last step is `d` and that step's change `c`. See the module docs.
pub fn approach(gap: f64, goal_step: f64, d: f64, c: f64, b: &StepBounds) -> f64 {
    let (v, a, j) = (b.step, b.change, b.jerk);
    let lo = (c - j).max(-a).max(release_inverse(-v - d, j));
    let hi = (c + j).min(a).min(release_inverse(v - d, j));
    if lo.is_nan() || hi.is_nan() || lo > hi {
        // Outside the bounds (rounding at their edge): the brake keeps them.
        return brake_change(d, c, b);
    }
    // The side of the goal the coordinate must not pass.
    let s = if gap > 0.0 {
        1.0
    } else if gap < 0.0 || d - goal_step > 0.0 {
        -1.0
    } else {
        1.0
    };
    // How far past the goal (> 0) the brake relative to the goal ends after the change `x`.
    let past = |x: f64| {
        let offset = d + x - gap;
        let (low, high) = brake::stop_range(d + x - goal_step, x, b);
        s * (offset + if s > 0.0 { high } else { low })
    };
    let (mut ok, mut bad) = if s > 0.0 { (lo, hi) } else { (hi, lo) };
    let mut f_bad = past(bad);
    if f_bad <= 0.0 {
        return bad;
    }
    let width = (bad - ok).abs() * RESOLUTION;
    // Warm start: the last change (the jerk 0) is where an approach riding its brake was.
    let warm = (c - ok) * (bad - c) > 0.0;
    let f_c = if warm { past(c) } else { f64::INFINITY };
    let mut f_ok = if f_c <= 0.0 {
        ok = c;
        f_c
    } else {
        if warm {
            (bad, f_bad) = (c, f_c);
        }
        past(ok)
    };
    if f_ok > 0.0 {
        return ok;
    }
    // The largest change that does not pass: regula falsi with the Illinois step (the side kept
    // twice has its value halved), bracketing all along; a bisection step when it stalls.
    let mut kept = 0i8;
    for _ in 0..SEARCH_STEPS {
        if (bad - ok).abs() <= width {
            break;
        }
        let mut x = ok - f_ok * (bad - ok) / (f_bad - f_ok);
        if !(x.is_finite() && (x - ok) * (bad - x) > 0.0) {
            x = 0.5 * (ok + bad);
        }
        let fx = past(x);
        if fx <= 0.0 {
            (ok, f_ok) = (x, fx);
            if kept == 1 {
                f_bad *= 0.5;
            }
            kept = 1;
        } else {
            (bad, f_bad) = (x, fx);
            if kept == -1 {
                f_ok *= 0.5;
            }
            kept = -1;
        }
    }
    ok
}

impl<T, const M: usize> SmoothTarget<T, M> {
    /// Save the motion and the goal (its prepared form is made again on restore).
    pub fn save(&self, w: &mut Words<'_>) {
        self.step.save(w);
        self.change.save(w);
        w.put_option(self.goal.as_ref().map(|(g, _)| g), |w, g| g.save(w));
        for line in &self.lines {
            w.put_option(line.as_ref(), |w, u| u.save(w));
        }
        self.shares.save(w);
    }

    /// Restore what [`SmoothTarget::save`] wrote; `prepare` makes a goal's prepared form.
    pub fn restore(&mut self, r: &mut Reader<'_>, prepare: impl FnOnce(&Vector<M>) -> T) -> Result<(), SnapshotError> {
        self.step.restore(r)?;
        self.change.restore(r)?;
        let goal = r.take_option(|r| {
            let mut g = Vector::<M>::zeros();
            g.restore(r).map(|()| g)
        })?;
        self.goal = goal.map(|g| (g, prepare(&g)));
        for line in &mut self.lines {
            *line = r.take_option(|r| {
                let mut u = Vector::<M>::zeros();
                u.restore(r).map(|()| u)
            })?;
        }
        self.shares.restore(r)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planar::Planar;
    use proptest::prelude::*;

    fn bounds(v: f64, a: f64, j: f64) -> StepBounds {
        let t = 1e-3;
        StepBounds { step: v * t, change: a * t * t, jerk: j * t * t * t }
    }

    /// A planar target at rest, both groups with the bounds `b`.
    fn planar_target(b: StepBounds) -> SmoothTarget<Vector<2>, 2> {
        SmoothTarget::new(TaskBounds { linear: b, angular: b }, 0)
    }

    /// One coordinate from rest at 0 to rest at `goal`: the periods it takes and the states.
    fn rest_to_rest(goal: f64, b: &StepBounds) -> (usize, f64, f64) {
        let (mut x, mut d, mut c) = (0.0f64, 0.0f64, 0.0f64);
        let mut passed = 0.0f64;
        for k in 0..100_000 {
            let gap = goal - x;
            if gap.abs() <= 1e-15 && d == 0.0 && c == 0.0 {
                return (k, passed, x);
            }
            let c1 = if gap.abs() <= b.step && (gap - d).abs() <= b.change && (gap - d - c).abs() <= b.jerk {
                // passes through, as the group does
                let c2 = -gap;
                if c2.abs() <= b.change && (c2 - (gap - d)).abs() <= b.jerk {
                    gap - d
                } else {
                    approach(gap, 0.0, d, c, b)
                }
            } else {
                approach(gap, 0.0, d, c, b)
            };
            assert!((c1 - c).abs() <= b.jerk * (1.0 + 1e-12), "jerk at {k}");
            assert!(c1.abs() <= b.change * (1.0 + 1e-12), "acceleration at {k}");
            c = c1;
            d += c;
            assert!(d.abs() <= b.step * (1.0 + 1e-12), "velocity at {k}");
            x += d;
            passed = passed.max((x - goal) * goal.signum());
        }
        panic!("no arrival at {goal}: at {x}, step {d}, change {c}");
    }

    /// Each group's bounds per period: velocity · T, acceleration · T², jerk · T³.
    #[test]
    fn the_bounds_per_period_are_the_rates_times_powers_of_the_period() {
        let t = 2e-3;
        let b = TaskBounds::per_period(t, [1.7, 2.5], [13.0, 25.0], [6500.0, 12_500.0]);
        assert_eq!(b.linear, StepBounds { step: 1.7 * t, change: 13.0 * t * t, jerk: 6500.0 * t * t * t });
        assert_eq!(b.angular, StepBounds { step: 2.5 * t, change: 25.0 * t * t, jerk: 12_500.0 * t * t * t });
    }

    /// A period keeps the goal and the motion (the step taken and its change from the last);
    /// a restart puts the target at rest and forgets the goal, the lines and the shares.
    #[test]
    fn a_period_keeps_the_motion_and_a_restart_forgets_it() {
        let arm = Planar::new([1.0; 4]);
        let b = bounds(1.0, 10.0, 5000.0);
        let mut t = planar_target(b);
        assert!(t.restarted());
        let (p, goal) = (Vector::<2>::new(1.0, 2.0), Vector::<2>::new(1.3, 1.6));
        // Moving across the gap (step 3 of the module docs).
        t.step = Vector::<2>::new(0.0, 0.5 * b.step);
        t.goal = Some((goal, goal));
        let before = t.step;
        let next = t.next::<_, 4>(&arm, &p, &p, &goal, Some(&Vector::<2>::zeros()));
        assert!(next.limited && !t.restarted());
        assert_eq!(next.p, p + t.step);
        assert_eq!(t.change, t.step - before);
        assert!(t.shares.iter().all(|s| *s > 0.0), "{}", t.shares);
        t.lines = [Some(Vector::<2>::new(0.6, 0.8)); 2];
        t.restart();
        assert!(t.restarted());
        let zero = Vector::<2>::zeros();
        assert_eq!((t.step, t.change, t.lines, t.shares), (zero, zero, [None; 2], zero));
    }

    /// A target saved mid-approach (shares kept, lines set) and restored into a fresh one is
    /// the same and goes on bit for bit (mutations: `save` as `()`, `restore` as `Ok(())`).
    #[test]
    fn a_restored_target_goes_on_as_the_saved_one() {
        let arm = Planar::new([1.0; 4]);
        let b = bounds(1.0, 10.0, 5000.0);
        let fresh = || planar_target(b);
        let (mut t, goal) = (fresh(), Vector::<2>::new(1.3, 1.6));
        let mut p = Vector::<2>::new(1.0, 2.0);
        t.step = Vector::<2>::new(0.0, 0.5 * b.step);
        for _ in 0..20 {
            p = t.next::<_, 4>(&arm, &p, &p, &goal, None).p;
        }
        t.lines[1] = Some(Vector::<2>::new(0.6, 0.8));
        assert!(t.shares.iter().all(|s| *s > 0.0) && t.goal.is_some(), "{}", t.shares);
        let mut buf = [0u64; 64];
        let mut w = Words::new(&mut buf);
        t.save(&mut w);
        let n = w.len();
        let mut back = fresh();
        back.restore(&mut Reader::new(&buf[..n]), |g| *g).expect("restored");
        assert_eq!(back, t);
        let mut q = p;
        for k in 0..50 {
            let (a, c) = (t.next::<_, 4>(&arm, &p, &p, &goal, None), back.next::<_, 4>(&arm, &q, &q, &goal, None));
            assert_eq!(a, c, "{k}");
            (p, q) = (a.p, c.p);
        }
    }

    /// Where the acceleration bound is many jerk bounds, the release step (what the change
    /// still adds while the jerk brings it to 0) is what binds: a goal 0.995 of the velocity
    /// bound ahead, moving at the bound, with the target's change at half its bound, has each
    /// step of the plan within the bounds but its release steps beyond. The target does not
    /// pass through, as a group or as a coordinate (mutations: the release terms of
    /// `Group::passes` and `passes_1d`). The first period's release alone never refuses: with
    /// the jerk within its bound the second's is at least as large (`release(c + j) = c +
    /// release(c)`), which `.config/mutants.toml` says.
    #[test]
    fn a_pass_through_whose_release_step_is_too_fast_is_refused() {
        let arm = Planar::new([1.0; 4]);
        let b = StepBounds { step: 1e-3, change: 1e-5, jerk: 1e-6 };
        let mut t = planar_target(b);
        let (g, c) = (0.995e-3, 5e-6);
        (t.step, t.change) = (Vector::<2>::new(g - c, 0.0), Vector::<2>::new(c, 0.0));
        let goal = Vector::<2>::new(1.0, 2.0);
        let p = goal - Vector::<2>::new(g, 0.0);
        let goal_step = Vector::<2>::new(g + c, 0.0);
        assert!(release(c, b.jerk) > 1.0001 * (b.step - g), "the release step is beyond the bound");
        let next = t.next::<_, 4>(&arm, &p, &p, &goal, Some(&goal_step));
        assert!(next.limited && next.p[0] < goal[0], "{}", next.p - goal);
        // The first period's release step within the bound, the second's beyond: the goal
        // 0.9895 of the bound ahead, the target's change rising by half a jerk bound to the
        // goal's step (mutations: the second release terms).
        let mut t = planar_target(b);
        let g = 0.9895e-3;
        (t.step, t.change) = (Vector::<2>::new(g - c, 0.0), Vector::<2>::new(c, 0.0));
        let p = goal - Vector::<2>::new(g, 0.0);
        let goal_step = Vector::<2>::new(g + c + 0.5 * b.jerk, 0.0);
        assert!(g + release(c, b.jerk) <= b.step && goal_step[0] + release(c + 0.5 * b.jerk, b.jerk) > 1.005 * b.step);
        let next = t.next::<_, 4>(&arm, &p, &p, &goal, Some(&goal_step));
        assert!(next.limited && next.p[0] < goal[0], "{}", next.p - goal);
    }

    /// Decelerating toward a goal near the velocity bound, the release step (what the falling
    /// change still takes off) is below the step: the plan passes, as a group and, beside a
    /// coordinate far from its goal, as a coordinate alone (mutation: the first release's `+`
    /// as `-`, which counts it as speed).
    #[test]
    fn a_decelerating_pass_through_is_taken() {
        let arm = Planar::new([1.0; 4]);
        let b = StepBounds { step: 1e-3, change: 1e-5, jerk: 1e-6 };
        let (g, c) = (0.995e-3, -5e-6);
        let goal = Vector::<2>::new(1.0, 2.0);
        let goal_step = Vector::<2>::new(g + c, 0.0);
        for far in [0.0, 0.05] {
            let mut t = planar_target(b);
            (t.step, t.change) = (Vector::<2>::new(g - c, 0.0), Vector::<2>::new(c, 0.0));
            let p = goal - Vector::<2>::new(g, far);
            let next = t.next::<_, 4>(&arm, &p, &p, &goal, Some(&goal_step));
            assert_eq!(next.limited, far > 0.0);
            assert!((next.p[0] - goal[0]).abs() <= 1e-15, "{far}: {}", next.p - goal);
        }
    }

    /// `approach` from states outside the bounds (a foreign or rounded state): beyond the
    /// velocity bound the brake keeps them (mutation: `||` as `&&`); exactly on its goal but
    /// moving, a coordinate brakes as hard as the jerk bound allows, also when the goal is
    /// faster (mutation: `d - goal_step` as `+`, which then speeds it up).
    #[test]
    fn approach_brakes_outside_the_bounds_and_on_the_goal_keeps_up_with_it() {
        let b = bounds(1.0, 10.0, 5000.0);
        for d in [1.5 * b.step, -1.5 * b.step] {
            assert_eq!(approach(0.01, 0.0, d, 0.0, &b), brake_change(d, 0.0, &b), "{d}");
        }
        // On the goal, still moving: it brakes at the jerk bound, whatever the goal's speed.
        assert_eq!(approach(0.0, 0.5 * b.step, 0.2 * b.step, 0.0, &b), -b.jerk);
        assert_eq!(approach(0.0, -0.5 * b.step, -0.2 * b.step, 0.0, &b), b.jerk);
    }

    /// A motion along the gap whose release step is beyond the velocity bound is not taken on
    /// the straight line (mutation: the release step's `+` in `Group::straight`), and a target
    /// on a goal at rest, moving with a change across its step, brakes with the whole bounds
    /// (mutation: `distance > 0` as `>=`, which leaves it its motion's share).
    #[test]
    fn straight_refuses_a_release_beyond_the_bound_and_on_the_goal_the_brake_has_its_bounds() {
        let arm = Planar::new([1.0; 4]);
        let b = StepBounds { step: 1e-3, change: 1e-5, jerk: 1e-6 };
        let mut t = planar_target(b);
        let u = Vector::<2>::new(0.6, 0.8);
        (t.step, t.change) = (u * 0.999e-3, u * 5e-6);
        let goal = Vector::<2>::new(1.0, 2.0);
        let p = goal - u * 0.05;
        t.next::<_, 4>(&arm, &p, &p, &goal, Some(&Vector::<2>::zeros()));
        assert_eq!(t.lines[0], None);
        let b = bounds(0.5, 13.0, 6500.0);
        let mut t = planar_target(b);
        (t.step, t.change, t.goal) = (Vector::<2>::new(0.3e-3, 0.0), Vector::<2>::new(0.0, 5e-6), Some((goal, goal)));
        let c0 = t.change;
        t.next::<_, 4>(&arm, &goal, &goal, &goal, Some(&Vector::<2>::zeros()));
        // x brakes at the whole jerk bound (with its motion's share, 0.6 of it).
        assert!((t.change[0] - c0[0] + b.jerk).abs() <= 1e-9 * b.jerk, "{}", t.change[0] - c0[0]);
    }

    /// A target at rest `offset` from a planar goal that moves by `v` a period from `start`, its
    /// step inferred (`goal_step` `None`, as the triggered controller has it), for 3000
    /// periods, each within √2 times the bounds `b`: the period it first stands on the goal,
    /// the periods each coordinate first comes within 1 nm of the goal's, how far it strays
    /// after, the last period it is off, and whether the last period was limited.
    fn catch_up(b: &StepBounds, v: Vector<2>, offset: Vector<2>) -> (Option<usize>, [usize; 2], f64, usize, bool) {
        let arm = Planar::new([1.0; 4]);
        let start = Vector::<2>::new(1.0, 2.0);
        let within = |x: f64, bound: f64| x <= bound * core::f64::consts::SQRT_2 * (1.0 + 1e-9);
        let mut t = planar_target(*b);
        let mut p = start + offset;
        let (mut caught, mut first, mut off, mut last_off, mut limited) = (None, [0; 2], 0.0f64, 0, true);
        for k in 0..3000 {
            let goal = start + v * k as f64;
            let (d0, c0) = (t.step, t.change);
            let next = t.next::<_, 4>(&arm, &p, &p, &goal, None);
            let step = next.p - p;
            assert!(within(step.norm(), b.step) && within((step - d0).norm(), b.change), "{k}: {step}");
            assert!(within((step - d0 - c0).norm(), b.jerk), "{k}: jerk");
            p = next.p;
            for i in 0..2 {
                if first[i] == 0 && (p[i] - goal[i]).abs() < 1e-9 {
                    first[i] = k;
                }
            }
            match caught {
                None if p == goal => caught = Some(k),
                Some(_) if p != goal => (off, last_off) = (off.max((p - goal).norm()), k),
                _ => {}
            }
            limited = next.limited;
        }
        (caught, first, off, last_off, limited)
    }

    /// A goal moving within the bounds, its step inferred from the goals, is followed bit for
    /// bit from on it; from behind or beside it, at rest, the target catches it up, heading for
    /// it (both coordinates arrive together), and then stays on it after a wobble of a few
    /// periods.
    #[test]
    fn a_moving_goal_is_caught_up_and_followed_its_step_inferred() {
        let arm = Planar::new([1.0; 4]);
        let b = bounds(1.0, 10.0, 5000.0);
        let v = Vector::<2>::new(0.6, -0.3) * b.step;
        let start = Vector::<2>::new(1.0, 2.0);
        // On the goal, moving with it.
        let mut t = planar_target(b);
        (t.step, t.goal) = (v, Some((start, start)));
        let mut p = start;
        for k in 1..100 {
            let goal = start + v * k as f64;
            let next = t.next::<_, 4>(&arm, &p, &p, &goal, None);
            assert!(!next.limited, "{k}");
            assert_eq!(next.p, goal);
            p = next.p;
        }
        // From 2.2 cm behind. Measured: on it at period 233, both coordinates then (heading
        // along the box's diagonal, y would arrive at 106 and x at 193); off it for 3 periods
        // after by at most 5.3 µm (1.06 jerk bounds: the plan that passed through looks two
        // periods ahead, and the third's jerk did not fit).
        let (caught, first, off, last_off, limited) = catch_up(&b, v, Vector::<2>::new(-0.02, 0.01));
        assert!(caught.is_some_and(|k| (200..270).contains(&k)), "{caught:?}");
        assert!(first[0].abs_diff(first[1]) <= 3, "{first:?}");
        assert!(off <= 3.0 * b.jerk && last_off < 400 && !limited, "off by {off:e} until {last_off}");
        // From 2 cm beside a track along x: x must first match the goal's speed, its share of
        // the bounds being the goal's step's (the gap's direction is across). Measured: on it
        // at period 235 (267 were x's share the gap's direction alone), x within 1 nm at 204
        // and y at 208, and on it for good.
        let along_x = Vector::<2>::new(0.6 * b.step, 0.0);
        let (caught, first, off, _, limited) = catch_up(&b, along_x, Vector::<2>::new(0.0, 0.02));
        assert!(caught.is_some_and(|k| (225..=245).contains(&k)), "{caught:?}");
        assert!(first[0].abs_diff(first[1]) <= 10 && off == 0.0 && !limited, "{first:?}, off by {off:e}");
    }

    #[test]
    fn a_rest_to_rest_move_arrives_without_overshoot() {
        let b = bounds(1.7, 13.0, 6500.0);
        for goal in [0.1, -0.5, 0.02, 1e-6, 3.0] {
            let (periods, passed, x) = rest_to_rest(goal, &b);
            assert!(passed <= 1e-12, "{goal}: passed by {passed}");
            assert!((x - goal).abs() < 1e-12, "{goal}: at {x}");
            assert!(periods > 0, "{goal}");
        }
    }

    #[test]
    fn unbounded_limits_pass_through_bit_for_bit() {
        let arm = Planar::new([1.0; 4]);
        let inf = StepBounds { step: f64::INFINITY, change: f64::INFINITY, jerk: f64::INFINITY };
        let mut t = planar_target(inf);
        let mut p = Vector::<2>::new(1.0, 2.0);
        for k in 0..50 {
            let goal = Vector::<2>::new(1.0 + 0.37 * k as f64, 2.0 - (k as f64).sin());
            let n = Kinematics::<4, 2>::target(&arm, &p);
            let next = t.next::<_, 4>(&arm, &p, &n, &goal, None);
            assert!(!next.limited);
            assert_eq!(next.p, goal);
            p = next.p;
        }
    }

    #[test]
    fn a_far_goal_is_approached_along_the_straight_line_within_the_norm_bounds() {
        let arm = Planar::new([1.0; 4]);
        let b = bounds(1.0, 10.0, 5000.0);
        let mut t = planar_target(b);
        let start = Vector::<2>::new(1.0, 2.0);
        let goal = Vector::<2>::new(1.3, 1.6);
        let mut p = start;
        let (mut d, mut c) = (Vector::<2>::zeros(), Vector::<2>::zeros());
        for k in 0..2000 {
            let next = t.next::<_, 4>(&arm, &p, &p, &goal, None);
            let d1 = next.p - p;
            let c1 = d1 - d;
            assert!(d1.norm() <= b.step * (1.0 + 1e-9), "{k}: velocity");
            assert!(
                c1.norm() <= b.change * (1.0 + 1e-9),
                "{k}: acceleration {} {} d1 {d1} d {d} limited {}",
                c1.norm(),
                b.change,
                next.limited
            );
            assert!(
                (c1 - c).norm() <= b.jerk * (1.0 + 1e-9),
                "{k}: jerk {:e} > {:e}, limited {}",
                (c1 - c).norm(),
                b.jerk,
                next.limited
            );
            // on the line from start to goal, never past the goal
            let u = (goal - start).normalize();
            let off = next.p - start;
            assert!((off - u * off.dot(&u)).norm() < 1e-12, "{k}: off the line by {}", (off - u * off.dot(&u)).norm());
            assert!(off.dot(&u) <= (goal - start).norm() + 1e-12, "{k}: past the goal");
            (p, d, c) = (next.p, d1, c1);
            if !next.limited && d == Vector::<2>::zeros() {
                assert_eq!(p, goal);
                // 0.5 m at 1 m/s, 10 m/s², 5000 m/s³: about 0.6 s
                assert!((550..700).contains(&k), "arrived after {k} periods");
                return;
            }
        }
        panic!("not arrived: {p}");
    }

    /// A planar target moving with step `d` and change `c` (per period), `gap` short of a goal
    /// at rest, under the Panda job's task bounds: the periods until it stands on the goal, each
    /// within √2 times the bounds (step 3 of the module docs).
    fn settles(gap: Vector<2>, d: Vector<2>, c: Vector<2>) -> Option<usize> {
        let arm = Planar::new([1.0; 4]);
        let b = bounds(0.5, 13.0, 6500.0);
        let mut t = planar_target(b);
        let goal = Vector::<2>::new(0.13, 0.58);
        let mut p = goal - gap;
        (t.step, t.change, t.goal) = (d, c, Some((goal, goal)));
        let still = Vector::<2>::zeros();
        let within = |x: f64, bound: f64| x <= bound * core::f64::consts::SQRT_2 * (1.0 + 1e-9);
        for k in 0..5000 {
            let (d0, c0) = (t.step, t.change);
            let next = t.next::<_, 4>(&arm, &p, &p, &goal, Some(&still));
            let step = next.p - p;
            assert!(within(step.norm(), b.step) && within((step - d0).norm(), b.change), "{k}: {step}");
            assert!(within((step - d0 - c0).norm(), b.jerk), "{k}: jerk");
            p = next.p;
            if !next.limited && t.step == still {
                return Some(k);
            }
        }
        None
    }

    /// Seen live (a Panda pose run under load, 2026-12-21): after the goal stopped, the target
    /// circled it at 0.13 mm and 27 mm/s, the coordinates' shares of the gap turning with it, so
    /// that neither coordinate ever had the bounds to brake.
    #[test]
    fn a_target_circling_a_goal_at_rest_settles_on_it() {
        let (r, v) = (1.28e-4, 0.027e-3);
        let centripetal = v * v / r;
        let k = settles(Vector::<2>::new(0.0, r), Vector::<2>::new(v, 0.0), Vector::<2>::new(0.0, centripetal));
        assert!(k.is_some_and(|k| k < 200), "{k:?}");
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(300))]
        /// From any motion within the bounds, a goal at rest in any direction is reached (the
        /// shares of each coordinate do not let a turning gap starve a coordinate's brake).
        #[test]
        fn a_goal_at_rest_is_reached_from_any_motion(
            gap in prop::array::uniform2(-1e-2f64..1e-2), v in prop::array::uniform2(-0.7f64..0.7),
            a in prop::array::uniform2(-0.7f64..0.7),
        ) {
            let b = bounds(0.5, 13.0, 6500.0);
            let d = Vector::<2>::new(v[0], v[1]) * b.step;
            // A change its release (the jerk-limited ramp to 0) leaves within the velocity bound.
            let c = Vector::<2>::from_fn(|i, _| {
                let c = a[i] * b.change;
                if (d[i] + release(c, b.jerk)).abs() <= b.step { c } else { 0.0 }
            });
            let k = settles(Vector::<2>::new(gap[0], gap[1]), d, c);
            prop_assert!(k.is_some(), "not settled from gap {gap:?}, step {d}, change {c}");
        }

        /// From any state within the bounds, toward any goal moving at a speed within them: every
        /// period within the bounds, and a goal at rest reached.
        #[test]
        fn any_approach_keeps_the_bounds_and_a_goal_at_rest_is_reached(
            gap in -0.5f64..0.5, v0 in -1.0f64..1.0, a0 in -1.0f64..1.0, goal_v in -0.8f64..0.8, moving in 0usize..300,
        ) {
            let b = bounds(1.7, 13.0, 6500.0);
            let mut d = v0 * b.step * 0.5;
            let mut c = a0 * b.change * 0.3;
            if (d + release(c, b.jerk)).abs() > b.step { c = 0.0; }
            let (mut x, mut goal) = (0.0f64, gap);
            let mut arrived = false;
            for k in 0..5000 {
                let dg = if k < moving { goal_v * b.step } else { 0.0 };
                goal += dg;
                let c1 = approach(goal - x, dg, d, c, &b);
                prop_assert!((c1 - c).abs() <= b.jerk * (1.0 + 1e-9));
                prop_assert!(c1.abs() <= b.change * (1.0 + 1e-9));
                c = c1;
                d += c;
                prop_assert!(d.abs() <= b.step * (1.0 + 1e-9));
                x += d;
                if k > moving && (goal - x).abs() < 1e-9 && d.abs() < 1e-9 {
                    arrived = true;
                    break;
                }
            }
            prop_assert!(arrived, "not arrived: gap {}, step {d}", goal - x);
        }
    }

    /// The smooth target's golden output ([`crate::golden`]): drawn episodes of a planar target
    /// and of the Panda's pose target, their goals jumping, moving within the bounds and beyond
    /// them, and resting, their steps given (a clocked stream) or inferred (triggered); and
    /// [`approach`] alone on drawn states, inside the bounds and at their edges. The digests
    /// sum each period's change of step over its jerk bound, so the searches' own paths
    /// (`approach`'s regula falsi lands within `2e-6 j` of the boundary) are pinned too.
    mod golden {
        use super::*;
        use crate::golden::{check, Digest, Draw};
        use crate::task::PoseTask;

        const GOLDEN: &str = include_str!("smooth_target.golden");
        const EPISODES: usize = 8;
        const PERIODS: usize = 400;

        /// One episode of a target of `kin` with `bounds` from `p0`: the goal's moves are `size`
        /// (linear, angular) at most; its step given when `given`.
        #[allow(clippy::too_many_arguments)]
        fn episode<K, const N: usize, const M: usize>(
            kin: &K,
            bounds: TaskBounds,
            rotation_rows: usize,
            p0: Vector<M>,
            size: [f64; 2],
            draw: &mut Draw,
            given: bool,
        ) -> std::vec::Vec<f64>
        where
            K: Kinematics<N, M>,
            K::Target: Copy,
        {
            let linear = M - rotation_rows;
            let group = |i: usize| if i < linear { (bounds.linear, size[0]) } else { (bounds.angular, size[1]) };
            let mut t = SmoothTarget::<K::Target, M>::new(bounds, rotation_rows);
            let (mut p, mut goal) = (p0, p0);
            let mut prepared = kin.target(&p);
            let mut v = Vector::<M>::zeros();
            let mut digest = std::vec![0.0; 2 * M + 3];
            for k in 0..PERIODS {
                if k == 0 || draw.chance(1.0 / 30.0) {
                    match draw.next() % 3 {
                        0 => {
                            goal = p + Vector::<M>::from_fn(|i, _| draw.uniform(-1.0, 1.0) * group(i).1);
                            v = Vector::zeros();
                        }
                        1 => v = Vector::<M>::from_fn(|i, _| draw.uniform(-1.3, 1.3) * group(i).0.step),
                        _ => v = Vector::zeros(),
                    }
                }
                goal += v;
                let next = t.next::<K, N>(kin, &p, &prepared, &goal, given.then_some(&v));
                (p, prepared) = (next.p, next.prepared);
                for i in 0..M {
                    digest[i] += p[i];
                }
                digest[M] += f64::from(u8::from(next.limited));
                digest[M + 1] += (0..M).map(|i| t.change[i] / group(i).0.jerk).sum::<f64>();
                digest[M + 2] += (0..M).map(|i| t.step[i] / group(i).0.step).sum::<f64>();
            }
            digest[M + 3..].copy_from_slice(p.as_slice());
            digest
        }

        /// `approach` on drawn states of one coordinate: the sums of its change over the jerk
        /// bound and of that squared.
        fn approaches(draw: &mut Draw) -> std::vec::Vec<f64> {
            let b = StepBounds { step: 1.7e-3, change: 13e-6, jerk: 6.5e-6 };
            let mut digest = std::vec![0.0; 2];
            for _ in 0..2000 {
                let gap = draw.uniform(-5.0, 5.0) * b.step * if draw.chance(0.3) { 1e-3 } else { 1.0 };
                let goal_step = if draw.chance(0.5) { draw.uniform(-1.2, 1.2) * b.step } else { 0.0 };
                let d = draw.uniform(-1.0, 1.0) * b.step;
                let c = draw.uniform(-1.0, 1.0) * b.change;
                let x = approach(gap, goal_step, d, c, &b) / b.jerk;
                digest[0] += x;
                digest[1] += x * x;
            }
            digest
        }

        fn digests() -> std::vec::Vec<Digest> {
            let planar = Planar::new([1.0; 4]);
            let pose = PoseTask { chain: crate::chain::panda() };
            let panda = TaskBounds { linear: bounds(1.7, 13.0, 6500.0), angular: bounds(2.5, 25.0, 12_500.0) };
            let slow = TaskBounds { linear: bounds(0.5, 13.0, 6500.0), angular: bounds(0.5, 13.0, 6500.0) };
            let mut out = std::vec::Vec::new();
            for kind in 0..4 {
                for e in 0..EPISODES {
                    let mut draw = Draw(0x57A7_0000 + (kind as u64) * 1000 + e as u64);
                    let given = e % 2 == 0;
                    let d = match kind {
                        0 => episode::<_, 4, 2>(
                            &planar,
                            panda,
                            0,
                            Vector::<2>::new(1.2, 2.1),
                            [0.05, 0.0],
                            &mut draw,
                            given,
                        ),
                        1 => episode::<_, 4, 2>(
                            &planar,
                            slow,
                            0,
                            Vector::<2>::new(0.4, 2.9),
                            [0.2, 0.0],
                            &mut draw,
                            given,
                        ),
                        2 => {
                            let p0 = Vector::<6>::from_column_slice(&[0.4, 0.1, 0.5, 2.0, 0.5, -0.3]);
                            episode::<_, 7, 6>(&pose, panda, 3, p0, [0.05, 0.3], &mut draw, given)
                        }
                        _ => approaches(&mut draw),
                    };
                    out.push((kind, e, d));
                }
            }
            out
        }

        #[test]
        fn the_smooth_target_does_what_it_did() {
            check("smooth_target::tests::golden", "src/smooth_target.golden", GOLDEN, &digests());
        }
    }
}
