//! The AST as S-expressions, without spans: for snapshot tests, and as the
//! equality "spans aside" that the printer's round-trip tests use. Every
//! field of every node appears, so two trees print the same S-expression
//! exactly when they are equal up to spans.

use super::ast::*;
use super::printer::{literal, real};
use std::fmt::Write;

pub fn file(f: &RddlFile) -> String {
    let mut s = String::new();
    for b in &f.blocks {
        match b {
            Block::Domain(d) => domain(&mut s, d),
            Block::NonFluents(n) => non_fluents(&mut s, n),
            Block::Instance(i) => instance(&mut s, i),
        }
        s.push('\n');
    }
    s
}

fn names(ids: &[Ident]) -> String {
    ids.iter()
        .map(|i| i.name.as_str())
        .collect::<Vec<_>>()
        .join(" ")
}

fn domain(s: &mut String, d: &Domain) {
    let _ = writeln!(s, "(domain {}", d.name.name);
    if let Some(r) = &d.requirements {
        let _ = writeln!(s, "  (requirements {})", names(r));
    }
    let _ = writeln!(s, "  (types");
    for t in &d.types {
        let k = match &t.kind {
            TypeDefKind::Object => "object".to_string(),
            TypeDefKind::Sub(p) => format!("(sub {})", p.name),
            TypeDefKind::Enum(v) => format!("(enum {})", names(v)),
        };
        let _ = writeln!(s, "    ({} {})", t.name.name, k);
    }
    let _ = writeln!(s, "  )");
    objects(s, &d.objects);
    let _ = writeln!(s, "  (pvariables");
    for v in &d.pvariables {
        let _ = write!(
            s,
            "    ({} (params {}) {} {}",
            v.name.name,
            names(&v.params),
            v.kind.keyword(),
            v.range.name
        );
        if let Some(d) = &v.default {
            let _ = write!(s, " (default {})", lit(d));
        }
        if let Some((l, _)) = &v.level {
            let _ = write!(s, " (level {l})");
        }
        let _ = writeln!(s, ")");
    }
    let _ = writeln!(s, "  )");
    let kw = match d.cpfs_keyword {
        CpfsKeyword::Cpfs => "cpfs",
        CpfsKeyword::Cdfs => "cdfs",
    };
    let _ = writeln!(s, "  ({kw}");
    for c in &d.cpfs {
        let _ = writeln!(s, "    (= {} {})", pvar(&c.head), expr(&c.expr));
    }
    let _ = writeln!(s, "  )");
    if let Some(r) = &d.reward {
        let _ = writeln!(s, "  (reward {})", expr(r));
    }
    for (kw, list) in [
        ("state-action-constraints", &d.state_action_constraints),
        ("action-preconditions", &d.action_preconditions),
        ("state-invariants", &d.state_invariants),
    ] {
        let _ = writeln!(s, "  ({kw}");
        for e in list.iter() {
            let _ = writeln!(s, "    {}", expr(e));
        }
        let _ = writeln!(s, "  )");
    }
    if !d.termination.is_empty() {
        let _ = writeln!(s, "  (termination");
        for e in &d.termination {
            let _ = writeln!(s, "    {}", expr(e));
        }
        let _ = writeln!(s, "  )");
    }
    let _ = writeln!(s, ")");
}

fn objects(s: &mut String, objs: &[ObjectsDef]) {
    let _ = writeln!(s, "  (objects");
    for o in objs {
        let _ = writeln!(s, "    ({} {})", o.ty.name, names(&o.objects));
    }
    let _ = writeln!(s, "  )");
}

fn lit(l: &Literal) -> String {
    match &l.kind {
        LitKind::Name(n) => format!("(name {n})"),
        _ => literal(l),
    }
}

fn insts(s: &mut String, head: &str, vals: &Option<Vec<PVarInst>>) {
    let Some(vals) = vals else {
        return;
    };
    let _ = writeln!(s, "  ({head}");
    for v in vals {
        let args = match &v.args {
            None => "-".to_string(),
            Some(a) => format!("({})", a.iter().map(lit).collect::<Vec<_>>().join(" ")),
        };
        let val = v.value.as_ref().map(lit).unwrap_or_else(|| "-".into());
        let neg = if v.negated { "~" } else { "" };
        let _ = writeln!(s, "    ({neg}{} {args} {val})", v.name.name);
    }
    let _ = writeln!(s, "  )");
}

fn non_fluents(s: &mut String, n: &NonFluents) {
    let _ = writeln!(s, "(non-fluents {}", n.name.name);
    if let Some(d) = &n.domain {
        let _ = writeln!(s, "  (domain {})", d.name);
    }
    objects(s, &n.objects);
    insts(s, "values", &n.values);
    let _ = writeln!(s, ")");
}

