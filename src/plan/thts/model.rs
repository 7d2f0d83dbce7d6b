//! What THTS searches: a [`SearchModel`], which the grounded task's
//! simulator implements ([`TaskModel`]) and so do the learning agent's
//! rules (`relplan_learn::rl`). The search knows states as value vectors
//! and actions as small ids (noop first); the model says which actions are
//! legal, samples steps, and gives what the search's ingredients need
//! (exact outcome probabilities for partial Bellman backups, the
//! most-likely determinization for IDS, reward locks).

use crate::actions::{ActionSpace, NOOP};
use crate::{KeyCoder, StateKey};
use relplan_task::ground::Code;
use relplan_task::sim::{SimError, SimRng, Simulator};
use rustc_hash::FxHashMap;
use std::rc::Rc;

/// How a model gives the probability of a step's outcome, for partial
/// Bellman backups.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Probabilities {
    /// The next state's distribution factors into one Bernoulli per
    /// fluent ([`SearchModel::next_probabilities`]).
    Factored,
    /// The step's outcomes are enumerated whole
    /// ([`SearchModel::outcome_distribution`]).
    Enumerated,
    /// They cannot be had: backups are Monte-Carlo.
    None,
}

/// A model THTS can search.
pub trait SearchModel {
    /// Why a step could not be taken (a search that meets one stops).
    type Error: std::fmt::Display;
    /// The discount of a step.
    fn discount(&self) -> f64;
    /// How outcome probabilities can be had.
    fn probabilities(&self) -> Probabilities;
    /// Whether a step's reward is a function of the state and action
    /// alone (then a node with one step to go is valued exactly).
    fn deterministic_reward(&self) -> bool;
    /// The state's key (hashable, equal for equal states).
    fn key(&self, state: &[f64]) -> StateKey;
    /// The key of `state` with `steps` to go.
    fn key_with(&self, state: &[f64], steps: u32) -> StateKey;
    /// The value of a node that needs no search: `Some(0)` at the horizon
    /// or in a terminal state for a task; what the model says otherwise.
    fn leaf(&mut self, state: &[f64], steps: u32) -> Option<f64>;
    /// The reward the state is locked into, if no reachable state changes
    /// it (`key` is `self.key(state)`).
    fn reward_lock(&mut self, _key: &[u64], _state: &[f64]) -> Option<f64> {
        None
    }
    /// The legal actions of `state` with `steps` to go, noop first.
    fn legal(&mut self, state: &[f64], steps: u32) -> Rc<[u32]>;
    /// The legal actions worth searching (PROST's reasonable actions).
    fn reasonable(&mut self, state: &[f64], steps: u32) -> Rc<[u32]> {
        self.legal(state, steps)
    }
    /// One sampled step of action `a` from `state` with `steps` to go:
    /// the reward, and the next state in `next`.
    fn step(
        &mut self,
        state: &[f64],
        a: u32,
        steps: u32,
        rng: &mut SimRng,
        next: &mut Vec<f64>,
    ) -> Result<f64, Self::Error>;
    /// The step of the most-likely determinization (IDS).
    fn step_most_likely(
        &mut self,
        state: &[f64],
        a: u32,
        steps: u32,
        next: &mut Vec<f64>,
    ) -> Result<f64, Self::Error>;
    /// Each next-state fluent's probability of being true
    /// ([`Probabilities::Factored`]).
    fn next_probabilities(&mut self, _state: &[f64], _a: u32) -> Option<Vec<f64>> {
        None
    }
    /// The step's whole outcome distribution by next state's key; empty
    /// when it has too many outcomes ([`Probabilities::Enumerated`]).
    fn outcome_distribution(&mut self, _state: &[f64], _a: u32) -> Vec<(StateKey, f64)> {
        Vec::new()
    }
}

/// Paths (choice sequences) of one step that outcome enumeration follows
/// before giving up on exact probabilities for a chance node.
pub const ENUMERATION_LIMIT: usize = 1 << 12;

/// What THTS keeps about a grounded task between decisions: its action
/// space, and the caches of legality, reasonable actions and reward locks.
pub(crate) struct TaskParts {
    pub(crate) coder: KeyCoder,
    pub(crate) space: Option<ActionSpace>,
    pub(crate) act_buf: Vec<f64>,
    pub(crate) discount: f64,
    pub(crate) reward_det: bool,
    pub(crate) terminate: Option<Code>,
    pub(crate) probabilities: Probabilities,
    /// Whether inert actions can be recognised (exact outcome
    /// probabilities and a deterministic reward).
    pub(crate) prune: bool,
    pub(crate) locks: FxHashMap<StateKey, Option<f64>>,
    /// Per state, the legal actions left once inert ones are set aside.
    pub(crate) reasonable: FxHashMap<StateKey, Rc<[u32]>>,
    pub(crate) lock_checks: u64,
    pub(crate) lock_hits: u64,
}

