//! Pasula, Zettlemoyer & Kaelbling's learner of NDR rules (2007), as
//! `../shared/design/algorithms.md` §3 describes libPRADA's version: a
//! greedy search over rule sets that maximises
//! `S(R) = Σ_e log P(e|R) − α Σ_r (|context(r)| + Σ_o |o|)`.
//!
//! What is here:
//! - experiences lifted to relational form: an action atom and ground
//!   atoms, the changes `s′ Δ s`;
//! - a rule covers an experience when its action binds (distinct variables,
//!   distinct objects) and its context holds under exactly one binding of
//!   its deictic variables; `P(e|R)` from the unique covering rule (the
//!   outcomes that produce s′, plus `p_min` times the noise probability),
//!   otherwise from the default rule (libPRADA's `100·p_min` for no change
//!   and `p_min` for a change, times its probabilities);
//! - outcomes learned by counting: one outcome per distinct lifted change
//!   set, its frequency as probability; changes the rule's variables cannot
//!   express go to the noise outcome;
//! - the operators ExplainExperiences (a rule for the next experience only
//!   the default rule covers: the action's arguments and up to two other
//!   changed objects as variables, the context every literal over them
//!   that holds, positive or negated), DropContextLiterals, DropRules,
//!   DropReferences, AddLiterals, AddReferences (a positive literal with a
//!   new variable) and SplitOnLiterals (the rule with l and with ¬l), each
//!   candidate integrated by removing the rules that
//!   share a covered experience with it; the best improving candidate is
//!   taken, until none improves (or the step limit).
//!
//! Not here (yet): the abstract-equality operators, outcome
//! merging by hill-climbing and Rprop parameters (counts are used, libPRADA's
//! choice when p_min = 0), and the random operator schedule.

use crate::experience::Experience;
use crate::LearnError;
use relplan_front::ndr::{Atom, Literal, NdrRule, Outcome, OutcomeKind, RuleFile, Term};
use rustc_hash::FxHashMap;

/// The learner's parameters (the libPRADA demo's defaults).
#[derive(Clone, Debug, serde::Serialize)]
pub struct Params {
    pub alpha: f64,
    pub p_min: f64,
    pub p_min_default: f64,
    /// Accepted changes before the search stops anyway.
    pub max_steps: usize,
    /// Deictic variables a rule may introduce for changed objects.
    pub max_deictic: usize,
    /// Whether contexts may name objects (one-place predicates only).
    pub constants: bool,
    /// What a context literal that names an object costs in the score's
    /// penalty, in units of α (1: Pasula's score, where every literal costs
    /// α). Above 1, a rule about one object must explain that much more
    /// of the data than a rule about any object.
    pub constant_cost: f64,
    /// Whether an action that takes no arguments but changes objects is
    /// learned as per-object rules (`move-stacks(X)`: what it does to each
    /// object X; `ndr::semantics` gives their meaning) besides its own
    /// rules, which then keep only the changes of atoms without arguments.
    /// See [`per_object`].
    pub per_object: bool,
}

impl Default for Params {
    fn default() -> Params {
        Params {
            alpha: 0.5,
            p_min: 1e-10,
            p_min_default: 1e-11,
            max_steps: 10_000,
            max_deictic: 2,
            constants: true,
            constant_cost: 1.0,
            per_object: false,
        }
    }
}

/// A ground atom: predicate id and object ids.
type GAtom = (u32, Vec<u32>);

/// A ground atom as one number, when its predicate is below 2¹⁵ and it
/// has at most three arguments, each below 2¹⁶ − 1.
fn pack(p: u32, args: &[u32]) -> Option<u64> {
    if p >= 1 << 15 || args.len() > 3 {
        return None;
    }
    let mut k = (p as u64) << 48;
    for (i, &a) in args.iter().enumerate() {
        if a >= 0xffff {
            return None;
        }
        k |= (a as u64 + 1) << (32 - 16 * i);
    }
    Some(k)
}

