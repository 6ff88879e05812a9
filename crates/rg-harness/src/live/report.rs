//! The live run's report: `report.json`, `trajectory.csv` and the console table.
//!
//! Latencies (ns, CLOCK_MONOTONIC, one machine):
//! * `setpoint_to_reference`: harness publishes setpoint `s` → harness receives the first
//!   reference answering `s`. In fixed-rate mode this contains the wait for the controller's
//!   next cycle (up to one period); in `triggered` mode it is processing + IPC only.
//! * `compute`: controller wake-up → reference published (from the reference's own stamps).
//! * `reference_to_plant`: reference published → taken in by the plant. The plant samples at
//!   its own rate, so this contains its sampling wait (up to one plant period), as a servo
//!   drive's bus cycle would.
//! * `jitter_ns.wakeup`: controller wake-up lateness (actual wake − programmed deadline),
//!   fixed-rate modes only.
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use anyhow::Context as _;
use rg_config::model::Evaluate;
use rg_config::SystemConfig;
use rg_ipc::messages::{fault, setpoint_check, status};
use rg_ipc::{ControllerTelemetry, JointReference};
use rg_rt::stats::{LatencyHistogram, Percentiles};
use serde::Serialize;

use super::MessageLog;
use crate::paper::{Run, Sample};

/// Latency percentiles as reported (ns).
pub type Measured = Percentiles;

/// `latency_ns`.
#[derive(Debug, Clone, Serialize)]
pub struct Latencies {
    /// Setpoint published → its reference received by the harness.
    pub setpoint_to_reference: Measured,
    /// Controller wake-up → reference published.
    pub compute: Measured,
    /// Reference published → taken in by the plant.
    pub reference_to_plant: Measured,
}

/// `jitter_ns`.
#[derive(Debug, Clone, Serialize)]
pub struct Jitter {
    /// Wake-up lateness.
    pub wakeup: Measured,
}

/// `tracking`: how the references answered their setpoints.
#[derive(Debug, Clone, Serialize)]
pub struct Tracking {
    /// Largest position error over the references that answer a setpoint (m; the planar arm:
    /// its unit).
    pub max_task_error: f64,
    /// The same at the last such reference.
    pub final_task_error: f64,
    /// `max_task_error` in mm (the planar arm: thousandths of its unit).
    pub max_position_error_mm: f64,
    /// Largest orientation error, degrees (0 without orientation).
    pub max_orientation_error_deg: f64,
    /// The same at the last such reference.
    pub final_orientation_error_deg: f64,
    /// Smallest distance of any joint reference to its limit, in that joint's unit (negative:
    /// outside).
    pub min_limit_margin: f64,
    /// The objective `H(q_ref)`: first and last regular reference, smallest and largest.
    pub objective: ObjectiveTrace,
    /// Streaming runs: `f(q_ref)` at each cycle against the streamed path at the cycle's time
    /// less the interpolation delay (the motion the stream describes, not the setpoints).
    pub path: Option<PathTracking>,
    /// Streaming runs: the same for the *measured* joint states, `f(q)` of each state the
    /// plant or driver published against the path at the state's `stamp_ns` (less the delay):
    /// what the robot did, not what it was told. Between the first regular reference and the
    /// last.
    pub measured_path: Option<PathTracking>,
    /// Each joint state against the reference it was measured under, per joint
    /// ([`super::joint_tracking`]): the robot's joint tracking error, for every plant.
    pub joints: Option<super::JointTracking>,
}

/// `tracking.path`, `tracking.measured_path`.
#[derive(Debug, Clone, Default, Serialize)]
pub struct PathTracking {
    /// The delay the comparison allows for (`interpolation_delay_ms`), ms.
    pub delay_ms: f64,
    /// Largest position error, mm (the planar arm: thousandths of its unit).
    pub max_position_error_mm: f64,
    /// Root-mean-square position error, mm.
    pub rms_position_error_mm: f64,
    /// Largest orientation error, degrees.
    pub max_orientation_error_deg: f64,
    /// Root-mean-square orientation error, degrees.
    pub rms_orientation_error_deg: f64,
    /// `(t_s, position_mm, orientation_deg)`, about 200 points.
    pub series: Vec<(f64, f64, f64)>,
}

/// `tracking.objective`.
#[derive(Debug, Clone, Default, Serialize)]
pub struct ObjectiveTrace {
    /// At the first regular reference.
    pub first: f64,
    /// At the last.
    pub last: f64,
    /// Smallest.
    pub min: f64,
    /// Largest.
    pub max: f64,
    /// `[seq, H]` at up to 100 evenly spaced regular references (the whole series is in
    /// `trajectory.csv`, column `H`, and `objective.png`).
    pub series: Vec<(u64, f64)>,
}

/// `report.json`.
#[derive(Debug, Clone, Serialize)]
pub struct LiveReport {
    /// Instance the run used.
    pub instance: String,
    /// Scenario name.
    pub scenario: String,
    /// The robot (`planar` for the paper's arm; `panda`, `iiwa14`, or the URDF file).
    pub robot: String,
    /// Joints N and task coordinates M.
    pub joints: usize,
    /// Each joint's kind, written as its unit (`joint_units`: `rad`, or `m` for a prismatic
    /// joint): the unit of its entries in every per-joint figure below (margins, steps, rates
    /// and their bounds).
    #[serde(rename = "joint_units", serialize_with = "units")]
    pub joint_kinds: Vec<rg_core::chain::JointKind>,
    /// M.
    pub task_dim: usize,
    /// Whether the task has an orientation (a pose task).
    pub orientation: bool,
    /// Resolver.
    pub method: String,
    /// Controller mode.
    pub mode: String,
    /// Controller rate.
    pub rate_hz: f64,
    /// Setpoint rate.
    pub setpoint_rate_hz: f64,
    /// Wall time of the streaming phase, s.
    pub duration_s: f64,
    /// Cycles the controller ran (its last regular reference `seq`).
    pub cycles: u64,
    /// References received, the final `SHUTDOWN` one included.
    pub references_received: u64,
    /// Reference `seq`s between 1 and the last that never arrived (must be 0; through a
    /// tunnel, `--remote`: the loss).
    pub references_missing: u64,
    /// Telemetry samples received.
    pub telemetry_received: u64,
    /// Periods the controller skipped after overruns.
    pub overruns: u64,
    /// Most periods skipped at once.
    pub longest_skip: u64,
    /// Allocations in the controller's steady-state cycles (must be 0).
    pub allocations_in_cycle: u64,
    /// Allocations iceoryx2 made in cycles where a peer (re)connected (counted apart).
    pub connection_allocations: u64,
    /// Output-guard trips.
    pub guard_trips: u64,
    /// Setpoints the controller refused (its telemetry).
    pub refused_setpoints: u64,
    /// Of those, from a second source.
    pub other_source_setpoints: u64,
    /// Setpoints sent.
    pub setpoints_sent: u64,
    /// Setpoints that some reference answered.
    pub setpoints_answered: u64,
    /// Setpoint periods the harness skipped (it was late itself).
    pub setpoint_periods_skipped: u64,
    /// Stream periods an injection (`--inject`) changed, per kind (`inject::Kind::name`): a
    /// setpoint altered, or none sent (`pause`), held back (`late_burst`), or one more sent
    /// from the second publisher (`second_source`). What the faults' counts are judged against.
    pub injected: BTreeMap<&'static str, u64>,
    /// Joint states received.
    pub states_received: u64,
    /// Latencies.
    pub latency_ns: Latencies,
    /// Jitter.
    pub jitter_ns: Jitter,
    /// Tracking.
    pub tracking: Tracking,
    /// References with a joint outside its limits (the planar arm: a relative angle).
    pub joint_limit_violations: u64,
    /// References per status bit name (`ok` for none).
    pub status_counts: BTreeMap<String, u64>,
    /// Counts of the references' `setpoint_check` and `fault` codes.
    pub faults: Faults,
    /// What the references did, checked against the controller's own bounds.
    pub safety: Safety,
    /// Controller runs seen (a restart on the instance starts a new `seq` count).
    pub controller_runs: u64,
    /// The stream after the controller last held: was it followed again?
    pub after_last_hold: AfterHold,
    /// Status bit names of the last regular (not `SHUTDOWN`) reference.
    pub last_status: Vec<String>,
    /// Its latched fault (`none`, `plant_lost`, `overruns`).
    pub last_fault: String,
    /// Exit code of `rg-controller` (`null` with `--attach`).
    pub controller_exit: Option<i32>,
    /// Exit code of `rg-plant` (`null` with `--attach`).
    pub plant_exit: Option<i32>,
    /// What the MuJoCo plant reported of the simulated robot (`plant.model = "mujoco"`; its
    /// `plant.json`: torque peaks against the motors' limits, periods saturated, references
    /// taken), else `null`.
    pub plant_summary: Option<serde_json::Value>,
}

