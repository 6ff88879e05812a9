//! The three real binaries as separate processes over real iceoryx2 shared memory, each test on
//! its own instance name so parallel runs do not collide. Nothing here asserts a time: the VM
//! stalls at times, and skipped periods are counted, not failures.
use std::process::Command;

mod common;

use common::{check_clean_run, count, f, harness_run, u};

/// Attempts of the default job before a stall-free one must have come.
const ATTEMPTS: usize = 4;

#[test]
fn default_job_runs_cleanly_over_shared_memory() {
    // A clean setpoint stream is tracked to the scheme's own error: 2.646e-6 at most, the same
    // in each of 8 runs (2026-12-21, `rg-harness run --config config/default.toml --duration
    // 3`, 1 to 7 periods skipped at once); the final error 0 to 4.6e-16. The bounds are 3× those,
    // the first scaled by the skips (below). On a loaded 2-core machine
    // the harness itself can stall (seen: for ~180 ms, while CI compiled beside it); its next
    // setpoint then jumps as far along the path as the stall lasted, the controller approaches
    // it at the maximum task speed (TARGET_LIMITED) and may clamp at joint 4's limit, which fig 2
    // starts at, on the way (POSITION_CLAMPED): the error is then as large as the stall was long
    // (up to 0.56 in 14 of 63 runs). Such a run is no measure of tracking: it is said, and the job
    // runs again, up to ATTEMPTS times; every attempt must be a clean run.
    for attempt in 1..=ATTEMPTS {
        let out = common::temp_dir(&format!("live-default-{attempt}"));
        let config = common::config_dir().join("default.toml");
        let instance = common::unique_instance(&format!("default{attempt}"));
        let report = harness_run(&config, &instance, &out, &["--duration", "3"]);
        check_clean_run(&report);
        check_trajectory_csv(&report, &out);
        let limited =
            count(&report, "/status_counts/target_limited") + count(&report, "/status_counts/position_clamped");
        if limited > 0 {
            eprintln!(
                "attempt {attempt}: {limited} cycles target-limited or clamped after a stall (harness skipped {} periods, controller {}): not judged for tracking, run again",
                u(&report, "/setpoint_periods_skipped"),
                u(&report, "/overruns")
            );
            continue;
        }
        // A skipped period (the controller's, or the harness's: its setpoint then jumps) makes
        // one step cover k + 1 periods, and the step's error can grow with its square where the
        // path is fast (1.04e-5 and 8.5e-6 seen at 4 test threads beside cargo-mutants, no cycle
        // limited; skips on slow stretches leave 2.646e-6): the bound is 3 × 2.646e-6 × (k + 1)²,
        // k the periods skipped at once (the harness's in all: it counts no longest).
        let k = (u(&report, "/longest_skip") + u(&report, "/setpoint_periods_skipped")) as f64;
        let bound = 3.0 * 2.646e-6 * (k + 1.0).powi(2);
        assert!(f(&report, "/tracking/max_task_error") < bound, "over {bound} ({k} periods skipped): {report:#}");
        assert!(f(&report, "/tracking/final_task_error") < 1.5e-15, "{report:#}");
        for p in ["p50", "p99", "p999", "max"] {
            u(&report, &format!("/jitter_ns/wakeup/{p}"));
        }
        return;
    }
    panic!("each of {ATTEMPTS} attempts stalled: the tracking was never judged");
}

/// The default job's `trajectory.csv`: its header, and one row per step of the scheme.
fn check_trajectory_csv(report: &serde_json::Value, out: &std::path::Path) {
    let csv = std::fs::read_to_string(out.join("trajectory.csv")).expect("trajectory.csv");
    assert!(csv.starts_with("k,q1,q2,q3,q4,theta1,theta2,theta3,theta4,px,py,H,basis,task_error\n"));
    // The shutdown's braking cycles are holds, not steps of the scheme: not rows.
    let braking = count(report, "/status_counts/braking");
    assert_eq!(csv.lines().count() as u64, u(report, "/cycles") + 2 - braking, "header, k = 0, one row per step");
}

