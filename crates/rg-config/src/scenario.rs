//! Scenarios: which arm, where it starts, the path its end effector follows, the objective and
//! the resolver settings. The controller, the plant, the harness and the offline runner all
//! build their models from this one description ([`crate::model`]), so they cannot disagree.
//!
//! Two kinds, told apart by their keys (a file holds the keys of one kind only):
//!
//! **The paper's planar arm** (`config/paper/*.toml`): `link_lengths` (3 to 6 links),
//! `start_deg` (absolute angles), `[limits]` on the relative angles in degrees, `[obstacle]`
//! (a disc), `[objective] kind = "joint_range" | "obstacle" | "manipulability"` (H1, H2, H3).
//!
//! **A spatial chain** (`config/robots/*.toml`): `robot` (panda, iiwa14, ur5e or a URDF file),
//! `base`, `tip`, `task`, `start` in rad, `tool`, `[joint_limits]`, `[objectives]`,
//! `[[obstacles]]`.
//!
//! Both: `samples`, `alpha`, `[path]` and `[resolver]`. Every key, with its unit, default and
//! allowed range, is documented in one place: `config/README.md` ("Scenario keys"; kept true by
//! `crates/rg-config/tests/docs.rs`). The paper's scenarios replay the scheme as printed:
//! hysteresis 1 (the best-conditioned basis at every step) and no step bound.
use std::path::{Path, PathBuf};

use rg_core::basis::BasisPolicy;
use rg_core::resolver::ResolverConfig;
use serde::{Deserialize, Serialize};

pub use rg_model::{Method, PathSpec, MAX_OBSTACLES};

use crate::robot::{self, ChainModel, JointLimitOverrides, ToolSpec};
use crate::ConfigError;

/// A checked scenario.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// Short name (`fig2`).
    pub name: String,
    /// One line for people.
    pub description: String,
    /// Number of path samples including both end points (≥ 2).
    pub samples: usize,
    /// Step size α (> 0).
    pub alpha: f64,
    /// The end-effector path.
    pub path: PathSpec,
    /// Resolver settings.
    pub resolver: ResolverSpec,
    /// The arm and what is specific to its kind.
    pub arm: Arm,
}

/// The arm of a scenario.
// Built once at start-up and read in place: the size of the chain variant costs nothing.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
pub enum Arm {
    /// The paper's planar arm.
    Planar(PlanarArm),
    /// A spatial serial chain.
    Chain(ChainArm),
}

/// A planar scenario's arm, limits, obstacle and objective.
#[derive(Debug, Clone)]
pub struct PlanarArm {
    /// Link lengths; their count is the number of joints N (3 to 6).
    pub link_lengths: Vec<f64>,
    /// Start configuration, *absolute* angles in degrees.
    pub start_deg: Vec<f64>,
    /// Relative-angle limits, if any.
    pub limits: Option<Limits>,
    /// A disc obstacle, if any.
    pub obstacle: Option<Disc>,
    /// What RG and PG maximise.
    pub objective: ObjectiveSpec,
}

/// A chain scenario's model, task, start and objectives.
#[derive(Debug, Clone)]
pub struct ChainArm {
    /// The chain, limits overridden as configured.
    pub model: ChainModel,
    /// The task.
    pub task: TaskKind,
    /// Start posture, rad.
    pub start: Vec<f64>,
    /// Objective weights.
    pub objectives: Weights,
    /// Obstacle spheres.
    pub obstacles: Vec<SphereSpec>,
}

/// What the end effector must do.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum TaskKind {
    /// Position and orientation, M = 6.
    Pose,
    /// Position only, M = 3.
    Position,
}

impl TaskKind {
    /// M.
    pub fn dim(self) -> usize {
        match self {
            TaskKind::Pose => 6,
            TaskKind::Position => 3,
        }
    }
}

/// Joint limits on the relative angles `θ_i`, degrees.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Limits {
    /// Lower limits.
    pub theta_min_deg: Vec<f64>,
    /// Upper limits.
    pub theta_max_deg: Vec<f64>,
}

