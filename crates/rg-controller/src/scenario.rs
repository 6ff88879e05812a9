//! The paper's scenarios (`config/paper/*.toml`): arm, start posture, path, limits, obstacle,
//! objective and resolver settings. The controller, the plant, the harness and the offline
//! runner all build their models from this one description, so they cannot disagree.
use std::path::{Path, PathBuf};

use rg_core::basis::{Basis, BasisPolicy};
use rg_core::kinematics::Kinematics;
use rg_core::objective::{JointCoordinates, JointRange, Objective, PlanarLinkLineDistance, PlanarManipulability};
use rg_core::planar::Planar;
use rg_core::resolver::ResolverConfig;
use rg_core::Vector;
use serde::{Deserialize, Serialize};

use crate::ConfigError;

/// Call `$f::<N>($sc, $q)` for the scenario's joint count N (3 to 6) when `$q` has N entries,
/// else `$fallback`.
macro_rules! by_joints {
    ($sc:expr, $q:expr, $f:ident, $fallback:expr) => {
        match ($sc.joints(), $q.len() == $sc.joints()) {
            (3, true) => $f::<3>($sc, $q),
            (4, true) => $f::<4>($sc, $q),
            (5, true) => $f::<5>($sc, $q),
            (6, true) => $f::<6>($sc, $q),
            _ => $fallback,
        }
    };
}

/// A paper scenario, as written in `config/paper/*.toml`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Short name (`fig2`).
    pub name: String,
    /// One line for people.
    #[serde(default)]
    pub description: String,
    /// Link lengths; their count is the number of joints N (3 to 6).
    pub link_lengths: Vec<f64>,
    /// Start configuration, *absolute* angles in degrees.
    pub start_deg: Vec<f64>,
    /// Number of samples including both end points (≥ 2).
    pub samples: usize,
    /// Step size α (> 0).
    pub alpha: f64,
    /// The end-effector path.
    pub path: PathSpec,
    /// Relative-angle limits, if the scenario has any.
    #[serde(default)]
    pub limits: Option<Limits>,
    /// A disc obstacle, if any.
    #[serde(default)]
    pub obstacle: Option<Disc>,
    /// What RG and PG maximise.
    pub objective: ObjectiveSpec,
    /// Resolver settings.
    #[serde(default)]
    pub resolver: ResolverSpec,
}

/// The end-effector path.
#[derive(Debug, Clone, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum PathSpec {
    /// Straight segment from `f(q^0)` to `to`, uniformly sampled.
    Line {
        /// End point.
        to: [f64; 2],
    },
    /// Keep the end effector at `f(q^0)`: a self-motion.
    Hold,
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

/// The objective to maximise.
#[derive(Debug, Clone, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ObjectiveSpec {
    /// H1, joint-range availability on the relative angles (eq 25); needs `[limits]`.
    JointRange,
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

/// Resolver settings of a scenario.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ResolverSpec {
    /// Correction step for RG and PG (never for PS).
    #[serde(default = "yes")]
    pub correction: bool,
    /// Basis hysteresis factor (≥ 1).
    #[serde(default = "default_hysteresis")]
    pub hysteresis: f64,
    /// RG's first basis, 1-based basic joints; the best one when absent.
    #[serde(default)]
    pub initial_basis: Option<Vec<usize>>,
}

fn yes() -> bool {
    true
}
fn default_hysteresis() -> f64 {
    1.01
}

impl Default for ResolverSpec {
    fn default() -> Self {
        Self { correction: true, hysteresis: default_hysteresis(), initial_basis: None }
    }
}

/// Which resolver to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// Plain pseudo-inverse.
    Ps,
    /// Projected Gradient (eq 6).
    Pg,
    /// Reduced Gradient (eqs 10–15).
    Rg,
}

impl Method {
    /// All three, in the paper's order of presentation.
    pub const ALL: [Method; 3] = [Method::Ps, Method::Pg, Method::Rg];

    /// `ps`, `pg` or `rg`.
    pub fn as_str(self) -> &'static str {
        match self {
            Method::Ps => "ps",
            Method::Pg => "pg",
            Method::Rg => "rg",
        }
    }
}

