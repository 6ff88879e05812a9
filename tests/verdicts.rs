//! The judge judged: the real `rg-harness run --attach` against a stand-in controller and plant
//! in this test, which publish exactly the streams a flaw leaves behind. A clean stream exits
//! 0; each flaw exits with its documented code (`rg_harness::live::Verdict`) and names itself:
//! a reference over the velocity bound (3), an allocation in a steady-state cycle (4), a lost
//! reference (5), no telemetry (6).
//!
//! And the real controller with a planted allocation: rg-controller's example `planted` (built
//! with the suite) is `rg-controller`'s process allocating once, in its counted pass at cycle
//! 1500; the harness, running it and the real plant, must exit 4.
//!
//! The stand-in is the input, not the thing tested: the controller's own streams are judged by
//! every other live test; here the harness must catch what a broken controller would send.
use std::process::Command;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use rg_ipc::ports::{self, Services};
use rg_ipc::{ControllerTelemetry, JointReference, JointState, ServiceNames};

mod common;

/// What the stand-in controller gets wrong.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Flaw {
    None,
    /// One reference 0.05 rad off on joint 1 (50× the 1 mrad a cycle allowed).
    Jump,
    /// Telemetry reports one allocation in a steady-state cycle.
    Allocation,
    /// One reference `seq` is skipped.
    Gap,
    /// No telemetry at all.
    NoTelemetry,
}

/// The flawed references, states and telemetry of a controller and its plant at 1 kHz, held at
/// fig2's start posture, until `stop`; the flaw lands 600 cycles after the first setpoint.
fn stand_in(instance: &str, flaw: Flaw, stop: &AtomicBool) {
    let names = ServiceNames::new(instance).expect("names");
    let node = ports::open_node(&format!("verdict-{instance}")).expect("node");
    let s = Services::open(&node, &names).expect("services");
    let setpoints = ports::subscriber(&s.setpoint, 16).expect("setpoint subscriber");
    let references = ports::publisher(&s.reference).expect("reference publisher");
    let states = ports::publisher(&s.state).expect("state publisher");
    let telemetry = ports::publisher(&s.telemetry).expect("telemetry publisher");
    let sc = rg_config::Scenario::load(&common::config_dir().join("paper/fig2.toml")).expect("fig2");
    let start = sc.start_rad();
    let (mut seq, mut streaming_since) = (0u64, None::<u64>);
    let mut deadline = Instant::now();
    while !stop.load(Ordering::Relaxed) {
        seq += 1;
        if ports::newest(&setpoints).is_some() && streaming_since.is_none() {
            streaming_since = Some(seq);
        }
        let at_flaw = streaming_since.is_some_and(|k| seq == k + 600);
        let now = rg_rt::clock::monotonic_ns();
        let mut r = JointReference { joint_count: 4, seq, publish_ns: now, ..JointReference::default() };
        r.q_ref[..4].copy_from_slice(&start);
        if at_flaw && flaw == Flaw::Jump {
            r.q_ref[0] += 0.05;
        }
        if !(at_flaw && flaw == Flaw::Gap) {
            ports::send(&references, r).expect("reference");
        }
        let mut q = JointState { joint_count: 4, seq, reference_seq: seq, ..JointState::default() };
        q.q[..4].copy_from_slice(&start);
        ports::send(&states, q).expect("state");
        if flaw != Flaw::NoTelemetry {
            let allocations = u64::from(flaw == Flaw::Allocation && streaming_since.is_some_and(|k| seq >= k + 600));
            let t =
                ControllerTelemetry { cycle: seq, cycle_start_ns: now, allocations, ..ControllerTelemetry::default() };
            ports::send(&telemetry, t).expect("telemetry");
        }
        deadline += Duration::from_millis(1);
        std::thread::sleep(deadline.saturating_duration_since(Instant::now()));
    }
}

