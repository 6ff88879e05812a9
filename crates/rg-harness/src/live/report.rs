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
use rg_controller::stats::{LatencyHistogram, Percentiles};
use rg_controller::SystemConfig;
use rg_ipc::messages::status;
use rg_ipc::JointReference;
use serde::Serialize;

use super::Recording;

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

/// `tracking`.
#[derive(Debug, Clone, Serialize)]
pub struct Tracking {
    /// Largest `|f(q_ref) − p|` over the references that answer a setpoint.
    pub max_task_error: f64,
    /// The same at the last such reference.
    pub final_task_error: f64,
}

/// `report.json`.
#[derive(Debug, Clone, Serialize)]
pub struct LiveReport {
    /// Instance the run used.
    pub instance: String,
    /// Scenario name.
    pub scenario: String,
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
    /// Reference `seq`s between 1 and the last that never arrived (must be 0).
    pub references_missing: u64,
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
    /// Setpoints sent.
    pub setpoints_sent: u64,
    /// Setpoints that some reference answered.
    pub setpoints_answered: u64,
    /// Setpoint periods the harness skipped (it was late itself).
    pub setpoint_periods_skipped: u64,
    /// Joint states received.
    pub states_received: u64,
    /// Latencies.
    pub latency_ns: Latencies,
    /// Jitter.
    pub jitter_ns: Jitter,
    /// Tracking.
    pub tracking: Tracking,
    /// References with a relative angle outside the scenario's limits.
    pub joint_limit_violations: u64,
    /// References per status bit name (`ok` for none).
    pub status_counts: BTreeMap<String, u64>,
    /// Counts of the references' `setpoint_check` and `fault` codes.
    pub faults: Faults,
    /// What the references did, checked against the controller's own bounds.
    pub safety: Safety,
    /// Controller runs seen (a restart on the instance starts a new `seq` count).
    pub controller_runs: u64,
    /// Status bit names of the last regular (not `SHUTDOWN`) reference.
    pub last_status: Vec<String>,
    /// Its latched fault (`none`, `plant_lost`, `overruns`).
    pub last_fault: String,
    /// Exit code of `rg-controller` (`null` with `--attach`).
    pub controller_exit: Option<i32>,
    /// Exit code of `rg-plant` (`null` with `--attach`).
    pub plant_exit: Option<i32>,
}

/// `faults`: references per code (only codes that occurred).
#[derive(Debug, Clone, Default, Serialize)]
pub struct Faults {
    /// Per `setpoint_check` code name (`ok` excluded).
    pub setpoint_check: BTreeMap<String, u64>,
    /// Per latched `fault` code name (`none` excluded).
    pub fault: BTreeMap<String, u64>,
}

/// `safety`: every reference received, in arrival order (across controller restarts).
#[derive(Debug, Clone, Default, Serialize)]
pub struct Safety {
    /// References with a non-finite joint value (must be 0).
    pub non_finite_references: u64,
    /// Largest `|Δq_i|` between consecutive references, per cycle (rad).
    pub max_joint_step: f64,
    /// The bound: `max_joint_velocity / rate_hz` (rad).
    pub allowed_joint_step: f64,
    /// Consecutive references farther apart than the bound allows (must be 0).
    pub step_violations: u64,
}

/// Name of a `setpoint_check` code.
pub fn setpoint_check_name(code: u32) -> &'static str {
    use rg_ipc::messages::setpoint_check as c;
    match code {
        c::OK => "ok",
        c::WRONG_VERSION => "wrong_version",
        c::WRONG_DIMENSION => "wrong_dimension",
        c::NON_FINITE => "non_finite",
        c::UNREACHABLE => "unreachable",
        c::JUMP => "jump",
        _ => "unknown",
    }
}

/// Name of a `fault` code.
pub fn fault_name(code: u32) -> &'static str {
    use rg_ipc::messages::fault as f;
    match code {
        f::NONE => "none",
        f::PLANT_LOST => "plant_lost",
        f::OVERRUNS => "overruns",
        _ => "unknown",
    }
}

/// The names of the status bits, in bit order.
pub fn status_names(bits: u32) -> impl Iterator<Item = &'static str> {
    const NAMES: [(u32, &str); 12] = [
        (status::NO_SETPOINT, "no_setpoint"),
        (status::STALE, "stale"),
        (status::SETPOINT_REJECTED, "setpoint_rejected"),
        (status::DEGENERATE, "degenerate"),
        (status::VELOCITY_LIMITED, "velocity_limited"),
        (status::POSITION_CLAMPED, "position_clamped"),
        (status::PLANT_LOST, "plant_lost"),
        (status::GUARD_TRIPPED, "guard_tripped"),
        (status::OVERRUN, "overrun"),
        (status::FAULT, "fault"),
        (status::SHUTDOWN, "shutdown"),
        (status::TARGET_LIMITED, "target_limited"),
    ];
    NAMES.into_iter().filter(move |(b, _)| bits & b != 0).map(|(_, n)| n)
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
    /// Setpoints that some reference answered.
    pub answered: u64,
}

