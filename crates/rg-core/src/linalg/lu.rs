//! Fixed-size LU decomposition with partial (row) pivoting, `P A = L U`, on the stack.
//!
//! Written out for small `M` (the 6×6 `J_a` of a pose task): no allocation, no generic-dimension
//! machinery, constant loop bounds. The pivoted decomposition eliminates on a column-major copy
//! (its pivot search reads a contiguous column); the factors are then kept in row arrays
//! `[[f64; M]; M]` for the substitutions and for [`SmallLu::try_new_ordered`], which reuses a
//! previous pivot order and skips the search and the swaps (see the `solve` benches).
// Index loops mirror the textbook recurrences (and keep constant bounds for the optimiser).
#![allow(clippy::needless_range_loop)]

use crate::Matrix;

/// The largest multiplier [`SmallLu::try_new_ordered`] accepts.
pub const THRESHOLD: f64 = 2.0;

/// `±1`: the sign of a permutation (by counting the cycles' transpositions).
fn permutation_sign<const M: usize>(p: &[usize; M]) -> f64 {
    let mut seen = [false; M];
    let mut sign = 1.0;
    for start in 0..M {
        let mut i = start;
        let mut len = 0;
        while !seen[i] {
            seen[i] = true;
            i = p[i];
            len += 1;
        }
        if len > 0 && len % 2 == 0 {
            sign = -sign;
        }
    }
    sign
}

/// `P A = L U` with unit-diagonal `L` and `U` packed into one matrix.
#[derive(Debug, Clone, Copy)]
pub struct SmallLu<const M: usize> {
    /// Row `i` of the packed factors (`L` below the diagonal, `U` on and above it).
    lu: [[f64; M]; M],
    /// `1 / U[i][i]`.
    inv_diag: [f64; M],
    /// Row `i` of `P A` is row `perm[i]` of `A`.
    perm: [usize; M],
}

impl<const M: usize> SmallLu<M> {
    /// Decompose `a`; `None` when a pivot is exactly zero or not finite.
    ///
    /// The elimination runs on the column-major copy (the pivot search reads one contiguous
    /// column), then the factors are laid out in rows for the solves.
    #[inline]
    pub fn try_new(a: &Matrix<M, M>) -> Option<Self> {
        let mut lu = *a;
        let mut perm: [usize; M] = core::array::from_fn(|i| i);
        for k in 0..M {
            let mut piv = k;
            let mut best = lu[(k, k)].abs();
            for i in k + 1..M {
                let v = lu[(i, k)].abs();
                if v > best {
                    best = v;
                    piv = i;
                }
            }
            if !(best.is_finite() && best > 0.0) {
                return None;
            }
            if piv != k {
                lu.swap_rows(k, piv);
                perm.swap(k, piv);
            }
            let inv = 1.0 / lu[(k, k)];
            for i in k + 1..M {
                let f = lu[(i, k)] * inv;
                lu[(i, k)] = f;
                for j in k + 1..M {
                    lu[(i, j)] -= f * lu[(k, j)];
                }
            }
        }
        let rows: [[f64; M]; M] = core::array::from_fn(|r| core::array::from_fn(|c| lu[(r, c)]));
        let inv_diag = core::array::from_fn(|i| 1.0 / rows[i][i]);
        Some(Self { lu: rows, inv_diag, perm })
    }

    /// Decompose `a` in a given row order, without searching for pivots: `None` when a pivot is
    /// zero or not finite, `order` is not a permutation, or a multiplier exceeds [`THRESHOLD`] in size (then use
    /// [`SmallLu::try_new`]).
    ///
    /// This is *threshold* partial pivoting with the rows of the previous decomposition
    /// ([`SmallLu::order`]): along a path `J_a` changes little between cycles, so last cycle's
    /// pivot order almost always stays acceptable. It saves the pivot search and the row swaps,
    /// which sit on the elimination's critical path (about two thirds of a 6×6's time). With
    /// `|L[i][k]| ≤ τ` the element growth is bounded by `(1 + τ)^(M−1)` instead of `2^(M−1)`.
    #[inline]
    pub fn try_new_ordered(a: &Matrix<M, M>, order: &[usize; M]) -> Option<Self> {
        Self::try_new_ordered_columns(a, &core::array::from_fn(|i| i), order)
    }

