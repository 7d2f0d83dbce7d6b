//! Aggregations and quantifiers over objects: guards (non-fluent
//! conjuncts tested as soon as their variables are bound), drivers (a
//! non-fluent's true entries enumerated instead of the whole product), and
//! each aggregation's plan, prepared once.

use super::tree::*;
use super::*;

impl<'a> Grounder<'a> {
    /// Guards of an aggregation, by the number of its variables they need:
    /// non-fluent conjuncts of the body's condition (`if (A ^ B) then X
    /// else neutral`, or a conjunction under `sum_`/`exists_`) that can be
    /// evaluated before the innermost variables are bound. When one is
    /// false, every body below is the aggregation's neutral value, so that
    /// whole part of the product of objects is skipped (tamarisk's triple
    /// products over reaches and slots).
    pub(super) fn guards(
        &mut self,
        op: AggOp,
        vars: &'a [ast::TypedVar],
        body: &'a Expr,
    ) -> Vec<Vec<&'a Expr>> {
        let n = vars.len();
        let mut out: Vec<Vec<&'a Expr>> = vec![Vec::new(); n];
        if n < 2 {
            return out;
        }
        for c in neutral_conjuncts(op, body) {
            if !self.is_nonfluent(c) {
                continue;
            }
            let mut depth = 0;
            relplan_front::syntax::visit::walk_expr(c, &mut |x| {
                if let ExprKind::Var(v) = &x.kind {
                    if let Some(i) = vars.iter().position(|tv| tv.var.name == *v) {
                        depth = depth.max(i + 1);
                    }
                }
            });
            if depth >= 1 && depth < n {
                out[depth].push(c);
            }
        }
        out
    }

    /// Binds the variables of an aggregation one at a time and collects the
    /// ground bodies. Returns true when the value is already decided (a
    /// false conjunct, a true disjunct) and the rest need not be grounded.
    pub(super) fn aggregate(
        &mut self,
        plan: &AggPlan<'a>,
        k: usize,
        env: &mut Vec<(&'a str, u32)>,
        items: &mut Vec<G>,
        arg_items: &mut Vec<(f64, G)>,
    ) -> bool {
        let (op, vars, body) = (plan.op, plan.vars, plan.body);
        // A false guard makes every body below this point neutral.
        if let Some(gs) = plan.guards.get(k) {
            for &g in gs {
                if let G::Const(c) = self.expr(g, env) {
                    if !truth(c) {
                        return false;
                    }
                }
            }
        }
        if k == vars.len() {
            let g = self.expr(body, env);
            match (op, &g) {
                (AggOp::Forall, G::Const(c)) if !truth(*c) => {
                    items.clear();
                    items.push(G::Const(0.0));
                    return true;
                }
                (AggOp::Exists, G::Const(c)) if truth(*c) => {
                    items.clear();
                    items.push(G::Const(1.0));
                    return true;
                }
                (AggOp::Forall, G::Const(_)) | (AggOp::Exists, G::Const(_)) => {}
                (AggOp::Sum, G::Const(c)) if *c == 0.0 => {}
                (AggOp::Prod, G::Const(c)) if *c == 1.0 => {}
                (AggOp::Argmin | AggOp::Argmax, _) => {
                    let first = env[env.len() - vars.len()].1;
                    arg_items.push((first as f64, g));
                }
                _ => items.push(g),
            }
            return false;
        }
        let name = vars[k].var.name.as_str();
        // A driver: only the objects for which its non-fluent is true can
        // give a body that is not neutral, in the order of the type's members.
        if let Some((ix, start, end)) = plan.drivers[k]
            .as_ref()
            .and_then(|d| self.driver_range(d, env))
        {
            for p in start..end {
                let m = self.nf_indexes[ix].values[p];
                env.push((name, m));
                let done = self.aggregate(plan, k + 1, env, items, arg_items);
                env.pop();
                if done {
                    return true;
                }
            }
            return false;
        }
        let t = plan.types[k].0 as usize;
        for j in 0..self.members[t].len() {
            let m = self.members[t][j];
            env.push((name, m));
            let done = self.aggregate(plan, k + 1, env, items, arg_items);
            env.pop();
            if done {
                return true;
            }
        }
        false
    }

    /// The ground tree of an aggregation whose variables' types are known.
    pub(super) fn aggregation(
        &mut self,
        e: &'a Expr,
        plan: &AggPlan<'a>,
        env: &mut Vec<(&'a str, u32)>,
    ) -> G {
        let mut items = Vec::new();
        let mut arg_items = Vec::new();
        self.aggregate(plan, 0, env, &mut items, &mut arg_items);
        let op = &plan.op;
        match op {
            AggOp::Sum => G::Nary(Nary::Sum, items),
            AggOp::Prod => G::Nary(Nary::Prod, items),
            AggOp::Min => G::Nary(Nary::Min, items),
            AggOp::Max => G::Nary(Nary::Max, items),
            AggOp::Forall => G::Nary(Nary::All, items),
            AggOp::Exists => G::Nary(Nary::Any, items),
            AggOp::Argmin | AggOp::Argmax => {
                if arg_items.is_empty() {
                    self.error(
                        e.span,
                        "argmin/argmax over a type with no objects".into(),
                        "give the type at least one object",
                    );
                    return G::Const(0.0);
                }
                G::Arg(*op == AggOp::Argmax, arg_items)
            }
        }
    }

    /// The plan of an aggregation node, built on its first instantiation.
    pub(super) fn agg_plan(
        &mut self,
        e: &'a Expr,
        op: AggOp,
        vars: &'a [ast::TypedVar],
        body: &'a Expr,
    ) -> std::rc::Rc<AggPlan<'a>> {
        let key = e as *const Expr as usize;
        if let Some(p) = self.agg_plans.get(&key) {
            return p.clone();
        }
        let types: Vec<relplan_front::model::TypeId> = vars
            .iter()
            .filter_map(|v| self.dm.type_id(&v.ty.name))
            .collect();
        let guards = self.guards(op, vars, body);
        let drivers = if types.len() == vars.len() {
            self.drivers(op, vars, &types, body)
        } else {
            Vec::new()
        };
        let plan = std::rc::Rc::new(AggPlan {
            op,
            vars,
            body,
            types,
            guards,
            drivers,
            closed: !has_free_var(e, &mut Vec::new()),
            factoring: factoring(op, vars, body),
        });
        self.agg_plans.insert(key, plan.clone());
        plan
    }

    /// For each variable of an aggregation, a non-fluent conjunct of its
    /// body's condition that can enumerate it: a positive reference whose
    /// arguments are variables, the driven one once and of the parameter's
    /// exact type, the others bound before it. Where the conjunct is false
    /// the body is the neutral value, so only its true entries are visited.
    pub(super) fn drivers(
        &mut self,
        op: AggOp,
        vars: &'a [ast::TypedVar],
        types: &[relplan_front::model::TypeId],
        body: &'a Expr,
    ) -> Vec<Option<Driver<'a>>> {
        let n = vars.len();
        let mut out: Vec<Option<Driver<'a>>> = (0..n).map(|_| None).collect();
        let conjuncts = neutral_conjuncts(op, body);
        for (k, tv) in vars.iter().enumerate() {
            let name = tv.var.name.as_str();
            if vars.iter().filter(|v| v.var.name == name).count() != 1 {
                continue;
            }
            for &c in &conjuncts {
                let ExprKind::PVar(p) = &c.kind else {
                    continue;
                };
                let Some(id) = self.lookup(p) else {
                    continue;
                };
                let sig = self.dm.pvar(id);
                if sig.kind != FluentKind::NonFluent || p.primed {
                    continue;
                }
                let args = p.args();
                let mut driven = None;
                let mut others = Vec::new();
                let mut usable = args.len() == sig.params.len();
                for (i, a) in args.iter().enumerate() {
                    let ExprKind::Var(v) = &a.kind else {
                        usable = false;
                        break;
                    };
                    if v.as_str() == name {
                        if driven.is_some() || sig.params[i] != types[k] {
                            usable = false;
                            break;
                        }
                        driven = Some(i);
                    } else {
                        // Bound before this variable: an outer variable or
                        // one of the aggregation's earlier ones.
                        if vars[k..].iter().any(|tv| tv.var.name == *v) {
                            usable = false;
                            break;
                        }
                        others.push((v.as_str(), sig.params[i].0 as usize));
                    }
                }
                let (true, Some(pos)) = (usable, driven) else {
                    continue;
                };
                let index = self.nf_index(id, pos);
                out[k] = Some(Driver { index, others });
                break;
            }
        }
        out
    }

    /// The index of a non-fluent's true entries with argument `pos` free,
    /// built on first use.
    pub(super) fn nf_index(&mut self, id: PVarId, pos: usize) -> usize {
        if let Some(&i) = self.nf_index_of.get(&(id, pos)) {
            return i;
        }
        let params: Vec<usize> = self
            .dm
            .pvar(id)
            .params
            .iter()
            .map(|t| t.0 as usize)
            .collect();
        let sizes: Vec<usize> = params.iter().map(|&t| self.members[t].len()).collect();
        let base = self.pvar_base[id.0 as usize];
        // Row-major over the other arguments; within a row, the free
        // argument's members in order.
        let rows: usize = sizes
            .iter()
            .enumerate()
            .filter(|&(i, _)| i != pos)
            .map(|(_, &s)| s)
            .product();
        let mut offsets = Vec::with_capacity(rows + 1);
        let mut values = Vec::new();
        let mut digits = vec![0usize; sizes.len()];
        offsets.push(0u32);
        for _ in 0..rows {
            for j in 0..sizes[pos] {
                digits[pos] = j;
                let mut idx = 0usize;
                for (d, &s) in digits.iter().zip(&sizes) {
                    idx = idx * s + d;
                }
                if truth(self.nfval[base + idx]) {
                    values.push(self.members[params[pos]][j]);
                }
            }
            offsets.push(values.len() as u32);
            // Next row: increment the other digits, the last fastest.
            for i in (0..sizes.len()).rev() {
                if i == pos {
                    continue;
                }
                digits[i] += 1;
                if digits[i] < sizes[i] {
                    break;
                }
                digits[i] = 0;
            }
        }
        let i = self.nf_indexes.len();
        self.nf_indexes.push(NfIndex {
            sizes,
            pos,
            offsets,
            values,
        });
        self.nf_index_of.insert((id, pos), i);
        i
    }

    /// The range of a driver's index for the current bindings of its other
    /// arguments; `None` when one is not bound (then every object is tried).
    pub(super) fn driver_range(
        &self,
        d: &Driver<'a>,
        env: &[(&'a str, u32)],
    ) -> Option<(usize, usize, usize)> {
        let ix = &self.nf_indexes[d.index];
        let mut row = 0usize;
        let mut o = 0;
        for (i, &s) in ix.sizes.iter().enumerate() {
            if i == ix.pos {
                continue;
            }
            let (v, t) = d.others[o];
            o += 1;
            let sym = env.iter().rev().find(|(n, _)| *n == v)?.1;
            let p = *self.member_pos[t].get(sym as usize)?;
            if p == 0 {
                // Not a member: the reference grounds to false.
                return Some((d.index, 0, 0));
            }
            row = row * s + (p as usize - 1);
        }
        Some((
            d.index,
            ix.offsets[row] as usize,
            ix.offsets[row + 1] as usize,
        ))
    }
}

/// Combinations of objects, flat: `arity` symbols each.
pub(super) struct Combos {
    pub(super) flat: Vec<u32>,
    pub(super) arity: usize,
    pub(super) count: usize,
}

impl Combos {
    pub(super) fn iter(&self) -> impl Iterator<Item = &[u32]> {
        (0..self.count).map(move |i| &self.flat[i * self.arity..(i + 1) * self.arity])
    }
}

/// An aggregation, prepared for grounding once.
pub(super) struct AggPlan<'a> {
    pub(super) op: AggOp,
    pub(super) vars: &'a [ast::TypedVar],
    pub(super) body: &'a Expr,
    /// The variables' types; shorter than `vars` when one is unknown.
    pub(super) types: Vec<relplan_front::model::TypeId>,
    pub(super) guards: Vec<Vec<&'a Expr>>,
    /// Per variable, the non-fluent that enumerates it, if any.
    pub(super) drivers: Vec<Option<Driver<'a>>>,
    /// Reads no variable bound outside it: grounded once per instance.
    pub(super) closed: bool,
    /// How a sum of a product is grounded by variable elimination.
    pub(super) factoring: Option<Factoring<'a>>,
}

