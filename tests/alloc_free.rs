//! The resolvers allocate nothing: a counting global allocator around 100 000 steps reads 0.
//! The count is the test thread's own (`thread_allocations`): libtest's main thread allocates
//! lazily at scheduling-dependent times, which a process-wide count would pick up.
use rg_core::kinematics::Kinematics;
use rg_core::objective::{JointCoordinates, JointRange};
use rg_core::planar::Planar;
use rg_core::resolver::{ProjectedGradient, PseudoInverse, ReducedGradient, Resolver, ResolverConfig, StepInput};
use rg_core::Vector;
use rg_rt::alloc_counter::{allocations, thread_allocations, CountingAllocator};

mod common;

#[global_allocator]
static ALLOC: CountingAllocator = CountingAllocator;

fn steps<Rv: Resolver<4, 2>>(mut resolver: Rv, count: usize) -> (u64, Vector<4>) {
    // The fig2 arm and objective, walking the fig2 line back and forth.
    let arm = Planar::<4>::unit();
    let h = JointRange::<4>::symmetric([90f64.to_radians(); 4], JointCoordinates::PlanarRelative);
    let mut q = Vector::<4>::new(15f64, -15.0, 0.0, 90.0).map(f64::to_radians);
    let a = arm.task(&q);
    let b = Vector::<2>::new(2.5, 0.7);
    let before = thread_allocations();
    for k in 0..count {
        let s = |k: usize| {
            let t = (k % 400) as f64 / 199.0;
            if t <= 1.0 {
                t
            } else {
                2.0 - t
            }
        };
        let input =
            StepInput { q, p_current: a + (b - a) * s(k), p_next: a + (b - a) * s(k + 1), alpha: 0.1, bounds: None };
        q = std::hint::black_box(resolver.step(&arm, &mut Default::default(), &h, &input)).q_next;
    }
    (thread_allocations() - before, q)
}

#[test]
fn hundred_thousand_steps_allocate_nothing() {
    // The counter works: it sees an allocation made on purpose.
    let (before, before_thread) = (allocations(), thread_allocations());
    let v = std::hint::black_box(vec![1u8; 64]);
    assert!(allocations() > before, "the counting allocator is not installed");
    assert_eq!(thread_allocations(), before_thread + 1, "the thread counter missed the allocation");
    drop(v);

    let cfg = ResolverConfig::default();
    let (rg, q) = steps(ReducedGradient::<4, 2, 2>::new(cfg), 100_000);
    assert_eq!(rg, 0, "RG allocated");
    assert!(q.iter().all(|v| v.is_finite()));
    let (pg, _) = steps(ProjectedGradient::<4, 2>::new(cfg), 100_000);
    assert_eq!(pg, 0, "PG allocated");
    let (ps, _) = steps(PseudoInverse::<4, 2>::new(cfg), 100_000);
    assert_eq!(ps, 0, "PS allocated");
}

/// The bounded step allocates nothing either: the fig2 arm from its start, walking a line to `b`
/// and back that folds it into its relative-angle limits, with the limiter's box of every step
/// (`JointLimiter::step_box`), the reference limited as the cycle limits it. Returns the
/// allocations, the steps that held a joint and the last posture.
fn bounded_steps(count: usize, b: Vector<2>) -> (u64, usize, Vector<4>) {
    use rg_core::limits::Motion;
    let arm = Planar::<4>::unit();
    let r = 90f64.to_radians();
    let h = JointRange::<4>::symmetric([r; 4], JointCoordinates::PlanarRelative);
    let limiter = common::planar_limiter();
    let mut rg = ReducedGradient::<4, 2, 2>::new(ResolverConfig::default());
    let mut m = Motion::at_rest(Vector::<4>::new(15f64, -15.0, 0.0, 90.0).map(f64::to_radians));
    let a = arm.task(&m.q);
    let mut held = 0;
    let before = thread_allocations();
    for k in 0..count {
        let s = |k: usize| 1.0 - ((k % 400) as f64 / 199.0 - 1.0).abs();
        let bounds = Some(limiter.step_box(&m, &m.q));
        let input =
            StepInput { q: m.q, p_current: a + (b - a) * s(k), p_next: a + (b - a) * s(k + 1), alpha: 0.1, bounds };
        let out = std::hint::black_box(rg.step(&arm, &mut Default::default(), &h, &input));
        held += usize::from(out.held != 0);
        let l = limiter.limit_task_first(&m, &out.q_next, &out.self_motion, &Vector::zeros());
        m = m.then(l.q_next);
    }
    (thread_allocations() - before, held, m.q)
}

