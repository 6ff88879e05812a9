//! `rg-harness replay FILE`: re-run the controller's own cycle (`rg_cycle`) on a black-box
//! recording, check that every recorded reference comes out bit for bit, and plot the window.
//!
//! The controller is built from the configuration the recording names (or `--config`), as
//! `rg-controller` built it; the recording's snapshot is restored into it; then each recorded
//! cycle is re-run with its recorded inputs ([`rg_cycle::recording::replay`]). A configuration
//! whose text differs from the recorded one is refused unless given with `--config` (then only
//! warned about: the comparison judges).
//!
//! The plot (`replay.png` in the output directory): each joint's reference against its limits
//! (the planar arm's relative angles), the task error (position and orientation), and a row per
//! status bit set at least once, over the recording's time.
use std::path::{Path, PathBuf};

use anyhow::{bail, Context as _};
use plotters::prelude::*;
use rg_config::model::ModelVisitor;
use rg_config::SystemConfig;
use rg_core::kinematics::Kinematics;
use rg_core::objective::Objective;
use rg_cycle::cycle::Controller;
use rg_cycle::recording::{self, reason, Recording};
use rg_ipc::messages::{fault, status};
use rg_model::Model;
use serde::Serialize;

use crate::plot::have_font;

/// What `rg-harness replay` was asked to do.
#[derive(Debug, Clone)]
pub struct ReplayOptions {
    /// The recording.
    pub file: PathBuf,
    /// The configuration to build the controller from (default: the one recorded).
    pub config: Option<PathBuf>,
    /// Where the plot and the summary go.
    pub out: PathBuf,
}

/// The error `rg-harness replay` ends with when references differ from the recording (exit 3).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{differ} of {cycles} references differ from the recording (first: seq {first})")]
pub struct Mismatch {
    /// References that differ.
    pub differ: usize,
    /// Cycles replayed.
    pub cycles: usize,
    /// The first differing reference's `seq`.
    pub first: u64,
}

impl Mismatch {
    /// The exit code of `rg-harness replay` for a mismatch.
    pub const EXIT_CODE: i32 = 3;
}

/// What the replay found (also written as `replay.json`).
#[derive(Debug, Clone, Serialize)]
pub struct ReplaySummary {
    /// The recording.
    pub file: String,
    /// Why it was written.
    pub reason: &'static str,
    /// The fault latched when it was written.
    pub fault: &'static str,
    /// The configuration the controller was built from.
    pub config: String,
    /// Cycles replayed.
    pub cycles: usize,
    /// Setpoints offered in them.
    pub setpoints: usize,
    /// The references' `seq` of the first and last cycle.
    pub seq: (u64, u64),
    /// The window's length, s.
    pub span_s: f64,
    /// `seq` of the references that differed (empty: every one reproduced bit for bit).
    pub mismatched_seqs: Vec<u64>,
}

/// Replay `opts.file` (see the module docs).
pub fn run(opts: &ReplayOptions) -> anyhow::Result<ReplaySummary> {
    let rec = Recording::read_file(&opts.file).with_context(|| format!("reading {}", opts.file.display()))?;
    let config = opts.config.clone().unwrap_or_else(|| PathBuf::from(&rec.origin.config_path));
    let instance = Some(rec.origin.instance.as_str()).filter(|i| !i.is_empty());
    let (cfg, _) = SystemConfig::load_for(&config, instance)?;
    if cfg.text != rec.origin.config_text {
        if opts.config.is_none() {
            bail!(
                "{} changed since the recording was made; pass the configuration it was made with as --config",
                config.display()
            );
        }
        eprintln!("rg-harness: warning: {} is not the recorded configuration's text", config.display());
    }
    std::fs::create_dir_all(&opts.out).with_context(|| format!("creating {}", opts.out.display()))?;
    let summary = cfg.scenario.visit(Replay { rec: &rec, cfg: &cfg, file: &opts.file, out: &opts.out })??;
    let json = serde_json::to_string_pretty(&summary)?;
    std::fs::write(opts.out.join("replay.json"), json + "\n").context("writing replay.json")?;
    Ok(summary)
}