/// A non-fluent conjunct that enumerates one aggregation variable.
pub(super) struct Driver<'a> {
    /// Position in `Grounder::nf_indexes`.
    pub(super) index: usize,
    /// The other arguments' variables and types, in argument order.
    pub(super) others: Vec<(&'a str, usize)>,
}

/// The true entries of a non-fluent with one argument free, in compressed
/// rows: row = the other arguments' positions (row-major), values = the
/// free argument's symbols in member order.
pub(super) struct NfIndex {
    pub(super) sizes: Vec<usize>,
    pub(super) pos: usize,
    pub(super) offsets: Vec<u32>,
    pub(super) values: Vec<u32>,
}

/// The conjuncts of an aggregation body's condition, where a false one
/// makes the body the aggregation's neutral value: `if (A ^ B) then X else
/// neutral`, or a conjunction under `sum_`/`exists_`.
pub(super) fn neutral_conjuncts(op: AggOp, body: &Expr) -> Vec<&Expr> {
    let neutral = |e: &Expr| {
        let v = relplan_front::model::check::const_value(e);
        match op {
            AggOp::Sum | AggOp::Exists => v == Some(0.0),
            AggOp::Prod | AggOp::Forall => v == Some(1.0),
            _ => false,
        }
    };
    let root: &Expr = match &body.kind {
        ExprKind::If {
            cond, otherwise, ..
        } if neutral(otherwise) => cond,
        ExprKind::Binary(BinOp::And, _, _) if matches!(op, AggOp::Sum | AggOp::Exists) => body,
        _ => return Vec::new(),
    };
    let mut conjuncts = Vec::new();
    let mut stack = vec![root];
    while let Some(e) = stack.pop() {
        match &e.kind {
            ExprKind::Binary(BinOp::And, a, c) => {
                stack.push(c);
                stack.push(a);
            }
            _ => conjuncts.push(e),
        }
    }
    conjuncts
}