/// `rg-harness run --attach` for 1.5 s of streaming against the stand-in with `flaw`: its exit
/// code and its stderr.
fn judge(flaw: Flaw) -> (Option<i32>, String) {
    let dir = common::temp_dir(&format!("verdict-{flaw:?}"));
    let instance = common::unique_instance(&format!("verdict_{flaw:?}").to_lowercase());
    let config = dir.join("system.toml");
    let fig2 = common::config_dir().join("paper/fig2.toml");
    // The bounds the stand-in's flaw is judged against: 1 rad/s, so 1 mrad a cycle at 1 kHz.
    std::fs::write(&config, format!("scenario = {fig2:?}\n[controller]\nmax_joint_velocity = 1.0\n")).expect("config");
    let stop = Arc::new(AtomicBool::new(false));
    let peer = {
        let (instance, stop) = (instance.clone(), Arc::clone(&stop));
        std::thread::spawn(move || stand_in(&instance, flaw, &stop))
    };
    let out = Command::new(common::bin_dir().join("rg-harness"))
        .args(["run", "--attach", "--duration", "1.5", "--instance", &instance, "--config"])
        .arg(&config)
        .arg("--out")
        .arg(dir.join("out"))
        .output()
        .expect("rg-harness run");
    stop.store(true, Ordering::Relaxed);
    peer.join().expect("stand-in");
    (out.status.code(), String::from_utf8_lossy(&out.stderr).into_owned())
}

#[test]
fn the_harness_exits_with_each_flaws_code_and_names_it() {
    let cases = [
        (Flaw::None, 0, ""),
        (Flaw::Jump, 3, "unsafe references: 0 non-finite, 2 steps over the velocity bound"),
        (Flaw::Allocation, 4, "1 allocations in steady-state cycles"),
        (Flaw::Gap, 5, "1 references never arrived"),
        (Flaw::NoTelemetry, 6, "no telemetry arrived"),
    ];
    // The cases run side by side, each on its own instance.
    let runs: Vec<_> = cases.iter().map(|&(flaw, _, _)| std::thread::spawn(move || judge(flaw))).collect();
    for ((flaw, code, message), run) in cases.into_iter().zip(runs) {
        let (got, stderr) = run.join().expect("case");
        assert_eq!(got, Some(code), "{flaw:?}: {stderr}");
        assert!(stderr.contains(message), "{flaw:?}: expected {message:?} in: {stderr}");
    }
}

/// rg-controller's example `planted` (`crates/rg-controller/examples/planted.rs`, built by
/// [`common::bin_dir`] with the binaries) in a directory of its own as `rg-controller`, beside
/// the real `rg-plant`: a `--bin-dir` for the harness in which the controller allocates once in
/// its loop.
fn planted_bin_dir() -> std::path::PathBuf {
    let bins = common::bin_dir();
    let dir = common::temp_dir("planted-bins");
    std::os::unix::fs::symlink(bins.join("examples/planted"), dir.join("rg-controller")).expect("link");
    std::os::unix::fs::symlink(bins.join("rg-plant"), dir.join("rg-plant")).expect("link");
    dir
}

#[test]
fn a_planted_allocation_in_the_real_controller_exits_4() {
    let bins = planted_bin_dir();
    let dir = common::temp_dir("planted-run");
    let instance = common::unique_instance("planted");
    let out = Command::new(common::bin_dir().join("rg-harness"))
        .args(["run", "--duration", "2.5", "--instance", &instance, "--config"])
        .arg(common::config_dir().join("default.toml"))
        .arg("--out")
        .arg(dir.join("out"))
        .arg("--bin-dir")
        .arg(&bins)
        .output()
        .expect("rg-harness run");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(4), "{stderr}");
    assert!(stderr.contains("1 allocations in steady-state cycles"), "{stderr}");
    let report = common::read_json(&dir.join("out/report.json"));
    assert_eq!(common::u(&report, "/allocations_in_cycle"), 1, "the one planted allocation, counted once");
    assert_eq!(common::u(&report, "/controller_exit"), 0, "the controller ran to its end");
}
