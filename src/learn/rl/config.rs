//! The agents, their capabilities, and a run's configuration and
//! episodes.

use super::*;

relplan_front::choices! {
    /// The learning agents.
    pub enum Algo: "algorithm" {
        /// REX, E³ variant: explore the least known action, else plan (no teacher).
        Rex = "rex" | "rex-e3",
        /// REX, R-MAX variant: plan with R_max for unknown rules (no teacher).
        RexRmax = "rex-rmax",
        /// REX-D (thesis Alg. 1): REX (E³) that asks for demonstrations
        /// when it has no plan.
        RexD = "rex-d",
        /// V-MIN (thesis Alg. 6–7): asks when no plan is worth V_min.
        VMin = "v-min" | "vmin",
    }
}

/// What an algorithm does, as the episode loop reads it: the loop asks
/// these, never the algorithm's name, so a new algorithm is a new set of
/// capabilities.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Capabilities {
    /// E³: explores the least known legal action while some action is
    /// known fewer than ζ times.
    pub explores_by_count: bool,
    /// R-MAX: plans with R_max for the rules it does not know, so that
    /// planning itself explores.
    pub pays_rmax: bool,
    /// Asks the teacher when it has no plan (and confirms risky actions).
    pub asks: bool,
    /// V-MIN: asks when no plan is worth V_min, and stops when doing
    /// nothing is worth more than V_min.
    pub vmin: bool,
    /// Without a plan and without a teacher, plans its way to where the
    /// rules are not known yet (E³'s planned exploration).
    pub plans_exploration: bool,
}

impl Algo {
    /// What the algorithm does.
    pub fn capabilities(self) -> Capabilities {
        let c = Capabilities {
            explores_by_count: false,
            pays_rmax: false,
            asks: false,
            vmin: false,
            plans_exploration: false,
        };
        match self {
            Algo::Rex => Capabilities {
                explores_by_count: true,
                plans_exploration: true,
                ..c
            },
            Algo::RexRmax => Capabilities {
                pays_rmax: true,
                ..c
            },
            Algo::RexD => Capabilities {
                explores_by_count: true,
                asks: true,
                ..c
            },
            Algo::VMin => Capabilities {
                pays_rmax: true,
                asks: true,
                vmin: true,
                ..c
            },
        }
    }
}

relplan_front::choices! {
    /// The agent's planner on its learned rules.
    pub enum Planner: "planner" {
        /// Value iteration when the states within the horizon are few enough
        /// ([`vi::RuleVi::max_states`]), PRADA otherwise; where PRADA finds no
        /// plan, the most-likely determinization's ([`vi::RuleVi::determinized`]),
        /// if PRADA values it above doing nothing.
        Auto = "auto",
        /// PRADA on the learned rules.
        Prada = "prada",
        /// Value iteration on the learned rules.
        Vi = "vi",
        /// UCT on the rules, `samples` iterations per decision.
        Uct = "uct",
    }
}

relplan_front::choices! {
    /// The learners, by name.
    pub enum LearnerKind: "learner" {
        /// Pasula et al.'s NDR rules.
        Pasula = "pasula",
        /// The thesis learner: LFIT candidates and operator selection, with
        /// action and exogenous effects, written as an RDDL domain.
        Lfit = "lfit" | "thesis",
    }
}

relplan_front::choices! {
    /// Who answers the agent's requests.
    pub enum TeacherKind: "teacher" {
        /// Plans with the true model.
        Auto = "auto",
        /// You, at the terminal (one run at a time).
        Human = "human",
    }
}

