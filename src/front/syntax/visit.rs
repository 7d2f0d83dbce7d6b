//! Walking expressions: the children of a node, in source order.

use super::ast::*;

/// The direct sub-expressions of `e`, in source order.
pub fn children(e: &Expr) -> Vec<&Expr> {
    match &e.kind {
        ExprKind::Bool(_)
        | ExprKind::Int(_)
        | ExprKind::Real(_)
        | ExprKind::PosInf
        | ExprKind::NegInf
        | ExprKind::Var(_)
        | ExprKind::Enum(_)
        | ExprKind::Object(_)
        | ExprKind::Unsupported => Vec::new(),
        ExprKind::PVar(p) => p.args().iter().collect(),
        ExprKind::Unary(_, x) => vec![x],
        ExprKind::Binary(_, a, b) => vec![a, b],
        ExprKind::Aggregation { body, .. } => vec![body],
        ExprKind::If {
            cond,
            then,
            otherwise,
        } => vec![cond, then, otherwise],
        ExprKind::Switch { scrutinee, cases } => {
            let mut v: Vec<&Expr> = vec![scrutinee];
            v.extend(cases.iter().map(|c| &c.body));
            v
        }
        ExprKind::Call { args, .. } => args.iter().collect(),
        ExprKind::Dist { args, cases, .. } => {
            let mut v: Vec<&Expr> = args.iter().collect();
            v.extend(cases.iter().map(|c| &c.prob));
            v
        }
    }
}

/// Calls `f` on `e` and every expression below it, parents first.
pub fn walk_expr<'a>(e: &'a Expr, f: &mut impl FnMut(&'a Expr)) {
    let mut stack = vec![e];
    while let Some(x) = stack.pop() {
        f(x);
        let mut ch = children(x);
        ch.reverse();
        stack.extend(ch);
    }
}

/// Calls `f` on `e` and every expression below it.
pub fn walk_expr_mut(e: &mut Expr, f: &mut impl FnMut(&mut Expr)) {
    f(e);
    match &mut e.kind {
        ExprKind::PVar(p) => {
            if let Some(args) = &mut p.args {
                for a in args {
                    walk_expr_mut(a, f);
                }
            }
        }
        ExprKind::Unary(_, x) => walk_expr_mut(x, f),
        ExprKind::Binary(_, a, b) => {
            walk_expr_mut(a, f);
            walk_expr_mut(b, f);
        }
        ExprKind::Aggregation { body, .. } => walk_expr_mut(body, f),
        ExprKind::If {
            cond,
            then,
            otherwise,
        } => {
            walk_expr_mut(cond, f);
            walk_expr_mut(then, f);
            walk_expr_mut(otherwise, f);
        }
        ExprKind::Switch { scrutinee, cases } => {
            walk_expr_mut(scrutinee, f);
            for c in cases {
                walk_expr_mut(&mut c.body, f);
            }
        }
        ExprKind::Call { args, .. } => {
            for a in args {
                walk_expr_mut(a, f);
            }
        }
        ExprKind::Dist { args, cases, .. } => {
            for a in args {
                walk_expr_mut(a, f);
            }
            for c in cases {
                walk_expr_mut(&mut c.prob, f);
            }
        }
        _ => {}
    }
}
