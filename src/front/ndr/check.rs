//! Checks of an NDR rule file: outcome probabilities, consistent arities,
//! variables that outcomes use but nothing binds, deictic variables that
//! only negated literals mention, and a second default rule.

use super::{Literal, OutcomeKind, RuleFile, Term};
use crate::diag::{Code, Diagnostic, Diagnostics};
use crate::source::Span;
use std::collections::{BTreeSet, HashMap};

/// How far outcome probabilities may add up above 1 (rounding in files).
pub const TOLERANCE: f64 = 1e-6;

pub fn check(f: &RuleFile, diags: &mut Diagnostics) {
    let mut arity: HashMap<String, (usize, Span)> = HashMap::new();
    let mut default: Option<Span> = None;
    // Per action symbol: its smallest arity, where first seen, and whether
    // a rule with one argument less may still come (the rules seen so far
    // have one arity and end in a variable).
    let mut actions: HashMap<String, (usize, (Span, bool))> = HashMap::new();
    let mut see = |name: &str, n: usize, sp: Span, diags: &mut Diagnostics| match arity.get(name) {
        Some(&(m, first)) if m != n => diags.push(
            Diagnostic::new(
                Code::WrongArity,
                sp,
                format!("`{name}` takes {m} argument(s) elsewhere, {n} here"),
            )
            .with_label(format!("{n} argument(s)"))
            .with_secondary(first, format!("first used with {m}"))
            .with_help("a symbol has one arity throughout the rule file"),
        ),
        Some(_) => {}
        None => {
            arity.insert(name.to_string(), (n, sp));
        }
    };
    for r in &f.rules {
        if r.is_default() {
            if let Some(first) = default {
                diags.push(
                    Diagnostic::new(Code::Duplicate, r.action.span, "a second default rule")
                        .with_label("second default rule")
                        .with_secondary(first, "the first one")
                        .with_help("keep one `default()` rule"),
                );
            }
            default = Some(r.action.span);
        } else {
            // An action's per-object rules take one more argument, a
            // variable (`move-stacks(X)` for `move-stacks()`; see
            // `semantics`): the two arities are one symbol's.
            let n = r.action.args.len();
            let each = matches!(r.action.args.last(), Some(Term::Var(_)));
            match actions.get(&r.action.name).copied() {
                Some((m, _)) if m == n => {}
                Some((m, first)) if (each && n == m + 1) || (n + 1 == m && first.1) => {
                    if n < m {
                        // Two arities now: no third below them.
                        actions.insert(r.action.name.clone(), (n, (r.action.span, false)));
                    }
                }
                Some((m, (first, _))) => diags.push(
                    Diagnostic::new(
                        Code::WrongArity,
                        r.action.span,
                        format!(
                            "`{}` takes {m} argument(s) elsewhere, {n} here",
                            r.action.name
                        ),
                    )
                    .with_label(format!("{n} argument(s)"))
                    .with_secondary(first, format!("first used with {m}"))
                    .with_help(
                        "an action has one arity throughout the rule file, and its per-object rules one more (a variable last)",
                    ),
                ),
                None => {
                    actions.insert(r.action.name.clone(), (n, (r.action.span, each)));
                }
            }
        }
        for l in r.literals() {
            see(&l.atom.name, l.atom.args.len(), l.atom.span, diags);
        }
        // Probabilities.
        let mut total = 0.0;
        for o in &r.outcomes {
            if !o.prob.is_finite() {
                // The parser reports numbers that do not fit (E0002).
            } else if !(0.0..=1.0).contains(&o.prob) {
                diags.push(
                    Diagnostic::new(
                        Code::ProbabilityRange,
                        o.span,
                        format!("outcome probability {} is not in [0, 1]", o.prob),
                    )
                    .with_label("not a probability"),
                );
            } else {
                total += o.prob;
            }
        }
        if total > 1.0 + TOLERANCE {
            diags.push(
                Diagnostic::new(
                    Code::ProbabilityRange,
                    r.outcomes.first().map_or(r.span, |o| o.span),
                    format!(
                        "the outcomes' probabilities add up to {}, more than 1",
                        (total * 1e6).round() / 1e6
                    ),
                )
                .with_label("first outcome of the rule")
                .with_help(
                    "outcome probabilities add up to 1 (a missing remainder goes to `<noise>`)",
                ),
            );
        }
        // Variables.
        let vars = |ls: &mut dyn Iterator<Item = &Literal>| -> BTreeSet<String> {
            ls.flat_map(|l| l.atom.args.iter())
                .filter_map(|t| match t {
                    Term::Var(v) => Some(v.clone()),
                    _ => None,
                })
                .collect()
        };
        let action_vars: BTreeSet<String> = r
            .action
            .args
            .iter()
            .filter_map(|t| match t {
                Term::Var(v) => Some(v.clone()),
                _ => None,
            })
            .collect();
        let positive = vars(&mut r.context.iter().filter(|l| l.positive));
        let all_context = vars(&mut r.context.iter());
        for l in r.context.iter().filter(|l| !l.positive) {
            for t in &l.atom.args {
                if let Term::Var(v) = t {
                    if !action_vars.contains(v) && !positive.contains(v) {
                        diags.push(
                            Diagnostic::new(
                                Code::UndefinedVariable,
                                l.span,
                                format!("deictic variable `{v}` appears only in negated literals"),
                            )
                            .with_label("negated, and nothing else binds it")
                            .with_help(format!(
                                "name `{v}` in the action or in a positive literal of the context"
                            )),
                        );
                    }
                }
            }
        }
        for o in &r.outcomes {
            if let OutcomeKind::Changes(ls) = &o.kind {
                for l in ls {
                    for t in &l.atom.args {
                        if let Term::Var(v) = t {
                            if !action_vars.contains(v) && !all_context.contains(v) {
                                diags.push(
                                    Diagnostic::new(
                                        Code::UndefinedVariable,
                                        l.span,
                                        format!("variable `{v}` is bound by neither the action nor the context"),
                                    )
                                    .with_label("unbound")
                                    .with_help(format!(
                                        "add `{v}` to the action's arguments or to a context literal"
                                    )),
                                );
                            }
                        }
                    }
                }
            }
        }
    }
}
