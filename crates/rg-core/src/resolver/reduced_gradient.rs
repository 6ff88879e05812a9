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
//!
//! # Bounds: a joint at its limit leaves the basis
//!
//! The method comes from optimisation: Wolfe's reduced gradient method (P. Wolfe, "Methods of
//! nonlinear programming", in *Recent Advances in Mathematical Programming*, 1963; generalised
//! by Abadie and Carpentier, 1969) splits the variables of a problem with bounds into *basic*
//! ones, solved for and strictly inside their bounds, *superbasic* ones, moved along the reduced
//! gradient, and *non-basic* ones, fixed at a bound. The paper's step uses the first two. Given
//! the box `l ≤ dq ≤ u` the joint limits allow this period ([`StepInput::bounds`]: position
//! limits and room to stop, from [`crate::limits::JointLimiter::step_box`]), the step is:
//!
//! 1. The step of eqs 10–15. Inside the box, it is the step: no bound is active, and the
//!    paper's scheme is unchanged, bit for bit.
//! 2. If the task's motion with a share `λ ∈ [0, 1]` of the self-motion (eq 13's second term)
//!    lies in the box, the self-motion gives way, as it did before: the limiter takes the
//!    largest share ([`crate::limits::JointLimiter::limit_task_first`]).
//! 3. Else the basic joint `q_h` furthest outside (at the share nearest 1) becomes non-basic,
//!    held at the face it crossed: `dq_h = u_h` (or `l_h`). It leaves the basis by the
//!    max-volume swap for the free joint `k` with the largest `|J_R[h, k]|`, which is
//!    `|det J_a'| / |det J_a|` (Cramer's rule), then the basis policy goes on as at every step.
//!    With `J_h dq_h` moved to the task side, `dp' = dp − J_h dq_h`, and `J_h` out of `J`, eqs
//!    10–15 are taken again over the joints free to move: `dq_b = α ∇H'` for the remaining free
//!    joints (eq 11), `dq_a = J_a⁻¹ dp' − J_R dq_b` (eq 12), the correction with the new `J_a`
//!    (eq 14).
//! 4. Repeat from 2, at most `N` times. When no basis among the joints free to move has
//!    `|det J_a| > min_abs_det`, fewer than `M` joints can move for the task: the task is
//!    infeasible within the bounds ([`StepStatus::Infeasible`]), and the step of 1 is taken,
//!    for the limiter to slow as a whole.
//!
//! **Leaving a bound.** Every step starts with no joint held. A non-basic joint moves again by
//! eq 11, `α ∇H'_h`: the reduced gradient's component is its bound's multiplier, and the joint
//! leaves the face exactly when that sign points inside (and a basic one when the task pulls it
//! inside); else the box holds it again.
//!
//! For the planar arm, whose limits bind the relative angles `θ_i = q_i − q_{i−1}`, holding
//! `θ_h` makes joint `h` move with joint `h − 1`: its column of `J` joins that joint's. That
//! changes the other column too, so the basis is then the best of all partitions of the new `J`
//! rather than a swap read off `J_R`. Velocity,
//! acceleration and jerk bounds are not held: a step that exceeds them is slowed as a whole by
//! the limiter, its direction kept (see [`crate::limits::step_box`] for why).
use super::holds::Holds;
use super::{degenerate, finish, Resolver, ResolverConfig, Start, StepInput, StepOutput, StepStatus};
use crate::basis::{self, Basis, BasisPolicy, Selection};
use crate::kinematics::Kinematics;
use crate::limits::StepBox;
use crate::linalg::Factor;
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
    const SIZES: () = assert!(M > 0 && N == M + R, "ReducedGradient<N, M, R> needs R = N − M");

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
    // Always: the step's own call must stay inline (its `Result` carries the factor, ~0.5 kB);
    // the bounded step's rounds call it too.
    #[inline(always)]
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

/// A step's joint displacement and what it is made of.
#[derive(Clone, Copy)]
struct Solved<const N: usize> {
    /// `dq`, the correction included (not yet bounded by `max_joint_step`).
    dq: Vector<N>,
    /// Its self-motion part (see [`StepOutput::self_motion`]).
    self_motion: Vector<N>,
    /// `|ẽ|` before the correction.
    e_tilde: f64,
    /// `|det J_a|`.
    abs_det: f64,
}

