//! The rg-core models a scenario describes, and the one place that turns a joint count and a
//! task size known at run time into the compile-time `N`, `M`, `R = N − M` the cycle needs.
//!
//! [`Scenario::visit`] builds a [`Model`] (kinematics, objective, start, joint bounds, reach,
//! path) and hands it to a [`ModelVisitor`], monomorphised for each supported shape:
//!
//! | arm | N | task | M | R |
//! |---|---|---|---|---|
//! | planar (paper) | 3–6 | position in the plane | 2 | N − 2 |
//! | chain (Panda, iiwa 14, URDF) | 7 | pose | 6 | 1 |
//! | chain | 7 | position | 3 | 4 |
//!
//! Code off the hot path (reports, the plant, the harness's streams) uses the same models through
//! [`Scenario::evaluator`], a `dyn` view with slices in and out.
use core::fmt::Debug;
use rg_core::snapshot::{Reader, Snapshot, SnapshotError, Words};

use rg_core::basis::Basis;
use rg_core::chain::{Chain, Frames};
use rg_core::kinematics::{Kinematics, Reach};
use rg_core::limits::{JointCoordinates, JointLimiter};
use rg_core::objective::{
    CapsuleClearance, JointRange, Manipulability, Objective, PlanarLinkLineDistance, PlanarManipulability, Sphere,
    WeightedSum,
};
use rg_core::planar::Planar;
use rg_core::resolver::{
    ProjectedGradient, PseudoInverse, ReducedGradient, Resolver, ResolverConfig, Start, StepInput, StepOutput,
};
use rg_core::task::{PoseTask, PositionTask};
use rg_core::Vector;

use crate::robot::CHAIN_JOINTS;
use crate::scenario::{Arm, ChainArm, Method, ObjectiveSpec, PathSpec, PlanarArm, Scenario, TaskKind, MAX_OBSTACLES};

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

/// The planar scenario's objective for an `N`-joint arm.
#[derive(Debug, Clone, Copy)]
pub enum ScenarioObjective<const N: usize> {
    /// H1 (eq 25).
    Range(JointRange<N>),
    /// H2 (eq 26).
    Line(PlanarLinkLineDistance<N>),
    /// H3 (eq 27).
    Manip(PlanarManipulability),
}

/// The planar objectives read only `q`, whatever the data.
impl<const N: usize, D> Objective<N, D> for ScenarioObjective<N> {
    fn value_gradient(&self, q: &Vector<N>, _data: &D) -> (f64, Vector<N>) {
        // H1's value and gradient each by its own formula (not its one-pass form), as the
        // paper's runs have always taken them.
        match self {
            Self::Range(h) => (h.value(q), h.gradient(q)),
            Self::Line(h) => (h.value(q), h.gradient(q)),
            Self::Manip(h) => (h.value(q), h.gradient(q)),
        }
    }
    fn value(&self, q: &Vector<N>, _data: &D) -> f64 {
        match self {
            Self::Range(h) => h.value(q),
            Self::Line(h) => h.value(q),
            Self::Manip(h) => h.value(q),
        }
    }
}

/// A chain scenario's objective: the weighted sum ([`WeightedSum`]) of H1, manipulability and
/// capsule clearance, the terms with weight 0 left out.
#[derive(Debug, Clone, Copy)]
pub struct ChainObjective<const N: usize, const M: usize> {
    range: JointRange<N>,
    manipulability: Manipulability<N, M>,
    clearance: CapsuleClearance<N, MAX_OBSTACLES>,
    weights: [f64; 3],
}

