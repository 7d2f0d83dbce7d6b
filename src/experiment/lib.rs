//! The thesis's experiments, each a command: PRADA on cleaning layouts
//! ([`cleaning`]), learning curves ([`curves`]) and learning with a teacher
//! ([`rl`]), with the plots they draw ([`plot`]).
//!
//! Invariant: what a run is given is on disk before it runs, and every
//! result is on disk before it is reported.

pub mod cleaning;
pub mod curves;
pub mod plot;
pub mod rl;

/// What a long run reports as it goes: the command line shows it as a
/// progress bar on a terminal; `()` reports nothing.
pub trait Progress: Sync {
    /// The run has `total` steps.
    fn start(&self, _total: u64) {}
    /// One more step is done (called from any thread).
    fn step(&self) {}
}

impl Progress for () {}
