//! The grounded task: the versioned, serializable boundary between the model
//! compiler and everything that runs (simulator, planners, server). Its
//! format is documented in `docs/ground-task.md`.

pub use relplan_front::syntax::ast::DistKind;
use serde::{Deserialize, Serialize};

/// Bumped whenever the serialized form changes incompatibly.
pub const TASK_VERSION: u32 = 2;

/// The type of a ground fluent's value. Every value is stored as an `f64`:
/// bools as 0 and 1, ints exactly (up to 2^53), objects and enum values as
/// indices into [`GroundTask::symbols`].
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Range {
    Bool,
    Int,
    Real,
    /// An object of the named type.
    Object(String),
    /// A value of the named enum type.
    Enum(String),
}

/// One ground fluent.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Fluent {
    /// Display name: `running(c1)`.
    pub name: String,
    /// The pvariable's name, as rddlsim's protocol sends it: `running`.
    pub fluent: String,
    /// The arguments' names (objects, or enum values with their `@`).
    pub args: Vec<String>,
    pub range: Range,
    /// The declared default (actions: the value when not set).
    pub default: f64,
}

/// A stack-machine instruction. Programs are postfix: operands are pushed,
/// operators pop their arguments and push their result.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Op {
    Const(f64),
    /// Current value of state fluent `i`.
    State(u32),
    /// Next value of state fluent `i` (already computed when read).
    Next(u32),
    Action(u32),
    Interm(u32),
    Not,
    Neg,
    Add,
    Sub,
    Mul,
    Div,
    Eq,
    Neq,
    Lt,
    Le,
    Gt,
    Ge,
    And,
    Or,
    Imply,
    Equiv,
    /// Pops n values, pushes their sum (likewise product, min, max, and the
    /// conjunction and disjunction of n truth values).
    Sum(u32),
    Prod(u32),
    Min(u32),
    Max(u32),
    All(u32),
    Any(u32),
    /// Pops n (symbol, value) pairs; pushes the symbol of the least (greatest) value.
    ArgMin(u32),
    ArgMax(u32),
    /// Pops a condition; jumps to the target when it is zero.
    JumpIfZero(u32),
    Jump(u32),
    Func(Builtin),
    /// A draw of a parametric distribution: pops its parameters (the last
    /// on top) and pushes the draw. Bernoulli(p): 1 with probability p;
    /// Normal(mean, variance); Uniform(lower, upper); Exponential(mean, the
    /// scale, as rddlsim and pyRDDLGym read it); Poisson(mean); Gamma and
    /// Weibull (shape, scale); Binomial(trials, probability); Geometric(p),
    /// the trials up to the first success (≥ 1); Beta(alpha, beta).
    Draw(DistKind),
    /// Pops n (value, probability) pairs; samples a value. `true` normalises
    /// the weights (UnnormDiscrete).
    Discrete(u32, bool),
}

/// A value as a truth value: anything but 0 is true (NaN included).
#[inline(always)]
pub(crate) fn truth(x: f64) -> bool {
    x != 0.0
}

/// A truth value as a value.
#[inline(always)]
pub(crate) fn b(x: bool) -> f64 {
    if x {
        1.0
    } else {
        0.0
    }
}

impl Op {
    /// The value of a binary operator (`Add` to `Equiv`) on its operands,
    /// `x op y`. The one definition of what the operators mean: the
    /// grounder folds constants with it and the interpreter computes with
    /// it. Other ops give NaN.
    #[inline(always)]
    pub fn apply2(self, x: f64, y: f64) -> f64 {
        match self {
            Op::Add => x + y,
            Op::Sub => x - y,
            Op::Mul => x * y,
            Op::Div => x / y,
            Op::Eq => b(x == y),
            Op::Neq => b(x != y),
            Op::Lt => b(x < y),
            Op::Le => b(x <= y),
            Op::Gt => b(x > y),
            Op::Ge => b(x >= y),
            Op::And => b(truth(x) && truth(y)),
            Op::Or => b(truth(x) || truth(y)),
            Op::Imply => b(!truth(x) || truth(y)),
            Op::Equiv => b(truth(x) == truth(y)),
            _ => f64::NAN,
        }
    }

