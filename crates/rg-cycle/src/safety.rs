//! The checks between the transport and the servos, each a small pure function so it can be
//! tested, property-tested and fuzzed on its own (`crates/rg-fuzz/`). The cycle
//! ([`crate::cycle`]) runs them in this order:
//!
//! 1. [`check_setpoint`]: a received setpoint is refused (a [`SetpointCheck`]) when its
//!    layout version or task dimension is wrong, a target entry is not finite, or its position
//!    lies outside the arm's reach ([`Reach`]: the planar arm's annulus, a chain's sphere about
//!    its shoulder). A pose's rotation vector of any norm is accepted and normalised to
//!    `|r| ≤ π` (the same rotation). A refused setpoint changes nothing: the previous target is
//!    kept.
//! 2. `rg_core::smooth_target`: the target the resolver is given follows the accepted setpoints'
//!    goal within the task-space velocity, acceleration and jerk bounds (`max_task_*`,
//!    `max_rotation_*`), translation and rotation apart, measured with the task's own
//!    `target_delta` (a pose's rotation on SO(3)); a goal within them is passed through exactly
//!    (`TARGET_LIMITED` when it is not). A jump is never passed through: it becomes an approach
//!    that arrives without overshoot. (We chose saturation over holding: a retargeted setpoint,
//!    or a stream resuming after a pause, is legitimate and must be reached smoothly; garbage is
//!    caught by step 1.)
//! 3. The resolver step (its own step bound: `STEP_BOUNDED`).
//! 4. `rg_core::limits::JointLimiter::limit`: clamp to the hard joint limits (`POSITION_CLAMPED`),
//!    then scale the change from the previous reference as a whole so no joint moves faster than
//!    its velocity limit (`VELOCITY_LIMITED`). In closed loop this keeps the reference
//!    continuous when the measured state is used as `q^k`.
//! 5. `JointLimiter::guard`: the last, independent check of the reference to be published —
//!    finite, no joint further outside its limits than before, none faster than its bound. If it
//!    fails the previous reference is repeated and the guard-trip counter increments. Step 4
//!    makes this unreachable in correct code; it is there for the code that is not.
use rg_core::kinematics::Reach;
use rg_core::snapshot::{Reader, Snapshot, SnapshotError, Words};
use rg_core::Vector;
use rg_ipc::messages::SetpointCheck;
use rg_ipc::time::{Duration, Instant};
use rg_ipc::{Setpoint, LAYOUT_VERSION};

/// Check a received setpoint of an `M`-dimensional task whose last `rotation_rows` rows are a
/// rotation vector: the target, or the [`SetpointCheck`] that refuses it.
pub fn check_setpoint<const M: usize>(
    sp: &Setpoint,
    reach: &Reach,
    rotation_rows: usize,
) -> Result<Vector<M>, SetpointCheck> {
    if sp.layout_version != LAYOUT_VERSION {
        return Err(SetpointCheck::WrongVersion);
    }
    if sp.task_dim as usize != M || M > sp.target.len() {
        return Err(SetpointCheck::WrongDimension);
    }
    let mut p = Vector::<M>::from_fn(|i, _| sp.target[i]);
    if !p.iter().all(|v| v.is_finite()) {
        return Err(SetpointCheck::NonFinite);
    }
    let position = M - rotation_rows.min(M);
    if !reach.contains(&p.as_slice()[..position.min(3)]) {
        return Err(SetpointCheck::Unreachable);
    }
    if rotation_rows == 3 {
        normalise_rotation(&mut p.as_mut_slice()[position..]);
        if !p.iter().all(|v| v.is_finite()) {
            return Err(SetpointCheck::NonFinite);
        }
    }
    Ok(p)
}

/// Rewrite a rotation vector with `|r| > π` as the same rotation with `|r| ≤ π`.
fn normalise_rotation(r: &mut [f64]) {
    use core::f64::consts::PI;
    let n = r.iter().map(|v| v * v).sum::<f64>().sqrt();
    if n <= PI {
        return;
    }
    let mut angle = n % (2.0 * PI);
    if angle > PI {
        angle -= 2.0 * PI;
    }
    let k = angle / n;
    for v in r.iter_mut() {
        *v *= k;
    }
}

/// Turns repeated overruns into a fault: a *burst* is a run of overruns each less than one
/// second after the previous one; when a burst has skipped more than `limit` periods in all,
/// [`OverrunMonitor::record`] says so. `limit = 0` never faults.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct OverrunMonitor {
    limit: u64,
    burst: u64,
    last: Option<Instant>,
}

impl OverrunMonitor {
    /// Gap that ends a burst.
    pub const BURST_GAP: Duration = Duration::from_ns(1_000_000_000);

    /// A monitor with the given limit (0: off).
    pub const fn new(limit: u64) -> Self {
        Self { limit, burst: 0, last: None }
    }

    /// Record `skipped` periods skipped before the cycle at `now`; `true` when the burst
    /// exceeds the limit.
    pub fn record(&mut self, now: Instant, skipped: u64) -> bool {
        if skipped == 0 {
            return false;
        }
        match self.last {
            Some(t) if now.saturating_since(t) < Self::BURST_GAP => self.burst += skipped,
            _ => self.burst = skipped,
        }
        self.last = Some(now);
        self.limit > 0 && self.burst > self.limit
    }