impl Scenario {
    /// Read and check a scenario file.
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Read { path: path.into(), source })?;
        Self::parse(&text, path)
    }

    /// Parse and check scenario text; `path` is only used in messages.
    pub fn parse(text: &str, path: &Path) -> Result<Self, ConfigError> {
        let sc: Scenario =
            toml::from_str(text).map_err(|e| ConfigError::Parse { path: path.into(), message: e.to_string() })?;
        sc.validate(path)?;
        Ok(sc)
    }

    /// The scenario file for a name (`fig2`) or a path: an existing file is taken as is, otherwise
    /// `<config_dir>/paper/<name>.toml`.
    pub fn locate(name_or_path: &str, config_dir: &Path) -> PathBuf {
        let p = PathBuf::from(name_or_path);
        if p.is_file() {
            p
        } else {
            config_dir.join("paper").join(format!("{name_or_path}.toml"))
        }
    }

    fn validate(&self, path: &Path) -> Result<(), ConfigError> {
        let bad =
            |key: &str, message: String| Err(ConfigError::Invalid { path: path.into(), key: key.into(), message });
        let n = self.link_lengths.len();
        if !(3..=6).contains(&n) {
            return bad("link_lengths", format!("has {n} links; paper scenarios support 3 to 6"));
        }
        if let Some(i) = self.link_lengths.iter().position(|l| !(l.is_finite() && *l > 0.0)) {
            return bad("link_lengths", format!("[{i}] must be a finite length > 0"));
        }
        if self.start_deg.len() != n {
            return bad("start_deg", format!("has {} angles for {n} joints", self.start_deg.len()));
        }
        if self.start_deg.iter().any(|v| !v.is_finite()) {
            return bad("start_deg", "must be finite".into());
        }
        if self.samples < 2 || self.samples > 10_000_000 {
            return bad("samples", format!("is {}; allowed 2 to 10000000", self.samples));
        }
        if !(self.alpha.is_finite() && self.alpha > 0.0) {
            return bad("alpha", format!("is {}; must be finite and > 0", self.alpha));
        }
        if let PathSpec::Line { to } = self.path {
            if to.iter().any(|v| !v.is_finite()) {
                return bad("path.to", "must be finite".into());
            }
        }
        if let Some(l) = &self.limits {
            if l.theta_min_deg.len() != n || l.theta_max_deg.len() != n {
                return bad("limits", format!("needs {n} lower and {n} upper limits"));
            }
            for i in 0..n {
                if l.theta_min_deg[i] >= l.theta_max_deg[i]
                    || l.theta_min_deg[i].is_nan()
                    || l.theta_max_deg[i].is_nan()
                {
                    return bad("limits", format!("joint {}: theta_min_deg must be < theta_max_deg", i + 1));
                }
            }
        }
        if let Some(l) = &self.limits {
            let mut previous = 0.0;
            for (i, q) in self.start_deg.iter().enumerate() {
                let theta = q - previous;
                previous = *q;
                if theta < l.theta_min_deg[i] - 1e-9 || theta > l.theta_max_deg[i] + 1e-9 {
                    return bad(
                        "start_deg",
                        format!(
                            "joint {}: relative angle {theta}° is outside [limits] {}° to {}°",
                            i + 1,
                            l.theta_min_deg[i],
                            l.theta_max_deg[i]
                        ),
                    );
                }
            }
        }
        if let PathSpec::Line { to } = self.path {
            let (r_min, r_max) = rg_core::planar::reach(&self.link_lengths);
            let r = (to[0] * to[0] + to[1] * to[1]).sqrt();
            if r > r_max || r < r_min {
                return bad("path.to", format!("is {r} from the base; the arm reaches {r_min} to {r_max}"));
            }
        }
        if let Some(d) = &self.obstacle {
            if !(d.radius.is_finite() && d.radius > 0.0) || d.centre.iter().any(|v| !v.is_finite()) {
                return bad("obstacle", "needs a finite centre and a radius > 0".into());
            }
        }
        match self.objective {
            ObjectiveSpec::JointRange if self.limits.is_none() => {
                return bad("objective.kind", "`joint_range` needs a [limits] table".into())
            }
            ObjectiveSpec::Obstacle { .. } if self.obstacle.is_none() => {
                return bad("objective.kind", "`obstacle` needs an [obstacle] table".into())
            }
            ObjectiveSpec::Obstacle { link } if !(1..=n).contains(&link) => {
                return bad("objective.link", format!("is {link}; allowed 1 to {n}"))
            }
            _ => {}
        }
        if !(self.resolver.hysteresis.is_finite() && self.resolver.hysteresis >= 1.0) {
            return bad("resolver.hysteresis", format!("is {}; must be ≥ 1", self.resolver.hysteresis));
        }
        if let Some(b) = &self.resolver.initial_basis {
            let mut sorted = b.clone();
            sorted.sort_unstable();
            sorted.dedup();
            if b.len() != 2 || sorted.len() != 2 || b.iter().any(|i| !(1..=n).contains(i)) {
                return bad("resolver.initial_basis", format!("must be 2 distinct joints in 1..={n}"));
            }
        }
        Ok(())
    }
}

