//! Learning by acting, with a teacher in the loop (thesis chapter 4,
//! algorithms.md §6): REX (E³ and R-MAX variants), REX-D (Alg. 1) and
//! V-MIN (Alg. 6–7), with planning excuses and guidance, rule alternatives
//! (Alg. 2–3) and dead-end avoidance (Alg. 5).
//!
//! Each step the agent relearns its model (Pasula's NDR rules) from what
//! it has seen, counts how well it knows each action in the current state
//! (the relational count k(s, a) of Eq. 4.1: the experiences of the rule
//! that covers (s, a); of the action's default rule when no single rule
//! does), and then:
//! - **REX (E³) and REX-D:** if some legal action is known fewer than ζ
//!   times, explores the least known one; otherwise plans with PRADA on the
//!   learned rules and the task's reward and does the plan's first action.
//!   With no plan, REX-D looks for an excuse, tries a rule alternative if
//!   one explains the data as well and gives a plan, and otherwise asks the
//!   teacher, with the excuse's guidance. REX, with no teacher, plans
//!   its exploration (E³): a plan toward the rules it does not know yet,
//!   R_max for each; a random legal action only when there is none
//!   either, and after `give_up` such steps in a row (if set) it takes
//!   the state for a dead end and ends the episode.
//! - **REX (R-MAX) and V-MIN:** plan with rules the agent does not know
//!   yet (fewer than ζ experiences) paying R_max, so that planning itself
//!   explores. V-MIN plans in T_vmin, the learned model plus a
//!   `TeacherRequest()` action worth V_min: every rule gets the
//!   precondition ¬finished() and the effect started(), and the request
//!   needs ¬started() and gives finished(). A plan of T_vmin is therefore
//!   either the request alone, worth V_min, or a plan of the learned model
//!   worth its own value, or doing nothing; the agent takes the best of the
//!   three (plan, then request, on ties), which is what planning in T_vmin
//!   picks, without building it.
//!
//! A planned action whose preconditions do not hold in the world fails:
//! nothing is done that step, and the agent records the attempt with what
//! happened, so that it learns the precondition.
//!
//! An episode starts from the instance's initial state and ends at the
//! goal (when `goal-reward-received` is or surely becomes true), at a dead
//! end (no legal action, after `dead_end_tries` more attempts; or the
//! teacher says so, or shows doing nothing where nothing changes; or REX
//! gives up, with `give_up`), or after `max_actions`.
//!
//! Invariants: a run is a function of (config, run index, the teacher's
//! answers); the agent sees only its experiences, the task's reward and
//! the teacher's answers, never the true dynamics.

pub mod excuse;
pub mod teacher;
pub mod thesis;
pub mod vi;

pub use teacher::{Answer, AutoTeacher, Request, Teacher, TerminalTeacher};

use crate::experience::{self, Codec, Experience};
use excuse::{Guidance, Lit};
use rand::RngExt;
use relplan_front::ndr::semantics::{covering, parts, NState, Part};
use relplan_front::ndr::RuleFile;
use relplan_plan::prada::{BeliefModel, RuleModel};
use relplan_task::ground::GroundTask;
use relplan_task::sim::{SimRng, Simulator};
use std::collections::BTreeMap;

relplan_front::choices! {
    /// The learning agents.
    #[derive(serde::Serialize)]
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

impl Algo {
    fn optimistic(self) -> bool {
        matches!(self, Algo::RexRmax | Algo::VMin)
    }
    fn has_teacher(self) -> bool {
        matches!(self, Algo::RexD | Algo::VMin)
    }
}

relplan_front::choices! {
    /// The agent's planner on its learned rules.
    #[derive(serde::Serialize)]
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
    #[derive(serde::Serialize)]
    #[serde(rename_all = "lowercase")]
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
            alpha: 0.5,
            vi_states: vi::DEFAULT_MAX_STATES,
            constants: true,
            constant_cost: DEFAULT_CONSTANT_COST,
            per_object: false,
        }
    }
}

/// What happened in one episode.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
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
    #[serde(skip)]
    pub guidance: Vec<String>,
    /// Dead-end avoidance's library after the episode: each dangerous
    /// literal (`-not-flattire`) with the risk the agent accepts.
    #[serde(skip)]
    pub dangerous: Vec<(String, f64)>,
}

/// The relational counts of a rule set over the experiences: per rule
/// (by index), and per action symbol for the default rule and for objects
/// no per-object rule covers. An experience counts once for each part of
/// its effect ([`relplan_front::ndr::semantics::parts`]): a rule that describes
/// what an action does to each object counts every object it covered.
#[derive(Default)]
struct Counts {
    per_rule: BTreeMap<usize, usize>,
    default_per_action: BTreeMap<String, usize>,
    each_default_per_action: BTreeMap<String, usize>,
}

/// Whether a rule says its action changes nothing (outcomes other than
/// no change are less than 1% likely).
fn does_nothing(r: &relplan_front::ndr::NdrRule) -> bool {
    r.outcomes
        .iter()
        .all(|o| o.prob < 0.01 || matches!(o.kind, relplan_front::ndr::OutcomeKind::NoChange))
}

/// A state as a set key.
fn bits(s: &[f64]) -> Vec<u64> {
    s.iter().map(|x| x.to_bits()).collect()
}

fn nstate(lits: &[String]) -> NState {
    lits.iter().map(|l| experience::literal_atom(l)).collect()
}

impl Counts {
    fn new(rules: &RuleFile, exps: &[Experience], objects: &[String], zeta: usize) -> Counts {
        let mut c = Counts::default();
        for e in exps {
            c.add(rules, e, objects, zeta);
        }
        c
    }

    /// Counts `e` for the rules that cover it. A refusal counts `zeta`
    /// times toward a rule that says the action does nothing: the world
    /// has said for certain what the rule says, and trying it ζ times
    /// would only say it again.
    fn add(&mut self, rules: &RuleFile, e: &Experience, objects: &[String], zeta: usize) {
        let a = experience::literal_atom(&e.action);
        for p in parts(rules, &nstate(&e.state), &a, objects) {
            let per_action = match p {
                Part::Rule(i) => {
                    let w = if e.refused && does_nothing(&rules.rules[i]) {
                        zeta
                    } else {
                        1
                    };
                    *self.per_rule.entry(i).or_default() += w;
                    continue;
                }
                Part::Default => &mut self.default_per_action,
                Part::EachDefault => &mut self.each_default_per_action,
            };
            *per_action.entry(a.0.clone()).or_default() += 1;
        }
    }

    /// The experiences of one part's rule.
    fn part(&self, p: Part, symbol: &str) -> usize {
        match p {
            Part::Rule(i) => self.per_rule.get(&i).copied().unwrap_or(0),
            Part::Default => self.default_per_action.get(symbol).copied().unwrap_or(0),
            Part::EachDefault => self
                .each_default_per_action
                .get(symbol)
                .copied()
                .unwrap_or(0),
        }
    }

    /// k(s, a) of Eq. 4.1 for the rules that give the parts of action
    /// `symbol`'s effect ([`parts`]): the experiences of the rule that
    /// covers (s, a); with per-object rules, of the least known of them.
    fn get(&self, parts: &[Part], symbol: &str) -> usize {
        parts
            .iter()
            .map(|&p| self.part(p, symbol))
            .min()
            .unwrap_or(0)
    }

    /// [`Counts::get`] over the parts a learned rule gives, leaving out
    /// default ones (`usize::MAX` when there are none).
    fn get_rules(&self, parts: &[Part], symbol: &str) -> usize {
        parts
            .iter()
            .filter(|p| matches!(p, Part::Rule(_)))
            .map(|&p| self.part(p, symbol))
            .min()
            .unwrap_or(usize::MAX)
    }
}

/// The sum of log-probabilities of the experiences under `rules`, each
/// floored at 1e-10: how well a rule set explains the data, for comparing
/// rule alternatives with the learned rules.
fn log_likelihood(rules: &RuleFile, exps: &[Experience]) -> f64 {
    exps.iter()
        .map(|e| crate::rules_probability(rules, e).max(1e-10).ln())
        .sum()
}

