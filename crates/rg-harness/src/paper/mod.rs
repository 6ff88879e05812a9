//! Scenarios run offline (no IPC) with any of the three resolvers: the paper's section-5
//! examples on the planar arm, and the spatial scenarios of the Panda, the iiwa 14 and URDF
//! robots.
//!
//! A scenario ([`Scenario`]) is a TOML file under `config/paper/` or `config/robots/`; [`run`]
//! integrates `q^{k+1} = q^k + dq^k` (eq 4) along the sampled path with the bare resolver (the
//! scheme as printed: no joint limiter, no speed limit) and returns every sample and a
//! [`Summary`]. Samples are `k = 0 … samples−1`, both path end points included; the path starts
//! at `f(q^0)` (the paper's points are rounded).
use rg_config::model::ModelVisitor;
use rg_core::kinematics::Kinematics;
use rg_core::objective::Objective;
use rg_core::planar::Planar;
use rg_core::resolver::{Resolver, StepInput, StepStatus};
use rg_core::Vector;
use rg_model::Model;
use serde::Serialize;

pub use rg_config::scenario::{Arm, Disc, Limits, ObjectiveSpec, PathSpec, ResolverSpec};
pub use rg_config::{Method, Scenario};

mod output;
pub use output::{csv_header, csv_row, write_csv, write_run};

/// One row of a run: sample `k`.
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    /// Sample index.
    pub k: usize,
    /// Joint coordinates, rad (the planar arm: absolute angles).
    pub q: Vec<f64>,
    /// The coordinates the joint limits bound, rad: the planar arm's relative angles, a chain's
    /// `q` itself.
    pub theta: Vec<f64>,
    /// Task coordinates `f(q_k)` (M entries).
    pub p: Vec<f64>,
    /// The scenario's objective at `q_k` (evaluated for PS too).
    pub h: f64,
    /// Basic joints of the step leaving sample `k` (RG); the last sample, which takes no step,
    /// repeats the last basis used. Empty for PG and PS.
    pub basis: String,
    /// Position error `|f(q_k) − p_k|` (the position rows).
    pub task_error: f64,
    /// Orientation error, rad (0 without orientation).
    pub orientation_error: f64,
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
    /// Largest position error.
    pub max_task_error: f64,
    /// Position error at the last sample.
    pub final_task_error: f64,
    /// Largest orientation error, rad (0 without orientation).
    pub max_orientation_error: f64,
    /// Whether any joint left its limits (false without limits).
    pub joint_limit_violated: bool,
    /// Smallest distance of any joint to its limits over the run, in that joint's unit (rad or
    /// m; negative: outside).
    pub min_limit_margin: f64,
    /// Largest `|θ_i|` per joint, degrees (m for a prismatic joint; the limited coordinates,
    /// see [`Sample::theta`]).
    pub max_abs_theta_deg: Vec<f64>,
    /// Per joint that starts within 1° of a limit: the first sample at which it is more than 1°
    /// inside its range; `null` for the others (and for one that never leaves).
    pub first_sample_off_limit: Vec<Option<usize>>,
    /// Planar: per link, the smallest distance from the link segment to the disc's edge
    /// (negative: inside the disc). `null` without an obstacle.
    pub min_link_obstacle_distance: Option<Vec<f64>>,
    /// First iteration at which `H − H_0 ≥ 0.99 (H_max − H_0)`, when the scenario gives `H_max`.
    pub iterations_to_99pct: Option<usize>,
    /// First iteration with `H_max − H ≤ 1e-6`, when the scenario gives `H_max`.
    pub iterations_to_converge: Option<usize>,
    /// Number of basis changes (RG).
    pub basis_changes: usize,
    /// `H` at the first sample.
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
pub fn run(scenario: &Scenario, method: Method) -> anyhow::Result<Run> {
    Ok(scenario.visit(Offline { sc: scenario, method })?)
}

struct Offline<'a> {
    sc: &'a Scenario,
    method: Method,
}

impl ModelVisitor for Offline<'_> {
    type Output = Run;
    fn visit<K, O, const N: usize, const M: usize, const R: usize>(self, model: Model<K, O, N, M>) -> Run
    where
        K: Kinematics<N, M> + Copy + core::fmt::Debug + Send + 'static,
        O: Objective<N, K::Data> + Copy + core::fmt::Debug + Send + 'static,
    {
        run_model::<K, O, N, M, R>(self.sc, self.method, &model)
    }
}

