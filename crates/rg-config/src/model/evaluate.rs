//! A model seen through slices, for the code off the hot path.

use rg_core::kinematics::{Kinematics, Reach};
use rg_core::objective::Objective;
use rg_core::Vector;

use rg_model::{JointCaps, Model};

/// A model seen through slices: joint vectors of [`Evaluate::joints`] entries, task vectors of
/// [`Evaluate::task_dim`] (missing entries read as NaN).
pub trait Evaluate: Send {
    /// N.
    fn joints(&self) -> usize;
    /// M.
    fn task_dim(&self) -> usize;
    /// Rows of the task that are an orientation (the last ones).
    fn rotation_rows(&self) -> usize;
    /// `q^0`.
    fn start(&self) -> Vec<f64>;
    /// `f(q)`.
    fn task_at(&self, q: &[f64]) -> Vec<f64>;
    /// `H(q)`.
    fn objective_at(&self, q: &[f64]) -> f64;
    /// Position and orientation error of `q` against `target`.
    fn errors_at(&self, q: &[f64], target: &[f64]) -> (f64, f64);
    /// Path sample `k`.
    fn target(&self, k: usize) -> Vec<f64>;
    /// The path at `s ∈ [0, 1]`.
    fn path_point(&self, s: f64) -> Vec<f64>;
    /// Number of path samples.
    fn samples(&self) -> usize;
    /// `task_delta(from, to)`.
    fn task_delta(&self, from: &[f64], to: &[f64]) -> Vec<f64>;
    /// Velocity, acceleration and jerk bounds per joint under `caps` (`JointBounds::capped`),
    /// each in its joint's unit.
    fn capped_rates(&self, caps: &JointCaps) -> [Vec<f64>; 3];
    /// `task_step(from, delta)`.
    fn task_step(&self, from: &[f64], delta: &[f64]) -> Vec<f64>;
    /// The smallest distance of `q` to a joint limit (negative: outside; `+∞` without limits).
    fn limit_margin(&self, q: &[f64]) -> f64;
    /// The coordinates the limits bound: the planar arm's relative angles, a chain's `q`.
    fn limited(&self, q: &[f64]) -> Vec<f64>;
    /// Lower and upper limits (in the bounds' coordinates) and velocity limits.
    fn bounds(&self) -> (Vec<f64>, Vec<f64>, Vec<f64>);
    /// The reach.
    fn reach(&self) -> Reach;
}

fn vector<const D: usize>(v: &[f64]) -> Vector<D> {
    Vector::<D>::from_fn(|i, _| v.get(i).copied().unwrap_or(f64::NAN))
}

impl<K, O, const N: usize, const M: usize> Evaluate for Model<K, O, N, M>
where
    K: Kinematics<N, M> + Send,
    O: Objective<N, K::Data> + Send,
{
    fn joints(&self) -> usize {
        N
    }
    fn task_dim(&self) -> usize {
        M
    }
    fn rotation_rows(&self) -> usize {
        self.rotation_rows
    }
    fn start(&self) -> Vec<f64> {
        self.start.as_slice().to_vec()
    }
    fn task_at(&self, q: &[f64]) -> Vec<f64> {
        self.kinematics.task(&vector(q)).as_slice().to_vec()
    }
    fn objective_at(&self, q: &[f64]) -> f64 {
        let q = vector(q);
        self.objective.value(&q, &self.kinematics.data_at(&q))
    }
    fn errors_at(&self, q: &[f64], target: &[f64]) -> (f64, f64) {
        let t = self.kinematics.target(&vector(target));
        self.split_error(&self.kinematics.error(&vector(q), &t))
    }
    fn target(&self, k: usize) -> Vec<f64> {
        Model::target(self, &self.p0(), k).as_slice().to_vec()
    }
    fn path_point(&self, s: f64) -> Vec<f64> {
        Model::path_point(self, &self.p0(), s).as_slice().to_vec()
    }
    fn samples(&self) -> usize {
        self.samples
    }
    fn task_delta(&self, from: &[f64], to: &[f64]) -> Vec<f64> {
        self.kinematics.task_delta(&vector(from), &vector(to)).as_slice().to_vec()
    }
    fn capped_rates(&self, caps: &JointCaps) -> [Vec<f64>; 3] {
        let b = self.bounds.capped(caps);
        [b.velocity.to_vec(), b.acceleration.to_vec(), b.jerk.to_vec()]
    }
    fn task_step(&self, from: &[f64], delta: &[f64]) -> Vec<f64> {
        self.kinematics.task_step(&vector(from), &vector(delta)).as_slice().to_vec()
    }
    fn limit_margin(&self, q: &[f64]) -> f64 {
        self.bounds.limiter(1.0, &JointCaps::NONE).margin(&vector(q))
    }
    fn limited(&self, q: &[f64]) -> Vec<f64> {
        self.bounds.coordinates.limited(&vector::<N>(q)).as_slice().to_vec()
    }
    fn bounds(&self) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        (self.bounds.lower.to_vec(), self.bounds.upper.to_vec(), self.bounds.velocity.to_vec())
    }
    fn reach(&self) -> Reach {
        self.reach
    }
}
