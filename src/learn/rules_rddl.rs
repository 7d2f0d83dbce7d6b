//! NDR rules written as an RDDL domain on a skeleton: one outcome draw per
//! rule (Pasula's rules, `relplan learn -o FILE.rddl`).

use crate::operators::{assemble, call, state_bools};
use crate::skeleton::{FluentDecl, Skeleton};
use crate::LearnError;

/// NDR rules (Pasula's learner) as an RDDL domain on the skeleton, with
/// the rules' ground meaning (`ndr::semantics`) kept:
/// - per rule, an interm enum fluent `ndr_outcome_<i>` draws the rule's
///   outcome (its noise and no-change merged into `@r<i>_none`) at every
///   step; it matters only when the rule applies;
/// - rule i applies when the action is its action, its context holds under
///   exactly one binding of its deictic variables, and no other rule of
///   the same action applies (otherwise the default rule does: no change);
/// - a state fluent turns true if the applying rule's drawn outcome adds
///   it (under that binding), false if the outcome deletes it (adding
///   wins, as the semantics applies deletions first), and keeps its value
///   otherwise.
///
/// Variables range over the objects of their type (the type of the first
/// place they fill), where the rules' own semantics ranges over all
/// objects; the two agree whenever a deictic variable appears in a
/// positive context literal, as the learner's rules have it. The text is
/// read back and checked before it is returned.
pub fn rules_to_rddl(
    skel: &Skeleton,
    rules: &relplan_front::ndr::RuleFile,
    header: &str,
) -> Result<String, LearnError> {
    use relplan_front::ndr::{NdrRule, OutcomeKind, Term};
    use std::collections::BTreeMap;
    let noop = FluentDecl {
        name: "noop".into(),
        params: Vec::new(),
        state: false,
        action: true,
        boolean: true,
    };
    let decl = |name: &str| {
        skel.fluents
            .iter()
            .find(|f| f.name == name)
            .or((name == "noop").then_some(&noop))
    };
    // `noop`: no action fluent is set.
    let no_action = skel
        .fluents
        .iter()
        .filter(|f| f.action)
        .map(|f| {
            if f.params.is_empty() {
                format!("~{}", f.name)
            } else {
                let vs: Vec<String> = (0..f.params.len()).map(|i| format!("?n{i}")).collect();
                format!(
                    "(~exists_{{{}}} [{}({})])",
                    vs.iter()
                        .zip(&f.params)
                        .map(|(v, t)| format!("{v} : {t}"))
                        .collect::<Vec<_>>()
                        .join(", "),
                    f.name,
                    vs.join(", ")
                )
            }
        })
        .collect::<Vec<_>>()
        .join(" ^ ");
    for r in &rules.rules {
        if r.is_default() {
            if r.outcomes
                .iter()
                .any(|o| matches!(&o.kind, OutcomeKind::Changes(ls) if !ls.is_empty()))
            {
                return Err(LearnError::Unwritable(
                    "the default rule changes literals; only no-change and noise can be written"
                        .into(),
                ));
            }
            continue;
        }
        if r.action.name == "noop" && r.action.args.is_empty() {
            continue;
        }
        let a = decl(&r.action.name).filter(|f| f.action).ok_or_else(|| {
            LearnError::Unwritable(format!(
                "`{}` is not an action of the skeleton",
                r.action.name
            ))
        })?;
        if a.params.len() + 1 == r.action.args.len() {
            return Err(LearnError::Unwritable(format!(
                "`{}` has per-object rules, which are not written as RDDL yet; write the rules as PPDDL (.pddl) instead",
                r.action.name
            )));
        }
        if a.params.len() != r.action.args.len() {
            return Err(LearnError::Unwritable(format!(
                "`{}` takes {} arguments",
                r.action.name,
                a.params.len()
            )));
        }
    }
    let live: Vec<(usize, &NdrRule)> = rules
        .rules
        .iter()
        .enumerate()
        .filter(|(_, r)| !r.is_default())
        .collect();
    // Per rule: the type of each variable.
    let mut var_types: Vec<BTreeMap<String, String>> = Vec::new();
    for (_, r) in &live {
        let mut t: BTreeMap<String, String> = BTreeMap::new();
        let a = decl(&r.action.name).expect("checked above");
        for (arg, ty) in r.action.args.iter().zip(&a.params) {
            if let Term::Var(v) = arg {
                t.entry(v.clone()).or_insert_with(|| ty.clone());
            }
        }
        for l in r.literals() {
            let f = decl(&l.atom.name)
                .filter(|f| !f.action && f.boolean)
                .ok_or_else(|| {
                    LearnError::Unwritable(format!(
                        "`{}` is not a boolean fluent of the skeleton",
                        l.atom.name
                    ))
                })?;
            if f.params.len() != l.atom.args.len() {
                return Err(LearnError::Unwritable(format!(
                    "`{}` takes {} arguments",
                    l.atom.name,
                    f.params.len()
                )));
            }
            for (arg, ty) in l.atom.args.iter().zip(&f.params) {
                if let Term::Var(v) = arg {
                    t.entry(v.clone()).or_insert_with(|| ty.clone());
                }
            }
        }
        var_types.push(t);
    }
    let term = |t: &Term, names: &BTreeMap<String, String>| -> String {
        match t {
            Term::Var(v) => names.get(v).cloned().unwrap_or_else(|| format!("?{v}")),
            Term::Const(c) => format!("${c}"),
        }
    };
    let atom = |name: &str, args: &[Term], names: &BTreeMap<String, String>| {
        call(
            name,
            &args.iter().map(|a| term(a, names)).collect::<Vec<_>>(),
        )
    };
    // The action's places are ?a1…; rule k's variables are named with
    // `prefix` for its deictic ones.
    let action_vars = |r: &NdrRule| -> Vec<String> {
        let mut out = Vec::new();
        for a in &r.action.args {
            if let Term::Var(v) = a {
                if !out.contains(v) {
                    out.push(v.clone());
                }
            }
        }
        out
    };
    let deictic = |r: &NdrRule| -> Vec<String> {
        let av = action_vars(r);
        let mut out: Vec<String> = Vec::new();
        for l in &r.context {
            for t in &l.atom.args {
                if let Term::Var(v) = t {
                    if !av.contains(v) && !out.contains(v) {
                        out.push(v.clone());
                    }
                }
            }
        }
        out
    };
    // The action's arguments as ?a1…: equalities for repeated variables and
    // constants, the names of the action variables, and distinctness.
    let bind_action = |r: &NdrRule| -> (Vec<String>, BTreeMap<String, String>) {
        let mut conds = Vec::new();
        let mut names: BTreeMap<String, String> = BTreeMap::new();
        for (p, a) in r.action.args.iter().enumerate() {
            let slot = format!("?a{}", p + 1);
            match a {
                Term::Const(c) => conds.push(format!("({slot} == ${c})")),
                Term::Var(v) => match names.get(v) {
                    Some(first) => conds.push(format!("({slot} == {first})")),
                    None => {
                        names.insert(v.clone(), slot);
                    }
                },
            }
        }
        (conds, names)
    };
    // "Rule k's context holds under exactly one binding of its deictic
    // variables", over the action's places.
    let covers = |k: usize,
                  prefix: &str,
                  with_binding: bool|
     -> (String, Vec<(String, String)>, BTreeMap<String, String>) {
        let (_, r) = live[k];
        let types = &var_types[k];
        let (mut conds, mut names) = bind_action(r);
        let av: Vec<String> = action_vars(r);
        for (i, x) in av.iter().enumerate() {
            for y in &av[i + 1..] {
                if types.get(x) == types.get(y) {
                    conds.push(format!("({} ~= {})", names[x], names[y]));
                }
            }
        }
        let d = deictic(r);
        let mut quant: Vec<(String, String)> = Vec::new();
        for (i, v) in d.iter().enumerate() {
            let n = format!("?{prefix}{}", i + 1);
            quant.push((n.clone(), types.get(v).cloned().unwrap_or_default()));
            names.insert(v.clone(), n);
        }
        let ctx = |names: &BTreeMap<String, String>| -> String {
            let mut parts: Vec<String> = Vec::new();
            // Distinct objects for distinct variables of one type.
            let all: Vec<&String> = av.iter().chain(&d).collect();
            for (i, x) in all.iter().enumerate() {
                for y in &all[i + 1..] {
                    if d.contains(y) && types.get(*x) == types.get(*y) {
                        parts.push(format!("({} ~= {})", names[*x], names[*y]));
                    }
                }
            }
            for l in &r.context {
                parts.push(format!(
                    "{}{}",
                    if l.positive { "" } else { "~" },
                    atom(&l.atom.name, &l.atom.args, names)
                ));
            }
            if parts.is_empty() {
                "true".into()
            } else {
                parts.join(" ^ ")
            }
        };
        let body = ctx(&names);
        let unique = if d.is_empty() {
            body.clone()
        } else {
            // Another binding D' ≠ D under which the context holds too.
            let mut other = names.clone();
            let mut q2 = Vec::new();
            let mut differs = Vec::new();
            for (i, v) in d.iter().enumerate() {
                let n = format!("?{prefix}{}b", i + 1);
                q2.push(format!(
                    "{n} : {}",
                    types.get(v).cloned().unwrap_or_default()
                ));
                differs.push(format!("({n} ~= {})", names[v]));
                other.insert(v.clone(), n);
            }
            let second = format!(
                "(~exists_{{{}}} [({}) ^ {}])",
                q2.join(", "),
                differs.join(" | "),
                ctx(&other)
            );
            if with_binding {
                format!("{body} ^ {second}")
            } else {
                format!(
                    "exists_{{{}}} [{body} ^ {second}]",
                    quant
                        .iter()
                        .map(|(n, t)| format!("{n} : {t}"))
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            }
        };
        conds.push(format!("({unique})"));
        let action = {
            let a = decl(&r.action.name).expect("checked above");
            if r.action.name == "noop" {
                if no_action.is_empty() {
                    "true".to_string()
                } else {
                    format!("({no_action})")
                }
            } else if a.params.is_empty() {
                r.action.name.clone()
            } else {
                format!(
                    "{}({})",
                    r.action.name,
                    (1..=a.params.len())
                        .map(|p| format!("?a{p}"))
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            }
        };
        conds.insert(0, action);
        (
            conds.join(" ^ "),
            if with_binding { quant } else { Vec::new() },
            names,
        )
    };
    // Rule k applies (and no other rule of its action does).
    let sole = |k: usize| -> (String, Vec<(String, String)>, BTreeMap<String, String>) {
        let (c, quant, names) = covers(k, "d", true);
        let mut parts = vec![c];
        for (j, (_, other)) in live.iter().enumerate() {
            if j != k && other.action.name == live[k].1.action.name {
                parts.push(format!("~({})", covers(j, &format!("o{j}_"), false).0));
            }
        }
        (parts.join(" ^ "), quant, names)
    };
    let mut types = String::new();
    let mut pvars = String::new();
    let mut cpfs = String::new();
    for (k, (i, r)) in live.iter().enumerate() {
        let mut values = Vec::new();
        let mut probs = Vec::new();
        let mut none = 0.0;
        for (j, o) in r.outcomes.iter().enumerate() {
            match &o.kind {
                OutcomeKind::Changes(ls) if !ls.is_empty() => {
                    values.push(format!("@r{i}_o{j}"));
                    probs.push(o.prob);
                }
                _ => none += o.prob,
            }
        }
        none += (1.0 - r.outcomes.iter().map(|o| o.prob).sum::<f64>()).max(0.0);
        values.push(format!("@r{i}_none"));
        probs.push(none);
        let _ = k;
        types.push_str(&format!("ndr_outcome_{i}_t : {{{}}};\n", values.join(", ")));
        pvars.push_str(&format!(
            "ndr_outcome_{i} : {{ interm-fluent, ndr_outcome_{i}_t, level = 1 }};\n"
        ));
        let total: f64 = probs.iter().sum();
        cpfs.push_str(&format!(
            "ndr_outcome_{i} = Discrete(ndr_outcome_{i}_t, {});\n",
            values
                .iter()
                .zip(&probs)
                .map(|(v, p)| format!(
                    "{v} : {}",
                    relplan_front::syntax::printer::real(p / total.max(1e-300))
                ))
                .collect::<Vec<_>>()
                .join(", ")
        ));
    }
    for f in state_bools(skel) {
        let ys: Vec<String> = (1..=f.params.len()).map(|p| format!("?y{p}")).collect();
        let cur = call(&f.name, &ys);
        let mut adds = Vec::new();
        let mut dels = Vec::new();
        for (k, (i, r)) in live.iter().enumerate() {
            for (j, o) in r.outcomes.iter().enumerate() {
                let OutcomeKind::Changes(ls) = &o.kind else {
                    continue;
                };
                for l in ls.iter().filter(|l| l.atom.name == f.name) {
                    let (cond, quant, names) = sole(k);
                    let mut eqs: Vec<String> = Vec::new();
                    for (t, y) in l.atom.args.iter().zip(&ys) {
                        eqs.push(format!("({} == {y})", term(t, &names)));
                    }
                    let a = decl(&r.action.name).expect("checked above");
                    let mut q: Vec<String> = a
                        .params
                        .iter()
                        .enumerate()
                        .map(|(p, t)| format!("?a{} : {t}", p + 1))
                        .collect();
                    q.extend(quant.iter().map(|(n, t)| format!("{n} : {t}")));
                    let inner = format!(
                        "{cond}{}{}",
                        if eqs.is_empty() { "" } else { " ^ " },
                        eqs.join(" ^ ")
                    );
                    let body = if q.is_empty() {
                        inner
                    } else {
                        format!("exists_{{{}}} [{inner}]", q.join(", "))
                    };
                    let c = format!("((ndr_outcome_{i} == @r{i}_o{j}) ^ {body})");
                    if l.positive {
                        adds.push(c);
                    } else {
                        dels.push(c);
                    }
                }
            }
        }
        let head = call(&format!("{}'", f.name), &ys);
        if adds.is_empty() && dels.is_empty() {
            cpfs.push_str(&format!("{head} = {cur};\n"));
            continue;
        }
        let or = |v: &[String]| {
            if v.is_empty() {
                "false".to_string()
            } else {
                v.join(" | ")
            }
        };
        cpfs.push_str(&format!(
            "{head} = if ({}) then true else if ({}) then false else {cur};\n",
            or(&adds),
            or(&dels)
        ));
    }
    assemble(skel, &types, &pvars, &cpfs, header, &[])
}
