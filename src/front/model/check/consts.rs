//! Constant expressions and literals as values.

use super::*;

/// The value of an expression made only of numeric literals.
pub fn const_value(e: &Expr) -> Option<f64> {
    match &e.kind {
        ExprKind::Int(n) => Some(*n as f64),
        ExprKind::Real(v) => Some(*v),
        ExprKind::Bool(b) => Some(if *b { 1.0 } else { 0.0 }),
        ExprKind::Unary(UnOp::Neg, x) => const_value(x).map(|v| -v),
        ExprKind::Binary(op, a, b) => {
            let (a, b) = (const_value(a)?, const_value(b)?);
            match op {
                BinOp::Add => Some(a + b),
                BinOp::Sub => Some(a - b),
                BinOp::Mul => Some(a * b),
                BinOp::Div if b != 0.0 => Some(a / b),
                _ => None,
            }
        }
        _ => None,
    }
}

/// Converts a literal to a value of type `want`. `objects` is the instance's
/// object table when known; without it object names are not checked.
pub(super) fn literal_value(
    dm: &DomainModel,
    lit: &Literal,
    want: ValueType,
    objects: Option<&HashMap<TypeId, Vec<String>>>,
) -> Result<Value, String> {
    let found = match &lit.kind {
        LitKind::Bool(_) => "a bool",
        LitKind::Int(_) => "an int",
        LitKind::Real(_) => "a real",
        LitKind::PosInf | LitKind::NegInf => "an infinity",
        LitKind::Enum(_) => "an enum value",
        LitKind::Object(_) | LitKind::Name(_) => "an object",
    };
    let wrong = || {
        format!(
            "expected {} but found {found}, `{}`",
            describe_vt(dm, want),
            printer::literal(lit)
        )
    };
    match (want, &lit.kind) {
        (ValueType::Bool, LitKind::Bool(b)) => Ok(Value::Bool(*b)),
        (ValueType::Int, LitKind::Int(n)) => Ok(Value::Int(*n)),
        (ValueType::Int, LitKind::PosInf) => Ok(Value::Int(i64::MAX)),
        (ValueType::Int, LitKind::NegInf) => Ok(Value::Int(i64::MIN)),
        (ValueType::Real, LitKind::Int(n)) => Ok(Value::Real(*n as f64)),
        (ValueType::Real, LitKind::Real(v)) => Ok(Value::Real(*v)),
        (ValueType::Real, LitKind::PosInf) => Ok(Value::Real(f64::INFINITY)),
        (ValueType::Real, LitKind::NegInf) => Ok(Value::Real(f64::NEG_INFINITY)),
        (ValueType::Enum(t), LitKind::Enum(v)) => {
            if enum_has(dm, t, v) {
                Ok(Value::Symbol(v.clone()))
            } else {
                Err(format!("`@{v}` is not a value of enum `{}`", dm.ty(t).name))
            }
        }
        (ValueType::Enum(t), LitKind::Name(v)) if enum_has(dm, t, v) => Err(format!(
            "enum values are written with `@`: `@{v}`, not `{v}`"
        )),
        (ValueType::Object(t), LitKind::Object(o) | LitKind::Name(o)) => match objects {
            None => Ok(Value::Symbol(o.clone())),
            Some(objs) => {
                if objs.get(&t).is_some_and(|v| v.contains(o)) {
                    Ok(Value::Symbol(o.clone()))
                } else {
                    Err(format!(
                        "`{o}` is not an object of type `{}`",
                        dm.ty(t).name
                    ))
                }
            }
        },
        _ => Err(wrong()),
    }
}
