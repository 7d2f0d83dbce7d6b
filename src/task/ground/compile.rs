//! Grounding: from a checked model and one instance to a [`GroundTask`].
//!
//! Passes, in the manner of PROST's parser: instantiate every cpf, the
//! reward and the constraints over the instance's objects into a ground
//! tree (non-fluents folded in as constants, quantifiers, aggregations and
//! switches expanded); simplify (constant folding); turn state fluents whose
//! cpf is the identity into constants and prune action groundings that the
//! preconditions forbid in every state, simplifying again until nothing
//! changes; order interm fluents and next-state cpfs; and emit stack-machine
//! code.
//!
//! Invariant: grounding is deterministic. Nothing here iterates a hash map
//! into its output, so grounding twice gives byte-identical tasks.

use super::task::*;
use relplan_front::diag::{Code as DCode, Diagnostic};
use relplan_front::model::{DomainModel, InstanceModel, Model, PVarId, TypeKind, Value, ValueType};
use relplan_front::syntax::ast::{
    self, AggOp, BinOp, DistKind, Expr, ExprKind, FluentKind, LitKind, UnOp,
};
use relplan_front::syntax::printer;
use std::collections::{BTreeSet, HashMap};

/// A ground expression tree, before code generation.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum G {
    Const(f64),
    State(u32),
    Next(u32),
    Action(u32),
    Interm(u32),
    Not(Box<G>),
    Neg(Box<G>),
    Bin(BinOp, Box<G>, Box<G>),
    Nary(Nary, Vec<G>),
    Arg(bool, Vec<(f64, G)>),
    If(Box<G>, Box<G>, Box<G>),
    Func(Builtin, Vec<G>),
    Dist(Op, Vec<G>),
    Discrete(bool, Vec<(f64, G)>),
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Nary {
    Sum,
    Prod,
    Min,
    Max,
    All,
    Any,
}

fn truth(x: f64) -> bool {
    x != 0.0
}

fn b(x: bool) -> f64 {
    if x {
        1.0
    } else {
        0.0
    }
}

impl G {
    fn is_ref(&self) -> bool {
        matches!(self, G::State(_) | G::Next(_) | G::Action(_) | G::Interm(_))
    }

    /// Calls `f` on each direct child.
    fn for_each_child(&self, f: &mut dyn FnMut(&G)) {
        match self {
            G::Const(_) | G::State(_) | G::Next(_) | G::Action(_) | G::Interm(_) => {}
            G::Not(x) | G::Neg(x) => f(x),
            G::Bin(_, a, c) => {
                f(a);
                f(c);
            }
            G::Nary(_, v) | G::Func(_, v) | G::Dist(_, v) => v.iter().for_each(f),
            G::Arg(_, v) | G::Discrete(_, v) => v.iter().for_each(|(_, g)| f(g)),
            G::If(c, t, e) => {
                f(c);
                f(t);
                f(e);
            }
        }
    }

    /// Calls `f` on each direct child, mutably.
    fn for_each_child_mut(&mut self, f: &mut dyn FnMut(&mut G)) {
        match self {
            G::Const(_) | G::State(_) | G::Next(_) | G::Action(_) | G::Interm(_) => {}
            G::Not(x) | G::Neg(x) => f(x),
            G::Bin(_, a, c) => {
                f(a);
                f(c);
            }
            G::Nary(_, v) | G::Func(_, v) | G::Dist(_, v) => v.iter_mut().for_each(f),
            G::Arg(_, v) | G::Discrete(_, v) => v.iter_mut().for_each(|(_, g)| f(g)),
            G::If(c, t, e) => {
                f(c);
                f(t);
                f(e);
            }
        }
    }

    fn is_random(&self) -> bool {
        if matches!(self, G::Dist(..) | G::Discrete(..)) {
            return true;
        }
        let mut random = false;
        self.for_each_child(&mut |c| random = random || c.is_random());
        random
    }

    /// Replaces references for which `f` gives a value.
    fn substitute(&mut self, f: &impl Fn(&G) -> Option<f64>) {
        if let Some(v) = f(self) {
            *self = G::Const(v);
            return;
        }
        self.for_each_child_mut(&mut |c| c.substitute(f));
    }

    fn visit_refs(&self, out: &mut Vec<G>) {
        if self.is_ref() {
            out.push(self.clone());
        } else {
            self.for_each_child(&mut |c| c.visit_refs(out));
        }
    }
}

/// Simplifies a whole tree, children first.
pub(crate) fn simplify(g: G) -> G {
    let g = match g {
        G::Not(x) => G::Not(Box::new(simplify(*x))),
        G::Neg(x) => G::Neg(Box::new(simplify(*x))),
        G::Bin(op, x, y) => G::Bin(op, Box::new(simplify(*x)), Box::new(simplify(*y))),
        G::Nary(op, items) => G::Nary(op, items.into_iter().map(simplify).collect()),
        G::Arg(m, items) => G::Arg(
            m,
            items.into_iter().map(|(s, g)| (s, simplify(g))).collect(),
        ),
        G::If(c, t, e) => G::If(
            Box::new(simplify(*c)),
            Box::new(simplify(*t)),
            Box::new(simplify(*e)),
        ),
        G::Func(f, args) => G::Func(f, args.into_iter().map(simplify).collect()),
        G::Dist(op, args) => G::Dist(op, args.into_iter().map(simplify).collect()),
        G::Discrete(n, cases) => G::Discrete(
            n,
            cases.into_iter().map(|(v, g)| (v, simplify(g))).collect(),
        ),
        other => other,
    };
    shallow(g)
}

