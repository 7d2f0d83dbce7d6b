//! Instantiating expressions under a binding of their variables: every
//! node simplified as it is built, and conjunctions, disjunctions,
//! quantifiers and if-then-else stopped as soon as their value is known.

use super::tree::*;
use super::*;
use relplan_front::syntax::ast::Lowering;

impl<'a> Grounder<'a> {
    /// Grounds an expression under a variable binding. Every node is
    /// simplified as it is built, and conjunctions, disjunctions,
    /// quantifiers and if-then-else stop grounding as soon as their value
    /// is known, so large quantifiers over mostly false non-fluents cost
    /// little.
    pub(super) fn expr(&mut self, e: &'a Expr, env: &mut Vec<(&'a str, u32)>) -> G {
        let g = match &e.kind {
            ExprKind::Bool(x) => return G::Const(b(*x)),
            ExprKind::Unsupported => {
                // Grounding needs a model without errors, and this node
                // only comes with one (E0122).
                self.error(
                    e.span,
                    "an unsupported construct".into(),
                    "see the E0122 error reported with it",
                );
                return G::Const(0.0);
            }
            ExprKind::Int(n) => return G::Const(*n as f64),
            ExprKind::Real(x) => return G::Const(*x),
            ExprKind::PosInf => return G::Const(f64::INFINITY),
            ExprKind::NegInf => return G::Const(f64::NEG_INFINITY),
            ExprKind::Var(v) => {
                return match env.iter().rev().find(|(n, _)| *n == v.as_str()) {
                    Some((_, s)) => G::Const(*s as f64),
                    None => G::Const(0.0),
                }
            }
            ExprKind::Enum(v) => return G::Const(self.sym(&format!("@{v}")) as f64),
            ExprKind::Object(o) => return G::Const(self.sym(o) as f64),
            ExprKind::PVar(p) => {
                // Fast path: every argument a bound variable (no allocation).
                let a = p.args();
                if a.len() <= 8 {
                    let mut fixed = [0u32; 8];
                    let mut all = true;
                    for (k, x) in a.iter().enumerate() {
                        match &x.kind {
                            ExprKind::Var(v) => {
                                match env.iter().rev().find(|(n, _)| *n == v.as_str()) {
                                    Some((_, s)) => fixed[k] = *s,
                                    None => all = false,
                                }
                            }
                            _ => all = false,
                        }
                    }
                    if all {
                        if let Some(id) = self.lookup(p) {
                            return self.ground_ref(e, id, p.primed, &fixed[..a.len()]);
                        }
                    }
                }
                let args = self.args(p, env);
                return self.pvar(e, p, args);
            }
            ExprKind::Unary(UnOp::Not, x) => G::Not(Box::new(self.expr(x, env))),
            ExprKind::Unary(UnOp::Neg, x) => G::Neg(Box::new(self.expr(x, env))),
            ExprKind::Binary(op @ (BinOp::And | BinOp::Or), x, y)
                if self.is_nonfluent(y) && !self.is_nonfluent(x) =>
            {
                // `a ^ ROAD(?x, ?y)`: the non-fluent side first, so that a
                // false conjunct (a true disjunct) spares grounding the other.
                let gy = self.expr(y, env);
                if let G::Const(c) = gy {
                    if truth(c) != (*op == BinOp::And) {
                        return G::Const(b(*op == BinOp::Or));
                    }
                }
                let gx = self.expr(x, env);
                G::Nary(
                    if *op == BinOp::And {
                        Nary::All
                    } else {
                        Nary::Any
                    },
                    vec![gx, gy],
                )
            }
            ExprKind::Binary(op, x, y) => {
                let gx = self.expr(x, env);
                // Short circuits: the right side cannot change the value.
                if let G::Const(c) = gx {
                    match op {
                        BinOp::And if !truth(c) => return G::Const(0.0),
                        BinOp::Or if truth(c) => return G::Const(1.0),
                        BinOp::Imply if !truth(c) => return G::Const(1.0),
                        _ => {}
                    }
                }
                let gy = self.expr(y, env);
                match op {
                    BinOp::And => G::Nary(Nary::All, vec![gx, gy]),
                    BinOp::Or => G::Nary(Nary::Any, vec![gx, gy]),
                    _ => G::Bin(*op, Box::new(gx), Box::new(gy)),
                }
            }
            ExprKind::Aggregation { op, vars, body } => {
                let plan = self.agg_plan(e, *op, vars, body);
                if plan.types.len() != vars.len() {
                    return G::Const(0.0);
                }
                // An aggregation that reads no outer variable (`exists_{?x,
                // ?y} [GOAL(?x, ?y) ^ robot-at(?x, ?y)]` inside every cell's
                // cpf) grounds the same everywhere: once, then copies.
                let key = e as *const Expr as usize;
                if plan.closed {
                    if let Some(g) = self.closed_ground.get(&key) {
                        return g.clone();
                    }
                }
                if let Some(g) = self.factored_sum(e, &plan, env) {
                    return g;
                }
                let g = shallow(self.aggregation(e, &plan, env));
                if plan.closed {
                    self.closed_ground.insert(key, g.clone());
                }
                return g;
            }
            ExprKind::If {
                cond,
                then,
                otherwise,
            } => {
                let gc = self.expr(cond, env);
                if let G::Const(c) = gc {
                    // Only the branch taken is grounded.
                    return if truth(c) {
                        self.expr(then, env)
                    } else {
                        self.expr(otherwise, env)
                    };
                }
                G::If(
                    Box::new(gc),
                    Box::new(self.expr(then, env)),
                    Box::new(self.expr(otherwise, env)),
                )
            }
            ExprKind::Switch { scrutinee, cases } => {
                let s = self.expr(scrutinee, env);
                let mut arms: Vec<(f64, G)> = Vec::new();
                let mut default = None;
                for c in cases {
                    let body = self.expr(&c.body, env);
                    match &c.pattern {
                        Some(p) => {
                            let v = self.literal(p);
                            arms.push((v, body));
                        }
                        None => default = Some(body),
                    }
                }
                // Without a default, a value no case matches takes the last case.
                let mut acc = match default {
                    Some(d) => d,
                    None => match arms.pop() {
                        Some((_, body)) => body,
                        None => G::Const(0.0),
                    },
                };
                for (v, body) in arms.into_iter().rev() {
                    acc = shallow(G::If(
                        Box::new(shallow(G::Bin(
                            BinOp::Eq,
                            Box::new(s.clone()),
                            Box::new(G::Const(v)),
                        ))),
                        Box::new(body),
                        Box::new(acc),
                    ));
                }
                acc
            }
            ExprKind::Call { func, args } => {
                let gs: Vec<G> = args.iter().map(|a| self.expr(a, env)).collect();
                match Builtin::from_name(&func.name, gs.len()) {
                    Some(f) => G::Func(f, gs),
                    None => {
                        self.error(
                            e.span,
                            format!("unknown function `{}`", func.name),
                            "see docs/diagnostics.md",
                        );
                        return G::Const(0.0);
                    }
                }
            }
            ExprKind::Dist {
                kind,
                type_arg,
                args,
                cases,
            } => {
                let gs: Vec<G> = args.iter().map(|a| self.expr(a, env)).collect();
                match kind.spec().lowering {
                    Lowering::Identity => {
                        return gs.into_iter().next().unwrap_or(G::Const(0.0));
                    }
                    Lowering::Draw => {}
                    Lowering::Cases => {
                        let mut cs: Vec<(f64, G)> = Vec::with_capacity(cases.len());
                        for c in cases {
                            let v = match &c.value.kind {
                                LitKind::Enum(v) => self.sym(&format!("@{v}")) as f64,
                                LitKind::Object(o) | LitKind::Name(o) => self.sym(o) as f64,
                                _ => 0.0,
                            };
                            cs.push((v, self.expr(&c.prob, env)));
                        }
                        return shallow(G::Discrete(*kind == DistKind::UnnormDiscrete, cs));
                    }
                    Lowering::Vector => {
                        return self.vector_component(e, *kind, type_arg.as_ref(), gs, cases, env);
                    }
                }
                let op = Op::Draw(*kind);
                G::Dist(op, gs)
            }
        };
        shallow(g)
    }

    /// The pvariable a reference names, cached by the reference's address
    /// (grounding visits the same references many times).
    pub(super) fn lookup(&mut self, p: &ast::PVarExpr) -> Option<PVarId> {
        let key = p as *const ast::PVarExpr as usize;
        let dm = self.dm;
        *self
            .pvar_cache
            .entry(key)
            .or_insert_with(|| dm.pvar_id(&p.name.name))
    }

    /// Whether an expression is a (possibly negated) non-fluent reference
    /// with variable arguments: cheap to ground, and constant.
    pub(super) fn is_nonfluent(&mut self, e: &Expr) -> bool {
        match &e.kind {
            ExprKind::Unary(UnOp::Not, x) => self.is_nonfluent(x),
            ExprKind::PVar(p) => {
                p.args().iter().all(|a| matches!(a.kind, ExprKind::Var(_)))
                    && matches!(
                        self.lookup(p).map(|id| self.dm.pvar(id).kind),
                        Some(FluentKind::NonFluent)
                    )
            }
            _ => false,
        }
    }

    pub(super) fn literal(&mut self, l: &ast::Literal) -> f64 {
        match &l.kind {
            LitKind::Bool(x) => b(*x),
            LitKind::Int(n) => *n as f64,
            LitKind::Real(x) => *x,
            LitKind::PosInf => f64::INFINITY,
            LitKind::NegInf => f64::NEG_INFINITY,
            LitKind::Enum(v) => self.sym(&format!("@{v}")) as f64,
            LitKind::Object(o) | LitKind::Name(o) => self.sym(o) as f64,
        }
    }

    /// The arguments of a fluent reference: symbols where known now, ground
    /// trees where an argument is itself a fluent (RDDL 2's nested references).
    pub(super) fn args(&mut self, p: &'a ast::PVarExpr, env: &mut Vec<(&'a str, u32)>) -> Vec<Arg> {
        let mut out = Vec::with_capacity(p.args().len());
        for a in p.args() {
            let v = match &a.kind {
                ExprKind::Var(v) => env
                    .iter()
                    .rev()
                    .find(|(n, _)| *n == v.as_str())
                    .map(|(_, s)| *s),
                ExprKind::Object(o) => Some(self.sym(o)),
                ExprKind::Enum(v) => Some(self.sym(&format!("@{v}"))),
                ExprKind::PVar(q)
                    if q.args.is_none() && self.dm.pvar_id(&q.name.name).is_none() =>
                {
                    Some(self.sym(&q.name.name))
                }
                _ => None,
            };
            out.push(match v {
                Some(s) => Arg::Fixed(s),
                None => Arg::Dynamic(self.expr(a, env)),
            });
        }
        out
    }

    /// A fluent reference; dynamic arguments become a chain of ifs over
    /// the values they can take.
    pub(super) fn pvar(&mut self, e: &Expr, p: &ast::PVarExpr, args: Vec<Arg>) -> G {
        let Some(id) = self.dm.pvar_id(&p.name.name) else {
            // A bare object name (checked by the model).
            return G::Const(self.sym(&p.name.name) as f64);
        };
        let Some(i) = args.iter().position(|a| matches!(a, Arg::Dynamic(_))) else {
            let fixed: Vec<u32> = args
                .into_iter()
                .map(|a| if let Arg::Fixed(s) = a { s } else { 0 })
                .collect();
            return self.ground_ref(e, id, p.primed, &fixed);
        };
        let Arg::Dynamic(dg) = args[i].clone() else {
            return G::Const(0.0);
        };
        let t = self.dm.pvar(id).params[i].0 as usize;
        let mut acc = G::Const(0.0);
        for j in (0..self.members[t].len()).rev() {
            let m = self.members[t][j];
            let mut a2 = args.clone();
            a2[i] = Arg::Fixed(m);
            let branch = self.pvar(e, p, a2);
            acc = shallow(G::If(
                Box::new(shallow(G::Bin(
                    BinOp::Eq,
                    Box::new(dg.clone()),
                    Box::new(G::Const(m as f64)),
                ))),
                Box::new(branch),
                Box::new(acc),
            ));
        }
        acc
    }

    pub(super) fn ground_ref(&mut self, e: &Expr, id: PVarId, primed: bool, args: &[u32]) -> G {
        let kind = self.dm.pvar(id).kind;
        let Some(d) = self.dense(id, args) else {
            return G::Const(0.0);
        };
        let slot = self.slot[d];
        match kind {
            FluentKind::NonFluent => G::Const(self.nfval[d]),
            FluentKind::State if primed => G::Next(slot),
            FluentKind::State => G::State(slot),
            FluentKind::Action => G::Action(slot),
            FluentKind::Interm | FluentKind::Derived => G::Interm(slot),
            FluentKind::Observ => {
                let name = self.name_of(&(id, args.to_vec()));
                self.error(
                    e.span,
                    format!("observation `{name}` is read in an expression"),
                    "observ-fluents are outputs for the planner; cpfs, the reward and constraints cannot read them",
                );
                G::Const(0.0)
            }
        }
    }
}

/// Whether `e` reads a variable that is not in `bound` or bound inside it.
/// A Dirichlet or Multinomial counts as free: its grounding depends on the
/// cpf's head, not only on the variables.
pub(super) fn has_free_var<'e>(e: &'e Expr, bound: &mut Vec<&'e str>) -> bool {
    match &e.kind {
        ExprKind::Var(v) => !bound.contains(&v.as_str()),
        ExprKind::Dist {
            kind: DistKind::Dirichlet | DistKind::Multinomial,
            ..
        } => true,
        ExprKind::Aggregation { vars, body, .. } => {
            let n = bound.len();
            bound.extend(vars.iter().map(|v| v.var.name.as_str()));
            let free = has_free_var(body, bound);
            bound.truncate(n);
            free
        }
        _ => relplan_front::syntax::visit::children(e)
            .into_iter()
            .any(|c| has_free_var(c, bound)),
    }
}

/// An argument of a fluent reference during grounding.
#[derive(Clone, Debug)]
pub(super) enum Arg {
    Fixed(u32),
    Dynamic(G),
}
