//! Applying `J⁺` without forming the `N×N` projector, shared by PG and PS.
use crate::linalg::{Factor, SmallCholesky};
use crate::{Matrix, Vector};

/// How `J⁺` is computed.
#[derive(Debug, Clone, Copy)]
pub enum PinvMethod<const N: usize, const M: usize> {
    /// `J⁺ = Jᵀ (J Jᵀ)⁻¹`, the `M×M` `J Jᵀ` inverted in closed form (`M ≤ 3`) or factored by
    /// Cholesky (`M > 3`); full row rank assumed (section 2).
    NormalEquations,
    /// A caller-supplied full pseudo-inverse, e.g. [`SvdPseudoInverse`] (the general,
    /// slower route the paper mentions).
    Explicit(fn(&Matrix<M, N>) -> Option<Matrix<N, M>>),
}

impl<const N: usize, const M: usize> PinvMethod<N, M> {
    /// `J⁺` through nalgebra's SVD.
    pub fn svd() -> Self
    where
        Matrix<M, N>: SvdPseudoInverse<N, M>,
    {
        PinvMethod::Explicit(|j| j.svd_pseudo_inverse())
    }
}

/// `J⁺` by nalgebra's SVD (singular values below `1e-12` count as zero), on the stack.
///
/// Implemented for the task sizes `M ∈ {2, 3, 6}` and `M < N ≤ 8`: nalgebra's SVD needs
/// type-level dimension bounds that generic code cannot state briefly.
pub trait SvdPseudoInverse<const N: usize, const M: usize> {
    /// The Moore–Penrose pseudo-inverse; `None` if the SVD does not converge.
    fn svd_pseudo_inverse(&self) -> Option<Matrix<N, M>>;
}

macro_rules! svd_sizes {
    ($m:literal: $($n:literal)*) => {$(
        impl SvdPseudoInverse<$n, $m> for Matrix<$m, $n> {
            fn svd_pseudo_inverse(&self) -> Option<Matrix<$n, $m>> {
                let svd = nalgebra::linalg::SVD::try_new(*self, true, true, 1e-15, 200)?;
                svd.pseudo_inverse(1e-12).ok()
            }
        }
    )*};
}
svd_sizes!(2: 3 4 5 6 7 8);
svd_sizes!(3: 4 5 6 7 8);
svd_sizes!(6: 7 8);

/// A ready-to-apply `J⁺` at one configuration.
pub(crate) enum Pinv<const N: usize, const M: usize> {
    Normal { jt: Matrix<N, M>, jjt: Gram<M> },
    Explicit(Matrix<N, M>),
}

/// A factor of `J Jᵀ`.
pub(crate) enum Gram<const M: usize> {
    Closed(Factor<M>),
    Cholesky(SmallCholesky<M>),
}

impl<const M: usize> Gram<M> {
    /// The factor and `√det(J Jᵀ)`; `None` when `J Jᵀ` is singular or not finite.
    fn try_new(jjt: &Matrix<M, M>) -> Option<(Self, f64)> {
        if M <= 3 {
            let f = Factor::try_new(jjt, 0.0)?;
            Some((Gram::Closed(f), crate::math::sqrt(f.det().max(0.0))))
        } else {
            let c = SmallCholesky::try_new(jjt)?;
            Some((Gram::Cholesky(c), c.sqrt_det()))
        }
    }

    #[inline]
    fn solve_vec(&self, x: &Vector<M>) -> Vector<M> {
        match self {
            Gram::Closed(f) => f.solve_vec(x),
            Gram::Cholesky(c) => c.solve(x),
        }
    }
}

impl<const N: usize, const M: usize> Pinv<N, M> {
    /// `J⁺` at `j`, with `√det(J Jᵀ)`; `None` when that is not above `min_abs_det` (degenerate).
    pub(crate) fn try_new(method: &PinvMethod<N, M>, j: &Matrix<M, N>, min_abs_det: f64) -> (Option<Self>, f64) {
        let jt = j.transpose();
        let jjt = j * jt;
        let (gram, manip) = match Gram::try_new(&jjt) {
            Some((g, m)) if m.is_finite() => (Some(g), m),
            _ => (None, 0.0),
        };
        let (Some(gram), true) = (gram, manip > min_abs_det) else { return (None, manip) };
        let pinv = match method {
            PinvMethod::NormalEquations => Some(Pinv::Normal { jt, jjt: gram }),
            PinvMethod::Explicit(f) => f(j).filter(|p| p.iter().all(|v| v.is_finite())).map(Pinv::Explicit),
        };
        (pinv, manip)
    }

    /// `J⁺ x`.
    #[inline]
    pub(crate) fn apply(&self, x: &Vector<M>) -> Vector<N> {
        match self {
            Pinv::Normal { jt, jjt } => jt * jjt.solve_vec(x),
            Pinv::Explicit(p) => p * x,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_methods_agree() {
        let j = Matrix::<2, 4>::new(0.1, -0.5, 0.9, 0.3, 1.0, 0.2, -0.4, 0.8);
        let x = Vector::<2>::new(0.3, -0.7);
        let (a, _) = Pinv::try_new(&PinvMethod::NormalEquations, &j, 1e-9);
        let (b, _) = Pinv::try_new(&PinvMethod::<4, 2>::svd(), &j, 1e-9);
        let (a, b) = (a.expect("regular"), b.expect("regular"));
        assert!((a.apply(&x) - b.apply(&x)).norm() < 1e-12);
        assert!((j * a.apply(&x) - x).norm() < 1e-12);
    }
}