/// One experience, interned.
struct Exp {
    state: rustc_hash::FxHashSet<GAtom>,
    /// The state's atoms packed ([`pack`]), when every one of them packs.
    packed: Option<rustc_hash::FxHashSet<u64>>,
    action: GAtom,
    add: Vec<GAtom>,
    del: Vec<GAtom>,
    objects: Vec<u32>,
}

/// A lifted literal: (positive, predicate, arguments). Arguments are
/// variable indices (the action's first, then deictic ones), or constants:
/// `CONST + object`.
type LLit = (bool, u32, Vec<u32>);

/// Arguments at or above this are constants (object `arg - CONST`).
const CONST: u32 = 1 << 30;

/// The object an argument names under binding `b`, if bound.
fn arg_object(v: u32, b: &[u32]) -> Option<u32> {
    if v >= CONST {
        Some(v - CONST)
    } else {
        b.get(v as usize).copied()
    }
}

#[derive(Clone, Debug)]
struct Rule {
    action: u32,
    arity: usize,
    /// Number of variables (action ones first).
    vars: usize,
    context: Vec<LLit>,
    /// (probability, changes) and the noise probability.
    outcomes: Vec<(f64, Vec<LLit>)>,
    noise: f64,
    /// P(e | rule) of each experience it covers.
    covered: Vec<(usize, f64)>,
}

struct Names {
    preds: Vec<String>,
    pred_of: FxHashMap<String, u32>,
    objects: Vec<String>,
    object_of: FxHashMap<String, u32>,
    arity: Vec<usize>,
}

impl Names {
    fn pred(&mut self, name: &str, arity: usize) -> u32 {
        if let Some(&p) = self.pred_of.get(name) {
            return p;
        }
        let p = self.preds.len() as u32;
        self.preds.push(name.to_string());
        self.arity.push(arity);
        self.pred_of.insert(name.to_string(), p);
        p
    }
    fn object(&mut self, name: &str) -> u32 {
        if let Some(&o) = self.object_of.get(name) {
            return o;
        }
        let o = self.objects.len() as u32;
        self.objects.push(name.to_string());
        self.object_of.insert(name.to_string(), o);
        o
    }
    /// `p(a, b)` or `p(a b)` or `p`.
    fn atom(&mut self, text: &str) -> GAtom {
        let (p, args) = super::experience::split_literal(text);
        let args: Vec<u32> = args.into_iter().map(|a| self.object(a)).collect();
        let id = self.pred(p, args.len());
        (id, args)
    }
}

/// What the learner returns.
pub struct Learned {
    pub rules: RuleFile,
    pub score: f64,
    pub steps: usize,
}

/// The state of one search.
struct Learner {
    names: Names,
    exps: Vec<Exp>,
    params: Params,
    /// Predicates that are not actions, with their arities.
    state_preds: Vec<u32>,
    /// Per predicate, the objects its one-place atoms mention in the data.
    mentioned: Vec<rustc_hash::FxHashSet<u32>>,
    /// Per action (predicate, arity), its experiences in order.
    by_action: FxHashMap<(u32, usize), Vec<usize>>,
}

