//! The checks between the transport and the servos, each a small pure function so it can be
//! tested, property-tested and fuzzed on its own (`fuzz/`). The cycle ([`crate::cycle`]) runs
//! them in this order:
//!
//! 1. [`check_setpoint`]: a received setpoint is refused (code in [`setpoint_check`]) when its
//!    layout version or task dimension is wrong, a target entry is not finite, or the target
//!    lies outside the arm's reachable workspace. A refused setpoint changes nothing: the
//!    previous target is kept.
//! 2. [`limit_target`]: the target the resolver is given moves toward the accepted setpoint by
//!    at most `max_task_speed · T` per cycle, direction kept (`TARGET_LIMITED`). A jump is
//!    therefore never passed through: it becomes a straight approach at the maximum task
//!    speed. (We chose saturation over holding: a retargeted setpoint, or a stream resuming
//!    after a pause, is legitimate and must be reached smoothly; garbage is caught by step 1.)
//! 3. The resolver step.
//! 4. [`OutputLimits::limit`]: clamp to the hard joint limits (`POSITION_CLAMPED`), then scale
//!    the change from the previous reference as a whole so no joint moves more than
//!    `max_joint_velocity · T` (`VELOCITY_LIMITED`). In closed loop this is what keeps the
//!    reference continuous when the measured state is used as `q^k`.
//! 5. [`OutputLimits::guard`]: the last, independent check of the reference to be published —
//!    finite, inside the hard limits (or no farther outside than the previous reference, so a
//!    posture that starts outside may only move back in), and no joint moving more than
//!    `max_joint_velocity · T`. If it fails the previous reference is repeated and the
//!    guard-trip counter increments. Step 4 makes this unreachable in correct code; it is there
//!    for the code that is not.
//!
//! Joint coordinates are the published ones (for the planar arms the paper's absolute angles);
//! hard limits are on the relative angles `θ_i = q_i − q_{i−1}` as in the scenario's
//! `[limits]`, so clamping happens in `θ`, where the limit box is convex in `q`.
use rg_core::planar::{to_absolute, to_relative};
use rg_core::Vector;
use rg_ipc::messages::{setpoint_check, status};
use rg_ipc::{Setpoint, LAYOUT_VERSION};

/// The reachable workspace of a planar arm: an annulus about the base.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reach {
    /// Inner radius.
    pub r_min: f64,
    /// Outer radius.
    pub r_max: f64,
}

impl Reach {
    /// Whether `p` lies in the annulus (boundary included).
    pub fn contains(&self, p: &Vector<2>) -> bool {
        let r = p.norm();
        r <= self.r_max && r >= self.r_min
    }
}

/// Check a received setpoint of the planar task (M = 2): the target, or the
/// [`setpoint_check`] code that refuses it.
pub fn check_setpoint(sp: &Setpoint, reach: &Reach) -> Result<Vector<2>, u32> {
    if sp.layout_version != LAYOUT_VERSION {
        return Err(setpoint_check::WRONG_VERSION);
    }
    if sp.task_dim != 2 {
        return Err(setpoint_check::WRONG_DIMENSION);
    }
    if !(sp.target[0].is_finite() && sp.target[1].is_finite()) {
        return Err(setpoint_check::NON_FINITE);
    }
    let p = Vector::<2>::new(sp.target[0], sp.target[1]);
    if !reach.contains(&p) {
        return Err(setpoint_check::UNREACHABLE);
    }
    Ok(p)
}

/// Move from the current target `p` toward `goal` by at most `max_step` (Euclidean): returns
/// the next target and whether it was limited. Unlimited, the result is `goal` itself (bit for
/// bit, so a live run equals the offline one).
pub fn limit_target(p: &Vector<2>, goal: &Vector<2>, max_step: f64) -> (Vector<2>, bool) {
    let d = goal - p;
    let n = d.norm();
    if n <= max_step {
        (*goal, false)
    } else {
        (p + d * (max_step / n), true)
    }
}

/// Hard joint limits and the per-cycle joint step limit of an `N`-joint planar arm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OutputLimits<const N: usize> {
    /// Lower and upper limits of the relative angles `θ`, rad (`None`: unlimited).
    pub hard: Option<([f64; N], [f64; N])>,
    /// Largest `|Δq_i|` between consecutive references: `max_joint_velocity · T`.
    pub max_step: f64,
}