fn instance(s: &mut String, i: &Instance) {
    let _ = writeln!(s, "(instance {}", i.name.name);
    if let Some(d) = &i.domain {
        let _ = writeln!(s, "  (domain {})", d.name);
    }
    if let Some(n) = &i.non_fluents {
        let _ = writeln!(s, "  (non-fluents {})", n.name);
    }
    objects(s, &i.objects);
    if i.inline_non_fluents.is_some() {
        insts(s, "non-fluents", &i.inline_non_fluents);
    }
    insts(s, "init-state", &i.init_state);
    if let Some((m, _)) = &i.max_nondef_actions {
        let v = match m {
            MaxNondef::Int(n) => n.to_string(),
            MaxNondef::PosInf => "pos-inf".into(),
        };
        let _ = writeln!(s, "  (max-nondef-actions {v})");
    }
    if let Some((h, _)) = &i.horizon {
        let v = match h {
            Horizon::Int(n) => n.to_string(),
            Horizon::PosInf => "pos-inf".into(),
            Horizon::TerminateWhen(e) => format!("(terminate-when {})", expr(e)),
        };
        let _ = writeln!(s, "  (horizon {v})");
    }
    if let Some((d, _)) = &i.discount {
        let _ = writeln!(s, "  (discount {})", real(*d));
    }
    let _ = writeln!(s, ")");
}

fn pvar(p: &PVarExpr) -> String {
    let prime = if p.primed { "'" } else { "" };
    match &p.args {
        None => format!("(pvar {}{prime})", p.name.name),
        Some(a) => format!(
            "(pvar {}{prime} ({}))",
            p.name.name,
            a.iter().map(expr).collect::<Vec<_>>().join(" ")
        ),
    }
}

pub fn expr(e: &Expr) -> String {
    let mut s = String::new();
    write(&mut s, e);
    s
}

fn write(s: &mut String, e: &Expr) {
    match &e.kind {
        ExprKind::Bool(b) => {
            let _ = write!(s, "{b}");
        }
        ExprKind::Unsupported => s.push_str("unsupported"),
        ExprKind::Int(n) => {
            let _ = write!(s, "{n}");
        }
        ExprKind::Real(v) => s.push_str(&real(*v)),
        ExprKind::PosInf => s.push_str("pos-inf"),
        ExprKind::NegInf => s.push_str("neg-inf"),
        ExprKind::Var(v) => {
            let _ = write!(s, "?{v}");
        }
        ExprKind::Enum(v) => {
            let _ = write!(s, "@{v}");
        }
        ExprKind::Object(v) => {
            let _ = write!(s, "${v}");
        }
        ExprKind::PVar(p) => s.push_str(&pvar(p)),
        ExprKind::Unary(op, x) => {
            s.push_str(match op {
                UnOp::Not => "(not ",
                UnOp::Neg => "(neg ",
            });
            write(s, x);
            s.push(')');
        }
        ExprKind::Binary(op, a, b) => {
            let _ = write!(s, "({} ", op.symbol());
            write(s, a);
            s.push(' ');
            write(s, b);
            s.push(')');
        }
        ExprKind::Aggregation { op, vars, body } => {
            let _ = write!(s, "({} (", op.keyword());
            for (i, v) in vars.iter().enumerate() {
                if i > 0 {
                    s.push(' ');
                }
                let _ = write!(s, "(?{} {})", v.var.name, v.ty.name);
            }
            s.push_str(") ");
            write(s, body);
            s.push(')');
        }
        ExprKind::If {
            cond,
            then,
            otherwise,
        } => {
            s.push_str("(if ");
            write(s, cond);
            s.push(' ');
            write(s, then);
            s.push(' ');
            write(s, otherwise);
            s.push(')');
        }
        ExprKind::Switch { scrutinee, cases } => {
            s.push_str("(switch ");
            write(s, scrutinee);
            for c in cases {
                match &c.pattern {
                    Some(p) => {
                        let _ = write!(s, " (case {} ", lit(p));
                    }
                    None => s.push_str(" (default "),
                }
                write(s, &c.body);
                s.push(')');
            }
            s.push(')');
        }
        ExprKind::Call { func, args } => {
            let _ = write!(s, "(call {}", func.name);
            for a in args {
                s.push(' ');
                write(s, a);
            }
            s.push(')');
        }
        ExprKind::Dist {
            kind,
            type_arg,
            args,
            cases,
        } => {
            let _ = write!(s, "({}", kind.name());
            if let Some(t) = type_arg {
                let _ = write!(s, " (type {})", t.name);
            }
            for c in cases {
                let _ = write!(s, " ({} ", lit(&c.value));
                write(s, &c.prob);
                s.push(')');
            }
            for a in args {
                s.push(' ');
                write(s, a);
            }
            s.push(')');
        }
    }
}
