//! AST to canonical RDDL text.
//!
//! The printer is the only way RDDL text is produced (the formatter, the
//! learner's models, the PPDDL translation). Its contract, tested on the whole
//! corpus: parsing what it prints gives back the same tree (spans aside), and
//! printing that tree again gives the same text. Parentheses are inserted
//! exactly where precedence needs them.

use super::ast::*;
use std::fmt::Write;

const INDENT: &str = "    ";
/// Expressions longer than this are laid out one branch per line.
const WIDTH: usize = 90;

pub fn print_file(f: &RddlFile) -> String {
    let mut out = String::new();
    for (i, b) in f.blocks.iter().enumerate() {
        if i > 0 {
            out.push('\n');
        }
        match b {
            Block::Domain(d) => print_domain(&mut out, d),
            Block::NonFluents(n) => print_non_fluents(&mut out, n),
            Block::Instance(i) => print_instance(&mut out, i),
        }
    }
    out
}

pub fn print_domain(out: &mut String, d: &Domain) {
    let _ = writeln!(out, "domain {} {{", d.name.name);
    let mut sections: Vec<String> = Vec::new();
    if let Some(reqs) = &d.requirements {
        let names: Vec<&str> = reqs.iter().map(|r| r.name.as_str()).collect();
        sections.push(format!(
            "{INDENT}requirements = {{{}}};\n",
            names.join(", ")
        ));
    }
    if !d.types.is_empty() {
        let mut s = format!("{INDENT}types {{\n");
        for t in &d.types {
            let kind = match &t.kind {
                TypeDefKind::Object => "object".to_string(),
                TypeDefKind::Sub(p) => p.name.clone(),
                TypeDefKind::Enum(vals) => {
                    let v: Vec<String> = vals.iter().map(|v| format!("@{}", v.name)).collect();
                    format!("{{{}}}", v.join(", "))
                }
            };
            let _ = writeln!(s, "{INDENT}{INDENT}{} : {};", t.name.name, kind);
        }
        let _ = writeln!(s, "{INDENT}}};");
        sections.push(s);
    }
    if !d.objects.is_empty() {
        sections.push(objects_section(&d.objects, 1));
    }
    if !d.pvariables.is_empty() {
        let mut s = format!("{INDENT}pvariables {{\n");
        for v in &d.pvariables {
            let _ = writeln!(s, "{INDENT}{INDENT}{}", pvar_def(v));
        }
        let _ = writeln!(s, "{INDENT}}};");
        sections.push(s);
    }
    if !d.cpfs.is_empty() {
        let kw = match d.cpfs_keyword {
            CpfsKeyword::Cpfs => "cpfs",
            CpfsKeyword::Cdfs => "cdfs",
        };
        let mut s = format!("{INDENT}{kw} {{\n");
        for c in &d.cpfs {
            let head = pvar_expr(&c.head);
            let _ = writeln!(s, "{}", statement(&format!("{head} ="), &c.expr, 2));
        }
        let _ = writeln!(s, "{INDENT}}};");
        sections.push(s);
    }
    if let Some(r) = &d.reward {
        sections.push(format!("{}\n", statement("reward =", r, 1)));
    }
    for (kw, list) in [
        ("state-action-constraints", &d.state_action_constraints),
        ("action-preconditions", &d.action_preconditions),
        ("state-invariants", &d.state_invariants),
        ("termination", &d.termination),
    ] {
        if !list.is_empty() {
            let mut s = format!("{INDENT}{kw} {{\n");
            for e in list.iter() {
                let _ = writeln!(s, "{}", statement("", e, 2));
            }
            let _ = writeln!(s, "{INDENT}}};");
            sections.push(s);
        }
    }
    out.push_str(&sections.join("\n"));
    out.push_str("}\n");
}

fn objects_section(objs: &[ObjectsDef], level: usize) -> String {
    let pad = INDENT.repeat(level);
    let mut s = format!("{pad}objects {{\n");
    for o in objs {
        let names: Vec<&str> = o.objects.iter().map(|x| x.name.as_str()).collect();
        let _ = writeln!(s, "{pad}{INDENT}{} : {{{}}};", o.ty.name, names.join(", "));
    }
    let _ = writeln!(s, "{pad}}};");
    s
}

fn pvar_def(v: &PVarDef) -> String {
    let mut s = v.name.name.clone();
    if !v.params.is_empty() {
        let p: Vec<&str> = v.params.iter().map(|x| x.name.as_str()).collect();
        let _ = write!(s, "({})", p.join(", "));
    }
    let _ = write!(s, " : {{ {}, {}", v.kind.keyword(), v.range.name);
    if let Some(d) = &v.default {
        let _ = write!(s, ", default = {}", literal(d));
    }
    if let Some((l, _)) = &v.level {
        let _ = write!(s, ", level = {l}");
    }
    s.push_str(" };");
    s
}

