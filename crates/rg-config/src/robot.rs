//! The spatial robots a scenario can name: the built-in Franka Panda and KUKA iiwa 14 (datasheet
//! kinematics and limits, `rg_core::chain`), or any serial URDF (`rg_core::urdf`), with an
//! optional tool and per-joint limit overrides. Loaded once, at start-up, into a [`ChainModel`]
//! whose joint count is known at run time; [`ChainModel::chain`] gives the const-sized
//! `rg_core::chain::Chain<N>` the cycle runs.
use std::path::Path;

use rg_core::chain::{Chain, JointLimits, Transform};
use serde::Deserialize;

/// The joint count this build runs chains with (the planar arm: 3 to 6). Each supported count
/// is one instance of the cycle per task and resolver, so the list is kept to what is used.
pub const CHAIN_JOINTS: usize = 7;

/// Franka Panda joint accelerations, rad/s² (Franka's datasheet: 15, 7.5, 10, 12.5, 15, 20, 20).
pub const PANDA_ACCELERATION: [f64; 7] = [15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0];

/// Franka Panda joint jerks, rad/s³ (Franka's datasheet: 7500, 3750, 5000, 6250, 7500, 10000,
/// 10000).
pub const PANDA_JERK: [f64; 7] = [7500.0, 3750.0, 5000.0, 6250.0, 7500.0, 10_000.0, 10_000.0];

/// KUKA LBR iiwa 14 joint jerks, rad/s³. KUKA publishes none; our choice is the Panda's ratio
/// of jerk to acceleration (500 /s) on [`IIWA14_ACCELERATION`] (override with
/// `[joint_limits] jerk`).
pub const IIWA14_JERK: [f64; 7] = [5000.0; 7];

/// KUKA LBR iiwa 14 joint accelerations, rad/s². KUKA's data sheet gives velocities but no
/// joint accelerations; these are our conservative choice, of the Panda's order (override with
/// `[joint_limits] acceleration`).
pub const IIWA14_ACCELERATION: [f64; 7] = [10.0; 7];

/// A tool frame after the end link: translation (m) and roll-pitch-yaw (rad, URDF convention).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ToolSpec {
    /// Translation, m.
    #[serde(default)]
    pub xyz: [f64; 3],
    /// Roll, pitch, yaw, rad.
    #[serde(default)]
    pub rpy: [f64; 3],
}

/// Per-joint overrides of the model's limits (each list has one entry per joint).
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointLimitOverrides {
    /// Lower position limits, rad.
    pub lower: Option<Vec<f64>>,
    /// Upper position limits, rad.
    pub upper: Option<Vec<f64>>,
    /// Velocity limits, rad/s.
    pub velocity: Option<Vec<f64>>,
    /// Acceleration limits, rad/s² (the controller's reference and the plant's servo model).
    pub acceleration: Option<Vec<f64>>,
    /// Jerk limits, rad/s³ (the controller's reference).
    pub jerk: Option<Vec<f64>>,
}

/// A loaded serial chain, its joint count known at run time.
#[derive(Debug, Clone, PartialEq)]
pub struct ChainModel {
    /// `panda`, `iiwa14`, or the URDF file's name.
    pub name: String,
    /// Joint origins (see `rg_core::chain::Chain::new`).
    pub origins: Vec<Transform>,
    /// End frame after the last joint, the configured tool included.
    pub tool: Transform,
    /// Position and velocity limits per joint.
    pub limits: Vec<JointLimits>,
    /// Acceleration limits per joint, rad/s², where the model has them.
    pub acceleration: Option<Vec<f64>>,
    /// Jerk limits per joint, rad/s³, where the model has them (a URDF has none).
    pub jerk: Option<Vec<f64>>,
}

impl ChainModel {
    fn of<const N: usize>(
        name: &str,
        chain: &Chain<N>,
        acceleration: Option<Vec<f64>>,
        jerk: Option<Vec<f64>>,
    ) -> Self {
        Self {
            name: name.into(),
            origins: (0..N).filter_map(|i| chain.origin(i).copied()).collect(),
            tool: *chain.tool(),
            limits: chain.limits.to_vec(),
            acceleration,
            jerk,
        }
    }

    /// Number of joints.
    pub fn joints(&self) -> usize {
        self.origins.len()
    }

    /// The chain as an `N`-joint model (`None` if it has another joint count).
    pub fn chain<const N: usize>(&self) -> Option<Chain<N>> {
        let origins: [Transform; N] = self.origins.clone().try_into().ok()?;
        let limits: [JointLimits; N] = self.limits.clone().try_into().ok()?;
        Some(Chain::new(origins, self.tool, limits))
    }

