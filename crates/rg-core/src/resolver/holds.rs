//! The joints a bounded step holds at a face of its [`StepBox`], and the step of the others.
//!
//! Wolfe's reduced gradient method splits the variables of a bound-constrained problem into
//! *basic* ones (solved for, strictly between their bounds), *superbasic* ones (moved along the
//! reduced gradient) and *non-basic* ones, fixed at a bound. The paper's RG uses the first two
//! (`q_a`, `q_b`); a joint the step would carry out of its box is the third: held at the face
//! for this step, out of the basis.
//!
//! Holding is a substitution `dq = S y + c`. A chain's held joint `i` has `dq_i = c_i`, its face.
//! The planar arm's relative angle `θ_i = q_i − q_{i−1}` held at its face `d` gives
//! `dq_i = dq_{i−1} + d`: joint `i` moves with joint `i − 1` (its *representative*), or with the
//! one that joint moves with. In `y`, a held joint's column of `J S` is zero and its share of
//! `Sᵀ ∇H` too, so the step's equations (10–15) are unchanged: they act on the joints that are
//! free to move, and a held joint, whose column is zero, cannot enter the basis.
use crate::limits::{Excess, JointCoordinates};
use crate::{Matrix, Vector};

/// How one joint is held.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Hold {
    /// Free to move.
    Free,
    /// Its own step held at this value.
    Joint(f64),
    /// Its relative angle's step held at this value: it moves with the joint before it.
    Relative(f64),
}

/// The holds of one bounded step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Holds<const N: usize> {
    hold: [Hold; N],
}

/// The substitution `dq = S y + c` of a set of holds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Fold<const N: usize> {
    /// The joint whose `y` joint `i` moves with (`None`: none, it is fixed at `offset[i]`).
    moves_with: [Option<usize>; N],
    /// `c`.
    pub offset: Vector<N>,
}

impl<const N: usize> Holds<N> {
    /// No joint held.
    pub fn none() -> Self {
        Self { hold: [Hold::Free; N] }
    }

    /// Bit `i` set: joint `i` is held.
    pub fn mask(&self) -> u32 {
        self.hold.iter().enumerate().filter(|(_, h)| **h != Hold::Free).fold(0, |m, (i, _)| m | 1 << i)
    }

    /// Whether joint `i` is held.
    pub fn is_held(&self, i: usize) -> bool {
        self.hold[i] != Hold::Free
    }

    /// Hold the coordinate that `e` found outside at its face; `false` when that joint was
    /// held already (the hold cannot be tightened).
    pub fn add(&mut self, e: &Excess) -> bool {
        if self.is_held(e.joint) {
            return false;
        }
        self.hold[e.joint] = if e.relative { Hold::Relative(e.face) } else { Hold::Joint(e.face) };
        true
    }

    /// The substitution of these holds (see the module docs).
    pub fn fold(&self, coordinates: JointCoordinates) -> Fold<N> {
        let mut f = Fold { moves_with: [None; N], offset: Vector::zeros() };
        for i in 0..N {
            match self.hold[i] {
                Hold::Free => f.moves_with[i] = Some(i),
                Hold::Joint(d) => f.offset[i] = d,
                Hold::Relative(d) if i > 0 && coordinates == JointCoordinates::PlanarRelative => {
                    f.moves_with[i] = f.moves_with[i - 1];
                    f.offset[i] = f.offset[i - 1] + d;
                }
                Hold::Relative(d) => f.offset[i] = d,
            }
        }
        f
    }
}

impl<const N: usize> Fold<N> {
    /// `J S`: each free joint's column plus the columns of the joints that move with it; zero
    /// for a held joint.
    pub fn jacobian<const M: usize>(&self, j: &Matrix<M, N>) -> Matrix<M, N> {
        let mut js = Matrix::<M, N>::zeros();
        for i in 0..N {
            if let Some(r) = self.moves_with[i] {
                for row in 0..M {
                    js[(row, r)] += j[(row, i)];
                }
            }
        }
        js
    }

    /// `Sᵀ g`: the gradient with respect to `y`.
    pub fn gradient(&self, g: &Vector<N>) -> Vector<N> {
        let mut gs = Vector::<N>::zeros();
        for i in 0..N {
            if let Some(r) = self.moves_with[i] {
                gs[r] += g[i];
            }
        }
        gs
    }

    /// `S y`: the joints' motion of `y`, without the holds' offsets.
    pub fn motion(&self, y: &Vector<N>) -> Vector<N> {
        Vector::<N>::from_fn(|i, _| self.moves_with[i].map_or(0.0, |r| y[r]))
    }

    /// `dq = S y + c`.
    pub fn step(&self, y: &Vector<N>) -> Vector<N> {
        self.motion(y) + self.offset
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn excess(joint: usize, relative: bool, face: f64) -> Excess {
        Excess { joint, relative, face, by: 1.0 }
    }

    /// A chain's hold fixes the joint and zeroes its column; the others are untouched.
    #[test]
    fn a_held_joint_is_fixed() {
        let mut h = Holds::<3>::none();
        assert!(h.add(&excess(1, false, 0.25)));
        assert!(!h.add(&excess(1, false, 0.5)), "held already");
        let f = h.fold(JointCoordinates::Direct);
        let j = Matrix::<2, 3>::new(1.0, 2.0, 3.0, 4.0, 5.0, 6.0);
        assert_eq!(f.jacobian(&j), Matrix::<2, 3>::new(1.0, 0.0, 3.0, 4.0, 0.0, 6.0));
        assert_eq!(f.gradient(&Vector::<3>::new(1.0, 2.0, 3.0)), Vector::<3>::new(1.0, 0.0, 3.0));
        assert_eq!(f.step(&Vector::<3>::new(7.0, 8.0, 9.0)), Vector::<3>::new(7.0, 0.25, 9.0));
        assert_eq!(h.mask(), 0b010);
    }

    /// The planar arm's held relative angle makes its joint move with the one before it: the
    /// column folds into that joint's, and the relative step is the face exactly.
    #[test]
    fn a_held_relative_angle_moves_with_the_joint_before() {
        let mut h = Holds::<4>::none();
        h.add(&excess(2, true, 0.1));
        h.add(&excess(3, true, -0.05));
        let f = h.fold(JointCoordinates::PlanarRelative);
        let j = Matrix::<1, 4>::new(1.0, 2.0, 4.0, 8.0);
        assert_eq!(f.jacobian(&j), Matrix::<1, 4>::new(1.0, 14.0, 0.0, 0.0));
        let dq = f.step(&Vector::<4>::new(0.3, 0.2, 0.0, 0.0));
        assert!((dq[2] - dq[1] - 0.1).abs() < 1e-15 && (dq[3] - dq[2] + 0.05).abs() < 1e-15, "{dq}");
        // J dq = (J S) y + J c: the substitution is exact.
        let y = Vector::<4>::new(0.3, 0.2, 0.0, 0.0);
        assert!(((j * dq)[0] - (f.jacobian(&j) * y + j * f.offset)[0]).abs() < 1e-15);
        // θ_0 = q_0: held, joint 0 is fixed.
        let mut h = Holds::<4>::none();
        h.add(&excess(0, false, 0.01));
        h.add(&excess(1, true, 0.02));
        let f = h.fold(JointCoordinates::PlanarRelative);
        assert_eq!(f.step(&Vector::<4>::new(5.0, 5.0, 1.0, 1.0)), Vector::<4>::new(0.01, 0.03, 1.0, 1.0));
    }
}
