//! The paper's numerical examples (section 5), run offline with any of the three resolvers.
//!
//! A scenario is a TOML file under `config/paper/` ([`Scenario`]); [`run`] integrates
//! `q^{k+1} = q^k + dq^k` (eq 4) along the sampled path and returns every sample and a
//! [`Summary`]. Samples are `k = 0 … samples−1`, both path end points included; the path starts
//! at `f(q^0)` (the paper's points are rounded).
use rg_core::kinematics::Kinematics;
use rg_core::objective::Objective;
use rg_core::planar::{to_relative, Planar};
use rg_core::resolver::{ProjectedGradient, PseudoInverse, ReducedGradient, Resolver, StepInput};
use rg_core::Vector;
use serde::Serialize;

pub use rg_controller::scenario::{
    objective, resolver_config, Disc, Limits, Method, ObjectiveSpec, PathSpec, ResolverSpec, Scenario,
    ScenarioObjective,
};

mod output;
pub use output::{csv_header, write_csv, write_run, CSV_COLUMNS};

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

/// Distance from point `c` to the segment `a`–`b`.
pub fn segment_distance(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len2 = dx * dx + dy * dy;
    let t = if len2 > 0.0 { (((c[0] - a[0]) * dx + (c[1] - a[1]) * dy) / len2).clamp(0.0, 1.0) } else { 0.0 };
    let (px, py) = (a[0] + t * dx - c[0], a[1] + t * dy - c[1]);
    (px * px + py * py).sqrt()
}

fn run_n<const N: usize, const R: usize>(sc: &Scenario, method: Method) -> Run {
    let arm = sc.arm::<N>();
    let h = objective::<N>(sc);
    let config = resolver_config(sc, method);
    let q0 = sc.start::<N>();
    let p0 = arm.task(&q0);
    let target = |k: usize| sc.target(&p0, k);
    let mut rg = ReducedGradient::<N, 2, R>::new(config);
    if let Some(basis) = sc.initial_basis::<N>() {
        rg = rg.with_initial_basis(basis);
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
