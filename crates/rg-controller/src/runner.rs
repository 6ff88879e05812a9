//! The controller's loop over iceoryx2: one [`Runner::pass`] per wake-up, the same code the
//! binary runs and `tests/alloc_free.rs` counts allocations around.
//!
//! A pass: wait (the absolute-deadline clock, or in `triggered` mode the `setpoint_ready`
//! event with a 10 ms timeout) → on SIGINT/SIGTERM, brake: the arm holds and the passes go on,
//! on the clock, until the reference is at rest (at most [`MAX_BRAKING`]), then stop → every
//! setpoint that arrived, in order, offered to the stream with the publisher that sent it
//! ([`Controller::offer`]), and the newest joint state → in `triggered` mode, nothing more
//! unless a setpoint came or the setpoint timeout passed (an idle pass) → one
//! [`Controller::cycle`] (the reference stamped `cycle_start_ns` at the wake, `inputs_ns` once
//! the setpoints and state are in, `step_done_ns` after the cycle) → publish the reference,
//! notify → record timing into preallocated histograms → publish telemetry → judge the pass's
//! allocations. With a [`Recorder`] (`record_seconds > 0`) the pass also snapshots the
//! controller when a segment starts (before the setpoints are offered), records every setpoint
//! offered and, after publishing, the cycle; a fault that latched or SIGUSR1 hands the
//! recording to its writer thread ([`crate::recorder`]).
//!
//! **Allocations.** A pass's count runs from the end of the previous counted pass to the end of
//! this one: its wait, any idle passes before it and whatever ran on the thread in between are
//! in it. [`rg_rt::alloc_judge::AllocationJudge`] sorts each count into *connection* and
//! *steady-state* allocations: a connection event is a change in the number of ports, or the
//! first setpoint or joint state from a publisher not heard from before. (A peer restarted after
//! `kill -9` removes its dead predecessor's ports and adds its own, possibly between two
//! passes, so the port counts may not change; its first sample arrives a few cycles later,
//! hence the judge's window looks back as well.) Steady-state must be 0.
//!
//! **Phases.** Each pass stamps the end of every phase of its cycle with the monotonic clock
//! ([`rg_ipc::messages::phase`]: setpoints, state, the cycle's target, step and limits, publish,
//! histograms, telemetry, record), nine clock reads a stepping cycle
//! ([`rg_rt::clock::stamp_cost_ns`] says what one costs: 31–34 ns on this project's VM, a TSC clock source).
//! Each phase's duration goes into its histogram ([`LoopStats::phases`]) and the telemetry
//! (`phase_ns`), so a deployment sees where its cycle's time goes without a profiler.
//!
//! **Warm-up** (`controller.warm_up`, opt-in, with `spin_us`): when the spin before a deadline
//! starts, the pass copies the controller into a shadow, runs one cycle on it at the deadline
//! and asks the setpoint subscriber whether samples wait, then spins to the deadline. The real
//! cycle then finds its code, its data and iceoryx2's in the caches. Nothing of the shadow's
//! is published or kept. It costs one cycle and one copy of the controller each period, on top
//! of the spin.
use std::time::Duration;

use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use rg_config::Mode;
use rg_core::kinematics::Kinematics;
use rg_core::objective::Objective;
use rg_ipc::messages::phase;
use rg_ipc::ports::{self, Ipc, PortError, Services};
use rg_ipc::time::Instant;
use rg_ipc::{ControllerTelemetry, JointReference, JointState, Setpoint};
use rg_rt::alloc_counter::thread_allocations;
use rg_rt::alloc_judge::AllocationJudge;
use rg_rt::clock::{monotonic_ns, PeriodicClock};
use rg_rt::stats::LatencyHistogram;

use rg_cycle::cycle::Controller;
use rg_model::Settings;

use crate::recorder::Recorder;

/// How long a triggered controller waits for a setpoint before it looks again (for SIGTERM and
/// the setpoint timeout's holding cycle).
pub const TRIGGERED_POLL: Duration = Duration::from_millis(10);