/// A grounded task's simulator as a [`SearchModel`], for one decision.
pub(crate) struct TaskModel<'a, 't> {
    pub(crate) sim: &'a mut Simulator<'t>,
    pub(crate) parts: &'a mut TaskParts,
}

impl TaskModel<'_, '_> {
    fn load_action(&mut self, a: u32) {
        self.parts
            .space
            .as_ref()
            .expect("action space")
            .write(a, &mut self.parts.act_buf);
    }

    fn terminal(&mut self, state: &[f64]) -> bool {
        match &self.parts.terminate {
            Some(t) => self.sim.evaluate(&t.ops, state) != 0.0,
            None => false,
        }
    }
}

impl SearchModel for TaskModel<'_, '_> {
    type Error = SimError;

    fn discount(&self) -> f64 {
        self.parts.discount
    }

    fn probabilities(&self) -> Probabilities {
        self.parts.probabilities
    }

    fn deterministic_reward(&self) -> bool {
        self.parts.reward_det
    }

    fn key(&self, state: &[f64]) -> StateKey {
        self.parts.coder.key(state)
    }

    fn key_with(&self, state: &[f64], steps: u32) -> StateKey {
        self.parts.coder.key_with(state, steps as u64)
    }

    fn leaf(&mut self, state: &[f64], steps: u32) -> Option<f64> {
        (steps == 0 || self.terminal(state)).then_some(0.0)
    }

    fn reward_lock(&mut self, key: &[u64], state: &[f64]) -> Option<f64> {
        let p = &mut *self.parts;
        if let Some(&r) = p.locks.get(key) {
            return r;
        }
        p.lock_checks += 1;
        let r = self.sim.reward_lock(state);
        if r.is_some() {
            p.lock_hits += 1;
        }
        if p.locks.len() > 1 << 18 {
            p.locks.clear();
        }
        p.locks.insert(key.into(), r);
        r
    }

    fn legal(&mut self, state: &[f64], _steps: u32) -> Rc<[u32]> {
        let p = &mut *self.parts;
        p.space
            .as_mut()
            .expect("action space")
            .legal(self.sim, &p.coder, state)
    }

    /// PROST's reasonable actions, in their cheap and common case: a legal
    /// single action that changes nothing in `state` (no next-state
    /// probability, no reward: see [`Simulator::action_is_inert`]) does what
    /// noop does, so when noop is legal it is not searched. Sound only with
    /// exact outcome probabilities and a deterministic reward.
    fn reasonable(&mut self, state: &[f64], steps: u32) -> Rc<[u32]> {
        let legal = self.legal(state, steps);
        if !self.parts.prune || legal.len() <= 1 || legal[0] != NOOP {
            return legal;
        }
        let key = self.parts.coder.key(state);
        if let Some(r) = self.parts.reasonable.get(&key) {
            return r.clone();
        }
        let mut keep = Vec::with_capacity(legal.len());
        self.sim.begin_action_checks(state);
        for &a in legal.iter() {
            let set = self.parts.space.as_ref().expect("action space").set(a);
            if set.len() == 1 && self.sim.action_is_inert(set[0] as usize) {
                continue;
            }
            keep.push(a);
        }
        let keep: Rc<[u32]> = keep.into();
        if self.parts.reasonable.len() > 1 << 18 {
            self.parts.reasonable.clear();
        }
        self.parts.reasonable.insert(key, keep.clone());
        keep
    }

    fn step(
        &mut self,
        state: &[f64],
        a: u32,
        _steps: u32,
        rng: &mut SimRng,
        next: &mut Vec<f64>,
    ) -> Result<f64, SimError> {
        self.load_action(a);
        let r = self.sim.step(state, &self.parts.act_buf, rng)?;
        next.clear();
        next.extend_from_slice(&self.sim.next);
        Ok(r)
    }

    fn step_most_likely(
        &mut self,
        state: &[f64],
        a: u32,
        _steps: u32,
        next: &mut Vec<f64>,
    ) -> Result<f64, SimError> {
        self.load_action(a);
        let r = self.sim.step_most_likely(state, &self.parts.act_buf)?;
        next.clear();
        next.extend_from_slice(&self.sim.next);
        Ok(r)
    }

    fn next_probabilities(&mut self, state: &[f64], a: u32) -> Option<Vec<f64>> {
        self.load_action(a);
        let act = self.parts.act_buf.clone();
        self.sim.next_state_probabilities(state, &act)
    }

    fn outcome_distribution(&mut self, state: &[f64], a: u32) -> Vec<(StateKey, f64)> {
        self.load_action(a);
        let act = self.parts.act_buf.clone();
        let mut dist: Vec<(StateKey, f64)> = Vec::new();
        for o in self
            .sim
            .outcomes(state, &act, ENUMERATION_LIMIT)
            .unwrap_or_default()
        {
            let key = self.parts.coder.key(&o.next);
            match dist.iter_mut().find(|(k, _)| *k == key) {
                Some(e) => e.1 += o.prob,
                None => dist.push((key, o.prob)),
            }
        }
        dist
    }
}
