//! The spatial robots a scenario can name: the built-in Franka Panda, KUKA iiwa 14 and Universal
//! Robots UR5e (makers' kinematics and limits, `rg_core::chain`), or any serial URDF of
//! [`CHAIN_JOINTS`] moving joints (`rg_core::urdf`), with an
//! optional tool and per-joint limit overrides. Loaded once, at start-up, into a [`ChainModel`]
//! whose joint count is known at run time; [`ChainModel::chain`] gives the const-sized
//! `rg_core::chain::Chain<N>` the cycle runs.
use std::path::{Path, PathBuf};

use rg_core::chain::{Chain, Transform};
use rg_core::urdf::SerialChain;
use serde::Deserialize;

/// The joint counts this build runs chains with (the planar arm: 3 to 6): a pose task needs
/// at least 6 of them, a position task at least 3. Each count is one instance of the cycle per
/// task (`rg_config::model`'s dispatch).
pub const CHAIN_JOINTS: core::ops::RangeInclusive<usize> = 3..=8;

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

/// UR5e joint accelerations, rad/s². Universal Robots publish none for a streamed joint
/// reference; ours is the iiwa's conservative 10 rad/s² (override with `[joint_limits]
/// acceleration`).
pub const UR5E_ACCELERATION: [f64; 6] = [10.0; 6];