/// The factors of a product: `a ^ b ^ c` or `a * b * c` (bools are 0 and 1,
/// so a conjunction is a product).
fn factors(e: &Expr) -> Vec<&Expr> {
    match &e.kind {
        ExprKind::Binary(ast::BinOp::And | ast::BinOp::Mul, a, b) => {
            let mut out = factors(a);
            out.extend(factors(b));
            out
        }
        _ => vec![e],
    }
}

/// The variables an expression mentions (bound inside it or not).
fn mentioned(e: &Expr) -> Vec<&str> {
    let mut out = Vec::new();
    relplan_front::syntax::visit::walk_expr(e, &mut |x| {
        if let ExprKind::Var(v) = &x.kind {
            if !out.contains(&v.as_str()) {
                out.push(v.as_str());
            }
        }
    });
    out
}

/// Whether moving an expression out of a sum over some of its variables
/// keeps its meaning: it draws nothing (one draw would replace a draw per
/// binding) and reads no next-state value (a hoisted fluent is computed
/// before them).
fn hoistable(e: &Expr) -> bool {
    let mut ok = true;
    relplan_front::syntax::visit::walk_expr(e, &mut |x| match &x.kind {
        ExprKind::Dist { .. } => ok = false,
        ExprKind::PVar(p) if p.primed => ok = false,
        _ => {}
    });
    ok
}

