//! The ground tree: an expression instantiated over objects, simplified
//! as it is built (constant folding, short-circuits), and emitted as
//! stack-machine code.

use crate::ground::task::*;
use relplan_front::syntax::ast::BinOp;
use relplan_front::syntax::ast::DistKind;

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

impl G {
    pub(super) fn is_ref(&self) -> bool {
        matches!(self, G::State(_) | G::Next(_) | G::Action(_) | G::Interm(_))
    }

    /// Calls `f` on each direct child.
    pub(super) fn for_each_child(&self, f: &mut dyn FnMut(&G)) {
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
    pub(super) fn for_each_child_mut(&mut self, f: &mut dyn FnMut(&mut G)) {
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

    pub(super) fn is_random(&self) -> bool {
        if matches!(self, G::Dist(..) | G::Discrete(..)) {
            return true;
        }
        let mut random = false;
        self.for_each_child(&mut |c| random = random || c.is_random());
        random
    }

    /// Replaces references for which `f` gives a value.
    pub(super) fn substitute(&mut self, f: &impl Fn(&G) -> Option<f64>) {
        if let Some(v) = f(self) {
            *self = G::Const(v);
            return;
        }
        self.for_each_child_mut(&mut |c| c.substitute(f));
    }

    pub(super) fn visit_refs(&self, out: &mut Vec<G>) {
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
                // A product with a false or zero factor, such as a
                // `RES_CONNECT(?in, ?r) * outflow(?in)` term of Reservoir's
                // inflow sums, is zero. IEEE arithmetic would make it NaN
                // where the other factor is infinite or NaN (a model that
                // divides by zero); the grounder takes the algebra's answer,
                // and keeps the factor where it draws (its draws are kept).
                (BinOp::Mul, G::Const(z), other) | (BinOp::Mul, other, G::Const(z))
                    if *z == 0.0 && !other.is_random() =>
                {
                    G::Const(0.0)
                }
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
            if op == Op::Draw(DistKind::Bernoulli) {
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

/// The task op of a binary operator.
pub(super) fn bin_op(op: BinOp) -> Op {
    match op {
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
    }
}

/// The task op of an n-ary fold over `n` operands.
pub(super) fn nary_op(op: Nary, n: u32) -> Op {
    match op {
        Nary::Sum => Op::Sum(n),
        Nary::Prod => Op::Prod(n),
        Nary::Min => Op::Min(n),
        Nary::Max => Op::Max(n),
        Nary::All => Op::All(n),
        Nary::Any => Op::Any(n),
    }
}

/// Constant folding of a binary operator: [`Op::apply2`], the
/// interpreter's own meaning.
pub(crate) fn binop(op: BinOp, a: f64, c: f64) -> f64 {
    bin_op(op).apply2(a, c)
}

/// Folding one more operand into an n-ary operator's running value.
fn fold(op: Nary, a: f64, c: f64) -> f64 {
    nary_op(op, 2).fold(&[a, c])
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
            ops.push(bin_op(*op));
        }
        G::Nary(op @ (Nary::All | Nary::Any), items) if !items.iter().any(G::is_random) => {
            emit_short_circuit(*op == Nary::All, items, ops)
        }
        G::Nary(op, items) => {
            for it in items {
                emit(it, ops);
            }
            let n = items.len() as u32;
            ops.push(nary_op(*op, n));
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

/// Emits a conjunction (`all`) or disjunction of operands that draw
/// nothing, cheapest operand first, each followed by a jump out as soon as
/// it decides the value. Without draws the order and the skipping change
/// no value and no random stream. IPPC 2023 MarsRover's
/// `exists_{?d}[dist(?d, ?m) < AREA(?m) ^ harvest(?d)]` then computes the
/// distance only where the rover harvests. Short operand lists, where the
/// jumps would cost more than they save, stay one `All(n)`/`Any(n)`.
fn emit_short_circuit(all: bool, items: &[G], ops: &mut Vec<Op>) {
    let mut parts: Vec<Vec<Op>> = items
        .iter()
        .map(|it| {
            let mut v = Vec::new();
            emit(it, &mut v);
            v
        })
        .collect();
    parts.sort_by_key(Vec::len);
    let skippable: usize = parts.iter().skip(1).map(Vec::len).sum();
    if parts.len() < 2 || skippable < SHORT_CIRCUIT_MIN_OPS {
        let n = parts.len() as u32;
        for p in parts {
            append(ops, p);
        }
        ops.push(if all { Op::All(n) } else { Op::Any(n) });
        return;
    }
    // Each operand, as a truth value on the stack, then a jump to `decided`
    // when it decides the value: for `all` when it is false, for `any`
    // when it is true (`Not` turns that into a zero for `JumpIfZero`).
    let mut exits = Vec::with_capacity(parts.len());
    for p in parts {
        append(ops, p);
        if !all {
            ops.push(Op::Not);
        }
        exits.push(ops.len());
        ops.push(Op::JumpIfZero(0));
    }
    // Nothing decided: `all` holds, `any` does not.
    ops.push(Op::Const(b(all)));
    let jmp = ops.len();
    ops.push(Op::Jump(0));
    let decided = ops.len() as u32;
    ops.push(Op::Const(b(!all)));
    let end = ops.len() as u32;
    for e in exits {
        ops[e] = Op::JumpIfZero(decided);
    }
    ops[jmp] = Op::Jump(end);
}

/// Below this many ops after the cheapest operand, a conjunction or
/// disjunction is evaluated whole: the jumps cost about as much as they
/// would skip.
const SHORT_CIRCUIT_MIN_OPS: usize = 8;

/// Appends operand code emitted on its own, moving its jump targets by
/// where it lands.
fn append(ops: &mut Vec<Op>, part: Vec<Op>) {
    let base = ops.len() as u32;
    ops.extend(part.into_iter().map(|op| match op {
        Op::JumpIfZero(t) => Op::JumpIfZero(t + base),
        Op::Jump(t) => Op::Jump(t + base),
        other => other,
    }));
}

pub(super) fn code(g: &G) -> Code {
    let mut ops = Vec::new();
    emit(g, &mut ops);
    Code { ops }
}

/// Splits a sum (and differences) into terms; `neg` negates them.
pub(super) fn reward_terms(g: G, neg: bool, out: &mut Vec<G>) {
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

pub(super) fn refs(g: &G) -> Vec<G> {
    let mut v = Vec::new();
    g.visit_refs(&mut v);
    v
}

pub(super) fn renumber_actions(g: &mut G, remap: &[u32]) {
    map_refs(g, &mut |x| {
        if let G::Action(i) = x {
            *i = remap[*i as usize];
        }
    });
}

pub(super) fn renumber_interms(g: &mut G, pos: &[u32]) {
    map_refs(g, &mut |x| {
        if let G::Interm(i) = x {
            *i = pos[*i as usize];
        }
    });
}

pub(super) fn map_refs(g: &mut G, f: &mut dyn FnMut(&mut G)) {
    if g.is_ref() {
        f(g);
    } else {
        g.for_each_child_mut(&mut |c| map_refs(c, f));
    }
}
