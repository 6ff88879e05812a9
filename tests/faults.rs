//! Faults and bad input with the real binaries over real shared memory (crates/rg-cycle/README.md, "Safety"). Each
//! test runs on its own instance. Every run's report is checked for the same safety facts:
//! every reference finite, inside the joint limits, no joint moving more than
//! `max_joint_velocity / rate_hz` between consecutive references (across restarts too), no
//! guard trip, no reference lost, and the controller still cycling. Times in these tests are
//! schedules, never assertions: the VM stalls. (The handover test compares the controller's
//! own stamps with the setpoint timeout, which is what it is about.)
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use serde_json::Value;

mod common;
use common::{count, f, read_json, signal, stop, u, Kid};

/// `rg-harness run` of the main job (`config/default.toml`) on `instance` for `duration`
/// seconds into `out`, starting the binaries of this build; more arguments may follow.
fn default_job(instance: &str, duration: &str, out: &Path) -> Command {
    let mut cmd = Command::new(common::bin_dir().join("rg-harness"));
    cmd.arg("run")
        .arg("--config")
        .arg(common::config_dir().join("default.toml"))
        .args(["--instance", instance, "--duration", duration, "--out"])
        .arg(out)
        .arg("--bin-dir")
        .arg(common::bin_dir());
    cmd
}

fn read_report(out: &Path) -> Value {
    read_json(&out.join("report.json"))
}

fn check_safe(report: &Value) {
    assert_eq!(u(report, "/safety/non_finite_references"), 0, "{report:#}");
    assert_eq!(u(report, "/safety/step_violations"), 0, "{report:#}");
    assert_eq!(u(report, "/safety/acceleration_violations"), 0, "{report:#}");
    assert_eq!(u(report, "/guard_trips"), 0, "{report:#}");
    assert_eq!(u(report, "/joint_limit_violations"), 0, "{report:#}");
    assert_eq!(u(report, "/references_missing"), 0, "{report:#}");
    assert_eq!(u(report, "/allocations_in_cycle"), 0, "{report:#}");
    assert!(u(report, "/cycles") > 100, "the controller kept cycling: {report:#}");
}

/// The paper replay's limits (a joint may move 0.25 rad per cycle: the paper's steps).
const REPLAY: &str =
    "max_joint_velocity = 250.0\nmax_joint_acceleration = 1e6\nmax_joint_jerk = 1e12\nmax_task_speed = 50.0\n\
                      max_task_acceleration = 1e12\nmax_task_jerk = 1e18";
/// A real arm's limits: 3 rad/s (3 mrad per cycle at 1 kHz), 30 rad/s² (the default), 1 unit/s
/// (the target's acceleration and jerk: the defaults).
const REALISTIC: &str = "max_joint_velocity = 3.0\nmax_task_speed = 1.0";

/// A config for fig2 with these `[controller]` and `[plant]` lines (the black box records into
/// `dir/recordings`).
fn write_config(dir: &Path, name: &str, controller: &str, plant: &str) -> PathBuf {
    let paper = common::config_dir().join("paper/fig2.toml");
    let path = dir.join(name);
    std::fs::write(
        &path,
        format!(
            "scenario = {paper:?}\n[controller]\n{controller}\nrecord_dir = {:?}\n[plant]\n{plant}\n[harness]\nsetpoint_rate_hz = 1000.0\n",
            dir.join("recordings")
        ),
    )
    .expect("config");
    path
}

/// One of the binaries on `instance`, its stderr into `dir/<name>.<n>.log`.
fn spawn(dir: &Path, bin: &str, config: &Path, instance: &str, tag: &str) -> Kid {
    let log = std::fs::File::create(dir.join(format!("{bin}.{tag}.log"))).expect("log");
    Kid(Command::new(common::bin_dir().join(bin))
        .arg("--config")
        .arg(config)
        .args(["--instance", instance])
        .stderr(log)
        .spawn()
        .unwrap_or_else(|e| panic!("{bin}: {e}")))
}

/// `rg-harness run --attach` in the background.
fn attach(dir: &Path, config: &Path, instance: &str, out: &str, duration: &str, inject: Option<&str>) -> Kid {
    let log = std::fs::File::create(dir.join(format!("{out}.log"))).expect("log");
    let mut cmd = Command::new(common::bin_dir().join("rg-harness"));
    cmd.arg("run")
        .arg("--attach")
        .arg("--config")
        .arg(config)
        .args(["--instance", instance, "--duration", duration, "--out"])
        .arg(dir.join(out))
        .stdout(Stdio::null())
        .stderr(log);
    if let Some(spec) = inject {
        cmd.args(["--inject", spec]);
    }
    Kid(cmd.spawn().expect("rg-harness"))
}