#[test]
fn hundred_thousand_bounded_steps_allocate_nothing() {
    let (allocated, held, q) = bounded_steps(100_000, Vector::<2>::new(-0.5, 0.5));
    assert_eq!(allocated, 0, "the bounded RG step allocated");
    assert!(held > 1000, "the bounds held a joint in {held} steps only");
    assert!(q.iter().all(|v| v.is_finite()));
}

/// The binary's own loop (`rg_controller::runner::Runner::pass`, the code `rg-controller`
/// runs) over real shared memory, with a peer in the same thread playing harness and plant, and
/// 100 000 counted cycles after the first connections: 0 allocations in the thread's count
/// around the passes and in the runner's own judgement. The peer's schedule (wall time from the
/// start of counting) drives every branch of the cycle: a stale stream (`STALE`; in triggered
/// mode idle passes and a holding cycle), a plant gone quiet (`PLANT_LOST`, then the latched
/// `FAULT` hold in closed loop), a reset, refused setpoints, a jump (`TARGET_LIMITED`), a
/// second source and a replayed `seq` (refused), and at 100 kHz overruns, velocity and
/// acceleration limiting and braking holds. The stream is interpolated (2 ms delay) and
/// extrapolated (5 ms), every other setpoint with feed-forward. The black box records it all,
/// its boxes handed to the writer thread on the latched fault and on two requests; afterwards
/// every recording written replays bit for bit. Returns the status bits seen and the last
/// reference.
fn loop_passes<K, O, const N: usize, const M: usize, const R: usize>(
    sc: &rg_config::Scenario,
    model: rg_model::Model<K, O, N, M>,
    mode: rg_config::Mode,
    method: rg_config::Method,
    tag: &str,
) -> (u32, rg_ipc::JointReference, u64)
where
    K: rg_core::kinematics::Kinematics<N, M> + Clone,
    O: rg_core::objective::Objective<N, K::Data> + Clone,
{
    use std::time::{Duration, Instant};

    use rg_config::system::ControllerConfig;
    use rg_controller::recorder::{Recorder, Target};
    use rg_controller::runner::{ControllerPorts, Pass, Runner};
    use rg_cycle::cycle::Controller;
    use rg_ipc::ports::{self, Services};
    use rg_ipc::{JointState, ServiceNames, Setpoint};

    let _ = rg_rt::sched::set_timer_slack_ns(1);
    let names = ServiceNames::new(&format!("alloc_{tag}_{}", std::process::id())).expect("name");
    let node = ports::open_node("alloc-free-test").expect("node");
    let ports_ = ControllerPorts::new(Services::open(&node, &names).expect("services"), mode).expect("ports");
    // The peer (harness + plant) on its own services handle.
    let peer = Services::open(&node, &names).expect("services");
    let setpoint_pub = ports::publisher(&peer.setpoint).expect("pub");
    let second_pub = ports::publisher(&peer.setpoint).expect("pub");
    let setpoint_ready = ports::notifier(&peer.setpoint_ready).expect("notifier");
    let state_pub = ports::publisher(&peer.state).expect("pub");
    let reference_sub = ports::subscriber(&peer.reference, 64).expect("sub");
    let telemetry_sub = ports::subscriber(&peer.telemetry, 64).expect("sub");

    // 100 kHz: every wait is a real sleep on the clock, often overrun on this machine.
    let c = ControllerConfig {
        mode,
        method,
        rate_hz: 100_000.0,
        max_joint_velocity: 250.0,
        max_joint_acceleration: 1e7,
        max_joint_jerk: 1e13,
        max_task_speed: 50.0,
        setpoint_timeout_ms: 20.0,
        interpolation_delay_ms: 2.0,
        max_extrapolation_ms: 5.0,
        state_timeout_ms: 5.0,
        plant_lost_cycles: 20,
        ..ControllerConfig::default()
    };
    let settings = c.settings(sc.alpha);
    let p0 = model.p0();
    let path: Vec<rg_core::Vector<M>> = (0..sc.samples).map(|k| model.target(&p0, k)).collect();
    let reach = model.reach;
    let start = model.start;
    let replay_model = model.clone();
    let controller = Controller::<K, O, N, M, R>::new(model, method, settings, None);
    // The black box as the binary starts it: 2000 cycles (20 ms here) a box, so the rings
    // wrap and snapshot hundreds of times, and a latched fault or a request hands a box over.
    let record_dir = common::temp_dir(&format!("alloc-{tag}")).join("recordings");
    let _ = std::fs::remove_dir_all(&record_dir);
    let origin = rg_cycle::recording::Provenance { instance: tag.into(), ..Default::default() };
    let target = Target { dir: record_dir.clone(), origin, shape: (N, M) };
    let recorder = Recorder::start(2000, target).expect("recorder");
    // The Panda's loop warms its caches up before each deadline (`controller.warm_up`): a
    // spin of 2 µs, the cycle run on a shadow copy when it starts.
    let warm_up = tag == "panda";
    let spin = if warm_up { Duration::from_micros(2) } else { Duration::ZERO };
    let mut runner = Runner::new(controller, &settings, Duration::from_secs_f64(1.0 / c.rate_hz), spin, &ports_)
        .with_recorder(recorder);
    if warm_up {
        runner = runner.with_warm_up();
    }
    let mut state = JointState { joint_count: N as u32, ..JointState::default() };
    state.q[..N].copy_from_slice(start.as_slice());
    let (mut seen, mut cycles, mut k) = (0u32, 0u64, 0u64);
    let mut counted = None;
    let mut t0 = Instant::now();
    let mut last = rg_ipc::JointReference::default();
    let mut requests = vec![350u64, 550];
    const WARM_UP: u64 = 40;
    const COUNTED: u64 = 100_000;
    // The schedule, in ms after counting began; it ends by 600 ms, the run by COUNTED cycles.
    let mut far_jump = Event::new(95, 5);
    let mut nan = Event::new(400, 5);
    let mut jump = Event::new(450, 2);
    let mut reset = Event::new(300, 3);
    let mut replayed = Event::new(500, 3);
    let mut second = Event::new(520, 3);
    // The two silences: the stream's from 100 ms (once the far jump is out) until STALE was
    // seen and 60 ms passed; the plant's from 200 ms until, in closed loop, PLANT_LOST was seen
    // and 60 ms passed (open loop and triggered do not watch the plant: 60 ms). Counted by
    // what the loop answered, a descheduled thread cannot miss them.
    let mut stream_pause = Silence::new(100, 60, Some(rg_ipc::messages::status::STALE));
    let plant_lost = (mode == rg_config::Mode::ClosedLoop).then_some(rg_ipc::messages::status::PLANT_LOST);
    let mut plant_pause = Silence::new(200, 60, plant_lost);
    // Where an allocation happened, should one happen: the first few (cycle, ms, phase, count).
    let mut blame = Blame::default();
    let mut phases = PhaseCheck::default();
    loop {
        let t = t0.elapsed().as_millis() as u64;
        blame.phase(k, t, "between passes");
        if k == WARM_UP {
            counted = Some(thread_allocations());
            blame = Blame { last: thread_allocations(), ..Blame::default() };
            t0 = Instant::now();
        }
        let counting = counted.is_some();
        // The pause begins once the farther jump has gone out, however late that was.
        if k > 0 && !(counting && stream_pause.on(t, far_jump.done())) {
            let target = &path[rg_harness::live::sample_index(k, sc.samples)];
            let mut sp = Setpoint::new(k, rg_rt::clock::monotonic_ns(), target.as_slice());
            if k % 2 == 0 {
                sp.flags |= Setpoint::FLAG_FEED_FORWARD;
            }
            if nan.now(counting, t) {
                sp.target[0] = f64::NAN;
            }
            if jump.now(counting, t) {
                // Pulled toward the reach centre: reachable, far (a jump).
                for i in 0..M.min(3) {
                    sp.target[i] = reach.centre[i] + (sp.target[i] - reach.centre[i]) * 0.7;
                }
            }
            if far_jump.now(counting, t) {
                // A farther jump just before the pause: the reference still approaches it at
                // the task speed when the stream goes stale (so the hold must brake; a
                // converged reference may be exactly at rest by then).
                for i in 0..M.min(3) {
                    sp.target[i] = reach.centre[i] + (sp.target[i] - reach.centre[i]) * 0.4;
                }
            }
            // The reset only once the plant is back (its cause gone), however late that was.
            if plant_pause.over && reset.now(counting, t) {
                sp.flags |= Setpoint::FLAG_RESET;
            }
            if replayed.now(counting, t) {
                // A replay of an old setpoint.
                sp.seq = k.saturating_sub(20).max(1);
            }
            ports::send(&setpoint_pub, sp).expect("setpoint");
            if second.now(counting, t) {
                ports::send(&second_pub, sp).expect("second source");
            }
            let _ = setpoint_ready.notify();
        }
        blame.phase(k, t, "the peer's setpoints");
        if counting && requests.first().is_some_and(|&at| t >= at) {
            requests.remove(0);
            runner.request_record(); // as SIGUSR1 does (the signal's flag is the process's)
        }
        if !(counting && plant_pause.on(t, true)) {
            state.seq += 1;
            ports::send(&state_pub, state).expect("state");
        }
        blame.phase(k, t, "the peer's state and the record request");
        match runner.pass(&ports_) {
            Pass::Stop => panic!("no signal was sent"),
            Pass::Idle => {}
            Pass::Cycle(bits) => {
                if counting {
                    seen |= bits.bits();
                    cycles += 1;
                    stream_pause.saw(bits.bits());
                    plant_pause.saw(bits.bits());
                }
            }
        }
        blame.phase(k, t, "the runner's pass");
        k += 1;
        if let Some(r) = ports::newest(&reference_sub) {
            state.q = r.q_ref;
            state.reference_seq = r.seq;
            last = r;
        }
        if let Some(t) = ports::newest(&telemetry_sub) {
            phases.saw(&t);
        }
        blame.phase(k, t, "the peer's receives");
        if counting && cycles >= COUNTED && t > 600 {
            break;
        }
    }
    let allocated = thread_allocations() - counted.expect("counted");
    assert_eq!(allocated, 0, "{tag}: the controller's loop allocated; where: {:?}", blame.changes());
    assert_eq!(runner.allocations.steady(), 0, "{tag}: the runner's own judgement");
    assert_eq!(runner.controller.guard_trips(), 0, "{tag}");
    assert!(last.q_ref.iter().all(|v| v.is_finite()));
    phases.judge(tag, &runner.stats, runner.cycles());
    replay_recordings::<K, O, N, M, R>(runner, replay_model, method, &settings, &record_dir, tag);
    (seen, last, cycles)
}

