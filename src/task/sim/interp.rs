//! The interpreter of the task's stack-machine code, in four modes
//! (sampling, a Bernoulli leaf's probability, the most likely value, and
//! enumeration of discrete draws).

use super::enumerate::{branch, unenumerable};
use super::{Layout, SimError};
use crate::ground::Op;
pub(super) use crate::ground::{b, truth};
use rand::{Rng, RngExt};
use rand_distr::Distribution;
use relplan_front::syntax::ast::DistKind;

#[derive(Clone, Copy, PartialEq, Eq)]
pub(super) enum Mode {
    Sample,
    /// Bernoulli(p) gives p: the probability of a boolean leaf.
    Probability,
    /// Every distribution gives its most likely value (its mean where the
    /// mode is not a useful point): the determinization of planners'
    /// heuristics.
    MostLikely,
    /// Every discrete draw (Bernoulli, Discrete) takes the value the
    /// enumeration in [`BRANCHES`] chooses, and multiplies the path's
    /// probability; continuous draws make the step unenumerable.
    Enumerate,
}

pub(super) struct Ctx<'a> {
    pub(super) state: &'a [f64],
    pub(super) actions: &'a [f64],
    pub(super) interm: &'a [f64],
    pub(super) next: &'a [f64],
}

impl<'a> Ctx<'a> {
    pub(super) fn of(vals: &'a [f64], lay: Layout) -> Ctx<'a> {
        Ctx {
            state: &vals[..lay.actions],
            actions: &vals[lay.actions..lay.interm],
            interm: &vals[lay.interm..lay.next],
            next: &vals[lay.next..],
        }
    }
}

/// A sample of `d`, or `point` (its most likely value, or the mean where
/// the mode is not a useful point) in the determinization.
#[inline]
pub(super) fn draw<D: Distribution<f64>, R: Rng + ?Sized>(
    mode: Mode,
    point: f64,
    d: &D,
    rng: &mut R,
) -> f64 {
    if mode == Mode::Enumerate {
        unenumerable();
        point
    } else if mode == Mode::MostLikely {
        point
    } else {
        d.sample(rng)
    }
}

pub(super) fn bad(distribution: &'static str, detail: String) -> SimError {
    SimError::BadParameter {
        distribution,
        detail,
    }
}

pub(super) fn eval<R: Rng + ?Sized>(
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
            op @ (Op::Add
            | Op::Sub
            | Op::Mul
            | Op::Div
            | Op::Eq
            | Op::Neq
            | Op::Lt
            | Op::Le
            | Op::Gt
            | Op::Ge
            | Op::And
            | Op::Or
            | Op::Imply
            | Op::Equiv) => bin!(|x: f64, y: f64| op.apply2(x, y)),
            op @ (Op::Sum(n) | Op::Prod(n) | Op::Min(n) | Op::Max(n) | Op::All(n) | Op::Any(n)) => {
                let base = stack.len().saturating_sub(n as usize);
                let v = op.fold(&stack[base..]);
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
            Op::Draw(DistKind::Bernoulli) => {
                let p = pop!();
                if mode == Mode::Probability {
                    stack.push(p.clamp(0.0, 1.0));
                } else if mode == Mode::MostLikely {
                    stack.push(b(p >= 0.5));
                } else if mode == Mode::Enumerate {
                    let p = p.clamp(0.0, 1.0);
                    stack.push(if p == 0.0 || p == 1.0 {
                        p
                    } else {
                        b(branch(&[1.0 - p, p], 1.0) == 1)
                    });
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
            Op::Draw(DistKind::Normal) => {
                let var = pop!();
                let mean = pop!();
                if !(var >= 0.0) {
                    return Err(bad("Normal", format!("variance {var} is negative")));
                }
                let d = rand_distr::Normal::new(mean, var.sqrt())
                    .map_err(|e| bad("Normal", e.to_string()))?;
                stack.push(draw(mode, mean, &d, rng));
            }
            Op::Draw(DistKind::Uniform) => {
                let hi = pop!();
                let lo = pop!();
                if !(lo <= hi) {
                    return Err(bad(
                        "Uniform",
                        format!("lower bound {lo} is above upper bound {hi}"),
                    ));
                }
                if lo != hi && mode == Mode::Enumerate {
                    unenumerable();
                }
                stack.push(if lo == hi {
                    lo
                } else if mode == Mode::MostLikely {
                    (lo + hi) / 2.0
                } else {
                    lo + (hi - lo) * rng.random::<f64>()
                });
            }
            Op::Draw(DistKind::Exponential) => {
                let mean = pop!();
                let d = rand_distr::Exp::new(1.0 / mean)
                    .map_err(|e| bad("Exponential", e.to_string()))?;
                stack.push(draw(mode, mean, &d, rng));
            }
            Op::Draw(DistKind::Poisson) => {
                let l = pop!();
                if l == 0.0 {
                    stack.push(0.0);
                } else {
                    let d =
                        rand_distr::Poisson::new(l).map_err(|e| bad("Poisson", e.to_string()))?;
                    stack.push(draw(mode, l.floor(), &d, rng));
                }
            }
            Op::Draw(DistKind::Gamma) => {
                let scale = pop!();
                let shape = pop!();
                let d = rand_distr::Gamma::new(shape, scale)
                    .map_err(|e| bad("Gamma", e.to_string()))?;
                stack.push(draw(mode, shape * scale, &d, rng));
            }
            Op::Draw(DistKind::Weibull) => {
                let scale = pop!();
                let shape = pop!();
                let d = rand_distr::Weibull::new(scale, shape)
                    .map_err(|e| bad("Weibull", e.to_string()))?;
                stack.push(draw(
                    mode,
                    // The median.
                    scale * std::f64::consts::LN_2.powf(1.0 / shape),
                    &d,
                    rng,
                ));
            }
            Op::Draw(DistKind::Binomial) => {
                let p = pop!();
                let n = pop!();
                if !(n >= 0.0) {
                    return Err(bad("Binomial", format!("{n} trials")));
                }
                let d = rand_distr::Binomial::new(n as u64, p)
                    .map_err(|e| bad("Binomial", e.to_string()))?;
                if mode == Mode::Enumerate {
                    unenumerable();
                }
                stack.push(if mode != Mode::Sample {
                    ((n.floor() + 1.0) * p).floor().min(n.floor())
                } else {
                    d.sample(rng) as f64
                });
            }
            Op::Draw(DistKind::Geometric) => {
                let p = pop!();
                let d =
                    rand_distr::Geometric::new(p).map_err(|e| bad("Geometric", e.to_string()))?;
                if mode == Mode::Enumerate {
                    unenumerable();
                }
                stack.push(if mode != Mode::Sample {
                    1.0
                } else {
                    d.sample(rng) as f64 + 1.0
                });
            }
            Op::Draw(DistKind::Beta) => {
                let beta = pop!();
                let alpha = pop!();
                let d =
                    rand_distr::Beta::new(alpha, beta).map_err(|e| bad("Beta", e.to_string()))?;
                stack.push(draw(mode, alpha / (alpha + beta), &d, rng));
            }
            // Distributions that are not one draw instruction never reach
            // the code (see `ast::Lowering`); a task file that has one is
            // refused here rather than misread.
            Op::Draw(other) => {
                return Err(bad(other.name(), "not a draw instruction".into()));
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
                if mode == Mode::Enumerate {
                    let probs: Vec<f64> = stack[base..].chunks(2).map(|c| c[1]).collect();
                    let k = branch(&probs, total);
                    let pick = stack[base + 2 * k];
                    stack.truncate(base);
                    stack.push(pick);
                    pc += 1;
                    continue;
                }
                if mode == Mode::MostLikely {
                    let mut best = (0.0, f64::NEG_INFINITY);
                    for c in stack[base..].chunks(2) {
                        if c[1] > best.1 {
                            best = (c[0], c[1]);
                        }
                    }
                    stack.truncate(base);
                    stack.push(best.0);
                    pc += 1;
                    continue;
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
