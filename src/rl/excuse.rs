//! Planning excuses (thesis §2.1.7, algorithms.md §7) on a learned rule
//! model: when the planner finds no plan, which one change to the state
//! would let it find one, and what the agent tells the teacher from that.
//!
//! - The causal graph (CG) of the learned rules (petgraph): an arc from a
//!   predicate read in a rule's context to a predicate its outcomes
//!   change. Outcomes below [`LOW_PROB`] are dropped first.
//! - Candidates: literals some ground rule's context needs that the
//!   current state lacks, and that the rules cannot reach from the state
//!   (a relaxed fixpoint over the ground rules: every literal the
//!   reachable rules' effects give) or whose predicate lies on a CG cycle.
//!   The unreachable ones come first.
//! - Each candidate is tested with the planner from the changed state; the
//!   excuse is the candidate with the best plan (the caller tests them,
//!   with whichever planner it uses).
//!
//! One-literal excuses only, as in the thesis's experiments.

use crate::plan::prada::{BeliefModel, RuleModel};
use petgraph::graphmap::DiGraphMap;
use std::collections::BTreeSet;

/// Outcomes less likely than this are ignored when building the graphs.
pub const LOW_PROB: f64 = 0.1;

/// A belief-variable literal: (variable, value).
pub type Lit = (usize, bool);

/// What the agent tells the teacher when it asks for help.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
pub enum Guidance {
    /// The rule of `action` requires `literal` (maybe a wrong precondition).
    Requires { action: String, literal: String },
    /// No rule gives `literal` (a missing effect).
    Obtain { literal: String },
}

impl Guidance {
    /// The literal the agent is missing (`-atom` when it should be false).
    pub fn literal(&self) -> String {
        match self {
            Guidance::Requires { literal, .. } | Guidance::Obtain { literal } => literal.clone(),
        }
    }
}

fn shown(literal: &str) -> String {
    match literal.strip_prefix('-') {
        Some(atom) => format!("not {}", with_parens(atom)),
        None => with_parens(literal),
    }
}

fn with_parens(atom: &str) -> String {
    if atom.ends_with(')') {
        atom.to_string()
    } else {
        format!("{atom}()")
    }
}

impl std::fmt::Display for Guidance {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Guidance::Requires { action, literal } => {
                write!(
                    f,
                    "I want to {}, but this requires {}",
                    with_parens(action),
                    shown(literal)
                )
            }
            Guidance::Obtain { literal } => match literal.strip_prefix('-') {
                Some(atom) => write!(f, "I don't know how to remove {}", with_parens(atom)),
                None => write!(f, "I don't know how to obtain {}", with_parens(literal)),
            },
        }
    }
}

/// An excuse: the literal, the plan it allows (model actions) and that
/// plan's value.
#[derive(Clone, Debug)]
pub struct Excuse {
    pub literal: Lit,
    pub plan: Vec<usize>,
    pub value: f64,
}

fn pred(name: &str) -> String {
    name.split('(').next().unwrap_or(name).to_string()
}

/// The literal as text: `vehicle-at(l-1-1)` or `-not-flattire`.
pub fn literal_text(model: &RuleModel, l: Lit) -> String {
    let n = model.var_name(l.0);
    if l.1 {
        n
    } else {
        format!("-{n}")
    }
}

/// A ground rule's effects that are likely enough.
fn effects(g: &crate::plan::prada::GroundRule) -> impl Iterator<Item = Lit> + '_ {
    g.impacts.iter().flat_map(|&(v, on, off)| {
        let mut out = Vec::new();
        if on >= LOW_PROB {
            out.push((v, true));
        }
        if off >= LOW_PROB {
            out.push((v, false));
        }
        out
    })
}

