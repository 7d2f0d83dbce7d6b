//! Exact finite-horizon value iteration over the states reachable from the
//! initial state, for instances small enough to enumerate. It gives the true
//! optimum that tests hold the other planners to.

use super::actions::ActionSpace;
use super::{check_actions_boolean, reward_is_deterministic, KeyCoder, PlanError, StateKey};
use relplan_task::ground::GroundTask;
use relplan_task::sim::policy::Policy;
use relplan_task::sim::{exact_form, rng, SimRng, Simulator};
use rustc_hash::FxHashMap;

/// Bounds on what value iteration will enumerate.
#[derive(Clone, Debug)]
pub struct Limits {
    pub max_states: usize,
    /// (state, action, outcome) triples in all.
    pub max_transitions: usize,
    /// Fluents that may come out either way in one step.
    pub max_uncertain: usize,
}

impl Default for Limits {
    fn default() -> Limits {
        Limits {
            max_states: 1 << 20,
            max_transitions: 40_000_000,
            max_uncertain: 20,
        }
    }
}

/// The states reached so far, numbered in order of discovery.
struct Reached {
    states: Vec<Box<[f64]>>,
    index: FxHashMap<StateKey, u32>,
}

impl Reached {
    /// The number of `next`, adding it if it is new.
    fn id(&mut self, coder: &KeyCoder, next: &[f64], limits: &Limits) -> Result<u32, PlanError> {
        let key = coder.key(next);
        if let Some(&id) = self.index.get(&key) {
            return Ok(id);
        }
        if self.states.len() >= limits.max_states {
            return Err(PlanError::TooLarge(format!(
                "more than {} reachable states",
                limits.max_states
            )));
        }
        let id = self.states.len() as u32;
        self.states.push(next.into());
        self.index.insert(key, id);
        Ok(id)
    }
}

/// Calls `f` on each next state of a step whose distribution is a product
/// of one Bernoulli per fluent (`p`), with its probability.
fn for_each_product(
    p: &[f64],
    limits: &Limits,
    f: &mut dyn FnMut(&[f64], f64) -> Result<(), PlanError>,
) -> Result<(), PlanError> {
    let mut base: Vec<f64> = p.iter().map(|&p| (p >= 0.5) as u8 as f64).collect();
    let uncertain: Vec<(usize, f64)> = p
        .iter()
        .enumerate()
        .filter(|(_, &p)| p > 1e-12 && p < 1.0 - 1e-12)
        .map(|(i, &p)| (i, p))
        .collect();
    if uncertain.len() > limits.max_uncertain {
        return Err(PlanError::TooLarge(format!(
            "{} fluents are uncertain after one step (limit {})",
            uncertain.len(),
            limits.max_uncertain
        )));
    }
    for mask in 0u64..(1u64 << uncertain.len()) {
        let mut prob = 1.0;
        for (bit, &(i, p)) in uncertain.iter().enumerate() {
            let on = (mask >> bit) & 1 == 1;
            base[i] = on as u8 as f64;
            prob *= if on { p } else { 1.0 - p };
        }
        f(&base, prob)?;
    }
    Ok(())
}

struct Choice {
    action: u32,
    reward: f64,
    outcomes: std::ops::Range<u32>,
}

/// A solved instance: the optimal action for every reachable state and
/// number of steps to go.
pub struct ValueIteration {
    optimum: Optimum,
    space: ActionSpace,
    /// `policy[t - 1][s]`: the optimal action set with `t` steps to go.
    policy: Vec<Vec<u32>>,
    pub states: usize,
    pub transitions: usize,
}

/// The optimal values of a solved instance, without its policy: what
/// V*(s) and Q*(s, a) need. Unlike [`ValueIteration`] it can be shared
/// between threads (the server keeps one per instance).
pub struct Optimum {
    coder: KeyCoder,
    index: FxHashMap<StateKey, u32>,
    horizon: u32,
    /// `values[t][s]`: the optimal expected return from state `s` with `t`
    /// steps to go.
    values: Vec<Vec<f64>>,
    init: u32,
    /// Whether next states come from the per-fluent product (else from
    /// enumerating the step's draws), as in [`ValueIteration::solve`].
    factored: bool,
    discount: f64,
    limits: Limits,
    terminate: Option<relplan_task::ground::Code>,
}

