//! Two hosts on one machine, joined only by the real Zenoh tunnel: host A (its own iceoryx2
//! domain) runs `rg-controller`, `rg-plant` and `rg-tunnel --side controller --listen`; host B
//! (another domain: it cannot see A's services) runs `rg-tunnel --side remote --connect` and
//! `rg-harness run --remote`, which streams setpoints at 100 Hz like a remote planner and
//! records the references and telemetry that come back (and `rg-harness monitor` on B shows
//! the controller on A). Midway B's tunnel is killed: the
//! controller on A goes `STALE` and brakes to rest within its bounds; the tunnel restarts and
//! the motion resumes, approached at the task speed (no jump). Times are schedules, never
//! assertions.
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use rg_ipc::messages::status;
use rg_ipc::JointReference;

mod common;
use common::{read_json, signal, stop, u, Kid};

fn spawn(dir: &Path, bin: &str, tag: &str, args: &[&str]) -> Kid {
    let log = std::fs::File::create(dir.join(format!("{bin}.{tag}.log"))).expect("log");
    let exe = if bin == "rg-tunnel" { tunnel_bin() } else { common::bin_dir().join(bin) };
    Kid(Command::new(exe).args(args).stdout(Stdio::null()).stderr(log).spawn().unwrap_or_else(|e| panic!("{bin}: {e}")))
}

/// `rg-tunnel`, built first (`--locked`, its `release-tests` profile) into `target/tunnel`: it is
/// its own workspace (Zenoh is a large build only it needs), so `cargo nextest run --workspace`
/// does not build it.
fn tunnel_bin() -> PathBuf {
    static BUILT: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    BUILT
        .get_or_init(|| {
            let target = common::bin_dir().parent().expect("target").join("tunnel");
            let manifest = Path::new(env!("CARGO_MANIFEST_DIR")).join("crates/rg-tunnel/Cargo.toml");
            let mut cmd = Command::new(env!("CARGO"));
            // The very build `.ci/run` makes (with clippy-driver wrapping rg-tunnel, which lints
            // it), so that here it is a no-op; plain rustc where clippy is not installed.
            let clippy = Command::new("rustc")
                .args(["--print", "sysroot"])
                .output()
                .ok()
                .map(|o| Path::new(String::from_utf8_lossy(&o.stdout).trim()).join("bin/clippy-driver"));
            if let Some(driver) = clippy.filter(|d| d.exists()) {
                cmd.env("RUSTC_WORKSPACE_WRAPPER", driver);
            }
            // Not the variables cargo set for this test (CARGO_MANIFEST_DIR, CARGO_PKG_*, …):
            // build scripts that watch them (ring's does) would make it rebuild everything.
            for (key, _) in std::env::vars_os() {
                if key.to_string_lossy().starts_with("CARGO_") && key != "CARGO_HOME" {
                    cmd.env_remove(key);
                }
            }
            let status = cmd
                .args(["build", "--profile", "release-tests", "--locked", "--quiet", "--manifest-path"])
                .arg(&manifest)
                .arg("--target-dir")
                .arg(&target)
                .status()
                .expect("cargo build rg-tunnel");
            assert!(status.success(), "building rg-tunnel failed");
            target.join("release-tests/rg-tunnel")
        })
        .clone()
}

fn log(dir: &Path, bin: &str, tag: &str) -> String {
    std::fs::read_to_string(dir.join(format!("{bin}.{tag}.log"))).unwrap_or_default()
}

/// A TCP port nobody listens on now.
fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0").expect("bind").local_addr().expect("addr").port()
}

/// Host `domain`'s configuration: the paper's fig2 arm at a real arm's limits, fed at 100 Hz
/// through a 30 ms interpolation delay (the stream issue's slow, jittery planner).
fn config(dir: &Path, domain: &str) -> PathBuf {
    let path = dir.join(format!("{domain}.toml"));
    let paper = common::config_dir().join("paper/fig2.toml");
    std::fs::write(
        &path,
        format!(
            "domain = {domain:?}\nscenario = {paper:?}\n[controller]\nmax_joint_velocity = 3.0\nmax_task_speed = 1.0\n\
             interpolation_delay_ms = 30.0\nrecord_seconds = 0.0\n[harness]\nsetpoint_rate_hz = 100.0\n"
        ),
    )
    .expect("config");
    path
}

