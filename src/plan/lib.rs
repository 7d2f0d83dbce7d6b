//! Planners: THTS (UCT and its DP-UCT relatives, shaped as PROST's, in
//! [`thts`]), exact finite-horizon value iteration for small instances
//! ([`vi`]), PRADA and A-PRADA ([`prada`]), planning on a model given step
//! by step such as learned rules ([`mdp`]), and the baselines; [`build`]
//! makes any of them by [`PlannerKind`], and [`report`] says what a
//! search did.
//!
//! Every planner is a [`Policy`]: it is asked for the actions of one step
//! given the state and the steps left, and runs its search on the same
//! [`Simulator`](relplan_task::sim::Simulator) the caller steps the world with (a search never changes the
//! world: the caller loads its state afresh for every real step).
//!
//! Invariants: planners search only legal action sets (as
//! [`RandomBool`](relplan_task::sim::policy::RandomBool) enumerates them); with an
//! iteration budget and no time budget, a planner's choices depend only on
//! the task, the state, the steps left, the seed and the states it searched
//! before (IDS's cache lives as long as the planner).

pub mod actions;
pub mod mdp;
pub mod prada;
pub mod prost;
pub mod report;
pub mod thts;
pub mod vi;

use relplan_task::ground::{GroundTask, Op, Range};
use relplan_task::sim::policy::{self, Policy};

pub use thts::{Backup, Config, IdsLeaf, Initializer, Recommendation, Thts};
pub use vi::ValueIteration;

/// Why a planner cannot run on a task.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanError {
    #[error("unknown planner `{0}` (expected one of: {list})", list = PLANNERS.join(", "))]
    UnknownPlanner(String),
    /// The planner does not support something in the task.
    #[error("not supported: {0}")]
    Unsupported(String),
    /// The instance is too large for the planner's limits.
    #[error("instance too large: {0}")]
    TooLarge(String),
    #[error("simulation error while planning: {0}")]
    Sim(#[from] relplan_task::sim::SimError),
    /// The task's DBN cannot carry a factored belief (PRADA on it).
    #[error("not supported: {0}")]
    Belief(#[from] relplan_task::sim::belief::BeliefError),
    /// PRADA's model refused the goal or the belief.
    #[error("not supported: {0}")]
    Prada(#[from] prada::PradaError),
}

relplan_front::choices! {
    /// The planners, by the names the command line, the client and the
    /// Python package use.
    pub enum PlannerKind: "planner" {
        /// DP-UCT as PROST ran it at IPPC 2014 (UCB1, partial Bellman
        /// backups, IDS initialization, best-value recommendation).
        Uct = "uct",
        /// Plain UCT (Monte-Carlo backups, random-walk initialization,
        /// most-visited recommendation).
        McUct = "mc-uct",
        /// Exact finite-horizon value iteration (small instances).
        Vi = "vi",
        /// PRADA (thesis ch. 3): sampled action sequences valued on a
        /// factored belief, on NDR rules (`--rules`) or the task's DBN.
        Prada = "prada",
        /// A-PRADA: PRADA whose best plans are refined by dropping actions.
        APrada = "a-prada",
        /// Every action at its default.
        Noop = "noop",
        /// rddlsim's RandomBoolPolicy.
        Random = "random",
        /// PROST's IPC 2011 configuration (`[IPC2011]`: UCT with IDS
        /// initialization, Monte-Carlo backups, whole-path trials to depth 15).
        Ipc2011 = "ipc2011",
        /// PROST's IPC 2014 configuration (`[IPC2014]`: DP-UCT with IDS
        /// initialization).
        Ipc2014 = "ipc2014",
    }
}

/// The planners by name, for the command line and the client.
pub const PLANNERS: &[&str] = PlannerKind::NAMES;

/// A planner by name (see [`build`]).
pub fn by_name<'t>(
    name: &str,
    task: &'t GroundTask,
    config: &Config,
) -> Result<Planner<'t>, PlanError> {
    let kind: PlannerKind = name
        .parse()
        .map_err(|_| PlanError::UnknownPlanner(name.into()))?;
    build(kind, task, config)
}

/// A planner of `kind` on `task`. `uct` is the DP-UCT configuration PROST
/// ran at IPPC 2014 (UCB1, Monte-Carlo outcomes over unsolved ones, partial
/// Bellman backups, IDS initialization, best-value recommendation);
/// `mc-uct` is plain UCT (Monte-Carlo backups, random-walk initialization,
/// most-visited recommendation). `config` supplies the budgets (and, for
/// `uct`, any component the caller changed).
pub fn build<'t>(
    kind: PlannerKind,
    task: &'t GroundTask,
    config: &Config,
) -> Result<Planner<'t>, PlanError> {
    Ok(match kind {
        PlannerKind::Prada | PlannerKind::APrada => Planner::Prada(prada::PradaPolicy::new(
            task,
            config.prada.clone(),
            kind == PlannerKind::APrada,
        )?),
        PlannerKind::Uct => Planner::Thts(Thts::new(task, config.clone())?),
        PlannerKind::Ipc2011 | PlannerKind::Ipc2014 => {
            let spec = if kind == PlannerKind::Ipc2011 {
                "[IPC2011]"
            } else {
                "[IPC2014]"
            };
            let c = prost::settings(spec, config)
                .map_err(|e| PlanError::Unsupported(e.to_string()))?
                .config;
            Planner::Thts(Thts::new(task, c)?)
        }
        PlannerKind::McUct => {
            let c = Config {
                backup: Backup::MonteCarlo,
                init: Initializer::RandomWalk,
                recommend: Recommendation::MostVisited,
                ..config.clone()
            };
            Planner::Thts(Thts::new(task, c)?)
        }
        PlannerKind::Vi => Planner::Vi(ValueIteration::solve(task, &vi::Limits::default())?),
        PlannerKind::Noop => Planner::Noop(policy::Noop),
        PlannerKind::Random => Planner::Random(policy::RandomBool::new()),
    })
}