impl ValueIteration {
    pub fn solve(task: &GroundTask, limits: &Limits) -> Result<ValueIteration, PlanError> {
        check_actions_boolean(task, "value iteration")?;
        if !task.is_boolean() {
            return Err(PlanError::Unsupported(
                "value iteration needs boolean state fluents".into(),
            ));
        }
        // Next-state distributions that factor into one Bernoulli per fluent
        // are expanded from those; any other step (draws shared through
        // interm fluents, Discrete) is enumerated path by path.
        let factored = exact_form(task);
        // A reward that reads the next state or a draw is taken outcome by
        // outcome from the enumeration.
        let factored = factored && reward_is_deterministic(task);
        let horizon = task.horizon.ok_or_else(|| {
            PlanError::Unsupported("value iteration needs a finite horizon".into())
        })?;
        let horizon = u32::try_from(horizon)
            .map_err(|_| PlanError::TooLarge(format!("horizon {horizon}")))?;
        let mut sim = Simulator::new(task);
        let mut space = ActionSpace::new(&sim);
        let coder = KeyCoder::new(task);
        let mut reached = Reached {
            states: vec![task.init.clone().into()],
            index: FxHashMap::default(),
        };
        reached.index.insert(coder.key(&task.init), 0);
        // choices[s]: the legal actions of state s; outcomes in one array.
        let mut choices: Vec<std::ops::Range<u32>> = Vec::new();
        let mut all_choices: Vec<Choice> = Vec::new();
        // (next state, probability, the outcome's own reward)
        let mut outcomes: Vec<(u32, f64, f64)> = Vec::new();
        let mut act = task.noop();
        let mut r = rng(0);
        let mut s = 0usize;
        while s < reached.states.len() {
            let state = reached.states[s].clone();
            let start = all_choices.len() as u32;
            let terminal = task
                .terminate_when
                .as_ref()
                .is_some_and(|t| sim.evaluate(&t.ops, &state) != 0.0);
            if !terminal {
                let legal = space.legal(&mut sim, &coder, &state);
                for &a in legal.iter() {
                    space.write(a, &mut act);
                    let o_start = outcomes.len() as u32;
                    // The reward the action earns whatever comes; with
                    // enumeration each outcome carries its own.
                    let reward = if factored {
                        let reward = sim.step(&state, &act, &mut r)?;
                        let p = sim
                            .next_state_probabilities(&state, &act)
                            .expect("exact form was checked");
                        for_each_product(&p, limits, &mut |next, prob| {
                            outcomes.push((reached.id(&coder, next, limits)?, prob, 0.0));
                            if outcomes.len() > limits.max_transitions {
                                return Err(PlanError::TooLarge(format!(
                                    "more than {} transitions",
                                    limits.max_transitions
                                )));
                            }
                            Ok(())
                        })?;
                        reward
                    } else {
                        let paths = 1usize << limits.max_uncertain.min(40);
                        let outs = sim.outcomes(&state, &act, paths).ok_or_else(|| {
                            PlanError::TooLarge(format!(
                                "a step has more than {paths} outcomes, or draws from a continuous distribution"
                            ))
                        })?;
                        for o in outs {
                            outcomes.push((reached.id(&coder, &o.next, limits)?, o.prob, o.reward));
                        }
                        0.0
                    };
                    if outcomes.len() > limits.max_transitions {
                        return Err(PlanError::TooLarge(format!(
                            "more than {} transitions",
                            limits.max_transitions
                        )));
                    }
                    all_choices.push(Choice {
                        action: a,
                        reward,
                        outcomes: o_start..outcomes.len() as u32,
                    });
                }
            }
            choices.push(start..all_choices.len() as u32);
            s += 1;
        }
        let n = reached.states.len();
        let g = task.discount;
        let mut values = vec![vec![0.0; n]];
        let mut policy = Vec::with_capacity(horizon as usize);
        for t in 1..=horizon as usize {
            let prev = &values[t - 1];
            let mut v = vec![0.0; n];
            let mut pi = vec![super::actions::NOOP; n];
            for s in 0..n {
                let mut best = f64::NEG_INFINITY;
                for c in &all_choices[choices[s].start as usize..choices[s].end as usize] {
                    let future: f64 = outcomes[c.outcomes.start as usize..c.outcomes.end as usize]
                        .iter()
                        .map(|&(s2, p, r)| p * (r + g * prev[s2 as usize]))
                        .sum();
                    let q = c.reward + future;
                    // Ties keep the earlier action (noop first).
                    if q > best + 1e-9 {
                        best = q;
                        pi[s] = c.action;
                    }
                }
                v[s] = if best.is_finite() { best } else { 0.0 };
            }
            values.push(v);
            policy.push(pi);
        }
        Ok(ValueIteration {
            optimum: Optimum {
                coder,
                index: reached.index,
                horizon,
                values,
                init: 0,
                factored,
                discount: g,
                limits: limits.clone(),
                terminate: task.terminate_when.clone(),
            },
            space,
            policy,
            states: n,
            transitions: outcomes.len(),
        })
    }

