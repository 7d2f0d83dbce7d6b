//! The meaning of a PPDDL problem, computed directly on its tree: ground
//! atoms, ground actions, and the outcomes of an action in a state as
//! mdpsim applies them (conditions read the state before the action;
//! `probabilistic` picks one outcome or none; deletes are applied before
//! adds; reward changes add up). This is the reference the RDDL
//! translation is tested against, and a simulator of its own for PPDDL.

use super::ast::*;
use super::check::ProblemModel;
use rand::{Rng, RngExt as _};
use std::collections::{BTreeMap, BTreeSet};

/// A ground atom: predicate index and object indices.
pub type GAtom = (usize, Vec<usize>);
/// A state: the atoms that are true.
pub type State = BTreeSet<GAtom>;

/// A ground action: schema index and its arguments.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct GAction {
    pub schema: usize,
    pub args: Vec<usize>,
}

/// One outcome of an action: its probability, what it adds and deletes,
/// and the reward change.
#[derive(Clone, Debug, PartialEq)]
pub struct Outcome {
    pub prob: f64,
    pub adds: BTreeSet<GAtom>,
    pub dels: BTreeSet<GAtom>,
    pub reward: f64,
}

impl Outcome {
    fn empty(prob: f64) -> Outcome {
        Outcome {
            prob,
            adds: BTreeSet::new(),
            dels: BTreeSet::new(),
            reward: 0.0,
        }
    }

    /// The state after this outcome: deletes first, then adds.
    pub fn apply(&self, s: &State) -> State {
        let mut n: State = s.difference(&self.dels).cloned().collect();
        n.extend(self.adds.iter().cloned());
        n
    }
}

/// The problem, ready to be stepped.
pub struct Semantics<'m> {
    pub m: &'m ProblemModel,
}

type Env = Vec<(String, usize)>;