/// `after_last_hold`: the regular references after the last one that held (carried
/// `NO_SETPOINT`, `STALE` or `FAULT`; the whole run if none did) to the end of the stream (the
/// first cycle that woke after the last setpoint was visible), and the setpoints sent since
/// that reference's wake. A controller that resumed after a pause, a lost harness or a
/// reset follows every setpoint from then on, however late the VM ran it: `behind` is 0 and
/// `setpoints_answered > 0`. These are counts of the run's own events, so a verdict on them
/// does not depend on how many periods a loaded machine let pass.
#[derive(Debug, Clone, Default, Serialize)]
pub struct AfterHold {
    /// Regular references after the last holding one.
    pub cycles: u64,
    /// Setpoints whose send returned after its wake (`cycle_start_ns`): one visible before
    /// it was in its drain.
    pub setpoints_sent: u64,
    /// Of the setpoints answered in the run, those answered after it.
    pub setpoints_answered: u64,
    /// Of those references, the ones that woke with a setpoint visible (its send had returned)
    /// newer than the one they answer: the controller fell behind the stream. A reference that
    /// reports a refusal (`SETPOINT_REJECTED`, or a `setpoint_check` other than ok) is not
    /// judged: what it saw newer was refused, and the refusal is counted where refusals are.
    pub behind: u64,
}

/// `faults`: references per code (only codes that occurred).
#[derive(Debug, Clone, Default, Serialize)]
pub struct Faults {
    /// Per `setpoint_check` code name (`ok` excluded).
    pub setpoint_check: BTreeMap<String, u64>,
    /// Per latched `fault` code name (`none` excluded).
    pub fault: BTreeMap<String, u64>,
    /// The telemetry's runs of one latched fault, in order (the first
    /// [`FaultEpisode::KEPT`]): when each fault latched and cleared, and how many periods the
    /// controller had skipped in between. A verdict on an overrun fault counts those periods
    /// instead of timing the run.
    pub episodes: Vec<FaultEpisode>,
}

/// `faults.episodes`: consecutive telemetry samples with the same latched fault (`none`
/// included), one controller run at a time (a restart begins a new episode).
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize)]
pub struct FaultEpisode {
    /// The fault's name (`none`, `overruns`, `plant_lost`, …).
    pub fault: String,
    /// Its first sample's `cycle`.
    pub from_cycle: u64,
    /// Telemetry samples in it.
    pub samples: u64,
    /// Periods the controller skipped from the previous episode's first cycle (the run's
    /// start, for a run's first) up to and including this one's first cycle: all the overrun
    /// monitor saw before this fault latched. Telemetry `overruns` counts every skipped period,
    /// so lost telemetry samples lose nothing here.
    pub skipped_before: u64,
}

impl FaultEpisode {
    /// The episodes a report keeps (a fault that latches and clears every few cycles would
    /// otherwise fill it).
    pub const KEPT: usize = 64;
}

/// `safety`: every reference received, in arrival order (across controller restarts).
#[derive(Debug, Clone, Default, Serialize)]
pub struct Safety {
    /// References with a non-finite joint value (must be 0).
    pub non_finite_references: u64,
    /// Largest `|Δq_i|` between consecutive references, per cycle (rad).
    pub max_joint_step: f64,
    /// The largest per-joint bound (rad per cycle; see `allowed_joint_steps`).
    pub allowed_joint_step: f64,
    /// Each joint's bound: `min(velocity_i, max_joint_velocity) / rate_hz` (rad per cycle).
    pub allowed_joint_steps: Vec<f64>,
    /// Largest `|Δq_i| / bound_i` per cycle (≤ 1 when every bound held).
    pub max_step_over_bound: f64,
    /// Consecutive references with a joint farther than its bound allows (must be 0).
    pub step_violations: u64,
    /// Each joint's bound on the change of step: `min(acceleration_i, max_joint_acceleration)
    /// / rate_hz²` (rad per cycle²).
    pub allowed_step_changes: Vec<f64>,
    /// Largest `|Δq_i − Δq_prev_i| / bound_i` over three consecutive references (≤ 1 when every
    /// bound held).
    pub max_step_change_over_bound: f64,
    /// Such triples with a joint accelerating more than its bound allows (must be 0).
    pub acceleration_violations: u64,
    /// Each joint's bound on the change of the change of step: `min(jerk_i, max_joint_jerk) /
    /// rate_hz³` (rad per cycle³).
    pub allowed_step_jerks: Vec<f64>,
    /// Largest `|Δ³q_i| / bound_i` over four consecutive references (≤ 1 when every bound held:
    /// the rule a Franka's FCI applies to a joint-position stream).
    pub max_step_jerk_over_bound: f64,
    /// Such quadruples with a joint's jerk over its bound (must be 0).
    pub jerk_violations: u64,
    /// Each joint's largest velocity `|Δq_i| · rate`, rad/s, and its bound.
    pub joint_velocity_max: Vec<f64>,
    /// The velocity bounds, rad/s.
    pub joint_velocity_bounds: Vec<f64>,
    /// Each joint's largest acceleration `|Δq_i − Δq_prev_i| · rate²`, rad/s², and its bound.
    pub joint_acceleration_max: Vec<f64>,
    /// The acceleration bounds, rad/s².
    pub joint_acceleration_bounds: Vec<f64>,
    /// Each joint's largest jerk `|Δ³q_i| · rate³`, rad/s³.
    pub joint_jerk_max: Vec<f64>,
    /// The jerk bounds, rad/s³.
    pub joint_jerk_bounds: Vec<f64>,
}

/// The latency histograms of a recording, shared by the live report and `rg-harness bench`.
#[derive(Debug)]
pub struct Histograms {
    /// Setpoint published → the first reference answering it received.
    pub end_to_end: LatencyHistogram,
    /// Setpoint published → the first cycle that used it.
    pub setpoint_age: LatencyHistogram,
    /// Cycle wake → reference published (regular references).
    pub compute: LatencyHistogram,
    /// Reference published → taken in by the plant.
    pub reference_to_plant: LatencyHistogram,
    /// Controller wake-up lateness (fixed-rate modes only; empty when triggered).
    pub wakeup: LatencyHistogram,
    /// `|start_k − start_{k−1} − T|` over consecutive cycles (telemetry).
    pub period_error: LatencyHistogram,
    /// Each phase of the controller's cycle (telemetry `phase_ns`, by
    /// `rg_ipc::messages::phase` index; a phase reading 0 did not run: `target` and `step` of
    /// a holding cycle, the previous cycle's of the first).
    pub phases: [LatencyHistogram; rg_ipc::messages::phase::COUNT],
    /// Setpoints that some reference answered.
    pub answered: u64,
}

/// The references of `rec` that answer a new setpoint of this run, with their receive times: a
/// reference does when its setpoint's stamp is later than the last one answered and not before
/// this run's first (stamps, unlike `seq`, keep increasing across harnesses: a second harness
/// restarts its `seq` at 1); the final `SHUTDOWN` reference answers nothing.
pub fn first_answers(rec: &MessageLog) -> impl Iterator<Item = &(JointReference, u64)> {
    let mut last_answered = rec.first_setpoint_ns.saturating_sub(1);
    rec.references.iter().filter(move |(r, _)| {
        let new = r.status & status::SHUTDOWN == 0 && r.setpoint_seq > 0 && r.setpoint_stamp_ns > last_answered;
        if new {
            last_answered = r.setpoint_stamp_ns;
        }
        new
    })
}

/// [`Histograms`] of `rec`.
pub fn histograms(cfg: &SystemConfig, rec: &MessageLog) -> Histograms {
    let mut h = Histograms {
        end_to_end: LatencyHistogram::new(),
        setpoint_age: LatencyHistogram::new(),
        compute: LatencyHistogram::new(),
        reference_to_plant: LatencyHistogram::new(),
        wakeup: LatencyHistogram::new(),
        period_error: LatencyHistogram::new(),
        phases: core::array::from_fn(|_| LatencyHistogram::new()),
        answered: 0,
    };
    let mut publish_by_seq = BTreeMap::new();
    for (r, _) in &rec.references {
        publish_by_seq.insert(r.seq, r.publish_ns);
        if r.status & status::SHUTDOWN == 0 {
            h.compute.record(r.publish_ns.saturating_sub(r.cycle_start_ns));
        }
    }
    for (r, recv) in first_answers(rec) {
        h.answered += 1;
        h.end_to_end.record(recv.saturating_sub(r.setpoint_stamp_ns));
        h.setpoint_age.record(r.cycle_start_ns.saturating_sub(r.setpoint_stamp_ns));
    }
    let mut last_ref = 0;
    for s in &rec.states {
        if s.reference_seq > last_ref {
            last_ref = s.reference_seq;
            if let Some(&published) = publish_by_seq.get(&s.reference_seq) {
                if published > 0 {
                    h.reference_to_plant.record(s.reference_received_ns.saturating_sub(published));
                }
            }
        }
    }
    let fixed_rate = cfg.controller.mode != rg_config::Mode::Triggered;
    let period_ns = (1e9 / cfg.controller.rate_hz) as i64;
    let mut telemetry: Vec<_> = rec.telemetry.iter().filter(|t| t.status & status::SHUTDOWN == 0).collect();
    telemetry.sort_by_key(|t| t.cycle);
    for (i, t) in telemetry.iter().enumerate() {
        if fixed_rate {
            h.wakeup.record_signed(t.wakeup_lateness_ns);
        }
        for (hist, &ns) in h.phases.iter_mut().zip(&t.phase_ns) {
            if ns > 0 {
                hist.record(u64::from(ns));
            }
        }
        if i > 0 && telemetry[i - 1].cycle + 1 == t.cycle {
            let dt = t.cycle_start_ns as i64 - telemetry[i - 1].cycle_start_ns as i64;
            h.period_error.record((dt - period_ns).unsigned_abs());
        }
    }
    h
}