/// A task's names as the rules see them.
pub struct Vocab<'t> {
    pub codec: Codec<'t>,
    /// The objects deictic variables range over.
    pub objects: Vec<String>,
    /// Each task action as an NDR atom.
    pub atoms: Vec<(String, Vec<String>)>,
    /// Each state fluent's index by its NDR atom.
    pub fluent_of: BTreeMap<(String, Vec<String>), usize>,
}

impl<'t> Vocab<'t> {
    pub fn new(task: &'t GroundTask) -> Result<Vocab<'t>, RlError> {
        let codec = Codec::new(task)?;
        let atoms: Vec<(String, Vec<String>)> = task
            .actions
            .iter()
            .map(|a| experience::literal_atom(&a.name))
            .collect();
        let mut objects: Vec<String> = codec
            .literals(&task.init)
            .iter()
            .flat_map(|l| experience::literal_atom(l).1)
            .chain(atoms.iter().flat_map(|a| a.1.iter().cloned()))
            .collect();
        objects.sort();
        objects.dedup();
        let fluent_of = task
            .state
            .iter()
            .enumerate()
            .map(|(i, f)| (experience::literal_atom(&f.name), i))
            .collect();
        Ok(Vocab {
            codec,
            objects,
            atoms,
            fluent_of,
        })
    }
}

/// The agent of one run: what it has seen and what it has learned.
struct Agent<'t> {
    task: &'t GroundTask,
    cfg: &'t Config,
    v: Vocab<'t>,
    exps: Vec<Experience>,
    rules: RuleFile,
    /// The experiences the rules were learned from, and those counted.
    learned_on: usize,
    counted: usize,
    count: Counts,
    model: Option<RuleModel<'t>>,
    vi: Option<vi::RuleVi<'t>>,
    /// The determinized search's cache of steps (for the current rules).
    det: Option<vi::RuleVi<'t>>,
    /// Value iteration gave up (too many states) when the agent had this
    /// many experiences: PRADA plans (`Planner::Auto`) until it has twice
    /// as many (early rules, still wrong, reach states the world never
    /// does; retries double apart, so failures cost little).
    vi_failed: Option<usize>,
    /// Whether planning pays R_max for unknown rules.
    optimistic: bool,
    /// Dead-end avoidance's library: dangerous literal -> acceptable risk.
    dangerous: BTreeMap<Lit, f64>,
    /// What the world refused (preconditions that did not hold): states
    /// and actions, in the order met, and each state's actions. A refusal
    /// is certain:
    /// planning takes the action in that state as doing nothing, with no
    /// R_max, and never as the first step there, so the agent never tries
    /// it there again.
    refusals: Vec<(Vec<f64>, usize)>,
    refused: std::collections::HashMap<Vec<u64>, Vec<usize>>,
    /// The goal marker, which the planner computes from the task's cpf:
    /// it is part of the reward the agent is given.
    goal: Option<usize>,
    /// The goal as literals, when the marker's cpf is a conjunction.
    goal_lits: Option<Vec<Lit>>,
    /// Value iteration toward the last subgoal, for the current rules.
    sub_vi: Option<(Vec<Lit>, vi::RuleVi<'t>)>,
    /// The thesis learner's model (`Learner::Thesis`).
    thesis: Option<thesis::Model>,
    params: crate::pasula::Params,
}

impl<'t> Agent<'t> {
    fn new(task: &'t GroundTask, cfg: &'t Config) -> Result<Agent<'t>, RlError> {
        let goal = task
            .state
            .iter()
            .position(|f| f.name == "goal-reward-received");
        let goal_lits = match goal {
            Some(g) => excuse::goal_literals(task, g)?,
            None => None,
        };
        Ok(Agent {
            task,
            cfg,
            v: Vocab::new(task)?,
            exps: Vec::new(),
            rules: RuleFile::default(),
            learned_on: usize::MAX,
            counted: 0,
            count: Counts::default(),
            model: None,
            vi: None,
            det: None,
            vi_failed: None,
            optimistic: false,
            dangerous: BTreeMap::new(),
            refusals: Vec::new(),
            refused: Default::default(),
            goal,
            goal_lits,
            sub_vi: None,
            thesis: None,
            params: crate::pasula::Params {
                alpha: cfg.alpha,
                constants: cfg.constants,
                constant_cost: cfg.constant_cost,
                per_object: cfg.per_object,
                ..Default::default()
            },
        })
    }

    /// Relearns when the newest experience surprises the rules (less than
    /// 5% likely; or an action that changed nothing where the rules gave
    /// that less than even odds), when the world refused it (a refusal is
    /// certain: the rules should say so before the agent acts again), or
    /// every 10 experiences; otherwise only counts it.
    fn relearn(&mut self) -> Result<(), RlError> {
        if self.exps.is_empty() || self.counted == self.exps.len() {
            return Ok(());
        }
        let last = self.exps.last().expect("not empty");
        if let Learner::Thesis(setup) = &self.cfg.learner {
            let surprise = self
                .thesis
                .as_ref()
                .is_none_or(|m| m.probability(last) < 0.05);
            if surprise || self.exps.len() >= self.learned_on.saturating_add(10) {
                self.thesis = Some(thesis::Model::learn(setup, &self.exps, self.task)?);
                self.learned_on = self.exps.len();
            }
            self.counted = self.exps.len();
            return Ok(());
        }
        let p = crate::rules_probability(&self.rules, last);
        let surprise = p < 0.05 || (last.state == last.next && p < 0.5) || last.refused;
        if surprise
            || self.learned_on == usize::MAX
            || self.exps.len() >= self.learned_on.saturating_add(10)
        {
            let rules = crate::pasula::learn(&self.exps, &self.params, &mut |_, _| {})?.rules;
            self.set_rules(rules);
            self.learned_on = self.exps.len();
        } else {
            for e in &self.exps[self.counted..] {
                self.count
                    .add(&self.rules, e, &self.v.objects, self.cfg.zeta);
            }
        }
        self.counted = self.exps.len();
        Ok(())
    }

    fn set_rules(&mut self, rules: RuleFile) {
        self.count = Counts::new(&rules, &self.exps, &self.v.objects, self.cfg.zeta);
        self.rules = rules;
        self.model = None;
        self.vi = None;
        self.det = None;
        self.sub_vi = None;
    }

    /// The agent on a changed task (same fluents and actions): what it
    /// has seen and its library of dangerous literals go with it, and it
    /// relearns from all of it before it next acts.
    fn moved_to(self, task: &'t GroundTask) -> Result<Agent<'t>, RlError> {
        let same = |a: &[relplan_task::ground::Fluent], b: &[relplan_task::ground::Fluent]| {
            a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.name == y.name)
        };
        if !same(&self.task.state, &task.state) || !same(&self.task.actions, &task.actions) {
            return Err(RlError::Setup(format!(
                "{} and {} differ in their state fluents or actions: the agent cannot carry what it learned from one to the other",
                self.task.instance, task.instance
            )));
        }
        let mut next = Agent::new(task, self.cfg)?;
        next.refusals = self.refusals;
        next.refused = self.refused;
        next.exps = self.exps;
        next.dangerous = self.dangerous;
        Ok(next)
    }

    /// The world refused action `a` in state `s`.
    fn refuse(&mut self, s: &[f64], a: usize) {
        let here = self.refused.entry(bits(s)).or_default();
        if !here.contains(&a) {
            here.push(a);
            self.refusals.push((s.to_vec(), a));
        }
    }

    /// Tells a rule model for value iteration, UCT or the determinized
    /// search the refusals it has not been told yet.
    fn tell_refusals(&self, vi: &mut vi::RuleVi) {
        for (s, a) in &self.refusals[vi.refusals_given()..] {
            vi.refuse(s, *a);
        }
    }

    /// The actions the world refused in the state `belief` is sure of (a
    /// plan from it must not start with them).
    fn refused_at(&self, belief: &[f64]) -> Vec<usize> {
        belief
            .get(..self.task.state.len())
            .and_then(|s| self.refused.get(&bits(s)))
            .cloned()
            .unwrap_or_default()
    }