/// Constant folding and the logical identities at the top node of a tree
/// whose children are already simplified. Never drops a random
/// sub-expression that could still be sampled, except where its value
/// cannot matter (an untaken branch).
pub(crate) fn shallow(g: G) -> G {
    match g {
        G::Not(x) => match *x {
            G::Const(c) => G::Const(b(!truth(c))),
            G::Not(y) => *y,
            y => G::Not(Box::new(y)),
        },
        G::Neg(x) => match *x {
            G::Const(c) => G::Const(-c),
            y => G::Neg(Box::new(y)),
        },
        G::Bin(op, x, y) => {
            let (x, y) = (*x, *y);
            match (op, &x, &y) {
                (_, G::Const(a), G::Const(c)) => G::Const(binop(op, *a, *c)),
                (BinOp::Imply, G::Const(a), _) => {
                    if truth(*a) {
                        y
                    } else {
                        G::Const(1.0)
                    }
                }
                (BinOp::Imply, _, G::Const(c)) if !x.is_random() => {
                    if truth(*c) {
                        G::Const(1.0)
                    } else {
                        shallow(G::Not(Box::new(x)))
                    }
                }
                (BinOp::Add, G::Const(z), _) if *z == 0.0 => y,
                (BinOp::Add | BinOp::Sub, _, G::Const(z)) if *z == 0.0 => x,
                (BinOp::Mul, G::Const(o), _) if *o == 1.0 => y,
                (BinOp::Mul | BinOp::Div, _, G::Const(o)) if *o == 1.0 => x,
                _ => G::Bin(op, Box::new(x), Box::new(y)),
            }
        }
        G::Nary(op, items) => {
            let mut out = Vec::new();
            let mut acc: Option<f64> = None;
            for it in items {
                match it {
                    // Flatten nested sums, conjunctions, ...
                    G::Nary(op2, inner) if op2 == op => out.extend(inner),
                    G::Const(c) => {
                        acc = Some(match acc {
                            None => c,
                            Some(a) => fold(op, a, c),
                        })
                    }
                    other => out.push(other),
                }
            }
            // Absorbing constants.
            if let Some(a) = acc {
                match op {
                    Nary::All if !truth(a) && !out.iter().any(G::is_random) => {
                        return G::Const(0.0)
                    }
                    Nary::Any if truth(a) && !out.iter().any(G::is_random) => return G::Const(1.0),
                    Nary::All | Nary::Any => {
                        // A neutral constant drops out; an absorbing one with a
                        // random sibling is kept so the sibling is still sampled.
                        let neutral = (op == Nary::All) == truth(a);
                        if !neutral {
                            out.push(G::Const(a));
                        }
                    }
                    Nary::Sum if a == 0.0 => {}
                    Nary::Prod if a == 1.0 => {}
                    _ => out.push(G::Const(a)),
                }
            }
            match out.len() {
                0 => G::Const(match op {
                    Nary::Sum => 0.0,
                    Nary::Prod => 1.0,
                    Nary::Min => acc.unwrap_or(f64::INFINITY),
                    Nary::Max => acc.unwrap_or(f64::NEG_INFINITY),
                    Nary::All => 1.0,
                    Nary::Any => 0.0,
                }),
                1 if matches!(op, Nary::Sum | Nary::Prod | Nary::Min | Nary::Max) => {
                    out.pop().expect("one item")
                }
                _ => G::Nary(op, out),
            }
        }
        G::Arg(max, items) => {
            if !items.is_empty() && items.iter().all(|(_, g)| matches!(g, G::Const(_))) {
                let vals: Vec<(f64, f64)> = items
                    .iter()
                    .map(|(s, g)| (*s, if let G::Const(c) = g { *c } else { 0.0 }))
                    .collect();
                return G::Const(arg_pick(max, &vals));
            }
            G::Arg(max, items)
        }
        G::If(c, t, e) => match *c {
            G::Const(x) => {
                if truth(x) {
                    *t
                } else {
                    *e
                }
            }
            c => {
                let (t, e) = (*t, *e);
                if t == e && !c.is_random() && !t.is_random() {
                    t
                } else {
                    G::If(Box::new(c), Box::new(t), Box::new(e))
                }
            }
        },
        G::Func(f, args) => {
            if let [G::Const(a)] = args.as_slice() {
                return G::Const(f.apply(*a, 0.0));
            }
            if let [G::Const(a), G::Const(c)] = args.as_slice() {
                return G::Const(f.apply(*a, *c));
            }
            G::Func(f, args)
        }
        G::Dist(op, args) => {
            if op == Op::Bernoulli {
                if let [G::Const(p)] = args.as_slice() {
                    if *p <= 0.0 {
                        return G::Const(0.0);
                    }
                    if *p >= 1.0 {
                        return G::Const(1.0);
                    }
                }
            }
            G::Dist(op, args)
        }
        other => other,
    }
}

pub(crate) fn binop(op: BinOp, a: f64, c: f64) -> f64 {
    match op {
        BinOp::Equiv => b(truth(a) == truth(c)),
        BinOp::Imply => b(!truth(a) || truth(c)),
        BinOp::Or => b(truth(a) || truth(c)),
        BinOp::And => b(truth(a) && truth(c)),
        BinOp::Eq => b(a == c),
        BinOp::Neq => b(a != c),
        BinOp::Lt => b(a < c),
        BinOp::Le => b(a <= c),
        BinOp::Gt => b(a > c),
        BinOp::Ge => b(a >= c),
        BinOp::Add => a + c,
        BinOp::Sub => a - c,
        BinOp::Mul => a * c,
        BinOp::Div => a / c,
    }
}

fn fold(op: Nary, a: f64, c: f64) -> f64 {
    match op {
        Nary::Sum => a + c,
        Nary::Prod => a * c,
        Nary::Min => a.min(c),
        Nary::Max => a.max(c),
        Nary::All => b(truth(a) && truth(c)),
        Nary::Any => b(truth(a) || truth(c)),
    }
}

/// The symbol of the least (or greatest) value; the first one on ties.
pub(crate) fn arg_pick(max: bool, vals: &[(f64, f64)]) -> f64 {
    let mut best = vals[0];
    for &(s, v) in &vals[1..] {
        if (max && v > best.1) || (!max && v < best.1) {
            best = (s, v);
        }
    }
    best.0
}

/// Emits postfix code for a ground tree.
pub(crate) fn emit(g: &G, ops: &mut Vec<Op>) {
    match g {
        G::Const(c) => ops.push(Op::Const(*c)),
        G::State(i) => ops.push(Op::State(*i)),
        G::Next(i) => ops.push(Op::Next(*i)),
        G::Action(i) => ops.push(Op::Action(*i)),
        G::Interm(i) => ops.push(Op::Interm(*i)),
        G::Not(x) => {
            emit(x, ops);
            ops.push(Op::Not);
        }
        G::Neg(x) => {
            emit(x, ops);
            ops.push(Op::Neg);
        }
        G::Bin(op, x, y) => {
            emit(x, ops);
            emit(y, ops);
            ops.push(match op {
                BinOp::Equiv => Op::Equiv,
                BinOp::Imply => Op::Imply,
                BinOp::Or => Op::Or,
                BinOp::And => Op::And,
                BinOp::Eq => Op::Eq,
                BinOp::Neq => Op::Neq,
                BinOp::Lt => Op::Lt,
                BinOp::Le => Op::Le,
                BinOp::Gt => Op::Gt,
                BinOp::Ge => Op::Ge,
                BinOp::Add => Op::Add,
                BinOp::Sub => Op::Sub,
                BinOp::Mul => Op::Mul,
                BinOp::Div => Op::Div,
            });
        }
        G::Nary(op, items) => {
            for it in items {
                emit(it, ops);
            }
            let n = items.len() as u32;
            ops.push(match op {
                Nary::Sum => Op::Sum(n),
                Nary::Prod => Op::Prod(n),
                Nary::Min => Op::Min(n),
                Nary::Max => Op::Max(n),
                Nary::All => Op::All(n),
                Nary::Any => Op::Any(n),
            });
        }
        G::Arg(max, items) => {
            for (s, it) in items {
                ops.push(Op::Const(*s));
                emit(it, ops);
            }
            let n = items.len() as u32;
            ops.push(if *max { Op::ArgMax(n) } else { Op::ArgMin(n) });
        }
        G::If(c, t, e) => {
            emit(c, ops);
            let jz = ops.len();
            ops.push(Op::JumpIfZero(0));
            emit(t, ops);
            let jmp = ops.len();
            ops.push(Op::Jump(0));
            let else_at = ops.len() as u32;
            emit(e, ops);
            let end = ops.len() as u32;
            ops[jz] = Op::JumpIfZero(else_at);
            ops[jmp] = Op::Jump(end);
        }
        G::Func(f, args) => {
            for a in args {
                emit(a, ops);
            }
            ops.push(Op::Func(*f));
        }
        G::Dist(op, args) => {
            for a in args {
                emit(a, ops);
            }
            ops.push(*op);
        }
        G::Discrete(norm, cases) => {
            for (v, p) in cases {
                ops.push(Op::Const(*v));
                emit(p, ops);
            }
            ops.push(Op::Discrete(cases.len() as u32, *norm));
        }
    }
}

