//! The bench figures: the percentile distribution on a log "nines" axis, the floors on the
//! same axes, and the wake-up lateness over time.
use std::path::Path;

use anyhow::anyhow;
use plotters::prelude::*;
use rg_rt::stats::LatencyHistogram;

use crate::plot::have_font;

fn err<E: std::fmt::Debug>(e: E) -> anyhow::Error {
    anyhow!("plotting: {e:?}")
}

const COLOURS: [RGBColor; 8] = [
    RGBColor(214, 39, 40),
    RGBColor(120, 120, 120),
    RGBColor(255, 127, 14),
    RGBColor(160, 160, 160),
    RGBColor(31, 119, 180),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(23, 190, 207),
];

/// Latency (µs, log) against `1/(1 − percentile)` (log: 0 → 1, 90 % → 10, 99 % → 100, …).
pub fn percentiles(curves: &[(String, LatencyHistogram)], path: &Path) -> anyhow::Result<()> {
    let root = BitMapBackend::new(path, (1100, 650)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let mut lo = f64::MAX;
    let mut hi: f64 = 1.0;
    let mut pts = Vec::new();
    for (_, h) in curves {
        let mut v = Vec::new();
        if !h.is_empty() {
            for it in h.histogram().iter_quantiles(5) {
                let q = it.quantile_iterated_to();
                if q >= 1.0 {
                    break;
                }
                let us = (h.histogram().highest_equivalent(it.value_iterated_to()) as f64 / 1e3).max(0.01);
                lo = lo.min(us);
                hi = hi.max(us);
                v.push((1.0 / (1.0 - q), us));
            }
        }
        pts.push(v);
    }
    let lo = if lo == f64::MAX { 0.01 } else { lo * 0.8 };
    let mut b = ChartBuilder::on(&root);
    b.margin(15).x_label_area_size(40).y_label_area_size(60);
    if have_font() {
        b.caption("latency by percentile (x: 1/(1−p); 10 = p90, 100 = p99, 1000 = p99.9)", ("sans-serif", 20));
    }
    let mut chart = b.build_cartesian_2d((1.0f64..1e6f64).log_scale(), (lo..hi * 1.5).log_scale()).map_err(err)?;
    let mut mesh = chart.configure_mesh();
    mesh.x_desc("1/(1 − percentile)").y_desc("µs");
    if !have_font() {
        mesh.x_labels(0).y_labels(0);
    }
    mesh.draw().map_err(err)?;
    for (i, ((name, _), v)) in curves.iter().zip(&pts).enumerate() {
        let c = COLOURS[i % COLOURS.len()];
        let s = chart.draw_series(LineSeries::new(v.iter().copied(), c.stroke_width(2))).map_err(err)?;
        if have_font() {
            s.label(name.clone()).legend(move |(x, y)| PathElement::new([(x, y), (x + 15, y)], c.stroke_width(2)));
        }
    }
    if have_font() {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(err)?;
    }
    root.present().map_err(err)
}

/// Wake-up lateness (µs, log) over time, the controller's and the probe's.
pub fn timeseries(controller: &[(u64, i64)], probe: &[(u64, i64)], path: &Path) -> anyhow::Result<()> {
    let root = BitMapBackend::new(path, (1100, 500)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let t0 = controller.first().map(|p| p.0).into_iter().chain(probe.first().map(|p| p.0)).min().unwrap_or(0);
    let to_pts = |s: &[(u64, i64)]| -> Vec<(f64, f64)> {
        s.iter().map(|&(t, l)| ((t.saturating_sub(t0)) as f64 / 1e9, (l.max(10) as f64) / 1e3)).collect()
    };
    let (c, p) = (to_pts(controller), to_pts(probe));
    let t_max = c.iter().chain(&p).map(|v| v.0).fold(1e-3, f64::max);
    let y_max = c.iter().chain(&p).map(|v| v.1).fold(1.0, f64::max);
    let mut b = ChartBuilder::on(&root);
    b.margin(15).x_label_area_size(40).y_label_area_size(60);
    if have_font() {
        b.caption("wake-up lateness over time (first fixed-rate phase)", ("sans-serif", 20));
    }
    let mut chart = b.build_cartesian_2d(0.0..t_max, (0.01..y_max * 1.5).log_scale()).map_err(err)?;
    let mut mesh = chart.configure_mesh();
    mesh.x_desc("s").y_desc("µs");
    if !have_font() {
        mesh.x_labels(0).y_labels(0);
    }
    mesh.draw().map_err(err)?;
    for (name, pts, colour) in [("OS floor (probe)", &p, COLOURS[1]), ("controller", &c, COLOURS[0])] {
        let s = chart.draw_series(pts.iter().map(|&(x, y)| Circle::new((x, y), 1, colour.filled()))).map_err(err)?;
        if have_font() {
            s.label(name).legend(move |(x, y)| Circle::new((x + 7, y), 3, colour.filled()));
        }
    }
    if have_font() {
        chart.configure_series_labels().background_style(WHITE.mix(0.8)).border_style(BLACK).draw().map_err(err)?;
    }
    root.present().map_err(err)
}
