//! `rg-harness streams`: tracking against setpoint rate, interpolation delay and feed-forward,
//! measured in one run. For each delay, rate and feed-forward choice, one `rg-harness run` of
//! the given job (the same motion at every rate, see [`crate::live`]) with
//! `interpolation_delay_ms` set and `max_extrapolation_ms = 20`; from each report the path
//! tracking (`tracking.path`) and how much of the acceleration bound was used. Writes
//! `streams.json`, `streams.md` (the table) and `tracking.png` (rms position error against the
//! rate, one line per delay and feed-forward choice).
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{anyhow, Context as _};
use plotters::prelude::*;
use serde::Serialize;

use crate::live;
use crate::plot::have_font;

/// What `rg-harness streams` was asked to do.
#[derive(Debug, Clone)]
pub struct StreamsOptions {
    /// The job (system config).
    pub config: PathBuf,
    /// Output directory.
    pub out: PathBuf,
    /// Seconds per run.
    pub duration_s: f64,
    /// Setpoint rates, Hz.
    pub rates_hz: Vec<f64>,
    /// Interpolation delays, ms.
    pub delays_ms: Vec<f64>,
    /// Instance prefix.
    pub instance: String,
    /// Where the binaries are.
    pub bin_dir: Option<PathBuf>,
}

/// One run's result.
#[derive(Debug, Clone, Serialize)]
pub struct StreamRow {
    /// `interpolation_delay_ms`.
    pub delay_ms: f64,
    /// Setpoint rate, Hz.
    pub rate_hz: f64,
    /// `--feed-forward`.
    pub feed_forward: bool,
    /// Path tracking.
    pub max_position_error_mm: f64,
    /// Path tracking.
    pub rms_position_error_mm: f64,
    /// Path tracking.
    pub max_orientation_error_deg: f64,
    /// Path tracking.
    pub rms_orientation_error_deg: f64,
    /// Largest change of step over its bound (≤ 1).
    pub max_step_change_over_bound: f64,
    /// Steps over the velocity bound, changes over the acceleration bound and jerks over the
    /// jerk bound (must be 0).
    pub violations: u64,
}

/// Run the sweep; the rows in run order.
pub fn run(opts: &StreamsOptions) -> anyhow::Result<Vec<StreamRow>> {
    std::fs::create_dir_all(&opts.out).with_context(|| format!("creating {}", opts.out.display()))?;
    let mut rows = Vec::new();
    for &delay in &opts.delays_ms {
        let tag = format!("delay{delay}");
        let set = [
            ("controller", "interpolation_delay_ms", toml::Value::Float(delay)),
            ("controller", "max_extrapolation_ms", toml::Value::Float(20.0)),
        ];
        let config = crate::bench::phase_config(&opts.config, &opts.out, &tag, &set)?;
        for &rate in &opts.rates_hz {
            for feed_forward in [false, true] {
                let name = format!("{tag}_{rate}hz{}", if feed_forward { "_ff" } else { "" });
                eprintln!("rg-harness streams: {name}");
                let report = live::run(&live::LiveOptions {
                    config: config.clone(),
                    out: opts.out.join(&name),
                    duration_s: Some(opts.duration_s),
                    instance: Some(format!("{}_{}", opts.instance, name.replace('.', "_"))),
                    bin_dir: opts.bin_dir.clone(),
                    attach: false,
                    remote: false,
                    inject: None,
                    stream: live::StreamOptions { setpoint_rate_hz: Some(rate), feed_forward, jitter_us: 0.0 },
                })?;
                let path = report.tracking.path.clone().ok_or_else(|| anyhow!("{name}: no path tracking"))?;
                rows.push(StreamRow {
                    delay_ms: delay,
                    rate_hz: rate,
                    feed_forward,
                    max_position_error_mm: path.max_position_error_mm,
                    rms_position_error_mm: path.rms_position_error_mm,
                    max_orientation_error_deg: path.max_orientation_error_deg,
                    rms_orientation_error_deg: path.rms_orientation_error_deg,
                    max_step_change_over_bound: report.safety.max_step_change_over_bound,
                    violations: report.safety.step_violations
                        + report.safety.acceleration_violations
                        + report.safety.jerk_violations,
                });
            }
        }
    }
    std::fs::write(opts.out.join("streams.json"), serde_json::to_string_pretty(&rows)?)?;
    std::fs::write(opts.out.join("streams.md"), table(&rows))?;
    plot(&rows, &opts.out.join("tracking.png"))?;
    Ok(rows)
}

