//! A scenario's [`Model`]: everything the cycle and the offline runner build from it,
//! const-sized, with its joint bounds ([`JointBounds`]) and the controller's caps on them
//! ([`Caps`]). rg-config builds it from a scenario (`Scenario::visit`, the one dispatch from
//! run-time shapes to the compile-time `N`, `M`, `R`).
use rg_core::basis::Basis;
use rg_core::chain::JointKind;
use rg_core::kinematics::{Kinematics, Reach};
use rg_core::limits::{JointCoordinates, JointLimiter};
use rg_core::resolver::ResolverConfig;
use rg_core::Vector;

use crate::path::PathSpec;
use crate::resolver::AnyResolver;
use crate::settings::Method;

/// Per-joint position and rate bounds of a model, each joint in its own unit (rad for a
/// revolute joint, m for a prismatic one: `kinds`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointBounds<const N: usize> {
    /// Lower position limits (in `coordinates`; `−∞`: none).
    pub lower: [f64; N],
    /// Upper position limits (`+∞`: none).
    pub upper: [f64; N],
    /// Velocity limits, rad/s or m/s (`+∞`: only the controller's cap applies).
    pub velocity: [f64; N],
    /// Acceleration limits, rad/s² or m/s² (`+∞`: only the controller's cap applies).
    pub acceleration: [f64; N],
    /// Jerk limits, rad/s³ or m/s³ (`+∞`: only the controller's cap applies).
    pub jerk: [f64; N],
    /// What the position limits bound.
    pub coordinates: JointCoordinates,
    /// Each joint's kind: which of the controller's caps applies ([`JointCaps`]).
    pub kinds: [JointKind; N],
}

impl<const N: usize> JointBounds<N> {
    /// The bounds under the controller's caps: each joint's velocity, acceleration and jerk
    /// bound is the smaller of its own and its kind's cap. The one place caps are applied.
    pub fn capped(&self, caps: &JointCaps) -> Self {
        let cap = |i: usize| caps.of(self.kinds[i]);
        Self {
            velocity: core::array::from_fn(|i| self.velocity[i].min(cap(i).velocity)),
            acceleration: core::array::from_fn(|i| self.acceleration[i].min(cap(i).acceleration)),
            jerk: core::array::from_fn(|i| self.jerk[i].min(cap(i).jerk)),
            ..*self
        }
    }

    /// The limiter for one period of `period_s`, under `caps` ([`JointBounds::capped`]).
    pub fn limiter(&self, period_s: f64, caps: &JointCaps) -> JointLimiter<N> {
        let b = self.capped(caps);
        JointLimiter {
            lower: b.lower,
            upper: b.upper,
            max_step: b.velocity.map(|v| v * period_s),
            max_step_change: b.acceleration.map(|a| a * period_s * period_s),
            max_step_jerk: b.jerk.map(|j| j * period_s * period_s * period_s),
            coordinates: b.coordinates,
        }
    }
}

/// The controller's caps on one kind of joint's bounds, in its unit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Caps {
    /// rad/s or m/s.
    pub velocity: f64,
    /// rad/s² or m/s².
    pub acceleration: f64,
    /// rad/s³ or m/s³.
    pub jerk: f64,
}

impl Caps {
    /// No caps.
    pub const NONE: Caps = Caps { velocity: f64::INFINITY, acceleration: f64::INFINITY, jerk: f64::INFINITY };
}

/// The controller's caps per joint kind: `[controller] max_joint_velocity`,
/// `max_joint_acceleration`, `max_joint_jerk` on revolute joints (rad), `max_prismatic_*` on
/// prismatic ones (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointCaps {
    /// On revolute joints.
    pub revolute: Caps,
    /// On prismatic joints.
    pub prismatic: Caps,
}

impl JointCaps {
    /// No caps.
    pub const NONE: JointCaps = JointCaps { revolute: Caps::NONE, prismatic: Caps::NONE };

    /// The caps of `kind`.
    pub fn of(&self, kind: JointKind) -> Caps {
        match kind {
            JointKind::Revolute => self.revolute,
            JointKind::Prismatic => self.prismatic,
        }
    }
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
    pub resolver_configs: [ResolverConfig; 3],
    /// The end-effector path the scenario runs.
    pub path: PathSpec,
    /// Path samples, ≥ 2.
    pub samples: usize,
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
        self.path.point(&self.kinematics, p0, s, self.rotation_rows)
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn errors_split_into_position_and_orientation() {
        let e = Vector::<6>::new(3.0, 0.0, 4.0, 0.0, 0.0, 0.5);
        assert_eq!(split(&e, 3), (5.0, 0.5));
        assert_eq!(split(&Vector::<2>::new(3.0, 4.0), 0), (5.0, 0.0));
    }
}
