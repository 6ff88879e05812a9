//! Any text as a system configuration: refused with a message naming the file, or accepted;
//! never a panic.
#![no_main]
use libfuzzer_sys::fuzz_target;
use rg_config::SystemConfig;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let path = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../config/fuzz.toml"));
    if let Err(e) = SystemConfig::parse(text, path) {
        let m = e.to_string();
        assert!(m.contains("fuzz.toml") || m.contains("paper"), "{m}");
    }
});