/// The experiences per-object rules are learned from: each experience of
/// an action that takes no arguments, when some experience of that action
/// changes an atom with arguments, becomes one of the action itself with
/// only the changes of atoms without arguments, and one of `a(o)` for
/// every object o it mentions, with only the changes of the atoms whose
/// first argument is o (on(o, b) is o's). Every other experience is kept.
pub fn per_object(exps: &[Experience]) -> Vec<Experience> {
    use super::experience::split_literal;
    use std::collections::BTreeSet;
    let no_args = |l: &str| split_literal(l).1.is_empty();
    fn sets(e: &Experience) -> (BTreeSet<&String>, BTreeSet<&String>) {
        (e.state.iter().collect(), e.next.iter().collect())
    }
    let split: BTreeSet<&str> = exps
        .iter()
        .filter(|e| no_args(&e.action))
        .filter(|e| {
            let (s, n) = sets(e);
            s.symmetric_difference(&n).any(|l| !no_args(l))
        })
        .map(|e| split_literal(&e.action).0)
        .collect();
    let mut out = Vec::with_capacity(exps.len());
    for e in exps {
        let name = split_literal(&e.action).0;
        if !no_args(&e.action) || !split.contains(name) {
            out.push(e.clone());
            continue;
        }
        let (s, n) = sets(e);
        // The state's atoms, and of the changes only `keep`'s.
        let part = |action: String, keep: &dyn Fn(&str) -> bool| Experience {
            state: e.state.clone(),
            action,
            next: e
                .state
                .iter()
                .filter(|l| n.contains(l) || !keep(l))
                .chain(e.next.iter().filter(|l| !s.contains(l) && keep(l)))
                .cloned()
                .collect(),
            reward: e.reward,
            refused: e.refused,
        };
        out.push(part(e.action.clone(), &no_args));
        let objects: BTreeSet<&str> = e
            .state
            .iter()
            .chain(&e.next)
            .flat_map(|l| split_literal(l).1)
            .collect();
        for o in objects {
            out.push(part(format!("{name}({o})"), &|l| {
                split_literal(l).1.first() == Some(&o)
            }));
        }
    }
    out
}

/// Learns NDR rules from experiences. `on_step` is called after every
/// accepted change, with the score.
pub fn learn(
    exps: &[Experience],
    params: &Params,
    on_step: &mut dyn FnMut(usize, f64),
) -> Result<Learned, LearnError> {
    if exps.is_empty() {
        return Err(LearnError::NoExperiences);
    }
    let split;
    let exps = if params.per_object {
        split = per_object(exps);
        &split[..]
    } else {
        exps
    };
    let mut names = Names {
        preds: Vec::new(),
        pred_of: FxHashMap::default(),
        objects: Vec::new(),
        object_of: FxHashMap::default(),
        arity: Vec::new(),
    };
    let mut out = Vec::new();
    let mut action_preds = rustc_hash::FxHashSet::default();
    for e in exps {
        let state: rustc_hash::FxHashSet<GAtom> = e.state.iter().map(|l| names.atom(l)).collect();
        let next: rustc_hash::FxHashSet<GAtom> = e.next.iter().map(|l| names.atom(l)).collect();
        let action = names.atom(&e.action);
        action_preds.insert(action.0);
        let mut add: Vec<GAtom> = next.difference(&state).cloned().collect();
        let mut del: Vec<GAtom> = state.difference(&next).cloned().collect();
        add.sort();
        del.sort();
        let mut objects: Vec<u32> = state
            .iter()
            .chain(&next)
            .flat_map(|a| a.1.iter().copied())
            .chain(action.1.iter().copied())
            .collect();
        objects.sort_unstable();
        objects.dedup();
        let packed = state.iter().map(|(p, args)| pack(*p, args)).collect();
        out.push(Exp {
            state,
            packed,
            action,
            add,
            del,
            objects,
        });
    }
    let state_preds = (0..names.preds.len() as u32)
        .filter(|p| !action_preds.contains(p))
        .collect();
    let mut mentioned = vec![rustc_hash::FxHashSet::default(); names.preds.len()];
    for e in &out {
        for (p, args) in e.state.iter().chain(&e.add) {
            if args.len() == 1 {
                mentioned[*p as usize].insert(args[0]);
            }
        }
    }
    let mut by_action: FxHashMap<(u32, usize), Vec<usize>> = FxHashMap::default();
    for (i, e) in out.iter().enumerate() {
        by_action
            .entry((e.action.0, e.action.1.len()))
            .or_default()
            .push(i);
    }
    let mut l = Learner {
        names,
        by_action,
        exps: out,
        params: params.clone(),
        state_preds,
        mentioned,
    };
    l.search(on_step)
}

