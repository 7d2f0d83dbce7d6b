//! Planning on a model given step by step ([`StepModel`]): states are
//! numbered as the model reaches them, and each (state, action) step has a
//! reward and outcomes. The learning agent's learned rules are such a model
//! (`relplan_learn::rl`), planned on from the agent's state over a horizon
//! by finite-horizon value iteration ([`plan`]), UCT ([`uct`], THTS on the
//! model) or a search in its most-likely determinization ([`determinized`]).
//!
//! A step's reward may get a bonus from the caller (R-MAX's optimism for
//! what the agent does not know), from what the model says covers the step
//! ([`Step::cover`]); doing nothing is action `None`, the first choice
//! everywhere.
//!
//! Invariant: plans are functions of the model and the arguments (UCT of
//! the generator too); a model caches its steps, so asking for one twice
//! gives the same step.

use crate::thts::{Backup, Config, Initializer, Recommendation, Search, SearchModel};
use crate::StateKey;
use relplan_task::sim::SimRng;
use rustc_hash::{FxHashMap, FxHashSet};
use std::rc::Rc;

/// One step of a model: what covers it (for the caller's bonus), its
/// expected reward and its outcomes (probability, next state). A step the
/// world refused is doing nothing, and earns no bonus.
#[derive(Clone, Debug)]
pub struct Step<C> {
    pub cover: C,
    pub reward: f64,
    pub outcomes: Vec<(f64, u32)>,
    pub refused: bool,
}

impl<C> Step<C> {
    /// The step's reward with the bonus `bonus` gives what covers it.
    pub fn with_bonus(
        &self,
        a: Option<usize>,
        first: bool,
        bonus: &dyn Fn(&C, usize, bool) -> f64,
    ) -> f64 {
        match a {
            Some(a) if !self.refused => self.reward + bonus(&self.cover, a, first),
            _ => self.reward,
        }
    }
}

/// A model given step by step.
pub trait StepModel {
    /// What covers a step (the learned rules that give it).
    type Cover;
    /// Why a state or step could not be had (too many states).
    type Error: std::fmt::Display;
    /// The actions besides doing nothing: `Some(0)` to `Some(n - 1)`.
    fn num_actions(&self) -> usize;
    /// The number of `state`, made if new.
    fn id(&mut self, state: &[f64]) -> Result<u32, Self::Error>;
    fn state(&self, s: u32) -> &[f64];
    /// The state's key, equal for equal states.
    fn key(&self, state: &[f64]) -> StateKey;
    /// The step of `a` from state `s`, made once.
    fn step(&mut self, s: u32, a: Option<usize>) -> Result<&Step<Self::Cover>, Self::Error>;
    /// Whether the episode has ended in `s`: only one step of doing
    /// nothing counts there.
    fn ended(&mut self, s: u32) -> Result<bool, Self::Error>;
    /// The actions the world refused in `s`: never planned first from it.
    fn refused_in(&self, s: u32) -> Vec<usize>;
    /// Whether plans end with a step of doing nothing past the horizon.
    fn settles(&self) -> bool;
    /// The most states the model may reach.
    fn max_states(&self) -> usize;
    fn set_max_states(&mut self, n: usize);
}

/// How much less a reward a step later counts when plans of the same
/// value are compared, in [`plan`].
pub const EARLIER: f64 = 1e-6;

/// A planning answer: the best first action (None: doing nothing is best),
/// its value and that of doing nothing first.
#[derive(Clone, Debug, PartialEq)]
pub struct Choice {
    pub first: Option<usize>,
    pub value: f64,
    pub nothing: f64,
    /// The best first action that is not doing nothing, with its value
    /// (value iteration only; UCT leaves it out).
    pub acting: Option<(usize, f64)>,
    /// The value of doing nothing at every step of the horizon.
    pub idle: f64,
}

/// `disc[t]` = γ^t for `steps` steps, and `tail[t]` = Σ_{k ≥ t} disc\[k\]
/// (one longer, ending in 0).
pub fn discounts(steps: usize, discount: f64) -> (Vec<f64>, Vec<f64>) {
    let mut disc = vec![1.0; steps];
    for t in 1..steps {
        disc[t] = disc[t - 1] * discount;
    }
    let mut tail = vec![0.0; steps + 1];
    for t in (0..steps).rev() {
        tail[t] = tail[t + 1] + disc[t];
    }
    (disc, tail)
}

