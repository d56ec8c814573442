//! A process-wide request to end long runs early: Ctrl-C in the Python package (python/),
//! which runs the commands in-process and cannot kill them, and in the binary's `simulate`,
//! `sweep` and `map` ([`stop_on_sigint`]), which then write what they finished.
//!
//! Runs look at the flag only where they can stop cleanly: [`crate::simulate::simulate`] after
//! the step in progress (a time event just ahead ends the integration as if `t_end` were
//! reached: the run is shorter, `t_reached` says how far it got), [`crate::sweep::run`] before
//! each point and after it (a point that an interrupt cut short is dropped, not recorded, so an
//! interrupted sweep holds only finished points and can be resumed). A run that is not
//! interrupted never sees the flag, so its results do not depend on it.

use std::sync::atomic::{AtomicBool, Ordering};

static REQUESTED: AtomicBool = AtomicBool::new(false);

/// Asks every run in this process to stop at its next stopping point.
pub fn request() {
    REQUESTED.store(true, Ordering::Relaxed);
}

/// Withdraws the request (before a new run).
pub fn clear() {
    REQUESTED.store(false, Ordering::Relaxed);
}

/// Whether a stop was requested.
pub fn requested() -> bool {
    REQUESTED.load(Ordering::Relaxed)
}

/// Makes SIGINT (Ctrl-C) [`request`] a stop instead of ending the process; a second SIGINT
/// ends it at once (exit status 130), for a run that does not look at the request. For the
/// binary only: a host process (Python) has its own handler.
pub fn stop_on_sigint() {
    #[cfg(unix)]
    {
        extern "C" fn on_sigint(_: libc::c_int) {
            // Only async-signal-safe work here: an atomic swap and _exit.
            if REQUESTED.swap(true, Ordering::SeqCst) {
                // SAFETY: _exit is async-signal-safe and takes any status.
                unsafe { libc::_exit(130) };
            }
        }
        // SAFETY: the handler only touches an atomic and calls _exit (both async-signal-safe).
        unsafe {
            libc::signal(libc::SIGINT, on_sigint as extern "C" fn(libc::c_int) as libc::sighandler_t);
        }
    }
}
