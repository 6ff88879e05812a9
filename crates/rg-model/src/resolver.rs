//! The resolver a scenario runs, chosen at start-up: the one dispatch over [`Method`].
use core::fmt::Debug;
use rg_core::snapshot::{Reader, Snapshot, SnapshotError, Words};

use rg_core::basis::Basis;
use rg_core::kinematics::Kinematics;
use rg_core::resolver::{
    ProjectedGradient, PseudoInverse, ReducedGradient, Resolver, ResolverConfig, Start, StepInput, StepOutput,
};

use crate::settings::Method;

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
    fn reads_bounds(&self) -> bool {
        match self {
            AnyResolver::Rg(r) => r.reads_bounds(),
            AnyResolver::Pg(r) => r.reads_bounds(),
            AnyResolver::Ps(r) => r.reads_bounds(),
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
        let (word, state): (u64, &dyn Snapshot) = match self {
            AnyResolver::Rg(r) => (0, r),
            AnyResolver::Pg(r) => (1, r),
            AnyResolver::Ps(r) => (2, r),
        };
        w.put(word);
        state.save(w);
    }

    fn restore(&mut self, r: &mut Reader<'_>) -> Result<(), SnapshotError> {
        let (word, state): (u64, &mut dyn Snapshot) = match self {
            AnyResolver::Rg(s) => (0, s),
            AnyResolver::Pg(s) => (1, s),
            AnyResolver::Ps(s) => (2, s),
        };
        if r.take()? != word {
            return Err(SnapshotError::Invalid);
        }
        state.restore(r)
    }
}
