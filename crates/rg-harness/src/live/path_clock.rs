//! The streamed path's clock and the lock-step sample order.

/// The streamed path's clock: streaming began at `t0_ns`; a leg takes `leg_s`; the stream
/// ends at `end_s`, slowing to rest over its last `ramp_s` (so a run cut mid-leg still ends at
/// rest, as a planner's trajectory does).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathClock {
    /// CLOCK_MONOTONIC ns of time 0.
    pub t0_ns: u64,
    /// Seconds per leg.
    pub leg_s: f64,
    /// When the stream ends, s.
    pub end_s: f64,
    /// The slow-down before the end, s (0: none; the last leg ends at rest by itself).
    pub ramp_s: f64,
}

impl PathClock {
    /// The path's own time at `tau_s` and its rate `dτ'/dτ`: τ itself until the ramp, then
    /// slowing as `(1 + cos πx)/2` to rest at `end_s`, after which it stands.
    fn warp(&self, tau_s: f64) -> (f64, f64) {
        let start = self.end_s - self.ramp_s;
        if self.ramp_s <= 0.0 || tau_s <= start {
            return (tau_s.min(self.end_s), if tau_s <= self.end_s { 1.0 } else { 0.0 });
        }
        let pi = core::f64::consts::PI;
        let x = ((tau_s - start) / self.ramp_s).min(1.0);
        (start + self.ramp_s * (x / 2.0 + (pi * x).sin() / (2.0 * pi)), 0.5 * (1.0 + (pi * x).cos()))
    }

    /// The path parameter `s ∈ [0, 1]` at `tau_s` seconds and `ds/dτ`: forth and back, each leg
    /// on the cosine law `s = (1 − cos πφ)/2`, in the path's own time (see `PathClock::warp`).
    pub fn parameter(&self, tau_s: f64) -> (f64, f64) {
        let (tau_s, rate) = self.warp(tau_s);
        let (s, ds) = self.leg_parameter(tau_s);
        (s, ds * rate)
    }

    fn leg_parameter(&self, tau_s: f64) -> (f64, f64) {
        let x = (tau_s / self.leg_s).max(0.0);
        let leg = x.floor();
        let phi = x - leg;
        let u = 0.5 * (1.0 - (core::f64::consts::PI * phi).cos());
        let du = 0.5 * core::f64::consts::PI * (core::f64::consts::PI * phi).sin() / self.leg_s;
        if leg as u64 % 2 == 0 {
            (u, du)
        } else {
            (1.0 - u, -du)
        }
    }

    /// The path point at `tau_s` and the task velocity there (`task_delta` units per second).
    pub fn point(&self, model: &dyn rg_config::model::Evaluate, tau_s: f64) -> (Vec<f64>, Vec<f64>) {
        let (s, ds) = self.parameter(tau_s);
        let p = model.path_point(s);
        let h = 1e-6;
        let (a, b) = ((s - h).max(0.0), (s + h).min(1.0));
        let d = model.task_delta(&model.path_point(a), &model.path_point(b));
        let v = d.iter().map(|x| x / (b - a) * ds).collect();
        (p, v)
    }
}

/// The path sample of setpoint `n` (n ≥ 1): forth and back along the scenario's samples.
pub fn sample_index(n: u64, samples: usize) -> usize {
    let leg = (samples.max(2) - 1) as u64;
    let i = n % (2 * leg);
    (if i <= leg { i } else { 2 * leg - i }) as usize
}
