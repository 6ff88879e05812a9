//! The system configuration (`config/default.toml` and friends), read by all three processes.
//!
//! Its keys (`instance`, `domain`, `scenario` or `[robot]`, `[controller]`, `[plant]`,
//! `[harness]`, `[services]`), each with its unit, default and allowed range, and the rules
//! that tie them together, are documented in one place: `config/README.md`
//! (`crates/rg-config/tests/docs.rs` fails when that page and [`ControllerConfig`],
//! [`PlantConfig`], [`HarnessConfig`] or [`ServicesConfig`] disagree).
//!
//! A **deployment** config names no scenario: a `[robot]` table holds the arm (a chain
//! scenario's keys without its demo: `robot`, `tip`, `task`, `tool`, `[robot.joint_limits]`,
//! `[robot.objectives]`, `[[robot.obstacles]]`, `[robot.resolver]`, `alpha`), the controller
//! follows whichever planner streams setpoints and starts where the robot stands
//! (`config/deploy_panda.toml`).
//!
//! Every table and key is optional but `scenario` (or `[robot]`); unknown keys are refused. Errors name the
//! file and the dotted key, with the allowed range.
use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::scenario::{Method, Scenario};
use crate::ConfigError;
use rg_core::smooth_target::TaskBounds;
use rg_ipc::time::Duration;
use rg_model::{Caps, JointCaps, Settings, StreamSettings};
pub use rg_model::{FaultReset, Mode};

/// Where the controller's first reference stands.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum StartPosture {
    /// At the first valid joint state of the plant or servo driver: nothing is published before
    /// it arrives, and none within `start_timeout_ms` ends start-up (exit 3).
    Measured,
    /// At the scenario's `start`, without waiting: for a run with no plant. A robot standing
    /// elsewhere would be commanded to jump, which its driver refuses.
    Scenario,
}

/// The servo model of the plant.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PlantModel {
    /// `q = q_ref` at each plant tick.
    Ideal,
    /// Per joint a critically damped second-order servo with velocity and acceleration limits.
    Servo,
    /// MuJoCo's rigid-body dynamics of `plant.urdf` (masses, gravity, torque limits): a Python
    /// peer on the contract (`crates/rg-plant/python/mujoco_plant.py`), which `rg-harness run`
    /// starts in a virtual environment it makes under `target/` on first use. `rg-plant`
    /// refuses it.
    Mujoco,
}

/// `plant.damping`: what the MuJoCo plant's joint PD damps.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PlantDamping {
    /// The velocity error against the reference's velocity (differenced from the last two
    /// references): a joint following a moving reference does not lag it.
    #[default]
    Reference,
    /// The joint's velocity, toward rest, as libfranka's joint impedance example: a joint
    /// moving at `v` lags its reference by `kd·v/kp`.
    Rest,
}

impl PlantDamping {
    /// The name in the config (and the MuJoCo plant's `--damping`).
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Reference => "reference",
            Self::Rest => "rest",
        }
    }
}