    /// Put `tool` after the model's end frame.
    pub fn set_tool(&mut self, tool: &ToolSpec) -> Result<(), String> {
        if tool.xyz.iter().chain(&tool.rpy).any(|v| !v.is_finite()) {
            return Err("xyz and rpy must be finite".into());
        }
        self.tool = self.tool.then(&Transform::from_xyz_rpy(tool.xyz, tool.rpy));
        Ok(())
    }

    /// Apply per-joint overrides; the error names the key.
    pub fn override_limits(&mut self, o: &JointLimitOverrides) -> Result<(), (&'static str, String)> {
        let n = self.joints();
        let check = |key: &'static str, v: &Option<Vec<f64>>, positive: bool| -> Result<(), (&'static str, String)> {
            let Some(v) = v else { return Ok(()) };
            if v.len() != n {
                return Err((key, format!("has {} entries; the robot has {n} joints", v.len())));
            }
            if let Some(i) = v.iter().position(|x| x.is_nan() || (positive && !(x.is_finite() && *x > 0.0))) {
                let what = if positive { "finite and > 0" } else { "a number" };
                return Err((key, format!("joint {}: {} must be {what}", i + 1, v[i])));
            }
            Ok(())
        };
        check("joint_limits.lower", &o.lower, false)?;
        check("joint_limits.upper", &o.upper, false)?;
        check("joint_limits.velocity", &o.velocity, true)?;
        check("joint_limits.acceleration", &o.acceleration, true)?;
        check("joint_limits.jerk", &o.jerk, true)?;
        for i in 0..n {
            let l = &mut self.limits[i];
            if let Some(v) = &o.lower {
                l.lower = v[i];
            }
            if let Some(v) = &o.upper {
                l.upper = v[i];
            }
            if let Some(v) = &o.velocity {
                l.velocity = v[i];
            }
            if l.lower.is_nan() || l.upper.is_nan() || l.lower >= l.upper {
                return Err((
                    "joint_limits",
                    format!("joint {}: lower {} must be < upper {}", i + 1, l.lower, l.upper),
                ));
            }
        }
        if let Some(a) = &o.acceleration {
            self.acceleration = Some(a.clone());
        }
        if let Some(j) = &o.jerk {
            self.jerk = Some(j.clone());
        }
        Ok(())
    }
}

/// Load `robot` (`panda`, `iiwa14`, or a `.urdf` path relative to `dir`) with the URDF's `tip`.
/// The error names the scenario key and says what is allowed.
pub fn load(robot: &str, tip: Option<&str>, dir: &Path) -> Result<ChainModel, (&'static str, String)> {
    if tip.is_some() && !robot.ends_with(".urdf") {
        return Err(("tip", format!("is for URDF robots; {robot:?} is built in")));
    }
    match robot {
        "panda" => {
            let (a, j) = (PANDA_ACCELERATION.to_vec(), PANDA_JERK.to_vec());
            return Ok(ChainModel::of("panda", &rg_core::chain::panda(), Some(a), Some(j)));
        }
        "iiwa14" => {
            let (a, j) = (IIWA14_ACCELERATION.to_vec(), IIWA14_JERK.to_vec());
            return Ok(ChainModel::of("iiwa14", &rg_core::chain::iiwa14(), Some(a), Some(j)));
        }
        _ => {}
    }
    if !robot.ends_with(".urdf") {
        return Err(("robot", format!("is {robot:?}; allowed: \"panda\", \"iiwa14\", or a path to a .urdf file")));
    }
    let file = dir.join(robot);
    let text = std::fs::read_to_string(&file)
        .map_err(|e| ("robot", format!("URDF {} cannot be read: {e}", file.display())))?;
    use rg_core::urdf::UrdfError;
    match rg_core::urdf::chain_from_urdf::<CHAIN_JOINTS>(&text, tip) {
        Ok(chain) => {
            let name = file.file_name().map_or(robot.into(), |n| n.to_string_lossy().into_owned());
            Ok(ChainModel::of(&name, &chain, None, None))
        }
        Err(UrdfError::NoSuchTip(t)) => Err(("tip", format!("link {t:?} is not in {} (below its root)", file.display()))),
        Err(UrdfError::JointCount { found, names, .. }) => Err((
            "robot",
            format!(
                "{}: the chain has {found} moving joints ({names:?}); this build runs chains of {CHAIN_JOINTS} joints (planar arms of 3 to 6)",
                file.display()
            ),
        )),
        Err(e) => Err(("robot", format!("{}: {e}", file.display()))),
    }
}
