//! PRADA and A-PRADA (Lang & Toussaint 2010), the planner of Martínez
//! (2016) chapter 3, as `../shared/design/algorithms.md` §2 specifies them
//! from libPRADA.
//!
//! PRADA samples whole action sequences and scores each by approximate
//! inference: a *belief* gives every ground boolean fluent its probability
//! of being true, the fluents taken as independent, and each sampled action
//! moves the belief forward. The best-scoring sequence is the plan.
//!
//! One planner, two models behind [`BeliefModel`]:
//! - [`RuleModel`]: NDR rules (with their noise outcome, read as no change)
//!   grounded over the task's objects, with PRADA's update: the probability
//!   that a rule is the unique covering one, `u_r = φ_r Π (1 − φ_r')`, and
//!   `P'(v) = P(v) + Σ_r u_r (I_r(v) − (I_r(v) + I_r(¬v)) P(v))`.
//! - [`DbnModel`]: the grounded DBN of an RDDL or PPDDL task, through the
//!   factored frontier of [`Frontier`](relplan_task::sim::belief::Frontier).
//!
//! A plan's value is `Σ_t γ^t r_t` over the horizon, `r_t` the expected
//! reward of step t: the task's reward over the belief (each term's
//! expectation), or, with a goal, the probability of the goal's literal
//! list after the step (libPRADA's literal-list reward, counted on arrival
//! as RDDL counts a goal read primed). A sequence that ends early is
//! padded with doing nothing, so a short plan does not escape the costs of
//! the steps it leaves out.
//!
//! Invariants: a plan is a function of the model, the belief, the
//! parameters and the generator's state (no time limit); every action in
//! a plan is a single task action; "no plan" (do nothing) when no sample
//! beats doing nothing by the threshold.

//!
//! The parts: [`model`] (the [`BeliefModel`] both models implement),
//! [`rules`] (NDR rules grounded over a task's objects, their belief update,
//! and what the learning agent sets on them), [`dbn`] (a task's DBN),
//! [`search`] (PRADA, A-PRADA and a plan's value), [`policy`] (replanning as
//! a [`relplan_task::sim::policy::Policy`]).

pub mod dbn;
pub mod model;
pub mod policy;
pub mod rules;
pub mod search;

pub use dbn::DbnModel;
pub use model::{BeliefModel, Lit};
pub use policy::PradaPolicy;
pub use rules::{GroundRule, RuleModel};
pub use search::{a_prada, evaluate, prada, shorten, Plan};

use relplan_front::ndr::RuleFile;
use relplan_task::sim::belief::BeliefError;
use std::sync::Arc;

/// Why PRADA cannot plan on a model, or a belief cannot move.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PradaError {
    /// A belief whose length is not the model's number of variables.
    #[error("a belief of {got} variables for a model of {want}")]
    BeliefSize { got: usize, want: usize },
    /// A goal literal names what is not a fluent (for the rule model) or
    /// not a state fluent (for the DBN model) of the task.
    #[error("the goal names `{name}`, which is not a {what}")]
    GoalName { name: String, what: &'static str },
    /// The DBN's belief update failed.
    #[error("{0}")]
    Belief(#[from] BeliefError),
}

/// libPRADA's cut: a rule context's running probability below this counts
/// as zero, and so does a rule's probability of being the unique cover.
pub const RULE_MIN_PROB: f64 = 0.03;

/// PRADA's parameters; the defaults are the thesis's (γ = 0.95, 10⁴
/// samples).
#[derive(Clone, Debug, serde::Serialize)]
pub struct Params {
    pub samples: usize,
    /// Plan length (clamped to the steps left); `None`: 10.
    pub horizon: Option<usize>,
    pub discount: f64,
    /// How much a sample must beat doing nothing by to count as a plan.
    pub threshold: f64,
    /// Actions of a plan executed before replanning (thesis §3.4.2: 1, 2
    /// or 3).
    pub replan_every: usize,
    /// A-PRADA's rounds of plan-then-shorten (0: plain PRADA).
    pub refine_rounds: usize,
    /// The NDR rules to plan with; `None`: the task's DBN.
    #[serde(skip)]
    pub rules: Option<Arc<RuleFile>>,
    /// Where the rules were read from, for reports.
    pub rules_path: Option<String>,
    /// Plan for this goal instead of the task's reward.
    pub goal: Option<Vec<GoalLiteral>>,
    /// Value the state a sequence ends in by one more step of doing
    /// nothing, for when the episode goes on after the horizon: a reward
    /// that reads the state (the goal's, a break's) charges an action's
    /// consequences a step later, and without this an action on the
    /// horizon's last step is valued without them.
    pub settle: bool,
}

impl Default for Params {
    fn default() -> Params {
        Params {
            samples: 10_000,
            horizon: None,
            discount: 0.95,
            threshold: 1e-3,
            replan_every: 1,
            refine_rounds: 0,
            rules: None,
            rules_path: None,
            goal: None,
            settle: false,
        }
    }
}

/// A goal literal: (positive, predicate, arguments).
pub type GoalLiteral = (bool, String, Vec<String>);

/// Parses a goal written as NDR literals: `-dirty(area1) -dirty(area2)`,
/// `on(b1 b2)`, arguments separated by spaces or commas.
pub fn parse_goal(text: &str) -> Result<Vec<GoalLiteral>, GoalError> {
    let mut out = Vec::new();
    let mut rest = text.trim();
    while !rest.is_empty() {
        let (pos, r) = match rest.strip_prefix('-') {
            Some(r) => (false, r),
            None => (true, rest),
        };
        let end = r
            .find(|c: char| c == '(' || c.is_whitespace())
            .unwrap_or(r.len());
        let name = &r[..end];
        if name.is_empty()
            || !name
                .chars()
                .all(|c| c.is_alphanumeric() || c == '_' || c == '-')
        {
            return Err(GoalError::NotALiteral(rest.to_string()));
        }
        let mut r = &r[end..];
        let mut args = Vec::new();
        if let Some(inner) = r.strip_prefix('(') {
            let close = inner
                .find(')')
                .ok_or_else(|| GoalError::Unclosed(name.to_string()))?;
            args = inner[..close]
                .split(|c: char| c == ',' || c.is_whitespace())
                .filter(|a| !a.is_empty())
                .map(String::from)
                .collect();
            r = &inner[close + 1..];
        }
        out.push((pos, name.to_string(), args));
        rest = r.trim_start();
    }
    if out.is_empty() {
        return Err(GoalError::Empty);
    }
    Ok(out)
}

/// Why a goal's text does not parse.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum GoalError {
    #[error("expected a literal such as `-dirty(area1)`, found `{0}`")]
    NotALiteral(String),
    #[error("`{0}(` is not closed: expected `)`")]
    Unclosed(String),
    #[error("the goal has no literal")]
    Empty,
}