/// A disc obstacle.
#[derive(Debug, Clone, Copy, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Disc {
    /// Centre.
    pub centre: [f64; 2],
    /// Radius (> 0).
    pub radius: f64,
}

/// An obstacle sphere of a chain scenario.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SphereSpec {
    /// Centre, m, base frame.
    pub centre: [f64; 3],
    /// Radius, m (> 0).
    pub radius: f64,
}

/// The weights of a chain scenario's objectives.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct Weights {
    /// H1 on the model's limits.
    pub joint_range: f64,
    /// `√det(J Jᵀ)` of the task's rows.
    pub manipulability: f64,
    /// Smallest link-capsule to obstacle-sphere clearance (needs `[[obstacles]]`).
    pub clearance: f64,
    /// Capsule radius of every link, m.
    pub link_radius: f64,
}

impl Default for Weights {
    fn default() -> Self {
        Self { joint_range: 1.0, manipulability: 0.0, clearance: 0.0, link_radius: 0.06 }
    }
}

/// The planar scenario's objective.
#[derive(Debug, Clone, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ObjectiveSpec {
    /// H1, joint-range availability on the relative angles (eq 25); needs `[limits]`. (No
    /// fields, as a struct variant: see `PathSpec::Hold`.)
    JointRange {},
    /// H2, distance from the obstacle's centre to the line of link `link` (1-based; eq 26);
    /// needs `[obstacle]`.
    Obstacle {
        /// 1-based link index.
        link: usize,
    },
    /// H3, the planar manipulability index (eq 27).
    Manipulability {
        /// The known maximum of H, for `iterations_to_99pct`.
        #[serde(default)]
        maximum: Option<f64>,
    },
}

/// How RG picks its basis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum BasisKind {
    /// All `C(N, M)` partitions, the largest `|det J_a|`.
    Exhaustive,
    /// Max-volume pivoting on `J_R` (one swap per step).
    MaxVolume,
}

/// Resolver settings of a scenario.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ResolverSpec {
    /// Correction step for RG and PG (never for PS).
    #[serde(default = "yes")]
    pub correction: bool,
    /// Basis hysteresis factor (≥ 1; 1: the best basis at every step).
    #[serde(default = "default_hysteresis")]
    pub hysteresis: f64,
    /// The resolver's own bound on `|dq_i|` per step, rad (`inf`: none).
    #[serde(default = "default_max_joint_step")]
    pub max_joint_step: f64,
    /// Basis policy; exhaustive for the planar arm, max-volume for chains when absent.
    #[serde(default)]
    pub basis: Option<BasisKind>,
    /// RG's first basis, 1-based basic joints; the best one when absent.
    #[serde(default)]
    pub initial_basis: Option<Vec<usize>>,
}

fn yes() -> bool {
    true
}
fn default_hysteresis() -> f64 {
    1.02
}
fn default_max_joint_step() -> f64 {
    0.2
}

impl Default for ResolverSpec {
    fn default() -> Self {
        Self {
            correction: true,
            hysteresis: default_hysteresis(),
            max_joint_step: default_max_joint_step(),
            basis: None,
            initial_basis: None,
        }
    }
}

/// The file as written: the keys of both kinds, each optional; [`Scenario::parse`] sorts them.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    name: String,
    #[serde(default)]
    description: String,
    samples: usize,
    alpha: f64,
    path: PathSpec,
    #[serde(default)]
    resolver: Option<ResolverSpec>,
    // The planar arm.
    link_lengths: Option<Vec<f64>>,
    start_deg: Option<Vec<f64>>,
    limits: Option<Limits>,
    obstacle: Option<Disc>,
    objective: Option<ObjectiveSpec>,
    // A chain.
    robot: Option<String>,
    base: Option<String>,
    tip: Option<String>,
    task: Option<TaskKind>,
    tool: Option<ToolSpec>,
    start: Option<Vec<f64>>,
    joint_limits: Option<JointLimitOverrides>,
    objectives: Option<Weights>,
    #[serde(default)]
    obstacles: Vec<SphereSpec>,
    /// A deployment's arm ([`Scenario::deployment`]): no `start` of its own.
    #[serde(skip)]
    deployment: bool,
}

