//! PRADA and A-PRADA: sampled action sequences valued on a model's belief,
//! and a plan's value.

use super::model::BeliefModel;
use super::{Params, PradaError};
use rand::RngExt;
use relplan_task::sim::SimRng;

/// The result of one planning call.
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    /// Model actions; empty: no plan (do nothing).
    pub actions: Vec<usize>,
    /// The plan's value (that of doing nothing when there is no plan).
    pub value: f64,
    /// The value of doing nothing over the horizon.
    pub do_nothing: f64,
    /// Samples drawn.
    pub samples: usize,
}

/// The value of a fixed sequence from `belief` over `horizon` steps
/// (padded with doing nothing): `Σ_t γ^t r_t`. Leaves the model's current
/// belief at the end of the sequence.
pub fn evaluate(
    model: &mut dyn BeliefModel,
    belief: &[f64],
    seq: &[usize],
    horizon: usize,
    discount: f64,
) -> Result<f64, PradaError> {
    model.set_start(belief)?;
    let mut value = 0.0;
    let mut g = 1.0;
    for t in 0..horizon {
        value += g * model.advance(seq.get(t).copied())?;
        g *= discount;
    }
    Ok(value)
}

/// PRADA: the best of `params.samples` sampled sequences of `horizon`
/// actions from `belief`.
pub fn prada(
    model: &mut dyn BeliefModel,
    belief: &[f64],
    horizon: usize,
    params: &Params,
    rng: &mut SimRng,
) -> Result<Plan, PradaError> {
    let n = model.actions().len();
    let stationary = model.noop_is_stationary();
    model.set_start(belief)?;
    let r0 = model.advance(None)?;
    let mut do_nothing = 0.0;
    let mut g = 1.0;
    // Steps valued: the horizon's actions, then one of doing nothing when
    // the episode goes on (`Params::settle`).
    let steps = horizon + params.settle as usize;
    let mut discounts = Vec::with_capacity(steps + 1);
    for t in 0..steps {
        discounts.push(g);
        do_nothing += g * if t == 0 || stationary {
            r0
        } else {
            model.advance(None)?
        };
        g *= params.discount;
    }
    // tail[t]: the discount mass of steps t.. (padding with doing nothing).
    let mut tail = vec![0.0; steps + 1];
    for t in (0..steps).rev() {
        tail[t] = tail[t + 1] + discounts[t];
    }
    let mut best: Option<(f64, Vec<usize>)> = None;
    let mut sensible = false;
    let mut seq: Vec<usize> = Vec::with_capacity(horizon);
    for _ in 0..params.samples {
        model.restart();
        seq.clear();
        let mut value = 0.0;
        let mut t = 0;
        while t < horizon {
            let w = model.weights()?;
            let total: f64 = w.iter().sum();
            if !(total > 0.0) {
                break;
            }
            let mut x = rng.random::<f64>() * total;
            let mut a = n;
            for (i, &wi) in w.iter().enumerate() {
                if wi > 0.0 {
                    a = i;
                    if x < wi {
                        break;
                    }
                    x -= wi;
                }
            }
            let r = model.advance(Some(a))?;
            if r - r0 > params.threshold {
                sensible = true;
            }
            value += discounts[t] * r;
            seq.push(a);
            t += 1;
        }
        if stationary {
            if t < steps {
                // Doing nothing for the rest: the belief stays as it is.
                value += tail[t] * model.advance(None)?;
            }
        } else {
            // Doing nothing for the rest, step by step.
            for d in &discounts[t..] {
                value += d * model.advance(None)?;
            }
        }
        if best.as_ref().is_none_or(|(v, _)| value > *v) {
            best = Some((value, seq.clone()));
        }
    }
    Ok(match best {
        Some((value, actions))
            if sensible && value > do_nothing + params.threshold && !actions.is_empty() =>
        {
            Plan {
                actions,
                value,
                do_nothing,
                samples: params.samples,
            }
        }
        _ => Plan {
            actions: Vec::new(),
            value: do_nothing,
            do_nothing,
            samples: params.samples,
        },
    })
}

/// A-PRADA's refinement: removes actions from `plan` while that improves
/// its value over the same horizon (libPRADA's `shorten`).
pub fn shorten(
    model: &mut dyn BeliefModel,
    belief: &[f64],
    plan: &mut Plan,
    horizon: usize,
    discount: f64,
) -> Result<(), PradaError> {
    let mut t = 0;
    while t + 1 < horizon && t < plan.actions.len() && plan.actions.len() > 1 {
        let mut shorter = plan.actions.clone();
        shorter.remove(t);
        let v = evaluate(model, belief, &shorter, horizon, discount)?;
        if v > plan.value + 1e-12 {
            plan.actions = shorter;
            plan.value = v;
        } else {
            t += 1;
        }
    }
    Ok(())
}

/// A-PRADA: up to `params.refine_rounds` rounds of PRADA, each plan
/// shortened; a round's plan is kept only if its first action surely
/// applies in `belief`. The best kept plan wins; "no plan" if none is kept.
pub fn a_prada(
    model: &mut dyn BeliefModel,
    belief: &[f64],
    horizon: usize,
    params: &Params,
    rng: &mut SimRng,
) -> Result<Plan, PradaError> {
    let mut best: Option<Plan> = None;
    let mut samples = 0;
    let mut do_nothing = f64::NEG_INFINITY;
    for _ in 0..params.refine_rounds.max(1) {
        let mut p = prada(model, belief, horizon, params, rng)?;
        samples += p.samples;
        do_nothing = p.do_nothing;
        if p.actions.is_empty() {
            continue;
        }
        shorten(model, belief, &mut p, horizon, params.discount)?;
        model.set_start(belief)?;
        if !model.surely_applies(p.actions[0])? {
            continue;
        }
        if best.as_ref().is_none_or(|b| p.value > b.value) {
            best = Some(p);
        }
    }
    Ok(match best {
        Some(mut b) => {
            b.samples = samples;
            b
        }
        None => Plan {
            actions: Vec::new(),
            value: do_nothing,
            do_nothing,
            samples,
        },
    })
}
