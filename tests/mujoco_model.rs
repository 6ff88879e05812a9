//! The MuJoCo plant (issue 33, `crates/rg-plant/python/mujoco_plant.py`; MuJoCo 4.2.0 and
//! iceoryx2 0.9.3 from PyPI in a virtual environment this test makes under `target/`): its model,
//! `config/robots/panda_inertial.urdf` as MuJoCo loads it, has the kinematics of
//! `rg_core::chain::panda()` at the flange, to 1e-9 over random postures, and every link's mass;
//! and as a plant process it runs the Panda's pose circle, open and closed loop, with the real
//! controller and harness.
use std::path::PathBuf;
use std::process::Command;

mod common;

fn python() -> PathBuf {
    // MuJoCo's wheel carries its library: nothing else to install; iceoryx2's is the contract's.
    use rg_harness::live::mujoco::{PACKAGES, VENV};
    common::venv(VENV, &PACKAGES)
}

fn script() -> PathBuf {
    rg_harness::live::mujoco::script()
}

fn urdf() -> PathBuf {
    common::config_dir().join("robots/panda_inertial.urdf")
}

/// The largest difference, over 20 postures spread over `chain`'s joint ranges, between
/// `chain`'s flange and MuJoCo's frame of `body` in the URDF at `urdf` (position and rotation
/// entries), and MuJoCo's report (`joints`, `mass`).
fn against_mujoco<const N: usize>(
    chain: &rg_core::chain::Chain<N>,
    urdf: &std::path::Path,
    body: &str,
) -> (f64, serde_json::Value) {
    // A fixed LCG: the same postures every run.
    let mut x: u64 = 0x2545_f491_4f6c_dd1d;
    let mut uniform = || {
        x = x.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (x >> 11) as f64 / (1u64 << 53) as f64
    };
    let postures: Vec<rg_core::Vector<N>> = (0..20)
        .map(|_| {
            rg_core::Vector::<N>::from_fn(|i, _| {
                let l = chain.limits[i];
                l.lower + (l.upper - l.lower) * uniform()
            })
        })
        .collect();
    let mut cmd = Command::new(python());
    cmd.arg(script()).args(["fk", "--urdf"]).arg(urdf).args(["--body", body]);
    for q in &postures {
        // `--q=…`: a value that starts with a minus sign is not taken for an option.
        cmd.arg(format!("--q={}", q.iter().map(|v| format!("{v:.17e}")).collect::<Vec<_>>().join(",")));
    }
    let out = cmd.output().expect("python");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert_eq!(report["joints"], N, "the arm's joints and nothing else: {report}");
    let mut worst: f64 = 0.0;
    for (q, frame) in postures.iter().zip(report["frames"].as_array().expect("frames")) {
        let pose = chain.kinematics(q).pose;
        let number = |v: &serde_json::Value| v.as_f64().expect("number");
        for r in 0..3 {
            worst = worst.max((number(&frame["position"][r]) - pose.p[r]).abs());
            for c in 0..3 {
                worst = worst.max((number(&frame["rotation"][r][c]) - pose.r[(r, c)]).abs());
            }
        }
    }
    (worst, report)
}

/// The URDF's masses, summed.
fn urdf_mass(urdf: &std::path::Path) -> f64 {
    let text = std::fs::read_to_string(urdf).expect("urdf");
    text.split("<mass value=\"")
        .skip(1)
        .map(|rest| rest.split('"').next().and_then(|v| v.parse::<f64>().ok()).expect("a mass"))
        .sum()
}

#[test]
fn mujocos_panda_is_rg_cores_panda_with_every_links_mass() {
    let (worst, report) = against_mujoco(&rg_core::chain::panda(), &urdf(), "panda_link8");
    // 6.7e-16 measured (2026-12-21): the same numbers, rounded differently.
    assert!(worst < 1e-9, "MuJoCo against rg-core at the flange: {worst}");
    // Every inertial of the URDF is in MuJoCo's model: the total mass is their sum.
    let (mass, sum) = (report["mass"].as_f64().expect("mass"), urdf_mass(&urdf()));
    assert!((mass - sum).abs() < 1e-9 && mass > 17.0, "{mass} kg against the URDF's {sum} kg");
    eprintln!("MuJoCo's Panda: {mass} kg, flange within {worst:e} of rg-core's");
}

/// A 6-axis arm by the same mechanism: rg-core's chain of `config/robots/ur5_inertial.urdf`
/// (base_link to tool0, as `config/robots/ur5_circle.toml` cuts it) is MuJoCo's, with every
/// link's mass.
#[test]
fn mujocos_ur5_is_rg_cores_chain_of_the_same_urdf() {
    let path = common::config_dir().join("robots/ur5_inertial.urdf");
    let text = std::fs::read_to_string(&path).expect("urdf");
    let chain = rg_core::urdf::serial_chain_between(&text, None, Some("tool0")).expect("chain");
    let chain = chain.chain::<6>().expect("six joints");
    let (worst, report) = against_mujoco(&chain, &path, "tool0");
    assert!(worst < 1e-9, "MuJoCo against rg-core at tool0: {worst}");
    let (mass, sum) = (report["mass"].as_f64().expect("mass"), urdf_mass(&path));
    assert!((mass - sum).abs() < 1e-9 && mass > 20.0, "{mass} kg against the URDF's {sum} kg");
    eprintln!("MuJoCo's UR5: {mass} kg, tool0 within {worst:e} of rg-core's");
}