/// Doing nothing from state `s` at depth `d` to depth `disc.len()`, added
/// to `v` (`disc[t]` = γ^t, `tail[t]` = Σ_{k ≥ t} disc\[k\]): step by step
/// until the state stays as it is (a goal marker may change once) or the
/// episode has ended.
pub fn stop_value<M: StepModel>(
    m: &mut M,
    mut s: u32,
    d: usize,
    mut v: f64,
    (disc, tail): (&[f64], &[f64]),
) -> Result<f64, M::Error> {
    for t in d..disc.len() {
        let ended = m.ended(s)?;
        let st = m.step(s, None)?;
        let j = st.outcomes.first().map_or(s, |o| o.1);
        if j == s {
            return Ok(v + tail[t] * st.reward);
        }
        v += disc[t] * st.reward;
        if ended {
            break;
        }
        s = j;
    }
    Ok(v)
}

/// The best first action from `s0` over `horizon` steps (γ = `discount`),
/// never `forbidden` (or refused) first; `bonus(cover, action, first)` is
/// the extra reward of a step. `Err` when the states reached are too many.
///
/// Of plans worth the same, the one whose rewards come sooner is chosen:
/// each state's best action is picked by its value under γ·(1 −
/// [`EARLIER`]), and valued under γ. Without this, doing nothing first ties
/// with acting whenever the horizon leaves room to act later (γ = 1 and
/// every step costs the same), and a caller that reads an empty plan as
/// "doing nothing is best" stops short of rewards its own values promise.
pub fn plan<M: StepModel>(
    m: &mut M,
    s0: &[f64],
    horizon: usize,
    discount: f64,
    forbidden: &[usize],
    bonus: &dyn Fn(&M::Cover, usize, bool) -> f64,
) -> Result<Choice, M::Error> {
    let n_actions = m.num_actions();
    let root = m.id(s0)?;
    let refused = m.refused_in(root);
    // Layers of states by depth, then values backwards; with `settle`,
    // the states after the horizon's last step too.
    let settle = m.settles();
    let mut layers: Vec<Vec<u32>> = vec![vec![root]];
    let mut seen: FxHashMap<(u32, usize), ()> = FxHashMap::default();
    for d in 0..(horizon + settle as usize).saturating_sub(1) {
        let mut next: Vec<u32> = Vec::new();
        for i in 0..layers[d].len() {
            let s = layers[d][i];
            if m.ended(s)? {
                continue;
            }
            for a in std::iter::once(None).chain((0..n_actions).map(Some)) {
                for &(_, j) in &m.step(s, a)?.outcomes {
                    if seen.insert((j, d + 1), ()).is_none() {
                        next.push(j);
                    }
                }
            }
        }
        layers.push(next);
    }
    // By state, with horizon - d steps to go: (the value under
    // γ·(1 − EARLIER), which picks the action; its value under γ).
    let early = discount * (1.0 - EARLIER);
    let mut after: FxHashMap<u32, (f64, f64)> = FxHashMap::default();
    if settle && horizon > 0 {
        // The value of a state past the horizon: one step of doing
        // nothing there.
        for i in 0..layers[horizon].len() {
            let s = layers[horizon][i];
            let r = m.step(s, None)?.reward;
            after.insert(s, (r, r));
        }
    }
    let mut root_q: Vec<(Option<usize>, f64, f64)> = Vec::new();
    for d in (0..layers.len().min(horizon.max(1))).rev() {
        let mut now: FxHashMap<u32, (f64, f64)> = FxHashMap::default();
        for i in 0..layers[d].len() {
            let s = layers[d][i];
            if m.ended(s)? {
                let r = m.step(s, None)?.reward;
                if d == 0 {
                    root_q.push((None, r, r));
                }
                now.insert(s, (r, r));
                continue;
            }
            let mut best = (f64::NEG_INFINITY, f64::NEG_INFINITY);
            for a in std::iter::once(None).chain((0..n_actions).map(Some)) {
                let st = m.step(s, a)?;
                let (mut fe, mut fx) = (0.0, 0.0);
                if d + 1 < horizon || settle {
                    for &(p, j) in &st.outcomes {
                        let (e, x) = after.get(&j).copied().unwrap_or((0.0, 0.0));
                        fe += p * e;
                        fx += p * x;
                    }
                }
                let r = st.with_bonus(a, d == 0, bonus);
                let q = (r + early * fe, r + discount * fx);
                if d == 0 {
                    root_q.push((a, q.0, q.1));
                }
                if d == 0 && a.is_some_and(|a| forbidden.contains(&a) || refused.contains(&a)) {
                    continue;
                }
                if q.0 > best.0 {
                    best = q;
                }
            }
            now.insert(s, best);
        }
        after = now;
    }
    if tracing::enabled!(tracing::Level::TRACE) {
        for &(a, e, x) in &root_q {
            tracing::trace!("vi: first {a:?}: {x:.9} (picked by {e:.9})");
        }
    }
    let (_, mut best, nothing) = root_q.first().copied().unwrap_or((None, 0.0, 0.0));
    let (disc, tail) = discounts(horizon + settle as usize, discount);
    let idle = stop_value(m, root, 0, 0.0, (&disc, &tail))?;
    let mut choice = Choice {
        first: None,
        value: nothing,
        nothing,
        acting: None,
        idle,
    };
    let mut acting = f64::NEG_INFINITY;
    for &(a, e, x) in &root_q[1..] {
        let a = a.expect("actions after doing nothing");
        if forbidden.contains(&a) || refused.contains(&a) {
            continue;
        }
        if e > acting {
            acting = e;
            choice.acting = Some((a, x));
        }
        // Sooner by at least EARLIER's share of a reward of 10⁻³.
        if e > best + 1e-9 {
            best = e;
            choice.value = x;
            choice.first = Some(a);
        }
    }
    Ok(choice)
}

