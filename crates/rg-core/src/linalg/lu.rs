//! Fixed-size LU decomposition with partial (row) pivoting, `P A = L U`, on the stack.
//!
//! Written out for small `M` (the 6×6 `J_a` of a pose task): no allocation, no generic-dimension
//! machinery, the loops have constant bounds.
use crate::Matrix;

/// `P A = L U` with unit-diagonal `L` and `U` packed into one matrix.
#[derive(Debug, Clone, Copy)]
pub struct SmallLu<const M: usize> {
    lu: Matrix<M, M>,
    perm: [usize; M],
    sign: f64,
}

impl<const M: usize> SmallLu<M> {
    /// Decompose `a`; `None` when a pivot is exactly zero or not finite.
    #[inline]
    pub fn try_new(a: &Matrix<M, M>) -> Option<Self> {
        let mut lu = *a;
        let mut perm = [0usize; M];
        for (i, p) in perm.iter_mut().enumerate() {
            *p = i;
        }
        let mut sign = 1.0;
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
                sign = -sign;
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
        Some(Self { lu, perm, sign })
    }

    /// `det A`.
    #[inline]
    pub fn det(&self) -> f64 {
        let mut d = self.sign;
        for k in 0..M {
            d *= self.lu[(k, k)];
        }
        d
    }

    /// `A⁻¹ B` by forward and back substitution.
    #[inline]
    pub fn solve<const K: usize>(&self, b: &Matrix<M, K>) -> Matrix<M, K> {
        let mut x = Matrix::<M, K>::zeros();
        for c in 0..K {
            for i in 0..M {
                let mut s = b[(self.perm[i], c)];
                for j in 0..i {
                    s -= self.lu[(i, j)] * x[(j, c)];
                }
                x[(i, c)] = s;
            }
            for i in (0..M).rev() {
                let mut s = x[(i, c)];
                for j in i + 1..M {
                    s -= self.lu[(i, j)] * x[(j, c)];
                }
                x[(i, c)] = s / self.lu[(i, i)];
            }
        }
        x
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
}
