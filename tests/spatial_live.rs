//! The 7-DOF arms through the three real processes over real iceoryx2 shared memory: the
//! Panda's pose task, the iiwa 14's position task and an arm loaded from a URDF, each on its own
//! instance; live equals offline for a spatial lock-step run; pose setpoints refused with the
//! right code; bad robot configurations refused naming file, key and allowed values.
use std::process::Command;

use serde_json::Value;

mod common;
use common::{check_clean_run, f, harness_run, u};

/// A clean spatial run: every reference finite (the harness fails otherwise), inside the limits,
/// within each joint's own velocity bound, none missing, 0 steady-state allocations.
fn check_spatial(report: &Value, joints: u64) {
    check_clean_run(report);
    assert_eq!(u(report, "/joints"), joints);
    assert_eq!(u(report, "/safety/non_finite_references"), 0);
    assert_eq!(u(report, "/safety/step_violations"), 0, "{report:#}");
    assert!(f(report, "/safety/max_step_over_bound") <= 1.0 + 1e-9, "{report:#}");
    assert!(f(report, "/tracking/min_limit_margin") > 0.0, "{report:#}");
    let bounds = report["safety"]["allowed_joint_steps"].as_array().expect("per-joint bounds");
    assert_eq!(bounds.len() as u64, joints);
}

#[test]
fn the_panda_pose_task_runs_live_with_a_servo_plant() {
    let out = common::temp_dir("spatial-panda");
    let report = harness_run(
        &common::config_dir().join("panda.toml"),
        &common::unique_instance("panda"),
        &out,
        &["--duration", "3"],
    );
    check_spatial(&report, 7);
    assert_eq!(report["robot"], "panda");
    assert!(report["orientation"].as_bool().expect("orientation"));
    // The Panda's own velocity limits (2.175 rad/s for joints 1-4 at 1 kHz), not the cap of 3.
    let b0 = report["safety"]["allowed_joint_steps"][0].as_f64().expect("bound");
    assert!((b0 - 2.175e-3).abs() < 1e-12, "{b0}");
    // The reference tracks the pose: position within 2 mm, orientation within 0.5°, unless a
    // stall of the loaded machine made the harness's stream jump (then the controller approaches
    // at the task speed, TARGET_LIMITED, and the error comes back down). The path starts from
    // rest at full speed, and a stream late by a period is a velocity step of the target: a
    // reference within the Panda's jerk bounds follows either only after a few milliseconds
    // (measured: 0.10 mm and 0.0067° in a quiet 3 s run; 1.1-1.6 mm and 0.07-0.30° in 5 s runs
    // with jitter). The spare joints' self-motion gives way first (SELF_MOTION_LIMITED), so its
    // start from rest no longer costs the task.
    if report.pointer("/status_counts/target_limited").is_none() {
        assert!(f(&report, "/tracking/max_position_error_mm") < 2.0, "{report:#}");
        assert!(f(&report, "/tracking/max_orientation_error_deg") < 0.5, "{report:#}");
    }
    assert!(f(&report, "/tracking/final_task_error") < 1e-4, "{report:#}");
    let csv = std::fs::read_to_string(out.join("trajectory.csv")).expect("trajectory.csv");
    assert!(csv.starts_with("k,q1,q2,q3,q4,q5,q6,q7,px,py,pz,rx,ry,rz,H,basis,task_error,orientation_error\n"));
    for png in ["joints.png", "objective.png", "task_error.png"] {
        let bytes = std::fs::read(out.join(png)).expect(png);
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{png}");
    }
}

#[test]
fn the_iiwa_position_task_runs_live() {
    let out = common::temp_dir("spatial-iiwa");
    let report = harness_run(
        &common::config_dir().join("iiwa14.toml"),
        &common::unique_instance("iiwa"),
        &out,
        &["--duration", "3"],
    );
    check_spatial(&report, 7);
    assert_eq!((u(&report, "/task_dim"), report["robot"].as_str()), (3, Some("iiwa14")));
    let csv = std::fs::read_to_string(out.join("trajectory.csv")).expect("trajectory.csv");
    assert!(csv.starts_with("k,q1,q2,q3,q4,q5,q6,q7,px,py,pz,H,basis,task_error\n"), "{}", &csv[..80]);
    assert!(f(&report, "/tracking/final_task_error") < 1e-3, "{report:#}");
}

