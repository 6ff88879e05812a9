//! The plain pseudo-inverse resolver "PS": `dq = J⁺ dp`, the minimum-norm displacement, no
//! optimisation and no correction (the paper's comparison curve in figs 2–3).
use super::pinv::{Pinv, PinvMethod};
use super::{degenerate, finish, Resolver, ResolverConfig, Start, StepInput, StepOutput, StepStatus};
use crate::kinematics::Kinematics;

/// The PS resolver. The objective is only evaluated (reported), never followed.
#[derive(Debug, Clone, Copy)]
pub struct PseudoInverse<const N: usize, const M: usize> {
    /// Settings (only `min_abs_det`, `damping` and `max_joint_step` apply).
    pub config: ResolverConfig,
    /// How `J⁺` is obtained.
    pub pinv: PinvMethod<N, M>,
}

impl<const N: usize, const M: usize> PseudoInverse<N, M> {
    /// PS with `J⁺ = Jᵀ (J Jᵀ)⁻¹`.
    pub fn new(config: ResolverConfig) -> Self {
        Self { config, pinv: PinvMethod::NormalEquations }
    }
}

/// PseudoInverse keeps nothing from step to step: an empty snapshot.
impl<const N: usize, const M: usize> crate::snapshot::Snapshot for PseudoInverse<N, M> {
    fn save(&self, _: &mut crate::snapshot::Words<'_>) {}
    fn restore(&mut self, _: &mut crate::snapshot::Reader<'_>) -> Result<(), crate::snapshot::SnapshotError> {
        Ok(())
    }
}

impl<const N: usize, const M: usize> Resolver<N, M> for PseudoInverse<N, M> {
    fn name(&self) -> &'static str {
        "ps"
    }

    /// No gradient: PS does not optimise.
    fn reads_gradient(&self) -> bool {
        false
    }

    /// `dq = J⁺ dp` (eq 6 without its null-space term).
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
        let Start { j, h, dp, .. } = *start;
        let (pinv, manip) = Pinv::try_new(&self.pinv, &j, cfg.min_abs_det);
        let Some(pinv) = pinv else {
            return degenerate(kin, &cfg, input, next, &j, h, manip);
        };
        let dq = pinv.apply(&dp);
        let before = kin.error(&(input.q + dq), next).norm();
        finish(kin, &cfg, input, next, dq, before, h, manip, StepStatus::Ok)
    }

    fn reset(&mut self) {}
}
