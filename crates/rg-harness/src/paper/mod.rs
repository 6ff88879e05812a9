//! The paper's numerical examples (section 5), run offline with any of the three resolvers.
//!
//! A scenario is a TOML file under `config/paper/` ([`Scenario`]); [`run`] integrates
//! `q^{k+1} = q^k + dq^k` (eq 4) along the sampled path and returns every sample and a
//! [`Summary`]. Samples are `k = 0 … samples−1`, both path end points included; the path starts
//! at `f(q^0)` (the paper's points are rounded).
use std::path::{Path, PathBuf};

use rg_core::basis::{Basis, BasisPolicy};
use rg_core::kinematics::Kinematics;
use rg_core::objective::{JointCoordinates, JointRange, Objective, PlanarLinkLineDistance, PlanarManipulability};
use rg_core::planar::{to_relative, Planar};
use rg_core::resolver::{ProjectedGradient, PseudoInverse, ReducedGradient, Resolver, ResolverConfig, StepInput};
use rg_core::Vector;
use serde::{Deserialize, Serialize};

use crate::ConfigError;

mod output;
pub use output::{write_csv, write_run, CSV_COLUMNS};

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

/// One row of a run: sample `k`.
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    /// Sample index.
    pub k: usize,
    /// Absolute angles, rad.
    pub q: Vec<f64>,
    /// Relative angles, rad.
    pub theta: Vec<f64>,
    /// End-effector position `f(q_k)`.
    pub p: [f64; 2],
    /// The scenario's objective at `q_k` (evaluated for PS too).
    pub h: f64,
    /// Basic joints of the step leaving sample `k` (RG); the last sample, which takes no step,
    /// repeats the last basis used. Empty for PG and PS.
    pub basis: String,
    /// `|f(q_k) − p_k|`.
    pub task_error: f64,
}

/// What a run found, as written to `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// Scenario name.
    pub scenario: String,
    /// Resolver.
    pub method: Method,
    /// Step size.
    pub alpha: f64,
    /// Number of samples.
    pub samples: usize,
    /// Whether the correction step was on.
    pub correction: bool,
    /// Largest `|f(q_k) − p_k|`.
    pub max_task_error: f64,
    /// `|f(q_k) − p_k|` at the last sample.
    pub final_task_error: f64,
    /// Whether any relative angle left its limits (false without limits).
    pub joint_limit_violated: bool,
    /// Largest `|θ_i|` per joint, degrees.
    pub max_abs_theta_deg: Vec<f64>,
    /// Per joint that starts within 1° of a limit: the first sample at which it is more than 1°
    /// inside its range; `null` for the others (and for one that never leaves).
    pub first_sample_off_limit: Vec<Option<usize>>,
    /// Per link: smallest distance from the link segment to the disc's edge (negative: inside
    /// the disc). `null` without an obstacle.
    pub min_link_obstacle_distance: Option<Vec<f64>>,
    /// First iteration at which `H − H_0 ≥ 0.99 (H_max − H_0)`, when the scenario gives `H_max`.
    pub iterations_to_99pct: Option<usize>,
    /// First iteration with `H_max − H ≤ 1e-6`, when the scenario gives `H_max`.
    pub iterations_to_converge: Option<usize>,
    /// Number of basis changes (RG).
    pub basis_changes: usize,
    /// `H` at the first and last sample.
    pub h_initial: f64,
    /// `H` at the last sample.
    pub h_final: f64,
    /// Steps that were degenerate (no well-conditioned basis) or had invalid input.
    pub degenerate_steps: usize,
}

/// A finished run.
#[derive(Debug, Clone)]
pub struct Run {
    /// Every sample.
    pub samples: Vec<Sample>,
    /// The summary.
    pub summary: Summary,
}

/// Run `scenario` with `method`.
pub fn run(scenario: &Scenario, method: Method) -> Run {
    match scenario.link_lengths.len() {
        3 => run_n::<3, 1>(scenario, method),
        4 => run_n::<4, 2>(scenario, method),
        5 => run_n::<5, 3>(scenario, method),
        _ => run_n::<6, 4>(scenario, method),
    }
}

/// The scenario's objective for an `N`-joint arm.
enum PaperObjective<const N: usize> {
    Range(JointRange<N>),
    Line(PlanarLinkLineDistance<N>),
    Manip(PlanarManipulability),
}

