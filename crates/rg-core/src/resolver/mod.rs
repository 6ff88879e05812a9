//! Redundancy resolvers: one trait, the same inputs and the same diagnostics for all three.
//!
//! * [`ReducedGradient`] — the paper's method (eqs 10–15).
//! * [`ProjectedGradient`] — the classical baseline (eq 6), optional correction `−J⁺ẽ`.
//! * [`PseudoInverse`] — `dq = J⁺ dp`, no optimisation (the paper's "PS").
//!
//! A step maps the current joints `q^k`, the current and next task targets `p^k`, `p^{k+1}`,
//! an objective `H` and a step size `α` to `q^{k+1} = q^k + dq^k` (eq 4), with
//! `dp^k = p^{k+1} − p^k` (section 2).
//!
//! **Bounded, finite steps.** A step never returns a non-finite `dq` and never moves a joint by
//! more than [`ResolverConfig::max_joint_step`] (the whole `dq` is scaled, direction kept, the
//! scale reported). When the arm is singular for the task (no `J_a` with
//! `|det J_a| > min_abs_det`, or `√det(J Jᵀ)` below it for PG/PS: the nondegeneracy
//! assumption of section 3 fails) the step is a damped least-squares move toward `p^{k+1}`,
//! `dq = Jᵀ(J Jᵀ + λ² I)⁻¹ (p^{k+1} − f(q^k))`, whose size is at most `|e| / 2λ`, with status
//! [`StepStatus::Degenerate`]. Non-finite inputs give `dq = 0` and [`StepStatus::InvalidInput`].
use crate::basis::{Basis, BasisPolicy};
use crate::kinematics::Kinematics;
use crate::limits::StepBox;
use crate::linalg::Factor;
use crate::objective::Objective;
use crate::{Matrix, Vector};

mod holds;
mod pinv;
mod projected_gradient;
mod pseudo_inverse;
mod reduced_gradient;

pub use pinv::{PinvMethod, SvdPseudoInverse};
pub use projected_gradient::ProjectedGradient;
pub use pseudo_inverse::PseudoInverse;
pub use reduced_gradient::{correction, j_r, reduced_gradient, ReducedGradient};

/// What a step is given.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepInput<const N: usize, const M: usize> {
    /// Current joints `q^k`.
    pub q: Vector<N>,
    /// Current task target `p^k`.
    pub p_current: Vector<M>,
    /// Next task target `p^{k+1}`.
    pub p_next: Vector<M>,
    /// Step size `α` along the (reduced or projected) gradient; ignored by PS.
    pub alpha: f64,
    /// The steps the joint limits allow this period ([`JointLimiter::step_box`]): RG holds a
    /// joint its step would carry out at the box's face and keeps the task with the others
    /// ([`ReducedGradient`]). `None`: no bound (the paper's scheme). PG and PS ignore it (the
    /// limiter alone bounds their steps).
    ///
    /// [`JointLimiter::step_box`]: crate::limits::JointLimiter::step_box
    pub bounds: Option<StepBox<N>>,
}

/// How a step went.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum StepStatus {
    /// A regular step.
    Ok,
    /// The arm is singular for this task: a damped least-squares step was taken instead.
    Degenerate,
    /// An input was not finite: `dq = 0`.
    InvalidInput,
    /// The bounds ([`StepInput::bounds`]) leave fewer than `M` joints able to move for the task:
    /// the step is the unbounded one, for the limiter to slow as a whole.
    Infeasible,
}

