//! `rg-controller` with one heap allocation planted in its loop, for `tests/verdicts.rs` only:
//! the fault the proofs of rule 2 must catch. It is the real process
//! (`rg_controller::process::main_with`) with a [`rg_controller::runner::PassHook`] that
//! allocates 64 bytes inside the counted pass of cycle [`AT_CYCLE`]; `rg-controller` runs the
//! same process with no hook. An example, not a binary: built with the test suite and never
//! installed.
use rg_rt::alloc_counter::CountingAllocator;

#[global_allocator]
static ALLOCATOR: CountingAllocator = CountingAllocator;

/// The cycle (reference `seq`) whose pass allocates: 1.5 s into a 1 kHz run, in the steady
/// state.
const AT_CYCLE: u64 = 1500;

/// One 64-byte heap allocation, kept from being optimised away, at cycle [`AT_CYCLE`].
fn allocation(seq: u64) {
    if seq == AT_CYCLE {
        drop(std::hint::black_box(vec![0u8; 64]));
    }
}

fn main() {
    rg_controller::process::main_with(Some(allocation));
}
