//! The spatial arms through the three real processes over real iceoryx2 shared memory: the
//! Panda's pose task, the iiwa 14's position task, an arm loaded from a URDF, the 6-joint UR5e
//! (pose, not redundant; position), chains of 5 and 3 joints from URDFs and the 8-joint Panda on
//! a rail (one prismatic joint), each on its own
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
    // The reference tracks the pose: position within 2 mm, orientation within 0.5°, stalls of
    // the loaded machine included. A stall makes the harness's stream jump (the controller then
    // approaches at the task speed, TARGET_LIMITED, and the error comes back down); the path
    // starts from rest at full speed, and a stream late by a period is a velocity step of the
    // target, which a reference within the Panda's jerk bounds follows only after a few
    // milliseconds. Measured over 70 suite runs on this VM (2026-12-20/21), TARGET_LIMITED in
    // nearly all of them: at most 0.83 mm and 0.16°; the bounds are 2.4× and 3.2× those. (This
    // check was skipped whenever the target was limited: it judged almost no run.)
    assert!(f(&report, "/tracking/max_position_error_mm") < 2.0, "{report:#}");
    assert!(f(&report, "/tracking/max_orientation_error_deg") < 0.5, "{report:#}");
    // At the end, 50 cycles after the last setpoint (counted, `live::SETTLE_CYCLES`), the
    // reference has caught up with the goal, unless the run ended while it was still catching up
    // after a stall (its last cycle TARGET_LIMITED: seen once, with the harness 148 periods
    // behind at 4 test threads); then the error is within the bound above. (A run under
    // `stress-ng --cpu 2` that ended 0.2 mm away was the smooth target circling the goal, fixed
    // since: `smooth_target`'s `a_target_circling_a_goal_at_rest_settles_on_it`. Measured after,
    // 8 runs under that load: at most 1.05e-6.)
    let catching_up = report["last_status"].as_array().is_some_and(|s| s.iter().any(|v| v == "target_limited"));
    let final_bound = if catching_up { 2e-3 } else { 1e-4 };
    if catching_up {
        eprintln!("the run ended catching up after a stall: final error judged against {final_bound}");
    }
    assert!(f(&report, "/tracking/final_task_error") < final_bound, "{report:#}");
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

/// The UR5e's pose task: six joints, six coordinates, no redundancy (R = 0). RG is the exact
/// inverse, so the reference tracks the circle and nothing is left for the objective.
#[test]
fn the_ur5e_pose_task_runs_live_without_redundancy() {
    let out = common::temp_dir("spatial-ur5e");
    let report = harness_run(
        &common::config_dir().join("ur5e.toml"),
        &common::unique_instance("ur5e"),
        &out,
        &["--duration", "3"],
    );
    check_spatial(&report, 6);
    assert_eq!((u(&report, "/task_dim"), report["robot"].as_str()), (6, Some("ur5e")));
    // Universal Robots' π rad/s on every joint under the controller's cap of 3 rad/s, at 1 kHz.
    let b0 = report["safety"]["allowed_joint_steps"][0].as_f64().expect("bound");
    assert!((b0 - 3e-3).abs() < 1e-12, "{b0}");
    // Measured: 1.1 mm and 0.033° on a loaded machine (the circle starts at full speed from
    // rest, the target approaching within the jerk bounds); the bound leaves room for jitter.
    assert!(f(&report, "/tracking/max_position_error_mm") < 5.0, "{report:#}");
    assert!(f(&report, "/tracking/final_task_error") < 1e-4, "{report:#}");
    let csv = std::fs::read_to_string(out.join("trajectory.csv")).expect("trajectory.csv");
    assert!(csv.starts_with("k,q1,q2,q3,q4,q5,q6,px,py,pz,rx,ry,rz,H,basis,"), "{}", &csv[..80]);
}

/// The UR5e's position task: three redundant joints, which RG spends on H1 and manipulability.
#[test]
fn the_ur5e_position_task_runs_live_and_raises_the_objective() {
    let out = common::temp_dir("spatial-ur5e-position");
    let report = harness_run(
        &common::config_dir().join("ur5e_position.toml"),
        &common::unique_instance("ur5epos"),
        &out,
        &["--duration", "3"],
    );
    check_spatial(&report, 6);
    assert_eq!(u(&report, "/task_dim"), 3);
    assert!(f(&report, "/tracking/objective/last") > f(&report, "/tracking/objective/first"), "{report:#}");
    assert!(f(&report, "/tracking/final_task_error") < 1e-3, "{report:#}");
}

