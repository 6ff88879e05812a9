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
    // A leading negative angle is a value, not a flag (`--q -0.3,…`).
    let neg = Command::new(env!("CARGO_BIN_EXE_rg-harness"))
        .args(["kinematics", "--robot", "iiwa14", "--q", "-0.3,0.2,0,-1.1,0,0.9,0"])
        .output()
        .expect("run");
    assert!(neg.status.success(), "{}", String::from_utf8_lossy(&neg.stderr));
    let bad = Command::new(env!("CARGO_BIN_EXE_rg-harness"))
        .args(["kinematics", "--robot", "ur5", "--q", "0"])
        .output()
        .expect("run");
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("panda"));
}

/// A URDF file: the same numbers as the built-in model it describes, and a clear refusal.
#[test]
fn reads_a_urdf_file() {
    let urdf = concat!(env!("CARGO_MANIFEST_DIR"), "/../../config/robots/panda.urdf");
    let q = "0.3,-0.8,1.1,-2.0,0.4,1.9,-1.2";
    let run = |robot: &str, q: &str| {
        Command::new(env!("CARGO_BIN_EXE_rg-harness"))
            .args(["kinematics", "--robot", robot, "--q", q])
            .output()
            .expect("run")
    };
    let (a, b) = (run(urdf, q), run("panda", q));
    assert!(a.status.success(), "{}", String::from_utf8_lossy(&a.stderr));
    let (a, b): (serde_json::Value, serde_json::Value) =
        (serde_json::from_slice(&a.stdout).expect("JSON"), serde_json::from_slice(&b.stdout).expect("JSON"));
    for key in ["position", "rotation", "jacobian"] {
        let flat = |v: &serde_json::Value| -> Vec<f64> {
            let mut out = vec![];
            let mut stack = vec![v[key].clone()];
            while let Some(x) = stack.pop() {
                match x {
                    serde_json::Value::Array(items) => stack.extend(items),
                    n => out.push(n.as_f64().expect("number")),
                }
            }
            out
        };
        assert!(flat(&a).iter().zip(flat(&b)).all(|(x, y)| (x - y).abs() < 1e-12), "{key}");
    }
    let wrong = run(urdf, "0,0,0");
    assert!(!wrong.status.success());
    let msg = String::from_utf8_lossy(&wrong.stderr);
    assert!(msg.contains("7 moving joints") && msg.contains("needs 3"), "{msg}");
}