/// A plan of at most `horizon` steps (γ = `discount`) in the most-likely
/// determinization of the model, where every step takes its most probable
/// outcome (the first of equals) and a plan stops at any step to do nothing
/// for the rest, as PRADA's sequences do. Never plans a `forbidden` action.
///
/// A greedy best-first search: states with fewer of the `goal` literals
/// (state fluent, value) unmet first, shallower first among equals
/// (breadth-first without a goal), each state once. It returns the first
/// plan found that beats doing nothing from `s0`; `None` when there is none
/// within the horizon, or when the states the search reaches pass the
/// model's bound first. Only the states it reaches count: an action's less
/// likely outcomes, which the search never follows, are kept in the model
/// (up to 50 times its bound, as for UCT) but do not use up the bound.
///
/// The plan is a candidate only: its value here is that of a world in which
/// nothing unlikely happens, so the caller judges it on the stochastic
/// model.
pub fn determinized<M: StepModel>(
    m: &mut M,
    s0: &[f64],
    horizon: usize,
    discount: f64,
    forbidden: &[usize],
    goal: Option<&[(usize, bool)]>,
    bonus: &dyn Fn(&M::Cover, usize, bool) -> f64,
) -> Result<Option<Vec<usize>>, M::Error> {
    let cap = m.max_states();
    m.set_max_states(cap.saturating_mul(50));
    let result = (|| {
        use std::cmp::Reverse;
        use std::collections::BinaryHeap;
        let n_actions = m.num_actions();
        // The horizon, and one step of doing nothing after it with
        // `settle`.
        let (disc, tail) = discounts(horizon + m.settles() as usize, discount);
        let dt = (disc.as_slice(), tail.as_slice());
        let unmet = |m: &M, s: u32| -> usize {
            goal.map_or(0, |g| {
                let st = m.state(s);
                g.iter().filter(|&&(v, x)| (st[v] >= 0.5) != x).count()
            })
        };
        let root = m.id(s0)?;
        let nothing = stop_value(m, root, 0, 0.0, dt)?;
        // Nodes: (state, parent node, action, value so far); the queue
        // holds (goal literals unmet, depth, node).
        let mut nodes: Vec<(u32, u32, u32, f64)> = vec![(root, 0, 0, 0.0)];
        let mut seen: FxHashSet<u32> = FxHashSet::default();
        seen.insert(root);
        let mut open = BinaryHeap::new();
        open.push(Reverse((unmet(m, root), 0usize, 0u32)));
        let mut found: Option<usize> = None;
        'search: while let Some(Reverse((_, d, n))) = open.pop() {
            let (s, _, _, v) = nodes[n as usize];
            if d > 0 {
                let Ok(x) = stop_value(m, s, d, v, dt) else {
                    break 'search;
                };
                if x > nothing + 1e-9 {
                    found = Some(n as usize);
                    break 'search;
                }
            }
            if d == horizon {
                continue;
            }
            match m.ended(s) {
                Ok(true) => continue, // the goal: doing nothing is all that counts
                Ok(false) => {}
                Err(_) => break 'search,
            }
            for a in 0..n_actions {
                if forbidden.contains(&a) {
                    continue;
                }
                let Ok(st) = m.step(s, Some(a)) else {
                    break 'search;
                };
                let Some(&(_, j)) = st
                    .outcomes
                    .iter()
                    .reduce(|x, y| if y.0 > x.0 { y } else { x })
                else {
                    continue;
                };
                let w = v + disc[d] * st.with_bonus(Some(a), d == 0, bonus);
                if !seen.insert(j) {
                    continue;
                }
                if seen.len() > cap {
                    tracing::debug!("the determinized search passed {cap} states");
                    break 'search;
                }
                nodes.push((j, n, a as u32, w));
                let h = unmet(m, j);
                open.push(Reverse((h, d + 1, nodes.len() as u32 - 1)));
            }
        }
        let Some(mut n) = found else {
            return Ok(None);
        };
        let mut plan = Vec::new();
        while n != 0 {
            let (_, parent, a, _) = nodes[n];
            plan.push(a as usize);
            n = parent as usize;
        }
        plan.reverse();
        Ok(Some(plan))
    })();
    m.set_max_states(cap);
    result
}