/// The Panda on a rail from its URDF: 8 joints, the first prismatic (m), pose task, R = 2. The
/// rail's bounds are the prismatic caps in m/s (the URDF's 0.5 m/s), the arm's the revolute
/// caps under the URDF's; H1 moves the carriage from 0.4 m toward the middle of its range while
/// the flange runs the circle.
#[test]
fn the_panda_on_a_rail_runs_live_with_a_prismatic_joint() {
    let out = common::temp_dir("spatial-rail");
    let report = harness_run(
        &common::config_dir().join("panda_rail.toml"),
        &common::unique_instance("rail"),
        &out,
        &["--duration", "3"],
    );
    check_spatial(&report, 8);
    assert_eq!(u(&report, "/task_dim"), 6);
    let units: Vec<&str> = report["joint_units"].as_array().expect("units").iter().filter_map(Value::as_str).collect();
    assert_eq!(units, ["m", "rad", "rad", "rad", "rad", "rad", "rad", "rad"]);
    let steps = &report["safety"]["allowed_joint_steps"];
    let (rail, shoulder) = (steps[0].as_f64().expect("bound"), steps[1].as_f64().expect("bound"));
    assert!((rail - 0.5e-3).abs() < 1e-12 && (shoulder - 2e-3).abs() < 1e-12, "{rail} {shoulder}");
    let acceleration = f(&report, "/safety/joint_acceleration_bounds/0");
    assert!((acceleration - 2.0).abs() < 1e-9, "{acceleration}");
    assert_eq!(u(&report, "/safety/acceleration_violations"), 0, "{report:#}");
    assert_eq!(u(&report, "/safety/jerk_violations"), 0, "{report:#}");
    assert!(f(&report, "/tracking/max_position_error_mm") < 5.0, "{report:#}");
    assert!(f(&report, "/tracking/objective/last") > f(&report, "/tracking/objective/first"), "{report:#}");
    let csv = std::fs::read_to_string(out.join("trajectory.csv")).expect("trajectory.csv");
    let rail_at = |line: &str| line.split(',').nth(1).and_then(|v| v.parse::<f64>().ok()).expect("q1");
    let rows: Vec<&str> = csv.lines().skip(1).collect();
    let (first, last) = (rail_at(rows[0]), rail_at(rows[rows.len() - 1]));
    assert!(first == 0.4 && last < 0.3, "the rail went from {first} to {last} m");
}

/// A system config and a position-task scenario in `dir` for a URDF chain (a horizontal
/// circle of 5 cm at 1 kHz, H1), returning the config's path.
fn urdf_run(dir: &std::path::Path, name: &str, robot: &str, extra: &str, start: &[f64]) -> std::path::PathBuf {
    let scenario = format!(
        "name = \"{name}\"\nrobot = \"{robot}\"\ntask = \"position\"\nstart = {start:?}\nsamples = 4001\nalpha = 0.1\n{extra}\
         [path]\nkind = \"circle\"\nradius = 0.05\nnormal = [0.0, 0.0, 1.0]\n[objectives]\njoint_range = 1.0\n"
    );
    std::fs::write(dir.join(format!("{name}.toml")), scenario).expect("scenario");
    let config = dir.join(format!("system_{name}.toml"));
    let system = format!(
        "instance = \"{name}\"\nscenario = \"{name}.toml\"\n[controller]\nalpha_per_s = 100.0\nmax_task_speed = 0.5\n\
         [plant]\nmodel = \"servo\"\nbandwidth_hz = 20.0\n[harness]\nduration_s = 3.0\n"
    );
    std::fs::write(&config, system).expect("system config");
    config
}