impl<const N: usize, const M: usize> ChainObjective<N, M> {
    fn sum<T>(&self, f: impl FnOnce(&WeightedSum<'_, N, Frames<N>>) -> T) -> T {
        let all: [&dyn Objective<N, Frames<N>>; 3] = [&self.range, &self.manipulability, &self.clearance];
        let mut terms: [(f64, &dyn Objective<N, Frames<N>>); 3] = [(0.0, &self.range); 3];
        let mut n = 0;
        for (w, h) in self.weights.iter().zip(all) {
            if *w > 0.0 {
                terms[n] = (*w, h);
                n += 1;
            }
        }
        f(&WeightedSum { terms: &terms[..n] })
    }
}

/// The terms read the chain's frames at `q` (manipulability, clearance) or `q` alone (H1).
impl<const N: usize, const M: usize> Objective<N, Frames<N>> for ChainObjective<N, M> {
    fn value_gradient(&self, q: &Vector<N>, frames: &Frames<N>) -> (f64, Vector<N>) {
        self.sum(|s| s.value_gradient(q, frames))
    }
    fn value(&self, q: &Vector<N>, frames: &Frames<N>) -> f64 {
        self.sum(|s| s.value(q, frames))
    }
}

/// One of the three resolvers, chosen at start-up: the one dispatch over [`Method`] that the
/// controller's cycle and the offline runner share.
#[derive(Debug, Clone)]
pub enum AnyResolver<const N: usize, const M: usize, const R: usize> {
    /// Reduced Gradient.
    Rg(ReducedGradient<N, M, R>),
    /// Projected Gradient.
    Pg(ProjectedGradient<N, M>),
    /// Pseudo-inverse.
    Ps(PseudoInverse<N, M>),
}

impl<const N: usize, const M: usize, const R: usize> AnyResolver<N, M, R> {
    /// Whether its step reads [`StepInput::bounds`] (RG's; PG and PS ignore them, so a caller
    /// need not compute them).
    pub fn uses_bounds(&self) -> bool {
        matches!(self, AnyResolver::Rg(_))
    }

    /// `method` with `config`, RG starting from `initial_basis` when given.
    pub fn new(method: Method, config: ResolverConfig, initial_basis: Option<Basis<N, M>>) -> Self {
        match method {
            Method::Rg => {
                let mut rg = ReducedGradient::<N, M, R>::new(config);
                if let Some(b) = initial_basis {
                    rg = rg.with_initial_basis(b);
                }
                AnyResolver::Rg(rg)
            }
            Method::Pg => AnyResolver::Pg(ProjectedGradient::new(config)),
            Method::Ps => AnyResolver::Ps(PseudoInverse::new(config)),
        }
    }
}

/// The one dispatch: the shared prologue ([`Resolver::step_from`]) once, then the chosen
/// resolver's own part.
impl<const N: usize, const M: usize, const R: usize> Resolver<N, M> for AnyResolver<N, M, R> {
    fn name(&self) -> &'static str {
        match self {
            AnyResolver::Rg(r) => r.name(),
            AnyResolver::Pg(r) => r.name(),
            AnyResolver::Ps(r) => r.name(),
        }
    }

    #[inline]
    fn reads_gradient(&self) -> bool {
        match self {
            AnyResolver::Rg(r) => r.reads_gradient(),
            AnyResolver::Pg(r) => r.reads_gradient(),
            AnyResolver::Ps(r) => r.reads_gradient(),
        }
    }

    #[inline]
    fn resolve<K>(
        &mut self,
        kin: &K,
        input: &StepInput<N, M>,
        next: &K::Target,
        start: &Start<N, M>,
    ) -> StepOutput<N, M>
    where
        K: Kinematics<N, M> + ?Sized,
    {
        match self {
            AnyResolver::Rg(r) => r.resolve(kin, input, next, start),
            AnyResolver::Pg(r) => r.resolve(kin, input, next, start),
            AnyResolver::Ps(r) => r.resolve(kin, input, next, start),
        }
    }

    fn reset(&mut self) {
        match self {
            AnyResolver::Rg(r) => r.reset(),
            AnyResolver::Pg(r) => r.reset(),
            AnyResolver::Ps(r) => r.reset(),
        }
    }
}

/// The chosen resolver's state, after a word naming the method (a restore into another
/// method is [`SnapshotError::Invalid`]).
impl<const N: usize, const M: usize, const R: usize> Snapshot for AnyResolver<N, M, R> {
    fn save(&self, w: &mut Words<'_>) {
        match self {
            AnyResolver::Rg(r) => {
                w.put(0);
                r.save(w)
            }
            AnyResolver::Pg(r) => {
                w.put(1);
                r.save(w)
            }
            AnyResolver::Ps(r) => {
                w.put(2);
                r.save(w)
            }
        }
    }

    fn restore(&mut self, r: &mut Reader<'_>) -> Result<(), SnapshotError> {
        match (r.take()?, self) {
            (0, AnyResolver::Rg(s)) => s.restore(r),
            (1, AnyResolver::Pg(s)) => s.restore(r),
            (2, AnyResolver::Ps(s)) => s.restore(r),
            _ => Err(SnapshotError::Invalid),
        }
    }
}

/// Receives the model of a scenario, with its shape as compile-time constants.
pub trait ModelVisitor {
    /// What the visit returns.
    type Output;