    /// The value of an n-ary fold (`Sum`, `Prod`, `Min`, `Max`, `All`,
    /// `Any`) over its operands, whatever its count says; other ops give
    /// NaN. An empty sum is 0, an empty minimum +∞, an empty `All` true.
    #[inline]
    pub fn fold(self, items: &[f64]) -> f64 {
        match self {
            Op::Sum(_) => items.iter().sum(),
            Op::Prod(_) => items.iter().product(),
            Op::Min(_) => items.iter().copied().fold(f64::INFINITY, f64::min),
            Op::Max(_) => items.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            Op::All(_) => b(items.iter().all(|x| truth(*x))),
            Op::Any(_) => b(items.iter().any(|x| truth(*x))),
            _ => f64::NAN,
        }
    }

    /// Whether the op draws a random value.
    pub fn samples(&self) -> bool {
        matches!(self, Op::Draw(_) | Op::Discrete(..))
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Builtin {
    Div,
    Mod,
    /// pyRDDLGym's `fmod[a, b]`: the remainder with the dividend's sign.
    Fmod,
    Min,
    Max,
    Abs,
    Sgn,
    Round,
    Floor,
    Ceil,
    Pow,
    Log,
    Log2Args,
    Exp,
    Ln,
    Sqrt,
    Cos,
    Sin,
    Tan,
    Acos,
    Asin,
    Atan,
    Cosh,
    Sinh,
    Tanh,
}

impl Builtin {
    pub fn from_name(name: &str, arity: usize) -> Option<Builtin> {
        Some(match (name, arity) {
            ("div", 2) => Builtin::Div,
            ("mod", 2) => Builtin::Mod,
            ("fmod", 2) => Builtin::Fmod,
            ("min", 2) => Builtin::Min,
            ("max", 2) => Builtin::Max,
            ("abs", 1) => Builtin::Abs,
            ("sgn", 1) => Builtin::Sgn,
            ("round", 1) => Builtin::Round,
            ("floor", 1) => Builtin::Floor,
            ("ceil", 1) => Builtin::Ceil,
            ("pow", 2) => Builtin::Pow,
            ("log", 1) => Builtin::Log,
            ("log", 2) => Builtin::Log2Args,
            ("exp", 1) => Builtin::Exp,
            ("ln", 1) => Builtin::Ln,
            ("sqrt", 1) => Builtin::Sqrt,
            ("cos", 1) => Builtin::Cos,
            ("sin", 1) => Builtin::Sin,
            ("tan", 1) => Builtin::Tan,
            ("acos", 1) => Builtin::Acos,
            ("asin", 1) => Builtin::Asin,
            ("atan", 1) => Builtin::Atan,
            ("cosh", 1) => Builtin::Cosh,
            ("sinh", 1) => Builtin::Sinh,
            ("tanh", 1) => Builtin::Tanh,
            _ => return None,
        })
    }

    pub fn arity(self) -> usize {
        match self {
            Builtin::Div
            | Builtin::Mod
            | Builtin::Fmod
            | Builtin::Min
            | Builtin::Max
            | Builtin::Pow
            | Builtin::Log2Args => 2,
            _ => 1,
        }
    }

    pub fn apply(self, a: f64, b: f64) -> f64 {
        match self {
            Builtin::Div => (a / b).trunc(),
            Builtin::Mod | Builtin::Fmod => a % b,
            Builtin::Min => a.min(b),
            Builtin::Max => a.max(b),
            Builtin::Abs => a.abs(),
            Builtin::Sgn => {
                if a > 0.0 {
                    1.0
                } else if a < 0.0 {
                    -1.0
                } else {
                    0.0
                }
            }
            Builtin::Round => a.round(),
            Builtin::Floor => a.floor(),
            Builtin::Ceil => a.ceil(),
            // Squares and square roots dominate the IPPC 2023 domains
            // (distances, quadratic costs); `powf` costs 20-50 ns where a
            // product costs one. Both shortcuts are the correctly rounded
            // result, and numpy's `power` takes the same ones, so the
            // values match pyRDDLGym's at least as well as `powf` does.
            Builtin::Pow if b == 2.0 => a * a,
            Builtin::Pow if b == 0.5 && a > 0.0 => a.sqrt(),
            Builtin::Pow => a.powf(b),
            // rddlsim's log[x, b] is the logarithm of x in base b; log[x] is ln.
            Builtin::Log => a.ln(),
            Builtin::Log2Args => a.ln() / b.ln(),
            Builtin::Exp => a.exp(),
            Builtin::Ln => a.ln(),
            Builtin::Sqrt => a.sqrt(),
            Builtin::Cos => a.cos(),
            Builtin::Sin => a.sin(),
            Builtin::Tan => a.tan(),
            Builtin::Acos => a.acos(),
            Builtin::Asin => a.asin(),
            Builtin::Atan => a.atan(),
            Builtin::Cosh => a.cosh(),
            Builtin::Sinh => a.sinh(),
            Builtin::Tanh => a.tanh(),
        }
    }
}

/// A compiled expression.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Code {
    pub ops: Vec<Op>,
}

/// Appends to `out` the fluent references of `ops` that it does not hold
/// yet, in order of first appearance. Linear: a set answers "seen?" once
/// the list is long (RecSim's sums read 400 000 fluents; a scan of the
/// list for each was quadratic).
pub fn push_new_refs(out: &mut Vec<Op>, ops: &[Op]) {
    let is_ref = |op: &Op| {
        matches!(
            op,
            Op::State(_) | Op::Next(_) | Op::Action(_) | Op::Interm(_)
        )
    };
    let key = |op: &Op| match *op {
        Op::State(i) => (0u8, i),
        Op::Next(i) => (1, i),
        Op::Action(i) => (2, i),
        Op::Interm(i) => (3, i),
        _ => (4, 0),
    };
    let mut seen: rustc_hash::FxHashSet<(u8, u32)> = out.iter().map(key).collect();
    for op in ops.iter().filter(|op| is_ref(op)) {
        if seen.insert(key(op)) {
            out.push(*op);
        }
    }
}

impl Code {
    /// The fluents this code reads, in order of first appearance.
    pub fn refs(&self) -> Vec<Op> {
        let mut out = Vec::new();
        push_new_refs(&mut out, &self.ops);
        out
    }