    /// The planning model of the current rules (every task action is a
    /// model action, with the same index), built once per rule set.
    fn model(&mut self) -> Result<&mut RuleModel<'t>, RlError> {
        if self.model.is_none() {
            let mut m = RuleModel::with_all_actions(self.task, &self.rules)?;
            m.set_known_fluents(&self.goal.into_iter().collect::<Vec<_>>());
            m.set_episode_end(self.goal);
            self.model = Some(m);
        }
        Ok(self.model.as_mut().expect("just built"))
    }

    fn k(&self, ns: &NState, a: usize) -> usize {
        if let Learner::Thesis(_) = self.cfg.learner {
            let lits: Vec<String> = ns
                .iter()
                .map(|(n, args)| {
                    if args.is_empty() {
                        n.clone()
                    } else {
                        format!("{n}({})", args.join(", "))
                    }
                })
                .collect();
            return self
                .thesis
                .as_ref()
                .map_or(0, |m| m.k(&lits, &self.task.actions[a].name));
        }
        let atom = &self.v.atoms[a];
        self.count
            .get(&parts(&self.rules, ns, atom, &self.v.objects), &atom.0)
    }

    /// The extra reward of a step of action `a` whose effect `parts` give
    /// ([`parts`]): R_max when planning is optimistic and one of their
    /// rules is known fewer than ζ times. A default part (no learned rule
    /// covers the step, or one of its objects) counts only `here`, in the
    /// state the agent is in: elsewhere no rule says the step would do
    /// anything, and in states the rules only imagine (after a break, the
    /// objects gone) the agent would never be able to try it.
    fn bonus(&self, parts: &[Part], a: usize, here: bool) -> f64 {
        if !self.optimistic {
            return 0.0;
        }
        let symbol = &self.v.atoms[a].0;
        let k = if here {
            self.count.get(parts, symbol)
        } else {
            self.count.get_rules(parts, symbol)
        };
        if k < self.cfg.zeta {
            self.cfg.rmax
        } else {
            0.0
        }
    }

    /// Whether the next plan is PRADA's.
    fn prada_plans(&self) -> bool {
        self.cfg.planner == Planner::Prada
            || (self.cfg.planner == Planner::Auto
                && self
                    .vi_failed
                    .is_some_and(|n| self.exps.len() < 2 * n.max(10)))
    }

    /// R_max on the rules and default rules known fewer than ζ times (or
    /// no bonus at all), in PRADA's model when PRADA plans (value
    /// iteration and UCT read [`Agent::bonus`] as they go).
    fn set_bonus(&mut self, optimistic: bool) -> Result<(), RlError> {
        self.optimistic = optimistic;
        if !self.prada_plans() {
            return Ok(());
        }
        let one = |p: Part, a: usize| self.bonus(&[p], a, true);
        // A rule's bonus, wherever it applies (PRADA keeps the refused
        // actions from its first step).
        let per_rule: Vec<f64> = (0..self.rules.rules.len())
            .map(|i| {
                let k = self.count.part(Part::Rule(i), "");
                if self.optimistic && k < self.cfg.zeta {
                    self.cfg.rmax
                } else {
                    0.0
                }
            })
            .collect();
        let per_action: Vec<f64> = (0..self.v.atoms.len())
            .map(|a| one(Part::Default, a).max(one(Part::EachDefault, a)))
            .collect();
        let m = self.model()?;
        Ok(
            m.set_bonus(&|i| per_rule.get(i).copied().unwrap_or(0.0), &|a| {
                per_action[a]
            })?,
        )
    }

    /// E³'s planned exploration (REX with no plan to the goal): a plan
    /// from `belief` on the learned rules with R_max for each rule known
    /// fewer than ζ times (and, where the agent is, each default rule), as
    /// R-MAX plans; and its value. Empty when no unknown rule is worth
    /// reaching. The agent is back to its own bonus afterwards.
    fn exploration_plan(
        &mut self,
        belief: &[f64],
        steps_left: u64,
        rng: &mut SimRng,
    ) -> Result<(Vec<usize>, f64), RlError> {
        let was = self.optimistic;
        self.set_bonus(true)?;
        let planned = self.plan(belief, steps_left, &[], rng);
        self.set_bonus(was)?;
        let (plan, value, _) = planned?;
        Ok((plan, value))
    }

    /// PRADA on the learned rules from `s`, never choosing `forbidden`:
    /// the plan (task actions, which are model actions) and its value, and
    /// the value of doing nothing.
    fn plan(
        &mut self,
        belief: &[f64],
        steps_left: u64,
        forbidden: &[usize],
        rng: &mut SimRng,
    ) -> Result<(Vec<usize>, f64, f64), RlError> {
        let horizon = self.cfg.horizon.min(steps_left as usize).max(1);
        // The episode goes on after the horizon: value the states plans
        // end in (what an action on the horizon's last step leads to).
        let settle = (horizon as u64) < steps_left;
        let params = relplan_plan::prada::Params {
            samples: self.cfg.samples,
            discount: self.cfg.discount.unwrap_or(self.task.discount),
            settle,
            ..Default::default()
        };
        if let Learner::Thesis(_) = self.cfg.learner {
            let s = &belief[..self.task.state.len()];
            let Some(m) = self.thesis.as_mut() else {
                return Ok((Vec::new(), 0.0, 0.0));
            };
            let other = match self.cfg.planner {
                Planner::Vi => None,
                Planner::Uct => Some("uct"),
                Planner::Prada => Some("prada"),
                Planner::Auto => match m.plan(s, horizon as u32, forbidden) {
                    Ok((a, value, nothing)) => {
                        return Ok((a.into_iter().collect(), value, nothing))
                    }
                    Err(e) => {
                        tracing::debug!("rl: value iteration on the learned RDDL: {e}; UCT");
                        Some("uct")
                    }
                },
            };
            return match other {
                None => {
                    let (a, value, nothing) = m.plan(s, horizon as u32, forbidden)?;
                    Ok((a.into_iter().collect(), value, nothing))
                }
                Some(p) => {
                    let a = m.act(s, horizon as u32, p, self.cfg.samples, rng)?;
                    Ok((a.into_iter().collect(), 0.0, 0.0))
                }
            };
        }
        if !self.prada_plans() {
            match self.plan_vi(belief, horizon, settle, params.discount, forbidden, rng) {
                Ok(c) => {
                    let (mut first, mut value) = (c.first, c.value);
                    if self.cfg.algo == Algo::VMin {
                        if let Some((a, x)) = deferred(&c) {
                            (first, value) = (Some(a), x);
                        }
                    }
                    return Ok((first.into_iter().collect(), value, c.nothing));
                }
                Err(e) if self.cfg.planner == Planner::Auto => {
                    tracing::debug!(
                        "rl: value iteration gave up ({e}); PRADA until {} experiences",
                        2 * self.exps.len().max(10)
                    );
                    self.vi_failed = Some(self.exps.len());
                    self.vi = None;
                    self.set_bonus(self.optimistic)?;
                }
                Err(e) => return Err(e),
            }
        }
        let refused = self.refused_at(belief);
        let m = self.model()?;
        m.set_forbidden(forbidden)?;
        m.set_refused(&refused)?;
        let p = relplan_plan::prada::prada(m, belief, horizon, &params, rng)?;
        if p.actions.is_empty() && self.cfg.planner == Planner::Auto {
            // PRADA's random sequences miss long ways (five blocks): a plan
            // of the determinization, judged by PRADA's own value.
            if let Some(seq) =
                self.plan_determinized(belief, horizon, settle, params.discount, forbidden)?
            {
                let m = self.model()?;
                let steps = horizon + settle as usize;
                let value = relplan_plan::prada::evaluate(m, belief, &seq, steps, params.discount)?;
                tracing::debug!(
                    "rl: no PRADA plan; the determinization's {seq:?} is worth {value:.3} (nothing {:.3}; {} states)",
                    p.do_nothing,
                    self.det.as_ref().map_or(0, |d| d.states_len())
                );
                if value > p.do_nothing + params.threshold {
                    return Ok((seq, value, p.do_nothing));
                }
            }
        }
        Ok((p.actions, p.value, p.do_nothing))
    }

    /// A model of the current rules for value iteration, UCT and the
    /// determinized search, limited to `--vi-states` states.
    fn rule_vi(&self) -> Result<vi::RuleVi<'t>, RlError> {
        let mut vi = vi::RuleVi::new(self.task, &self.rules, self.goal)?;
        vi.max_states = self.cfg.vi_states;
        Ok(vi)
    }

    /// A plan in the most-likely-outcome determinization of the rules, the
    /// first the greedy search finds ([`vi::RuleVi::determinized`]), over at most as many states
    /// as value iteration may reach (`--vi-states`); its steps are kept for
    /// the current rules.
    fn plan_determinized(
        &mut self,
        belief: &[f64],
        horizon: usize,
        settle: bool,
        discount: f64,
        forbidden: &[usize],
    ) -> Result<Option<Vec<usize>>, RlError> {
        if self.det.is_none() {
            self.det = Some(self.rule_vi()?);
        }
        let mut det = self.det.take().expect("just built");
        det.settle = settle;
        self.tell_refusals(&mut det);
        let this = &*self;
        let bonus = |parts: &[Part], a: usize, here: bool| this.bonus(parts, a, here);
        let s = &belief[..self.task.state.len()];
        let goal = self.goal_lits.as_deref();
        let plan = det.determinized(s, horizon, discount, forbidden, goal, &bonus, &self.v);
        // Each search is bounded by the limit; the model it fills, with the
        // outcomes the searches did not follow, is kept up to ten times
        // that, then the next search starts afresh.
        if det.states_len() < det.max_states.saturating_mul(10) {
            self.det = Some(det);
        }
        plan
    }

    /// Value iteration on the rules (see [`vi`]).
    fn plan_vi(
        &mut self,
        belief: &[f64],
        horizon: usize,
        settle: bool,
        discount: f64,
        forbidden: &[usize],
        rng: &mut SimRng,
    ) -> Result<vi::Choice, RlError> {
        if self.vi.is_none() {
            self.vi = Some(self.rule_vi()?);
        }
        let mut vi = self.vi.take().expect("just built");
        vi.settle = settle;
        self.tell_refusals(&mut vi);
        let this = &*self;
        let bonus = |parts: &[Part], a: usize, here: bool| this.bonus(parts, a, here);
        let s = &belief[..self.task.state.len()];
        let choice = if self.cfg.planner == Planner::Uct {
            vi.uct(
                s,
                horizon,
                discount,
                forbidden,
                &bonus,
                &self.v,
                self.cfg.samples,
                rng,
            )
        } else {
            vi.plan(s, horizon, discount, forbidden, &bonus, &self.v)
        };
        self.vi = Some(vi);
        choice
    }

    /// An excuse for having no plan from `s` and its guidance.
    fn excuse(
        &mut self,
        s: &[f64],
        steps_left: u64,
        rng: &mut SimRng,
    ) -> Result<Option<(excuse::Excuse, Guidance)>, RlError> {
        if self.rules.rules.is_empty() {
            return Ok(None);
        }
        let goal = self.goal_lits.clone().unwrap_or_default();
        let m = self.model()?;
        m.set_forbidden(&[])?;
        let b = m.belief_of(s);
        let mut best: Option<excuse::Excuse> = None;
        // A goal literal whose change reaches the goal outright needs no
        // plan: the excuse of last resort (the rest of the goal is done).
        let mut last_resort: Option<excuse::Excuse> = None;
        // The goal's own literals are tried only when no literal that a
        // rule needs gives a plan (an excuse should explain, not restate
        // the goal).
        let (goals, others): (Vec<Lit>, Vec<Lit>) = excuse::candidates(m, &b, &goal, 32)
            .into_iter()
            .partition(|l| goal.contains(l));
        for l in others.into_iter().chain(goals) {
            if best.is_some() && goal.contains(&l) {
                break;
            }
            let mut b2 = b.clone();
            b2[l.0] = l.1 as u8 as f64;
            let (plan, value, nothing) = self.plan(&b2, steps_left, &[], rng)?;
            if !plan.is_empty() && best.as_ref().is_none_or(|e| value > e.value) {
                best = Some(excuse::Excuse {
                    literal: l,
                    plan,
                    value,
                });
            } else if plan.is_empty()
                && last_resort.is_none()
                && goal.contains(&l)
                && excuse::holds(&b2, &goal)
            {
                last_resort = Some(excuse::Excuse {
                    literal: l,
                    plan,
                    value: nothing,
                });
            }
        }
        let Some(e) = best.or(last_resort) else {
            return Ok(None);
        };
        let g = excuse::guidance(self.model()?, &b, &e)?;
        Ok(Some((e, g)))
    }

    /// Subgoals (Alg. 4): with no plan and an excuse whose literal is
    /// `missing`, the first action toward the subgoal and the subgoal
    /// (value iteration on the rules, no R_max); `None` when the task's
    /// goal is no set of literals, the agent is at the subgoal already or
    /// finds no way there (then it asks).
    fn toward_subgoal(
        &mut self,
        s: &[f64],
        missing: Lit,
        steps_left: u64,
    ) -> Result<Option<(usize, Vec<Lit>)>, RlError> {
        let Some(goal) = self.goal_lits.clone() else {
            return Ok(None);
        };
        let sub = excuse::subgoal(self.model()?, &goal, missing);
        if sub.is_empty() || excuse::holds(s, &sub) {
            return Ok(None);
        }
        let mut vi = match self.sub_vi.take() {
            Some((g, vi)) if g == sub => vi,
            _ => vi::RuleVi::toward(self.task, &self.rules, self.goal, sub.clone())?,
        };
        vi.max_states = self.cfg.vi_states;
        self.tell_refusals(&mut vi);
        let horizon = self.cfg.horizon.min(steps_left as usize).max(1);
        let choice = vi.plan(s, horizon, 1.0, &[], &|_, _, _| 0.0, &self.v);
        self.sub_vi = Some((sub.clone(), vi));
        match choice {
            Ok(c) if c.value > c.nothing + 1e-9 => Ok(c.first.map(|a| (a, sub))),
            Ok(_) => Ok(None),
            Err(e) => {
                tracing::debug!("rl: no way to the subgoal ({e})");
                Ok(None)
            }
        }
    }

    /// Rule alternatives (Alg. 2–3) for an excuse whose literal a rule
    /// requires: that rule with the literal replaced by one that holds in
    /// `s` (or dropped), kept if it explains the experiences as well as the
    /// learned rules and gives a plan from `s`. On success the agent plans
    /// with the alternative rules until it next relearns.
    fn try_alternative(
        &mut self,
        s: &[f64],
        lit: Lit,
        steps_left: u64,
        rng: &mut SimRng,
    ) -> Result<Option<Vec<usize>>, RlError> {
        let Some(m) = self.model.as_ref() else {
            return Ok(None);
        };
        if lit.0 >= m.num_state_vars() {
            return Ok(None);
        }
        let required = experience::literal_atom(&self.task.state[lit.0].name);
        let mut sphi = s.to_vec();
        sphi[lit.0] = lit.1 as u8 as f64;
        let ns_phi = nstate(&self.v.codec.literals(&sphi));
        let ns = nstate(&self.v.codec.literals(s));
        let base = log_likelihood(&self.rules, &self.exps);
        let tol = 1e-6 * (1.0 + base.abs());
        let old = self.rules.clone();
        // The rules that cover some action in s_φ with the literal in their
        // context, with the binding.
        let mut tried = 0;
        for a in 0..self.v.atoms.len() {
            let cover = covering(&old, &ns_phi, &self.v.atoms[a], &self.v.objects);
            let [(ri, binding)] = cover.as_slice() else {
                continue;
            };
            let r = &old.rules[*ri];
            let Some(j) = r.context.iter().position(|l| {
                l.positive == lit.1 && {
                    let g: Vec<String> = l
                        .atom
                        .args
                        .iter()
                        .map(|t| match t {
                            relplan_front::ndr::Term::Var(v) => {
                                binding.get(v).cloned().unwrap_or_default()
                            }
                            relplan_front::ndr::Term::Const(c) => c.clone(),
                        })
                        .collect();
                    l.atom.name == required.0 && g == required.1
                }
            }) else {
                continue;
            };
            // Substitutes: dropping the literal, or any literal true in s
            // over objects the binding names (lifted back to its variables).
            let inverse: BTreeMap<&String, &String> = binding.iter().map(|(v, o)| (o, v)).collect();
            let mut subs: Vec<Option<relplan_front::ndr::Literal>> = vec![None];
            for (name, args) in &ns {
                let lifted: Option<Vec<relplan_front::ndr::Term>> = args
                    .iter()
                    .map(|o| {
                        inverse
                            .get(o)
                            .map(|v| relplan_front::ndr::Term::Var((*v).clone()))
                    })
                    .collect();
                if let Some(args) = lifted {
                    let mut l = r.context[j].clone();
                    l.positive = true;
                    l.atom.name = name.clone();
                    l.atom.args = args;
                    if !r.context.contains(&l) {
                        subs.push(Some(l));
                    }
                }
            }
            for sub in subs {
                tried += 1;
                if tried > 64 {
                    return Ok(None);
                }
                let mut alt = old.clone();
                match sub {
                    Some(l) => alt.rules[*ri].context[j] = l,
                    None => {
                        alt.rules[*ri].context.remove(j);
                    }
                }
                if log_likelihood(&alt, &self.exps) < base - tol {
                    continue;
                }
                self.set_rules(alt);
                self.set_bonus(self.cfg.algo.optimistic())?;
                let b = self.model()?.belief_of(s);
                let (plan, _, _) = self.plan(&b, steps_left, &[], rng)?;
                if !plan.is_empty() {
                    return Ok(Some(plan));
                }
            }
        }
        self.set_rules(old);
        Ok(None)
    }

    /// Dead-end avoidance's check of a planned action (Alg. 5): the risk
    /// of each dangerous literal it may bring about, counting an outcome
    /// when no plan leads on from it. Returns the literals whose risk is
    /// above what the library accepts, with their risks.
    fn risks(
        &mut self,
        s: &[f64],
        a: usize,
        steps_left: u64,
        rng: &mut SimRng,
    ) -> Result<Vec<(Lit, f64)>, RlError> {
        if self.dangerous.is_empty() {
            return Ok(Vec::new());
        }
        let ns = nstate(&self.v.codec.literals(s));
        let outcomes = relplan_front::ndr::semantics::transition(
            &self.rules,
            &ns,
            &self.v.atoms[a],
            &self.v.objects,
        );
        let mut risk: BTreeMap<Lit, f64> = BTreeMap::new();
        for (p, next) in outcomes {
            let mut s2 = s.to_vec();
            for (atom, &i) in &self.v.fluent_of {
                s2[i] = next.contains(atom) as u8 as f64;
            }
            let new: Vec<Lit> = self
                .dangerous
                .keys()
                .copied()
                .filter(|&(v, x)| (s2[v] != 0.0) == x && (s[v] != 0.0) != x)
                .collect();
            if new.is_empty() {
                continue;
            }
            let b = self.model()?.belief_of(&s2);
            let (plan, _, _) = self.plan(&b, steps_left.saturating_sub(1), &[], rng)?;
            if plan.is_empty() {
                for l in new {
                    *risk.entry(l).or_default() += p;
                }
            }
        }
        Ok(risk
            .into_iter()
            .filter(|(l, r)| *r > self.dangerous.get(l).copied().unwrap_or(0.0) + 1e-12)
            .collect())
    }

    /// Whether exploring `a` in `s` is too risky: its rule gives a
    /// dangerous literal with a probability the library does not accept.
    fn too_risky(&mut self, s: &[f64], a: usize) -> Result<bool, RlError> {
        if self.dangerous.is_empty() {
            return Ok(false);
        }
        let dangerous = self.dangerous.clone();
        let m = self.model()?;
        let b = m.belief_of(s);
        m.set_start(&b)?;
        let Some(g) = m.sure_cover(a) else {
            return Ok(false);
        };
        let g = &m.ground_rules()[g];
        Ok(g.impacts.iter().any(|&(v, on, off)| {
            [(true, on), (false, off)].iter().any(|&(x, p)| {
                p > 0.0
                    && (b[v] != 0.0) != x
                    && dangerous.get(&(v, x)).is_some_and(|&d| p >= d.max(1e-12))
            })
        }))
    }

    /// The episode ends at a dead end in `s`; with dead-end avoidance the
    /// agent learns from it.
    fn dead_end(
        &mut self,
        e: &mut Episode,
        s: &[f64],
        steps_left: u64,
        rng: &mut SimRng,
    ) -> Result<(), RlError> {
        e.dead_end = true;
        if self.cfg.dead_ends {
            self.learn_dead_end(s, steps_left, rng)?;
        }
        Ok(())
    }

    /// After a dead end in `s`: the literals an excuse would change become
    /// dangerous, in the value they have in `s`, with risk 0.
    fn learn_dead_end(
        &mut self,
        s: &[f64],
        steps_left: u64,
        rng: &mut SimRng,
    ) -> Result<(), RlError> {
        if let Some((e, _)) = self.excuse(s, steps_left.max(2), rng)? {
            let (v, x) = e.literal;
            if v < self.task.state.len() {
                let l = (v, !x);
                tracing::debug!(
                    "rl: dead end; {} is dangerous",
                    excuse::literal_text(self.model()?, l)
                );
                self.dangerous.entry(l).or_insert(0.0);
            }
        }
        Ok(())
    }
}

