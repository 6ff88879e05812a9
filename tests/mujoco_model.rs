//! The model of the MuJoCo plant (issue 33): `config/robots/panda_inertial.urdf` as MuJoCo
//! loads it (`crates/rg-plant/python/mujoco_plant.py`, MuJoCo 4.2.0 from PyPI in a virtual
//! environment this test makes under `target/`) has the kinematics of `rg_core::chain::panda()`
//! at the flange, to 1e-9 over random postures, and every link's mass.
use std::path::PathBuf;
use std::process::Command;

mod common;

/// MuJoCo's wheel carries its library: nothing else to install.
const MUJOCO: &str = "mujoco==4.2.0";

fn python() -> PathBuf {
    common::venv("python-mujoco-4.2.0", &[MUJOCO])
}

fn urdf() -> PathBuf {
    common::config_dir().join("robots/panda_inertial.urdf")
}

#[test]
fn mujocos_panda_is_rg_cores_panda_with_every_links_mass() {
    // Postures spread over the joint ranges (a fixed LCG: the same every run).
    let chain = rg_core::chain::panda();
    let mut x: u64 = 0x2545_f491_4f6c_dd1d;
    let mut uniform = || {
        x = x.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (x >> 11) as f64 / (1u64 << 53) as f64
    };
    let postures: Vec<rg_core::Vector<7>> = (0..20)
        .map(|_| {
            rg_core::Vector::<7>::from_fn(|i, _| {
                let l = chain.limits[i];
                l.lower + (l.upper - l.lower) * uniform()
            })
        })
        .collect();
    let script = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("crates/rg-plant/python/mujoco_plant.py");
    let mut cmd = Command::new(python());
    cmd.arg(&script).args(["fk", "--urdf"]).arg(urdf()).args(["--body", "panda_link8"]);
    for q in &postures {
        // `--q=…`: a value that starts with a minus sign is not taken for an option.
        cmd.arg(format!("--q={}", q.iter().map(|v| format!("{v:.17e}")).collect::<Vec<_>>().join(",")));
    }
    let out = cmd.output().expect("python");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert_eq!(report["joints"], 7, "the arm's seven joints and nothing else: {report}");
    let mut worst: f64 = 0.0;
    for (q, frame) in postures.iter().zip(report["frames"].as_array().expect("frames")) {
        let pose = chain.kinematics(q).pose;
        let number = |v: &serde_json::Value| v.as_f64().expect("number");
        for r in 0..3 {
            worst = worst.max((number(&frame["position"][r]) - pose.p[r]).abs());
            for c in 0..3 {
                worst = worst.max((number(&frame["rotation"][r][c]) - pose.r[(r, c)]).abs());
            }
        }
    }
    // 6.7e-16 measured (2026-12-21): the same numbers, rounded differently.
    assert!(worst < 1e-9, "MuJoCo against rg-core at the flange: {worst}");
    // Every inertial of the URDF is in MuJoCo's model: the total mass is their sum.
    let text = std::fs::read_to_string(urdf()).expect("urdf");
    let sum: f64 = text
        .split("<mass value=\"")
        .skip(1)
        .map(|rest| rest.split('"').next().and_then(|v| v.parse::<f64>().ok()).expect("a mass"))
        .sum();
    let mass = report["mass"].as_f64().expect("mass");
    assert!((mass - sum).abs() < 1e-9 && mass > 17.0, "{mass} kg against the URDF's {sum} kg");
    eprintln!("MuJoCo's Panda: {mass} kg, flange within {worst:e} of rg-core's");
}
