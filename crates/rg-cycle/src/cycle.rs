//! The control cycle's mathematics, apart from any transport: the setpoints that arrived are
//! offered to the stream ([`Controller::offer`]), then one call per cycle, given the newest
//! joint state (if one arrived), returns the joint reference to publish.
//! It allocates nothing, takes no lock and does not panic (tested in `tests/alloc_free.rs`).
//! One type serves every arm: the paper's planar arm (M = 2) and the spatial chains' position
//! (M = 3) and pose (M = 6) tasks, built by `rg_config::model`.
//!
//! Per cycle, with `p^k` the target the current reference answers (the checks themselves are
//! in [`crate::safety`]):
//! 1. Overruns before this cycle are counted; a long burst latches [`Fault::Overruns`] if
//!    configured.
//! 2. Each new setpoint is checked ([`crate::safety::check_setpoint`], then the stream's source
//!    and order rules, [`crate::stream`]); a refused one sets `SETPOINT_REJECTED` and its
//!    [`SetpointCheck`] code and changes nothing. `FLAG_RESET` on an accepted one clears a
//!    latched fault whose cause is gone (with `fault_reset = "command"`).
//! 3. `q^k` is the controller's own reference (open loop, triggered), or the newest measured
//!    state if it is fresh (closed loop). Without a fresh state: the own reference and
//!    `PLANT_LOST`; after `plant_lost_cycles` such cycles in a row (counted once a first state
//!    arrived) [`Fault::PlantLost`] latches. A joint state is fresh by its *arrival*, not its
//!    `stamp_ns`. A state whose `status` is non-zero (the driver's
//!    [`rg_ipc::messages::drive_status`]: drive fault, emergency stop, not enabled, reference
//!    refused) latches [`Fault::Drive`] in every mode; a reset clears it once the driver
//!    reports 0 again.
//! 4. The arm holds (no resolver step) while a fault is latched (`FAULT`), before the first
//!    accepted setpoint (`NO_SETPOINT`), when the newest valid setpoint is older than
//!    `setpoint_timeout` (`STALE`), and once shutting down. Holding *decelerates* the previous
//!    reference to rest within the acceleration bound (`BRAKING` while it moves;
//!    `rg_core::limits::JointLimiter::brake`), never the measured state, so the output never
//!    jumps and its velocity never steps.
//! 5. Else one resolver step `q^{k+1} = q^k + dq^k` (eq 4) toward `p^{k+1}`: the smooth target
//!    (`rg_core::smooth_target`), which follows the stream's goal at `now − interpolation_delay`
//!    ([`crate::stream`]; `EXTRAPOLATING` past its newest setpoint) within the task-space
//!    velocity, acceleration and jerk bounds, and is the goal itself whenever they allow
//!    (`TARGET_LIMITED` when not). After a hold it restarts at rest at `f(q^k)`.
//! 6. Hard-limit clamp, velocity and acceleration scaling, room to stop, against the previous
//!    reference and its step (`rg_core::limits`), then the output guard; a guard trip brakes
//!    instead (`GUARD_TRIPPED`).
//!
//! Between any two consecutive references, per joint and in every situation (faults and
//! shutdown included): `|Δq_i| ≤ v_i T` and `|Δq_i − Δq_prev_i| ≤ a_i T²`.
//!
//! The reported task error is the resolver's own error after the step (position and
//! orientation apart); only when the limiter changed the step does the cycle run one more
//! forward kinematics for it. A holding cycle at rest keeps the last error and objective; a
//! braking one evaluates them at its new posture.
use rg_core::kinematics::{Kinematics, Reach};
use rg_core::limits::{JointLimiter, Motion};
use rg_core::objective::Objective;
use rg_core::resolver::{Resolver, ResolverConfig, StepInput, StepStatus, Targets};
use rg_core::smooth_target::SmoothTarget;
use rg_core::snapshot::{Reader, Snapshot, SnapshotError, Words};
use rg_core::Vector;
use rg_ipc::messages::{Fault, SetpointCheck, Status};
use rg_ipc::time::Instant;
use rg_ipc::{JointReference, JointState, Setpoint, LAYOUT_VERSION, MAX_JOINTS, MAX_TASK};
use rg_model::{AnyResolver, FaultReset, Method, Mode, Model, Settings};

use crate::safety::{check_setpoint, OverrunMonitor};
use crate::stream::{Phase, SetpointStream};

/// The controller for kinematics `K` (N joints, M task coordinates, R = N − M free joints) and
/// objective `O`: its immutable part, built at start-up ([`ControllerModel`]), and everything
/// that changes from cycle to cycle, one plain value ([`ControllerState`]). The cycle is
/// `f(model, state, input)`; a snapshot saves the state alone.
#[derive(Debug, Clone)]
pub struct Controller<K, O, const N: usize, const M: usize, const R: usize>
where
    K: Kinematics<N, M>,
{
    model: ControllerModel<K, O, N, M>,
    state: ControllerState<K, N, M, R>,
}

/// What the controller is built with and never changes: the kinematics and objective, the
/// settings, the workspace, the limiter and the guard's own bounds.
#[derive(Debug, Clone)]
pub struct ControllerModel<K, O, const N: usize, const M: usize> {
    kin: K,
    objective: O,
    settings: Settings,
    reach: Reach,
    rotation_rows: usize,
    limiter: JointLimiter<N>,
    /// The guard's bounds: the model's, kept apart from `limiter` so a wrong limiter is caught.
    guard: JointLimiter<N>,
    /// What stamps the cycle's phases ([`Controller::with_clock`]; by default none: 0).
    clock: fn() -> u64,
}

/// The clock of a controller that stamps nothing.
fn unclocked() -> u64 {
    0
}

/// Everything of the controller that changes from cycle to cycle, one plain value: the
/// resolver's basis, the reference and its motion, the target, the stream, the measurement,
/// the faults and the counters. What [`crate::recording`] snapshots.
#[derive(Debug, Clone)]
pub struct ControllerState<K, const N: usize, const M: usize, const R: usize>
where
    K: Kinematics<N, M>,
{
    resolver: AnyResolver<N, M, R>,
    overruns: OverrunMonitor,
    /// Own reference `q^k` (the last one published), the step that reached it and that step's
    /// change.
    motion: Motion<N>,
    /// The resolver's previous candidate `q^{k+1}` before the limiter (`None` after a hold).
    candidate: Option<Vector<N>>,
    /// The target the reference answers, `p^k`.
    p: Vector<M>,
    /// `p`, prepared ([`Kinematics::target`]: a pose's rotation matrix), kept with it so that a
    /// cycle prepares only its new target.
    p_prepared: K::Target,
    /// How `p` moves toward the stream's goal: its step, that step's change, the last goal.
    target: SmoothTarget<K::Target, M>,
    /// The kinematics' per-step data at the reference `motion.q` (Pinocchio's `Data`), filled
    /// by every measurement of the reference: the error and `H` there read it, and so does the
    /// next step when it starts from the reference (open loop, triggered; closed loop when the
    /// measured state is the reference itself, as from the ideal emulated plant), instead of
    /// running the forward kinematics again.
    data: K::Data,
    /// The accepted setpoints.
    stream: SetpointStream<M>,
    /// What the setpoints offered since the last cycle brought: a refusal, an accepted one, a
    /// reset.
    offered_refused: bool,
    offered_new: bool,
    offered_reset: bool,
    refused: u64,
    stopping: bool,
    /// `H(q)`, and the position and orientation errors of `q` against `p`.
    h: f64,
    errors: (f64, f64),
    setpoint_seq: u64,
    setpoint_stamp_ns: u64,
    setpoint_at: Option<Instant>,
    check: SetpointCheck,
    q_measured: Vector<N>,
    measured_at: Option<Instant>,
    /// The newest joint state's `status` (the driver's word).
    drive_status: u32,
    lost_cycles: u32,
    /// Consecutive cycles with a fresh state farther from the reference than the bound.
    following_cycles: u32,
    fault: Fault,
    seq: u64,
    guard_trips: u64,
}

/// What one cycle produced besides the reference.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CycleReport {
    /// Status bits of the reference.
    pub status: Status,
    /// Whether a new setpoint was accepted this cycle.
    pub new_setpoint: bool,
    /// When its own phases ended.
    pub stamps: CycleStamps,
}

/// When a cycle's phases ended, by the controller's clock ([`Controller::with_clock`]): its
/// checks and target (`rg_ipc::messages::phase::TARGET`), its resolver step (`STEP`). Both 0
/// without a clock, and in a holding cycle, which has neither (its brake is all limits).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct CycleStamps {
    /// The checks and faults done, the target for the step set.
    pub target_ns: u64,
    /// The resolver's step done.
    pub step_ns: u64,
}

