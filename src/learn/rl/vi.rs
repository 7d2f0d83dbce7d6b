//! Exact finite-horizon value iteration on learned NDR rules, from the
//! agent's current state: the agent's planner when the states the rules
//! reach within the horizon are few enough (PRADA otherwise).
//!
//! Transitions are the rules' own semantics (`ndr::semantics::transition`:
//! the unique covering rule's outcomes, noise as no change), with the goal
//! marker from the task's cpf (it belongs to the reward the agent is
//! given); rewards are the task's reward on each outcome, plus R_max for a
//! step whose covering rule (or default rule) the agent does not know.
//! Unlike PRADA's factored frontier, this keeps every correlation (a flat
//! tire and the car's position stay together), so a risky road is valued
//! as risky.
//!
//! Toward a subgoal ([`RuleVi::toward`]) the reward is instead 1 on the
//! step that reaches it, 0 once there and a small cost per step before.
//!
//! Invariant: transitions are cached per rule set (and subgoal); a new
//! rule set needs a new [`RuleVi`].

use super::excuse::{holds, Lit};
use super::RlError;
use super::Vocab;
use relplan_front::ndr::semantics::{covered_transition_pruned, NState, Part};
use relplan_front::ndr::RuleFile;
use relplan_plan::{KeyCoder, StateKey};
use relplan_task::ground::GroundTask;
use relplan_task::sim::belief::Frontier;
use rustc_hash::{FxHashMap, FxHashSet};

/// One step's cached model: the rules that give it
/// ([`relplan_front::ndr::semantics::parts`]; none for doing nothing), the
/// expected task reward, and the outcomes (probability, next state).
/// A step the world refused ([`RuleVi::refuse`]) is doing nothing, and
/// earns no bonus: the agent knows what it does.
struct Step {
    cover: Vec<Part>,
    reward: f64,
    outcomes: Vec<(f64, u32)>,
    refused: bool,
}

impl Step {
    /// The step's reward with the bonus `bonus` gives its rules.
    fn with_bonus(
        &self,
        a: Option<usize>,
        first: bool,
        bonus: &dyn Fn(&[Part], usize, bool) -> f64,
    ) -> f64 {
        match a {
            Some(a) if !self.refused => self.reward + bonus(&self.cover, a, first),
            _ => self.reward,
        }
    }
}

/// Per-object outcomes less likely than this are left out of the
/// transitions planned on ([`covered_transition_pruned`]).
pub const MIN_EACH_PROB: f64 = 1e-3;

/// How much less a reward a step later counts when plans of the same
/// value are compared, in [`RuleVi::plan`].
pub const EARLIER: f64 = 1e-6;

/// The agent's planning answer: the best first action (None: doing
/// nothing is best), its value and that of doing nothing first.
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

/// `disc[t]` = γ^t for `steps` steps, and `tail[t]` = Σ_{k ≥ t} disc[k]
/// (one longer, ending in 0).
fn discounts(steps: usize, discount: f64) -> (Vec<f64>, Vec<f64>) {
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

pub struct RuleVi<'t> {
    task: &'t GroundTask,
    rules: RuleFile,
    frontier: Frontier<'t>,
    coder: KeyCoder,
    states: Vec<Vec<f64>>,
    index: FxHashMap<StateKey, u32>,
    /// Per (state, action + 1; 0 is noop) the cached step.
    steps: FxHashMap<(u32, u32), Step>,
    goal: Option<usize>,
    /// Per state, its NDR state (for covering), built on demand.
    nstates: FxHashMap<u32, NState>,
    /// Plan to reach these literals instead of for the task's reward.
    subgoal: Option<Vec<Lit>>,
    pub max_states: usize,
    /// Value the states a plan ends in by one more step of doing nothing
    /// (see [`relplan_plan::prada::Params::settle`]): for when the episode
    /// goes on after the horizon.
    pub settle: bool,
    /// What the world refused: (state, action) pairs, each a step of doing
    /// nothing ([`RuleVi::refuse`]); never planned first.
    refusals: FxHashSet<(StateKey, u32)>,
    refusals_given: usize,
}