/// `joint_kinds` as their units.
fn units<S: serde::Serializer>(kinds: &[rg_core::chain::JointKind], s: S) -> Result<S::Ok, S::Error> {
    s.collect_seq(kinds.iter().map(|k| k.unit()))
}

/// What kind of problem makes a run not clean, each with its exit code of `rg-harness run`.
/// A run with several problems exits with the lowest code among them (the most serious).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// A reference a driver must reject: non-finite, over a velocity, acceleration or jerk
    /// bound, outside a joint limit, or a guard trip (exit 3).
    Unsafe,
    /// An allocation in a steady-state cycle (exit 4).
    Allocation,
    /// A reference never arrived (exit 5).
    Missing,
    /// No telemetry or no joint state arrived, so the other checks cannot be judged (exit 6).
    NoData,
    /// rg-controller or rg-plant exited non-zero (exit 7).
    ChildFailed,
}

impl Verdict {
    /// Every kind, in order of its code.
    pub const ALL: [Verdict; 5] =
        [Verdict::Unsafe, Verdict::Allocation, Verdict::Missing, Verdict::NoData, Verdict::ChildFailed];

    /// The exit code of `rg-harness run` for this kind (0 is a clean run, 1 a run that could not
    /// be made, 2 a bad config).
    pub const fn exit_code(self) -> i32 {
        match self {
            Verdict::Unsafe => 3,
            Verdict::Allocation => 4,
            Verdict::Missing => 5,
            Verdict::NoData => 6,
            Verdict::ChildFailed => 7,
        }
    }
}

/// One reason a run is not clean.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Problem {
    /// Its kind (and exit code).
    pub kind: Verdict,
    /// What happened, one line.
    pub message: String,
}

/// The error `rg-harness run` ends with when the run was not clean: every problem, and the
/// exit code of the most serious ([`Verdict`]).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{}", .0.iter().map(|p| p.message.as_str()).collect::<Vec<_>>().join("; "))]
pub struct NotClean(pub Vec<Problem>);

impl NotClean {
    /// The lowest exit code among the problems (1 if there are none, which `run` never makes).
    pub fn exit_code(&self) -> i32 {
        self.0.iter().map(|p| p.kind.exit_code()).min().unwrap_or(1)
    }
}

impl LiveReport {
    /// The run's verdict: why it is not a clean run, one line each (none: it is). A clean run
    /// has both children exit 0, only finite references within their velocity, acceleration
    /// and jerk bounds and the joint limits, no guard trip, no reference missing (`remote`:
    /// through a tunnel losses are reported, not a failure), no allocation in a steady-state
    /// cycle, and the controller's telemetry and the plant's states received (`remote`: a
    /// tunnel carries neither).
    pub fn problems(&self, remote: bool) -> Vec<Problem> {
        let mut problems = Vec::new();
        let mut add = |kind, message: String| problems.push(Problem { kind, message });
        if let Some(code) = self.controller_exit.filter(|c| *c != 0) {
            add(Verdict::ChildFailed, format!("rg-controller exited with {code}"));
        }
        if let Some(code) = self.plant_exit.filter(|c| *c != 0) {
            add(Verdict::ChildFailed, format!("rg-plant exited with {code}"));
        }
        let s = &self.safety;
        if s.non_finite_references > 0
            || s.step_violations > 0
            || s.acceleration_violations > 0
            || s.jerk_violations > 0
            || self.guard_trips > 0
        {
            add(
                Verdict::Unsafe,
                format!(
                    "unsafe references: {} non-finite, {} steps over the velocity bound, {} over the acceleration bound, {} over the jerk bound, {} guard trips",
                    s.non_finite_references, s.step_violations, s.acceleration_violations, s.jerk_violations, self.guard_trips
                ),
            );
        }
        if self.joint_limit_violations > 0 {
            add(Verdict::Unsafe, format!("{} references outside the joint limits", self.joint_limit_violations));
        }
        if self.references_missing > 0 && !remote {
            add(Verdict::Missing, format!("{} references never arrived", self.references_missing));
        }
        if self.allocations_in_cycle > 0 {
            add(Verdict::Allocation, format!("{} allocations in steady-state cycles", self.allocations_in_cycle));
        }
        // No data is not a clean run: the allocation, guard and overrun counts come from the
        // controller's telemetry, and the tracking from the plant's states.
        if !remote && self.telemetry_received == 0 {
            add(Verdict::NoData, "no telemetry arrived: allocations, guard trips and overruns are unknown".into());
        }
        if !remote && self.states_received == 0 {
            add(Verdict::NoData, "no joint state arrived from the plant or servo driver".into());
        }
        problems
    }
}

/// Build the report from a recording: each section from its own function over the log.
pub fn build(
    cfg: &SystemConfig,
    rec: &MessageLog,
    duration_s: f64,
    controller_exit: Option<i32>,
    plant_exit: Option<i32>,
) -> LiveReport {
    let n = cfg.scenario.joints();
    let model = cfg.scenario.evaluator().ok();
    let regular: Vec<_> =
        rec.references.iter().filter(|(r, _)| r.status & status::SHUTDOWN == 0).map(|(r, t)| (*r, *t)).collect();
    let (missing, controller_runs) = continuity(rec);
    let latency = histograms(cfg, rec);
    let (tracking, joint_limit_violations) = tracking(cfg, model.as_deref(), rec, &regular);
    let last_t = rec.telemetry.iter().max_by_key(|t| t.cycle).copied().unwrap_or_default();
    LiveReport {
        instance: cfg.instance.clone(),
        scenario: cfg.scenario.name.clone(),
        robot: match &cfg.scenario.arm {
            rg_config::scenario::Arm::Planar(_) => "planar".into(),
            rg_config::scenario::Arm::Chain(c) => c.model.name.clone(),
        },
        joints: n,
        joint_kinds: cfg.scenario.joint_kinds(),
        task_dim: cfg.scenario.task_dim(),
        orientation: cfg.scenario.task_dim() == 6,
        method: cfg.controller.method.as_str().into(),
        mode: cfg.controller.mode.as_str().into(),
        rate_hz: cfg.controller.rate_hz,
        setpoint_rate_hz: cfg.harness.setpoint_rate_hz,
        duration_s,
        cycles: regular.iter().map(|(r, _)| r.seq).max().unwrap_or(0),
        references_received: rec.references.len() as u64,
        references_missing: missing,
        telemetry_received: rec.telemetry.len() as u64,
        overruns: last_t.overruns,
        longest_skip: last_t.longest_skip,
        allocations_in_cycle: last_t.allocations,
        connection_allocations: last_t.connection_allocations,
        guard_trips: last_t.guard_trips,
        refused_setpoints: last_t.refused_setpoints,
        other_source_setpoints: last_t.other_source_setpoints,
        setpoints_sent: rec.setpoints_sent,
        setpoints_answered: latency.answered,
        setpoint_periods_skipped: rec.setpoint_periods_skipped,
        injected: rec.injected.clone(),
        states_received: rec.states.len() as u64,
        latency_ns: Latencies {
            setpoint_to_reference: latency.end_to_end.percentiles(),
            compute: latency.compute.percentiles(),
            reference_to_plant: latency.reference_to_plant.percentiles(),
        },
        jitter_ns: Jitter { wakeup: latency.wakeup.percentiles() },
        tracking,
        joint_limit_violations,
        status_counts: status_counts(rec),
        faults: faults(rec),
        safety: safety(cfg, model.as_deref(), rec),
        controller_runs,
        after_last_hold: after_last_hold(rec, &regular),
        last_status: regular
            .last()
            .map(|(r, _)| status::names(r.status).map(String::from).collect())
            .unwrap_or_default(),
        last_fault: fault::name(regular.last().map_or(0, |(r, _)| r.fault)).into(),
        controller_exit,
        plant_exit,
        plant_summary: None,
    }
}

/// How many cycles apart reference `r` is from the one received before it: 1 after a restart
/// (a new run of `seq`) and for the `SHUTDOWN` reference, which repeats its cycle's `seq`.
fn cycles_apart(previous: Option<&JointReference>, r: &JointReference) -> u64 {
    match previous {
        Some(p) if r.seq > p.seq => r.seq - p.seq,
        _ => 1,
    }
}

/// `(references_missing, controller_runs)`: a controller run is a stretch of increasing
/// `seq` (a restart begins again at 1); within each, every `seq` between the first and the
/// last received must have arrived.
fn continuity(rec: &MessageLog) -> (u64, u64) {
    let (mut missing, mut runs) = (0, 0);
    let mut previous: Option<&JointReference> = None;
    for (r, _) in &rec.references {
        match previous {
            Some(p) if r.seq > p.seq => missing += r.seq - p.seq - 1,
            Some(p) if r.seq == p.seq => {} // the SHUTDOWN reference repeats none; be lenient
            _ => runs += 1,
        }
        previous = Some(r);
    }
    (missing, runs)
}

