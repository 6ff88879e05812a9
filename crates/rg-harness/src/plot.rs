//! PNG figures in the style of the paper's, drawn with plotters.
//!
//! Text needs a TrueType font: the first of [`FONT_PATHS`] that exists is loaded once. Without
//! one the figures are still drawn, without captions and tick labels.
use std::path::Path;
use std::sync::OnceLock;

use anyhow::{anyhow, Context as _};
use plotters::prelude::*;
use rg_core::planar::Planar;
use rg_core::Vector;

use plotters::coord::CoordTranslate;

use crate::paper::{Method, Run, Sample, Scenario};

/// Where a sans-serif font is looked for (Debian's fonts-dejavu-core first).
pub const FONT_PATHS: [&str; 3] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
];

/// Whether a font was found and registered (done once per process).
pub fn have_font() -> bool {
    static FONT: OnceLock<bool> = OnceLock::new();
    *FONT.get_or_init(|| {
        FONT_PATHS.iter().find_map(|p| std::fs::read(p).ok()).is_some_and(|bytes| {
            // Leaked once: plotters keeps a 'static reference to the font data.
            let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
            plotters::style::register_font("sans-serif", FontStyle::Normal, bytes).is_ok()
        })
    })
}

/// How a joint of `kind` is drawn: the factor from its unit and the unit drawn (degrees, or mm
/// for a prismatic joint).
pub fn display_scale(kind: rg_core::chain::JointKind) -> (f64, &'static str) {
    match kind {
        rg_core::chain::JointKind::Revolute => (180.0 / std::f64::consts::PI, "deg"),
        rg_core::chain::JointKind::Prismatic => (1000.0, "mm"),
    }
}

fn colour(m: Method) -> RGBColor {
    match m {
        Method::Ps => RGBColor(120, 120, 120),
        Method::Pg => RGBColor(31, 119, 180),
        Method::Rg => RGBColor(214, 39, 40),
    }
}

fn err<E: std::fmt::Debug>(e: E) -> anyhow::Error {
    anyhow!("plotting: {e:?}")
}

/// Draw the figures for `runs` (one or several methods on one scenario) into `dir`:
/// `joints.png` (each joint against its limits vs sample; the planar arm's relative angles,
/// Fig 2), `objective.png` (H vs sample, Fig 6), `task_error.png` (position and orientation
/// error vs sample) and, for the planar arm, per run `arm.png` / `arm_<method>.png` (arm
/// snapshots, Figs 3–5).
pub fn figures(runs: &[Run], scenario: &Scenario, dir: &Path) -> anyhow::Result<()> {
    joints(runs, scenario, &dir.join("joints.png")).context("joints.png")?;
    objective(runs, scenario, &dir.join("objective.png")).context("objective.png")?;
    task_error(runs, scenario, &dir.join("task_error.png")).context("task_error.png")?;
    if scenario.planar().is_some() {
        for run in runs {
            let name = if runs.len() == 1 {
                "arm.png".to_string()
            } else {
                format!("arm_{}.png", run.summary.method.as_str())
            };
            arm(run, scenario, &dir.join(&name)).with_context(|| name.clone())?;
        }
    }
    Ok(())
}

fn joints(runs: &[Run], sc: &Scenario, path: &Path) -> anyhow::Result<()> {
    let n = sc.joints();
    let (lower, upper, _) = sc.evaluator()?.bounds();
    let what = if sc.planar().is_some() { "relative angle" } else { "q" };
    let rows = n.div_ceil(2);
    let root = BitMapBackend::new(path, (1000, 320 * rows as u32)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let panels = root.split_evenly((rows, 2));
    let samples = sc.samples as f64;
    let kinds = sc.joint_kinds();
    for (i, panel) in panels.iter().enumerate().take(n) {
        let (scale, unit) = display_scale(kinds[i]);
        let (lim_lo, lim_hi) = (lower[i] * scale, upper[i] * scale);
        let mut lo = if lim_lo.is_finite() { lim_lo - 10.0 } else { -100.0f64 };
        let mut hi = if lim_hi.is_finite() { lim_hi + 10.0 } else { 100.0f64 };
        for r in runs {
            for s in &r.samples {
                lo = lo.min(s.theta[i] * scale - 5.0);
                hi = hi.max(s.theta[i] * scale + 5.0);
            }
        }
        let mut b = ChartBuilder::on(panel);
        b.margin(10).x_label_area_size(30).y_label_area_size(45);
        if have_font() {
            b.caption(format!("joint {} ({what}, {unit}) and its limits", i + 1), ("sans-serif", 18));
        }
        let mut chart = b.build_cartesian_2d(0.0..samples, lo..hi).map_err(err)?;
        let mut mesh = chart.configure_mesh();
        if !have_font() {
            mesh.x_labels(0).y_labels(0);
        }
        mesh.draw().map_err(err)?;
        for lim in [lim_lo, lim_hi].into_iter().filter(|l| l.is_finite()) {
            chart.draw_series(LineSeries::new([(0.0, lim), (samples, lim)], BLACK.mix(0.5))).map_err(err)?;
        }
        draw_runs(&mut chart, runs, |s| s.theta[i] * scale)?;
    }
    root.present().map_err(err)
}

/// One line per run (`y` of each sample against `k`), coloured and labelled by method, and the
/// legend.
fn draw_runs<'a, DB, CT>(
    chart: &mut ChartContext<'a, DB, CT>,
    runs: &[Run],
    y: impl Fn(&Sample) -> f64,
) -> anyhow::Result<()>
where
    DB: DrawingBackend + 'a,
    CT: CoordTranslate<From = (f64, f64)>,
{
    for r in runs {
        let c = colour(r.summary.method);
        let series = chart
            .draw_series(LineSeries::new(r.samples.iter().map(|s| (s.k as f64, y(s))), c.stroke_width(2)))
            .map_err(err)?;
        if have_font() {
            series
                .label(r.summary.method.as_str().to_uppercase())
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 15, y)], c));
        }
    }
    if have_font() {
        chart.configure_series_labels().background_style(WHITE.mix(0.8)).border_style(BLACK).draw().map_err(err)?;
    }
    Ok(())
}

