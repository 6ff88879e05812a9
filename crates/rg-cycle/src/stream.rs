//! The setpoint stream: what the controller keeps of the setpoints it accepted, and the
//! per-cycle target it makes of them. Allocation-free: a [`heapless::Deque`] of the last
//! [`CAPACITY`] setpoints.
//!
//! **One commanding source.** The stream follows one publisher at a time (iceoryx2's publisher
//! id tells them apart): with `setpoint_source = 0` the first one heard, until it has been
//! silent for the setpoint timeout or sends a setpoint with `FLAG_RELEASE` (that setpoint is
//! still used; the next publisher heard then takes over, the releasing one too); with
//! `setpoint_source = S > 0` only setpoints whose `source_id` is `S` (several publishers may
//! share it, e.g. a restarted planner, but the one-at-a-time rule still holds among them).
//! Setpoints from any other publisher are refused with [`SetpointCheck::OtherSource`] and
//! counted. A takeover starts a new stream: the buffer is cleared and the new source's first
//! target is approached by the smooth target (`rg_core::smooth_target`) within the task bounds.
//!
//! **Order.** Within a source, `seq` must increase and the setpoint's time must increase:
//! a replayed, duplicated or reordered message is refused with [`SetpointCheck::OutOfOrder`]
//! and cannot move the arm. A setpoint's time is its `stamp_ns` (CLOCK_MONOTONIC of this
//! machine), or, when `stamp_ns = 0`, its arrival; a stamp further in the future than the
//! setpoint timeout is refused with [`SetpointCheck::BadStamp`].
//!
//! **The target at time `t = now − interpolation_delay`** ([`SetpointStream::target_at`]):
//! * between two buffered setpoints `a` and `b`, at `s = (t − t_a)/(t_b − t_a)`: along the
//!   task's own geometry from `a` by `x(s)` (`task_step(p_a, x)`, a pose's rotation on SO(3),
//!   the rotation turning about a fixed base-frame axis), with
//!   * both carrying `FLAG_FEED_FORWARD`: the cubic Hermite segment
//!     `x(s) = h01(s) d + h10(s) Δt v_a + h11(s) Δt v_b`, `d = task_delta(p_a, p_b)`, with the
//!     velocities in m/s and rad/s, base frame, the rotation part an angular velocity (its
//!     tangent at `b` is taken as `v_b`: exact for positions, first order for rotations);
//!   * otherwise piecewise linear on that geometry, `x(s) = s d`;
//! * before the oldest buffered setpoint: the oldest;
//! * past the newest: moving on from it with its velocity (its feed-forward, else the last
//!   segment's mean velocity) for at most `max_extrapolation`, then standing there. The
//!   reference's acceleration limit turns that stop into a deceleration.
//!
//! With the delay 0 and no extrapolation, the target is the newest setpoint itself, bit for bit
//! (the behaviour before streams; `tests/live.rs` checks that live equals offline). In
//! `triggered` mode `now` is the triggering setpoint's time, so the same holds at any delay 0.
//!
//! **Feed-forward into the step.** The resolver is given this cycle's target and the previous
//! one; the step's task increment `p^{k+1} − p^k` is the feed-forward term eqs 12–13 answer
//! exactly (the paper's scheme has no feedback gain to lag behind). `FLAG_FEED_FORWARD` shapes
//! that increment through the Hermite segment and the extrapolation.
//!
//! With more than `CAPACITY − 1` setpoints within the delay, the newest ones are coalesced
//! (each arrival replaces the newest buffered one), so the target still moves, on a coarser grid.
use heapless::Deque;
use rg_core::kinematics::Kinematics;
use rg_core::snapshot::{Reader, Snapshot, SnapshotError, Words};
use rg_core::Vector;
use rg_ipc::messages::SetpointCheck;
use rg_ipc::time::{Duration, Instant};
use rg_ipc::Setpoint;
use rg_model::StreamSettings;

/// Setpoints kept.
pub const CAPACITY: usize = 64;