/// Relative slack of the guard's step check (rounding of the scaling in [`OutputLimits::limit`]).
const STEP_SLACK: f64 = 1e-9;

impl<const N: usize> OutputLimits<N> {
    /// Clamp `candidate` into the hard limits (widened to include `prev` where `prev` is
    /// outside them), then scale `candidate − prev` so no entry exceeds `max_step`. Returns the
    /// reference and the status bits set (`POSITION_CLAMPED`, `VELOCITY_LIMITED`).
    pub fn limit(&self, prev: &Vector<N>, candidate: &Vector<N>) -> (Vector<N>, u32) {
        let mut bits = 0;
        let mut q = *candidate;
        if let Some((lo, hi)) = &self.hard {
            let theta_prev = to_relative(prev);
            let mut theta = to_relative(&q);
            let mut clamped = false;
            for i in 0..N {
                let (l, h) = (lo[i].min(theta_prev[i]), hi[i].max(theta_prev[i]));
                if theta[i] < l {
                    theta[i] = l;
                    clamped = true;
                } else if theta[i] > h {
                    theta[i] = h;
                    clamped = true;
                }
            }
            if clamped {
                q = to_absolute(&theta);
                bits |= status::POSITION_CLAMPED;
            }
        }
        let d = q - prev;
        let largest = d.amax();
        if largest > self.max_step {
            q = prev + d * (self.max_step / largest);
            bits |= status::VELOCITY_LIMITED;
        }
        (q, bits)
    }

    /// Whether `q` may follow `prev` (see the module documentation, step 5).
    pub fn guard(&self, prev: &Vector<N>, q: &Vector<N>) -> bool {
        if !q.iter().all(|v| v.is_finite()) {
            return false;
        }
        if (q - prev).amax() > self.max_step * (1.0 + STEP_SLACK) {
            return false;
        }
        if let Some((lo, hi)) = &self.hard {
            let (theta, theta_prev) = (to_relative(q), to_relative(prev));
            let excess = |t: f64, i: usize| (lo[i] - t).max(t - hi[i]).max(0.0);
            for i in 0..N {
                if excess(theta[i], i) > excess(theta_prev[i], i) + 1e-12 {
                    return false;
                }
            }
        }
        true
    }
}

/// Turns repeated overruns into a fault: a *burst* is a run of overruns each less than one
/// second after the previous one; when a burst has skipped more than `limit` periods in all,
/// [`OverrunMonitor::record`] says so. `limit = 0` never faults.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct OverrunMonitor {
    limit: u64,
    burst: u64,
    last_ns: Option<u64>,
}

impl OverrunMonitor {
    /// Gap that ends a burst, ns.
    pub const BURST_GAP_NS: u64 = 1_000_000_000;

    /// A monitor with the given limit (0: off).
    pub const fn new(limit: u64) -> Self {
        Self { limit, burst: 0, last_ns: None }
    }

    /// Record `skipped` periods skipped before the cycle at `now_ns`; `true` when the burst
    /// exceeds the limit.
    pub fn record(&mut self, now_ns: u64, skipped: u64) -> bool {
        if skipped == 0 {
            return false;
        }
        match self.last_ns {
            Some(t) if now_ns.saturating_sub(t) < Self::BURST_GAP_NS => self.burst += skipped,
            _ => self.burst = skipped,
        }
        self.last_ns = Some(now_ns);
        self.limit > 0 && self.burst > self.limit
    }

    /// Forget the current burst (after a fault reset).
    pub fn reset(&mut self) {
        self.burst = 0;
        self.last_ns = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const REACH: Reach = Reach { r_min: 0.0, r_max: 4.0 };

    #[test]
    fn setpoints_are_refused_with_the_right_code() {
        let ok = Setpoint::new(1, 1, &[2.0, 1.0]);
        assert_eq!(check_setpoint(&ok, &REACH), Ok(Vector::<2>::new(2.0, 1.0)));
        let mut v = ok;
        v.layout_version = 1;
        assert_eq!(check_setpoint(&v, &REACH), Err(setpoint_check::WRONG_VERSION));
        assert_eq!(
            check_setpoint(&Setpoint::new(1, 1, &[1.0, 1.0, 1.0]), &REACH),
            Err(setpoint_check::WRONG_DIMENSION)
        );
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            assert_eq!(check_setpoint(&Setpoint::new(1, 1, &[bad, 0.0]), &REACH), Err(setpoint_check::NON_FINITE));
        }
        assert_eq!(check_setpoint(&Setpoint::new(1, 1, &[1e300, 0.0]), &REACH), Err(setpoint_check::UNREACHABLE));
        assert_eq!(check_setpoint(&Setpoint::new(1, 1, &[3.0, 3.0]), &REACH), Err(setpoint_check::UNREACHABLE));
        let annulus = Reach { r_min: 1.5, r_max: 4.5 };
        assert_eq!(check_setpoint(&Setpoint::new(1, 1, &[0.5, 0.5]), &annulus), Err(setpoint_check::UNREACHABLE));
    }

