//! `trajectory.csv`, `summary.json` and the figures of one run. The live report writes its
//! `trajectory.csv` with the same functions, so the two can be compared column by column.
use std::fmt::Write as _;
use std::path::Path;

use anyhow::Context as _;

use super::{Run, Sample, Scenario};

/// The task columns of an `m`-dimensional task.
fn task_columns(m: usize) -> &'static [&'static str] {
    match m {
        2 => &["px", "py"],
        3 => &["px", "py", "pz"],
        _ => &["px", "py", "pz", "rx", "ry", "rz"],
    }
}

/// The CSV header of `sc`: `k,q1..qN[,theta1..thetaN],<task>,H,basis,task_error[,orientation_error]`
/// — the relative angles `theta` for the planar arm only, the task columns `px,py` (planar),
/// `px,py,pz` (position) or `px,py,pz,rx,ry,rz` (pose: position and rotation vector), the
/// orientation error for a pose task only.
pub fn csv_header(sc: &Scenario) -> String {
    let n = sc.joints();
    let mut h = String::from("k");
    (1..=n).for_each(|i| write!(h, ",q{i}").unwrap_or(()));
    if sc.planar().is_some() {
        (1..=n).for_each(|i| write!(h, ",theta{i}").unwrap_or(()));
    }
    for c in task_columns(sc.task_dim()) {
        write!(h, ",{c}").unwrap_or(());
    }
    h.push_str(",H,basis,task_error");
    if sc.task_dim() == 6 {
        h.push_str(",orientation_error");
    }
    h
}

/// One CSV row of `s` under [`csv_header`] (radians; shortest round-trip float formatting).
pub fn csv_row(out: &mut String, sc: &Scenario, s: &Sample) -> std::fmt::Result {
    write!(out, "{}", s.k)?;
    for v in &s.q {
        write!(out, ",{v}")?;
    }
    if sc.planar().is_some() {
        for v in &s.theta {
            write!(out, ",{v}")?;
        }
    }
    for v in &s.p {
        write!(out, ",{v}")?;
    }
    write!(out, ",{},{},{}", s.h, s.basis, s.task_error)?;
    if sc.task_dim() == 6 {
        write!(out, ",{}", s.orientation_error)?;
    }
    out.push('\n');
    Ok(())
}

/// Write `trajectory.csv` for `samples`.
pub fn write_csv(samples: &[Sample], sc: &Scenario, path: &Path) -> anyhow::Result<()> {
    let mut out = csv_header(sc);
    out.push('\n');
    for s in samples {
        csv_row(&mut out, sc, s)?;
    }
    std::fs::write(path, out).with_context(|| format!("writing {}", path.display()))
}

/// Write `trajectory.csv`, `summary.json` and the single-method figures into `dir`.
pub fn write_run(run: &Run, scenario: &Scenario, dir: &Path) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    write_csv(&run.samples, scenario, &dir.join("trajectory.csv"))?;
    let json = serde_json::to_string_pretty(&run.summary)?;
    std::fs::write(dir.join("summary.json"), json + "\n")
        .with_context(|| format!("writing summary in {}", dir.display()))?;
    crate::plot::figures(std::slice::from_ref(run), scenario, dir)
}