struct Replay<'a> {
    rec: &'a Recording,
    cfg: &'a SystemConfig,
    file: &'a Path,
    out: &'a Path,
}

impl ModelVisitor for Replay<'_> {
    type Output = anyhow::Result<ReplaySummary>;
    fn visit<K, O, const N: usize, const M: usize, const R: usize>(self, model: Model<K, O, N, M>) -> Self::Output
    where
        K: Kinematics<N, M> + Copy + std::fmt::Debug + Send + 'static,
        O: Objective<N, K::Data> + Copy + std::fmt::Debug + Send + 'static,
    {
        let (rec, c) = (self.rec, &self.cfg.controller);
        let h = &rec.header;
        let bounds = model.bounds;
        let mut controller = Controller::<K, O, N, M, R>::new(model, c.method, c.settings(self.cfg.alpha()), None);
        let replayed = recording::replay(&mut controller, rec)?;
        let limited = |q: &[f64]| bounds.coordinates.limited(&rg_core::Vector::<N>::from_fn(|i, _| q[i]));
        let joints: Vec<Vec<f64>> =
            rec.entries.iter().map(|e| limited(&e.reference.q_ref[..N]).as_slice().to_vec()).collect();
        let units = bounds.kinds.map(|k| k.unit());
        plot(rec, &joints, (&bounds.lower, &bounds.upper), &units, &self.out.join("replay.png"))
            .context("replay.png")?;
        let first = rec.entries.first().map_or(0, |e| e.now_ns);
        let last = rec.entries.last().map_or(0, |e| e.now_ns);
        Ok(ReplaySummary {
            file: self.file.display().to_string(),
            reason: reason::name(h.reason),
            fault: fault::name(h.fault),
            config: self.cfg.path.display().to_string(),
            cycles: rec.entries.len(),
            setpoints: rec.offers.len(),
            seq: (
                rec.entries.first().map_or(0, |e| e.reference.seq),
                rec.entries.last().map_or(0, |e| e.reference.seq),
            ),
            span_s: (last - first) as f64 * 1e-9,
            mismatched_seqs: replayed.mismatches.iter().map(|&i| rec.entries[i].reference.seq).collect(),
        })
    }
}

fn err<E: std::fmt::Debug>(e: E) -> anyhow::Error {
    anyhow::anyhow!("plotting: {e:?}")
}