/// Chains of other lengths from URDFs: the Panda's first five joints (its URDF cut at
/// `panda_link5` by `tip`, a tool off the fifth axis; position, R = 2) and a 3-joint arm
/// written here (position, R = 0).
#[test]
fn chains_of_five_and_three_joints_from_urdfs_run_live() {
    let dir = common::temp_dir("spatial-short-chains");
    let panda = common::config_dir().join("robots/panda.urdf");
    let five = urdf_run(
        &dir,
        "panda5",
        panda.to_str().expect("utf-8 path"),
        "tip = \"panda_link5\"\n[tool]\nxyz = [0.088, 0.0, 0.0]\n",
        &[0.0, -0.8, 0.0, -2.6, 0.3],
    );
    let rrr = "<robot name=\"rrr\">\n<link name=\"base\"/><link name=\"l1\"/><link name=\"l2\"/><link name=\"l3\"/><link name=\"flange\"/>\n\
        <joint name=\"j1\" type=\"revolute\"><parent link=\"base\"/><child link=\"l1\"/><origin xyz=\"0 0 0.2\"/><axis xyz=\"0 0 1\"/><limit lower=\"-3\" upper=\"3\" velocity=\"2\" effort=\"10\"/></joint>\n\
        <joint name=\"j2\" type=\"revolute\"><parent link=\"l1\"/><child link=\"l2\"/><origin xyz=\"0 0 0.1\"/><axis xyz=\"0 1 0\"/><limit lower=\"-2\" upper=\"2\" velocity=\"2\" effort=\"10\"/></joint>\n\
        <joint name=\"j3\" type=\"revolute\"><parent link=\"l2\"/><child link=\"l3\"/><origin xyz=\"0.4 0 0\"/><axis xyz=\"0 1 0\"/><limit lower=\"-2.5\" upper=\"2.5\" velocity=\"2\" effort=\"10\"/></joint>\n\
        <joint name=\"tool\" type=\"fixed\"><parent link=\"l3\"/><child link=\"flange\"/><origin xyz=\"0.3 0 0\"/></joint>\n</robot>\n";
    std::fs::write(dir.join("rrr.urdf"), rrr).expect("urdf");
    let three = urdf_run(&dir, "rrr", "rrr.urdf", "", &[0.3, -0.4, 0.9]);
    for (config, joints, instance) in [(five, 5, "panda5"), (three, 3, "rrr")] {
        let out = dir.join(format!("out_{instance}"));
        let report = harness_run(&config, &common::unique_instance(instance), &out, &[]);
        check_spatial(&report, joints);
        assert_eq!(u(&report, "/task_dim"), 3, "{instance}");
        assert!(f(&report, "/tracking/max_position_error_mm") < 5.0, "{instance}: {report:#}");
        assert!(f(&report, "/tracking/final_task_error") < 1e-3, "{instance}: {report:#}");
    }
}

/// `rg-harness kinematics --tip` cuts a URDF's chain at a link: the Panda's URDF at
/// `panda_link5` is its first five joints, where rg-core's Panda of the same five joints puts
/// the link's origin; `--base` cuts it at the start (the rail's URDF from `panda_link0`). A
/// built-in robot takes neither.
#[test]
fn the_kinematics_command_picks_the_chain_by_its_base_and_tip() {
    let urdf = common::config_dir().join("robots/panda.urdf");
    let q = [0.1, -0.8, 0.2, -2.6, 0.3];
    let out = Command::new(common::bin_dir().join("rg-harness"))
        .args(["kinematics", "--robot"])
        .arg(&urdf)
        .args(["--tip", "panda_link5", "--q", "0.1,-0.8,0.2,-2.6,0.3"])
        .output()
        .expect("rg-harness kinematics");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let k: Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert_eq!(k["jacobian"][0].as_array().expect("row").len(), 5);
    let panda = rg_core::chain::panda();
    let five = rg_core::chain::Chain::<5>::new(
        core::array::from_fn(|i| *panda.origin(i).expect("joint")),
        rg_core::chain::Transform::identity(),
        core::array::from_fn(|i| panda.limits[i]),
    );
    let p = five.pose(&rg_core::Vector::<5>::from_column_slice(&q)).p;
    for i in 0..3 {
        let got = k["position"][i].as_f64().expect("number");
        assert!((got - p[i]).abs() < 1e-12, "axis {i}: {got} against {}", p[i]);
    }
    // The same five joints cut out of the rail's URDF by `--base` and `--tip`: the same pose in
    // panda_link0's frame.
    let rail = Command::new(common::bin_dir().join("rg-harness"))
        .args(["kinematics", "--robot"])
        .arg(common::config_dir().join("robots/panda_rail.urdf"))
        .args(["--base", "panda_link0", "--tip", "panda_link5", "--q", "0.1,-0.8,0.2,-2.6,0.3"])
        .output()
        .expect("rg-harness kinematics");
    assert!(rail.status.success(), "{}", String::from_utf8_lossy(&rail.stderr));
    let r: Value = serde_json::from_slice(&rail.stdout).expect("JSON");
    assert_eq!(r["position"], k["position"]);
    assert_eq!(r["units"], serde_json::json!(["rad", "rad", "rad", "rad", "rad"]));
    let refused = Command::new(common::bin_dir().join("rg-harness"))
        .args(["kinematics", "--robot", "panda", "--tip", "panda_link5", "--q", "0,0,0,0,0,0,0"])
        .output()
        .expect("rg-harness kinematics");
    assert!(!refused.status.success());
    assert!(String::from_utf8_lossy(&refused.stderr).contains("--tip is for a URDF robot"));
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
    let braking = common::count(&report, "/status_counts/braking");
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

/// `rg-harness run` streams a demo's path, so it refuses a deployment config (a `[robot]`,
/// no scenario) before starting anything: exit 2, naming the key and what to run instead.
#[test]
fn the_harness_refuses_a_deployment_config() {
    let out = Command::new(common::bin_dir().join("rg-harness"))
        .args(["run", "--config"])
        .arg(common::config_dir().join("deploy_panda.toml"))
        .args(["--instance", &common::unique_instance("deploy_refused")])
        .output()
        .expect("rg-harness run");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("`robot`") && stderr.contains("deployment config"), "{stderr}");
    assert!(stderr.contains("run rg-controller"), "{stderr}");
}

