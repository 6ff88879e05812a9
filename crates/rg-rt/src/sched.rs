//! Thread placement and memory: core pinning, SCHED_FIFO, `mlockall`, a pre-faulted stack.
//!
//! Each call reports refusal as an error; the binaries turn those into warnings (an
//! unprivileged container refuses FIFO and `mlockall`, and the controller must still run).

/// Why a real-time request was refused.
#[derive(Debug, thiserror::Error)]
pub enum RtError {
    /// No such core, or the affinity call failed.
    #[error("cannot pin to core {core}: {reason}")]
    Pin {
        /// The core asked for.
        core: usize,
        /// Why.
        reason: &'static str,
    },
    /// `sched_setscheduler(SCHED_FIFO)` failed (usually EPERM without CAP_SYS_NICE).
    #[error("SCHED_FIFO priority {priority} refused: {source}")]
    Fifo {
        /// The priority asked for.
        priority: i32,
        /// The OS error.
        source: std::io::Error,
    },
    /// `mlockall` failed (usually EPERM or RLIMIT_MEMLOCK).
    #[error("mlockall refused: {0}")]
    Lock(std::io::Error),
}

/// Pin the calling thread to `core` (an index into the OS's list of cores).
pub fn pin_to_core(core: usize) -> Result<(), RtError> {
    let ids = core_affinity::get_core_ids().ok_or(RtError::Pin { core, reason: "the core list is unavailable" })?;
    let id = ids.get(core).copied().ok_or(RtError::Pin { core, reason: "no such core" })?;
    if core_affinity::set_for_current(id) {
        Ok(())
    } else {
        Err(RtError::Pin { core, reason: "the OS refused the affinity" })
    }
}

/// Number of cores the OS reports.
pub fn core_count() -> usize {
    core_affinity::get_core_ids().map_or(1, |v| v.len())
}

/// Give the calling thread SCHED_FIFO at `priority` (1–99).
pub fn set_fifo(priority: i32) -> Result<(), RtError> {
    let param = libc::sched_param { sched_priority: priority };
    // SAFETY: pid 0 is the calling thread; `param` is a valid sched_param.
    let rc = unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) };
    if rc == 0 {
        Ok(())
    } else {
        Err(RtError::Fifo { priority, source: std::io::Error::last_os_error() })
    }
}

/// Lock all current and future pages in RAM.
pub fn lock_memory() -> Result<(), RtError> {
    // SAFETY: plain syscall with constant flags.
    let rc = unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) };
    if rc == 0 {
        Ok(())
    } else {
        Err(RtError::Lock(std::io::Error::last_os_error()))
    }
}

/// Set the calling thread's timer slack (how late the kernel may fire its timers to batch
/// wake-ups; 50 µs by default for normal threads, ignored for SCHED_FIFO).
pub fn set_timer_slack_ns(ns: u64) -> Result<(), std::io::Error> {
    // SAFETY: prctl with PR_SET_TIMERSLACK takes one integer argument.
    let rc = unsafe { libc::prctl(libc::PR_SET_TIMERSLACK, ns as libc::c_ulong, 0, 0, 0) };
    if rc == 0 {
        Ok(())
    } else {
        Err(std::io::Error::last_os_error())
    }
}

/// Touch `bytes` of stack below the caller so those pages are mapped before the cycle starts.
#[inline(never)]
pub fn prefault_stack<const BYTES: usize>() {
    let mut buf = [0u8; BYTES];
    for i in (0..BYTES).step_by(4096) {
        // SAFETY: `i` < BYTES; volatile so the writes are not optimised away.
        unsafe { core::ptr::write_volatile(buf.as_mut_ptr().add(i), 1) };
    }
    std::hint::black_box(&buf);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn requests_answer_without_panicking() {
        // Granted or refused depends on the machine; either way it is an answer, not a crash.
        assert!(matches!(pin_to_core(10_000), Err(RtError::Pin { .. })));
        assert!(core_count() >= 1);
        prefault_stack::<{ 64 * 1024 }>();
        // Priority 0 is invalid for FIFO: always refused, with the OS's reason.
        let e = set_fifo(0).expect_err("priority 0 is not a FIFO priority");
        assert!(e.to_string().contains("SCHED_FIFO"), "{e}");
    }

    /// What is granted is what the thread then has (each request in its own thread, so the test
    /// harness's threads keep their scheduling).
    #[test]
    fn granted_requests_take_effect() {
        std::thread::spawn(|| {
            set_timer_slack_ns(1).expect("timer slack is unprivileged");
            // SAFETY: PR_GET_TIMERSLACK takes no argument and returns the slack.
            assert_eq!(unsafe { libc::prctl(libc::PR_GET_TIMERSLACK, 0, 0, 0, 0) }, 1);
            if pin_to_core(0).is_ok() {
                // SAFETY: a local cpu set filled by the kernel for this thread.
                let count = unsafe {
                    let mut set: libc::cpu_set_t = core::mem::zeroed();
                    assert_eq!(libc::sched_getaffinity(0, core::mem::size_of::<libc::cpu_set_t>(), &mut set), 0);
                    assert!(libc::CPU_ISSET(0, &set));
                    libc::CPU_COUNT(&set)
                };
                assert_eq!(count, 1, "pinned to core 0 alone");
            }
            // SAFETY: plain queries and a reset of this thread's own policy.
            unsafe {
                match set_fifo(1) {
                    Ok(()) => {
                        assert_eq!(libc::sched_getscheduler(0), libc::SCHED_FIFO);
                        let p = libc::sched_param { sched_priority: 0 };
                        assert_eq!(libc::sched_setscheduler(0, libc::SCHED_OTHER, &p), 0);
                    }
                    Err(e) => {
                        assert!(e.to_string().contains("SCHED_FIFO"), "{e}");
                        assert_eq!(libc::sched_getscheduler(0), libc::SCHED_OTHER, "a refusal changes nothing");
                    }
                }
            }
        })
        .join()
        .expect("thread");
    }

    /// `mlockall` granted: the process then has locked memory (`VmLck` > 0); undone after.
    #[test]
    fn locked_memory_shows_in_proc() {
        let vm_lck = || {
            std::fs::read_to_string("/proc/self/status").ok().and_then(|s| {
                s.lines().find(|l| l.starts_with("VmLck:"))?.split_whitespace().nth(1)?.parse::<u64>().ok()
            })
        };
        match lock_memory() {
            Ok(()) => {
                assert!(vm_lck().is_some_and(|kb| kb > 0), "VmLck {:?}", vm_lck());
                // SAFETY: undo this test's lock.
                assert_eq!(unsafe { libc::munlockall() }, 0);
            }
            Err(e) => assert!(matches!(e, RtError::Lock(_)), "{e}"),
        }
    }
}