impl Scenario {
    /// Number of joints N.
    pub fn joints(&self) -> usize {
        self.link_lengths.len()
    }

    /// The arm (N must equal [`Scenario::joints`]).
    pub fn arm<const N: usize>(&self) -> Planar<N> {
        Planar::new(array(&self.link_lengths, |x| x))
    }

    /// The start posture `q^0`, absolute angles in rad.
    pub fn start<const N: usize>(&self) -> Vector<N> {
        Vector::<N>::from_fn(|i, _| self.start_deg[i].to_radians())
    }

    /// Relative-angle limits in rad (`None` without `[limits]`).
    pub fn limits_rad<const N: usize>(&self) -> Option<([f64; N], [f64; N])> {
        self.limits
            .as_ref()
            .map(|l| (array(&l.theta_min_deg, f64::to_radians), array(&l.theta_max_deg, f64::to_radians)))
    }

    /// Path sample `k` of `samples` (0 ≤ k < samples), starting at `p0 = f(q^0)`.
    ///
    /// The offline runner and the live harness both call this, so their targets are the same
    /// floating-point numbers.
    pub fn target(&self, p0: &Vector<2>, k: usize) -> Vector<2> {
        match self.path {
            PathSpec::Hold => *p0,
            PathSpec::Line { to } => {
                let s = k as f64 / (self.samples - 1) as f64;
                p0 + (Vector::<2>::new(to[0], to[1]) - p0) * s
            }
        }
    }

    /// `f(q^0)` of an `N`-joint scenario.
    pub fn p0<const N: usize>(&self) -> Vector<2> {
        self.arm::<N>().task(&self.start::<N>())
    }

    /// The start posture `q^0` as a slice-friendly `Vec` (absolute angles, rad).
    pub fn start_rad(&self) -> Vec<f64> {
        self.start_deg.iter().map(|d| d.to_radians()).collect()
    }

    /// `H(q)` of the scenario's objective for absolute angles `q` (one per joint; NaN if the
    /// count is wrong).
    pub fn objective_at(&self, q: &[f64]) -> f64 {
        fn eval<const N: usize>(sc: &Scenario, q: &[f64]) -> f64 {
            objective::<N>(sc).value(&Vector::<N>::from_fn(|i, _| q[i]))
        }
        by_joints!(self, q, eval, f64::NAN)
    }

    /// `f(q)`, the end effector of the scenario's arm at absolute angles `q` (the same
    /// `Planar::task` the controller uses; NaN if the count is wrong).
    pub fn task_at(&self, q: &[f64]) -> [f64; 2] {
        fn eval<const N: usize>(sc: &Scenario, q: &[f64]) -> [f64; 2] {
            let p = sc.arm::<N>().task(&Vector::<N>::from_fn(|i, _| q[i]));
            [p[0], p[1]]
        }
        by_joints!(self, q, eval, [f64::NAN; 2])
    }

    /// Relative angles `θ` of absolute angles `q` (`rg_core::planar::to_relative`).
    pub fn relative_at(&self, q: &[f64]) -> Vec<f64> {
        fn eval<const N: usize>(_: &Scenario, q: &[f64]) -> Vec<f64> {
            rg_core::planar::to_relative(&Vector::<N>::from_fn(|i, _| q[i])).iter().copied().collect()
        }
        by_joints!(self, q, eval, vec![f64::NAN; q.len()])
    }

