//! The scenarios' objectives: the planar arm's H1, H2 or H3, and a chain's weighted sum.
use core::fmt::Debug;

use rg_core::chain::Frames;
use rg_core::objective::{
    CapsuleClearance, JointRange, Manipulability, Objective, PlanarLinkLineDistance, PlanarManipulability, WeightedSum,
};
use rg_core::Vector;

/// The most obstacle spheres a chain scenario may list (the clearance term's fixed size).
pub const MAX_OBSTACLES: usize = 8;

/// The planar scenario's objective for an `N`-joint arm.
#[derive(Debug, Clone, Copy)]
pub enum ScenarioObjective<const N: usize> {
    /// H1 (eq 25).
    Range(JointRange<N>),
    /// H2 (eq 26).
    Line(PlanarLinkLineDistance<N>),
    /// H3 (eq 27).
    Manip(PlanarManipulability),
}

/// The planar objectives read only `q`, whatever the data.
impl<const N: usize, D> Objective<N, D> for ScenarioObjective<N> {
    fn value_gradient(&self, q: &Vector<N>, _data: &D) -> (f64, Vector<N>) {
        // H1's value and gradient each by its own formula (not its one-pass form), as the
        // paper's runs have always taken them.
        match self {
            Self::Range(h) => (h.value(q), h.gradient(q)),
            Self::Line(h) => (h.value(q), h.gradient(q)),
            Self::Manip(h) => (h.value(q), h.gradient(q)),
        }
    }
    fn value(&self, q: &Vector<N>, _data: &D) -> f64 {
        match self {
            Self::Range(h) => h.value(q),
            Self::Line(h) => h.value(q),
            Self::Manip(h) => h.value(q),
        }
    }
}

/// A chain scenario's objective: the weighted sum ([`WeightedSum`]) of H1, manipulability and
/// capsule clearance, the terms with weight 0 left out.
#[derive(Debug, Clone, Copy)]
pub struct ChainObjective<const N: usize, const M: usize> {
    range: JointRange<N>,
    manipulability: Manipulability<N, M>,
    clearance: CapsuleClearance<N, MAX_OBSTACLES>,
    weights: [f64; 3],
}

impl<const N: usize, const M: usize> ChainObjective<N, M> {
    /// `weights[0]·H1 + weights[1]·manipulability + weights[2]·clearance`; a term of weight
    /// ≤ 0 is not evaluated.
    pub fn new(
        range: JointRange<N>,
        manipulability: Manipulability<N, M>,
        clearance: CapsuleClearance<N, MAX_OBSTACLES>,
        weights: [f64; 3],
    ) -> Self {
        Self { range, manipulability, clearance, weights }
    }

    fn sum<T>(&self, f: impl FnOnce(&WeightedSum<'_, N, Frames<N>>) -> T) -> T {
        let all: [&dyn Objective<N, Frames<N>>; 3] = [&self.range, &self.manipulability, &self.clearance];
        let mut terms: [(f64, &dyn Objective<N, Frames<N>>); 3] = [(0.0, &self.range); 3];
        let mut n = 0;
        for (w, h) in self.weights.iter().zip(all) {
            if *w > 0.0 {
                terms[n] = (*w, h);
                n += 1;
            }
        }
        f(&WeightedSum { terms: &terms[..n] })
    }
}

/// The terms read the chain's frames at `q` (manipulability, clearance) or `q` alone (H1).
impl<const N: usize, const M: usize> Objective<N, Frames<N>> for ChainObjective<N, M> {
    fn value_gradient(&self, q: &Vector<N>, frames: &Frames<N>) -> (f64, Vector<N>) {
        self.sum(|s| s.value_gradient(q, frames))
    }
    fn value(&self, q: &Vector<N>, frames: &Frames<N>) -> f64 {
        self.sum(|s| s.value(q, frames))
    }
}
