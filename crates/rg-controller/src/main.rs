//! `rg-controller --config FILE`: the fixed-rate (or setpoint-triggered) controller process.
//! The process is the library's `rg_controller::process` (start-up, loop, shut-down, exit
//! codes); the binary adds the global allocator that counts each thread's allocations, which
//! the loop reads to prove that its cycles allocate nothing.
use rg_rt::alloc_counter::CountingAllocator;

#[global_allocator]
static ALLOCATOR: CountingAllocator = CountingAllocator;

fn main() {
    rg_controller::process::main();
}