/// A rule's context literals by when they can be checked: `levels[k]`
/// holds those whose variables are all bound once `k` variables are
/// (the action's together, then one deictic variable at a time).
fn levels(rule: &Rule) -> Vec<Vec<usize>> {
    let mut levels = vec![Vec::new(); rule.vars.max(rule.arity) + 1];
    for (i, (_, _, vs)) in rule.context.iter().enumerate() {
        let need = vs
            .iter()
            .filter(|&&v| v < CONST)
            .map(|&v| v as usize + 1)
            .max()
            .unwrap_or(0)
            .max(rule.arity);
        if let Some(l) = levels.get_mut(need) {
            l.push(i);
        }
    }
    levels
}

/// Binds `vars` beyond the action's to objects so that the context holds;
/// returns the bindings found, at most two. `levels` is [`levels`]`(rule)`;
/// each literal is checked once its variables are bound, with `scratch`
/// for the ground atom.
fn bindings(rule: &Rule, levels: &[Vec<usize>], e: &Exp, scratch: &mut GAtom) -> Vec<Vec<u32>> {
    let (p, args) = &e.action;
    if *p != rule.action || args.len() != rule.arity {
        return Vec::new();
    }
    let mut b: Vec<u32> = Vec::with_capacity(rule.vars);
    for (i, a) in args.iter().enumerate() {
        if b[..i].contains(a) {
            return Vec::new();
        }
        b.push(*a);
    }
    let mut out = Vec::new();
    fn holds(rule: &Rule, lits: &[usize], b: &[u32], e: &Exp, g: &mut GAtom) -> bool {
        lits.iter().all(|&i| {
            let (pos, p, vs) = &rule.context[i];
            g.0 = *p;
            g.1.clear();
            g.1.extend(vs.iter().map(|&v| arg_object(v, b).expect("bound")));
            let here = match &e.packed {
                // Every atom of the state packs: one that does not is not there.
                Some(keys) => pack(g.0, &g.1).is_some_and(|k| keys.contains(&k)),
                None => e.state.contains(g),
            };
            here == *pos
        })
    }
    struct Search<'a> {
        rule: &'a Rule,
        levels: &'a [Vec<usize>],
        e: &'a Exp,
    }
    fn rec(s: &Search, b: &mut Vec<u32>, out: &mut Vec<Vec<u32>>, g: &mut GAtom) {
        if b.len() == s.rule.vars {
            out.push(b.clone());
            return;
        }
        for &o in &s.e.objects {
            if out.len() >= 2 {
                return;
            }
            if b.contains(&o) {
                continue;
            }
            b.push(o);
            if holds(s.rule, &s.levels[b.len()], b, s.e, g) {
                rec(s, b, out, g);
            }
            b.pop();
        }
    }
    if !holds(rule, &levels[rule.arity], &b, e, scratch) {
        return out;
    }
    let s = Search { rule, levels, e };
    rec(&s, &mut b, &mut out, scratch);
    out
}

fn ground(lits: &[LLit], b: &[u32]) -> Option<(Vec<GAtom>, Vec<GAtom>)> {
    let mut add = Vec::new();
    let mut del = Vec::new();
    for (pos, p, vs) in lits {
        let g = (
            *p,
            vs.iter()
                .map(|&v| arg_object(v, b))
                .collect::<Option<Vec<u32>>>()?,
        );
        if *pos {
            add.push(g);
        } else {
            del.push(g);
        }
    }
    add.sort();
    del.sort();
    Some((add, del))
}

