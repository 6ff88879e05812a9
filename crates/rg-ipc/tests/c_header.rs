//! `include/rg_ipc.h` against the Rust contract: compiled with the machine's C compiler (C11) and
//! C++ compiler (C++17), a probe prints every size, field offset and constant the header
//! and field size the header defines, and each must equal its Rust value (`size_of`,
//! `offset_of!`, the constants). The
//! header's own static assertions must hold in both languages, and the C++ structs must carry
//! the `IOX2_TYPE_NAME` iceoryx2's C++ binding matches against the Rust `#[type_name]`.
use std::path::{Path, PathBuf};
use std::process::Command;

use rg_ipc::messages::{fault, setpoint_check, status};
use rg_ipc::{Setpoint, LAYOUT_VERSION, MAX_JOINTS, MAX_TASK};

/// Every `(C expression, Rust value)` pair the header must agree on: each struct's size, each
/// field's offset and size (so a `float` in place of a `double` is caught, which the offsets
/// alone may not show), each constant.
fn expectations() -> Vec<(String, u64)> {
    let mut v: Vec<(String, u64)> = Vec::new();
    for m in rg_ipc::layout::messages() {
        let c = format!("Rg{}", m.name);
        v.push((format!("sizeof({c})"), m.size as u64));
        for f in &m.fields {
            v.push((format!("offsetof({c}, {})", f.name), f.offset as u64));
            v.push((format!("sizeof((({c} *)0)->{})", f.name), f.size as u64));
        }
    }
    v.push(("RG_LAYOUT_VERSION".into(), LAYOUT_VERSION.into()));
    v.push(("RG_MAX_JOINTS".into(), MAX_JOINTS as u64));
    v.push(("RG_MAX_TASK".into(), MAX_TASK as u64));
    for (i, name) in rg_ipc::messages::phase::NAMES.iter().enumerate() {
        v.push((format!("RG_PHASE_{}", name.to_uppercase()), i as u64));
    }
    v.push(("RG_PHASE_COUNT".into(), rg_ipc::messages::phase::COUNT as u64));
    v.push(("RG_STATUS_OK".into(), status::OK.into()));
    for (bit, name) in status::NAMES {
        v.push((format!("RG_STATUS_{}", name.to_uppercase()), bit.into()));
    }
    for code in setpoint_check::OK..=setpoint_check::BAD_STAMP {
        v.push((format!("RG_CHECK_{}", setpoint_check::name(code).to_uppercase()), code.into()));
    }
    for code in fault::NONE..=fault::FOLLOWING_ERROR {
        v.push((format!("RG_FAULT_{}", fault::name(code).to_uppercase()), code.into()));
    }
    v.push(("RG_DRIVE_STATUS_OK".into(), rg_ipc::messages::drive_status::OK.into()));
    for (bit, name) in rg_ipc::messages::drive_status::NAMES {
        v.push((format!("RG_DRIVE_STATUS_{}", name.to_uppercase()), bit.into()));
    }
    v.push(("RG_SETPOINT_FLAG_FEED_FORWARD".into(), Setpoint::FLAG_FEED_FORWARD.into()));
    v.push(("RG_SETPOINT_FLAG_RESET".into(), Setpoint::FLAG_RESET.into()));
    v.push(("RG_SETPOINT_FLAG_RELEASE".into(), Setpoint::FLAG_RELEASE.into()));
    v
}

/// The C structs and the Rust `#[type_name]`s they must carry for iceoryx2's C++ binding.
fn type_names() -> Vec<(String, &'static str)> {
    rg_ipc::layout::messages().iter().map(|m| (format!("Rg{}", m.name), m.type_name)).collect()
}

fn include_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("include")
}

/// Compile `source` (C or C++ by `compiler` and `std`) against the header, run it, its stdout.
fn compile_and_run(compiler: &str, std: &str, ext: &str, source: &str, tag: &str) -> String {
    let dir = std::env::temp_dir().join(format!("rg-c-header-{}-{tag}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let src = dir.join(format!("probe.{ext}"));
    std::fs::write(&src, source).expect("source");
    let exe = dir.join("probe");
    let out = Command::new(compiler)
        .arg(format!("-std={std}"))
        .args(["-Wall", "-Wextra", "-Werror", "-pedantic", "-I"])
        .arg(include_dir())
        .arg(&src)
        .arg("-o")
        .arg(&exe)
        .output()
        .unwrap_or_else(|e| panic!("{compiler}: {e} (the machine's {compiler} compiles the header)"));
    assert!(out.status.success(), "{compiler} -std={std}: {}", String::from_utf8_lossy(&out.stderr));
    let run = Command::new(&exe).output().expect("run the probe");
    assert!(run.status.success());
    String::from_utf8(run.stdout).expect("utf-8")
}

fn probe_source(expect: &[(String, u64)], cpp: bool) -> String {
    let mut s = String::from("#include <stdio.h>\n#include \"rg_ipc.h\"\nint main(void) {\n");
    for (expr, _) in expect {
        s += &format!("    printf(\"%s %llu\\n\", \"{expr}\", (unsigned long long)({expr}));\n");
    }
    if cpp {
        for (c, _) in type_names() {
            s += &format!("    printf(\"type {c} %s\\n\", {c}::IOX2_TYPE_NAME);\n");
        }
    }
    s + "    return 0;\n}\n"
}

fn check(output: &str, expect: &[(String, u64)], compiler: &str) {
    for (expr, value) in expect {
        let line = output
            .lines()
            .find(|l| l.rsplit_once(' ').is_some_and(|(e, _)| e == expr))
            .unwrap_or_else(|| panic!("{compiler}: no line for {expr}"));
        let got: u64 = line.rsplit_once(' ').and_then(|(_, v)| v.parse().ok()).expect("a number");
        assert_eq!(got, *value, "{compiler}: {expr} is {got} in the header, {value} in Rust");
    }
}

#[test]
fn the_c_header_matches_the_rust_layout_in_c() {
    let expect = expectations();
    let out = compile_and_run("cc", "c11", "c", &probe_source(&expect, false), "c");
    check(&out, &expect, "cc");
}

#[test]
fn the_c_header_matches_the_rust_layout_in_cpp_with_iceoryx2_type_names() {
    let expect = expectations();
    let out = compile_and_run("c++", "c++17", "cpp", &probe_source(&expect, true), "cpp");
    check(&out, &expect, "c++");
    for (c, rust) in type_names() {
        assert!(out.lines().any(|l| l == format!("type {c} {rust}")), "{c}::IOX2_TYPE_NAME is not {rust:?}: {out}");
    }
}
