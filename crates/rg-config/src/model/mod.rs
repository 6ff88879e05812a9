//! The rg-core models a scenario describes, and the one place that turns a joint count and a
//! task size known at run time into the compile-time `N`, `M`, `R = N − M` the cycle needs.
//!
//! [`Scenario::visit`](crate::Scenario::visit) builds a [`Model`] (kinematics, objective, start, joint bounds, reach,
//! path) and hands it to a [`ModelVisitor`], monomorphised for each supported shape:
//!
//! | arm | N | task | M | R |
//! |---|---|---|---|---|
//! | planar (paper) | 3–6 | position in the plane | 2 | N − 2 |
//! | chain (Panda, iiwa 14, URDF) | 7 | pose | 6 | 1 |
//! | chain | 7 | position | 3 | 4 |
//!
//! Code off the hot path (reports, the plant, the harness's streams) uses the same models through
//! [`Scenario::evaluator`](crate::Scenario::evaluator), a `dyn` view with slices in and out.
//!
//! One idea per module: here the [`Model`] and its joint bounds; the scenarios' objectives
//! (`objectives`), the one resolver dispatch (`resolver`), the models built from a scenario and
//! the shape dispatch (`build`), the slice view (`evaluate`).
use core::fmt::Debug;

use rg_core::basis::Basis;
use rg_core::kinematics::{Kinematics, Reach};
use rg_core::limits::{JointCoordinates, JointLimiter};
use rg_core::resolver::ResolverConfig;
use rg_core::Vector;

use crate::scenario::{Method, PathSpec};

mod build;
mod evaluate;
mod objectives;
mod resolver;

pub use build::{ModelVisitor, Unsupported};
pub use evaluate::Evaluate;
pub use objectives::{ChainObjective, ScenarioObjective};
pub use resolver::AnyResolver;

/// Per-joint position and velocity bounds of a model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointBounds<const N: usize> {
    /// Lower position limits (in `coordinates`; `−∞`: none).
    pub lower: [f64; N],
    /// Upper position limits (`+∞`: none).
    pub upper: [f64; N],
    /// Velocity limits, rad/s (`+∞`: only the controller's cap applies).
    pub velocity: [f64; N],
    /// Acceleration limits, rad/s² (`+∞`: only the controller's cap applies).
    pub acceleration: [f64; N],
    /// Jerk limits, rad/s³ (`+∞`: only the controller's cap applies).
    pub jerk: [f64; N],
    /// What the position limits bound.
    pub coordinates: JointCoordinates,
}

impl<const N: usize> JointBounds<N> {
    /// The limiter for one period of `period_s`, each joint's velocity, acceleration and jerk
    /// capped at `caps`.
    pub fn limiter(&self, period_s: f64, caps: &Caps) -> JointLimiter<N> {
        JointLimiter {
            lower: self.lower,
            upper: self.upper,
            max_step: core::array::from_fn(|i| self.velocity[i].min(caps.velocity) * period_s),
            max_step_change: self.accelerations(caps.acceleration).map(|a| a * period_s * period_s),
            max_step_jerk: self.jerks(caps.jerk).map(|j| j * period_s * period_s * period_s),
            coordinates: self.coordinates,
        }
    }

    /// Each joint's acceleration bound under `acceleration_cap`, rad/s².
    pub fn accelerations(&self, acceleration_cap: f64) -> [f64; N] {
        core::array::from_fn(|i| self.acceleration[i].min(acceleration_cap))
    }

    /// Each joint's jerk bound under `jerk_cap`, rad/s³.
    pub fn jerks(&self, jerk_cap: f64) -> [f64; N] {
        core::array::from_fn(|i| self.jerk[i].min(jerk_cap))
    }
}

/// The controller's caps on every joint's bounds (`[controller] max_joint_velocity`,
/// `max_joint_acceleration`, `max_joint_jerk`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Caps {
    /// rad/s.
    pub velocity: f64,
    /// rad/s².
    pub acceleration: f64,
    /// rad/s³.
    pub jerk: f64,
}

impl Caps {
    /// No caps.
    pub const NONE: Caps = Caps { velocity: f64::INFINITY, acceleration: f64::INFINITY, jerk: f64::INFINITY };
}

/// Everything the cycle and the offline runner build from a scenario, const-sized.
#[derive(Debug, Clone)]
pub struct Model<K, O, const N: usize, const M: usize> {
    /// `p = f(q)` and `J(q)`.
    pub kinematics: K,
    /// `H(q)`.
    pub objective: O,
    /// `q^0`.
    pub start: Vector<N>,
    /// Joint bounds.
    pub bounds: JointBounds<N>,
    /// Where targets may lie.
    pub reach: Reach,
    /// The last `rotation_rows` task rows are an orientation (rad): 3 for a pose task, else 0.
    pub rotation_rows: usize,
    /// RG's first basis, if the scenario gives one.
    pub initial_basis: Option<Basis<N, M>>,
    /// The scenario's resolver settings, per [`Method`] in `Method::ALL` order.
    resolver_configs: [ResolverConfig; 3],
    path: PathSpec,
    samples: usize,
}

