//! `rg-rt`: real-time plumbing for the controller, each piece small and tested.
//!
//! * [`clock`]: an absolute-deadline periodic clock on `clock_nanosleep(CLOCK_MONOTONIC,
//!   TIMER_ABSTIME)` that skips whole periods after an overrun and counts them (never bursts).
//! * [`sched`]: pin a thread to a core, SCHED_FIFO, `mlockall`, a pre-faulted stack.
//! * [`alloc_counter`]: a counting global allocator, so a process can prove (and report) that
//!   its control cycle allocates nothing.
//! * [`alloc_judge`]: sorts a cycle's allocations into connection and steady-state ones.
//! * [`stats`]: preallocated HdrHistograms the binaries record latencies into.
//! * [`signal`]: SIGINT/SIGTERM as a flag the cycle polls.
#![deny(missing_docs)]

pub mod alloc_counter;
pub mod alloc_judge;
pub mod clock;
pub mod sched;
pub mod signal;
pub mod stats;