/// `rg-harness run --config <config>` for 3 s: the harness makes the MuJoCo environment (first
/// use) and starts the real controller and the MuJoCo plant in place of `rg-plant` (state first,
/// at the scenario's start). Asserts a clean run by the harness's verdict, 0 allocations, the
/// plant's summary in the report with every joint driven within its motor's torque, and the
/// robot's tracking from its joint states; returns the report.
fn run_on_mujoco(config: &str, joints: usize) -> serde_json::Value {
    let dir = common::temp_dir("mujoco-plant");
    let instance = common::unique_instance("mujoco");
    let harness = Command::new(common::bin_dir().join("rg-harness"))
        .args(["run", "--duration", "3", "--instance", &instance, "--config"])
        .arg(common::config_dir().join(config))
        .arg("--bin-dir")
        .arg(common::bin_dir())
        .arg("--out")
        .arg(dir.join("out"))
        .output()
        .expect("rg-harness");
    let stderr = String::from_utf8_lossy(&harness.stderr);
    assert!(harness.status.success(), "rg-harness: {stderr}");
    let report = common::read_json(&dir.join("out/report.json"));
    assert_eq!(common::u(&report, "/allocations_in_cycle"), 0);
    assert_eq!(common::u(&report, "/plant_exit"), 0, "{stderr}");
    assert!(common::u(&report, "/states_received") > 0, "the MuJoCo plant published");
    // The robot kept up: no fault latched (the following-error guard judges the measured
    // joints against the references; with `plant.damping = "rest"` the circle's lap latched it).
    assert_eq!(report["last_fault"], "none", "{:#}", report["faults"]);
    assert_eq!(report["faults"]["fault"], serde_json::json!({}), "{:#}", report["faults"]);
    let s = &report["plant_summary"];
    assert!(s["references"].as_u64().expect("count") > 0, "{s}");
    let peaks = s["torque_peak"].as_array().expect("peaks");
    let limits = s["torque_limit"].as_array().expect("limits");
    assert_eq!(peaks.len(), joints, "{s}");
    // Every joint was driven (gravity alone asks for torque), and no torque was commanded
    // beyond its motor's limit.
    for (i, (p, l)) in peaks.iter().zip(limits).enumerate() {
        let (p, l) = (p.as_f64().expect("peak"), l.as_f64().expect("limit"));
        assert!(p > 0.0 && p <= l, "joint {}: {s}", i + 1);
    }
    // Saturation is reported, not judged: a plant descheduled by a loaded VM meets a reference
    // that moved on and may saturate catching up (quiet runs: 0 periods; without the motors'
    // armature, joint 7 chattered at its limit for 1786).
    eprintln!("{config}: MuJoCo plant: {s}");
    // The joints' tracking, judged by the harness from the joint states: every joint, some
    // error (a plant with masses lags), and the worst joint's series for tracking.png.
    let tracked = &report["tracking"]["joints"];
    assert_eq!(tracked["max"].as_array().map(Vec::len), Some(joints), "{tracked}");
    assert!(common::f(tracked, "/max/0") > 0.0 && common::u(tracked, "/states") > 1000, "{tracked}");
    assert!(tracked["series"].as_array().is_some_and(|s| s.len() > 100), "{tracked}");
    assert!(dir.join("out/tracking.png").is_file() && dir.join("out/states.csv").is_file());
    report
}

/// The measured states' path error, mm and degrees at most.
fn measured(report: &serde_json::Value) -> (f64, f64) {
    let m = &report["tracking"]["measured_path"];
    (common::f(m, "/max_position_error_mm"), common::f(m, "/max_orientation_error_deg"))
}

/// The largest joint tracking error of a run (rad), from the harness's `tracking.joints`.
fn worst_joint(report: &serde_json::Value) -> f64 {
    let max = report["tracking"]["joints"]["max"].as_array().expect("joints");
    max.iter().filter_map(serde_json::Value::as_f64).fold(0.0, f64::max)
}

/// 3× the UR5's worst measured path error, mm: 7.48 and 7.46 in two 3 s runs (2026-12-21), in
/// the first 0.2 s, when the self-motion turns joint 4 from -90° at up to 2 rad/s and the arm
/// lags (rms 1.6-1.7 mm; the reference's own 0.65-0.80 mm).
const UR5_BOUND_MM: f64 = 22.5;

