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
    /// Blocks that did not parse (their syntax errors are reported), as
    /// (keyword, name): the checker does not report a reference to one of
    /// them as unknown on top of its syntax error.
    pub unparsed: Vec<(String, String)>,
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
    /// pyRDDLGym's `termination { ... };`: the round ends in a state where
    /// any of these holds.
    pub termination: Vec<Expr>,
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
    /// Binding strength: larger binds tighter. `~` and unary minus sit at
    /// 9 (above every binary operator), quantifiers, aggregations and if-then-else below all of them.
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

/// rddl.cup lists `NOT` between `AND` and the comparisons, but its
/// negation production carries `%prec UMINUS`, and a production's `%prec`
/// is what decides: `~` binds as tightly as unary minus, so `~a < n` is
/// `(~a) < n`.
pub const NOT_PRECEDENCE: u8 = NEG_PRECEDENCE;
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

/// What a draw of a distribution is, for the checker.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DistResult {
    Bool,
    Int,
    Real,
    /// The argument's own type (KronDelta, DiracDelta).
    Argument,
    /// A member of the type argument (Discrete, UnnormDiscrete).
    Member,
}

/// How the grounder turns a distribution into code.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Lowering {
    /// Its argument (KronDelta, DiracDelta).
    Identity,
    /// One draw instruction over its arguments (the task's `Op::Draw`),
    /// whose meaning is the interpreter's arm for it.
    Draw,
    /// A choice among cases (`Op::Discrete`).
    Cases,
    /// One member per ground fluent of a fluent with a parameter of the
    /// type (Dirichlet, Multinomial; `docs/ground-task.md`).
    Vector,
}

/// Everything the front end and the grounder know about one distribution.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DistSpec {
    pub name: &'static str,
    /// Value arguments (after the type argument of a typed distribution;
    /// not counting cases).
    pub arity: usize,
    /// Whether the first argument names a type.
    pub typed: bool,
    /// The argument that is a probability (checked in [0, 1] when constant).
    pub prob_arg: Option<usize>,
    pub result: DistResult,
    pub lowering: Lowering,
    /// How to write it, for the help line of an error.
    pub usage: &'static str,
}

/// Declares the distributions from one table: a new distribution is a
/// grammar keyword (`grammar/rddl.pest`; a test checks the two agree), a
/// row here, and the interpreter's arm for its draw.
macro_rules! distributions {
    ($( $variant:ident { $($field:ident : $value:expr),+ $(,)? } )+) => {
        /// The distributions of RDDL, as rddlsim's grammar names them.
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
        pub enum DistKind {
            $($variant,)+
        }

        impl DistKind {
            pub const ALL: &'static [DistKind] = &[$(DistKind::$variant),+];

            /// The distribution's row of the table.
            pub fn spec(self) -> DistSpec {
                match self {
                    $(DistKind::$variant => DistSpec {
                        name: stringify!($variant),
                        $($field: $value,)+
                    },)+
                }
            }
        }
    };
}

use DistResult as R;
use Lowering as W;

distributions! {
    KronDelta { arity: 1, typed: false, prob_arg: None, result: R::Argument, lowering: W::Identity, usage: "write `KronDelta(value)`" }
    DiracDelta { arity: 1, typed: false, prob_arg: None, result: R::Argument, lowering: W::Identity, usage: "write `DiracDelta(value)`" }
    Bernoulli { arity: 1, typed: false, prob_arg: Some(0), result: R::Bool, lowering: W::Draw, usage: "write `Bernoulli(probability)`" }
    Normal { arity: 2, typed: false, prob_arg: None, result: R::Real, lowering: W::Draw, usage: "write `Normal(mean, variance)`" }
    Uniform { arity: 2, typed: false, prob_arg: None, result: R::Real, lowering: W::Draw, usage: "write `Uniform(lower, upper)`" }
    Exponential { arity: 1, typed: false, prob_arg: None, result: R::Real, lowering: W::Draw, usage: "write `Exponential(rate)`" }
    Poisson { arity: 1, typed: false, prob_arg: None, result: R::Int, lowering: W::Draw, usage: "write `Poisson(mean)`" }
    Gamma { arity: 2, typed: false, prob_arg: None, result: R::Real, lowering: W::Draw, usage: "write `Gamma(shape, scale)`" }
    Weibull { arity: 2, typed: false, prob_arg: None, result: R::Real, lowering: W::Draw, usage: "write `Weibull(shape, scale)`" }
    Binomial { arity: 2, typed: false, prob_arg: Some(1), result: R::Int, lowering: W::Draw, usage: "write `Binomial(trials, probability)`" }
    Geometric { arity: 1, typed: false, prob_arg: Some(0), result: R::Int, lowering: W::Draw, usage: "write `Geometric(probability)`" }
    Beta { arity: 2, typed: false, prob_arg: None, result: R::Real, lowering: W::Draw, usage: "write `Beta(alpha, beta)`" }
    Discrete { arity: 0, typed: true, prob_arg: None, result: R::Member, lowering: W::Cases, usage: "write `Discrete(type, @a : p1, @b : p2)`" }
    UnnormDiscrete { arity: 0, typed: true, prob_arg: None, result: R::Member, lowering: W::Cases, usage: "write `UnnormDiscrete(type, @a : p1, @b : p2)`" }
    Dirichlet { arity: 1, typed: true, prob_arg: None, result: R::Real, lowering: W::Vector, usage: "write `Dirichlet(type, alpha)`" }
    Multinomial { arity: 1, typed: true, prob_arg: None, result: R::Int, lowering: W::Vector, usage: "write `Multinomial(type, count, @a : p, @b : q, ...)`" }
}

impl DistKind {
    pub fn name(self) -> &'static str {
        self.spec().name
    }

    pub fn from_name(s: &str) -> Option<DistKind> {
        DistKind::ALL.iter().copied().find(|d| d.name() == s)
    }

    /// Distributions whose first argument names a type.
    pub fn is_typed(self) -> bool {
        self.spec().typed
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
    /// A construct refused with an error already reported (E0122): the
    /// checker gives it no type, so it causes no further errors.
    Unsupported,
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
    /// The instance's own `non-fluents { ... };` (IPPC 2018; rddlsim's
    /// INSTANCE productions), in place of a named non-fluents block.
    pub inline_non_fluents: Option<Vec<PVarInst>>,
    pub objects: Vec<ObjectsDef>,
    /// `None` when there is no init-state section.
    pub init_state: Option<Vec<PVarInst>>,
    pub max_nondef_actions: Option<(MaxNondef, Span)>,
    pub horizon: Option<(Horizon, Span)>,
    pub discount: Option<(f64, Span)>,
}
