//! `plant.model = "mujoco"`: the MuJoCo plant (`crates/rg-plant/python/mujoco_plant.py`, a
//! Python peer on the contract, as a servo driver is) in place of `rg-plant`. The run makes its
//! virtual environment on first use ([`crate::venv`]), before the controller starts (else the
//! controller would wait for a first joint state through the pip install), and starts the
//! plant at the scenario's posture with `plant.urdf`. The plant writes its summary (torque
//! peaks against the motors' limits, periods saturated, references taken) to
//! `<out>/plant.json` when it stops; the report carries it as `plant_summary`.
use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::Context as _;
use rg_config::SystemConfig;

use super::children::Guard;

/// MuJoCo and iceoryx2's Python binding, and Pillow for `rg-harness render`'s PNG and GIF
/// files, pinned (the tests' `tests/mujoco_model.rs` uses the same environment).
pub const PACKAGES: [&str; 3] = ["mujoco==4.2.0", "iceoryx2==0.9.3", "pillow==12.0.0"];

/// The environment's directory under `target/`.
pub const VENV: &str = "python-mujoco-4.2.0";

/// The plant's script, in the source tree.
pub fn script() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../rg-plant/python/mujoco_plant.py")
}

/// The environment's Python, made if need be.
pub fn python() -> anyhow::Result<PathBuf> {
    crate::venv::ensure(VENV, &PACKAGES)
}

/// Start the MuJoCo plant of `cfg` on `instance` with `python`, its summary into `summary`; it
/// runs until SIGTERM (or `max_s`).
pub(crate) fn spawn(
    python: &Path,
    cfg: &SystemConfig,
    instance: &str,
    summary: &Path,
    max_s: f64,
) -> anyhow::Result<Guard> {
    let urdf = cfg.plant_urdf().context("plant.urdf")?;
    let start: Vec<String> = cfg.scenario.start_rad().iter().map(|v| format!("{v:.17e}")).collect();
    let mut cmd = Command::new(python);
    cmd.arg(script())
        .args(["run", "--instance", instance, "--urdf"])
        .arg(&urdf)
        .arg(format!("--start={}", start.join(",")))
        .args(["--rate", &cfg.plant.rate_hz.to_string(), "--duration", &max_s.to_string()])
        .args(["--damping", cfg.plant.damping.as_str(), "--out"])
        .arg(summary)
        .stdout(std::process::Stdio::null());
    Guard::start("mujoco_plant.py", cmd).with_context(|| format!("starting the MuJoCo plant {}", script().display()))
}

/// The console's line of the plant's summary: per joint torque peak / limit (N·m), periods
/// saturated, the largest joint tracking error (rad).
pub(crate) fn console_line(s: &serde_json::Value) -> String {
    let list = |key: &str| -> Vec<f64> {
        s[key].as_array().map(|a| a.iter().filter_map(serde_json::Value::as_f64).collect()).unwrap_or_default()
    };
    let (peak, limit, error) = (list("torque_peak"), list("torque_limit"), list("joint_error_max"));
    let torques: Vec<String> = peak.iter().zip(&limit).map(|(p, l)| format!("{p:.1}/{l:.0}")).collect();
    let saturated: u64 =
        s["saturated_periods"].as_array().map_or(0, |a| a.iter().filter_map(serde_json::Value::as_u64).sum());
    let (worst, e) = error.iter().enumerate().fold((0, 0.0), |w, (i, &e)| if e > w.1 { (i, e) } else { w });
    format!(
        "MuJoCo plant · torque peak/limit N·m {} · periods saturated {saturated} · largest joint tracking error {e:.4} rad (joint {})",
        torques.join(" "),
        worst + 1
    )
}