/// How many states value iteration on the rules reaches before it gives up,
/// unless told otherwise.
pub const DEFAULT_MAX_STATES: usize = 3_000;

/// The cost of a step toward a subgoal (shorter ways first).
pub const SUBGOAL_STEP_COST: f64 = 1e-3;

impl<'t> RuleVi<'t> {
    pub fn new(
        task: &'t GroundTask,
        rules: &RuleFile,
        goal: Option<usize>,
    ) -> Result<Self, RlError> {
        Ok(RuleVi {
            task,
            rules: rules.clone(),
            frontier: Frontier::new(task)?,
            coder: KeyCoder::new(task),
            states: Vec::new(),
            index: FxHashMap::default(),
            steps: FxHashMap::default(),
            goal,
            nstates: FxHashMap::default(),
            subgoal: None,
            max_states: DEFAULT_MAX_STATES,
            settle: false,
            refusals: FxHashSet::default(),
            refusals_given: 0,
        })
    }

    /// Value iteration toward the subgoal `lits` (see the module's doc).
    pub fn toward(
        task: &'t GroundTask,
        rules: &RuleFile,
        goal: Option<usize>,
        lits: Vec<Lit>,
    ) -> Result<Self, RlError> {
        let mut vi = RuleVi::new(task, rules, goal)?;
        vi.subgoal = Some(lits);
        Ok(vi)
    }

    /// The world refused action `a` in state `s` (its preconditions did
    /// not hold): planning takes it there as doing nothing, with no bonus,
    /// and never as the first step from `s`.
    pub fn refuse(&mut self, s: &[f64], a: usize) {
        self.refusals_given += 1;
        let k = self.coder.key(s);
        if let Some(&i) = self.index.get(&k) {
            self.steps.remove(&(i, a as u32 + 1));
        }
        self.refusals.insert((k, a as u32));
    }

    /// How many refusals [`RuleVi::refuse`] was given.
    pub fn refusals_given(&self) -> usize {
        self.refusals_given
    }

    fn refused(&self, s: u32, a: usize) -> bool {
        !self.refusals.is_empty()
            && self
                .refusals
                .contains(&(self.coder.key(&self.states[s as usize]), a as u32))
    }

    /// The actions refused in state `s`: never planned first from it.
    fn refused_in(&self, s: u32) -> Vec<usize> {
        (0..self.task.actions.len())
            .filter(|&a| self.refused(s, a))
            .collect()
    }

    /// How many states the model has reached so far.
    pub fn states_len(&self) -> usize {
        self.states.len()
    }

    fn id(&mut self, s: &[f64]) -> Result<u32, RlError> {
        let k = self.coder.key(s);
        if let Some(&i) = self.index.get(&k) {
            return Ok(i);
        }
        if self.states.len() >= self.max_states {
            return Err(RlError::TooManyStates(self.max_states));
        }
        let i = self.states.len() as u32;
        self.states.push(s.to_vec());
        self.index.insert(k, i);
        Ok(i)
    }