/// One accepted setpoint.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Sample<const M: usize> {
    t: Instant,
    p: Vector<M>,
    /// The task velocity, with `FLAG_FEED_FORWARD`.
    v: Option<Vector<M>>,
}

/// Where the target came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// Between two setpoints, or the newest itself.
    Interpolated,
    /// Past the newest setpoint, moving on with its velocity.
    Extrapolated,
    /// Past the newest setpoint and the extrapolation: standing.
    Ended,
}

/// The accepted setpoints of the commanding source.
#[derive(Debug, Clone)]
pub struct SetpointStream<const M: usize> {
    samples: Deque<Sample<M>, CAPACITY>,
    settings: StreamSettings,
    /// The commanding publisher and when it was last heard.
    source: Option<(u128, Instant)>,
    last_seq: u64,
    /// Setpoints refused because another source commands.
    other_source: u64,
}

impl<const M: usize> SetpointStream<M> {
    /// An empty stream.
    pub fn new(settings: StreamSettings) -> Self {
        Self { samples: Deque::new(), settings, source: None, last_seq: 0, other_source: 0 }
    }

    /// Setpoints refused with [`SetpointCheck::OtherSource`] so far.
    pub fn other_source_count(&self) -> u64 {
        self.other_source
    }

    /// Whether a setpoint from publisher `origin` comes from the commanding source at `now`
    /// (taking over if no source commands).
    fn admit(&mut self, sp: &Setpoint, origin: u128, now: Instant) -> Result<(), SetpointCheck> {
        if self.settings.source_id != 0 && sp.source_id != self.settings.source_id {
            return Err(SetpointCheck::OtherSource);
        }
        match self.source {
            Some((o, heard)) if o != origin && now.saturating_since(heard) <= self.settings.handover => {
                Err(SetpointCheck::OtherSource)
            }
            Some((o, _)) if o == origin => Ok(()),
            _ => {
                // A new source: a new stream.
                self.source = Some((origin, now));
                self.samples.clear();
                self.last_seq = 0;
                Ok(())
            }
        }
    }

    /// Take in the setpoint `sp` from publisher `origin`, its target already checked (`p`), at
    /// `now`; the [`SetpointCheck`] that refuses it otherwise.
    pub fn offer(
        &mut self,
        sp: &Setpoint,
        p: Result<Vector<M>, SetpointCheck>,
        origin: u128,
        now: Instant,
    ) -> Result<(), SetpointCheck> {
        if let Err(code) = self.admit(sp, origin, now) {
            if code == SetpointCheck::OtherSource {
                self.other_source += 1;
            }
            return Err(code);
        }
        let p = p?;
        let t = if sp.stamp_ns == 0 { now } else { Instant::from_ns(sp.stamp_ns) };
        if t > now.saturating_add(self.settings.handover) {
            return Err(SetpointCheck::BadStamp);
        }
        if sp.seq <= self.last_seq || self.samples.back().is_some_and(|b| t <= b.t) {
            return Err(SetpointCheck::OutOfOrder);
        }
        let v = (sp.flags & Setpoint::FLAG_FEED_FORWARD != 0).then(|| Vector::<M>::from_fn(|i, _| sp.feed_forward[i]));
        if v.is_some_and(|v| !v.iter().all(|x| x.is_finite())) {
            return Err(SetpointCheck::NonFinite);
        }
        self.last_seq = sp.seq;
        let sample = Sample { t, p, v };
        if self.samples.is_full() {
            // Coalesce the newest: the target still reaches the newest setpoint.
            self.samples.pop_back();
        }
        // Cannot fail: there is room now.
        let _ = self.samples.push_back(sample);
        self.source = if sp.flags & Setpoint::FLAG_RELEASE != 0 { None } else { self.source.map(|(o, _)| (o, now)) };
        Ok(())
    }

    /// The time of the newest accepted setpoint (`None` before any).
    pub fn newest(&self) -> Option<Instant> {
        self.samples.back().map(|s| s.t)
    }

    /// The interpolation delay.
    pub fn delay(&self) -> Duration {
        self.settings.delay
    }

