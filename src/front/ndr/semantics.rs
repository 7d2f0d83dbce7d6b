//! The ground meaning of NDR rules (Pasula et al. 2007, as libPRADA
//! applies them): a rule covers an action in a state when its action
//! matches and its context holds with exactly one binding of its deictic
//! variables (distinct variables name distinct objects); exactly one
//! covering non-default rule gives the outcomes, otherwise the default rule
//! does. Noise and `<no-change>` leave the state as it is, as planners read
//! them.
//!
//! **Per-object rules** (relplan's extension, for actions that take no
//! arguments but change many objects, such as carrying every pile off a
//! table): a rule whose action has one more argument than the action done,
//! `move-stacks(X)` for `move-stacks()`, says what the action does to each
//! object X. For every object o that is not an argument of the action, the
//! unique covering rule of `move-stacks(o)` gives o's outcome (nothing
//! changes for o when there is none); these outcomes and that of the
//! action's own rules happen independently, and their changes are
//! combined. An action with no per-object rules means what it always
//! meant.

use super::{Literal, NdrRule, OutcomeKind, RuleFile, Term};
use std::collections::{BTreeMap, BTreeSet};

/// A ground atom: predicate and arguments.
pub type GAtom = (String, Vec<String>);
/// A state: the atoms that hold (closed world).
pub type NState = BTreeSet<GAtom>;

type Binding = BTreeMap<String, String>;

fn ground(l: &Literal, b: &Binding) -> GAtom {
    (
        l.atom.name.clone(),
        l.atom
            .args
            .iter()
            .map(|t| match t {
                Term::Var(v) => b.get(v).cloned().unwrap_or_default(),
                Term::Const(c) => c.clone(),
            })
            .collect(),
    )
}

/// The action's binding of a rule's action variables, if it matches.
fn bind_action(r: &NdrRule, action: &GAtom) -> Option<Binding> {
    if r.action.name != action.0 || r.action.args.len() != action.1.len() {
        return None;
    }
    let mut b = Binding::new();
    for (t, v) in r.action.args.iter().zip(&action.1) {
        match t {
            Term::Const(c) if c != v => return None,
            Term::Const(_) => {}
            Term::Var(x) => match b.get(x) {
                Some(w) if w != v => return None,
                Some(_) => {}
                None => {
                    if b.values().any(|w| w == v) {
                        return None; // distinct variables, distinct objects
                    }
                    b.insert(x.clone(), v.clone());
                }
            },
        }
    }
    Some(b)
}

/// The bindings of the deictic variables (in context order) under which
/// the whole context holds; stops after two (only uniqueness matters).
fn context_bindings(r: &NdrRule, s: &NState, b: Binding, objects: &[String]) -> Vec<Binding> {
    let mut deictic: Vec<String> = Vec::new();
    for l in &r.context {
        for t in &l.atom.args {
            if let Term::Var(v) = t {
                if !b.contains_key(v) && !deictic.contains(v) {
                    deictic.push(v.clone());
                }
            }
        }
    }
    let mut out = Vec::new();
    fn rec(
        r: &NdrRule,
        s: &NState,
        b: &mut Binding,
        rest: &[String],
        objects: &[String],
        out: &mut Vec<Binding>,
    ) {
        if out.len() >= 2 {
            return;
        }
        match rest.split_first() {
            None => {
                if r.context
                    .iter()
                    .all(|l| s.contains(&ground(l, b)) == l.positive)
                {
                    out.push(b.clone());
                }
            }
            Some((v, more)) => {
                for o in objects {
                    if b.values().any(|w| w == o) {
                        continue;
                    }
                    b.insert(v.clone(), o.clone());
                    rec(r, s, b, more, objects, out);
                    b.remove(v);
                }
            }
        }
    }
    let mut b = b;
    rec(r, s, &mut b, &deictic, objects, &mut out);
    out
}

/// The non-default rules that cover `action` in `s`, each with its
/// binding. `objects` are the objects deictic variables range over.
pub fn covering(
    f: &RuleFile,
    s: &NState,
    action: &GAtom,
    objects: &[String],
) -> Vec<(usize, Binding)> {
    let mut out = Vec::new();
    for (i, r) in f.rules.iter().enumerate() {
        if r.is_default() {
            continue;
        }
        if let Some(b) = bind_action(r, action) {
            let bs = context_bindings(r, s, b, objects);
            if bs.len() == 1 {
                out.push((i, bs.into_iter().next().expect("one binding")));
            }
        }
    }
    out
}

/// Which rule gives one part of an action's effect.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Part {
    /// The unique covering rule, by index.
    Rule(usize),
    /// The action's default rule: no unique covering rule.
    Default,
    /// No unique per-object rule covers one object.
    EachDefault,
}

/// Whether `r` is a per-object rule of `action` (see the module's doc).
pub fn is_each_rule(r: &NdrRule, action: &GAtom) -> bool {
    r.action.name == action.0
        && r.action.args.len() == action.1.len() + 1
        && matches!(r.action.args.last(), Some(Term::Var(_)))
}

/// The action with one more argument, `o`: how per-object rules see it.
pub fn each_action(action: &GAtom, o: &str) -> GAtom {
    let mut a = action.clone();
    a.1.push(o.to_string());
    a
}

/// The objects per-object rules range over for `action`: none when the
/// rules have no per-object rule for it, else every object that is not
/// one of its arguments.
pub fn each_objects<'o>(f: &RuleFile, action: &GAtom, objects: &'o [String]) -> Vec<&'o String> {
    if !f.rules.iter().any(|r| is_each_rule(r, action)) {
        return Vec::new();
    }
    objects.iter().filter(|o| !action.1.contains(o)).collect()
}