#[test]
fn setpoints_cross_in_references_and_telemetry_come_out_and_a_lost_tunnel_stops_the_arm_smoothly() {
    let dir = common::temp_dir("tunnel");
    let instance = common::unique_instance("tunnel");
    let pid = std::process::id();
    let (domain_a, domain_b) = (format!("a{pid}"), format!("b{pid}"));
    let (config_a, config_b) = (config(&dir, &domain_a), config(&dir, &domain_b));
    let endpoint = format!("tcp/127.0.0.1:{}", free_port());
    let ca = config_a.to_str().expect("path");
    let cb = config_b.to_str().expect("path");
    let on_a = ["--config", ca, "--instance", &instance];
    let on_b = ["--config", cb, "--instance", &instance];
    let tunnel_a_args = [&on_a[..], &["--side", "controller", "--listen", &endpoint]].concat();
    let tunnel_b_args = [&on_b[..], &["--side", "remote", "--connect", &endpoint]].concat();

    // This test process watches host A.
    rg_ipc::ports::set_domain(&domain_a).expect("domain");
    let controller = spawn(&dir, "rg-controller", "a", &on_a);
    let plant = spawn(&dir, "rg-plant", "a", &on_a);
    let tunnel_a = spawn(&dir, "rg-tunnel", "a", &tunnel_a_args);
    let tunnel_b = spawn(&dir, "rg-tunnel", "b1", &tunnel_b_args);
    let out = dir.join("remote");
    let out_s = out.to_str().expect("path");
    let harness =
        spawn(&dir, "rg-harness", "b", &[&["run", "--remote", "--duration", "8", "--out", out_s][..], &on_b].concat());

    let watch = Watch::new(&instance);
    let first = watch.until("a remote setpoint reached the controller on A", |r| r.setpoint_seq > 50);
    assert_eq!(first.status & status::NO_SETPOINT, 0);
    // Host B loses its tunnel mid-motion.
    let mut tunnel_b = tunnel_b;
    signal(&tunnel_b, libc::SIGKILL);
    let _ = tunnel_b.0.wait();
    let stale = watch.until("STALE on A", |r| r.status & status::STALE != 0);
    let rest = watch.until("at rest on A, still STALE", |r| {
        r.status & status::STALE != 0 && r.status & status::BRAKING == 0 && r.seq > stale.seq
    });
    let tunnel_b = spawn(&dir, "rg-tunnel", "b2", &tunnel_b_args);
    watch.until("the stream resumed through the new tunnel", |r| {
        r.status & status::STALE == 0 && r.setpoint_seq > rest.setpoint_seq
    });
    // An operator's monitor on host B sees the controller on A through the tunnel.
    let monitor = Command::new(common::bin_dir().join("rg-harness"))
        .args(["monitor", "--plain", "--duration", "1.0", "--interval-ms", "300"])
        .args(on_b)
        .output()
        .expect("rg-harness monitor");
    assert!(monitor.status.success(), "{}", String::from_utf8_lossy(&monitor.stderr));
    let frame = String::from_utf8_lossy(&monitor.stdout);
    for needle in [&format!("instance {instance}")[..], "cycles/s", "fault none", "joint 4"] {
        assert!(frame.contains(needle), "monitor on B lacks {needle:?}:\n{frame}");
    }
    let status = harness_exit(harness);
    assert!(status.success(), "rg-harness --remote: {status}\n{}", log(&dir, "rg-harness", "b"));
    for k in [tunnel_b, tunnel_a, plant, controller] {
        stop(k);
    }
    let (seen, worst_step, worst_change) = watch.bounds_kept();
    assert!(seen > 3000, "A's references watched: {seen}");
    assert!(worst_step <= 1.0 + 1e-9, "a step over the velocity bound: {worst_step}");
    assert!(worst_change <= 1.0 + 1e-6, "a change of step over the acceleration bound: {worst_change}");

    let report = read_json(&out.join("report.json"));
    assert!(u(&report, "/references_received") > 3000, "references came back: {report:#}");
    assert!(u(&report, "/telemetry_received") > 1000, "telemetry came back: {report:#}");
    assert!(u(&report, "/setpoints_answered") > 300, "{report:#}");
    assert!(common::count(&report, "/status_counts/stale") > 0, "B saw the stop: {report:#}");
    assert_eq!(u(&report, "/safety/non_finite_references"), 0);
    assert_eq!(u(&report, "/safety/step_violations"), 0, "{report:#}");
    assert_eq!(u(&report, "/joint_limit_violations"), 0);
    let tunnel_log = log(&dir, "rg-tunnel", "a");
    assert!(tunnel_log.contains("bridged"), "{tunnel_log}");
}