#[test]
fn a_robot_from_a_urdf_runs_live() {
    let out = common::temp_dir("spatial-urdf");
    let report = harness_run(
        &common::config_dir().join("iiwa14_urdf.toml"),
        &common::unique_instance("urdf"),
        &out,
        &["--duration", "3"],
    );
    check_spatial(&report, 7);
    assert_eq!(report["robot"], "iiwa14.urdf");
    // A self-motion: the flange stays put while H climbs.
    assert!(f(&report, "/tracking/max_position_error_mm") < 0.1, "{report:#}");
    assert!(f(&report, "/tracking/objective/last") > f(&report, "/tracking/objective/first"), "{report:#}");
}

/// The Panda's pose line through the triggered controller, one step per sample, equals the
/// offline runner's bare scheme in every column (1e-12; the basis exactly).
#[test]
fn live_equals_offline_for_the_panda_pose_task() {
    let out = common::temp_dir("spatial-lockstep");
    let report = harness_run(
        &common::config_dir().join("lockstep_panda.toml"),
        &common::unique_instance("lockpanda"),
        &out.join("live"),
        &[],
    );
    // One cycle per path sample, then the braking cycles of the shutdown.
    let braking = report.pointer("/status_counts/braking").and_then(serde_json::Value::as_u64).unwrap_or(0);
    assert_eq!(u(&report, "/cycles") - braking, 999, "one cycle per path sample");
    assert_eq!(u(&report, "/allocations_in_cycle"), 0);
    common::assert_live_equals_offline(&out.join("live"), "panda_line", &out.join("offline"));
}

/// Bad pose setpoints from the stream: each refused with its code, the reference safe.
#[test]
fn bad_pose_setpoints_are_refused_with_their_codes() {
    let out = common::temp_dir("spatial-inject");
    let report = harness_run(
        &common::config_dir().join("panda.toml"),
        &common::unique_instance("panda_inject"),
        &out,
        &[
            "--duration",
            "2",
            "--inject",
            "nan@0.3+0.02,inf@0.5+0.02,huge@0.7+0.02,unreachable@0.9+0.02,wrong_dim@1.1+0.02,wrong_version@1.2+0.02,jump@1.4+0.02",
        ],
    );
    check_spatial(&report, 7);
    for code in ["non_finite", "unreachable", "wrong_dimension", "wrong_version", "jump"] {
        assert!(report.pointer(&format!("/faults/setpoint_check/{code}")).is_some(), "{code}: {report:#}");
    }
    assert!(report.pointer("/status_counts/setpoint_rejected").is_some(), "{report:#}");
    assert!(report.pointer("/status_counts/target_limited").is_some(), "the jump is approached: {report:#}");
}

/// A URDF of `joints` revolute joints in a row; `kind` replaces the type of joint 3, and with
/// `branch` link 2 carries a second moving branch.
fn urdf(joints: usize, kind: &str, branch: bool) -> String {
    let mut s = String::from("<robot name=\"test\">\n<link name=\"l0\"/>\n");
    for i in 1..=joints {
        let t = if i == 3 { kind } else { "revolute" };
        s += &format!(
            "<link name=\"l{i}\"/>\n<joint name=\"j{i}\" type=\"{t}\"><parent link=\"l{}\"/><child link=\"l{i}\"/><origin xyz=\"0 0 0.1\"/><axis xyz=\"0 {} 1\"/><limit lower=\"-2\" upper=\"2\" velocity=\"1\" effort=\"1\"/></joint>\n",
            i - 1,
            i % 2
        );
    }
    if branch {
        s += "<link name=\"b\"/>\n<joint name=\"finger\" type=\"revolute\"><parent link=\"l2\"/><child link=\"b\"/><limit lower=\"-1\" upper=\"1\" velocity=\"1\" effort=\"1\"/></joint>\n";
    }
    s + "</robot>\n"
}