#[test]
fn closed_loop_with_a_servo_plant_stays_bounded() {
    let dir = common::temp_dir("live-closed");
    let config = dir.join("closed.toml");
    let paper = common::config_dir().join("paper/fig2.toml");
    std::fs::write(
        &config,
        format!(
            "scenario = {paper:?}\n[controller]\nmode = \"closed_loop\"\n[plant]\nmodel = \"servo\"\nbandwidth_hz = 20.0\n[harness]\nduration_s = 2.0\nsetpoint_rate_hz = 200.0\n"
        ),
    )
    .expect("config");
    let report = harness_run(&config, &common::unique_instance("closed"), &dir.join("out"), &[]);
    check_clean_run(&report);
    // The servo lags the reference, and a real arm's limits (3 rad/s, 30 rad/s², 10 000 rad/s³,
    // 1 unit/s) slow the reference on the cosine-timed path (peak speed π/2 of the mean), so the
    // task error is larger than in open loop (0.14 measured with the acceleration bound alone;
    // 0.006-0.013 with the jerk bound, whose approach does not overshoot), but bounded, and
    // nearly closed by the end (1.7e-5 and 1.7e-4 in two runs, with the host's timing: the
    // approach without overshoot is slower than the deadbeat one that used to swing through
    // the target).
    // A stall of the loaded VM makes the stream jump ahead (TARGET_LIMITED); the catch-up then
    // sets the largest error (0.26 seen once).
    // With the smooth target at its default bounds (Franka's 13 units/s², 6500 units/s³ on this
    // arm of 4 units) the 200 Hz stream's start at full speed is caught up later and faster, and
    // in this loop the arm then runs joint 4, which starts at its limit, into it (about 900
    // cycles POSITION_CLAMPED): 0.37-0.52 in five runs; 0.008 with the acceleration unbounded,
    // 0.016 with the ideal plant or in open loop. Keeping the task at the limits is issue 36.
    let stalled = u(&report, "/longest_skip") > 8;
    assert!(f(&report, "/tracking/max_task_error") < if stalled { 0.8 } else { 0.6 }, "{report:#}");
    assert!(f(&report, "/tracking/final_task_error") < 1e-3, "{report:#}");
}

#[test]
fn live_equals_offline() {
    let out = common::temp_dir("live-lockstep");
    let config = common::config_dir().join("lockstep_fig2.toml");
    let report = harness_run(&config, &common::unique_instance("lockstep"), &out.join("live"), &[]);
    assert_eq!(u(&report, "/controller_exit"), 0);
    // One cycle per path sample, then the braking cycles of the shutdown.
    let braking = count(&report, "/status_counts/braking");
    assert_eq!(u(&report, "/cycles") - braking, 199, "one cycle per path sample");
    assert_eq!(u(&report, "/allocations_in_cycle"), 0);
    // Every column: joints, relative angles, end effector, H, basis and task error.
    common::assert_live_equals_offline(&out.join("live"), "fig2", &out.join("offline"));
}