    /// Whether the code samples a random variable.
    pub fn is_random(&self) -> bool {
        self.ops.iter().any(Op::samples)
    }

    pub fn as_const(&self) -> Option<f64> {
        match self.ops.as_slice() {
            [Op::Const(c)] => Some(*c),
            _ => None,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ConstraintKind {
    ActionPrecondition,
    StateActionConstraint,
    StateInvariant,
}

/// One ground constraint (one per constraint of the domain: quantifiers
/// stay inside it).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Constraint {
    pub kind: ConstraintKind,
    /// The constraint as written (canonical RDDL), for error messages.
    pub text: String,
    pub code: Code,
}

/// The grounded task.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GroundTask {
    pub version: u32,
    pub domain: String,
    pub instance: String,
    /// Object names and enum values (with `@`), indexed by symbol id.
    pub symbols: Vec<String>,
    pub state: Vec<Fluent>,
    pub actions: Vec<Fluent>,
    /// Interm and derived fluents, in the order they are computed.
    pub interms: Vec<Fluent>,
    pub observs: Vec<Fluent>,
    pub interm_cpfs: Vec<Code>,
    /// `next_cpfs[i]` computes the next value of `state[i]`.
    pub next_cpfs: Vec<Code>,
    /// The order in which next values are computed (primed references
    /// between state cpfs are respected).
    pub next_order: Vec<u32>,
    pub observ_cpfs: Vec<Code>,
    /// The reward is the sum of these terms, evaluated on the current state
    /// and actions with interm and next values available (as rddlsim does).
    pub reward: Vec<Code>,
    pub preconditions: Vec<Constraint>,
    pub invariants: Vec<Constraint>,
    pub terminate_when: Option<Code>,
    pub init: Vec<f64>,
    /// `None` means no limit (`pos-inf`).
    pub max_nondef_actions: Option<u32>,
    /// `None`: no fixed horizon (`pos-inf` or `terminate-when`).
    pub horizon: Option<u64>,
    pub discount: f64,
    /// Ground actions that the action preconditions forbid in every state;
    /// they are not in `actions`.
    pub pruned_actions: Vec<String>,
    /// State fluents whose value can never change (their cpf is the identity).
    pub constant_state: Vec<u32>,
    /// The ground non-fluents whose value differs from their default, with
    /// that value (the code has them folded in; planners that read the
    /// instance relationally, such as PRADA on NDR rules, need them).
    #[serde(default)]
    pub non_fluents: Vec<NonFluentValue>,
    /// Every pvariable of the domain by name, in declaration order (the
    /// ground fluents name only those with a ground instance). rddlsim's
    /// RandomConcurrentPolicy visits action fluents in the iteration order
    /// of its hash map of all of them, which [`crate::sim::policy`]
    /// recomputes from this list.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub pvariables: Vec<String>,
    /// Every type of the domain with its members (objects of the instance,
    /// or enum values with their `@`) as symbol ids, in declaration order:
    /// the values an object- or enum-valued fluent can take.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub types: Vec<TypeMembers>,
}

/// A type and its members, as symbol ids (see [`GroundTask::types`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TypeMembers {
    pub name: String,
    pub members: Vec<u32>,
}

/// A ground non-fluent and its value in the instance.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct NonFluentValue {
    pub fluent: Fluent,
    pub value: f64,
}