/// UR5e joint jerks, rad/s³: the Panda's ratio of jerk to acceleration (500 /s) on
/// [`UR5E_ACCELERATION`], as for the iiwa.
pub const UR5E_JERK: [f64; 6] = [5000.0; 6];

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
    /// Lower position limits, rad (m for a prismatic joint; so are the rates below).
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
    /// `panda`, `iiwa14`, `ur5e`, or the URDF file's name.
    pub name: String,
    /// Joint origins, limits and the end frame after the last joint, the configured tool
    /// included (a built-in model's joints are named `joint1` to `jointN`).
    pub chain: SerialChain,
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
        let chain = SerialChain {
            origins: (0..N).filter_map(|i| chain.origin(i).copied()).collect(),
            tool: *chain.tool(),
            limits: chain.limits.to_vec(),
            kinds: chain.kinds().to_vec(),
            names: (1..=N).map(|i| format!("joint{i}")).collect(),
        };
        Self { name: name.into(), chain, acceleration, jerk }
    }

    /// Number of joints.
    pub fn joints(&self) -> usize {
        self.chain.joints()
    }

    /// The chain as an `N`-joint model (`None` if it has another joint count).
    pub fn chain<const N: usize>(&self) -> Option<Chain<N>> {
        self.chain.chain().ok()
    }

    /// Put `tool` after the model's end frame.
    pub fn set_tool(&mut self, tool: &ToolSpec) -> Result<(), RobotError> {
        if tool.xyz.iter().chain(&tool.rpy).any(|v| !v.is_finite()) {
            return Err(RobotError::ToolNotFinite);
        }
        self.chain.tool = self.chain.tool.then(&Transform::from_xyz_rpy(tool.xyz, tool.rpy));
        Ok(())
    }

    /// Apply per-joint overrides; the error names the key.
    pub fn override_limits(&mut self, o: &JointLimitOverrides) -> Result<(), RobotError> {
        let n = self.joints();
        let check = |key: &'static str, v: &Option<Vec<f64>>, positive: bool| -> Result<(), RobotError> {
            let Some(v) = v else { return Ok(()) };
            if v.len() != n {
                return Err(RobotError::LimitCount { key, found: v.len(), joints: n });
            }
            if let Some(i) = v.iter().position(|x| x.is_nan() || (positive && !(x.is_finite() && *x > 0.0))) {
                let allowed = if positive { "finite and > 0" } else { "a number" };
                return Err(RobotError::LimitValue { key, joint: i + 1, value: v[i], allowed });
            }
            Ok(())
        };
        check("joint_limits.lower", &o.lower, false)?;
        check("joint_limits.upper", &o.upper, false)?;
        check("joint_limits.velocity", &o.velocity, true)?;
        check("joint_limits.acceleration", &o.acceleration, true)?;
        check("joint_limits.jerk", &o.jerk, true)?;
        for i in 0..n {
            let l = &mut self.chain.limits[i];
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
                return Err(RobotError::LimitRange { joint: i + 1, lower: l.lower, upper: l.upper });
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

/// Why a robot could not be loaded or configured. Each names the scenario key it is about
/// ([`RobotError::key`]); its text says what is allowed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RobotError {
    /// `base` or `tip` was given for a built-in robot.
    #[error("is for URDF robots; {robot:?} is built in")]
    EndOfBuiltIn {
        /// `base` or `tip`.
        key: &'static str,
        /// The robot named.
        robot: String,
    },
    /// `robot` is neither built in nor a `.urdf` path.
    #[error("is {robot:?}; allowed: \"panda\", \"iiwa14\", \"ur5e\", or a path to a .urdf file")]
    Unknown {
        /// The robot named.
        robot: String,
    },
    /// The URDF file cannot be read.
    #[error("URDF {} cannot be read: {reason}", file.display())]
    Unreadable {
        /// The file.
        file: PathBuf,
        /// The system's reason.
        reason: String,
    },
    /// The URDF has no link `tip` below its root (or below `base`).
    #[error("link {tip:?} is not in {} (below its root)", file.display())]
    NoSuchTip {
        /// The file.
        file: PathBuf,
        /// The link named.
        tip: String,
    },
    /// The URDF has no link `base`.
    #[error("link {base:?} is not in {}", file.display())]
    NoSuchBase {
        /// The file.
        file: PathBuf,
        /// The link named.
        base: String,
    },
    /// `tip` is not below `base`.
    #[error("link {tip:?} is not below the base link {base:?} in {}", file.display())]
    TipNotBelowBase {
        /// The file.
        file: PathBuf,
        /// The base link.
        base: String,
        /// The tip link.
        tip: String,
    },
    /// The URDF's chain has a joint count this build does not run.
    #[error(
        "{}: the chain has {found} moving joints ({names:?}); this build runs chains of {} to {} joints (planar arms of 3 to 6)",
        file.display(), CHAIN_JOINTS.start(), CHAIN_JOINTS.end()
    )]
    JointCount {
        /// The file.
        file: PathBuf,
        /// Its moving joints.
        found: usize,
        /// Their names.
        names: Vec<String>,
    },
    /// The URDF is not a chain this loader takes.
    #[error("{}: {reason}", file.display())]
    Urdf {
        /// The file.
        file: PathBuf,
        /// The loader's reason.
        reason: String,
    },
    /// `tool.xyz` or `tool.rpy` has a value that is not finite.
    #[error("xyz and rpy must be finite")]
    ToolNotFinite,
    /// A per-joint override has the wrong number of entries.
    #[error("has {found} entries; the robot has {joints} joints")]
    LimitCount {
        /// The override's key, e.g. `joint_limits.lower`.
        key: &'static str,
        /// Its entries.
        found: usize,
        /// The robot's joints.
        joints: usize,
    },
    /// A per-joint override has a value outside what is allowed.
    #[error("joint {joint}: {value} must be {allowed}")]
    LimitValue {
        /// The override's key.
        key: &'static str,
        /// The joint, from 1.
        joint: usize,
        /// Its value.
        value: f64,
        /// What is allowed.
        allowed: &'static str,
    },
    /// A joint's limits, overrides applied, are not an interval.
    #[error("joint {joint}: lower {lower} must be < upper {upper}")]
    LimitRange {
        /// The joint, from 1.
        joint: usize,
        /// Its lower limit.
        lower: f64,
        /// Its upper limit.
        upper: f64,
    },
}

impl RobotError {
    /// The scenario key the error is about.
    pub fn key(&self) -> &'static str {
        match self {
            RobotError::EndOfBuiltIn { key, .. } => key,
            RobotError::NoSuchTip { .. } | RobotError::TipNotBelowBase { .. } => "tip",
            RobotError::NoSuchBase { .. } => "base",
            RobotError::Unknown { .. }
            | RobotError::Unreadable { .. }
            | RobotError::JointCount { .. }
            | RobotError::Urdf { .. } => "robot",
            RobotError::ToolNotFinite => "tool",
            RobotError::LimitCount { key, .. } | RobotError::LimitValue { key, .. } => key,
            RobotError::LimitRange { .. } => "joint_limits",
        }
    }
}

