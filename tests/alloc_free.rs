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
        let input = StepInput { q, p_current: a + (b - a) * s(k), p_next: a + (b - a) * s(k + 1), alpha: 0.1 };
        q = std::hint::black_box(resolver.step(&arm, &h, &input)).q_next;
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

/// The whole control cycle as the controller runs it: receive the newest setpoint and joint
/// state from iceoryx2, one `Controller::cycle`, publish the reference, notify, publish
/// telemetry; and on the other side a peer that publishes setpoints and states and drains
/// references. All in this thread, over real shared memory, 100 000 times: 0 allocations once
/// the peers are connected (the first exchanges, where iceoryx2 maps the peers' segments, are
/// the connection allocations the controller counts apart).
fn ipc_cycles<K, O, const N: usize, const M: usize, const R: usize>(
    sc: &rg_config::Scenario,
    model: rg_config::Model<K, O, N, M>,
    tag: &str,
) -> rg_ipc::JointReference
where
    K: rg_core::kinematics::Kinematics<N, M>,
    O: rg_core::objective::Objective<N>,
{
    use rg_config::system::{ControllerConfig, Mode};
    use rg_config::Method;
    use rg_controller::cycle::{Controller, Settings};
    use rg_ipc::ports::{self, Services};
    use rg_ipc::{ControllerTelemetry, JointReference, JointState, ServiceNames, Setpoint};

    let names = ServiceNames::new(&format!("alloc_{tag}_{}", std::process::id())).expect("name");
    let node = ports::open_node("alloc-free-test").expect("node");
    let services = Services::open(&node, &names).expect("services");
    // Controller side.
    let setpoint_sub = ports::subscriber(&services.setpoint, Services::SETPOINT_BUFFER).expect("sub");
    let state_sub = ports::subscriber(&services.state, 4).expect("sub");
    let reference_pub = ports::publisher(&services.reference).expect("pub");
    let telemetry_pub = ports::publisher(&services.telemetry).expect("pub");
    let reference_ready = ports::notifier(&services.reference_ready).expect("notifier");
    // Peer side (harness + plant).
    let setpoint_pub = ports::publisher(&services.setpoint).expect("pub");
    let state_pub = ports::publisher(&services.state).expect("pub");
    let reference_sub = ports::subscriber(&services.reference, 64).expect("sub");
    let telemetry_sub = ports::subscriber(&services.telemetry, 64).expect("sub");
    let listener = ports::listener(&services.reference_ready).expect("listener");

    // The paper-replay limits of config/default.toml; `now` advances 1 ns per cycle here.
    let c = ControllerConfig {
        mode: Mode::ClosedLoop,
        max_joint_velocity: 250.0,
        max_task_speed: 50.0,
        ..ControllerConfig::default()
    };
    let p0 = model.p0();
    // The path, sampled before counting (the harness's side of the exchange, not the cycle's).
    let path: Vec<rg_core::Vector<M>> = (0..sc.samples).map(|k| model.target(&p0, k)).collect();
    let start = model.start;
    let mut controller = Controller::<K, O, N, M, R>::new(model, sc, Method::Rg, Settings::new(&c, sc.alpha), None);
    let mut reference = JointReference::default();
    let mut telemetry = ControllerTelemetry::default();
    let mut state = JointState { joint_count: N as u32, ..JointState::default() };
    state.q[..N].copy_from_slice(start.as_slice());
    let mut one = |k: u64, reference: &mut JointReference| {
        let t = &path[rg_harness::live::sample_index(k, sc.samples)];
        ports::send(&setpoint_pub, Setpoint::new(k, k, t.as_slice())).expect("setpoint");
        ports::send(&state_pub, state).expect("state");
        let sp = ports::newest(&setpoint_sub);
        let st = ports::newest(&state_sub);
        controller.cycle(k, 0, sp.as_ref(), st.as_ref(), reference);
        ports::send(&reference_pub, *reference).expect("reference");
        let _ = reference_ready.notify();
        telemetry.cycle = reference.seq;
        ports::send(&telemetry_pub, telemetry).expect("telemetry");
        let _ = listener.try_wait_all(|_| {});
        let r = ports::newest(&reference_sub).expect("a reference arrived");
        let _ = ports::newest(&telemetry_sub);
        state.q = r.q_ref;
        state.seq += 1;
        state.reference_seq = r.seq;
        r
    };
    for k in 1..=10 {
        one(k, &mut reference);
    }
    let before = thread_allocations();
    let mut last = JointReference::default();
    for k in 11..=100_010 {
        last = one(k, &mut reference);
    }
    let allocated = thread_allocations() - before;
    assert_eq!(allocated, 0, "{tag}: the IPC control cycle allocated");
    assert_eq!(last.seq, 100_010);
    assert!(last.q_ref.iter().all(|v| v.is_finite()));
    last
}

#[test]
fn hundred_thousand_ipc_cycles_allocate_nothing() {
    let sc = rg_config::Scenario::load(&common::config_dir().join("paper/fig2.toml")).expect("fig2");
    let last = ipc_cycles::<_, _, 4, 2, 2>(&sc, sc.planar_model::<4>().expect("4 joints"), "fig2");
    assert!(last.task_error < 1e-4, "{}", last.task_error);
}

/// The same on the Panda's pose task (7 joints, M = 6, the max-volume basis, H1).
#[test]
fn hundred_thousand_ipc_cycles_of_the_panda_pose_task_allocate_nothing() {
    let sc = rg_config::Scenario::load(&common::config_dir().join("robots/panda_circle.toml")).expect("panda");
    let last = ipc_cycles::<_, _, 7, 6, 1>(&sc, sc.pose_model().expect("pose"), "panda");
    assert!(
        last.task_error < 1e-6 && last.orientation_error < 1e-6,
        "{} m, {} rad",
        last.task_error,
        last.orientation_error
    );
}

/// The triggered controller's wait: an event pending or a timeout, 0 allocations (iceoryx2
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
    assert_eq!(thread_allocations() - before, 0, "the wait allocated");
}