/// `[controller]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControllerConfig {
    /// Cycle rate, Hz.
    pub rate_hz: f64,
    /// Loop mode.
    pub mode: Mode,
    /// Resolver.
    pub method: Method,
    /// Gradient step per cycle; the scenario's α when absent (and no `alpha_per_s`).
    pub alpha: Option<f64>,
    /// Gradient step per second: the cycle's α is `alpha_per_s / rate_hz`, so the self-motion
    /// (`dq_b = α ∇H'`, eq 11, once a cycle) moves as fast at 1 kHz as at 10 kHz. Exclusive
    /// with `alpha`.
    pub alpha_per_s: Option<f64>,
    /// Core to pin the cycle thread to.
    pub cpu: Option<usize>,
    /// SCHED_FIFO priority (0: normal scheduling).
    pub fifo_priority: i32,
    /// `mlockall`.
    pub lock_memory: bool,
    /// Busy-wait before each deadline, µs.
    pub spin_us: u64,
    /// With `spin_us > 0`: when the spin starts, run the cycle once on a copy of the controller
    /// (and look at the setpoint subscriber), so that its code and data are in the caches when
    /// the deadline comes (`rg_controller::runner`). It costs a cycle's CPU each period on top
    /// of the spin's; opt-in, and under SCHED_FIFO only on an isolated core, as the spin.
    pub warm_up: bool,
    /// Triggered mode: busy-poll the `setpoint_ready` event for this long before blocking, µs
    /// (the opt-in low-latency wait; 0: block at once).
    pub poll_us: u64,
    /// The pinned core is isolated from other work (`isolcpus`/`nohz_full`): busy-waiting under
    /// SCHED_FIFO (`spin_us`, `poll_us` with `fifo_priority > 0`) is allowed only then, since on
    /// a shared core a spinning real-time thread starves everything else.
    pub isolated_core: bool,
    /// Closed loop: age after which a joint state no longer counts, ms.
    pub state_timeout_ms: f64,
    /// Closed loop: consecutive `PLANT_LOST` cycles (after a first state) that latch a fault.
    pub plant_lost_cycles: u32,
    /// Where the first reference stands.
    pub start: StartPosture,
    /// `start = "measured"`: how long start-up waits for the first joint state, ms.
    pub start_timeout_ms: f64,
    /// Largest `|q_ref_i − q_measured_i|`, rad, before `following_error_cycles` in a row latch
    /// the `following_error` fault (0: off). It must allow the servos' lag: a critically damped
    /// servo of natural frequency `ω` lags `2v/ω` behind a reference moving at `v`.
    pub following_error: f64,
    /// Consecutive cycles over `following_error` that latch the fault.
    pub following_error_cycles: u32,
    /// Age of the newest valid setpoint after which the posture is held (`STALE`), ms.
    pub setpoint_timeout_ms: f64,
    /// Fastest translation of the target, m/s (the planar arm: its length unit per s).
    pub max_task_speed: f64,
    /// Largest acceleration of the target's translation, m/s².
    pub max_task_acceleration: f64,
    /// Largest jerk of the target's translation, m/s³.
    pub max_task_jerk: f64,
    /// Fastest rotation of a pose task's target, rad/s.
    pub max_rotation_speed: f64,
    /// Largest angular acceleration of a pose task's target, rad/s².
    pub max_rotation_acceleration: f64,
    /// Largest angular jerk of a pose task's target, rad/s³.
    pub max_rotation_jerk: f64,
    /// Cap on every revolute joint's velocity limit, rad/s: the planar arm's joints all get it; a
    /// chain's revolute joint `i` gets `min(model velocity_i, max_joint_velocity)`.
    pub max_joint_velocity: f64,
    /// Cap on every joint's acceleration limit, rad/s², as `max_joint_velocity` is on velocity.
    pub max_joint_acceleration: f64,
    /// Cap on every joint's jerk limit, rad/s³, as `max_joint_velocity` is on velocity (a URDF
    /// has no jerk limits: its joints get this cap alone).
    pub max_joint_jerk: f64,
    /// Cap on every prismatic joint's velocity limit, m/s, as `max_joint_velocity` is on a
    /// revolute joint's. Our default, 0.5 m/s, is a typical linear axis beside an arm.
    pub max_prismatic_velocity: f64,
    /// Cap on every prismatic joint's acceleration limit, m/s² (default 2.0).
    pub max_prismatic_acceleration: f64,
    /// Cap on every prismatic joint's jerk limit, m/s³ (default 1000: the Panda's ratio of jerk
    /// to acceleration, 500 /s).
    pub max_prismatic_jerk: f64,
    /// The per-cycle target is the setpoint stream at `now − interpolation_delay_ms`, ms
    /// (latency traded for smoothness, as UR's `lookahead_time`).
    pub interpolation_delay_ms: f64,
    /// Past the newest setpoint the target moves on with that setpoint's velocity for at most
    /// this long, ms, then stops (0: it stops at the newest setpoint).
    pub max_extrapolation_ms: f64,
    /// 0: follow the first setpoint publisher heard until it is silent for the setpoint timeout
    /// or releases; otherwise only setpoints whose `source_id` is this.
    pub setpoint_source: u32,
    /// Periods an overrun burst may skip before a fault latches (0: never).
    pub overrun_fault_periods: u64,
    /// How a latched fault is cleared.
    pub fault_reset: FaultReset,
    /// The black box keeps this long of every cycle's inputs and outputs, s (0: no recorder).
    pub record_seconds: f64,
    /// Where recordings are written (empty: `<temp dir>/rg-recordings`; relative to the
    /// working directory).
    pub record_dir: String,
}