/// What a step returns: the update and its diagnostics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepOutput<const N: usize, const M: usize> {
    /// The joint displacement `dq^k`, correction and scaling included.
    pub dq: Vector<N>,
    /// `q^{k+1} = q^k + dq^k`.
    pub q_next: Vector<N>,
    /// The self-motion part of `dq` (scaled as `dq` was): RG's `[−J_R dq_b; dq_b]` with `dq_b`
    /// of eq 11, PG's `(I − J⁺J) α∇H` of eq 6, zero for PS and a degenerate step. `dq` minus it
    /// is the step's task motion (its correction included), to first order the step with
    /// `α = 0`: the part a limiter gives way first ([`crate::limits`] callers).
    pub self_motion: Vector<N>,
    /// The basis used (RG only).
    pub basis: Option<Basis<N, M>>,
    /// Whether the basis differs from the previous step's.
    pub basis_changed: bool,
    /// Bit `i` set: joint `i` was held at a face of [`StepInput::bounds`] (RG only).
    pub held: u32,
    /// `|det J_a|` of the basis used (RG), or `√det(J Jᵀ)` (PG, PS).
    pub abs_det: f64,
    /// `|f(q^k + dq) − p^{k+1}|` before the correction step (the paper's `|ẽ^{k+1}|`).
    pub task_error_before: f64,
    /// `|f(q^{k+1}) − p^{k+1}|` after it (NaN unless [`ResolverConfig::measure_error_after`]).
    pub task_error_after: f64,
    /// The error itself, `f(q^{k+1}) ⊖ p^{k+1}` (NaN unless measured): for the pose task the
    /// position rows in the task's length unit, the rotation rows in rad.
    pub error_after: Vector<M>,
    /// `H(q^k)`.
    pub objective: f64,
    /// Factor `≤ 1` applied to `dq` to respect `max_joint_step`.
    pub scale: f64,
    /// What happened.
    pub status: StepStatus,
}

/// Settings shared by the resolvers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ResolverConfig {
    /// Apply the one-step correction (eqs 14–15 for RG, `−J⁺ẽ` for PG). Ignored by PS.
    pub correction: bool,
    /// How RG picks the basic joints.
    pub basis: BasisPolicy,
    /// Below this `|det J_a|` (RG) or `√det(J Jᵀ)` (PG, PS) the step is [`StepStatus::Degenerate`].
    pub min_abs_det: f64,
    /// Damping `λ` of the degenerate fallback.
    pub damping: f64,
    /// Largest `|dq_i|` in one step; larger steps are scaled down as a whole.
    pub max_joint_step: f64,
    /// Measure [`StepOutput::task_error_after`] (one more forward kinematics per step). Off,
    /// it reads NaN, "not measured"; the controller leaves it on (its telemetry reports it).
    pub measure_error_after: bool,
}

impl Default for ResolverConfig {
    fn default() -> Self {
        Self {
            correction: true,
            basis: BasisPolicy::default(),
            min_abs_det: 1e-4,
            damping: 0.05,
            max_joint_step: 0.2,
            measure_error_after: true,
        }
    }
}

/// `p^k` and `p^{k+1}` prepared ([`Kinematics::target`]), as a step compares against them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Targets<T> {
    /// `p^k`.
    pub current: T,
    /// `p^{k+1}`.
    pub next: T,
}

/// What every resolver starts from at `q^k`: the step's shared prologue
/// ([`Resolver::step_from`]) computes it once, from the data there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Start<const N: usize, const M: usize> {
    /// `J(q^k)` (eq 2).
    pub j: Matrix<M, N>,
    /// `H(q^k)`.
    pub h: f64,
    /// `∇H(q^k)`; zero when the resolver reads no gradient ([`Resolver::reads_gradient`]).
    pub grad: Vector<N>,
    /// `dp^k = p^{k+1} ⊖ p^k` (section 2).
    pub dp: Vector<M>,
}

/// A redundancy resolution scheme.
///
/// A step is Pinocchio's shape, `step(model, &mut data, objective, input)`: [`Resolver::step`]
/// fills the data at `q^k` ([`Kinematics::forward`]) and prepares the targets,
/// [`Resolver::step_from`] (for a caller whose data is at `q^k` already, such as the
/// controller after measuring its last reference there) runs the shared prologue (the input
/// check, `J`, `H` and `∇H` from the data, `dp`), and [`Resolver::resolve`] is each scheme's
/// own part.
pub trait Resolver<const N: usize, const M: usize> {
    /// Short name: `rg`, `pg` or `ps`.
    fn name(&self) -> &'static str;

