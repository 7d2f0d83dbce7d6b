//! The PPDDL tree. Names are lowercased when the tree is built (PDDL is
//! case-insensitive); every node keeps the span of the text it came from.

use crate::source::Span;
pub use crate::syntax::ast::Ident;

/// One file: domain and problem definitions in the order written.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct PddlFile {
    pub definitions: Vec<Definition>,
}

#[derive(Clone, Debug, PartialEq)]
pub enum Definition {
    Domain(Domain),
    Problem(Problem),
}

impl PddlFile {
    pub fn domains(&self) -> impl Iterator<Item = &Domain> {
        self.definitions.iter().filter_map(|d| match d {
            Definition::Domain(d) => Some(d),
            _ => None,
        })
    }
    pub fn problems(&self) -> impl Iterator<Item = &Problem> {
        self.definitions.iter().filter_map(|d| match d {
            Definition::Problem(p) => Some(p),
            _ => None,
        })
    }
}

/// The type of a typed-list group: a name, or `(either ...)`.
#[derive(Clone, Debug, PartialEq)]
pub enum TypeSpec {
    Name(Ident),
    Either(Vec<Ident>),
}

/// `a b - t`: names (objects, types or variables) sharing a type; no type
/// means `object`.
#[derive(Clone, Debug, PartialEq)]
pub struct Typed {
    pub names: Vec<Ident>,
    pub ty: Option<TypeSpec>,
}

#[derive(Clone, Debug, PartialEq, Default)]
pub struct Domain {
    pub name: Ident,
    pub span: Span,
    pub requirements: Option<Vec<Ident>>,
    pub types: Option<Vec<Typed>>,
    pub constants: Option<Vec<Typed>>,
    pub predicates: Option<Vec<Skeleton>>,
    pub functions: Option<Vec<Skeleton>>,
    pub actions: Vec<Action>,
}

/// A predicate or function declaration.
#[derive(Clone, Debug, PartialEq)]
pub struct Skeleton {
    pub name: Ident,
    pub params: Vec<Typed>,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Action {
    pub name: Ident,
    /// `None` when the action has no `:parameters` field.
    pub params: Option<Vec<Typed>>,
    /// `Some(None)`: `:precondition ()`.
    pub precondition: Option<Option<Gd>>,
    pub effect: Option<Option<Effect>>,
    pub span: Span,
}

impl Action {
    pub fn param_groups(&self) -> &[Typed] {
        self.params.as_deref().unwrap_or(&[])
    }
}

#[derive(Clone, Debug, PartialEq)]
pub enum Term {
    Var(Ident),
    Const(Ident),
}

impl Term {
    pub fn ident(&self) -> &Ident {
        match self {
            Term::Var(i) | Term::Const(i) => i,
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct Atom {
    pub pred: Ident,
    pub args: Vec<Term>,
    pub span: Span,
    /// Written without parentheses (a nullary atom in an effect).
    pub bare: bool,
}

/// A goal description: preconditions, `when` conditions, goals.
#[derive(Clone, Debug, PartialEq)]
pub struct Gd {
    pub kind: GdKind,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub enum GdKind {
    And(Vec<Gd>),
    Or(Vec<Gd>),
    Not(Box<Gd>),
    Imply(Box<Gd>, Box<Gd>),
    Forall(Vec<Typed>, Box<Gd>),
    Exists(Vec<Typed>, Box<Gd>),
    Eq(Term, Term),
    Atom(Atom),
}

/// A number as written: a decimal, or a fraction `p/q` (kept so the printer
/// writes it back the same way).
#[derive(Clone, Debug, PartialEq)]
pub struct Quantity {
    pub text: String,
    pub value: f64,
    pub span: Span,
}

/// A numeric fluent, `(reward)` or bare `reward`.
#[derive(Clone, Debug, PartialEq)]
pub struct Fluent {
    pub name: Ident,
    pub args: Vec<Term>,
    pub parens: bool,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Effect {
    pub kind: EffectKind,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub enum EffectKind {
    And(Vec<Effect>),
    Add(Atom),
    Del(Atom),
    Forall(Vec<Typed>, Box<Effect>),
    When(Gd, Box<Effect>),
    /// Outcomes with their probabilities; the remaining mass is "no change".
    Prob(Vec<(Quantity, Effect)>),
    Increase(Fluent, Quantity),
    Decrease(Fluent, Quantity),
}

#[derive(Clone, Debug, PartialEq)]
pub enum InitItem {
    Atom(Atom),
    Value(Fluent, Quantity),
}

#[derive(Clone, Debug, PartialEq)]
pub struct Metric {
    pub maximize: bool,
    pub fluent: Fluent,
}

#[derive(Clone, Debug, PartialEq, Default)]
pub struct Problem {
    pub name: Ident,
    pub span: Span,
    pub domain: Ident,
    pub requirements: Option<Vec<Ident>>,
    pub objects: Option<Vec<Typed>>,
    pub init: Option<Vec<InitItem>>,
    /// `Some(None)`: `(:goal ())`.
    pub goal: Option<Option<Gd>>,
    pub goal_reward: Option<Quantity>,
    pub metric: Option<Metric>,
    pub horizon: Option<Quantity>,
    pub discount: Option<Quantity>,
}

/// The tree's shape without spans: two trees are equal up to spans when
/// their shapes are equal (the round-trip tests' definition).
pub fn shape(file: &PddlFile) -> String {
    let text = format!("{file:?}");
    let mut out = String::with_capacity(text.len());
    let mut rest = text.as_str();
    const KEY: &str = "span: Span {";
    while let Some(i) = rest.find(KEY) {
        out.push_str(&rest[..i]);
        let after = &rest[i + KEY.len()..];
        // A span's Debug text holds no braces of its own beyond FileId(..).
        match after.find('}') {
            Some(j) => rest = &after[j + 1..],
            None => {
                rest = "";
            }
        }
    }
    out.push_str(rest);
    out
}
