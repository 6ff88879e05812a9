//! The end-effector paths a scenario may run, and where each one is at `s ∈ [0, 1]`.
use rg_core::kinematics::Kinematics;
use rg_core::Vector;

/// The end-effector path.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields))]
pub enum PathSpec {
    /// Straight segment from `f(q^0)` to `to`, uniformly sampled (SO(3) for the rotation part).
    Line {
        /// End point, M task coordinates.
        to: Vec<f64>,
    },
    /// One lap of a circle through `f(q^0)`, orientation held.
    Circle {
        /// Radius (> 0).
        radius: f64,
        /// Normal of the circle's plane (chains; the planar arm's plane is its own).
        #[cfg_attr(feature = "serde", serde(default = "default_normal"))]
        normal: [f64; 3],
    },
    /// Keep the end effector at `f(q^0)`: a self-motion. (A struct variant with no fields,
    /// not a unit one: serde's `deny_unknown_fields` skips a tagged unit variant, which would
    /// take `kind = "hold"` with any other key in silence.)
    Hold {},
}

#[cfg(feature = "serde")]
fn default_normal() -> [f64; 3] {
    [1.0, 0.0, 0.0]
}

impl PathSpec {
    /// The path at `s ∈ [0, 1]` from `p0 = f(q^0)`, for a task whose last `rotation_rows`
    /// coordinates are an orientation.
    pub fn point<K, const N: usize, const M: usize>(
        &self,
        kin: &K,
        p0: &Vector<M>,
        s: f64,
        rotation_rows: usize,
    ) -> Vector<M>
    where
        K: Kinematics<N, M>,
    {
        match self {
            PathSpec::Hold {} => *p0,
            PathSpec::Line { to } => {
                let to = Vector::<M>::from_fn(|i, _| to.get(i).copied().unwrap_or(f64::NAN));
                kin.task_step(p0, &(kin.task_delta(p0, &to) * s))
            }
            PathSpec::Circle { radius, normal } => {
                let (u, v) = if M == 2 { ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0]) } else { plane_axes(normal) };
                let a = 2.0 * core::f64::consts::PI * s;
                let (c, sn) = ((a.cos() - 1.0) * radius, a.sin() * radius);
                let d = Vector::<M>::from_fn(
                    |i, _| if i < 3 && i < M - rotation_rows { c * u[i] + sn * v[i] } else { 0.0 },
                );
                kin.task_step(p0, &d)
            }
        }
    }
}

/// Two orthonormal axes `u`, `v` spanning the plane normal to `n`, with `u × v = n/|n|`: `u` is
/// the base axis least aligned with `n`, made orthogonal to it (for `n = x`: `u = y`, `v = z`).
fn plane_axes(n: &[f64; 3]) -> ([f64; 3], [f64; 3]) {
    let n = Vector::<3>::new(n[0], n[1], n[2]).normalize();
    let mut k = 0;
    for i in 1..3 {
        if n[i].abs() < n[k].abs() {
            k = i;
        }
    }
    let e = Vector::<3>::from_fn(|i, _| if i == k { 1.0 } else { 0.0 });
    let u = (e - n * n.dot(&e)).normalize();
    let v = n.cross(&u);
    ([u[0], u[1], u[2]], [v[0], v[1], v[2]])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plane_axes_are_orthonormal_and_right_handed() {
        for n in [[1.0, 0.0, 0.0], [0.0, 0.0, 2.0], [0.3, -0.4, 0.5]] {
            let (u, v) = plane_axes(&n);
            let (u, v) = (Vector::<3>::from(u), Vector::<3>::from(v));
            let n = Vector::<3>::from(n).normalize();
            assert!(u.dot(&n).abs() < 1e-15 && v.dot(&n).abs() < 1e-15 && u.dot(&v).abs() < 1e-15);
            assert!((u.cross(&v) - n).norm() < 1e-15);
        }
        assert_eq!(plane_axes(&[1.0, 0.0, 0.0]), ([0.0, 1.0, 0.0], [0.0, 0.0, 1.0]));
    }
}
