//! The Projected Gradient resolver (eq 6), the classical baseline.
//!
//! `dq = J⁺ dp + α (I − J⁺J) ∇H`, evaluated as `J⁺ (dp − α J ∇H) + α ∇H` so that neither the
//! `N×N` projector nor, with [`PinvMethod::NormalEquations`], `J⁺` itself is formed. With the
//! correction on (the default), `−J⁺ ẽ` with `ẽ = f(q + dq) − p^{k+1}` is added, the analogue of
//! RG's eq 14.
use super::pinv::{Pinv, PinvMethod};
use super::{degenerate, finish, Resolver, ResolverConfig, Start, StepInput, StepOutput, StepStatus};
use crate::kinematics::Kinematics;

/// The PG resolver.
#[derive(Debug, Clone, Copy)]
pub struct ProjectedGradient<const N: usize, const M: usize> {
    /// Settings (the basis policy is unused).
    pub config: ResolverConfig,
    /// How `J⁺` is obtained.
    pub pinv: PinvMethod<N, M>,
}

impl<const N: usize, const M: usize> ProjectedGradient<N, M> {
    /// PG with `J⁺ = Jᵀ (J Jᵀ)⁻¹`.
    pub fn new(config: ResolverConfig) -> Self {
        Self { config, pinv: PinvMethod::NormalEquations }
    }
}

/// ProjectedGradient keeps nothing from step to step: an empty snapshot.
impl<const N: usize, const M: usize> crate::snapshot::Snapshot for ProjectedGradient<N, M> {
    fn save(&self, _: &mut crate::snapshot::Words<'_>) {}
    fn restore(&mut self, _: &mut crate::snapshot::Reader<'_>) -> Result<(), crate::snapshot::SnapshotError> {
        Ok(())
    }
}

impl<const N: usize, const M: usize> Resolver<N, M> for ProjectedGradient<N, M> {
    fn name(&self) -> &'static str {
        "pg"
    }

    /// One PG iteration (eq 6).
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
        let Start { j, h, grad, dp } = *start;
        let (pinv, manip) = Pinv::try_new(&self.pinv, &j, cfg.min_abs_det);
        let Some(pinv) = pinv.filter(|_| grad.iter().all(|g| g.is_finite())) else {
            return degenerate(kin, &cfg, input, next, &j, h, manip);
        };
        let g = grad * input.alpha;
        let mut dq = pinv.apply(&(dp - j * g)) + g;
        let e_tilde = kin.error(&(input.q + dq), next);
        if cfg.correction {
            dq -= pinv.apply(&e_tilde);
        }
        let mut out = finish(kin, &cfg, input, next, dq, e_tilde.norm(), h, manip, StepStatus::Ok);
        // Eq 6's second term, the gradient projected into the null space of J.
        out.self_motion = (g - pinv.apply(&(j * g))) * out.scale;
        out
    }

    fn reset(&mut self) {}
}