impl<K, O, const N: usize, const M: usize, const R: usize> Controller<K, O, N, M, R>
where
    K: Kinematics<N, M>,
    O: Objective<N, K::Data>,
{
    const SIZES_OK: () =
        assert!(N == R + M && N <= MAX_JOINTS && M <= MAX_TASK, "R must be N − M, N ≤ MAX_JOINTS, M ≤ MAX_TASK");

    /// A controller for `model` running `method`, starting at `start` (the measured posture of a
    /// running plant, else the model's start posture).
    pub fn new(model: Model<K, O, N, M>, method: Method, settings: Settings, start: Option<Vector<N>>) -> Self {
        #[allow(clippy::let_unit_value)]
        let () = Self::SIZES_OK;
        // The resolver keeps the scenario's own step bound; the joint limiter runs after it,
        // against the previous reference (the same thing in open loop; in closed loop it lets
        // the reference lead the lagging measured state by as much as the servo needs).
        // The cycle measures the error at its new reference itself ([`Controller::measure`]),
        // so the resolver does not: the forward kinematics of that measurement serves the
        // objective there and the next step's Jacobian.
        let resolver_config = ResolverConfig { measure_error_after: false, ..model.resolver_config(method) };
        let resolver = AnyResolver::new(method, resolver_config, model.initial_basis);
        let q = start.filter(|q| q.iter().all(|v| v.is_finite())).unwrap_or(model.start);
        let p = model.kinematics.task(&q);
        let p_prepared = model.kinematics.target(&p);
        let data = model.kinematics.data_at(&q);
        let h = model.objective.value(&q, &data);
        let limiter = model.bounds.limiter(settings.period_s, &settings.caps);
        let model = ControllerModel {
            kin: model.kinematics,
            objective: model.objective,
            settings,
            reach: model.reach,
            rotation_rows: model.rotation_rows,
            limiter,
            guard: limiter,
            clock: unclocked,
        };
        let state = ControllerState {
            resolver,
            overruns: OverrunMonitor::new(settings.overrun_fault_periods),
            motion: Motion::at_rest(q),
            candidate: None,
            p,
            p_prepared,
            target: SmoothTarget::new(settings.task, model.rotation_rows),
            data,
            stream: SetpointStream::new(settings.stream),
            offered_refused: false,
            offered_new: false,
            offered_reset: false,
            refused: 0,
            stopping: false,
            h,
            errors: (0.0, 0.0),
            setpoint_seq: 0,
            setpoint_stamp_ns: 0,
            setpoint_at: None,
            check: SetpointCheck::Ok,
            q_measured: q,
            measured_at: None,
            drive_status: 0,
            lost_cycles: 0,
            following_cycles: 0,
            fault: Fault::None,
            seq: 0,
            guard_trips: 0,
        };
        Self { model, state }
    }

    /// The current reference `q^k`.
    pub fn q(&self) -> &Vector<N> {
        &self.state.motion.q
    }

    /// The newest valid joint state the controller took in and when it arrived (`None` before
    /// the first).
    pub fn measured(&self) -> Option<(&Vector<N>, Instant)> {
        self.state.measured_at.map(|t| (&self.state.q_measured, t))
    }

    /// `f(q)`: where joints `q` put the end effector, in the setpoints' coordinates (one forward
    /// kinematics, allocation-free; for telemetry, off the step).
    pub fn task_at(&self, q: &Vector<N>) -> Vector<M> {
        self.model.kin.task(q)
    }

    /// The target the current reference answers, `p^k`.
    pub fn p(&self) -> &Vector<M> {
        &self.state.p
    }

    /// The kinematics.
    pub fn kinematics(&self) -> &K {
        &self.model.kin
    }

    /// Everything that changes from cycle to cycle, one value: a copy of it taken here and put
    /// back with [`Controller::set_state`] makes the controller run on from there exactly.
    pub fn state(&self) -> &ControllerState<K, N, M, R> {
        &self.state
    }

    /// Run on from `state` (one this controller, or one built on the same model, had).
    pub fn set_state(&mut self, state: ControllerState<K, N, M, R>) {
        self.state = state;
    }

    /// The joint limiter (bounds per period).
    pub fn limiter(&self) -> &JointLimiter<N> {
        &self.model.limiter
    }

    /// Replace the limiter (step 6's clamp and scaling) and keep the guard's bounds: for tests
    /// that show the guard catches a limiter that lets a bad reference through.
    pub fn with_limiter(mut self, limiter: JointLimiter<N>) -> Self {
        self.model.limiter = limiter;
        self
    }

    /// Stamp the end of the cycle's own phases with `clock` (ns; the controller process's
    /// monotonic clock) into [`CycleReport::stamps`]: two calls a stepping cycle, none in a
    /// holding one. It changes no result: a replay runs without one.
    pub fn with_clock(mut self, clock: fn() -> u64) -> Self {
        self.model.clock = clock;
        self
    }

    /// Output-guard trips so far.
    pub fn guard_trips(&self) -> u64 {
        self.state.guard_trips
    }

    /// The latched fault ([`Fault::None`]: none).
    pub fn fault(&self) -> Fault {
        self.state.fault
    }

    /// The [`SetpointCheck`] of the newest setpoint received.
    pub fn setpoint_check(&self) -> SetpointCheck {
        self.state.check
    }

    /// Stamp of the setpoint the reference answers (0: none).
    pub fn setpoint_stamp_ns(&self) -> u64 {
        self.state.setpoint_stamp_ns
    }

    /// Setpoints refused so far, and of those the ones from another source.
    pub fn refused_setpoints(&self) -> (u64, u64) {
        (self.state.refused, self.state.stream.other_source_count())
    }

    /// Stop following setpoints: from the next cycle on the arm holds, braking to rest (call
    /// cycles until [`Controller::at_rest`], then [`Controller::shutdown_reference`]).
    pub fn request_stop(&mut self) {
        self.state.stopping = true;
    }

    /// Whether the reference is at rest (its last step and that step's change zero).
    pub fn at_rest(&self) -> bool {
        self.state.motion.is_at_rest()
    }

    /// Offer the setpoint `sp` from publisher `origin` (iceoryx2's publisher id; any fixed
    /// value for a single source) that arrived at `now`: checked, then taken into the stream
    /// or refused. Returns its [`SetpointCheck`]; the next cycle reports it.
    pub fn offer(&mut self, sp: &Setpoint, origin: u128, now: Instant) -> SetpointCheck {
        let p = check_setpoint::<M>(sp, &self.model.reach, self.model.rotation_rows);
        match self.state.stream.offer(sp, p, origin, now) {
            Ok(()) => {
                self.state.check = SetpointCheck::Ok;
                self.state.offered_new = true;
                self.state.offered_reset |= sp.flags & Setpoint::FLAG_RESET != 0;
                self.state.setpoint_at = Some(now);
                self.state.setpoint_seq = sp.seq;
                self.state.setpoint_stamp_ns = sp.stamp_ns;
            }
            Err(code) => {
                self.state.check = code;
                self.state.refused += 1;
                self.state.offered_refused = true;
            }
        }
        self.state.check
    }

    /// The last reference before exit: the current posture held, a new `seq`, `SHUTDOWN` set.
    pub fn shutdown_reference(&mut self, now: Instant) -> JointReference {
        self.state.seq += 1;
        let mut r = JointReference::default();
        let mut bits = Status::SHUTDOWN;
        if self.state.setpoint_at.is_none() {
            bits |= Status::NO_SETPOINT;
        }
        if self.state.fault != Fault::None {
            bits |= Status::FAULT;
        }
        self.fill(&mut r, now, bits, 0);
        r
    }

    fn fill(&self, r: &mut JointReference, now: Instant, status_bits: Status, basis_mask: u32) {
        r.joint_count = N as u32;
        r.seq = self.state.seq;
        r.setpoint_seq = self.state.setpoint_seq;
        r.setpoint_stamp_ns = self.state.setpoint_stamp_ns;
        r.cycle_start_ns = now.as_ns();
        r.status = status_bits.bits();
        r.basis_mask = basis_mask;
        r.setpoint_check = self.state.check.code();
        r.fault = self.state.fault.code();
        r.objective = self.state.h;
        (r.task_error, r.orientation_error) = self.state.errors;
        r.q_ref[..N].copy_from_slice(self.state.motion.q.as_slice());
    }

    /// Whether a joint of the newest measured state lies farther than `bound` from the
    /// reference (a non-finite state never reaches here: it is not taken).
    fn following_error_over(&self, bound: f64) -> bool {
        (0..N).any(|i| (self.state.motion.q[i] - self.state.q_measured[i]).abs() > bound)
    }

    fn take_state(&mut self, state: &JointState, now: Instant) {
        if state.layout_version != LAYOUT_VERSION || state.joint_count as usize != N {
            return;
        }
        self.state.drive_status = state.status;
        let q = Vector::<N>::from_fn(|i, _| state.q[i]);
        if q.iter().all(|v| v.is_finite()) {
            self.state.q_measured = q;
            self.state.measured_at = Some(now);
        }
    }

    /// Run one cycle at `now`, `skipped` periods after the previous one should have run,
    /// and write the reference into `out` (its `inputs_ns`, `step_done_ns` and `publish_ns` are
    /// left for the caller to stamp).
    pub fn cycle(
        &mut self,
        now: Instant,
        skipped: u64,
        setpoint: Option<&Setpoint>,
        state: Option<&JointState>,
        out: &mut JointReference,
    ) -> CycleReport {
        let s = self.model.settings;
        if let Some(sp) = setpoint {
            self.offer(sp, 0, now);
        }
        let mut bits =
            if core::mem::take(&mut self.state.offered_refused) { Status::SETPOINT_REJECTED } else { Status::OK };
        let new_setpoint = core::mem::take(&mut self.state.offered_new);
        let reset = core::mem::take(&mut self.state.offered_reset);
        if skipped > 0 {
            bits |= Status::OVERRUN;
            if self.state.overruns.record(now, skipped) && self.state.fault == Fault::None {
                self.state.fault = Fault::Overruns;
            }
        }
        if let Some(st) = state {
            self.take_state(st, now);
        }
        let fresh = self.state.measured_at.is_some_and(|t| now.saturating_since(t) <= s.state_timeout);
        let closed = s.mode == Mode::ClosedLoop;
        let mut q_k = self.state.motion.q;
        if fresh {
            self.state.lost_cycles = 0;
            if closed {
                q_k = self.state.q_measured;
            }
        } else if closed || self.state.measured_at.is_some() {
            // Closed loop needs the state from the start; the other modes watch the robot once
            // it has reported.
            bits |= Status::PLANT_LOST;
            if self.state.measured_at.is_some() {
                self.state.lost_cycles = self.state.lost_cycles.saturating_add(1);
                if self.state.lost_cycles >= s.plant_lost_cycles && self.state.fault == Fault::None {
                    self.state.fault = Fault::PlantLost;
                }
            }
        }
        let following = fresh && self.following_error_over(s.following_error);
        self.state.following_cycles = if following { self.state.following_cycles.saturating_add(1) } else { 0 };
        if self.state.following_cycles >= s.following_error_cycles && self.state.fault == Fault::None {
            self.state.fault = Fault::FollowingError;
        }
        if self.state.drive_status != 0 && self.state.fault == Fault::None {
            self.state.fault = Fault::Drive;
        }
        if reset && self.state.fault != Fault::None && s.fault_reset == FaultReset::Command {
            let cause_gone = match self.state.fault {
                Fault::PlantLost => fresh,
                Fault::Drive => self.state.drive_status == 0,
                Fault::FollowingError => fresh && !following,
                _ => true,
            };
            if cause_gone {
                self.state.fault = Fault::None;
                self.state.overruns.reset();
                self.state.lost_cycles = 0;
                self.state.following_cycles = 0;
            }
        }
        self.state.seq += 1;
        let stale = self.state.setpoint_at.is_some_and(|t| now.saturating_since(t) > s.setpoint_timeout);
        let mut basis_mask = 0;
        let mut stamps = CycleStamps::default();
        let hold = if self.state.stopping {
            true
        } else if self.state.fault != Fault::None {
            bits |= Status::FAULT;
            true
        } else if self.state.setpoint_at.is_none() {
            bits |= Status::NO_SETPOINT;
            true
        } else if stale {
            bits |= Status::STALE;
            true
        } else {
            false
        };
        if hold {
            bits |= self.brake();
        } else {
            // Triggered: the cycle is the newest setpoint's, at its time.
            let clock = match self.state.stream.newest() {
                Some(t) if s.mode == Mode::Triggered && new_setpoint => t,
                _ => now,
            };
            let t = clock.saturating_sub(self.state.stream.delay());
            bits |= self.step(q_k, t, &mut basis_mask, &mut stamps);
        }
        self.fill(out, now, bits, basis_mask);
        CycleReport { status: bits, new_setpoint, stamps }
    }

    /// Step 4's hold: the reference brakes to rest ([`JointLimiter::brake`]), checked by the
    /// guard; were it refused, the hardest stop one period allows
    /// ([`JointLimiter::emergency_brake`]), and were that refused too, the previous reference
    /// repeated. Returns the status bits it set.
    fn brake(&mut self) -> Status {
        self.state.candidate = None;
        self.state.target.restart();
        if self.at_rest() {
            return Status::OK;
        }
        let q_next = self.state.motion.q + self.model.limiter.brake(&self.state.motion);
        let mut bits = Status::BRAKING;
        let q_next = if self.model.guard.guard(&self.state.motion, &q_next) {
            q_next
        } else {
            bits |= Status::GUARD_TRIPPED;
            self.state.guard_trips += 1;
            let hard = self.state.motion.q + self.model.limiter.emergency_brake(&self.state.motion);
            if self.model.guard.guard(&self.state.motion, &hard) {
                hard
            } else {
                self.state.motion.q
            }
        };
        self.state.motion = self.state.motion.then(q_next);
        self.measure();
        bits
    }

    /// The task error and `H` at the reference `q` against the target `p` (both just set),
    /// from one forward kinematics into the state's data, kept for the next step.
    fn measure(&mut self) {
        let q = self.state.motion.q;
        self.model.kin.forward(&q, &mut self.state.data);
        let error = self.model.kin.error_of(&q, &self.state.data, &self.state.p_prepared);
        self.state.errors = rg_model::split(&error, self.model.rotation_rows);
        self.state.h = self.model.objective.value(&q, &self.state.data);
    }

    /// Steps 5 and 6 of the module docs: the resolver step from `q_k` toward the stream's
    /// (speed-limited) target at `t`, the joint limiter, the guard. Returns the status bits
    /// it set.
    #[inline]
    fn step(&mut self, q_k: Vector<N>, t: Instant, basis_mask: &mut u32, stamps: &mut CycleStamps) -> Status {
        let s = self.model.settings;
        let mut bits = Status::OK;
        let goal = match self.state.stream.target_at(&self.model.kin, t) {
            Some((goal, phase)) => {
                if phase != Phase::Interpolated {
                    bits |= Status::EXTRAPOLATING;
                }
                goal
            }
            None => self.state.p,
        };
        if self.state.target.restarted() {
            // The first step after a hold (or the first of all): the target starts at rest where
            // the step starts, so neither it nor the resolver's feed-forward `p^{k+1} ⊖ p^k`
            // jumps from a target the reference has left.
            self.state.p = self.model.kin.task(&q_k);
            self.state.p_prepared = self.model.kin.target(&self.state.p);
        }
        // The goal's velocity as the stream tells it; triggered, a cycle is a setpoint, so its step
        // is the goal's change since the last cycle.
        let goal_step = match s.mode {
            Mode::Triggered => None,
            _ => self.state.stream.velocity_at(&self.model.kin, t).map(|v| v * s.period_s),
        };
        let next =
            self.state.target.next(&self.model.kin, &self.state.p, &self.state.p_prepared, &goal, goal_step.as_ref());
        let (p_next, p_next_prepared) = (next.p, next.prepared);
        stamps.target_ns = (self.model.clock)();
        if next.limited {
            bits |= Status::TARGET_LIMITED;
            if self.state.check == SetpointCheck::Ok {
                self.state.check = SetpointCheck::Jump;
            }
        }
        // The steps the limiter passes from `q_k`: RG holds a joint that would leave them at their
        // face and keeps the task with the others (PG and PS ignore them: not computed).
        let bounds = self.state.resolver.reads_bounds().then(|| self.model.limiter.step_box(&self.state.motion, &q_k));
        let input = StepInput { q: q_k, p_current: self.state.p, p_next, alpha: s.alpha, bounds };
        let targets = Targets { current: self.state.p_prepared, next: p_next_prepared };
        // The data at `q_k`: the reference's, or a forward kinematics of the measured state.
        let measured;
        let data = if same_posture(&q_k, &self.state.motion.q) {
            &self.state.data
        } else {
            measured = self.model.kin.data_at(&q_k);
            &measured
        };
        let out = self.state.resolver.step_from(&self.model.kin, data, &self.model.objective, &input, &targets);
        stamps.step_ns = (self.model.clock)();
        match out.status {
            StepStatus::Ok => {}
            StepStatus::Degenerate => bits |= Status::DEGENERATE,
            StepStatus::Infeasible => bits |= Status::TASK_INFEASIBLE,
            // Inputs are checked above; were one not finite, dq = 0 and the guard decides.
            StepStatus::InvalidInput => {}
        }
        if out.scale < 1.0 {
            bits |= Status::STEP_BOUNDED;
        }
        if out.held != 0 {
            bits |= Status::BOUND_HELD;
        }
        if let Some(b) = out.basis {
            for &i in b.basic() {
                *basis_mask |= 1 << i;
            }
        }
        // The goal's own motion: the step's candidate against the previous cycle's (none after a
        // hold: a goal at rest).
        let goal_step = self.state.candidate.map_or_else(Vector::zeros, |c| out.q_next - c);
        self.state.candidate = Some(out.q_next);
        let mut limited =
            self.model.limiter.limit_task_first(&self.state.motion, &out.q_next, &out.self_motion, &goal_step);
        if limited.self_motion_scale < 1.0 {
            // The self-motion gave way: the same step again with that share of α, so its
            // correction (eq 14) is the one for the motion taken, then the limiter once more.
            bits |= Status::SELF_MOTION_LIMITED;
            let input = StepInput { alpha: s.alpha * limited.self_motion_scale, ..input };
            let again = self.state.resolver.step_from(&self.model.kin, data, &self.model.objective, &input, &targets);
            limited = self.model.limiter.limit(&self.state.motion, &again.q_next, &goal_step);
        }
        if limited.clamped != 0 {
            bits |= Status::POSITION_CLAMPED;
        }
        if limited.scale < 1.0 {
            bits |= Status::VELOCITY_LIMITED;
        }
        if limited.accelerating {
            bits |= Status::ACCELERATION_LIMITED;
        }
        if limited.jerk_limited {
            bits |= Status::JERK_LIMITED;
        }
        if self.model.guard.guard(&self.state.motion, &limited.q_next) {
            self.state.motion = self.state.motion.then(limited.q_next);
            self.state.p = p_next;
            self.state.p_prepared = p_next_prepared;
            self.measure();
            bits
        } else {
            self.state.guard_trips += 1;
            bits | Status::GUARD_TRIPPED | self.brake()
        }
    }
}

