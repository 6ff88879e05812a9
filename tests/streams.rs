//! Setpoint streams through the real processes: a slow stream interpolated, with and without
//! feed-forward; a stream that stops mid-motion ends in a decelerating stop; a second source,
//! a replay and a late burst are refused or absorbed; the velocity and acceleration bounds hold
//! throughout.
use std::path::{Path, PathBuf};

use serde_json::Value;

mod common;
use common::{check_clean_run, count, f, harness_run, u};

/// `config/panda.toml` with these `[controller]` lines added, written into `dir`.
fn panda_with(dir: &Path, name: &str, controller: &str) -> PathBuf {
    let base = std::fs::read_to_string(common::config_dir().join("panda.toml")).expect("panda.toml");
    let scenario = common::config_dir().join("robots/panda_circle.toml");
    let text = base
        .replace("scenario = \"robots/panda_circle.toml\"", &format!("scenario = {:?}", scenario.to_string_lossy()))
        .replace("[controller]\n", &format!("[controller]\n{controller}\n"));
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, text).expect("config");
    path
}

/// A 100 Hz pose stream into the 1 kHz Panda controller, interpolated over 20 ms: the path is
/// tracked to a few µm rms, with feed-forward (Hermite segments) as without (linear), and never
/// beyond the joints' velocity or acceleration bounds.
#[test]
fn a_100_hz_stream_is_interpolated_into_a_smooth_1_khz_reference() {
    const ATTEMPTS: usize = 3;
    let dir = common::temp_dir("stream-100hz");
    let config = panda_with(&dir, "panda100", "interpolation_delay_ms = 20.0\nmax_extrapolation_ms = 20.0");
    let mut errors = Vec::new();
    for (tag, extra) in [("linear", vec![]), ("feed_forward", vec!["--feed-forward"])] {
        let mut args = vec!["--setpoint-rate", "100", "--duration", "3", "--stream-jitter-us", "2000"];
        args.extend(extra);
        // A stall of this shared VM (another test beside) is no measure of interpolation: the
        // controller skipping many periods at once or often, or the harness late by a period or
        // more, makes the target jump and the reference catch up (seen: 16 periods skipped, 2.6
        // mm max, 0.54 mm rms, 0.16°; under 4 test threads, 0.14 mm rms, 0.11°). Such a run is
        // said and run again, up to ATTEMPTS times; should none be quiet, the last is judged
        // against bounds grown with its stall (below), said too. The safety bounds hold in every
        // run.
        let mut last = None;
        for attempt in 1..=ATTEMPTS {
            let out = dir.join(format!("{tag}-{attempt}"));
            let report = harness_run(&config, &common::unique_instance(tag), &out, &args);
            check_clean_run(&report);
            assert!(f(&report, "/safety/max_step_change_over_bound") <= 1.0 + 1e-6, "{report:#}");
            assert_eq!(count(&report, "/faults/setpoint_check/out_of_order"), 0, "{report:#}");
            let (skip, overruns, cycles) =
                (u(&report, "/longest_skip"), u(&report, "/overruns"), u(&report, "/cycles"));
            let harness_late = u(&report, "/setpoint_periods_skipped");
            // A fault the machine caused (the loopback plant starved past the plant timeout,
            // under `stress-ng --cpu 2` once in 20 suite runs, 2026-12-22) holds the arm while the
            // path goes on: no measure of interpolation either.
            let faulted = report["faults"]["fault"].as_object().is_some_and(|m| !m.is_empty());
            let quiet = skip <= 8 && overruns * 20 <= cycles && harness_late == 0 && !faulted;
            last = Some((report, quiet));
            if quiet {
                break;
            }
            eprintln!("{tag} attempt {attempt}: a stall (controller: {overruns} periods skipped, {skip} at once; harness: {harness_late}; a fault: {faulted}): run again");
        }
        let (report, quiet) = last.expect("one attempt");
        let rms = f(&report, "/tracking/path/rms_position_error_mm");
        let mm = f(&report, "/tracking/path/max_position_error_mm");
        let deg = f(&report, "/tracking/path/max_orientation_error_deg");
        // rms: a stream without interpolation would be a 10 ms staircase, rms ≈ v T / √3 ≈ 0.45
        // mm. Measured in quiet runs (2026-12-21, three runs): rms 0.043–0.094 mm, max
        // 0.51–0.59 mm, 0.023–0.064°; the bounds are about 1×, 3.4× and 1.6× the largest.
        // A stall's catch-up error grows with the stall: seen 2.6 mm max, 0.54 mm rms, 0.16°
        // after 16 ms (16 periods skipped at once), and under `stress-ng --cpu 2` (2026-12-22,
        // three attempts all stalled, the last with 566 periods skipped, 11 at once) 4.42 mm,
        // 0.58 mm rms and 0.37°. Three times the worse of the two per ms of the run's own stall
        // (the controller's longest skip, and 10 ms per setpoint period the harness skipped)
        // is added to the quiet bounds: 0.16 mm rms, 1.2 mm and 0.1° a ms.
        let stall_ms = (u(&report, "/longest_skip") + 10 * u(&report, "/setpoint_periods_skipped")) as f64;
        let (rms_bound, max_bound, deg_bound) =
            if quiet { (0.1, 2.0, 0.1) } else { (0.1 + 0.16 * stall_ms, 2.0 + 1.2 * stall_ms, 0.1 + 0.1 * stall_ms) };
        if !quiet {
            eprintln!("{tag}: no quiet run in {ATTEMPTS}: judged against a {stall_ms} ms stall's bounds");
        }
        assert!(
            rms < rms_bound && mm < max_bound && deg < deg_bound,
            "{tag}: rms {rms} mm, max {mm} mm, {deg}° off the path (quiet: {quiet})"
        );
        errors.push((tag, rms, mm, deg));
    }
    eprintln!("path tracking at 100 Hz, 20 ms delay: {errors:?}");
}

