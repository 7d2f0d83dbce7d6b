//! The resolved model: types, objects, fluent signatures and instance values.

use crate::syntax::ast::{self, FluentKind};
use serde::Serialize;
use std::collections::HashMap;

/// Index of a type in [`DomainModel::types`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
pub struct TypeId(pub u32);

/// Index of a pvariable in [`DomainModel::pvars`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
pub struct PVarId(pub u32);

#[derive(Clone, Debug, PartialEq, Serialize)]
pub enum TypeKind {
    /// An object type, with its parent when it extends another.
    Object { parent: Option<TypeId> },
    /// An enum type with its values, without the `@`.
    Enum { values: Vec<String> },
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TypeInfo {
    pub name: String,
    pub kind: TypeKind,
}

/// The type of a value.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
pub enum ValueType {
    Bool,
    Int,
    Real,
    Object(TypeId),
    Enum(TypeId),
}

/// A constant value.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub enum Value {
    Bool(bool),
    Int(i64),
    Real(f64),
    /// An object or enum value, by name (enum values without the `@`).
    Symbol(String),
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PVarSig {
    pub name: String,
    pub kind: FluentKind,
    pub params: Vec<TypeId>,
    pub range: ValueType,
    pub default: Option<Value>,
    pub level: Option<i64>,
    /// Index of the cpf that defines it in the domain's AST, if any.
    pub cpf: Option<usize>,
}

/// A checked domain. `ast` is the parsed block it came from.
#[derive(Clone, Debug)]
pub struct DomainModel {
    pub name: String,
    pub ast: ast::Domain,
    pub types: Vec<TypeInfo>,
    pub type_index: HashMap<String, TypeId>,
    pub pvars: Vec<PVarSig>,
    pub pvar_index: HashMap<String, PVarId>,
    /// Objects the domain declares itself, per type.
    pub objects: Vec<(TypeId, String)>,
}

impl DomainModel {
    pub fn type_id(&self, name: &str) -> Option<TypeId> {
        self.type_index.get(name).copied()
    }
    pub fn ty(&self, id: TypeId) -> &TypeInfo {
        &self.types[id.0 as usize]
    }
    pub fn pvar_id(&self, name: &str) -> Option<PVarId> {
        self.pvar_index.get(name).copied()
    }
    pub fn pvar(&self, id: PVarId) -> &PVarSig {
        &self.pvars[id.0 as usize]
    }
    /// Whether `sub` is `sup` or extends it.
    pub fn is_subtype(&self, sub: TypeId, sup: TypeId) -> bool {
        let mut cur = Some(sub);
        let mut steps = 0;
        while let Some(t) = cur {
            if t == sup {
                return true;
            }
            steps += 1;
            if steps > self.types.len() {
                return false; // a cycle, reported elsewhere
            }
            cur = match self.ty(t).kind {
                TypeKind::Object { parent } => parent,
                TypeKind::Enum { .. } => None,
            };
        }
        false
    }
}

/// One assignment in a non-fluents block or an init-state.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Assignment {
    pub pvar: PVarId,
    pub args: Vec<String>,
    pub value: Value,
}

#[derive(Clone, Debug)]
pub struct NonFluentsModel {
    pub name: String,
    pub domain: Option<usize>,
    pub ast: ast::NonFluents,
    pub values: Vec<Assignment>,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub enum Horizon {
    Steps(i64),
    Infinite,
    /// `terminate-when (expr)`; the expression is in the instance's AST.
    TerminateWhen,
}

#[derive(Clone, Debug)]
pub struct InstanceModel {
    pub name: String,
    pub domain: Option<usize>,
    pub non_fluents: Option<usize>,
    pub ast: ast::Instance,
    /// Every object of the instance by type, subtypes' objects included,
    /// in declaration order.
    pub objects: HashMap<TypeId, Vec<String>>,
    pub init_state: Vec<Assignment>,
    /// `None` means `pos-inf`.
    pub max_nondef_actions: Option<i64>,
    pub horizon: Horizon,
    pub discount: f64,
}

/// Everything checked in one set of files.
#[derive(Clone, Debug, Default)]
pub struct Model {
    pub domains: Vec<DomainModel>,
    pub non_fluents: Vec<NonFluentsModel>,
    pub instances: Vec<InstanceModel>,
}

impl Model {
    pub fn domain(&self, name: &str) -> Option<&DomainModel> {
        self.domains.iter().find(|d| d.name == name)
    }
    pub fn instance(&self, name: &str) -> Option<&InstanceModel> {
        self.instances.iter().find(|d| d.name == name)
    }
}
