//! Any 136 bytes as a `Setpoint` (what a buggy or hostile peer could put in shared memory),
//! through the setpoint check and a controller cycle of the planar arm and of the Panda's pose
//! task: no panic, and the reference is finite and within each joint's velocity bound.
#![no_main]
use libfuzzer_sys::fuzz_target;
use rg_config::system::ControllerConfig;
use rg_config::{Method, Scenario};
use rg_cycle::cycle::Controller;
use rg_cycle::safety::check_setpoint;
use rg_core::kinematics::Reach;
use rg_ipc::{JointReference, Setpoint};

fn scenario(name: &str) -> Scenario {
    Scenario::load(&std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../config")).join(name))
        .expect("scenario")
}

fuzz_target!(|data: &[u8]| {
    let size = core::mem::size_of::<Setpoint>();
    if data.len() < size {
        return;
    }
    // SAFETY: Setpoint is repr(C) of integers and floats only: every bit pattern is valid.
    let sp: Setpoint = unsafe { core::ptr::read_unaligned(data.as_ptr().cast()) };
    let reach = Reach { centre: [0.0; 3], r_min: 0.0, r_max: 4.0 };
    if let Ok(p) = check_setpoint::<2>(&sp, &reach, 0) {
        assert!(p.iter().all(|v| v.is_finite()) && p.norm() <= 4.0);
    }
    let settings = ControllerConfig::default().settings(0.1);
    let mut r = JointReference::default();

    let sc = scenario("paper/fig2.toml");
    let mut c = Controller::<_, _, 4, 2, 2>::new(sc.planar_model::<4>().expect("fig2"), Method::Rg, settings, None);
    let (before, limiter) = (*c.q(), *c.limiter());
    c.cycle(rg_ipc::time::Instant::from_ns(1_000_000), 0, Some(&sp), None, &mut r);
    for i in 0..4 {
        assert!(r.q_ref[i].is_finite() && (r.q_ref[i] - before[i]).abs() <= limiter.max_step[i] * (1.0 + 1e-9));
    }
    assert_eq!(c.guard_trips(), 0);

    let sc = scenario("robots/panda_circle.toml");
    let mut c = Controller::<_, _, 7, 6, 1>::new(sc.pose_model().expect("panda"), Method::Rg, settings, None);
    let (before, limiter) = (*c.q(), *c.limiter());
    c.cycle(rg_ipc::time::Instant::from_ns(1_000_000), 0, Some(&sp), None, &mut r);
    for i in 0..7 {
        assert!(r.q_ref[i].is_finite() && (r.q_ref[i] - before[i]).abs() <= limiter.max_step[i] * (1.0 + 1e-9));
    }
    assert_eq!(c.guard_trips(), 0);
});