fn run_model<K, O, const N: usize, const M: usize, const R: usize>(
    sc: &Scenario,
    method: Method,
    model: &Model<K, O, N, M>,
) -> Run
where
    K: Kinematics<N, M>,
    O: Objective<N, K::Data>,
{
    let (kin, h) = (&model.kinematics, &model.objective);
    let mut resolver = model.resolver::<R>(method);
    let p0 = model.p0();
    let target = |k: usize| model.target(&p0, k);
    let mut q = model.start;
    let mut samples = Vec::with_capacity(sc.samples);
    let mut basis_changes = 0;
    let mut degenerate_steps = 0;
    let mut last_basis = String::new();
    let mut data = K::Data::default();
    for k in 0..sc.samples {
        let p_k = target(k);
        let (task_error, orientation_error) = model.split_error(&kin.error(&q, &kin.target(&p_k)));
        let mut row = Sample {
            k,
            q: q.as_slice().to_vec(),
            theta: model.bounds.coordinates.limited(&q).as_slice().to_vec(),
            p: kin.task(&q).as_slice().to_vec(),
            h: h.value(&q, &kin.data_at(&q)),
            basis: String::new(),
            task_error,
            orientation_error,
        };
        if k + 1 < sc.samples {
            let input = StepInput { q, p_current: p_k, p_next: target(k + 1), alpha: sc.alpha, bounds: None };
            let out = resolver.step(kin, &mut data, h, &input);
            if let Some(b) = out.basis {
                last_basis = b.to_string();
            }
            basis_changes += usize::from(out.basis_changed);
            degenerate_steps += usize::from(out.status != StepStatus::Ok);
            q = out.q_next;
        }
        row.basis.clone_from(&last_basis);
        samples.push(row);
    }
    let (lower, upper) = (model.bounds.lower, model.bounds.upper);
    let mut summary = summarise(sc, method, &lower, &upper, &samples);
    summary.basis_changes = basis_changes;
    summary.degenerate_steps = degenerate_steps;
    Run { samples, summary }
}

/// Distance from point `c` to the segment `a`–`b`.
pub fn segment_distance(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len2 = dx * dx + dy * dy;
    let t = if len2 > 0.0 { (((c[0] - a[0]) * dx + (c[1] - a[1]) * dy) / len2).clamp(0.0, 1.0) } else { 0.0 };
    let (px, py) = (a[0] + t * dx - c[0], a[1] + t * dy - c[1]);
    (px * px + py * py).sqrt()
}

/// Planar: per link, the smallest distance of the link segment to the disc's edge over `samples`.
fn obstacle_distances(lengths: &[f64], d: &Disc, samples: &[Sample]) -> Vec<f64> {
    let n = lengths.len();
    let arm = Planar::<8>::new(core::array::from_fn(|i| lengths.get(i).copied().unwrap_or(0.0)));
    let mut best = vec![f64::INFINITY; n];
    let mut pts = vec![[0.0; 2]; 9];
    for s in samples {
        arm.points(&Vector::<8>::from_fn(|i, _| s.q.get(i).copied().unwrap_or(0.0)), &mut pts);
        for (i, b) in best.iter_mut().enumerate() {
            *b = b.min(segment_distance(pts[i], pts[i + 1], d.centre) - d.radius);
        }
    }
    best
}

/// The [`Summary`] of `samples` (a non-empty run of `sc` with `method`) against the joint limits
/// `lo`, `hi` (in the limited coordinates); `basis_changes` counts changes of the `basis` column
/// and `degenerate_steps` is 0 (callers that know better overwrite both).
pub fn summarise(sc: &Scenario, method: Method, lo: &[f64], hi: &[f64], samples: &[Sample]) -> Summary {
    let basis_changes = samples.windows(2).filter(|w| w[0].basis != w[1].basis && !w[0].basis.is_empty()).count();
    let degenerate_steps = 0;
    let n = lo.len();
    let kinds = sc.joint_kinds();
    let prismatic = |i: usize| kinds.get(i) == Some(&rg_core::chain::JointKind::Prismatic);
    let in_unit = |i: usize, v: f64| if prismatic(i) { v } else { v.to_degrees() };
    let max_abs_theta_deg: Vec<f64> =
        (0..n).map(|i| samples.iter().map(|s| in_unit(i, s.theta[i].abs())).fold(0.0, f64::max)).collect();
    let margin_of =
        |s: &Sample| (0..n).map(|i| (s.theta[i] - lo[i]).min(hi[i] - s.theta[i])).fold(f64::INFINITY, f64::min);
    let min_limit_margin = samples.iter().map(margin_of).fold(f64::INFINITY, f64::min);
    let joint_limit_violated = min_limit_margin < -1e-9;
    let near_margin = 1f64.to_radians();
    let first_sample_off_limit = (0..n)
        .map(|i| {
            let t0 = samples[0].theta[i];
            let near = t0 > hi[i] - near_margin || t0 < lo[i] + near_margin;
            if !near {
                return None;
            }
            samples.iter().find(|s| s.theta[i] < hi[i] - near_margin && s.theta[i] > lo[i] + near_margin).map(|s| s.k)
        })
        .collect();
    let planar = sc.planar();
    let min_link_obstacle_distance =
        planar.and_then(|p| p.obstacle.as_ref().map(|d| obstacle_distances(&p.link_lengths, d, samples)));
    let h_initial = samples[0].h;
    let maximum = match planar.map(|p| &p.objective) {
        Some(ObjectiveSpec::Manipulability { maximum: Some(hmax) }) => Some(*hmax),
        _ => None,
    };
    let iterations_to_99pct =
        maximum.and_then(|hmax| samples.iter().find(|s| s.h - h_initial >= 0.99 * (hmax - h_initial)).map(|s| s.k));
    let iterations_to_converge = maximum.and_then(|hmax| samples.iter().find(|s| hmax - s.h <= 1e-6).map(|s| s.k));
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
        max_orientation_error: samples.iter().map(|s| s.orientation_error).fold(0.0, f64::max),
        joint_limit_violated,
        min_limit_margin,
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