    /// The optimal expected return from the initial state with `steps` to
    /// go (at most the horizon).
    pub fn initial_value(&self, steps: u32) -> f64 {
        self.optimum.initial_value(steps)
    }

    /// The optimal expected return from `state`, if it is reachable.
    pub fn value(&self, state: &[f64], steps: u32) -> Option<f64> {
        self.optimum.value(state, steps)
    }

    /// The optimal values alone, without the policy.
    pub fn into_optimum(self) -> Optimum {
        self.optimum
    }
}

impl Optimum {
    /// The optimal expected return from the initial state with `steps` to
    /// go (at most the horizon).
    pub fn initial_value(&self, steps: u32) -> f64 {
        self.values[steps.min(self.horizon) as usize][self.init as usize]
    }

    /// The optimal expected return from `state`, if it is reachable.
    pub fn value(&self, state: &[f64], steps: u32) -> Option<f64> {
        let s = *self.index.get(&self.coder.key(state))?;
        Some(self.values[steps.min(self.horizon) as usize][s as usize])
    }

    /// What taking `actions` in `state` with `steps` to go loses against
    /// the optimal policy: V*(state) − Q*(state, actions); `None` where
    /// [`Optimum::q_value`] is.
    pub fn loss(
        &self,
        sim: &mut Simulator,
        state: &[f64],
        actions: &[f64],
        steps: u32,
    ) -> Option<f64> {
        Some(self.value(state, steps)? - self.q_value(sim, state, actions, steps)?)
    }

    /// The optimal expected return from `state` with `steps` to go when
    /// `actions` are taken first and the optimal policy after:
    /// Q*(state, actions). `None` when the state or one of its successors
    /// was not reached from the initial state, or the step has more
    /// outcomes than the limits allow. The actions are not checked for
    /// legality.
    pub fn q_value(
        &self,
        sim: &mut Simulator,
        state: &[f64],
        actions: &[f64],
        steps: u32,
    ) -> Option<f64> {
        let t = steps.min(self.horizon) as usize;
        self.index.get(&self.coder.key(state))?;
        if t == 0
            || self
                .terminate
                .as_ref()
                .is_some_and(|c| sim.evaluate(&c.ops, state) != 0.0)
        {
            return Some(0.0);
        }
        let prev = &self.values[t - 1];
        let value_of = |next: &[f64]| -> Option<f64> {
            let s = *self.index.get(&self.coder.key(next))?;
            Some(prev[s as usize])
        };
        let g = self.discount;
        if self.factored {
            let reward = sim.step(state, actions, &mut rng(0)).ok()?;
            let p = sim.next_state_probabilities(state, actions)?;
            let mut future = 0.0;
            let mut missing = false;
            for_each_product(&p, &self.limits, &mut |next, prob| {
                match value_of(next) {
                    Some(v) => future += prob * v,
                    None => missing = true,
                }
                Ok(())
            })
            .ok()?;
            (!missing).then_some(reward + g * future)
        } else {
            let paths = 1usize << self.limits.max_uncertain.min(40);
            let outs = sim.outcomes(state, actions, paths)?;
            let mut q = 0.0;
            for o in outs {
                q += o.prob * (o.reward + g * value_of(&o.next)?);
            }
            Some(q)
        }
    }
}