/// Eqs 10–12 and the correction (14–15) in the basis `chosen`, in the coordinates `y` of a set
/// of holds: `step(y)` is the joints' displacement (the holds' substitution `S y + c`), `motion(y)` the
/// same without the holds' offsets (both the identity without holds).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn solve<K, const N: usize, const M: usize, const R: usize>(
    kin: &K,
    cfg: &ResolverConfig,
    chosen: &Chosen<N, M, R>,
    grad: &Vector<N>,
    q: &Vector<N>,
    next: &K::Target,
    alpha: f64,
    step: impl Fn(&Vector<N>) -> Vector<N>,
    motion: impl Fn(&Vector<N>) -> Vector<N>,
) -> Solved<N>
where
    K: Kinematics<N, M> + ?Sized,
{
    let Chosen { basis: b, factor, j_r, a_dp, .. } = chosen;
    let order = b.order();
    let grad_a = Vector::<M>::from_fn(|i, _| grad[order[i]]);
    let grad_b = Vector::<R>::from_fn(|i, _| grad[order[M + i]]);

    let dq_b = reduced_gradient(j_r, &grad_a, &grad_b) * alpha;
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
    let e_tilde = kin.error(&(q + step(&scatter(&dq_a))), next);
    if cfg.correction {
        dq_a += correction(factor, &e_tilde);
    }
    Solved {
        dq: step(&scatter(&dq_a)),
        // The self-motion: eq 13's second term, `dq_b` and what eq 12 makes of it in `q_a`.
        self_motion: motion(&scatter(&-(j_r * dq_b))),
        e_tilde: e_tilde.norm(),
        abs_det: factor.abs_det(),
    }
}

impl<const N: usize, const M: usize, const R: usize> ReducedGradient<N, M, R> {
    /// Steps 2–4 of the module docs: the step again with joints held at the faces of `bounds`,
    /// which the unbounded step (`first`, whose `J_R` is `first_j_r`) leaves. Returns the step,
    /// the held joints and the status.
    #[allow(clippy::too_many_arguments)]
    fn bounded<K>(
        &mut self,
        kin: &K,
        j: &Matrix<M, N>,
        grad: &Vector<N>,
        dp: &Vector<M>,
        input: &StepInput<N, M>,
        next: &K::Target,
        bounds: &StepBox<N>,
        first: Solved<N>,
        first_j_r: &Matrix<M, R>,
    ) -> (Solved<N>, u32, StepStatus)
    where
        K: Kinematics<N, M> + ?Sized,
    {
        let cfg = self.config;
        let mut holds = Holds::<N>::none();
        let first_basis = self.basis;
        let mut last = first;
        let mut j_r = *first_j_r;
        for _ in 0..N {
            let Some(current) = self.basis else { break };
            // The self-motion may give way (the limiter's task-first share does it), not turn
            // back down `H`: what must fit is the task's motion with a share of it in [0, 1].
            let task = last.dq - last.self_motion;
            let (lo, hi) = bounds.shares(&task, &last.self_motion);
            if lo <= hi && lo <= 1.0 && hi >= 0.0 {
                break;
            }
            // The share nearest the whole self-motion among those closest to fitting: within the
            // shares' interval, or between its crossed ends; in [0, 1].
            let share = 1.0f64.max(lo.min(hi)).min(lo.max(hi)).clamp(0.0, 1.0);
            let at = task + last.self_motion * if share.is_finite() { share } else { 0.0 };
            let Some((i, relative)) = hold_outside(&mut holds, bounds, &at, &current) else { break };
            // A held joint leaves the basis by the swap that keeps `|det J_a|` largest, read off
            // `J_R`. A held relative angle also changes the column of the joint it moves with, so
            // `J_R` no longer tells: the basis policy's search of all partitions chooses (the
            // current `J_a` has a zero column).
            let free = current.free();
            if !relative {
                if let Some(b) = basis::leave(&current, i, |k| !holds.is_held(free[k]), |i, k| j_r[(i, k)]) {
                    self.basis = Some(b);
                }
            }
            let fold = holds.fold(bounds.coordinates);
            let dp_s = dp - j * fold.offset;
            let Ok(chosen) = self.choose(&fold.jacobian(j), &dp_s) else {
                // Fewer than `M` joints can move for the task: the unbounded step, which the
                // limiter slows as a whole (its direction kept), in its own basis.
                self.basis = first_basis;
                return (first, 0, StepStatus::Infeasible);
            };
            self.basis = Some(chosen.basis);
            j_r = chosen.j_r;
            let grad_s = fold.gradient(grad);
            last =
                solve(kin, &cfg, &chosen, &grad_s, &input.q, next, input.alpha, |y| fold.step(y), |y| fold.motion(y));
        }
        (last, holds.mask(), StepStatus::Ok)
    }
}

