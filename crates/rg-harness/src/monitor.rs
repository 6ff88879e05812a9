//! `rg-harness monitor`: a live terminal view of a running controller. It attaches read-only
//! (one subscriber on `reference`, one on `telemetry`; it publishes and notifies nothing, so
//! the loop cannot tell it is there beyond one more subscriber to copy into), and every
//! `--interval-ms` redraws:
//! status bits, fault and setpoint-check codes, the cycle rate, overruns, allocations, guard
//! trips and refused setpoints, wake-up lateness and compute percentiles over the last
//! interval, each joint against its limits, the task error.
use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::Context as _;
use rg_config::SystemConfig;
use rg_ipc::messages::{fault, setpoint_check, status};
use rg_ipc::ports::{self, Services};
use rg_ipc::{ControllerTelemetry, JointReference};
use rg_rt::stats::LatencyHistogram;

/// What `rg-harness monitor` was asked to do.
#[derive(Debug, Clone)]
pub struct MonitorOptions {
    /// The job's system config (for the instance name, the joint limits and the task).
    pub config: PathBuf,
    /// Override the config's instance.
    pub instance: Option<String>,
    /// Redraw period.
    pub interval: Duration,
    /// Stop after this long (default: until interrupted).
    pub duration: Option<Duration>,
    /// Plain text, one frame after another (no screen clearing): for logs and tests.
    pub plain: bool,
}

/// Limits of each joint, for the bars (lower, upper, in the limits' coordinates).
struct Limits {
    lower: Vec<f64>,
    upper: Vec<f64>,
    orientation: bool,
    model: Box<dyn rg_config::model::Evaluate>,
}

/// Run the monitor until `duration` passes or SIGINT/SIGTERM.
pub fn run(opts: &MonitorOptions) -> anyhow::Result<()> {
    let (cfg, names) = SystemConfig::load_for(&opts.config, opts.instance.as_deref())?;
    cfg.enter_domain()?;
    let model = cfg.scenario.evaluator()?;
    let (lower, upper, _) = model.bounds();
    let limits = Limits { lower, upper, orientation: model.rotation_rows() == 3, model };
    rg_rt::signal::install_termination_handler().context("installing the SIGINT handler")?;
    ports::quiet_logs();
    let node = ports::open_node(&format!("rg-monitor.{}", names.instance())).context("creating the node")?;
    let services = Services::open_with(&node, &names, cfg.capacity()).context("opening the services")?;
    let references = ports::subscriber(&services.reference, Services::RECORD_BUFFER)?;
    let telemetry = ports::subscriber(&services.telemetry, Services::RECORD_BUFFER)?;
    let started = Instant::now();
    let mut last: Option<(JointReference, ControllerTelemetry, Instant)> = None;
    while !rg_rt::signal::termination_requested() && opts.duration.is_none_or(|d| started.elapsed() < d) {
        std::thread::sleep(opts.interval);
        let mut newest_ref = None;
        while let Ok(Some(s)) = references.receive() {
            newest_ref = Some(*s);
        }
        let (mut wakeup, mut compute) = (LatencyHistogram::new(), LatencyHistogram::new());
        let mut newest_t = None;
        while let Ok(Some(t)) = telemetry.receive() {
            wakeup.record_signed(t.wakeup_lateness_ns);
            compute.record(t.compute_ns);
            newest_t = Some(*t);
        }
        let now = Instant::now();
        let frame = match (newest_ref, newest_t) {
            (Some(r), Some(t)) => {
                let rate = last
                    .map(|(_, lt, at)| t.cycle.saturating_sub(lt.cycle) as f64 / now.duration_since(at).as_secs_f64());
                let f = render(names.instance(), &r, &t, rate, &wakeup, &compute, &limits);
                last = Some((r, t, now));
                f
            }
            _ => format!("instance {}: no controller publishing (waiting)\n", names.instance()),
        };
        if opts.plain {
            println!("{frame}");
        } else {
            print!("\x1b[H\x1b[2J{frame}");
        }
    }
    Ok(())
}

fn render(
    instance: &str,
    r: &JointReference,
    t: &ControllerTelemetry,
    rate: Option<f64>,
    wakeup: &LatencyHistogram,
    compute: &LatencyHistogram,
    limits: &Limits,
) -> String {
    let mut s = String::new();
    let bits: Vec<_> = status::names(r.status).collect();
    let _ = writeln!(
        s,
        "rg-harness monitor · instance {instance} · cycle {} · {}",
        t.cycle,
        rate.map_or("rate …".into(), |v| format!("{v:.0} cycles/s"))
    );
    let _ = writeln!(
        s,
        "status {} · fault {} · setpoint check {} · setpoint {}",
        if bits.is_empty() { "ok".to_string() } else { bits.join(" ") },
        fault::name(r.fault),
        setpoint_check::name(r.setpoint_check),
        r.setpoint_seq
    );
    let _ = writeln!(
        s,
        "overruns {} (longest skip {}) · allocations {} (at connections {}) · guard trips {} · refused setpoints {} ({} other source)",
        t.overruns,
        t.longest_skip,
        t.allocations,
        t.connection_allocations,
        t.guard_trips,
        t.refused_setpoints,
        t.other_source_setpoints
    );
    if !wakeup.is_empty() {
        let _ = writeln!(s, "wake-up lateness {}", wakeup.percentiles().line_us());
        let _ = writeln!(s, "compute          {}", compute.percentiles().line_us());
    }
    let position = if limits.orientation {
        format!("task error {:.3} mm, {:.4}°", r.task_error * 1e3, r.orientation_error.to_degrees())
    } else {
        format!("task error {:.3e}", r.task_error)
    };
    let _ = writeln!(s, "{position} · H {:.4}", r.objective);
    let n = (r.joint_count as usize).min(r.q_ref.len());
    let theta = limits.model.limited(&r.q_ref[..n]);
    for (i, v) in theta.iter().enumerate() {
        let (lo, hi) =
            (limits.lower.get(i).copied().unwrap_or(f64::NAN), limits.upper.get(i).copied().unwrap_or(f64::NAN));
        let _ = writeln!(s, "  joint {} {:+.4} rad {}", i + 1, v, bar(*v, lo, hi));
    }
    s
}

/// `[lo ----|---- hi]`: where `v` lies between its limits, 30 characters.
fn bar(v: f64, lo: f64, hi: f64) -> String {
    if !(lo.is_finite() && hi.is_finite() && hi > lo) {
        return String::new();
    }
    const W: usize = 30;
    let x = ((v - lo) / (hi - lo)).clamp(0.0, 1.0);
    let at = ((x * (W - 1) as f64).round() as usize).min(W - 1);
    let mut b: String = (0..W).map(|i| if i == at { '|' } else { '-' }).collect();
    if x <= 0.0 || x >= 1.0 {
        b = b.replace('|', "#");
    }
    format!("[{lo:+.2} {b} {hi:+.2}]")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bar_shows_where_a_joint_is() {
        assert_eq!(bar(0.0, -1.0, 1.0).matches('|').count(), 1);
        assert!(bar(2.0, -1.0, 1.0).contains('#'), "at or past a limit");
        assert_eq!(bar(0.0, f64::NEG_INFINITY, 1.0), "");
    }
}