fn code(g: &G) -> Code {
    let mut ops = Vec::new();
    emit(g, &mut ops);
    Code { ops }
}

/// Grounds one instance of a checked model. The model must have no errors.
pub fn ground(model: &Model, instance: usize) -> Result<GroundTask, Vec<Diagnostic>> {
    let im = &model.instances[instance];
    let Some(di) = im.domain else {
        return Err(vec![Diagnostic::new(
            DCode::UnknownDomain,
            im.ast.name.span,
            format!("instance `{}` has no domain to ground", im.name),
        )]);
    };
    let dm = &model.domains[di];
    let nf = im.non_fluents.map(|i| &model.non_fluents[i]);
    let mut g = Grounder::new(dm, im, nf.map(|n| n.values.as_slice()).unwrap_or(&[]));
    let task = g.run();
    if g.errors.is_empty() {
        Ok(task)
    } else {
        Err(g.errors)
    }
}

struct Grounder<'a> {
    dm: &'a DomainModel,
    im: &'a InstanceModel,
    symbols: Vec<String>,
    sym_index: HashMap<String, u32>,
    /// Symbols of each type's members, by type id.
    members: Vec<Vec<u32>>,
    /// `member_pos[type][symbol]`: 1 + the symbol's position among the
    /// type's members, or 0.
    member_pos: Vec<Vec<u32>>,
    /// Every ground pvariable has a dense index: `pvar_base[p]` plus the
    /// mixed-radix index of its arguments' positions.
    pvar_base: Vec<usize>,
    /// By dense index: the ground fluent's index among its kind (state,
    /// action, interm, observ), or `u32::MAX`.
    slot: Vec<u32>,
    /// By dense index: non-fluent values.
    nfval: Vec<f64>,
    /// Resolved pvariable of each fluent reference in the AST, keyed by the
    /// reference's address: grounding visits the same references many times.
    pvar_cache: rustc_hash::FxHashMap<usize, Option<PVarId>>,
    /// What grounding an aggregation needs besides its AST, by the
    /// aggregation's address: built once, used at every instantiation.
    agg_plans: rustc_hash::FxHashMap<usize, std::rc::Rc<AggPlan<'a>>>,
    /// The ground tree of each aggregation (by address) that reads no
    /// outer variable.
    closed_ground: rustc_hash::FxHashMap<usize, G>,
    /// Indexes of non-fluents' true entries, for aggregation drivers.
    nf_indexes: Vec<NfIndex>,
    /// `nf_indexes` position of each (pvariable, driven argument).
    nf_index_of: rustc_hash::FxHashMap<(PVarId, usize), usize>,
    state: Vec<Fluent>,
    actions: Vec<Fluent>,
    interms: Vec<Fluent>,
    observs: Vec<Fluent>,
    errors: Vec<Diagnostic>,
    /// What is being grounded, for error messages.
    context: String,
    /// The ground cpf being grounded, named only when an error needs it.
    cpf_context: Option<(PVarId, Vec<u32>)>,
    /// The cpf being grounded: its head's variables and its body.
    cpf_vars: Vec<&'a str>,
    cpf_body: Option<&'a Expr>,
    /// Dirichlet and Multinomial nodes already checked (by address), and
    /// whether they can be grounded.
    vector_ok: rustc_hash::FxHashMap<usize, bool>,
}