/// How a sum of a product is grounded by variable elimination (see
/// [`Grounder::factored_sum`]), worked out once per aggregation node.
pub(super) struct Factoring<'a> {
    /// Positions in the aggregation's variables: summed outside, inside.
    outer_vars: Vec<usize>,
    inner_vars: Vec<usize>,
    /// The factors under the inner sum, and the others.
    inner: Vec<&'a Expr>,
    rest: Vec<&'a Expr>,
    /// The inner sum's free variables, in a fixed order.
    free: Vec<&'a str>,
}

/// The factoring of `sum_{vars} [body]`, when it applies: the body is a
/// product of at least two factors, none draws or reads a next value, and
/// some variable is not read by every factor.
pub(super) fn factoring<'a>(
    op: AggOp,
    vars: &'a [ast::TypedVar],
    body: &'a Expr,
) -> Option<Factoring<'a>> {
    if op != AggOp::Sum || vars.len() < 2 {
        return None;
    }
    let fs = factors(body);
    if fs.len() < 2 || fs.len() > 64 || !fs.iter().all(|f| hoistable(f)) {
        return None;
    }
    let names: Vec<&'a str> = vars.iter().map(|v| v.var.name.as_str()).collect();
    if (1..names.len()).any(|i| names[..i].contains(&names[i])) {
        return None;
    }
    let reads: Vec<Vec<&'a str>> = fs.iter().map(|f| mentioned(f)).collect();
    let mask = |v: &str| -> u64 {
        reads
            .iter()
            .enumerate()
            .filter(|(_, r)| r.contains(&v))
            .fold(0u64, |m, (i, _)| m | (1 << i))
    };
    let all: u64 = if fs.len() == 64 {
        u64::MAX
    } else {
        (1u64 << fs.len()) - 1
    };
    // The inner group: the factors of a variable that some factor does not
    // read; the variables read only there are summed inside.
    let group = names
        .iter()
        .map(|v| mask(v))
        .find(|&m| m != 0 && m != all)?;
    let in_group = |i: &usize| group >> i & 1 == 1;
    let inner_vars: Vec<usize> = (0..names.len())
        .filter(|&k| mask(names[k]) & !group == 0)
        .collect();
    let outer_vars: Vec<usize> = (0..names.len())
        .filter(|k| !inner_vars.contains(k))
        .collect();
    let mut free: Vec<&'a str> = Vec::new();
    for r in (0..fs.len()).filter(in_group).map(|i| &reads[i]) {
        for &v in r {
            if !inner_vars.iter().any(|&k| names[k] == v) && !free.contains(&v) {
                free.push(v);
            }
        }
    }
    Some(Factoring {
        outer_vars,
        inner_vars,
        inner: (0..fs.len()).filter(in_group).map(|i| fs[i]).collect(),
        rest: (0..fs.len())
            .filter(|i| !in_group(i))
            .map(|i| fs[i])
            .collect(),
        free,
    })
}

