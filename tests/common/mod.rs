//! Shared helpers of the cross-crate tests.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Child, Command};

use serde_json::Value;

use rg_harness::paper::{Method, Run, Scenario};

/// The repository's `config/` directory.
/// The fig 2 arm's limiter at 1 kHz as the bounded-step tests use it: ±90° on every relative
/// angle, 0.05 rad a period, no acceleration or jerk bound.
pub fn planar_limiter() -> rg_core::limits::JointLimiter<4> {
    let r = 90f64.to_radians();
    rg_core::limits::JointLimiter {
        lower: [-r; 4],
        upper: [r; 4],
        max_step: [0.05; 4],
        max_step_change: [f64::INFINITY; 4],
        max_step_jerk: [f64::INFINITY; 4],
        coordinates: rg_core::limits::JointCoordinates::PlanarRelative,
    }
}

pub fn config_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("config")
}

/// Load `config/paper/<name>.toml`.
pub fn scenario(name: &str) -> Scenario {
    let path = Scenario::locate(name, &config_dir());
    Scenario::load(&path).unwrap_or_else(|e| panic!("{e}"))
}

/// Run a paper scenario.
pub fn run(name: &str, method: Method) -> Run {
    rg_harness::paper::run(&scenario(name), method).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// The directory holding the workspace's binaries for the profile this test was built with
/// (`target/<profile>/`, the parent of the test's `deps/`), brought up to date first: cargo
/// builds a package's binaries for its own integration tests only, so `rg-controller` and
/// `rg-plant` could otherwise be missing or stale. Up to date, the build is a no-op.
pub fn bin_dir() -> PathBuf {
    static BUILD: std::sync::Once = std::sync::Once::new();
    // With the planted-allocation controller (rg-controller's example `planted`,
    // `tests/verdicts.rs`) in the same build: one resolution of features, one build of
    // rg-controller's library for both (a build of its own rebuilt the library, ~22 s, and held
    // cargo's lock while every other test's build waited).
    BUILD.call_once(|| {
        cargo_build(&["-p", "rg-controller", "-p", "rg-plant", "-p", "rg-harness", "--bins", "--example", "planted"])
    });
    profile_dir()
}

/// `target/<profile>/`: where this test's profile puts the binaries.
fn profile_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("test executable");
    exe.parent().and_then(|d| d.parent()).expect("target/<profile>").to_path_buf()
}

/// `cargo build --quiet ARGS` in this test's profile (from its directory: `debug` is `dev`'s),
/// in the workspace; panics unless it succeeds.
pub fn cargo_build(args: &[&str]) {
    let dir = profile_dir();
    let profile = dir.file_name().and_then(|n| n.to_str()).filter(|&n| n != "debug").unwrap_or("dev");
    let status = Command::new(env!("CARGO"))
        .args(["build", "--quiet", "--profile", profile])
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .status()
        .expect("cargo build");
    assert!(status.success(), "cargo build {args:?} failed");
}

/// A fresh, empty temporary directory for test `name`.
pub fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rg-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

/// An instance name no other test (or parallel run) uses.
pub fn unique_instance(name: &str) -> String {
    let nanos = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.subsec_nanos());
    format!("test_{name}_{}_{nanos}", std::process::id())
}

/// `rg-harness run --config CONFIG --instance I --out OUT EXTRA…` with the real binaries; its
/// `report.json`. Panics (with the output) unless the run succeeds.
pub fn harness_run(config: &Path, instance: &str, out: &Path, extra: &[&str]) -> Value {
    let bins = bin_dir();
    let output = Command::new(bins.join("rg-harness"))
        .arg("run")
        .arg("--config")
        .arg(config)
        .args(["--instance", instance, "--out"])
        .arg(out)
        .arg("--bin-dir")
        .arg(&bins)
        .args(extra)
        .output()
        .expect("start rg-harness");
    let stderr = String::from_utf8_lossy(&output.stderr);
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(output.status.success(), "rg-harness run failed: {}\n{stdout}\n{stderr}", output.status);
    let text = std::fs::read_to_string(out.join("report.json")).expect("report.json");
    serde_json::from_str(&text).expect("report.json is JSON")
}

/// A `u64` at a JSON pointer.
pub fn u(v: &Value, key: &str) -> u64 {
    v.pointer(key).and_then(Value::as_u64).unwrap_or_else(|| panic!("{key} missing in {v:#}"))
}

/// A count at a JSON pointer, 0 where the report leaves it out (a status or code that never
/// occurred).
pub fn count(v: &Value, key: &str) -> u64 {
    v.pointer(key).and_then(Value::as_u64).unwrap_or(0)
}

/// An `f64` at a JSON pointer.
pub fn f(v: &Value, key: &str) -> f64 {
    v.pointer(key).and_then(Value::as_f64).unwrap_or_else(|| panic!("{key} missing in {v:#}"))
}

