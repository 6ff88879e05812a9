//! The resolver a scenario runs, chosen at start-up: the one dispatch over [`Method`].
use core::fmt::Debug;
use rg_core::snapshot::{Reader, Snapshot, SnapshotError, Words};

use rg_core::basis::Basis;
use rg_core::kinematics::Kinematics;
use rg_core::resolver::{
    ProjectedGradient, PseudoInverse, ReducedGradient, Resolver, ResolverConfig, Start, StepInput, StepOutput,
};

use crate::scenario::Method;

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
