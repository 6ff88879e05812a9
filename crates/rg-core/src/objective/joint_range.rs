//! H1, joint-range availability (eq 25, after Liégeois).
use super::Objective;
use crate::Vector;

/// Which joint coordinates the limits are written in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointCoordinates {
    /// The limits apply to `q` itself (any chain's own joint coordinates).
    Direct,
    /// `q` holds the planar arm's *absolute* angles and the limits apply to the *relative*
    /// angles `θ_i = q_i − q_{i−1}`, `q_0 = 0` (the paper's eq 25).
    PlanarRelative,
}

impl JointCoordinates {
    /// The coordinates the limits bound, of the joint coordinates `q`.
    pub fn limited<const N: usize>(self, q: &Vector<N>) -> Vector<N> {
        match self {
            JointCoordinates::Direct => *q,
            JointCoordinates::PlanarRelative => crate::planar::to_relative(q),
        }
    }

    /// The joint coordinates of the limited coordinates `theta` (the inverse of
    /// [`JointCoordinates::limited`]).
    pub fn joints<const N: usize>(self, theta: &Vector<N>) -> Vector<N> {
        match self {
            JointCoordinates::Direct => *theta,
            JointCoordinates::PlanarRelative => crate::planar::to_absolute(theta),
        }
    }
}

/// `H1 = −½ Σ ((θ_i − θ̄_i)/(θ_M,i − θ_m,i))²`, maximal (zero) with every joint at mid-range.
///
/// A joint without a finite range (a URDF `continuous` joint) has no term.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointRange<const N: usize> {
    /// Lower limits `θ_m,i`.
    pub lower: [f64; N],
    /// Upper limits `θ_M,i`.
    pub upper: [f64; N],
    /// What `q` is and what the limits bound.
    pub coordinates: JointCoordinates,
}

impl<const N: usize> JointRange<N> {
    /// Limits `[−m_i, m_i]`.
    pub fn symmetric(max: [f64; N], coordinates: JointCoordinates) -> Self {
        let mut lower = max;
        for l in lower.iter_mut() {
            *l = -*l;
        }
        Self { lower, upper: max, coordinates }
    }

    /// The limits of a chain's own joints ([`JointCoordinates::Direct`]).
    pub fn of_chain(chain: &crate::chain::Chain<N>) -> Self {
        Self {
            lower: core::array::from_fn(|i| chain.limits[i].lower),
            upper: core::array::from_fn(|i| chain.limits[i].upper),
            coordinates: JointCoordinates::Direct,
        }
    }

    fn theta(&self, q: &Vector<N>, i: usize) -> f64 {
        match self.coordinates {
            JointCoordinates::Direct => q[i],
            JointCoordinates::PlanarRelative if i == 0 => q[0],
            JointCoordinates::PlanarRelative => q[i] - q[i - 1],
        }
    }

    /// `(θ_i − θ̄_i)/(θ_M,i − θ_m,i)²`: minus the derivative of H1's term `i` w.r.t. `θ_i`.
    fn slope(&self, q: &Vector<N>, i: usize) -> f64 {
        let range = self.upper[i] - self.lower[i];
        if !range.is_finite() {
            return 0.0;
        }
        let centre = 0.5 * (self.upper[i] + self.lower[i]);
        (self.theta(q, i) - centre) / (range * range)
    }
}

impl<const N: usize> JointRange<N> {
    /// `H1(q)`.
    pub fn value(&self, q: &Vector<N>) -> f64 {
        let mut h = 0.0;
        for i in 0..N {
            let range = self.upper[i] - self.lower[i];
            if !range.is_finite() {
                continue;
            }
            let centre = 0.5 * (self.upper[i] + self.lower[i]);
            let u = (self.theta(q, i) - centre) / range;
            h -= 0.5 * u * u;
        }
        h
    }

    /// `∇H1(q)`.
    pub fn gradient(&self, q: &Vector<N>) -> Vector<N> {
        let mut g = Vector::zeros();
        for i in 0..N {
            let s = self.slope(q, i);
            g[i] -= s;
            // With relative coordinates θ_i also depends on q_{i−1}, with the opposite sign.
            if self.coordinates == JointCoordinates::PlanarRelative && i > 0 {
                g[i - 1] += s;
            }
        }
        g
    }

    /// Both in one pass over the joints, one division each: `u_i = (θ_i − θ̄_i)/r_i` gives the
    /// term `−½u_i²` and the slope `u_i/r_i`.
    #[inline]
    pub fn value_gradient(&self, q: &Vector<N>) -> (f64, Vector<N>) {
        let mut h = 0.0;
        let mut g = Vector::zeros();
        for i in 0..N {
            let range = self.upper[i] - self.lower[i];
            if !range.is_finite() {
                continue;
            }
            let inv = 1.0 / range;
            let u = (self.theta(q, i) - 0.5 * (self.upper[i] + self.lower[i])) * inv;
            h -= 0.5 * u * u;
            let s = u * inv;
            g[i] -= s;
            if self.coordinates == JointCoordinates::PlanarRelative && i > 0 {
                g[i - 1] += s;
            }
        }
        (h, g)
    }
}

/// H1 reads only `q`, whatever the data.
impl<const N: usize, D> Objective<N, D> for JointRange<N> {
    #[inline]
    fn value_gradient(&self, q: &Vector<N>, _data: &D) -> (f64, Vector<N>) {
        JointRange::value_gradient(self, q)
    }
    #[inline]
    fn value(&self, q: &Vector<N>, _data: &D) -> f64 {
        JointRange::value(self, q)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::objective::fd::{gradient_error, none};

    #[test]
    fn gradients_match_finite_differences() {
        let q = Vector::<4>::new(0.2, -0.5, 1.1, 2.6);
        for c in [JointCoordinates::Direct, JointCoordinates::PlanarRelative] {
            let h = JointRange { lower: [-1.0, -2.0, -0.5, -1.5], upper: [1.5, 2.0, 2.5, 1.5], coordinates: c };
            assert!(gradient_error(&h, &q, none) < 1e-8, "{c:?}");
        }
    }

    /// The one-pass form agrees with `value` and `gradient` to rounding.
    #[test]
    fn value_gradient_agrees_with_its_parts() {
        let q = Vector::<4>::new(0.2, -0.5, 1.1, 2.6);
        for c in [JointCoordinates::Direct, JointCoordinates::PlanarRelative] {
            let h = JointRange {
                lower: [-1.0, -2.0, f64::NEG_INFINITY, -1.5],
                upper: [1.5, 2.0, f64::INFINITY, 1.5],
                coordinates: c,
            };
            let (v, g) = h.value_gradient(&q);
            assert!((v - h.value(&q)).abs() < 1e-15 && (g - h.gradient(&q)).norm() < 1e-15, "{c:?}");
        }
    }

    #[test]
    fn an_unlimited_joint_has_no_term() {
        let h = JointRange {
            lower: [-1.0, f64::NEG_INFINITY],
            upper: [1.0, f64::INFINITY],
            coordinates: JointCoordinates::Direct,
        };
        let q = Vector::<2>::new(0.5, 123.0);
        assert_eq!(h.value(&q), -0.03125);
        assert_eq!(h.gradient(&q), Vector::<2>::new(-0.125, 0.0));
    }

    #[test]
    fn maximal_at_mid_range() {
        let h = JointRange::<3>::symmetric([1.0; 3], JointCoordinates::Direct);
        assert_eq!(h.value(&Vector::zeros()), 0.0);
        assert!(h.value(&Vector::<3>::new(0.1, 0.0, 0.0)) < 0.0);
    }
}