pub fn print_non_fluents(out: &mut String, n: &NonFluents) {
    let _ = writeln!(out, "non-fluents {} {{", n.name.name);
    if let Some(d) = &n.domain {
        let _ = writeln!(out, "{INDENT}domain = {};", d.name);
    }
    if !n.objects.is_empty() {
        out.push_str(&objects_section(&n.objects, 1));
    }
    if let Some(vals) = &n.values {
        let _ = writeln!(out, "{INDENT}non-fluents {{");
        for v in vals {
            let _ = writeln!(out, "{INDENT}{INDENT}{}", pvar_inst(v));
        }
        let _ = writeln!(out, "{INDENT}}};");
    }
    out.push_str("}\n");
}

pub fn print_instance(out: &mut String, i: &Instance) {
    let _ = writeln!(out, "instance {} {{", i.name.name);
    if let Some(d) = &i.domain {
        let _ = writeln!(out, "{INDENT}domain = {};", d.name);
    }
    if let Some(n) = &i.non_fluents {
        let _ = writeln!(out, "{INDENT}non-fluents = {};", n.name);
    }
    if !i.objects.is_empty() {
        out.push_str(&objects_section(&i.objects, 1));
    }
    if let Some(vals) = &i.inline_non_fluents {
        let _ = writeln!(out, "{INDENT}non-fluents {{");
        for v in vals {
            let _ = writeln!(out, "{INDENT}{INDENT}{}", pvar_inst(v));
        }
        let _ = writeln!(out, "{INDENT}}};");
    }
    if let Some(vals) = &i.init_state {
        let _ = writeln!(out, "{INDENT}init-state {{");
        for v in vals {
            let _ = writeln!(out, "{INDENT}{INDENT}{}", pvar_inst(v));
        }
        let _ = writeln!(out, "{INDENT}}};");
    }
    if let Some((m, _)) = &i.max_nondef_actions {
        let v = match m {
            MaxNondef::Int(n) => n.to_string(),
            MaxNondef::PosInf => "pos-inf".into(),
        };
        let _ = writeln!(out, "{INDENT}max-nondef-actions = {v};");
    }
    if let Some((h, _)) = &i.horizon {
        let v = match h {
            Horizon::Int(n) => n.to_string(),
            Horizon::PosInf => "pos-inf".into(),
            Horizon::TerminateWhen(e) => format!("terminate-when ({})", expr(e)),
        };
        let _ = writeln!(out, "{INDENT}horizon = {v};");
    }
    if let Some((d, _)) = &i.discount {
        let _ = writeln!(out, "{INDENT}discount = {};", real(*d));
    }
    out.push_str("}\n");
}

fn pvar_inst(v: &PVarInst) -> String {
    let mut s = String::new();
    if v.negated {
        s.push('~');
    }
    s.push_str(&v.name.name);
    if let Some(args) = &v.args {
        let a: Vec<String> = args.iter().map(literal).collect();
        let _ = write!(s, "({})", a.join(", "));
    }
    if let Some(val) = &v.value {
        let _ = write!(s, " = {}", literal(val));
    }
    s.push(';');
    s
}

/// A real that reads back as a real: always with a `.` or an exponent.
pub fn real(v: f64) -> String {
    if v == f64::INFINITY {
        return "pos-inf".into();
    }
    if v == f64::NEG_INFINITY {
        return "neg-inf".into();
    }
    let s = format!("{v:?}");
    if s.contains('.') || s.contains('e') || s.contains("NaN") {
        s
    } else {
        format!("{s}.0")
    }
}

pub fn literal(l: &Literal) -> String {
    match &l.kind {
        LitKind::Bool(b) => b.to_string(),
        LitKind::Int(n) => n.to_string(),
        LitKind::Real(v) => real(*v),
        LitKind::PosInf => "pos-inf".into(),
        LitKind::NegInf => "neg-inf".into(),
        LitKind::Enum(e) => format!("@{e}"),
        LitKind::Object(o) => format!("${o}"),
        LitKind::Name(n) => n.clone(),
    }
}

/// `lead expr;` at an indentation level, with long if-then-else chains laid
/// out one branch per line.
fn statement(lead: &str, e: &Expr, level: usize) -> String {
    let pad = INDENT.repeat(level);
    let sep = if lead.is_empty() { "" } else { " " };
    let flat = expr(e);
    if flat.len() + lead.len() + pad.len() <= WIDTH || !matches!(e.kind, ExprKind::If { .. }) {
        return format!("{pad}{lead}{sep}{flat};");
    }
    let inner = INDENT.repeat(level + 1);
    let mut s = format!("{pad}{lead}\n");
    let mut cur = e;
    let mut first = true;
    loop {
        match &cur.kind {
            ExprKind::If {
                cond,
                then,
                otherwise,
            } => {
                let kw = if first { "if" } else { "else if" };
                let _ = writeln!(
                    s,
                    "{inner}{kw} ({}) then {}",
                    expr_at(cond, 0),
                    expr_at(then, 0)
                );
                first = false;
                cur = otherwise;
            }
            _ => {
                let _ = write!(s, "{inner}else {};", expr_at(cur, 0));
                break;
            }
        }
    }
    s
}

/// Where `~` sits in rddl.cup's precedence list: between `^` and the comparisons.
const NOT_AS_OPERAND: u8 = 5;

