//! Obstacle clearance of a spatial chain: sphere obstacles against links modelled as capsules.
//!
//! Link `i` (0-based) is the segment from joint `i`'s origin `o_i` to the next joint's origin
//! (the end frame's origin after the last joint), swept by a sphere of radius `r_i` (a capsule;
//! a zero-length segment is a ball). For obstacle `s` (centre `c`, radius `ρ`) the clearance is
//! `d = |c − x*| − ρ − r_i`, with `x*` the segment's closest point to `c`, and [`CapsuleClearance`]
//! is the smallest over all pairs (negative: penetrating).
//!
//! Its gradient goes through the point Jacobian of `x*`: holding `x*` fixed on its link (the
//! distance is minimal over the segment, so sliding along it changes `d` only to second order),
//! `∂d/∂q_j = −n̂ · (z_j × (x* − o_j))` for the revolute joints `j ≤ i` that move the link, 0
//! beyond, with `n̂ = (c − x*)/|c − x*|`. A prismatic joint `j < i` carries `x*` along `z_j`
//! (`−n̂ · z_j`); a prismatic joint `i` stretches its own link, so it moves `x* = o_i + t (o_{i+1}
//! − o_i)` by `t z_i`. Where the closest pair changes, `H` has a kink (the gradient
//! of the new closest pair applies), as any min-distance criterion does.
use super::Objective;
use crate::chain::{Frames, JointKind};
use crate::Vector;

/// A sphere obstacle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sphere {
    /// Centre, base frame.
    pub centre: [f64; 3],
    /// Radius.
    pub radius: f64,
}

/// `H = min over links i, obstacles s of (|c_s − x*_i| − ρ_s − r_i)`, to be maximised.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CapsuleClearance<const N: usize, const K: usize> {
    /// Capsule radius of each link.
    pub link_radii: [f64; N],
    /// The obstacles.
    pub obstacles: [Sphere; K],
}

/// The closest pair: link, clearance, closest point on the link (at `t` of the way from its
/// start to its end), unit normal towards the centre.
struct Closest {
    link: usize,
    clearance: f64,
    point: Vector<3>,
    t: f64,
    normal: Vector<3>,
}

impl<const N: usize, const K: usize> CapsuleClearance<N, K> {
    /// The closest pair, from the chain's frames.
    fn closest(&self, frames: &Frames<N>) -> Option<Closest> {
        let mut best: Option<Closest> = None;
        for i in 0..N {
            let a = frames.o[i];
            let b = if i + 1 < N { frames.o[i + 1] } else { frames.pose.p };
            let ab = b - a;
            let len2 = ab.norm_squared();
            for s in &self.obstacles {
                let c = Vector::<3>::new(s.centre[0], s.centre[1], s.centre[2]);
                let t = if len2 > 0.0 { ((c - a).dot(&ab) / len2).clamp(0.0, 1.0) } else { 0.0 };
                let x = a + ab * t;
                let dist = (c - x).norm();
                let clearance = dist - s.radius - self.link_radii[i];
                if best.as_ref().is_none_or(|b| clearance < b.clearance) {
                    // At the centre itself the normal is undefined: no preferred direction.
                    let normal = if dist > 0.0 { (c - x) / dist } else { Vector::<3>::zeros() };
                    best = Some(Closest { link: i, clearance, point: x, t, normal });
                }
            }
        }
        best
    }
}

/// The clearance and its gradient from the chain's frames at `q`.
impl<const N: usize, const K: usize> Objective<N, Frames<N>> for CapsuleClearance<N, K> {
    /// The smallest clearance (`+∞` without obstacles).
    fn value(&self, _q: &Vector<N>, frames: &Frames<N>) -> f64 {
        self.closest(frames).map_or(f64::INFINITY, |c| c.clearance)
    }