/// A deployment's `[robot]` may not hold these: they describe a demo.
const DEMO_KEYS: [&str; 10] =
    ["name", "description", "samples", "path", "start", "link_lengths", "start_deg", "limits", "obstacle", "objective"];

impl Scenario {
    /// Read and check a scenario file.
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        Self::parse(&ConfigError::read(path)?, path)
    }

    /// Parse and check scenario text; `path` names the file in messages and locates a URDF.
    pub fn parse(text: &str, path: &Path) -> Result<Self, ConfigError> {
        Self::from_file(ConfigError::parse_toml(text, path)?, path)
    }

    /// The arm of a deployment config: the `[robot]` table of the system config at `path` holds
    /// a chain scenario's keys without its demo (no path, samples or start). The controller then
    /// follows the setpoints it is sent and starts where the robot stands; the model's `start`
    /// is the middle of each joint's range (0 where a range is unbounded), for a loopback plant.
    /// Errors name their key under `robot.`.
    pub fn deployment(robot: &toml::Table, path: &Path) -> Result<Self, ConfigError> {
        let under = |e: ConfigError| match e {
            ConfigError::Invalid { path, key, message } => {
                ConfigError::Invalid { path, key: format!("robot.{key}"), message }
            }
            other => other,
        };
        if let Some(key) = DEMO_KEYS.iter().find(|k| robot.contains_key(**k)) {
            return Err(ConfigError::Invalid {
                path: path.into(),
                key: format!("robot.{key}"),
                message:
                    "is a demo scenario's key; a deployment's [robot] names the arm only: robot, base, tip, task, \
                          tool, joint_limits, objectives, obstacles, resolver, alpha"
                        .into(),
            });
        }
        let mut table = robot.clone();
        table.insert("name".into(), "deployment".into());
        table.insert("samples".into(), 2.into());
        table.entry("alpha").or_insert(0.1.into());
        let mut hold = toml::Table::new();
        hold.insert("kind".into(), "hold".into());
        table.insert("path".into(), hold.into());
        let mut f: File = toml::Value::Table(table)
            .try_into()
            .map_err(|e: toml::de::Error| ConfigError::Parse { path: path.into(), message: format!("[robot]: {e}") })?;
        f.deployment = true;
        Self::from_file(f, path).map_err(under)
    }

    fn from_file(f: File, path: &Path) -> Result<Self, ConfigError> {
        let bad = |key: &str, message: String| ConfigError::Invalid { path: path.into(), key: key.into(), message };
        if f.samples < 2 || f.samples > 10_000_000 {
            return Err(bad("samples", format!("is {}; allowed 2 to 10000000", f.samples)));
        }
        if !(f.alpha.is_finite() && f.alpha > 0.0) {
            return Err(bad("alpha", format!("is {}; must be finite and > 0", f.alpha)));
        }
        let arm = match (&f.link_lengths, &f.robot) {
            (Some(_), None) => Arm::Planar(planar(&f, path)?),
            (None, Some(_)) => Arm::Chain(chain(&f, path)?),
            (Some(_), Some(_)) => {
                return Err(bad("robot", "and `link_lengths` both given; a scenario has one arm".into()))
            }
            (None, None) => {
                return Err(bad(
                    "robot",
                    "missing: give `robot` (panda, iiwa14, ur5e or a URDF file) or the planar arm's `link_lengths`"
                        .into(),
                ))
            }
        };
        let resolver = f.resolver.clone().unwrap_or_default();
        let sc = Scenario {
            name: f.name,
            description: f.description,
            samples: f.samples,
            alpha: f.alpha,
            path: f.path,
            resolver,
            arm,
        };
        sc.check_common(path)?;
        Ok(sc)
    }

    /// The scenario file for a name (`fig2`) or a path: an existing file is taken as is, otherwise
    /// `<config_dir>/paper/<name>.toml`, then `<config_dir>/robots/<name>.toml`.
    pub fn locate(name_or_path: &str, config_dir: &Path) -> PathBuf {
        let p = PathBuf::from(name_or_path);
        if p.is_file() {
            return p;
        }
        let paper = config_dir.join("paper").join(format!("{name_or_path}.toml"));
        let robots = config_dir.join("robots").join(format!("{name_or_path}.toml"));
        if !paper.is_file() && robots.is_file() {
            robots
        } else {
            paper
        }
    }

    /// Number of joints N.
    pub fn joints(&self) -> usize {
        match &self.arm {
            Arm::Planar(p) => p.link_lengths.len(),
            Arm::Chain(c) => c.model.joints(),
        }
    }

    /// Each joint's kind (the planar arm's are revolute): its unit, rad or m.
    pub fn joint_kinds(&self) -> Vec<rg_core::chain::JointKind> {
        match &self.arm {
            Arm::Planar(p) => vec![rg_core::chain::JointKind::Revolute; p.link_lengths.len()],
            Arm::Chain(c) => c.model.chain.kinds.clone(),
        }
    }

    /// Number of task coordinates M.
    pub fn task_dim(&self) -> usize {
        match &self.arm {
            Arm::Planar(_) => 2,
            Arm::Chain(c) => c.task.dim(),
        }
    }

    /// The planar arm, if this is a planar scenario.
    pub fn planar(&self) -> Option<&PlanarArm> {
        match &self.arm {
            Arm::Planar(p) => Some(p),
            Arm::Chain(_) => None,
        }
    }

    /// The start posture `q^0`, rad (the planar arm: absolute angles).
    pub fn start_rad(&self) -> Vec<f64> {
        match &self.arm {
            Arm::Planar(p) => p.start_deg.iter().map(|d| d.to_radians()).collect(),
            Arm::Chain(c) => c.start.clone(),
        }
    }

    /// The resolver settings for `method` (the models carry them: `Model::resolver_config`).
    pub(crate) fn resolver_config(&self, method: Method) -> ResolverConfig {
        let r = &self.resolver;
        let kind = r.basis.unwrap_or(match self.arm {
            Arm::Planar(_) => BasisKind::Exhaustive,
            Arm::Chain(_) => BasisKind::MaxVolume,
        });
        let basis = match kind {
            BasisKind::Exhaustive => BasisPolicy::Exhaustive { hysteresis: r.hysteresis },
            BasisKind::MaxVolume => BasisPolicy::MaxVolume { hysteresis: r.hysteresis },
        };
        ResolverConfig {
            correction: r.correction && method != Method::Ps,
            basis,
            max_joint_step: r.max_joint_step,
            ..ResolverConfig::default()
        }
    }

    fn check_common(&self, path: &Path) -> Result<(), ConfigError> {
        let bad =
            |key: &str, message: String| Err(ConfigError::Invalid { path: path.into(), key: key.into(), message });
        let (n, m) = (self.joints(), self.task_dim());
        let r = &self.resolver;
        if !(r.hysteresis.is_finite() && r.hysteresis >= 1.0) {
            return bad("resolver.hysteresis", format!("is {}; must be ≥ 1", r.hysteresis));
        }
        if r.max_joint_step.is_nan() || r.max_joint_step <= 0.0 {
            return bad("resolver.max_joint_step", format!("is {}; must be > 0 (inf: no bound)", r.max_joint_step));
        }
        if let Some(b) = &r.initial_basis {
            let mut sorted = b.clone();
            sorted.sort_unstable();
            sorted.dedup();
            if b.len() != m || sorted.len() != m || b.iter().any(|i| !(1..=n).contains(i)) {
                return bad("resolver.initial_basis", format!("must be {m} distinct joints in 1..={n}"));
            }
        }
        match &self.path {
            PathSpec::Line { to } if to.len() != m || to.iter().any(|v| !v.is_finite()) => {
                bad("path.to", format!("needs {m} finite task coordinates, got {to:?}"))
            }
            PathSpec::Circle { radius, normal } => {
                if !(radius.is_finite() && *radius > 0.0) {
                    return bad("path.radius", format!("is {radius}; must be finite and > 0"));
                }
                let len = normal.iter().map(|v| v * v).sum::<f64>().sqrt();
                if !(len.is_finite() && len > 0.0) {
                    return bad("path.normal", format!("is {normal:?}; must be a finite, non-zero vector"));
                }
                Ok(())
            }
            _ => Ok(()),
        }
    }
}

