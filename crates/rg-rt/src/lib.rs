//! `rg-rt`: real-time plumbing for the controller.
//!
//! * [`alloc_counter`]: a counting global allocator, so a process can prove (and report) that
//!   its control cycle allocates nothing.
#![deny(missing_docs)]

pub mod alloc_counter;