fn finish(mut child: Kid, dir: &Path, out: &str) -> Value {
    let status = child.0.wait().expect("harness exits");
    let log = std::fs::read_to_string(dir.join(format!("{out}.log"))).unwrap_or_default();
    assert!(status.success(), "rg-harness {out}: {status}\n{log}");
    read_report(&dir.join(out))
}

/// Until `instance` has a reference publisher and a state publisher.
fn wait_up(instance: &str, what: &str) -> Duration {
    use iceoryx2::prelude::PortFactory as _;
    let start = Instant::now();
    let names = rg_ipc::ServiceNames::new(instance).expect("name");
    let node = rg_ipc::ports::open_node(&format!("faults-test-{}", std::process::id())).expect("node");
    let services = rg_ipc::ports::Services::open(&node, &names).expect("services");
    while start.elapsed() < Duration::from_secs(30) {
        if services.reference.dynamic_config().number_of_publishers() >= 1
            && services.state.dynamic_config().number_of_publishers() >= 1
        {
            return start.elapsed();
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    panic!("{what} did not come up on {instance}");
}

/// A subscriber to `instance`'s references (with its node and services), for watching state.
struct Watch {
    _node: iceoryx2::node::Node<rg_ipc::ports::Ipc>,
    _services: rg_ipc::ports::Services,
    sub: iceoryx2::port::subscriber::Subscriber<rg_ipc::ports::Ipc, rg_ipc::JointReference, ()>,
    states: iceoryx2::port::subscriber::Subscriber<rg_ipc::ports::Ipc, rg_ipc::JointState, ()>,
}

impl Watch {
    fn new(instance: &str) -> Self {
        let names = rg_ipc::ServiceNames::new(instance).expect("name");
        let node = rg_ipc::ports::open_node(&format!("faults-watch-{}", std::process::id())).expect("node");
        let services = rg_ipc::ports::Services::open(&node, &names).expect("services");
        let sub = rg_ipc::ports::subscriber(&services.reference, rg_ipc::ports::Services::RECORD_BUFFER).expect("sub");
        let states = rg_ipc::ports::subscriber(&services.state, rg_ipc::ports::Services::RECORD_BUFFER).expect("sub");
        Self { _node: node, _services: services, sub, states }
    }

    /// Until a reference satisfies `pred` (30 s at most); that reference.
    fn until(&self, what: &str, pred: impl Fn(&rg_ipc::JointReference) -> bool) -> rg_ipc::JointReference {
        first_such(&self.sub, what, pred)
    }

    /// Until a joint state satisfies `pred` (30 s at most); that state.
    fn state_until(&self, what: &str, pred: impl Fn(&rg_ipc::JointState) -> bool) -> rg_ipc::JointState {
        first_such(&self.states, what, pred)
    }
}

/// The first sample on `sub` that satisfies `pred`, waiting 30 s at most.
fn first_such<T: Copy + core::fmt::Debug + iceoryx2::prelude::ZeroCopySend + 'static>(
    sub: &iceoryx2::port::subscriber::Subscriber<rg_ipc::ports::Ipc, T, ()>,
    what: &str,
    pred: impl Fn(&T) -> bool,
) -> T {
    let start = Instant::now();
    loop {
        while let Ok(Some(s)) = sub.receive() {
            if pred(&s) {
                return *s;
            }
        }
        assert!(start.elapsed() < Duration::from_secs(30), "never saw: {what}");
        std::thread::sleep(Duration::from_micros(500));
    }
}

/// A controller and a plant on a fresh instance, both up: `(dir, instance, config, controller,
/// plant)`. `controller` holds all `[controller]` lines but the limits ([`REPLAY`]).
fn system(name: &str, controller: &str) -> (PathBuf, String, PathBuf, Kid, Kid) {
    system_with(name, &format!("{REPLAY}\n{controller}"))
}

/// [`system`] with every `[controller]` line given.
fn system_with(name: &str, controller: &str) -> (PathBuf, String, PathBuf, Kid, Kid) {
    let dir = common::temp_dir(&format!("faults-{name}"));
    let instance = common::unique_instance(name);
    let config = write_config(&dir, &format!("{name}.toml"), controller, "model = \"ideal\"");
    let c = spawn(&dir, "rg-controller", &config, &instance, "1");
    let p = spawn(&dir, "rg-plant", &config, &instance, "1");
    wait_up(&instance, "controller and plant");
    (dir, instance, config, c, p)
}

#[test]
fn bad_setpoints_are_refused_and_the_reference_stays_safe() {
    let dir = common::temp_dir("faults-inject");
    let out = dir.join("out");
    let spec = "nan@0.3,inf@0.5,huge@0.7,unreachable@0.9,wrong_version@1.0,wrong_dim@1.1,jump@1.3+0.05,pause@1.8+0.3";
    let output = default_job(&common::unique_instance("inject"), "3", &out)
        .args(["--inject", spec])
        .output()
        .expect("rg-harness");
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
    let report = read_report(&out);
    check_safe(&report);
    assert_eq!(u(&report, "/controller_exit"), 0);
    for code in ["non_finite", "unreachable", "wrong_version", "wrong_dimension", "jump"] {
        assert!(count(&report, &format!("/faults/setpoint_check/{code}")) > 0, "{code}: {report:#}");
    }
    assert!(count(&report, "/status_counts/setpoint_rejected") >= 6, "{report:#}");
    assert!(count(&report, "/status_counts/stale") > 0, "the 300 ms pause outlasts the 100 ms timeout");
    assert!(count(&report, "/status_counts/target_limited") > 0);
    // It resumed after the pause: the last hold is the pause's stale span, and from its end
    // every cycle answered the newest setpoint it could see, to the last one sent. Counts of
    // the run's own events: however many periods the VM let pass, none may lag.
    check_followed_after_last_hold(&report);
}

/// After the controller last held (`report::AfterHold`), the stream was followed: setpoints
/// came and were answered, and no cycle woke with a setpoint in sight newer than the one it
/// answered.
fn check_followed_after_last_hold(report: &serde_json::Value) {
    let after = &report["after_last_hold"];
    assert!(u(after, "/cycles") > 0 && u(after, "/setpoints_sent") > 0, "streamed after the hold: {report:#}");
    assert!(u(after, "/setpoints_answered") > 0, "answered after the hold: {report:#}");
    assert_eq!(u(after, "/behind"), 0, "a cycle after the hold answered an older setpoint than it saw: {report:#}");
}

#[test]
fn a_killed_plant_latches_plant_lost_until_a_reset_after_its_restart() {
    use rg_ipc::messages::{fault, status};
    let (dir, instance, config, controller, plant) =
        system_with("plantkill", &format!("{REALISTIC}\nmode = \"closed_loop\""));
    let watch = Watch::new(&instance);
    // The reset is sent for the last 2 s of the 6 s stream; each step below waits on what the
    // references show, not on a sleep.
    let harness = attach(&dir, &config, &instance, "run", "6", Some("reset@4+2"));
    watch.until("the stream answered", |r| r.setpoint_seq > 100);
    signal(&plant, libc::SIGKILL);
    let mut plant = plant;
    let _ = plant.0.wait();
    // Latched, the reference brakes to rest (within the acceleration bound), then holds.
    let held = watch.until("the plant_lost fault latched, the reference at rest", |r| {
        r.fault == fault::PLANT_LOST && r.status & status::BRAKING == 0
    });
    while watch.states.receive().ok().flatten().is_some() {}
    let plant = spawn(&dir, "rg-plant", &config, &instance, "2");
    // The restarted plant's first state is the held reference: the emulated robot continues
    // where the reference stream is, no jump.
    let first = watch.state_until("the restarted plant's first state", |s| s.seq == 1);
    assert_eq!(first.q[..4], held.q_ref[..4], "{first:?} vs {held:?}");
    let back = watch.until("states again, the fault still latched", |r| {
        r.status & status::PLANT_LOST == 0 && r.status & status::FAULT != 0
    });
    // Latched, the reference held: the restarted plant took it up where it was.
    assert_eq!(back.q_ref, held.q_ref, "held while latched");
    let report = finish(harness, &dir, "run");
    stop(plant);
    stop(controller);
    check_safe(&report);
    assert!(count(&report, "/status_counts/plant_lost") >= 20, "{report:#}");
    assert!(count(&report, "/faults/fault/plant_lost") > 0, "latched: {report:#}");
    assert_eq!(report["last_fault"], "none", "the reset cleared it: {report:#}");
    assert_eq!(u(&report, "/controller_runs"), 1);
    let plant_log = std::fs::read_to_string(dir.join("rg-plant.2.log")).unwrap_or_default();
    assert!(plant_log.contains("at the controller's newest reference"), "{plant_log}");
}

#[test]
fn a_killed_controller_restarts_on_the_same_instance_from_the_plants_posture() {
    // A real arm's velocity bound: the references across the restart must continue within
    // 3 mrad per cycle (check_safe: no step violation across controller runs).
    let (dir, instance, config, controller, plant) =
        system_with("ctlkill", &format!("{REALISTIC}\nmode = \"open_loop\""));
    let harness = attach(&dir, &config, &instance, "run", "3", None);
    // Watch the references to see when the restarted controller's first one (seq 1) arrives.
    let names = rg_ipc::ServiceNames::new(&instance).expect("name");
    let node = rg_ipc::ports::open_node("faults-restart-watch").expect("node");
    let services = rg_ipc::ports::Services::open(&node, &names).expect("services");
    let watch = rg_ipc::ports::subscriber(&services.reference, rg_ipc::ports::Services::RECORD_BUFFER).expect("sub");
    std::thread::sleep(Duration::from_millis(1000));
    let mut controller = controller;
    signal(&controller, libc::SIGKILL);
    let _ = controller.0.wait();
    while rg_ipc::ports::newest(&watch).is_some() {}
    let restart = Instant::now();
    let controller = spawn(&dir, "rg-controller", &config, &instance, "2");
    loop {
        if let Ok(Some(r)) = watch.receive() {
            if r.seq == 1 {
                break;
            }
        }
        assert!(restart.elapsed() < Duration::from_secs(30), "the restarted controller never published");
        std::thread::sleep(Duration::from_micros(200));
    }
    // Reported, not asserted (the VM stalls): crates/rg-cycle/README.md quotes it.
    eprintln!("restarted controller: first reference {:?} after spawn", restart.elapsed());
    let report = finish(harness, &dir, "run");
    stop(controller);
    stop(plant);
    check_safe(&report);
    assert_eq!(u(&report, "/controller_runs"), 2, "{report:#}");
    assert!(f(&report, "/safety/allowed_joint_step") <= 3e-3 + 1e-15, "the realistic bound: {report:#}");
    let log = std::fs::read_to_string(dir.join("rg-controller.2.log")).unwrap_or_default();
    assert!(log.contains("start at the plant's joint state"), "{log}");
}

#[test]
fn a_killed_harness_leaves_the_controller_holding_and_the_next_one_resumes() {
    let (dir, instance, config, controller, plant) = system("harnesskill", "mode = \"open_loop\"");
    let mut first = attach(&dir, &config, &instance, "first", "10", None);
    std::thread::sleep(Duration::from_millis(1000));
    signal(&first, libc::SIGKILL);
    let _ = first.0.wait();
    std::thread::sleep(Duration::from_millis(300));
    let second = attach(&dir, &config, &instance, "second", "1.5", None);
    let report = finish(second, &dir, "second");
    stop(controller);
    stop(plant);
    check_safe(&report);
    assert!(count(&report, "/status_counts/stale") >= 1, "held while no harness streamed: {report:#}");
    // The second harness is followed (its seq restarted at 1; answers are counted by stamps):
    // the last hold came before its first setpoint, and from there every cycle answered the
    // newest setpoint it could see. Counts of the run's own events, not of nominal rates.
    check_followed_after_last_hold(&report);
    assert_eq!(
        u(&report, "/after_last_hold/setpoints_sent"),
        u(&report, "/setpoints_sent"),
        "a hold after the second harness began: {report:#}"
    );
}

#[test]
fn a_killed_harness_takes_its_children_down_cleanly() {
    use iceoryx2::prelude::PortFactory as _;
    let dir = common::temp_dir("faults-orphans");
    let instance = common::unique_instance("orphans");
    // Hold the services open for the whole test: opening them just after the children exit
    // races with iceoryx2 removing the services their last users left.
    let names = rg_ipc::ServiceNames::new(&instance).expect("name");
    let node = rg_ipc::ports::open_node("faults-orphans-test").expect("node");
    let services = rg_ipc::ports::Services::open(&node, &names).expect("services");
    let publishers = || {
        services.reference.dynamic_config().number_of_publishers()
            + services.state.dynamic_config().number_of_publishers()
    };
    let mut harness = Kid(default_job(&instance, "20", &dir.join("out"))
        .stdout(Stdio::null())
        // The children inherit it: their exit lines land here.
        .stderr(std::fs::File::create(dir.join("harness.log")).expect("log"))
        .spawn()
        .expect("rg-harness"));
    // Up means cycling: the controller publishes once the plant's first joint state came.
    let watch = rg_ipc::ports::subscriber(&services.reference, 4).expect("sub");
    let start = Instant::now();
    while publishers() < 2 || rg_ipc::ports::newest(&watch).is_none() {
        assert!(start.elapsed() < Duration::from_secs(30), "the harness's children did not come up");
        std::thread::sleep(Duration::from_millis(5));
    }
    signal(&harness, libc::SIGKILL);
    let _ = harness.0.wait();
    let start = Instant::now();
    while publishers() > 0 {
        assert!(start.elapsed() < Duration::from_secs(30), "the children outlived the harness");
        std::thread::sleep(Duration::from_millis(10));
    }
    // Both went through their own shutdown (SIGTERM from PR_SET_PDEATHSIG), not a kill: each
    // printed its exit summary, which it does only on its way to exit code 0, after the
    // controller published its final SHUTDOWN reference.
    let log = std::fs::read_to_string(dir.join("harness.log")).expect("log");
    assert!(log.contains("rg-controller: stopped after") && log.contains("rg-plant: stopped after"), "{log}");
}

#[test]
fn an_overrun_burst_latches_a_fault_that_a_reset_clears() {
    // The limit is far below the freeze's own skip (about 500 periods) and far above what a
    // quiet VM's late wake-ups add up to.
    let (dir, instance, config, controller, plant) = system("overrun", "overrun_fault_periods = 300");
    let harness = attach(&dir, &config, &instance, "run", "3", Some("reset@2.6"));
    std::thread::sleep(Duration::from_millis(800));
    // Freeze the controller for 500 ms: one overrun of ~500 periods.
    signal(&controller, libc::SIGSTOP);
    std::thread::sleep(Duration::from_millis(500));
    signal(&controller, libc::SIGCONT);
    let report = finish(harness, &dir, "run");
    stop(controller);
    stop(plant);
    check_safe(&report);
    assert!(u(&report, "/longest_skip") > 300, "{report:#}");
    assert!(count(&report, "/faults/fault/overruns") > 0, "{report:#}");
    // Judged on counts, not on the run's timing: the freeze latched the fault, the reset
    // cleared it, and each time the fault latched, more than the limit's 300 periods had been
    // skipped since the episode before began. A VM that stalls after the reset can latch it
    // again, rightly; a monitor that latched on fewer skipped periods (or did not forget the
    // burst at the reset) fails here.
    let episodes: Vec<(&str, u64)> = report["faults"]["episodes"]
        .as_array()
        .expect("faults.episodes")
        .iter()
        .map(|e| (e["fault"].as_str().unwrap_or_default(), e["skipped_before"].as_u64().unwrap_or_default()))
        .collect();
    assert!(
        episodes.windows(2).any(|w| w[0].0 == "overruns" && w[1].0 == "none"),
        "the reset cleared it: {episodes:?}"
    );
    for w in episodes.windows(2).filter(|w| w[0].0 == "none" && w[1].0 == "overruns") {
        assert!(w[1].1 > 300, "latched after {} skipped periods: {episodes:?}", w[1].1);
    }
}

#[test]
fn under_a_busy_neighbour_the_guard_never_trips() {
    // The stress run of crates/rg-cycle/README.md: the other core busy (here a spinning thread; the README
    // shows the stress-ng command) while the default job runs. Overruns are counted, not judged.
    let stop_spin = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let flag = stop_spin.clone();
    let spinner = std::thread::spawn(move || {
        let mut x: u64 = 0;
        while !flag.load(std::sync::atomic::Ordering::Relaxed) {
            x = x.wrapping_mul(6364136223846793005).wrapping_add(1);
            std::hint::black_box(x);
        }
    });
    let dir = common::temp_dir("faults-stress");
    let out = dir.join("out");
    let output = default_job(&common::unique_instance("stress"), "3", &out).output().expect("rg-harness");
    stop_spin.store(true, std::sync::atomic::Ordering::Relaxed);
    let _ = spinner.join();
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
    let report = read_report(&out);
    check_safe(&report);
    eprintln!("stress: overruns {} (longest {})", u(&report, "/overruns"), u(&report, "/longest_skip"));
}

/// SIGINT ends the controller like SIGTERM: the cycle in progress finishes, a final reference
/// with `SHUTDOWN` is published, the summary printed, exit code 0.
#[test]
fn sigint_stops_the_controller_cleanly() {
    let (dir, instance, _config, controller, plant) = system("sigint", "mode = \"open_loop\"");
    let watch = Watch::new(&instance);
    watch.until("the controller cycling", |r| r.seq > 10);
    signal(&controller, libc::SIGINT);
    let last = watch.until("the SHUTDOWN reference", |r| r.status & rg_ipc::messages::status::SHUTDOWN != 0);
    let mut controller = controller;
    let status = controller.0.wait().expect("exits");
    assert_eq!(status.code(), Some(0), "{status}");
    assert!(last.q_ref[..last.joint_count as usize].iter().all(|v| v.is_finite()), "{last:?}");
    stop(plant);
    let log = std::fs::read_to_string(dir.join("rg-controller.1.log")).unwrap_or_default();
    assert!(log.contains("rg-controller: stopped after"), "{log}");
}

/// A reader that never reads (buffer 1, safe overflow) does not block the controller: every
/// reference still reaches the harness, and the idle reader holds only the newest one.
#[test]
fn a_subscriber_that_never_reads_does_not_block_the_controller() {
    let dir = common::temp_dir("faults-overflow");
    let instance = common::unique_instance("overflow");
    let names = rg_ipc::ServiceNames::new(&instance).expect("name");
    let node = rg_ipc::ports::open_node("faults-overflow-test").expect("node");
    let services = rg_ipc::ports::Services::open(&node, &names).expect("services");
    let idle = rg_ipc::ports::subscriber(&services.reference, 1).expect("sub");
    let reader = rg_ipc::ports::subscriber(&services.reference, rg_ipc::ports::Services::RECORD_BUFFER).expect("sub");
    let out = dir.join("out");
    let mut harness =
        Kid(default_job(&instance, "2", &out).stdout(Stdio::null()).stderr(Stdio::null()).spawn().expect("rg-harness"));
    // While the controller runs: after 1000 cycles, the idle reader holds only the newest
    // reference (older ones were overwritten, never waited for).
    let start = Instant::now();
    let mut newest = 0;
    while newest < 1000 {
        while let Ok(Some(r)) = reader.receive() {
            newest = newest.max(r.seq);
        }
        assert!(start.elapsed() < Duration::from_secs(30), "the controller did not cycle");
        std::thread::sleep(Duration::from_millis(1));
    }
    let mut kept = vec![];
    while let Ok(Some(r)) = idle.receive() {
        kept.push(r.seq);
    }
    assert!(
        !kept.is_empty() && kept.len() <= 2 && kept.iter().all(|s| *s + 3 >= newest),
        "kept {kept:?}, newest {newest}"
    );
    let status = harness.0.wait().expect("harness exits");
    assert!(status.success(), "{status}");
    let report = read_report(&out);
    check_safe(&report);
    assert!(u(&report, "/cycles") > 1000, "{report:#}");
}

/// The first file in `dir` whose name contains `what` (30 s at most).
fn recording(dir: &Path, what: &str) -> PathBuf {
    let start = Instant::now();
    loop {
        let found = std::fs::read_dir(dir).into_iter().flatten().flatten().map(|e| e.path()).find(|p| {
            p.extension().is_some_and(|e| e == "rgbb")
                && p.file_name().is_some_and(|n| n.to_string_lossy().contains(what))
        });
        if let Some(p) = found {
            return p;
        }
        assert!(start.elapsed() < Duration::from_secs(30), "no {what} recording in {}", dir.display());
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// The black box with the real binaries: a killed plant latches `plant_lost`, and the
/// controller, still cycling, writes a recording of it from its writer thread; SIGUSR1 writes
/// another, the stop (SIGTERM) a third; `rg-harness replay` reproduces every reference of each
/// bit for bit, and the fault's recording holds the cycles before and after the latch.
#[test]
fn the_black_box_records_a_fault_a_request_and_the_stop_and_each_replays_bit_for_bit() {
    use rg_cycle::recording::{reason, Recording};
    use rg_ipc::messages::fault;
    let (dir, instance, config, controller, plant) =
        system_with("blackbox", &format!("{REALISTIC}\nmode = \"closed_loop\""));
    let recordings = dir.join("recordings");
    let watch = Watch::new(&instance);
    let harness = attach(&dir, &config, &instance, "run", "4", None);
    watch.until("1.5 s of the stream answered", |r| r.setpoint_seq > 1500);
    signal(&plant, libc::SIGKILL);
    let mut plant = plant;
    let _ = plant.0.wait();
    let latched = watch.until("the plant_lost fault latched", |r| r.fault == fault::PLANT_LOST);
    let on_fault = recording(&recordings, "fault-plant_lost");
    watch.until("still cycling after the fault's recording", |r| r.seq > latched.seq + 200);
    signal(&controller, libc::SIGUSR1);
    let on_request = recording(&recordings, "request");
    let report = finish(harness, &dir, "run");
    stop(controller);
    let on_stop = recording(&recordings, "shutdown");
    check_safe(&report);

    let rec = Recording::read_file(&on_fault).expect("the fault's recording");
    assert_eq!((rec.header.reason, rec.header.fault), (reason::FAULT, fault::PLANT_LOST));
    let faults: Vec<u32> = rec.entries.iter().map(|e| e.reference.fault).collect();
    assert_eq!(faults.first(), Some(&fault::NONE), "it starts before the latch");
    assert_eq!(faults.last(), Some(&fault::PLANT_LOST), "and ends with it");
    assert!(rec.entries.iter().all(|e| e.reference.seq <= latched.seq + 1), "handed over at the latch");
    for (i, file) in [&on_fault, &on_request, &on_stop].into_iter().enumerate() {
        let out = dir.join(format!("replay-{i}"));
        let run = Command::new(common::bin_dir().join("rg-harness"))
            .arg("replay")
            .arg(file)
            .arg("--out")
            .arg(&out)
            .output()
            .expect("rg-harness replay");
        let text = format!("{}{}", String::from_utf8_lossy(&run.stdout), String::from_utf8_lossy(&run.stderr));
        assert!(run.status.success(), "{}: {text}", file.display());
        assert!(text.contains("every reference reproduced bit for bit"), "{text}");
        let summary = read_json(&out.join("replay.json"));
        assert_eq!(summary["mismatched_seqs"], serde_json::json!([]), "{summary:#}");
        assert!(u(&summary, "/cycles") > 100, "{summary:#}");
        assert!(out.join("replay.png").exists());
    }

    // And what a replay refuses, each with its exit code and message.
    let replay = |file: &std::path::Path, extra: &[&std::ffi::OsStr]| {
        let run = Command::new(common::bin_dir().join("rg-harness"))
            .arg("replay")
            .arg(file)
            .arg("--out")
            .arg(dir.join("replay-refused"))
            .args(extra)
            .output()
            .expect("rg-harness replay");
        (run.status.code(), String::from_utf8_lossy(&run.stderr).into_owned())
    };
    // A recording cut in half: an error, no abort.
    let bytes = std::fs::read(&on_stop).expect("recording");
    let cut = dir.join("cut.rgbb");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).expect("cut");
    let (code, err) = replay(&cut, &[]);
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains(&format!("reading {}", cut.display())), "{err}");
    assert!(err.contains("truncated: the file ends before the records its header counts"), "{err}");
    // Another configuration than the recording's: with --config it replays, and a lower
    // velocity cap changes the references of the motion before the fault (exit 3).
    let text = std::fs::read_to_string(&config).expect("config");
    let slower = dir.join("slower.toml");
    std::fs::write(&slower, text.replace("max_joint_velocity = 3.0", "max_joint_velocity = 0.01")).expect("config");
    assert_ne!(std::fs::read_to_string(&slower).expect("config"), text, "the cap was replaced");
    let (code, err) = replay(&on_fault, &["--config".as_ref(), slower.as_os_str()]);
    assert_eq!(code, Some(3), "{err}");
    assert!(err.contains("is not the recorded configuration's text"), "{err}");
    assert!(err.contains("references differ from the recording"), "{err}");
    // The recording's own configuration file changed since: refused without --config.
    std::fs::write(&config, format!("{text}\n# edited after the run\n")).expect("config");
    let (code, err) = replay(&on_stop, &[]);
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("changed since the recording was made"), "{err}");
}