/// [`Histograms`] of `rec`.
pub fn histograms(cfg: &SystemConfig, rec: &Recording) -> Histograms {
    let mut h = Histograms {
        end_to_end: LatencyHistogram::new(),
        setpoint_age: LatencyHistogram::new(),
        compute: LatencyHistogram::new(),
        reference_to_plant: LatencyHistogram::new(),
        wakeup: LatencyHistogram::new(),
        period_error: LatencyHistogram::new(),
        answered: 0,
    };
    let mut publish_by_seq = BTreeMap::new();
    let mut last_answered = 0;
    for (r, recv) in &rec.references {
        publish_by_seq.insert(r.seq, r.publish_ns);
        if r.status & status::SHUTDOWN != 0 {
            continue;
        }
        h.compute.record(r.publish_ns.saturating_sub(r.cycle_start_ns));
        if r.setpoint_seq > last_answered {
            last_answered = r.setpoint_seq;
            h.answered += 1;
            h.end_to_end.record(recv.saturating_sub(r.setpoint_stamp_ns));
            h.setpoint_age.record(r.cycle_start_ns.saturating_sub(r.setpoint_stamp_ns));
        }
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
    let fixed_rate = cfg.controller.mode != rg_controller::Mode::Triggered;
    let period_ns = (1e9 / cfg.controller.rate_hz) as i64;
    let mut telemetry: Vec<_> = rec.telemetry.iter().filter(|t| t.status & status::SHUTDOWN == 0).collect();
    telemetry.sort_by_key(|t| t.cycle);
    for (i, t) in telemetry.iter().enumerate() {
        if fixed_rate {
            h.wakeup.record_signed(t.wakeup_lateness_ns);
        }
        if i > 0 && telemetry[i - 1].cycle + 1 == t.cycle {
            let dt = t.cycle_start_ns as i64 - telemetry[i - 1].cycle_start_ns as i64;
            h.period_error.record((dt - period_ns).unsigned_abs());
        }
    }
    h
}

/// Build the report from a recording.
pub fn build(
    cfg: &SystemConfig,
    rec: &Recording,
    duration_s: f64,
    controller_exit: Option<i32>,
    plant_exit: Option<i32>,
) -> LiveReport {
    let n = cfg.scenario.joints();
    let regular: Vec<_> =
        rec.references.iter().filter(|(r, _)| r.status & status::SHUTDOWN == 0).map(|(r, t)| (*r, *t)).collect();
    // A controller run is a stretch of increasing `seq` (a restart begins again at 1); within
    // each, every `seq` between the first and the last received must have arrived.
    let mut missing = 0;
    let mut controller_runs = 0;
    let mut safety =
        Safety { allowed_joint_step: cfg.controller.max_joint_velocity / cfg.controller.rate_hz, ..Safety::default() };
    let mut faults = Faults::default();
    let mut previous: Option<&JointReference> = None;
    for (r, _) in &rec.references {
        let q = &r.q_ref[..n];
        if q.iter().any(|v| !v.is_finite()) {
            safety.non_finite_references += 1;
        }
        let cycles_apart = match previous {
            Some(p) if r.seq > p.seq => {
                missing += r.seq - p.seq - 1;
                r.seq - p.seq
            }
            Some(p) if r.seq == p.seq => 1, // the SHUTDOWN reference repeats none; be lenient
            _ => {
                controller_runs += 1;
                1
            }
        };
        if let Some(p) = previous {
            let step = q.iter().zip(&p.q_ref[..n]).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
            safety.max_joint_step = safety.max_joint_step.max(step);
            if step > safety.allowed_joint_step * cycles_apart as f64 * (1.0 + 1e-9) {
                safety.step_violations += 1;
            }
        }
        if r.setpoint_check != 0 {
            *faults.setpoint_check.entry(setpoint_check_name(r.setpoint_check).into()).or_insert(0) += 1;
        }
        if r.fault != 0 {
            *faults.fault.entry(fault_name(r.fault).into()).or_insert(0) += 1;
        }
        previous = Some(r);
    }

    let latency = histograms(cfg, rec);
    let mut status_counts = BTreeMap::new();
    let mut max_err: f64 = 0.0;
    let mut final_err = 0.0;
    let mut violations = 0;
    let limits = cfg.scenario.limits.as_ref().map(|l| {
        let rad = |v: &[f64]| v.iter().map(|d| d.to_radians()).collect::<Vec<_>>();
        (rad(&l.theta_min_deg), rad(&l.theta_max_deg))
    });
    for (r, _) in &rec.references {
        let names: Vec<_> = status_names(r.status).collect();
        if names.is_empty() {
            *status_counts.entry("ok".to_string()).or_insert(0) += 1;
        }
        for name in names {
            *status_counts.entry(name.to_string()).or_insert(0) += 1;
        }
    }
    for (r, _) in &regular {
        if r.setpoint_seq > 0 {
            max_err = max_err.max(r.task_error);
            final_err = r.task_error;
        }
        if let Some((lo, hi)) = &limits {
            let theta = cfg.scenario.relative_at(&r.q_ref[..n]);
            if (0..n).any(|i| theta[i] < lo[i] - 1e-9 || theta[i] > hi[i] + 1e-9) {
                violations += 1;
            }
        }
    }
    let last_t = rec.telemetry.iter().max_by_key(|t| t.cycle).copied().unwrap_or_default();
    LiveReport {
        instance: cfg.instance.clone(),
        scenario: cfg.scenario.name.clone(),
        method: cfg.controller.method.as_str().into(),
        mode: cfg.controller.mode.as_str().into(),
        rate_hz: cfg.controller.rate_hz,
        setpoint_rate_hz: cfg.harness.setpoint_rate_hz,
        duration_s,
        cycles: regular.iter().map(|(r, _)| r.seq).max().unwrap_or(0),
        references_received: rec.references.len() as u64,
        references_missing: missing,
        overruns: last_t.overruns,
        longest_skip: last_t.longest_skip,
        allocations_in_cycle: last_t.allocations,
        connection_allocations: last_t.connection_allocations,
        guard_trips: last_t.guard_trips,
        setpoints_sent: rec.setpoints_sent,
        setpoints_answered: latency.answered,
        setpoint_periods_skipped: rec.setpoint_periods_skipped,
        states_received: rec.states.len() as u64,
        latency_ns: Latencies {
            setpoint_to_reference: latency.end_to_end.percentiles(),
            compute: latency.compute.percentiles(),
            reference_to_plant: latency.reference_to_plant.percentiles(),
        },
        jitter_ns: Jitter { wakeup: latency.wakeup.percentiles() },
        tracking: Tracking { max_task_error: max_err, final_task_error: final_err },
        joint_limit_violations: violations,
        status_counts,
        faults,
        safety,
        controller_runs,
        last_status: regular
            .last()
            .map(|(r, _)| status_names(r.status).map(String::from).collect())
            .unwrap_or_default(),
        last_fault: fault_name(regular.last().map_or(0, |(r, _)| r.fault)).into(),
        controller_exit,
        plant_exit,
    }
}

/// Write `report.json` and `trajectory.csv` (one row per regular reference, `k` = its `seq`,
/// the start posture as `k = 0`; the offline runner's columns) into `out`.
pub fn write(report: &LiveReport, cfg: &SystemConfig, rec: &Recording, out: &Path) -> anyhow::Result<()> {
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let json = serde_json::to_string_pretty(report)?;
    std::fs::write(out.join("report.json"), json + "\n")
        .with_context(|| format!("writing report in {}", out.display()))?;
    let sc = &cfg.scenario;
    let n = sc.joints();
    let mut csv = crate::paper::csv_header(n);
    csv.push('\n');
    let q0 = sc.start_rad();
    let h0 = sc.objective_at(&q0);
    let mut row = |k: u64, q: &[f64], h: f64, basis: &str, err: f64| -> anyhow::Result<()> {
        write!(csv, "{k}")?;
        for v in q.iter().chain(&sc.relative_at(q)) {
            write!(csv, ",{v}")?;
        }
        let p = sc.task_at(q);
        writeln!(csv, ",{},{},{},{},{}", p[0], p[1], h, basis, err)?;
        Ok(())
    };
    // As offline, row k's basis is the one of the step *leaving* sample k, i.e. the basis
    // reported with reference k + 1 (the last row repeats the last basis).
    let regular: Vec<&JointReference> =
        rec.references.iter().map(|(r, _)| r).filter(|r| r.status & status::SHUTDOWN == 0).collect();
    let basis = |mask: u32| -> String {
        let b: Vec<String> = (0..n).filter(|i| mask & (1 << i) != 0).map(|i| (i + 1).to_string()).collect();
        b.join("-")
    };
    let leaving = |i: usize| regular.get(i).or(regular.last()).map_or(String::new(), |r| basis(r.basis_mask));
    row(0, &q0, h0, &leaving(0), 0.0)?;
    for (i, r) in regular.iter().enumerate() {
        row(r.seq, &r.q_ref[..n], r.objective, &leaving(i + 1), r.task_error)?;
    }
    std::fs::write(out.join("trajectory.csv"), csv).with_context(|| format!("writing trajectory in {}", out.display()))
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
    let _ = writeln!(
        s,
        "tracking: max task error {:.2e} · joint-limit violations {} · status {:?}",
        report.tracking.max_task_error, report.joint_limit_violations, report.status_counts
    );
    let _ = write!(
        s,
        "safety: guard trips {} · non-finite references {} · largest joint step {:.2e} rad (bound {:.2e}, exceeded {}) · setpoint checks {:?} · faults {:?}",
        report.guard_trips,
        report.safety.non_finite_references,
        report.safety.max_joint_step,
        report.safety.allowed_joint_step,
        report.safety.step_violations,
        report.faults.setpoint_check,
        report.faults.fault
    );
    s
}