impl Learner {
    /// Lifts an experience's changes under a binding (object -> variable);
    /// `None` when a changed object has no variable.
    fn lift_changes(&self, e: &Exp, b: &[u32]) -> Option<Vec<LLit>> {
        let var = |o: u32| b.iter().position(|&x| x == o).map(|i| i as u32);
        let mut out = Vec::new();
        for (pos, list) in [(true, &e.add), (false, &e.del)] {
            for (p, args) in list {
                let vs = args.iter().map(|&o| var(o)).collect::<Option<Vec<u32>>>()?;
                out.push((pos, *p, vs));
            }
        }
        out.sort();
        Some(out)
    }

    /// Completes a rule: its coverage, outcomes (by counting) and the
    /// probability it gives each covered experience. `None` if it covers
    /// nothing.
    fn finish(&self, mut r: Rule) -> Option<Rule> {
        let mut covered: Vec<(usize, Vec<u32>)> = Vec::new();
        let levels = levels(&r);
        let mut scratch: GAtom = (0, Vec::new());
        let mine = self.by_action.get(&(r.action, r.arity));
        for &i in mine.map_or(&[][..], |v| &v[..]) {
            let e = &self.exps[i];
            let bs = bindings(&r, &levels, e, &mut scratch);
            if bs.len() == 1 {
                covered.push((i, bs.into_iter().next().expect("one")));
            }
        }
        if covered.is_empty() {
            return None;
        }
        let mut counts: Vec<(Vec<LLit>, usize)> = Vec::new();
        let mut noise = 0usize;
        for (i, b) in &covered {
            match self.lift_changes(&self.exps[*i], b) {
                Some(ch) => match counts.iter_mut().find(|(c, _)| *c == ch) {
                    Some(e) => e.1 += 1,
                    None => counts.push((ch, 1)),
                },
                None => noise += 1,
            }
        }
        let n = covered.len() as f64;
        let p_noise = (noise as f64 / n).max(1e-6);
        let scale = 1.0 - if noise == 0 { p_noise } else { 0.0 };
        r.outcomes = counts
            .into_iter()
            .map(|(c, k)| (k as f64 / n * scale, c))
            .collect();
        r.noise = p_noise;
        r.covered = covered
            .iter()
            .map(|(i, b)| {
                let e = &self.exps[*i];
                let mut p = self.params.p_min * r.noise;
                for (q, o) in &r.outcomes {
                    if let Some((add, del)) = ground(o, b) {
                        if add == e.add && del == e.del {
                            p += q;
                        }
                    }
                }
                (*i, p)
            })
            .collect();
        Some(r)
    }

    fn penalty(&self, rules: &[Rule]) -> f64 {
        let mut literals = 0usize;
        let mut naming = 0usize;
        for r in rules {
            literals += r.context.len() + r.outcomes.iter().map(|(_, o)| o.len()).sum::<usize>();
            naming += r
                .context
                .iter()
                .filter(|(_, _, args)| args.iter().any(|&v| v >= CONST))
                .count();
        }
        self.params.alpha * (literals as f64 + (self.params.constant_cost - 1.0) * naming as f64)
    }

    /// S(R), with the default rule recomputed for the experiences no rule
    /// covers alone.
    fn score(&self, rules: &[Rule]) -> f64 {
        let n = self.exps.len();
        let mut cover: Vec<(u8, f64)> = vec![(0, 0.0); n];
        for r in rules {
            for &(i, p) in &r.covered {
                let c = &mut cover[i];
                c.0 = c.0.saturating_add(1);
                c.1 = p;
            }
        }
        let default: Vec<usize> = (0..n).filter(|&i| cover[i].0 != 1).collect();
        let changed = default
            .iter()
            .filter(|&&i| !self.exps[i].add.is_empty() || !self.exps[i].del.is_empty())
            .count();
        let p_change = if default.is_empty() {
            0.5
        } else {
            (changed as f64 / default.len() as f64).clamp(0.05, 0.95)
        };
        let mut ll = 0.0;
        for (i, c) in cover.iter().enumerate() {
            ll += if c.0 == 1 {
                c.1.max(1e-300).ln()
            } else if self.exps[i].add.is_empty() && self.exps[i].del.is_empty() {
                ((1.0 - p_change) * 100.0 * self.params.p_min_default).ln()
            } else {
                (p_change * self.params.p_min_default).ln()
            };
        }
        ll - self.penalty(rules)
    }

