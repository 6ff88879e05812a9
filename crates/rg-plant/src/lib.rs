//! `rg-plant`: a loopback stand-in for the robot's servos.
//!
//! [`Servo`] is the per-joint model; the binary runs it at the plant's rate on the same
//! services a real servo driver uses (it reads `rg/<i>/reference`, publishes `rg/<i>/state`).
#![deny(missing_docs)]

use rg_config::system::{PlantConfig, PlantModel};
use rg_ipc::MAX_JOINTS;

/// The joints of the emulated robot.
///
/// * `Ideal`: `q = q_ref` at each tick.
/// * `Servo`: per joint `q̈ = ω²(q_ref − q) − 2ω q̇` (critically damped, `ω = 2π·bandwidth`),
///   `|q̈| ≤ a_max,i`, `|q̇| ≤ v_max,i` per joint (each joint's limits capped by the plant's
///   `max_velocity` and `max_acceleration`, see [`Servo::with_joint_limits`]), integrated semi-implicitly (velocity first) with the plant's
///   period. The configuration keeps `ω·dt ≤ 0.5`, well inside this integrator's stable range.
///   A step large enough to saturate the limits brakes a little late and overshoots by a
///   few percent (6 % for a 1 rad step at 3 rad/s, 30 rad/s²: the velocity limit holds the error back while the loop winds up its demand), as a real
///   saturated servo loop does.
#[derive(Debug, Clone)]
pub struct Servo {
    n: usize,
    model: PlantModel,
    omega: f64,
    v_max: [f64; MAX_JOINTS],
    a_max: [f64; MAX_JOINTS],
    dt: f64,
    q: [f64; MAX_JOINTS],
    v: [f64; MAX_JOINTS],
}

impl Servo {
    /// `n` joints (at most [`MAX_JOINTS`]) starting at rest at `q0`.
    pub fn new(config: &PlantConfig, q0: &[f64]) -> Self {
        let n = q0.len().min(MAX_JOINTS);
        let mut q = [0.0; MAX_JOINTS];
        q[..n].copy_from_slice(&q0[..n]);
        Self {
            n,
            model: config.model,
            omega: 2.0 * core::f64::consts::PI * config.bandwidth_hz,
            v_max: [config.max_velocity; MAX_JOINTS],
            a_max: [config.max_acceleration; MAX_JOINTS],
            dt: 1.0 / config.rate_hz,
            q,
            v: [0.0; MAX_JOINTS],
        }
    }

    /// Cap joint `i`'s velocity at `velocity[i]` and its acceleration at `acceleration[i]` (the
    /// robot model's limits; missing entries keep the plant's).
    pub fn with_joint_limits(mut self, velocity: &[f64], acceleration: &[f64]) -> Self {
        for (v, l) in self.v_max.iter_mut().zip(velocity) {
            *v = v.min(*l);
        }
        for (a, l) in self.a_max.iter_mut().zip(acceleration) {
            *a = a.min(*l);
        }
        self
    }

    /// Number of joints.
    pub fn joints(&self) -> usize {
        self.n
    }

    /// Joint positions (all [`MAX_JOINTS`] entries; those past [`Servo::joints`] are 0).
    pub fn q(&self) -> &[f64; MAX_JOINTS] {
        &self.q
    }

    /// Joint velocities.
    pub fn v(&self) -> &[f64; MAX_JOINTS] {
        &self.v
    }

