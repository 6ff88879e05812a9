//! The contract from Python (`crates/rg-ipc/python/`), tested against the Rust side: every
//! struct's size and offsets against `offset_of!`, and the real `rg-controller` in closed loop
//! driven by the Python example planner with the Python example servo driver in its loop.
//!
//! Set-up needs nothing by hand: the first test makes a virtual environment under `target/`
//! with `python3 -m venv` and installs `iceoryx2==0.9.3` (the wheel of the Rust pin) from PyPI
//! into it; later runs reuse it.
use std::path::{Path, PathBuf};
use std::process::Command;

use rg_ipc::Setpoint;
use serde_json::Value;

mod common;
use common::Kid;

/// The iceoryx2 wheel, the same version as the Rust crate.
const ICEORYX2: &str = "iceoryx2==0.9.3";

fn python_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("crates/rg-ipc/python")
}

/// `target/python-iceoryx2-0.9.3/bin/python`, made on first use ([`common::venv`]).
/// The venv's interpreter, with the binaries built first: a Python peer started before
/// `rg-controller` runs on its own clock (the driver for 5 s), so the controller's build, which
/// can wait on another test's for a minute, must not fall inside that time (seen: a driver that
/// had exited before its controller was built).
fn python() -> PathBuf {
    common::bin_dir();
    common::venv("python-iceoryx2-0.9.3", &[ICEORYX2])
}

fn run_python(args: &[&str]) -> std::process::Output {
    Command::new(python()).args(args).env("PYTHONPATH", python_dir()).output().expect("python")
}