#[test]
fn a_bad_config_is_refused_with_the_key_and_exit_code_2() {
    let dir = common::temp_dir("live-badconfig");
    let paper = common::config_dir().join("paper/fig2.toml");
    let fig2 = std::fs::read_to_string(&paper).expect("fig2");
    std::fs::write(
        dir.join("reversed.toml"),
        fig2.replace("theta_max_deg = [90.0, 90.0, 90.0, 90.0]", "theta_max_deg = [90.0, -95.0, 90.0, 90.0]"),
    )
    .expect("scenario");
    std::fs::write(dir.join("far.toml"), fig2.replace("to = [2.5, 0.7]", "to = [4.5, 0.7]")).expect("scenario");
    // (file, its text, what the message must name: key, value or range)
    let cases: [(&str, String, &[&str]); 10] = [
        (
            "rate.toml",
            format!("scenario = {paper:?}\n[controller]\nrate_hz = 0.0\n"),
            &["`controller.rate_hz`", "is 0", "allowed > 0 to 100000"],
        ),
        (
            "fifo.toml",
            format!("scenario = {paper:?}\n[controller]\nfifo_priority = 120\n"),
            &["`controller.fifo_priority`", "120", "0 (off) to 99"],
        ),
        (
            "rot.toml",
            format!("scenario = {paper:?}\n[controller]\nmax_rotation_speed = -1.0\n"),
            &["`controller.max_rotation_speed`", "finite and > 0"],
        ),
        (
            "servo.toml",
            format!("scenario = {paper:?}\n[plant]\nbandwidth_hz = 900.0\n"),
            &["`plant.bandwidth_hz`", "900", "rate_hz / 4π"],
        ),
        ("passes.toml", format!("scenario = {paper:?}\n[harness]\npasses = 0\n"), &["`harness.passes`", "allowed ≥ 1"]),
        (
            "instance.toml",
            format!("instance = \"a/b\"\nscenario = {paper:?}\n"),
            &["`instance`", "'/'", "letters, digits"],
        ),
        (
            "unknown.toml",
            format!("scenario = {paper:?}\n[controller]\nrate = 5.0\n"),
            &["unknown field `rate`", "rate_hz"],
        ),
        (
            "mode.toml",
            format!("scenario = {paper:?}\n[controller]\nmode = \"fast\"\n"),
            &["fast", "open_loop", "closed_loop", "triggered"],
        ),
        (
            "limits.toml",
            format!("scenario = {:?}\n", dir.join("reversed.toml")),
            &["reversed.toml", "`limits`", "joint 2", "theta_min_deg must be < theta_max_deg"],
        ),
        (
            "reach.toml",
            format!("scenario = {:?}\n", dir.join("far.toml")),
            &["far.toml", "`path.to`", "the arm reaches 0 to 4"],
        ),
    ];
    for (file, text, expected) in cases {
        let config = dir.join(file);
        std::fs::write(&config, text).expect("config");
        let instance = common::unique_instance("bad");
        for bin in ["rg-controller", "rg-plant"] {
            let out = Command::new(common::bin_dir().join(bin))
                .arg("--config")
                .arg(&config)
                .args(["--instance", &instance])
                .output()
                .expect("start");
            assert_eq!(out.status.code(), Some(2), "{bin} {file}");
            let err = String::from_utf8_lossy(&out.stderr);
            assert!(
                err.contains(file) || expected.iter().any(|e| e.ends_with(".toml")),
                "{bin}: names the file: {err}"
            );
            for e in expected {
                assert!(err.contains(e), "{bin} {file}: expected {e:?} in: {err}");
            }
        }
        // Refused before any shared memory: no service of the instance was created.
        if let Ok(names) = rg_ipc::ServiceNames::new(&instance) {
            use iceoryx2::prelude::*;
            for topic in rg_ipc::Topic::ALL {
                let name: ServiceName = names.service(topic).as_str().try_into().expect("service name");
                let exists =
                    ipc::Service::does_exist(&name, Config::global_config(), MessagingPattern::PublishSubscribe)
                        .expect("does_exist");
                assert!(!exists, "{file}: {} exists", names.service(topic));
            }
        }
    }
}

#[test]
fn a_second_controller_on_the_same_instance_refuses() {
    let instance = common::unique_instance("second");
    let config = common::config_dir().join("default.toml");
    let bins = common::bin_dir();
    let mut first = Command::new(bins.join("rg-controller"))
        .arg("--config")
        .arg(&config)
        .args(["--instance", &instance])
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("first controller");
    // Wait until the first one is up: its reference publisher exists.
    {
        use iceoryx2::prelude::PortFactory as _;
        let names = rg_ipc::ServiceNames::new(&instance).expect("name");
        let node = rg_ipc::ports::open_node("second-controller-test").expect("node");
        let services = rg_ipc::ports::Services::open(&node, &names).expect("services");
        let mut up = false;
        for _ in 0..400 {
            if services.reference.dynamic_config().number_of_publishers() >= 1 {
                up = true;
                break;
            }
            std::thread::sleep(std::time::Duration::from_millis(25));
        }
        assert!(up, "the first controller did not come up");
    }
    let out = Command::new(bins.join("rg-controller"))
        .arg("--config")
        .arg(&config)
        .args(["--instance", &instance])
        .output()
        .expect("second controller");
    // SAFETY: kill(2) on our child.
    unsafe { libc::kill(first.id() as i32, libc::SIGTERM) };
    let status = first.wait().expect("first exits");
    assert!(status.success(), "the first controller exits 0 on SIGTERM: {status}");
    assert_eq!(out.status.code(), Some(1));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("another rg-controller"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// `rg-harness monitor` attached to a running job: it draws the controller's state, and the run
/// stays clean (the monitor only subscribes: its connection is counted apart, no steady-state
/// allocation, no reference lost).
#[test]
fn the_monitor_shows_a_running_controller_without_disturbing_it() {
    let out = common::temp_dir("live-monitor");
    let instance = common::unique_instance("monitor");
    let bins = common::bin_dir();
    let mut harness = Command::new(bins.join("rg-harness"))
        .args(["run", "--duration", "4", "--instance", &instance, "--out"])
        .arg(&out)
        .arg("--config")
        .arg(common::config_dir().join("default.toml"))
        .arg("--bin-dir")
        .arg(&bins)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("rg-harness run");
    std::thread::sleep(std::time::Duration::from_millis(1500));
    let monitor = Command::new(bins.join("rg-harness"))
        .args(["monitor", "--plain", "--duration", "1.5", "--interval-ms", "300", "--instance", &instance, "--config"])
        .arg(common::config_dir().join("default.toml"))
        .output()
        .expect("rg-harness monitor");
    assert!(monitor.status.success(), "{}", String::from_utf8_lossy(&monitor.stderr));
    let text = String::from_utf8_lossy(&monitor.stdout);
    for needle in ["cycles/s", "fault none", "wake-up lateness", "joint 4", "task error"] {
        assert!(text.contains(needle), "monitor output lacks {needle:?}:\n{text}");
    }
    assert!(harness.wait().expect("harness").success());
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).expect("report")).expect("JSON");
    check_clean_run(&report);
}