/// `safety`: every reference against the bounds the cycle keeps (finite; each step within
/// the velocity bound over the cycles it spans; between consecutive cycles each change within
/// the acceleration bound and each change of a change within the jerk bound).
fn safety(cfg: &SystemConfig, model: Option<&dyn Evaluate>, rec: &MessageLog) -> Safety {
    let n = cfg.scenario.joints();
    let caps = cfg.controller.caps();
    let [velocity, acceleration, jerk] = model.map_or_else(
        || [caps.revolute.velocity, caps.revolute.acceleration, caps.revolute.jerk].map(|c| vec![c; n]),
        |m| m.capped_rates(&caps),
    );
    let rate = cfg.controller.rate_hz;
    let bounds: Vec<f64> = velocity.iter().map(|v| v / rate).collect();
    let change_bounds: Vec<f64> = acceleration.iter().map(|a| a / (rate * rate)).collect();
    let jerk_bounds: Vec<f64> = jerk.iter().map(|j| j / (rate * rate * rate)).collect();
    let mut safety = Safety {
        allowed_joint_step: bounds.iter().copied().fold(0.0, f64::max),
        allowed_joint_steps: bounds.clone(),
        allowed_step_changes: change_bounds.clone(),
        joint_velocity_max: vec![0.0; n],
        joint_velocity_bounds: bounds.iter().map(|b| b * rate).collect(),
        joint_acceleration_max: vec![0.0; n],
        joint_acceleration_bounds: acceleration.clone(),
        allowed_step_jerks: jerk_bounds.clone(),
        joint_jerk_max: vec![0.0; n],
        joint_jerk_bounds: jerk.clone(),
        ..Safety::default()
    };
    // The previous step, when the previous two references were consecutive cycles, and its
    // change, when the previous three were.
    let mut previous_step: Option<Vec<f64>> = None;
    let mut previous_change: Option<Vec<f64>> = None;
    let mut previous: Option<&JointReference> = None;
    for (r, _) in &rec.references {
        let q = &r.q_ref[..n];
        if q.iter().any(|v| !v.is_finite()) {
            safety.non_finite_references += 1;
        }
        let cycles_apart = cycles_apart(previous, r);
        if let Some(p) = previous {
            let steps = q.iter().zip(&p.q_ref[..n]).map(|(a, b)| (a - b).abs());
            let over = steps.clone().zip(&bounds).map(|(d, b)| d / (b * cycles_apart as f64)).fold(0.0, f64::max);
            safety.max_joint_step = safety.max_joint_step.max(steps.fold(0.0, f64::max));
            safety.max_step_over_bound = safety.max_step_over_bound.max(over);
            if over > 1.0 + 1e-9 {
                safety.step_violations += 1;
            }
            let step: Vec<f64> = q.iter().zip(&p.q_ref[..n]).map(|(a, b)| a - b).collect();
            if cycles_apart == 1 && r.seq == p.seq + 1 {
                for (max, d) in safety.joint_velocity_max.iter_mut().zip(&step) {
                    *max = max.max(d.abs() * rate);
                }
                let change: Option<Vec<f64>> =
                    previous_step.as_ref().map(|prev| step.iter().zip(prev).map(|(a, b)| a - b).collect());
                if let Some(change) = &change {
                    let mut worst: f64 = 0.0;
                    for i in 0..n {
                        let c = change[i].abs();
                        safety.joint_acceleration_max[i] = safety.joint_acceleration_max[i].max(c * rate * rate);
                        worst = worst.max(c / change_bounds[i]);
                    }
                    safety.max_step_change_over_bound = safety.max_step_change_over_bound.max(worst);
                    if worst > 1.0 + 1e-6 {
                        safety.acceleration_violations += 1;
                    }
                    if let Some(prev) = &previous_change {
                        let mut worst: f64 = 0.0;
                        for i in 0..n {
                            let j = (change[i] - prev[i]).abs();
                            safety.joint_jerk_max[i] = safety.joint_jerk_max[i].max(j * rate * rate * rate);
                            worst = worst.max(j / jerk_bounds[i]);
                        }
                        safety.max_step_jerk_over_bound = safety.max_step_jerk_over_bound.max(worst);
                        if worst > 1.0 + 1e-6 {
                            safety.jerk_violations += 1;
                        }
                    }
                }
                previous_step = Some(step);
                previous_change = change;
            } else {
                previous_step = None;
                previous_change = None;
            }
        }
        previous = Some(r);
    }
    safety
}

/// `faults`: the references that carried each setpoint check and each fault, by name.
fn faults(rec: &MessageLog) -> Faults {
    let mut faults = Faults::default();
    for (r, _) in &rec.references {
        if r.setpoint_check != 0 {
            *faults.setpoint_check.entry(setpoint_check::name(r.setpoint_check).into()).or_insert(0) += 1;
        }
        if r.fault != 0 {
            *faults.fault.entry(fault::name(r.fault).into()).or_insert(0) += 1;
        }
    }
    faults.episodes = fault_episodes(&rec.telemetry);
    faults
}

/// [`FaultEpisode`]s of `telemetry`, in arrival order.
fn fault_episodes(telemetry: &[ControllerTelemetry]) -> Vec<FaultEpisode> {
    let mut episodes: Vec<FaultEpisode> = Vec::new();
    // The previous sample's cycle and the current episode's first `overruns`.
    let (mut last_cycle, mut started_at) = (0, 0);
    for t in telemetry {
        let restart = t.cycle < last_cycle;
        let base = if restart { 0 } else { started_at };
        last_cycle = t.cycle;
        if let Some(e) = episodes.last_mut().filter(|e| !restart && e.fault == fault::name(t.fault)) {
            e.samples += 1;
            continue;
        }
        if episodes.len() == FaultEpisode::KEPT {
            break;
        }
        episodes.push(FaultEpisode {
            fault: fault::name(t.fault).into(),
            from_cycle: t.cycle,
            samples: 1,
            skipped_before: t.overruns.saturating_sub(base),
        });
        started_at = t.overruns;
    }
    episodes
}

/// [`AfterHold`] of `rec`'s `regular` references.
fn after_last_hold(rec: &MessageLog, regular: &[(JointReference, u64)]) -> AfterHold {
    const HOLD: u32 = status::NO_SETPOINT | status::STALE | status::FAULT;
    // The stream ends with the first cycle that woke after its last setpoint was visible: a
    // hold after it is the stream's end (the harness's wait outlasting the setpoint timeout on
    // a loaded machine, seen under stress-ng), not a lapse of the stream.
    let end = rec.sent.iter().map(|s| s.visible_ns).max().map_or(regular.len(), |last| {
        regular.iter().position(|(r, _)| r.cycle_start_ns > last).map_or(regular.len(), |i| i + 1)
    });
    let regular = &regular[..end];
    let first = regular.iter().rposition(|(r, _)| r.status & HOLD != 0).map_or(0, |i| i + 1);
    let since_ns = first.checked_sub(1).map_or(0, |i| regular[i].0.cycle_start_ns);
    let after = &regular[first..];
    let mut visible = rec.sent.iter().peekable();
    let (mut newest_visible, mut behind) = (0, 0);
    for (r, _) in after {
        while let Some(s) = visible.next_if(|s| s.visible_ns < r.cycle_start_ns) {
            newest_visible = newest_visible.max(s.stamp_ns);
        }
        let refused = r.status & status::SETPOINT_REJECTED != 0 || r.setpoint_check != 0;
        behind += u64::from(!refused && newest_visible > r.setpoint_stamp_ns);
    }
    AfterHold {
        cycles: after.len() as u64,
        setpoints_sent: rec.sent.iter().filter(|s| s.visible_ns > since_ns).count() as u64,
        setpoints_answered: first_answers(rec).filter(|(r, _)| r.cycle_start_ns > since_ns).count() as u64,
        behind,
    }
}

/// `status_counts`: the references that carried each status bit, by name (`ok`: none).
fn status_counts(rec: &MessageLog) -> BTreeMap<String, u64> {
    let mut counts = BTreeMap::new();
    for (r, _) in &rec.references {
        let names: Vec<_> = status::names(r.status).collect();
        if names.is_empty() {
            *counts.entry("ok".to_string()).or_insert(0) += 1;
        }
        for name in names {
            *counts.entry(name.to_string()).or_insert(0) += 1;
        }
    }
    counts
}

