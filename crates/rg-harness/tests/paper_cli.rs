//! `rg-harness paper` as a user runs it: the real binary, real files.
use std::path::PathBuf;
use std::process::Command;

fn config_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../config")
}

fn out_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rg-paper-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn all_methods_write_every_file() {
    let out = out_dir("fig2");
    let status = Command::new(env!("CARGO_BIN_EXE_rg-harness"))
        .args(["paper", "--scenario", "fig2", "--method", "all", "--out"])
        .arg(&out)
        .arg("--config-dir")
        .arg(config_dir())
        .status()
        .expect("run rg-harness");
    assert!(status.success());
    for m in ["ps", "pg", "rg"] {
        let csv = std::fs::read_to_string(out.join(m).join("trajectory.csv")).expect("trajectory.csv");
        let mut lines = csv.lines();
        assert_eq!(lines.next(), Some("k,q1,q2,q3,q4,theta1,theta2,theta3,theta4,px,py,H,basis,task_error"));
        assert_eq!(lines.count(), 200, "k = 0..199");
        let summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join(m).join("summary.json")).expect("summary"))
                .expect("json");
        for key in [
            "scenario",
            "method",
            "alpha",
            "samples",
            "max_task_error",
            "final_task_error",
            "joint_limit_violated",
            "max_abs_theta_deg",
            "min_link_obstacle_distance",
            "iterations_to_99pct",
            "basis_changes",
        ] {
            assert!(summary.get(key).is_some(), "summary.json lacks {key}");
        }
        assert_eq!(summary["method"], m);
        for png in ["joints.png", "objective.png", "arm.png"] {
            assert!(out.join(m).join(png).metadata().expect(png).len() > 1000);
        }
    }
    for png in ["joints.png", "objective.png", "arm_ps.png", "arm_pg.png", "arm_rg.png"] {
        assert!(out.join(png).metadata().expect(png).len() > 1000, "{png}");
    }
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn a_bad_scenario_names_the_key_and_exits_2() {
    let dir = out_dir("bad");
    std::fs::create_dir_all(&dir).expect("mkdir");
    let file = dir.join("bad.toml");
    let good = std::fs::read_to_string(config_dir().join("paper/fig2.toml")).expect("fig2");
    std::fs::write(&file, good.replace("alpha = 0.1", "alpha = -1.0")).expect("write");
    let out = Command::new(env!("CARGO_BIN_EXE_rg-harness"))
        .args(["paper", "--scenario"])
        .arg(&file)
        .arg("--out")
        .arg(dir.join("out"))
        .output()
        .expect("run rg-harness");
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("alpha") && err.contains("bad.toml"), "{err}");
    std::fs::write(&file, good.replace("alpha = 0.1", "alpha = 0.1\nalpah = 3")).expect("write");
    let out =
        Command::new(env!("CARGO_BIN_EXE_rg-harness")).args(["paper", "--scenario"]).arg(&file).output().expect("run");
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("alpah"));
    let _ = std::fs::remove_dir_all(&dir);
}