impl<'a> Grounder<'a> {
    fn new(
        dm: &'a DomainModel,
        im: &'a InstanceModel,
        nf_values: &[relplan_front::model::Assignment],
    ) -> Grounder<'a> {
        let mut g = Grounder {
            dm,
            im,
            symbols: Vec::new(),
            sym_index: HashMap::new(),
            members: Vec::new(),
            member_pos: Vec::new(),
            pvar_base: Vec::new(),
            slot: Vec::new(),
            nfval: Vec::new(),
            pvar_cache: Default::default(),
            agg_plans: Default::default(),
            closed_ground: Default::default(),
            nf_indexes: Vec::new(),
            nf_index_of: Default::default(),
            state: Vec::new(),
            actions: Vec::new(),
            interms: Vec::new(),
            observs: Vec::new(),
            errors: Vec::new(),
            context: String::new(),
            cpf_context: None,
            cpf_vars: Vec::new(),
            cpf_body: None,
            vector_ok: Default::default(),
        };
        for (ti, t) in dm.types.iter().enumerate() {
            let names: Vec<String> = match &t.kind {
                TypeKind::Enum { values } => values.iter().map(|v| format!("@{v}")).collect(),
                TypeKind::Object { .. } => im
                    .objects
                    .get(&relplan_front::model::TypeId(ti as u32))
                    .cloned()
                    .unwrap_or_default(),
            };
            let ids = names.into_iter().map(|n| g.sym(&n)).collect();
            g.members.push(ids);
        }
        let nsym = g.symbols.len();
        for ms in &g.members {
            let mut pos = vec![0u32; nsym];
            for (k, &m) in ms.iter().enumerate() {
                pos[m as usize] = k as u32 + 1;
            }
            g.member_pos.push(pos);
        }
        let mut total = 0usize;
        for p in &dm.pvars {
            g.pvar_base.push(total);
            let size = p
                .params
                .iter()
                .map(|t| g.members[t.0 as usize].len())
                .product::<usize>();
            total += size;
        }
        g.slot = vec![u32::MAX; total];
        g.nfval = vec![0.0; total];
        // Non-fluents: defaults, then the block's values.
        for (pi, p) in dm.pvars.iter().enumerate() {
            if p.kind != FluentKind::NonFluent {
                continue;
            }
            let default = p
                .default
                .as_ref()
                .map(|v| g.value(v, p.range))
                .unwrap_or(0.0);
            let base = g.pvar_base[pi];
            let end = g.pvar_base.get(pi + 1).copied().unwrap_or(total);
            g.nfval[base..end].fill(default);
        }
        for a in nf_values {
            let args = g.arg_syms(a.pvar, &a.args);
            let v = g.value(&a.value, dm.pvar(a.pvar).range);
            if let Some(d) = g.dense(a.pvar, &args) {
                g.nfval[d] = v;
            }
        }
        g
    }

    /// The dense index of a ground pvariable, if every argument is a member
    /// of its parameter's type.
    fn dense(&self, pvar: PVarId, args: &[u32]) -> Option<usize> {
        let params = &self.dm.pvar(pvar).params;
        let mut idx = 0usize;
        for (t, &a) in params.iter().zip(args) {
            let t = t.0 as usize;
            let pos = *self.member_pos[t].get(a as usize)?;
            if pos == 0 {
                return None;
            }
            idx = idx * self.members[t].len() + (pos as usize - 1);
        }
        Some(self.pvar_base[pvar.0 as usize] + idx)
    }

    fn sym(&mut self, name: &str) -> u32 {
        if let Some(&i) = self.sym_index.get(name) {
            return i;
        }
        let i = self.symbols.len() as u32;
        self.symbols.push(name.to_string());
        self.sym_index.insert(name.to_string(), i);
        i
    }

    fn value(&mut self, v: &Value, range: ValueType) -> f64 {
        match v {
            Value::Bool(x) => b(*x),
            Value::Int(n) => *n as f64,
            Value::Real(x) => *x,
            Value::Symbol(s) => match range {
                ValueType::Enum(_) => self.sym(&format!("@{s}")) as f64,
                _ => self.sym(s) as f64,
            },
        }
    }

    fn arg_syms(&mut self, pvar: PVarId, args: &[String]) -> Vec<u32> {
        let params = self.dm.pvar(pvar).params.clone();
        args.iter()
            .zip(params)
            .map(|(a, t)| match self.dm.ty(t).kind {
                TypeKind::Enum { .. } => self.sym(&format!("@{a}")),
                TypeKind::Object { .. } => self.sym(a),
            })
            .collect()
    }

    /// Every combination of members of the given types, in order, as one
    /// flat list of `types.len()` symbols per combination.
    fn combos(&self, types: &[relplan_front::model::TypeId]) -> Combos {
        let arity = types.len();
        let sizes: Vec<usize> = types
            .iter()
            .map(|t| self.members[t.0 as usize].len())
            .collect();
        let count: usize = sizes.iter().product();
        let mut flat = Vec::with_capacity(count * arity);
        let mut digits = vec![0usize; arity];
        for _ in 0..count {
            for (k, t) in types.iter().enumerate() {
                flat.push(self.members[t.0 as usize][digits[k]]);
            }
            for k in (0..arity).rev() {
                digits[k] += 1;
                if digits[k] < sizes[k] {
                    break;
                }
                digits[k] = 0;
            }
        }
        Combos { flat, arity, count }
    }

    fn fluent(&self, pvar: PVarId, args: &[u32], default: f64) -> Fluent {
        let p = self.dm.pvar(pvar);
        let names: Vec<String> = args
            .iter()
            .map(|&a| self.symbols[a as usize].clone())
            .collect();
        let len = p.name.len() + 2 + names.iter().map(|n| n.len() + 2).sum::<usize>();
        let mut name = String::with_capacity(len);
        name.push_str(&p.name);
        if !names.is_empty() {
            name.push('(');
            for (i, n) in names.iter().enumerate() {
                if i > 0 {
                    name.push_str(", ");
                }
                name.push_str(n);
            }
            name.push(')');
        }
        let range = match p.range {
            ValueType::Bool => Range::Bool,
            ValueType::Int => Range::Int,
            ValueType::Real => Range::Real,
            ValueType::Object(t) => Range::Object(self.dm.ty(t).name.clone()),
            ValueType::Enum(t) => Range::Enum(self.dm.ty(t).name.clone()),
        };
        Fluent {
            name,
            fluent: p.name.clone(),
            args: names,
            range,
            default,
        }
    }

    /// What is being grounded, for an error's note.
    fn context_text(&self) -> String {
        match &self.cpf_context {
            Some(key) if self.dm.pvar(key.0).kind == FluentKind::State => {
                format!("`{}'`", self.name_of(key))
            }
            Some(key) => format!("`{}`", self.name_of(key)),
            None => self.context.clone(),
        }
    }

    fn error(&mut self, span: relplan_front::source::Span, msg: String, help: &str) {
        let d = Diagnostic::new(DCode::ValueType, span, msg)
            .with_note(format!("while grounding {}", self.context_text()))
            .with_help(help.to_string());
        self.errors.push(d);
    }

    fn run(&mut self) -> GroundTask {
        let dm = self.dm;
        // Ground fluents, in declaration order of their pvariables.
        let mut interm_pvars = Vec::new();
        for (pi, p) in dm.pvars.iter().enumerate() {
            if p.kind == FluentKind::NonFluent {
                // Folded into constants; `listed_non_fluents` names them.
                continue;
            }
            let id = PVarId(pi as u32);
            let default = p.default.clone();
            let combos = self.combos(&p.params);
            for args in combos.iter() {
                let d = default
                    .as_ref()
                    .map(|v| self.value(v, p.range))
                    .unwrap_or(0.0);
                let f = self.fluent(id, args, d);
                let d = self.dense(id, args).expect("members of their own types");
                match p.kind {
                    FluentKind::State => {
                        self.slot[d] = self.state.len() as u32;
                        self.state.push(f);
                    }
                    FluentKind::Action => {
                        self.slot[d] = self.actions.len() as u32;
                        self.actions.push(f);
                    }
                    FluentKind::Interm | FluentKind::Derived => {
                        self.slot[d] = self.interms.len() as u32;
                        interm_pvars.push((id, args.to_vec()));
                        self.interms.push(f);
                    }
                    FluentKind::Observ => {
                        self.slot[d] = self.observs.len() as u32;
                        self.observs.push(f);
                    }
                    FluentKind::NonFluent => {}
                }
            }
        }
        // Initial state: defaults, then init-state.
        let mut init: Vec<f64> = self.state.iter().map(|f| f.default).collect();
        for a in &self.im.init_state {
            let args = self.arg_syms(a.pvar, &a.args);
            let v = self.value(&a.value, dm.pvar(a.pvar).range);
            if let Some(d) = self.dense(a.pvar, &args) {
                init[self.slot[d] as usize] = v;
            }
        }
        // Instantiate the cpfs.
        let mut next: Vec<G> = vec![G::Const(0.0); self.state.len()];
        let mut interm: Vec<G> = vec![G::Const(0.0); self.interms.len()];
        let mut observ: Vec<G> = vec![G::Const(0.0); self.observs.len()];
        for (pi, p) in dm.pvars.iter().enumerate() {
            let id = PVarId(pi as u32);
            let Some(ci) = p.cpf else { continue };
            let cpf = &dm.ast.cpfs[ci];
            let vars: Vec<&'a str> = cpf
                .head
                .args()
                .iter()
                .map(|a| match &a.kind {
                    ExprKind::Var(v) => v.as_str(),
                    _ => "",
                })
                .collect();
            self.cpf_vars = vars.clone();
            self.cpf_body = Some(&cpf.expr);
            let combos = self.combos(&p.params);
            for args in combos.iter() {
                let mut env: Vec<(&'a str, u32)> =
                    vars.iter().copied().zip(args.iter().copied()).collect();
                match &mut self.cpf_context {
                    Some((cid, cargs)) => {
                        *cid = id;
                        cargs.clear();
                        cargs.extend_from_slice(args);
                    }
                    None => self.cpf_context = Some((id, args.to_vec())),
                }
                let gexpr = self.expr(&cpf.expr, &mut env);
                let slot = self.slot[self.dense(id, args).expect("ground fluent")] as usize;
                match p.kind {
                    FluentKind::State => next[slot] = gexpr,
                    FluentKind::Interm | FluentKind::Derived => interm[slot] = gexpr,
                    FluentKind::Observ => observ[slot] = gexpr,
                    _ => {}
                }
            }
        }
        self.cpf_context = None;
        self.cpf_body = None;
        self.context = "the reward".into();
        let mut reward = match &dm.ast.reward {
            Some(r) => self.expr(r, &mut Vec::new()),
            None => G::Const(0.0),
        };
        let mut constraints: Vec<(ConstraintKind, String, G)> = Vec::new();
        for (kind, list) in [
            (
                ConstraintKind::ActionPrecondition,
                &dm.ast.action_preconditions,
            ),
            (
                ConstraintKind::StateActionConstraint,
                &dm.ast.state_action_constraints,
            ),
            (ConstraintKind::StateInvariant, &dm.ast.state_invariants),
        ] {
            for e in list.iter() {
                let text = printer::expr(e);
                self.context = format!("the constraint `{text}`");
                let g = self.expr(e, &mut Vec::new());
                constraints.push((kind, text, g));
            }
        }
        let mut terminate = match &self.im.ast.horizon {
            Some((ast::Horizon::TerminateWhen(e), _)) => {
                self.context = "the terminate-when condition".into();
                Some(self.expr(e, &mut Vec::new()))
            }
            _ => None,
        };

        // Simplify to a fixed point: constant state fluents and statically
        // illegal actions become constants, which may simplify more.
        let mut constant_state: BTreeSet<u32> = BTreeSet::new();
        let mut pruned: BTreeSet<u32> = BTreeSet::new();
        let noop: Vec<f64> = self.actions.iter().map(|a| a.default).collect();
        let n_next = next.len();
        let kinds: Vec<ConstraintKind> = constraints.iter().map(|c| c.0).collect();
        let first_constraint = n_next + interm.len() + observ.len() + 1;
        let mut trees: Vec<&mut G> = next
            .iter_mut()
            .chain(interm.iter_mut())
            .chain(observ.iter_mut())
            .chain(std::iter::once(&mut reward))
            .chain(constraints.iter_mut().map(|c| &mut c.2))
            .chain(terminate.iter_mut())
            .collect();
        // Every tree was simplified as it was built (`shallow` at each
        // node), so a pass is needed only for the trees that read what
        // became constant. Simplification only removes references, so the
        // readers found before the first pass are a superset of the readers
        // at any later pass.
        let mut dirty: Vec<bool> = vec![false; trees.len()];
        debug_assert!(
            trees.iter().all(|g| simplify((**g).clone()) == **g),
            "a ground tree was built without simplifying a node"
        );
        let mut readers: Option<(Vec<Vec<u32>>, Vec<Vec<u32>>)> = None;
        loop {
            let consts = &constant_state;
            let pr = &pruned;
            let init_ref = &init;
            let noop_ref = &noop;
            for (g, _) in trees.iter_mut().zip(&dirty).filter(|(_, d)| **d) {
                g.substitute(&|x: &G| match x {
                    G::State(i) | G::Next(i) if consts.contains(i) => Some(init_ref[*i as usize]),
                    G::Action(i) if pr.contains(i) => Some(noop_ref[*i as usize]),
                    _ => None,
                });
                **g = simplify(std::mem::replace(&mut **g, G::Const(0.0)));
            }
            let mut new_state = Vec::new();
            for (i, n) in trees[..n_next].iter().enumerate() {
                let i = i as u32;
                if !constant_state.contains(&i)
                    && (**n == G::State(i) || **n == G::Const(init[i as usize]))
                {
                    new_state.push(i);
                }
            }
            constant_state.extend(new_state.iter().copied());
            let mut new_pruned = Vec::new();
            for (c, kind) in kinds.iter().enumerate() {
                if *kind == ConstraintKind::StateInvariant {
                    continue;
                }
                let g: &G = trees[first_constraint + c];
                let conjuncts: Vec<&G> = match g {
                    G::Nary(Nary::All, items) => items.iter().collect(),
                    other => vec![other],
                };
                for c in conjuncts {
                    if let G::Not(x) = c {
                        if let G::Action(k) = **x {
                            if self.actions[k as usize].range == Range::Bool
                                && noop[k as usize] == 0.0
                                && pruned.insert(k)
                            {
                                new_pruned.push(k);
                            }
                        }
                    }
                }
            }
            if new_state.is_empty() && new_pruned.is_empty() {
                break;
            }
            let (by_state, by_action) = readers.get_or_insert_with(|| {
                let mut by_state = vec![Vec::new(); n_next];
                let mut by_action = vec![Vec::new(); noop.len()];
                let mut refs = Vec::new();
                for (t, g) in trees.iter().enumerate() {
                    refs.clear();
                    g.visit_refs(&mut refs);
                    for r in &refs {
                        match r {
                            G::State(i) | G::Next(i) => by_state[*i as usize].push(t as u32),
                            G::Action(k) => by_action[*k as usize].push(t as u32),
                            _ => {}
                        }
                    }
                }
                (by_state, by_action)
            });
            dirty.fill(false);
            for &i in &new_state {
                for &t in &by_state[i as usize] {
                    dirty[t as usize] = true;
                }
            }
            for &k in &new_pruned {
                for &t in &by_action[k as usize] {
                    dirty[t as usize] = true;
                }
            }
        }
        drop(trees);
        // Remove pruned actions and renumber the rest.
        let mut remap = vec![u32::MAX; self.actions.len()];
        let mut kept = Vec::with_capacity(self.actions.len() - pruned.len());
        let mut pruned_names = Vec::new();
        for (i, a) in std::mem::take(&mut self.actions).into_iter().enumerate() {
            if pruned.contains(&(i as u32)) {
                pruned_names.push(a.name);
            } else {
                remap[i] = kept.len() as u32;
                kept.push(a);
            }
        }
        let renumber = |g: &mut G| renumber_actions(g, &remap);
        next.iter_mut()
            .chain(interm.iter_mut())
            .chain(observ.iter_mut())
            .chain(std::iter::once(&mut reward))
            .chain(constraints.iter_mut().map(|c| &mut c.2))
            .chain(terminate.iter_mut())
            .for_each(renumber);

        // Order interm fluents by dependency, and next-state cpfs by their
        // primed references.
        let interm_order = topo_order(interm.len(), |i| {
            refs(&interm[i]).into_iter().filter_map(|r| match r {
                G::Interm(j) => Some(j as usize),
                _ => None,
            })
        });
        let next_order = match topo_order_checked(next.len(), |i| {
            refs(&next[i]).into_iter().filter_map(|r| match r {
                G::Next(j) => Some(j as usize),
                _ => None,
            })
        }) {
            Some(o) => o,
            None => {
                self.errors.push(Diagnostic::new(
                    DCode::CyclicInterm,
                    dm.ast.name.span,
                    "state cpfs read each other's next values in a cycle",
                ).with_help("a state fluent's cpf may read `s'` of another only if that one does not read it back"));
                (0..next.len()).collect()
            }
        };
        // Interms are stored in computation order.
        let mut pos = vec![0u32; interm.len()];
        for (k, &i) in interm_order.iter().enumerate() {
            pos[i] = k as u32;
        }
        let reorder = |g: &mut G| renumber_interms(g, &pos);
        next.iter_mut()
            .chain(interm.iter_mut())
            .chain(observ.iter_mut())
            .chain(std::iter::once(&mut reward))
            .chain(constraints.iter_mut().map(|c| &mut c.2))
            .chain(terminate.iter_mut())
            .for_each(reorder);
        let mut unordered: Vec<Option<Fluent>> = std::mem::take(&mut self.interms)
            .into_iter()
            .map(Some)
            .collect();
        let interms: Vec<Fluent> = interm_order
            .iter()
            .filter_map(|&i| unordered[i].take())
            .collect();
        let interm_cpfs: Vec<Code> = interm_order.iter().map(|&i| code(&interm[i])).collect();

        // A constraint that is a conjunction becomes one constraint per
        // conjunct (with the text of the whole): each reads few fluents, so
        // the simulator can tabulate it.
        let mut preconditions = Vec::new();
        let mut invariants = Vec::new();
        for (kind, text, g) in &constraints {
            let parts: Vec<&G> = match g {
                G::Nary(Nary::All, items) if !g.is_random() => items.iter().collect(),
                other => vec![other],
            };
            for part in parts {
                if *part == G::Const(1.0) {
                    continue; // always satisfied
                }
                let c = Constraint {
                    kind: *kind,
                    text: text.clone(),
                    code: code(part),
                };
                if *kind == ConstraintKind::StateInvariant {
                    invariants.push(c);
                } else {
                    preconditions.push(c);
                }
            }
        }
        // The reward as a sum of terms, for the same reason.
        let mut terms = Vec::new();
        reward_terms(reward, false, &mut terms);
        let reward: Vec<Code> = if terms.is_empty() {
            vec![code(&G::Const(0.0))]
        } else {
            terms.iter().map(code).collect()
        };
        GroundTask {
            version: TASK_VERSION,
            domain: dm.name.clone(),
            instance: self.im.name.clone(),
            symbols: self.symbols.clone(),
            state: std::mem::take(&mut self.state),
            actions: kept,
            interms,
            observs: std::mem::take(&mut self.observs),
            interm_cpfs,
            next_cpfs: next.iter().map(code).collect(),
            next_order: next_order.into_iter().map(|i| i as u32).collect(),
            observ_cpfs: observ.iter().map(code).collect(),
            reward,
            preconditions,
            invariants,
            terminate_when: terminate.as_ref().map(code),
            init,
            max_nondef_actions: self
                .im
                .max_nondef_actions
                .map(|n| n.clamp(0, u32::MAX as i64) as u32),
            horizon: match self.im.horizon {
                relplan_front::model::Horizon::Steps(h) => Some(h.max(0) as u64),
                _ => None,
            },
            discount: self.im.discount,
            pruned_actions: pruned_names,
            constant_state: constant_state.into_iter().collect(),
            non_fluents: self.listed_non_fluents(),
        }
    }

    /// Every ground non-fluent whose value is not its default, in
    /// declaration order.
    fn listed_non_fluents(&mut self) -> Vec<crate::ground::task::NonFluentValue> {
        let dm = self.dm;
        let mut out = Vec::new();
        for (pi, p) in dm.pvars.iter().enumerate() {
            if p.kind != FluentKind::NonFluent {
                continue;
            }
            let id = PVarId(pi as u32);
            let default = p
                .default
                .as_ref()
                .map(|v| self.value(v, p.range))
                .unwrap_or(0.0);
            let combos = self.combos(&p.params);
            for args in combos.iter() {
                let Some(d) = self.dense(id, args) else {
                    continue;
                };
                let value = self.nfval[d];
                if value != default {
                    out.push(crate::ground::task::NonFluentValue {
                        fluent: self.fluent(id, args, default),
                        value,
                    });
                }
            }
        }
        out
    }

    fn name_of(&self, key: &(PVarId, Vec<u32>)) -> String {
        let p = self.dm.pvar(key.0);
        if key.1.is_empty() {
            p.name.clone()
        } else {
            let a: Vec<&str> = key
                .1
                .iter()
                .map(|&s| self.symbols[s as usize].as_str())
                .collect();
            format!("{}({})", p.name, a.join(", "))
        }
    }

    // ------------------------------------------------------------ expressions

    /// Grounds an expression under a variable binding. Every node is
    /// simplified as it is built, and conjunctions, disjunctions,
    /// quantifiers and if-then-else stop grounding as soon as their value
    /// is known, so large quantifiers over mostly false non-fluents cost
    /// little.
    fn expr(&mut self, e: &'a Expr, env: &mut Vec<(&'a str, u32)>) -> G {
        let g = match &e.kind {
            ExprKind::Bool(x) => return G::Const(b(*x)),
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
                let op = match kind {
                    DistKind::KronDelta | DistKind::DiracDelta => {
                        return gs.into_iter().next().unwrap_or(G::Const(0.0));
                    }
                    DistKind::Bernoulli => Op::Bernoulli,
                    DistKind::Normal => Op::Normal,
                    DistKind::Uniform => Op::Uniform,
                    DistKind::Exponential => Op::Exponential,
                    DistKind::Poisson => Op::Poisson,
                    DistKind::Gamma => Op::Gamma,
                    DistKind::Weibull => Op::Weibull,
                    DistKind::Binomial => Op::Binomial,
                    DistKind::Geometric => Op::Geometric,
                    DistKind::Beta => Op::Beta,
                    DistKind::Discrete | DistKind::UnnormDiscrete => {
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
                    DistKind::Dirichlet | DistKind::Multinomial => {
                        return self.vector_component(e, *kind, type_arg.as_ref(), gs, cases, env);
                    }
                };
                G::Dist(op, gs)
            }
        };
        shallow(g)
    }

    /// The pvariable a reference names, cached by the reference's address
    /// (grounding visits the same references many times).
    fn lookup(&mut self, p: &ast::PVarExpr) -> Option<PVarId> {
        let key = p as *const ast::PVarExpr as usize;
        let dm = self.dm;
        *self
            .pvar_cache
            .entry(key)
            .or_insert_with(|| dm.pvar_id(&p.name.name))
    }

    /// Whether an expression is a (possibly negated) non-fluent reference
    /// with variable arguments: cheap to ground, and constant.
    fn is_nonfluent(&mut self, e: &Expr) -> bool {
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

    /// Guards of an aggregation, by the number of its variables they need:
    /// non-fluent conjuncts of the body's condition (`if (A ^ B) then X
    /// else neutral`, or a conjunction under `sum_`/`exists_`) that can be
    /// evaluated before the innermost variables are bound. When one is
    /// false, every body below is the aggregation's neutral value, so that
    /// whole part of the product of objects is skipped (tamarisk's triple
    /// products over reaches and slots).
    fn guards(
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
    fn aggregate(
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

    /// One component of a Dirichlet or Multinomial sample. RDDL's are
    /// vectors over a type's members; relplan has no vector fluents, so the
    /// sample goes to a fluent with a parameter of that type, one member per
    /// ground fluent: `share'(?c) = Dirichlet(colour, 2.0)`. The components
    /// of one draw are sampled in member order, each given the ones before
    /// it (read as their next values): stick breaking for Dirichlet, binomial
    /// splits of the remaining count for Multinomial. Both give exactly the
    /// joint distribution.
    fn vector_component(
        &mut self,
        e: &'a Expr,
        kind: DistKind,
        type_arg: Option<&ast::Ident>,
        gs: Vec<G>,
        cases: &'a [ast::DistCase],
        env: &mut Vec<(&'a str, u32)>,
    ) -> G {
        let Some(t) = type_arg.and_then(|ta| self.dm.type_id(&ta.name)) else {
            return G::Const(0.0);
        };
        let Some((head, head_args)) = self.cpf_context.clone() else {
            self.error(
                e.span,
                format!("`{}` is used outside a cpf", kind.name()),
                "its sample is one value per member of the type: write it as the cpf of a fluent with a parameter of that type",
            );
            return G::Const(0.0);
        };
        let sig = self.dm.pvar(head);
        let fkind = sig.kind;
        let pos = sig.params.iter().position(|&p| p == t);
        let key = e as *const Expr as usize;
        let ok = match self.vector_ok.get(&key) {
            Some(&ok) => ok,
            None => {
                let type_name = self.dm.ty(t).name.clone();
                let problem = match pos {
                    _ if !matches!(
                        fkind,
                        FluentKind::State | FluentKind::Interm | FluentKind::Derived
                    ) =>
                    {
                        Some(("the fluent is not a state or interm fluent".to_string(), format!("give `{}` to a state or interm fluent", kind.name())))
                    }
                    None => Some((
                        format!("`{}` has no parameter of type `{type_name}`", sig.name),
                        format!("the sample has one value per member of `{type_name}`: give the fluent a parameter `?x : {type_name}`, one ground fluent per member"),
                    )),
                    Some(pos) => {
                        let label = self.cpf_vars.get(pos).copied().unwrap_or("");
                        let mut used = false;
                        if let Some(body) = self.cpf_body {
                            relplan_front::syntax::visit::walk_expr(body, &mut |x| {
                                if let ExprKind::Var(v) = &x.kind {
                                    used |= v.as_str() == label;
                                }
                            });
                        }
                        used.then(|| (
                            format!("the cpf reads `?{label}`, the member of `{type_name}` this fluent holds"),
                            "every member's component must come from the same draw: the cpf may not depend on the member".to_string(),
                        ))
                    }
                };
                if let Some((msg, help)) = &problem {
                    self.error(
                        e.span,
                        format!("`{}` cannot be grounded here: {msg}", kind.name()),
                        help,
                    );
                }
                self.vector_ok.insert(key, problem.is_none());
                problem.is_none()
            }
        };
        let Some(pos) = pos.filter(|_| ok) else {
            return G::Const(0.0);
        };
        let members = self.members[t.0 as usize].clone();
        let k = members.len();
        let Some(i) = members.iter().position(|&m| m == head_args[pos]) else {
            return G::Const(0.0);
        };
        // The components of the members before this one, this step.
        let mut before = Vec::with_capacity(i);
        for &m in &members[..i] {
            let mut a = head_args.clone();
            a[pos] = m;
            before.push(self.ground_ref(e, head, true, &a));
        }
        let sum = |items: Vec<G>| shallow(G::Nary(Nary::Sum, items));
        let sub = |x: G, y: G| shallow(G::Bin(BinOp::Sub, Box::new(x), Box::new(y)));
        let max0 = |x: G| shallow(G::Nary(Nary::Max, vec![G::Const(0.0), x]));
        let last = i + 1 == k;
        let mut gs = gs.into_iter();
        match kind {
            DistKind::Dirichlet => {
                let alpha = gs.next().unwrap_or(G::Const(1.0));
                let rest = max0(sub(G::Const(1.0), sum(before)));
                if last {
                    return rest;
                }
                // X_i = (1 - X_0 - ... - X_{i-1}) * Beta(alpha, (k - 1 - i) * alpha)
                let others = shallow(G::Bin(
                    BinOp::Mul,
                    Box::new(G::Const((k - 1 - i) as f64)),
                    Box::new(alpha.clone()),
                ));
                let stick = shallow(G::Dist(Op::Beta, vec![alpha, others]));
                shallow(G::Bin(BinOp::Mul, Box::new(rest), Box::new(stick)))
            }
            _ => {
                let count = gs.next().unwrap_or(G::Const(0.0));
                let left = max0(sub(count, sum(before)));
                if last {
                    return left;
                }
                // The members' probabilities, by member (0 where no case).
                let mut probs: Vec<Vec<G>> = vec![Vec::new(); k];
                for c in cases {
                    let sym = self.literal(&c.value);
                    if let Some(j) = members.iter().position(|&m| m as f64 == sym) {
                        let p = self.expr(&c.prob, env);
                        probs[j].push(p);
                    }
                }
                let prob = |j: usize| sum(probs[j].clone());
                let mass_left = sub(G::Const(1.0), sum((0..i).map(prob).collect()));
                // N_i ~ Binomial(n - N_0 - ... - N_{i-1}, p_i / (1 - p_0 - ... - p_{i-1}))
                let p = shallow(G::Nary(
                    Nary::Min,
                    vec![
                        G::Const(1.0),
                        max0(shallow(G::Bin(
                            BinOp::Div,
                            Box::new(prob(i)),
                            Box::new(mass_left.clone()),
                        ))),
                    ],
                ));
                let draw = shallow(G::Dist(Op::Binomial, vec![left, p]));
                shallow(G::If(
                    Box::new(shallow(G::Bin(
                        BinOp::Le,
                        Box::new(mass_left),
                        Box::new(G::Const(1e-12)),
                    ))),
                    Box::new(G::Const(0.0)),
                    Box::new(draw),
                ))
            }
        }
    }

    /// The ground tree of an aggregation whose variables' types are known.
    fn aggregation(&mut self, e: &'a Expr, plan: &AggPlan<'a>, env: &mut Vec<(&'a str, u32)>) -> G {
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
    fn agg_plan(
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
    fn drivers(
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
    fn nf_index(&mut self, id: PVarId, pos: usize) -> usize {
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
    fn driver_range(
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

    fn literal(&mut self, l: &ast::Literal) -> f64 {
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
    fn args(&mut self, p: &'a ast::PVarExpr, env: &mut Vec<(&'a str, u32)>) -> Vec<Arg> {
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
    fn pvar(&mut self, e: &Expr, p: &ast::PVarExpr, args: Vec<Arg>) -> G {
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

    fn ground_ref(&mut self, e: &Expr, id: PVarId, primed: bool, args: &[u32]) -> G {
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
fn has_free_var<'e>(e: &'e Expr, bound: &mut Vec<&'e str>) -> bool {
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

/// Combinations of objects, flat: `arity` symbols each.
struct Combos {
    flat: Vec<u32>,
    arity: usize,
    count: usize,
}

impl Combos {
    fn iter(&self) -> impl Iterator<Item = &[u32]> {
        (0..self.count).map(move |i| &self.flat[i * self.arity..(i + 1) * self.arity])
    }
}

/// An aggregation, prepared for grounding once.
struct AggPlan<'a> {
    op: AggOp,
    vars: &'a [ast::TypedVar],
    body: &'a Expr,
    /// The variables' types; shorter than `vars` when one is unknown.
    types: Vec<relplan_front::model::TypeId>,
    guards: Vec<Vec<&'a Expr>>,
    /// Per variable, the non-fluent that enumerates it, if any.
    drivers: Vec<Option<Driver<'a>>>,
    /// Reads no variable bound outside it: grounded once per instance.
    closed: bool,
}

/// A non-fluent conjunct that enumerates one aggregation variable.
struct Driver<'a> {
    /// Position in `Grounder::nf_indexes`.
    index: usize,
    /// The other arguments' variables and types, in argument order.
    others: Vec<(&'a str, usize)>,
}

/// The true entries of a non-fluent with one argument free, in compressed
/// rows: row = the other arguments' positions (row-major), values = the
/// free argument's symbols in member order.
struct NfIndex {
    sizes: Vec<usize>,
    pos: usize,
    offsets: Vec<u32>,
    values: Vec<u32>,
}

/// The conjuncts of an aggregation body's condition, where a false one
/// makes the body the aggregation's neutral value: `if (A ^ B) then X else
/// neutral`, or a conjunction under `sum_`/`exists_`.
fn neutral_conjuncts(op: AggOp, body: &Expr) -> Vec<&Expr> {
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

/// An argument of a fluent reference during grounding.
#[derive(Clone, Debug)]
enum Arg {
    Fixed(u32),
    Dynamic(G),
}

/// Splits a sum (and differences) into terms; `neg` negates them.
fn reward_terms(g: G, neg: bool, out: &mut Vec<G>) {
    match g {
        G::Nary(Nary::Sum, items) => items.into_iter().for_each(|x| reward_terms(x, neg, out)),
        G::Bin(BinOp::Add, a, c) => {
            reward_terms(*a, neg, out);
            reward_terms(*c, neg, out);
        }
        G::Bin(BinOp::Sub, a, c) => {
            reward_terms(*a, neg, out);
            reward_terms(*c, !neg, out);
        }
        G::Neg(x) => reward_terms(*x, !neg, out),
        G::Const(c) if c == 0.0 => {}
        other => out.push(if neg {
            simplify(G::Neg(Box::new(other)))
        } else {
            other
        }),
    }
}

fn refs(g: &G) -> Vec<G> {
    let mut v = Vec::new();
    g.visit_refs(&mut v);
    v
}

fn renumber_actions(g: &mut G, remap: &[u32]) {
    map_refs(g, &mut |x| {
        if let G::Action(i) = x {
            *i = remap[*i as usize];
        }
    });
}

fn renumber_interms(g: &mut G, pos: &[u32]) {
    map_refs(g, &mut |x| {
        if let G::Interm(i) = x {
            *i = pos[*i as usize];
        }
    });
}

fn map_refs(g: &mut G, f: &mut dyn FnMut(&mut G)) {
    if g.is_ref() {
        f(g);
    } else {
        g.for_each_child_mut(&mut |c| map_refs(c, f));
    }
}

/// A topological order (dependencies first), lowest index first among
/// the ready ones; nodes on a cycle are appended in index order.
fn topo_order<I: Iterator<Item = usize>>(n: usize, deps: impl Fn(usize) -> I) -> Vec<usize> {
    match topo_order_checked(n, &deps) {
        Some(o) => o,
        None => (0..n).collect(),
    }
}

fn topo_order_checked<I: Iterator<Item = usize>>(
    n: usize,
    deps: impl Fn(usize) -> I,
) -> Option<Vec<usize>> {
    let mut indeg = vec![0usize; n];
    let mut users: Vec<Vec<usize>> = vec![Vec::new(); n];
    for i in 0..n {
        let mut ds: Vec<usize> = deps(i).filter(|&d| d < n).collect();
        ds.sort_unstable();
        ds.dedup();
        for d in ds {
            if d == i {
                return None;
            }
            indeg[i] += 1;
            users[d].push(i);
        }
    }
    let mut ready: BTreeSet<usize> = (0..n).filter(|&i| indeg[i] == 0).collect();
    let mut out = Vec::with_capacity(n);
    while let Some(i) = ready.pop_first() {
        out.push(i);
        for &u in &users[i] {
            indeg[u] -= 1;
            if indeg[u] == 0 {
                ready.insert(u);
            }
        }
    }
    if out.len() == n {
        Some(out)
    } else {
        None
    }
}