/// The rows as a Markdown table.
pub fn table(rows: &[StreamRow]) -> String {
    let mut s = String::from(
        "| delay | rate | feed-forward | position max / rms, mm | orientation max / rms, ° | acceleration bound used | violations |\n|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        let _ = writeln!(
            s,
            "| {} ms | {} Hz | {} | {:.3} / {:.4} | {:.4} / {:.4} | {:.0} % | {} |",
            r.delay_ms,
            r.rate_hz,
            if r.feed_forward { "yes" } else { "no" },
            r.max_position_error_mm,
            r.rms_position_error_mm,
            r.max_orientation_error_deg,
            r.rms_orientation_error_deg,
            r.max_step_change_over_bound * 100.0,
            r.violations
        );
    }
    s
}

fn err<E: std::fmt::Debug>(e: E) -> anyhow::Error {
    anyhow!("plotting: {e:?}")
}

/// rms position error (mm, log) against the setpoint rate (Hz, log).
fn plot(rows: &[StreamRow], path: &Path) -> anyhow::Result<()> {
    let root = BitMapBackend::new(path, (900, 550)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let (lo, hi) = rows.iter().fold((f64::MAX, 0f64), |(lo, hi), r| {
        (lo.min(r.rms_position_error_mm.max(1e-6)), hi.max(r.rms_position_error_mm))
    });
    let (r_lo, r_hi) = rows.iter().fold((f64::MAX, 0f64), |(lo, hi), r| (lo.min(r.rate_hz), hi.max(r.rate_hz)));
    let mut b = ChartBuilder::on(&root);
    b.margin(15).x_label_area_size(40).y_label_area_size(60);
    if have_font() {
        b.caption("path tracking: rms position error against setpoint rate", ("sans-serif", 20));
    }
    let mut chart = b
        .build_cartesian_2d((r_lo * 0.8..r_hi * 1.25).log_scale(), (lo * 0.5..hi.max(lo) * 2.0).log_scale())
        .map_err(err)?;
    let mut mesh = chart.configure_mesh();
    mesh.x_desc("setpoint rate, Hz").y_desc("rms position error, mm");
    if !have_font() {
        mesh.x_labels(0).y_labels(0);
    }
    mesh.draw().map_err(err)?;
    let colours = [RGBColor(31, 119, 180), RGBColor(214, 39, 40), RGBColor(44, 160, 44), RGBColor(255, 127, 14)];
    let mut keys: Vec<(f64, bool)> = rows.iter().map(|r| (r.delay_ms, r.feed_forward)).collect();
    keys.sort_by(|a, b| a.partial_cmp(b).unwrap_or(std::cmp::Ordering::Equal));
    keys.dedup();
    for (i, (delay, ff)) in keys.iter().enumerate() {
        let c = colours[i % colours.len()];
        let mut pts: Vec<(f64, f64)> = rows
            .iter()
            .filter(|r| r.delay_ms == *delay && r.feed_forward == *ff)
            .map(|r| (r.rate_hz, r.rms_position_error_mm.max(1e-6)))
            .collect();
        pts.sort_by(|a, b| a.0.partial_cmp(&b.0).unwrap_or(std::cmp::Ordering::Equal));
        let style = if *ff { c.stroke_width(2) } else { c.stroke_width(1) };
        chart.draw_series(pts.iter().map(|&p| Circle::new(p, 3, c.filled()))).map_err(err)?;
        let s = chart.draw_series(LineSeries::new(pts, style)).map_err(err)?;
        if have_font() {
            let label = format!("delay {delay} ms{}", if *ff { ", feed-forward" } else { "" });
            s.label(label).legend(move |(x, y)| PathElement::new([(x, y), (x + 15, y)], style));
        }
    }
    if have_font() {
        chart.configure_series_labels().background_style(WHITE.mix(0.8)).border_style(BLACK).draw().map_err(err)?;
    }
    root.present().map_err(err)
}
