//! Any 136 bytes as a `Setpoint` (what a buggy or hostile peer could put in shared memory),
//! through the setpoint check and a controller cycle: no panic, and the reference is finite
//! and within the velocity bound of the previous one.
#![no_main]
use libfuzzer_sys::fuzz_target;
use rg_controller::config::ControllerConfig;
use rg_controller::cycle::{Controller, Settings};
use rg_controller::safety::{check_setpoint, Reach};
use rg_controller::scenario::{Method, Scenario};
use rg_ipc::{JointReference, Setpoint};

fuzz_target!(|data: &[u8]| {
    let size = core::mem::size_of::<Setpoint>();
    if data.len() < size {
        return;
    }
    // SAFETY: Setpoint is repr(C) of integers and floats only: every bit pattern is valid.
    let sp: Setpoint = unsafe { core::ptr::read_unaligned(data.as_ptr().cast()) };
    if let Ok(p) = check_setpoint(&sp, &Reach { r_min: 0.0, r_max: 4.0 }) {
        assert!(p.iter().all(|v| v.is_finite()) && p.norm() <= 4.0);
    }
    let sc = Scenario::load(std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../config/paper/fig2.toml")))
        .expect("fig2");
    let settings = Settings::new(&ControllerConfig::default(), sc.alpha);
    let mut c = Controller::<4, 2>::new(&sc, Method::Rg, settings, None);
    let before = *c.q();
    let mut r = JointReference::default();
    c.cycle(1_000_000, 0, Some(&sp), None, &mut r);
    let q = rg_core::Vector::<4>::from_fn(|i, _| r.q_ref[i]);
    assert!(q.iter().all(|v| v.is_finite()));
    assert!((q - before).amax() <= settings.max_joint_step * (1.0 + 1e-9));
    assert_eq!(c.guard_trips(), 0);
});