/// What every clean live run shows: both children exit 0, no reference missing, no
/// steady-state allocation, no joint-limit violation, no guard trip, the plant published; and
/// that the figures judged were there to judge: every cycle's telemetry arrived, every period of
/// the stream was cycled or counted as skipped, setpoints were answered, and no cycle answered an
/// older one than it could see.
pub fn check_clean_run(report: &Value) {
    assert_eq!(u(report, "/controller_exit"), 0);
    assert_eq!(u(report, "/plant_exit"), 0);
    assert_eq!(u(report, "/references_missing"), 0, "every cycle's reference reached the harness");
    // Every period of the stream was cycled or counted as skipped: the telemetry accounts for
    // the time, however loaded the machine (94–102 % of the periods in runs that skipped from
    // 1 % to 45 % of them; the rest fall at the stream's start and end).
    let (cycles, skipped) = (u(report, "/cycles"), u(report, "/overruns"));
    let nominal = f(report, "/duration_s") * f(report, "/rate_hz");
    assert!(
        cycles > 0 && (cycles + skipped) as f64 >= 0.8 * nominal,
        "{cycles} cycles and {skipped} skipped in {nominal:.0} periods"
    );
    assert_eq!(u(report, "/references_received"), cycles + 1, "every cycle plus the SHUTDOWN reference");
    assert_eq!(u(report, "/telemetry_received"), cycles + 1, "every cycle's telemetry, and the SHUTDOWN one's");
    // Setpoints superseded within a cycle (after an overrun) and refused ones go unanswered:
    // 1.6 % of them in a quiet run, 10 % under load; so only this.
    assert!(u(report, "/setpoints_answered") > 0);
    // And none was passed over: from the last hold (the start's NO_SETPOINT at least) on, every
    // cycle answered the newest setpoint visible at its wake.
    assert_eq!(u(report, "/after_last_hold/behind"), 0, "a cycle answered an older setpoint than it saw");
    assert_eq!(u(report, "/allocations_in_cycle"), 0, "steady-state cycles allocated");
    assert_eq!(u(report, "/joint_limit_violations"), 0);
    assert_eq!(u(report, "/guard_trips"), 0);
    assert_eq!(u(report, "/safety/step_violations"), 0, "a joint faster than its bound");
    assert_eq!(u(report, "/safety/acceleration_violations"), 0, "a joint accelerating more than its bound");
    assert_eq!(u(report, "/safety/jerk_violations"), 0, "a joint's jerk over its bound");
    assert!(u(report, "/states_received") > 0, "the plant published");
    assert_eq!(u(report, "/status_counts/shutdown"), 1);
    for key in ["setpoint_to_reference", "compute", "reference_to_plant"] {
        for p in ["p50", "p99", "p999", "max", "count"] {
            u(report, &format!("/latency_ns/{key}/{p}"));
        }
    }
}

/// Run `rg-harness paper --scenario SCENARIO --method rg` into `offline` and assert that the
/// live `trajectory.csv` in `live` equals it: the same header and rows, every numeric column
/// within 1e-12, the basis column exactly.
pub fn assert_live_equals_offline(live: &Path, scenario: &str, offline: &Path) {
    let status = Command::new(bin_dir().join("rg-harness"))
        .args(["paper", "--scenario", scenario, "--method", "rg", "--config-dir"])
        .arg(config_dir())
        .arg("--out")
        .arg(offline)
        .status()
        .expect("rg-harness paper");
    assert!(status.success());
    let read = |p: &Path| -> Vec<Vec<String>> {
        std::fs::read_to_string(p.join("trajectory.csv"))
            .expect("trajectory.csv")
            .lines()
            .map(|l| l.split(',').map(str::to_owned).collect())
            .collect()
    };
    let (live, off) = (read(live), read(offline));
    assert_eq!(live[0], off[0], "same columns");
    assert_eq!(live.len(), off.len(), "same samples");
    let basis = live[0].iter().position(|c| c == "basis").expect("basis column");
    for (a, b) in live.iter().zip(&off).skip(1) {
        assert_eq!(a.len(), b.len());
        for (i, (x, y)) in a.iter().zip(b).enumerate() {
            if i == basis {
                assert_eq!(x, y, "basis at k = {}", a[0]);
                continue;
            }
            let (x, y): (f64, f64) = (x.parse().expect("float"), y.parse().expect("float"));
            assert!((x - y).abs() <= 1e-12, "k = {}, column {}: live {x} vs offline {y}", a[0], live[0][i]);
        }
    }
}

/// A child process that is killed if the test ends early (a failed assertion), so no binary
/// outlives its test.
pub struct Kid(pub Child);

impl Drop for Kid {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// Send `sig` to `child`.
pub fn signal(child: &Kid, sig: i32) {
    // SAFETY: kill(2) on our own child.
    unsafe { libc::kill(child.0.id() as i32, sig) };
}

/// SIGTERM, then wait for the exit.
pub fn stop(mut child: Kid) {
    signal(&child, libc::SIGTERM);
    let _ = child.0.wait();
}

/// A JSON file.
pub fn read_json(path: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).expect("json")).expect("JSON")
}

/// `target/<name>/bin/python`: a virtual environment with `packages` installed from PyPI, made
/// on first use under a file lock (the tests of a binary run in parallel processes) and reused
/// by later runs ([`rg_harness::venv::ensure`], which the harness's MuJoCo runs use too).
pub fn venv(name: &str, packages: &[&str]) -> PathBuf {
    rg_harness::venv::ensure(name, packages).unwrap_or_else(|e| panic!("{e:#}"))
}