    /// Forget the current burst (after a fault reset).
    pub fn reset(&mut self) {
        self.burst = 0;
        self.last = None;
    }
}

/// The current burst.
impl Snapshot for OverrunMonitor {
    fn save(&self, w: &mut Words<'_>) {
        w.put(self.burst);
        w.put_option(self.last.as_ref(), |w, t| w.put(t.as_ns()));
    }

    fn restore(&mut self, r: &mut Reader<'_>) -> Result<(), SnapshotError> {
        self.burst = r.take()?;
        self.last = r.take_option(|r| r.take().map(Instant::from_ns))?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const REACH: Reach = Reach { centre: [0.0; 3], r_min: 0.0, r_max: 4.0 };

    #[test]
    fn setpoints_are_refused_with_the_right_code() {
        let ok = Setpoint::new(1, 1, &[2.0, 1.0]);
        assert_eq!(check_setpoint::<2>(&ok, &REACH, 0), Ok(Vector::<2>::new(2.0, 1.0)));
        let mut v = ok;
        v.layout_version = 1;
        assert_eq!(check_setpoint::<2>(&v, &REACH, 0), Err(SetpointCheck::WrongVersion));
        assert_eq!(
            check_setpoint::<2>(&Setpoint::new(1, 1, &[1.0, 1.0, 1.0]), &REACH, 0),
            Err(SetpointCheck::WrongDimension)
        );
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            assert_eq!(
                check_setpoint::<2>(&Setpoint::new(1, 1, &[bad, 0.0]), &REACH, 0),
                Err(SetpointCheck::NonFinite)
            );
        }
        assert_eq!(
            check_setpoint::<2>(&Setpoint::new(1, 1, &[1e300, 0.0]), &REACH, 0),
            Err(SetpointCheck::Unreachable)
        );
        assert_eq!(check_setpoint::<2>(&Setpoint::new(1, 1, &[3.0, 3.0]), &REACH, 0), Err(SetpointCheck::Unreachable));
        let annulus = Reach { centre: [0.0; 3], r_min: 1.5, r_max: 4.5 };
        assert_eq!(
            check_setpoint::<2>(&Setpoint::new(1, 1, &[0.5, 0.5]), &annulus, 0),
            Err(SetpointCheck::Unreachable)
        );
    }

    /// A chain's reach is a sphere about its shoulder; a rotation vector of any norm is the
    /// rotation it names, normalised to |r| ≤ π.
    #[test]
    fn pose_setpoints_check_the_position_and_normalise_the_rotation() {
        let reach = Reach { centre: [0.0, 0.0, 0.333], r_min: 0.0, r_max: 0.9 };
        let pose = |r: [f64; 3]| Setpoint::new(1, 1, &[0.5, 0.0, 0.4, r[0], r[1], r[2]]);
        assert_eq!(
            check_setpoint::<6>(&pose([0.0, 0.0, 3.0]), &reach, 3),
            Ok(Vector::<6>::new(0.5, 0.0, 0.4, 0.0, 0.0, 3.0))
        );
        let p = check_setpoint::<6>(&pose([0.0, 0.0, 4.0]), &reach, 3).expect("accepted");
        assert!((p[5] - (4.0 - 2.0 * core::f64::consts::PI)).abs() < 1e-15, "{p}");
        let p = check_setpoint::<6>(&pose([0.0, 7.0, 0.0]), &reach, 3).expect("accepted");
        assert!((p[4] - (7.0 - 2.0 * core::f64::consts::PI)).abs() < 1e-14, "{p}");
        let far = Setpoint::new(1, 1, &[0.0, 0.0, 1.3, 0.0, 0.0, 0.0]);
        assert_eq!(check_setpoint::<6>(&far, &reach, 3), Err(SetpointCheck::Unreachable));
        assert_eq!(
            check_setpoint::<6>(&Setpoint::new(1, 1, &[0.5, 0.0, 0.4]), &reach, 3),
            Err(SetpointCheck::WrongDimension)
        );
        assert_eq!(check_setpoint::<6>(&pose([f64::NAN, 0.0, 0.0]), &reach, 3), Err(SetpointCheck::NonFinite));
    }

    #[test]
    fn overruns_fault_only_in_a_long_burst() {
        let mut m = OverrunMonitor::new(10);
        assert!(!m.record(Instant::from_ns(0), 4));
        assert!(!m.record(Instant::from_ns(500_000_000), 6)); // 10 in the burst: not above
        assert!(m.record(Instant::from_ns(900_000_000), 1));
        m.reset();
        assert!(!m.record(Instant::from_ns(1_000_000_000), 5));
        assert!(!m.record(Instant::from_ns(3_000_000_000), 8), "more than 1 s later: a new burst");
        // Exactly one second is not less than one second: a new burst (mutation: `<` → `<=`).
        assert!(!m.record(Instant::from_ns(4_000_000_000), 8), "exactly 1 s later: a new burst");
        assert!(!OverrunMonitor::new(0).record(Instant::from_ns(0), 1_000_000));
    }
}
