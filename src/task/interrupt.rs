//! Ctrl-C, as the long runs see it: one process-wide flag that the
//! command line sets on SIGINT and the runs read between their units of
//! work (a round of [`crate::sim::run`], a job of the experiments'
//! harness), so that they stop starting new work and keep what finished.
//! Nothing in the libraries sets it; tests never do.

use std::sync::atomic::{AtomicBool, Ordering};

static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// Asks every run to start no more work; safe from a signal handler's
/// thread.
pub fn interrupt() {
    INTERRUPTED.store(true, Ordering::SeqCst);
}

/// Whether [`interrupt`] was called.
pub fn interrupted() -> bool {
    INTERRUPTED.load(Ordering::SeqCst)
}