    /// Whether [`Resolver::resolve`] reads [`Start::grad`]: PS does not, so its prologue asks
    /// the objective for `H` alone.
    #[inline]
    fn reads_gradient(&self) -> bool {
        true
    }

    /// Whether the step reads [`StepInput::bounds`]: RG's does; PG and PS ignore them (the
    /// limiter alone bounds their steps), so a caller need not compute them.
    #[inline]
    fn reads_bounds(&self) -> bool {
        false
    }

    /// The scheme's own part of the step from `q^k` = `input.q`: `start` is what the prologue
    /// computed there, `next` is `p^{k+1}` prepared. The inputs are finite.
    fn resolve<K>(
        &mut self,
        kin: &K,
        input: &StepInput<N, M>,
        next: &K::Target,
        start: &Start<N, M>,
    ) -> StepOutput<N, M>
    where
        K: Kinematics<N, M> + ?Sized;

    /// One iteration `q^k → q^{k+1}` from `data` filled at `input.q`
    /// ([`Kinematics::forward`]) and the prepared `targets` of `input.p_current` and
    /// `input.p_next`: a caller that keeps both (the controller, from cycle to cycle) skips a
    /// forward kinematics and the targets' exponential maps. With the data at exactly
    /// `input.q`, the output is [`Resolver::step`]'s, bit for bit.
    #[inline]
    fn step_from<K, O>(
        &mut self,
        kin: &K,
        data: &K::Data,
        objective: &O,
        input: &StepInput<N, M>,
        targets: &Targets<K::Target>,
    ) -> StepOutput<N, M>
    where
        K: Kinematics<N, M> + ?Sized,
        O: Objective<N, K::Data> + ?Sized,
    {
        if !inputs_finite(input) {
            return invalid(input);
        }
        let q = &input.q;
        let j = kin.jacobian_of(q, data);
        let (h, grad) = if self.reads_gradient() {
            objective.value_gradient(q, data)
        } else {
            (objective.value(q, data), Vector::zeros())
        };
        let dp = kin.target_delta(&targets.current, &targets.next);
        self.resolve(kin, input, &targets.next, &Start { j, h, grad, dp })
    }

    /// One iteration `q^k → q^{k+1}`: the forward kinematics at `input.q` into `data`, the
    /// targets prepared, then [`Resolver::step_from`].
    #[inline]
    fn step<K, O>(&mut self, kin: &K, data: &mut K::Data, objective: &O, input: &StepInput<N, M>) -> StepOutput<N, M>
    where
        K: Kinematics<N, M> + ?Sized,
        O: Objective<N, K::Data> + ?Sized,
    {
        kin.forward(&input.q, data);
        let (current, next) = kin.targets(&input.p_current, &input.p_next);
        self.step_from(kin, data, objective, input, &Targets { current, next })
    }

    /// Forget state carried between steps (RG's current basis).
    fn reset(&mut self);
}

fn inputs_finite<const N: usize, const M: usize>(input: &StepInput<N, M>) -> bool {
    input.q.iter().chain(input.p_current.iter()).chain(input.p_next.iter()).all(|v| v.is_finite())
        && input.alpha.is_finite()
}

/// The answer to non-finite input: stay put.
fn invalid<const N: usize, const M: usize>(input: &StepInput<N, M>) -> StepOutput<N, M> {
    StepOutput {
        dq: Vector::zeros(),
        q_next: input.q,
        self_motion: Vector::zeros(),
        basis: None,
        basis_changed: false,
        held: 0,
        abs_det: 0.0,
        task_error_before: f64::INFINITY,
        task_error_after: f64::INFINITY,
        error_after: Vector::repeat(f64::INFINITY),
        objective: 0.0,
        scale: 0.0,
        status: StepStatus::InvalidInput,
    }
}

