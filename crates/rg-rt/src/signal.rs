//! SIGINT/SIGTERM as a flag the cycle polls: the handler only stores to an atomic
//! (async-signal-safe), so the loop finishes its cycle, publishes a final status and exits
//! cleanly. Reading the flag is one relaxed atomic load. SIGUSR1 likewise sets a flag the loop
//! takes ([`take_record_request`]): the controller's "write the black box now".
use std::sync::atomic::{AtomicBool, Ordering};

static REQUESTED: AtomicBool = AtomicBool::new(false);
static RECORD: AtomicBool = AtomicBool::new(false);

extern "C" fn on_signal(_: libc::c_int) {
    REQUESTED.store(true, Ordering::Relaxed);
}

extern "C" fn on_record_signal(_: libc::c_int) {
    RECORD.store(true, Ordering::Relaxed);
}

/// Install the handler for SIGINT and SIGTERM (idempotent).
pub fn install_termination_handler() -> std::io::Result<()> {
    install(&[libc::SIGINT, libc::SIGTERM], on_signal)
}

/// Install the handler for SIGUSR1 (idempotent): it sets the flag [`take_record_request`] takes.
pub fn install_record_request_handler() -> std::io::Result<()> {
    install(&[libc::SIGUSR1], on_record_signal)
}

/// Whether SIGUSR1 arrived since the last call; clears it.
#[inline]
pub fn take_record_request() -> bool {
    RECORD.swap(false, Ordering::Relaxed)
}

fn install(signals: &[libc::c_int], handler: extern "C" fn(libc::c_int)) -> std::io::Result<()> {
    for &sig in signals {
        // SAFETY: a zeroed sigaction with a plain handler and an empty mask is valid; the
        // handler only performs an atomic store.
        let rc = unsafe {
            let mut action: libc::sigaction = core::mem::zeroed();
            action.sa_sigaction = handler as usize;
            libc::sigemptyset(&mut action.sa_mask);
            libc::sigaction(sig, &action, core::ptr::null_mut())
        };
        if rc != 0 {
            return Err(std::io::Error::last_os_error());
        }
    }
    Ok(())
}

/// Whether SIGINT or SIGTERM arrived since start (or [`request_termination`] was called).
#[inline]
pub fn termination_requested() -> bool {
    REQUESTED.load(Ordering::Relaxed)
}

/// Ask the loop to stop, as a signal would.
pub fn request_termination() {
    REQUESTED.store(true, Ordering::Relaxed);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sigterm_sets_the_flag_and_does_not_kill() {
        install_termination_handler().expect("install");
        // SAFETY: raising a signal whose handler is installed.
        unsafe { libc::raise(libc::SIGTERM) };
        assert!(termination_requested());
    }

    #[test]
    fn sigusr1_sets_the_record_flag_once() {
        install_record_request_handler().expect("install");
        // SAFETY: raising a signal whose handler is installed.
        unsafe { libc::raise(libc::SIGUSR1) };
        assert!(take_record_request());
        assert!(!take_record_request(), "taken");
    }
}
