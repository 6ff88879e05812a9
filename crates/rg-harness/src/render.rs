//! `rg-harness render`: a live run drawn by MuJoCo offscreen, from the joint states the robot
//! reported (`states.csv`), into PNG frames and an animated GIF.
//!
//! The drawing is `python/mujoco_render.py`, run in the MuJoCo plant's environment
//! ([`crate::live::mujoco::python`], made on first use). MuJoCo renders through EGL with Mesa's
//! software rasteriser: no GPU and no display. On Debian that is the packages `libegl1`,
//! `libegl-mesa0` and `libgl1-mesa-dri`; without them the script fails and this says which to
//! install. Rendering is not part of the test command: it needs those system packages, and a
//! picture is judged by a person.
use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{bail, Context as _};
use rg_config::SystemConfig;

/// What `rg-harness render` was asked to do.
#[derive(Debug, Clone)]
pub struct RenderOptions {
    /// The run's output directory (`states.csv`, `trajectory.csv`).
    pub run: PathBuf,
    /// The run's system config: its `plant.urdf` is the robot drawn.
    pub config: PathBuf,
    /// The robot's URDF, in place of the config's `plant.urdf`.
    pub urdf: Option<PathBuf>,
    /// Frames per second of the states' time.
    pub fps: f64,
}

/// What was written.
#[derive(Debug, Clone, serde::Deserialize)]
pub struct Rendered {
    /// Frames drawn.
    pub frames: usize,
    /// The animated GIF.
    pub gif: PathBuf,
    /// The first frame.
    pub first: PathBuf,
}

/// The drawing script, in the source tree.
pub fn script() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("python/mujoco_render.py")
}

/// Render `opts.run` into `<run>/render/frame_NNNN.png` and `<run>/render.gif`.
pub fn run(opts: &RenderOptions) -> anyhow::Result<Rendered> {
    let urdf = match &opts.urdf {
        Some(u) => u.clone(),
        None => SystemConfig::load(&opts.config)?.plant_urdf().with_context(|| {
            format!("{} has no plant.urdf: name the robot's URDF with --urdf", opts.config.display())
        })?,
    };
    if !(opts.fps.is_finite() && opts.fps > 0.0) {
        bail!("--fps {} must be a positive number", opts.fps);
    }
    let states = opts.run.join("states.csv");
    if !states.is_file() {
        bail!("{} not found: render draws a run of `rg-harness run` (its --out)", states.display());
    }
    let python = crate::live::mujoco::python()?;
    let out = Command::new(python)
        .arg(script())
        .arg("--urdf")
        .arg(&urdf)
        .arg("--run")
        .arg(&opts.run)
        .args(["--fps", &opts.fps.to_string()])
        .output()
        .with_context(|| format!("running {}", script().display()))?;
    if !out.status.success() {
        let stderr = String::from_utf8_lossy(&out.stderr);
        let hint = if stderr.contains("EGL") || stderr.contains("OpenGL") {
            "\nMuJoCo found no EGL: on Debian, apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri"
        } else {
            ""
        };
        bail!("{} failed ({}):\n{}{hint}", script().display(), out.status, stderr.trim_end());
    }
    serde_json::from_slice(&out.stdout).with_context(|| format!("reading what {} printed", script().display()))
}

#[cfg(test)]
mod tests {
    //! What `render` refuses before it starts Python (drawing itself needs EGL and a person to
    //! judge the picture, and is not in the test command).
    use super::*;

    fn opts(run: &Path, urdf: Option<PathBuf>, fps: f64) -> RenderOptions {
        let config = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config/panda.toml");
        RenderOptions { run: run.to_path_buf(), config, urdf, fps }
    }

    #[test]
    fn a_config_without_a_urdf_asks_for_one() {
        let e = run(&opts(Path::new("/nonexistent"), None, 20.0)).expect_err("no plant.urdf");
        assert!(format!("{e:#}").contains("panda.toml has no plant.urdf: name the robot's URDF with --urdf"), "{e:#}");
    }

    #[test]
    fn a_bad_rate_or_a_directory_without_states_is_named() {
        let urdf = Some(PathBuf::from("robot.urdf"));
        let e = run(&opts(Path::new("/nonexistent"), urdf.clone(), 0.0)).expect_err("fps 0");
        assert!(format!("{e:#}").contains("--fps 0 must be a positive number"), "{e:#}");
        let e = run(&opts(Path::new("/nonexistent/run"), urdf, 20.0)).expect_err("no states");
        assert!(format!("{e:#}").contains("/nonexistent/run/states.csv not found"), "{e:#}");
    }
}
