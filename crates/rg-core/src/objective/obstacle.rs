//! H2, the obstacle criterion of the paper (eq 26), and what it measures.
//!
//! Eq 26 reads `H2 = | x̄ s_4 − Σ_{i=1..3} s_{4−i} |` with `s_{4−i} = sin(q_4 − q_i)`, unit links and
//! a disc centred at `(x̄, 0)`. Writing `p_3 = Σ_{i≤3} (c_i, s_i)` for the start of link 4 and
//! `u_4 = (c_4, s_4)` for its direction, `(c − p_3) × u_4 = x̄ s_4 − Σ_{i≤3}(c_i s_4 − s_i c_4)`,
//! which is exactly the expression inside the bars. So **H2 is the distance from the disc's centre
//! to the line that carries link 4** (the whole line, not the segment), and maximising it pushes
//! that link sideways away from the obstacle. [`PlanarLinkLineDistance`] is that quantity for any
//! link, centre and link lengths; with link 4, unit links and `c = (x̄, 0)` it is eq 26.
use super::Objective;
use crate::math::sin_cos;
use crate::Vector;

/// Distance from a point `c` to the line carrying link `link` (0-based) of a planar arm whose
/// joint coordinates are absolute angles.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanarLinkLineDistance<const N: usize> {
    /// Link lengths of the arm.
    pub lengths: [f64; N],
    /// The link whose line is measured, 0-based (`3` for the paper's link 4).
    pub link: usize,
    /// The obstacle's centre.
    pub centre: [f64; 2],
}

impl<const N: usize> PlanarLinkLineDistance<N> {
    /// Signed distance `d = (c − p_{k−1}) × u_k`; H2 is `|d|`.
    fn signed(&self, q: &Vector<N>) -> f64 {
        let k = self.link;
        let (mut px, mut py) = (0.0, 0.0);
        for i in 0..k {
            let (s, c) = sin_cos(q[i]);
            px += self.lengths[i] * c;
            py += self.lengths[i] * s;
        }
        let (sk, ck) = sin_cos(q[k]);
        (self.centre[0] - px) * sk - (self.centre[1] - py) * ck
    }
}

impl<const N: usize> PlanarLinkLineDistance<N> {
    /// `H2(q) = |d|`.
    pub fn value(&self, q: &Vector<N>) -> f64 {
        self.signed(q).abs()
    }

    /// `∂d/∂q_i = l_i cos(q_k − q_i)` for `i < k`, `∂d/∂q_k = (c − p_{k−1})·u_k`, 0 beyond;
    /// times `sign d` (0 on the line itself, where `|d|` has no gradient).
    pub fn gradient(&self, q: &Vector<N>) -> Vector<N> {
        let k = self.link;
        let mut g = Vector::zeros();
        let (sk, ck) = sin_cos(q[k]);
        let (mut px, mut py) = (0.0, 0.0);
        for i in 0..k {
            let (s, c) = sin_cos(q[i]);
            px += self.lengths[i] * c;
            py += self.lengths[i] * s;
            g[i] = self.lengths[i] * (c * ck + s * sk);
        }
        let (dx, dy) = (self.centre[0] - px, self.centre[1] - py);
        g[k] = dx * ck + dy * sk;
        let d = dx * sk - dy * ck;
        let sign = if d > 0.0 {
            1.0
        } else if d < 0.0 {
            -1.0
        } else {
            0.0
        };
        g * sign
    }
}

/// H2 reads only `q`, whatever the data.
impl<const N: usize, D> Objective<N, D> for PlanarLinkLineDistance<N> {
    #[inline]
    fn value_gradient(&self, q: &Vector<N>, _data: &D) -> (f64, Vector<N>) {
        (PlanarLinkLineDistance::value(self, q), PlanarLinkLineDistance::gradient(self, q))
    }
    #[inline]
    fn value(&self, q: &Vector<N>, _data: &D) -> f64 {
        PlanarLinkLineDistance::value(self, q)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::objective::fd::{gradient_error, none};

    #[test]
    fn is_eq_26_for_the_paper_arm() {
        let h = PlanarLinkLineDistance { lengths: [1.0; 4], link: 3, centre: [3.1, 0.0] };
        let q = Vector::<4>::new(0.1, 0.3, 0.8, -0.6);
        let s = |i: usize| (q[3] - q[i]).sin();
        let eq26 = (3.1 * q[3].sin() - (s(0) + s(1) + s(2))).abs();
        assert!((h.value(&q) - eq26).abs() < 1e-14);
    }

    #[test]
    fn gradient_matches_finite_differences() {
        let h = PlanarLinkLineDistance { lengths: [1.0, 0.8, 1.2, 0.9], link: 2, centre: [1.5, -0.4] };
        for q in [Vector::<4>::new(0.1, 0.3, 0.8, -0.6), Vector::<4>::new(-1.0, 2.0, 0.2, 0.4)] {
            assert!(gradient_error(&h, &q, none) < 1e-8);
        }
    }
}
