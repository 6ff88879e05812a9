//! Fixed-size Cholesky decomposition `A = L Lᵀ` of a symmetric positive definite matrix, on the
//! stack: the factor of PG's and PS's `J Jᵀ` (`M > 3`).
//!
//! Like [`super::lu`], the factor lives in plain row arrays so the loops have constant bounds.
//! No pivoting is needed (positive definiteness bounds every entry of `L` by `√max A[i][i]`),
//! and `√det A = Π L[i][i]` comes for free: for `J Jᵀ` that is the manipulability `√det(J Jᵀ)`.
// Index loops mirror the textbook recurrences (and keep constant bounds for the optimiser).
#![allow(clippy::needless_range_loop)]

use crate::math::sqrt;
use crate::Matrix;

/// `A = L Lᵀ`, `L` lower triangular with a positive diagonal.
#[derive(Debug, Clone, Copy)]
pub struct SmallCholesky<const M: usize> {
    /// Row `i` of `L` (entries above the diagonal are zero).
    l: [[f64; M]; M],
    /// `1 / L[i][i]`.
    inv_diag: [f64; M],
}

impl<const M: usize> SmallCholesky<M> {
    /// Decompose `a` (only its lower triangle is read); `None` unless it is positive definite
    /// with finite entries.
    #[inline]
    pub fn try_new(a: &Matrix<M, M>) -> Option<Self> {
        let mut l = [[0.0; M]; M];
        let mut inv_diag = [0.0; M];
        for j in 0..M {
            let row_j = l[j];
            let mut d = a[(j, j)];
            for v in row_j.iter().take(j) {
                d -= v * v;
            }
            if !(d > 0.0 && d.is_finite()) {
                return None;
            }
            let ljj = sqrt(d);
            l[j][j] = ljj;
            let inv = 1.0 / ljj;
            inv_diag[j] = inv;
            for i in j + 1..M {
                let mut s = a[(i, j)];
                for k in 0..j {
                    s -= l[i][k] * row_j[k];
                }
                l[i][j] = s * inv;
            }
        }
        Some(Self { l, inv_diag })
    }

    /// `√det A = Π L[i][i]`.
    #[inline]
    pub fn sqrt_det(&self) -> f64 {
        let mut d = 1.0;
        for i in 0..M {
            d *= self.l[i][i];
        }
        d
    }

    /// `A⁻¹ B`: `L y = b`, then `Lᵀ x = y`, per column.
    #[inline]
    pub fn solve<const K: usize>(&self, b: &Matrix<M, K>) -> Matrix<M, K> {
        let mut out = Matrix::<M, K>::zeros();
        for c in 0..K {
            let mut x = [0.0; M];
            for i in 0..M {
                let mut s = b[(i, c)];
                for k in 0..i {
                    s -= self.l[i][k] * x[k];
                }
                x[i] = s * self.inv_diag[i];
            }
            for i in (0..M).rev() {
                let mut s = x[i];
                for k in i + 1..M {
                    s -= self.l[k][i] * x[k];
                }
                x[i] = s * self.inv_diag[i];
            }
            for (i, v) in x.iter().enumerate() {
                out[(i, c)] = *v;
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_and_gives_the_determinant() {
        let j = Matrix::<6, 7>::from_fn(|r, c| ((r * 7 + c * 3) as f64 * 0.37).sin() + if r == c { 1.5 } else { 0.0 });
        let a = j * j.transpose();
        let ch = SmallCholesky::try_new(&a).expect("positive definite");
        let b = Matrix::<6, 2>::from_fn(|i, k| i as f64 - 2.0 * k as f64);
        assert!((a * ch.solve(&b) - b).norm() < 1e-10);
        let det = a.determinant();
        assert!((ch.sqrt_det() - det.sqrt()).abs() < 1e-10 * det.sqrt());
    }

    #[test]
    fn refuses_what_is_not_positive_definite() {
        let a = Matrix::<4, 4>::from_diagonal(&crate::Vector::<4>::new(1.0, 2.0, 0.0, 3.0));
        assert!(SmallCholesky::try_new(&a).is_none());
        let a = Matrix::<4, 4>::from_diagonal(&crate::Vector::<4>::new(1.0, -2.0, 1.0, 3.0));
        assert!(SmallCholesky::try_new(&a).is_none());
        let a = Matrix::<4, 4>::from_diagonal(&crate::Vector::<4>::new(1.0, f64::NAN, 1.0, 3.0));
        assert!(SmallCholesky::try_new(&a).is_none());
    }
}
