//! NDR rules as a PPDDL domain, with the rules' ground meaning kept
//! exactly (`semantics.rs`): one PPDDL action per action symbol, and per
//! rule a conditional probabilistic effect that fires when that rule is
//! the only one covering the action:
//!
//! - a rule *covers* when its context holds under exactly one binding of
//!   its deictic variables, all of a rule's variables naming distinct
//!   objects: `U_r = ∃D (ctx ∧ distinct) ∧ ¬∃D,D′ (D ≠ D′ ∧ ctx(D) ∧ ctx(D′) ∧ …)`;
//! - rule r's outcomes apply when `U_r ∧ ⋀_{r′ ≠ r} ¬U_r′`, under a
//!   `forall` over its deictic variables (the unique binding);
//! - noise and `<no-change>` change nothing: their probability is the mass
//!   PPDDL leaves out of a `probabilistic` effect. The default rule changes
//!   nothing either, so it needs no effect.
//!
//! - per-object rules (`move-stacks(X)` beside `move-stacks()`) go into
//!   the action with one argument less, under a `forall` over that last
//!   argument: each object under its own rules (their distinctness
//!   conditions keep the action's arguments out).
//!
//! Refused (with the reason): constants among an action's arguments.

use super::{Atom, Literal, NdrRule, OutcomeKind, RuleFile, Term};
use std::collections::BTreeMap;
use std::fmt::Write;

fn pddl_name(s: &str) -> String {
    s.to_ascii_lowercase().replace('_', "-")
}

/// A rule's variables renamed: action arguments `?a1..`, deictic `?d1..`
/// (with a suffix per copy when a formula needs two bindings).
struct Vars {
    action: BTreeMap<String, String>,
    deictic: Vec<(String, String)>,
}

impl Vars {
    fn of(r: &NdrRule) -> Vars {
        let mut action = BTreeMap::new();
        for (i, t) in r.action.args.iter().enumerate() {
            if let Term::Var(v) = t {
                action.entry(v.clone()).or_insert(format!("?a{}", i + 1));
            }
        }
        let mut deictic: Vec<(String, String)> = Vec::new();
        for l in &r.context {
            for t in &l.atom.args {
                if let Term::Var(v) = t {
                    if !action.contains_key(v) && !deictic.iter().any(|(w, _)| w == v) {
                        let n = format!("?d{}", deictic.len() + 1);
                        deictic.push((v.clone(), n));
                    }
                }
            }
        }
        Vars { action, deictic }
    }

    fn name(&self, v: &str, copy: &str) -> String {
        if let Some(n) = self.action.get(v) {
            return n.clone();
        }
        match self.deictic.iter().find(|(w, _)| w == v) {
            Some((_, n)) => format!("{n}{copy}"),
            // An outcome variable nothing binds: the checker reports it
            // (E0105); keep a name so the text stays well formed.
            None => format!("?{}", pddl_name(v)),
        }
    }

    fn deictic_names(&self, copy: &str) -> Vec<String> {
        self.deictic
            .iter()
            .map(|(_, n)| format!("{n}{copy}"))
            .collect()
    }

    /// Every pair of the rule's variables names distinct objects.
    fn distinct(&self, copy: &str) -> Vec<String> {
        let mut all: Vec<String> = self.action.values().cloned().collect();
        all.sort();
        all.dedup();
        all.extend(self.deictic_names(copy));
        let mut out = Vec::new();
        for i in 0..all.len() {
            for j in i + 1..all.len() {
                out.push(format!("(not (= {} {}))", all[i], all[j]));
            }
        }
        out
    }
}

fn atom(a: &Atom, vars: &Vars, copy: &str) -> String {
    let mut s = format!("({}", pddl_name(&a.name));
    for t in &a.args {
        s.push(' ');
        match t {
            Term::Var(v) => s.push_str(&vars.name(v, copy)),
            Term::Const(c) => s.push_str(&pddl_name(c)),
        }
    }
    s.push(')');
    s
}