    /// [`SmallLu::try_new_ordered`] of the square matrix made of the columns `columns` of `a`
    /// (RG's `J_a` of a basis, read straight from `J` into the factor's rows, not gathered
    /// into a matrix first); `None` also when a column index is not below `N`.
    #[inline]
    pub fn try_new_ordered_columns<const N: usize>(
        a: &Matrix<M, N>,
        columns: &[usize; M],
        order: &[usize; M],
    ) -> Option<Self> {
        if columns.iter().any(|&c| c >= N) {
            return None;
        }
        let mut lu = [[0.0; M]; M];
        // A permutation of 0..M sets every bit of `seen` exactly once (M ≤ 64 here).
        let mut seen: u64 = 0;
        for (row, &o) in lu.iter_mut().zip(order.iter()) {
            if o >= M || M > 64 {
                return None;
            }
            seen |= 1 << o;
            for (v, &c) in row.iter_mut().zip(columns.iter()) {
                *v = a[(o, c)];
            }
        }
        if seen.count_ones() as usize != M {
            return None;
        }
        let mut inv_diag = [0.0; M];
        let mut acceptable = true;
        for k in 0..M {
            let pivot_row = lu[k];
            let inv = 1.0 / pivot_row[k];
            inv_diag[k] = inv;
            for row in lu.iter_mut().skip(k + 1) {
                let f = row[k] * inv;
                // Off the critical path; NaN and ∞ (a zero pivot) fail it.
                acceptable &= f.abs() <= THRESHOLD;
                row[k] = f;
                for j in k + 1..M {
                    row[j] -= f * pivot_row[j];
                }
            }
        }
        // The last pivot has no multiplier below it to catch a zero.
        if !(acceptable && inv_diag[M - 1].is_finite()) {
            return None;
        }
        Some(Self { lu, inv_diag, perm: *order })
    }

    /// The row order of this decomposition (row `i` of `P A` is row `order()[i]` of `A`), to
    /// pass to [`SmallLu::try_new_ordered`] next time.
    #[inline]
    pub fn order(&self) -> &[usize; M] {
        &self.perm
    }

    /// `|det A|`: the product of the pivots, without the permutation's sign.
    #[inline]
    pub fn abs_det(&self) -> f64 {
        let mut d: f64 = 1.0;
        for k in 0..M {
            d *= self.lu[k][k];
        }
        d.abs()
    }

    /// `det A` (the sign from the permutation's cycles, computed on request).
    #[inline]
    pub fn det(&self) -> f64 {
        let mut d = permutation_sign(&self.perm);
        for k in 0..M {
            d *= self.lu[k][k];
        }
        d
    }

    /// `A⁻¹ [B | v]`: forward and back substitution, row by row across all `K + 1` columns, so
    /// the columns' dependency chains overlap instead of running one after another.
    #[inline]
    pub fn solve_with<const K: usize>(&self, b: &Matrix<M, K>, v: &[f64; M]) -> (Matrix<M, K>, [f64; M]) {
        let mut x = [[0.0; K]; M];
        let mut y = [0.0; M];
        for i in 0..M {
            let p = self.perm[i];
            let mut s: [f64; K] = core::array::from_fn(|c| b[(p, c)]);
            let mut t = v[p];
            for j in 0..i {
                let l = self.lu[i][j];
                for c in 0..K {
                    s[c] -= l * x[j][c];
                }
                t -= l * y[j];
            }
            x[i] = s;
            y[i] = t;
        }
        for i in (0..M).rev() {
            let mut s = x[i];
            let mut t = y[i];
            for j in i + 1..M {
                let u = self.lu[i][j];
                for c in 0..K {
                    s[c] -= u * x[j][c];
                }
                t -= u * y[j];
            }
            let d = self.inv_diag[i];
            for c in 0..K {
                x[i][c] = s[c] * d;
            }
            y[i] = t * d;
        }
        (Matrix::<M, K>::from_fn(|i, c| x[i][c]), y)
    }

