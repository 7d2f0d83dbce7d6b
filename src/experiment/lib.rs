//! The thesis's experiments, each a command: PRADA on cleaning layouts
//! ([`cleaning`]), learning curves ([`curves`]) and learning with a teacher
//! ([`rl`]), with the plots they draw ([`plot`]).
//!
//! Invariant: what a run is given is on disk before it runs, and every
//! result is on disk before it is reported.

pub mod cleaning;
pub mod curves;
pub mod harness;
pub mod plot;
pub mod rl;

use std::path::{Path, PathBuf};

/// Why an experiment could not run or write its files.
#[derive(Debug, thiserror::Error)]
pub enum ExperimentError {
    /// What the experiment was asked for cannot be run (no runs, sizes out
    /// of range, a domain without what it needs).
    #[error("{0}")]
    Input(String),
    /// A file or folder could not be read or written.
    #[error("{0}: {1}")]
    Io(PathBuf, std::io::Error),
    /// A run failed in the simulator or planner.
    #[error("run failed: {0}")]
    Run(String),
    /// [`harness::interrupt`] stopped the experiment: `kept` of `total`
    /// jobs finished, their results in `dir`.
    #[error("interrupted: {kept} of {total} runs finished and are kept in {}; the same command with --resume continues", dir.display())]
    Interrupted {
        kept: usize,
        total: usize,
        dir: PathBuf,
    },
    /// The plot could not be drawn.
    #[error("{0}: {1}")]
    Plot(PathBuf, String),
    #[error("{0}")]
    Load(#[from] relplan_task::load::LoadError),
    #[error("{0}")]
    Learn(#[from] relplan_learn::LearnError),
    #[error("{0}")]
    Rl(#[from] relplan_learn::rl::RlError),
    #[error("{0}")]
    Experience(#[from] relplan_learn::experience::ExperienceError),
}

/// [`ExperimentError::Io`] at `p`.
fn io(p: &Path) -> impl FnOnce(std::io::Error) -> ExperimentError + '_ {
    move |e| ExperimentError::Io(p.to_path_buf(), e)
}

/// What a long run reports as it goes: the command line shows it as a
/// progress bar on a terminal; `()` reports nothing.
pub trait Progress: Sync {
    /// The run has `total` steps.
    fn start(&self, _total: u64) {}
    /// One more step is done (called from any thread).
    fn step(&self) {}
}

impl Progress for () {}