fn literal(l: &Literal, vars: &Vars, copy: &str) -> String {
    if l.positive {
        atom(&l.atom, vars, copy)
    } else {
        format!("(not {})", atom(&l.atom, vars, copy))
    }
}

fn and(parts: Vec<String>) -> String {
    match parts.len() {
        0 => "(and)".into(),
        1 => parts.into_iter().next().expect("one"),
        _ => format!("(and {})", parts.join(" ")),
    }
}

/// The context with the distinctness conditions, for one copy of the
/// deictic variables.
fn context(r: &NdrRule, vars: &Vars, copy: &str) -> Vec<String> {
    let mut parts: Vec<String> = r.context.iter().map(|l| literal(l, vars, copy)).collect();
    parts.extend(vars.distinct(copy));
    parts
}

/// U_r: the rule covers (a unique binding of its deictic variables). Its
/// quantified variables are copies (`?d1e`, `?d1f`), apart from the names
/// the effect's `forall` binds.
fn covers(r: &NdrRule, vars: &Vars) -> String {
    if vars.deictic.is_empty() {
        return and(context(r, vars, ""));
    }
    let one = format!(
        "(exists ({}) {})",
        vars.deictic_names("e").join(" "),
        and(context(r, vars, "e"))
    );
    let mut both = context(r, vars, "e");
    both.extend(context(r, vars, "f"));
    let differ: Vec<String> = vars
        .deictic_names("e")
        .iter()
        .zip(vars.deictic_names("f"))
        .map(|(x, y)| format!("(not (= {x} {y}))"))
        .collect();
    both.push(if differ.len() == 1 {
        differ[0].clone()
    } else {
        format!("(or {})", differ.join(" "))
    });
    let mut names = vars.deictic_names("e");
    names.extend(vars.deictic_names("f"));
    let two = format!("(exists ({}) {})", names.join(" "), and(both));
    format!("(and {one} (not {two}))")
}

fn number(p: f64) -> String {
    let s = format!("{p:.6}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s.is_empty() {
        "0".into()
    } else {
        s.to_string()
    }
}

/// The PPDDL domain `name` of a rule set.
/// What a rule file says that a PPDDL domain cannot.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ToPpddlError {
    /// A rule's action has a constant argument (the rule, as written).
    #[error("the rule for `{0}` has a constant among the action's arguments; PPDDL action parameters are variables")]
    ConstantArgument(String),
    /// An action with rules of `n - 1` and `n` arguments, where not every
    /// `n`-argument rule is a per-object rule.
    #[error("`{action}` has rules with {} and {n} arguments, and not every rule with {n} ends in a variable (a per-object rule)", n - 1)]
    MixedArities { action: String, n: usize },
}