    /// The target at time `t` (see the module docs), `None` before any setpoint. Forgets the
    /// setpoints no later call needs (`t` never goes back).
    pub fn target_at<K, const N: usize>(&mut self, kin: &K, t: Instant) -> Option<(Vector<M>, Phase)>
    where
        K: Kinematics<N, M> + ?Sized,
    {
        // Keep the last setpoint at or before `t` and the one after it (past the newest: the
        // last two, for the extrapolation's velocity).
        while self.samples.len() > 2 && self.samples.iter().nth(1).is_some_and(|s| s.t <= t) {
            self.samples.pop_front();
        }
        let newest = *self.samples.back()?;
        if t >= newest.t {
            return Some(self.extrapolate(kin, &newest, t - newest.t));
        }
        let a = *self.samples.front()?;
        if t <= a.t {
            return Some((a.p, Phase::Interpolated));
        }
        // `a` is the only sample at or before `t`, the next one after it.
        let b = *self.samples.iter().nth(1)?;
        Some((segment(kin, &a, &b, t), Phase::Interpolated))
    }

    /// The goal's velocity at `t`, per second in the task's `target_delta` coordinates, for
    /// the smooth target (`rg_core::smooth_target`) to match: after [`SetpointStream::target_at`]
    /// at the same time. Between two setpoints: the segment's (the Hermite curve's derivative, or
    /// its mean velocity). Past the newest: its feed-forward velocity, else the last segment's
    /// mean one, while the target extrapolates or the next setpoint is due (within one interval
    /// of the last two: a stream of samples is a staircase between them, not a stop), then zero.
    /// `None` when the stream cannot tell: a lone setpoint without feed-forward while it is
    /// still current (after that, held, zero).
    pub fn velocity_at<K, const N: usize>(&self, kin: &K, t: Instant) -> Option<Vector<M>>
    where
        K: Kinematics<N, M> + ?Sized,
    {
        let newest = self.samples.back()?;
        let n = self.samples.len();
        let prev = n.checked_sub(2).and_then(|i| self.samples.iter().nth(i));
        if t >= newest.t {
            let late = t - newest.t;
            let moving = late <= self.settings.max_extrapolation || prev.is_some_and(|prev| late < newest.t - prev.t);
            if !moving {
                return Some(Vector::zeros());
            }
            return newest.v.or_else(|| {
                let prev = prev?;
                let dt = (newest.t - prev.t).as_secs_f64();
                Some(kin.target_delta(&kin.target(&prev.p), &kin.target(&newest.p)) / dt)
            });
        }
        let a = self.samples.front()?;
        if t <= a.t {
            return Some(Vector::zeros());
        }
        let b = self.samples.iter().nth(1)?;
        let dt = (b.t - a.t).as_secs_f64();
        let d = kin.target_delta(&kin.target(&a.p), &kin.target(&b.p));
        Some(match (a.v, b.v) {
            (Some(va), Some(vb)) => {
                let s = (t - a.t).as_secs_f64() / dt;
                let s2 = s * s;
                let (h01, h10, h11) = (-6.0 * s2 + 6.0 * s, 3.0 * s2 - 4.0 * s + 1.0, 3.0 * s2 - 2.0 * s);
                d * (h01 / dt) + va * h10 + vb * h11
            }
            _ => d / dt,
        })
    }

    fn extrapolate<K, const N: usize>(&self, kin: &K, newest: &Sample<M>, late: Duration) -> (Vector<M>, Phase)
    where
        K: Kinematics<N, M> + ?Sized,
    {
        let e = late.min(self.settings.max_extrapolation);
        if e == Duration::ZERO {
            // The newest setpoint itself (no extrapolation configured, or right at its time).
            return (newest.p, Phase::Interpolated);
        }
        let phase = if late > self.settings.max_extrapolation { Phase::Ended } else { Phase::Extrapolated };
        let prepared = kin.target(&newest.p);
        let v = newest.v.or_else(|| {
            let n = self.samples.len();
            let prev = self.samples.iter().nth(n.checked_sub(2)?)?;
            let dt = (newest.t - prev.t).as_secs_f64();
            Some(kin.target_delta(&kin.target(&prev.p), &prepared) / dt)
        });
        match v {
            Some(v) => (kin.target_step(&prepared, &(v * e.as_secs_f64())), phase),
            None => (newest.p, phase),
        }
    }
}