#[test]
fn every_python_struct_has_the_rust_layout_and_type_name() {
    let script = r#"
import ctypes, json, rg_ipc
out = {}
for m in rg_ipc.MESSAGES:
    out[m.__name__] = {"size": ctypes.sizeof(m), "type_name": m.type_name(),
                       "fields": [[n, getattr(m, n).offset] for n, _ in m._fields_]}
out["constants"] = {"LAYOUT_VERSION": rg_ipc.LAYOUT_VERSION, "FAULT_DRIVE": rg_ipc.Fault.DRIVE,
                    "FOLLOWING": rg_ipc.Fault.FOLLOWING_ERROR, "JERK": rg_ipc.Status.JERK_LIMITED,
                    "SELF_MOTION": rg_ipc.Status.SELF_MOTION_LIMITED,
                    "OTHER_SOURCE": rg_ipc.SetpointCheck.OTHER_SOURCE, "BRAKING": rg_ipc.Status.BRAKING,
                    "ESTOP": rg_ipc.DriveStatus.EMERGENCY_STOP, "RELEASE": rg_ipc.FLAG_RELEASE,
                    "PHASES": rg_ipc.PHASES}
from rg_ipc import ports
out["services"] = [ports.FIXED_SUBSCRIBERS, ports.FIXED_SETPOINT_PUBLISHERS, ports.FIXED_NODES,
                   ports.DEFAULT_PEERS, ports.SETPOINT_BUFFER, ports.RECORD_BUFFER]
print(json.dumps(out))
"#;
    let out = run_python(&["-c", script]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let py: Value = serde_json::from_slice(&out.stdout).expect("JSON");
    for m in rg_ipc::layout::messages() {
        let p = &py[m.name];
        assert_eq!(p["size"].as_u64(), Some(m.size as u64), "{} size", m.name);
        assert_eq!(p["type_name"], m.type_name, "{} type name", m.name);
        let pf: Vec<(String, u64)> = p["fields"]
            .as_array()
            .expect("fields")
            .iter()
            .map(|f| (f[0].as_str().expect("name").to_string(), f[1].as_u64().expect("offset")))
            .collect();
        let rf: Vec<(String, u64)> = m.fields.iter().map(|f| (f.name.to_string(), f.offset as u64)).collect();
        assert_eq!(pf, rf, "{}: every field, in order, at the Rust offset", m.name);
    }
    let c = &py["constants"];
    use rg_ipc::messages::{drive_status, fault, setpoint_check, status};
    assert_eq!(c["LAYOUT_VERSION"].as_u64(), Some(rg_ipc::LAYOUT_VERSION.into()));
    assert_eq!(c["FAULT_DRIVE"].as_u64(), Some(fault::DRIVE.into()));
    assert_eq!(c["FOLLOWING"].as_u64(), Some(fault::FOLLOWING_ERROR.into()));
    assert_eq!(c["JERK"].as_u64(), Some(status::JERK_LIMITED.into()));
    assert_eq!(c["SELF_MOTION"].as_u64(), Some(status::SELF_MOTION_LIMITED.into()));
    assert_eq!(c["OTHER_SOURCE"].as_u64(), Some(setpoint_check::OTHER_SOURCE.into()));
    assert_eq!(c["BRAKING"].as_u64(), Some(status::BRAKING.into()));
    assert_eq!(c["ESTOP"].as_u64(), Some(drive_status::EMERGENCY_STOP.into()));
    assert_eq!(c["RELEASE"].as_u64(), Some(Setpoint::FLAG_RELEASE.into()));
    assert_eq!(c["PHASES"], serde_json::json!(rg_ipc::messages::phase::NAMES), "the phases' names, in order");
    // The services' room and buffers, as rg_ipc::ports fixes them.
    use rg_ipc::ports::{Capacity, Services};
    let services = [
        Capacity::FIXED_SUBSCRIBERS,
        Capacity::FIXED_SETPOINT_PUBLISHERS,
        Capacity::FIXED_NODES,
        Capacity::DEFAULT.peers,
        Services::SETPOINT_BUFFER,
        Services::RECORD_BUFFER,
    ];
    assert_eq!(py["services"], serde_json::json!(services), "the Python package's service settings");
}

/// A closed-loop controller for the main job's arm, interpolating a 100 Hz stream, with more
/// `[controller]` keys in `extra`. The Python driver is no real-time peer: the plant counts as
/// lost after 100 ms and 200 cycles of silence, not the defaults' 20 ms and 20 (a driver
/// descheduled for longer latched `plant_lost` in 1 of 10 suite runs at `--test-threads 4`,
/// 2026-12-22); these tests judge the contract, not the driver's timing.
fn write_config(dir: &Path, instance: &str, extra: &str) -> PathBuf {
    let scenario = common::config_dir().join("paper/fig2.toml");
    let path = dir.join(format!("{instance}.toml"));
    std::fs::write(
        &path,
        format!(
            "instance = {instance:?}\nscenario = {:?}\n[controller]\nmode = \"closed_loop\"\ninterpolation_delay_ms = 20.0\nmax_extrapolation_ms = 20.0\nstate_timeout_ms = 100.0\nplant_lost_cycles = 200\n{extra}",
            scenario.to_string_lossy()
        ),
    )
    .expect("config");
    path
}

/// The example servo driver on `instance` for `duration` s, the robot standing at `posture`
/// (rad), its JSON summary into `out` (spawn or run it; more flags may follow).
fn servo_driver(instance: &str, posture: &[f64], duration: &str, out: &Path) -> Command {
    let start: Vec<String> = posture.iter().map(|v| format!("{v:?}")).collect();
    let mut cmd = Command::new(python());
    cmd.arg(python_dir().join("examples/servo_driver.py"))
        .args(["--instance", instance, "--duration", duration, "--start", &start.join(","), "--out"])
        .arg(out)
        .env("PYTHONPATH", python_dir());
    cmd
}

/// `rg-controller --config CONFIG`, its log in `dir`.
fn controller(dir: &Path, config: &Path, tag: &str) -> Kid {
    Kid(Command::new(common::bin_dir().join("rg-controller"))
        .arg("--config")
        .arg(config)
        .stderr(std::fs::File::create(dir.join(format!("controller_{tag}.log"))).expect("log"))
        .spawn()
        .expect("rg-controller"))
}

/// The Rust controller, the Python servo driver in its loop, the Python planner streaming: every
/// reference the driver received is finite, none is missing, each within the velocity and
/// acceleration bounds of the previous one; the planner's stream was followed. The driver
/// publishes its posture before any reference, so either may start first: the controller
/// first (it waits for the state), or the driver a second before it. Then the driver reports a
/// drive fault: the controller latches `drive` and brakes to rest.
#[test]
fn the_controller_runs_with_a_python_planner_and_a_python_servo_driver() {
    let py = python();
    let dir = common::temp_dir("python-peer");
    let examples = python_dir().join("examples");
    // The robot stands at fig2's start posture: the driver publishes it before any reference,
    // and the controller (start = "measured") starts there.
    let sc = rg_config::Scenario::load(&common::config_dir().join("paper/fig2.toml")).expect("fig2");
    for (tag, fault_at, driver_first) in
        [("clean", None, false), ("driver_first", None, true), ("fault", Some("2.0"), false)]
    {
        let instance = common::unique_instance(&format!("python_{tag}"));
        let config = write_config(&dir, &instance, "");
        let early = (!driver_first).then(|| controller(&dir, &config, tag));
        let driver_out = dir.join(format!("driver_{tag}.json"));
        let mut driver_cmd = servo_driver(&instance, &sc.start_rad(), "6", &driver_out);
        if let Some(t) = fault_at {
            driver_cmd.args(["--fault-at", t]);
        }
        let mut driver = Kid(driver_cmd.spawn().expect("servo_driver.py"));
        let late = driver_first.then(|| {
            std::thread::sleep(std::time::Duration::from_secs(1));
            controller(&dir, &config, tag)
        });
        let planner = Command::new(&py)
            .arg(examples.join("planner.py"))
            .args(["--instance", &instance, "--duration", "4", "--rate", "100"])
            .env("PYTHONPATH", python_dir())
            .output()
            .expect("planner.py");
        assert!(planner.status.success(), "planner: {}", String::from_utf8_lossy(&planner.stderr));
        let status = driver.0.wait().expect("driver");
        assert!(status.success(), "servo driver failed");
        drop((early, late));
        let d = common::read_json(&driver_out);
        let n = d["references"].as_u64().expect("count");
        assert!(n > 3000, "{tag}: {d}");
        assert_eq!(d["missing"], 0, "{tag}: every reference arrived: {d}");
        assert_eq!(d["non_finite"], 0, "{tag}: {d}");
        assert_eq!(d["refused"], false, "{tag}: the first reference was the measured posture: {d}");
        // The defaults: 3 rad/s and 30 rad/s² at 1 kHz.
        assert!(d["max_step"].as_f64().expect("step") <= 3e-3 * (1.0 + 1e-9), "{tag}: {d}");
        assert!(d["max_step_change"].as_f64().expect("change") <= 3e-5 * (1.0 + 1e-6) + 1e-12, "{tag}: {d}");
        // And 10 000 rad/s³.
        assert!(d["max_step_jerk"].as_f64().expect("jerk") <= 1e-5 * (1.0 + 1e-6) + 1e-12, "{tag}: {d}");
        let answered = d["last_setpoint_seq"].as_u64().expect("seq");
        match fault_at {
            None => {
                assert!(answered >= 390, "{tag}: the planner's 400 setpoints were followed: {d}");
                assert_eq!(d["last_fault"], 0, "{tag}: {d}");
            }
            Some(_) => {
                assert_eq!(d["last_fault"].as_u64(), Some(rg_ipc::messages::fault::DRIVE.into()), "{tag}: {d}");
                assert!(d["status"].as_array().expect("bits").iter().any(|b| b == "fault"), "{tag}: {d}");
            }
        }
    }
}

/// A first reference away from where the robot stands is refused, as libfranka refuses it: a
/// controller told to start at the scenario's posture (`start = "scenario"`) next to a robot
/// standing 0.1 rad from it. The driver never moves, reports `REFERENCE_REFUSED`, and the
/// controller latches `drive`.
#[test]
fn the_python_driver_refuses_a_first_reference_away_from_its_posture() {
    let dir = common::temp_dir("python-refuse");
    let sc = rg_config::Scenario::load(&common::config_dir().join("paper/fig2.toml")).expect("fig2");
    let mut posture = sc.start_rad();
    posture[0] += 0.1;
    let instance = common::unique_instance("python_refuse");
    let config = write_config(&dir, &instance, "start = \"scenario\"\n");
    let _controller = controller(&dir, &config, "refuse");
    let driver_out = dir.join("driver_refuse.json");
    let driver = servo_driver(&instance, &posture, "2", &driver_out).output().expect("servo_driver.py");
    assert!(driver.status.success(), "{}", String::from_utf8_lossy(&driver.stderr));
    let d = common::read_json(&driver_out);
    assert_eq!(d["refused"], true, "{d}");
    assert_eq!(d["moved"].as_f64(), Some(0.0), "{d}");
    assert!(d["references"].as_u64().expect("count") > 500, "{d}");
    assert_eq!(d["last_fault"].as_u64(), Some(rg_ipc::messages::fault::DRIVE.into()), "{d}");
}

/// The lifecycle's holds and the enable step, with the example driver (crates/rg-ipc/README.md
/// "The driver's lifecycle", steps 1, 4 and 6):
/// * silence: the controller stopped (SIGSTOP) for 300 ms mid-run, the driver holds where the
///   robot stands from 20 ms after the last reference until references come again;
/// * ending: after the controller's `SHUTDOWN` reference (SIGINT) it holds until it stops;
/// * enable: a driver that reports `NOT_ENABLED` for its first second latches the controller's
///   `drive` fault; the robot never moves.
///
/// Holding means not moving at all: the largest motion in any held tick is 0.
#[test]
fn the_example_driver_holds_on_silence_and_after_shutdown_and_not_enabled_latches_drive() {
    let py = python();
    let dir = common::temp_dir("python-holds");
    let examples = python_dir().join("examples");
    let sc = rg_config::Scenario::load(&common::config_dir().join("paper/fig2.toml")).expect("fig2");
    let driver = |instance: &str, out: &Path, extra: &[&str]| {
        Kid(servo_driver(instance, &sc.start_rad(), "5", out).args(extra).spawn().expect("servo_driver.py"))
    };
    let planner = |instance: &str| {
        Kid(Command::new(&py)
            .arg(examples.join("planner.py"))
            .args(["--instance", instance, "--duration", "4", "--rate", "100"])
            .env("PYTHONPATH", python_dir())
            .stdout(std::process::Stdio::null())
            .spawn()
            .expect("planner.py"))
    };
    let sleep = |s: f64| std::thread::sleep(std::time::Duration::from_secs_f64(s));

    // Silence, then the ending.
    let instance = common::unique_instance("python_holds");
    let config = write_config(&dir, &instance, "");
    let out = dir.join("driver_holds.json");
    let mut d = driver(&instance, &out, &[]);
    let ctl = controller(&dir, &config, "holds");
    // The timeline starts at the first reference (Python's start-up takes seconds on a loaded
    // machine).
    let node = rg_ipc::ports::open_node("python-holds-watch").expect("node");
    let services =
        rg_ipc::ports::Services::open(&node, &rg_ipc::ServiceNames::new(&instance).expect("names")).expect("services");
    let watch = rg_ipc::ports::subscriber(&services.reference, 16).expect("subscriber");
    let waited = std::time::Instant::now();
    while rg_ipc::ports::newest(&watch).is_none() {
        assert!(waited.elapsed().as_secs() < 30, "no reference within 30 s");
        sleep(0.01);
    }
    let _planner = planner(&instance);
    sleep(1.5);
    common::signal(&ctl, libc::SIGSTOP);
    sleep(0.3);
    common::signal(&ctl, libc::SIGCONT);
    sleep(1.0);
    common::signal(&ctl, libc::SIGINT);
    assert!(d.0.wait().expect("driver").success(), "servo driver failed");
    let s = common::read_json(&out);
    let held = &s["held"];
    // Counted, not timed: the driver held on every tick it ran in the silence and after the
    // shutdown. How many ticks that is depends on how often the VM ran it (its ticker skips the
    // periods it missed: 182 in a 300 ms stop once, on a loaded CI run), so only that it saw
    // each is required, and that no held tick moved.
    assert_eq!(held["moved_while_held"].as_f64(), Some(0.0), "a hold moved the robot: {s}");
    assert!(held["silent"].as_u64().expect("ticks") > 0, "it saw the 300 ms stop: {s}");
    assert!(held["after_shutdown"].as_u64().expect("ticks") > 0, "it saw the shutdown: {s}");
    assert!(s["status"].as_array().expect("bits").iter().any(|b| b == "shutdown"), "{s}");
    assert!(s["moved"].as_f64().expect("moved") > 1e-3, "it followed the planner before: {s}");
    assert_eq!(s["last_fault"], 0, "{s}");

    // A drive that is not enabled yet.
    let instance = common::unique_instance("python_enable");
    let config = write_config(&dir, &instance, "");
    let out = dir.join("driver_enable.json");
    let mut d = driver(&instance, &out, &["--enable-at", "1.0"]);
    let _ctl = controller(&dir, &config, "enable");
    let _planner = planner(&instance);
    assert!(d.0.wait().expect("driver").success(), "servo driver failed");
    let s = common::read_json(&out);
    assert_eq!(s["last_fault"].as_u64(), Some(rg_ipc::messages::fault::DRIVE.into()), "{s}");
    assert_eq!(s["moved"].as_f64(), Some(0.0), "the latched fault holds the measured posture: {s}");
    assert!(s["references"].as_u64().expect("count") > 0, "{s}");
}

/// The deployment config (`config/deploy_panda.toml`: a `[robot]`, no scenario) driven by a
/// Python planner through the package's goal API: the loopback plant stands in for the Panda's
/// driver; `current_pose()` reads where the flange is, `move_to` streams a 5 cm line along x,
/// `wait_reached` sees it arrive within a millimetre, then (streaming the goal on) stand within
/// 0.1 mm and 1e-4 rad of it, with no fault.
#[test]
fn the_deployment_config_follows_a_python_planner() {
    use rg_core::kinematics::Kinematics;
    let py = python();
    let dir = common::temp_dir("python-deploy");
    let config = common::config_dir().join("deploy_panda.toml");
    let cfg = rg_config::SystemConfig::load(&config).expect("the deployment config");
    assert!(cfg.deployment);
    let instance = common::unique_instance("deploy");
    let spawn = |bin: &str| {
        Kid(Command::new(common::bin_dir().join(bin))
            .arg("--config")
            .arg(&config)
            .args(["--instance", &instance])
            .stderr(std::fs::File::create(dir.join(format!("{bin}.log"))).expect("log"))
            .spawn()
            .expect(bin))
    };
    let (_plant, _controller) = (spawn("rg-plant"), spawn("rg-controller"));
    // The loopback plant stands at the middle of every joint's range: where the flange is.
    let q: Vec<f64> = cfg.scenario.start_rad();
    let panda = rg_core::task::PoseTask { chain: rg_core::chain::panda() };
    let start = panda.task(&rg_core::Vector::<7>::from_column_slice(&q));
    let script = r#"
import json, sys, time, rg_ipc
instance = sys.argv[1]
planner = rg_ipc.SetpointStream(instance)
p0 = planner.current_pose()
planner.move_to([p0[0] + 0.05] + p0[1:], speed=0.05)
reached = planner.wait_reached(1e-3, timeout=5.0)
# The arm comes to rest on the goal: the goal streamed on until it stands within 0.1 mm for 20
# looks in a row (a wait on what the arm does, not on the clock: under load the line's end can
# come late, the target is extrapolated past the goal and comes back, and passes through it).
reached = planner.wait_reached(1e-4, timeout=10.0, hold=20) and reached
time.sleep(0.3)  # the stream goes stale; the reference, within 0.1 mm, brakes to rest
refs = planner.read_references()
tel = [t for t in planner.read_telemetry() if t.cycle == refs[-1].seq][-1]
print(json.dumps({"start": p0, "reached": reached, "pose_reference": list(tel.pose_reference),
                  "pose_measured": list(tel.pose_measured), "task_dim": tel.task_dim,
                  "telemetry_cycle": tel.cycle, "cycle": refs[-1].seq, "references": len(refs),
                  "task_error": refs[-1].task_error, "orientation_error": refs[-1].orientation_error,
                  "fault": refs[-1].fault, "setpoint_seq": refs[-1].setpoint_seq, "q": list(refs[-1].q_ref[:7])}))
"#;
    let out =
        Command::new(&py).args(["-c", script, &instance]).env("PYTHONPATH", python_dir()).output().expect("planner");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let d: Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert!(d["references"].as_u64().expect("count") > 0, "the planner read the references: {d}");
    assert_eq!(d["reached"], true, "{d}");
    // current_pose() is f(q) of where the arm stood, from the telemetry.
    let p0_read: Vec<f64> = d["start"].as_array().expect("start").iter().map(|v| v.as_f64().expect("number")).collect();
    assert!((0..6).all(|i| (p0_read[i] - start[i]).abs() < 1e-9), "{p0_read:?} against {start:?}");
    assert_eq!(d["fault"], 0, "{d}");
    assert!(d["setpoint_seq"].as_u64().expect("seq") >= 100, "the stream was followed: {d}");
    assert!(d["task_error"].as_f64().expect("error") < 1e-3, "{d}");
    assert!(d["orientation_error"].as_f64().expect("error") < 1e-3, "{d}");
    // Where the flange ended: the planner's goal.
    let q_end: Vec<f64> = d["q"].as_array().expect("q").iter().map(|v| v.as_f64().expect("rad")).collect();
    let end = panda.task(&rg_core::Vector::<7>::from_column_slice(&q_end));
    // The rotation compared as rotations: the start's rotation vector is near π, where a tiny
    // turn flips its sign (seen under load: 3.107 against −3.107, one orientation).
    let moved = end - start;
    let rotation = |p: &rg_core::Vector<6>| rg_core::task::exp_so3(&p.fixed_rows::<3>(3).into_owned());
    let turned = rg_core::task::log_so3(&(rotation(&start).transpose() * rotation(&end))).norm();
    assert!(
        (moved[0] - 0.05).abs() < 1e-4 && moved.rows(1, 2).norm() < 1e-4 && turned < 1e-4,
        "moved {moved:?}, turned {turned} rad: {d}"
    );
    // The telemetry says where the flange is, at the reference and as measured (the loopback
    // plant is ideal: where the last reference put it).
    assert_eq!((d["task_dim"].as_u64(), d["telemetry_cycle"].as_u64()), (Some(6), d["cycle"].as_u64()), "{d}");
    for key in ["pose_reference", "pose_measured"] {
        let pose: Vec<f64> = d[key].as_array().expect("pose").iter().map(|v| v.as_f64().expect("number")).collect();
        let off = (0..6).map(|i| (pose[i] - end[i]).abs()).fold(0.0, f64::max);
        assert!(off < 1e-6, "{key} {pose:?} against f(q_ref) {end:?}");
    }
}

/// `rg_ipc.Ticker`: each deadline one period after the last; a loop late by many periods gets
/// its next deadline from now, not a burst of past ones (its state, not the clock, is checked).
#[test]
fn the_ticker_keeps_absolute_deadlines_and_skips_what_a_late_loop_missed() {
    // On a clock of the test's own (`peers.time` replaced: `monotonic` reads it, `sleep`
    // advances it), so the verdict is the ticker's logic, not how late the VM ran Python (a run
    // under two busy loops woke late and saw its deadlines restart).
    let script = r#"
import rg_ipc.peers as peers
class Clock:
    now = 100.0
    def monotonic(self): return self.now
    def sleep(self, s): self.now += s
clock = peers.time = Clock()
t = peers.Ticker(1000.0)
first = t.deadline
t.wait()
t.wait()
assert abs(t.deadline - (first + 0.002)) < 1e-12 and clock.now == t.deadline, (t.deadline, first, clock.now)
clock.now += 1.0  # the loop ran 1 s late
late = clock.now
t.wait()
assert t.deadline == late and clock.now == late, (t.deadline, late)  # no sleep, no burst: from now
t.wait()
assert abs(t.deadline - (late + 0.001)) < 1e-12 and clock.now == t.deadline, (t.deadline, late)
print("ok")
"#;
    let out = run_python(&["-c", script]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
}

/// The goal API's rotation vectors: matrix and back, and a turn from one orientation to another
/// then applied, round-trip to 1e-8 over random rotations, half turns (where the rotation
/// vector's axis comes from the diagonal) included.
#[test]
fn the_goal_apis_rotation_vectors_round_trip() {
    let script = r#"
import math, random
from rg_ipc.peers import _matrix, _vector, _rotation_delta, _rotate
random.seed(7)
worst = 0.0
for k in range(3000):
    axis = [random.gauss(0.0, 1.0) for _ in range(3)]
    n = math.sqrt(sum(v * v for v in axis))
    angle = random.uniform(0.0, math.pi) if k % 2 else math.pi - random.uniform(0.0, 2e-3)
    r = [angle * v / n for v in axis]
    worst = max(worst, max(abs(a - b) for a, b in zip(r, _vector(_matrix(r)))))
    r0 = [random.uniform(-1.5, 1.5) for _ in range(3)]
    m1, m = _matrix(r), _matrix(_rotate(r0, _rotation_delta(r0, r)))
    worst = max(worst, max(abs(m1[i][j] - m[i][j]) for i in range(3) for j in range(3)))
print(worst)
"#;
    let out = run_python(&["-c", script]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let worst: f64 = String::from_utf8_lossy(&out.stdout).trim().parse().expect("a number");
    assert!(worst < 1e-8, "worst round-trip error {worst}");
}

/// Every service has room for the fixed roles and the default 4 foreign peers, all at once
/// (`rg_ipc::ports::Capacity`): the real controller, plant and monitor; a harness, a tunnel and
/// a recorder (each its own node here, as the tunnel and a logger would be); and four foreign
/// peers, three in Rust and one the Python package, each subscribed to every record service,
/// listening to `reference_ready` and holding a setpoint publisher. Every subscriber receives
/// references; one more subscriber on `reference` is refused.
#[test]
fn every_service_has_room_for_the_fixed_roles_and_four_foreign_peers() {
    use iceoryx2::prelude::PortFactory;
    use rg_ipc::ports::{self, Capacity, Services};
    let py = python();
    let dir = common::temp_dir("capacity");
    let instance = common::unique_instance("capacity");
    let config = write_config(&dir, &instance, "");
    let _controller = controller(&dir, &config, "capacity");
    let plant = Kid(Command::new(common::bin_dir().join("rg-plant"))
        .arg("--config")
        .arg(&config)
        .stderr(std::fs::File::create(dir.join("plant_capacity.log")).expect("log"))
        .spawn()
        .expect("rg-plant"));
    let monitor = Kid(Command::new(common::bin_dir().join("rg-harness"))
        .args(["monitor", "--plain", "--duration", "8", "--config"])
        .arg(&config)
        .stdout(std::process::Stdio::null())
        .spawn()
        .expect("rg-harness monitor"));
    // The Python peer: every record service, the reference event, a setpoint publisher.
    let script = r#"
import json, sys, time
from rg_ipc.ports import Instance, receive_all
io = Instance(sys.argv[1])
subs = {t: io.subscriber(t) for t in ("reference", "state", "telemetry")}
listener = io.services["reference_ready"].listener_builder().create()
publisher = io.publisher("setpoint")
counts = dict.fromkeys(subs, 0)
end = time.time() + 4.0
while time.time() < end:
    for t, s in subs.items():
        counts[t] += len(receive_all(s))
    time.sleep(0.02)
print(json.dumps(counts))
"#;
    let python_peer = Command::new(&py)
        .args(["-c", script, &instance])
        .env("PYTHONPATH", python_dir())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("python peer");
    let names = rg_ipc::ServiceNames::new(&instance).expect("names");
    // Harness, tunnel, recorder and three foreign peers: six nodes, each with every port.
    let roles = ["harness", "tunnel", "recorder", "peer1", "peer2", "peer3"];
    let peers: Vec<_> = roles
        .iter()
        .map(|role| {
            let node = ports::open_node(&format!("capacity-{role}")).expect("node");
            let s = Services::open(&node, &names).expect("services");
            let reference = ports::subscriber(&s.reference, 64).expect("reference subscriber");
            let state = ports::subscriber(&s.state, 64).expect("state subscriber");
            let telemetry = ports::subscriber(&s.telemetry, 64).expect("telemetry subscriber");
            let setpoint = ports::subscriber(&s.setpoint, 4).expect("setpoint subscriber");
            let listener = ports::listener(&s.reference_ready).expect("listener");
            // A recorder publishes nothing; the others may command.
            let publisher = (*role != "recorder").then(|| ports::publisher(&s.setpoint).expect("setpoint publisher"));
            (node, s, reference, state, telemetry, setpoint, listener, publisher)
        })
        .collect();
    // Wait for the Python peer, the monitor and the plant to connect: then every place is taken.
    // The Python peer opens its setpoint publisher after its subscribers, so wait for both
    // (seen: the publishers counted while Python's was still to come).
    let s = &peers[0].1;
    assert_eq!(s.capacity, Capacity::DEFAULT);
    let r = s.reference.dynamic_config();
    let waited = std::time::Instant::now();
    let all_in = || {
        r.number_of_subscribers() == Capacity::DEFAULT.subscribers()
            && s.setpoint.dynamic_config().number_of_publishers() == 6
    };
    while !all_in() && waited.elapsed().as_secs() < 20 {
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    assert_eq!(r.number_of_subscribers(), Capacity::DEFAULT.subscribers(), "plant, monitor, 6 here, Python");
    assert_eq!(s.setpoint.dynamic_config().number_of_publishers(), 6, "harness, tunnel, 3 peers here, Python");
    let refused = ports::subscriber(&s.reference, 64).expect_err("a tenth subscriber");
    assert!(format!("{refused:#}").contains("reference"), "the error names the service: {refused:#}");
    let mut received = vec![[0usize; 3]; peers.len()];
    let end = std::time::Instant::now() + std::time::Duration::from_millis(800);
    while std::time::Instant::now() < end {
        for (k, p) in peers.iter().enumerate() {
            received[k][0] += std::iter::from_fn(|| p.2.receive().ok().flatten()).count();
            received[k][1] += std::iter::from_fn(|| p.3.receive().ok().flatten()).count();
            received[k][2] += std::iter::from_fn(|| p.4.receive().ok().flatten()).count();
        }
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    // Every place receives every stream (how many samples in 800 ms depends on the VM: not judged).
    for (role, counts) in roles.iter().zip(&received) {
        assert!(counts.iter().all(|&c| c > 0), "{role} received {counts:?} (reference, state, telemetry)");
    }
    let out = python_peer.wait_with_output().expect("python peer");
    assert!(out.status.success(), "python peer: {}", String::from_utf8_lossy(&out.stderr));
    let counts: Value = serde_json::from_slice(&out.stdout).expect("JSON");
    for t in ["reference", "state", "telemetry"] {
        assert!(counts[t].as_u64().expect("count") > 100, "the Python peer's {t}: {counts}");
    }
    drop((monitor, plant));
}