/// The phases of the cycle in the telemetry and the runner's histograms
/// (`rg_ipc::messages::phase`): up to the limits they add up to no more than the compute time;
/// a stepping cycle has a target and a step, a holding one neither; every cycle has its
/// setpoints, state, limits and publish phases in the histograms.
#[derive(Default)]
struct PhaseCheck {
    samples: u64,
    stepping: u64,
    holding: u64,
    wrong: Vec<String>,
}

impl PhaseCheck {
    fn saw(&mut self, t: &rg_ipc::ControllerTelemetry) {
        use rg_ipc::messages::{phase, status as s};
        if t.status & s::SHUTDOWN != 0 {
            return;
        }
        self.samples += 1;
        let ns = t.phase_ns;
        let to_limits: u64 = ns[..=phase::LIMITS].iter().map(|&v| u64::from(v)).sum();
        let hold = t.status & (s::NO_SETPOINT | s::STALE | s::FAULT | s::BRAKING) != 0 && ns[phase::TARGET] == 0;
        let well = to_limits <= t.compute_ns
            && ns[phase::PUBLISH] > 0
            && ns[phase::LIMITS] > 0
            && if hold { ns[phase::STEP] == 0 } else { ns[phase::TARGET] > 0 && ns[phase::STEP] > 0 };
        if hold {
            self.holding += 1;
        } else {
            self.stepping += 1;
        }
        if !well && self.wrong.len() < 4 {
            self.wrong
                .push(format!("cycle {} status {:#x}: phases {ns:?}, compute {} ns", t.cycle, t.status, t.compute_ns));
        }
    }