/// Refuse the first key given (`true`) in `keys`: it belongs to the other kind of scenario.
fn refuse_keys(path: &Path, keys: &[(&str, bool)], message: &str) -> Result<(), ConfigError> {
    match keys.iter().find(|(_, given)| *given) {
        Some((key, _)) => Err(ConfigError::Invalid { path: path.into(), key: (*key).into(), message: message.into() }),
        None => Ok(()),
    }
}

fn planar(f: &File, path: &Path) -> Result<PlanarArm, ConfigError> {
    let bad = |key: &str, message: String| ConfigError::Invalid { path: path.into(), key: key.into(), message };
    refuse_keys(
        path,
        &[
            ("start", f.start.is_some()),
            ("base", f.base.is_some()),
            ("tip", f.tip.is_some()),
            ("task", f.task.is_some()),
            ("tool", f.tool.is_some()),
            ("joint_limits", f.joint_limits.is_some()),
            ("objectives", f.objectives.is_some()),
            ("obstacles", !f.obstacles.is_empty()),
        ],
        "is a key of chain scenarios (`robot`); the planar arm (`link_lengths`) does not take it",
    )?;
    let link_lengths = f.link_lengths.clone().unwrap_or_default();
    let n = link_lengths.len();
    if !(3..=6).contains(&n) {
        return Err(bad("link_lengths", format!("has {n} links; planar scenarios support 3 to 6")));
    }
    if let Some(i) = link_lengths.iter().position(|l| !(l.is_finite() && *l > 0.0)) {
        return Err(bad("link_lengths", format!("[{i}] must be a finite length > 0")));
    }
    let start_deg =
        f.start_deg.clone().ok_or_else(|| bad("start_deg", "missing: N absolute angles in degrees".into()))?;
    if start_deg.len() != n {
        return Err(bad("start_deg", format!("has {} angles for {n} joints", start_deg.len())));
    }
    if start_deg.iter().any(|v| !v.is_finite()) {
        return Err(bad("start_deg", "must be finite".into()));
    }
    if let Some(l) = &f.limits {
        if l.theta_min_deg.len() != n || l.theta_max_deg.len() != n {
            return Err(bad("limits", format!("needs {n} lower and {n} upper limits")));
        }
        for i in 0..n {
            if l.theta_min_deg[i].is_nan() || l.theta_max_deg[i].is_nan() || l.theta_min_deg[i] >= l.theta_max_deg[i] {
                return Err(bad("limits", format!("joint {}: theta_min_deg must be < theta_max_deg", i + 1)));
            }
        }
        let mut previous = 0.0;
        for (i, q) in start_deg.iter().enumerate() {
            let theta = q - previous;
            previous = *q;
            if theta < l.theta_min_deg[i] - 1e-9 || theta > l.theta_max_deg[i] + 1e-9 {
                return Err(bad(
                    "start_deg",
                    format!(
                        "joint {}: relative angle {theta}° is outside [limits] {}° to {}°",
                        i + 1,
                        l.theta_min_deg[i],
                        l.theta_max_deg[i]
                    ),
                ));
            }
        }
    }
    if let PathSpec::Line { to } = &f.path {
        if to.len() == 2 && to.iter().all(|v| v.is_finite()) {
            let (r_min, r_max) = rg_core::planar::reach(&link_lengths);
            let r = (to[0] * to[0] + to[1] * to[1]).sqrt();
            if r > r_max || r < r_min {
                return Err(bad("path.to", format!("is {r} from the base; the arm reaches {r_min} to {r_max}")));
            }
        }
    }
    if let Some(d) = &f.obstacle {
        if !(d.radius.is_finite() && d.radius > 0.0) || d.centre.iter().any(|v| !v.is_finite()) {
            return Err(bad("obstacle", "needs a finite centre and a radius > 0".into()));
        }
    }
    let objective = f
        .objective
        .clone()
        .ok_or_else(|| bad("objective.kind", "missing: joint_range, obstacle or manipulability".into()))?;
    match objective {
        ObjectiveSpec::JointRange {} if f.limits.is_none() => {
            return Err(bad("objective.kind", "`joint_range` needs a [limits] table".into()))
        }
        ObjectiveSpec::Obstacle { .. } if f.obstacle.is_none() => {
            return Err(bad("objective.kind", "`obstacle` needs an [obstacle] table".into()))
        }
        ObjectiveSpec::Obstacle { link } if !(1..=n).contains(&link) => {
            return Err(bad("objective.link", format!("is {link}; allowed 1 to {n}")))
        }
        _ => {}
    }
    Ok(PlanarArm { link_lengths, start_deg, limits: f.limits.clone(), obstacle: f.obstacle, objective })
}