/// The longest the loop brakes after SIGINT/SIGTERM before it stops regardless.
pub const MAX_BRAKING: Duration = Duration::from_secs(2);

/// Publishers remembered as already heard (for the allocation judge's connection events).
const KNOWN_ORIGINS: usize = 4;

/// The controller's ports on one instance.
pub struct ControllerPorts {
    /// The instance's services.
    pub services: Services,
    setpoint_sub: Subscriber<Ipc, Setpoint, ()>,
    state_sub: Subscriber<Ipc, JointState, ()>,
    reference_pub: Publisher<Ipc, JointReference, ()>,
    telemetry_pub: Publisher<Ipc, ControllerTelemetry, ()>,
    reference_ready: Notifier<Ipc>,
    setpoint_ready: Option<Listener<Ipc>>,
}

impl ControllerPorts {
    /// Subscribe to setpoints and states, publish references and telemetry, notify
    /// `reference_ready`; listen on `setpoint_ready` only when `mode` is triggered (an unread
    /// listener would fill up and make the setpoint publisher's notifications fail). The
    /// reference publisher is the service's only one: a second controller is refused there.
    pub fn new(services: Services, mode: Mode) -> Result<Self, PortError> {
        Ok(Self {
            setpoint_sub: ports::subscriber(&services.setpoint, Services::SETPOINT_BUFFER)?,
            state_sub: ports::subscriber(&services.state, 4)?,
            reference_pub: ports::publisher(&services.reference)?,
            telemetry_pub: ports::publisher(&services.telemetry)?,
            reference_ready: ports::notifier(&services.reference_ready)?,
            setpoint_ready: if mode == Mode::Triggered {
                Some(ports::listener(&services.setpoint_ready)?)
            } else {
                None
            },
            services,
        })
    }

    /// Start-up's wait for where the robot stands: the first joint state of this layout with
    /// `joints` finite positions within `timeout`, polled every millisecond; a SIGINT or SIGTERM
    /// ends the wait.
    pub fn wait_for_state(&self, joints: usize, timeout: Duration) -> FirstState {
        let until = std::time::Instant::now() + timeout;
        loop {
            if let Some(s) = ports::newest(&self.state_sub) {
                let valid = s.layout_version == rg_ipc::LAYOUT_VERSION
                    && s.joint_count as usize == joints
                    && s.q[..joints.min(s.q.len())].iter().all(|v| v.is_finite());
                if valid {
                    return FirstState::State(s);
                }
            }
            if rg_rt::signal::termination_requested() {
                return FirstState::Terminated;
            }
            if std::time::Instant::now() >= until {
                return FirstState::TimedOut;
            }
            std::thread::sleep(Duration::from_millis(1));
        }
    }
}

/// What [`ControllerPorts::wait_for_state`] found.
#[derive(Debug, Clone, Copy)]
pub enum FirstState {
    /// The robot's posture.
    State(JointState),
    /// SIGINT or SIGTERM before any state.
    Terminated,
    /// No valid state within the timeout.
    TimedOut,
}

/// What a pass did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pass {
    /// SIGINT or SIGTERM: the loop ends (call [`Runner::shut_down`]).
    Stop,
    /// Triggered mode, no setpoint and the timeout not passed: nothing published.
    Idle,
    /// A cycle ran; the reference's status bits.
    Cycle(rg_ipc::messages::Status),
}

/// Preallocated latency histograms of the loop.
#[derive(Debug)]
pub struct LoopStats {
    /// Wake-up lateness (fixed-rate modes).
    pub wakeup: LatencyHistogram,
    /// Wake → reference published.
    pub compute: LatencyHistogram,
    /// Setpoint stamp → the cycle that used it.
    pub setpoint_age: LatencyHistogram,
    /// Each phase of the cycle, by [`phase`] index (`TARGET` and `STEP` of stepping cycles only).
    pub phases: [LatencyHistogram; phase::COUNT],
}

/// A pass's phase stamps: each phase's duration, ns, from the end of the one before.
#[derive(Debug, Clone, Copy)]
struct PhaseClock {
    last_ns: u64,
    ns: [u32; phase::COUNT],
}