    fn value_gradient(&self, _q: &Vector<N>, frames: &Frames<N>) -> (f64, Vector<N>) {
        let Some(c) = self.closest(frames) else { return (f64::INFINITY, Vector::zeros()) };
        let mut g = Vector::<N>::zeros();
        for j in 0..=c.link {
            // A revolute joint `link` turns its own link about o_link, so the segment's start
            // stays put; a prismatic one moves only the segment's end.
            let velocity = match frames.kinds[j] {
                JointKind::Prismatic if j == c.link => frames.z[j] * c.t,
                _ => frames.point_velocity(j, &c.point),
            };
            g[j] = -c.normal.dot(&velocity);
        }
        (c.clearance, g)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::objective::fd::gradient_error;

    #[test]
    fn gradient_matches_finite_differences_on_the_panda() {
        let chain = crate::chain::panda();
        let frames = |q: &Vector<7>| chain.frames(q);
        let h = CapsuleClearance {
            link_radii: [0.06; 7],
            obstacles: [
                Sphere { centre: [0.45, 0.2, 0.5], radius: 0.1 },
                Sphere { centre: [0.2, -0.4, 0.3], radius: 0.05 },
            ],
        };
        let mut checked = 0;
        for q in [
            [0.1, -0.4, 0.3, -1.8, 0.2, 1.5, 0.7],
            [-0.6, 0.3, 0.5, -2.2, -0.4, 2.0, 0.0],
            [0.9, 0.6, -0.3, -1.2, 1.0, 1.0, -1.5],
            [-1.5, -0.2, 0.2, -2.5, 0.3, 2.8, 0.4],
        ] {
            let q = Vector::<7>::from_column_slice(&q);
            let e = gradient_error(&h, &q, frames);
            assert!(e < 1e-6, "at {q:?}: {e}");
            assert!(h.value(&q, &frames(&q)).is_finite());
            assert_eq!(h.value(&q, &frames(&q)), h.value_gradient(&q, &frames(&q)).0);
            checked += 1;
        }
        assert_eq!(checked, 4);
    }

    /// The same on the Panda on a rail, with an obstacle closest to the rail's own stretched
    /// link and one closest to the arm.
    #[test]
    fn gradient_matches_finite_differences_with_a_prismatic_joint() {
        let chain = crate::chain::tests::panda_on_rail();
        let frames = |q: &Vector<8>| chain.frames(q);
        let rail_link =
            CapsuleClearance { link_radii: [0.06; 8], obstacles: [Sphere { centre: [0.1, 0.3, 0.0], radius: 0.1 }] };
        let arm =
            CapsuleClearance { link_radii: [0.06; 8], obstacles: [Sphere { centre: [0.45, 0.2, 0.5], radius: 0.1 }] };
        for q in [[0.3, 0.1, -0.4, 0.3, -1.8, 0.2, 1.5, 0.7], [-0.4, -0.6, 0.3, 0.5, -2.2, -0.4, 2.0, 0.0]] {
            let q = Vector::<8>::from_column_slice(&q);
            assert_eq!(rail_link.closest(&frames(&q)).map(|c| c.link), Some(0));
            assert!(arm.closest(&frames(&q)).is_some_and(|c| c.link > 0));
            for h in [&rail_link, &arm] {
                let e = gradient_error(h, &q, frames);
                assert!(e < 1e-6, "at {q:?}: {e}");
            }
        }
    }

    #[test]
    fn is_the_distance_to_a_capsule() {
        // One straight link along z (the iiwa at rest), a ball 0.5 m to its side.
        let zero = Vector::<7>::zeros();
        let at_rest = crate::chain::iiwa14().frames(&zero);
        let h =
            CapsuleClearance { link_radii: [0.05; 7], obstacles: [Sphere { centre: [0.5, 0.0, 0.6], radius: 0.1 }] };
        assert!((h.value(&zero, &at_rest) - (0.5 - 0.1 - 0.05)).abs() < 1e-12);
        let none = CapsuleClearance::<7, 0> { link_radii: [0.05; 7], obstacles: [] };
        assert_eq!(none.value(&zero, &at_rest), f64::INFINITY);
    }
}