/// The circles on MuJoCo, one run after another in one test so that two MuJoCo runs never
/// share the machine (seen: two in parallel doubled the measured error): the Panda open loop
/// (`config/panda_mujoco.toml`), closed loop (`config/panda_mujoco_closed.toml`), and the
/// UR5, a 6-axis arm by the same mechanism (`config/ur5_mujoco.toml`, N = 6, M = 3). Bounds are
/// 3× the worst measured (2026-12-21, 3 s; the plant's PD damping the velocity error against
/// the reference's, `plant.damping = "reference"`), quiet and loaded:
/// - Panda, open loop: the measured states' path error at most 1.37 mm and 0.43° (quiet 0.24
///   mm, 0.22°), the largest joint tracking error 0.0124 rad (quiet 0.0053). With `damping =
///   "rest"` the wrist lags and the hand turns 3.66° off the path in these 3 s: the
///   orientation bound fails (the mutation that checks it);
/// - Panda, closed loop, whose reference restarts from the measured joints each cycle and so
///   takes the plant's damping away: its oscillation grows with the load. Quiet, over the
///   whole 16 s lap, at most 6.93 mm and 2.49°; 3 s beside the rest of the suite at
///   `--test-threads 4`, 36.9 mm and 6.9°. The bound is 3× the latter: the robot follows the
///   circle (0.4 m across) and does not run away, which is what closed loop on these
///   dynamics can promise (crates/rg-harness/README.md, "Closed loop is worse here").
///
/// A plant the load starved (its MuJoCo steps taken late to catch up with real time) meets a
/// reference that moved on: seen under `stress-ng --cpu 2` (2026-12-22), 264 late steps, 83
/// torque-saturated periods and 1.42° against the open loop's 1.3°. A run outside its bounds
/// whose plant fell behind is said and run again, up to [`ATTEMPTS`] times
/// ([`judged_on_mujoco`]); a plant that kept time is judged at once.
#[test]
fn the_harness_runs_the_panda_and_ur5_circles_on_the_mujoco_plant() {
    // The robot is not its reference: a plant with masses lags it, joint by joint (at worst
    // 0.0053 rad quiet, 0.0124 loaded; the lower bound a fifth of the quiet figure, the upper 3×
    // the loaded one). The lower bound compared the hand's orientation error with the
    // reference's own (0.22° against 0.01° quiet), until a run at `--test-threads 4`
    // (2026-12-22) had the reference's own error grow with its stalls to 0.11° against a
    // measured 0.22°: it judged the load, not the plant.
    let open_fits = |r: &serde_json::Value| {
        let (mm, deg) = measured(r);
        mm > 0.0 && mm <= 4.1 && deg <= 1.3 && (1e-3..=0.037).contains(&worst_joint(r))
    };
    let open = judged_on_mujoco("panda_mujoco.toml", 7, open_fits);
    assert!(open_fits(&open), "{} {}", open["tracking"]["measured_path"], open["tracking"]["joints"]["max"]);
    let closed_fits = |r: &serde_json::Value| {
        let (mm, deg) = measured(r);
        r["mode"] == "closed_loop" && mm > 0.0 && mm <= 111.0 && deg <= 21.0
    };
    let closed = judged_on_mujoco("panda_mujoco_closed.toml", 7, closed_fits);
    assert!(closed_fits(&closed), "{}", closed["tracking"]["measured_path"]);
    let ur5_fits = |r: &serde_json::Value| {
        let mm = measured(r).0;
        mm > 0.0 && mm <= UR5_BOUND_MM
    };
    let ur5 = judged_on_mujoco("ur5_mujoco.toml", 6, ur5_fits);
    assert!(ur5_fits(&ur5), "{}", ur5["tracking"]["measured_path"]);
}

/// Runs of one MuJoCo job, at most this many when the plant fell behind.
const ATTEMPTS: usize = 3;

/// [`run_on_mujoco`] until `fits` holds, the plant keeps real time (no late steps) or
/// [`ATTEMPTS`] runs were made: the last run, for the caller to judge.
fn judged_on_mujoco(config: &str, joints: usize, fits: impl Fn(&serde_json::Value) -> bool) -> serde_json::Value {
    let mut attempt = 1;
    loop {
        let report = run_on_mujoco(config, joints);
        let late = common::u(&report["plant_summary"], "/catch_up_steps");
        if fits(&report) || late == 0 || attempt == ATTEMPTS {
            return report;
        }
        eprintln!("{config} attempt {attempt}: outside its bounds, the plant {late} steps late: run again");
        attempt += 1;
    }
}

/// `rg-plant` refuses the MuJoCo model by name, with the file (it is the harness's peer).
#[test]
fn rg_plant_refuses_the_mujoco_model() {
    let out = Command::new(common::bin_dir().join("rg-plant"))
        .arg("--config")
        .arg(common::config_dir().join("panda_mujoco.toml"))
        .output()
        .expect("rg-plant");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && stderr.contains("panda_mujoco.toml") && stderr.contains("rg-harness run"),
        "{stderr}"
    );
}
