//! Any bytes as a black-box recording: read, or refused with an error; never a panic, and never
//! more memory than the input's size calls for (a header's lengths and counts are claims, read
//! only as far as the bytes go).
#![no_main]
use libfuzzer_sys::fuzz_target;
use rg_cycle::recording::Recording;

fuzz_target!(|data: &[u8]| {
    let _ = Recording::read(&mut &data[..]);
});
