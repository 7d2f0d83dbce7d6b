//! Ctrl-C, as the long runs see it: one process-wide flag that the
//! command line sets on SIGINT. The experiments' harness reads it between
//! jobs (a job under way runs to its end, so every kept result is whole);
//! the loops of a run ([`crate::sim::run`]'s rounds, recording experiences)
//! stop early only on a thread that asked for it ([`stop_on_this_thread`]:
//! the command line's `plan`, `simulate` and `record`), never inside an
//! experiment's job, whose result would then be cut short and kept as if
//! whole. Nothing in the libraries sets the flag; tests never do.

use std::cell::Cell;
use std::sync::atomic::{AtomicBool, Ordering};

static INTERRUPTED: AtomicBool = AtomicBool::new(false);

thread_local! {
    static STOPS_HERE: Cell<bool> = const { Cell::new(false) };
}

/// Asks every run to start no more work; safe from a signal handler's
/// thread.
pub fn interrupt() {
    INTERRUPTED.store(true, Ordering::SeqCst);
}

/// Whether [`interrupt`] was called.
pub fn interrupted() -> bool {
    INTERRUPTED.load(Ordering::SeqCst)
}

/// Lets the run loops on this thread stop at their next round or
/// experience after [`interrupt`].
pub fn stop_on_this_thread() {
    STOPS_HERE.with(|c| c.set(true));
}

/// Whether a run loop on this thread should stop now.
pub fn stop_here() -> bool {
    interrupted() && STOPS_HERE.with(|c| c.get())
}
