//! The ground meaning of NDR rules (Pasula et al. 2007, as libPRADA
//! applies them): a rule covers an action in a state when its action
//! matches and its context holds with exactly one binding of its deictic
//! variables (distinct variables name distinct objects); exactly one
//! covering non-default rule gives the outcomes, otherwise the default rule
//! does. Noise and `<no-change>` leave the state as it is, as planners read
//! them.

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

/// [`transition`], with the unique covering rule (`None`: the default
/// rule, or none) that gives it.
pub fn covered_transition(
    f: &RuleFile,
    s: &NState,
    action: &GAtom,
    objects: &[String],
) -> (Option<usize>, Vec<(f64, NState)>) {
    let cover = covering(f, s, action, objects);
    let (index, rule, b) = match cover.as_slice() {
        [(i, b)] => (Some(*i), Some(&f.rules[*i]), b.clone()),
        _ => (
            None,
            f.rules.iter().find(|r| r.is_default()),
            Binding::new(),
        ),
    };
    let Some(rule) = rule else {
        return (None, vec![(1.0, s.clone())]);
    };
    let mut out: Vec<(f64, NState)> = Vec::new();
    let total: f64 = rule.outcomes.iter().map(|o| o.prob).sum();
    let mut outcomes: Vec<(f64, Option<&[Literal]>)> = rule
        .outcomes
        .iter()
        .map(|o| {
            (
                o.prob,
                match &o.kind {
                    OutcomeKind::Changes(ls) => Some(ls.as_slice()),
                    _ => None,
                },
            )
        })
        .collect();
    // What the file leaves out is noise (libPRADA's reader adds it).
    if total < 1.0 {
        outcomes.push((1.0 - total, None));
    }
    for (p, changes) in outcomes {
        if p <= 0.0 {
            continue;
        }
        let mut next = s.clone();
        if let Some(ls) = changes {
            for l in ls.iter().filter(|l| !l.positive) {
                next.remove(&ground(l, &b));
            }
            for l in ls.iter().filter(|l| l.positive) {
                next.insert(ground(l, &b));
            }
        }
        match out.iter_mut().find(|(_, n)| *n == next) {
            Some(e) => e.0 += p,
            None => out.push((p, next)),
        }
    }
    (index, out)
}