/// The distribution over next states when `action` is taken in `s`:
/// (probability, next state), equal states merged, in outcome order. With
/// no unique covering rule and no default rule, nothing changes.
pub fn transition(
    f: &RuleFile,
    s: &NState,
    action: &GAtom,
    objects: &[String],
) -> Vec<(f64, NState)> {
    covered_transition(f, s, action, objects).1
}

/// The rules that give each part of `action`'s effect in `s`: the
/// action's own (a rule, or its default rule), then one per object of
/// [`each_objects`], in that order.
pub fn parts(f: &RuleFile, s: &NState, action: &GAtom, objects: &[String]) -> Vec<Part> {
    let mut out = vec![match covering(f, s, action, objects).as_slice() {
        [(i, _)] => Part::Rule(*i),
        _ => Part::Default,
    }];
    for o in each_objects(f, action, objects) {
        out.push(
            match covering(f, s, &each_action(action, o), objects).as_slice() {
                [(i, _)] => Part::Rule(*i),
                _ => Part::EachDefault,
            },
        );
    }
    out
}

/// [`transition`], with the rules that give it ([`parts`]).
pub fn covered_transition(
    f: &RuleFile,
    s: &NState,
    action: &GAtom,
    objects: &[String],
) -> (Vec<Part>, Vec<(f64, NState)>) {
    covered_transition_pruned(f, s, action, objects, 0.0)
}

/// [`covered_transition`], where each object's outcomes less likely than
/// `min_each` are dropped (and the rest scaled up to sum to one): a
/// planner's approximation. Per-object outcomes multiply, so rare ones
/// (the learner's noise, 10⁻⁶) would otherwise make every mixture of
/// objects that did and did not change a state of its own. The action's
/// own outcomes are never dropped; 0 drops nothing.
pub fn covered_transition_pruned(
    f: &RuleFile,
    s: &NState,
    action: &GAtom,
    objects: &[String],
    min_each: f64,
) -> (Vec<Part>, Vec<(f64, NState)>) {
    let (part, mut out) = own_transition(f, s, action, objects);
    let mut parts = vec![part];
    for o in each_objects(f, action, objects) {
        let a = each_action(action, o);
        let cover = covering(f, s, &a, objects);
        let [(i, b)] = cover.as_slice() else {
            parts.push(Part::EachDefault);
            continue;
        };
        parts.push(Part::Rule(*i));
        let mut changes = outcome_changes(&f.rules[*i], b);
        if min_each > 0.0 {
            changes.retain(|(p, _)| *p >= min_each);
            let total: f64 = changes.iter().map(|(p, _)| p).sum();
            if total <= 0.0 {
                changes = vec![(1.0, Vec::new())];
            } else {
                for c in &mut changes {
                    c.0 /= total;
                }
            }
        }
        let mut next: Vec<(f64, NState)> = Vec::with_capacity(out.len() * changes.len());
        for (p, st) in &out {
            for (q, ch) in &changes {
                let mut n = st.clone();
                apply(&mut n, ch);
                match next.iter_mut().find(|(_, m)| *m == n) {
                    Some(e) => e.0 += p * q,
                    None => next.push((p * q, n)),
                }
            }
        }
        out = next;
    }
    (parts, out)
}

/// A rule's outcomes as (probability, ground changes), noise (and what the
/// file leaves out) as no change.
fn outcome_changes(rule: &NdrRule, b: &Binding) -> Vec<(f64, Vec<(bool, GAtom)>)> {
    let mut out: Vec<(f64, Vec<(bool, GAtom)>)> = Vec::new();
    let mut total = 0.0;
    for o in &rule.outcomes {
        total += o.prob;
        if o.prob <= 0.0 {
            continue;
        }
        let ch: Vec<(bool, GAtom)> = match &o.kind {
            OutcomeKind::Changes(ls) => ls.iter().map(|l| (l.positive, ground(l, b))).collect(),
            _ => Vec::new(),
        };
        out.push((o.prob, ch));
    }
    if total < 1.0 {
        out.push((1.0 - total, Vec::new()));
    }
    out
}

/// Deletions first, then additions.
fn apply(s: &mut NState, changes: &[(bool, GAtom)]) {
    for (_, a) in changes.iter().filter(|c| !c.0) {
        s.remove(a);
    }
    for (_, a) in changes.iter().filter(|c| c.0) {
        s.insert(a.clone());
    }
}

/// The distribution the action's own rules give (its unique covering
/// rule, or its default rule), without per-object rules.
fn own_transition(
    f: &RuleFile,
    s: &NState,
    action: &GAtom,
    objects: &[String],
) -> (Part, Vec<(f64, NState)>) {
    let cover = covering(f, s, action, objects);
    let (index, rule, b) = match cover.as_slice() {
        [(i, b)] => (Part::Rule(*i), Some(&f.rules[*i]), b.clone()),
        _ => (
            Part::Default,
            f.rules.iter().find(|r| r.is_default()),
            Binding::new(),
        ),
    };
    let Some(rule) = rule else {
        return (Part::Default, vec![(1.0, s.clone())]);
    };
    let mut out: Vec<(f64, NState)> = Vec::new();
    for (p, ch) in outcome_changes(rule, &b) {
        let mut next = s.clone();
        apply(&mut next, &ch);
        match out.iter_mut().find(|(_, n)| *n == next) {
            Some(e) => e.0 += p,
            None => out.push((p, next)),
        }
    }
    (index, out)
}