impl PhaseClock {
    /// Phase `p` ended at `at_ns`; the next starts there.
    fn end_at(&mut self, p: usize, at_ns: u64) {
        self.ns[p] = u32::try_from(at_ns.saturating_sub(self.last_ns)).unwrap_or(u32::MAX);
        self.last_ns = at_ns.max(self.last_ns);
    }

    /// Phase `p` ends now; returns now.
    fn end(&mut self, p: usize) -> u64 {
        let now = monotonic_ns();
        self.end_at(p, now);
        now
    }
}

/// The loop's state around a [`Controller`].
pub struct Runner<K, O, const N: usize, const M: usize, const R: usize>
where
    K: Kinematics<N, M>,
{
    /// The cycle.
    pub controller: Controller<K, O, N, M, R>,
    mode: Mode,
    setpoint_timeout: rg_ipc::time::Duration,
    clock: PeriodicClock,
    reference: JointReference,
    telemetry: ControllerTelemetry,
    /// Connection vs steady-state allocations.
    pub allocations: AllocationJudge,
    /// Timing.
    pub stats: LoopStats,
    send_failures: u64,
    /// Receives that returned an error (the drain stops there; the next cycle drains again).
    receive_failures: u64,
    fingerprint: usize,
    setpoint_origins: [u128; KNOWN_ORIGINS],
    state_origin: u128,
    period: Duration,
    event_poll: Duration,
    braking_since: Option<u64>,
    recorder: Option<Recorder>,
    cycles: u64,
    last_cycle_ns: u64,
    counted_from: u64,
    phases: PhaseClock,
    warm_up: Option<WarmUp<K, O, N, M, R>>,
    pass_hook: Option<PassHook>,
}

/// A function the loop calls once a pass with the reference's `seq`, inside the region whose
/// allocations are counted ([`Runner::with_pass_hook`]): the seam a test build uses to plant a
/// fault in the real pass (`examples/planted.rs` allocates at one cycle, to prove that the
/// count and the harness's exit code 4 catch it). `rg-controller` sets none.
pub type PassHook = fn(seq: u64);

/// The shadow a warm-up cycles (module docs).
struct WarmUp<K, O, const N: usize, const M: usize, const R: usize>
where
    K: Kinematics<N, M>,
{
    shadow: Controller<K, O, N, M, R>,
    reference: JointReference,
}

impl<K, O, const N: usize, const M: usize, const R: usize> WarmUp<K, O, N, M, R>
where
    K: Kinematics<N, M> + Clone,
    O: Objective<N, K::Data> + Clone,
{
    /// Copy `controller`, run its cycle at `deadline_ns` on the copy, look at `setpoints`.
    fn run(
        &mut self,
        controller: &Controller<K, O, N, M, R>,
        setpoints: &Subscriber<Ipc, Setpoint, ()>,
        deadline_ns: u64,
    ) {
        self.shadow.clone_from(controller);
        let _ = std::hint::black_box(setpoints.has_samples());
        let at = Instant::from_ns(deadline_ns);
        std::hint::black_box(self.shadow.cycle(at, 0, None, None, &mut self.reference));
    }
}