fn chain(f: &File, path: &Path) -> Result<ChainArm, ConfigError> {
    let bad = |key: &str, message: String| ConfigError::Invalid { path: path.into(), key: key.into(), message };
    refuse_keys(
        path,
        &[
            ("link_lengths", f.link_lengths.is_some()),
            ("start_deg", f.start_deg.is_some()),
            ("limits", f.limits.is_some()),
            ("obstacle", f.obstacle.is_some()),
            ("objective", f.objective.is_some()),
        ],
        "is a key of planar scenarios (`link_lengths`); chain scenarios take `start` (rad), \
                 `joint_limits`, `[[obstacles]]` and `[objectives]`",
    )?;
    let name = f.robot.as_deref().unwrap_or_default();
    let dir = path.parent().unwrap_or(Path::new("."));
    let mut model =
        robot::load(name, f.base.as_deref(), f.tip.as_deref(), dir).map_err(|e| bad(e.key(), e.to_string()))?;
    if let Some(tool) = &f.tool {
        model.set_tool(tool).map_err(|e| bad(e.key(), e.to_string()))?;
    }
    if let Some(o) = &f.joint_limits {
        model.override_limits(o).map_err(|e| bad(e.key(), e.to_string()))?;
    }
    let n = model.joints();
    let task = f.task.ok_or_else(|| bad("task", "missing: pose or position".into()))?;
    if n < task.dim() {
        return Err(bad(
            "task",
            format!(
                "{task:?} has {} coordinates; {} has {n} joints, fewer than that (position: 3 to 8 joints; pose: 6 to 8)",
                task.dim(),
                model.name
            ),
        ));
    }
    let middle = |l: &rg_core::chain::JointLimits| {
        if l.lower.is_finite() && l.upper.is_finite() {
            0.5 * (l.lower + l.upper)
        } else {
            0.0f64.clamp(l.lower, l.upper)
        }
    };
    let start = match (&f.start, f.deployment) {
        (Some(start), _) => start.clone(),
        (None, true) => model.chain.limits.iter().map(middle).collect(),
        (None, false) => return Err(bad("start", format!("missing: {n} joint angles, rad"))),
    };
    if start.len() != n {
        return Err(bad("start", format!("has {} angles; {} has {n} joints", start.len(), model.name)));
    }
    for (i, (q, l)) in start.iter().zip(&model.chain.limits).enumerate() {
        if !q.is_finite() || *q < l.lower || *q > l.upper {
            return Err(bad(
                "start",
                format!("joint {}: {q} rad is outside its limits {} to {} rad", i + 1, l.lower, l.upper),
            ));
        }
    }
    let objectives = f.objectives.unwrap_or_default();
    for (key, w) in [
        ("objectives.joint_range", objectives.joint_range),
        ("objectives.manipulability", objectives.manipulability),
        ("objectives.clearance", objectives.clearance),
        ("objectives.link_radius", objectives.link_radius),
    ] {
        if !(w.is_finite() && w >= 0.0) {
            return Err(bad(key, format!("is {w}; must be finite and ≥ 0")));
        }
    }
    if f.obstacles.len() > MAX_OBSTACLES {
        return Err(bad("obstacles", format!("lists {}; at most {MAX_OBSTACLES}", f.obstacles.len())));
    }
    for (i, s) in f.obstacles.iter().enumerate() {
        if !(s.radius.is_finite() && s.radius > 0.0) {
            return Err(bad(&format!("obstacles[{i}].radius"), format!("is {}; must be finite and > 0", s.radius)));
        }
        if s.centre.iter().any(|v| !v.is_finite()) {
            return Err(bad(&format!("obstacles[{i}].centre"), "must be finite".into()));
        }
    }
    if objectives.clearance > 0.0 && f.obstacles.is_empty() {
        return Err(bad("objectives.clearance", "is > 0 but no [[obstacles]] are listed".into()));
    }
    Ok(ChainArm { model, task, start, objectives, obstacles: f.obstacles.clone() })
}

