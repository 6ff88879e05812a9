//! The Reduced Gradient resolver (section 3, eqs 10–15).
//!
//! With the basis `q = (q_a, q_b)` and `J = (J_a, J_b)`:
//! * `J_R = J_a⁻¹ J_b` (eq 13's only key matrix),
//! * reduced gradient `∇H' = ∇_b H − J_Rᵀ ∇_a H` (eq 10),
//! * free joints `dq_b = α ∇H'` (eq 11 with a step size, as the paper's closing remark allows),
//! * basic joints `dq_a = J_a⁻¹ dp − J_R dq_b` (eq 12),
//! * correction `dq̃_a = −J_a⁻¹ ẽ`, `ẽ = f(q + dq) − p^{k+1}` (eq 14), giving eq 15.
//!
//! No pseudo-inverse and no `N×N` projector: one `M×M` factorisation per step.
use super::{degenerate, finish, inputs_finite, invalid, Resolver, ResolverConfig, StepInput, StepOutput, StepStatus};
use crate::basis::{self, Basis};
use crate::kinematics::Kinematics;
use crate::linalg::Factor;
use crate::objective::Objective;
use crate::{Matrix, Vector};

/// The RG resolver for `N` joints, `M` task coordinates and `R = N − M` free joints.
#[derive(Debug, Clone, Copy)]
pub struct ReducedGradient<const N: usize, const M: usize, const R: usize> {
    /// Settings.
    pub config: ResolverConfig,
    basis: Option<Basis<N, M>>,
    initial: Option<Basis<N, M>>,
}

impl<const N: usize, const M: usize, const R: usize> ReducedGradient<N, M, R> {
    const SIZES: () = assert!(M > 0 && R > 0 && N == M + R, "ReducedGradient<N, M, R> needs R = N − M ≥ 1");

    /// A resolver with no basis chosen yet (the first step picks the best).
    pub fn new(config: ResolverConfig) -> Self {
        #[allow(clippy::let_unit_value)]
        let () = Self::SIZES;
        Self { config, basis: None, initial: None }
    }

    /// Start from this basis instead of the best one (e.g. the paper's `(q_1, q_4)` in fig 6,
    /// where four partitions tie).
    pub fn with_initial_basis(mut self, basis: Basis<N, M>) -> Self {
        self.basis = Some(basis);
        self.initial = Some(basis);
        self
    }

    /// The basis of the last step.
    pub fn basis(&self) -> Option<Basis<N, M>> {
        self.basis
    }
}

/// `J_R = J_a⁻¹ J_b` (eq 13).
#[inline]
pub fn j_r<const M: usize, const R: usize>(j_a: &Factor<M>, j_b: &Matrix<M, R>) -> Matrix<M, R> {
    j_a.solve(j_b)
}

/// `∇_{q_b} H' = ∇_b H − J_Rᵀ ∇_a H` (eq 10).
#[inline]
pub fn reduced_gradient<const M: usize, const R: usize>(
    j_r: &Matrix<M, R>,
    grad_a: &Vector<M>,
    grad_b: &Vector<R>,
) -> Vector<R> {
    grad_b - j_r.tr_mul(grad_a)
}

/// `dq̃_a = −J_a⁻¹ ẽ` (eq 14).
#[inline]
pub fn correction<const M: usize>(j_a: &Factor<M>, expected_error: &Vector<M>) -> Vector<M> {
    -j_a.solve_vec(expected_error)
}

impl<const N: usize, const M: usize, const R: usize> Resolver<N, M> for ReducedGradient<N, M, R> {
    fn name(&self) -> &'static str {
        "rg"
    }

    /// One RG iteration: basis, `J_R`, eqs 10–12, then the correction of eqs 14–15.
    fn step<K, O>(&mut self, kin: &K, objective: &O, input: &StepInput<N, M>) -> StepOutput<N, M>
    where
        K: Kinematics<N, M> + ?Sized,
        O: Objective<N> + ?Sized,
    {
        if !inputs_finite(input) {
            return invalid(input);
        }
        let cfg = self.config;
        let (p, j) = kin.task_jacobian(&input.q);
        let (h, grad) = objective.value_gradient(&input.q);
        let sel = basis::select(&j, self.basis, cfg.basis, cfg.min_abs_det);
        let factor = match Factor::try_new(&sel.basis.j_a(&j), cfg.min_abs_det) {
            Some(f) if grad.iter().all(|g| g.is_finite()) => f,
            _ => {
                let mut out = degenerate(kin, &cfg, input, &p, &j, h, sel.abs_det);
                out.basis = Some(sel.basis);
                out.basis_changed = sel.changed && self.basis.is_some();
                self.basis = Some(sel.basis);
                return out;
            }
        };
        let b = sel.basis;
        let order = b.order();
        let grad_a = Vector::<M>::from_fn(|i, _| grad[order[i]]);
        let grad_b = Vector::<R>::from_fn(|i, _| grad[order[M + i]]);

        let j_r = j_r(&factor, &b.j_b::<R>(&j));
        let dq_b = reduced_gradient(&j_r, &grad_a, &grad_b) * input.alpha;
        let dp = kin.task_delta(&input.p_current, &input.p_next);
        let mut dq_a = factor.solve_vec(&dp) - j_r * dq_b;

        let scatter = |dq_a: &Vector<M>| {
            let mut dq = Vector::<N>::zeros();
            for i in 0..M {
                dq[order[i]] = dq_a[i];
            }
            for i in 0..R {
                dq[order[M + i]] = dq_b[i];
            }
            dq
        };
        let q_tilde = input.q + scatter(&dq_a);
        let e_tilde = kin.task_delta(&input.p_next, &kin.task(&q_tilde));
        if cfg.correction {
            dq_a += correction(&factor, &e_tilde);
        }
        let mut out = finish(kin, &cfg, input, scatter(&dq_a), e_tilde.norm(), h, sel.abs_det, StepStatus::Ok);
        out.basis = Some(b);
        out.basis_changed = sel.changed && self.basis.is_some();
        self.basis = Some(b);
        out
    }

    fn reset(&mut self) {
        self.basis = self.initial;
    }
}