    fn step(&mut self, s: u32, a: Option<usize>, v: &Vocab) -> Result<(), RlError> {
        let (codec, atoms, objects, fluent_of) = (&v.codec, &v.atoms, &v.objects, &v.fluent_of);
        let key = (s, a.map_or(0, |a| a as u32 + 1));
        if self.steps.contains_key(&key) {
            return Ok(());
        }
        let state = self.states[s as usize].clone();
        self.nstates.entry(s).or_insert_with(|| {
            codec
                .literals(&state)
                .iter()
                .map(|l| crate::experience::literal_atom(l))
                .collect()
        });
        let ns = &self.nstates[&s];
        let mut act = self.task.noop();
        let refused = a.is_some_and(|a| self.refused(s, a));
        let (cover, outs) = match a {
            Some(_) if refused => (Vec::new(), vec![(1.0, ns.clone())]),
            Some(a) => {
                act[a] = 1.0;
                covered_transition_pruned(&self.rules, ns, &atoms[a], objects, MIN_EACH_PROB)
            }
            None => (Vec::new(), vec![(1.0, ns.clone())]),
        };
        let marker = match self.goal {
            Some(g) => Some((g, self.frontier.next_marginal(&state, &act, g)?)),
            None => None,
        };
        let mut reward = 0.0;
        let mut outcomes = Vec::with_capacity(outs.len());
        for (p, next) in outs {
            let mut s2 = state.clone();
            for (atom, &i) in fluent_of {
                s2[i] = next.contains(atom) as u8 as f64;
            }
            if let Some((g, x)) = marker {
                s2[g] = x;
            }
            reward += p * match &self.subgoal {
                Some(g) if holds(&state, g) => 0.0,
                Some(g) if holds(&s2, g) => 1.0,
                Some(_) => -SUBGOAL_STEP_COST,
                None => self.frontier.reward(&state, &act, &s2)?,
            };
            let j = self.id(&s2)?;
            outcomes.push((p, j));
        }
        self.steps.insert(
            key,
            Step {
                cover,
                reward,
                outcomes,
                refused,
            },
        );
        Ok(())
    }

    /// Whether plans end with a step of doing nothing past the horizon
    /// (`settle`; never toward a subgoal).
    fn settles(&self) -> bool {
        self.settle && self.subgoal.is_none()
    }

