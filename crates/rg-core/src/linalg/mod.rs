//! Small `M×M` solves on the stack, chosen by size at compile time.
//!
//! nalgebra's generic LU costs ~30 ns on a 2×2 where the closed form costs ~3 ns, enough to make
//! RG slower than PG. So [`Factor`] uses the closed-form inverse for `M ≤ 3`
//! ([`closed_form`]) and a fixed-size partially pivoted LU ([`lu::SmallLu`]) above;
//! symmetric positive definite Gram matrices `J Jᵀ` use [`cholesky::SmallCholesky`] above `M = 3`. The `match`
//! on `M` is on a constant and folds away.
use crate::{Matrix, Vector};

pub mod cholesky;
pub mod closed_form;
pub mod lu;

pub use cholesky::SmallCholesky;
pub use lu::SmallLu;

/// A factorisation of a square matrix `A`, ready to solve `A x = b`.
#[derive(Debug, Clone, Copy)]
pub enum Factor<const M: usize> {
    /// Explicit inverse (closed form, `M ≤ 3`) and the determinant.
    Inverse(Matrix<M, M>, f64),
    /// Pivoted LU (`M > 3`).
    Lu(SmallLu<M>),
}

impl<const M: usize> Factor<M> {
    /// Factor `a`; `None` when it is singular (`|det| ≤ min_abs_det`) or not finite.
    #[inline]
    pub fn try_new(a: &Matrix<M, M>, min_abs_det: f64) -> Option<Self> {
        let f = match M {
            1..=3 => {
                let (inv, det) = closed_form::try_inverse(a)?;
                Factor::Inverse(inv, det)
            }
            _ => Factor::Lu(SmallLu::try_new(a)?),
        };
        let d = f.abs_det();
        (d.is_finite() && d > min_abs_det).then_some(f)
    }

    /// [`Factor::try_new`] of the matrix made of the columns `columns` of `a` (RG's `J_a`: read
    /// straight from `J` when the LU takes it, not gathered first), trying the row order in
    /// `hint` first (see [`SmallLu::try_new_ordered`]) and leaving the order used in it. Closed
    /// forms ignore the hint.
    #[inline]
    pub fn try_new_hinted<const N: usize>(
        a: &Matrix<M, N>,
        columns: &[usize; M],
        min_abs_det: f64,
        hint: &mut [usize; M],
    ) -> Option<Self> {
        if columns.iter().any(|&c| c >= N) {
            return None;
        }
        let gathered = || self::columns(a, columns);
        if M <= 3 {
            return Self::try_new(&gathered(), min_abs_det);
        }
        let lu = match SmallLu::try_new_ordered_columns(a, columns, hint) {
            Some(lu) => lu,
            None => SmallLu::try_new(&gathered())?,
        };
        *hint = *lu.order();
        let d = lu.abs_det();
        (d.is_finite() && d > min_abs_det).then_some(Factor::Lu(lu))
    }

    /// `|det A|` (cheaper than [`Factor::det`] for an LU: no permutation sign).
    #[inline]
    pub fn abs_det(&self) -> f64 {
        match self {
            Factor::Inverse(_, d) => d.abs(),
            Factor::Lu(lu) => lu.abs_det(),
        }
    }

    /// `det A`.
    #[inline]
    pub fn det(&self) -> f64 {
        match self {
            Factor::Inverse(_, d) => *d,
            Factor::Lu(lu) => lu.det(),
        }
    }

    /// `A⁻¹ B` for a block of `K` right-hand sides.
    #[inline]
    pub fn solve<const K: usize>(&self, b: &Matrix<M, K>) -> Matrix<M, K> {
        match self {
            Factor::Inverse(inv, _) => inv * b,
            Factor::Lu(lu) => lu.solve(b),
        }
    }

    /// `(A⁻¹ B, A⁻¹ v)` in one pass.
    #[inline]
    pub fn solve_with<const K: usize>(&self, b: &Matrix<M, K>, v: &Vector<M>) -> (Matrix<M, K>, Vector<M>) {
        match self {
            Factor::Inverse(inv, _) => (inv * b, inv * v),
            Factor::Lu(lu) => {
                let (x, y) = lu.solve_with(b, &core::array::from_fn(|i| v[i]));
                (x, Vector::<M>::from_column_slice(&y))
            }
        }
    }

    /// `A⁻¹ b`.
    #[inline]
    pub fn solve_vec(&self, b: &Vector<M>) -> Vector<M> {
        match self {
            Factor::Inverse(inv, _) => inv * b,
            Factor::Lu(lu) => lu.solve_array(&core::array::from_fn(|i| b[i])).into(),
        }
    }
}

/// The `M×K` matrix of the columns `columns` of `a`, in that order (RG's `J_a` and `J_b` of a
/// basis); indexing panics on a column not below `N`, so callers check their indices first.
#[inline]
pub fn columns<const M: usize, const N: usize, const K: usize>(a: &Matrix<M, N>, columns: &[usize; K]) -> Matrix<M, K> {
    Matrix::<M, K>::from_fn(|r, c| a[(r, columns[c])])
}

/// `|det A|`: closed form for `M ≤ 3`, pivoted elimination above (no permutation sign).
#[inline]
pub fn abs_det<const M: usize>(a: &Matrix<M, M>) -> f64 {
    match M {
        1..=3 => closed_form::det(a).abs(),
        _ => SmallLu::try_new(a).map_or(0.0, |lu| lu.abs_det()),
    }
}

/// `det A`: closed form for `M ≤ 3`, pivoted elimination above.
#[inline]
pub fn det<const M: usize>(a: &Matrix<M, M>) -> f64 {
    match M {
        1..=3 => closed_form::det(a),
        _ => SmallLu::try_new(a).map_or(0.0, |lu| lu.det()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample<const M: usize>(seed: f64) -> Matrix<M, M> {
        Matrix::<M, M>::from_fn(|i, j| ((i * 7 + j * 3) as f64 + seed).sin() + if i == j { 2.0 } else { 0.0 })
    }

    fn check<const M: usize>(reference_det: impl Fn(&Matrix<M, M>) -> f64) {
        let a = sample::<M>(0.3);
        let f = Factor::try_new(&a, 1e-12).expect("regular");
        let b = Matrix::<M, 2>::from_fn(|i, j| (i + 2 * j) as f64 - 1.5);
        let x = f.solve(&b);
        assert!((a * x - b).norm() < 1e-12, "M = {M}");
        let reference = reference_det(&a);
        assert!((f.det() - reference).abs() < 1e-12 * reference.abs().max(1.0), "M = {M}");
        assert!((det(&a) - reference).abs() < 1e-12 * reference.abs().max(1.0));
    }

    #[test]
    fn every_size_solves() {
        check::<1>(|a| a.determinant());
        check::<2>(|a| a.determinant());
        check::<3>(|a| a.determinant());
        check::<4>(|a| a.determinant());
        check::<6>(|a| a.determinant());
    }

    #[test]
    fn singular_is_none() {
        let a = Matrix::<2, 2>::new(1.0, 2.0, 2.0, 4.0);
        assert!(Factor::try_new(&a, 1e-12).is_none());
        let a = Matrix::<6, 6>::zeros();
        assert!(Factor::try_new(&a, 1e-12).is_none());
        let a = Matrix::<2, 2>::new(f64::NAN, 0.0, 0.0, 1.0);
        assert!(Factor::try_new(&a, 1e-12).is_none());
    }
}