/// A [`StepModel`] as THTS's [`SearchModel`], over `horizon` steps: action
/// id 0 is doing nothing and `a + 1` is action `a`; at the root, forbidden
/// and refused actions are left out; a state where the episode has ended
/// (or, with `settle`, a state past the horizon) is worth one step of
/// doing nothing. The model's first error is kept, and the search stops.
struct Searched<'a, M: StepModel> {
    m: &'a mut M,
    horizon: u32,
    discount: f64,
    root_actions: Rc<[u32]>,
    all_actions: Rc<[u32]>,
    bonus: &'a dyn Fn(&M::Cover, usize, bool) -> f64,
    error: Option<M::Error>,
}

/// The search stopped because the model failed (the failure is kept).
#[derive(Debug)]
struct ModelFailed;

impl std::fmt::Display for ModelFailed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("the model could not give a step")
    }
}

impl<M: StepModel> Searched<'_, M> {
    fn fail<T>(&mut self, e: M::Error) -> Result<T, ModelFailed> {
        if self.error.is_none() {
            self.error = Some(e);
        }
        Err(ModelFailed)
    }

    /// One step of `a` (an id) from `state`: its reward with the bonus and
    /// its outcomes.
    fn take(
        &mut self,
        state: &[f64],
        a: u32,
        steps: u32,
    ) -> Result<(f64, Vec<(f64, u32)>), ModelFailed> {
        let s = match self.m.id(state) {
            Ok(s) => s,
            Err(e) => return self.fail(e),
        };
        let action = (a as usize).checked_sub(1);
        let first = steps == self.horizon;
        let bonus = self.bonus;
        match self.m.step(s, action) {
            Ok(st) => Ok((st.with_bonus(action, first, bonus), st.outcomes.clone())),
            Err(e) => self.fail(e),
        }
    }
}