/// Hold the basic joint of `dq` furthest outside `bounds` at the face it crossed (see
/// [`ReducedGradient::bounded`]); its position in the basis and whether its relative angle is
/// held, `None` when no basic joint is outside.
fn hold_outside<const N: usize, const M: usize>(
    holds: &mut Holds<N>,
    bounds: &StepBox<N>,
    dq: &Vector<N>,
    basis: &Basis<N, M>,
) -> Option<(usize, bool)> {
    let (i, worst) = (0..M).filter_map(|i| bounds.excess(dq, basis.basic()[i]).map(|e| (i, e))).fold(
        None,
        |w: Option<(usize, crate::limits::Excess)>, (i, e)| {
            if w.is_some_and(|(_, w)| w.by >= e.by) {
                w
            } else {
                Some((i, e))
            }
        },
    )?;
    holds.add(&worst).then_some((i, worst.relative))
}

impl<const N: usize, const M: usize, const R: usize> Resolver<N, M> for ReducedGradient<N, M, R> {
    fn name(&self) -> &'static str {
        "rg"
    }

    /// RG holds a joint at the bounds' face ([`StepInput::bounds`]).
    fn reads_bounds(&self) -> bool {
        true
    }

    /// One RG iteration: basis, `J_R`, eqs 10–12, then the correction of eqs 14–15; with
    /// [`StepInput::bounds`], a step that leaves them is taken again with joints held at the
    /// bounds (see the module docs).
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
        let cfg = self.config;
        let Start { j, h, grad, dp } = start;
        let h = *h;
        let chosen = if grad.iter().all(|g| g.is_finite()) {
            self.choose(j, dp)
        } else {
            Err(basis::select(j, self.basis, cfg.basis, cfg.min_abs_det))
        };
        let had_basis = self.basis.is_some();
        // Read in place: moving the factor out of the `Result` is a ~0.5 kB copy.
        let chosen = match &chosen {
            Ok(c) => c,
            Err(sel) => {
                let mut out = degenerate(kin, &cfg, input, next, j, h, sel.abs_det);
                out.basis = Some(sel.basis);
                out.basis_changed = sel.changed && had_basis;
                self.basis = Some(sel.basis);
                return out;
            }
        };
        let mut solved = solve(kin, &cfg, chosen, grad, &input.q, next, input.alpha, |y| *y, |y| *y);
        let (mut held, mut status, mut changed) = (0, StepStatus::Ok, chosen.changed);
        self.basis = Some(chosen.basis);
        if let Some(bounds) = &input.bounds {
            if !bounds.contains(&solved.dq) {
                let start = self.basis;
                (solved, held, status) = self.bounded(kin, j, grad, dp, input, next, bounds, solved, &chosen.j_r);
                changed |= self.basis != start;
            }
        }
        let mut out = finish(kin, &cfg, input, next, solved.dq, solved.e_tilde, h, solved.abs_det, status);
        out.self_motion = solved.self_motion * out.scale;
        out.basis = self.basis;
        out.basis_changed = changed && had_basis;
        out.held = held;
        out
    }

    fn reset(&mut self) {
        self.basis = self.initial;
        self.pivots = core::array::from_fn(|i| i);
    }
}