    fn judge(&self, tag: &str, stats: &rg_controller::runner::LoopStats, cycles: u64) {
        use rg_ipc::messages::phase;
        assert!(self.wrong.is_empty(), "{tag}: {:?}", self.wrong);
        assert!(
            self.stepping > 1000 && self.holding > 0,
            "{tag}: {} stepping, {} holding samples",
            self.stepping,
            self.holding
        );
        for p in [phase::SETPOINTS, phase::STATE, phase::LIMITS, phase::PUBLISH] {
            assert_eq!(stats.phases[p].len(), cycles, "{tag}: {} recorded once a cycle", phase::NAMES[p]);
        }
        // The bookkeeping after the publish is recorded the cycle after: none for the last.
        for p in [phase::HISTOGRAMS, phase::TELEMETRY, phase::RECORD] {
            assert_eq!(stats.phases[p].len(), cycles - 1, "{tag}: {} recorded once a cycle", phase::NAMES[p]);
        }
        let steps = stats.phases[phase::STEP].len();
        assert!(steps > 0 && steps < cycles, "{tag}: {steps} steps in {cycles} cycles");
        assert_eq!(stats.phases[phase::TARGET].len(), steps, "{tag}: a target with every step");
    }
}

/// Which phase of [`loop_passes`] allocated: the thread's count is read after each phase, and
/// the first few changes are kept (cycle, ms from the start of counting, phase, allocations).
#[derive(Default)]
struct Blame {
    last: u64,
    seen: [(u64, u64, &'static str, u64); 8],
    len: usize,
}

impl Blame {
    fn phase(&mut self, k: u64, t: u64, phase: &'static str) {
        let now = thread_allocations();
        if now != self.last && self.len < self.seen.len() {
            self.seen[self.len] = (k, t, phase, now - self.last);
            self.len += 1;
        }
        self.last = now;
    }

    fn changes(&self) -> &[(u64, u64, &'static str, u64)] {
        &self.seen[..self.len]
    }
}

/// A silence of [`loop_passes`]' schedule: from `at` ms (once `ready`) for `ms` ms, and on
/// until a cycle has answered it with the status bit `until` (2 s at most); then over for good.
struct Silence {
    at: u64,
    ms: u64,
    until: Option<u32>,
    answered: bool,
    over: bool,
    began: Option<u64>,
}

impl Silence {
    fn new(at: u64, ms: u64, until: Option<u32>) -> Self {
        Self { at, ms, until, answered: until.is_none(), over: false, began: None }
    }

    /// Whether the silence is on at `t` ms.
    fn on(&mut self, t: u64, ready: bool) -> bool {
        if self.over || t < self.at || !(ready || self.began.is_some()) {
            return false;
        }
        let began = *self.began.get_or_insert(t);
        let on = t < began + self.ms || (!self.answered && t < began + 2000);
        self.over = !on;
        on
    }

    /// A cycle during the silence answered with `bits`.
    fn saw(&mut self, bits: u32) {
        if self.began.is_some() && !self.over {
            self.answered |= self.until.is_some_and(|b| bits & b != 0);
        }
    }
}

/// A one-off event of [`loop_passes`]' schedule: on every pass from `at` ms for `ms` ms, and on
/// at least [`Event::PASSES`] passes from `at` even when the thread was descheduled through the
/// whole window (a loaded CI machine can keep it off its core for longer than a few ms).
struct Event {
    at: u64,
    ms: u64,
    fired: u32,
}

impl Event {
    const PASSES: u32 = 3;

    fn new(at: u64, ms: u64) -> Self {
        Self { at, ms, fired: 0 }
    }

    /// Whether it has been on for its least number of passes.
    fn done(&self) -> bool {
        self.fired >= Self::PASSES
    }

    /// Whether the event is on at `t` ms (never before counting began).
    fn now(&mut self, counting: bool, t: u64) -> bool {
        let on = counting && t >= self.at && (t < self.at + self.ms || self.fired < Self::PASSES);
        self.fired += u32::from(on);
        on
    }
}

/// After the loop: the recorder writes its last box; every recording the run wrote replays bit
/// for bit on the same model and settings.
fn replay_recordings<K, O, const N: usize, const M: usize, const R: usize>(
    mut runner: rg_controller::runner::Runner<K, O, N, M, R>,
    model: rg_model::Model<K, O, N, M>,
    method: rg_config::Method,
    settings: &rg_model::Settings,
    dir: &std::path::Path,
    tag: &str,
) where
    K: rg_core::kinematics::Kinematics<N, M> + Clone,
    O: rg_core::objective::Objective<N, K::Data> + Clone,
{
    use rg_cycle::recording::{replay, Recording};
    let (written, failed) = runner.take_recorder().expect("recorder").finish(runner.controller.fault().code());
    assert_eq!(failed, 0, "{tag}");
    let files: Vec<_> = std::fs::read_dir(dir).expect("recordings").map(|e| e.expect("entry").path()).collect();
    assert_eq!(files.len() as u64, written, "{tag}: {files:?}");
    assert!(written >= 2, "{tag}: the requests (and a fault) wrote recordings before the shutdown one: {files:?}");
    for f in &files {
        let rec = Recording::read_file(f).expect("read");
        let mut c = rg_cycle::cycle::Controller::<K, O, N, M, R>::new(model.clone(), method, *settings, None);
        let out = replay(&mut c, &rec).expect("replay");
        // A box handed over soon after another one may hold less than a segment's worth.
        assert!(!rec.entries.is_empty(), "{tag}: {}", f.display());
        assert_eq!(out.mismatches, Vec::<usize>::new(), "{tag}: {}", f.display());
    }
}

fn expect_bits(tag: &str, seen: u32, bits: &[u32]) {
    use rg_ipc::messages::status;
    for b in bits {
        assert_ne!(
            seen & b,
            0,
            "{tag}: never saw {:?} (saw {:?})",
            status::names(*b).collect::<Vec<_>>(),
            status::names(seen).collect::<Vec<_>>()
        );
    }
}

fn fig2() -> rg_config::Scenario {
    rg_config::Scenario::load(&common::config_dir().join("paper/fig2.toml")).expect("fig2")
}

#[test]
fn the_loop_allocates_nothing_open_loop_rg() {
    use rg_ipc::messages::status as s;
    let sc = fig2();
    let (seen, _, cycles) = loop_passes::<_, _, 4, 2, 2>(
        &sc,
        sc.planar_model::<4>().expect("4"),
        rg_config::Mode::OpenLoop,
        rg_config::Method::Rg,
        "open",
    );
    assert!(cycles >= 100_000);
    expect_bits(
        "open",
        seen,
        &[
            s::STALE,
            s::SETPOINT_REJECTED,
            s::TARGET_LIMITED,
            s::OVERRUN,
            s::VELOCITY_LIMITED,
            s::ACCELERATION_LIMITED,
            s::BRAKING,
        ],
    );
}

#[test]
fn the_loop_allocates_nothing_closed_loop_pg_with_a_fault_and_its_reset() {
    use rg_ipc::messages::status as s;
    let sc = fig2();
    let (seen, last, _) = loop_passes::<_, _, 4, 2, 2>(
        &sc,
        sc.planar_model::<4>().expect("4"),
        rg_config::Mode::ClosedLoop,
        rg_config::Method::Pg,
        "closed",
    );
    expect_bits(
        "closed",
        seen,
        &[s::STALE, s::PLANT_LOST, s::FAULT, s::SETPOINT_REJECTED, s::TARGET_LIMITED, s::OVERRUN],
    );
    assert_eq!(last.fault, rg_ipc::messages::fault::NONE, "the reset cleared the fault");
}

#[test]
fn the_loop_allocates_nothing_triggered_ps_with_idle_passes() {
    use rg_ipc::messages::status as s;
    let sc = fig2();
    let (seen, _, cycles) = loop_passes::<_, _, 4, 2, 2>(
        &sc,
        sc.planar_model::<4>().expect("4"),
        rg_config::Mode::Triggered,
        rg_config::Method::Ps,
        "triggered",
    );
    assert!(cycles >= 100_000);
    expect_bits("triggered", seen, &[s::STALE, s::SETPOINT_REJECTED, s::TARGET_LIMITED]);
}

/// The same loop on the Panda's pose task (7 joints, M = 6, the max-volume basis, H1), with the
/// warm-up before each deadline.
#[test]
fn the_loop_allocates_nothing_for_the_panda_pose_task() {
    use rg_ipc::messages::status as s;
    let mut sc = rg_config::Scenario::load(&common::config_dir().join("robots/panda_circle.toml")).expect("panda");
    // Wrist joint 6 starts 10 mrad above its lower limit, where the circle drives it: the
    // bounded step holds it there (`BOUND_HELD`) and the basis leaves it.
    if let rg_config::scenario::Arm::Chain(arm) = &mut sc.arm {
        arm.start[5] = -0.0075;
    }
    let (seen, _, _) = loop_passes::<_, _, 7, 6, 1>(
        &sc,
        sc.pose_model().expect("pose"),
        rg_config::Mode::ClosedLoop,
        rg_config::Method::Rg,
        "panda",
    );
    expect_bits(
        "panda",
        seen,
        &[s::STALE, s::PLANT_LOST, s::FAULT, s::SETPOINT_REJECTED, s::TARGET_LIMITED, s::BOUND_HELD],
    );
}

/// The triggered controller's wait, blocking and busy-polling: an event pending or a timeout, 0 allocations (iceoryx2
/// 0.9.3's own `timed_wait_all` allocates once per call, which this wait avoids).
#[test]
fn the_event_wait_allocates_nothing() {
    use rg_ipc::ports::{self, Services};
    let names = rg_ipc::ServiceNames::new(&format!("alloc_wait_{}", std::process::id())).expect("name");
    let node = ports::open_node("alloc-wait-test").expect("node");
    let services = Services::open(&node, &names).expect("services");
    let listener = ports::listener(&services.setpoint_ready).expect("listener");
    let notifier = ports::notifier(&services.setpoint_ready).expect("notifier");
    // Warm up, then count.
    notifier.notify().expect("notify");
    assert!(ports::wait_for_event(&listener, std::time::Duration::from_millis(50)));
    let before = thread_allocations();
    for _ in 0..1000 {
        notifier.notify().expect("notify");
        assert!(ports::wait_for_event(&listener, std::time::Duration::from_millis(50)), "the event arrives");
    }
    for _ in 0..5 {
        assert!(!ports::wait_for_event(&listener, std::time::Duration::from_millis(1)), "a timeout");
    }
    // The opt-in low-latency wait: busy-polling, then blocking.
    let spin = std::time::Duration::from_micros(50);
    for _ in 0..1000 {
        notifier.notify().expect("notify");
        assert!(ports::wait_for_event_polling(&listener, spin, std::time::Duration::from_millis(50)));
    }
    assert!(!ports::wait_for_event_polling(&listener, spin, std::time::Duration::from_millis(1)), "a timeout");
    assert_eq!(thread_allocations() - before, 0, "the wait allocated");
}