impl<'m> Semantics<'m> {
    pub fn new(m: &'m ProblemModel) -> Semantics<'m> {
        Semantics { m }
    }

    pub fn initial_state(&self) -> State {
        let mut s = State::new();
        for it in self.m.problem.init.iter().flatten() {
            if let InitItem::Atom(a) = it {
                s.insert(self.ground_atom(a, &Vec::new()));
            }
        }
        s
    }

    fn lookup(&self, t: &Term, env: &Env) -> usize {
        match t {
            Term::Var(v) => env
                .iter()
                .rev()
                .find(|(n, _)| n == &v.name)
                .map(|(_, o)| *o)
                .expect("checked: variables are bound"),
            Term::Const(c) => self.m.object_index[&c.name],
        }
    }

    fn ground_atom(&self, a: &Atom, env: &Env) -> GAtom {
        (
            self.m.pred_index[&a.pred.name],
            a.args.iter().map(|t| self.lookup(t, env)).collect(),
        )
    }

    /// Every binding of the variables of typed groups, in order.
    fn bindings(&self, groups: &[Typed]) -> Vec<Vec<(String, usize)>> {
        let mut out: Vec<Vec<(String, usize)>> = vec![Vec::new()];
        for g in groups {
            let objs = self.m.objects_of(&self.m.type_set(g));
            for v in &g.names {
                let mut next = Vec::with_capacity(out.len() * objs.len());
                for b in &out {
                    for &o in &objs {
                        let mut b2 = b.clone();
                        b2.push((v.name.clone(), o));
                        next.push(b2);
                    }
                }
                out = next;
            }
        }
        out
    }

    pub fn holds(&self, g: &Gd, env: &mut Env, s: &State) -> bool {
        match &g.kind {
            GdKind::And(xs) => xs.iter().all(|x| self.holds(x, env, s)),
            GdKind::Or(xs) => xs.iter().any(|x| self.holds(x, env, s)),
            GdKind::Not(x) => !self.holds(x, env, s),
            GdKind::Imply(a, b) => !self.holds(a, env, s) || self.holds(b, env, s),
            GdKind::Forall(vs, b) | GdKind::Exists(vs, b) => {
                let all = matches!(g.kind, GdKind::Forall(..));
                for bind in self.bindings(vs) {
                    let n = env.len();
                    env.extend(bind);
                    let v = self.holds(b, env, s);
                    env.truncate(n);
                    if v != all {
                        return !all;
                    }
                }
                all
            }
            GdKind::Eq(a, b) => self.lookup(a, env) == self.lookup(b, env),
            GdKind::Atom(a) => s.contains(&self.ground_atom(a, env)),
        }
    }

    pub fn goal_holds(&self, s: &State) -> bool {
        match &self.m.problem.goal {
            Some(Some(g)) => self.holds(g, &mut Vec::new(), s),
            _ => false,
        }
    }

    /// Every ground action, schema by schema, arguments in object order.
    pub fn ground_actions(&self) -> Vec<GAction> {
        let mut out = Vec::new();
        for (i, a) in self.m.domain.actions.iter().enumerate() {
            for b in self.bindings(a.param_groups()) {
                out.push(GAction {
                    schema: i,
                    args: b.into_iter().map(|(_, o)| o).collect(),
                });
            }
        }
        out
    }

    fn env_of(&self, a: &GAction) -> Env {
        let schema = &self.m.domain.actions[a.schema];
        schema
            .param_groups()
            .iter()
            .flat_map(|g| g.names.iter())
            .zip(&a.args)
            .map(|(v, &o)| (v.name.clone(), o))
            .collect()
    }

    pub fn applicable(&self, a: &GAction, s: &State) -> bool {
        match &self.m.domain.actions[a.schema].precondition {
            Some(Some(g)) => self.holds(g, &mut self.env_of(a), s),
            _ => true,
        }
    }

    /// The outcomes of `a` in `s`, equal ones merged, or `None` when there
    /// are more than `limit` of them.
    pub fn outcomes(&self, a: &GAction, s: &State, limit: usize) -> Option<Vec<Outcome>> {
        let schema = &self.m.domain.actions[a.schema];
        let mut env = self.env_of(a);
        match &schema.effect {
            Some(Some(e)) => self.eff(e, &mut env, s, limit),
            _ => Some(vec![Outcome::empty(1.0)]),
        }
    }

    fn eff(&self, e: &Effect, env: &mut Env, s: &State, limit: usize) -> Option<Vec<Outcome>> {
        Some(match &e.kind {
            EffectKind::And(xs) => {
                let mut acc = vec![Outcome::empty(1.0)];
                for x in xs {
                    let o = self.eff(x, env, s, limit)?;
                    acc = product(&acc, &o, limit)?;
                }
                acc
            }
            EffectKind::Add(a) => {
                let mut o = Outcome::empty(1.0);
                o.adds.insert(self.ground_atom(a, env));
                vec![o]
            }
            EffectKind::Del(a) => {
                let mut o = Outcome::empty(1.0);
                o.dels.insert(self.ground_atom(a, env));
                vec![o]
            }
            EffectKind::Forall(vs, body) => {
                let mut acc = vec![Outcome::empty(1.0)];
                for b in self.bindings(vs) {
                    let n = env.len();
                    env.extend(b);
                    let o = self.eff(body, env, s, limit);
                    env.truncate(n);
                    acc = product(&acc, &o?, limit)?;
                }
                acc
            }
            EffectKind::When(c, body) => {
                if self.holds(c, env, s) {
                    self.eff(body, env, s, limit)?
                } else {
                    vec![Outcome::empty(1.0)]
                }
            }
            EffectKind::Prob(outs) => {
                let mut all = Vec::new();
                let mut rest = 1.0;
                for (q, o) in outs {
                    rest -= q.value;
                    for mut x in self.eff(o, env, s, limit)? {
                        x.prob *= q.value;
                        all.push(x);
                    }
                }
                if rest > 1e-12 {
                    all.push(Outcome::empty(rest));
                }
                merge(all, limit)?
            }
            EffectKind::Increase(_, q) => {
                let mut o = Outcome::empty(1.0);
                o.reward = q.value;
                vec![o]
            }
            EffectKind::Decrease(_, q) => {
                let mut o = Outcome::empty(1.0);
                o.reward = -q.value;
                vec![o]
            }
        })
    }

    /// One outcome of `a` in `s`, drawn.
    pub fn sample<R: Rng + ?Sized>(&self, a: &GAction, s: &State, rng: &mut R) -> Outcome {
        let schema = &self.m.domain.actions[a.schema];
        let mut env = self.env_of(a);
        let mut o = Outcome::empty(1.0);
        if let Some(Some(e)) = &schema.effect {
            self.sample_eff(e, &mut env, s, rng, &mut o);
        }
        o
    }

    fn sample_eff<R: Rng + ?Sized>(
        &self,
        e: &Effect,
        env: &mut Env,
        s: &State,
        rng: &mut R,
        o: &mut Outcome,
    ) {
        match &e.kind {
            EffectKind::And(xs) => {
                for x in xs {
                    self.sample_eff(x, env, s, rng, o);
                }
            }
            EffectKind::Add(a) => {
                o.adds.insert(self.ground_atom(a, env));
            }
            EffectKind::Del(a) => {
                o.dels.insert(self.ground_atom(a, env));
            }
            EffectKind::Forall(vs, body) => {
                for b in self.bindings(vs) {
                    let n = env.len();
                    env.extend(b);
                    self.sample_eff(body, env, s, rng, o);
                    env.truncate(n);
                }
            }
            EffectKind::When(c, body) => {
                if self.holds(c, env, s) {
                    self.sample_eff(body, env, s, rng, o);
                }
            }
            EffectKind::Prob(outs) => {
                let u: f64 = rng.random();
                let mut acc = 0.0;
                for (q, x) in outs {
                    acc += q.value;
                    if u < acc {
                        self.sample_eff(x, env, s, rng, o);
                        break;
                    }
                }
            }
            EffectKind::Increase(_, q) => o.reward += q.value,
            EffectKind::Decrease(_, q) => o.reward -= q.value,
        }
    }

    /// The display name of a ground atom, `at(l1, l2)` style as the
    /// grounded RDDL task writes it (after the translation's renaming).
    pub fn atom_name(&self, a: &GAtom, rename: &dyn Fn(&str) -> String) -> String {
        let p = &self.m.preds[a.0];
        let name = rename(&p.name);
        if a.1.is_empty() {
            name
        } else {
            let args: Vec<&str> = a.1.iter().map(|&o| self.m.objects[o].as_str()).collect();
            format!("{name}({})", args.join(", "))
        }
    }

    pub fn action_name(&self, a: &GAction, rename: &dyn Fn(&str) -> String) -> String {
        let name = rename(&self.m.domain.actions[a.schema].name.name);
        if a.args.is_empty() {
            name
        } else {
            let args: Vec<&str> = a.args.iter().map(|&o| self.m.objects[o].as_str()).collect();
            format!("{name}({})", args.join(", "))
        }
    }
}

/// Outcomes of two independent parts combined.
fn product(a: &[Outcome], b: &[Outcome], limit: usize) -> Option<Vec<Outcome>> {
    if b.len() == 1
        && b[0].prob == 1.0
        && b[0].adds.is_empty()
        && b[0].dels.is_empty()
        && b[0].reward == 0.0
    {
        return Some(a.to_vec());
    }
    if a.len().saturating_mul(b.len()) > limit.saturating_mul(4) {
        return None;
    }
    let mut out = Vec::with_capacity(a.len() * b.len());
    for x in a {
        for y in b {
            let mut o = x.clone();
            o.prob *= y.prob;
            o.adds.extend(y.adds.iter().cloned());
            o.dels.extend(y.dels.iter().cloned());
            o.reward += y.reward;
            out.push(o);
        }
    }
    merge(out, limit)
}

fn merge(v: Vec<Outcome>, limit: usize) -> Option<Vec<Outcome>> {
    let mut by: BTreeMap<(BTreeSet<GAtom>, BTreeSet<GAtom>, u64), f64> = BTreeMap::new();
    for o in v {
        if o.prob == 0.0 {
            continue;
        }
        *by.entry((o.adds, o.dels, o.reward.to_bits()))
            .or_insert(0.0) += o.prob;
    }
    if by.len() > limit {
        return None;
    }
    Some(
        by.into_iter()
            .map(|((adds, dels, r), prob)| Outcome {
                prob,
                adds,
                dels,
                reward: f64::from_bits(r),
            })
            .collect(),
    )
}