/// `tracking`, and the references outside the joint limits: over the regular references (the
/// errors over those that answer a setpoint).
fn tracking(
    cfg: &SystemConfig,
    model: Option<&dyn Evaluate>,
    rec: &MessageLog,
    regular: &[(JointReference, u64)],
) -> (Tracking, u64) {
    let n = cfg.scenario.joints();
    let (mut max_err, mut final_err): (f64, f64) = (0.0, 0.0);
    let (mut max_rot, mut final_rot): (f64, f64) = (0.0, 0.0);
    let mut violations = 0;
    let mut min_margin = f64::INFINITY;
    for (r, _) in regular {
        if r.setpoint_seq > 0 {
            max_err = max_err.max(r.task_error);
            final_err = r.task_error;
            max_rot = max_rot.max(r.orientation_error);
            final_rot = r.orientation_error;
        }
        if let Some(m) = model {
            let margin = m.limit_margin(&r.q_ref[..n]);
            min_margin = min_margin.min(margin);
            if margin < -1e-9 {
                violations += 1;
            }
        }
    }
    let tracking = Tracking {
        max_task_error: max_err,
        final_task_error: final_err,
        max_position_error_mm: max_err * 1e3,
        max_orientation_error_deg: max_rot.to_degrees(),
        final_orientation_error_deg: final_rot.to_degrees(),
        min_limit_margin: min_margin,
        objective: objective_trace(regular),
        path: model.and_then(|m| path_tracking(cfg, m, rec, regular)),
        measured_path: model.and_then(|m| measured_path_tracking(cfg, m, rec, regular)),
        joints: super::joint_tracking::joint_tracking(cfg.scenario.joints(), rec, regular),
    };
    (tracking, violations)
}

/// `tracking.objective`: `H` at the regular references, first, last, extremes and about a
/// hundred samples.
fn objective_trace(regular: &[(JointReference, u64)]) -> ObjectiveTrace {
    let mut objective = ObjectiveTrace { min: f64::INFINITY, max: f64::NEG_INFINITY, ..ObjectiveTrace::default() };
    let every = (regular.len() / 100).max(1);
    for (i, (r, _)) in regular.iter().enumerate() {
        if i == 0 {
            objective.first = r.objective;
        }
        objective.last = r.objective;
        objective.min = objective.min.min(r.objective);
        objective.max = objective.max.max(r.objective);
        if i % every == 0 {
            objective.series.push((r.seq, r.objective));
        }
    }
    objective
}

/// `tracking.path` of a streaming run.
fn path_tracking(
    cfg: &SystemConfig,
    model: &dyn rg_config::model::Evaluate,
    rec: &MessageLog,
    regular: &[(JointReference, u64)],
) -> Option<PathTracking> {
    let n = model.joints();
    let rows = regular.iter().filter(|(r, _)| r.setpoint_seq > 0).map(|(r, _)| (r.cycle_start_ns, &r.q_ref[..n]));
    path_errors(cfg, model, rec, rows)
}

/// `tracking.measured_path`: the joint states stamped from the first regular reference that
/// answers a setpoint to the last regular reference.
fn measured_path_tracking(
    cfg: &SystemConfig,
    model: &dyn rg_config::model::Evaluate,
    rec: &MessageLog,
    regular: &[(JointReference, u64)],
) -> Option<PathTracking> {
    let n = model.joints();
    let rows = super::joint_tracking::measured_states(n, rec, regular)?.map(|s| (s.stamp_ns, &s.q[..n]));
    path_errors(cfg, model, rec, rows)
}

/// Each `(t_ns, q)` of `rows`: `f(q)` against the streamed path at `t_ns` less the
/// interpolation delay (rows before the path's start left out).
fn path_errors<'a>(
    cfg: &SystemConfig,
    model: &dyn rg_config::model::Evaluate,
    rec: &MessageLog,
    rows: impl Iterator<Item = (u64, &'a [f64])>,
) -> Option<PathTracking> {
    let clock = rec.path_clock?;
    let delay_ns = (cfg.controller.interpolation_delay_ms * 1e6) as u64;
    let mut t = PathTracking { delay_ms: cfg.controller.interpolation_delay_ms, ..PathTracking::default() };
    let rows: Vec<_> = rows.filter(|(at, _)| *at >= clock.t0_ns + delay_ns).collect();
    let every = (rows.len() / 200).max(1);
    let (mut sum_p, mut sum_r) = (0.0, 0.0);
    for (i, &(at, q)) in rows.iter().enumerate() {
        let tau = (at - clock.t0_ns - delay_ns) as f64 * 1e-9;
        let (p, _) = clock.point(model, tau);
        let (e_p, e_r) = model.errors_at(q, &p);
        let (mm, deg) = (e_p * 1e3, e_r.to_degrees());
        t.max_position_error_mm = t.max_position_error_mm.max(mm);
        t.max_orientation_error_deg = t.max_orientation_error_deg.max(deg);
        sum_p += mm * mm;
        sum_r += deg * deg;
        if i % every == 0 {
            t.series.push((tau, mm, deg));
        }
    }
    let count = rows.len().max(1) as f64;
    t.rms_position_error_mm = (sum_p / count).sqrt();
    t.rms_orientation_error_deg = (sum_r / count).sqrt();
    Some(t)
}

/// The recording as rows of the offline runner: the start posture as `k = 0`, then one row per
/// regular reference (`k` = its `seq`; the braking holds after the stream's end, which are not
/// steps of the scheme, left out). As offline, row k's basis is the one of the step *leaving*
/// sample k, i.e. the basis reported with reference k + 1 (the last row repeats it).
pub fn samples(cfg: &SystemConfig, rec: &MessageLog) -> anyhow::Result<Vec<Sample>> {
    let sc = &cfg.scenario;
    let model = sc.evaluator()?;
    let n = sc.joints();
    let regular: Vec<&JointReference> = rec
        .references
        .iter()
        .map(|(r, _)| r)
        .filter(|r| r.status & (status::SHUTDOWN | status::BRAKING) == 0)
        .collect();
    let basis = |mask: u32| -> String {
        let b: Vec<String> = (0..n).filter(|i| mask & (1 << i) != 0).map(|i| (i + 1).to_string()).collect();
        b.join("-")
    };
    let leaving = |i: usize| regular.get(i).or(regular.last()).map_or(String::new(), |r| basis(r.basis_mask));
    let row = |k: u64, q: &[f64], h: f64, basis: String, errors: (f64, f64)| Sample {
        k: k as usize,
        q: q.to_vec(),
        theta: model.limited(q),
        p: model.task_at(q),
        h,
        basis,
        task_error: errors.0,
        orientation_error: errors.1,
    };
    let q0 = sc.start_rad();
    let mut rows = vec![row(0, &q0, model.objective_at(&q0), leaving(0), model.errors_at(&q0, &model.target(0)))];
    for (i, r) in regular.iter().enumerate() {
        rows.push(row(r.seq, &r.q_ref[..n], r.objective, leaving(i + 1), (r.task_error, r.orientation_error)));
    }
    Ok(rows)
}

/// Write `report.json`, `trajectory.csv` (the offline runner's columns, [`samples`]) and the
/// offline runner's figures of the recording (`joints.png`, `objective.png`, `task_error.png`,
/// and `arm.png` for the planar arm), the joint states (`states.csv`) and the robot's tracking
/// from them (`tracking.png`, [`measured_panels`]) into `out`.
pub fn write(report: &LiveReport, cfg: &SystemConfig, rec: &MessageLog, out: &Path) -> anyhow::Result<()> {
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let json = serde_json::to_string_pretty(report)?;
    std::fs::write(out.join("report.json"), json + "\n")
        .with_context(|| format!("writing report in {}", out.display()))?;
    let sc = &cfg.scenario;
    let rows = samples(cfg, rec)?;
    crate::paper::write_csv(&rows, sc, &out.join("trajectory.csv"))?;
    let (lower, upper, _) = sc.evaluator()?.bounds();
    let summary = crate::paper::summarise(sc, cfg.controller.method, &lower, &upper, &rows);
    crate::plot::figures(&[Run { samples: rows, summary }], sc, out)?;
    write_states(rec, sc.joints(), &out.join("states.csv"))?;
    let panels = measured_panels(report);
    if !panels.is_empty() {
        crate::plot::measured(&panels, &out.join("tracking.png")).context("tracking.png")?;
    }
    Ok(())
}

/// `states.csv`: every joint state received, `t_s,q1..qN` (`t_s` on the path's clock, or from
/// the first state; joint units): what the robot did, for `rg-harness render` and for plots of
/// one's own.
fn write_states(rec: &MessageLog, n: usize, path: &Path) -> anyhow::Result<()> {
    use std::io::Write as _;
    let states: Vec<_> = rec.states.iter().filter(|s| s.joint_count as usize == n).collect();
    let t0 = rec.path_clock.map_or(states.first().map_or(0, |s| s.stamp_ns), |c| c.t0_ns);
    let file = std::fs::File::create(path).with_context(|| format!("creating {}", path.display()))?;
    let mut w = std::io::BufWriter::new(file);
    let header: Vec<String> = (1..=n).map(|i| format!("q{i}")).collect();
    writeln!(w, "t_s,{}", header.join(","))?;
    for s in states {
        let q: Vec<String> = s.q[..n].iter().map(|v| v.to_string()).collect();
        writeln!(w, "{},{}", (s.stamp_ns as f64 - t0 as f64) * 1e-9, q.join(","))?;
    }
    w.flush().with_context(|| format!("writing {}", path.display()))
}

