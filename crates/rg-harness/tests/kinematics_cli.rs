//! `rg-harness kinematics`: the JSON a user checks a model with.
use std::process::Command;

#[test]
fn prints_pose_and_jacobian_as_json() {
    let out = Command::new(env!("CARGO_BIN_EXE_rg-harness"))
        .args(["kinematics", "--robot", "iiwa", "--q", "0,0,0,0,0,0,0"])
        .output()
        .expect("run");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    let p: Vec<f64> = v["position"].as_array().expect("position").iter().map(|x| x.as_f64().expect("f64")).collect();
    assert!((p[0]).abs() < 1e-12 && (p[1]).abs() < 1e-12 && (p[2] - 1.306).abs() < 1e-12, "{p:?}");
    assert_eq!(v["rotation"].as_array().expect("rotation").len(), 3);
    let j = v["jacobian"].as_array().expect("jacobian");
    assert_eq!(j.len(), 6);
    assert!(j.iter().all(|row| row.as_array().is_some_and(|r| r.len() == 7)));
    let bad = Command::new(env!("CARGO_BIN_EXE_rg-harness"))
        .args(["kinematics", "--robot", "ur5", "--q", "0"])
        .output()
        .expect("run");
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("panda"));
}