impl Default for ControllerConfig {
    fn default() -> Self {
        Self {
            rate_hz: 1000.0,
            mode: Mode::OpenLoop,
            method: Method::Rg,
            alpha: None,
            alpha_per_s: None,
            cpu: None,
            fifo_priority: 0,
            lock_memory: true,
            spin_us: 0,
            warm_up: false,
            poll_us: 0,
            isolated_core: false,
            record_seconds: 4.0,
            record_dir: String::new(),
            state_timeout_ms: 20.0,
            plant_lost_cycles: 20,
            start: StartPosture::Measured,
            start_timeout_ms: 5000.0,
            following_error: 0.2,
            following_error_cycles: 50,
            setpoint_timeout_ms: 100.0,
            // Franka's Cartesian limits (the Panda's datasheet).
            max_task_speed: 1.7,
            max_task_acceleration: 13.0,
            max_task_jerk: 6500.0,
            max_rotation_speed: 2.5,
            max_rotation_acceleration: 25.0,
            max_rotation_jerk: 12_500.0,
            max_joint_velocity: 3.0,
            max_joint_acceleration: 30.0,
            max_joint_jerk: 10_000.0,
            max_prismatic_velocity: 0.5,
            max_prismatic_acceleration: 2.0,
            max_prismatic_jerk: 1000.0,
            interpolation_delay_ms: 0.0,
            max_extrapolation_ms: 0.0,
            setpoint_source: 0,
            overrun_fault_periods: 0,
            fault_reset: FaultReset::Command,
        }
    }
}

impl ControllerConfig {
    /// The caps on every joint's velocity, acceleration and jerk, per joint kind (the cycle's
    /// [`Settings::caps`]).
    pub fn caps(&self) -> JointCaps {
        JointCaps {
            revolute: Caps {
                velocity: self.max_joint_velocity,
                acceleration: self.max_joint_acceleration,
                jerk: self.max_joint_jerk,
            },
            prismatic: Caps {
                velocity: self.max_prismatic_velocity,
                acceleration: self.max_prismatic_acceleration,
                jerk: self.max_prismatic_jerk,
            },
        }
    }

    /// The cycle's settings: these keys in cycle units, with gradient step `alpha` per cycle
    /// ([`SystemConfig::alpha`]).
    pub fn settings(&self, alpha: f64) -> Settings {
        let period_s = 1.0 / self.rate_hz;
        let ms = Duration::from_ms;
        Settings {
            mode: self.mode,
            alpha,
            period_s,
            state_timeout: ms(self.state_timeout_ms),
            plant_lost_cycles: self.plant_lost_cycles,
            following_error: if self.following_error > 0.0 { self.following_error } else { f64::INFINITY },
            following_error_cycles: self.following_error_cycles,
            setpoint_timeout: ms(self.setpoint_timeout_ms),
            task: TaskBounds::per_period(
                period_s,
                [self.max_task_speed, self.max_rotation_speed],
                [self.max_task_acceleration, self.max_rotation_acceleration],
                [self.max_task_jerk, self.max_rotation_jerk],
            ),
            caps: self.caps(),
            stream: StreamSettings {
                delay: ms(self.interpolation_delay_ms),
                max_extrapolation: ms(self.max_extrapolation_ms),
                handover: ms(self.setpoint_timeout_ms),
                source_id: self.setpoint_source,
            },
            overrun_fault_periods: self.overrun_fault_periods,
            fault_reset: self.fault_reset,
        }
    }
}

/// `[plant]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlantConfig {
    /// Tick rate, Hz.
    pub rate_hz: f64,
    /// Servo model.
    pub model: PlantModel,
    /// Servo natural frequency, Hz.
    pub bandwidth_hz: f64,
    /// Servo velocity limit, rad/s.
    pub max_velocity: f64,
    /// Servo acceleration limit, rad/s².
    pub max_acceleration: f64,
    /// `model = "mujoco"`: the robot's URDF with inertials, relative to the config file (as
    /// read: [`SystemConfig::plant_urdf`] resolves it).
    pub urdf: String,
    /// `model = "mujoco"`: what the joint PD damps.
    pub damping: PlantDamping,
}