/// `tracking.png`'s panels: the reference's and the measured states' path errors (position,
/// and orientation for a pose task), and the worst joint's reference against its measured
/// position (degrees, or mm for a prismatic joint).
fn measured_panels(report: &LiveReport) -> Vec<crate::plot::Panel> {
    let t = &report.tracking;
    let mut panels = Vec::new();
    let (told, did) = (t.path.as_ref(), t.measured_path.as_ref());
    if told.is_some() || did.is_some() {
        let line = |p: Option<&PathTracking>, pick: fn(&(f64, f64, f64)) -> f64| {
            p.map_or_else(Vec::new, |p| p.series.iter().map(|s| (s.0, pick(s))).collect())
        };
        let legends = ["reference", "measured state"];
        panels.push(crate::plot::Panel {
            caption: format!("{}: path error, position (mm)", report.scenario),
            lines: vec![(legends[0], line(told, |s| s.1)), (legends[1], line(did, |s| s.1))],
        });
        if report.orientation {
            panels.push(crate::plot::Panel {
                caption: format!("{}: path error, orientation (deg)", report.scenario),
                lines: vec![(legends[0], line(told, |s| s.2)), (legends[1], line(did, |s| s.2))],
            });
        }
    }
    if let Some(j) = &t.joints {
        let kind = report.joint_kinds.get(j.worst - 1).copied().unwrap_or(rg_core::chain::JointKind::Revolute);
        let (scale, unit) = crate::plot::display_scale(kind);
        panels.push(crate::plot::Panel {
            caption: format!("joint {} ({unit}), the worst tracked", j.worst),
            lines: vec![
                ("reference", j.series.iter().map(|s| (s.0, s.1 * scale)).collect()),
                ("measured", j.series.iter().map(|s| (s.0, s.2 * scale)).collect()),
            ],
        });
    }
    panels
}

/// The console table.
pub fn table(report: &LiveReport) -> String {
    let mut s = String::new();
    let us = |v: u64| v as f64 / 1e3;
    let _ = writeln!(
        s,
        "{} · {} · {} · {} Hz · {:.1} s · {} cycles · {} references ({} missing) · overruns {} · allocations in cycle {} (at connections {})",
        report.scenario,
        report.method,
        report.mode,
        report.rate_hz,
        report.duration_s,
        report.cycles,
        report.references_received,
        report.references_missing,
        report.overruns,
        report.allocations_in_cycle,
        report.connection_allocations
    );
    let _ = writeln!(
        s,
        "{:<24} {:>10} {:>10} {:>10} {:>10} {:>10} {:>9}",
        "µs", "p50", "p90", "p99", "p99.9", "max", "count"
    );
    let rows: [(&str, &Measured); 4] = [
        ("setpoint → reference", &report.latency_ns.setpoint_to_reference),
        ("compute", &report.latency_ns.compute),
        ("reference → plant", &report.latency_ns.reference_to_plant),
        ("wake-up lateness", &report.jitter_ns.wakeup),
    ];
    for (name, m) in rows {
        let _ = writeln!(
            s,
            "{:<24} {:>10.1} {:>10.1} {:>10.1} {:>10.1} {:>10.1} {:>9}",
            name,
            us(m.p50),
            us(m.p90),
            us(m.p99),
            us(m.p999),
            us(m.max),
            m.count
        );
    }
    let t = &report.tracking;
    let unit = rg_core::chain::common_unit(&report.joint_kinds);
    let position = if report.robot == "planar" {
        format!("max task error {:.2e} (arm units)", t.max_task_error)
    } else {
        format!("max position error {:.3} mm", t.max_position_error_mm)
    };
    let _ = writeln!(
        s,
        "tracking: {position}{} · smallest joint-limit margin {:.3} {unit} · joint-limit violations {} · H {:.4} → {:.4} · status {:?}",
        if report.orientation { format!(" · max orientation error {:.4}°", t.max_orientation_error_deg) } else { String::new() },
        t.min_limit_margin,
        report.joint_limit_violations,
        t.objective.first,
        t.objective.last,
        report.status_counts
    );
    let _ = write!(
        s,
        "safety: guard trips {} · non-finite references {} · largest joint step {:.2e} {unit}, {:.0} % of its joint's bound (exceeded {}) · setpoint checks {:?} · faults {:?}",
        report.guard_trips,
        report.safety.non_finite_references,
        report.safety.max_joint_step,
        report.safety.max_step_over_bound * 100.0,
        report.safety.step_violations,
        report.faults.setpoint_check,
        report.faults.fault
    );
    let _ = write!(
        s,
        "\nsafety: largest change of step {:.0} % of its joint's acceleration bound (exceeded {}) · largest jerk {:.0} % of its joint's bound (exceeded {})",
        report.safety.max_step_change_over_bound * 100.0,
        report.safety.acceleration_violations,
        report.safety.max_step_jerk_over_bound * 100.0,
        report.safety.jerk_violations,
    );
    for (what, path) in [
        ("path tracking", &report.tracking.path),
        ("the robot's path, measured states", &report.tracking.measured_path),
    ] {
        if let Some(p) = path {
            let _ = write!(
                s,
                "\n{what} (delay {} ms): position max {:.3} mm, rms {:.3} mm · orientation max {:.3}°, rms {:.3}°",
                p.delay_ms,
                p.max_position_error_mm,
                p.rms_position_error_mm,
                p.max_orientation_error_deg,
                p.rms_orientation_error_deg
            );
        }
    }
    if let Some(j) = &report.tracking.joints {
        let list = |v: &[f64]| v.iter().map(|e| format!("{e:.4}")).collect::<Vec<_>>().join(" ");
        let _ = write!(
            s,
            "\njoint tracking, measured against the reference applied ({} states): max {} · rms {} (joint units; worst joint {})",
            j.states,
            list(&j.max),
            list(&j.rms),
            j.worst
        );
    }
    s
}

#[cfg(test)]
mod tests {
    //! The report's safety figures on synthetic reference streams: each violation kind is seen
    //! and counted, a clean stream reports none (issue 32).
    use super::*;

    /// Fig. 2's planar arm at 1 kHz with bounds of 1 rad/s, 100 rad/s², 1e5 rad/s³: per cycle a
    /// step of 1e-3, a change of 1e-4 and a jerk of 1e-4.
    fn config() -> SystemConfig {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config");
        let text = format!(
            "scenario = {:?}\n[controller]\nmax_joint_velocity = 1.0\nmax_joint_acceleration = 100.0\nmax_joint_jerk = 1e5\n",
            dir.join("paper/fig2.toml")
        );
        SystemConfig::parse(&text, &dir.join("report_test.toml")).expect("config")
    }

    /// References `seq` 1..=len at the start posture moved by `offset(k)` (per joint).
    fn stream(cfg: &SystemConfig, len: u64, offset: impl Fn(u64) -> [f64; 4]) -> MessageLog {
        let start = cfg.scenario.start_rad();
        let references = (1..=len)
            .map(|k| {
                let mut r = JointReference { joint_count: 4, seq: k, ..JointReference::default() };
                let o = offset(k);
                for i in 0..4 {
                    r.q_ref[i] = start[i] + o[i];
                }
                (r, k * 1_000_000)
            })
            .collect();
        MessageLog { references, ..MessageLog::default() }
    }

    fn report(rec: &MessageLog) -> LiveReport {
        build(&config(), rec, 1.0, Some(0), Some(0))
    }

    /// Joint 1 (absolute angles: θ1 up, θ2 down by the same) moved by `x`.
    fn joint1(x: f64) -> [f64; 4] {
        [x, 0.0, 0.0, 0.0]
    }

    /// Episodes from telemetry: each run of one fault, the periods skipped before it counted
    /// from the previous one's start, a restart beginning anew.
    #[test]
    fn fault_episodes_count_the_periods_skipped_before_each_latch() {
        // cycle, fault, overruns so far
        let samples =
            [(1, 0, 0), (2, 0, 0), (3, 2, 500), (5, 2, 501), (6, 0, 501), (7, 0, 520), (8, 2, 900), (1, 2, 3)];
        let telemetry: Vec<_> = samples
            .iter()
            .map(|&(cycle, f, overruns)| ControllerTelemetry { cycle, fault: f, overruns, ..Default::default() })
            .collect();
        let e = |fault: &str, from_cycle, samples, skipped_before| FaultEpisode {
            fault: fault.into(),
            from_cycle,
            samples,
            skipped_before,
        };
        let overruns = fault::name(2);
        assert_eq!(
            fault_episodes(&telemetry),
            [
                e("none", 1, 2, 0),
                e(overruns, 3, 2, 500),
                e("none", 6, 2, 1),
                e(overruns, 8, 1, 399),
                e(overruns, 1, 1, 3),
            ]
        );
        assert!(fault_episodes(&[]).is_empty());
    }

    /// A gap within a controller run is missing references; a restart (`seq` from 1 again)
    /// begins a new run and is no gap.
    #[test]
    fn continuity_counts_gaps_within_a_run_and_restarts_between_runs() {
        let cfg = config();
        let mut rec = stream(&cfg, 10, |_| joint1(0.0));
        rec.references.retain(|(r, _)| r.seq != 4 && r.seq != 5);
        let restart = stream(&cfg, 3, |_| joint1(0.0)).references;
        rec.references.extend(restart);
        assert_eq!(continuity(&rec), (2, 2));
        let r = report(&rec);
        assert_eq!((r.references_missing, r.controller_runs), (2, 2));
    }

