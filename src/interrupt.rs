//! A process-wide request to end long runs early: Ctrl-C in the Python package (python/),
//! which runs the commands in-process and cannot kill them.
//!
//! Runs look at the flag only where they can stop cleanly: [`crate::simulate::simulate`] after
//! the step in progress (a time event just ahead ends the integration as if `t_end` were
//! reached: the run is shorter, `t_reached` says how far it got), [`crate::sweep::run`] before
//! each point and after it (a point that an interrupt cut short is dropped, not recorded, so an
//! interrupted sweep holds only finished points and can be resumed). The command-line binary
//! never sets the flag, so its runs and their results do not depend on it.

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