    #[test]
    fn a_jump_is_approached_at_the_maximum_speed() {
        let p = Vector::<2>::new(1.0, 0.0);
        let near = Vector::<2>::new(1.001, 0.0);
        assert_eq!(limit_target(&p, &near, 0.01), (near, false));
        let far = Vector::<2>::new(2.0, 0.0);
        let (next, limited) = limit_target(&p, &far, 0.01);
        assert!(limited);
        assert!((next - Vector::<2>::new(1.01, 0.0)).norm() < 1e-15);
    }

    fn fig2_limits() -> OutputLimits<4> {
        let r = 90f64.to_radians();
        OutputLimits { hard: Some(([-r; 4], [r; 4])), max_step: 0.01 }
    }

    #[test]
    fn output_is_clamped_then_scaled_and_the_guard_agrees() {
        let lim = fig2_limits();
        let prev = Vector::<4>::new(0.2, -0.2, 0.0, 1.5);
        // Inside, small: untouched.
        let small = prev + Vector::<4>::repeat(0.005);
        assert_eq!(lim.limit(&prev, &small), (small, 0));
        // Large: scaled to 0.01, direction kept.
        let big = prev + Vector::<4>::new(0.05, 0.0, -0.02, 0.0);
        let (q, bits) = lim.limit(&prev, &big);
        assert_eq!(bits, status::VELOCITY_LIMITED);
        assert!(((q - prev).amax() - 0.01).abs() < 1e-15);
        assert!(lim.guard(&prev, &q));
        assert!(!lim.guard(&prev, &big));
        // Past θ4's +90° limit: clamped to it.
        let prev = Vector::<4>::new(0.0, 0.0, 0.0, 90f64.to_radians() - 0.002);
        let out = prev + Vector::<4>::new(0.0, 0.0, 0.0, 0.008);
        let (q, bits) = lim.limit(&prev, &out);
        assert_eq!(bits, status::POSITION_CLAMPED);
        assert!((q[3] - 90f64.to_radians()).abs() < 1e-15);
        assert!(lim.guard(&prev, &q));
        assert!(!lim.guard(&prev, &out));
        assert!(!lim.guard(&prev, &Vector::<4>::new(f64::NAN, 0.0, 0.0, 0.0)));
    }

    #[test]
    fn a_posture_outside_the_limits_may_only_move_back_in() {
        let lim = fig2_limits();
        let prev = Vector::<4>::new(0.0, 0.0, 0.0, 1.7); // θ4 ≈ 97°
        let further = prev + Vector::<4>::new(0.0, 0.0, 0.0, 0.005);
        let (q, bits) = lim.limit(&prev, &further);
        assert_eq!((q, bits), (prev, status::POSITION_CLAMPED));
        assert!(lim.guard(&prev, &q));
        assert!(!lim.guard(&prev, &further));
        let back = prev - Vector::<4>::new(0.0, 0.0, 0.0, 0.005);
        assert_eq!(lim.limit(&prev, &back), (back, 0));
        assert!(lim.guard(&prev, &back));
    }

    #[test]
    fn overruns_fault_only_in_a_long_burst() {
        let mut m = OverrunMonitor::new(10);
        assert!(!m.record(0, 4));
        assert!(!m.record(500_000_000, 6)); // 10 in the burst: not above
        assert!(m.record(900_000_000, 1));
        m.reset();
        assert!(!m.record(1_000_000_000, 5));
        assert!(!m.record(3_000_000_000, 8), "more than 1 s later: a new burst");
        assert!(!OverrunMonitor::new(0).record(0, 1_000_000));
    }
}