    /// The verdict of a stream that is safe but came with no telemetry and no joint state: not a
    /// clean run locally; through a tunnel (which carries neither) it is, its losses reported
    /// apart.
    #[test]
    fn the_verdict_names_each_problem() {
        let cfg = config();
        let mut rec = stream(&cfg, 10, |_| joint1(0.0));
        rec.references.retain(|(r, _)| r.seq != 4);
        let r = report(&rec);
        let messages = |p: Vec<Problem>| p.into_iter().map(|p| p.message).collect::<Vec<_>>();
        assert_eq!(
            messages(r.problems(false)),
            [
                "1 references never arrived",
                "no telemetry arrived: allocations, guard trips and overruns are unknown",
                "no joint state arrived from the plant or servo driver",
            ]
        );
        assert_eq!(NotClean(r.problems(false)).exit_code(), 5, "missing before no data");
        assert!(r.problems(true).is_empty());
        let jump = report(&stream(&cfg, 100, |k| joint1(if k >= 50 { -2e-3 } else { 0.0 })));
        let unsafe_ = jump.problems(true);
        assert!(unsafe_[0].message.starts_with("unsafe references: 0 non-finite, 1 steps over the velocity bound"));
        assert_eq!(NotClean(unsafe_).exit_code(), 3);
        let failed = LiveReport { controller_exit: Some(3), ..report(&stream(&cfg, 10, |_| joint1(0.0))) };
        assert_eq!(messages(failed.problems(true)), ["rg-controller exited with 3"]);
        assert_eq!(NotClean(failed.problems(true)).exit_code(), 7);
        let allocated = LiveReport { allocations_in_cycle: 2, ..failed };
        assert_eq!(NotClean(allocated.problems(true)).exit_code(), 4, "an allocation before a child's exit");
        // The codes are distinct and in the documented order.
        let codes: Vec<i32> = Verdict::ALL.iter().map(|v| v.exit_code()).collect();
        assert_eq!(codes, [3, 4, 5, 6, 7]);
    }

    /// Each unsafe kind alone makes the run unsafe; a local run with nothing wrong and its
    /// telemetry and states received has no problem at all (none missing is not "missing").
    #[test]
    fn each_unsafe_kind_alone_fails_the_run_and_a_clean_one_passes() {
        let cfg = config();
        let mut rec = stream(&cfg, 10, |_| joint1(0.0));
        rec.telemetry.push(ControllerTelemetry::default());
        rec.states.push(rg_ipc::JointState::default());
        let clean = report(&rec);
        assert!(clean.problems(false).is_empty(), "{:?}", clean.problems(false));
        let safety = |f: fn(&mut Safety)| {
            let mut r = clean.clone();
            f(&mut r.safety);
            r
        };
        let each = [
            safety(|s| s.non_finite_references = 1),
            safety(|s| s.step_violations = 1),
            safety(|s| s.acceleration_violations = 1),
            safety(|s| s.jerk_violations = 1),
            LiveReport { guard_trips: 1, ..clean.clone() },
            LiveReport { joint_limit_violations: 1, ..clean.clone() },
        ];
        for (i, r) in each.iter().enumerate() {
            let problems = r.problems(false);
            assert_eq!(problems.len(), 1, "kind {i}: {problems:?}");
            assert_eq!(NotClean(problems).exit_code(), 3, "kind {i}");
        }
    }

    /// A step's bound scales with the cycles it spans: the `seq` difference from the reference
    /// before it, 1 after a restart or for a repeated `seq` (the SHUTDOWN reference); and a
    /// repeated `seq` is neither a gap nor a new run.
    #[test]
    fn the_cycles_a_step_spans_and_a_repeated_seq() {
        let at = |seq| JointReference { seq, ..JointReference::default() };
        assert_eq!(cycles_apart(None, &at(8)), 1);
        assert_eq!(cycles_apart(Some(&at(5)), &at(8)), 3);
        assert_eq!(cycles_apart(Some(&at(5)), &at(5)), 1, "a repeated seq");
        assert_eq!(cycles_apart(Some(&at(5)), &at(1)), 1, "a restart");
        let cfg = config();
        let mut rec = stream(&cfg, 3, |_| joint1(0.0));
        let last = rec.references[2];
        rec.references.push(last);
        assert_eq!(continuity(&rec), (0, 1));
    }

    /// The bounds the report judges by, per period and per second, as the config gives them
    /// (1 rad/s, 100 rad/s², 1e5 rad/s³ at 1 kHz), and the fastest joint velocity measured.
    #[test]
    fn the_report_states_its_bounds_and_the_velocity_measured() {
        let cfg = config();
        let r = report(&stream(&cfg, 100, |k| joint1(-4e-4 * k.saturating_sub(49) as f64)));
        let s = &r.safety;
        let close = |v: &[f64], want: f64| v.len() == 4 && v.iter().all(|x| (x - want).abs() <= 1e-12 * want);
        assert!((s.allowed_joint_step - 1e-3).abs() < 1e-15, "{}", s.allowed_joint_step);
        assert!(close(&s.allowed_joint_steps, 1e-3), "{:?}", s.allowed_joint_steps);
        assert!(close(&s.allowed_step_changes, 1e-4), "{:?}", s.allowed_step_changes);
        assert!(close(&s.allowed_step_jerks, 1e-4), "{:?}", s.allowed_step_jerks);
        assert!(close(&s.joint_velocity_bounds, 1.0), "{:?}", s.joint_velocity_bounds);
        assert!(close(&s.joint_acceleration_bounds, 100.0), "{:?}", s.joint_acceleration_bounds);
        assert!(close(&s.joint_jerk_bounds, 1e5), "{:?}", s.joint_jerk_bounds);
        // Joint 1 at 0.4 rad/s from seq 50 on.
        assert!((s.joint_velocity_max[0] - 0.4).abs() < 1e-9, "{:?}", s.joint_velocity_max);
    }

    /// Joint 1's positions for seq 0..=100: at rest, then from seq `from` on its step grows by
    /// `change` a period up to `top` (moving down), and stays there.
    fn ramp(from: u64, change: f64, top: f64) -> Vec<f64> {
        let (mut q, mut d) = (0.0f64, 0.0f64);
        let mut path = vec![0.0];
        for k in 1..=100u64 {
            if k >= from {
                d = (d + change).min(top);
            }
            q -= d;
            path.push(q);
        }
        path
    }

    /// A reference exactly on a bound is within it (the tolerances are for rounding): steps of
    /// exactly the velocity bound, reached by changes of exactly the acceleration bound, reached
    /// by jerks of exactly the jerk bound, count no violation.
    #[test]
    fn a_reference_on_its_bounds_is_no_violation() {
        let cfg = config();
        // Jerk 1e-4 a period for one period, then the change 1e-4 held until the step is 1e-3.
        let path = ramp(50, 1e-4, 1e-3);
        let r = report(&stream(&cfg, 100, |k| joint1(path[k as usize])));
        let s = &r.safety;
        assert!((s.max_step_over_bound - 1.0).abs() < 1e-9, "{}", s.max_step_over_bound);
        assert!((s.max_step_change_over_bound - 1.0).abs() < 1e-9, "{}", s.max_step_change_over_bound);
        assert!((s.max_step_jerk_over_bound - 1.0).abs() < 1e-9, "{}", s.max_step_jerk_over_bound);
        assert_eq!((s.step_violations, s.acceleration_violations, s.jerk_violations), (0, 0, 0));
        // Per second: 100 rad/s² and 1e5 rad/s³ on joint 1, nothing on the others.
        assert!((s.joint_acceleration_max[0] - 100.0).abs() < 1e-6, "{:?}", s.joint_acceleration_max);
        assert!((s.joint_jerk_max[0] - 1e5).abs() < 1e-3, "{:?}", s.joint_jerk_max);
        assert_eq!((s.joint_acceleration_max[2], s.joint_jerk_max[2]), (0.0, 0.0));
    }

    /// A step across a lost reference spans two cycles and may be twice the bound; a reference
    /// delivered twice (the same `seq`) is no step, and its repeat no stop: neither is counted.
    #[test]
    fn a_step_across_a_gap_and_a_repeated_reference_are_judged_by_the_cycles() {
        let cfg = config();
        // Joint 1 at 0.9 of the velocity bound, reached gently before seq 20.
        let path = ramp(1, 5e-5, 9e-4);
        let mut rec = stream(&cfg, 100, |k| joint1(path[k as usize]));
        rec.references.retain(|(r, _)| r.seq != 60);
        let twice = rec.references[80];
        rec.references.insert(81, twice);
        let r = report(&rec);
        let s = &r.safety;
        assert_eq!((s.step_violations, s.acceleration_violations, s.jerk_violations), (0, 0, 0));
        assert!((s.max_step_over_bound - 0.9).abs() < 1e-9, "{}", s.max_step_over_bound);
        assert_eq!(r.references_missing, 1);
    }