fn objective(runs: &[Run], sc: &Scenario, path: &Path) -> anyhow::Result<()> {
    let root = BitMapBackend::new(path, (800, 500)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for s in runs.iter().flat_map(|r| &r.samples) {
        lo = lo.min(s.h);
        hi = hi.max(s.h);
    }
    let pad = ((hi - lo) * 0.05).max(1e-3);
    let mut b = ChartBuilder::on(&root);
    b.margin(15).x_label_area_size(35).y_label_area_size(55);
    if have_font() {
        b.caption(format!("{}: objective H vs iteration", sc.name), ("sans-serif", 20));
    }
    let mut chart = b.build_cartesian_2d(0.0..sc.samples as f64, (lo - pad)..(hi + pad)).map_err(err)?;
    let mut mesh = chart.configure_mesh();
    if !have_font() {
        mesh.x_labels(0).y_labels(0);
    }
    mesh.draw().map_err(err)?;
    draw_runs(&mut chart, runs, |s| s.h)?;
    root.present().map_err(err)
}

/// Position error (mm; the planar arm: milli-units) and, for a pose task, orientation error
/// (deg) vs sample, on a log axis.
fn task_error(runs: &[Run], sc: &Scenario, path: &Path) -> anyhow::Result<()> {
    let pose = sc.task_dim() == 6;
    let root = BitMapBackend::new(path, (900, if pose { 700 } else { 400 })).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let panels = root.split_evenly((if pose { 2 } else { 1 }, 1));
    type Part = (&'static str, fn(&Sample) -> f64);
    let parts: [Part; 2] = [
        ("position error, mm", |s| s.task_error * 1e3),
        ("orientation error, deg", |s| s.orientation_error.to_degrees()),
    ];
    for (panel, (label, value)) in panels.iter().zip(parts) {
        let hi = runs.iter().flat_map(|r| &r.samples).map(value).fold(1e-9, f64::max) * 2.0;
        let mut b = ChartBuilder::on(panel);
        b.margin(10).x_label_area_size(30).y_label_area_size(60);
        if have_font() {
            b.caption(format!("{}: {label}", sc.name), ("sans-serif", 18));
        }
        let mut chart = b.build_cartesian_2d(0.0..sc.samples as f64, (1e-12f64..hi).log_scale()).map_err(err)?;
        let mut mesh = chart.configure_mesh();
        if !have_font() {
            mesh.x_labels(0).y_labels(0);
        }
        mesh.draw().map_err(err)?;
        draw_runs(&mut chart, runs, |s| value(s).max(1e-12))?;
    }
    root.present().map_err(err)
}

fn arm(run: &Run, sc: &Scenario, path: &Path) -> anyhow::Result<()> {
    let Some(planar) = sc.planar() else { return Ok(()) };
    let n = planar.link_lengths.len();
    let reach: f64 = planar.link_lengths.iter().sum();
    let arm = Planar::<8>::new(core::array::from_fn(|i| planar.link_lengths.get(i).copied().unwrap_or(0.0)));
    let root = BitMapBackend::new(path, (700, 700)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let mut b = ChartBuilder::on(&root);
    b.margin(15).x_label_area_size(30).y_label_area_size(40);
    if have_font() {
        b.caption(
            format!("{}: {} arm snapshots", sc.name, run.summary.method.as_str().to_uppercase()),
            ("sans-serif", 20),
        );
    }
    // Frame every drawn point (arm snapshots, path, disc) in a square window.
    let (mut x0, mut x1, mut y0, mut y1) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    let mut grow = |x: f64, y: f64| {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    };
    let mut pts = [[0.0; 2]; 9];
    for s in &run.samples {
        arm.points(&Vector::<8>::from_fn(|i, _| s.q.get(i).copied().unwrap_or(0.0)), &mut pts);
        pts[..=n].iter().for_each(|p| grow(p[0], p[1]));
    }
    if let Some(d) = &planar.obstacle {
        grow(d.centre[0] - d.radius, d.centre[1] - d.radius);
        grow(d.centre[0] + d.radius, d.centre[1] + d.radius);
    }
    let half = 0.55 * (x1 - x0).max(y1 - y0).max(0.1 * reach);
    let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    let mut chart = b.build_cartesian_2d((cx - half)..(cx + half), (cy - half)..(cy + half)).map_err(err)?;
    let mut mesh = chart.configure_mesh();
    if !have_font() {
        mesh.x_labels(0).y_labels(0);
    }
    mesh.draw().map_err(err)?;
    if let Some(d) = &planar.obstacle {
        let disc = (0..=64).map(|k| {
            let t = k as f64 / 64.0 * std::f64::consts::TAU;
            (d.centre[0] + d.radius * t.cos(), d.centre[1] + d.radius * t.sin())
        });
        chart
            .draw_series(std::iter::once(Polygon::new(disc.collect::<Vec<_>>(), BLACK.mix(0.6).filled())))
            .map_err(err)?;
    }
    let every = (run.samples.len() / 20).max(1);
    let c = colour(run.summary.method);
    for (idx, s) in run.samples.iter().enumerate() {
        if idx % every != 0 && idx + 1 != run.samples.len() {
            continue;
        }
        let q = Vector::<8>::from_fn(|i, _| s.q.get(i).copied().unwrap_or(0.0));
        arm.points(&q, &mut pts);
        let line: Vec<(f64, f64)> = pts[..=n].iter().map(|p| (p[0], p[1])).collect();
        chart.draw_series(LineSeries::new(line, c.mix(0.6))).map_err(err)?;
    }
    let ee: Vec<(f64, f64)> = run.samples.iter().map(|s| (s.p[0], s.p[1])).collect();
    chart.draw_series(LineSeries::new(ee, BLACK.stroke_width(2))).map_err(err)?;
    root.present().map_err(err)
}

/// One panel of [`measured`]: lines of `(t_s, value)` points.
pub struct Panel {
    /// The panel's caption.
    pub caption: String,
    /// Each line's legend and points; the first black, the second red.
    pub lines: Vec<(&'static str, Vec<(f64, f64)>)>,
}

/// `tracking.png` of a live run: one panel per [`Panel`], stacked on a shared time axis (s).
/// The live run draws the reference's and the measured states' path errors, and its worst
/// joint's reference against its measured position.
pub fn measured(panels: &[Panel], path: &Path) -> anyhow::Result<()> {
    let root = BitMapBackend::new(path, (900, 300 * panels.len().max(1) as u32)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let points = || panels.iter().flat_map(|p| &p.lines).flat_map(|l| &l.1);
    let t_end = points().map(|p| p.0).fold(1e-3, f64::max);
    for (area, panel) in root.split_evenly((panels.len().max(1), 1)).iter().zip(panels) {
        let values = || panel.lines.iter().flat_map(|l| &l.1).map(|p| p.1);
        let (lo, hi) = (values().fold(f64::INFINITY, f64::min), values().fold(f64::NEG_INFINITY, f64::max));
        let (lo, hi) = if lo.is_finite() { (lo, hi) } else { (0.0, 1.0) };
        let pad = ((hi - lo) * 0.05).max(1e-6);
        let mut b = ChartBuilder::on(area);
        b.margin(10).x_label_area_size(30).y_label_area_size(60);
        if have_font() {
            b.caption(&panel.caption, ("sans-serif", 18));
        }
        let mut chart = b.build_cartesian_2d(0.0..t_end, (lo - pad)..(hi + pad)).map_err(err)?;
        let mut mesh = chart.configure_mesh();
        if !have_font() {
            mesh.x_labels(0).y_labels(0);
        }
        mesh.draw().map_err(err)?;
        for ((legend, line), c) in panel.lines.iter().zip([BLACK, RGBColor(214, 39, 40)]) {
            let drawn = chart.draw_series(LineSeries::new(line.iter().copied(), c.stroke_width(2))).map_err(err)?;
            if have_font() {
                drawn.label(*legend).legend(move |(x, y)| PathElement::new([(x, y), (x + 15, y)], c));
            }
        }
        if have_font() {
            chart.configure_series_labels().background_style(WHITE.mix(0.8)).border_style(BLACK).draw().map_err(err)?;
        }
    }
    root.present().map_err(err)
}
