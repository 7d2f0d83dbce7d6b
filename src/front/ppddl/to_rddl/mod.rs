//! PPDDL to RDDL, lifted: types stay types, predicates become boolean
//! state fluents (non-fluents when no action changes them), actions become
//! boolean action fluents with their parameters, at most one per step.
//!
//! What RDDL lacks is expressed with helper fluents (ARCHITECTURE.md):
//! - a `probabilistic` block picks one outcome, so the effects of an outcome
//!   are correlated: each block is an interm fluent `<action>__p<k>`, over
//!   the `forall` variables around it, drawn from `Discrete` over the enum
//!   `outcome` (`@none` for the remaining mass); every effect in outcome `i`
//!   is conditioned on the draw being `@o<i>`. Blocks are not parameterised
//!   by the action's parameters: one ground action runs per step, so the
//!   groundings of an action can share a draw.
//! - the goal ends the episode and pays the goal reward once: the state
//!   fluent `goal-reached` turns true on the transition into a goal state;
//!   that transition's reward includes the goal reward (the reward reads
//!   the goal on the next state, primed), and from then on nothing changes
//!   and rewards are 0.
//! - PPDDL applies deletes before adds (an atom both added and deleted ends
//!   true): a cpf tests the adds first.
//!
//! Doing nothing (every action false) is legal in the translation, as in
//! any RDDL instance; PPDDL has no such action, so a planner that never
//! chooses it sees exactly PPDDL's problem.

use super::ast::*;
use super::check::ProblemModel;
use crate::source::Span;
use std::collections::{HashMap, HashSet};

mod analyse;
mod emit;
mod formula;
mod names;
mod types;

use names::Names;
use types::{narrowed_types, single_type};

/// Options of the translation.
#[derive(Clone, Debug)]
pub struct Options {
    /// Horizon of the RDDL instance when the problem names none.
    pub horizon: u64,
    /// Goal reward when the problem gives none and its metric is the
    /// probability of reaching the goal (no metric, or `goal-achieved`).
    pub default_goal_reward: f64,
    /// The RDDL domain's name (default: the PPDDL domain's).
    pub domain_name: Option<String>,
}

impl Default for Options {
    fn default() -> Options {
        Options {
            horizon: 100,
            default_goal_reward: 1.0,
            domain_name: None,
        }
    }
}

/// Why a problem cannot be translated, with the place in the PPDDL text.
#[derive(Clone, Debug, thiserror::Error)]
#[error("{message}")]
pub struct Unsupported {
    pub span: Span,
    pub message: String,
    pub help: String,
}

/// A translated problem: the RDDL text (domain, non-fluents, instance)
/// and how PPDDL names map to RDDL ones.
#[derive(Clone, Debug)]
pub struct Translation {
    pub domain_name: String,
    pub instance_name: String,
    pub domain_text: String,
    pub instance_text: String,
    /// PPDDL predicate → RDDL fluent name.
    pub predicates: HashMap<String, String>,
    /// PPDDL action → RDDL action fluent name.
    pub actions: HashMap<String, String>,
    /// The interm fluents that draw outcomes: name, the PPDDL action it
    /// belongs to, and the probabilities of `@o1`, `@o2`, ... (`@none` has
    /// the rest).
    pub outcome_fluents: Vec<(String, String, Vec<f64>)>,
    /// The `goal-reached` fluent, when the problem has a goal.
    pub goal_fluent: Option<String>,
    pub goal_reward: f64,
}

impl Translation {
    /// Domain and instance in one text.
    pub fn text(&self) -> String {
        format!("{}\n{}", self.domain_text, self.instance_text)
    }
}

/// A condition of an effect: a `when` formula (with the scope it was
/// written in) or a draw of an outcome block.
#[derive(Clone)]
enum Cond {
    Gd(Gd),
    Draw(usize, usize),
}

/// An add or delete of a predicate, or a reward change, with the variables
/// bound around it (action parameters first, then `forall` variables) and
/// the conditions on the path to it.
struct Occurrence {
    action: usize,
    atom: Option<(usize, Vec<Term>, bool)>,
    amount: f64,
    vars: Vec<(String, usize)>,
    conds: Vec<Cond>,
}

