//! Closed-form determinant and inverse (adjugate / determinant) for 1×1, 2×2 and 3×3.
use crate::Matrix;

/// `det A` for `M ≤ 3` (panics never: larger sizes return NaN; use [`super::det`]).
#[inline]
pub fn det<const M: usize>(a: &Matrix<M, M>) -> f64 {
    match M {
        1 => a[(0, 0)],
        2 => a[(0, 0)] * a[(1, 1)] - a[(0, 1)] * a[(1, 0)],
        3 => {
            a[(0, 0)] * (a[(1, 1)] * a[(2, 2)] - a[(1, 2)] * a[(2, 1)])
                - a[(0, 1)] * (a[(1, 0)] * a[(2, 2)] - a[(1, 2)] * a[(2, 0)])
                + a[(0, 2)] * (a[(1, 0)] * a[(2, 1)] - a[(1, 1)] * a[(2, 0)])
        }
        _ => f64::NAN,
    }
}

/// `(A⁻¹, det A)` for `M ≤ 3`; `None` when `det A` is zero or not finite, or `M > 3`.
#[inline]
pub fn try_inverse<const M: usize>(a: &Matrix<M, M>) -> Option<(Matrix<M, M>, f64)> {
    let d = det(a);
    if !(d.is_finite() && d != 0.0) {
        return None;
    }
    let r = 1.0 / d;
    let mut inv = Matrix::<M, M>::zeros();
    match M {
        1 => inv[(0, 0)] = r,
        2 => {
            inv[(0, 0)] = a[(1, 1)] * r;
            inv[(0, 1)] = -a[(0, 1)] * r;
            inv[(1, 0)] = -a[(1, 0)] * r;
            inv[(1, 1)] = a[(0, 0)] * r;
        }
        3 => {
            // Transposed cofactor matrix: inv[j][i] = cof[i][j] / det.
            for i in 0..3 {
                let (i1, i2) = ((i + 1) % 3, (i + 2) % 3);
                for j in 0..3 {
                    let (j1, j2) = ((j + 1) % 3, (j + 2) % 3);
                    inv[(j, i)] = (a[(i1, j1)] * a[(i2, j2)] - a[(i1, j2)] * a[(i2, j1)]) * r;
                }
            }
        }
        _ => return None,
    }
    Some((inv, d))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inverse3_times_a_is_identity() {
        let a = Matrix::<3, 3>::new(2.0, -1.0, 0.5, 0.3, 1.7, -0.2, 1.1, 0.4, 3.0);
        let (inv, d) = try_inverse(&a).expect("regular");
        assert!((inv * a - Matrix::<3, 3>::identity()).norm() < 1e-14);
        assert!((d - a.determinant()).abs() < 1e-14);
    }

    #[test]
    fn larger_sizes_are_refused() {
        assert!(try_inverse(&Matrix::<4, 4>::identity()).is_none());
        assert!(det(&Matrix::<4, 4>::identity()).is_nan());
    }
}