/// Why the learning agent could not run.
#[derive(Debug, thiserror::Error)]
pub enum RlError {
    /// The run cannot be set up as asked (what, and why).
    #[error("{0}")]
    Setup(String),
    /// Value iteration on the learned rules reached more states than it may.
    #[error("more than {0} states")]
    TooManyStates(usize),
    /// The teacher could not answer.
    #[error("the teacher: {0}")]
    Teacher(String),
    #[error("{0}")]
    Learn(#[from] crate::LearnError),
    #[error("{0}")]
    Experience(#[from] crate::experience::ExperienceError),
    #[error("{0}")]
    Plan(#[from] relplan_plan::PlanError),
    #[error("{0}")]
    Prada(#[from] relplan_plan::prada::PradaError),
    #[error("{0}")]
    Belief(#[from] relplan_task::sim::belief::BeliefError),
    #[error("{0}")]
    Sim(#[from] relplan_task::sim::SimError),
    #[error("{0}")]
    Load(#[from] relplan_task::load::LoadError),
}

/// A change written wrongly (`--vmin-at`, `--change-at`): what was given
/// and what was expected.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct BadChange(String);

/// A change of V_min during a run (`--vmin-at 21:2.2`): from episode
/// `episode` (1-based) on, V_min is `vmin`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VminChange {
    pub episode: usize,
    pub vmin: f64,
}

impl std::str::FromStr for VminChange {
    type Err = BadChange;
    fn from_str(x: &str) -> Result<VminChange, BadChange> {
        let parsed = x.split_once(':').and_then(|(e, v)| {
            Some((
                e.trim().parse::<usize>().ok()?,
                v.trim().parse::<f64>().ok()?,
            ))
        });
        match parsed {
            Some((episode, vmin)) if episode >= 1 && vmin.is_finite() => {
                Ok(VminChange { episode, vmin })
            }
            _ => Err(BadChange(format!(
                "V_min changes are EPISODE:VALUE pairs such as 21:2.2, not `{x}`"
            ))),
        }
    }
}

/// A change of the task during a run (`--change-at 6:cranfield_fasten`):
/// from episode `episode` (2 or later) on, the instance `problem` of the
/// same domain.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TaskChange {
    pub episode: usize,
    pub problem: String,
}

impl std::str::FromStr for TaskChange {
    type Err = BadChange;
    fn from_str(x: &str) -> Result<TaskChange, BadChange> {
        let parsed = x
            .split_once(':')
            .and_then(|(e, p)| Some((e.trim().parse::<usize>().ok()?, p.trim())));
        match parsed {
            Some((episode, p)) if episode >= 2 && !p.is_empty() => Ok(TaskChange {
                episode,
                problem: p.to_string(),
            }),
            _ => Err(BadChange(format!(
                "task changes are EPISODE:PROBLEM pairs with EPISODE 2 or more, such as 6:cranfield_fasten, not `{x}`"
            ))),
        }
    }
}

/// Which learner the agent relearns its model with.
#[derive(Clone, Debug, Default)]
pub enum Learner {
    /// Pasula et al.'s NDR rules.
    #[default]
    Pasula,
    /// The thesis learner (LFIT and operator selection): REX and REX-D
    /// only, without excuses (see [`thesis`]).
    Thesis(std::sync::Arc<thesis::Setup>),
}

/// [`Config::constant_cost`]'s default.
pub const DEFAULT_CONSTANT_COST: f64 = 1.5;

#[derive(Clone, Debug)]
pub struct Config {
    pub algo: Algo,
    pub learner: Learner,
    pub planner: Planner,
    pub episodes: usize,
    /// An action is known in a state when its rule covers ζ experiences.
    pub zeta: usize,
    pub max_actions: usize,
    /// How many actions the agent may still try where nothing is legal
    /// (a dead end) before the episode ends: it learns from the failure
    /// of what it planned, and further tries there only count as
    /// exploration.
    pub dead_end_tries: usize,
    /// REX without a teacher (E³ and R-MAX): how many steps in a row the
    /// agent may find no plan, neither to the goal nor (E³) to where its
    /// rules are not known, and act at random, before it takes the state
    /// for a dead end and ends the episode (0: never).
    pub give_up: usize,
    /// PRADA's samples and horizon on the learned rules.
    pub samples: usize,
    pub horizon: usize,
    /// PRADA's discount (`None`: the task's).
    pub discount: Option<f64>,
    pub seed: u64,
    /// V-MIN's V_min, and changes to it: from episode e (1-based) on, x.
    pub vmin: f64,
    pub vmin_at: Vec<(usize, f64)>,
    /// The reward of applying a rule the agent does not know (R-MAX, V-MIN).
    pub rmax: f64,
    /// Look for excuses when there is no plan: guidance for the teacher
    /// and rule alternatives (REX-D, V-MIN).
    pub excuses: bool,
    /// Dead-end avoidance (Alg. 5).
    pub dead_ends: bool,
    /// Subgoals (Alg. 4): with no plan, reach what the goal needs short of
    /// the excuse's literal before asking (needs `excuses` and a goal the
    /// task states as literals; value iteration plans the way there).
    pub subgoals: bool,
    /// Pasula's complexity penalty α.
    pub alpha: f64,
    /// The most states value iteration on the rules may reach before it
    /// gives up ([`vi::RuleVi::max_states`]; `Planner::Auto` then plans
    /// with PRADA), and the bound of each determinized search.
    pub vi_states: usize,
    /// Whether Pasula's learner may name objects in contexts
    /// ([`crate::pasula::Params::constants`]).
    pub constants: bool,
    /// What such a literal costs, in units of α
    /// ([`crate::pasula::Params::constant_cost`]); 1.5 by default,
    /// against Pasula's 1: an agent that has seen few states otherwise
    /// learns rules about the objects it happened to meet.
    pub constant_cost: f64,
    /// Whether actions that take no arguments but change objects are
    /// learned as per-object rules
    /// ([`crate::pasula::Params::per_object`]).
    pub per_object: bool,
}

impl Config {
    /// Every setting of a run of `tasks` (instance names, from the
    /// episode on which each applies), `runs` times, as JSON: what
    /// `experiment` writes as `config.json`.
    pub fn record(&self, tasks: &[(usize, &GroundTask)], runs: usize) -> serde_json::Value {
        // Every field by name, so that a new setting cannot be left out.
        let Config {
            algo,
            learner,
            planner,
            episodes,
            zeta,
            max_actions,
            dead_end_tries,
            give_up,
            samples,
            horizon,
            discount,
            seed,
            vmin,
            vmin_at,
            rmax,
            excuses,
            dead_ends,
            subgoals,
            alpha,
            vi_states,
            constants,
            constant_cost,
            per_object,
        } = self;
        serde_json::json!({
            "relplan": env!("CARGO_PKG_VERSION"),
            "tasks": tasks
                .iter()
                .map(|(e, t)| serde_json::json!({ "from_episode": e, "instance": t.instance }))
                .collect::<Vec<_>>(),
            "runs": runs,
            "algo": algo.name(),
            "learner": match learner {
                Learner::Pasula => "pasula",
                Learner::Thesis(_) => "thesis",
            },
            "planner": planner,
            "episodes": episodes,
            "zeta": zeta,
            "max_actions": max_actions,
            "dead_end_tries": dead_end_tries,
            "give_up": give_up,
            "samples": samples,
            "horizon": horizon,
            "discount": discount,
            "seed": seed,
            "vmin": vmin,
            "vmin_at": vmin_at,
            "rmax": rmax,
            "excuses": excuses,
            "dead_ends": dead_ends,
            "subgoals": subgoals,
            "alpha": alpha,
            "vi_states": vi_states,
            "constants": constants,
            "constant_cost": constant_cost,
            "per_object": per_object,
        })
    }
}

impl Default for Config {
    fn default() -> Config {
        Config {
            algo: Algo::RexD,
            learner: Learner::Pasula,
            planner: Planner::Auto,
            episodes: 10,
            zeta: 2,
            max_actions: 100,
            dead_end_tries: 1,
            give_up: 0,
            samples: 1000,
            horizon: 10,
            discount: None,
            seed: 0,
            vmin: 0.0,
            vmin_at: Vec::new(),
            rmax: 100.0,
            excuses: true,
            dead_ends: false,
            subgoals: true,
            alpha: crate::pasula::Params::default().alpha,
            vi_states: vi::DEFAULT_MAX_STATES,
            constants: true,
            constant_cost: DEFAULT_CONSTANT_COST,
            per_object: false,
        }
    }
}

/// What happened in one episode.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Episode {
    /// The instance of the episode (a run's task may change).
    pub instance: String,
    pub run: usize,
    pub episode: usize,
    pub actions: usize,
    pub exploratory: usize,
    pub demonstrations: usize,
    /// Rule alternatives the agent tried instead of asking.
    pub alternatives: usize,
    /// Confirmations asked for by dead-end avoidance.
    pub confirmations: usize,
    /// Actions toward a subgoal (Alg. 4), taken instead of asking.
    pub subgoal_actions: usize,
    /// Actions the world refused (their preconditions did not hold).
    pub refused: usize,
    pub reward: f64,
    pub success: bool,
    pub dead_end: bool,
    /// V_min during the episode (V-MIN).
    pub vmin: f64,
    /// The guidance the agent gave with its requests.
    pub guidance: Vec<String>,
    /// Dead-end avoidance's library after the episode: each dangerous
    /// literal (`-not-flattire`) with the risk the agent accepts.
    pub dangerous: Vec<(String, f64)>,
}