#[derive(Clone, Copy)]
enum Aggregate {
    Exists,
    Sum,
}

/// One conjunct of an effect's condition, with the quantified variables it
/// reads.
struct Conj {
    text: String,
    vars: HashSet<String>,
    kind: ConjKind,
}

enum ConjKind {
    /// The action fluent itself.
    Action,
    /// `~(?x == t)`, `?x` the only variable read.
    NotEq(String, String),
    Other,
}

/// Actions with at least this many groundings get an `<action>__any`
/// interm fluent when effects need "some grounding runs".
const ANY_ACTION_MIN: usize = 32;

struct Block {
    name: String,
    action: usize,
    /// The `forall` variables around the block.
    vars: Vec<(String, usize)>,
    probs: Vec<f64>,
}

struct Tr<'m> {
    m: &'m ProblemModel,
    /// Parameter types of each predicate, narrowed to what its uses need.
    ptypes: Vec<Vec<usize>>,
    type_names: Vec<String>,
    pred_names: Vec<String>,
    action_names: Vec<String>,
    dynamic: Vec<bool>,
    occurrences: Vec<Occurrence>,
    blocks: Vec<Block>,
    names: Names,
    /// `<action>__any` fluents made so far, by action.
    any: std::collections::BTreeMap<usize, String>,
}

fn unsupported(span: Span, message: impl Into<String>, help: impl Into<String>) -> Unsupported {
    Unsupported {
        span,
        message: message.into(),
        help: help.into(),
    }
}

fn real(x: f64) -> String {
    let s = format!("{x:?}");
    if s.contains('.') || s.contains('e') || s.contains("inf") || s.contains("NaN") {
        s
    } else {
        format!("{s}.0")
    }
}

/// Translates one checked problem.
pub fn translate(m: &ProblemModel, opts: &Options) -> Result<Translation, Unsupported> {
    let mut names = Names {
        used: HashSet::new(),
    };
    // Types: `obj` is PPDDL's `object`, the root of every other type.
    for ps in &m.types.parents {
        if ps.len() > 1 {
            return Err(unsupported(
                m.domain.span,
                "a type with several supertypes (through `either`) has no RDDL counterpart",
                "give every type one supertype",
            ));
        }
    }
    let type_names: Vec<String> = m
        .types
        .names
        .iter()
        .enumerate()
        .map(|(i, n)| {
            if i == 0 {
                "obj".to_string()
            } else {
                names.fresh(n)
            }
        })
        .collect();
    let pred_names: Vec<String> = m.preds.iter().map(|p| names.fresh(&p.name)).collect();
    let action_names: Vec<String> = m
        .domain
        .actions
        .iter()
        .map(|a| names.fresh(&a.name.name))
        .collect();
    for p in &m.preds {
        if p.params.iter().any(|s| s.len() != 1) {
            return Err(unsupported(
                p.span,
                format!("predicate `{}` has a parameter of an `(either ...)` type, which RDDL cannot express", p.name),
                "give the parameter a single type",
            ));
        }
    }
    let ptypes = narrowed_types(m);
    let mut tr = Tr {
        m,
        ptypes,
        type_names,
        pred_names,
        action_names,
        dynamic: vec![false; m.preds.len()],
        occurrences: Vec::new(),
        blocks: Vec::new(),
        names,
        any: Default::default(),
    };
    for (ai, a) in m.domain.actions.iter().enumerate() {
        let mut vars = Vec::new();
        for g in a.param_groups() {
            let t = single_type(m, g, a.span)?;
            for v in &g.names {
                vars.push((v.name.clone(), t));
            }
        }
        let nparams = vars.len();
        if let Some(Some(e)) = &a.effect {
            let mut conds = Vec::new();
            tr.collect(ai, e, &mut vars, nparams, &mut conds)?;
        }
    }
    for o in &tr.occurrences {
        if let Some((p, _, _)) = &o.atom {
            tr.dynamic[*p] = true;
        }
    }
    tr.emit(opts)
}