    /// Called once with the scenario's model; `R = N − M`.
    fn visit<K, O, const N: usize, const M: usize, const R: usize>(self, model: Model<K, O, N, M>) -> Self::Output
    where
        K: Kinematics<N, M> + Copy + Debug + Send + 'static,
        O: Objective<N, K::Data> + Copy + Debug + Send + 'static;
}

/// A scenario whose shape this build has no instance for (cannot happen for a scenario that
/// passed [`Scenario::load`]).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{joints} joints with {task_dim} task coordinates: no instance in this build (planar 3 to 6 joints; chains {CHAIN_JOINTS})")]
pub struct Unsupported {
    /// N.
    pub joints: usize,
    /// M.
    pub task_dim: usize,
}

fn array<const N: usize>(v: &[f64], f: impl Fn(f64) -> f64) -> [f64; N] {
    core::array::from_fn(|i| f(v.get(i).copied().unwrap_or(f64::NAN)))
}

fn basis<const N: usize, const M: usize>(sc: &Scenario) -> Option<Basis<N, M>> {
    let b = sc.resolver.initial_basis.as_ref()?;
    let basic: Vec<usize> = b.iter().map(|i| i - 1).collect();
    Basis::try_from_basic(&basic)
}

fn planar_model<const N: usize>(sc: &Scenario, p: &PlanarArm) -> Model<Planar<N>, ScenarioObjective<N>, N, 2> {
    let lengths: [f64; N] = array(&p.link_lengths, |x| x);
    let arm = Planar::new(lengths);
    let (lower, upper) = match &p.limits {
        Some(l) => (array(&l.theta_min_deg, f64::to_radians), array(&l.theta_max_deg, f64::to_radians)),
        None => ([f64::NEG_INFINITY; N], [f64::INFINITY; N]),
    };
    let objective = match (&p.objective, &p.obstacle) {
        (ObjectiveSpec::JointRange, _) => {
            ScenarioObjective::Range(JointRange { lower, upper, coordinates: JointCoordinates::PlanarRelative })
        }
        (ObjectiveSpec::Obstacle { link }, Some(d)) => {
            ScenarioObjective::Line(PlanarLinkLineDistance { lengths, link: link - 1, centre: d.centre })
        }
        _ => ScenarioObjective::Manip(PlanarManipulability),
    };
    Model {
        kinematics: arm,
        objective,
        start: Vector::<N>::from_fn(|i, _| p.start_deg[i].to_radians()),
        bounds: JointBounds {
            lower,
            upper,
            velocity: [f64::INFINITY; N],
            acceleration: [f64::INFINITY; N],
            jerk: [f64::INFINITY; N],
            coordinates: JointCoordinates::PlanarRelative,
        },
        reach: arm.workspace(),
        rotation_rows: 0,
        initial_basis: basis(sc),
        resolver_configs: Method::ALL.map(|m| sc.resolver_config(m)),
        path: sc.path.clone(),
        samples: sc.samples,
    }
}

fn chain_model<K, const N: usize, const M: usize>(
    sc: &Scenario,
    c: &ChainArm,
    chain: Chain<N>,
    kinematics: K,
) -> Model<K, ChainObjective<N, M>, N, M> {
    let spheres: Vec<Sphere> = c.obstacles.iter().map(|s| Sphere { centre: s.centre, radius: s.radius }).collect();
    // Unused slots repeat the last sphere (the minimum is unchanged); without obstacles the term
    // has weight 0 and a far sphere fills them.
    let far = Sphere { centre: [1e6; 3], radius: 1.0 };
    let obstacles = core::array::from_fn(|i| spheres.get(i).or(spheres.last()).copied().unwrap_or(far));
    let w = &c.objectives;
    let objective = ChainObjective {
        range: JointRange::of_chain(&chain),
        manipulability: Manipulability::new(),
        clearance: CapsuleClearance { link_radii: [w.link_radius; N], obstacles },
        weights: [w.joint_range, w.manipulability, if spheres.is_empty() { 0.0 } else { w.clearance }],
    };
    Model {
        kinematics,
        objective,
        start: Vector::<N>::from_fn(|i, _| c.start.get(i).copied().unwrap_or(f64::NAN)),
        bounds: JointBounds {
            lower: core::array::from_fn(|i| chain.limits[i].lower),
            upper: core::array::from_fn(|i| chain.limits[i].upper),
            velocity: core::array::from_fn(|i| chain.limits[i].velocity),
            acceleration: core::array::from_fn(|i| {
                c.model.acceleration.as_ref().and_then(|a| a.get(i)).copied().unwrap_or(f64::INFINITY)
            }),
            jerk: core::array::from_fn(|i| {
                c.model.jerk.as_ref().and_then(|a| a.get(i)).copied().unwrap_or(f64::INFINITY)
            }),
            coordinates: JointCoordinates::Direct,
        },
        reach: chain.reach(),
        rotation_rows: if M == 6 { 3 } else { 0 },
        initial_basis: basis(sc),
        resolver_configs: Method::ALL.map(|m| sc.resolver_config(m)),
        path: sc.path.clone(),
        samples: sc.samples,
    }
}

