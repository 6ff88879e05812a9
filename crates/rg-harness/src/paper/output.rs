//! `trajectory.csv`, `summary.json` and the figures of one run.
use std::fmt::Write as _;
use std::path::Path;

use anyhow::Context as _;

use super::{Run, Scenario};

/// The CSV header for `n` joints: `k,q1..qN,theta1..thetaN,px,py,H,basis,task_error`.
pub fn csv_header(n: usize) -> String {
    let mut h = String::from("k");
    (1..=n).for_each(|i| write!(h, ",q{i}").unwrap_or(()));
    (1..=n).for_each(|i| write!(h, ",theta{i}").unwrap_or(()));
    h.push_str(",px,py,H,basis,task_error");
    h
}

/// The columns after the joint ones, for readers of the CSV.
pub const CSV_COLUMNS: [&str; 5] = ["px", "py", "H", "basis", "task_error"];

/// Write `trajectory.csv` (radians; shortest round-trip float formatting).
pub fn write_csv(run: &Run, path: &Path) -> anyhow::Result<()> {
    let n = run.samples.first().map_or(0, |s| s.q.len());
    let mut out = csv_header(n);
    out.push('\n');
    for s in &run.samples {
        write!(out, "{}", s.k)?;
        for v in s.q.iter().chain(&s.theta) {
            write!(out, ",{v}")?;
        }
        writeln!(out, ",{},{},{},{},{}", s.p[0], s.p[1], s.h, s.basis, s.task_error)?;
    }
    std::fs::write(path, out).with_context(|| format!("writing {}", path.display()))
}

/// Write `trajectory.csv`, `summary.json` and the single-method figures into `dir`.
pub fn write_run(run: &Run, scenario: &Scenario, dir: &Path) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    write_csv(run, &dir.join("trajectory.csv"))?;
    let json = serde_json::to_string_pretty(&run.summary)?;
    std::fs::write(dir.join("summary.json"), json + "\n")
        .with_context(|| format!("writing summary in {}", dir.display()))?;
    crate::plot::figures(std::slice::from_ref(run), scenario, dir)
}
