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
