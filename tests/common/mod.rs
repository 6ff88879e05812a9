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
    rg_harness::paper::run(&scenario(name), method).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// The directory holding the workspace's binaries for the profile this test was built with
/// (`target/<profile>/`, the parent of the test's `deps/`), brought up to date first: cargo
/// builds a package's binaries for its own integration tests only, so `rg-controller` and
/// `rg-plant` could otherwise be missing or stale. Up to date, the build is a no-op.
pub fn bin_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("test executable");
    let dir = exe.parent().and_then(|d| d.parent()).expect("target/<profile>").to_path_buf();
    {
        static BUILD: std::sync::Once = std::sync::Once::new();
        BUILD.call_once(|| {
            let release = dir.file_name().is_some_and(|n| n == "release");
            let mut cmd = std::process::Command::new(env!("CARGO"));
            cmd.args(["build", "-p", "rg-controller", "-p", "rg-plant", "-p", "rg-harness"]);
            if release {
                cmd.arg("--release");
            }
            cmd.arg("--quiet");
            let status = cmd.current_dir(env!("CARGO_MANIFEST_DIR")).status().expect("cargo build");
            assert!(status.success(), "building the binaries failed");
        });
    }
    dir
}

/// A fresh, empty temporary directory for test `name`.
pub fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rg-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

/// An instance name no other test (or parallel run) uses.
pub fn unique_instance(name: &str) -> String {
    let nanos = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.subsec_nanos());
    format!("test_{name}_{}_{nanos}", std::process::id())
}