/// The buffered setpoints, the commanding source, the last `seq` and the refusal count (the
/// settings come from the configuration).
impl<const M: usize> Snapshot for SetpointStream<M> {
    fn save(&self, w: &mut Words<'_>) {
        w.put(self.samples.len() as u64);
        for s in &self.samples {
            w.put(s.t.as_ns());
            s.p.save(w);
            w.put_option(s.v.as_ref(), |w, v| v.save(w));
        }
        w.put_option(self.source.as_ref(), |w, (origin, heard)| {
            w.put(*origin as u64);
            w.put((*origin >> 64) as u64);
            w.put(heard.as_ns());
        });
        w.put(self.last_seq);
        w.put(self.other_source);
    }

    fn restore(&mut self, r: &mut Reader<'_>) -> Result<(), SnapshotError> {
        let n = r.take_below(CAPACITY + 1)?;
        self.samples.clear();
        for _ in 0..n {
            let t = Instant::from_ns(r.take()?);
            let mut p = Vector::<M>::zeros();
            p.restore(r)?;
            let v = r.take_option(|r| {
                let mut v = Vector::<M>::zeros();
                v.restore(r).map(|()| v)
            })?;
            self.samples.push_back(Sample { t, p, v }).map_err(|_| SnapshotError::Invalid)?;
        }
        self.source = r.take_option(|r| {
            let (lo, hi, heard) = (r.take()?, r.take()?, r.take()?);
            Ok((u128::from(lo) | u128::from(hi) << 64, Instant::from_ns(heard)))
        })?;
        self.last_seq = r.take()?;
        self.other_source = r.take()?;
        Ok(())
    }
}

