//! Property tests of the safety layer (the CI-sized versions of the `crates/rg-fuzz/` targets):
//! the setpoint check, the controller fed arbitrary setpoints, states and overruns (the planar
//! arm and the Panda's pose task), liveness (a valid stream to a reachable goal is followed
//! there), and the configuration parser fed arbitrary text.
use std::path::Path;

use proptest::prelude::*;
use rg_config::system::{ControllerConfig, Mode};
use rg_config::{Method, Scenario, SystemConfig};
use rg_core::kinematics::{Kinematics, Reach};
use rg_core::objective::Objective;
use rg_cycle::cycle::Controller;
use rg_cycle::safety::check_setpoint;
use rg_ipc::messages::setpoint_check;
use rg_ipc::{JointReference, JointState, Setpoint};
use rg_model::Model;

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

/// A setpoint of `dim` coordinates, each `any_f64` scaled by `scale`, with an occasional wrong
/// dimension or layout version and arbitrary flags.
fn any_setpoint(dim: u32, scale: f64) -> impl Strategy<Value = Setpoint> {
    (
        proptest::collection::vec(any_f64().prop_map(move |v| v * scale), 6),
        prop_oneof![8 => Just(dim), 1 => any::<u32>()],
        prop_oneof![8 => Just(rg_ipc::LAYOUT_VERSION), 1 => any::<u32>()],
        any::<u32>(),
    )
        .prop_map(move |(t, dim_sent, version, flags)| {
            let mut sp = Setpoint::new(1, 0, &t[..dim as usize]);
            sp.task_dim = dim_sent;
            sp.layout_version = version;
            sp.flags = flags;
            sp
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    #[test]
    fn the_setpoint_check_accepts_exactly_the_valid_ones(sp in any_setpoint(2, 1.0)) {
        let reach = Reach { centre: [0.0; 3], r_min: 0.5, r_max: 4.0 };
        match check_setpoint::<2>(&sp, &reach, 0) {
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
                prop_assert_eq!(code.code(), expected);
                if code.code() == setpoint_check::UNREACHABLE {
                    // Refused as unreachable only when it really is out of the annulus.
                    let r = sp.target[0].hypot(sp.target[1]);
                    prop_assert!(!(0.5..=4.0).contains(&r), "refused a reachable target at r = {}", r);
                }
            }
        }
    }
}

/// How a setpoint is timed and who sends it: `seq` moves by `seq_step` (≤ 0: a replay or a
/// repeat), the stamp lies `stamp_ms` from now (0: none; negative: late; positive: early), and
/// one of two publishers sends it.
#[derive(Debug, Clone, Copy)]
struct Timing {
    seq_step: i64,
    stamp_ms: i64,
    origin: u128,
}

fn any_timing() -> impl Strategy<Value = Timing> {
    (
        prop_oneof![8 => Just(1i64), 2 => 2i64..5, 1 => -3i64..=0],
        prop_oneof![3 => Just(0i64), 4 => -30i64..5, 1 => Just(100_000i64)],
        prop_oneof![6 => Just(1u128), 1 => Just(2u128)],
    )
        .prop_map(|(seq_step, stamp_ms, origin)| Timing { seq_step, stamp_ms, origin })
}

#[derive(Debug, Clone)]
enum Event {
    Setpoint(Setpoint, Timing),
    State([f64; 8]),
    Nothing,
    Overrun(u64),
    Pause(u64),
}

fn any_event(dim: u32, scale: f64) -> impl Strategy<Value = Event> {
    prop_oneof![
        6 => (any_setpoint(dim, scale), any_timing()).prop_map(|(s, t)| Event::Setpoint(s, t)),
        2 => proptest::array::uniform8(any_f64()).prop_map(Event::State),
        2 => Just(Event::Nothing),
        1 => (1u64..500).prop_map(Event::Overrun),
        1 => (1u64..300).prop_map(Event::Pause),
    ]
}

/// The stream's settings under test: interpolation delay and extrapolation, ms.
#[derive(Debug, Clone, Copy)]
struct Stream {
    delay_ms: f64,
    extrapolation_ms: f64,
}

fn any_stream() -> impl Strategy<Value = Stream> {
    (prop_oneof![Just(0.0), 0.0f64..50.0], prop_oneof![Just(0.0), 0.0f64..40.0])
        .prop_map(|(delay_ms, extrapolation_ms)| Stream { delay_ms, extrapolation_ms })
}

/// Feed `events` to a controller of `model`, then stop it: every reference finite, inside the
/// joint limits, within each joint's velocity bound of the previous one, its acceleration bound
/// of the previous step and its jerk bound of the previous change of step (libfranka's rule),
/// and the guard never steps in.
fn drive<K, O, const N: usize, const M: usize, const R: usize>(
    sc: &Scenario,
    model: Model<K, O, N, M>,
    method: Method,
    closed: bool,
    stream: Stream,
    events: &[Event],
) -> Result<(), TestCaseError>
where
    K: Kinematics<N, M>,
    O: Objective<N, K::Data>,
{
    let c = ControllerConfig {
        mode: if closed { Mode::ClosedLoop } else { Mode::OpenLoop },
        overrun_fault_periods: 200,
        interpolation_delay_ms: stream.delay_ms,
        max_extrapolation_ms: stream.extrapolation_ms,
        ..ControllerConfig::default()
    };
    let settings = c.settings(sc.alpha);
    let mut ctl = Controller::<K, O, N, M, R>::new(model, method, settings, None);
    let limiter = *ctl.limiter();
    let mut prev = *ctl.q();
    let mut prev_step = rg_core::Vector::<N>::zeros();
    let mut prev_change = rg_core::Vector::<N>::zeros();
    let mut now = 0u64;
    let mut seq = 0i64;
    let mut r = JointReference::default();
    let check = |r: &JointReference,
                 prev: &mut rg_core::Vector<N>,
                 prev_step: &mut rg_core::Vector<N>,
                 prev_change: &mut rg_core::Vector<N>| {
        let q = rg_core::Vector::<N>::from_fn(|i, _| r.q_ref[i]);
        prop_assert!(q.iter().all(|v| v.is_finite()), "{:?}", q);
        for i in 0..N {
            let step = q[i] - prev[i];
            prop_assert!(step.abs() <= limiter.max_step[i] * (1.0 + 1e-9), "joint {} step {}", i + 1, step);
            let change = step - prev_step[i];
            prop_assert!(
                change.abs() <= limiter.max_step_change[i] * (1.0 + 1e-9) + 1e-12,
                "joint {} change of step {} over {}",
                i + 1,
                change,
                limiter.max_step_change[i]
            );
            let jerk = (change - prev_change[i]).abs();
            prop_assert!(
                jerk <= limiter.max_step_jerk[i] * (1.0 + 1e-9) + 1e-12,
                "joint {} jerk step {} over {}",
                i + 1,
                jerk,
                limiter.max_step_jerk[i]
            );
        }
        prop_assert!(limiter.margin(&q) >= -1e-9, "outside the limits: margin {}", limiter.margin(&q));
        prop_assert!(r.task_error.is_finite() && r.orientation_error.is_finite());
        *prev_change = q - *prev - *prev_step;
        *prev_step = q - *prev;
        *prev = q;
        Ok(())
    };
    for e in events {
        now += 1_000_000;
        let mut skipped = 0;
        let (mut sp, mut st) = (None, None);
        match e {
            Event::Setpoint(s, t) => {
                seq = (seq + t.seq_step).max(0);
                let mut s = Setpoint { seq: seq as u64, ..*s };
                s.stamp_ns = if t.stamp_ms == 0 { 0 } else { (now as i64 + t.stamp_ms * 1_000_000).max(1) as u64 };
                ctl.offer(&s, t.origin, rg_ipc::time::Instant::from_ns(now));
                sp = None;
            }
            Event::State(q) => {
                let mut s = JointState { joint_count: N as u32, ..JointState::default() };
                s.q[..N].copy_from_slice(&q[..N]);
                st = Some(s);
            }
            Event::Nothing => {}
            Event::Overrun(n) => {
                skipped = *n;
                now += n * 1_000_000;
            }
            Event::Pause(ms) => now += ms * 1_000_000,
        }
        ctl.cycle(rg_ipc::time::Instant::from_ns(now), skipped, sp.as_ref(), st.as_ref(), &mut r);
        check(&r, &mut prev, &mut prev_step, &mut prev_change)?;
    }
    // Shut down: the arm brakes to rest within the same bounds.
    ctl.request_stop();
    let mut cycles = 0;
    while !ctl.at_rest() {
        now += 1_000_000;
        ctl.cycle(rg_ipc::time::Instant::from_ns(now), 0, None, None, &mut r);
        check(&r, &mut prev, &mut prev_step, &mut prev_change)?;
        cycles += 1;
        prop_assert!(cycles < 2000, "still moving after 2 s of braking");
    }
    prop_assert_eq!(ctl.guard_trips(), 0);
    Ok(())
}

/// Stream a line from the start's task point `p0` to `p0 + offset` (over `line_ms`, then the
/// end held) at `rate_hz` setpoints a second, to a controller of `model` (open loop, 1 kHz) for
/// `total_ms`: the largest distance (task units) of the last reference's task point from the
/// goal, and the largest over every joint of how far the last reference moved from the start.
fn follow<K, O, const N: usize, const M: usize, const R: usize>(
    sc: &Scenario,
    model: Model<K, O, N, M>,
    method: Method,
    stream: Stream,
    offset: [f64; 3],
    (rate_hz, line_ms, total_ms): (f64, u64, u64),
) -> (f64, f64)
where
    K: Kinematics<N, M> + Clone,
    O: Objective<N, K::Data>,
{
    let c = ControllerConfig {
        interpolation_delay_ms: stream.delay_ms,
        max_extrapolation_ms: stream.extrapolation_ms,
        ..ControllerConfig::default()
    };
    let start = model.start;
    let p0 = model.p0();
    let mut goal = p0;
    for i in 0..M.min(3) {
        goal[i] += offset[i];
    }
    let kinematics = model.kinematics.clone();
    let mut ctl = Controller::<K, O, N, M, R>::new(model, method, c.settings(sc.alpha), None);
    let mut r = JointReference::default();
    let period_ns = (1e9 / rate_hz) as u64;
    let (mut seq, mut next_ns) = (0u64, 0u64);
    for k in 1..=total_ms {
        let now = k * 1_000_000;
        if now >= next_ns {
            let s = (now as f64 / (line_ms as f64 * 1e6)).min(1.0);
            let target = p0 + (goal - p0) * s;
            seq += 1;
            ctl.offer(&Setpoint::new(seq, now, target.as_slice()), 1, rg_ipc::time::Instant::from_ns(now));
            next_ns = now + period_ns;
        }
        ctl.cycle(rg_ipc::time::Instant::from_ns(now), 0, None, None, &mut r);
    }
    let q = rg_core::Vector::<N>::from_fn(|i, _| r.q_ref[i]);
    let error = kinematics.task_delta(&kinematics.task(&q), &goal).amax();
    let moved = (q - start).amax();
    (error, moved)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    /// Liveness beside safety: a valid stream to a reachable goal is followed there (a
    /// controller that never moves, or a limiter that holds a safe step back, passes the safety
    /// properties but not this one). RG or PG, any interpolation and extrapolation, 50 Hz to
    /// 1 kHz setpoints: the planar arm's hand 0.05 to 0.2 (arm units) in any direction. Not PS:
    /// fig2 starts with θ4 at its limit, and the plain pseudo-inverse, blind to the limits, is
    /// held there short of some goals (0.0097 short of one 0.05 away, found by this test).
    #[test]
    fn a_valid_stream_to_a_reachable_goal_is_followed(
        angle in 0.0f64..std::f64::consts::TAU,
        distance in 0.05f64..0.2,
        method in prop_oneof![Just(Method::Rg), Just(Method::Pg)],
        stream in any_stream(),
        rate_hz in prop_oneof![Just(1000.0), 50.0f64..1000.0],
    ) {
        let sc = Scenario::load(&common::config_dir().join("paper/fig2.toml")).expect("fig2");
        let offset = [distance * angle.cos(), distance * angle.sin(), 0.0];
        let model = sc.planar_model::<4>().expect("4 joints");
        let (error, moved) = follow::<_, _, 4, 2, 2>(&sc, model, method, stream, offset, (rate_hz, 500, 2000));
        prop_assert!(moved > 1e-3, "the arm did not move: {moved}");
        // A residual stays in some cases: 1.0e-4 the largest seen (RG, a goal 0.05 away at
        // 2.49 rad, 277 Hz setpoints; fig2 starts with θ4 at its limit). Its cause is not run
        // down yet; the bound is 1/50 of the smallest goal's distance.
        prop_assert!(error < 1e-3, "{error} from the goal after 1.5 s of holding it");
    }

    /// The same for the Panda's pose task: the flange 2 to 8 cm away, the orientation held.
    #[test]
    fn a_valid_pose_stream_to_a_reachable_goal_is_followed(
        direction in proptest::array::uniform3(-1.0f64..1.0),
        distance in 0.02f64..0.08,
        method in prop_oneof![Just(Method::Rg), Just(Method::Pg)],
        stream in any_stream(),
    ) {
        let norm = direction.iter().map(|d| d * d).sum::<f64>().sqrt().max(1e-3);
        let offset = direction.map(|d| d / norm * distance);
        let sc = Scenario::load(&common::config_dir().join("robots/panda_circle.toml")).expect("panda");
        let model = sc.pose_model().expect("pose");
        let (error, moved) = follow::<_, _, 7, 6, 1>(&sc, model, method, stream, offset, (1000.0, 500, 2000));
        prop_assert!(moved > 1e-3, "the arm did not move: {moved}");
        prop_assert!(error < 1e-4, "{error} from the goal after 1.5 s of holding it");
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    /// Whatever arrives, however timed (any rate, gaps, reorderings, replays, two sources), every
    /// reference is finite, inside the joint limits and within the velocity and acceleration
    /// bounds, shutdown included, and the guard never has to step in: the planar arm.
    #[test]
    fn the_controller_never_publishes_a_bad_reference(
        events in proptest::collection::vec(any_event(2, 1.0), 1..300),
        closed in any::<bool>(),
        method in prop_oneof![Just(Method::Rg), Just(Method::Pg), Just(Method::Ps)],
        stream in any_stream(),
    ) {
        let sc = Scenario::load(&common::config_dir().join("paper/fig2.toml")).expect("fig2");
        drive::<_, _, 4, 2, 2>(&sc, sc.planar_model::<4>().expect("4 joints"), method, closed, stream, &events)?;
    }

    /// The same for the Panda's pose task: 6-D setpoints of any norm and rotation.
    #[test]
    fn the_panda_controller_never_publishes_a_bad_reference(
        events in proptest::collection::vec(any_event(6, 0.2), 1..300),
        closed in any::<bool>(),
        method in prop_oneof![Just(Method::Rg), Just(Method::Pg), Just(Method::Ps)],
        stream in any_stream(),
    ) {
        let sc = Scenario::load(&common::config_dir().join("robots/panda_circle.toml")).expect("panda");
        drive::<_, _, 7, 6, 1>(&sc, sc.pose_model().expect("pose"), method, closed, stream, &events)?;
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

    /// A valid file with one `[controller]` value replaced: accepted exactly when the value is
    /// in the key's documented range, else refused naming the file and the key.
    #[test]
    fn a_mutated_controller_key_is_refused_by_name(
        key in prop_oneof![
            Just("rate_hz"), Just("alpha"), Just("state_timeout_ms"), Just("setpoint_timeout_ms"),
            Just("max_task_speed"), Just("max_rotation_speed"), Just("max_joint_velocity"),
            Just("plant_lost_cycles"), Just("spin_us"), Just("fifo_priority"), Just("overrun_fault_periods"),
            Just("max_joint_acceleration"), Just("max_joint_jerk"), Just("interpolation_delay_ms"),
            Just("max_extrapolation_ms"),
        ],
        value in prop_oneof![
            Just("0".to_string()), Just("-1.0".to_string()), Just("nan".to_string()), Just("inf".to_string()),
            Just("1e12".to_string()), Just("\"x\"".to_string()), (-1e6f64..1e6).prop_map(|v| format!("{v:?}")),
        ],
    ) {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("config/mutated.toml");
        let text = format!("scenario = \"paper/fig2.toml\"\n[controller]\n{key} = {value}\n");
        let valid = documented_range(key, &value);
        match SystemConfig::parse(&text, &path) {
            Ok(_) => prop_assert!(valid, "{} = {} was accepted", key, value),
            Err(e) => {
                prop_assert!(!valid, "{} = {} was refused: {}", key, value, e);
                let m = e.to_string();
                prop_assert!(m.contains("mutated.toml"), "{}", m);
                prop_assert!(m.contains(key), "the message names `{}`: {}", key, m);
            }
        }
    }
}

/// Whether `value` (TOML text) is in `key`'s range as `crates/rg-config/src/system.rs`
/// documents it (rate 1 kHz, so `spin_us` < 1000).
fn documented_range(key: &str, value: &str) -> bool {
    let float = value.parse::<f64>().ok();
    // TOML integers (no point, no exponent) fit integer keys; every number fits a float key.
    let integer = value.parse::<i64>().ok();
    let positive = float.is_some_and(|v| v.is_finite() && v > 0.0);
    match key {
        "rate_hz" => positive && float.is_some_and(|v| v <= 100_000.0),
        "alpha"
        | "state_timeout_ms"
        | "setpoint_timeout_ms"
        | "max_task_speed"
        | "max_rotation_speed"
        | "max_joint_velocity"
        | "max_joint_acceleration"
        | "max_joint_jerk" => positive,
        // With the default setpoint timeout (100 ms), the other one 0.
        "interpolation_delay_ms" | "max_extrapolation_ms" => float.is_some_and(|v| (0.0..100.0).contains(&v)),
        "plant_lost_cycles" => integer.is_some_and(|v| (1..=u32::MAX as i64).contains(&v)),
        "spin_us" => integer.is_some_and(|v| (0..1000).contains(&v)),
        "fifo_priority" => integer.is_some_and(|v| (0..=99).contains(&v)),
        "overrun_fault_periods" => integer.is_some_and(|v| v >= 0),
        _ => false,
    }
}
