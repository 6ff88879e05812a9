//! The models built from a scenario, and the one place that turns its joint count and task
//! size into the compile-time shape ([`ModelVisitor`]).
use core::fmt::Debug;

use rg_core::basis::Basis;
use rg_core::chain::{Chain, JointKind};
use rg_core::kinematics::Kinematics;
use rg_core::limits::JointCoordinates;
use rg_core::objective::{
    CapsuleClearance, JointRange, Manipulability, Objective, PlanarLinkLineDistance, PlanarManipulability, Sphere,
};
use rg_core::planar::Planar;
use rg_core::task::{PoseTask, PositionTask};
use rg_core::Vector;

use crate::scenario::{Arm, ChainArm, Method, ObjectiveSpec, PlanarArm, Scenario, TaskKind};

use rg_model::{ChainObjective, JointBounds, Model, ScenarioObjective};

use super::Evaluate;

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
#[error("{joints} joints with {task_dim} task coordinates: no instance in this build (planar: 3 to 6 joints, 2 coordinates; chains: 3 to 8 joints with a position, 3 coordinates, or 6 to 8 with a pose, 6)")]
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
        (ObjectiveSpec::JointRange {}, _) => {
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
            kinds: [JointKind::Revolute; N],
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
    let objective = ChainObjective::new(
        JointRange::of_chain(&chain),
        Manipulability::new(),
        CapsuleClearance { link_radii: [w.link_radius; N], obstacles },
        [w.joint_range, w.manipulability, if spheres.is_empty() { 0.0 } else { w.clearance }],
    );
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
            kinds: *chain.kinds(),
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
                // Each (N, task) one instance: a position task on 3 to 8 joints, a pose on 6 to 8.
                macro_rules! shapes {
                    ($(($n:literal, $task:ident, $model:ident, $m:literal, $r:literal)),* $(,)?) => {
                        match (c.model.joints(), c.task) {
                            $(($n, TaskKind::$task) => {
                                Ok(visitor.visit::<_, _, $n, $m, $r>(self.$model::<$n>().ok_or(unsupported)?))
                            })*
                            _ => Err(unsupported),
                        }
                    };
                }
                shapes!(
                    (3, Position, position_model, 3, 0),
                    (4, Position, position_model, 3, 1),
                    (5, Position, position_model, 3, 2),
                    (6, Position, position_model, 3, 3),
                    (7, Position, position_model, 3, 4),
                    (8, Position, position_model, 3, 5),
                    (6, Pose, pose_model, 6, 0),
                    (7, Pose, pose_model, 6, 1),
                    (8, Pose, pose_model, 6, 2),
                )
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

    /// The model of an `N`-joint chain scenario with a pose task (`None` otherwise).
    pub fn pose_model<const N: usize>(&self) -> Option<Model<PoseTask<N>, ChainObjective<N, 6>, N, 6>> {
        self.chain_task_model(TaskKind::Pose, |chain| PoseTask { chain })
    }

    /// The model of an `N`-joint chain scenario with a position task (`None` otherwise).
    pub fn position_model<const N: usize>(&self) -> Option<Model<PositionTask<N>, ChainObjective<N, 3>, N, 3>> {
        self.chain_task_model(TaskKind::Position, |chain| PositionTask { chain })
    }

    /// The model of an `N`-joint chain scenario with a `task` task, its kinematics made of the
    /// chain by `kinematics` (`None` for another arm, task or joint count).
    fn chain_task_model<K, const N: usize, const M: usize>(
        &self,
        task: TaskKind,
        kinematics: impl FnOnce(Chain<N>) -> K,
    ) -> Option<Model<K, ChainObjective<N, M>, N, M>> {
        match &self.arm {
            Arm::Chain(c) if c.task == task => {
                let chain = c.model.chain::<N>()?;
                Some(chain_model(self, c, chain, kinematics(chain)))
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