impl<K, O, const N: usize, const M: usize, const R: usize> Runner<K, O, N, M, R>
where
    K: Kinematics<N, M> + Clone,
    O: Objective<N, K::Data> + Clone,
{
    /// A loop for `controller` on `ports`, clocked at `period` (busy-waiting the last `spin`
    /// before each deadline; zero: none) unless `settings.mode` is triggered.
    /// The controller's own phases are stamped with the monotonic clock
    /// ([`Controller::with_clock`]).
    pub fn new(
        controller: Controller<K, O, N, M, R>,
        settings: &Settings,
        period: Duration,
        spin: Duration,
        ports: &ControllerPorts,
    ) -> Self {
        Self {
            controller: controller.with_clock(monotonic_ns),
            mode: settings.mode,
            setpoint_timeout: settings.setpoint_timeout,
            clock: PeriodicClock::new(period).with_spin(spin),
            reference: JointReference::default(),
            telemetry: ControllerTelemetry::default(),
            allocations: AllocationJudge::new(),
            stats: LoopStats {
                wakeup: LatencyHistogram::new(),
                compute: LatencyHistogram::new(),
                setpoint_age: LatencyHistogram::new(),
                phases: core::array::from_fn(|_| LatencyHistogram::new()),
            },
            send_failures: 0,
            receive_failures: 0,
            fingerprint: ports.services.connection_fingerprint(),
            setpoint_origins: [0; KNOWN_ORIGINS],
            state_origin: 0,
            period,
            event_poll: Duration::ZERO,
            braking_since: None,
            recorder: None,
            cycles: 0,
            last_cycle_ns: monotonic_ns(),
            counted_from: thread_allocations(),
            phases: PhaseClock { last_ns: 0, ns: [0; phase::COUNT] },
            warm_up: None,
            pass_hook: None,
        }
    }

    /// Call `hook` once in every pass, inside the counted region ([`PassHook`]).
    pub fn with_pass_hook(mut self, hook: PassHook) -> Self {
        self.pass_hook = Some(hook);
        self
    }

    /// Warm the caches up when the spin before each deadline starts (`controller.warm_up`;
    /// module docs). Without a spin it never runs.
    pub fn with_warm_up(mut self) -> Self {
        let shadow = self.controller.clone();
        self.warm_up = Some(WarmUp { shadow, reference: JointReference::default() });
        self
    }

    /// In triggered mode, busy-poll the setpoint event for up to `poll` before blocking
    /// (`controller.poll_us`; see `rg_ipc::ports::wait_for_event_polling`).
    pub fn with_event_poll(mut self, poll: Duration) -> Self {
        self.event_poll = poll;
        self
    }

    /// Record every cycle into `recorder` (the black box).
    pub fn with_recorder(mut self, recorder: Recorder) -> Self {
        self.recorder = Some(recorder);
        self
    }

    /// Ask the recorder for a recording now, as SIGUSR1 does (nothing without one).
    pub fn request_record(&mut self) {
        if let Some(rec) = &mut self.recorder {
            rec.request();
        }
    }

    /// The recorder, for [`Recorder::finish`] after the loop.
    pub fn take_recorder(&mut self) -> Option<Recorder> {
        self.recorder.take()
    }

    /// Cycles run.
    pub fn cycles(&self) -> u64 {
        self.cycles
    }

    /// Publishes and notifications that failed.
    pub fn send_failures(&self) -> u64 {
        self.send_failures
    }

    /// Receives that failed.
    pub fn receive_failures(&self) -> u64 {
        self.receive_failures
    }

    /// The clock (overruns, longest skip).
    pub fn clock(&self) -> &PeriodicClock {
        &self.clock
    }

    /// The last reference published.
    pub fn reference(&self) -> &JointReference {
        &self.reference
    }

    /// One pass of the loop (see the module docs). Allocates nothing, locks nothing, does not
    /// panic.
    pub fn pass(&mut self, ports: &ControllerPorts) -> Pass {
        let (now, lateness, skipped) = self.wait(ports);
        self.phases.last_ns = now;
        let at = Instant::from_ns(now);
        if let Some(rec) = &mut self.recorder {
            rec.before_offers(&self.controller);
        }
        if rg_rt::signal::termination_requested() && self.braking_since.is_none() {
            self.braking_since = Some(now);
            self.controller.request_stop();
            if let Some(rec) = &mut self.recorder {
                rec.stop();
            }
        }
        if let Some(since) = self.braking_since {
            if self.controller.at_rest() || now.saturating_sub(since) > MAX_BRAKING.as_nanos() as u64 {
                return Pass::Stop;
            }
        }
        let mut new_peer = false;
        let mut any_setpoint = false;
        loop {
            let sample = match ports.setpoint_sub.receive() {
                Ok(Some(sample)) => sample,
                Ok(None) => break,
                Err(_) => {
                    self.receive_failures += 1;
                    break;
                }
            };
            let id = sample.header().publisher_id().value();
            if !self.setpoint_origins.contains(&id) {
                new_peer = true;
                self.setpoint_origins.rotate_right(1);
                self.setpoint_origins[0] = id;
            }
            self.controller.offer(sample.payload(), id, at);
            if let Some(rec) = &mut self.recorder {
                rec.offer(sample.payload(), id, now);
            }
            any_setpoint = true;
        }
        self.phases.end(phase::SETPOINTS);
        let drained = ports::newest_with_origin(&ports.state_sub);
        self.receive_failures += u64::from(drained.failed);
        let state_in = drained.newest;
        if let Some((_, id)) = state_in {
            new_peer |= id != self.state_origin;
            self.state_origin = id;
        }
        let state = state_in.map(|(v, _)| v);
        // Triggered: one cycle per setpoint, and a holding (STALE) cycle when none came for the
        // setpoint timeout, so a reader still sees the controller alive.
        if self.mode == Mode::Triggered
            && self.braking_since.is_none()
            && !any_setpoint
            && now.saturating_sub(self.last_cycle_ns) <= self.setpoint_timeout.as_ns()
        {
            return Pass::Idle;
        }
        self.last_cycle_ns = now;
        let inputs_ns = self.phases.end(phase::STATE);
        let report = self.controller.cycle(at, skipped, None, state.as_ref(), &mut self.reference);
        let stamps = report.stamps;
        // A holding cycle has neither target nor step: its brake is all limits.
        for (p, at_ns) in [(phase::TARGET, stamps.target_ns), (phase::STEP, stamps.step_ns)] {
            self.phases.end_at(p, if at_ns == 0 { self.phases.last_ns } else { at_ns });
        }
        self.reference.inputs_ns = inputs_ns;
        self.reference.step_done_ns = self.phases.end(phase::LIMITS);
        self.publish(ports, now);
        self.phases.end(phase::PUBLISH);
        self.record_histograms(lateness, stamps.target_ns != 0, report.new_setpoint, now);
        self.phases.end(phase::HISTOGRAMS);
        self.send_telemetry(ports, now, lateness);
        self.phases.end(phase::TELEMETRY);
        if let Some(rec) = &mut self.recorder {
            rec.after_cycle(now, skipped, state.as_ref(), &self.reference, rg_rt::signal::take_record_request());
        }
        let now_fingerprint = ports.services.connection_fingerprint();
        let event = new_peer || now_fingerprint != self.fingerprint;
        self.fingerprint = now_fingerprint;
        if let Some(hook) = self.pass_hook {
            hook(self.reference.seq);
        }
        let counted_to = thread_allocations();
        self.allocations.record(self.reference.seq, counted_to - self.counted_from, event);
        self.counted_from = counted_to;
        self.phases.end(phase::RECORD);
        Pass::Cycle(report.status)
    }

    /// The deadline, or the triggering event: `(woke_ns, lateness_ns, periods skipped)`.
    fn wait(&mut self, ports: &ControllerPorts) -> (u64, i64, u64) {
        if self.braking_since.is_some() && ports.setpoint_ready.is_some() {
            // Triggered and braking: no setpoint paces the loop any more; one period each.
            std::thread::sleep(self.period);
            (monotonic_ns(), 0, 0)
        } else if let Some(listener) = &ports.setpoint_ready {
            ports::wait_for_event_polling(listener, self.event_poll, TRIGGERED_POLL);
            (monotonic_ns(), 0, 0)
        } else {
            let tick = match &mut self.warm_up {
                Some(w) => {
                    let controller = &self.controller;
                    self.clock.wait_warming(|deadline| w.run(controller, &ports.setpoint_sub, deadline))
                }
                None => self.clock.wait(),
            };
            (tick.woke_ns, tick.lateness_ns(), tick.skipped)
        }
    }

    /// Publish the reference, notify.
    fn publish(&mut self, ports: &ControllerPorts, now: u64) {
        self.reference.publish_ns = monotonic_ns();
        if ports::send(&ports.reference_pub, self.reference).is_err() {
            self.send_failures += 1;
        }
        if ports.reference_ready.notify().is_err() {
            self.send_failures += 1;
        }
        self.cycles += 1;
        self.telemetry.compute_ns = self.reference.publish_ns.saturating_sub(now);
    }

    /// After the reference is out: its timing into the histograms, the phases among it (this
    /// cycle's up to the publish; telemetry and record the previous cycle's, none before the
    /// second cycle; target and step only when the cycle `stepped`).
    fn record_histograms(&mut self, lateness: i64, stepped: bool, new_setpoint: bool, now: u64) {
        self.stats.compute.record(self.telemetry.compute_ns);
        if self.mode != Mode::Triggered {
            self.stats.wakeup.record_signed(lateness);
        }
        let stamp = self.controller.setpoint_stamp_ns();
        self.telemetry.setpoint_age_ns = if stamp > 0 { now.saturating_sub(stamp) } else { 0 };
        if new_setpoint {
            self.stats.setpoint_age.record(self.telemetry.setpoint_age_ns);
        }
        for (p, &ns) in self.phases.ns.iter().enumerate().take(phase::HISTOGRAMS) {
            if stepped || !matches!(p, phase::TARGET | phase::STEP) {
                self.stats.phases[p].record(u64::from(ns));
            }
        }
        if self.cycles > 1 {
            for p in [phase::HISTOGRAMS, phase::TELEMETRY, phase::RECORD] {
                self.stats.phases[p].record(u64::from(self.phases.ns[p]));
            }
        }
    }

    /// The telemetry sample: health, timing, phases.
    fn send_telemetry(&mut self, ports: &ControllerPorts, now: u64, lateness: i64) {
        self.fill_health(now);
        self.telemetry.wakeup_lateness_ns = lateness;
        self.telemetry.phase_ns = self.phases.ns;
        if ports::send(&ports.telemetry_pub, self.telemetry).is_err() {
            self.send_failures += 1;
        }
    }

    /// The telemetry fields every sample carries, the last (`SHUTDOWN`) one included.
    fn fill_health(&mut self, now: u64) {
        let (t, r, c) = (&mut self.telemetry, &self.reference, &self.controller);
        t.status = r.status;
        t.cycle = r.seq;
        t.cycle_start_ns = now;
        t.overruns = self.clock.overruns();
        t.longest_skip = self.clock.longest_skip();
        t.allocations = self.allocations.steady();
        t.connection_allocations = self.allocations.connection();
        t.guard_trips = c.guard_trips();
        t.setpoint_check = c.setpoint_check().code();
        t.fault = c.fault().code();
        (t.refused_setpoints, t.other_source_setpoints) = c.refused_setpoints();
        // Where the reference and the newest measurement put the end effector, for a planner
        // that needs the pose (no FK of its own): a forward kinematics a cycle, and one more
        // when a new state came.
        t.task_dim = M as u32;
        let q_ref = rg_core::Vector::<N>::from_fn(|i, _| r.q_ref[i]);
        t.pose_reference[..M].copy_from_slice(c.task_at(&q_ref).as_slice());
        match c.measured() {
            Some((q, at)) if at.as_ns() != t.pose_measured_ns => {
                t.pose_measured[..M].copy_from_slice(c.task_at(q).as_slice());
                t.pose_measured_ns = at.as_ns();
            }
            _ => {}
        }
    }

    /// After the loop: close the allocation count, publish the final reference (the posture
    /// held, `SHUTDOWN` set) and telemetry; returns that reference.
    pub fn shut_down(&mut self, ports: &ControllerPorts) -> JointReference {
        self.allocations.finish();
        let now = monotonic_ns();
        self.reference = self.controller.shutdown_reference(Instant::from_ns(now));
        self.reference.publish_ns = monotonic_ns();
        let mut failed = u64::from(ports::send(&ports.reference_pub, self.reference).is_err());
        failed += u64::from(ports.reference_ready.notify().is_err());
        self.fill_health(now);
        self.telemetry.phase_ns = [0; phase::COUNT];
        failed += u64::from(ports::send(&ports.telemetry_pub, self.telemetry).is_err());
        self.send_failures += failed;
        self.reference
    }
}