/// With no plant or servo driver the controller publishes nothing: it waits for the robot's
/// posture, and after `start_timeout_ms` ends start-up with exit 3 and a message that says what
/// to do. (Nothing is timed here: the timeout only ends the wait.)
#[test]
fn a_controller_with_no_joint_state_publishes_nothing_and_exits_3() {
    let dir = common::temp_dir("live-nostate");
    let instance = common::unique_instance("nostate");
    let config = dir.join("nostate.toml");
    let paper = common::config_dir().join("paper/fig2.toml");
    std::fs::write(
        &config,
        format!(
            "scenario = {:?}\n[controller]\nstart_timeout_ms = 300.0\nrecord_seconds = 0.0\n",
            paper.to_string_lossy()
        ),
    )
    .expect("config");
    let names = rg_ipc::ServiceNames::new(&instance).expect("name");
    let node = rg_ipc::ports::open_node("nostate-watch").expect("node");
    let services = rg_ipc::ports::Services::open(&node, &names).expect("services");
    let watch = rg_ipc::ports::subscriber(&services.reference, rg_ipc::ports::Services::RECORD_BUFFER).expect("sub");
    let out = Command::new(common::bin_dir().join("rg-controller"))
        .arg("--config")
        .arg(&config)
        .args(["--instance", &instance])
        .output()
        .expect("rg-controller");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(3), "{stderr}");
    assert!(stderr.contains("no valid joint state") && stderr.contains("start = \"scenario\""), "{stderr}");
    assert!(rg_ipc::ports::newest(&watch).is_none(), "a reference was published before the robot's posture");
}

/// A robot that does not follow (here a servo plant of 0.2 Hz behind the Panda's references):
/// its measured posture stays more than `following_error` from the reference for
/// `following_error_cycles`, the `following_error` fault latches and the reference brakes to
/// rest within all its bounds, with the real binaries.
#[test]
fn a_robot_that_does_not_follow_latches_the_following_error_and_the_reference_stops() {
    let dir = common::temp_dir("live-following");
    let config = dir.join("following.toml");
    let scenario = common::config_dir().join("robots/panda_circle.toml");
    std::fs::write(
        &config,
        format!(
            "scenario = {scenario:?}\n[controller]\nalpha_per_s = 100.0\nmax_task_speed = 0.5\nfollowing_error = 0.005\nfollowing_error_cycles = 20\n[plant]\nmodel = \"servo\"\nbandwidth_hz = 0.2\n[harness]\nduration_s = 2.0\n"
        ),
    )
    .expect("config");
    let report = harness_run(&config, &common::unique_instance("following"), &dir.join("out"), &[]);
    assert!(u(&report, "/faults/fault/following_error") > 0, "{report:#}");
    assert!(u(&report, "/status_counts/fault") > 0, "{report:#}");
    for key in ["step_violations", "acceleration_violations", "jerk_violations"] {
        assert_eq!(u(&report, &format!("/safety/{key}")), 0, "{key}: {report:#}");
    }
    assert_eq!(u(&report, "/guard_trips"), 0, "{report:#}");
}
