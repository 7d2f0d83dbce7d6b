//! The one error of the command line. Every library error a command meets
//! becomes one of these, and [`CliError::code`] gives its exit status from
//! `docs/exit-codes.md`: the codes live here and in [`crate::exit`] only.

use crate::exit;
use relplan_task::load::LoadError;

/// Why a command failed. `Display` is the whole message to print.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// A bad argument or combination of arguments (exit 3).
    #[error("error: {0}")]
    Usage(String),
    /// A file, folder or socket that cannot be read, written or bound;
    /// the chain of contexts is printed (exit 3).
    #[error("error: {0:#}")]
    Io(anyhow::Error),
    /// Loading a task failed: exit 3 for what is not there, 2 for input
    /// with errors. The message has the rendered diagnostics.
    #[error("{0}")]
    Load(#[from] LoadError),
    /// The input has errors, already rendered into the message (with
    /// file:line:col and help) (exit 2).
    #[error("{0}")]
    Rendered(String),
    /// The input cannot be used as it is: experiences that do not fit the
    /// skeleton or the task, rules a format cannot say (exit 2).
    #[error("error: {0}")]
    Input(String),
    /// A run stopped in the simulator itself (exit 10).
    #[error("error: {0}")]
    Sim(String),
    /// The planner cannot run on this task (exit 11).
    #[error("error: {0}")]
    Planner(String),
    /// The competition session could not be played (exit 12).
    #[error("error: {0}")]
    Session(String),
    /// Ctrl-C stopped the command; the message says what was kept (exit
    /// 130).
    #[error("{0}")]
    Interrupted(String),
    /// What we wrote does not read back as written: a bug (exit 70).
    #[error("internal error: {0}; please report it")]
    Internal(String),
}

impl CliError {
    /// The exit status of `docs/exit-codes.md`.
    pub fn code(&self) -> i32 {
        match self {
            CliError::Usage(_) | CliError::Io(_) => exit::USAGE,
            CliError::Load(LoadError::Usage(_) | LoadError::Io(_)) => exit::USAGE,
            CliError::Load(_) | CliError::Rendered(_) | CliError::Input(_) => exit::ERRORS,
            CliError::Sim(_) => exit::SIM,
            CliError::Planner(_) => exit::PLANNER,
            CliError::Session(_) => exit::SESSION,
            CliError::Internal(_) => exit::INTERNAL,
            CliError::Interrupted(_) => exit::INTERRUPTED,
        }
    }

    pub fn usage(m: impl std::fmt::Display) -> CliError {
        CliError::Usage(m.to_string())
    }
}

impl From<anyhow::Error> for CliError {
    fn from(e: anyhow::Error) -> CliError {
        CliError::Io(e)
    }
}

impl From<relplan_plan::PlanError> for CliError {
    fn from(e: relplan_plan::PlanError) -> CliError {
        match e {
            relplan_plan::PlanError::UnknownPlanner(_) => CliError::Usage(e.to_string()),
            _ => CliError::Planner(e.to_string()),
        }
    }
}

impl From<relplan_task::sim::SimError> for CliError {
    fn from(e: relplan_task::sim::SimError) -> CliError {
        CliError::Sim(format!("simulation stopped: {e}"))
    }
}

impl From<relplan_plan::prada::PradaError> for CliError {
    fn from(e: relplan_plan::prada::PradaError) -> CliError {
        CliError::Planner(e.to_string())
    }
}

impl From<relplan_learn::LearnError> for CliError {
    fn from(e: relplan_learn::LearnError) -> CliError {
        use relplan_learn::LearnError as L;
        match e {
            L::Omega(_) => CliError::Usage(e.to_string()),
            L::Skeleton(m) => CliError::Rendered(m),
            L::Internal(m) => CliError::Internal(m),
            L::Load(e) => CliError::Load(e),
            L::Experience(e) => e.into(),
            L::NoExperiences
            | L::Mismatch(_)
            | L::TooLarge(_)
            | L::Unwritable(_)
            | L::Ground { .. } => CliError::Input(e.to_string()),
        }
    }
}

impl From<relplan_learn::experience::ExperienceError> for CliError {
    fn from(e: relplan_learn::experience::ExperienceError) -> CliError {
        use relplan_learn::experience::ExperienceError as E;
        match e {
            E::Parse { .. } => CliError::Rendered(e.to_string()),
            E::Io(..) => CliError::Io(anyhow::Error::new(e)),
            E::Task(m) => CliError::Input(m),
        }
    }
}

impl From<relplan_learn::rl::RlError> for CliError {
    fn from(e: relplan_learn::rl::RlError) -> CliError {
        use relplan_learn::rl::RlError as R;
        match e {
            R::Setup(m) => CliError::Usage(m),
            R::Teacher(_) => CliError::Io(anyhow::Error::new(e)),
            R::Learn(e) => e.into(),
            R::Experience(e) => e.into(),
            R::Load(e) => CliError::Load(e),
            R::Sim(e) => e.into(),
            R::TooManyStates(_) | R::Plan(_) | R::Prada(_) | R::Belief(_) => {
                CliError::Planner(e.to_string())
            }
        }
    }
}

impl From<relplan_experiment::ExperimentError> for CliError {
    fn from(e: relplan_experiment::ExperimentError) -> CliError {
        use relplan_experiment::ExperimentError as X;
        match e {
            X::Input(m) => CliError::Usage(m),
            X::Io(..) | X::Plot(..) => CliError::Io(anyhow::Error::new(e)),
            X::Run(m) => CliError::Sim(m),
            X::Interrupted { .. } => CliError::Interrupted(e.to_string()),
            X::Load(e) => CliError::Load(e),
            X::Learn(e) => e.into(),
            X::Rl(e) => e.into(),
            X::Experience(e) => e.into(),
        }
    }
}

/// What a command returns: `Ok` with its exit status (0, or 1 and 2 for
/// the checks' findings), or the error that stopped it.
pub type CliResult = Result<i32, CliError>;