impl<const N: usize> Objective<N> for PaperObjective<N> {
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

fn array<const N: usize>(v: &[f64], f: impl Fn(f64) -> f64) -> [f64; N] {
    core::array::from_fn(|i| f(v[i]))
}

/// Build the objective of a validated scenario.
fn objective<const N: usize>(sc: &Scenario) -> PaperObjective<N> {
    let lengths: [f64; N] = array(&sc.link_lengths, |x| x);
    match (&sc.objective, &sc.limits, &sc.obstacle) {
        (ObjectiveSpec::JointRange, Some(l), _) => PaperObjective::Range(JointRange {
            lower: array(&l.theta_min_deg, f64::to_radians),
            upper: array(&l.theta_max_deg, f64::to_radians),
            coordinates: JointCoordinates::PlanarRelative,
        }),
        (ObjectiveSpec::Obstacle { link }, _, Some(d)) => {
            PaperObjective::Line(PlanarLinkLineDistance { lengths, link: link - 1, centre: d.centre })
        }
        _ => PaperObjective::Manip(PlanarManipulability),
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

/// Distance from point `c` to the segment `a`–`b`.
pub fn segment_distance(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len2 = dx * dx + dy * dy;
    let t = if len2 > 0.0 { (((c[0] - a[0]) * dx + (c[1] - a[1]) * dy) / len2).clamp(0.0, 1.0) } else { 0.0 };
    let (px, py) = (a[0] + t * dx - c[0], a[1] + t * dy - c[1]);
    (px * px + py * py).sqrt()
}

fn run_n<const N: usize, const R: usize>(sc: &Scenario, method: Method) -> Run {
    let arm = Planar::<N>::new(array(&sc.link_lengths, |x| x));
    let h = objective::<N>(sc);
    let config = resolver_config(sc, method);
    let q0 = Vector::<N>::from_fn(|i, _| sc.start_deg[i].to_radians());
    let p0 = arm.task(&q0);
    let target = |k: usize| -> Vector<2> {
        match sc.path {
            PathSpec::Hold => p0,
            PathSpec::Line { to } => {
                let s = k as f64 / (sc.samples - 1) as f64;
                p0 + (Vector::<2>::new(to[0], to[1]) - p0) * s
            }
        }
    };
    let mut rg = ReducedGradient::<N, 2, R>::new(config);
    if let Some(b) = &sc.resolver.initial_basis {
        let basic: Vec<usize> = b.iter().map(|i| i - 1).collect();
        if let Some(basis) = Basis::try_from_basic(&basic) {
            rg = rg.with_initial_basis(basis);
        }
    }
    let mut pg = ProjectedGradient::<N, 2>::new(config);
    let mut ps = PseudoInverse::<N, 2>::new(config);

    let mut q = q0;
    let mut samples = Vec::with_capacity(sc.samples);
    let mut basis_changes = 0;
    let mut degenerate_steps = 0;
    let mut last_basis = String::new();
    for k in 0..sc.samples {
        let p_k = target(k);
        let p = arm.task(&q);
        let mut row = Sample {
            k,
            q: q.iter().copied().collect(),
            theta: to_relative(&q).iter().copied().collect(),
            p: [p[0], p[1]],
            h: h.value(&q),
            basis: String::new(),
            task_error: (p - p_k).norm(),
        };
        if k + 1 < sc.samples {
            let input = StepInput { q, p_current: p_k, p_next: target(k + 1), alpha: sc.alpha };
            let out = match method {
                Method::Rg => rg.step(&arm, &h, &input),
                Method::Pg => pg.step(&arm, &h, &input),
                Method::Ps => ps.step(&arm, &h, &input),
            };
            if let Some(b) = out.basis {
                last_basis = b.to_string();
            }
            basis_changes += usize::from(out.basis_changed);
            degenerate_steps += usize::from(out.status != rg_core::resolver::StepStatus::Ok);
            q = out.q_next;
        }
        row.basis.clone_from(&last_basis);
        samples.push(row);
    }
    let summary = summarise(sc, method, &arm, &samples, basis_changes, degenerate_steps);
    Run { samples, summary }
}

fn summarise<const N: usize>(
    sc: &Scenario,
    method: Method,
    arm: &Planar<N>,
    samples: &[Sample],
    basis_changes: usize,
    degenerate_steps: usize,
) -> Summary {
    let max_abs_theta_deg: Vec<f64> =
        (0..N).map(|i| samples.iter().map(|s| s.theta[i].abs().to_degrees()).fold(0.0, f64::max)).collect();
    let (joint_limit_violated, first_sample_off_limit) = match &sc.limits {
        None => (false, vec![None; N]),
        Some(l) => {
            let lo: Vec<f64> = l.theta_min_deg.iter().map(|d| d.to_radians()).collect();
            let hi: Vec<f64> = l.theta_max_deg.iter().map(|d| d.to_radians()).collect();
            let margin = 1f64.to_radians();
            let violated =
                samples.iter().any(|s| (0..N).any(|i| s.theta[i] < lo[i] - 1e-9 || s.theta[i] > hi[i] + 1e-9));
            let off = (0..N)
                .map(|i| {
                    let t0 = samples[0].theta[i];
                    let near = t0 > hi[i] - margin || t0 < lo[i] + margin;
                    if !near {
                        return None;
                    }
                    samples.iter().find(|s| s.theta[i] < hi[i] - margin && s.theta[i] > lo[i] + margin).map(|s| s.k)
                })
                .collect();
            (violated, off)
        }
    };
    let min_link_obstacle_distance = sc.obstacle.map(|d| {
        let mut best = vec![f64::INFINITY; N];
        let mut pts = vec![[0.0; 2]; N + 1];
        for s in samples {
            arm.points(&Vector::<N>::from_fn(|i, _| s.q[i]), &mut pts);
            for (i, b) in best.iter_mut().enumerate() {
                *b = b.min(segment_distance(pts[i], pts[i + 1], d.centre) - d.radius);
            }
        }
        best
    });
    let h_initial = samples[0].h;
    let iterations_to_99pct = match sc.objective {
        ObjectiveSpec::Manipulability { maximum: Some(hmax) } => {
            samples.iter().find(|s| s.h - h_initial >= 0.99 * (hmax - h_initial)).map(|s| s.k)
        }
        _ => None,
    };
    let iterations_to_converge = match sc.objective {
        ObjectiveSpec::Manipulability { maximum: Some(hmax) } => {
            samples.iter().find(|s| hmax - s.h <= 1e-6).map(|s| s.k)
        }
        _ => None,
    };
    let last = &samples[samples.len() - 1];
    Summary {
        iterations_to_converge,
        scenario: sc.name.clone(),
        method,
        alpha: sc.alpha,
        samples: samples.len(),
        correction: sc.resolver.correction && method != Method::Ps,
        max_task_error: samples.iter().map(|s| s.task_error).fold(0.0, f64::max),
        final_task_error: last.task_error,
        joint_limit_violated,
        max_abs_theta_deg,
        first_sample_off_limit,
        min_link_obstacle_distance,
        iterations_to_99pct,
        basis_changes,
        h_initial,
        h_final: last.h,
        degenerate_steps,
    }
}
