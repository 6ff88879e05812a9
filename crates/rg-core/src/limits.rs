//! Joint limits in the cycle, for a chain's own joint coordinates: a uniform velocity scale and
//! a hard position clamp applied to a resolver's step.
//!
//! 1. **Velocity.** The whole `dq` is scaled by `s = min(1, min_i v_i T / |dq_i|)`, so no joint
//!    moves more than its velocity limit allows in one period `T`. The direction is kept (the
//!    task motion is slowed, not bent) and `s` is reported.
//! 2. **Position.** `q + s·dq` is clamped into `[lower_i, upper_i]`, each joint reported by a bit.
//!    A posture that already lies outside may stay where it is or move back in, never further
//!    out (the interval is widened to include the current `q_i`). With H1 in the objective the
//!    clamp rarely acts; when it does, the task error it causes shows in the next step.
use crate::chain::JointLimits;
use crate::resolver::StepOutput;
use crate::Vector;

/// Per-joint step bounds of one control period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLimiter<const N: usize> {
    /// Lower position limits.
    pub lower: [f64; N],
    /// Upper position limits.
    pub upper: [f64; N],
    /// Largest `|dq_i|` per period: `velocity_i · T`.
    pub max_step: [f64; N],
}

/// What [`JointLimiter::apply`] did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limited<const N: usize> {
    /// The limited next posture.
    pub q_next: Vector<N>,
    /// The velocity scale `s ≤ 1` (0 when `dq` was not finite: the posture is held).
    pub scale: f64,
    /// Bit `i` set: joint `i` was clamped at a position limit.
    pub clamped: u32,
}

impl<const N: usize> JointLimiter<N> {
    const FITS: () = assert!(N <= 32, "JointLimiter reports clamped joints in a u32");

    /// From a chain's limits and the control period `period_s`.
    pub fn new(limits: &[JointLimits; N], period_s: f64) -> Self {
        #[allow(clippy::let_unit_value)]
        let () = Self::FITS;
        Self {
            lower: core::array::from_fn(|i| limits[i].lower),
            upper: core::array::from_fn(|i| limits[i].upper),
            max_step: core::array::from_fn(|i| limits[i].velocity * period_s),
        }
    }

    /// Limit the step `dq` taken from `q` (see the module docs).
    pub fn apply(&self, q: &Vector<N>, dq: &Vector<N>) -> Limited<N> {
        let mut scale: f64 = 1.0;
        if dq.iter().all(|v| v.is_finite()) {
            for i in 0..N {
                let d = dq[i].abs();
                if d > self.max_step[i] {
                    scale = scale.min(self.max_step[i] / d);
                }
            }
        } else {
            scale = 0.0;
        }
        let mut q_next = if scale > 0.0 { q + dq * scale } else { *q };
        let mut clamped = 0;
        for i in 0..N {
            let (lo, hi) = (self.lower[i].min(q[i]), self.upper[i].max(q[i]));
            if q_next[i] < lo {
                q_next[i] = lo;
                clamped |= 1 << i;
            } else if q_next[i] > hi {
                q_next[i] = hi;
                clamped |= 1 << i;
            }
        }
        Limited { q_next, scale, clamped }
    }

    /// [`JointLimiter::apply`] to a resolver's output: `dq` and `q_next` are replaced, `scale`
    /// multiplied; returns the clamped-joint bits.
    pub fn apply_to<const M: usize>(&self, q: &Vector<N>, out: &mut StepOutput<N, M>) -> u32 {
        let l = self.apply(q, &out.dq);
        out.q_next = l.q_next;
        out.dq = l.q_next - q;
        out.scale *= l.scale;
        l.clamped
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn limiter() -> JointLimiter<3> {
        let l = |lower, upper, velocity| JointLimits { lower, upper, velocity };
        JointLimiter::new(&[l(-1.0, 1.0, 2.0), l(-1.0, 1.0, 1.0), l(-0.5, 0.5, 4.0)], 0.01)
    }

    #[test]
    fn scales_uniformly_to_the_slowest_joint() {
        let q = Vector::<3>::zeros();
        // Joint 1 asks for 0.03 with 0.01 allowed: everything is scaled by 1/3.
        let l = limiter().apply(&q, &Vector::<3>::new(0.01, 0.03, -0.02));
        assert!((l.scale - 1.0 / 3.0).abs() < 1e-15);
        assert!((l.q_next - Vector::<3>::new(0.01, 0.03, -0.02) / 3.0).norm() < 1e-15);
        assert_eq!(l.clamped, 0);
        let l = limiter().apply(&q, &Vector::<3>::new(f64::NAN, 0.0, 0.0));
        assert_eq!((l.scale, l.q_next), (0.0, q));
    }

    #[test]
    fn clamps_and_never_moves_further_out() {
        let l = limiter().apply(&Vector::<3>::new(0.995, 0.0, 0.49), &Vector::<3>::new(0.01, 0.0, 0.02));
        assert_eq!(l.scale, 1.0);
        assert_eq!(l.q_next, Vector::<3>::new(1.0, 0.0, 0.5));
        assert_eq!(l.clamped, 0b101);
        // Already outside: holding is allowed, going further out is not, going back in is.
        let out = Vector::<3>::new(1.2, 0.0, 0.0);
        assert_eq!(limiter().apply(&out, &Vector::<3>::new(0.01, 0.0, 0.0)).q_next[0], 1.2);
        assert!((limiter().apply(&out, &Vector::<3>::new(-0.01, 0.0, 0.0)).q_next[0] - 1.19).abs() < 1e-15);
    }
}