/// Load `robot` (`panda`, `iiwa14`, `ur5e`, or a `.urdf` path relative to `dir`), a URDF's
/// chain from link `base` (default: its root) to link `tip` (default: the end of the one moving
/// branch).
pub fn load(robot: &str, base: Option<&str>, tip: Option<&str>, dir: &Path) -> Result<ChainModel, RobotError> {
    if !robot.ends_with(".urdf") {
        for (key, given) in [("base", base.is_some()), ("tip", tip.is_some())] {
            if given {
                return Err(RobotError::EndOfBuiltIn { key, robot: robot.into() });
            }
        }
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
        "ur5e" => {
            let (a, j) = (UR5E_ACCELERATION.to_vec(), UR5E_JERK.to_vec());
            return Ok(ChainModel::of("ur5e", &rg_core::chain::ur5e(), Some(a), Some(j)));
        }
        _ => {}
    }
    if !robot.ends_with(".urdf") {
        return Err(RobotError::Unknown { robot: robot.into() });
    }
    let file = dir.join(robot);
    let text = std::fs::read_to_string(&file)
        .map_err(|e| RobotError::Unreadable { file: file.clone(), reason: e.to_string() })?;
    use rg_core::urdf::UrdfError;
    match rg_core::urdf::serial_chain_between(&text, base, tip) {
        Ok(chain) if !CHAIN_JOINTS.contains(&chain.joints()) => {
            Err(RobotError::JointCount { file, found: chain.joints(), names: chain.names })
        }
        Ok(chain) => {
            let name = file.file_name().map_or(robot.into(), |n| n.to_string_lossy().into_owned());
            Ok(ChainModel { name, chain, acceleration: None, jerk: None })
        }
        Err(UrdfError::NoSuchTip(tip)) => Err(RobotError::NoSuchTip { file, tip }),
        Err(UrdfError::NoSuchBase(base)) => Err(RobotError::NoSuchBase { file, base }),
        Err(UrdfError::TipNotBelowBase { base, tip }) => Err(RobotError::TipNotBelowBase { file, base, tip }),
        Err(e) => Err(RobotError::Urdf { file, reason: e.to_string() }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each refusal names its key and keeps the text the configs' users see.
    #[test]
    fn refusals_name_their_key() {
        let dir = Path::new(".");
        let err = |r: Result<ChainModel, RobotError>| r.expect_err("refused");
        let e = err(load("kuka", None, None, dir));
        assert_eq!(
            (e.key(), e.to_string()),
            ("robot", r#"is "kuka"; allowed: "panda", "iiwa14", "ur5e", or a path to a .urdf file"#.into())
        );
        let e = err(load("panda", None, Some("hand"), dir));
        assert_eq!((e.key(), e.to_string()), ("tip", r#"is for URDF robots; "panda" is built in"#.into()));
        let e = err(load("ur5e", Some("base_link"), None, dir));
        assert_eq!((e.key(), e.to_string()), ("base", r#"is for URDF robots; "ur5e" is built in"#.into()));
        let robots = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config/robots");
        let e = err(load("panda_rail.urdf", Some("carriage"), None, &robots));
        assert_eq!(e.key(), "base");
        assert!(e.to_string().starts_with(r#"link "carriage" is not in "#), "{e}");
        let e = err(load("panda_rail.urdf", Some("panda_link4"), Some("panda_link2"), &robots));
        assert_eq!(e.key(), "tip");
        assert!(e.to_string().starts_with(r#"link "panda_link2" is not below the base link "panda_link4" in "#), "{e}");
        let rail = load("panda_rail.urdf", None, None, &robots).expect("the rail");
        assert_eq!((rail.joints(), rail.chain.kinds[0]), (8, rg_core::chain::JointKind::Prismatic));
        let cut = load("panda_rail.urdf", Some("panda_link0"), None, &robots).expect("the arm alone");
        assert_eq!(cut.joints(), 7);
        let e = err(load("missing.urdf", None, None, dir));
        assert_eq!(e.key(), "robot");
        assert!(e.to_string().starts_with("URDF ./missing.urdf cannot be read: "), "{e}");
        let mut panda = load("panda", None, None, dir).expect("built in");
        let tool = ToolSpec { xyz: [0.0, 0.0, f64::NAN], rpy: [0.0; 3] };
        assert_eq!(panda.set_tool(&tool).map_err(|e| e.key()), Err("tool"));
        let short = JointLimitOverrides { lower: Some(vec![-1.0]), ..Default::default() };
        let e = panda.override_limits(&short).expect_err("one entry for seven joints");
        assert_eq!((e.key(), e.to_string()), ("joint_limits.lower", "has 1 entries; the robot has 7 joints".into()));
        let crossed =
            JointLimitOverrides { lower: Some(vec![3.0; 7]), upper: Some(vec![2.0; 7]), ..Default::default() };
        let e = panda.override_limits(&crossed).expect_err("lower above upper");
        assert_eq!((e.key(), e.to_string()), ("joint_limits", "joint 1: lower 3 must be < upper 2".into()));
    }
}