/// Binding strength of the node at the top of `e` (see [`BinOp::precedence`]).
fn precedence(e: &Expr) -> u8 {
    match &e.kind {
        ExprKind::Binary(op, _, _) => op.precedence(),
        // `~` binds tightest (rddl.cup's `%prec UMINUS`), but a negation
        // under a comparison or arithmetic is still bracketed, `(~a) == b`,
        // so the text means the same to a reader (or a tool) that takes
        // `~` to bind as loosely as its place in rddl.cup's precedence list.
        ExprKind::Unary(UnOp::Not, _) => NOT_AS_OPERAND,
        ExprKind::Unary(UnOp::Neg, _) => NEG_PRECEDENCE,
        // Their bodies run to the end of the enclosing expression.
        ExprKind::Aggregation { .. } | ExprKind::If { .. } => 0,
        // A negative constant prints with a leading minus.
        ExprKind::Int(n) if *n < 0 => NEG_PRECEDENCE,
        ExprKind::Real(v) if *v < 0.0 || (*v == 0.0 && v.is_sign_negative()) => NEG_PRECEDENCE,
        _ => 10,
    }
}

/// One-line canonical text of an expression.
pub fn expr(e: &Expr) -> String {
    expr_at(e, 0)
}

fn expr_at(e: &Expr, min: u8) -> String {
    let mut s = String::new();
    write_expr(&mut s, e, min);
    s
}

fn write_list(s: &mut String, items: &[Expr]) {
    for (i, a) in items.iter().enumerate() {
        if i > 0 {
            s.push_str(", ");
        }
        write_expr(s, a, 0);
    }
}

fn write_expr(s: &mut String, e: &Expr, min: u8) {
    if precedence(e) < min {
        s.push('(');
        write_expr(s, e, 0);
        s.push(')');
        return;
    }
    match &e.kind {
        ExprKind::Bool(b) => s.push_str(if *b { "true" } else { "false" }),
        // Only in files that did not check; printed so that the error shows.
        ExprKind::Unsupported => s.push_str("(/* unsupported */ 0)"),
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
        ExprKind::PVar(p) => s.push_str(&pvar_expr(p)),
        ExprKind::Unary(UnOp::Not, x) => {
            s.push('~');
            write_expr(s, x, NOT_PRECEDENCE + 1);
        }
        ExprKind::Unary(UnOp::Neg, x) => {
            s.push('-');
            write_expr(s, x, NEG_PRECEDENCE + 1);
        }
        ExprKind::Binary(op, a, b) => {
            let p = op.precedence();
            write_expr(s, a, p);
            let _ = write!(s, " {} ", op.symbol());
            write_expr(s, b, p + 1);
        }
        ExprKind::Aggregation { op, vars, body } => {
            let _ = write!(s, "{}_{{", op.keyword());
            for (i, v) in vars.iter().enumerate() {
                if i > 0 {
                    s.push_str(", ");
                }
                let _ = write!(s, "?{} : {}", v.var.name, v.ty.name);
            }
            s.push_str("} [");
            write_expr(s, body, 0);
            s.push(']');
        }
        ExprKind::If {
            cond,
            then,
            otherwise,
        } => {
            s.push_str("if (");
            write_expr(s, cond, 0);
            s.push_str(") then ");
            write_expr(s, then, 0);
            s.push_str(" else ");
            write_expr(s, otherwise, 0);
        }
        ExprKind::Switch { scrutinee, cases } => {
            s.push_str("switch (");
            write_expr(s, scrutinee, 0);
            s.push_str(") { ");
            for (i, c) in cases.iter().enumerate() {
                if i > 0 {
                    s.push_str(", ");
                }
                match &c.pattern {
                    Some(p) => {
                        let _ = write!(s, "case {} : ", literal(p));
                    }
                    None => s.push_str("default : "),
                }
                write_expr(s, &c.body, 0);
            }
            s.push_str(" }");
        }
        ExprKind::Call { func, args } => {
            let _ = write!(s, "{}[", func.name);
            write_list(s, args);
            s.push(']');
        }
        ExprKind::Dist {
            kind,
            type_arg,
            args,
            cases,
        } => {
            let _ = write!(s, "{}(", kind.name());
            let mut first = true;
            if let Some(t) = type_arg {
                s.push_str(&t.name);
                first = false;
            }
            // Value arguments first: `Multinomial(t, count, cases)`.
            for a in args {
                if !first {
                    s.push_str(", ");
                }
                first = false;
                write_expr(s, a, 0);
            }
            for c in cases {
                if !first {
                    s.push_str(", ");
                }
                first = false;
                let _ = write!(s, "{} : ", literal(&c.value));
                write_expr(s, &c.prob, 0);
            }
            s.push(')');
        }
    }
}

pub fn pvar_expr(p: &PVarExpr) -> String {
    let mut s = p.name.name.clone();
    if p.primed {
        s.push('\'');
    }
    if let Some(args) = &p.args {
        s.push('(');
        write_list(&mut s, args);
        s.push(')');
    }
    s
}
