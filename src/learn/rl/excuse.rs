//! Planning excuses (thesis §2.1.7, algorithms.md §7) on a learned rule
//! model: when the planner finds no plan, which one change to the state
//! would let it find one, and what the agent tells the teacher from that.
//!
//! - The causal graph (CG) of the learned rules (petgraph): an arc from a
//!   predicate read in a rule's context to a predicate its outcomes
//!   change. Outcomes below [`LOW_PROB`] are dropped first.
//! - The domain transition graph G_l of each predicate l (petgraph): its
//!   nodes are ground literals of l, with an arc u → v where a ground rule
//!   whose context holds u gives v, labelled with the rest of that context
//!   (a rule whose context names no literal of l changes v from the
//!   atom's other value, labelled with its whole context).
//! - Candidates: literals some ground rule's context needs that the
//!   current state lacks, and that are unreachable in their G_l from the
//!   state (following only arcs with a label that the rules' relaxed
//!   reach holds: every literal the reachable rules' effects give) or
//!   whose predicate lies on a CG cycle. The unreachable ones come first.
//! - Each candidate is tested with the planner from the changed state; the
//!   excuse is the candidate with the best plan (the caller tests them,
//!   with whichever planner it uses).
//!
//! One-literal excuses only, as in the thesis's experiments.
//!
//! Subgoals (Alg. 4) need the goal as literals: [`goal_literals`] reads
//! them off the task's goal marker (`goal-reward-received`) when its cpf is
//! a conjunction of state literals, and [`subgoal`] replaces the goal
//! literals that depend on the excuse's literal by what the rules need to
//! give them, so the agent can do its part before it asks.

use super::RlError;
use petgraph::graphmap::DiGraphMap;
use relplan_plan::prada::{BeliefModel, GroundRule, RuleModel};
use relplan_task::ground::{GroundTask, Op};
use std::collections::{BTreeMap, BTreeSet, VecDeque};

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
fn effects(g: &relplan_plan::prada::GroundRule) -> impl Iterator<Item = Lit> + '_ {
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

/// A domain transition graph: arcs between ground literals of one
/// predicate, each with the labels (the rest of a rule's context) of the
/// ground rules behind it.
pub type Dtg = DiGraphMap<Lit, Vec<Vec<Lit>>>;

/// The domain transition graph of every predicate the ground rules
/// change, by predicate name (see the module's doc).
pub fn transition_graphs(model: &RuleModel) -> BTreeMap<String, Dtg> {
    let mut out: BTreeMap<String, Dtg> = BTreeMap::new();
    for r in model.ground_rules() {
        for v in effects(r) {
            let p = pred(&model.var_name(v.0));
            let g = out.entry(p.clone()).or_default();
            let mut arc = |u: Lit, label: Vec<Lit>| {
                if let Some(w) = g.edge_weight_mut(u, v) {
                    if !w.contains(&label) {
                        w.push(label);
                    }
                } else {
                    g.add_edge(u, v, vec![label]);
                }
            };
            let mut same = false;
            for (k, &u) in r.context.iter().enumerate() {
                if u != v && pred(&model.var_name(u.0)) == p {
                    same = true;
                    let mut label = r.context.clone();
                    label.remove(k);
                    arc(u, label);
                }
            }
            if !same {
                arc((v.0, !v.1), r.context.clone());
            }
        }
    }
    out
}

