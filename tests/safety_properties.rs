//! Property tests of the safety layer (the CI-sized versions of the `fuzz/` targets): the
//! setpoint check, the controller fed arbitrary setpoints, states and overruns, and the
//! configuration parser fed arbitrary text.
use std::path::Path;

use proptest::prelude::*;
use rg_controller::config::{ControllerConfig, Mode};
use rg_controller::cycle::{Controller, Settings};
use rg_controller::safety::{check_setpoint, Reach};
use rg_controller::scenario::{Method, Scenario};
use rg_controller::SystemConfig;
use rg_ipc::messages::setpoint_check;
use rg_ipc::{JointReference, JointState, Setpoint};

mod common;

/// Any f64, the awkward ones often.
fn any_f64() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -5.0f64..5.0,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(1e300),
        1 => Just(-0.0),
        1 => any::<f64>(),
    ]
}

fn any_setpoint() -> impl Strategy<Value = Setpoint> {
    (
        any_f64(),
        any_f64(),
        prop_oneof![8 => Just(2u32), 1 => any::<u32>()],
        prop_oneof![8 => Just(2u32), 1 => any::<u32>()],
        any::<u32>(),
    )
        .prop_map(|(x, y, dim, version, flags)| {
            let mut sp = Setpoint::new(1, 0, &[x, y]);
            sp.task_dim = dim;
            sp.layout_version = version;
            sp.flags = flags;
            sp
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    #[test]
    fn the_setpoint_check_accepts_exactly_the_valid_ones(sp in any_setpoint()) {
        let reach = Reach { r_min: 0.5, r_max: 4.0 };
        match check_setpoint(&sp, &reach) {
            Ok(p) => {
                prop_assert!(p.iter().all(|v| v.is_finite()));
                prop_assert!(p.norm() <= 4.0 && p.norm() >= 0.5);
                prop_assert_eq!((sp.layout_version, sp.task_dim), (rg_ipc::LAYOUT_VERSION, 2));
            }
            Err(code) => {
                let finite = sp.target[0].is_finite() && sp.target[1].is_finite();
                let expected = if sp.layout_version != rg_ipc::LAYOUT_VERSION {
                    setpoint_check::WRONG_VERSION
                } else if sp.task_dim != 2 {
                    setpoint_check::WRONG_DIMENSION
                } else if !finite {
                    setpoint_check::NON_FINITE
                } else {
                    setpoint_check::UNREACHABLE
                };
                prop_assert_eq!(code, expected);
            }
        }
    }
}

#[derive(Debug, Clone)]
enum Event {
    Setpoint(Setpoint),
    State([f64; 4]),
    Nothing,
    Overrun(u64),
    Pause(u64),
}

fn any_event() -> impl Strategy<Value = Event> {
    prop_oneof![
        6 => any_setpoint().prop_map(Event::Setpoint),
        2 => [any_f64(), any_f64(), any_f64(), any_f64()].prop_map(Event::State),
        2 => Just(Event::Nothing),
        1 => (1u64..500).prop_map(Event::Overrun),
        1 => (1u64..300).prop_map(Event::Pause),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    /// Whatever arrives, every reference is finite, inside the joint limits and within the
    /// velocity bound of the previous one, and the guard never has to step in.
    #[test]
    fn the_controller_never_publishes_a_bad_reference(
        events in proptest::collection::vec(any_event(), 1..300),
        closed in any::<bool>(),
        method in prop_oneof![Just(Method::Rg), Just(Method::Pg), Just(Method::Ps)],
    ) {
        let sc = Scenario::load(&common::config_dir().join("paper/fig2.toml")).expect("fig2");
        let c = ControllerConfig {
            mode: if closed { Mode::ClosedLoop } else { Mode::OpenLoop },
            overrun_fault_periods: 200,
            ..ControllerConfig::default()
        };
        let settings = Settings::new(&c, sc.alpha);
        let mut ctl = Controller::<4, 2>::new(&sc, method, settings, None);
        let (lo, hi) = sc.limits_rad::<4>().expect("fig2 has limits");
        let mut prev = *ctl.q();
        let mut now = 0u64;
        let mut r = JointReference::default();
        for e in &events {
            now += 1_000_000;
            let mut skipped = 0;
            let (mut sp, mut st) = (None, None);
            match e {
                Event::Setpoint(s) => sp = Some(*s),
                Event::State(q) => {
                    let mut s = JointState { joint_count: 4, ..JointState::default() };
                    s.q[..4].copy_from_slice(q);
                    st = Some(s);
                }
                Event::Nothing => {}
                Event::Overrun(n) => { skipped = *n; now += n * 1_000_000; }
                Event::Pause(ms) => now += ms * 1_000_000,
            }
            ctl.cycle(now, skipped, sp.as_ref(), st.as_ref(), &mut r);
            let q = rg_core::Vector::<4>::from_fn(|i, _| r.q_ref[i]);
            prop_assert!(q.iter().all(|v| v.is_finite()), "{:?}", q);
            prop_assert!((q - prev).amax() <= settings.max_joint_step * (1.0 + 1e-9), "step {}", (q - prev).amax());
            let theta = rg_core::planar::to_relative(&q);
            for i in 0..4 {
                prop_assert!(theta[i] >= lo[i] - 1e-9 && theta[i] <= hi[i] + 1e-9, "θ{} = {}", i + 1, theta[i]);
            }
            prev = q;
        }
        prop_assert_eq!(ctl.guard_trips(), 0);
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 500, ..ProptestConfig::default() })]

    /// Arbitrary text never panics the loader, and every refusal names the file.
    #[test]
    fn config_parsing_never_panics_and_names_the_file(text in "(?s).{0,400}") {
        let path = common::config_dir().join("fuzz.toml");
        if let Err(e) = SystemConfig::parse(&text, &path) {
            prop_assert!(e.to_string().contains("fuzz.toml") || e.to_string().contains("paper"), "{}", e);
        }
    }

    /// A valid file with one `[controller]` value replaced: accepted, or refused naming a key.
    #[test]
    fn a_mutated_controller_key_is_refused_by_name(
        key in prop_oneof![
            Just("rate_hz"), Just("alpha"), Just("state_timeout_ms"), Just("setpoint_timeout_ms"),
            Just("max_task_speed"), Just("max_joint_velocity"), Just("plant_lost_cycles"), Just("spin_us"),
            Just("fifo_priority"), Just("overrun_fault_periods"),
        ],
        value in prop_oneof![
            Just("0".to_string()), Just("-1.0".to_string()), Just("nan".to_string()), Just("inf".to_string()),
            Just("1e12".to_string()), Just("\"x\"".to_string()), (-1e6f64..1e6).prop_map(|v| format!("{v:?}")),
        ],
    ) {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("config/mutated.toml");
        let text = format!("scenario = \"paper/fig2.toml\"\n[controller]\n{key} = {value}\n");
        if let Err(e) = SystemConfig::parse(&text, &path) {
            let m = e.to_string();
            prop_assert!(m.contains("mutated.toml"), "{}", m);
            prop_assert!(m.contains(key), "the message names `{}`: {}", key, m);
        }
    }
}