/// The causal graph of the learned rules over predicate names.
pub fn causal_graph(model: &RuleModel) -> (Vec<String>, DiGraphMap<usize, ()>) {
    let mut names: Vec<String> = Vec::new();
    let id = |n: String, names: &mut Vec<String>| match names.iter().position(|m| *m == n) {
        Some(i) => i,
        None => {
            names.push(n);
            names.len() - 1
        }
    };
    let mut g = DiGraphMap::new();
    for r in model.ground_rules() {
        let heads: Vec<usize> = effects(r)
            .map(|l| id(pred(&model.var_name(l.0)), &mut names))
            .collect();
        for &(v, _) in &r.context {
            let u = id(pred(&model.var_name(v)), &mut names);
            for &h in &heads {
                g.add_edge(u, h, ());
            }
        }
    }
    (names, g)
}

/// The literals reachable from `belief` (a point state) under the
/// delete relaxation of the ground rules.
pub fn reachable(model: &RuleModel, belief: &[f64]) -> BTreeSet<Lit> {
    let mut reach: BTreeSet<Lit> = belief
        .iter()
        .enumerate()
        .map(|(v, &x)| (v, x >= 0.5))
        .collect();
    loop {
        let before = reach.len();
        for r in model.ground_rules() {
            if r.context.iter().all(|l| reach.contains(l)) {
                for e in effects(r) {
                    reach.insert(e);
                }
            }
        }
        if reach.len() == before {
            return reach;
        }
    }
}

/// The candidate literals, best first (see the module's doc), at most
/// `limit`.
pub fn candidates(model: &RuleModel, belief: &[f64], limit: usize) -> Vec<Lit> {
    let reach = reachable(model, belief);
    let (names, cg) = causal_graph(model);
    let on_cycle: BTreeSet<usize> = petgraph::algo::tarjan_scc(&cg)
        .into_iter()
        .filter(|c| c.len() > 1 || cg.contains_edge(c[0], c[0]))
        .flatten()
        .collect();
    let cyclic = |v: usize| {
        let p = pred(&model.var_name(v));
        names
            .iter()
            .position(|n| *n == p)
            .is_some_and(|i| on_cycle.contains(&i))
    };
    let mut unreachable: Vec<Lit> = Vec::new();
    let mut cycle: Vec<Lit> = Vec::new();
    let mut seen: BTreeSet<Lit> = BTreeSet::new();
    for r in model.ground_rules() {
        for &l in &r.context {
            let holds = (belief[l.0] >= 0.5) == l.1;
            if holds || !seen.insert(l) {
                continue;
            }
            if !reach.contains(&l) {
                unreachable.push(l);
            } else if cyclic(l.0) {
                cycle.push(l);
            }
        }
    }
    unreachable.extend(cycle);
    unreachable.truncate(limit);
    unreachable
}

/// The guidance of an excuse: "r requires l" when a rule of a planned
/// action needs the literal in the changed state (the first such action
/// of the plan), "I don't know how to obtain l" otherwise.
pub fn guidance(model: &mut RuleModel, belief: &[f64], e: &Excuse) -> Result<Guidance, String> {
    let mut b = belief.to_vec();
    b[e.literal.0] = e.literal.1 as u8 as f64;
    model.set_start(&b)?;
    let literal = literal_text(model, e.literal);
    for &a in &e.plan {
        let needs = model
            .ground_rules()
            .iter()
            .any(|g| g.action == a && g.context.contains(&e.literal));
        if needs {
            return Ok(Guidance::Requires {
                action: model.action_name(a),
                literal,
            });
        }
        model.advance(Some(a))?;
    }
    Ok(Guidance::Obtain { literal })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn guidance_reads_as_the_thesis_writes_it() {
        let g = Guidance::Requires {
            action: "pick-up(b1)".into(),
            literal: "on-table(b1)".into(),
        };
        assert_eq!(
            g.to_string(),
            "I want to pick-up(b1), but this requires on-table(b1)"
        );
        let g = Guidance::Obtain {
            literal: "-flat-tire".into(),
        };
        assert_eq!(g.to_string(), "I don't know how to remove flat-tire()");
        let g = Guidance::Obtain {
            literal: "has-spare".into(),
        };
        assert_eq!(g.to_string(), "I don't know how to obtain has-spare()");
        assert_eq!(g.literal(), "has-spare");
    }
}