impl Scenario {
    /// Build the scenario's model and hand it to `visitor` (see the module docs for the shapes).
    pub fn visit<V: ModelVisitor>(&self, visitor: V) -> Result<V::Output, Unsupported> {
        let unsupported = Unsupported { joints: self.joints(), task_dim: self.task_dim() };
        match &self.arm {
            Arm::Planar(p) => match p.link_lengths.len() {
                3 => Ok(visitor.visit::<_, _, 3, 2, 1>(planar_model::<3>(self, p))),
                4 => Ok(visitor.visit::<_, _, 4, 2, 2>(planar_model::<4>(self, p))),
                5 => Ok(visitor.visit::<_, _, 5, 2, 3>(planar_model::<5>(self, p))),
                6 => Ok(visitor.visit::<_, _, 6, 2, 4>(planar_model::<6>(self, p))),
                _ => Err(unsupported),
            },
            Arm::Chain(c) => {
                let chain = c.model.chain::<CHAIN_JOINTS>().ok_or(unsupported.clone())?;
                Ok(match c.task {
                    TaskKind::Pose => {
                        visitor.visit::<_, _, CHAIN_JOINTS, 6, 1>(chain_model(self, c, chain, PoseTask { chain }))
                    }
                    TaskKind::Position => {
                        visitor.visit::<_, _, CHAIN_JOINTS, 3, 4>(chain_model(self, c, chain, PositionTask { chain }))
                    }
                })
            }
        }
    }

    /// The model of a planar scenario with `N` joints (`None` for another arm or joint count).
    pub fn planar_model<const N: usize>(&self) -> Option<Model<Planar<N>, ScenarioObjective<N>, N, 2>> {
        match &self.arm {
            Arm::Planar(p) if p.link_lengths.len() == N => Some(planar_model::<N>(self, p)),
            _ => None,
        }
    }

    /// The model of a 7-joint chain scenario with a pose task (`None` otherwise).
    pub fn pose_model(
        &self,
    ) -> Option<Model<PoseTask<CHAIN_JOINTS>, ChainObjective<CHAIN_JOINTS, 6>, CHAIN_JOINTS, 6>> {
        match &self.arm {
            Arm::Chain(c) if c.task == TaskKind::Pose => {
                let chain = c.model.chain::<CHAIN_JOINTS>()?;
                Some(chain_model(self, c, chain, PoseTask { chain }))
            }
            _ => None,
        }
    }

    /// The model of a 7-joint chain scenario with a position task (`None` otherwise).
    pub fn position_model(
        &self,
    ) -> Option<Model<PositionTask<CHAIN_JOINTS>, ChainObjective<CHAIN_JOINTS, 3>, CHAIN_JOINTS, 3>> {
        match &self.arm {
            Arm::Chain(c) if c.task == TaskKind::Position => {
                let chain = c.model.chain::<CHAIN_JOINTS>()?;
                Some(chain_model(self, c, chain, PositionTask { chain }))
            }
            _ => None,
        }
    }

    /// The scenario's model behind a `dyn` view, for code off the hot path.
    pub fn evaluator(&self) -> Result<Box<dyn Evaluate>, Unsupported> {
        struct Boxing;
        impl ModelVisitor for Boxing {
            type Output = Box<dyn Evaluate>;
            fn visit<K, O, const N: usize, const M: usize, const R: usize>(
                self,
                model: Model<K, O, N, M>,
            ) -> Self::Output
            where
                K: Kinematics<N, M> + Copy + Debug + Send + 'static,
                O: Objective<N, K::Data> + Copy + Debug + Send + 'static,
            {
                Box::new(model)
            }
        }
        self.visit(Boxing)
    }
}

