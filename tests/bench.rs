//! `rg-harness bench`, short: every file it promises, and the report's schema. Nothing here
//! judges a time (the figures are the report's business, read as ratios).
use std::process::Command;

use serde_json::Value;

mod common;

#[test]
fn a_short_bench_run_writes_every_file_and_the_report_schema() {
    let out = common::temp_dir("bench");
    let output = Command::new(common::bin_dir().join("rg-harness"))
        .arg("bench")
        .arg("--config")
        .arg(common::config_dir().join("default.toml"))
        .args(["--duration", "1", "--instance", &common::unique_instance("bench"), "--out"])
        .arg(&out)
        .arg("--bin-dir")
        .arg(common::bin_dir())
        .arg("--compare")
        .arg(common::config_dir().join("panda.toml"))
        .output()
        .expect("rg-harness bench");
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(output.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&output.stderr));
    assert!(stdout.contains("IPC floor") && stdout.contains("conditions"), "{stdout}");
    let report: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).expect("report.json")).expect("JSON");
    for key in [
        "/baseline/os_floor_wakeup_ns/p99",
        "/baseline/ipc_floor_ns/p50",
        "/triggered/end_to_end/p50",
        "/machine/cores",
        "/granted/pinned",
    ] {
        assert!(
            report.pointer(key).is_some_and(Value::is_u64) || report.pointer(key).is_some_and(Value::is_boolean),
            "{key}: {report:#}"
        );
    }
    for key in ["/ratio/wakeup_p99_vs_floor", "/ratio/e2e_p50_vs_ipc_floor"] {
        assert!(report.pointer(key).is_some_and(Value::is_number), "{key}: {report:#}");
    }
    assert!(report.pointer("/ratio/e2e_p50_minus_ipc_floor_ns").is_some_and(Value::is_i64));
    // In situ: the hot step and cycle, before and after, and the live cycle's phases sleeping
    // and spinning, with the ratios that judge them.
    for key in [
        "/ratio/compute_p50_over_hot_step",
        "/ratio/compute_p99_over_hot_step",
        "/ratio/compute_p50_over_hot_cycle",
        "/ratio/compute_p99_over_hot_cycle",
        "/ratio/spinning_compute_p50_over_hot_step",
        "/ratio/warmed_compute_p50_over_hot_step",
        "/ratio/warmed_compute_p99_over_hot_step",
    ] {
        assert!(
            report.pointer(key).and_then(Value::as_f64).is_some_and(|r| r.is_finite() && r > 0.0),
            "{key}: {report:#}"
        );
    }
    let i = &report["in_situ"];
    for key in ["/hot_before/step/median_ns", "/hot_after/step/median_ns", "/hot_before/cycle/min_ns", "/stamp_ns"] {
        assert!(i.pointer(key).and_then(Value::as_f64).is_some_and(|v| v > 0.0), "{key}: {i:#}");
    }
    for run in ["sleeping", "spinning", "warmed"] {
        let names: Vec<&str> =
            i[run]["phases"].as_array().expect("phases").iter().filter_map(|p| p["phase"].as_str()).collect();
        assert_eq!(names, rg_ipc::messages::phase::NAMES, "{run}: every phase, in order");
        assert!(i[run]["compute"]["count"].as_u64().is_some_and(|c| c > 100), "{run}: {i:#}");
    }
    assert!(stdout.contains("compute p50 / hot step"), "{stdout}");
    // The round trip hop by hop, both sides: the controller stamps its inputs taken in and its
    // step's end, the echo its receive and no step.
    let (t, f) = (&report["triggered"]["hops"], &report["baseline"]["ipc_floor_hops"]);
    for hop in ["send_lateness", "wake", "take", "step", "publish", "return", "round_trip"] {
        assert!(t[hop]["count"].as_u64().is_some_and(|c| c > 100), "{hop}: {t:#}");
        assert!(f[hop]["count"].as_u64().is_some_and(|c| c > 100), "{hop}: {f:#}");
    }
    assert!(t["step"]["p50"].as_u64().is_some_and(|v| v > 0), "{t:#}");
    assert!(t["take"]["p50"].as_u64().is_some_and(|v| v > 1), "{t:#}"); // stamped, not the histogram's 1 ns
    assert!(f["take"]["p50"].as_u64().is_some_and(|v| v > 1), "{f:#}");
    assert!(f["step"]["max"].as_u64().is_some_and(|v| v <= 1), "{f:#}"); // 0, recorded as the histogram's 1 ns
    assert!(report["machine"]["cpu_model"].is_string() && report["machine"]["kernel"].is_string());
    assert!(report["conditions"].is_array());
    let rates: Vec<f64> = report["fixed_rate"]
        .as_array()
        .expect("fixed_rate")
        .iter()
        .map(|f| f["rate_hz"].as_f64().expect("rate"))
        .collect();
    assert_eq!(rates, [1000.0, 10_000.0]);
    for f in report["fixed_rate"].as_array().expect("fixed_rate") {
        for q in ["wakeup", "os_floor_wakeup", "period_error", "compute", "setpoint_age", "hop_to_plant", "end_to_end"]
        {
            assert!(f[q]["count"].as_u64().is_some_and(|c| c > 0), "{q}: {f:#}");
        }
    }
    // The planar job's compute beside the Panda pose job's, at both rates, in the same run.
    let jobs: Vec<(String, f64, u64)> = report["compute_by_job"]
        .as_array()
        .expect("compute_by_job")
        .iter()
        .map(|c| {
            let count = c["compute"]["count"].as_u64().expect("count");
            (c["scenario"].as_str().expect("scenario").to_owned(), c["rate_hz"].as_f64().expect("rate"), count)
        })
        .collect();
    let names: Vec<(&str, f64)> = jobs.iter().map(|(s, r, _)| (s.as_str(), *r)).collect();
    assert_eq!(names, [("fig2", 1000.0), ("fig2", 10_000.0), ("panda_circle", 1000.0), ("panda_circle", 10_000.0)]);
    assert!(jobs.iter().all(|j| j.2 > 0), "{jobs:?}");
    assert!(stdout.contains("compute panda_circle (N = 7, M = 6)"), "{stdout}");
    let files = report["files"].as_array().expect("files");
    assert!(files.len() >= 7 * 2 + 2 + 1 + 4, "{files:?}");
    for f in files {
        let path = out.join(f.as_str().expect("name"));
        let len = std::fs::metadata(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display())).len();
        assert!(len > 0, "{} is empty", path.display());
        if path.extension().is_some_and(|e| e == "hgrm") {
            let text = std::fs::read_to_string(&path).expect("hgrm");
            assert!(text.trim_start().starts_with("Value") && text.contains("#[Max"), "{}", path.display());
        }
    }
    for png in ["percentiles.png", "wakeup_timeseries.png"] {
        let bytes = std::fs::read(out.join(png)).expect(png);
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{png}");
    }
}
