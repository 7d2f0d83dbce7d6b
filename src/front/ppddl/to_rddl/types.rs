//! Types: PPDDL's parameter groups as single RDDL types, the closest
//! common supertype, and predicate parameters narrowed to their uses.

use super::*;

pub(super) fn single_type(m: &ProblemModel, g: &Typed, span: Span) -> Result<usize, Unsupported> {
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
pub(super) fn join(m: &ProblemModel, a: usize, b: usize) -> usize {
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
pub(super) fn narrowed_types(m: &ProblemModel) -> Vec<Vec<usize>> {
    let mut seen: Vec<Vec<Option<usize>>> =
        m.preds.iter().map(|p| vec![None; p.params.len()]).collect();
    pub(super) fn note(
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
    pub(super) fn push(m: &ProblemModel, scope: &mut Vec<(String, usize)>, vs: &[Typed]) {
        for g in vs {
            let t = m.type_set(g).first().copied().unwrap_or(0);
            for v in &g.names {
                scope.push((v.name.clone(), t));
            }
        }
    }
    pub(super) fn gd(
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
    pub(super) fn eff(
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