/// One run of `cfg.algo` on `task`: its episodes.
pub fn run(
    task: &GroundTask,
    cfg: &Config,
    run: usize,
    teacher: &mut dyn Teacher,
) -> Result<Vec<Episode>, RlError> {
    Ok(run_full(task, cfg, run, teacher)?.episodes)
}

/// A run's episodes, with what the agent saw and what it learned last.
pub struct RunResult {
    pub episodes: Vec<Episode>,
    pub experiences: Vec<Experience>,
    pub rules: RuleFile,
    /// The thesis learner's last model, as RDDL.
    pub rddl: Option<String>,
}

/// [`run`], keeping the experiences and the last rules.
pub fn run_full(
    task: &GroundTask,
    cfg: &Config,
    run: usize,
    teacher: &mut dyn Teacher,
) -> Result<RunResult, RlError> {
    run_changing(&[(1, task)], cfg, run, &mut [teacher])
}

/// A run whose task changes (a new goal, a changed world): `tasks[i]`,
/// taught by `teachers[i]`, from its episode (1-based) on; the first
/// task's episode is 1. The agent keeps what it has seen across a change
/// and relearns from it; the tasks must have the same fluents and
/// actions.
pub fn run_changing(
    tasks: &[(usize, &GroundTask)],
    cfg: &Config,
    run: usize,
    teachers: &mut [&mut dyn Teacher],
) -> Result<RunResult, RlError> {
    if tasks.is_empty() || tasks[0].0 != 1 || tasks.len() != teachers.len() {
        return Err(RlError::Setup(
            "a run needs its first task from episode 1, and one teacher per task".into(),
        ));
    }
    if matches!(cfg.learner, Learner::Thesis(_)) && cfg.algo.optimistic() {
        return Err(RlError::Setup(format!(
            "{} pays R_max for unknown rules, which the thesis learner's operators do not have: use rex or rex-d with it",
            cfg.algo.name()
        )));
    }
    let mut phase = 0;
    let mut task = tasks[0].1;
    let mut agent = Agent::new(task, cfg)?;
    let mut sim = Simulator::new(task);
    let mut rng = relplan_task::sim::rng(cfg.seed.wrapping_mul(1_000_003).wrapping_add(run as u64));
    let mut goal = agent.goal;
    let mut vmin = cfg.vmin;
    let mut out = Vec::new();
    for ep in 0..cfg.episodes {
        if tasks.get(phase + 1).is_some_and(|t| t.0 == ep + 1) {
            phase += 1;
            task = tasks[phase].1;
            tracing::debug!(
                "rl: run {run}: from episode {} on, {}",
                ep + 1,
                task.instance
            );
            agent = agent.moved_to(task)?;
            sim = Simulator::new(task);
            goal = agent.goal;
        }
        let teacher = &mut *teachers[phase];
        if let Some(&(_, x)) = cfg.vmin_at.iter().rev().find(|(e, _)| *e == ep + 1) {
            vmin = x;
        }
        if cfg.algo == Algo::VMin {
            if let Some(x) = teacher.vmin(ep + 1, vmin) {
                vmin = x;
            }
        }
        let mut s = task.init.clone();
        let mut stuck = 0;
        // Steps in a row with no plan at all (REX without a teacher).
        let mut lost = 0;
        let mut e = Episode {
            instance: task.instance.clone(),
            run,
            episode: ep + 1,
            actions: 0,
            exploratory: 0,
            demonstrations: 0,
            alternatives: 0,
            confirmations: 0,
            subgoal_actions: 0,
            refused: 0,
            reward: 0.0,
            success: false,
            dead_end: false,
            vmin,
            guidance: Vec::new(),
            dangerous: Vec::new(),
        };
        for step in 0..cfg.max_actions {
            if at_goal(&mut sim, goal, &s) {
                // The step that sets the marker pays the goal's reward,
                // whatever the agent does: the world pays it, not an action.
                if let Some(g) = goal.filter(|&g| s[g] == 0.0) {
                    e.reward += sim.step(&s, &task.noop(), &mut rng)?;
                    s = sim.next.clone();
                    debug_assert!(s[g] != 0.0);
                }
                break;
            }
            let legal: Vec<usize> = experience::legal_actions(&mut sim, &s)
                .into_iter()
                .flatten()
                .collect();
            let steps_left = (cfg.max_actions - step) as u64;
            // With nothing legal the agent may still try what it planned
            // (and learn from the failure), `dead_end_tries` times.
            if legal.is_empty() && stuck >= cfg.dead_end_tries {
                tracing::debug!(
                    "rl: run {run} episode {}: a dead end after {step} actions",
                    ep + 1
                );
                agent.dead_end(&mut e, &s, steps_left, &mut rng)?;
                break;
            }
            if legal.is_empty() {
                stuck += 1;
            }
            agent.relearn()?;
            let optimistic = cfg.algo.optimistic();
            agent.set_bonus(optimistic)?;
            let ns = nstate(&agent.v.codec.literals(&s));
            // Steps with no plan in a row: this one is counted only if it
            // ends up acting at random.
            let lost_before = std::mem::take(&mut lost);
            // E³: explore the least known legal action (not a too risky one).
            let mut choice: Option<usize> = None;
            if !optimistic {
                let mut pool: Vec<usize> = Vec::new();
                let mut least = usize::MAX;
                for &a in &legal {
                    let k = agent.k(&ns, a);
                    if k >= cfg.zeta || (cfg.dead_ends && agent.too_risky(&s, a)?) {
                        continue;
                    }
                    if k < least {
                        least = k;
                        pool.clear();
                    }
                    if k == least {
                        pool.push(a);
                    }
                }
                if !pool.is_empty() {
                    e.exploratory += 1;
                    choice = Some(pool[rng.random_range(0..pool.len() as u64) as usize]);
                }
            }
            let mut ask = false;
            // Asking because the rules give no plan at all (not because
            // V-MIN's request is worth more than the plan).
            let mut no_plan = false;
            if choice.is_none() {
                let b = agent.model()?.belief_of(&s);
                let mut forbidden: Vec<usize> = Vec::new();
                loop {
                    let (plan, value, nothing) =
                        agent.plan(&b, steps_left, &forbidden, &mut rng)?;
                    tracing::debug!(
                        "rl: run {run} episode {} step {step}: plan {:?} worth {value:.2} (nothing {nothing:.2}, V_min {vmin})",
                        ep + 1,
                        plan.iter().map(|&a| task.actions[a].name.as_str()).collect::<Vec<_>>()
                    );
                    // T_vmin: the request is worth V_min.
                    let best_other = if plan.is_empty() { nothing } else { value };
                    if cfg.algo == Algo::VMin && vmin > best_other {
                        ask = true;
                        no_plan = plan.is_empty();
                        break;
                    }
                    let Some(&a) = plan.first() else {
                        if cfg.algo == Algo::VMin && forbidden.is_empty() {
                            // Doing nothing is worth more than V_min: stop.
                            tracing::debug!("rl: run {run} episode {}: the agent stops", ep + 1);
                        } else {
                            ask = cfg.algo.has_teacher();
                            no_plan = true;
                        }
                        break;
                    };
                    if cfg.dead_ends {
                        let risks = agent.risks(&s, a, steps_left, &mut rng)?;
                        if !risks.is_empty() {
                            forbidden.push(a);
                            let (alt, _, _) = agent.plan(&b, steps_left, &forbidden, &mut rng)?;
                            if !alt.is_empty() && forbidden.len() < 8 {
                                continue; // analyse the new plan the same way
                            }
                            if cfg.algo.has_teacher() {
                                e.confirmations += 1;
                                let risk = risks.iter().map(|r| r.1).fold(0.0, f64::max);
                                if teacher.confirm(&mut sim, &s, a, risk, &mut rng) {
                                    for (l, r) in risks {
                                        let d = agent.dangerous.entry(l).or_insert(0.0);
                                        *d = d.max(r + 1e-3);
                                    }
                                } else {
                                    ask = true;
                                    break;
                                }
                            }
                        }
                    }
                    let k = agent.k(&ns, a);
                    if k < cfg.zeta {
                        tracing::debug!(
                            "rl: run {run} episode {} step {step}: explores {} (known {k} times){}",
                            ep + 1,
                            task.actions[a].name,
                            if legal.is_empty() {
                                "; nothing is legal"
                            } else if !legal.contains(&a) {
                                "; not legal here"
                            } else {
                                ""
                            }
                        );
                        e.exploratory += 1;
                    }
                    choice = Some(a);
                    break;
                }
                if choice.is_none() && !ask && !cfg.algo.has_teacher() {
                    if legal.is_empty() {
                        agent.dead_end(&mut e, &s, steps_left, &mut rng)?;
                        break;
                    }
                    // E³'s planned exploration: with no plan to the goal,
                    // a plan to where the rules are not known yet (R_max
                    // for them, as R-MAX pays); a random action only when
                    // there is none.
                    let mut explore = None;
                    if cfg.algo == Algo::Rex {
                        let (plan, value) = agent.exploration_plan(&b, steps_left, &mut rng)?;
                        tracing::debug!(
                            "rl: run {run} episode {} step {step}: exploration plan {:?} worth {value:.2}",
                            ep + 1,
                            plan.iter().map(|&a| task.actions[a].name.as_str()).collect::<Vec<_>>()
                        );
                        explore = plan.first().copied();
                    }
                    if explore.is_none() {
                        if cfg.give_up > 0 && lost_before >= cfg.give_up {
                            tracing::debug!(
                                "rl: run {run} episode {}: no plan {lost_before} steps in a row; the agent gives up",
                                ep + 1
                            );
                            agent.dead_end(&mut e, &s, steps_left, &mut rng)?;
                            break;
                        }
                        lost = lost_before + 1;
                    }
                    e.exploratory += 1;
                    choice = Some(explore.unwrap_or_else(|| {
                        legal[rng.random_range(0..legal.len() as u64) as usize]
                    }));
                }
            }
            if ask {
                // An excuse gives guidance and, for REX-D, maybe a rule
                // alternative to try before asking.
                let mut guidance: Vec<Guidance> = Vec::new();
                let mut missing: Option<Lit> = None;
                if cfg.excuses {
                    if let Some((x, g)) = agent.excuse(&s, steps_left, &mut rng)? {
                        if matches!(g, Guidance::Requires { .. }) {
                            if let Some(plan) =
                                agent.try_alternative(&s, x.literal, steps_left, &mut rng)?
                            {
                                e.alternatives += 1;
                                choice = plan.first().copied();
                            }
                        }
                        missing = Some(x.literal);
                        guidance.push(g);
                    }
                }
                // Subgoals: do what can be done without the missing
                // literal, and ask only then.
                if let Some(l) = missing.filter(|_| choice.is_none() && no_plan && cfg.subgoals) {
                    if let Some((a, sub)) = agent.toward_subgoal(&s, l, steps_left)? {
                        tracing::debug!(
                            "rl: run {run} episode {}: toward the subgoal {:?} with {}",
                            ep + 1,
                            sub.iter()
                                .map(|&l| excuse::literal_text(agent.model().expect("built"), l))
                                .collect::<Vec<_>>(),
                            task.actions[a].name
                        );
                        e.subgoal_actions += 1;
                        choice = Some(a);
                    }
                }
                if choice.is_none() {
                    e.demonstrations += 1;
                    e.guidance.extend(guidance.iter().map(|g| g.to_string()));
                    let req = Request {
                        state: &s,
                        steps_left,
                        guidance: &guidance,
                    };
                    match teacher.demonstrate(&mut sim, &req, &mut rng) {
                        Answer::Act(a) => choice = Some(a),
                        Answer::DeadEnd => {
                            tracing::debug!(
                                "rl: run {run} episode {}: the teacher signals a dead end",
                                ep + 1
                            );
                            agent.dead_end(&mut e, &s, steps_left, &mut rng)?;
                            break;
                        }
                        Answer::Nothing => {
                            // Doing nothing, as the teacher shows.
                            let x = agent.v.codec.step(&mut sim, &s, &task.noop(), &mut rng)?;
                            e.reward += x.reward.unwrap_or(0.0);
                            e.actions += 1;
                            let same = sim.next == s;
                            s = sim.next.clone();
                            agent.exps.push(x);
                            if same {
                                tracing::debug!(
                                    "rl: run {run} episode {}: the teacher shows a dead end",
                                    ep + 1
                                );
                                agent.dead_end(&mut e, &s, steps_left, &mut rng)?;
                                break;
                            }
                            continue;
                        }
                    }
                }
            }
            let Some(a) = choice else {
                break; // the agent stops
            };
            // An action whose preconditions do not hold fails: the world
            // refuses it and goes on as if nothing was done, and the agent
            // is told so.
            let mut v = task.noop();
            if legal.contains(&a) {
                v[a] = 1.0;
            }
            let mut x = agent.v.codec.step(&mut sim, &s, &v, &mut rng)?;
            x.action = task.actions[a].name.clone();
            x.refused = !legal.contains(&a);
            if x.refused {
                agent.refuse(&s, a);
                e.refused += 1;
            }
            e.reward += x.reward.unwrap_or(0.0);
            e.actions += 1;
            s = sim.next.clone();
            agent.exps.push(x);
        }
        e.success = at_goal(&mut sim, goal, &s);
        e.dangerous = agent
            .dangerous
            .iter()
            .map(|(&(v, x), &d)| {
                let n = &task.state[v].name;
                (if x { n.clone() } else { format!("-{n}") }, d)
            })
            .collect();
        tracing::debug!(
            "rl: run {run} episode {} ends; rules (counts {:?}, default {:?}):\n{}",
            ep + 1,
            agent.count.per_rule,
            agent.count.default_per_action,
            relplan_front::ndr::print(&agent.rules)
        );
        out.push(e);
    }
    Ok(RunResult {
        episodes: out,
        experiences: agent.exps,
        rules: agent.rules,
        rddl: agent.thesis.map(|m| m.rddl),
    })
}