    /// One period toward `q_ref` (its first [`Servo::joints`] entries). Non-finite entries are
    /// ignored (that joint holds).
    pub fn tick(&mut self, q_ref: &[f64; MAX_JOINTS]) {
        for (i, &target) in q_ref.iter().enumerate().take(self.n) {
            if !target.is_finite() {
                self.v[i] = 0.0;
                continue;
            }
            match self.model {
                PlantModel::Ideal => {
                    self.v[i] = (target - self.q[i]) / self.dt;
                    self.q[i] = target;
                }
                // Refused at start-up (`rg-plant`'s main): MuJoCo is a peer of its own.
                PlantModel::Mujoco => {}
                PlantModel::Servo => {
                    let w = self.omega;
                    let (v_max, a_max) = (self.v_max[i], self.a_max[i]);
                    let a = (w * w * (target - self.q[i]) - 2.0 * w * self.v[i]).clamp(-a_max, a_max);
                    self.v[i] = (self.v[i] + a * self.dt).clamp(-v_max, v_max);
                    self.q[i] += self.v[i] * self.dt;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn config(model: PlantModel) -> PlantConfig {
        PlantConfig { model, ..PlantConfig::default() }
    }

    #[test]
    fn ideal_follows_exactly() {
        let mut s = Servo::new(&config(PlantModel::Ideal), &[0.0, 1.0]);
        let mut r = [0.0; MAX_JOINTS];
        r[0] = 0.5;
        r[1] = f64::NAN;
        s.tick(&r);
        assert_eq!(&s.q()[..2], &[0.5, 1.0]);
    }

    /// Step `size` rad from rest: (largest position, peak |v|, peak |a|, final position).
    fn step(cfg: &PlantConfig, size: f64) -> (f64, f64, f64, f64) {
        let mut s = Servo::new(cfg, &[0.0]);
        let mut r = [0.0; MAX_JOINTS];
        r[0] = size;
        let (mut peak_q, mut peak_v, mut peak_a, mut prev_v) = (0.0f64, 0.0f64, 0.0f64, 0.0);
        for _ in 0..5000 {
            s.tick(&r);
            peak_q = peak_q.max(s.q()[0]);
            peak_v = peak_v.max(s.v()[0].abs());
            peak_a = peak_a.max(((s.v()[0] - prev_v) * cfg.rate_hz).abs());
            prev_v = s.v()[0];
        }
        (peak_q, peak_v, peak_a, s.q()[0])
    }

    #[test]
    fn servo_is_critically_damped_in_its_linear_range() {
        let cfg = config(PlantModel::Servo);
        let size = 0.005; // peak acceleration ω²·size ≈ 20 rad/s² < 30: no limit reached
        let (peak_q, peak_v, peak_a, last) = step(&cfg, size);
        assert!(peak_a < cfg.max_acceleration && peak_v < cfg.max_velocity);
        assert!(peak_q <= size * (1.0 + 1e-3), "overshoot {}", peak_q / size - 1.0);
        assert!((last - size).abs() < 1e-9 * size.max(1.0));
    }

    #[test]
    fn each_joint_keeps_its_own_limits() {
        let cfg = config(PlantModel::Servo);
        let mut s = Servo::new(&cfg, &[0.0, 0.0]).with_joint_limits(&[1.0, 5.0], &[4.0, 100.0]);
        let mut r = [0.0; MAX_JOINTS];
        r[..2].copy_from_slice(&[1.0, 1.0]);
        let (mut peak, mut prev) = ([0.0f64; 2], [0.0; 2]);
        for _ in 0..3000 {
            s.tick(&r);
            for i in 0..2 {
                peak[i] = peak[i].max(s.v()[i].abs());
                assert!(((s.v()[i] - prev[i]) * cfg.rate_hz).abs() <= [4.0, 30.0][i] + 1e-9, "joint {i}");
                prev[i] = s.v()[i];
            }
        }
        assert!(
            peak[0] <= 1.0 + 1e-12 && peak[1] <= 3.0 + 1e-12,
            "{peak:?}: joint 1 its own 1 rad/s, joint 2 the plant's 3"
        );
    }

    #[test]
    fn saturated_servo_respects_its_limits_and_settles() {
        let cfg = config(PlantModel::Servo);
        let (peak_q, peak_v, peak_a, last) = step(&cfg, 1.0);
        assert!(peak_v <= cfg.max_velocity + 1e-12, "{peak_v}");
        assert!(peak_a <= cfg.max_acceleration + 1e-9, "{peak_a}");
        // Saturated, it brakes late: about 6 % overshoot, as documented.
        assert!(peak_q < 1.1, "{peak_q}");
        assert!((last - 1.0).abs() < 1e-6, "{last}");
    }
}
