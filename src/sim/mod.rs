//! The simulator: one step of a grounded task, legal-action and invariant
//! checks, the exact next-state distribution of boolean DBNs, policies and
//! seeded runs.
//!
//! Invariants: the simulator does no I/O; the same task, seed and policy give
//! the same run; a step never walks the AST (it runs the task's compiled
//! code).

pub mod policy;
pub mod run;

use crate::ground::{Code, Constraint, GroundTask, Op, Range};
use rand::{Rng, RngExt};
use rand_distr::Distribution;

/// The random generator of simulations: PCG (MCG 128/64), fast and
/// reproducible across platforms.
pub type SimRng = rand_pcg::Pcg64Mcg;

pub fn rng(seed: u64) -> SimRng {
    rand::SeedableRng::seed_from_u64(seed)
}

#[derive(Clone, Debug, PartialEq)]
pub enum SimError {
    /// A distribution got parameters outside its domain.
    BadParameter {
        distribution: &'static str,
        detail: String,
    },
    /// A constraint does not hold.
    Violation(Violation),
}

impl std::fmt::Display for SimError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SimError::BadParameter {
                distribution,
                detail,
            } => {
                write!(f, "{distribution}: {detail}")
            }
            SimError::Violation(v) => write!(f, "{v}"),
        }
    }
}

impl std::error::Error for SimError {}

/// Which constraint failed.
#[derive(Clone, Debug, PartialEq)]
pub enum Violation {
    /// More actions set than max-nondef-actions allows.
    TooManyActions { set: usize, max: u32 },
    Constraint {
        kind: crate::ground::ConstraintKind,
        text: String,
    },
}

impl std::fmt::Display for Violation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Violation::TooManyActions { set, max } => {
                write!(f, "{set} actions set, but max-nondef-actions is {max}")
            }
            Violation::Constraint { kind, text } => {
                let k = match kind {
                    crate::ground::ConstraintKind::ActionPrecondition => "action precondition",
                    crate::ground::ConstraintKind::StateActionConstraint => {
                        "state-action constraint"
                    }
                    crate::ground::ConstraintKind::StateInvariant => "state invariant",
                };
                write!(f, "{k} violated: {text}")
            }
        }
    }
}

/// Reusable buffers for stepping one task.
pub struct Simulator<'t> {
    pub task: &'t GroundTask,
    stack: Vec<f64>,
    /// Interm values of the last step.
    pub interm: Vec<f64>,
    /// Next state of the last step.
    pub next: Vec<f64>,
    /// Observations of the last step.
    pub observ: Vec<f64>,
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Mode {
    Sample,
    /// Bernoulli(p) gives p: the probability of a boolean leaf.
    Probability,
}

struct Ctx<'a> {
    state: &'a [f64],
    actions: &'a [f64],
    interm: &'a [f64],
    next: &'a [f64],
}

