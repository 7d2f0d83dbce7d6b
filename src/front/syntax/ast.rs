//! The RDDL abstract syntax tree. Every node carries the [`Span`] of the text
//! it came from; nodes built by programs (the learner) use `Span::default()`.
//!
//! The tree records what was written, not what it means: names are strings,
//! and whether `c1` in `p(c1)` is an object or a nullary fluent is decided by
//! the model. Parentheses are not kept; the printer puts back the ones that
//! precedence requires.

use crate::source::Span;

#[derive(Clone, Debug, PartialEq)]
pub struct Ident {
    pub name: String,
    pub span: Span,
}

impl Ident {
    pub fn new(name: impl Into<String>) -> Ident {
        Ident {
            name: name.into(),
            span: Span::default(),
        }
    }
}

/// One parsed file.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct RddlFile {
    pub blocks: Vec<Block>,
}

#[derive(Clone, Debug, PartialEq)]
pub enum Block {
    Domain(Domain),
    NonFluents(NonFluents),
    Instance(Instance),
}

impl Block {
    pub fn name(&self) -> &Ident {
        match self {
            Block::Domain(d) => &d.name,
            Block::NonFluents(n) => &n.name,
            Block::Instance(i) => &i.name,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum CpfsKeyword {
    #[default]
    Cpfs,
    Cdfs,
}

#[derive(Clone, Debug, PartialEq, Default)]
pub struct Domain {
    pub name: Ident,
    pub span: Span,
    /// `None` when the domain has no requirements section.
    pub requirements: Option<Vec<Ident>>,
    pub types: Vec<TypeDef>,
    /// Objects declared in the domain itself (RDDL 2 style constants).
    pub objects: Vec<ObjectsDef>,
    pub pvariables: Vec<PVarDef>,
    pub cpfs_keyword: CpfsKeyword,
    pub cpfs: Vec<Cpf>,
    pub reward: Option<Expr>,
    pub state_action_constraints: Vec<Expr>,
    pub action_preconditions: Vec<Expr>,
    pub state_invariants: Vec<Expr>,
}

impl Default for Ident {
    fn default() -> Self {
        Ident::new("")
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct TypeDef {
    pub name: Ident,
    pub kind: TypeDefKind,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub enum TypeDefKind {
    /// `t : object;`
    Object,
    /// `t : parent;`
    Sub(Ident),
    /// `t : {@a, @b};`
    Enum(Vec<Ident>),
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum FluentKind {
    State,
    Action,
    NonFluent,
    Interm,
    Derived,
    Observ,
}

impl FluentKind {
    pub fn keyword(self) -> &'static str {
        match self {
            FluentKind::State => "state-fluent",
            FluentKind::Action => "action-fluent",
            FluentKind::NonFluent => "non-fluent",
            FluentKind::Interm => "interm-fluent",
            FluentKind::Derived => "derived-fluent",
            FluentKind::Observ => "observ-fluent",
        }
    }

    pub fn from_keyword(s: &str) -> Option<FluentKind> {
        Some(match s {
            "state-fluent" => FluentKind::State,
            "action-fluent" => FluentKind::Action,
            "non-fluent" => FluentKind::NonFluent,
            "interm-fluent" => FluentKind::Interm,
            "derived-fluent" => FluentKind::Derived,
            "observ-fluent" => FluentKind::Observ,
            _ => return None,
        })
    }

    /// Kinds whose values a cpf defines.
    pub fn has_cpf(self) -> bool {
        matches!(
            self,
            FluentKind::State | FluentKind::Interm | FluentKind::Derived | FluentKind::Observ
        )
    }
}

/// `name(params) : { kind, range, default = v, level = n };`
#[derive(Clone, Debug, PartialEq)]
pub struct PVarDef {
    pub name: Ident,
    pub params: Vec<Ident>,
    pub kind: FluentKind,
    pub kind_span: Span,
    pub range: Ident,
    pub default: Option<Literal>,
    pub level: Option<(i64, Span)>,
    pub span: Span,
}

/// A constant in a declaration, a non-fluents block or an init-state.
#[derive(Clone, Debug, PartialEq)]
pub struct Literal {
    pub kind: LitKind,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub enum LitKind {
    Bool(bool),
    Int(i64),
    Real(f64),
    PosInf,
    NegInf,
    /// `@a`
    Enum(String),
    /// `$o`
    Object(String),
    /// A bare name: an object in rddlsim's files.
    Name(String),
}

/// `head = expr;`
#[derive(Clone, Debug, PartialEq)]
pub struct Cpf {
    pub head: PVarExpr,
    pub expr: Expr,
    pub span: Span,
}

/// `name'(args)`: a fluent reference.
#[derive(Clone, Debug, PartialEq)]
pub struct PVarExpr {
    pub name: Ident,
    pub primed: bool,
    /// `None` when written without parentheses.
    pub args: Option<Vec<Expr>>,
    pub span: Span,
}

impl PVarExpr {
    pub fn args(&self) -> &[Expr] {
        self.args.as_deref().unwrap_or(&[])
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct Expr {
    pub kind: ExprKind,
    pub span: Span,
}

impl Expr {
    pub fn new(kind: ExprKind) -> Expr {
        Expr {
            kind,
            span: Span::default(),
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum UnOp {
    Not,
    Neg,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BinOp {
    Equiv,
    Imply,
    Or,
    And,
    Eq,
    Neq,
    Lt,
    Le,
    Gt,
    Ge,
    Add,
    Sub,
    Mul,
    Div,
}

impl BinOp {
    /// Binding strength: larger binds tighter. `~` sits at 5, unary minus
    /// at 9, quantifiers, aggregations and if-then-else below all of them.
    /// All binary operators associate to the left, as in rddlsim.
    pub fn precedence(self) -> u8 {
        match self {
            BinOp::Equiv => 1,
            BinOp::Imply => 2,
            BinOp::Or => 3,
            BinOp::And => 4,
            BinOp::Eq | BinOp::Neq | BinOp::Lt | BinOp::Le | BinOp::Gt | BinOp::Ge => 6,
            BinOp::Add | BinOp::Sub => 7,
            BinOp::Mul | BinOp::Div => 8,
        }
    }

    pub fn symbol(self) -> &'static str {
        match self {
            BinOp::Equiv => "<=>",
            BinOp::Imply => "=>",
            BinOp::Or => "|",
            BinOp::And => "^",
            BinOp::Eq => "==",
            BinOp::Neq => "~=",
            BinOp::Lt => "<",
            BinOp::Le => "<=",
            BinOp::Gt => ">",
            BinOp::Ge => ">=",
            BinOp::Add => "+",
            BinOp::Sub => "-",
            BinOp::Mul => "*",
            BinOp::Div => "/",
        }
    }

    pub fn is_logical(self) -> bool {
        matches!(self, BinOp::Equiv | BinOp::Imply | BinOp::Or | BinOp::And)
    }

    pub fn is_comparison(self) -> bool {
        self.precedence() == 6
    }
}

pub const NOT_PRECEDENCE: u8 = 5;
pub const NEG_PRECEDENCE: u8 = 9;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AggOp {
    Sum,
    Prod,
    Min,
    Max,
    Argmin,
    Argmax,
    Forall,
    Exists,
}

impl AggOp {
    pub fn keyword(self) -> &'static str {
        match self {
            AggOp::Sum => "sum",
            AggOp::Prod => "prod",
            AggOp::Min => "min",
            AggOp::Max => "max",
            AggOp::Argmin => "argmin",
            AggOp::Argmax => "argmax",
            AggOp::Forall => "forall",
            AggOp::Exists => "exists",
        }
    }
}

/// `?x : t`
#[derive(Clone, Debug, PartialEq)]
pub struct TypedVar {
    pub var: Ident,
    pub ty: Ident,
}

/// One arm of a switch; `pattern` is `None` for `default`.
#[derive(Clone, Debug, PartialEq)]
pub struct SwitchCase {
    pub pattern: Option<Literal>,
    pub body: Expr,
    pub span: Span,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum DistKind {
    KronDelta,
    DiracDelta,
    Bernoulli,
    Normal,
    Uniform,
    Exponential,
    Poisson,
    Gamma,
    Weibull,
    Binomial,
    Geometric,
    Beta,
    Discrete,
    UnnormDiscrete,
    Dirichlet,
    Multinomial,
}

impl DistKind {
    pub const ALL: &'static [DistKind] = &[
        DistKind::KronDelta,
        DistKind::DiracDelta,
        DistKind::Bernoulli,
        DistKind::Normal,
        DistKind::Uniform,
        DistKind::Exponential,
        DistKind::Poisson,
        DistKind::Gamma,
        DistKind::Weibull,
        DistKind::Binomial,
        DistKind::Geometric,
        DistKind::Beta,
        DistKind::Discrete,
        DistKind::UnnormDiscrete,
        DistKind::Dirichlet,
        DistKind::Multinomial,
    ];

    pub fn name(self) -> &'static str {
        match self {
            DistKind::KronDelta => "KronDelta",
            DistKind::DiracDelta => "DiracDelta",
            DistKind::Bernoulli => "Bernoulli",
            DistKind::Normal => "Normal",
            DistKind::Uniform => "Uniform",
            DistKind::Exponential => "Exponential",
            DistKind::Poisson => "Poisson",
            DistKind::Gamma => "Gamma",
            DistKind::Weibull => "Weibull",
            DistKind::Binomial => "Binomial",
            DistKind::Geometric => "Geometric",
            DistKind::Beta => "Beta",
            DistKind::Discrete => "Discrete",
            DistKind::UnnormDiscrete => "UnnormDiscrete",
            DistKind::Dirichlet => "Dirichlet",
            DistKind::Multinomial => "Multinomial",
        }
    }

    pub fn from_name(s: &str) -> Option<DistKind> {
        DistKind::ALL.iter().copied().find(|d| d.name() == s)
    }

    /// Distributions whose first argument names a type.
    pub fn is_typed(self) -> bool {
        matches!(
            self,
            DistKind::Discrete
                | DistKind::UnnormDiscrete
                | DistKind::Dirichlet
                | DistKind::Multinomial
        )
    }
}

/// `@a : p` in a Discrete distribution.
#[derive(Clone, Debug, PartialEq)]
pub struct DistCase {
    pub value: Literal,
    pub prob: Expr,
}

#[derive(Clone, Debug, PartialEq)]
pub enum ExprKind {
    Bool(bool),
    Int(i64),
    Real(f64),
    PosInf,
    NegInf,
    /// `?x`, stored without the `?`.
    Var(String),
    /// `@a`, stored without the `@`.
    Enum(String),
    /// `$o`, stored without the `$`.
    Object(String),
    PVar(PVarExpr),
    Unary(UnOp, Box<Expr>),
    Binary(BinOp, Box<Expr>, Box<Expr>),
    Aggregation {
        op: AggOp,
        vars: Vec<TypedVar>,
        body: Box<Expr>,
    },
    If {
        cond: Box<Expr>,
        then: Box<Expr>,
        otherwise: Box<Expr>,
    },
    Switch {
        scrutinee: Box<Expr>,
        cases: Vec<SwitchCase>,
    },
    /// A built-in function `f[args]`.
    Call {
        func: Ident,
        args: Vec<Expr>,
    },
    Dist {
        kind: DistKind,
        /// The type argument of Discrete, Dirichlet and Multinomial.
        type_arg: Option<Ident>,
        args: Vec<Expr>,
        cases: Vec<DistCase>,
    },
}

/// `non-fluents name { domain = d; objects {...}; non-fluents {...}; }`
#[derive(Clone, Debug, PartialEq, Default)]
pub struct NonFluents {
    pub name: Ident,
    pub span: Span,
    pub domain: Option<Ident>,
    pub objects: Vec<ObjectsDef>,
    /// `None` when there is no `non-fluents { }` section.
    pub values: Option<Vec<PVarInst>>,
}

/// `t : {o1, o2};`
#[derive(Clone, Debug, PartialEq)]
pub struct ObjectsDef {
    pub ty: Ident,
    pub objects: Vec<Ident>,
    pub span: Span,
}

/// `p(a, b) = v;`, `p(a);` (true), `~p(a);` (false).
#[derive(Clone, Debug, PartialEq)]
pub struct PVarInst {
    pub name: Ident,
    pub negated: bool,
    pub args: Option<Vec<Literal>>,
    pub value: Option<Literal>,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub enum MaxNondef {
    Int(i64),
    PosInf,
}

#[derive(Clone, Debug, PartialEq)]
pub enum Horizon {
    Int(i64),
    PosInf,
    TerminateWhen(Expr),
}

#[derive(Clone, Debug, PartialEq, Default)]
pub struct Instance {
    pub name: Ident,
    pub span: Span,
    pub domain: Option<Ident>,
    pub non_fluents: Option<Ident>,
    pub objects: Vec<ObjectsDef>,
    /// `None` when there is no init-state section.
    pub init_state: Option<Vec<PVarInst>>,
    pub max_nondef_actions: Option<(MaxNondef, Span)>,
    pub horizon: Option<(Horizon, Span)>,
    pub discount: Option<(f64, Span)>,
}
