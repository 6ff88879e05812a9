//! Shared helpers of the cross-crate tests.
#![allow(dead_code)]

use std::path::PathBuf;

use rg_harness::paper::{Method, Run, Scenario};

/// The repository's `config/` directory.
pub fn config_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("config")
}

/// Load `config/paper/<name>.toml`.
pub fn scenario(name: &str) -> Scenario {
    let path = Scenario::locate(name, &config_dir());
    Scenario::load(&path).unwrap_or_else(|e| panic!("{e}"))
}

/// Run a paper scenario.
pub fn run(name: &str, method: Method) -> Run {
    rg_harness::paper::run(&scenario(name), method)
}