/// One of the planners, as [`build`] makes it: a [`Policy`] whose search
/// can be reported on ([`Planner::report`]).
pub enum Planner<'t> {
    Thts(Thts),
    Prada(prada::PradaPolicy<'t>),
    Vi(ValueIteration),
    Noop(policy::Noop),
    Random(policy::RandomBool),
}

impl Planner<'_> {
    fn policy(&self) -> &dyn Policy {
        match self {
            Planner::Thts(p) => p,
            Planner::Prada(p) => p,
            Planner::Vi(p) => p,
            Planner::Noop(p) => p,
            Planner::Random(p) => p,
        }
    }

    fn policy_mut(&mut self) -> &mut dyn Policy {
        match self {
            Planner::Thts(p) => p,
            Planner::Prada(p) => p,
            Planner::Vi(p) => p,
            Planner::Noop(p) => p,
            Planner::Random(p) => p,
        }
    }

    /// What the search did over the run so far (none for the baselines).
    pub fn report(&self) -> Option<report::SearchReport> {
        match self {
            Planner::Thts(p) => Some(report::SearchReport::Thts(p.report())),
            Planner::Prada(p) => Some(report::SearchReport::Prada(p.report())),
            Planner::Vi(p) => Some(report::SearchReport::Vi(p.report())),
            Planner::Noop(_) | Planner::Random(_) => None,
        }
    }
}

impl Policy for Planner<'_> {
    fn name(&self) -> &str {
        self.policy().name()
    }
    fn act(
        &mut self,
        sim: &mut relplan_task::sim::Simulator,
        state: &[f64],
        steps_left: u64,
        rng: &mut relplan_task::sim::SimRng,
        out: &mut [f64],
    ) {
        self.policy_mut().act(sim, state, steps_left, rng, out)
    }
    fn begin_round(&mut self) {
        self.policy_mut().begin_round()
    }
    fn set_time_budget(&mut self, budget: std::time::Duration) {
        self.policy_mut().set_time_budget(budget)
    }
    fn last_decision(&self) -> Option<serde_json::Value> {
        self.policy().last_decision()
    }
}

/// Packs states into hashable keys: booleans one bit each, other values by
/// their bits.
#[derive(Clone, Debug)]
pub struct KeyCoder {
    boolean: Vec<usize>,
    other: Vec<usize>,
}

pub type StateKey = Box<[u64]>;

impl KeyCoder {
    pub fn new(task: &GroundTask) -> KeyCoder {
        let (mut boolean, mut other) = (Vec::new(), Vec::new());
        for (i, f) in task.state.iter().enumerate() {
            if f.range == Range::Bool {
                boolean.push(i);
            } else {
                other.push(i);
            }
        }
        KeyCoder { boolean, other }
    }

    pub fn key(&self, state: &[f64]) -> StateKey {
        self.key_and(state, None)
    }

    /// The key of `state` with one more word after it (the steps to go of
    /// a search node), made in one allocation.
    pub fn key_with(&self, state: &[f64], extra: u64) -> StateKey {
        self.key_and(state, Some(extra))
    }

    fn key_and(&self, state: &[f64], extra: Option<u64>) -> StateKey {
        let words = self.boolean.len().div_ceil(64) + self.other.len();
        let mut k = vec![0u64; words + extra.is_some() as usize];
        if let Some(e) = extra {
            k[words] = e;
        }
        for (j, &i) in self.boolean.iter().enumerate() {
            if state[i] != 0.0 {
                k[j / 64] |= 1 << (j % 64);
            }
        }
        let base = self.boolean.len().div_ceil(64);
        for (j, &i) in self.other.iter().enumerate() {
            // -0.0 and 0.0 are the same value.
            let v = if state[i] == 0.0 { 0.0 } else { state[i] };
            k[base + j] = v.to_bits();
        }
        k.into_boxed_slice()
    }
}

/// Whether the reward of a step is a function of the state and actions
/// alone: no sampling in it or in the interm fluents it reads, and no
/// next-state fluent read.
pub fn reward_is_deterministic(task: &GroundTask) -> bool {
    let interm_random = task.interm_cpfs.iter().any(|c| c.is_random());
    task.reward.iter().all(|c| {
        !c.is_random()
            && c.ops.iter().all(|o| match o {
                Op::Next(_) => false,
                Op::Interm(_) => !interm_random,
                _ => true,
            })
    })
}

/// The boolean actions a planner may switch on: it refuses tasks with other
/// action fluents rather than silently leaving them at their defaults.
pub fn check_actions_boolean(task: &GroundTask, planner: &str) -> Result<(), PlanError> {
    match task.actions.iter().find(|a| a.range != Range::Bool) {
        Some(a) => Err(PlanError::Unsupported(format!(
            "{planner} searches boolean actions only, and `{}` is {:?}",
            a.name, a.range
        ))),
        None => Ok(()),
    }
}