/// The stream stops mid-motion (`pause`): the target ends at the last setpoint (and the short
/// extrapolation), then the stream goes stale; the reference decelerates to rest within the
/// acceleration bound (`braking`) instead of freezing, and resumes when the stream does.
#[test]
fn a_stream_that_stops_mid_motion_ends_in_a_decelerating_stop() {
    let dir = common::temp_dir("stream-stop");
    let config = panda_with(&dir, "panda_stop", "interpolation_delay_ms = 10.0\nmax_extrapolation_ms = 20.0");
    let report = harness_run(
        &config,
        &common::unique_instance("stop"),
        &dir.join("out"),
        &["--duration", "3", "--inject", "pause@1+0.5"],
    );
    check_clean_run(&report);
    // The pause (~500 periods, fewer when the harness itself skipped some) held the reference:
    // stale after the 100 ms timeout; and after it the stream was followed again, every cycle
    // answering the newest setpoint it saw (check_clean_run).
    assert!(u(&report, "/injected/pause") > 0 && count(&report, "/status_counts/stale") > 0, "{report:#}");
    assert!(u(&report, "/after_last_hold/setpoints_answered") > 0, "it resumed: {report:#}");
    assert!(count(&report, "/status_counts/extrapolating") > 0, "{report:#}");
    assert!(f(&report, "/safety/max_step_change_over_bound") <= 1.0 + 1e-6, "{report:#}");
}

/// A second publisher, a replayed `seq` and a burst of late setpoints: the second source and the
/// replay are refused with their own codes and counted; the burst's setpoints are in order and
/// used; the arm follows the first source throughout, within its bounds.
#[test]
fn a_second_source_and_a_replay_are_refused() {
    let dir = common::temp_dir("stream-sources");
    let config = panda_with(&dir, "panda_src", "interpolation_delay_ms = 5.0");
    let report = harness_run(
        &config,
        &common::unique_instance("sources"),
        &dir.join("out"),
        &["--duration", "2.5", "--inject", "second_source@0.5+0.3,replay@1.2+0.05,late_burst@1.6+0.05"],
    );
    check_clean_run(&report);
    // Every setpoint of the second source and every replay is refused: counted against what the
    // harness sent, not against the nominal rate. Each publisher's setpoints wait in a queue of
    // SETPOINT_BUFFER (16) for the controller's next drain, so only a controller stalled for
    // longer (longest_skip ≥ 16) can lose some unseen; then fewer are refused, and the test says so.
    let (second, replays) = (u(&report, "/injected/second_source"), u(&report, "/injected/replay"));
    let (other, refused) = (u(&report, "/other_source_setpoints"), u(&report, "/refused_setpoints"));
    let checks = &report["faults"]["setpoint_check"];
    assert!(second > 0 && replays > 0, "{report:#}");
    if u(&report, "/longest_skip") < rg_ipc::ports::Services::SETPOINT_BUFFER as u64 {
        assert_eq!(other, second, "each second-source setpoint refused: checks {checks}");
        assert_eq!(refused, second + replays, "and each replay, and nothing else: checks {checks}");
    } else {
        eprintln!(
            "a stall of {} periods: {other} of {second} second-source setpoints seen",
            u(&report, "/longest_skip")
        );
        assert!(other > 0 && other <= second && refused > other && refused <= second + replays, "{report:#}");
    }
    assert!(count(&report, "/faults/setpoint_check/other_source") > 0, "{report:#}");
    assert!(count(&report, "/faults/setpoint_check/out_of_order") > 0, "{report:#}");
    // The late burst holds the target for 50 ms (the arm stops, 4 mm behind), then catches up.
    // Measured: 1.92 and 1.95 mm max (2026-12-21, two suite runs); the bound is 3× that.
    assert!(f(&report, "/tracking/path/max_position_error_mm") < 6.0, "the first source was followed: {report:#}");
}

/// `rg-harness streams`, one rate and one delay: both feed-forward choices run, and the table,
/// the plot and the JSON are written.
#[test]
fn the_streams_sweep_writes_its_table_and_plot() {
    let out = common::temp_dir("stream-sweep");
    let status = std::process::Command::new(common::bin_dir().join("rg-harness"))
        .args(["streams", "--rate", "100", "--delay", "20", "--duration", "1", "--instance"])
        .arg(common::unique_instance("sweep"))
        .arg("--config")
        .arg(common::config_dir().join("panda.toml"))
        .arg("--out")
        .arg(&out)
        .arg("--bin-dir")
        .arg(common::bin_dir())
        .output()
        .expect("rg-harness streams");
    assert!(status.status.success(), "{}", String::from_utf8_lossy(&status.stderr));
    let rows: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("streams.json")).expect("json")).expect("JSON");
    assert_eq!(rows.as_array().map(Vec::len), Some(2), "{rows:#}");
    for r in rows.as_array().into_iter().flatten() {
        assert_eq!(u(r, "/violations"), 0, "{r:#}");
    }
    assert!(out.join("tracking.png").exists() && out.join("streams.md").exists());
}