/// The handover between two live sources, through the real controller and plant: while source
/// A commands, B's setpoints (another target) are refused and every reference answers A; A's
/// `FLAG_RELEASE` hands over to B at once (within a few cycles, where the timeout is 100);
/// B falling silent hands back to A only after the setpoint timeout (100 ms) on the
/// controller's clock. Every reference stays within the velocity bound of the one before.
#[test]
fn a_release_hands_over_at_once_and_silence_after_the_timeout() {
    use rg_ipc::ports::{self, Services};
    use rg_ipc::Setpoint;
    let (_dir, instance, _config, _controller, _plant) = system_with("handover", REALISTIC);
    let names = rg_ipc::ServiceNames::new(&instance).expect("name");
    let node = ports::open_node(&format!("faults-handover-{}", std::process::id())).expect("node");
    let services = Services::open(&node, &names).expect("services");
    let (a, b) = (ports::publisher(&services.setpoint).expect("A"), ports::publisher(&services.setpoint).expect("B"));
    let refs = ports::subscriber(&services.reference, Services::RECORD_BUFFER).expect("sub");
    let sc = rg_config::Scenario::load(&common::config_dir().join("paper/fig2.toml")).expect("fig2");
    let p0 = sc.evaluator().expect("model").task_at(&sc.start_rad());
    let (target_a, target_b) = (p0.clone(), vec![p0[0] + 0.02, p0[1]]);
    // B's setpoints are numbered from 1 000 000: a reference's `setpoint_seq` says whose it is.
    const B: u64 = 1_000_000;
    let (mut seq_a, mut seq_b) = (0u64, B);
    let mut seen: Vec<rg_ipc::JointReference> = Vec::new();
    let mut phase = 0;
    let (mut released_at, mut b_last_stamp, mut b_took, mut a_took) = (None, 0u64, None, None);
    let mut release_stamp = 0u64;
    let start = Instant::now();
    while a_took.is_none() {
        assert!(start.elapsed() < Duration::from_secs(30), "phase {phase} never ended");
        let now = rg_rt::clock::monotonic_ns();
        let a_sends = phase == 0 || phase == 2;
        if a_sends {
            seq_a += 1;
            let mut sp = Setpoint::new(seq_a, now, &target_a);
            if phase == 0 && seq_a == 600 {
                sp.flags |= Setpoint::FLAG_RELEASE;
                released_at = Some(seq_a);
                release_stamp = now;
                phase = 1;
            }
            ports::send(&a, sp).expect("A");
        }
        if phase <= 1 {
            seq_b += 1;
            ports::send(&b, Setpoint::new(seq_b, now, &target_b)).expect("B");
            b_last_stamp = now;
        }
        while let Ok(Some(r)) = refs.receive() {
            seen.push(*r);
        }
        if phase == 1 && b_took.is_none() {
            b_took = seen.iter().find(|r| r.setpoint_seq > B).map(|r| r.seq);
            // B commands for 300 setpoints, then falls silent; A streams again at once.
            if b_took.is_some() {
                phase = 2;
            }
        }
        if phase == 2 {
            a_took =
                seen.iter().rev().take_while(|r| r.setpoint_seq <= B).last().filter(|r| r.setpoint_seq > 600).copied();
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    let a_took = a_took.expect("A took over again");
    // While A commanded, no reference answered B.
    let before_release: Vec<_> =
        seen.iter().filter(|r| r.setpoint_seq != 0 && r.setpoint_seq <= released_at.expect("released")).collect();
    assert!(before_release.len() > 300, "A was followed: {} references", before_release.len());
    assert!(seen.iter().take_while(|r| r.setpoint_seq <= 600).all(|r| r.setpoint_seq <= B));
    // The release handed over before A's silence could have: within the 100 ms timeout of
    // the release, on the controller's clock.
    let b_took = seen.iter().find(|r| r.seq == b_took.expect("B took over")).copied().expect("B's first");
    let after_release = b_took.publish_ns.saturating_sub(release_stamp);
    assert!(after_release < 100_000_000, "B took over {after_release} ns after A's release");
    // Silence handed back only after the 100 ms timeout, on the controller's clock.
    let after_silence = a_took.publish_ns.saturating_sub(b_last_stamp);
    assert!(after_silence >= 100_000_000, "A took over {after_silence} ns after B's last setpoint");
    // Every step within the 3 rad/s bound at 1 kHz, across both handovers.
    for w in seen.windows(2).filter(|w| w[1].seq == w[0].seq + 1) {
        let step = (0..4).map(|i| (w[1].q_ref[i] - w[0].q_ref[i]).abs()).fold(0.0, f64::max);
        assert!(step <= 3e-3 * (1.0 + 1e-9), "a step of {step} at seq {}", w[1].seq);
    }
}
