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
use super::{
    degenerate, finish, inputs_finite, invalid, jacobian_for, Resolver, ResolverConfig, StepInput, StepOutput,
    StepStatus,
};
use crate::basis::{self, Basis, BasisPolicy, Selection};
use crate::chain::Frames;
use crate::kinematics::Kinematics;
use crate::linalg::Factor;
use crate::objective::Objective;
use crate::snapshot::{Reader, Snapshot, SnapshotError, Words};
use crate::{Matrix, Vector};

/// The RG resolver for `N` joints, `M` task coordinates and `R = N − M` free joints.
#[derive(Debug, Clone, Copy)]
pub struct ReducedGradient<const N: usize, const M: usize, const R: usize> {
    /// Settings.
    pub config: ResolverConfig,
    basis: Option<Basis<N, M>>,
    initial: Option<Basis<N, M>>,
    /// Row order of the last `J_a` factor, tried first next time.
    pivots: [usize; M],
}

impl<const N: usize, const M: usize, const R: usize> ReducedGradient<N, M, R> {
    const SIZES: () = assert!(M > 0 && R > 0 && N == M + R, "ReducedGradient<N, M, R> needs R = N − M ≥ 1");

    /// A resolver with no basis chosen yet (the first step picks the best).
    pub fn new(config: ResolverConfig) -> Self {
        #[allow(clippy::let_unit_value)]
        let () = Self::SIZES;
        Self { config, basis: None, initial: None, pivots: core::array::from_fn(|i| i) }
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

/// What changes from step to step: the basis, the initial one (a reset returns to it) and the
/// pivot order of the last `J_a` factor.
impl<const N: usize, const M: usize, const R: usize> Snapshot for ReducedGradient<N, M, R> {
    fn save(&self, w: &mut Words<'_>) {
        w.put_option(self.basis.as_ref(), |w, b| b.save(w));
        w.put_option(self.initial.as_ref(), |w, b| b.save(w));
        for &p in &self.pivots {
            w.put(p as u64);
        }
    }

    fn restore(&mut self, r: &mut Reader<'_>) -> Result<(), SnapshotError> {
        self.basis = r.take_option(Basis::take)?;
        self.initial = r.take_option(Basis::take)?;
        let mut seen = [false; M];
        for p in self.pivots.iter_mut() {
            *p = r.take_below(M)?;
            if core::mem::replace(&mut seen[*p], true) {
                return Err(SnapshotError::Invalid); // not a permutation
            }
        }
        Ok(())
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

/// The basis of a step, factored: `J_a`'s factor and `J_R` computed once and shared by the
/// max-volume check, eqs 10–12 and the correction.
struct Chosen<const N: usize, const M: usize, const R: usize> {
    basis: Basis<N, M>,
    factor: Factor<M>,
    j_r: Matrix<M, R>,
    /// `J_a⁻¹ dp`, the first term of eq 12.
    a_dp: Vector<M>,
    changed: bool,
}

impl<const N: usize, const M: usize, const R: usize> Chosen<N, M, R> {
    /// Factor `basis` at `j` and solve for `J_R` and `J_a⁻¹ dp` in one pass; `None` when its
    /// `|det J_a|` is not above `min_abs_det`.
    #[inline]
    fn try_new(
        basis: Basis<N, M>,
        j: &Matrix<M, N>,
        dp: &Vector<M>,
        min_abs_det: f64,
        changed: bool,
        pivots: &mut [usize; M],
    ) -> Option<Self> {
        let basic: [usize; M] = core::array::from_fn(|i| basis.order()[i]);
        let factor = Factor::try_new_hinted(j, &basic, min_abs_det, pivots)?;
        let (j_r, a_dp) = factor.solve_with(&basis.j_b::<R>(j), dp);
        Some(Self { basis, factor, j_r, a_dp, changed })
    }
}

impl<const N: usize, const M: usize, const R: usize> ReducedGradient<N, M, R> {
    /// The basis for `j` (see [`BasisPolicy`]), factored; `Err` with the selection when even the
    /// best basis is degenerate.
    ///
    /// With a current basis, every policy factors it once: `MaxVolume` and `Exhaustive` read
    /// their exchange off the `J_R` the step needs anyway ([`basis::best_exchange`]), and only
    /// an exchange (rare) costs a second factor. The exchange sizes are
    /// [`BasisPolicy::exchange_size`]'s, written as constants so that max-volume's search is
    /// only its single swaps.
    #[inline]
    fn choose(&mut self, j: &Matrix<M, N>, dp: &Vector<M>) -> Result<Chosen<N, M, R>, Selection<N, M>> {
        let cfg = self.config;
        if let Some(cur) = self.basis {
            if let Some(kept) = Chosen::try_new(cur, j, dp, cfg.min_abs_det, false, &mut self.pivots) {
                let exchange = match cfg.basis {
                    BasisPolicy::Fixed => None,
                    BasisPolicy::MaxVolume { hysteresis } => {
                        basis::best_exchange(&cur, hysteresis, 1, |i, k| kept.j_r[(i, k)])
                    }
                    BasisPolicy::Exhaustive { hysteresis } => {
                        // A copy: lending `kept` to the larger exchanges' search would keep it
                        // in memory, and returning it would then be a copy of all of it.
                        let j_r = kept.j_r;
                        basis::best_exchange(&cur, hysteresis, M.min(R), |i, k| j_r[(i, k)])
                    }
                };
                if let Some(swapped) =
                    exchange.and_then(|(b, _)| Chosen::try_new(b, j, dp, cfg.min_abs_det, true, &mut self.pivots))
                {
                    return Ok(swapped);
                }
                return Ok(kept);
            }
        }
        let sel = basis::select(j, self.basis, cfg.basis, cfg.min_abs_det);
        Chosen::try_new(sel.basis, j, dp, cfg.min_abs_det, sel.changed, &mut self.pivots).ok_or(sel)
    }
}

impl<const N: usize, const M: usize, const R: usize> Resolver<N, M> for ReducedGradient<N, M, R> {
    fn name(&self) -> &'static str {
        "rg"
    }

    /// One RG iteration: basis, `J_R`, eqs 10–12, then the correction of eqs 14–15.
    fn step_prepared<K, O>(
        &mut self,
        kin: &K,
        objective: &O,
        input: &StepInput<N, M>,
        current: &K::Target,
        next: &K::Target,
        at_q: Option<&Frames<N>>,
    ) -> StepOutput<N, M>
    where
        K: Kinematics<N, M> + ?Sized,
        O: Objective<N> + ?Sized,
    {
        if !inputs_finite(input) {
            return invalid(input);
        }
        let cfg = self.config;
        let (j, frames) = jacobian_for(kin, objective, &input.q, at_q);
        let (h, grad) = objective.value_gradient_in(&input.q, frames.as_ref());
        let dp = kin.target_delta(current, next);
        let chosen = if grad.iter().all(|g| g.is_finite()) {
            self.choose(&j, &dp)
        } else {
            Err(basis::select(&j, self.basis, cfg.basis, cfg.min_abs_det))
        };
        let had_basis = self.basis.is_some();
        // Read in place: moving the factor out of the `Result` is a ~0.5 kB copy.
        let Chosen { basis: b, factor, j_r, a_dp, changed } = match &chosen {
            Ok(c) => c,
            Err(sel) => {
                let mut out = degenerate(kin, &cfg, input, next, &j, h, sel.abs_det);
                out.basis = Some(sel.basis);
                out.basis_changed = sel.changed && had_basis;
                self.basis = Some(sel.basis);
                return out;
            }
        };
        let order = b.order();
        let grad_a = Vector::<M>::from_fn(|i, _| grad[order[i]]);
        let grad_b = Vector::<R>::from_fn(|i, _| grad[order[M + i]]);

        let dq_b = reduced_gradient(j_r, &grad_a, &grad_b) * input.alpha;
        let mut dq_a = a_dp - j_r * dq_b;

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
        let e_tilde = kin.error(&(input.q + scatter(&dq_a)), next);
        if cfg.correction {
            dq_a += correction(factor, &e_tilde);
        }
        let abs_det = factor.abs_det();
        let mut out = finish(kin, &cfg, input, next, scatter(&dq_a), e_tilde.norm(), h, abs_det, StepStatus::Ok);
        // The self-motion: eq 13's second term, `dq_b` and what eq 12 makes of it in `q_a`.
        out.self_motion = scatter(&-(j_r * dq_b)) * out.scale;
        out.basis = Some(*b);
        out.basis_changed = *changed && had_basis;
        self.basis = Some(*b);
        out
    }

    fn reset(&mut self) {
        self.basis = self.initial;
        self.pivots = core::array::from_fn(|i| i);
    }
}