/// The window: a strip per joint (reference and limits, in the joint's unit), the task error,
/// the status bits.
fn plot(
    rec: &Recording,
    joints: &[Vec<f64>],
    limits: (&[f64], &[f64]),
    units: &[&str],
    path: &Path,
) -> anyhow::Result<()> {
    let n = limits.0.len();
    let t0 = rec.entries.first().map_or(0, |e| e.now_ns);
    let t: Vec<f64> = rec.entries.iter().map(|e| (e.now_ns - t0) as f64 * 1e-9).collect();
    let t_end = t.last().copied().unwrap_or(0.0).max(1e-3);
    let bits: Vec<(u32, &str)> = (0..32)
        .map(|b| 1u32 << b)
        .filter(|b| rec.entries.iter().any(|e| e.reference.status & b != 0))
        .filter_map(|b| status::names(b).next().map(|name| (b, name)))
        .collect();
    let strip = 110;
    let status_h = 60 + 22 * bits.len().max(1) as u32;
    let root = BitMapBackend::new(path, (1000, strip * n as u32 + 220 + status_h)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let (joint_area, rest) = root.split_vertically(strip * n as u32);
    let (error_area, status_area) = rest.split_vertically(220);
    let font = have_font();
    for (i, area) in joint_area.split_evenly((n, 1)).iter().enumerate() {
        let (lo_lim, hi_lim) = (limits.0[i], limits.1[i]);
        let (mut lo, mut hi) =
            joints.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), q| (l.min(q[i]), h.max(q[i])));
        for l in [lo_lim, hi_lim].into_iter().filter(|l| l.is_finite()) {
            lo = lo.min(l);
            hi = hi.max(l);
        }
        if !(lo.is_finite() && hi.is_finite()) {
            (lo, hi) = (-1.0, 1.0);
        }
        let pad = ((hi - lo) * 0.05).max(1e-3);
        let mut b = ChartBuilder::on(area);
        b.margin(4).x_label_area_size(if i + 1 == n { 25 } else { 0 }).y_label_area_size(55);
        if font {
            b.caption(format!("joint {} ({}) and its limits", i + 1, units[i]), ("sans-serif", 14));
        }
        let mut chart = b.build_cartesian_2d(0.0..t_end, lo - pad..hi + pad).map_err(err)?;
        let mut mesh = chart.configure_mesh();
        mesh.max_light_lines(2);
        if !font {
            mesh.x_labels(0).y_labels(0);
        }
        mesh.draw().map_err(err)?;
        for l in [lo_lim, hi_lim].into_iter().filter(|l| l.is_finite()) {
            chart.draw_series(LineSeries::new([(0.0, l), (t_end, l)], RED.mix(0.6))).map_err(err)?;
        }
        let line = t.iter().zip(joints).map(|(&t, q)| (t, q[i]));
        chart.draw_series(LineSeries::new(line, BLUE.stroke_width(1))).map_err(err)?;
    }
    let errors =
        |f: fn(&rg_ipc::JointReference) -> f64| t.iter().zip(&rec.entries).map(move |(&t, e)| (t, f(&e.reference)));
    let hi = rec.entries.iter().map(|e| e.reference.task_error.max(e.reference.orientation_error)).fold(0.0, f64::max);
    let mut b = ChartBuilder::on(&error_area);
    b.margin(6).x_label_area_size(25).y_label_area_size(55);
    if font {
        b.caption("task error: position (blue), orientation rad (green)", ("sans-serif", 14));
    }
    let mut chart = b.build_cartesian_2d(0.0..t_end, 0.0..(hi * 1.1).max(1e-9)).map_err(err)?;
    let mut mesh = chart.configure_mesh();
    mesh.y_label_formatter(&|y| format!("{y:.1e}"));
    if !font {
        mesh.x_labels(0).y_labels(0);
    }
    mesh.draw().map_err(err)?;
    chart.draw_series(LineSeries::new(errors(|r| r.task_error), BLUE)).map_err(err)?;
    chart.draw_series(LineSeries::new(errors(|r| r.orientation_error), GREEN)).map_err(err)?;
    let mut b = ChartBuilder::on(&status_area);
    b.margin(6).x_label_area_size(25).y_label_area_size(150);
    if font {
        b.caption("status bits (time s)", ("sans-serif", 14));
    }
    let rows = bits.len().max(1);
    let mut chart = b.build_cartesian_2d(0.0..t_end, (0..rows).into_segmented()).map_err(err)?;
    let names: Vec<&str> = bits.iter().map(|(_, n)| *n).collect();
    let label = |v: &SegmentValue<usize>| match v {
        SegmentValue::CenterOf(i) => names.get(*i).map_or(String::new(), |n| n.to_string()),
        _ => String::new(),
    };
    let mut mesh = chart.configure_mesh();
    mesh.y_labels(rows).disable_y_mesh().y_label_formatter(&label).label_style(("sans-serif", 13));
    if !font {
        mesh.x_labels(0).y_labels(0);
    }
    mesh.draw().map_err(err)?;
    // A mark per cycle with the bit set, a period wide (at least a pixel).
    let dt = (t_end / t.len().max(1) as f64).max(t_end / 1000.0);
    for (row, (bit, _)) in bits.iter().enumerate() {
        let marks = t.iter().zip(&rec.entries).filter(|(_, e)| e.reference.status & bit != 0);
        chart
            .draw_series(marks.map(|(&t, _)| {
                Rectangle::new(
                    [(t - dt / 2.0, SegmentValue::Exact(row)), (t + dt / 2.0, SegmentValue::Exact(row + 1))],
                    RGBColor(214, 39, 40).filled(),
                )
            }))
            .map_err(err)?;
    }
    root.present().map_err(err)
}