/// Each bad robot configuration: exit 2 from the controller and the plant, before any shared
/// memory, with a message naming the scenario file, the key and what is allowed.
#[test]
fn bad_robot_configs_are_refused_naming_file_key_and_allowed_values() {
    let dir = common::temp_dir("spatial-badconfig");
    std::fs::write(dir.join("seven.urdf"), urdf(7, "revolute", false)).expect("urdf");
    std::fs::write(dir.join("six.urdf"), urdf(6, "revolute", false)).expect("urdf");
    std::fs::write(dir.join("prismatic.urdf"), urdf(7, "prismatic", false)).expect("urdf");
    std::fs::write(dir.join("floating.urdf"), urdf(7, "floating", false)).expect("urdf");
    std::fs::write(dir.join("tree.urdf"), urdf(7, "revolute", true)).expect("urdf");
    let good = "task = \"pose\"\nstart = [0.0, -0.8, 0.0, -2.6, 0.0, 0.4, 0.8]\nsamples = 10\nalpha = 0.1\n[path]\nkind = \"hold\"\n";
    let start7 = "task = \"pose\"\nstart = [0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1]\nsamples = 10\nalpha = 0.1\n[path]\nkind = \"hold\"\n";
    let cases: [(&str, String, &[&str]); 11] = [
        ("robot", format!("robot = \"ur5\"\n{good}"), &["`robot`", "\"panda\", \"iiwa14\", or a path to a .urdf"]),
        ("missing", format!("robot = \"nope.urdf\"\n{good}"), &["`robot`", "nope.urdf", "cannot be read"]),
        ("tip", format!("robot = \"seven.urdf\"\ntip = \"hand\"\n{start7}"), &["`tip`", "\"hand\"", "seven.urdf"]),
        ("tree", format!("robot = \"tree.urdf\"\n{start7}"), &["`robot`", "l2", "finger", "tip"]),
        (
            "prismatic",
            format!("robot = \"prismatic.urdf\"\n{start7}"),
            &["`robot`", "`j3`", "prismatic", "revolute, continuous and fixed"],
        ),
        ("floating", format!("robot = \"floating.urdf\"\n{start7}"), &["`robot`", "`j3`", "floating"]),
        ("count", format!("robot = \"six.urdf\"\n{start7}"), &["`robot`", "6 moving joints", "chains of 7"]),
        (
            "start",
            format!("robot = \"panda\"\n{}", good.replace("-2.6", "0.5")),
            &["`start`", "joint 4", "outside its limits", "-3.0718"],
        ),
        (
            "obstacle",
            format!("robot = \"panda\"\n{good}[[obstacles]]\ncentre = [0.5, 0.0, 0.5]\nradius = -0.1\n"),
            &["`obstacles[0].radius`", "-0.1", "> 0"],
        ),
        (
            "task",
            format!("robot = \"panda\"\n{}", good.replace("\"pose\"", "\"orientation\"")),
            &["task", "pose", "position"],
        ),
        (
            "line",
            format!("robot = \"panda\"\n{}", good.replace("kind = \"hold\"", "kind = \"line\"\nto = [0.5, 0.0, 0.5]")),
            &["`path.to`", "needs 6 finite task coordinates"],
        ),
    ];
    for (name, scenario, expected) in cases {
        let sc = dir.join(format!("{name}.toml"));
        std::fs::write(&sc, format!("name = \"{name}\"\n{scenario}")).expect("scenario");
        let config = dir.join(format!("system_{name}.toml"));
        std::fs::write(&config, format!("scenario = {:?}\n", sc)).expect("config");
        for bin in ["rg-controller", "rg-plant"] {
            let out = Command::new(common::bin_dir().join(bin))
                .arg("--config")
                .arg(&config)
                .args(["--instance", &common::unique_instance("badrobot")])
                .output()
                .expect("start");
            let err = String::from_utf8_lossy(&out.stderr);
            assert_eq!(out.status.code(), Some(2), "{bin}, {name}: {err}");
            assert!(err.contains(&format!("{name}.toml")), "{bin}, {name}: the file is named: {err}");
            for e in expected {
                assert!(err.contains(e), "{bin}, {name}: expected {e:?} in: {err}");
            }
        }
    }
}
