//! What a planner's search did over a run, typed, for the command line's
//! summaries and serialised as-is for `--json`. Fields are declared in
//! alphabetical order, the order the JSON has always had.

use serde::Serialize;

/// A planner's report (see [`crate::Planner::report`]).
#[derive(Clone, Debug, Serialize)]
#[serde(untagged)]
pub enum SearchReport {
    Thts(ThtsReport),
    Prada(PradaReport),
    Vi(ViReport),
}

/// THTS (`uct`, `mc-uct`) over a run.
#[derive(Clone, Debug, Serialize)]
pub struct ThtsReport {
    pub config: crate::Config,
    pub decisions: u64,
    /// Simulator errors met while searching (their trials were dropped).
    pub errors: u64,
    /// Why the configuration was changed for this task, if it was.
    pub notes: Vec<String>,
    pub reward_lock_checks: u64,
    pub reward_locks_found: u64,
    pub search_seconds: f64,
    pub sim_steps: u64,
    pub sim_steps_per_second: f64,
    pub trials: u64,
    pub trials_per_decision: f64,
}

/// PRADA and A-PRADA over a run.
#[derive(Clone, Debug, Serialize)]
pub struct PradaReport {
    pub decisions: u64,
    /// The model's first error, if it had one (the policy did nothing then).
    pub error: Option<String>,
    pub no_plans: u64,
    pub params: crate::prada::Params,
    pub planning_seconds: f64,
    pub plans: u64,
    pub samples: u64,
    pub samples_per_second: f64,
}

/// Value iteration's solution.
#[derive(Clone, Debug, Serialize)]
pub struct ViReport {
    pub horizon: u64,
    pub initial_value: f64,
    pub states: usize,
    pub transitions: usize,
}

/// Each round's regret against the exact optimum ([`crate::vi::Regret`]).
#[derive(Clone, Debug, Serialize)]
pub struct RegretReport {
    pub mean: f64,
    /// The optimal expected return from the initial state.
    pub optimum: f64,
    pub per_round: Vec<f64>,
    pub sd: f64,
    pub se: f64,
    /// Steps in states value iteration did not reach.
    pub steps_not_valued: u64,
}

/// A planned run (`relplan plan --json`): the rounds' returns, what the
/// search did, and the regret when it was measured.
#[derive(Clone, Debug, Serialize)]
pub struct RunReport {
    pub instance: String,
    pub mean: f64,
    /// The planner's name, or the PROST planner string it was given.
    pub planner: String,
    pub policy: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub regret: Option<RegretReport>,
    pub returns: Vec<f64>,
    pub rounds: usize,
    pub sd: f64,
    pub se: f64,
    pub search: Option<SearchReport>,
    pub seconds: f64,
    pub seed: u64,
    pub steps: u64,
    /// How the simulator indexed its tables, for comparing speeds.
    pub table_index: &'static str,
}

impl RunReport {
    pub fn new(
        planner: impl std::fmt::Display,
        stats: relplan_task::sim::run::RunStats,
        search: Option<SearchReport>,
        regret: Option<RegretReport>,
    ) -> RunReport {
        RunReport {
            instance: stats.instance,
            mean: stats.mean,
            planner: planner.to_string(),
            policy: stats.policy,
            regret,
            returns: stats.returns,
            rounds: stats.rounds,
            sd: stats.sd,
            se: stats.se,
            search,
            seconds: stats.seconds,
            seed: stats.seed,
            steps: stats.steps,
            table_index: relplan_task::sim::default_table_index(),
        }
    }
}
