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
use crate::diag::{Code as DCode, Diagnostic};
use crate::model::{DomainModel, InstanceModel, Model, PVarId, TypeKind, Value, ValueType};
use crate::syntax::ast::{self, AggOp, BinOp, DistKind, Expr, ExprKind, FluentKind, LitKind, UnOp};
use crate::syntax::printer;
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
    state: Vec<Fluent>,
    actions: Vec<Fluent>,
    interms: Vec<Fluent>,
    observs: Vec<Fluent>,
    errors: Vec<Diagnostic>,
    /// What is being grounded, for error messages.
    context: String,
}

impl<'a> Grounder<'a> {
    fn new(
        dm: &'a DomainModel,
        im: &'a InstanceModel,
        nf_values: &[crate::model::Assignment],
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
            state: Vec::new(),
            actions: Vec::new(),
            interms: Vec::new(),
            observs: Vec::new(),
            errors: Vec::new(),
            context: String::new(),
        };
        for (ti, t) in dm.types.iter().enumerate() {
            let names: Vec<String> = match &t.kind {
                TypeKind::Enum { values } => values.iter().map(|v| format!("@{v}")).collect(),
                TypeKind::Object { .. } => im
                    .objects
                    .get(&crate::model::TypeId(ti as u32))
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

    /// Every combination of members of the given types, in order.
    fn combos(&self, types: &[crate::model::TypeId]) -> Vec<Vec<u32>> {
        let mut out = vec![Vec::new()];
        for t in types {
            let ms = &self.members[t.0 as usize];
            let mut next = Vec::with_capacity(out.len() * ms.len());
            for prefix in &out {
                for &m in ms {
                    let mut v = prefix.clone();
                    v.push(m);
                    next.push(v);
                }
            }
            out = next;
        }
        out
    }

    fn fluent(&self, pvar: PVarId, args: &[u32], default: f64) -> Fluent {
        let p = self.dm.pvar(pvar);
        let names: Vec<String> = args
            .iter()
            .map(|&a| self.symbols[a as usize].clone())
            .collect();
        let name = if names.is_empty() {
            p.name.clone()
        } else {
            format!("{}({})", p.name, names.join(", "))
        };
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

    fn error(&mut self, span: crate::source::Span, msg: String, help: &str) {
        let d = Diagnostic::new(DCode::ValueType, span, msg)
            .with_note(format!("while grounding {}", self.context))
            .with_help(help.to_string());
        self.errors.push(d);
    }

    fn run(&mut self) -> GroundTask {
        let dm = self.dm;
        // Ground fluents, in declaration order of their pvariables.
        let mut interm_pvars = Vec::new();
        for (pi, p) in dm.pvars.iter().enumerate() {
            let id = PVarId(pi as u32);
            let default = p.default.clone();
            for args in self.combos(&p.params) {
                let d = default
                    .as_ref()
                    .map(|v| self.value(v, p.range))
                    .unwrap_or(0.0);
                let f = self.fluent(id, &args, d);
                let d = self.dense(id, &args).expect("members of their own types");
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
                        interm_pvars.push((id, args));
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
            for args in self.combos(&p.params) {
                let mut env: Vec<(&'a str, u32)> =
                    vars.iter().copied().zip(args.iter().copied()).collect();
                let key = (id, args);
                let label = match p.kind {
                    FluentKind::State => format!("`{}'`", self.name_of(&key)),
                    _ => format!("`{}`", self.name_of(&key)),
                };
                self.context = label;
                let gexpr = self.expr(&cpf.expr, &mut env);
                let slot = self.slot[self.dense(key.0, &key.1).expect("ground fluent")] as usize;
                match p.kind {
                    FluentKind::State => next[slot] = gexpr,
                    FluentKind::Interm | FluentKind::Derived => interm[slot] = gexpr,
                    FluentKind::Observ => observ[slot] = gexpr,
                    _ => {}
                }
            }
        }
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
        loop {
            let all = next
                .iter_mut()
                .chain(interm.iter_mut())
                .chain(observ.iter_mut())
                .chain(std::iter::once(&mut reward))
                .chain(constraints.iter_mut().map(|c| &mut c.2))
                .chain(terminate.iter_mut());
            let consts = &constant_state;
            let pr = &pruned;
            let init_ref = &init;
            let noop_ref = &noop;
            for g in all {
                g.substitute(&|x: &G| match x {
                    G::State(i) | G::Next(i) if consts.contains(i) => Some(init_ref[*i as usize]),
                    G::Action(i) if pr.contains(i) => Some(noop_ref[*i as usize]),
                    _ => None,
                });
                *g = simplify(std::mem::replace(g, G::Const(0.0)));
            }
            let mut changed = false;
            for (i, n) in next.iter().enumerate() {
                let i = i as u32;
                if !constant_state.contains(&i)
                    && (*n == G::State(i) || *n == G::Const(init[i as usize]))
                {
                    constant_state.insert(i);
                    changed = true;
                }
            }
            for (kind, _, g) in &constraints {
                if *kind == ConstraintKind::StateInvariant {
                    continue;
                }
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
                                changed = true;
                            }
                        }
                    }
                }
            }
            if !changed {
                break;
            }
        }
        // Remove pruned actions and renumber the rest.
        let mut remap = vec![u32::MAX; self.actions.len()];
        let mut kept = Vec::new();
        let mut pruned_names = Vec::new();
        for (i, a) in self.actions.iter().enumerate() {
            if pruned.contains(&(i as u32)) {
                pruned_names.push(a.name.clone());
            } else {
                remap[i] = kept.len() as u32;
                kept.push(a.clone());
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
        let interms: Vec<Fluent> = interm_order
            .iter()
            .map(|&i| self.interms[i].clone())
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
            state: self.state.clone(),
            actions: kept,
            interms,
            observs: self.observs.clone(),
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
                crate::model::Horizon::Steps(h) => Some(h.max(0) as u64),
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
            for args in self.combos(&p.params) {
                let Some(d) = self.dense(id, &args) else {
                    continue;
                };
                let value = self.nfval[d];
                if value != default {
                    out.push(crate::ground::task::NonFluentValue {
                        fluent: self.fluent(id, &args, default),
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
                let types: Vec<crate::model::TypeId> = vars
                    .iter()
                    .filter_map(|v| self.dm.type_id(&v.ty.name))
                    .collect();
                if types.len() != vars.len() {
                    return G::Const(0.0);
                }
                let mut items = Vec::new();
                let mut arg_items = Vec::new();
                let guards = self.guards(*op, vars, body);
                self.aggregate(
                    *op,
                    vars,
                    &types,
                    0,
                    body,
                    &guards,
                    env,
                    &mut items,
                    &mut arg_items,
                );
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
                type_arg: _,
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
                        return G::Discrete(*kind == DistKind::UnnormDiscrete, cs);
                    }
                    DistKind::Dirichlet | DistKind::Multinomial => {
                        self.error(
                            e.span,
                            format!("the simulator does not sample `{}` yet", kind.name()),
                            "vector-valued distributions are parsed and checked, but not grounded",
                        );
                        return G::Const(0.0);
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
        let neutral = |e: &Expr| {
            let v = crate::model::check::const_value(e);
            match op {
                AggOp::Sum | AggOp::Exists => v == Some(0.0),
                AggOp::Prod | AggOp::Forall => v == Some(1.0),
                _ => false,
            }
        };
        let root: &'a Expr = match &body.kind {
            ExprKind::If {
                cond, otherwise, ..
            } if neutral(otherwise) => cond,
            ExprKind::Binary(BinOp::And, _, _) if matches!(op, AggOp::Sum | AggOp::Exists) => body,
            _ => return out,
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
        for c in conjuncts {
            if !self.is_nonfluent(c) {
                continue;
            }
            let mut depth = 0;
            crate::syntax::visit::walk_expr(c, &mut |x| {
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
    #[allow(clippy::too_many_arguments)]
    fn aggregate(
        &mut self,
        op: AggOp,
        vars: &'a [ast::TypedVar],
        types: &[crate::model::TypeId],
        k: usize,
        body: &'a Expr,
        guards: &[Vec<&'a Expr>],
        env: &mut Vec<(&'a str, u32)>,
        items: &mut Vec<G>,
        arg_items: &mut Vec<(f64, G)>,
    ) -> bool {
        // A false guard makes every body below this point neutral.
        if let Some(gs) = guards.get(k) {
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
        let t = types[k].0 as usize;
        for j in 0..self.members[t].len() {
            let m = self.members[t][j];
            env.push((vars[k].var.name.as_str(), m));
            let done = self.aggregate(op, vars, types, k + 1, body, guards, env, items, arg_items);
            env.pop();
            if done {
                return true;
            }
        }
        false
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