#[cfg(test)]
mod tests {
    use super::*;

    const FIG2: &str = include_str!("../../../config/paper/fig2.toml");

    fn key_of(text: &str) -> String {
        match Scenario::parse(text, Path::new("s.toml")) {
            Err(ConfigError::Invalid { key, .. }) => key,
            other => panic!("expected a refusal: {other:?}"),
        }
    }

    #[test]
    fn the_shipped_scenario_is_valid() {
        assert!(Scenario::parse(FIG2, Path::new("fig2.toml")).is_ok());
    }

    /// A kind without keys of its own refuses any beside `kind` (serde skipped them in silence
    /// while `hold` and `joint_range` were unit variants).
    #[test]
    fn a_kind_with_no_keys_refuses_a_stray_key() {
        let hold = FIG2.replacen("kind = \"line\"", "kind = \"hold\"", 1);
        assert!(Scenario::parse(&hold.replacen("to = [2.5, 0.7]", "", 1), Path::new("s.toml")).is_ok());
        for text in [hold, FIG2.replacen("kind = \"joint_range\"", "kind = \"joint_range\"\nlink = 2", 1)] {
            match Scenario::parse(&text, Path::new("s.toml")) {
                Err(ConfigError::Parse { message, .. }) => assert!(message.contains("unknown field"), "{message}"),
                other => panic!("expected a refusal: {other:?}"),
            }
        }
    }