/// The literals reachable in their domain transition graphs from
/// `belief` (a point state), along arcs with a label that `relaxed` holds.
pub fn dtg_reach(
    dtgs: &BTreeMap<String, Dtg>,
    belief: &[f64],
    relaxed: &BTreeSet<Lit>,
) -> BTreeSet<Lit> {
    let mut out = BTreeSet::new();
    for g in dtgs.values() {
        let mut queue: VecDeque<Lit> = g
            .nodes()
            .filter(|&(v, val)| belief.get(v).is_some_and(|&x| (x >= 0.5) == val))
            .collect();
        out.extend(queue.iter().copied());
        while let Some(u) = queue.pop_front() {
            for (_, v, labels) in g.edges(u) {
                if !out.contains(&v) && labels.iter().any(|l| l.iter().all(|x| relaxed.contains(x)))
                {
                    out.insert(v);
                    queue.push_back(v);
                }
            }
        }
    }
    out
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
/// `limit`. The goal's literals (if known) are where the fixpoint starts:
/// those that do not hold and that the rules cannot reach come first.
pub fn candidates(model: &RuleModel, belief: &[f64], goal: &[Lit], limit: usize) -> Vec<Lit> {
    let relaxed = reachable(model, belief);
    let reach = dtg_reach(&transition_graphs(model), belief, &relaxed);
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
    let contexts = model.ground_rules().iter().flat_map(|r| r.context.iter());
    for &l in goal.iter().chain(contexts) {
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
    unreachable.extend(cycle);
    unreachable.truncate(limit);
    unreachable
}

/// The goal as state literals, read off the cpf of the goal marker `g`
/// (`g' = g | C`): `Some` when C is a conjunction of literals over state
/// fluents (found by evaluating C on every assignment of the at most 16
/// fluents it reads; the others keep their initial values), `None` when C
/// reads anything else or is not a conjunction (then there are no
/// subgoals).
pub fn goal_literals(task: &GroundTask, g: usize) -> Result<Option<Vec<Lit>>, RlError> {
    let code = &task.next_cpfs[g];
    let mut vars: Vec<usize> = Vec::new();
    for op in code.refs() {
        match op {
            Op::State(i) if i as usize == g => {}
            Op::State(i) => vars.push(i as usize),
            _ => return Ok(None),
        }
    }
    if vars.len() > 16 {
        return Ok(None);
    }
    let mut frontier = relplan_task::sim::belief::Frontier::new(task)?;
    let noop = task.noop();
    let mut s = task.init.clone();
    s[g] = 0.0;
    // Per variable: the values it takes in the assignments that satisfy C.
    let mut seen = vec![[false; 2]; vars.len()];
    let mut satisfying = 0usize;
    for bits in 0..(1usize << vars.len()) {
        for (k, &v) in vars.iter().enumerate() {
            s[v] = (bits >> k & 1) as f64;
        }
        let p = frontier.next_marginal(&s, &noop, g)?;
        if p > 0.0 && p < 1.0 {
            return Ok(None); // a random goal is no set of literals
        }
        if p == 1.0 {
            satisfying += 1;
            for (k, _) in vars.iter().enumerate() {
                seen[k][bits >> k & 1] = true;
            }
        }
    }
    let lits: Vec<Lit> = vars
        .iter()
        .zip(&seen)
        .filter(|(_, x)| x[0] != x[1])
        .map(|(&v, x)| (v, x[1]))
        .collect();
    // A conjunction of these literals is satisfied by exactly 2^(n - |G|)
    // assignments; anything else (a disjunction, no goal at all) is not one.
    let exact = satisfying > 0 && satisfying == 1 << (vars.len() - lits.len());
    Ok(exact.then_some(lits))
}

/// Whether every literal holds in `belief` (a point state). A variable
/// past its end (an atom the rules change that the task lacks, when
/// `belief` is a task state) is false.
pub fn holds(belief: &[f64], lits: &[Lit]) -> bool {
    lits.iter()
        .all(|&(v, x)| belief.get(v).is_some_and(|&b| b >= 0.5) == x)
}

/// The literals that `l` leads to in the ground rules (an arc from a
/// context literal to every likely enough effect of its rule), `l`
/// included.
fn downstream(rules: &[GroundRule], l: Lit) -> BTreeSet<Lit> {
    let mut out: BTreeSet<Lit> = BTreeSet::from([l]);
    let mut todo: VecDeque<Lit> = VecDeque::from([l]);
    while let Some(x) = todo.pop_front() {
        for r in rules.iter().filter(|r| r.context.contains(&x)) {
            for e in effects(r) {
                if out.insert(e) {
                    todo.push_back(e);
                }
            }
        }
    }
    out
}

/// Subgoals (thesis Alg. 4): the goal with every literal that depends on
/// the excuse's literal `missing` replaced by its causal-graph
/// predecessors, the context of the rule that gives it (of the rules that
/// need `missing`, the likeliest), until nothing left depends on
/// `missing`; `missing` itself is dropped (that is what the teacher is
/// asked for). A literal no rule gives is dropped too. The agent reaches
/// the subgoal on its own and asks only there.
pub fn subgoal(model: &RuleModel, goal: &[Lit], missing: Lit) -> Vec<Lit> {
    let rules = model.ground_rules();
    let depends = downstream(rules, missing);
    let mut out: Vec<Lit> = Vec::new();
    let mut done: BTreeSet<Lit> = BTreeSet::new();
    let mut todo: VecDeque<Lit> = goal.iter().copied().collect();
    while let Some(l) = todo.pop_front() {
        if !done.insert(l) || l == missing {
            continue;
        }
        if !depends.contains(&l) {
            if !out.iter().any(|&(v, _)| v == l.0) {
                out.push(l);
            }
            continue;
        }
        let p_of = |r: &GroundRule| {
            r.impacts
                .iter()
                .find(|i| i.0 == l.0)
                .map_or(0.0, |&(_, on, off)| if l.1 { on } else { off })
        };
        let giver = rules
            .iter()
            .filter(|r| p_of(r) >= LOW_PROB && r.context.iter().any(|c| depends.contains(c)))
            .max_by(|a, b| p_of(a).total_cmp(&p_of(b)));
        if let Some(r) = giver {
            todo.extend(r.context.iter().copied());
        }
    }
    out
}

/// The guidance of an excuse: "r requires l" when a rule of a planned
/// action needs the literal in the changed state (the first such action
/// of the plan), "I don't know how to obtain l" otherwise.
pub fn guidance(model: &mut RuleModel, belief: &[f64], e: &Excuse) -> Result<Guidance, RlError> {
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

    #[test]
    fn holds_reads_point_states() {
        assert!(holds(&[1.0, 0.0], &[(0, true), (1, false)]));
        assert!(!holds(&[1.0, 0.0], &[(1, true)]));
        assert!(holds(&[0.0], &[]));
        // An atom the task lacks (past the state) is false, not a panic.
        assert!(holds(&[1.0], &[(3, false)]));
        assert!(!holds(&[1.0], &[(0, true), (3, true)]));
    }
}