    /// A rule explaining experience `i`: its action's arguments and up to
    /// `max_deictic` other changed objects as variables; the context every
    /// literal over those variables, as it holds in the state.
    fn explain(&self, i: usize) -> Option<Rule> {
        let e = &self.exps[i];
        let mut b: Vec<u32> = e.action.1.clone();
        let mut seen = b.clone();
        seen.sort_unstable();
        seen.dedup();
        if seen.len() != b.len() {
            return None;
        }
        for (_, args) in e.add.iter().chain(&e.del) {
            for &o in args {
                if !b.contains(&o) {
                    if b.len() - e.action.1.len() >= self.params.max_deictic {
                        return None;
                    }
                    b.push(o);
                }
            }
        }
        // Every literal over the bound objects: positive where it holds,
        // negated where it does not.
        let mut context: Vec<LLit> = Vec::new();
        for &p in &self.state_preds {
            let k = self.names.arity[p as usize];
            let mut tuple = vec![0u32; k];
            loop {
                if k == 0 || tuple.iter().all(|&t| (t as usize) < b.len()) {
                    let g = (p, tuple.iter().map(|&t| b[t as usize]).collect::<Vec<_>>());
                    context.push((e.state.contains(&g), p, tuple.clone()));
                }
                // Next tuple of variables.
                let mut j = 0;
                while j < k {
                    tuple[j] += 1;
                    if (tuple[j] as usize) < b.len() {
                        break;
                    }
                    tuple[j] = 0;
                    j += 1;
                }
                if j == k {
                    break;
                }
            }
        }
        context.sort();
        let r = Rule {
            action: e.action.0,
            arity: e.action.1.len(),
            vars: b.len(),
            context,
            outcomes: Vec::new(),
            noise: 0.0,
            covered: Vec::new(),
        };
        self.finish(r)
    }

    /// `rules` with `new` integrated: the rules sharing a covered
    /// experience with it are removed.
    fn integrate(&self, rules: &[Rule], skip: Option<usize>, new: Rule) -> Vec<Rule> {
        let mine: rustc_hash::FxHashSet<usize> = new.covered.iter().map(|c| c.0).collect();
        let mut out: Vec<Rule> = rules
            .iter()
            .enumerate()
            .filter(|(j, r)| Some(*j) != skip && !r.covered.iter().any(|c| mine.contains(&c.0)))
            .map(|(_, r)| r.clone())
            .collect();
        out.push(new);
        out
    }

    /// Removes the variables the context no longer mentions (they must not
    /// appear in outcomes either: outcomes are relearned).
    fn compact(&self, mut r: Rule) -> Option<Rule> {
        let mut used = vec![false; r.vars];
        for v in 0..r.arity {
            used[v] = true;
        }
        for (_, _, vs) in &r.context {
            for &v in vs.iter().filter(|&&v| v < CONST) {
                used[v as usize] = true;
            }
        }
        let mut map = vec![u32::MAX; r.vars];
        let mut n = 0;
        for v in 0..r.vars {
            if used[v] {
                map[v] = n;
                n += 1;
            }
        }
        for (_, _, vs) in r.context.iter_mut() {
            for v in vs.iter_mut().filter(|v| **v < CONST) {
                *v = map[*v as usize];
            }
        }
        r.vars = n as usize;
        self.finish(r)
    }