    #[test]
    fn bad_scenarios_name_the_key() {
        let cases = [
            ("theta_max_deg = [90.0, 90.0, 90.0, 90.0]", "theta_max_deg = [90.0, -95.0, 90.0, 90.0]", "limits"),
            ("start_deg = [15.0, -15.0, 0.0, 90.0]", "start_deg = [15.0, -15.0, 0.0, 100.0]", "start_deg"),
            ("to = [2.5, 0.7]", "to = [4.5, 0.7]", "path.to"),
            ("to = [2.5, 0.7]", "to = [2.5, 0.7, 0.0]", "path.to"),
            (
                "link_lengths = [1.0, 1.0, 1.0, 1.0]",
                "link_lengths = [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]",
                "link_lengths",
            ),
            ("link_lengths = [1.0, 1.0, 1.0, 1.0]", "link_lengths = [1.0, 1.0, 0.0, 1.0]", "link_lengths"),
            ("alpha = 0.1", "alpha = 0.0", "alpha"),
            ("hysteresis = 1.0", "hysteresis = 0.5", "resolver.hysteresis"),
            ("max_joint_step = inf", "max_joint_step = 0.0", "resolver.max_joint_step"),
            ("link_lengths = [1.0, 1.0, 1.0, 1.0]", "link_lengths = [1.0, 1.0, 1.0, 1.0]\nrobot = \"panda\"", "robot"),
            ("link_lengths = [1.0, 1.0, 1.0, 1.0]", "link_lengths = [1.0, 1.0, 1.0, 1.0]\nstart = [0.0]", "start"),
        ];
        for (from, to, key) in cases {
            assert!(FIG2.contains(from), "{from}");
            assert_eq!(key_of(&FIG2.replacen(from, to, 1)), key, "{to}");
        }
    }
}
