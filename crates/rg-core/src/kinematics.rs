//! The kinematic model a resolver works on: `p = f(q)` (eq 1) and `J(q)` (eq 2).
use crate::{Matrix, Vector};

/// Forward kinematics and task Jacobian of a chain with `N` joints and an `M`-dimensional task.
///
/// The joint coordinates are whatever the implementor documents (the planar arm uses the
/// paper's *absolute* angles); objectives and resolvers only need them to be consistent.
///
/// A step compares postures against its targets several times (`dp`, the expected error `ẽ`,
/// the error after the correction). [`Kinematics::Target`] is a target prepared once for that:
/// a vector-space task keeps the coordinates, the pose task keeps the rotation matrix, so it
/// runs the exponential map once per target instead of once per comparison.
pub trait Kinematics<const N: usize, const M: usize> {
    /// A task target prepared for repeated comparisons.
    type Target: Copy + core::fmt::Debug;

    /// Task coordinates `p = f(q)` (eq 1).
    fn task(&self, q: &Vector<N>) -> Vector<M>;

    /// Task coordinates and the `M×N` task Jacobian `J = ∂f/∂q` (eq 2), in one pass.
    fn task_jacobian(&self, q: &Vector<N>) -> (Vector<M>, Matrix<M, N>);

    /// The task Jacobian alone; override when the coordinates cost extra (the pose task's log).
    #[inline]
    fn jacobian(&self, q: &Vector<N>) -> Matrix<M, N> {
        self.task_jacobian(q).1
    }

    /// The per-step data of this model (Pinocchio's `Data` beside its immutable `Model`): what
    /// one forward kinematics at a posture leaves for the step's other readers, the task
    /// Jacobian ([`Kinematics::jacobian_of`]), the task error ([`Kinematics::error_of`]) and
    /// the objectives ([`crate::objective::Objective`]). A chain's is its [`Frames`]; the
    /// planar arm's objectives read only `q`, so its data is `()`. A plain value: a caller
    /// keeps one, made once ([`Default`]), and fills it every step.
    ///
    /// [`Frames`]: crate::chain::Frames
    type Data: Copy + Default + core::fmt::Debug;

    /// Fill `data` at `q`: Pinocchio's `forwardKinematics(model, data, q)`.
    fn forward(&self, q: &Vector<N>, data: &mut Self::Data);

    /// A fresh [`Kinematics::Data`] at `q`.
    #[inline]
    fn data_at(&self, q: &Vector<N>) -> Self::Data {
        let mut data = Self::Data::default();
        self.forward(q, &mut data);
        data
    }

    /// `J(q)` (eq 2) from `data` filled at `q` ([`Kinematics::forward`]): the same bits as
    /// [`Kinematics::jacobian`]`(q)`, which it is by default.
    #[inline]
    fn jacobian_of(&self, q: &Vector<N>, data: &Self::Data) -> Matrix<M, N> {
        let _ = data;
        self.jacobian(q)
    }

    /// Displacement in task space that takes `from` to `to`; plain subtraction by default.
    ///
    /// Tasks whose coordinates are not a vector space (orientation) override this.
    #[inline]
    fn task_delta(&self, from: &Vector<M>, to: &Vector<M>) -> Vector<M> {
        to - from
    }

    /// The task coordinates reached from `from` by the displacement `delta`: the inverse of
    /// [`Kinematics::task_delta`] (`task_step(a, task_delta(a, b)) = b` up to rounding); plain
    /// addition by default. Used to move a target part of the way toward another (a speed
    /// limit, a path sample between two poses) along the task's own geometry.
    #[inline]
    fn task_step(&self, from: &Vector<M>, delta: &Vector<M>) -> Vector<M> {
        from + delta
    }

    /// Prepare `p` for [`Kinematics::target_delta`] and [`Kinematics::error`].
    fn target(&self, p: &Vector<M>) -> Self::Target;

    /// Prepare two targets: `(target(a), target(b))`, which a task may compute together (the
    /// pose task's two exponential maps share one pass of the sines-and-cosines kernel).
    #[inline]
    fn targets(&self, a: &Vector<M>, b: &Vector<M>) -> (Self::Target, Self::Target) {
        (self.target(a), self.target(b))
    }

    /// `task_delta(from, to)` on prepared targets.
    fn target_delta(&self, from: &Self::Target, to: &Self::Target) -> Vector<M>;

    /// `task_step(from, delta)` from a prepared target: an interpolation that differences and
    /// steps from the same point prepares it once.
    fn target_step(&self, from: &Self::Target, delta: &Vector<M>) -> Vector<M>;

    /// `f(q) ⊖ target`, i.e. `task_delta(target, f(q))`: how far posture `q` is from `target`.
    fn error(&self, q: &Vector<N>, target: &Self::Target) -> Vector<M>;

    /// [`Kinematics::error`]`(q, target)` from `data` filled at `q`
    /// ([`Kinematics::forward`]), the same bits; by default it runs the kinematics again.
    #[inline]
    fn error_of(&self, q: &Vector<N>, data: &Self::Data, target: &Self::Target) -> Vector<M> {
        let _ = data;
        self.error(q, target)
    }
}

/// The [`Kinematics`] items on targets of a task whose coordinates form a vector space (the
/// target is the coordinate vector itself, the delta a subtraction, the step an addition):
/// `vector_space_target!(N, M)` inside the `impl Kinematics<N, M>`.
#[macro_export]
macro_rules! vector_space_target {
    ($n:expr, $m:expr) => {
        type Target = $crate::Vector<$m>;
        #[inline]
        fn target(&self, p: &$crate::Vector<$m>) -> $crate::Vector<$m> {
            *p
        }
        #[inline]
        fn target_delta(&self, from: &$crate::Vector<$m>, to: &$crate::Vector<$m>) -> $crate::Vector<$m> {
            to - from
        }
        #[inline]
        fn target_step(&self, from: &$crate::Vector<$m>, delta: &$crate::Vector<$m>) -> $crate::Vector<$m> {
            from + delta
        }
        #[inline]
        fn error(&self, q: &$crate::Vector<$n>, target: &$crate::Vector<$m>) -> $crate::Vector<$m> {
            self.task(q) - target
        }
    };
}

/// The reachable workspace of an arm, ignoring joint limits: the points whose distance from
/// `centre` lies in `[r_min, r_max]`. A necessary condition for a target position to be
/// reachable (the planar arm's annulus is exact; a chain's sphere is an outer bound).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reach {
    /// Centre, base frame (a planar arm uses the first two entries).
    pub centre: [f64; 3],
    /// Smallest reachable distance from the centre.
    pub r_min: f64,
    /// Largest reachable distance from the centre.
    pub r_max: f64,
}

impl Reach {
    /// Whether `position` (2 or 3 coordinates; further entries are ignored) lies in the reach.
    pub fn contains(&self, position: &[f64]) -> bool {
        let r = self.distance(position);
        r <= self.r_max && r >= self.r_min
    }

    /// Distance of `position` (its first 2 or 3 coordinates) from the centre.
    pub fn distance(&self, position: &[f64]) -> f64 {
        let mut s = 0.0;
        for (p, c) in position.iter().take(3).zip(&self.centre) {
            s += (p - c) * (p - c);
        }
        crate::math::sqrt(s)
    }
}