fn harness_exit(mut k: Kid) -> std::process::ExitStatus {
    let start = Instant::now();
    loop {
        if let Some(s) = k.0.try_wait().expect("wait") {
            return s;
        }
        assert!(start.elapsed() < Duration::from_secs(60), "rg-harness --remote did not finish");
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// A's references, each checked against the velocity and acceleration bounds of the one before.
struct Watch {
    _node: iceoryx2::node::Node<rg_ipc::ports::Ipc>,
    _services: rg_ipc::ports::Services,
    sub: iceoryx2::port::subscriber::Subscriber<rg_ipc::ports::Ipc, JointReference, ()>,
    state: std::cell::RefCell<Bounds>,
}

#[derive(Default)]
struct Bounds {
    last: Option<JointReference>,
    last_step: Option<[f64; 4]>,
    seen: u64,
    worst_step: f64,
    worst_change: f64,
}

impl Watch {
    fn new(instance: &str) -> Self {
        let names = rg_ipc::ServiceNames::new(instance).expect("name");
        let node = rg_ipc::ports::open_node(&format!("tunnel-watch-{}", std::process::id())).expect("node");
        let services = rg_ipc::ports::Services::open(&node, &names).expect("services");
        let sub = rg_ipc::ports::subscriber(&services.reference, rg_ipc::ports::Services::RECORD_BUFFER).expect("sub");
        Self { _node: node, _services: services, sub, state: Default::default() }
    }

    /// Until a reference satisfies `pred` (30 s at most), checking every one on the way.
    fn until(&self, what: &str, pred: impl Fn(&JointReference) -> bool) -> JointReference {
        let start = Instant::now();
        loop {
            while let Ok(Some(s)) = self.sub.receive() {
                let r = *s.payload();
                self.check(&r);
                if pred(&r) {
                    return r;
                }
            }
            assert!(start.elapsed() < Duration::from_secs(30), "never saw: {what}");
            std::thread::sleep(Duration::from_micros(500));
        }
    }

    /// 3 rad/s and 30 rad/s² at 1 kHz: 3 mrad per step, 30 µrad per change of step.
    fn check(&self, r: &JointReference) {
        let mut b = self.state.borrow_mut();
        b.seen += 1;
        if let Some(p) = b.last {
            if r.seq == p.seq + 1 {
                let step: [f64; 4] = core::array::from_fn(|i| r.q_ref[i] - p.q_ref[i]);
                let over = step.iter().map(|d| d.abs() / 3e-3).fold(0.0, f64::max);
                b.worst_step = b.worst_step.max(over);
                if let Some(prev) = b.last_step {
                    let change = (0..4).map(|i| (step[i] - prev[i]).abs() / 30e-6).fold(0.0, f64::max);
                    b.worst_change = b.worst_change.max(change);
                }
                b.last_step = Some(step);
            } else {
                b.last_step = None;
            }
        }
        b.last = Some(*r);
    }

    /// Drain what is left; `(references seen, worst step / bound, worst change / bound)`.
    fn bounds_kept(&self) -> (u64, f64, f64) {
        while let Ok(Some(s)) = self.sub.receive() {
            let r = *s.payload();
            self.check(&r);
        }
        let b = self.state.borrow();
        (b.seen, b.worst_step, b.worst_change)
    }
}