impl GroundTask {
    /// The members of an object or enum type by its name (empty for a type
    /// the task does not list).
    pub fn members(&self, type_name: &str) -> &[u32] {
        self.types
            .iter()
            .find(|t| t.name == type_name)
            .map_or(&[], |t| t.members.as_slice())
    }

    /// Bounds of each action, from the action preconditions of the form
    /// `a <= c`, `a < c`, `a >= c`, `a > c` (or `c <= a`, ...) with a
    /// constant `c` once non-fluents are folded, as pyRDDLGym derives its
    /// action spaces; `(-inf, inf)` where there is none. Strict bounds are
    /// taken as closed ones.
    pub fn action_bounds(&self) -> Vec<(f64, f64)> {
        bounds_from(&self.preconditions, self.actions.len(), |op| match op {
            Op::Action(i) => Some(i as usize),
            _ => None,
        })
    }

    /// Bounds of each state fluent from the state invariants, by the same
    /// rule as [`Self::action_bounds`] (pyRDDLGym's observation spaces).
    pub fn state_bounds(&self) -> Vec<(f64, f64)> {
        bounds_from(&self.invariants, self.state.len(), |op| match op {
            Op::State(i) => Some(i as usize),
            _ => None,
        })
    }

    pub fn action_index(&self, name: &str) -> Option<usize> {
        self.actions.iter().position(|a| a.name == name)
    }

    pub fn noop(&self) -> Vec<f64> {
        self.actions.iter().map(|a| a.default).collect()
    }

    /// Whether every state and action fluent is boolean.
    pub fn is_boolean(&self) -> bool {
        self.state
            .iter()
            .chain(&self.actions)
            .all(|f| f.range == Range::Bool)
    }

    /// The value of a fluent as rddlsim prints it (`true`, `3`, `0.5`, `c1`, `@low`).
    pub fn format_value(&self, range: &Range, v: f64) -> String {
        match range {
            Range::Bool => (v != 0.0).to_string(),
            Range::Int => format!("{}", v as i64),
            Range::Real => format!("{v:?}"),
            Range::Object(_) | Range::Enum(_) => self
                .symbols
                .get(v as usize)
                .cloned()
                .unwrap_or_else(|| format!("{v}")),
        }
    }
}

/// Box bounds on `n` fluents from constraints of the form `f op c` or
/// `c op f` (the grounder splits conjunctions and foralls into such
/// constraints), `which` naming the fluent an op reads.
fn bounds_from(
    constraints: &[Constraint],
    n: usize,
    which: impl Fn(Op) -> Option<usize>,
) -> Vec<(f64, f64)> {
    let mut out = vec![(f64::NEG_INFINITY, f64::INFINITY); n];
    for c in constraints {
        let (i, k, op) = match c.code.ops.as_slice() {
            [f, Op::Const(k), op] => match which(*f) {
                Some(i) => (i, *k, *op),
                None => continue,
            },
            // `c op f` is `f op' c` with the comparison turned around.
            [Op::Const(k), f, op] => match which(*f) {
                Some(i) => (
                    i,
                    *k,
                    match op {
                        Op::Le => Op::Ge,
                        Op::Lt => Op::Gt,
                        Op::Ge => Op::Le,
                        Op::Gt => Op::Lt,
                        other => *other,
                    },
                ),
                None => continue,
            },
            _ => continue,
        };
        let Some(b) = out.get_mut(i) else { continue };
        match op {
            Op::Le | Op::Lt => b.1 = b.1.min(k),
            Op::Ge | Op::Gt => b.0 = b.0.max(k),
            _ => {}
        }
    }
    out
}