/// The target between `a` and `b` at `t` (`t_a < t < t_b`).
fn segment<K, const N: usize, const M: usize>(kin: &K, a: &Sample<M>, b: &Sample<M>, t: Instant) -> Vector<M>
where
    K: Kinematics<N, M> + ?Sized,
{
    let dt = (b.t - a.t).as_secs_f64();
    let s = (t - a.t).as_secs_f64() / dt;
    let from = kin.target(&a.p);
    let d = kin.target_delta(&from, &kin.target(&b.p));
    let x = match (a.v, b.v) {
        (Some(va), Some(vb)) => {
            let (s2, s3) = (s * s, s * s * s);
            let h01 = -2.0 * s3 + 3.0 * s2;
            let h10 = s3 - 2.0 * s2 + s;
            let h11 = s3 - s2;
            d * h01 + va * (h10 * dt) + vb * (h11 * dt)
        }
        _ => d * s,
    };
    kin.target_step(&from, &x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rg_core::planar::Planar;
    use rg_core::task::PoseTask;

    const MS: u64 = 1_000_000;

    fn stream(delay_ms: u64, extrapolation_ms: u64) -> SetpointStream<2> {
        SetpointStream::new(StreamSettings {
            delay: Duration::from_ns(delay_ms * MS),
            max_extrapolation: Duration::from_ns(extrapolation_ms * MS),
            handover: Duration::from_ns(100 * MS),
            source_id: 0,
        })
    }

    fn sp(seq: u64, t_ms: u64, p: [f64; 2]) -> Setpoint {
        Setpoint::new(seq, t_ms * MS, &p)
    }

    fn offer(s: &mut SetpointStream<2>, sp: &Setpoint, origin: u128, now_ms: u64) -> Result<(), SetpointCheck> {
        let p = Vector::<2>::new(sp.target[0], sp.target[1]);
        s.offer(sp, Ok(p), origin, Instant::from_ns(now_ms * MS))
    }

    #[test]
    fn interpolates_linearly_between_setpoints_and_holds_the_newest() {
        let arm = Planar::<2>::unit();
        let mut s = stream(10, 0);
        assert_eq!(s.target_at(&arm, Instant::from_ns(0)), None);
        offer(&mut s, &sp(1, 100, [1.0, 0.0]), 7, 100).expect("accepted");
        offer(&mut s, &sp(2, 110, [1.2, 0.4]), 7, 110).expect("accepted");
        let (p, phase) = s.target_at(&arm, Instant::from_ns(104 * MS)).expect("target");
        assert!((p - Vector::<2>::new(1.08, 0.16)).norm() < 1e-15, "{p}");
        assert_eq!(phase, Phase::Interpolated);
        assert_eq!(
            s.target_at(&arm, Instant::from_ns(110 * MS)),
            Some((Vector::<2>::new(1.2, 0.4), Phase::Interpolated)),
            "bit for bit"
        );
        assert_eq!(
            s.target_at(&arm, Instant::from_ns(130 * MS)),
            Some((Vector::<2>::new(1.2, 0.4), Phase::Interpolated)),
            "no extrapolation"
        );
    }

    /// The goal's velocity for the smooth target: none from one setpoint at its time, zero past
    /// it (held), the segment's
    /// between two, and past the newest the last segment's mean while the next setpoint is due
    /// (a staircase, not a stop), then zero. Seen caught: the rule's `late < interval` as `late < 1`
    /// (no staircase) makes the velocity zero at 15 ms.
    #[test]
    fn the_goal_velocity_rides_a_staircase_until_the_next_setpoint_is_due() {
        let arm = Planar::<2>::unit();
        let close = |v: Option<Vector<2>>, want: [f64; 2]| {
            let v = v.expect("a velocity");
            assert!((v - Vector::<2>::new(want[0], want[1])).norm() < 1e-9, "{v} against {want:?}");
        };
        let mut s = stream(0, 0);
        offer(&mut s, &sp(1, 0, [1.0, 0.0]), 7, 0).expect("accepted");
        s.target_at(&arm, Instant::from_ns(0));
        assert_eq!(s.velocity_at(&arm, Instant::from_ns(0)), None, "one setpoint, at its time, tells no velocity");
        s.target_at(&arm, Instant::from_ns(5 * MS));
        close(s.velocity_at(&arm, Instant::from_ns(5 * MS)), [0.0, 0.0]); // past it, held: the goal stands
        offer(&mut s, &sp(2, 10, [1.1, 0.2]), 7, 10).expect("accepted");
        for t in [10, 15, 19] {
            s.target_at(&arm, Instant::from_ns(t * MS));
            close(s.velocity_at(&arm, Instant::from_ns(t * MS)), [10.0, 20.0]);
        }
        s.target_at(&arm, Instant::from_ns(21 * MS));
        close(s.velocity_at(&arm, Instant::from_ns(21 * MS)), [0.0, 0.0]);
        // Interpolated (a delay of 10 ms): the segment's own velocity.
        let mut s = stream(10, 0);
        offer(&mut s, &sp(1, 100, [1.0, 0.0]), 7, 100).expect("accepted");
        offer(&mut s, &sp(2, 110, [1.2, 0.4]), 7, 110).expect("accepted");
        s.target_at(&arm, Instant::from_ns(105 * MS));
        close(s.velocity_at(&arm, Instant::from_ns(105 * MS)), [20.0, 40.0]);
    }

    #[test]
    fn extrapolates_for_at_most_the_configured_time() {
        let arm = Planar::<2>::unit();
        let mut s = stream(0, 20);
        offer(&mut s, &sp(1, 0, [1.0, 0.0]), 7, 0).expect("accepted");
        offer(&mut s, &sp(2, 10, [1.1, 0.0]), 7, 10).expect("accepted");
        let (p, phase) = s.target_at(&arm, Instant::from_ns(15 * MS)).expect("target");
        assert!((p[0] - 1.15).abs() < 1e-12 && phase == Phase::Extrapolated, "{p}");
        let (p, phase) = s.target_at(&arm, Instant::from_ns(80 * MS)).expect("target");
        assert!((p[0] - 1.3).abs() < 1e-12 && phase == Phase::Ended, "stops 20 ms on: {p}");
    }

    /// With feed-forward the segment is the cubic Hermite one: the velocities at both ends are
    /// the given ones.
    #[test]
    fn feed_forward_gives_a_hermite_segment() {
        let arm = Planar::<2>::unit();
        let mut s = stream(10, 0);
        let ff = |seq, t, p: [f64; 2], v: [f64; 2]| {
            let mut m = sp(seq, t, p);
            m.flags = Setpoint::FLAG_FEED_FORWARD;
            m.feed_forward[..2].copy_from_slice(&v);
            m
        };
        offer(&mut s, &ff(1, 0, [1.0, 0.0], [0.0, 0.0]), 7, 0).expect("accepted");
        offer(&mut s, &ff(2, 10, [1.1, 0.0], [0.0, 0.0]), 7, 10).expect("accepted");
        let h = 1e-6;
        let near_start = s.clone().target_at(&arm, Instant::from_ns((h * 1e9) as u64 + 1)).expect("target").0;
        // Linear would have moved 1e-5 by then; the Hermite segment starts at rest (3 s² d).
        assert!((near_start[0] - 1.0).abs() < 1e-8, "zero velocity at the start: {near_start}");
        let mid = s.target_at(&arm, Instant::from_ns(5 * MS)).expect("target").0;
        assert!((mid[0] - 1.05).abs() < 1e-12, "symmetric: {mid}");
    }

    #[test]
    fn old_repeated_and_future_setpoints_are_refused() {
        let mut s = stream(0, 0);
        offer(&mut s, &sp(5, 100, [1.0, 0.0]), 7, 100).expect("accepted");
        assert_eq!(offer(&mut s, &sp(5, 101, [1.0, 0.0]), 7, 101), Err(SetpointCheck::OutOfOrder), "a repeat");
        assert_eq!(offer(&mut s, &sp(4, 102, [1.0, 0.0]), 7, 102), Err(SetpointCheck::OutOfOrder), "a replay");
        assert_eq!(offer(&mut s, &sp(6, 100, [1.0, 0.0]), 7, 102), Err(SetpointCheck::OutOfOrder), "time going back");
        assert_eq!(offer(&mut s, &sp(6, 10_000, [1.0, 0.0]), 7, 102), Err(SetpointCheck::BadStamp));
        offer(&mut s, &sp(6, 0, [1.0, 0.0]), 7, 103).expect("stamp 0: the arrival time");
    }

    #[test]
    fn one_source_commands_until_silent_or_released() {
        let mut s = stream(0, 0);
        offer(&mut s, &sp(1, 100, [1.0, 0.0]), 7, 100).expect("the first source heard");
        assert_eq!(offer(&mut s, &sp(1, 101, [1.0, 0.0]), 8, 101), Err(SetpointCheck::OtherSource));
        assert_eq!(s.other_source_count(), 1);
        offer(&mut s, &sp(2, 150, [1.0, 0.0]), 7, 150).expect("the commanding source");
        // Silent for more than 100 ms: the other takes over, with a new stream.
        offer(&mut s, &sp(1, 251, [1.1, 0.0]), 8, 251).expect("handed over");
        assert_eq!(offer(&mut s, &sp(3, 252, [1.0, 0.0]), 7, 252), Err(SetpointCheck::OtherSource));
        let mut release = sp(2, 253, [1.1, 0.0]);
        release.flags = Setpoint::FLAG_RELEASE;
        offer(&mut s, &release, 8, 253).expect("used, then released");
        offer(&mut s, &sp(3, 254, [1.0, 0.0]), 7, 254).expect("taken over at once");
        // A configured source id.
        let mut s = SetpointStream::<2>::new(StreamSettings { source_id: 3, ..stream(0, 0).settings });
        assert_eq!(offer(&mut s, &sp(1, 1, [1.0, 0.0]), 7, 1), Err(SetpointCheck::OtherSource));
        let mut own = sp(1, 1, [1.0, 0.0]);
        own.source_id = 3;
        offer(&mut s, &own, 7, 1).expect("the configured source");
    }

    /// The Hermite segment reproduces any cubic from its ends' positions and velocities, and
    /// `velocity_at` is its derivative: a cubic path with velocities that differ at the two
    /// ends (the test above has both at rest), sampled inside the segment.
    #[test]
    fn a_hermite_segment_is_the_cubic_through_its_ends_and_its_velocity_the_derivative() {
        let arm = Planar::<2>::unit();
        // p(τ) = (1 + 2τ − 30τ² + 900τ³, −τ + 40τ²), τ in s; its derivative.
        let p = |tau: f64| [1.0 + 2.0 * tau - 30.0 * tau * tau + 900.0 * tau.powi(3), -tau + 40.0 * tau * tau];
        let v = |tau: f64| [2.0 - 60.0 * tau + 2700.0 * tau * tau, -1.0 + 80.0 * tau];
        let ff = |seq, t_ms: u64| {
            let tau = (t_ms - 100) as f64 * 1e-3;
            let mut m = sp(seq, t_ms, p(tau));
            m.flags = Setpoint::FLAG_FEED_FORWARD;
            m.feed_forward[..2].copy_from_slice(&v(tau));
            m
        };
        let mut s = stream(30, 0);
        offer(&mut s, &ff(1, 100), 7, 100).expect("accepted");
        offer(&mut s, &ff(2, 130), 7, 130).expect("accepted");
        for t_us in [100_001u64, 107_000, 115_000, 121_500, 129_999] {
            let t = Instant::from_ns(t_us * 1000);
            let tau = (t_us - 100_000) as f64 * 1e-6;
            let (at, phase) = s.target_at(&arm, t).expect("target");
            assert_eq!(phase, Phase::Interpolated);
            let (want, want_v) = (p(tau), v(tau));
            assert!(
                (at[0] - want[0]).abs() < 1e-12 && (at[1] - want[1]).abs() < 1e-12,
                "{t_us} µs: {at} against {want:?}"
            );
            let vel = s.velocity_at(&arm, t).expect("a velocity");
            assert!(
                (vel[0] - want_v[0]).abs() < 1e-9 && (vel[1] - want_v[1]).abs() < 1e-9,
                "{t_us} µs: {vel} against {want_v:?}"
            );
        }
    }

    /// With three setpoints the target is on the segment around `t`: the oldest is forgotten
    /// once the second is at or before `t`.
    #[test]
    fn the_target_is_on_the_segment_around_its_time() {
        let arm = Planar::<2>::unit();
        let mut s = stream(20, 0);
        offer(&mut s, &sp(1, 100, [1.0, 0.0]), 7, 100).expect("accepted");
        offer(&mut s, &sp(2, 110, [1.2, 0.0]), 7, 110).expect("accepted");
        offer(&mut s, &sp(3, 120, [1.2, 0.4]), 7, 120).expect("accepted");
        let (at, _) = s.target_at(&arm, Instant::from_ns(105 * MS)).expect("target");
        assert!((at - Vector::<2>::new(1.1, 0.0)).norm() < 1e-12, "first segment: {at}");
        let (at, _) = s.target_at(&arm, Instant::from_ns(110 * MS)).expect("target");
        assert_eq!(at, Vector::<2>::new(1.2, 0.0), "on the second setpoint, bit for bit");
        let (at, _) = s.target_at(&arm, Instant::from_ns(115 * MS)).expect("target");
        assert!((at - Vector::<2>::new(1.2, 0.2)).norm() < 1e-12, "second segment: {at}");
        let v = s.velocity_at(&arm, Instant::from_ns(115 * MS)).expect("a velocity");
        assert!((v - Vector::<2>::new(0.0, 40.0)).norm() < 1e-9, "the second segment's: {v}");
    }

    /// The boundaries, each on the side the module docs give it: a stamp exactly the handover
    /// time ahead is taken; a velocity one whole interval past the newest setpoint is zero (the
    /// next was due); the extrapolation at exactly its limit still extrapolates.
    #[test]
    fn the_stream_s_boundaries_fall_on_their_documented_sides() {
        let arm = Planar::<2>::unit();
        let mut s = stream(0, 20);
        assert_eq!(s.newest(), None);
        assert_eq!(s.delay(), Duration::ZERO);
        assert_eq!(stream(10, 0).delay(), Duration::from_ns(10 * MS));
        offer(&mut s, &sp(1, 0, [1.0, 0.0]), 7, 0).expect("accepted");
        offer(&mut s, &sp(2, 110, [1.1, 0.0]), 7, 10).expect("a stamp the handover time ahead");
        assert_eq!(s.newest(), Some(Instant::from_ns(110 * MS)));
        let (_, phase) = s.target_at(&arm, Instant::from_ns(130 * MS)).expect("target");
        assert_eq!(phase, Phase::Extrapolated, "at the limit");
        let (_, phase) = s.target_at(&arm, Instant::from_ns(130 * MS + 1)).expect("target");
        assert_eq!(phase, Phase::Ended);
        let mut s = stream(0, 0);
        offer(&mut s, &sp(1, 0, [1.0, 0.0]), 7, 0).expect("accepted");
        offer(&mut s, &sp(2, 10, [1.1, 0.2]), 7, 10).expect("accepted");
        assert_ne!(s.velocity_at(&arm, Instant::from_ns(20 * MS - 1)), Some(Vector::zeros()), "the next not yet due");
        assert_eq!(s.velocity_at(&arm, Instant::from_ns(20 * MS)), Some(Vector::zeros()), "the next due");
    }

    /// A full stream saves and restores, every sample and the source (its id's both halves),
    /// and the refusal count goes on from where it was.
    #[test]
    fn a_full_stream_round_trips_through_a_snapshot() {
        let mut s = stream(0, 0);
        let origin = (3u128 << 64) | 5;
        for k in 0..(CAPACITY as u64 + 3) {
            offer(&mut s, &sp(k + 1, k + 1, [1.0 + k as f64 * 1e-3, 0.5]), origin, k + 1).expect("accepted");
        }
        assert_eq!(offer(&mut s, &sp(1, 70, [1.0, 0.0]), 8, 70), Err(SetpointCheck::OtherSource));
        assert_eq!(offer(&mut s, &sp(2, 71, [1.0, 0.0]), 8, 71), Err(SetpointCheck::OtherSource));
        assert_eq!(s.other_source_count(), 2);
        let mut buf = [0u64; 1024];
        let mut w = Words::new(&mut buf);
        s.save(&mut w);
        let n = w.len();
        let mut back = stream(0, 0);
        back.restore(&mut Reader::new(&buf[..n])).expect("restored");
        assert_eq!(back.samples.len(), CAPACITY);
        assert!(back.samples.iter().eq(s.samples.iter()));
        assert_eq!((back.source, back.last_seq, back.other_source), (s.source, s.last_seq, 2));
    }

    /// A pose target between two setpoints turns about one fixed axis (SO(3), not the rotation
    /// vector's components).
    #[test]
    fn poses_interpolate_on_so3() {
        let task = PoseTask { chain: rg_core::chain::panda() };
        let mut s = SetpointStream::<6>::new(stream(10, 0).settings);
        let a = Vector::<6>::new(0.5, 0.0, 0.4, 0.0, 0.0, 3.0);
        let b = Vector::<6>::new(0.5, 0.0, 0.4, 0.0, 0.0, -3.0); // 0.28 rad across ±π
        s.offer(&Setpoint::new(1, MS, a.as_slice()), Ok(a), 7, Instant::from_ns(MS)).expect("a");
        s.offer(&Setpoint::new(2, 11 * MS, b.as_slice()), Ok(b), 7, Instant::from_ns(11 * MS)).expect("b");
        let (mid, _) = s.target_at(&task, Instant::from_ns(6 * MS)).expect("target");
        let angle = (mid[5].abs() - core::f64::consts::PI).abs();
        assert!(angle < 1e-12 && mid[3].abs() < 1e-12 && mid[4].abs() < 1e-12, "halfway through π: {mid}");
    }
}