/// The plan a choice of doing nothing first only defers, if it does: V-MIN
/// reads an empty plan worth V_min as "stop here", but when waiting is
/// worth more than never acting, it is a plan to act later. In the agent's
/// model waiting changes nothing, so waiting and then acting is worth more
/// than acting now only by where the horizon cuts the plan (a break that
/// costs a step after the carry falls past it): the agent acts now, with
/// the best action, if that too beats never acting.
fn deferred(c: &vi::Choice) -> Option<(usize, f64)> {
    let (a, x) = c.acting?;
    (c.first.is_none() && x > c.idle + 1e-9 && c.value > c.idle + 1e-9).then_some((a, x))
}

/// The goal holds in `s`: its marker is set, or is set next whatever
/// happens (our domains set `goal-reward-received` one step after the goal
/// holds; the world tells the agent it has arrived).
fn at_goal(sim: &mut Simulator, goal: Option<usize>, s: &[f64]) -> bool {
    let Some(g) = goal else {
        return false;
    };
    s[g] != 0.0
        || sim
            .outcomes(s, &sim.task.noop(), 4096)
            .is_some_and(|os| !os.is_empty() && os.iter().all(|o| o.next[g] != 0.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A Triangle Tireworld instance of the bundled domain.
    fn tireworld(instance: &str) -> GroundTask {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        relplan_task::load::load(&[root.join("domains/triangle-tireworld")], Some(instance))
            .unwrap_or_else(|e| panic!("{}", e.message()))
    }

    /// Rules from their text, parsed and checked.
    fn rules_from(text: &str) -> relplan_front::ndr::RuleFile {
        let mut diags = relplan_front::diag::Diagnostics::new();
        let f = relplan_front::ndr::parse_file(relplan_front::source::FileId(0), text, &mut diags);
        relplan_front::ndr::check::check(&f, &mut diags);
        assert!(!diags.has_errors(), "{:?}", diags.items);
        f
    }

    /// A refusal is learned at once: the agent relearns, and the rule it
    /// learns says the action does nothing there, known after the one
    /// refusal, also for the action's other arguments in that state.
    /// Without the relearn, the default rule (no change even odds) would
    /// cover the refusal once, and load-tire(l-1-2) would be unknown.
    #[test]
    fn a_refusal_is_learned_before_the_agent_acts_again() {
        let task = tireworld("triangle_tireworld_vmin_1");
        let cfg = Config {
            algo: Algo::VMin,
            zeta: 3,
            ..Default::default()
        };
        let mut agent = Agent::new(&task, &cfg).unwrap();
        let mut sim = Simulator::new(&task);
        let mut rng = relplan_task::sim::rng(1);
        let act = |name: &str| task.actions.iter().position(|a| a.name == name).unwrap();
        // A move that works, then a load where no spare lies (refused).
        let s = task.init.clone();
        let mut v = task.noop();
        v[act("move-car(l-1-1, l-1-2)")] = 1.0;
        let x = agent.v.codec.step(&mut sim, &s, &v, &mut rng).unwrap();
        agent.exps.push(x);
        agent.relearn().unwrap();
        let s = sim.next.clone();
        let legal: Vec<usize> = experience::legal_actions(&mut sim, &s)
            .into_iter()
            .flatten()
            .collect();
        let load = act("load-tire(l-1-2)");
        assert!(!legal.contains(&load));
        let mut x = agent
            .v
            .codec
            .step(&mut sim, &s, &task.noop(), &mut rng)
            .unwrap();
        x.action = task.actions[load].name.clone();
        x.refused = true;
        agent.refuse(&s, load);
        agent.exps.push(x);
        agent.relearn().unwrap();
        assert_eq!(agent.learned_on, 2, "relearned on the refusal");
        let ns = nstate(&agent.v.codec.literals(&s));
        assert!(agent.k(&ns, load) >= 3, "k = {}", agent.k(&ns, load));
        assert_eq!(agent.refused_at(&s), vec![load]);
        assert!(agent.refused_at(&task.init).is_empty());
        let other = act("load-tire(l-1-1)");
        assert!(agent.k(&ns, other) >= 3, "k = {}", agent.k(&ns, other));
    }

    /// E³'s planned exploration. The agent believes every move flattens
    /// the tire and changing it does nothing (both known), so the goal, two
    /// moves away, is out of reach: no plan. It has never loaded a spare,
    /// so that rule is unknown, and a spare lies one move away at l-2-1 (none
    /// at l-1-2): the exploration plan drives there and loads it. Where
    /// the agent is, every action is known (the default rule too).
    #[test]
    fn rex_plans_its_way_to_a_rule_it_does_not_know() {
        let task = tireworld("triangle_tireworld_1");
        let cfg = Config {
            algo: Algo::Rex,
            horizon: 6,
            ..Default::default()
        };
        let mut agent = Agent::new(&task, &cfg).unwrap();
        let rules = rules_from(
            "ACTION:\n  default()\nCONTEXT:\n  --\nOUTCOMES:\n  1.0 <no-change>\n\n\
             ACTION:\n  move-car(X Y)\nCONTEXT:\n  vehicle-at(X) ROAD(X Y) not-flattire()\nOUTCOMES:\n  1.0 -vehicle-at(X) vehicle-at(Y) -not-flattire()\n\n\
             ACTION:\n  load-tire(X)\nCONTEXT:\n  vehicle-at(X) spare-in(X)\nOUTCOMES:\n  1.0 -spare-in(X) has-spare()\n\n\
             ACTION:\n  change-tire()\nCONTEXT:\n  --\nOUTCOMES:\n  1.0 <no-change>\n",
        );
        let start: Vec<String> = agent.v.codec.literals(&task.init);
        let x = |action: &str, next: Option<Vec<String>>| Experience {
            state: start.clone(),
            action: action.into(),
            next: next.unwrap_or_else(|| start.clone()),
            reward: Some(-1.0),
            refused: false,
        };
        let mut moved = start.clone();
        moved.retain(|l| l != "vehicle-at(l-1-1)" && l != "not-flattire");
        moved.push("vehicle-at(l-1-2)".into());
        for _ in 0..2 {
            agent
                .exps
                .push(x("move-car(l-1-1, l-1-2)", Some(moved.clone())));
            agent.exps.push(x("change-tire", None));
            // No road, no spare: the default rule, where the agent is.
            agent.exps.push(x("move-car(l-1-1, l-1-3)", None));
            agent.exps.push(x("load-tire(l-1-1)", None));
        }
        agent.counted = agent.exps.len();
        agent.set_rules(rules);
        let act = |name: &str| task.actions.iter().position(|a| a.name == name).unwrap();
        let ns = nstate(&agent.v.codec.literals(&task.init));
        for a in 0..task.actions.len() {
            assert!(
                agent.k(&ns, a) >= 2,
                "{} known {}",
                task.actions[a].name,
                agent.k(&ns, a)
            );
        }
        let mut rng = relplan_task::sim::rng(1);
        let b = agent.model().unwrap().belief_of(&task.init);
        let (plan, _, _) = agent.plan(&b, 40, &[], &mut rng).unwrap();
        assert!(plan.is_empty(), "a plan to the goal: {plan:?}");
        let (plan, value) = agent.exploration_plan(&b, 40, &mut rng).unwrap();
        let names: Vec<&str> = plan
            .iter()
            .map(|&a| task.actions[a].name.as_str())
            .collect();
        // Value iteration gives the first step of its policy.
        assert_eq!(
            plan.first(),
            Some(&act("move-car(l-1-1, l-2-1)")),
            "{names:?}"
        );
        // R_max one step on; every step away from the goal costs 1, the
        // horizon's 6 and one of doing nothing after it (γ = 1).
        assert!((value - (cfg.rmax - 7.0)).abs() < 1e-6, "{value}");
        // The bonus is gone again: still no plan to the goal.
        assert!(!agent.optimistic);
        let (plan, _, _) = agent.plan(&b, 40, &[], &mut rng).unwrap();
        assert!(plan.is_empty(), "{plan:?}");
    }

    /// A refused experience counts ζ times toward a rule that says the
    /// action does nothing, once otherwise.
    #[test]
    fn a_refusal_settles_a_rule_that_does_nothing() {
        let rules = rules_from(
            "ACTION:\n  load-tire(X)\nCONTEXT:\n  vehicle-at(X) spare-in(X)\nOUTCOMES:\n  1.0 -spare-in(X) has-spare()\n\n\
             ACTION:\n  load-tire(X)\nCONTEXT:\n  -spare-in(X)\nOUTCOMES:\n  1.0 <no-change>\n",
        );
        let nothing = (0..rules.rules.len())
            .find(|&i| does_nothing(&rules.rules[i]))
            .unwrap();
        let changes = (0..rules.rules.len())
            .find(|&i| !does_nothing(&rules.rules[i]) && !rules.rules[i].context.is_empty())
            .unwrap();
        let x = |state: &[&str], refused: bool| Experience {
            state: state.iter().map(|s| s.to_string()).collect(),
            action: "load-tire(l-1-1)".into(),
            next: state.iter().map(|s| s.to_string()).collect(),
            reward: None,
            refused,
        };
        let objects = vec!["l-1-1".to_string()];
        // A refusal where the rule says nothing happens: known at once.
        let c = Counts::new(&rules, &[x(&["vehicle-at(l-1-1)"], true)], &objects, 3);
        assert_eq!(c.per_rule.get(&nothing), Some(&3));
        // The same experience, not refused: once.
        let c = Counts::new(&rules, &[x(&["vehicle-at(l-1-1)"], false)], &objects, 3);
        assert_eq!(c.per_rule.get(&nothing), Some(&1));
        // A refusal where the rule says the action changes something: once
        // (the rule is wrong there; it stays to be learned).
        let c = Counts::new(
            &rules,
            &[x(&["vehicle-at(l-1-1)", "spare-in(l-1-1)"], true)],
            &objects,
            3,
        );
        assert_eq!(c.per_rule.get(&changes), Some(&1));
    }

    /// Where the agent is, a default part (no learned rule covers the
    /// step, or an object's) counts as what it has seen of it; away from
    /// it, only the parts learned rules give count.
    #[test]
    fn away_from_the_agent_only_learned_rules_count() {
        let mut c = Counts::default();
        c.per_rule.insert(1, 5);
        c.per_rule.insert(2, 2);
        c.each_default_per_action.insert("carry".into(), 1);
        let own_and_each = [Part::Rule(1), Part::EachDefault];
        assert_eq!(c.get(&own_and_each, "carry"), 1);
        assert_eq!(c.get_rules(&own_and_each, "carry"), 5);
        assert_eq!(c.get(&[Part::Rule(1), Part::Rule(2)], "carry"), 2);
        assert_eq!(c.get_rules(&[Part::Rule(1), Part::Rule(2)], "carry"), 2);
        assert_eq!(c.get(&[Part::Default], "carry"), 0);
        assert_eq!(c.get_rules(&[Part::Default], "carry"), usize::MAX);
    }

    /// Waiting that is worth more than never acting defers a plan (V-MIN
    /// then acts, if acting too beats never acting); waiting worth no more
    /// than never acting (a dead end) does not, nor does acting worth no
    /// more than never acting.
    #[test]
    fn waiting_that_only_defers_a_plan_is_not_a_stop() {
        let c = |first, value, acting, idle| vi::Choice {
            first,
            value,
            nothing: value,
            acting,
            idle,
        };
        assert_eq!(deferred(&c(None, 2.5, Some((3, 2.5)), 0.0)), Some((3, 2.5)));
        // Waiting to carry worth more than carrying now (table clearing's
        // break past the horizon): carry now.
        assert_eq!(
            deferred(&c(None, 2.521, Some((3, 2.514)), 0.0)),
            Some((3, 2.514))
        );
        assert_eq!(deferred(&c(None, 2.5, Some((3, -1.0)), 0.0)), None);
        assert_eq!(deferred(&c(None, -15.0, Some((3, -15.0)), -15.0)), None);
        assert_eq!(deferred(&c(Some(1), 2.5, Some((1, 2.5)), 0.0)), None);
        assert_eq!(deferred(&c(None, 2.5, None, 0.0)), None);
    }
}
