//! The command-line counts of the benches that take them (`steps`, `smooth_target`).
use anyhow::{Context, Result};

/// The count after the option `name`, taken from `it`.
pub fn count(it: &mut impl Iterator<Item = String>, name: &str) -> Result<usize> {
    let v = it.next().with_context(|| format!("{name} needs a value"))?;
    v.parse().with_context(|| format!("{name} {v}: not a count"))
}
