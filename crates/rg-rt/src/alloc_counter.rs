//! A counting global allocator: the system allocator plus three relaxed atomic counters.
//!
//! Install it in a binary or test with
//! `#[global_allocator] static A: rg_rt::alloc_counter::CountingAllocator = CountingAllocator;`
//! and read [`allocations`] before and after the code under test. Counting costs one relaxed
//! atomic add (and a thread-local add) per allocation, nothing on the paths that do not
//! allocate.
//!
//! [`counts`] and [`allocations`] are process-wide. [`thread_allocations`] counts only the
//! calling thread: use it to judge one thread's loop, since other threads (a test harness's
//! main thread, a logger) allocate at times that depend on scheduling.
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicU64, Ordering};

static ALLOCATIONS: AtomicU64 = AtomicU64::new(0);
static REALLOCATIONS: AtomicU64 = AtomicU64::new(0);
static DEALLOCATIONS: AtomicU64 = AtomicU64::new(0);

thread_local! {
    // `const` initialised, no destructor: reading or writing it never allocates.
    static THREAD_ACQUISITIONS: Cell<u64> = const { Cell::new(0) };
}

/// Count one allocation or reallocation of the calling thread.
#[inline]
fn count_thread() {
    // `try_with`: during thread teardown the slot may be gone; then the count is skipped.
    let _ = THREAD_ACQUISITIONS.try_with(|c| c.set(c.get() + 1));
}

/// The system allocator, counting calls.
#[derive(Debug, Default, Clone, Copy)]
pub struct CountingAllocator;

// SAFETY: every call is forwarded unchanged to `System`, which upholds the contract.
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        count_thread();
        // SAFETY: forwarded with the caller's layout.
        unsafe { System.alloc(layout) }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        count_thread();
        // SAFETY: forwarded with the caller's layout.
        unsafe { System.alloc_zeroed(layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        REALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        count_thread();
        // SAFETY: forwarded with the caller's pointer, layout and size.
        unsafe { System.realloc(ptr, layout, new_size) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        DEALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: forwarded with the caller's pointer and layout.
        unsafe { System.dealloc(ptr, layout) }
    }
}

/// A snapshot of the counters.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct Counts {
    /// `alloc` + `alloc_zeroed` calls.
    pub allocations: u64,
    /// `realloc` calls.
    pub reallocations: u64,
    /// `dealloc` calls.
    pub deallocations: u64,
}

impl Counts {
    /// Allocations and reallocations: what a hot path must keep at zero.
    pub fn acquisitions(&self) -> u64 {
        self.allocations + self.reallocations
    }

    /// `self − earlier`, per counter.
    pub fn since(&self, earlier: &Counts) -> Counts {
        Counts {
            allocations: self.allocations - earlier.allocations,
            reallocations: self.reallocations - earlier.reallocations,
            deallocations: self.deallocations - earlier.deallocations,
        }
    }
}

/// The counters now (zero unless [`CountingAllocator`] is the global allocator).
pub fn counts() -> Counts {
    Counts {
        allocations: ALLOCATIONS.load(Ordering::Relaxed),
        reallocations: REALLOCATIONS.load(Ordering::Relaxed),
        deallocations: DEALLOCATIONS.load(Ordering::Relaxed),
    }
}

/// Allocations plus reallocations so far.
pub fn allocations() -> u64 {
    counts().acquisitions()
}

/// Allocations plus reallocations made by the calling thread so far.
pub fn thread_allocations() -> u64 {
    THREAD_ACQUISITIONS.try_with(Cell::get).unwrap_or(0)
}