impl Policy for ValueIteration {
    fn name(&self) -> &str {
        "vi"
    }

    fn act(
        &mut self,
        _sim: &mut Simulator,
        state: &[f64],
        steps_left: u64,
        _rng: &mut SimRng,
        out: &mut [f64],
    ) {
        let o = &self.optimum;
        let t = steps_left.min(o.horizon as u64) as usize;
        let a = match o.index.get(&o.coder.key(state)) {
            Some(&s) if t > 0 => self.policy[t - 1][s as usize],
            Some(_) => super::actions::NOOP,
            None => {
                tracing::warn!("value iteration: a state it did not reach; choosing noop");
                super::actions::NOOP
            }
        };
        self.space.write(a, out);
    }
}

impl ValueIteration {
    /// The solution's size and the initial state's value.
    pub fn report(&self) -> crate::report::ViReport {
        crate::report::ViReport {
            states: self.states,
            transitions: self.transitions,
            horizon: self.optimum.horizon as u64,
            initial_value: self.initial_value(self.optimum.horizon),
        }
    }
}

/// Each round's regret against the exact optimum: the sum over its steps of
/// V*(s) − Q*(s, a) for the actions taken. Its mean estimates optimum −
/// expected return; the difference of the two is a sum of zero-mean terms
/// (each step's outcome against its expectation), so the regret is free of
/// the outcomes' noise and needs far fewer rounds to tell planners apart.
pub struct Regret<'a> {
    vi: Optimum,
    sim: Simulator<'a>,
    horizon: u64,
    per_round: Vec<f64>,
    /// Steps in states (or with successors) value iteration did not reach.
    pub not_valued: u64,
}

impl<'a> Regret<'a> {
    pub fn new(task: &'a GroundTask, vi: ValueIteration) -> Regret<'a> {
        Regret {
            vi: vi.into_optimum(),
            sim: Simulator::new(task),
            horizon: task.horizon.unwrap_or(0),
            per_round: Vec::new(),
            not_valued: 0,
        }
    }

    /// Adds one step of a run (see [`relplan_task::sim::run::run_traced`]).
    pub fn record(&mut self, step: &relplan_task::sim::run::Step) {
        if self.per_round.len() <= step.round {
            self.per_round.resize(step.round + 1, 0.0);
        }
        let left = self.horizon.saturating_sub(step.step).min(u32::MAX as u64) as u32;
        match self.vi.loss(&mut self.sim, step.state, step.actions, left) {
            Some(l) => self.per_round[step.round] += l,
            None => self.not_valued += 1,
        }
    }

    /// The optimal expected return from the initial state.
    pub fn optimum(&self) -> f64 {
        self.vi
            .initial_value(self.horizon.min(u32::MAX as u64) as u32)
    }

    pub fn per_round(&self) -> &[f64] {
        &self.per_round
    }

    /// Mean, standard deviation and standard error over the rounds.
    pub fn summary(&self) -> (f64, f64, f64) {
        relplan_task::stats::summary(&self.per_round)
    }

    /// The regret over the rounds so far.
    pub fn report(&self) -> crate::report::RegretReport {
        let (mean, sd, se) = self.summary();
        crate::report::RegretReport {
            optimum: self.optimum(),
            mean,
            sd,
            se,
            per_round: self.per_round.clone(),
            steps_not_valued: self.not_valued,
        }
    }
}