    /// RG's initial basis, if the scenario gives one.
    pub fn initial_basis<const N: usize>(&self) -> Option<Basis<N, 2>> {
        let b = self.resolver.initial_basis.as_ref()?;
        let basic: Vec<usize> = b.iter().map(|i| i - 1).collect();
        Basis::try_from_basic(&basic)
    }
}

/// The scenario's objective for an `N`-joint arm.
#[derive(Debug, Clone, Copy)]
pub enum ScenarioObjective<const N: usize> {
    /// H1 (eq 25).
    Range(JointRange<N>),
    /// H2 (eq 26).
    Line(PlanarLinkLineDistance<N>),
    /// H3 (eq 27).
    Manip(PlanarManipulability),
}

impl<const N: usize> Objective<N> for ScenarioObjective<N> {
    fn value(&self, q: &Vector<N>) -> f64 {
        match self {
            Self::Range(h) => h.value(q),
            Self::Line(h) => h.value(q),
            Self::Manip(h) => Objective::<N>::value(h, q),
        }
    }
    fn gradient(&self, q: &Vector<N>) -> Vector<N> {
        match self {
            Self::Range(h) => h.gradient(q),
            Self::Line(h) => h.gradient(q),
            Self::Manip(h) => Objective::<N>::gradient(h, q),
        }
    }
}

/// The first `N` entries of `v`, mapped by `f`.
pub fn array<const N: usize>(v: &[f64], f: impl Fn(f64) -> f64) -> [f64; N] {
    core::array::from_fn(|i| f(v[i]))
}

/// Build the objective of a validated scenario.
pub fn objective<const N: usize>(sc: &Scenario) -> ScenarioObjective<N> {
    let lengths: [f64; N] = array(&sc.link_lengths, |x| x);
    match (&sc.objective, &sc.limits, &sc.obstacle) {
        (ObjectiveSpec::JointRange, Some(l), _) => ScenarioObjective::Range(JointRange {
            lower: array(&l.theta_min_deg, f64::to_radians),
            upper: array(&l.theta_max_deg, f64::to_radians),
            coordinates: JointCoordinates::PlanarRelative,
        }),
        (ObjectiveSpec::Obstacle { link }, _, Some(d)) => {
            ScenarioObjective::Line(PlanarLinkLineDistance { lengths, link: link - 1, centre: d.centre })
        }
        _ => ScenarioObjective::Manip(PlanarManipulability),
    }
}

/// The resolver settings of a scenario for `method`.
pub fn resolver_config(sc: &Scenario, method: Method) -> ResolverConfig {
    ResolverConfig {
        correction: sc.resolver.correction && method != Method::Ps,
        basis: BasisPolicy::Exhaustive { hysteresis: sc.resolver.hysteresis },
        ..ResolverConfig::default()
    }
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

    #[test]
    fn bad_scenarios_name_the_key() {
        let cases = [
            ("theta_max_deg = [90.0, 90.0, 90.0, 90.0]", "theta_max_deg = [90.0, -95.0, 90.0, 90.0]", "limits"),
            ("start_deg = [15.0, -15.0, 0.0, 90.0]", "start_deg = [15.0, -15.0, 0.0, 100.0]", "start_deg"),
            ("to = [2.5, 0.7]", "to = [4.5, 0.7]", "path.to"),
            (
                "link_lengths = [1.0, 1.0, 1.0, 1.0]",
                "link_lengths = [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]",
                "link_lengths",
            ),
            ("link_lengths = [1.0, 1.0, 1.0, 1.0]", "link_lengths = [1.0, 1.0, 0.0, 1.0]", "link_lengths"),
            ("alpha = 0.1", "alpha = 0.0", "alpha"),
            ("hysteresis = 1.01", "hysteresis = 0.5", "resolver.hysteresis"),
        ];
        for (from, to, key) in cases {
            assert!(FIG2.contains(from), "{from}");
            assert_eq!(key_of(&FIG2.replacen(from, to, 1)), key, "{to}");
        }
    }
}