    /// The literals AddLiterals and AddReferences may add to `r`: (whether
    /// it brings a new variable, the literal).
    fn additions(&self, r: &Rule) -> Vec<(bool, LLit)> {
        let mut out = Vec::new();
        // Literals naming one object (a constant) of a one-place
        // predicate: `vehicle-at(l-1-3)`, for effects that depend on a
        // particular object.
        if self.params.constants {
            for &p in &self.state_preds {
                if self.names.arity[p as usize] != 1 {
                    continue;
                }
                for o in 0..self.names.objects.len() as u32 {
                    if !self.mentioned[p as usize].contains(&o) {
                        continue;
                    }
                    for pos in [true, false] {
                        let l = (pos, p, vec![CONST + o]);
                        let opposite = (!pos, p, vec![CONST + o]);
                        if !r.context.contains(&l) && !r.context.contains(&opposite) {
                            out.push((false, l));
                        }
                    }
                }
            }
        }
        for &p in &self.state_preds {
            let k = self.names.arity[p as usize];
            // Tuples over the rule's variables and one new one (index r.vars).
            let n = r.vars + 1;
            let mut tuple = vec![0u32; k];
            loop {
                let fresh = tuple.iter().any(|&t| t as usize == r.vars);
                if fresh {
                    if r.vars - r.arity < self.params.max_deictic {
                        out.push((true, (true, p, tuple.clone())));
                    }
                } else {
                    for pos in [true, false] {
                        let l = (pos, p, tuple.clone());
                        let opposite = (!pos, p, tuple.clone());
                        if !r.context.contains(&l) && !r.context.contains(&opposite) {
                            out.push((false, l));
                        }
                    }
                }
                let mut j = 0;
                while j < k {
                    tuple[j] += 1;
                    if (tuple[j] as usize) < n {
                        break;
                    }
                    tuple[j] = 0;
                    j += 1;
                }
                if j == k {
                    break;
                }
            }
        }
        out
    }

    fn search(&mut self, on_step: &mut dyn FnMut(usize, f64)) -> Result<Learned, LearnError> {
        let mut rules: Vec<Rule> = Vec::new();
        let mut best = self.score(&rules);
        let mut tried_explain = vec![false; self.exps.len()];
        let mut steps = 0;
        while steps < self.params.max_steps {
            let mut cand: Option<(f64, Vec<Rule>)> = None;
            let mut consider = |c: Vec<Rule>, this: &Learner| {
                let s = this.score(&c);
                if s > best + 1e-9 && cand.as_ref().is_none_or(|(b, _)| s > *b) {
                    cand = Some((s, c));
                }
            };
            // ExplainExperiences: the next experience only the default
            // rule covers.
            let mut covered = vec![0u8; self.exps.len()];
            for r in &rules {
                for c in &r.covered {
                    covered[c.0] = covered[c.0].saturating_add(1);
                }
            }
            if let Some(i) = (0..self.exps.len()).find(|&i| covered[i] != 1 && !tried_explain[i]) {
                tried_explain[i] = true;
                if let Some(r) = self.explain(i) {
                    consider(self.integrate(&rules, None, r), self);
                }
            }
            // DropContextLiterals, DropReferences, DropRules.
            for (j, r) in rules.iter().enumerate() {
                for k in 0..r.context.len() {
                    let mut r2 = r.clone();
                    r2.context.remove(k);
                    if let Some(r2) = self.compact(r2) {
                        consider(self.integrate(&rules, Some(j), r2), self);
                    }
                }
                for v in r.arity..r.vars {
                    let mut r2 = r.clone();
                    r2.context.retain(|(_, _, vs)| !vs.contains(&(v as u32)));
                    if let Some(r2) = self.compact(r2) {
                        consider(self.integrate(&rules, Some(j), r2), self);
                    }
                }
                // AddLiterals (over the rule's variables, either sign) and
                // AddReferences (a positive literal with a new variable).
                let adds = self.additions(r);
                // SplitOnLiterals: the rule with l and the rule with ¬l.
                for (fresh, lit) in &adds {
                    if *fresh || !lit.0 {
                        continue;
                    }
                    let halves: Vec<Rule> = [true, false]
                        .into_iter()
                        .filter_map(|pos| {
                            let mut h = r.clone();
                            h.context.push((pos, lit.1, lit.2.clone()));
                            h.context.sort();
                            self.finish(h)
                        })
                        .collect();
                    if halves.len() == 2 {
                        let mut it = halves.into_iter();
                        let first = self.integrate(&rules, Some(j), it.next().expect("two"));
                        consider(self.integrate(&first, None, it.next().expect("two")), self);
                    }
                }
                for (add, lit) in &adds {
                    let mut r2 = r.clone();
                    if *add {
                        r2.vars += 1;
                    }
                    r2.context.push(lit.clone());
                    r2.context.sort();
                    if let Some(r2) = self.finish(r2) {
                        consider(self.integrate(&rules, Some(j), r2), self);
                    }
                }
                let mut without = rules.clone();
                without.remove(j);
                consider(without, self);
            }
            match cand {
                Some((s, c)) => {
                    rules = c;
                    best = s;
                    steps += 1;
                    on_step(steps, best);
                    // A changed rule set may let earlier experiences be
                    // explained after all.
                    tried_explain.iter_mut().for_each(|t| *t = false);
                }
                None => {
                    if tried_explain
                        .iter()
                        .enumerate()
                        .all(|(i, &t)| t || covered[i] == 1)
                    {
                        break;
                    }
                }
            }
        }
        Ok(Learned {
            rules: self.to_file(&rules),
            score: best,
            steps,
        })
    }

