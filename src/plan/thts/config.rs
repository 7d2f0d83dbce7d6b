//! THTS's configuration: its ingredients by name, its budgets, and what a
//! decision and a run report.

use std::time::Duration;

relplan_front::choices! {
    /// How a chance node's value is updated from its outcomes.
    pub enum Backup: "backup" {
        /// The running mean of the returns of the trials through the node (UCT).
        MonteCarlo = "mc",
        /// The probability-weighted mean of the explored outcomes' values,
        /// renormalised by their probability mass (DP-UCT); nodes whose every
        /// outcome is solved become solved. Needs the exact outcome
        /// probabilities, so it is used on boolean tasks whose cpfs sample at
        /// their leaves; other tasks fall back to Monte-Carlo.
        PartialBellman = "pb",
    }
}

relplan_front::choices! {
    /// How a new decision node's actions get their first values.
    pub enum Initializer: "initializer" {
        /// No heuristic: every action is tried once before any is tried twice.
        None = "none",
        /// The return of one uniformly random walk after the action.
        RandomWalk = "random-walk",
        /// Iterative-deepening depth-first search on the most-likely
        /// determinization, as deep as a work budget allows, scaled to the
        /// steps to go (PROST's IDS heuristic).
        Ids = "ids",
    }
}

relplan_front::choices! {
    /// What IDS assumes about the steps beyond the depth it searched.
    pub enum IdsLeaf: "IDS leaf" {
        /// The reward of the last searched step goes on for every step left.
        Persist = "persist",
        /// The mean reward per step of the searched path goes on (Keller and
        /// Eyerich's scaling by steps to go / depth); a path that ends in a
        /// reward lock or a terminal state is valued exactly instead.
        Average = "average",
    }
}

relplan_front::choices! {
    /// Which root action is recommended when the search stops.
    pub enum Recommendation: "recommendation" {
        /// The root action tried most often.
        MostVisited = "most-visited",
        /// The root action of the highest value.
        BestValue = "best-value",
    }
}

/// A duration in JSON as a number of seconds (`null` for none), as the
/// command line takes it (`#[serde(serialize_with = "...::seconds")]`).
pub fn seconds<S: serde::Serializer>(d: &Option<Duration>, s: S) -> Result<S::Ok, S::Error> {
    match d {
        Some(d) => s.serialize_f64(d.as_secs_f64()),
        None => s.serialize_none(),
    }
}

/// A THTS configuration and its budgets.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Config {
    pub backup: Backup,
    pub init: Initializer,
    pub recommend: Recommendation,
    /// UCB1's exploration constant, times the magnitude of the node's value.
    pub exploration: f64,
    /// When the most visited unsolved child of a node has more than this
    /// many times the visits of the least visited one, the least visited is
    /// chosen (PROST's action selection does this with 50; 20 measured
    /// better here, see docs/planners.md); 0: never.
    pub max_visit_ratio: u32,
    /// How many visits a heuristic value counts for.
    pub init_weight: u32,
    /// The factor on IDS's values when they initialize a node (PROST's
    /// heuristic weight).
    pub heuristic_weight: f64,
    /// Search time per decision (`None`: no time limit); in JSON, seconds.
    #[serde(serialize_with = "seconds")]
    pub time_per_decision: Option<Duration>,
    /// Trials per decision (`None`: no limit). With no time limit the search
    /// is deterministic for a given seed.
    pub iterations: Option<u64>,
    /// The search stops growing the tree at this many bytes (an estimate).
    pub memory_bytes: usize,
    /// Simulated steps one IDS initialization may spend.
    pub ids_budget: u64,
    /// Deepest IDS lookahead.
    pub ids_max_depth: u32,
    /// What IDS assumes beyond the depth it searched.
    pub ids_leaf: IdsLeaf,
    /// Keep IDS's action values per state, whatever the steps to go, for
    /// the planner's whole life (PROST's reward cache): a state searched
    /// once is not searched again, its values per step of the horizon are
    /// scaled to the steps left.
    pub ids_cache: bool,
    /// Decision nodes a trial expands before it backs up (PROST's `-ndn`;
    /// `None`: every node of the path it walks, PROST's `-ndn H`).
    pub new_nodes_per_trial: Option<u32>,
    /// The deepest a trial goes from the root (THTS's `-sd`; `None`: to the
    /// horizon); the node it stops at gives its value.
    pub max_search_depth: Option<u32>,
    /// Recognise states from which the reward can no longer change and
    /// solve them at once (see `Simulator::reward_lock`).
    pub reward_locks: bool,
    /// PRADA's and A-PRADA's parameters (the THTS planners ignore them).
    pub prada: crate::prada::Params,
}

impl Default for Config {
    fn default() -> Config {
        Config {
            backup: Backup::PartialBellman,
            init: Initializer::Ids,
            recommend: Recommendation::BestValue,
            exploration: std::f64::consts::SQRT_2,
            max_visit_ratio: 20,
            init_weight: 1,
            heuristic_weight: 1.0,
            time_per_decision: Some(Duration::from_millis(500)),
            iterations: None,
            memory_bytes: 2 << 30,
            ids_budget: 400,
            ids_max_depth: 15,
            ids_leaf: IdsLeaf::Average,
            ids_cache: true,
            new_nodes_per_trial: Some(1),
            max_search_depth: None,
            reward_locks: true,
            prada: crate::prada::Params::default(),
        }
    }
}

/// What one decision cost and found.
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct DecisionStats {
    pub trials: u64,
    pub sim_steps: u64,
    pub decision_nodes: usize,
    pub chance_nodes: usize,
    pub seconds: f64,
    /// The root's value estimate (expected return over the steps left).
    pub root_value: f64,
    pub root_solved: bool,
    /// Why the search stopped: time, iterations, memory, solved, single
    /// action, or error.
    pub stopped_by: &'static str,
}

/// Totals over every decision of a run.
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct SearchTotals {
    pub decisions: u64,
    pub trials: u64,
    pub sim_steps: u64,
    pub seconds: f64,
    pub reward_locks: u64,
    pub errors: u64,
}

impl SearchTotals {
    /// Simulated steps per second inside the search.
    pub fn steps_per_second(&self) -> f64 {
        if self.seconds > 0.0 {
            self.sim_steps as f64 / self.seconds
        } else {
            0.0
        }
    }
}