    #[test]
    fn a_clean_stream_reports_no_violation() {
        let cfg = config();
        // A smooth move within all three bounds: a cosine of 0.05 rad over 1 s.
        let r =
            report(&stream(&cfg, 1000, |k| joint1(-0.025 * (1.0 - (k as f64 * 1e-3 * core::f64::consts::TAU).cos()))));
        let s = &r.safety;
        assert_eq!(
            (s.non_finite_references, s.step_violations, s.acceleration_violations, s.jerk_violations),
            (0, 0, 0, 0)
        );
        assert_eq!((r.references_missing, r.joint_limit_violations, r.controller_runs), (0, 0, 1));
        assert!(s.max_step_over_bound > 0.1 && s.max_step_over_bound < 1.0, "{}", s.max_step_over_bound);
    }

    #[test]
    fn a_velocity_step_is_counted_and_so_are_its_acceleration_and_jerk() {
        let cfg = config();
        // A jump of twice the step bound at seq 50.
        let r = report(&stream(&cfg, 100, |k| joint1(if k >= 50 { -2e-3 } else { 0.0 })));
        let s = &r.safety;
        assert_eq!(s.step_violations, 1);
        assert!((s.max_step_over_bound - 2.0).abs() < 1e-9, "{}", s.max_step_over_bound);
        // The change: +2e-3 then −2e-3 (20× the bound, twice); the jerk: three times over.
        assert_eq!((s.acceleration_violations, s.jerk_violations), (2, 3));
    }

    #[test]
    fn an_acceleration_step_within_the_velocity_bound_is_counted() {
        let cfg = config();
        // From rest to half the velocity bound at once (seq 50 on).
        let r = report(&stream(&cfg, 100, |k| joint1(-5e-4 * k.saturating_sub(49) as f64)));
        let s = &r.safety;
        assert_eq!(s.step_violations, 0);
        assert_eq!(s.acceleration_violations, 1, "the change 5e-4 at the onset, 5x its bound");
        assert_eq!(s.jerk_violations, 2, "the change's own change at the onset and just after");
        assert!((s.joint_acceleration_max[0] - 500.0).abs() < 1e-6, "{:?}", s.joint_acceleration_max);
    }

    #[test]
    fn a_jerk_within_the_acceleration_bound_is_counted() {
        let cfg = config();
        // Accelerations of ±0.8 of the bound, alternating each cycle from seq 50: each change
        // within its bound, each change of it 1.6x the jerk bound.
        let mut q = 0.0;
        let mut d = 0.0;
        let mut path = vec![0.0];
        for k in 1..=100u64 {
            let c = if k >= 50 {
                if k % 2 == 0 {
                    -8e-5
                } else {
                    8e-5
                }
            } else {
                0.0
            };
            d += c;
            q += d;
            path.push(q);
        }
        let r = report(&stream(&cfg, 100, |k| joint1(path[k as usize])));
        let s = &r.safety;
        assert_eq!((s.step_violations, s.acceleration_violations), (0, 0));
        assert!(s.jerk_violations >= 49, "{}", s.jerk_violations);
        assert!((s.max_step_jerk_over_bound - 1.6).abs() < 1e-6, "{}", s.max_step_jerk_over_bound);
    }

    #[test]
    fn non_finite_references_gaps_and_restarts_are_counted_and_located() {
        let cfg = config();
        let mut rec = stream(&cfg, 100, |_| [0.0; 4]);
        rec.references[30].0.q_ref[2] = f64::NAN;
        // seq 61 and 62 lost; a restart (seq from 1 again) after seq 100.
        rec.references.retain(|(r, _)| r.seq != 61 && r.seq != 62);
        let again = stream(&cfg, 10, |_| [0.0; 4]);
        rec.references.extend(again.references);
        let r = report(&rec);
        assert_eq!(r.safety.non_finite_references, 1);
        assert_eq!(r.references_missing, 2);
        assert_eq!(r.controller_runs, 2);
    }

    #[test]
    fn a_reference_past_a_joint_limit_is_counted() {
        let cfg = config();
        // fig2 starts with θ4 at its upper limit (90°); 1e-3 rad past it for ten references.
        let r = report(&stream(&cfg, 100, |k| [0.0, 0.0, 0.0, if (40..50).contains(&k) { 1e-3 } else { 0.0 }]));
        assert_eq!(r.joint_limit_violations, 10);
        assert!(r.tracking.min_limit_margin < -9e-4, "{}", r.tracking.min_limit_margin);
    }

    /// A stream held twice (no setpoint yet, then a stale span), followed after, with one
    /// cycle that answered an older setpoint than one visible at its wake.
    #[test]
    fn after_the_last_hold_the_stream_is_counted_and_a_lagging_cycle_is_seen() {
        const MS: u64 = 1_000_000;
        let cfg = config();
        let mut rec = stream(&cfg, 100, |_| [0.0; 4]);
        // Setpoint j (10..=99): stamped at j ms + 0.5, handed over at + 0.55, visible at + 0.6.
        for j in 10..100 {
            rec.sent.push(crate::live::Sent {
                stamp_ns: j * MS + MS / 2,
                sent_ns: j * MS + 55 * MS / 100,
                visible_ns: j * MS + 6 * MS / 10,
            });
        }
        rec.first_setpoint_ns = 10 * MS + MS / 2;
        for (r, _) in &mut rec.references {
            let k = r.seq;
            r.cycle_start_ns = k * MS;
            let answered = match k {
                50 => Some(48),
                70 => Some(68),
                _ => (k > 10).then(|| k - 1),
            };
            if let Some(j) = answered {
                r.setpoint_seq = j;
                r.setpoint_stamp_ns = j * MS + MS / 2;
            }
            if k <= 10 {
                r.status = status::NO_SETPOINT;
            }
            if (30..=35).contains(&k) {
                r.status = status::STALE;
            }
            // Setpoint 69 refused: the reference that saw it answers 68 again, and is not behind.
            if k == 70 {
                r.status = status::SETPOINT_REJECTED;
            }
        }
        let a = report(&rec).after_last_hold;
        assert_eq!((a.cycles, a.setpoints_sent, a.setpoints_answered, a.behind), (65, 65, 63, 1));
        // Never held: the whole run; and no setpoint at all leaves nothing behind.
        rec.references.iter_mut().for_each(|(r, _)| r.status &= status::SETPOINT_REJECTED);
        let a = report(&rec).after_last_hold;
        assert_eq!((a.cycles, a.setpoints_sent, a.behind), (100, 90, 1));
        let a = report(&stream(&cfg, 10, |_| [0.0; 4])).after_last_hold;
        assert_eq!((a.cycles, a.setpoints_sent, a.setpoints_answered, a.behind), (10, 0, 0, 0));
    }

    /// `tracking.objective`: the first and last H, the extremes, and every second reference of
    /// 250 in the series (mutations: the fields dropped, `len / 100` as `*` or `%`, the first
    /// and the sampling tests inverted, `%` as `/` or `+`).
    #[test]
    fn the_objective_trace_keeps_its_ends_its_extremes_and_a_hundred_samples() {
        // All above 0 and all below: the extremes start from ±∞, not from 0.
        for offset in [2.0, -2.0] {
            let h = |k: u64| (k as f64 * 0.1).sin() + offset;
            let mut rec = stream(&config(), 250, |_| [0.0; 4]);
            for (r, _) in &mut rec.references {
                r.objective = h(r.seq);
            }
            let o = report(&rec).tracking.objective;
            assert_eq!((o.first, o.last), (h(1), h(250)));
            let all: std::vec::Vec<f64> = (1..=250).map(h).collect();
            assert_eq!(o.min, all.iter().copied().fold(f64::INFINITY, f64::min));
            assert_eq!(o.max, all.iter().copied().fold(f64::NEG_INFINITY, f64::max));
            let expected: std::vec::Vec<(u64, f64)> = (1..=250).step_by(2).map(|k| (k, h(k))).collect();
            assert_eq!(o.series, expected);
        }
    }

    /// A hold after the stream ended (the last setpoint visible at 9.6 ms; cycles 11–15
    /// stale, the harness's wait having outlasted the timeout) is not the last hold: the one
    /// of cycles 3–4 is, and the stream ends with cycle 10, the first to wake after it
    /// (mutation: without the end, `cycles` is 0).
    #[test]
    fn a_hold_after_the_stream_ended_is_not_the_last_hold() {
        const MS: u64 = 1_000_000;
        let mut rec = stream(&config(), 15, |_| [0.0; 4]);
        for j in 1..10 {
            rec.sent.push(crate::live::Sent {
                stamp_ns: j * MS + MS / 2,
                sent_ns: j * MS + 55 * MS / 100,
                visible_ns: j * MS + 6 * MS / 10,
            });
        }
        rec.first_setpoint_ns = MS + MS / 2;
        for (r, _) in &mut rec.references {
            let k = r.seq;
            r.cycle_start_ns = k * MS;
            if k > 1 {
                r.setpoint_seq = (k - 1).min(9);
                r.setpoint_stamp_ns = r.setpoint_seq * MS + MS / 2;
            }
            if (3..=4).contains(&k) || k > 10 {
                r.status = status::STALE;
            }
        }
        let a = report(&rec).after_last_hold;
        assert_eq!((a.cycles, a.setpoints_sent, a.setpoints_answered, a.behind), (6, 6, 6, 0));
    }
}