impl<K: Kinematics<N, M>, O, const N: usize, const M: usize> Model<K, O, N, M> {
    /// `f(q^0)`, where the path starts.
    pub fn p0(&self) -> Vector<M> {
        self.kinematics.task(&self.start)
    }

    /// Path sample `k` of the scenario's `samples` (0 ≤ k < samples), from `p0 = f(q^0)`.
    ///
    /// The offline runner and the live harness both call this, so their targets are the same
    /// floating-point numbers.
    pub fn target(&self, p0: &Vector<M>, k: usize) -> Vector<M> {
        // Sample 0 is `p0` itself, bit for bit (a pose's `task_step` by zero rounds).
        if k == 0 {
            return *p0;
        }
        self.path_point(p0, k as f64 / (self.samples - 1) as f64)
    }

    /// The path at `s ∈ [0, 1]` (sample `k` is `s = k / (samples − 1)`), from `p0`.
    pub fn path_point(&self, p0: &Vector<M>, s: f64) -> Vector<M> {
        match &self.path {
            PathSpec::Hold => *p0,
            PathSpec::Line { to } => {
                let to = Vector::<M>::from_fn(|i, _| to.get(i).copied().unwrap_or(f64::NAN));
                self.kinematics.task_step(p0, &(self.kinematics.task_delta(p0, &to) * s))
            }
            PathSpec::Circle { radius, normal } => {
                let (u, v) = if M == 2 { ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0]) } else { plane_axes(normal) };
                let a = 2.0 * core::f64::consts::PI * s;
                let (c, sn) = ((a.cos() - 1.0) * radius, a.sin() * radius);
                let d =
                    Vector::<M>::from_fn(
                        |i, _| if i < 3 && i < M - self.rotation_rows { c * u[i] + sn * v[i] } else { 0.0 },
                    );
                self.kinematics.task_step(p0, &d)
            }
        }
    }

    /// The scenario's resolver settings for `method` (PS never corrects).
    pub fn resolver_config(&self, method: Method) -> ResolverConfig {
        let i = Method::ALL.iter().position(|m| *m == method).unwrap_or(0);
        self.resolver_configs[i]
    }

    /// The scenario's resolver for `method`, RG starting from [`Model::initial_basis`].
    pub fn resolver<const R: usize>(&self, method: Method) -> AnyResolver<N, M, R> {
        AnyResolver::new(method, self.resolver_config(method), self.initial_basis)
    }

    /// The position and orientation parts of a task error: `(|e_position|, |e_rotation|)`
    /// (orientation 0 without rotation rows).
    pub fn split_error(&self, e: &Vector<M>) -> (f64, f64) {
        split(e, self.rotation_rows)
    }
}

/// `(|e[..M−rot]|, |e[M−rot..]|)`.
pub fn split<const M: usize>(e: &Vector<M>, rotation_rows: usize) -> (f64, f64) {
    let cut = M - rotation_rows.min(M);
    let norm = |r: core::ops::Range<usize>| e.as_slice()[r].iter().map(|v| v * v).sum::<f64>().sqrt();
    (norm(0..cut), norm(cut..M))
}

/// Two orthonormal axes `u`, `v` spanning the plane normal to `n`, with `u × v = n/|n|`: `u` is
/// the base axis least aligned with `n`, made orthogonal to it (for `n = x`: `u = y`, `v = z`).
fn plane_axes(n: &[f64; 3]) -> ([f64; 3], [f64; 3]) {
    let n = Vector::<3>::new(n[0], n[1], n[2]).normalize();
    let mut k = 0;
    for i in 1..3 {
        if n[i].abs() < n[k].abs() {
            k = i;
        }
    }
    let e = Vector::<3>::from_fn(|i, _| if i == k { 1.0 } else { 0.0 });
    let u = (e - n * n.dot(&e)).normalize();
    let v = n.cross(&u);
    ([u[0], u[1], u[2]], [v[0], v[1], v[2]])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plane_axes_are_orthonormal_and_right_handed() {
        for n in [[1.0, 0.0, 0.0], [0.0, 0.0, 2.0], [0.3, -0.4, 0.5]] {
            let (u, v) = plane_axes(&n);
            let (u, v) = (Vector::<3>::from(u), Vector::<3>::from(v));
            let n = Vector::<3>::from(n).normalize();
            assert!(u.dot(&n).abs() < 1e-15 && v.dot(&n).abs() < 1e-15 && u.dot(&v).abs() < 1e-15);
            assert!((u.cross(&v) - n).norm() < 1e-15);
        }
        assert_eq!(plane_axes(&[1.0, 0.0, 0.0]), ([0.0, 1.0, 0.0], [0.0, 0.0, 1.0]));
    }

    #[test]
    fn errors_split_into_position_and_orientation() {
        let e = Vector::<6>::new(3.0, 0.0, 4.0, 0.0, 0.0, 0.5);
        assert_eq!(split(&e, 3), (5.0, 0.5));
        assert_eq!(split(&Vector::<2>::new(3.0, 4.0), 0), (5.0, 0.0));
    }
}
