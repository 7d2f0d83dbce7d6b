//! The types of expressions while checking: bool ⊂ int ⊂ real for
//! arithmetic, enums and objects by type, and `Unknown` for an expression
//! whose error was already reported, so a mistake does not cascade.

use super::*;

/// The type of an expression as the checker sees it.
#[derive(Clone, Debug, PartialEq)]
pub(super) enum Ty {
    Bool,
    Int,
    Real,
    Object(TypeId),
    Enum(TypeId),
    /// An enum literal `@v`, compatible with every enum type that has `v`.
    EnumVal(String),
    /// An object constant whose type is known only in an instance.
    ObjConst,
    /// An error was already reported for this expression.
    Unknown,
}

impl Ty {
    pub(super) fn is_numeric(&self) -> bool {
        matches!(self, Ty::Bool | Ty::Int | Ty::Real | Ty::Unknown)
    }
    pub(super) fn is_bool(&self) -> bool {
        matches!(self, Ty::Bool | Ty::Unknown)
    }
}

pub(super) fn value_ty(v: ValueType) -> Ty {
    match v {
        ValueType::Bool => Ty::Bool,
        ValueType::Int => Ty::Int,
        ValueType::Real => Ty::Real,
        ValueType::Object(t) => Ty::Object(t),
        ValueType::Enum(t) => Ty::Enum(t),
    }
}

pub(super) fn describe(dm: &DomainModel, t: &Ty) -> String {
    match t {
        Ty::Bool => "a bool".into(),
        Ty::Int => "an int".into(),
        Ty::Real => "a real".into(),
        Ty::Object(id) => format!("an object of type `{}`", dm.ty(*id).name),
        Ty::Enum(id) => format!("a value of enum `{}`", dm.ty(*id).name),
        Ty::EnumVal(v) => format!("the enum value `@{v}`"),
        Ty::ObjConst => "an object".into(),
        Ty::Unknown => "an unknown type".into(),
    }
}

pub(super) fn describe_vt(dm: &DomainModel, v: ValueType) -> String {
    describe(dm, &value_ty(v))
}

/// Whether a value of type `got` may be stored in (or passed as) `want`.
pub(super) fn assignable(dm: &DomainModel, want: ValueType, got: &Ty) -> bool {
    match (want, got) {
        (_, Ty::Unknown) => true,
        (ValueType::Bool, Ty::Bool) => true,
        (ValueType::Int, Ty::Bool | Ty::Int) => true,
        (ValueType::Real, Ty::Bool | Ty::Int | Ty::Real) => true,
        (ValueType::Enum(t), Ty::Enum(u)) => t == *u,
        (ValueType::Enum(t), Ty::EnumVal(v)) => enum_has(dm, t, v),
        (ValueType::Object(t), Ty::Object(u)) => dm.is_subtype(*u, t),
        (ValueType::Object(_), Ty::ObjConst) => true,
        _ => false,
    }
}

pub(super) fn enum_has(dm: &DomainModel, t: TypeId, v: &str) -> bool {
    matches!(&dm.ty(t).kind, TypeKind::Enum { values } if values.iter().any(|x| x == v))
}