    /// `A⁻¹ v` for one right-hand side.
    #[inline]
    pub fn solve_array(&self, v: &[f64; M]) -> [f64; M] {
        let mut y = [0.0; M];
        for i in 0..M {
            let mut t = v[self.perm[i]];
            for j in 0..i {
                t -= self.lu[i][j] * y[j];
            }
            y[i] = t;
        }
        for i in (0..M).rev() {
            let mut t = y[i];
            for j in i + 1..M {
                t -= self.lu[i][j] * y[j];
            }
            y[i] = t * self.inv_diag[i];
        }
        y
    }

    /// `A⁻¹ B` by forward and back substitution.
    #[inline]
    pub fn solve<const K: usize>(&self, b: &Matrix<M, K>) -> Matrix<M, K> {
        let mut out = Matrix::<M, K>::zeros();
        for c in 0..K {
            let x = self.solve_array(&core::array::from_fn(|i| b[(i, c)]));
            out.set_column(c, &crate::Vector::<M>::from(x));
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn needs_pivoting() {
        // A zero in the (0,0) position: unpivoted elimination would divide by zero.
        let a = Matrix::<4, 4>::new(0.0, 1.0, 2.0, 3.0, 1.0, 0.0, 1.0, 0.0, 2.0, 1.0, 0.0, 1.0, 3.0, 0.0, 1.0, 1.0);
        let lu = SmallLu::try_new(&a).expect("regular");
        let b = Matrix::<4, 1>::new(1.0, 2.0, 3.0, 4.0);
        assert!((a * lu.solve(&b) - b).norm() < 1e-13);
        assert!((lu.det() - a.determinant()).abs() < 1e-12);
    }

    #[test]
    fn a_reused_order_gives_the_same_factor_or_none() {
        let a = Matrix::<4, 4>::new(0.0, 1.0, 2.0, 3.0, 1.0, 0.0, 1.0, 0.0, 2.0, 1.0, 0.0, 1.0, 3.0, 0.0, 1.0, 1.0);
        let full = SmallLu::try_new(&a).expect("regular");
        let again = SmallLu::try_new_ordered(&a, full.order()).expect("its own order is acceptable");
        let b = Matrix::<4, 1>::new(1.0, 2.0, 3.0, 4.0);
        assert!((again.solve(&b) - full.solve(&b)).norm() < 1e-14);
        assert!((again.det() - a.determinant()).abs() < 1e-12);
        // The identity order puts a zero on the first pivot: refused, not divided by.
        assert!(SmallLu::try_new_ordered(&a, &[0, 1, 2, 3]).is_none());
        // A slightly perturbed matrix keeps the order.
        let a2 = a + Matrix::<4, 4>::from_fn(|i, j| 1e-3 * (i as f64 - j as f64));
        let near = SmallLu::try_new_ordered(&a2, full.order()).expect("still acceptable");
        assert!((a2 * near.solve(&b) - b).norm() < 1e-12);
        // Not a permutation.
        assert!(SmallLu::try_new_ordered(&a, &[0, 0, 2, 3]).is_none());
    }

    /// Columns read straight from a wide matrix give the factor of the gathered square one, bit
    /// for bit; a column index out of range is refused.
    #[test]
    fn columns_of_a_wide_matrix_factor_as_gathered() {
        let j = Matrix::<4, 6>::from_fn(|i, k| ((i * 5 + k * 3) as f64 + 0.7).sin());
        let columns = [5, 1, 2, 4];
        let gathered = Matrix::<4, 4>::from_fn(|r, c| j[(r, columns[c])]);
        let full = SmallLu::try_new(&gathered).expect("regular");
        let direct = SmallLu::try_new_ordered_columns(&j, &columns, full.order()).expect("acceptable");
        let square = SmallLu::try_new_ordered(&gathered, full.order()).expect("acceptable");
        assert_eq!(direct.lu, square.lu);
        assert_eq!(direct.inv_diag, square.inv_diag);
        assert!(SmallLu::try_new_ordered_columns(&j, &[6, 1, 2, 4], full.order()).is_none());
    }
}