/// The resolver's own step bound: `dq` scaled as a whole so that no `|dq_i|` exceeds `max`
/// (the limiter's [`crate::limits::scale_into`] with one bound for every joint); returns the
/// scale (1 when untouched, 0 when `dq` was not finite and has been zeroed).
#[inline]
fn limit_step<const N: usize>(dq: &mut Vector<N>, max: f64) -> f64 {
    crate::limits::scale_into(dq, &[max; N])
}

/// Damped least squares `Jᵀ (J Jᵀ + λ² I)⁻¹ e`: the fallback at singular configurations.
fn damped_least_squares<const N: usize, const M: usize>(j: &Matrix<M, N>, e: &Vector<M>, damping: f64) -> Vector<N> {
    let a = j * j.transpose() + Matrix::<M, M>::identity() * (damping * damping);
    match Factor::try_new(&a, 0.0) {
        Some(f) => j.transpose() * f.solve_vec(e),
        None => Vector::zeros(),
    }
}

/// Builds the output once `dq` is known: limits it, and measures the task error after it.
#[allow(clippy::too_many_arguments)]
#[inline]
fn finish<K, const N: usize, const M: usize>(
    kin: &K,
    config: &ResolverConfig,
    input: &StepInput<N, M>,
    target: &K::Target,
    mut dq: Vector<N>,
    task_error_before: f64,
    objective: f64,
    abs_det: f64,
    status: StepStatus,
) -> StepOutput<N, M>
where
    K: Kinematics<N, M> + ?Sized,
{
    let scale = limit_step(&mut dq, config.max_joint_step);
    let q_next = input.q + dq;
    let error_after = if config.measure_error_after { kin.error(&q_next, target) } else { Vector::repeat(f64::NAN) };
    let task_error_after = error_after.norm();
    StepOutput {
        dq,
        q_next,
        self_motion: Vector::zeros(),
        basis: None,
        basis_changed: false,
        held: 0,
        abs_det,
        task_error_before,
        task_error_after,
        error_after,
        objective,
        scale,
        status,
    }
}

/// The degenerate-configuration step (see the module docs).
#[allow(clippy::too_many_arguments)]
fn degenerate<K, const N: usize, const M: usize>(
    kin: &K,
    config: &ResolverConfig,
    input: &StepInput<N, M>,
    target: &K::Target,
    j: &Matrix<M, N>,
    objective: f64,
    abs_det: f64,
) -> StepOutput<N, M>
where
    K: Kinematics<N, M> + ?Sized,
{
    let e = -kin.error(&input.q, target);
    let dq = damped_least_squares(j, &e, config.damping);
    let before = kin.error(&(input.q + dq), target).norm();
    finish(kin, config, input, target, dq, before, objective, abs_det, StepStatus::Degenerate)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn limit_step_scales_uniformly() {
        let mut dq = Vector::<3>::new(0.4, -0.1, 0.0);
        let s = limit_step(&mut dq, 0.2);
        assert!((s - 0.5).abs() < 1e-15);
        assert!((dq - Vector::<3>::new(0.2, -0.05, 0.0)).norm() < 1e-15);
        let mut bad = Vector::<3>::new(f64::NAN, 0.0, 0.0);
        assert_eq!(limit_step(&mut bad, 0.2), 0.0);
        assert_eq!(bad, Vector::<3>::zeros());
    }

    #[test]
    fn damped_least_squares_is_bounded_at_a_singularity() {
        // Stretched arm: J has rank 1.
        let j = Matrix::<2, 3>::new(0.0, 0.0, 0.0, 1.0, 1.0, 1.0);
        let e = Vector::<2>::new(1.0, 0.0);
        let dq = damped_least_squares(&j, &e, 0.05);
        assert!(dq.iter().all(|v| v.is_finite()));
        assert!(dq.norm() <= e.norm() / (2.0 * 0.05) + 1e-12);
    }
}