/// A model seen through slices: joint vectors of [`Evaluate::joints`] entries, task vectors of
/// [`Evaluate::task_dim`] (missing entries read as NaN).
pub trait Evaluate: Send {
    /// N.
    fn joints(&self) -> usize;
    /// M.
    fn task_dim(&self) -> usize;
    /// Rows of the task that are an orientation (the last ones).
    fn rotation_rows(&self) -> usize;
    /// `q^0`.
    fn start(&self) -> Vec<f64>;
    /// `f(q)`.
    fn task_at(&self, q: &[f64]) -> Vec<f64>;
    /// `H(q)`.
    fn objective_at(&self, q: &[f64]) -> f64;
    /// Position and orientation error of `q` against `target`.
    fn errors_at(&self, q: &[f64], target: &[f64]) -> (f64, f64);
    /// Path sample `k`.
    fn target(&self, k: usize) -> Vec<f64>;
    /// The path at `s ∈ [0, 1]`.
    fn path_point(&self, s: f64) -> Vec<f64>;
    /// Number of path samples.
    fn samples(&self) -> usize;
    /// `task_delta(from, to)`.
    fn task_delta(&self, from: &[f64], to: &[f64]) -> Vec<f64>;
    /// Acceleration limits per joint under `cap`, rad/s².
    fn accelerations(&self, cap: f64) -> Vec<f64>;
    /// Jerk limits per joint under `cap`, rad/s³.
    fn jerks(&self, cap: f64) -> Vec<f64>;
    /// `task_step(from, delta)`.
    fn task_step(&self, from: &[f64], delta: &[f64]) -> Vec<f64>;
    /// The smallest distance of `q` to a joint limit (negative: outside; `+∞` without limits).
    fn limit_margin(&self, q: &[f64]) -> f64;
    /// The coordinates the limits bound: the planar arm's relative angles, a chain's `q`.
    fn limited(&self, q: &[f64]) -> Vec<f64>;
    /// Lower and upper limits (in the bounds' coordinates) and velocity limits.
    fn bounds(&self) -> (Vec<f64>, Vec<f64>, Vec<f64>);
    /// The reach.
    fn reach(&self) -> Reach;
}

fn vector<const D: usize>(v: &[f64]) -> Vector<D> {
    Vector::<D>::from_fn(|i, _| v.get(i).copied().unwrap_or(f64::NAN))
}

impl<K, O, const N: usize, const M: usize> Evaluate for Model<K, O, N, M>
where
    K: Kinematics<N, M> + Send,
    O: Objective<N, K::Data> + Send,
{
    fn joints(&self) -> usize {
        N
    }
    fn task_dim(&self) -> usize {
        M
    }
    fn rotation_rows(&self) -> usize {
        self.rotation_rows
    }
    fn start(&self) -> Vec<f64> {
        self.start.as_slice().to_vec()
    }
    fn task_at(&self, q: &[f64]) -> Vec<f64> {
        self.kinematics.task(&vector(q)).as_slice().to_vec()
    }
    fn objective_at(&self, q: &[f64]) -> f64 {
        let q = vector(q);
        self.objective.value(&q, &self.kinematics.data_at(&q))
    }
    fn errors_at(&self, q: &[f64], target: &[f64]) -> (f64, f64) {
        let t = self.kinematics.target(&vector(target));
        self.split_error(&self.kinematics.error(&vector(q), &t))
    }
    fn target(&self, k: usize) -> Vec<f64> {
        Model::target(self, &self.p0(), k).as_slice().to_vec()
    }
    fn path_point(&self, s: f64) -> Vec<f64> {
        Model::path_point(self, &self.p0(), s).as_slice().to_vec()
    }
    fn samples(&self) -> usize {
        self.samples
    }
    fn task_delta(&self, from: &[f64], to: &[f64]) -> Vec<f64> {
        self.kinematics.task_delta(&vector(from), &vector(to)).as_slice().to_vec()
    }
    fn accelerations(&self, cap: f64) -> Vec<f64> {
        self.bounds.accelerations(cap).to_vec()
    }
    fn jerks(&self, cap: f64) -> Vec<f64> {
        self.bounds.jerks(cap).to_vec()
    }
    fn task_step(&self, from: &[f64], delta: &[f64]) -> Vec<f64> {
        self.kinematics.task_step(&vector(from), &vector(delta)).as_slice().to_vec()
    }
    fn limit_margin(&self, q: &[f64]) -> f64 {
        self.bounds.limiter(1.0, &Caps::NONE).margin(&vector(q))
    }
    fn limited(&self, q: &[f64]) -> Vec<f64> {
        self.bounds.coordinates.limited(&vector::<N>(q)).as_slice().to_vec()
    }
    fn bounds(&self) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        (self.bounds.lower.to_vec(), self.bounds.upper.to_vec(), self.bounds.velocity.to_vec())
    }
    fn reach(&self) -> Reach {
        self.reach
    }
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