pub fn to_ppddl(f: &RuleFile, name: &str) -> Result<String, ToPpddlError> {
    let mut preds: BTreeMap<String, usize> = BTreeMap::new();
    let mut constants: Vec<String> = Vec::new();
    let mut note = |a: &Atom| {
        preds.entry(pddl_name(&a.name)).or_insert(a.args.len());
        for t in &a.args {
            if let Term::Const(c) = t {
                let c = pddl_name(c);
                if !constants.contains(&c) {
                    constants.push(c);
                }
            }
        }
    };
    let mut actions: BTreeMap<(String, usize), Vec<&NdrRule>> = BTreeMap::new();
    for r in f.rules.iter().filter(|r| !r.is_default()) {
        if r.action.args.iter().any(|t| matches!(t, Term::Const(_))) {
            return Err(ToPpddlError::ConstantArgument(super::atom_text(&r.action)));
        }
        for l in &r.context {
            note(&l.atom);
        }
        for o in &r.outcomes {
            if let OutcomeKind::Changes(ls) = &o.kind {
                for l in ls {
                    note(&l.atom);
                }
            }
        }
        actions
            .entry((pddl_name(&r.action.name), r.action.args.len()))
            .or_default()
            .push(r);
    }
    let mut s = String::new();
    let _ = writeln!(
        s,
        "; Written by relplan from NDR rules: each rule's outcomes apply when it is"
    );
    let _ = writeln!(
        s,
        "; the only rule covering the action (a unique binding of its deictic"
    );
    let _ = writeln!(
        s,
        "; variables); noise and no-change are the probability left out."
    );
    let _ = writeln!(s, "(define (domain {})", pddl_name(name));
    let _ = writeln!(
        s,
        "  (:requirements :probabilistic-effects :conditional-effects :negative-preconditions :equality :existential-preconditions :universal-effects)"
    );
    if !constants.is_empty() {
        let _ = writeln!(s, "  (:constants {})", constants.join(" "));
    }
    s.push_str("  (:predicates");
    for (p, n) in &preds {
        let args: Vec<String> = (1..=*n).map(|i| format!("?x{i}")).collect();
        if args.is_empty() {
            let _ = write!(s, " ({p})");
        } else {
            let _ = write!(s, " ({p} {})", args.join(" "));
        }
    }
    s.push_str(")\n");
    // Per-object rules (`move-stacks(X)` beside `move-stacks()`; see
    // `semantics`) belong to the action with one argument less.
    let mut each: BTreeMap<(String, usize), Vec<&NdrRule>> = BTreeMap::new();
    let keys: Vec<(String, usize)> = actions.keys().cloned().collect();
    for (a, n) in keys {
        if n > 0 && actions.contains_key(&(a.clone(), n - 1)) {
            let rules = actions.remove(&(a.clone(), n)).unwrap_or_default();
            let all_each = rules
                .iter()
                .all(|r| matches!(r.action.args.last(), Some(Term::Var(_))));
            if !all_each {
                return Err(ToPpddlError::MixedArities { action: a, n });
            }
            each.insert((a, n - 1), rules);
        }
    }
    for ((a, n), rules) in &actions {
        let params: Vec<String> = (1..=*n).map(|i| format!("?a{i}")).collect();
        let _ = writeln!(s, "  (:action {a}");
        let _ = writeln!(s, "    :parameters ({})", params.join(" "));
        let mut effects = rule_effects(rules);
        if let Some(per) = each.get(&(a.clone(), *n)) {
            // Each object that is not an argument, under its own rules.
            let o = format!("?a{}", n + 1);
            let effs = rule_effects(per);
            if !effs.is_empty() {
                effects.push(format!("(forall ({o}) {})", and(effs)));
            }
        }
        let _ = writeln!(s, "    :effect {})", and(effects));
    }
    s.push_str(")\n");
    Ok(s)
}

/// The conditional effects of one action's rules: each rule's outcomes
/// when it is the only one of them that covers.
fn rule_effects(rules: &[&NdrRule]) -> Vec<String> {
    let vars: Vec<Vars> = rules.iter().map(|r| Vars::of(r)).collect();
    let covers: Vec<String> = rules.iter().zip(&vars).map(|(r, v)| covers(r, v)).collect();
    let mut effects = Vec::new();
    for (i, r) in rules.iter().enumerate() {
        let v = &vars[i];
        let mut branches = Vec::new();
        for o in &r.outcomes {
            if let OutcomeKind::Changes(ls) = &o.kind {
                if ls.is_empty() || o.prob <= 0.0 {
                    continue;
                }
                let lits: Vec<String> = ls.iter().map(|l| literal(l, v, "")).collect();
                branches.push(format!("{} {}", number(o.prob), and(lits)));
            }
        }
        if branches.is_empty() {
            continue;
        }
        let mut cond = vec![covers[i].clone()];
        for (j, c) in covers.iter().enumerate() {
            if j != i {
                cond.push(format!("(not {c})"));
            }
        }
        if !v.deictic.is_empty() {
            cond.push(and(context(r, v, "")));
        }
        let eff = format!(
            "(when {} (probabilistic {}))",
            and(cond),
            branches.join(" ")
        );
        effects.push(if v.deictic.is_empty() {
            eff
        } else {
            format!("(forall ({}) {eff})", v.deictic_names("").join(" "))
        });
    }
    effects
}