impl Default for PlantConfig {
    fn default() -> Self {
        Self {
            rate_hz: 1000.0,
            model: PlantModel::Ideal,
            bandwidth_hz: 10.0,
            max_velocity: 3.0,
            max_acceleration: 30.0,
            urdf: String::new(),
            damping: PlantDamping::Reference,
        }
    }
}

/// `[services]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ServicesConfig {
    /// Foreign peers every service has room for (`rg_ipc::ports::Capacity::peers`).
    pub peers: usize,
}

impl Default for ServicesConfig {
    fn default() -> Self {
        Self { peers: rg_ipc::ports::Capacity::DEFAULT.peers }
    }
}

/// `[harness]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HarnessConfig {
    /// Run length, s.
    pub duration_s: f64,
    /// Setpoint rate, Hz (one path sample each).
    pub setpoint_rate_hz: f64,
    /// Wait for each setpoint's reference before sending the next.
    pub lock_step: bool,
    /// Stop after this many legs of the path (forth = 1, forth and back = 2) instead of after
    /// `duration_s`.
    pub passes: Option<u32>,
}

impl Default for HarnessConfig {
    fn default() -> Self {
        Self { duration_s: 5.0, setpoint_rate_hz: 1000.0, lock_step: false, passes: None }
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    #[serde(default = "default_instance")]
    instance: String,
    #[serde(default)]
    domain: String,
    scenario: Option<PathBuf>,
    robot: Option<toml::Table>,
    #[serde(default)]
    controller: ControllerConfig,
    #[serde(default)]
    plant: PlantConfig,
    #[serde(default)]
    harness: HarnessConfig,
    #[serde(default)]
    services: ServicesConfig,
}

fn default_instance() -> String {
    "default".into()
}

/// A loaded and checked system configuration.
#[derive(Debug, Clone)]
pub struct SystemConfig {
    /// The file it came from.
    pub path: PathBuf,
    /// Its text, as parsed (what a black-box recording keeps of it).
    pub text: String,
    /// Instance name (checked by `rg_ipc::ServiceNames`).
    pub instance: String,
    /// The iceoryx2 domain (`rg_ipc::ports::set_domain`; empty: iceoryx2's default).
    pub domain: String,
    /// The scenario file (resolved against the config file's directory); a deployment's is
    /// the config file itself.
    pub scenario_path: PathBuf,
    /// The scenario: a demo's, or a deployment's arm with no path of its own
    /// ([`Scenario::deployment`]).
    pub scenario: Scenario,
    /// A deployment config: a `[robot]` table and no scenario file. The controller follows
    /// whatever planner streams setpoints and starts where the robot stands; `rg-harness run`,
    /// which streams a scenario's path, refuses it.
    pub deployment: bool,
    /// `[controller]`.
    pub controller: ControllerConfig,
    /// `[plant]`.
    pub plant: PlantConfig,
    /// `[harness]`.
    pub harness: HarnessConfig,
    /// `[services]`.
    pub services: ServicesConfig,
}

/// Highest rate any process accepts, Hz.
pub const MAX_RATE_HZ: f64 = 100_000.0;
/// Longest `interpolation_delay_ms` and `max_extrapolation_ms`, ms.
pub const MAX_STREAM_MS: f64 = 500.0;

impl SystemConfig {
    /// Read and check `path` and the scenario it names.
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        Self::parse(&ConfigError::read(path)?, path)
    }