impl<'a> Grounder<'a> {
    /// A sum over several variables of a product whose factors do not all
    /// read every variable, grounded by variable elimination:
    /// `sum_{?c, ?i} [A(?c, ?i) ^ B(?p, ?i)]` is `sum_{?i} [B(?p, ?i) *
    /// S(?i)]` with `S(?i) = sum_{?c} [A(?c, ?i)]`. When some variable bound
    /// around `S` is not among its free variables, one `S` serves several
    /// bindings: it becomes an interm fluent of its own, computed once per
    /// step and shared (RecSim's provider satisfaction, a sum of providers
    /// x consumers x items terms grounded directly, 40 million on its
    /// instance 5, becomes items x (providers + consumers)). Otherwise it
    /// is written in place, which still grounds the other factors once per
    /// outer binding instead of once per binding of all the variables
    /// (Manufacturer's reward: `sum_{?g1, ?g2} [purchase-produce(?g1, ?g2)
    /// * S(?g1)]` with a large `S`). `None` when the rewrite does not apply.
    pub(super) fn factored_sum(
        &mut self,
        e: &'a Expr,
        plan: &AggPlan<'a>,
        env: &mut Vec<(&'a str, u32)>,
    ) -> Option<G> {
        let f = plan.factoring.as_ref()?;
        if plan.types.len() != plan.vars.len() {
            return None;
        }
        let share = self.allow_hoist
            && env
                .iter()
                .map(|(n, _)| *n)
                .chain(f.outer_vars.iter().map(|&k| plan.vars[k].var.name.as_str()))
                .any(|n| !f.free.contains(&n));
        let mut items = Vec::new();
        self.factored_outer(e, plan, f, share, 0, env, &mut items);
        Some(shallow(G::Nary(Nary::Sum, items)))
    }

    #[allow(clippy::too_many_arguments)]
    fn factored_outer(
        &mut self,
        e: &'a Expr,
        plan: &AggPlan<'a>,
        f: &Factoring<'a>,
        share: bool,
        k: usize,
        env: &mut Vec<(&'a str, u32)>,
        items: &mut Vec<G>,
    ) {
        if k < f.outer_vars.len() {
            let v = f.outer_vars[k];
            let t = plan.types[v].0 as usize;
            for j in 0..self.members[t].len() {
                env.push((plan.vars[v].var.name.as_str(), self.members[t][j]));
                self.factored_outer(e, plan, f, share, k + 1, env, items);
                env.pop();
            }
            return;
        }
        let Some(mut prod) = self.factors_grounded(&f.rest, env) else {
            return;
        };
        let s = if share {
            let binding: Vec<u32> = f
                .free
                .iter()
                .map(|v| {
                    env.iter()
                        .rev()
                        .find(|(n, _)| n == v)
                        .map_or(u32::MAX, |x| x.1)
                })
                .collect();
            let key = (e as *const Expr as usize, binding);
            match self.hoisted_memo.get(&key) {
                Some(g) => g.clone(),
                None => {
                    let g = self.inner_sum(plan, f, env);
                    let g = if matches!(g, G::Const(_)) || g.is_ref() {
                        g
                    } else {
                        self.hoist(&key.1, g)
                    };
                    self.hoisted_memo.insert(key, g.clone());
                    g
                }
            }
        } else {
            self.inner_sum(plan, f, env)
        };
        if s == G::Const(0.0) {
            return;
        }
        prod.push(s);
        items.push(product(prod));
    }

    /// The inner sum of a factoring under the current bindings.
    fn inner_sum(
        &mut self,
        plan: &AggPlan<'a>,
        f: &Factoring<'a>,
        env: &mut Vec<(&'a str, u32)>,
    ) -> G {
        let mut terms = Vec::new();
        self.factored_inner(plan, f, 0, env, &mut terms);
        shallow(G::Nary(Nary::Sum, terms))
    }

    fn factored_inner(
        &mut self,
        plan: &AggPlan<'a>,
        f: &Factoring<'a>,
        k: usize,
        env: &mut Vec<(&'a str, u32)>,
        terms: &mut Vec<G>,
    ) {
        if k < f.inner_vars.len() {
            let v = f.inner_vars[k];
            let t = plan.types[v].0 as usize;
            for j in 0..self.members[t].len() {
                env.push((plan.vars[v].var.name.as_str(), self.members[t][j]));
                self.factored_inner(plan, f, k + 1, env, terms);
                env.pop();
            }
            return;
        }
        if let Some(prod) = self.factors_grounded(&f.inner, env) {
            terms.push(product(prod));
        }
    }

    /// The ground factors, or `None` when one of them is 0.
    fn factors_grounded(
        &mut self,
        fs: &[&'a Expr],
        env: &mut Vec<(&'a str, u32)>,
    ) -> Option<Vec<G>> {
        let mut out = Vec::with_capacity(fs.len() + 1);
        for f in fs {
            let g = self.expr(f, env);
            if g == G::Const(0.0) {
                return None;
            }
            out.push(g);
        }
        Some(out)
    }

    /// A new interm fluent `_sum<n>(args)` computing `g`, for a shared inner sum.
    fn hoist(&mut self, args: &[u32], g: G) -> G {
        let slot = self.interms.len() as u32;
        let n = self.hoisted.len() + 1;
        let args: Vec<String> = args
            .iter()
            .map(|&a| self.symbols.get(a as usize).cloned().unwrap_or_default())
            .collect();
        self.interms.push(Fluent {
            name: if args.is_empty() {
                format!("_sum{n}")
            } else {
                format!("_sum{n}({})", args.join(", "))
            },
            fluent: format!("_sum{n}"),
            args,
            range: Range::Real,
            default: 0.0,
        });
        self.hoisted.push(g);
        G::Interm(slot)
    }
}

/// The product of ground factors (one factor stands alone).
fn product(mut fs: Vec<G>) -> G {
    shallow(if fs.len() == 1 {
        fs.pop().expect("one factor")
    } else {
        G::Nary(Nary::Prod, fs)
    })
}