/// Whether `a` and `b` are the same posture bit for bit (`-0.0` is not `0.0` to a sine), so that
/// data filled at one serves the other.
fn same_posture<const N: usize>(a: &Vector<N>, b: &Vector<N>) -> bool {
    a.iter().zip(b.iter()).all(|(a, b)| a.to_bits() == b.to_bits())
}

/// The snapshot is the state's: what [`crate::recording`] keeps at the start of every segment.
impl<K, O, const N: usize, const M: usize, const R: usize> Snapshot for Controller<K, O, N, M, R>
where
    K: Kinematics<N, M>,
    O: Objective<N, K::Data>,
{
    fn save(&self, w: &mut Words<'_>) {
        self.state.save(w);
    }

    fn restore(&mut self, r: &mut Reader<'_>) -> Result<(), SnapshotError> {
        self.state.restore(&self.model.kin, r)
    }
}

/// The state in words: the resolver's basis, the stream, the reference, its step and that
/// step's change, the previous candidate, the target, the fault, overrun, plant and drive
/// state, the counters. Starts with `N` and `M` as a check.
impl<K, const N: usize, const M: usize, const R: usize> ControllerState<K, N, M, R>
where
    K: Kinematics<N, M>,
{
    fn save(&self, w: &mut Words<'_>) {
        w.put(N as u64);
        w.put(M as u64);
        self.resolver.save(w);
        self.overruns.save(w);
        self.motion.q.save(w);
        self.motion.step.save(w);
        self.motion.change.save(w);
        w.put_option(self.candidate.as_ref(), |w, c| c.save(w));
        self.p.save(w);
        self.target.save(w);
        self.stream.save(w);
        for flag in [self.offered_refused, self.offered_new, self.offered_reset, self.stopping] {
            w.put(flag as u64);
        }
        w.put(self.refused);
        w.put_f64(self.h);
        w.put_f64(self.errors.0);
        w.put_f64(self.errors.1);
        w.put(self.setpoint_seq);
        w.put(self.setpoint_stamp_ns);
        w.put_option(self.setpoint_at.as_ref(), |w, t| w.put(t.as_ns()));
        w.put(self.check.code().into());
        self.q_measured.save(w);
        w.put_option(self.measured_at.as_ref(), |w, t| w.put(t.as_ns()));
        w.put(self.drive_status.into());
        w.put(self.lost_cycles.into());
        w.put(self.following_cycles.into());
        w.put(self.fault.code().into());
        w.put(self.seq);
        w.put(self.guard_trips);
    }

    /// [`ControllerState::save`]'s words back; `kin` prepares the targets and fills the data at
    /// the reference again (neither is saved: both follow from what is).
    fn restore(&mut self, kin: &K, r: &mut Reader<'_>) -> Result<(), SnapshotError> {
        if r.take()? != N as u64 || r.take()? != M as u64 {
            return Err(SnapshotError::Invalid);
        }
        self.resolver.restore(r)?;
        self.overruns.restore(r)?;
        self.motion.q.restore(r)?;
        self.motion.step.restore(r)?;
        self.motion.change.restore(r)?;
        self.candidate = r.take_option(|r| {
            let mut c = Vector::<N>::zeros();
            c.restore(r).map(|()| c)
        })?;
        self.p.restore(r)?;
        self.p_prepared = kin.target(&self.p);
        self.target.restore(r, |g| kin.target(g))?;
        self.stream.restore(r)?;
        self.offered_refused = r.take_bool()?;
        self.offered_new = r.take_bool()?;
        self.offered_reset = r.take_bool()?;
        self.stopping = r.take_bool()?;
        self.refused = r.take()?;
        self.h = r.take_f64()?;
        self.errors = (r.take_f64()?, r.take_f64()?);
        self.setpoint_seq = r.take()?;
        self.setpoint_stamp_ns = r.take()?;
        self.setpoint_at = r.take_option(|r| r.take().map(Instant::from_ns))?;
        self.check = SetpointCheck::from_code(r.take_u32()?).ok_or(SnapshotError::Invalid)?;
        self.q_measured.restore(r)?;
        self.measured_at = r.take_option(|r| r.take().map(Instant::from_ns))?;
        self.drive_status = r.take_u32()?;
        self.lost_cycles = r.take_u32()?;
        self.following_cycles = r.take_u32()?;
        self.fault = Fault::from_code(r.take_u32()?).ok_or(SnapshotError::Invalid)?;
        self.seq = r.take()?;
        self.guard_trips = r.take()?;
        self.data = kin.data_at(&self.motion.q);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rg_config::system::ControllerConfig;
    use rg_config::Scenario;
    use rg_core::planar::Planar;
    use rg_core::resolver::{ReducedGradient, Resolver};
    use rg_ipc::messages::{fault, setpoint_check, status};
    use rg_model::ScenarioObjective;
    use std::path::Path;

    type Fig2 = Controller<Planar<4>, ScenarioObjective<4>, 4, 2, 2>;

    fn fig2() -> Scenario {
        Scenario::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config/paper/fig2.toml")).expect("fig2")
    }

    /// A robot scenario of `config/robots`.
    fn robot(file: &str) -> Scenario {
        Scenario::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config/robots").join(file)).expect(file)
    }

    /// The controller's defaults with the Panda job's task speeds (`config/panda.toml`).
    fn panda_job() -> ControllerConfig {
        ControllerConfig { max_task_speed: 0.5, max_rotation_speed: 1.0, ..Default::default() }
    }

    /// Setpoint `k` of a path from `p0` along −x at 0.2 m/s (1 kHz), stamped 0.
    fn along_x(p0: &Vector<2>, k: u64) -> Setpoint {
        Setpoint::new(k, 0, &[p0[0] - 2e-4 * k as f64, p0[1]])
    }

    fn new(sc: &Scenario, settings: Settings, start: Option<Vector<4>>) -> Fig2 {
        Controller::new(sc.planar_model::<4>().expect("4 joints"), Method::Rg, settings, start)
    }

    /// 1 kHz, the paper's step sizes allowed (as the paper-replay configs do).
    fn settings(mode: Mode) -> Settings {
        let c = ControllerConfig {
            mode,
            max_joint_velocity: 250.0,
            max_joint_acceleration: 1e6,
            max_joint_jerk: 1e12,
            max_task_speed: 50.0,
            max_task_acceleration: 1e12,
            max_task_jerk: 1e18,
            ..Default::default()
        };
        c.settings(0.1)
    }

    fn controller(mode: Mode) -> Fig2 {
        new(&fig2(), settings(mode), None)
    }

    const MS: u64 = 1_000_000;

    fn state_at(q: &Vector<4>) -> JointState {
        let mut st = JointState { joint_count: 4, ..JointState::default() };
        st.q[..4].copy_from_slice(q.as_slice());
        st
    }

    #[test]
    fn holds_before_the_first_setpoint_and_refuses_bad_ones() {
        let mut c = controller(Mode::OpenLoop);
        let q0 = *c.q();
        let mut r = JointReference::default();
        let rep = c.cycle(Instant::from_ns(1), 0, None, None, &mut r);
        assert_eq!(rep.status.bits(), status::NO_SETPOINT);
        assert_eq!(*c.q(), q0);
        assert_eq!(r.seq, 1);
        let bad = Setpoint::new(1, 1, &[f64::NAN, 0.0]);
        let rep = c.cycle(Instant::from_ns(2), 0, Some(&bad), None, &mut r);
        assert_eq!(rep.status.bits(), status::NO_SETPOINT | status::SETPOINT_REJECTED);
        assert_eq!(r.setpoint_check, setpoint_check::NON_FINITE);
        assert_eq!(*c.q(), q0);
        let wrong = Setpoint::new(2, 1, &[1.0, 1.0, 0.0]);
        c.cycle(Instant::from_ns(3), 0, Some(&wrong), None, &mut r);
        assert_eq!(r.setpoint_check, setpoint_check::WRONG_DIMENSION);
        c.cycle(Instant::from_ns(4), 0, Some(&Setpoint::new(3, 1, &[10.0, 0.0])), None, &mut r);
        assert_eq!(r.setpoint_check, setpoint_check::UNREACHABLE);
        assert_eq!(*c.q(), q0);
    }

    #[test]
    fn matches_the_offline_step() {
        let sc = fig2();
        let mut c = controller(Mode::OpenLoop);
        let model = sc.planar_model::<4>().expect("4 joints");
        let p0 = model.p0();
        let target = model.target(&p0, 1);
        let mut r = JointReference::default();
        let rep = c.cycle(Instant::from_ns(10), 0, Some(&Setpoint::new(1, 5, &[target[0], target[1]])), None, &mut r);
        assert!(rep.new_setpoint);
        assert_eq!((r.setpoint_seq, r.setpoint_stamp_ns, r.status), (1, 5, 0));
        // The same step taken by the bare resolver, as the offline runner takes it: equal bits.
        let mut rg = ReducedGradient::<4, 2, 2>::new(model.resolver_config(Method::Rg));
        let input = StepInput { q: model.start, p_current: p0, p_next: target, alpha: 0.1, bounds: None };
        let out = rg.step(&model.kinematics, &mut Default::default(), &model.objective, &input);
        assert_eq!(&r.q_ref[..4], out.q_next.as_slice());
        assert_eq!(r.task_error, out.task_error_after);
        assert_eq!(r.objective, model.objective.value(&out.q_next, &model.kinematics.data_at(&out.q_next)));
        let mask = out.basis.expect("RG has a basis").basic().iter().fold(0, |m, i| m | 1 << i);
        assert_eq!(r.basis_mask, mask);
    }

    /// The cycle measures the error and `H` at each new reference from one forward kinematics
    /// and builds the next step's Jacobian from its frames: the same bits as the bare
    /// resolver's own measurement, its own kinematics at every step and the objective's own
    /// kinematics. Here with an objective that reads the chain's frames (the iiwa's H1 +
    /// manipulability, position task), and with one that does not (the Panda's H1, pose task);
    /// open loop (every step from the reference, on its data), and closed loop with a measured
    /// state off the reference (every step from there, on data of its own).
    #[test]
    fn matches_the_offline_step_on_a_chain() {
        let iiwa = robot("iiwa14_position.toml").position_model().expect("7 joints, position");
        let panda = robot("panda_circle.toml").pose_model().expect("7 joints, pose");
        for lag in [0.0, 1e-8] {
            matches_the_bare_resolver::<_, _, 3, 4>(iiwa.clone(), Vector::<3>::new(2e-8, -1e-8, 1e-8), lag);
            let step = Vector::<6>::new(2e-8, -1e-8, 1e-8, 1e-8, 0.0, -2e-8);
            matches_the_bare_resolver::<_, _, 6, 1>(panda.clone(), step, lag);
        }
    }

    /// Five cycles toward `p0 + k² · step` against the bare RG resolver, bit for bit: open loop
    /// with `lag = 0`, else closed loop with the state measured `±lag` (alternating by joint)
    /// off the reference from the second cycle on (the first state is the reference itself).
    fn matches_the_bare_resolver<K, O, const M: usize, const R: usize>(
        model: Model<K, O, 7, M>,
        step: Vector<M>,
        lag: f64,
    ) where
        K: Kinematics<7, M> + Clone,
        O: Objective<7, K::Data> + Clone,
    {
        // Limits out of the way: the comparison is with the bare step.
        let free = ControllerConfig {
            mode: if lag == 0.0 { Mode::OpenLoop } else { Mode::ClosedLoop },
            max_joint_velocity: 1e6,
            max_joint_acceleration: 1e12,
            max_joint_jerk: 1e18,
            max_task_speed: 1e6,
            max_rotation_speed: 1e6,
            ..Default::default()
        };
        // A small gradient step too.
        let alpha = 1e-5;
        let mut c = Controller::<_, _, 7, M, R>::new(model.clone(), Method::Rg, free.settings(alpha), None);
        let mut rg = ReducedGradient::<7, M, R>::new(model.resolver_config(Method::Rg));
        let (p0, mut q) = (model.p0(), model.start);
        let mut r = JointReference::default();
        for k in 1..=5u64 {
            // Small moves, inside the arms' own joint velocity and acceleration limits at 1 kHz
            // from rest.
            let (p_current, target) = (*c.p(), model.kinematics.task_step(&p0, &(step * (k * k) as f64)));
            let mut state = JointState { joint_count: 7, ..JointState::default() };
            if lag != 0.0 {
                let off = if k == 1 { 0.0 } else { lag };
                q = Vector::<7>::from_fn(|i, _| q[i] + if i % 2 == 0 { off } else { -off });
                state.q[..7].copy_from_slice(q.as_slice());
            }
            let measured = (lag != 0.0).then_some(&state);
            c.cycle(Instant::from_ns(10 * k), 0, Some(&Setpoint::new(k, 5 * k, target.as_slice())), measured, &mut r);
            assert_eq!(r.status, 0, "cycle {k}");
            let out = rg.step(
                &model.kinematics,
                &mut Default::default(),
                &model.objective,
                &StepInput { q, p_current, p_next: target, alpha, bounds: None },
            );
            assert_eq!(&r.q_ref[..7], out.q_next.as_slice(), "cycle {k}");
            assert_eq!((r.task_error, r.orientation_error), model.split_error(&out.error_after), "cycle {k}");
            assert_eq!(
                r.objective,
                model.objective.value(&out.q_next, &model.kinematics.data_at(&out.q_next)),
                "cycle {k}"
            );
            q = out.q_next;
        }
    }

    /// The state is one value: a copy taken mid-run and put back replays the cycles after it
    /// bit for bit.
    #[test]
    fn a_copied_state_runs_on_exactly() {
        let sc = fig2();
        let mut c = new(&sc, settings(Mode::OpenLoop), None);
        let model = sc.planar_model::<4>().expect("4 joints");
        let p0 = model.p0();
        let mut r = JointReference::default();
        let mut run = |c: &mut Fig2, from: u64, to: u64| -> Vec<JointReference> {
            (from..to)
                .map(|k| {
                    let target = model.target(&p0, k as usize % sc.samples);
                    c.cycle(
                        Instant::from_ns(k * MS),
                        0,
                        Some(&Setpoint::new(k, k * MS, target.as_slice())),
                        None,
                        &mut r,
                    );
                    r
                })
                .collect()
        };
        run(&mut c, 1, 40);
        let saved = c.state().clone();
        let first = run(&mut c, 40, 80);
        c.set_state(saved);
        assert_eq!(run(&mut c, 40, 80), first);
    }

    #[test]
    fn the_reference_data_serves_only_its_own_posture() {
        let q = Vector::<7>::from_column_slice(&[0.0, -0.8, 0.0, -2.6, 0.0, 0.4, 0.8]);
        assert!(same_posture(&q, &q));
        let mut minus_zero = q;
        minus_zero[0] = -0.0;
        assert!(!same_posture(&q, &minus_zero), "sin(-0) is -0");
        let mut moved = q;
        moved[6] = f64::from_bits(moved[6].to_bits() + 1);
        assert!(!same_posture(&q, &moved));
    }

    #[test]
    fn a_jump_is_approached_within_the_task_bounds_and_reached_without_overshoot() {
        let (v, a, j) = (1.0, 10.0, 5000.0);
        let cfg = ControllerConfig {
            max_joint_velocity: 250.0,
            max_joint_acceleration: 1e6,
            max_joint_jerk: 1e12,
            max_task_speed: v,
            max_task_acceleration: a,
            max_task_jerk: j,
            ..Default::default()
        };
        let mut c = new(&fig2(), cfg.settings(0.1), None);
        let p0 = c.kinematics().task(c.q());
        let far = p0 + Vector::<2>::new(-0.3, 0.4); // 0.5 away
        let u = (far - p0) / 0.5;
        let mut r = JointReference::default();
        let t = 1e-3;
        let (mut p, mut d, mut dd) = (p0, Vector::<2>::zeros(), Vector::<2>::zeros());
        for k in 0..2000u64 {
            // The goal held by a stream of setpoints (one alone goes stale after 100 ms).
            let sp = Setpoint::new(k + 1, k * MS, &[far[0], far[1]]);
            let rep = c.cycle(Instant::from_ns(k * MS), 0, Some(&sp), None, &mut r);
            let step = c.p() - p;
            let change = step - d;
            assert!(step.norm() <= v * t * (1.0 + 1e-9), "cycle {k}: velocity");
            assert!(change.norm() <= a * t * t * (1.0 + 1e-9), "cycle {k}: acceleration");
            assert!((change - dd).norm() <= j * t * t * t * (1.0 + 1e-9), "cycle {k}: jerk");
            let along = (c.p() - p0).dot(&u);
            assert!(((c.p() - p0) - u * along).norm() < 1e-12, "cycle {k}: off the line");
            assert!(along <= 0.5 + 1e-12, "cycle {k}: past the goal by {}", along - 0.5);
            (p, d, dd) = (*c.p(), step, change);
            if rep.status.bits() & status::TARGET_LIMITED == 0 && k > 0 {
                assert_eq!(*c.p(), far, "reached exactly");
                // 0.5 at 1/s, 10/s², 5000/s³: 0.6 s
                assert!((590..620).contains(&k), "reached after {k} cycles");
                return;
            }
            assert_eq!(r.setpoint_check, setpoint_check::JUMP);
        }
        panic!("not reached: {}", c.p());
    }

    #[test]
    fn stale_setpoints_brake_hold_the_posture_and_resume_smoothly() {
        let mut c = controller(Mode::OpenLoop);
        let p0 = c.kinematics().task(c.q());
        let mut r = JointReference::default();
        c.cycle(Instant::from_ns(0), 0, Some(&Setpoint::new(1, 0, &[p0[0], p0[1]])), None, &mut r);
        c.cycle(Instant::from_ns(50 * MS), 0, None, None, &mut r);
        assert_eq!(r.status & status::STALE, 0, "50 ms < 100 ms timeout");
        // Stale: the self-motion brakes (the step to 0 in one period at these limits, its change
        // to 0 in the next), then the arm rests.
        let rep = c.cycle(Instant::from_ns(101 * MS), 0, None, None, &mut r);
        assert_eq!(rep.status.bits(), status::STALE | status::BRAKING);
        let held = *c.q();
        let rep = c.cycle(Instant::from_ns(102 * MS), 0, None, None, &mut r);
        assert_eq!(rep.status.bits(), status::STALE | status::BRAKING);
        assert_eq!(*c.q(), held, "the step is 0 already: only its change is released");
        let rep = c.cycle(Instant::from_ns(103 * MS), 0, None, None, &mut r);
        assert_eq!(rep.status.bits(), status::STALE);
        assert_eq!(*c.q(), held, "held, no self-motion");
        // The stream resumes 0.3 away: approached at the task speed, continuously.
        let next = p0 + Vector::<2>::new(-0.3, 0.0);
        let rep = c.cycle(Instant::from_ns(200 * MS), 0, Some(&Setpoint::new(2, 0, &[next[0], next[1]])), None, &mut r);
        assert_eq!(rep.status.bits() & status::STALE, 0);
        assert_ne!(rep.status.bits() & status::TARGET_LIMITED, 0);
    }

    #[test]
    fn a_lost_plant_latches_a_fault_that_a_reset_clears() {
        let mut c = controller(Mode::ClosedLoop);
        let mut r = JointReference::default();
        // Before any state: PLANT_LOST, own reference, never a fault.
        for k in 0..50 {
            assert_eq!(c.cycle(Instant::from_ns(k * MS), 0, None, None, &mut r).status.bits() & status::FAULT, 0);
        }
        let q = *c.q();
        let p0 = c.kinematics().task(&q);
        let sp = Setpoint::new(1, 0, &[p0[0], p0[1]]);
        let rep = c.cycle(Instant::from_ns(100 * MS), 0, Some(&sp), Some(&state_at(&q)), &mut r);
        assert_eq!(rep.status.bits() & status::PLANT_LOST, 0);
        // 20 ms state timeout, then 20 PLANT_LOST cycles latch.
        let mut latched_at = None;
        for k in 101..160 {
            let rep = c.cycle(Instant::from_ns(k * MS), 0, None, None, &mut r);
            if rep.status.bits() & status::FAULT != 0 {
                latched_at.get_or_insert(k);
            }
        }
        assert_eq!(latched_at, Some(140), "timeout at 120 ms, 20th lost cycle at 140 ms");
        assert_eq!(r.fault, fault::PLANT_LOST);
        let held = *c.q();
        // A reset without the plant back does nothing.
        let reset = Setpoint { flags: Setpoint::FLAG_RESET, ..Setpoint::new(2, 0, &[p0[0], p0[1]]) };
        assert_ne!(c.cycle(Instant::from_ns(160 * MS), 0, Some(&reset), None, &mut r).status.bits() & status::FAULT, 0);
        // The plant returns: still latched until the reset.
        assert_ne!(
            c.cycle(Instant::from_ns(161 * MS), 0, None, Some(&state_at(&held)), &mut r).status.bits() & status::FAULT,
            0
        );
        assert_eq!(*c.q(), held);
        let reset = Setpoint { seq: 3, ..reset };
        let rep = c.cycle(Instant::from_ns(162 * MS), 0, Some(&reset), Some(&state_at(&held)), &mut r);
        assert_eq!(rep.status.bits() & (status::FAULT | status::PLANT_LOST), 0);
        assert_eq!(r.fault, fault::NONE);
    }

    /// A driver reporting a fault (or an emergency stop) latches `drive`; the arm brakes and
    /// holds; a reset clears it only once the driver reports 0 again.
    #[test]
    fn the_drivers_status_latches_a_fault_until_it_clears_and_a_reset_comes() {
        let mut c = controller(Mode::OpenLoop);
        let mut r = JointReference::default();
        let q = *c.q();
        let p0 = c.kinematics().task(&q);
        c.cycle(Instant::from_ns(0), 0, Some(&Setpoint::new(1, 0, &[p0[0], p0[1]])), Some(&state_at(&q)), &mut r);
        assert_eq!(r.fault, fault::NONE);
        let estop = JointState { status: rg_ipc::messages::drive_status::EMERGENCY_STOP, ..state_at(&q) };
        let rep = c.cycle(Instant::from_ns(MS), 0, None, Some(&estop), &mut r);
        assert_ne!(rep.status.bits() & status::FAULT, 0);
        assert_eq!(r.fault, fault::DRIVE);
        let reset = |seq| Setpoint { flags: Setpoint::FLAG_RESET, ..Setpoint::new(seq, 0, &[p0[0], p0[1]]) };
        c.cycle(Instant::from_ns(2 * MS), 0, Some(&reset(2)), Some(&estop), &mut r);
        assert_eq!(r.fault, fault::DRIVE, "still pressed: the reset does nothing");
        c.cycle(Instant::from_ns(3 * MS), 0, None, Some(&state_at(&q)), &mut r);
        assert_eq!(r.fault, fault::DRIVE, "released, but latched until a reset");
        c.cycle(Instant::from_ns(4 * MS), 0, Some(&reset(3)), Some(&state_at(&q)), &mut r);
        assert_eq!(r.fault, fault::NONE);
    }

    #[test]
    fn restart_only_faults_ignore_the_reset_flag() {
        let c = ControllerConfig { fault_reset: FaultReset::Restart, overrun_fault_periods: 5, ..Default::default() };
        let mut c = new(&fig2(), c.settings(0.1), None);
        let mut r = JointReference::default();
        assert_ne!(c.cycle(Instant::from_ns(MS), 6, None, None, &mut r).status.bits() & status::FAULT, 0);
        assert_eq!(r.fault, fault::OVERRUNS);
        let p = *c.p();
        let reset = Setpoint { flags: Setpoint::FLAG_RESET, ..Setpoint::new(1, 0, &[p[0], p[1]]) };
        assert_ne!(c.cycle(Instant::from_ns(2 * MS), 0, Some(&reset), None, &mut r).status.bits() & status::FAULT, 0);
    }

    /// A fresh state farther than `following_error` from the reference, `following_error_cycles`
    /// in a row, latches `following_error` (exactly at the bound does not count, nor a state of
    /// another arm); a reset clears it only once the state is back within the bound.
    #[test]
    fn a_following_error_latches_after_its_cycles_and_a_reset_clears_it_once_back() {
        let cfg = ControllerConfig { following_error: 0.5, following_error_cycles: 3, ..Default::default() };
        // No self-motion: the reference stands, and a state's offset from it stays what it is.
        let mut c = new(&fig2(), cfg.settings(0.0), None);
        let mut r = JointReference::default();
        let q = *c.q();
        let p0 = c.kinematics().task(&q);
        let hold = |seq, flags| Setpoint { flags, ..Setpoint::new(seq, 0, &[p0[0], p0[1]]) };
        c.cycle(Instant::from_ns(0), 0, Some(&hold(1, 0)), Some(&state_at(&q)), &mut r);
        assert_eq!(c.measured(), Some((&q, Instant::from_ns(0))));
        // Off by exactly the bound on joint 2, then by more, on both sides of the reference.
        let off = |dq: f64| state_at(&(q + Vector::<4>::new(0.0, dq, 0.0, 0.0)));
        for k in 1..=5 {
            let st = off(0.5);
            c.cycle(Instant::from_ns(k * MS), 0, None, Some(&st), &mut r);
            assert_eq!(r.fault, fault::NONE, "exactly the bound, cycle {k}");
        }
        // Another arm's state (wrong joint count) is not taken, whatever it says.
        let other = JointState { joint_count: 7, ..off(2.0) };
        for k in 6..=9 {
            c.cycle(Instant::from_ns(k * MS), 0, None, Some(&other), &mut r);
            assert_eq!(r.fault, fault::NONE, "another arm's state, cycle {k}");
        }
        for (k, dq) in [(10, 0.6), (11, -0.6)] {
            let st = off(dq);
            c.cycle(Instant::from_ns(k * MS), 0, None, Some(&st), &mut r);
            assert_eq!(r.fault, fault::NONE, "{} cycles over", k - 9);
        }
        let st = off(0.6);
        c.cycle(Instant::from_ns(12 * MS), 0, None, Some(&st), &mut r);
        assert_eq!(r.fault, fault::FOLLOWING_ERROR, "the third cycle over");
        assert_eq!(c.fault(), Fault::FollowingError);
        // A reset while still off does nothing; a setpoint without the flag neither.
        c.cycle(Instant::from_ns(13 * MS), 0, Some(&hold(2, Setpoint::FLAG_RESET)), Some(&off(0.6)), &mut r);
        assert_eq!(r.fault, fault::FOLLOWING_ERROR, "still off");
        c.cycle(Instant::from_ns(14 * MS), 0, Some(&hold(3, 0)), Some(&off(0.0)), &mut r);
        assert_eq!(r.fault, fault::FOLLOWING_ERROR, "back, but no reset");
        c.cycle(Instant::from_ns(15 * MS), 0, Some(&hold(4, Setpoint::FLAG_RESET)), Some(&off(0.0)), &mut r);
        assert_eq!(r.fault, fault::NONE, "back and reset");
    }

    /// Open loop, once a state has come the controller watches it: its silence is `PLANT_LOST`
    /// and, after `plant_lost_cycles`, the fault (before any state, never).
    #[test]
    fn an_open_loop_controller_watches_the_plant_once_it_has_reported() {
        let mut c = controller(Mode::OpenLoop);
        let mut r = JointReference::default();
        let q = *c.q();
        for k in 0..30 {
            let rep = c.cycle(Instant::from_ns(k * MS), 0, None, None, &mut r);
            assert_eq!(rep.status.bits() & (status::PLANT_LOST | status::FAULT), 0, "no state yet, cycle {k}");
        }
        c.cycle(Instant::from_ns(30 * MS), 0, None, Some(&state_at(&q)), &mut r);
        let mut latched = None;
        for k in 31..80 {
            let rep = c.cycle(Instant::from_ns(k * MS), 0, None, None, &mut r);
            assert_eq!(rep.status.bits() & status::PLANT_LOST != 0, k > 50, "20 ms state timeout, cycle {k}");
            if r.fault == fault::PLANT_LOST {
                latched.get_or_insert(k);
            }
        }
        assert_eq!(latched, Some(70), "the 20th lost cycle");
    }

    /// One skipped period is `OVERRUN`, not a fault; the burst the config names is.
    #[test]
    fn an_overrun_is_reported_and_only_a_burst_latches() {
        let cfg = ControllerConfig { overrun_fault_periods: 5, ..Default::default() };
        let mut c = new(&fig2(), cfg.settings(0.1), None);
        let mut r = JointReference::default();
        let rep = c.cycle(Instant::from_ns(MS), 1, None, None, &mut r);
        assert_eq!(rep.status.bits() & (status::OVERRUN | status::FAULT), status::OVERRUN);
        assert_eq!(c.fault(), Fault::None);
        let rep = c.cycle(Instant::from_ns(10 * MS), 6, None, None, &mut r);
        assert_ne!(rep.status.bits() & status::FAULT, 0);
        assert_eq!(c.fault(), Fault::Overruns);
    }

    /// What the controller says of itself: the setpoint it answers, its check, the refusals
    /// (all, and another source's), and the last reference before exit.
    #[test]
    fn the_controller_reports_its_setpoints_refusals_and_last_reference() {
        let mut c = controller(Mode::OpenLoop);
        let mut r = JointReference::default();
        let shut = c.shutdown_reference(Instant::from_ns(7));
        assert_eq!((shut.seq, shut.status), (1, status::SHUTDOWN | status::NO_SETPOINT));
        assert_eq!((shut.joint_count, shut.cycle_start_ns), (4, 7));
        let p0 = c.kinematics().task(c.q());
        let sp = Setpoint::new(1, 42, &[p0[0], p0[1]]);
        assert_eq!(c.offer(&sp, 5, Instant::from_ns(MS)), SetpointCheck::Ok);
        assert_eq!((c.setpoint_check(), c.setpoint_stamp_ns()), (SetpointCheck::Ok, 42));
        let bad = Setpoint::new(2, 43, &[f64::NAN, 0.0]);
        assert_eq!(c.offer(&bad, 5, Instant::from_ns(MS)), SetpointCheck::NonFinite);
        assert_eq!(c.setpoint_check(), SetpointCheck::NonFinite);
        let other = Setpoint::new(1, 44, &[p0[0], p0[1]]);
        for _ in 0..2 {
            assert_eq!(c.offer(&other, 6, Instant::from_ns(MS)), SetpointCheck::OtherSource);
        }
        assert_eq!(c.refused_setpoints(), (3, 2));
        assert_eq!(c.setpoint_stamp_ns(), 42, "a refused setpoint changes nothing");
        c.cycle(Instant::from_ns(2 * MS), 0, None, None, &mut r);
        assert_eq!((r.seq, r.setpoint_seq, r.setpoint_stamp_ns), (2, 1, 42));
        let shut = c.shutdown_reference(Instant::from_ns(3 * MS));
        assert_eq!((shut.seq, shut.status), (3, status::SHUTDOWN));
        assert_eq!(&shut.q_ref[..4], c.q().as_slice());
        assert_eq!(shut.setpoint_check, setpoint_check::OTHER_SOURCE);
        // With a fault latched the last reference says so.
        let cfg = ControllerConfig { overrun_fault_periods: 5, ..Default::default() };
        let mut c = new(&fig2(), cfg.settings(0.1), None);
        c.cycle(Instant::from_ns(MS), 6, None, None, &mut r);
        let shut = c.shutdown_reference(Instant::from_ns(2 * MS));
        assert_eq!(shut.status, status::SHUTDOWN | status::NO_SETPOINT | status::FAULT);
        assert_eq!(shut.fault, fault::OVERRUNS);
    }

    /// A stop requested mid-motion: from the next cycle the reference brakes to rest, never
    /// turning back (a jerk-limited brake first ramps the acceleration down, so a step may still
    /// grow), the guard quiet, the setpoints no longer followed; then it holds.
    #[test]
    fn a_requested_stop_brakes_the_motion_to_rest_and_holds() {
        let mut c = new(&fig2(), ControllerConfig::default().settings(0.1), None);
        let mut r = JointReference::default();
        let p0 = c.kinematics().task(c.q());
        // A path at 0.2 m/s along x, for 50 ms: the joints move.
        for k in 1..=50u64 {
            c.cycle(Instant::from_ns(k * MS), 0, Some(&along_x(&p0, k)), None, &mut r);
        }
        let moving = c.state().motion.step;
        assert!(moving.amax() > 1e-4, "{moving}");
        c.request_stop();
        for k in 51..400u64 {
            let before = *c.q();
            let rep = c.cycle(Instant::from_ns(k * MS), 0, Some(&along_x(&p0, k)), None, &mut r);
            let step = c.q() - before;
            assert_eq!(rep.status.bits() & status::GUARD_TRIPPED, 0, "cycle {k}");
            for i in 0..4 {
                assert!(step[i] * moving[i] >= 0.0, "cycle {k}, joint {i}: {step} against {moving}");
            }
            assert_ne!(rep.status.bits() & status::BRAKING, 0, "cycle {k}");
            if c.at_rest() {
                let held = *c.q();
                let rep = c.cycle(Instant::from_ns((k + 1) * MS), 0, None, None, &mut r);
                assert_eq!(rep.status.bits() & status::BRAKING, 0, "at rest");
                assert_eq!(*c.q(), held, "held");
                assert_eq!(c.guard_trips(), 0);
                return;
            }
        }
        panic!("not at rest");
    }

    /// Triggered, a cycle is its setpoint's, at its stamp: past it nothing is extrapolated
    /// (whatever the arrival time), and the goal's step is its change since the last cycle, not
    /// the stamps' rate. A steady stream stamped 10 ms apart, one setpoint a cycle, 20 µm each:
    /// once the target has caught up it is the goal itself (TARGET_LIMITED clear); read at the
    /// stamps' rate the goal would seem to move a tenth of that and the target stay limited.
    #[test]
    fn a_triggered_cycle_is_its_setpoint_s_at_its_stamp() {
        let cfg = ControllerConfig { mode: Mode::Triggered, max_extrapolation_ms: 20.0, ..Default::default() };
        let mut c = new(&fig2(), cfg.settings(0.0), None);
        let p0 = c.kinematics().task(c.q());
        let mut r = JointReference::default();
        for k in 0..200u64 {
            let x = p0[0] - 2e-5 * k as f64;
            let sp = Setpoint::new(k + 1, (1 + 10 * k) * MS, &[x, p0[1]]);
            // Arriving 5 ms after its stamp.
            let rep = c.cycle(Instant::from_ns((6 + 10 * k) * MS), 0, Some(&sp), None, &mut r);
            assert_eq!(rep.status.bits() & status::EXTRAPOLATING, 0, "cycle {k}");
            if k >= 150 {
                assert_eq!(rep.status.bits() & status::TARGET_LIMITED, 0, "cycle {k}");
                assert_eq!(*c.p(), Vector::<2>::new(x, p0[1]), "the setpoint itself, cycle {k}");
            }
        }
    }

    /// The step bounded by the resolver's own `max_joint_step` says so (`STEP_BOUNDED`).
    #[test]
    fn a_step_the_resolver_bounds_is_reported() {
        let mut sc = fig2();
        sc.resolver.max_joint_step = 1e-5;
        let mut c = new(&sc, settings(Mode::OpenLoop), None);
        let p0 = c.kinematics().task(c.q());
        let mut r = JointReference::default();
        let sp = Setpoint::new(1, 0, &[p0[0] - 1e-3, p0[1]]);
        let rep = c.cycle(Instant::from_ns(MS), 0, Some(&sp), None, &mut r);
        assert_ne!(rep.status.bits() & status::STEP_BOUNDED, 0, "{:#x}", rep.status.bits());
        assert!((c.q() - new(&fig2(), settings(Mode::OpenLoop), None).q()).amax() <= 1e-5 * (1.0 + 1e-12));
    }

    /// When the self-motion gives way (`SELF_MOTION_LIMITED`), the step is taken again with that
    /// share of α, so that its correction (eq 14) is the one for the motion taken: the task is
    /// kept. The Panda's circle at five times its speed, the controller's default bounds: 101 of
    /// 3000 cycles gave way, their errors at most 1.2e-8 m and 2.5e-8 rad (bounds 3× those);
    /// the same step with the whole α, α + share or α / share left 5e-7 to 1.8e-5.
    #[test]
    fn a_step_whose_self_motion_gives_way_keeps_the_task() {
        let sc = robot("panda_circle.toml");
        let model = sc.pose_model().expect("pose");
        let cfg = panda_job();
        let mut c = Controller::<_, _, 7, 6, 1>::new(model.clone(), Method::Rg, cfg.settings(0.1), None);
        let p0 = model.p0();
        let mut r = JointReference::default();
        let mut gave_way = 0;
        for k in 1..=3000u64 {
            let t = model.target(&p0, 5 * k as usize);
            let rep = c.cycle(Instant::from_ns(k * MS), 0, Some(&Setpoint::new(k, 0, t.as_slice())), None, &mut r);
            if rep.status.bits() & status::SELF_MOTION_LIMITED != 0 {
                gave_way += 1;
                assert!(r.task_error < 3.6e-8 && r.orientation_error < 7.6e-8, "cycle {k}: {r:?}");
            }
        }
        assert!(gave_way >= 50, "{gave_way}");
    }

    /// A setpoint exactly `setpoint_timeout` old is not stale yet.
    #[test]
    fn a_setpoint_is_stale_only_past_its_timeout() {
        let mut c = controller(Mode::OpenLoop);
        let p0 = c.kinematics().task(c.q());
        let mut r = JointReference::default();
        c.cycle(Instant::from_ns(0), 0, Some(&Setpoint::new(1, 0, &[p0[0], p0[1]])), None, &mut r);
        let rep = c.cycle(Instant::from_ns(100 * MS), 0, None, None, &mut r);
        assert_eq!(rep.status.bits() & status::STALE, 0, "100 ms: the timeout itself");
        let rep = c.cycle(Instant::from_ns(100 * MS + 1), 0, None, None, &mut r);
        assert_ne!(rep.status.bits() & status::STALE, 0);
    }

    /// Without a clock the cycle's stamps are 0; with one they are its readings.
    #[test]
    fn an_unclocked_controller_stamps_nothing() {
        let mut c = controller(Mode::OpenLoop);
        let p0 = c.kinematics().task(c.q());
        let mut r = JointReference::default();
        let sp = Setpoint::new(1, 0, &[p0[0] - 1e-3, p0[1]]);
        let rep = c.cycle(Instant::from_ns(MS), 0, Some(&sp), None, &mut r);
        assert_eq!(rep.stamps, CycleStamps::default());
        let mut c = controller(Mode::OpenLoop).with_clock(|| 77);
        let rep = c.cycle(Instant::from_ns(MS), 0, Some(&sp), None, &mut r);
        assert_eq!(rep.stamps, CycleStamps { target_ns: 77, step_ns: 77 });
    }

    #[test]
    fn a_closed_loop_state_far_away_moves_the_reference_at_the_velocity_limit() {
        let mut c = new(&fig2(), ControllerConfig { mode: Mode::ClosedLoop, ..Default::default() }.settings(0.1), None);
        let mut r = JointReference::default();
        let q0 = *c.q();
        let p0 = c.kinematics().task(&q0);
        let far = q0 + Vector::<4>::new(0.3, 0.0, 0.0, -0.5);
        let sp = Setpoint::new(1, 0, &[p0[0], p0[1]]);
        let rep = c.cycle(Instant::from_ns(0), 0, Some(&sp), Some(&state_at(&far)), &mut r);
        assert_ne!(rep.status.bits() & status::VELOCITY_LIMITED, 0);
        assert!((c.q() - q0).amax() <= 3e-3 * (1.0 + 1e-9), "3 rad/s at 1 kHz");
        assert_eq!(c.guard_trips(), 0);
    }

    /// A limiter that lets everything through (no position limits, a huge step bound): the
    /// guard, which keeps the model's bounds, refuses the jump and the step past the limit,
    /// repeats the previous reference and counts the trip.
    #[test]
    fn the_guard_catches_a_broken_limiter() {
        let sc = fig2();
        let c = ControllerConfig { max_joint_velocity: 3.0, max_task_speed: 50.0, ..Default::default() };
        let open = JointLimiter {
            lower: [f64::NEG_INFINITY; 4],
            upper: [f64::INFINITY; 4],
            max_step: [1e9; 4],
            max_step_change: [1e9; 4],
            max_step_jerk: [1e9; 4],
            coordinates: rg_core::limits::JointCoordinates::PlanarRelative,
        };
        let mut c = new(&sc, c.settings(0.1), None).with_limiter(open);
        let q0 = *c.q();
        let p0 = c.kinematics().task(&q0);
        let mut r = JointReference::default();
        // The paper's step moves a joint ~0.03 rad per cycle: over the 3e-3 rad bound.
        let target = p0 + Vector::<2>::new(-0.01, -0.005);
        let rep = c.cycle(Instant::from_ns(0), 0, Some(&Setpoint::new(1, 0, &[target[0], target[1]])), None, &mut r);
        assert_ne!(rep.status.bits() & status::GUARD_TRIPPED, 0, "{:#x}", rep.status.bits());
        assert_eq!(c.guard_trips(), 1);
        assert_eq!(*c.q(), q0, "the previous reference repeated");
        assert_eq!(&r.q_ref[..4], q0.as_slice());
        // With the model's limiter the same cycle is scaled instead, and the guard is quiet.
        let mut good = controller(Mode::OpenLoop);
        let rep = good.cycle(Instant::from_ns(0), 0, Some(&Setpoint::new(1, 0, &[target[0], target[1]])), None, &mut r);
        assert_eq!(rep.status.bits() & status::GUARD_TRIPPED, 0);
    }

    /// A limiter whose acceleration bound is four times the model's: the guard refuses its steps
    /// and, on a stop, its brake too, and counts each refusal (23 while moving, 2 braking here).
    #[test]
    fn the_guard_counts_the_brakes_it_refuses() {
        let c = new(&fig2(), ControllerConfig::default().settings(0.1), None);
        let model = *c.limiter();
        let loose = JointLimiter { max_step_change: model.max_step_change.map(|x| 4.0 * x), ..model };
        let mut c = c.with_limiter(loose);
        let mut r = JointReference::default();
        let p0 = c.kinematics().task(c.q());
        for k in 1..=50u64 {
            c.cycle(Instant::from_ns(k * MS), 0, Some(&along_x(&p0, k)), None, &mut r);
        }
        let moving = c.guard_trips();
        assert!(moving > 0);
        c.request_stop();
        let mut tripped = 0;
        for k in 51..400u64 {
            let rep = c.cycle(Instant::from_ns(k * MS), 0, None, None, &mut r);
            tripped += u64::from(rep.status.bits() & status::GUARD_TRIPPED != 0);
            if c.at_rest() {
                break;
            }
        }
        assert!(c.at_rest());
        assert!(tripped > 0);
        assert_eq!(c.guard_trips(), moving + tripped);
    }

    /// A controller restored from a snapshot into a fresh one built from the same scenario
    /// continues exactly as the original: same references, bit for bit.
    #[test]
    fn a_restored_snapshot_continues_bit_for_bit() {
        let mut a = controller(Mode::ClosedLoop);
        let p0 = a.kinematics().task(a.q());
        let mut r = JointReference::default();
        let target = |k: u64| Setpoint::new(k, k * MS, &[p0[0] - 1e-4 * k as f64, p0[1] + 5e-5 * k as f64]);
        for k in 1..40u64 {
            let st = state_at(&(a.q() * 0.999));
            a.cycle(Instant::from_ns(k * MS), u64::from(k == 7), Some(&target(k)), Some(&st), &mut r);
        }
        let mut words = [0u64; 4096];
        let mut w = Words::new(&mut words);
        a.save(&mut w);
        assert!(!w.overflowed());
        let n = w.len();
        let mut b = new(&fig2(), settings(Mode::ClosedLoop), Some(Vector::repeat(0.3)));
        b.restore(&mut Reader::new(&words[..n])).expect("restore");
        let (mut ra, mut rb) = (JointReference::default(), JointReference::default());
        for k in 40..120u64 {
            let st = state_at(&(a.q() * 0.999));
            let sp = (k % 3 == 0).then(|| target(k));
            a.cycle(Instant::from_ns(k * MS), 0, sp.as_ref(), Some(&st), &mut ra);
            b.cycle(Instant::from_ns(k * MS), 0, sp.as_ref(), Some(&st), &mut rb);
            assert_eq!(bytemuck::bytes_of(&ra), bytemuck::bytes_of(&rb), "cycle {k}");
        }
        // Another shape or a truncated snapshot is refused.
        assert_eq!(b.restore(&mut Reader::new(&words[..n - 1])), Err(SnapshotError::Truncated));
        words[0] = 5;
        assert_eq!(b.restore(&mut Reader::new(&words[..n])), Err(SnapshotError::Invalid));
    }

    /// The Panda's pose task at its own bounds (velocity, acceleration, jerk): a path, a 300 ms
    /// pause of the stream, then one pose 2 cm and 0.1 rad away held for 800 ms. The reference
    /// approaches it without swinging through it and holds it at the resolver's accuracy, and
    /// every reference keeps all three bounds.
    #[test]
    fn a_held_pose_after_a_pause_is_reached_without_overshoot_and_held() {
        let sc = robot("panda_circle.toml");
        let model = sc.pose_model().expect("pose");
        let cfg = panda_job();
        let p0 = model.p0();
        let path: Vec<_> = (0..500).map(|k| model.target(&p0, k)).collect();
        let mut c = Controller::<_, _, 7, 6, 1>::new(model, Method::Rg, cfg.settings(sc.alpha), None);
        let limiter = *c.limiter();
        let mut r = JointReference::default();
        let mut motion = Motion::at_rest(*c.q());
        let mut errors = Vec::new();
        let mut seq = 0;
        let held = c.kinematics().task_step(&path[499], &Vector::<6>::new(0.02, 0.0, -0.01, 0.0, 0.1, 0.0));
        for k in 0..1600u64 {
            let sp = match k {
                0..500 => Some(path[k as usize]),
                500..800 => None,
                _ => Some(held),
            };
            let sp = sp.map(|p| {
                seq += 1;
                Setpoint::new(seq, k * MS, p.as_slice())
            });
            c.cycle(Instant::from_ns(k * MS), 0, sp.as_ref(), None, &mut r);
            assert!(limiter.guard(&motion, c.q()), "cycle {k}");
            motion = motion.then(*c.q());
            if k >= 800 {
                errors.push(r.task_error);
            }
        }
        // Reached within 0.4 s, and from then on held at the resolver's accuracy while the spare
        // joints climb H1 (each self-motion step leaves a second-order error, corrected in the
        // next): no swing through the target, which was 5 cm (1.2e-8 m measured with the smooth
        // target, which restarts at the braked reference after the pause).
        let settled = &errors[400..];
        let worst = settled.iter().copied().fold(0.0, f64::max);
        assert!(worst < 1e-7, "{worst:e} m while held");
    }

    /// The same config at 1 and at 4 kHz with the gradient step given per second: the Panda's
    /// self-motion at a held pose (H1 climbing, the bounds in physical units too) reaches the
    /// same posture after 0.5 s, to within the discretisation.
    #[test]
    fn a_gradient_step_per_second_moves_the_spare_joints_alike_at_any_rate() {
        let sc = robot("panda_circle.toml");
        let after = |rate_hz: f64| {
            let model = sc.pose_model().expect("pose");
            let p0 = model.p0();
            let cfg = ControllerConfig { rate_hz, ..Default::default() };
            let mut c = Controller::<_, _, 7, 6, 1>::new(model, Method::Rg, cfg.settings(100.0 / rate_hz), None);
            let mut r = JointReference::default();
            let period = (1e9 / rate_hz) as u64;
            let cycles = (0.5 * rate_hz) as u64;
            for k in 0..cycles {
                c.cycle(
                    Instant::from_ns(k * period),
                    0,
                    Some(&Setpoint::new(k + 1, k * period, p0.as_slice())),
                    None,
                    &mut r,
                );
            }
            (*c.q(), r.objective)
        };
        let ((q1, h1), (q4, h4)) = (after(1000.0), after(4000.0));
        let start = sc.start_rad();
        let moved = (0..7).map(|i| (q1[i] - start[i]).abs()).fold(0.0, f64::max);
        assert!(moved > 0.05, "the spare joints moved: {moved} rad");
        // 2 % measured: the bounds' ramps are discrete, a period long.
        assert!((q1 - q4).amax() < 0.05 * moved, "{q1} vs {q4}");
        assert!((h1 - h4).abs() < 1e-3 * h1.abs().max(1e-3), "H {h1} vs {h4}");
    }

    #[test]
    fn starts_at_the_measured_posture_when_given_one() {
        let q = Vector::<4>::new(0.1, 0.2, 0.3, 0.4);
        let c = new(&fig2(), settings(Mode::OpenLoop), Some(q));
        assert_eq!(*c.q(), q);
        let c = new(&fig2(), settings(Mode::OpenLoop), Some(Vector::repeat(f64::NAN)));
        assert_eq!(c.q().as_slice(), fig2().start_rad().as_slice());
    }
}