    /// Doing nothing from state `s` at depth `d` to depth `disc.len()`,
    /// added to `v` (`disc[t]` = γ^t, `tail[t]` = Σ_{k ≥ t} disc[k]):
    /// step by step until the state stays as it is (the goal marker may
    /// change once) or the episode has ended.
    fn stop_value(
        &mut self,
        mut s: u32,
        d: usize,
        mut v: f64,
        (disc, tail): (&[f64], &[f64]),
        vocab: &Vocab,
    ) -> Result<f64, RlError> {
        for t in d..disc.len() {
            let ended = self.ended(s, vocab)?;
            let st = &self.steps[&(s, 0)];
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

    /// Whether the episode has ended in state `s`: the task's goal marker
    /// is set, or is set next whatever happens (as the agent's episodes
    /// end). From such a state only one step of doing nothing counts (its
    /// reward reads the state: the goal's reward, a break's cost), and no
    /// bonus: an unknown rule tried after the goal would never be tried.
    /// Toward a subgoal nothing ends.
    fn ended(&mut self, s: u32, vocab: &Vocab) -> Result<bool, RlError> {
        let (Some(g), None) = (self.goal, &self.subgoal) else {
            return Ok(false);
        };
        // Also what the caller reads of a state that has ended.
        self.step(s, None, vocab)?;
        if self.states[s as usize][g] >= 0.5 {
            return Ok(true);
        }
        let st = &self.steps[&(s, 0)];
        Ok(st
            .outcomes
            .iter()
            .all(|&(_, j)| self.states[j as usize][g] >= 0.5))
    }

    /// The best first action from `s0` over `horizon` steps (γ =
    /// `discount`), never `forbidden` first; `bonus(parts, action)` is the
    /// extra reward of a step (R_max for what the agent does not know).
    /// `Err` when the states reached are too many.
    ///
    /// Of plans worth the same, the one whose rewards come sooner is
    /// chosen: each state's best action is picked by its value under
    /// γ·(1 − [`EARLIER`]), and valued under γ. Without this, doing
    /// nothing first ties with acting whenever the horizon leaves room to
    /// act later (γ = 1 and every step costs the same), and the caller,
    /// which reads an empty plan as "doing nothing is best", stops short
    /// of rewards its own values promise.
    pub fn plan(
        &mut self,
        s0: &[f64],
        horizon: usize,
        discount: f64,
        forbidden: &[usize],
        bonus: &dyn Fn(&[Part], usize, bool) -> f64,
        vocab: &Vocab,
    ) -> Result<Choice, RlError> {
        let n_actions = self.task.actions.len();
        let root = self.id(s0)?;
        let refused = self.refused_in(root);
        // Layers of states by depth, then values backwards; with `settle`,
        // the states after the horizon's last step too.
        let settle = self.settles();
        let mut layers: Vec<Vec<u32>> = vec![vec![root]];
        let mut seen: FxHashMap<(u32, usize), ()> = FxHashMap::default();
        for d in 0..(horizon + settle as usize).saturating_sub(1) {
            let mut next: Vec<u32> = Vec::new();
            for i in 0..layers[d].len() {
                let s = layers[d][i];
                if self.ended(s, vocab)? {
                    continue;
                }
                for a in std::iter::once(None).chain((0..n_actions).map(Some)) {
                    self.step(s, a, vocab)?;
                    let key = (s, a.map_or(0, |a| a as u32 + 1));
                    for &(_, j) in &self.steps[&key].outcomes {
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
                self.step(s, None, vocab)?;
                let r = self.steps[&(s, 0)].reward;
                after.insert(s, (r, r));
            }
        }
        let mut root_q: Vec<(Option<usize>, f64, f64)> = Vec::new();
        for d in (0..layers.len().min(horizon.max(1))).rev() {
            let mut now: FxHashMap<u32, (f64, f64)> = FxHashMap::default();
            for i in 0..layers[d].len() {
                let s = layers[d][i];
                if self.ended(s, vocab)? {
                    let r = self.steps[&(s, 0)].reward;
                    if d == 0 {
                        root_q.push((None, r, r));
                    }
                    now.insert(s, (r, r));
                    continue;
                }
                let mut best = (f64::NEG_INFINITY, f64::NEG_INFINITY);
                for a in std::iter::once(None).chain((0..n_actions).map(Some)) {
                    self.step(s, a, vocab)?;
                    let st = &self.steps[&(s, a.map_or(0, |a| a as u32 + 1))];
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
                let name = a.map_or("(nothing)", |a| self.task.actions[a].name.as_str());
                tracing::trace!("vi: first {name}: {x:.9} (picked by {e:.9})");
            }
        }
        let (_, mut best, nothing) = root_q.first().copied().unwrap_or((None, 0.0, 0.0));
        let (disc, tail) = discounts(horizon + settle as usize, discount);
        let idle = self.stop_value(root, 0, 0.0, (&disc, &tail), vocab)?;
        let mut choice = Choice {
            first: None,
            value: nothing,
            nothing,
            acting: None,
            idle,
        };
        let mut acting = f64::NEG_INFINITY;
        for &(a, e, x) in &root_q[1..] {
            let a = a.expect("actions after noop");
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

    /// A plan of at most `horizon` steps (γ = `discount`) in the
    /// most-likely-outcome determinization of the rules, where every step
    /// takes its most probable outcome (the first of equals) and a plan
    /// stops at any step to do nothing for the rest, as PRADA's sequences
    /// do. Never plans a `forbidden` action.
    ///
    /// A greedy best-first search: states with fewer of the `goal`
    /// literals unmet first, shallower first among equals (breadth-first
    /// without a goal), each state once. It returns the first plan found
    /// that beats doing nothing from `s0`; `None` when there is none within
    /// the horizon, or when the states the search reaches pass
    /// [`Self::max_states`] first. Only the states it reaches count: an
    /// action's less likely outcomes, which the search never follows, are
    /// kept in the model (up to `max_states` × 50, as for UCT) but do not
    /// use up the search's bound.
    ///
    /// The plan is a candidate only: its value here is that of a world in
    /// which nothing unlikely happens, so the caller judges it on the
    /// stochastic model. It is for when value iteration gives up and
    /// PRADA's random sequences miss a long way to the goal (five blocks).
    #[allow(clippy::too_many_arguments)]
    pub fn determinized(
        &mut self,
        s0: &[f64],
        horizon: usize,
        discount: f64,
        forbidden: &[usize],
        goal: Option<&[Lit]>,
        bonus: &dyn Fn(&[Part], usize, bool) -> f64,
        vocab: &Vocab,
    ) -> Result<Option<Vec<usize>>, RlError> {
        let cap = self.max_states;
        self.max_states = cap.saturating_mul(50);
        let result = (|| {
            use std::cmp::Reverse;
            use std::collections::BinaryHeap;
            let n_actions = self.task.actions.len();
            // The horizon, and one step of doing nothing after it with
            // `settle`.
            let (disc, tail) = discounts(horizon + self.settles() as usize, discount);
            let dt = (disc.as_slice(), tail.as_slice());
            let unmet = |this: &Self, s: u32| -> usize {
                goal.map_or(0, |g| {
                    let st = &this.states[s as usize];
                    g.iter().filter(|&&(v, x)| (st[v] >= 0.5) != x).count()
                })
            };
            let root = self.id(s0)?;
            let nothing = self.stop_value(root, 0, 0.0, dt, vocab)?;
            // Nodes: (state, parent node, action, value so far); the queue holds
            // (goal literals unmet, depth, node).
            let mut nodes: Vec<(u32, u32, u32, f64)> = vec![(root, 0, 0, 0.0)];
            let mut seen: FxHashSet<u32> = FxHashSet::default();
            seen.insert(root);
            let mut open = BinaryHeap::new();
            open.push(Reverse((unmet(self, root), 0usize, 0u32)));
            let mut found: Option<usize> = None;
            'search: while let Some(Reverse((_, d, n))) = open.pop() {
                let (s, _, _, v) = nodes[n as usize];
                if d > 0 {
                    let Ok(x) = self.stop_value(s, d, v, dt, vocab) else {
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
                match self.ended(s, vocab) {
                    Ok(true) => continue, // the goal: doing nothing is all that counts
                    Ok(false) => {}
                    Err(_) => break 'search,
                }
                for a in 0..n_actions {
                    if forbidden.contains(&a) {
                        continue;
                    }
                    if self.step(s, Some(a), vocab).is_err() {
                        break 'search;
                    }
                    let st = &self.steps[&(s, a as u32 + 1)];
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
                        tracing::debug!("rl: the determinized search passed {cap} states");
                        break 'search;
                    }
                    nodes.push((j, n, a as u32, w));
                    let h = unmet(self, j);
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
        self.max_states = cap;
        result
    }

    /// UCT on the same model (Kocsis & Szepesvári): `iterations`
    /// Monte-Carlo descents of `horizon` steps from `s0`, UCB1 over doing
    /// nothing and every task action (each tried once first), outcomes
    /// sampled from the rules, Monte-Carlo backups, the most visited first
    /// action, when it is worth more than doing nothing; the exploration
    /// constant is the range of the returns seen.
    /// For states too many to enumerate; `Err` only past `max_states` × 50
    /// states.
    #[allow(clippy::too_many_arguments)]
    pub fn uct(
        &mut self,
        s0: &[f64],
        horizon: usize,
        discount: f64,
        forbidden: &[usize],
        bonus: &dyn Fn(&[Part], usize, bool) -> f64,
        vocab: &Vocab,
        iterations: usize,
        rng: &mut relplan_task::sim::SimRng,
    ) -> Result<Choice, RlError> {
        use rand::RngExt;
        let cap = self.max_states;
        self.max_states = cap.saturating_mul(50);
        let result = (|| {
            let n_actions = self.task.actions.len() + 1;
            let root = self.id(s0)?;
            let refused_root = self.refused_in(root);
            // Per (state, depth): visits, and per action (visits, mean).
            let mut tree: FxHashMap<(u32, u32), (u32, Vec<(u32, f64)>)> = FxHashMap::default();
            let mut path: Vec<((u32, u32), usize, f64)> = Vec::with_capacity(horizon);
            // The range of the returns seen: UCB1's scale.
            let (mut ret_lo, mut ret_hi) = (0.0f64, 0.0f64);
            for _ in 0..iterations.max(1) {
                path.clear();
                let mut s = root;
                // What the descent's last state is worth past its steps:
                // at the goal, or past the horizon with `settle`, one step
                // of doing nothing.
                let mut last = 0.0;
                for d in 0..horizon {
                    if d > 0 && self.ended(s, vocab)? {
                        last = self.steps[&(s, 0)].reward;
                        break;
                    }
                    let key = (s, d as u32);
                    let node = tree
                        .entry(key)
                        .or_insert_with(|| (0, vec![(0, 0.0); n_actions]));
                    let refused = &refused_root;
                    let allowed = |i: usize| {
                        !(d == 0
                            && i > 0
                            && (forbidden.contains(&(i - 1)) || refused.contains(&(i - 1))))
                    };
                    let untried: Vec<usize> = (0..n_actions)
                        .filter(|&i| allowed(i) && node.1[i].0 == 0)
                        .collect();
                    let pick = if !untried.is_empty() {
                        untried[rng.random_range(0..untried.len() as u64) as usize]
                    } else {
                        let c = (ret_hi - ret_lo).max(1e-6);
                        let ln = (node.0.max(1) as f64).ln();
                        (0..n_actions)
                            .filter(|&i| allowed(i))
                            .max_by(|&a, &b| {
                                let u =
                                    |i: usize| node.1[i].1 + c * (ln / node.1[i].0 as f64).sqrt();
                                u(a).total_cmp(&u(b))
                            })
                            .expect("an allowed action")
                    };
                    let a = pick.checked_sub(1);
                    self.step(s, a, vocab)?;
                    let st = &self.steps[&(s, pick as u32)];
                    let r = st.with_bonus(a, d == 0, bonus);
                    let mut x = rng.random::<f64>();
                    let mut next = st.outcomes.last().map_or(s, |o| o.1);
                    for &(p, j) in &st.outcomes {
                        if x < p {
                            next = j;
                            break;
                        }
                        x -= p;
                    }
                    path.push((key, pick, r));
                    s = next;
                    if d + 1 == horizon && self.settles() {
                        self.step(s, None, vocab)?;
                        last = self.steps[&(s, 0)].reward;
                    }
                }
                let mut ret = last;
                for &(key, pick, r) in path.iter().rev() {
                    ret = r + discount * ret;
                    ret_lo = ret_lo.min(ret);
                    ret_hi = ret_hi.max(ret);
                    let node = tree.get_mut(&key).expect("visited");
                    node.0 += 1;
                    let e = &mut node.1[pick];
                    e.0 += 1;
                    e.1 += (ret - e.1) / e.0 as f64;
                }
            }
            // The most visited action (max backups overrate actions seen
            // once; visits follow the good ones).
            let node = &tree[&(root, 0)];
            let nothing = node.1[0].1;
            let best = (0..n_actions)
                .filter(|&i| {
                    i == 0 || !(forbidden.contains(&(i - 1)) || refused_root.contains(&(i - 1)))
                })
                .max_by(|&a, &b| {
                    let (x, y) = (node.1[a], node.1[b]);
                    x.0.cmp(&y.0).then(x.1.total_cmp(&y.1))
                })
                .unwrap_or(0);
            // As for value iteration, a plan must be worth more than doing
            // nothing: when no descent found anything better (every return
            // the same, say, because none reached the goal), there is none.
            let value = node.1[best].1;
            let (disc, tail) = discounts(horizon + self.settles() as usize, discount);
            let idle = self.stop_value(root, 0, 0.0, (&disc, &tail), vocab)?;
            Ok(Choice {
                first: best.checked_sub(1).filter(|_| value > nothing + 1e-9),
                value,
                nothing,
                acting: None,
                idle,
            })
        })();
        self.max_states = cap;
        result
    }
}