    /// Parse and check config text; `path` locates the scenario and is used in messages.
    pub fn parse(text: &str, path: &Path) -> Result<Self, ConfigError> {
        let file: File = ConfigError::parse_toml(text, path)?;
        let bad =
            |key: &str, message: String| Err(ConfigError::Invalid { path: path.into(), key: key.into(), message });
        if let Err(e) = rg_ipc::ServiceNames::new(&file.instance) {
            return bad("instance", e.to_string());
        }
        if let Err(e) = rg_ipc::ports::check_domain(&file.domain) {
            return bad("domain", e.to_string());
        }
        let rate = |key: &str, v: f64| {
            if v.is_finite() && v > 0.0 && v <= MAX_RATE_HZ {
                Ok(())
            } else {
                Err(ConfigError::Invalid {
                    path: path.into(),
                    key: key.into(),
                    message: format!("is {v}; allowed > 0 to {MAX_RATE_HZ}"),
                })
            }
        };
        let c = &file.controller;
        rate("controller.rate_hz", c.rate_hz)?;
        if let Some(a) = c.alpha {
            if !(a.is_finite() && a > 0.0) {
                return bad("controller.alpha", format!("is {a}; must be finite and > 0"));
            }
        }
        if let Some(a) = c.alpha_per_s {
            if !(a.is_finite() && a > 0.0) {
                return bad("controller.alpha_per_s", format!("is {a}; must be finite and > 0, 1/s"));
            }
            if c.alpha.is_some() {
                return bad("controller.alpha_per_s", "is set with alpha: set one of the two".into());
            }
        }
        if !(0..=99).contains(&c.fifo_priority) {
            return bad("controller.fifo_priority", format!("is {}; allowed 0 (off) to 99", c.fifo_priority));
        }
        let period_us = 1e6 / c.rate_hz;
        if c.spin_us as f64 >= period_us {
            return bad(
                "controller.spin_us",
                format!("is {}; must be below the period ({period_us:.0} µs)", c.spin_us),
            );
        }
        if c.warm_up && (c.spin_us == 0 || c.mode == Mode::Triggered) {
            return bad(
                "controller.warm_up",
                format!(
                    "is true with spin_us = {} and mode = {}: the warm-up runs when the spin before a deadline starts, so it needs spin_us > 0 and a clocked mode",
                    c.spin_us,
                    c.mode.as_str()
                ),
            );
        }
        if !(0.0..=60.0).contains(&c.record_seconds) {
            return bad("controller.record_seconds", format!("is {}; allowed 0 (off) to 60", c.record_seconds));
        }
        if c.poll_us > 100_000 {
            return bad("controller.poll_us", format!("is {}; allowed 0 (off) to 100000", c.poll_us));
        }
        if c.fifo_priority > 0 && (c.spin_us > 0 || c.poll_us > 0) && !(c.isolated_core && c.cpu.is_some()) {
            return bad(
                "controller.fifo_priority",
                format!(
                    "is {} with spin_us = {} and poll_us = {}: busy-waiting under SCHED_FIFO needs a core of its own (set cpu and isolated_core = true), else set fifo_priority = 0 or the busy-waits to 0",
                    c.fifo_priority, c.spin_us, c.poll_us
                ),
            );
        }
        for (key, v) in [
            ("controller.state_timeout_ms", c.state_timeout_ms),
            ("controller.setpoint_timeout_ms", c.setpoint_timeout_ms),
            ("controller.max_task_speed", c.max_task_speed),
            ("controller.max_task_acceleration", c.max_task_acceleration),
            ("controller.max_task_jerk", c.max_task_jerk),
            ("controller.max_rotation_speed", c.max_rotation_speed),
            ("controller.max_rotation_acceleration", c.max_rotation_acceleration),
            ("controller.max_rotation_jerk", c.max_rotation_jerk),
            ("controller.max_joint_velocity", c.max_joint_velocity),
            ("controller.max_joint_acceleration", c.max_joint_acceleration),
            ("controller.max_joint_jerk", c.max_joint_jerk),
            ("controller.max_prismatic_velocity", c.max_prismatic_velocity),
            ("controller.max_prismatic_acceleration", c.max_prismatic_acceleration),
            ("controller.max_prismatic_jerk", c.max_prismatic_jerk),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return bad(key, format!("is {v}; must be finite and > 0"));
            }
        }
        for (key, v) in [
            ("controller.interpolation_delay_ms", c.interpolation_delay_ms),
            ("controller.max_extrapolation_ms", c.max_extrapolation_ms),
        ] {
            if !(v.is_finite() && (0.0..=MAX_STREAM_MS).contains(&v)) {
                return bad(key, format!("is {v}; allowed 0 to {MAX_STREAM_MS}"));
            }
        }
        if c.interpolation_delay_ms + c.max_extrapolation_ms >= c.setpoint_timeout_ms {
            return bad(
                "controller.interpolation_delay_ms",
                format!(
                    "plus max_extrapolation_ms is {} ms; must stay below setpoint_timeout_ms ({} ms), or a stream is stale before its last setpoint is used",
                    c.interpolation_delay_ms + c.max_extrapolation_ms,
                    c.setpoint_timeout_ms
                ),
            );
        }
        if !(c.start_timeout_ms.is_finite() && c.start_timeout_ms > 0.0 && c.start_timeout_ms <= 600_000.0) {
            return bad("controller.start_timeout_ms", format!("is {}; allowed > 0 to 600000", c.start_timeout_ms));
        }
        if !(c.following_error.is_finite() && c.following_error >= 0.0) {
            return bad(
                "controller.following_error",
                format!("is {}; allowed 0 (off) or a finite angle > 0, rad", c.following_error),
            );
        }
        if c.following_error_cycles == 0 {
            return bad("controller.following_error_cycles", "is 0; allowed ≥ 1".into());
        }
        if c.plant_lost_cycles == 0 {
            return bad("controller.plant_lost_cycles", "is 0; allowed ≥ 1".into());
        }
        let p = &file.plant;
        rate("plant.rate_hz", p.rate_hz)?;
        for (key, v) in [
            ("plant.bandwidth_hz", p.bandwidth_hz),
            ("plant.max_velocity", p.max_velocity),
            ("plant.max_acceleration", p.max_acceleration),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return bad(key, format!("is {v}; must be finite and > 0"));
            }
        }
        if p.bandwidth_hz * 2.0 * core::f64::consts::PI / p.rate_hz > 0.5 {
            return bad(
                "plant.bandwidth_hz",
                format!(
                    "is {}; at most rate_hz / 4π ({:.1}) for a stable servo",
                    p.bandwidth_hz,
                    p.rate_hz / 4.0 / core::f64::consts::PI
                ),
            );
        }
        let h = &file.harness;
        if !(h.duration_s.is_finite() && h.duration_s > 0.0 && h.duration_s <= 86_400.0) {
            return bad("harness.duration_s", format!("is {}; allowed > 0 to 86400", h.duration_s));
        }
        rate("harness.setpoint_rate_hz", h.setpoint_rate_hz)?;
        if h.passes == Some(0) {
            return bad("harness.passes", "is 0; allowed ≥ 1 (or leave it out)".into());
        }
        let max_peers = rg_ipc::ports::Capacity::MAX_PEERS;
        if file.services.peers > max_peers {
            return bad("services.peers", format!("is {}; allowed 0 to {max_peers}", file.services.peers));
        }
        let dir = path.parent().unwrap_or(Path::new("."));
        let (scenario_path, scenario) = match (&file.scenario, &file.robot) {
            (Some(s), None) => (dir.join(s), Scenario::load(&dir.join(s))?),
            (None, Some(robot)) => (path.to_path_buf(), Scenario::deployment(robot, path)?),
            (Some(_), Some(_)) => {
                return bad(
                    "robot",
                    "and `scenario` are both given: a deployment names its arm in [robot], a demo in its scenario file"
                        .into(),
                )
            }
            (None, None) => {
                return bad(
                    "scenario",
                    "missing: a scenario file (a demo run), or a [robot] table (a deployment: the arm alone, the setpoints from your planner)".into(),
                )
            }
        };
        if file.plant.model == PlantModel::Mujoco {
            if file.plant.urdf.is_empty() {
                return bad(
                    "plant.urdf",
                    "is missing: model = \"mujoco\" needs the robot's URDF with inertials (masses), e.g. \"robots/panda_inertial.urdf\"".into(),
                );
            }
            if !dir.join(&file.plant.urdf).is_file() {
                return bad(
                    "plant.urdf",
                    format!("is {:?}: no such file relative to {}", file.plant.urdf, dir.display()),
                );
            }
            if matches!(scenario.arm, crate::scenario::Arm::Planar(_)) {
                return bad("plant.model", "is \"mujoco\" with a planar arm: MuJoCo runs a chain's URDF".into());
            }
        }
        let deployment = file.robot.is_some();
        if deployment && c.start != StartPosture::Measured {
            return bad(
                "controller.start",
                "is \"scenario\"; a deployment has no posture of its own: the controller starts where the robot stands (\"measured\")".into(),
            );
        }

        Ok(Self {
            path: path.into(),
            text: text.to_owned(),
            instance: file.instance,
            domain: file.domain,
            scenario_path,
            scenario,
            deployment,
            controller: file.controller,
            plant: file.plant,
            harness: file.harness,
            services: file.services,
        })
    }

    /// `plant.urdf` resolved against the config file's directory (`None`: not set).
    pub fn plant_urdf(&self) -> Option<PathBuf> {
        let dir = self.path.parent().unwrap_or(Path::new("."));
        (!self.plant.urdf.is_empty()).then(|| dir.join(&self.plant.urdf))
    }

    /// The room every service of the instance has (`[services]`).
    pub fn capacity(&self) -> rg_ipc::ports::Capacity {
        rg_ipc::ports::Capacity { peers: self.services.peers }
    }

    /// [`SystemConfig::load`], then `instance` (a command-line override) in place of the
    /// file's, and the instance's service names. An invalid override is an error naming the
    /// flag.
    pub fn load_for(path: &Path, instance: Option<&str>) -> Result<(Self, rg_ipc::ServiceNames), ConfigError> {
        let mut cfg = Self::load(path)?;
        if let Some(i) = instance {
            cfg.instance = i.to_owned();
        }
        let names = rg_ipc::ServiceNames::new(&cfg.instance).map_err(|e| ConfigError::Invalid {
            path: cfg.path.clone(),
            key: "instance (--instance)".into(),
            message: e.to_string(),
        })?;
        Ok((cfg, names))
    }

    /// Put this process's iceoryx2 nodes into the configuration's `domain`
    /// (`rg_ipc::ports::set_domain`); call before the first node.
    pub fn enter_domain(&self) -> Result<(), ConfigError> {
        rg_ipc::ports::set_domain(&self.domain).map_err(|e| ConfigError::Invalid {
            path: self.path.clone(),
            key: "domain".into(),
            message: e.to_string(),
        })
    }

    /// The gradient step per cycle: `alpha`, else `alpha_per_s / rate_hz`, else the scenario's.
    pub fn alpha(&self) -> f64 {
        match (self.controller.alpha, self.controller.alpha_per_s) {
            (Some(a), _) => a,
            (None, Some(a)) => a / self.controller.rate_hz,
            (None, None) => self.scenario.alpha,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<SystemConfig, ConfigError> {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config/test.toml");
        SystemConfig::parse(text, &dir)
    }

    /// A deployment: `[robot]` instead of a scenario, the arm's keys only, the controller
    /// starting where the robot stands; each misuse refused naming its key.
    #[test]
    fn a_deployment_names_its_arm_and_nothing_of_a_demo() {
        let arm = "[robot]\nrobot = \"ur5e\"\ntask = \"position\"\n[robot.objectives]\njoint_range = 1.0\n";
        let c = parse(arm).expect("a deployment");
        assert!(c.deployment);
        assert_eq!((c.scenario.joints(), c.scenario.task_dim()), (6, 3));
        assert_eq!(c.scenario.start_rad(), vec![0.0; 6], "the middle of UR5e's ±2π ranges");
        let key = |text: &str| match parse(text) {
            Err(ConfigError::Invalid { key, message, .. }) => (key, message),
            other => panic!("refused, not {other:?}"),
        };
        assert_eq!(key(&arm.replace("task = ", "start = [0.0]\ntask = ")).0, "robot.start");
        assert_eq!(
            key(&arm.replace("[robot.objectives]", "[robot.path]\nkind = \"hold\"\n[robot.objectives]")).0,
            "robot.path"
        );
        assert_eq!(key(&arm.replace("task = \"position\"\n", "")).0, "robot.task");
        assert_eq!(key(&format!("scenario = \"paper/fig2.toml\"\n{arm}")).0, "robot");
        assert_eq!(key("[robot]\ntask = \"pose\"\n").0, "robot.robot");
        assert_eq!(key("[controller]\nrate_hz = 1000.0\n").0, "scenario");
        let (k, m) = key(&format!("{arm}[controller]\nstart = \"scenario\"\n"));
        assert_eq!(k, "controller.start");
        assert!(m.contains("\"measured\""), "{m}");
    }

    #[test]
    fn defaults_fill_missing_tables() {
        let c = parse("scenario = \"paper/fig2.toml\"").expect("valid");
        assert_eq!(c.instance, "default");
        assert_eq!(c.controller.rate_hz, 1000.0);
        assert_eq!(c.controller.mode, Mode::OpenLoop);
        assert_eq!(c.alpha(), c.scenario.alpha);
        assert_eq!(c.scenario.name, "fig2");
    }

    /// A gradient step per second is the same self-motion at any rate: α per cycle scales
    /// with the period.
    #[test]
    fn alpha_per_s_scales_with_the_period() {
        let at = |rate: f64| {
            parse(&format!("scenario = \"paper/fig2.toml\"\n[controller]\nrate_hz = {rate:?}\nalpha_per_s = 100.0"))
                .expect("valid")
                .alpha()
        };
        assert_eq!((at(1000.0), at(4000.0)), (0.1, 0.025));
        let both = parse("scenario = \"paper/fig2.toml\"\n[controller]\nalpha = 0.1\nalpha_per_s = 100.0");
        assert!(both.expect_err("refused").to_string().contains("controller.alpha_per_s"));
    }

    #[test]
    fn bad_fields_are_named() {
        let cases = [
            ("[controller]\nrate_hz = 0.0", "controller.rate_hz"),
            ("[controller]\nalpha = -1.0", "controller.alpha"),
            ("[controller]\nfifo_priority = 120", "controller.fifo_priority"),
            ("[controller]\nspin_us = 5000", "controller.spin_us"),
            ("[controller]\nwarm_up = true", "controller.warm_up"),
            ("[controller]\nspin_us = 50\nwarm_up = true\nmode = \"triggered\"", "controller.warm_up"),
            ("[controller]\nfifo_priority = 10\npoll_us = 50", "controller.fifo_priority"),
            ("[controller]\npoll_us = 1000000", "controller.poll_us"),
            ("[controller]\nrecord_seconds = -1.0", "controller.record_seconds"),
            ("[controller]\nstate_timeout_ms = 0.0", "controller.state_timeout_ms"),
            ("[controller]\nsetpoint_timeout_ms = -5.0", "controller.setpoint_timeout_ms"),
            ("[controller]\nmax_task_speed = 0.0", "controller.max_task_speed"),
            ("[controller]\nmax_joint_velocity = inf", "controller.max_joint_velocity"),
            ("[controller]\nmax_prismatic_jerk = 0.0", "controller.max_prismatic_jerk"),
            ("[services]\npeers = 17", "services.peers"),
            ("[controller]\nplant_lost_cycles = 0", "controller.plant_lost_cycles"),
            ("[controller]\nalpha = 0.0", "controller.alpha"),
            ("[plant]\nrate_hz = 0.0", "plant.rate_hz"),
            ("[plant]\nmodel = \"mujoco\"", "plant.urdf"),
            ("[plant]\nmodel = \"mujoco\"\nurdf = \"robots/nowhere.urdf\"", "plant.urdf"),
            ("[plant]\nmodel = \"mujoco\"\nurdf = \"robots/panda_inertial.urdf\"", "plant.model"),
            ("[harness]\nsetpoint_rate_hz = 1e9", "harness.setpoint_rate_hz"),
            ("[harness]\npasses = 0", "harness.passes"),
            ("[plant]\nmax_velocity = 0.0", "plant.max_velocity"),
            ("[plant]\nbandwidth_hz = 900.0", "plant.bandwidth_hz"),
            ("[harness]\nduration_s = -1.0", "harness.duration_s"),
            ("instance = \"a/b\"", "instance"),
            ("domain = \"a b\"", "domain"),
        ];
        for (extra, key) in cases {
            let text = format!("scenario = \"paper/fig2.toml\"\n{extra}");
            match parse(&text) {
                Err(ConfigError::Invalid { key: k, .. }) => assert_eq!(k, key, "{extra}"),
                other => panic!("{extra}: {other:?}"),
            }
        }
    }

    #[test]
    fn unknown_keys_and_wrong_types_are_refused() {
        for text in [
            "scenario = \"paper/fig2.toml\"\n[controller]\nrate = 5.0",
            "scenario = \"paper/fig2.toml\"\n[controller]\nmode = \"fast\"",
            "scenario = \"paper/fig2.toml\"\n[plant]\nrate_hz = \"fast\"",
            "scenario = \"paper/fig2.toml\"\n[controller]\nfault_reset = \"never\"",
            "scenario = \"paper/fig2.toml\"\n[controller]\nplant_lost_cycles = -1",
            "scenari = \"paper/fig2.toml\"",
        ] {
            let e = parse(text).expect_err(text);
            assert!(matches!(e, ConfigError::Parse { .. }), "{text}: {e}");
        }
        let missing = parse("scenario = \"paper/nope.toml\"").expect_err("missing scenario");
        assert!(matches!(missing, ConfigError::Read { .. }), "{missing}");
    }
}