/// Each bad robot configuration: exit 2 from the controller and the plant, before any shared
/// memory, with a message naming the scenario file, the key and what is allowed.
#[test]
fn bad_robot_configs_are_refused_naming_file_key_and_allowed_values() {
    let dir = common::temp_dir("spatial-badconfig");
    std::fs::write(dir.join("seven.urdf"), urdf(7, "revolute", false)).expect("urdf");
    std::fs::write(dir.join("two.urdf"), urdf(2, "revolute", false)).expect("urdf");
    std::fs::write(dir.join("five.urdf"), urdf(5, "revolute", false)).expect("urdf");
    std::fs::write(dir.join("planar.urdf"), urdf(7, "planar", false)).expect("urdf");
    std::fs::write(dir.join("floating.urdf"), urdf(7, "floating", false)).expect("urdf");
    std::fs::write(dir.join("tree.urdf"), urdf(7, "revolute", true)).expect("urdf");
    let good = "task = \"pose\"\nstart = [0.0, -0.8, 0.0, -2.6, 0.0, 0.4, 0.8]\nsamples = 10\nalpha = 0.1\n[path]\nkind = \"hold\"\n";
    let start7 = "task = \"pose\"\nstart = [0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1]\nsamples = 10\nalpha = 0.1\n[path]\nkind = \"hold\"\n";
    let cases: [(&str, String, &[&str]); 13] = [
        (
            "robot",
            format!("robot = \"ur5\"\n{good}"),
            &["`robot`", "\"panda\", \"iiwa14\", \"ur5e\", or a path to a .urdf"],
        ),
        ("missing", format!("robot = \"nope.urdf\"\n{good}"), &["`robot`", "nope.urdf", "cannot be read"]),
        ("tip", format!("robot = \"seven.urdf\"\ntip = \"hand\"\n{start7}"), &["`tip`", "\"hand\"", "seven.urdf"]),
        ("base", format!("robot = \"seven.urdf\"\nbase = \"table\"\n{start7}"), &["`base`", "\"table\"", "seven.urdf"]),
        ("tree", format!("robot = \"tree.urdf\"\n{start7}"), &["`robot`", "l2", "finger", "tip"]),
        (
            "planar",
            format!("robot = \"planar.urdf\"\n{start7}"),
            &["`robot`", "`j3`", "planar", "revolute, continuous, prismatic and fixed"],
        ),
        ("floating", format!("robot = \"floating.urdf\"\n{start7}"), &["`robot`", "`j3`", "floating"]),
        ("count", format!("robot = \"two.urdf\"\n{start7}"), &["`robot`", "2 moving joints", "chains of 3 to 8"]),
        ("few", format!("robot = \"five.urdf\"\n{start7}"), &["`task`", "has 5 joints", "pose: 6 to 8"]),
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