    fn to_file(&self, rules: &[Rule]) -> RuleFile {
        let var_name = |v: u32| -> String {
            const N: [&str; 6] = ["X", "Y", "Z", "V", "W", "U"];
            N.get(v as usize)
                .map(|s| s.to_string())
                .unwrap_or_else(|| format!("X{v}"))
        };
        let atom = |p: u32, vs: &[u32]| Atom {
            name: self.names.preds[p as usize].clone(),
            args: vs
                .iter()
                .map(|&v| {
                    if v >= CONST {
                        Term::Const(self.names.objects[(v - CONST) as usize].clone())
                    } else {
                        Term::Var(var_name(v))
                    }
                })
                .collect(),
            span: Default::default(),
        };
        let lit = |(pos, p, vs): &LLit| Literal {
            positive: *pos,
            atom: atom(*p, vs),
            span: Default::default(),
        };
        let mut out = vec![NdrRule {
            action: Atom {
                name: "default".into(),
                args: Vec::new(),
                span: Default::default(),
            },
            context: Vec::new(),
            outcomes: vec![
                Outcome {
                    prob: 0.5,
                    kind: OutcomeKind::NoChange,
                    span: Default::default(),
                },
                Outcome {
                    prob: 0.5,
                    kind: OutcomeKind::Noise,
                    span: Default::default(),
                },
            ],
            span: Default::default(),
        }];
        let mut sorted: Vec<&Rule> = rules.iter().collect();
        sorted.sort_by(|a, b| {
            (&self.names.preds[a.action as usize], &a.context)
                .cmp(&(&self.names.preds[b.action as usize], &b.context))
        });
        for r in sorted {
            let mut outcomes: Vec<Outcome> = r
                .outcomes
                .iter()
                .map(|(p, o)| Outcome {
                    prob: *p,
                    kind: if o.is_empty() {
                        OutcomeKind::NoChange
                    } else {
                        OutcomeKind::Changes(o.iter().map(lit).collect())
                    },
                    span: Default::default(),
                })
                .collect();
            outcomes.push(Outcome {
                prob: r.noise,
                kind: OutcomeKind::Noise,
                span: Default::default(),
            });
            out.push(NdrRule {
                action: atom(r.action, &(0..r.arity as u32).collect::<Vec<_>>()),
                context: r.context.iter().map(lit).collect(),
                outcomes,
                span: Default::default(),
            });
        }
        RuleFile { rules: out }
    }
}