impl<M: StepModel> SearchModel for Searched<'_, M> {
    type Error = ModelFailed;

    fn discount(&self) -> f64 {
        self.discount
    }

    fn probabilities(&self) -> crate::thts::Probabilities {
        crate::thts::Probabilities::Enumerated
    }

    fn deterministic_reward(&self) -> bool {
        // One step to go is not the end when plans settle.
        false
    }

    fn key(&self, state: &[f64]) -> StateKey {
        self.m.key(state)
    }

    fn key_with(&self, state: &[f64], steps: u32) -> StateKey {
        let mut k = self.m.key(state).into_vec();
        k.push(steps as u64);
        k.into_boxed_slice()
    }

    fn leaf(&mut self, state: &[f64], steps: u32) -> Option<f64> {
        let past = steps == 0;
        if !past && steps == self.horizon {
            return None;
        }
        let s = self.m.id(state).ok()?;
        let ended = !past && self.m.ended(s).ok()?;
        if past && !self.m.settles() {
            return Some(0.0);
        }
        if past || ended {
            return self.m.step(s, None).ok().map(|st| st.reward);
        }
        None
    }

    fn legal(&mut self, _state: &[f64], steps: u32) -> Rc<[u32]> {
        if steps == self.horizon {
            self.root_actions.clone()
        } else {
            self.all_actions.clone()
        }
    }

    fn step(
        &mut self,
        state: &[f64],
        a: u32,
        steps: u32,
        rng: &mut SimRng,
        next: &mut Vec<f64>,
    ) -> Result<f64, ModelFailed> {
        use rand::RngExt;
        let (r, outcomes) = self.take(state, a, steps)?;
        let mut x = rng.random::<f64>();
        let mut j = outcomes.last().map(|o| o.1);
        for &(p, k) in &outcomes {
            if x < p {
                j = Some(k);
                break;
            }
            x -= p;
        }
        next.clear();
        match j {
            Some(j) => next.extend_from_slice(self.m.state(j)),
            None => next.extend_from_slice(state),
        }
        Ok(r)
    }

    fn step_most_likely(
        &mut self,
        state: &[f64],
        a: u32,
        steps: u32,
        next: &mut Vec<f64>,
    ) -> Result<f64, ModelFailed> {
        let (r, outcomes) = self.take(state, a, steps)?;
        let j = outcomes
            .iter()
            .copied()
            .reduce(|x, y| if y.0 > x.0 { y } else { x });
        next.clear();
        match j {
            Some((_, j)) => next.extend_from_slice(self.m.state(j)),
            None => next.extend_from_slice(state),
        }
        Ok(r)
    }

    fn outcome_distribution(&mut self, state: &[f64], a: u32) -> Vec<(StateKey, f64)> {
        let Ok((_, outcomes)) = self.take(state, a, 0) else {
            return Vec::new();
        };
        let mut dist: Vec<(StateKey, f64)> = Vec::new();
        for (p, j) in outcomes {
            let key = self.m.key(self.m.state(j));
            match dist.iter_mut().find(|(k, _)| *k == key) {
                Some(e) => e.1 += p,
                None => dist.push((key, p)),
            }
        }
        dist
    }
}

/// UCT on the model: THTS with Monte-Carlo backups, no heuristic
/// (every action tried once first), the most visited first action, over
/// `iterations` trials of `horizon` steps from `s0`; its first action when
/// it is worth more than doing nothing. The model may reach 50 times its
/// bound of states meanwhile.
#[allow(clippy::too_many_arguments)]
pub fn uct<M: StepModel>(
    m: &mut M,
    s0: &[f64],
    horizon: usize,
    discount: f64,
    forbidden: &[usize],
    bonus: &dyn Fn(&M::Cover, usize, bool) -> f64,
    iterations: usize,
    rng: &mut SimRng,
) -> Result<Choice, M::Error> {
    let cap = m.max_states();
    m.set_max_states(cap.saturating_mul(50));
    let result = (|| {
        let root = m.id(s0)?;
        let refused = m.refused_in(root);
        let n = m.num_actions() as u32;
        let all: Rc<[u32]> = (0..=n).collect();
        let at_root: Rc<[u32]> = (0..=n)
            .filter(|&i| {
                i == 0 || {
                    let a = i as usize - 1;
                    !forbidden.contains(&a) && !refused.contains(&a)
                }
            })
            .collect();
        let cfg = Config {
            backup: Backup::MonteCarlo,
            init: Initializer::None,
            recommend: Recommendation::MostVisited,
            max_visit_ratio: 0,
            iterations: Some(iterations.max(1) as u64),
            time_per_decision: None,
            reward_locks: false,
            ..Config::default()
        };
        let mut search = Search::new(cfg, discount);
        let horizon = horizon.max(1) as u32;
        let mut model = Searched {
            m: &mut *m,
            horizon,
            discount,
            root_actions: at_root,
            all_actions: all,
            bonus,
            error: None,
        };
        let best = search.decide(&mut model, s0, horizon as u64, rng);
        if let Some(e) = model.error.take() {
            return Err(e);
        }
        let kids = search.root_children();
        let value_of = |id: u32| {
            kids.iter()
                .find(|k| k.0 == id)
                .map_or(f64::NEG_INFINITY, |k| k.2)
        };
        let (value, nothing) = (value_of(best), value_of(0));
        let settle = m.settles() as usize;
        let (disc, tail) = discounts(horizon as usize + settle, discount);
        let idle = stop_value(m, root, 0, 0.0, (&disc, &tail))?;
        // A plan must be worth more than doing nothing: when no trial found
        // anything better, there is none.
        Ok(Choice {
            first: (best as usize)
                .checked_sub(1)
                .filter(|_| value > nothing + 1e-9),
            value,
            nothing,
            acting: None,
            idle,
        })
    })();
    m.set_max_states(cap);
    result
}
