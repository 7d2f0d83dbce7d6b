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
use std::fmt::Write as _;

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

/// Words that cannot be RDDL fluent or type names (besides the
/// distributions' names, which [`reserved`] adds from their table).
const RESERVED: &[&str] = &[
    "if",
    "then",
    "else",
    "switch",
    "case",
    "default",
    "otherwise",
    "true",
    "false",
    "pos-inf",
    "neg-inf",
    "terminate-when",
    "forall",
    "exists",
    "sum",
    "prod",
    "min",
    "max",
    "argmin",
    "argmax",
    "object",
    "int",
    "real",
    "bool",
    "domain",
    "instance",
    "non-fluents",
    "types",
    "objects",
    "pvariables",
    "cpfs",
    "cdfs",
    "reward",
    "horizon",
    "discount",
    "level",
    "outcome",
    "goal-reached",
    "obj",
];

/// Whether a name is an RDDL keyword or a distribution's name.
fn reserved(name: &str) -> bool {
    RESERVED.contains(&name) || crate::syntax::ast::DistKind::from_name(name).is_some()
}

struct Names {
    used: HashSet<String>,
}

impl Names {
    fn fresh(&mut self, want: &str) -> String {
        let mut n = want.to_string();
        let mut k = 1;
        while reserved(&n) || self.used.contains(&n) {
            k += 1;
            n = format!("{want}_{k}");
        }
        self.used.insert(n.clone());
        n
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

fn single_type(m: &ProblemModel, g: &Typed, span: Span) -> Result<usize, Unsupported> {
    let set = m.type_set(g);
    if set.len() != 1 {
        return Err(unsupported(
            span,
            "`(either ...)` types have no RDDL counterpart",
            "give the parameter a single type (a common supertype, with a precondition if needed)",
        ));
    }
    Ok(set[0])
}

/// The closest common supertype of two types (types have one parent here).
fn join(m: &ProblemModel, a: usize, b: usize) -> usize {
    let mut up = vec![a];
    let mut t = a;
    while let Some(&p) = m.types.parents[t].first() {
        up.push(p);
        t = p;
    }
    let mut t = b;
    loop {
        if up.contains(&t) {
            return t;
        }
        match m.types.parents[t].first() {
            Some(&p) => t = p,
            None => return 0,
        }
    }
}

/// Each predicate parameter's type, narrowed to the closest common
/// supertype of the terms that fill it anywhere (actions, initial state,
/// goal): untyped PPDDL (`(up ?c)`) then gets the types the actions give
/// it, and effects unify with cpf heads without equality tests.
fn narrowed_types(m: &ProblemModel) -> Vec<Vec<usize>> {
    let mut seen: Vec<Vec<Option<usize>>> =
        m.preds.iter().map(|p| vec![None; p.params.len()]).collect();
    fn note(
        m: &ProblemModel,
        seen: &mut [Vec<Option<usize>>],
        a: &Atom,
        scope: &[(String, usize)],
    ) {
        let p = m.pred_index[&a.pred.name];
        for (j, t) in a.args.iter().enumerate() {
            let ty = match t {
                Term::Var(v) => scope
                    .iter()
                    .rev()
                    .find(|(n, _)| n == &v.name)
                    .map(|(_, t)| *t)
                    .unwrap_or(0),
                Term::Const(c) => m
                    .object_index
                    .get(&c.name)
                    .map(|&o| m.object_types[o])
                    .unwrap_or(0),
            };
            if let Some(slot) = seen[p].get_mut(j) {
                *slot = Some(match *slot {
                    None => ty,
                    Some(old) => join(m, old, ty),
                });
            }
        }
    }
    fn push(m: &ProblemModel, scope: &mut Vec<(String, usize)>, vs: &[Typed]) {
        for g in vs {
            let t = m.type_set(g).first().copied().unwrap_or(0);
            for v in &g.names {
                scope.push((v.name.clone(), t));
            }
        }
    }
    fn gd(
        m: &ProblemModel,
        seen: &mut [Vec<Option<usize>>],
        g: &Gd,
        scope: &mut Vec<(String, usize)>,
    ) {
        match &g.kind {
            GdKind::And(xs) | GdKind::Or(xs) => xs.iter().for_each(|x| gd(m, seen, x, scope)),
            GdKind::Not(x) => gd(m, seen, x, scope),
            GdKind::Imply(a, b) => {
                gd(m, seen, a, scope);
                gd(m, seen, b, scope);
            }
            GdKind::Forall(vs, b) | GdKind::Exists(vs, b) => {
                let n = scope.len();
                push(m, scope, vs);
                gd(m, seen, b, scope);
                scope.truncate(n);
            }
            GdKind::Eq(..) => {}
            GdKind::Atom(a) => note(m, seen, a, scope),
        }
    }
    fn eff(
        m: &ProblemModel,
        seen: &mut [Vec<Option<usize>>],
        e: &Effect,
        scope: &mut Vec<(String, usize)>,
    ) {
        match &e.kind {
            EffectKind::And(xs) => xs.iter().for_each(|x| eff(m, seen, x, scope)),
            EffectKind::Add(a) | EffectKind::Del(a) => note(m, seen, a, scope),
            EffectKind::Forall(vs, b) => {
                let n = scope.len();
                push(m, scope, vs);
                eff(m, seen, b, scope);
                scope.truncate(n);
            }
            EffectKind::When(c, b) => {
                gd(m, seen, c, scope);
                eff(m, seen, b, scope);
            }
            EffectKind::Prob(outs) => outs.iter().for_each(|(_, o)| eff(m, seen, o, scope)),
            EffectKind::Increase(..) | EffectKind::Decrease(..) => {}
        }
    }
    for a in &m.domain.actions {
        let mut scope = Vec::new();
        push(m, &mut scope, a.param_groups());
        if let Some(Some(g)) = &a.precondition {
            gd(m, &mut seen, g, &mut scope);
        }
        if let Some(Some(e)) = &a.effect {
            eff(m, &mut seen, e, &mut scope);
        }
    }
    for it in m.problem.init.iter().flatten() {
        if let InitItem::Atom(a) = it {
            note(m, &mut seen, a, &[]);
        }
    }
    if let Some(Some(g)) = &m.problem.goal {
        gd(m, &mut seen, g, &mut Vec::new());
    }
    m.preds
        .iter()
        .zip(seen)
        .map(|(p, s)| {
            p.params
                .iter()
                .zip(s)
                .map(|(d, n)| n.unwrap_or(d[0]))
                .collect()
        })
        .collect()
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

impl Tr<'_> {
    fn collect(
        &mut self,
        action: usize,
        e: &Effect,
        vars: &mut Vec<(String, usize)>,
        nparams: usize,
        conds: &mut Vec<Cond>,
    ) -> Result<(), Unsupported> {
        match &e.kind {
            EffectKind::And(xs) => {
                for x in xs {
                    self.collect(action, x, vars, nparams, conds)?;
                }
            }
            EffectKind::Add(a) | EffectKind::Del(a) => {
                let p = self.m.pred_index[&a.pred.name];
                let positive = matches!(e.kind, EffectKind::Add(_));
                self.occurrences.push(Occurrence {
                    action,
                    atom: Some((p, a.args.clone(), positive)),
                    amount: 0.0,
                    vars: vars.clone(),
                    conds: conds.clone(),
                });
            }
            EffectKind::Forall(groups, body) => {
                let n = vars.len();
                for g in groups {
                    let t = single_type(self.m, g, e.span)?;
                    for v in &g.names {
                        if vars.iter().any(|(x, _)| x == &v.name) {
                            return Err(unsupported(
                                v.span,
                                format!("`forall` binds `{}` again inside its own scope", v.name),
                                "rename the inner variable",
                            ));
                        }
                        vars.push((v.name.clone(), t));
                    }
                }
                self.collect(action, body, vars, nparams, conds)?;
                vars.truncate(n);
            }
            EffectKind::When(c, body) => {
                conds.push(Cond::Gd(c.clone()));
                self.collect(action, body, vars, nparams, conds)?;
                conds.pop();
            }
            EffectKind::Prob(outs) => {
                let k = self.blocks.len();
                let aname = self.action_names[action].clone();
                let name = self.names.fresh(&format!("{aname}__p{}", k + 1));
                self.blocks.push(Block {
                    name,
                    action,
                    vars: vars[nparams..].to_vec(),
                    probs: outs.iter().map(|(q, _)| q.value).collect(),
                });
                for (i, (_, o)) in outs.iter().enumerate() {
                    conds.push(Cond::Draw(k, i));
                    self.collect(action, o, vars, nparams, conds)?;
                    conds.pop();
                }
            }
            EffectKind::Increase(f, q) | EffectKind::Decrease(f, q) => {
                if f.name.name != "reward" || !f.args.is_empty() {
                    return Err(unsupported(
                        f.span,
                        format!("effects on the numeric fluent `{}` cannot be translated; only `(reward)` can", f.name.name),
                        "numeric fluents other than the reward are not supported",
                    ));
                }
                let sign = if matches!(e.kind, EffectKind::Increase(..)) {
                    1.0
                } else {
                    -1.0
                };
                self.occurrences.push(Occurrence {
                    action,
                    atom: None,
                    amount: sign * q.value,
                    vars: vars.clone(),
                    conds: conds.clone(),
                });
            }
        }
        Ok(())
    }

    fn ty(&self, t: usize) -> &str {
        &self.type_names[t]
    }

    fn obj(&self, o: &str) -> String {
        format!("${o}")
    }

    fn term(&self, t: &Term, env: &HashMap<String, String>) -> String {
        match t {
            Term::Var(v) => env.get(&v.name).cloned().unwrap_or_else(|| v.name.clone()),
            Term::Const(c) => self.obj(&c.name),
        }
    }

    fn apply(&self, name: &str, args: Vec<String>, primed: bool) -> String {
        let p = if primed { "'" } else { "" };
        if args.is_empty() {
            format!("{name}{p}")
        } else {
            format!("{name}{p}({})", args.join(", "))
        }
    }

    /// A PPDDL formula as an RDDL boolean expression; `primed` reads the
    /// dynamic predicates on the next state.
    fn gd(&self, g: &Gd, env: &HashMap<String, String>, primed: bool) -> String {
        match &g.kind {
            GdKind::And(xs) if xs.is_empty() => "true".into(),
            GdKind::Or(xs) if xs.is_empty() => "false".into(),
            GdKind::And(xs) => format!(
                "({})",
                xs.iter()
                    .map(|x| self.gd(x, env, primed))
                    .collect::<Vec<_>>()
                    .join(" ^ ")
            ),
            GdKind::Or(xs) => format!(
                "({})",
                xs.iter()
                    .map(|x| self.gd(x, env, primed))
                    .collect::<Vec<_>>()
                    .join(" | ")
            ),
            GdKind::Not(x) => format!("~{}", self.gd(x, env, primed)),
            GdKind::Imply(a, b) => format!(
                "({} => {})",
                self.gd(a, env, primed),
                self.gd(b, env, primed)
            ),
            GdKind::Forall(vs, b) | GdKind::Exists(vs, b) => {
                let kw = if matches!(g.kind, GdKind::Forall(..)) {
                    "forall"
                } else {
                    "exists"
                };
                let mut env2 = env.clone();
                let mut bound = Vec::new();
                for grp in vs {
                    let t = self.m.type_set(grp).first().copied().unwrap_or(0);
                    for v in &grp.names {
                        env2.remove(&v.name);
                        bound.push(format!("{} : {}", v.name, self.ty(t)));
                    }
                }
                format!(
                    "[{kw}_{{{}}} {}]",
                    bound.join(", "),
                    self.gd(b, &env2, primed)
                )
            }
            GdKind::Eq(a, b) => format!("({} == {})", self.term(a, env), self.term(b, env)),
            GdKind::Atom(a) => {
                let p = self.m.pred_index[&a.pred.name];
                let args = a.args.iter().map(|t| self.term(t, env)).collect();
                self.apply(&self.pred_names[p], args, primed && self.dynamic[p])
            }
        }
    }

    fn cond(&self, c: &Cond, env: &HashMap<String, String>) -> String {
        match c {
            Cond::Gd(g) => self.gd(g, env, false),
            Cond::Draw(k, i) => {
                let b = &self.blocks[*k];
                let args = b
                    .vars
                    .iter()
                    .map(|(v, _)| env.get(v).cloned().unwrap_or_else(|| v.clone()))
                    .collect();
                format!("({} == @o{})", self.apply(&b.name, args, false), i + 1)
            }
        }
    }

    /// The variables a formula reads and does not bind itself.
    fn free_vars(g: &Gd, bound: &mut Vec<String>, out: &mut HashSet<String>) {
        let term = |t: &Term, bound: &Vec<String>, out: &mut HashSet<String>| {
            if let Term::Var(v) = t {
                if !bound.contains(&v.name) {
                    out.insert(v.name.clone());
                }
            }
        };
        match &g.kind {
            GdKind::And(xs) | GdKind::Or(xs) => {
                xs.iter().for_each(|x| Self::free_vars(x, bound, out))
            }
            GdKind::Not(x) => Self::free_vars(x, bound, out),
            GdKind::Imply(a, b) => {
                Self::free_vars(a, bound, out);
                Self::free_vars(b, bound, out);
            }
            GdKind::Forall(vs, b) | GdKind::Exists(vs, b) => {
                let n = bound.len();
                bound.extend(
                    vs.iter()
                        .flat_map(|g| g.names.iter().map(|v| v.name.clone())),
                );
                Self::free_vars(b, bound, out);
                bound.truncate(n);
            }
            GdKind::Eq(a, b) => {
                term(a, bound, out);
                term(b, bound, out);
            }
            GdKind::Atom(a) => a.args.iter().for_each(|t| term(t, bound, out)),
        }
    }

    /// The conjuncts of a formula, with `exists` bodies' conjuncts that do
    /// not read the bound variables moved out of the quantifier (they need
    /// not be grounded once per object).
    fn conjuncts(g: &Gd, out: &mut Vec<Gd>) {
        match &g.kind {
            GdKind::And(xs) => xs.iter().for_each(|x| Self::conjuncts(x, out)),
            GdKind::Exists(vs, body) => {
                let names: Vec<String> = vs
                    .iter()
                    .flat_map(|g| g.names.iter().map(|v| v.name.clone()))
                    .collect();
                let mut parts = Vec::new();
                Self::conjuncts(body, &mut parts);
                let (inner, outer): (Vec<Gd>, Vec<Gd>) = parts.into_iter().partition(|c| {
                    let mut f = HashSet::new();
                    Self::free_vars(c, &mut Vec::new(), &mut f);
                    names.iter().any(|n| f.contains(n))
                });
                if inner.is_empty() {
                    out.push(g.clone());
                    return;
                }
                out.extend(outer);
                out.push(Gd {
                    kind: GdKind::Exists(
                        vs.clone(),
                        Box::new(Gd {
                            kind: GdKind::And(inner),
                            span: body.span,
                        }),
                    ),
                    span: g.span,
                });
            }
            _ => out.push(g.clone()),
        }
    }

    /// The conjunction that an occurrence's effect happens: the action
    /// fluent, equalities binding the head, and its conditions, each with
    /// the quantified variables it reads.
    fn occurrence_conjuncts(
        &self,
        o: &Occurrence,
        env: &HashMap<String, String>,
        eqs: Vec<(String, HashSet<String>)>,
    ) -> Vec<Conj> {
        let free = |names: &mut dyn Iterator<Item = String>| -> HashSet<String> {
            names.filter(|n| !env.contains_key(n)).collect()
        };
        let a = &self.m.domain.actions[o.action];
        let pnames: Vec<String> = a
            .param_groups()
            .iter()
            .flat_map(|g| g.names.iter())
            .map(|v| v.name.clone())
            .collect();
        let params: Vec<String> = pnames
            .iter()
            .map(|v| env.get(v).cloned().unwrap_or_else(|| v.clone()))
            .collect();
        let mut conj = vec![Conj {
            text: self.apply(&self.action_names[o.action], params, false),
            vars: free(&mut pnames.iter().cloned()),
            kind: ConjKind::Action,
        }];
        conj.extend(eqs.into_iter().map(|(text, vars)| Conj {
            text,
            vars,
            kind: ConjKind::Other,
        }));
        for c in &o.conds {
            match c {
                Cond::Gd(g) => {
                    let mut parts = Vec::new();
                    Self::conjuncts(g, &mut parts);
                    for part in parts {
                        let mut f = HashSet::new();
                        Self::free_vars(&part, &mut Vec::new(), &mut f);
                        let vars = free(&mut f.into_iter());
                        // `~(?x == t)` with only `?x` quantified.
                        let mut kind = ConjKind::Other;
                        if let GdKind::Not(inner) = &part.kind {
                            if let GdKind::Eq(a, b) = &inner.kind {
                                for (x, t) in [(a, b), (b, a)] {
                                    if let Term::Var(v) = x {
                                        if vars.len() == 1 && vars.contains(&v.name) {
                                            kind =
                                                ConjKind::NotEq(v.name.clone(), self.term(t, env));
                                        }
                                    }
                                }
                            }
                        }
                        let one = Cond::Gd(part);
                        conj.push(Conj {
                            text: self.cond(&one, env),
                            vars,
                            kind,
                        });
                    }
                }
                Cond::Draw(k, _) => {
                    let vars = self.blocks[*k].vars.iter().map(|(v, _)| v.clone());
                    conj.push(Conj {
                        text: self.cond(c, env),
                        vars: free(&mut vars.into_iter()),
                        kind: ConjKind::Other,
                    });
                }
            }
        }
        conj
    }

    /// A component that only says "some grounding of the action runs"
    /// (possibly "... other than `t`"), for an action with many
    /// groundings: `<action>__any` (an interm fluent) instead of a
    /// disjunction over every grounding, which each cpf would repeat.
    fn any_action(
        &mut self,
        o: &Occurrence,
        vs: &[(String, usize)],
        cs: &[Conj],
    ) -> Option<String> {
        let a = &self.m.domain.actions[o.action];
        let params: Vec<&str> = a
            .param_groups()
            .iter()
            .flat_map(|g| g.names.iter())
            .map(|v| v.name.as_str())
            .collect();
        let groundings = self.m.groundings(a);
        if params.is_empty()
            || groundings < ANY_ACTION_MIN
            || vs.len() != params.len()
            || !vs.iter().all(|(v, _)| params.contains(&v.as_str()))
        {
            return None;
        }
        let mut not = Vec::new();
        for c in cs {
            match &c.kind {
                ConjKind::Action => {}
                ConjKind::NotEq(v, t) if params.len() == 1 && v == params[0] => not.push(t.clone()),
                _ => return None,
            }
        }
        if cs
            .iter()
            .filter(|c| matches!(c.kind, ConjKind::Action))
            .count()
            != 1
        {
            return None;
        }
        let any = match self.any.get(&o.action) {
            Some(n) => n.clone(),
            None => {
                let n = self
                    .names
                    .fresh(&format!("{}__any", self.action_names[o.action]));
                self.any.insert(o.action, n.clone());
                n
            }
        };
        let mut parts = vec![any];
        for t in not {
            parts.push(format!(
                "~{}",
                self.apply(&self.action_names[o.action], vec![t], false)
            ));
        }
        Some(format!("({})", parts.join(" ^ ")))
    }

    /// Groups conjuncts into connected components of the quantified
    /// variables they share: `(vars, conjuncts)`, the first with no variables.
    fn components(
        vars: &[(String, usize)],
        conj: Vec<Conj>,
    ) -> Vec<(Vec<(String, usize)>, Vec<Conj>)> {
        let quantified: Vec<&(String, usize)> = vars
            .iter()
            .filter(|(v, _)| conj.iter().any(|c| c.vars.contains(v)))
            .collect();
        let idx: HashMap<&str, usize> = quantified
            .iter()
            .enumerate()
            .map(|(i, (v, _))| (v.as_str(), i))
            .collect();
        let mut parent: Vec<usize> = (0..quantified.len()).collect();
        fn find(p: &mut [usize], x: usize) -> usize {
            let mut r = x;
            while p[r] != r {
                r = p[r];
            }
            p[x] = r;
            r
        }
        for c in &conj {
            let ids: Vec<usize> = c
                .vars
                .iter()
                .filter_map(|v| idx.get(v.as_str()).copied())
                .collect();
            for w in ids.windows(2) {
                let (a, b) = (find(&mut parent, w[0]), find(&mut parent, w[1]));
                parent[a] = b;
            }
        }
        let mut groups: Vec<(Vec<(String, usize)>, Vec<Conj>)> = vec![(Vec::new(), Vec::new())];
        let mut root_group: HashMap<usize, usize> = HashMap::new();
        for (i, v) in quantified.iter().enumerate() {
            let r = find(&mut parent, i);
            let g = *root_group.entry(r).or_insert_with(|| {
                groups.push((Vec::new(), Vec::new()));
                groups.len() - 1
            });
            groups[g].0.push((*v).clone());
        }
        for c in conj {
            let g = c
                .vars
                .iter()
                .find_map(|v| idx.get(v.as_str()))
                .map(|&i| root_group[&find(&mut parent, i)])
                .unwrap_or(0);
            groups[g].1.push(c);
        }
        groups
    }

    fn bound_list(&self, vars: &[(String, usize)]) -> String {
        vars.iter()
            .map(|(v, t)| format!("{v} : {}", self.ty(*t)))
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// `exists_{free vars} [action(params) ^ equalities ^ conditions]` for
    /// an occurrence, with the head variables `?_1 ...` of its predicate
    /// unified with its arguments where the types agree, split into
    /// independent quantifiers where the conjuncts allow it.
    fn occurrence_test(&mut self, o: &Occurrence) -> String {
        let mut env: HashMap<String, String> = HashMap::new();
        let mut eqs = Vec::new();
        if let Some((p, args, _)) = &o.atom {
            let ptypes = &self.ptypes[*p];
            let vtype: HashMap<&str, usize> =
                o.vars.iter().map(|(v, t)| (v.as_str(), *t)).collect();
            for (j, a) in args.iter().enumerate() {
                let head = format!("?_{}", j + 1);
                if let Term::Var(v) = a {
                    if !env.contains_key(&v.name) && vtype.get(v.name.as_str()) == Some(&ptypes[j])
                    {
                        env.insert(v.name.clone(), head);
                    }
                }
            }
            for (j, a) in args.iter().enumerate() {
                let head = format!("?_{}", j + 1);
                let t = self.term(a, &env);
                if t != head {
                    let mut f = HashSet::new();
                    if let Term::Var(v) = a {
                        if !env.contains_key(&v.name) {
                            f.insert(v.name.clone());
                        }
                    }
                    eqs.push((format!("({head} == {t})"), f));
                }
            }
        }
        let conj = self.occurrence_conjuncts(o, &env, eqs);
        let vars: Vec<(String, usize)> = o
            .vars
            .iter()
            .filter(|(v, _)| !env.contains_key(v))
            .cloned()
            .collect();
        let parts = self.factors(o, &vars, conj, Aggregate::Exists);
        format!("({})", parts.join(" ^ "))
    }

    /// The conjuncts grouped by the quantified variables they share, each
    /// group under its own `exists` (conjoined) or `sum` (multiplied), a
    /// group that only says "some grounding of the action runs" as
    /// `<action>__any`, and a variable no conjunct reads as
    /// `exists_{?v} true` or `sum_{?v} 1`. The first part holds the
    /// conjuncts without quantified variables, conjoined.
    fn factors(
        &mut self,
        o: &Occurrence,
        vars: &[(String, usize)],
        conj: Vec<Conj>,
        agg: Aggregate,
    ) -> Vec<String> {
        let unread: Vec<(String, usize)> = vars
            .iter()
            .filter(|(v, _)| !conj.iter().any(|c| c.vars.contains(v)))
            .cloned()
            .collect();
        let (kw, unit) = match agg {
            Aggregate::Exists => ("exists", "true"),
            Aggregate::Sum => ("sum", "1"),
        };
        let mut out = Vec::new();
        for (i, (vs, cs)) in Self::components(vars, conj).into_iter().enumerate() {
            let texts = |cs: Vec<Conj>| {
                cs.into_iter()
                    .map(|c| c.text)
                    .collect::<Vec<_>>()
                    .join(" ^ ")
            };
            if i == 0 {
                if !cs.is_empty() {
                    out.push(format!("({})", texts(cs)));
                }
            } else if let Some(any) = self.any_action(o, &vs, &cs) {
                // At most one grounding runs: as a sum, 0 or 1.
                out.push(any);
            } else {
                out.push(format!(
                    "[{kw}_{{{}}} ({})]",
                    self.bound_list(&vs),
                    texts(cs)
                ));
            }
        }
        for (v, t) in &unread {
            out.push(format!("[{kw}_{{{v} : {}}} {unit}]", self.ty(*t)));
        }
        out
    }

    /// A reward change as a sum over its variables, factored into a
    /// product of sums over independent groups of variables.
    fn reward_term(&mut self, o: &Occurrence) -> String {
        let env = HashMap::new();
        let conj = self.occurrence_conjuncts(o, &env, Vec::new());
        let mut factors = self.factors(o, &o.vars, conj, Aggregate::Sum);
        let amount = if o.amount < 0.0 {
            format!("({})", real(o.amount))
        } else {
            real(o.amount)
        };
        factors.push(amount);
        factors.join(" * ")
    }

    fn emit(mut self, opts: &Options) -> Result<Translation, Unsupported> {
        let m = self.m;
        let dname = opts
            .domain_name
            .clone()
            .unwrap_or_else(|| m.domain.name.name.clone());
        let has_goal = matches!(m.problem.goal, Some(Some(_)));
        let goal_reward = match (&m.problem.goal_reward, &m.problem.metric) {
            (Some(q), _) => q.value,
            (None, None) => opts.default_goal_reward,
            (None, Some(mt)) if mt.fluent.name.name == "goal-achieved" => opts.default_goal_reward,
            (None, Some(_)) => 0.0,
        };
        let goal_fluent = has_goal.then(|| "goal-reached".to_string());
        let mut d = String::new();
        let _ = writeln!(
            d,
            "// Translated by relplan from PPDDL domain `{}`, problem `{}`.",
            m.domain.name.name, m.problem.name.name
        );
        let _ = writeln!(d, "domain {dname} {{");
        let _ = writeln!(
            d,
            "  requirements = {{ concurrent, reward-deterministic, intermediate-nodes }};"
        );
        // Types.
        let _ = writeln!(d, "  types {{");
        let _ = writeln!(d, "    obj : object;");
        for (i, n) in self.type_names.iter().enumerate().skip(1) {
            let parent = m.types.parents[i].first().copied().unwrap_or(0);
            let _ = writeln!(d, "    {n} : {};", self.type_names[parent]);
        }
        let max_outcomes = self.blocks.iter().map(|b| b.probs.len()).max().unwrap_or(0);
        if max_outcomes > 0 {
            let vals: Vec<String> = std::iter::once("@none".to_string())
                .chain((1..=max_outcomes).map(|i| format!("@o{i}")))
                .collect();
            let _ = writeln!(d, "    outcome : {{{}}};", vals.join(", "));
        }
        let _ = writeln!(d, "  }};");
        // Cpfs.
        let mut c = String::new();
        let occurrences = std::mem::take(&mut self.occurrences);
        let _ = writeln!(c, "  cpfs {{");
        for b in &self.blocks {
            let head_args: Vec<String> = b.vars.iter().map(|(v, _)| v.clone()).collect();
            let head = self.apply(&b.name, head_args, false);
            let mut cases = Vec::new();
            let mut sum = 0.0;
            for (i, p) in b.probs.iter().enumerate() {
                cases.push(format!("@o{} : {}", i + 1, real(*p)));
                sum += p;
            }
            let rest = (1.0 - sum).max(0.0);
            cases.insert(0, format!("@none : {}", real(rest)));
            let _ = writeln!(c, "    {head} = Discrete(outcome, {});", cases.join(", "));
        }
        let guard = goal_fluent.as_deref();
        for (p, pred) in m.preds.iter().enumerate() {
            if !self.dynamic[p] {
                continue;
            }
            let heads: Vec<String> = (1..=pred.params.len()).map(|j| format!("?_{j}")).collect();
            let cur = self.apply(&self.pred_names[p], heads.clone(), false);
            let next = self.apply(&self.pred_names[p], heads, true);
            let mut adds = Vec::new();
            let mut dels = Vec::new();
            for o in &occurrences {
                if let Some((q, _, pos)) = &o.atom {
                    if *q == p {
                        let t = self.occurrence_test(o);
                        if *pos {
                            adds.push(t);
                        } else {
                            dels.push(t);
                        }
                    }
                }
            }
            let mut body = String::new();
            if let Some(g) = guard {
                let _ = write!(body, "if ({g}) then {cur}\n      else ");
            }
            if !adds.is_empty() {
                let _ = write!(
                    body,
                    "if ({}) then true\n      else ",
                    adds.join("\n        | ")
                );
            }
            if !dels.is_empty() {
                let _ = write!(
                    body,
                    "if ({}) then false\n      else ",
                    dels.join("\n        | ")
                );
            }
            body.push_str(&cur);
            let _ = writeln!(c, "    {next} = {body};");
        }
        let goal_next = match &m.problem.goal {
            Some(Some(g)) => Some(self.gd(g, &HashMap::new(), true)),
            _ => None,
        };
        if let (Some(g), Some(gn)) = (&goal_fluent, &goal_next) {
            let _ = writeln!(c, "    {g}' = {g} | {gn};");
        }
        // Reward.
        let mut terms = Vec::new();
        for o in occurrences.iter().filter(|o| o.atom.is_none()) {
            terms.push(self.reward_term(o));
        }
        if let Some(gn) = &goal_next {
            if goal_reward != 0.0 {
                let amount = if goal_reward < 0.0 {
                    format!("({})", real(goal_reward))
                } else {
                    real(goal_reward)
                };
                terms.push(format!("{gn} * {amount}"));
            }
        }
        let sum = if terms.is_empty() {
            "0.0".to_string()
        } else {
            terms.join("\n    + ")
        };
        // `(:metric minimize (reward))` makes the reward a cost: RDDL
        // maximises, so the sum changes sign.
        let minimize = m
            .problem
            .metric
            .as_ref()
            .is_some_and(|mt| !mt.maximize && mt.fluent.name.name == "reward");
        let sum = if minimize && sum != "0.0" {
            format!("-[{sum}]")
        } else {
            sum
        };
        let reward = match guard {
            Some(g) => format!("if ({g}) then 0.0\n    else [{sum}]"),
            None => sum,
        };
        for (&ai, n) in &self.any {
            let a = &m.domain.actions[ai];
            let vars: Vec<String> = a
                .param_groups()
                .iter()
                .flat_map(|g| g.names.iter().map(move |v| (v, g)))
                .map(|(v, g)| format!("{} : {}", v.name, self.ty(m.type_set(g)[0])))
                .collect();
            let args: Vec<String> = a
                .param_groups()
                .iter()
                .flat_map(|g| g.names.iter())
                .map(|v| v.name.clone())
                .collect();
            let _ = writeln!(
                c,
                "    {n} = [exists_{{{}}} {}];",
                vars.join(", "),
                self.apply(&self.action_names[ai], args, false)
            );
        }
        let _ = writeln!(c, "  }};");
        self.occurrences = occurrences;
        let _ = writeln!(c, "  reward = {reward};");
        // Fluents.
        let _ = writeln!(d, "  pvariables {{");
        for p in 0..m.preds.len() {
            let kind = if self.dynamic[p] {
                "state-fluent"
            } else {
                "non-fluent"
            };
            let params: Vec<&str> = self.ptypes[p].iter().map(|&t| self.ty(t)).collect();
            let sig = if params.is_empty() {
                String::new()
            } else {
                format!("({})", params.join(", "))
            };
            let _ = writeln!(
                d,
                "    {}{sig} : {{ {kind}, bool, default = false }};",
                self.pred_names[p]
            );
        }
        if let Some(g) = &goal_fluent {
            let _ = writeln!(d, "    {g} : {{ state-fluent, bool, default = false }};");
        }
        for (ai, a) in m.domain.actions.iter().enumerate() {
            let mut params = Vec::new();
            for g in a.param_groups() {
                let t = single_type(m, g, a.span)?;
                for _ in &g.names {
                    params.push(self.ty(t).to_string());
                }
            }
            let sig = if params.is_empty() {
                String::new()
            } else {
                format!("({})", params.join(", "))
            };
            let _ = writeln!(
                d,
                "    {}{sig} : {{ action-fluent, bool, default = false }};",
                self.action_names[ai]
            );
        }
        for b in &self.blocks {
            let params: Vec<&str> = b.vars.iter().map(|(_, t)| self.ty(*t)).collect();
            let sig = if params.is_empty() {
                String::new()
            } else {
                format!("({})", params.join(", "))
            };
            let _ = writeln!(
                d,
                "    {}{sig} : {{ interm-fluent, outcome, level = 1 }};",
                b.name
            );
        }
        for n in self.any.values() {
            let _ = writeln!(d, "    {n} : {{ interm-fluent, bool, level = 1 }};");
        }
        let _ = writeln!(d, "  }};");
        d.push_str(&c);
        // Preconditions.
        let mut pre = Vec::new();
        for (ai, a) in m.domain.actions.iter().enumerate() {
            let Some(Some(g)) = &a.precondition else {
                continue;
            };
            let mut vars = Vec::new();
            let mut args = Vec::new();
            for grp in a.param_groups() {
                let t = single_type(m, grp, a.span)?;
                for v in &grp.names {
                    vars.push(format!("{} : {}", v.name, self.ty(t)));
                    args.push(v.name.clone());
                }
            }
            let body = format!(
                "({} => {})",
                self.apply(&self.action_names[ai], args, false),
                self.gd(g, &HashMap::new(), false)
            );
            pre.push(if vars.is_empty() {
                body
            } else {
                format!("forall_{{{}}} {body}", vars.join(", "))
            });
        }
        if !pre.is_empty() {
            let _ = writeln!(d, "  action-preconditions {{");
            for p in pre {
                let _ = writeln!(d, "    {p};");
            }
            let _ = writeln!(d, "  }};");
        }
        let _ = writeln!(d, "}}");

        // Non-fluents and instance.
        let iname = m.problem.name.name.clone();
        let mut inst = String::new();
        let _ = writeln!(inst, "non-fluents nf_{iname} {{");
        let _ = writeln!(inst, "  domain = {dname};");
        let mut by_type: Vec<Vec<&str>> = vec![Vec::new(); self.type_names.len()];
        for (o, t) in m.objects.iter().zip(&m.object_types) {
            by_type[*t].push(o);
        }
        let _ = writeln!(inst, "  objects {{");
        for (t, objs) in by_type.iter().enumerate() {
            if !objs.is_empty() {
                let _ = writeln!(
                    inst,
                    "    {} : {{{}}};",
                    self.type_names[t],
                    objs.join(", ")
                );
            }
        }
        let _ = writeln!(inst, "  }};");
        let mut nf = Vec::new();
        let mut init = Vec::new();
        let mut seen = HashSet::new();
        for it in m.problem.init.iter().flatten() {
            let InitItem::Atom(a) = it else { continue };
            let p = m.pred_index[&a.pred.name];
            let args: Vec<String> = a.args.iter().map(|t| t.ident().name.clone()).collect();
            let text = self.apply(&self.pred_names[p], args, false);
            if !seen.insert(text.clone()) {
                continue;
            }
            if self.dynamic[p] {
                init.push(text);
            } else {
                nf.push(text);
            }
        }
        if !nf.is_empty() {
            let _ = writeln!(inst, "  non-fluents {{");
            for x in nf {
                let _ = writeln!(inst, "    {x};");
            }
            let _ = writeln!(inst, "  }};");
        }
        let _ = writeln!(inst, "}}\n");
        let _ = writeln!(inst, "instance {iname} {{");
        let _ = writeln!(inst, "  domain = {dname};");
        let _ = writeln!(inst, "  non-fluents = nf_{iname};");
        if !init.is_empty() {
            let _ = writeln!(inst, "  init-state {{");
            for x in init {
                let _ = writeln!(inst, "    {x};");
            }
            let _ = writeln!(inst, "  }};");
        }
        let horizon = m
            .problem
            .horizon
            .as_ref()
            .map(|q| q.value as u64)
            .unwrap_or(opts.horizon);
        let discount = m.problem.discount.as_ref().map(|q| q.value).unwrap_or(1.0);
        let _ = writeln!(inst, "  max-nondef-actions = 1;");
        let _ = writeln!(inst, "  horizon = {horizon};");
        let _ = writeln!(inst, "  discount = {};", real(discount));
        let _ = writeln!(inst, "}}");
        let predicates = m
            .preds
            .iter()
            .zip(&self.pred_names)
            .map(|(p, n)| (p.name.clone(), n.clone()))
            .collect();
        let actions = m
            .domain
            .actions
            .iter()
            .zip(&self.action_names)
            .map(|(a, n)| (a.name.name.clone(), n.clone()))
            .collect();
        let outcome_fluents = self
            .blocks
            .iter()
            .map(|b| {
                (
                    b.name.clone(),
                    m.domain.actions[b.action].name.name.clone(),
                    b.probs.clone(),
                )
            })
            .collect();
        Ok(Translation {
            domain_name: dname,
            instance_name: iname,
            domain_text: d,
            instance_text: inst,
            predicates,
            actions,
            outcome_fluents,
            goal_fluent,
            goal_reward,
        })
    }
}