impl<'t> Simulator<'t> {
    pub fn new(task: &'t GroundTask) -> Simulator<'t> {
        Simulator {
            task,
            stack: Vec::with_capacity(256),
            interm: vec![0.0; task.interms.len()],
            next: task.init.clone(),
            observ: vec![0.0; task.observs.len()],
        }
    }

    /// Advances one step from `state` under `actions`: computes the interm
    /// fluents, the next state (into `self.next`), the observations, and
    /// returns the reward. Does not check constraints (see [`Self::check_actions`]).
    pub fn step<R: Rng + ?Sized>(
        &mut self,
        state: &[f64],
        actions: &[f64],
        rng: &mut R,
    ) -> Result<f64, SimError> {
        let task = self.task;
        let mut interm = std::mem::take(&mut self.interm);
        let mut next = std::mem::take(&mut self.next);
        next.copy_from_slice(state);
        let result = (|| {
            for i in 0..task.interm_cpfs.len() {
                let ctx = Ctx {
                    state,
                    actions,
                    interm: &interm,
                    next: &next,
                };
                interm[i] = eval(
                    &task.interm_cpfs[i].ops,
                    &ctx,
                    &mut self.stack,
                    rng,
                    Mode::Sample,
                )?;
            }
            // Next values are written in place; a cpf reads the *current*
            // state through `state` and already computed next values through `next`.
            for &i in &task.next_order {
                let ctx = Ctx {
                    state,
                    actions,
                    interm: &interm,
                    next: &next,
                };
                let v = eval(
                    &task.next_cpfs[i as usize].ops,
                    &ctx,
                    &mut self.stack,
                    rng,
                    Mode::Sample,
                )?;
                next[i as usize] = v;
            }
            for i in 0..task.observ_cpfs.len() {
                let ctx = Ctx {
                    state,
                    actions,
                    interm: &interm,
                    next: &next,
                };
                self.observ[i] = eval(
                    &task.observ_cpfs[i].ops,
                    &ctx,
                    &mut self.stack,
                    rng,
                    Mode::Sample,
                )?;
            }
            let ctx = Ctx {
                state,
                actions,
                interm: &interm,
                next: &next,
            };
            eval(&task.reward.ops, &ctx, &mut self.stack, rng, Mode::Sample)
        })();
        self.interm = interm;
        self.next = next;
        result
    }

    /// Evaluates code on a state with every action at its default and no
    /// randomness (for conditions such as terminate-when).
    pub fn evaluate(&mut self, ops: &[Op], state: &[f64]) -> f64 {
        let noop = self.task.noop();
        let interm = vec![0.0; self.task.interms.len()];
        let ctx = Ctx {
            state,
            actions: &noop,
            interm: &interm,
            next: state,
        };
        eval(ops, &ctx, &mut self.stack, &mut rng(0), Mode::Sample).unwrap_or(0.0)
    }

    /// Checks max-nondef-actions, the action preconditions and the
    /// state-action constraints.
    pub fn check_actions(&mut self, state: &[f64], actions: &[f64]) -> Result<(), Violation> {
        if let Some(max) = self.task.max_nondef_actions {
            let set = actions
                .iter()
                .zip(&self.task.actions)
                .filter(|(v, a)| **v != a.default)
                .count();
            if set > max as usize {
                return Err(Violation::TooManyActions { set, max });
            }
        }
        let task = self.task;
        self.check(&task.preconditions, state, actions)
    }

    /// Checks the state invariants.
    pub fn check_invariants(&mut self, state: &[f64]) -> Result<(), Violation> {
        let noop = self.task.noop();
        let task = self.task;
        self.check(&task.invariants, state, &noop)
    }

    fn check(
        &mut self,
        cs: &[Constraint],
        state: &[f64],
        actions: &[f64],
    ) -> Result<(), Violation> {
        // Constraints read no interm values (rddlsim checks them before the step).
        let empty: Vec<f64> = vec![0.0; self.task.interms.len()];
        let mut rng = rng(0);
        for c in cs {
            let ctx = Ctx {
                state,
                actions,
                interm: &empty,
                next: state,
            };
            let v = eval(&c.code.ops, &ctx, &mut self.stack, &mut rng, Mode::Sample).unwrap_or(0.0);
            if v == 0.0 {
                return Err(Violation::Constraint {
                    kind: c.kind,
                    text: c.text.clone(),
                });
            }
        }
        Ok(())
    }

    /// The exact probability that each next-state fluent is true, for
    /// boolean tasks whose cpfs sample only at their leaves (an if-then-else
    /// of deterministic conditions ending in Bernoulli, KronDelta or a
    /// deterministic value): the next-state distribution is the product of
    /// these. `None` when the task is not of that form.
    pub fn next_state_probabilities(&mut self, state: &[f64], actions: &[f64]) -> Option<Vec<f64>> {
        if !self.task.is_boolean() || !exact_form(self.task) {
            return None;
        }
        let task = self.task;
        let mut rng = rng(0);
        let mut interm = vec![0.0; task.interms.len()];
        for i in 0..task.interm_cpfs.len() {
            let ctx = Ctx {
                state,
                actions,
                interm: &interm,
                next: state,
            };
            interm[i] = eval(
                &task.interm_cpfs[i].ops,
                &ctx,
                &mut self.stack,
                &mut rng,
                Mode::Sample,
            )
            .ok()?;
        }
        let mut probs = vec![0.0; task.state.len()];
        for (i, c) in task.next_cpfs.iter().enumerate() {
            let ctx = Ctx {
                state,
                actions,
                interm: &interm,
                next: state,
            };
            probs[i] = eval(&c.ops, &ctx, &mut self.stack, &mut rng, Mode::Probability).ok()?;
        }
        Some(probs)
    }
}

/// Whether every next-state cpf samples only at a leaf, no interm fluent
/// samples, and no cpf reads next values: the case where the next state's
/// distribution factors into one Bernoulli per fluent.
pub fn exact_form(task: &GroundTask) -> bool {
    if task.interm_cpfs.iter().any(Code::is_random) {
        return false;
    }
    task.next_cpfs
        .iter()
        .all(|c| !c.ops.iter().any(|o| matches!(o, Op::Next(_))) && leaf_random_only(&c.ops))
}

/// Random ops other than Bernoulli are not allowed; a Bernoulli must be a
/// leaf: from it, only jumps lead to the end of the code (its value is the
/// cpf's value, not an operand of anything).
fn leaf_random_only(ops: &[Op]) -> bool {
    for (i, op) in ops.iter().enumerate() {
        match op {
            Op::Normal
            | Op::Uniform
            | Op::Exponential
            | Op::Poisson
            | Op::Gamma
            | Op::Weibull
            | Op::Binomial
            | Op::Geometric
            | Op::Beta
            | Op::Discrete(..) => return false,
            Op::Bernoulli => {
                let mut j = i + 1;
                let mut hops = 0;
                while j < ops.len() {
                    match ops[j] {
                        Op::Jump(t) if hops <= ops.len() => {
                            j = t as usize;
                            hops += 1;
                        }
                        _ => return false,
                    }
                }
            }
            _ => {}
        }
    }
    true
}

#[inline]
fn truth(x: f64) -> bool {
    x != 0.0
}

#[inline]
fn b(x: bool) -> f64 {
    if x {
        1.0
    } else {
        0.0
    }
}

fn bad(distribution: &'static str, detail: String) -> SimError {
    SimError::BadParameter {
        distribution,
        detail,
    }
}

fn eval<R: Rng + ?Sized>(
    ops: &[Op],
    ctx: &Ctx,
    stack: &mut Vec<f64>,
    rng: &mut R,
    mode: Mode,
) -> Result<f64, SimError> {
    stack.clear();
    let mut pc = 0;
    macro_rules! pop {
        () => {
            stack.pop().unwrap_or(0.0)
        };
    }
    macro_rules! bin {
        ($f:expr) => {{
            let y = pop!();
            let x = pop!();
            stack.push($f(x, y));
        }};
    }
    while pc < ops.len() {
        match ops[pc] {
            Op::Const(c) => stack.push(c),
            Op::State(i) => stack.push(ctx.state[i as usize]),
            Op::Next(i) => stack.push(ctx.next[i as usize]),
            Op::Action(i) => stack.push(ctx.actions[i as usize]),
            Op::Interm(i) => stack.push(ctx.interm[i as usize]),
            Op::Not => {
                let x = pop!();
                stack.push(b(!truth(x)));
            }
            Op::Neg => {
                let x = pop!();
                stack.push(-x);
            }
            Op::Add => bin!(|x: f64, y: f64| x + y),
            Op::Sub => bin!(|x: f64, y: f64| x - y),
            Op::Mul => bin!(|x: f64, y: f64| x * y),
            Op::Div => bin!(|x: f64, y: f64| x / y),
            Op::Eq => bin!(|x: f64, y: f64| b(x == y)),
            Op::Neq => bin!(|x: f64, y: f64| b(x != y)),
            Op::Lt => bin!(|x: f64, y: f64| b(x < y)),
            Op::Le => bin!(|x: f64, y: f64| b(x <= y)),
            Op::Gt => bin!(|x: f64, y: f64| b(x > y)),
            Op::Ge => bin!(|x: f64, y: f64| b(x >= y)),
            Op::And => bin!(|x: f64, y: f64| b(truth(x) && truth(y))),
            Op::Or => bin!(|x: f64, y: f64| b(truth(x) || truth(y))),
            Op::Imply => bin!(|x: f64, y: f64| b(!truth(x) || truth(y))),
            Op::Equiv => bin!(|x: f64, y: f64| b(truth(x) == truth(y))),
            Op::Sum(n) | Op::Prod(n) | Op::Min(n) | Op::Max(n) | Op::All(n) | Op::Any(n) => {
                let base = stack.len().saturating_sub(n as usize);
                let items = &stack[base..];
                let v = match ops[pc] {
                    Op::Sum(_) => items.iter().sum(),
                    Op::Prod(_) => items.iter().product(),
                    Op::Min(_) => items.iter().copied().fold(f64::INFINITY, f64::min),
                    Op::Max(_) => items.iter().copied().fold(f64::NEG_INFINITY, f64::max),
                    Op::All(_) => b(items.iter().all(|x| truth(*x))),
                    _ => b(items.iter().any(|x| truth(*x))),
                };
                stack.truncate(base);
                stack.push(v);
            }
            Op::ArgMin(n) | Op::ArgMax(n) => {
                let max = matches!(ops[pc], Op::ArgMax(_));
                let base = stack.len().saturating_sub(2 * n as usize);
                let pairs: Vec<(f64, f64)> =
                    stack[base..].chunks(2).map(|c| (c[0], c[1])).collect();
                stack.truncate(base);
                stack.push(if pairs.is_empty() {
                    0.0
                } else {
                    crate::ground::arg_pick(max, &pairs)
                });
            }
            Op::JumpIfZero(t) => {
                if !truth(pop!()) {
                    pc = t as usize;
                    continue;
                }
            }
            Op::Jump(t) => {
                pc = t as usize;
                continue;
            }
            Op::Func(f) => {
                if f.arity() == 2 {
                    let y = pop!();
                    let x = pop!();
                    stack.push(f.apply(x, y));
                } else {
                    let x = pop!();
                    stack.push(f.apply(x, 0.0));
                }
            }
            Op::Bernoulli => {
                let p = pop!();
                if mode == Mode::Probability {
                    stack.push(p.clamp(0.0, 1.0));
                } else {
                    if !(0.0..=1.0).contains(&p) {
                        return Err(bad(
                            "Bernoulli",
                            format!("probability {p} is outside [0, 1]"),
                        ));
                    }
                    stack.push(b(rng.random::<f64>() < p));
                }
            }
            Op::Normal => {
                let var = pop!();
                let mean = pop!();
                if !(var >= 0.0) {
                    return Err(bad("Normal", format!("variance {var} is negative")));
                }
                let d = rand_distr::Normal::new(mean, var.sqrt())
                    .map_err(|e| bad("Normal", e.to_string()))?;
                stack.push(d.sample(rng));
            }
            Op::Uniform => {
                let hi = pop!();
                let lo = pop!();
                if !(lo <= hi) {
                    return Err(bad(
                        "Uniform",
                        format!("lower bound {lo} is above upper bound {hi}"),
                    ));
                }
                stack.push(if lo == hi {
                    lo
                } else {
                    lo + (hi - lo) * rng.random::<f64>()
                });
            }
            Op::Exponential => {
                let mean = pop!();
                let d = rand_distr::Exp::new(1.0 / mean)
                    .map_err(|e| bad("Exponential", e.to_string()))?;
                stack.push(d.sample(rng));
            }
            Op::Poisson => {
                let l = pop!();
                if l == 0.0 {
                    stack.push(0.0);
                } else {
                    let d =
                        rand_distr::Poisson::new(l).map_err(|e| bad("Poisson", e.to_string()))?;
                    stack.push(d.sample(rng));
                }
            }
            Op::Gamma => {
                let scale = pop!();
                let shape = pop!();
                let d = rand_distr::Gamma::new(shape, scale)
                    .map_err(|e| bad("Gamma", e.to_string()))?;
                stack.push(d.sample(rng));
            }
            Op::Weibull => {
                let scale = pop!();
                let shape = pop!();
                let d = rand_distr::Weibull::new(scale, shape)
                    .map_err(|e| bad("Weibull", e.to_string()))?;
                stack.push(d.sample(rng));
            }
            Op::Binomial => {
                let p = pop!();
                let n = pop!();
                if !(n >= 0.0) {
                    return Err(bad("Binomial", format!("{n} trials")));
                }
                let d = rand_distr::Binomial::new(n as u64, p)
                    .map_err(|e| bad("Binomial", e.to_string()))?;
                stack.push(d.sample(rng) as f64);
            }
            Op::Geometric => {
                let p = pop!();
                let d =
                    rand_distr::Geometric::new(p).map_err(|e| bad("Geometric", e.to_string()))?;
                stack.push(d.sample(rng) as f64 + 1.0);
            }
            Op::Beta => {
                let beta = pop!();
                let alpha = pop!();
                let d =
                    rand_distr::Beta::new(alpha, beta).map_err(|e| bad("Beta", e.to_string()))?;
                stack.push(d.sample(rng));
            }
            Op::Discrete(n, normalise) => {
                let base = stack.len().saturating_sub(2 * n as usize);
                let total: f64 = stack[base..].chunks(2).map(|c| c[1]).sum();
                if stack[base..].chunks(2).any(|c| !(c[1] >= 0.0)) {
                    return Err(bad("Discrete", "a negative probability".into()));
                }
                if !normalise && (total - 1.0).abs() > 1e-6 {
                    return Err(bad(
                        "Discrete",
                        format!("probabilities add up to {total}, not 1"),
                    ));
                }
                let mut u = rng.random::<f64>() * total;
                let mut pick = stack
                    .get(stack.len().saturating_sub(2))
                    .copied()
                    .unwrap_or(0.0);
                for c in stack[base..].chunks(2) {
                    if u < c[1] {
                        pick = c[0];
                        break;
                    }
                    u -= c[1];
                }
                stack.truncate(base);
                stack.push(pick);
            }
        }
        pc += 1;
    }
    Ok(stack.pop().unwrap_or(0.0))
}

/// The value of a fluent for display.
pub fn format_value(task: &GroundTask, range: &Range, v: f64) -> String {
    task.format_value(range, v)
}
