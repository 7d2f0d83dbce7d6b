//! Trial-based heuristic tree search (Keller and Helmert, ICAPS 2013) in the
//! shape PROST gives it: decision nodes (a state and its steps to go) and
//! chance nodes (a decision node's action), with the ingredients as separate
//! pieces: action selection (UCB1), outcome selection (Monte-Carlo, or
//! Monte-Carlo over unsolved outcomes), backup (Monte-Carlo or partial
//! Bellman), initialization (none, one random walk, or iterative-deepening
//! search on the most-likely determinization) and recommendation (most
//! visited or best value). Decision nodes are shared through a
//! transposition table keyed by state and steps to go, so the tree is a DAG.
//!
//! A trial walks down from the root, choosing an action at each decision
//! node and sampling its outcome, until it reaches a node that is solved or
//! not yet expanded; it expands that node (giving every legal action a
//! heuristic value) and backs up along the path it took.

use super::actions::ActionSpace;
use super::{check_actions_boolean, reward_is_deterministic, KeyCoder, PlanError, StateKey};
use rand::RngExt;
use relplan_front::syntax::ast::DistKind;
use relplan_task::ground::{Code, GroundTask, Op};
use relplan_task::sim::policy::Policy;
use relplan_task::sim::{exact_form, SimRng, Simulator};
use rustc_hash::FxHashMap;
use std::rc::Rc;
use std::time::{Duration, Instant};

relplan_front::choices! {
    /// How a chance node's value is updated from its outcomes.
    #[derive(serde::Serialize)]
    #[serde(rename_all = "kebab-case")]
    pub enum Backup: "backup" {
        /// The running mean of the returns of the trials through the node (UCT).
        MonteCarlo = "mc",
        /// The probability-weighted mean of the explored outcomes' values,
        /// renormalised by their probability mass (DP-UCT); nodes whose every
        /// outcome is solved become solved. Needs the exact outcome
        /// probabilities, so it is used on boolean tasks whose cpfs sample at
        /// their leaves; other tasks fall back to Monte-Carlo.
        PartialBellman = "pb",
    }
}

relplan_front::choices! {
    /// How a new decision node's actions get their first values.
    #[derive(serde::Serialize)]
    #[serde(rename_all = "kebab-case")]
    pub enum Initializer: "initializer" {
        /// No heuristic: every action is tried once before any is tried twice.
        None = "none",
        /// The return of one uniformly random walk after the action.
        RandomWalk = "random-walk",
        /// Iterative-deepening depth-first search on the most-likely
        /// determinization, as deep as a work budget allows, scaled to the
        /// steps to go (PROST's IDS heuristic).
        Ids = "ids",
    }
}

relplan_front::choices! {
    /// What IDS assumes about the steps beyond the depth it searched.
    #[derive(serde::Serialize)]
    #[serde(rename_all = "kebab-case")]
    pub enum IdsLeaf: "IDS leaf" {
        /// The reward of the last searched step goes on for every step left.
        Persist = "persist",
        /// The mean reward per step of the searched path goes on (Keller and
        /// Eyerich's scaling by steps to go / depth); a path that ends in a
        /// reward lock or a terminal state is valued exactly instead.
        Average = "average",
    }
}

relplan_front::choices! {
    /// Which root action is recommended when the search stops.
    #[derive(serde::Serialize)]
    #[serde(rename_all = "kebab-case")]
    pub enum Recommendation: "recommendation" {
        /// The root action tried most often.
        MostVisited = "most-visited",
        /// The root action of the highest value.
        BestValue = "best-value",
    }
}

/// A THTS configuration and its budgets.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Config {
    pub backup: Backup,
    pub init: Initializer,
    pub recommend: Recommendation,
    /// UCB1's exploration constant, times the magnitude of the node's value.
    pub exploration: f64,
    /// When the most visited unsolved child of a node has more than this
    /// many times the visits of the least visited one, the least visited is
    /// chosen (PROST's action selection does this with 50; 20 measured
    /// better here, see docs/planners.md); 0: never.
    pub max_visit_ratio: u32,
    /// How many visits a heuristic value counts for.
    pub init_weight: u32,
    /// The factor on IDS's values when they initialize a node (PROST's
    /// heuristic weight).
    pub heuristic_weight: f64,
    /// Search time per decision (`None`: no time limit).
    pub time_per_decision: Option<Duration>,
    /// Trials per decision (`None`: no limit). With no time limit the search
    /// is deterministic for a given seed.
    pub iterations: Option<u64>,
    /// The search stops growing the tree at this many bytes (an estimate).
    pub memory_bytes: usize,
    /// Simulated steps one IDS initialization may spend.
    pub ids_budget: u64,
    /// Deepest IDS lookahead.
    pub ids_max_depth: u32,
    /// What IDS assumes beyond the depth it searched.
    pub ids_leaf: IdsLeaf,
    /// Keep IDS's action values per state, whatever the steps to go, for
    /// the planner's whole life (PROST's reward cache): a state searched
    /// once is not searched again, its values per step of the horizon are
    /// scaled to the steps left.
    pub ids_cache: bool,
    /// Recognise states from which the reward can no longer change and
    /// solve them at once (see [`Simulator::reward_lock`]).
    pub reward_locks: bool,
    /// PRADA's and A-PRADA's parameters (the THTS planners ignore them).
    pub prada: crate::prada::Params,
}

impl Default for Config {
    fn default() -> Config {
        Config {
            backup: Backup::PartialBellman,
            init: Initializer::Ids,
            recommend: Recommendation::BestValue,
            exploration: std::f64::consts::SQRT_2,
            max_visit_ratio: 20,
            init_weight: 1,
            heuristic_weight: 1.0,
            time_per_decision: Some(Duration::from_millis(500)),
            iterations: None,
            memory_bytes: 2 << 30,
            ids_budget: 400,
            ids_max_depth: 15,
            ids_leaf: IdsLeaf::Average,
            ids_cache: true,
            reward_locks: true,
            prada: crate::prada::Params::default(),
        }
    }
}

/// What one decision cost and found.
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct DecisionStats {
    pub trials: u64,
    pub sim_steps: u64,
    pub decision_nodes: usize,
    pub chance_nodes: usize,
    pub seconds: f64,
    /// The root's value estimate (expected return over the steps left).
    pub root_value: f64,
    pub root_solved: bool,
    /// Why the search stopped: time, iterations, memory, solved, single
    /// action, or error.
    pub stopped_by: &'static str,
}

/// Totals over every decision of a run.
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct SearchTotals {
    pub decisions: u64,
    pub trials: u64,
    pub sim_steps: u64,
    pub seconds: f64,
    pub reward_locks: u64,
    pub errors: u64,
}

impl SearchTotals {
    /// Simulated steps per second inside the search.
    pub fn steps_per_second(&self) -> f64 {
        if self.seconds > 0.0 {
            self.sim_steps as f64 / self.seconds
        } else {
            0.0
        }
    }
}

struct DNode {
    state: Box<[f64]>,
    steps: u32,
    visits: u32,
    value: f64,
    solved: bool,
    expanded: bool,
    children: std::ops::Range<u32>,
}

struct CNode {
    action: u32,
    visits: u32,
    value: f64,
    solved: bool,
    /// Probability mass of the explored outcomes (partial Bellman only).
    mass: f64,
    outcomes: Vec<Outcome>,
    /// The step's whole distribution over next states, enumerated once when
    /// its first outcome is seen (partial Bellman on tasks that need
    /// enumeration); empty when the step had too many paths.
    enumerated: Option<Box<[(StateKey, f64)]>>,
}

struct Outcome {
    child: u32,
    prob: f64,
    /// Mean reward of the step to this outcome.
    reward: f64,
    n: u32,
}

#[derive(Default)]
struct Tree {
    d: Vec<DNode>,
    c: Vec<CNode>,
    /// Keyed by the state's key with the steps to go as a last word.
    tt: FxHashMap<StateKey, u32>,
    outcome_of: FxHashMap<(u32, u32), u32>,
    bytes: usize,
}

impl Tree {
    fn clear(&mut self) {
        self.d.clear();
        self.c.clear();
        self.tt.clear();
        self.outcome_of.clear();
        self.bytes = 0;
    }
}

/// The THTS planner.
pub struct Thts {
    cfg: Config,
    name: String,
    coder: KeyCoder,
    discount: f64,
    reward_det: bool,
    terminate: Option<Code>,
    space: Option<ActionSpace>,
    tree: Tree,
    /// IDS values by (state, top depth, depth left, steps left): the value
    /// and whether it is exact (see [`IdsLeaf::Average`]).
    ids_memo: FxHashMap<(StateKey, u64), (f64, bool)>,
    /// With [`Config::ids_cache`]: per state, IDS's value of each of its
    /// reasonable actions divided by the discounted length of the steps
    /// left when it was searched.
    ids_cache: FxHashMap<StateKey, Box<[f64]>>,
    /// The estimated size of `ids_cache`; it is emptied at
    /// [`IDS_CACHE_BYTES`].
    ids_cache_bytes: usize,
    ids_left: i64,
    path: Vec<(u32, u32, u32, f64)>,
    act_buf: Vec<f64>,
    steps: u64,
    locks: FxHashMap<StateKey, Option<f64>>,
    /// Per state, the legal actions left once inert ones are set aside.
    reasonable: FxHashMap<StateKey, Rc<[u32]>>,
    /// Whether inert actions can be recognised (exact outcome
    /// probabilities and a deterministic reward).
    prune: bool,
    /// Whether outcome probabilities come from `Simulator::outcomes` (the
    /// step's draws are correlated through interm fluents, or Discrete)
    /// rather than from the per-fluent product.
    enumerate: bool,
    lock_checks: u64,
    lock_hits: u64,
    /// The task's action names, for reports.
    action_names: Vec<String>,
    /// The last decision's figures.
    pub last: DecisionStats,
    pub totals: SearchTotals,
    /// Why the configuration was changed for this task, if it was.
    pub notes: Vec<String>,
}

/// The estimated size at which [`Config::ids_cache`] starts again.
const IDS_CACHE_BYTES: usize = 256 << 20;

/// Values closer than this are ties.
const EPS: f64 = 1e-9;

/// Paths (choice sequences) of one step that outcome enumeration follows
/// before giving up on exact probabilities for a chance node.
const ENUMERATION_LIMIT: usize = 1 << 12;

/// Whether every draw of the task is discrete (Bernoulli or Discrete), so
/// that `Simulator::outcomes` can enumerate any step.
fn discrete_draws_only(task: &GroundTask) -> bool {
    task.interm_cpfs
        .iter()
        .chain(&task.next_cpfs)
        .chain(&task.reward)
        .flat_map(|c| c.ops.iter())
        .all(|o| !o.samples() || matches!(o, Op::Draw(DistKind::Bernoulli) | Op::Discrete(..)))
}

impl Thts {
    pub fn new(task: &GroundTask, mut cfg: Config) -> Result<Thts, PlanError> {
        check_actions_boolean(task, "THTS")?;
        let mut notes = Vec::new();
        let exact = task.is_boolean() && exact_form(task);
        // Otherwise an outcome's probability can still be had exactly by
        // enumerating the step's discrete draws.
        let enumerate = !exact && task.is_boolean() && discrete_draws_only(task);
        if cfg.backup == Backup::PartialBellman && !exact && !enumerate {
            notes.push(
                "partial Bellman backups need exact outcome probabilities (boolean fluents \
                 and discrete draws only); using Monte-Carlo backups"
                    .to_string(),
            );
            cfg.backup = Backup::MonteCarlo;
        }
        if cfg.reward_locks && !exact {
            cfg.reward_locks = false;
        }
        let name = match (cfg.backup, cfg.init) {
            (Backup::PartialBellman, _) => "uct",
            _ => "mc-uct",
        }
        .to_string();
        Ok(Thts {
            coder: KeyCoder::new(task),
            discount: task.discount,
            reward_det: reward_is_deterministic(task),
            terminate: task.terminate_when.clone(),
            space: None,
            tree: Tree::default(),
            ids_memo: FxHashMap::default(),
            ids_cache: FxHashMap::default(),
            ids_cache_bytes: 0,
            ids_left: 0,
            path: Vec::new(),
            act_buf: task.noop(),
            steps: 0,
            locks: FxHashMap::default(),
            reasonable: FxHashMap::default(),
            prune: exact && reward_is_deterministic(task),
            enumerate,
            lock_checks: 0,
            lock_hits: 0,
            action_names: task.actions.iter().map(|a| a.name.clone()).collect(),
            last: DecisionStats::default(),
            totals: SearchTotals::default(),
            notes,
            cfg,
            name,
        })
    }

    /// What the search did over the run so far.
    pub fn report(&self) -> crate::report::ThtsReport {
        let t = &self.totals;
        crate::report::ThtsReport {
            config: self.cfg.clone(),
            decisions: t.decisions,
            trials: t.trials,
            trials_per_decision: t.trials as f64 / t.decisions.max(1) as f64,
            sim_steps: t.sim_steps,
            search_seconds: t.seconds,
            sim_steps_per_second: t.steps_per_second(),
            reward_locks_found: t.reward_locks,
            reward_lock_checks: self.lock_checks,
            errors: t.errors,
            notes: self.notes.clone(),
        }
    }

    pub fn config(&self) -> &Config {
        &self.cfg
    }

    /// The root's children after the last decision: action set (indices
    /// switched on), visits, value and whether it is solved.
    pub fn root_children(&self) -> Vec<(Vec<u32>, u32, f64, bool)> {
        let (Some(root), Some(space)) = (self.tree.d.first(), &self.space) else {
            return Vec::new();
        };
        root.children
            .clone()
            .map(|c| {
                let c = &self.tree.c[c as usize];
                (space.set(c.action).to_vec(), c.visits, c.value, c.solved)
            })
            .collect()
    }

    fn terminal(&self, sim: &mut Simulator, state: &[f64]) -> bool {
        match &self.terminate {
            Some(t) => sim.evaluate(&t.ops, state) != 0.0,
            None => false,
        }
    }

    /// The decision node for `state` with `steps` to go, made if new.
    fn node(&mut self, sim: &mut Simulator, state: &[f64], steps: u32) -> u32 {
        let key = self.coder.key_with(state, steps as u64);
        if let Some(&d) = self.tree.tt.get(&key) {
            return d;
        }
        let id = self.tree.d.len() as u32;
        let (mut solved, mut value) = (false, 0.0);
        if steps == 0 || self.terminal(sim, state) {
            solved = true;
        } else if self.cfg.reward_locks {
            if let Some(r) = self.reward_lock(sim, &key[..key.len() - 1], state) {
                solved = true;
                value = r * geometric(self.discount, steps);
            }
        }
        self.tree.bytes += std::mem::size_of::<DNode>() + 16 * state.len() + 64;
        self.tree.d.push(DNode {
            state: state.into(),
            steps,
            visits: 0,
            value,
            solved,
            expanded: false,
            children: 0..0,
        });
        self.tree.tt.insert(key, id);
        id
    }

    fn reward_lock(&mut self, sim: &mut Simulator, key: &[u64], state: &[f64]) -> Option<f64> {
        if let Some(&r) = self.locks.get(key) {
            return r;
        }
        self.lock_checks += 1;
        let r = sim.reward_lock(state);
        if r.is_some() {
            self.lock_hits += 1;
        }
        if self.locks.len() > 1 << 18 {
            self.locks.clear();
        }
        self.locks.insert(key.into(), r);
        r
    }

    fn load_action(&mut self, a: u32) {
        self.space
            .as_ref()
            .expect("action space")
            .write(a, &mut self.act_buf);
    }

    fn space(&mut self) -> &mut ActionSpace {
        self.space
            .as_mut()
            .expect("action space is made on the first decision")
    }

    fn legal(&mut self, sim: &mut Simulator, state: &[f64]) -> Rc<[u32]> {
        let coder = &self.coder;
        self.space
            .as_mut()
            .expect("action space")
            .legal(sim, coder, state)
    }

    /// PROST's reasonable actions, in their cheap and common case: a legal
    /// single action that changes nothing in `state` (no next-state
    /// probability, no reward: see [`Simulator::action_is_inert`]) does what
    /// noop does, so when noop is legal it is not searched. Sound only with
    /// exact outcome probabilities and a deterministic reward.
    fn reasonable(&mut self, sim: &mut Simulator, state: &[f64]) -> Rc<[u32]> {
        let legal = self.legal(sim, state);
        if !self.prune || legal.len() <= 1 || legal[0] != super::actions::NOOP {
            return legal;
        }
        let key = self.coder.key(state);
        if let Some(r) = self.reasonable.get(&key) {
            return r.clone();
        }
        let mut keep = Vec::with_capacity(legal.len());
        sim.begin_action_checks(state);
        for &a in legal.iter() {
            let set = self.space.as_ref().expect("action space").set(a);
            if set.len() == 1 && sim.action_is_inert(set[0] as usize) {
                continue;
            }
            keep.push(a);
        }
        let keep: Rc<[u32]> = keep.into();
        if self.reasonable.len() > 1 << 18 {
            self.reasonable.clear();
        }
        self.reasonable.insert(key, keep.clone());
        keep
    }

    fn expand(
        &mut self,
        sim: &mut Simulator,
        rng: &mut SimRng,
        d: u32,
    ) -> Result<(), relplan_task::sim::SimError> {
        let state = self.tree.d[d as usize].state.clone();
        let steps = self.tree.d[d as usize].steps;
        let legal = self.reasonable(sim, &state);
        let mut init: Vec<(f64, bool, u32)> = Vec::with_capacity(legal.len());
        if steps == 1 && self.reward_det {
            for &a in legal.iter() {
                self.load_action(a);
                let r = sim.step(&state, &self.act_buf, rng)?;
                self.steps += 1;
                init.push((r, true, 1));
            }
        } else {
            match self.cfg.init {
                Initializer::None => init.extend(legal.iter().map(|_| (0.0, false, 0))),
                Initializer::RandomWalk => {
                    for &a in legal.iter() {
                        let v = self.random_walk(sim, rng, &state, a, steps)?;
                        init.push((v, false, self.cfg.init_weight));
                    }
                }
                Initializer::Ids => {
                    let qs = if self.cfg.ids_cache {
                        self.ids_cached(sim, &state, steps, &legal)?
                    } else {
                        self.ids(sim, &state, steps, &legal)?
                    };
                    let w = self.cfg.heuristic_weight;
                    init.extend(qs.into_iter().map(|q| (w * q, false, self.cfg.init_weight)));
                }
            }
        }
        let start = self.tree.c.len() as u32;
        for (&a, &(v, solved, visits)) in legal.iter().zip(&init) {
            self.tree.c.push(CNode {
                action: a,
                visits,
                value: v,
                solved,
                mass: 0.0,
                outcomes: Vec::new(),
                enumerated: None,
            });
        }
        self.tree.bytes += legal.len() * std::mem::size_of::<CNode>();
        let end = self.tree.c.len() as u32;
        let node = &mut self.tree.d[d as usize];
        node.children = start..end;
        node.expanded = true;
        self.update_decision(d);
        Ok(())
    }

    fn random_walk(
        &mut self,
        sim: &mut Simulator,
        rng: &mut SimRng,
        state: &[f64],
        first: u32,
        steps: u32,
    ) -> Result<f64, relplan_task::sim::SimError> {
        let mut s = state.to_vec();
        let mut a = first;
        let (mut total, mut disc) = (0.0, 1.0);
        for t in 0..steps {
            if t > 0 {
                if self.terminal(sim, &s) {
                    break;
                }
                let legal = self.legal(sim, &s);
                a = legal[rng.random_range(0..legal.len())];
            }
            self.load_action(a);
            let r = sim.step(&s, &self.act_buf, rng)?;
            self.steps += 1;
            total += disc * r;
            disc *= self.discount;
            s.copy_from_slice(&sim.next);
        }
        Ok(total)
    }

    /// [`Thts::ids`] through the state cache of [`Config::ids_cache`]: a
    /// state's values are searched once, kept per unit of the discounted
    /// steps left, and scaled to the steps left whenever it comes again.
    fn ids_cached(
        &mut self,
        sim: &mut Simulator,
        state: &[f64],
        steps: u32,
        legal: &[u32],
    ) -> Result<Vec<f64>, relplan_task::sim::SimError> {
        let key = self.coder.key(state);
        let length = geometric(self.discount, steps);
        if let Some(per_step) = self.ids_cache.get(&key) {
            if per_step.len() == legal.len() {
                return Ok(per_step.iter().map(|v| v * length).collect());
            }
        }
        let qs = self.ids(sim, state, steps, legal)?;
        // The table's slot, the key's and the values' allocations.
        let bytes = |words: usize, values: usize| 64 + 8 * (words + values);
        let cost = bytes(key.len(), qs.len());
        if self.ids_cache_bytes + cost > IDS_CACHE_BYTES {
            self.ids_cache.clear();
            self.ids_cache_bytes = 0;
        }
        let per_step: Box<[f64]> = qs.iter().map(|q| q / length).collect();
        self.ids_cache_bytes += cost;
        let words = key.len();
        if let Some(old) = self.ids_cache.insert(key, per_step) {
            self.ids_cache_bytes -= bytes(words, old.len());
        }
        Ok(qs)
    }

    /// IDS: the value of each legal action under the most-likely
    /// determinization, searched as deep as `ids_budget` simulated steps
    /// allow (depth 1 always). A state reached that is a reward lock is
    /// valued exactly; beyond the depth searched, [`IdsLeaf`] says what is
    /// assumed: the last step's reward persists, or the searched path's
    /// mean reward does. Valuing a path into a lock exactly keeps a
    /// one-time goal reward, which leads into a lock, from being counted
    /// many times over (as scaling every searched sum by steps / depth
    /// would).
    fn ids(
        &mut self,
        sim: &mut Simulator,
        state: &[f64],
        steps: u32,
        legal: &[u32],
    ) -> Result<Vec<f64>, relplan_task::sim::SimError> {
        let max_depth = steps.min(self.cfg.ids_max_depth).max(1);
        let mut best: Option<Vec<f64>> = None;
        for depth in 1..=max_depth {
            self.ids_left = if depth == 1 {
                i64::MAX
            } else {
                self.cfg.ids_budget as i64
            };
            let mut qs = Vec::with_capacity(legal.len());
            let mut complete = true;
            let scale = match self.cfg.ids_leaf {
                IdsLeaf::Persist => 1.0,
                IdsLeaf::Average => {
                    geometric(self.discount, steps) / geometric(self.discount, depth)
                }
            };
            for &a in legal {
                match self.dls_q(sim, state, a, depth, steps, (depth, scale))? {
                    Some((q, _)) => qs.push(q),
                    None => {
                        complete = false;
                        break;
                    }
                }
            }
            if !complete {
                break;
            }
            best = Some(qs);
        }
        Ok(best.expect("depth 1 always completes"))
    }

    /// The determinized value of action `a` in `state` with `steps` to go,
    /// searched `depth` steps deep, and whether it is exact (the path ends
    /// in a lock, a terminal state or the horizon); `None` when the budget
    /// ran out. `top` is the depth of this IDS iteration and the factor by
    /// which a path cut off by the depth has its rewards scaled
    /// ([`IdsLeaf::Average`]; 1 under [`IdsLeaf::Persist`]).
    fn dls_q(
        &mut self,
        sim: &mut Simulator,
        state: &[f64],
        a: u32,
        depth: u32,
        steps: u32,
        top: (u32, f64),
    ) -> Result<Option<(f64, bool)>, relplan_task::sim::SimError> {
        self.ids_left -= 1;
        if self.ids_left < 0 {
            return Ok(None);
        }
        self.load_action(a);
        let r = sim.step_most_likely(state, &self.act_buf)?;
        self.steps += 1;
        if steps <= 1 {
            return Ok(Some((r, true)));
        }
        let next = sim.next.clone();
        if self.terminal(sim, &next) {
            return Ok(Some((r, true)));
        }
        let next_key = self.coder.key(&next);
        if self.cfg.reward_locks {
            if let Some(lock) = self.reward_lock(sim, &next_key, &next) {
                return Ok(Some((
                    r + self.discount * lock * geometric(self.discount, steps - 1),
                    true,
                )));
            }
        }
        let average = self.cfg.ids_leaf == IdsLeaf::Average;
        if depth <= 1 {
            return Ok(Some(if average {
                (r * top.1, false)
            } else {
                (r * geometric(self.discount, steps), false)
            }));
        }
        // Under `Average` a value depends on the iteration's scale, which
        // the top depth and the steps left determine.
        let top_depth = if average { top.0 as u64 } else { 0 };
        let key = (
            next_key,
            top_depth << 40 | ((depth - 1) as u64) << 32 | (steps - 1) as u64,
        );
        let g = self.discount;
        let scaled = move |(v, exact): (f64, bool)| {
            let r = if average && !exact { r * top.1 } else { r };
            (r + g * v, exact)
        };
        if let Some(&v) = self.ids_memo.get(&key) {
            return Ok(Some(scaled(v)));
        }
        let legal = self.reasonable(sim, &next);
        let mut best = (f64::NEG_INFINITY, true);
        for &b in legal.iter() {
            match self.dls_q(sim, &next, b, depth - 1, steps - 1, top)? {
                Some(q) => {
                    if q.0 > best.0 {
                        best = q;
                    }
                }
                None => return Ok(None),
            }
        }
        if self.ids_memo.len() > 1 << 20 {
            self.ids_memo.clear();
        }
        self.ids_memo.insert(key, best);
        Ok(Some(scaled(best)))
    }

    /// UCB1 over the unsolved children; untried ones first, ties broken at
    /// random.
    fn select(&self, d: u32, rng: &mut SimRng) -> u32 {
        let node = &self.tree.d[d as usize];
        let kids = node.children.clone();
        // One pass: an untried child (reservoir-sampled), the visits in
        // all, and the fewest and most visits of the unsolved children.
        let mut untried: Option<u32> = None;
        let mut seen = 0u32;
        let (mut n, mut least, mut most) = (0u32, u32::MAX, 0u32);
        for c in kids.clone() {
            let cn = &self.tree.c[c as usize];
            n += cn.visits;
            if cn.solved {
                continue;
            }
            least = least.min(cn.visits);
            most = most.max(cn.visits);
            if cn.visits == 0 {
                seen += 1;
                if rng.random_range(0..seen) == 0 {
                    untried = Some(c);
                }
            }
        }
        if let Some(c) = untried {
            return c;
        }
        if self.cfg.max_visit_ratio > 0
            && least != u32::MAX
            && (least as u64) * (self.cfg.max_visit_ratio as u64) < most as u64
        {
            let (mut pick, mut ties) = (u32::MAX, 0u32);
            for c in kids.clone() {
                let cn = &self.tree.c[c as usize];
                if !cn.solved && cn.visits == least {
                    ties += 1;
                    if rng.random_range(0..ties) == 0 {
                        pick = c;
                    }
                }
            }
            return pick;
        }
        let n = n.max(1);
        let ln_n = (n as f64).ln();
        let scale = if node.value.abs() > EPS {
            node.value.abs()
        } else {
            1.0
        };
        let k = self.cfg.exploration * scale;
        let (mut best, mut best_score, mut ties) = (u32::MAX, f64::NEG_INFINITY, 0u32);
        for c in kids.clone() {
            let cn = &self.tree.c[c as usize];
            if cn.solved {
                continue;
            }
            let score = cn.value + k * (ln_n / cn.visits as f64).sqrt();
            if score > best_score + EPS {
                (best, best_score, ties) = (c, score, 1);
            } else if (score - best_score).abs() <= EPS {
                ties += 1;
                if rng.random_range(0..ties) == 0 {
                    best = c;
                }
            }
        }
        if best == u32::MAX {
            // Every child is solved (the node will be marked solved on the
            // way back up).
            best = kids.start;
        }
        best
    }

    /// Samples the outcome of chance node `c` under decision node `d`:
    /// returns the outcome's index, the child and the sampled reward.
    fn sample(
        &mut self,
        sim: &mut Simulator,
        rng: &mut SimRng,
        d: u32,
        c: u32,
    ) -> Result<(u32, u32, f64), relplan_task::sim::SimError> {
        let state = self.tree.d[d as usize].state.clone();
        let steps = self.tree.d[d as usize].steps;
        let action = self.tree.c[c as usize].action;
        self.load_action(action);
        let pb = self.cfg.backup == Backup::PartialBellman;
        let mut tries = 0;
        loop {
            let r = sim.step(&state, &self.act_buf, rng)?;
            self.steps += 1;
            let next = sim.next.clone();
            let child = self.node(sim, &next, steps - 1);
            let o = match self.tree.outcome_of.get(&(c, child)) {
                Some(&o) => {
                    let out = &mut self.tree.c[c as usize].outcomes[o as usize];
                    out.n += 1;
                    out.reward += (r - out.reward) / out.n as f64;
                    o
                }
                None => {
                    let prob = if pb && self.enumerate {
                        if self.tree.c[c as usize].enumerated.is_none() {
                            let act = self.act_buf.clone();
                            let mut dist: Vec<(StateKey, f64)> = Vec::new();
                            for o in sim
                                .outcomes(&state, &act, ENUMERATION_LIMIT)
                                .unwrap_or_default()
                            {
                                let key = self.coder.key(&o.next);
                                match dist.iter_mut().find(|(k, _)| *k == key) {
                                    Some(e) => e.1 += o.prob,
                                    None => dist.push((key, o.prob)),
                                }
                            }
                            self.tree.bytes += dist
                                .iter()
                                .map(|(k, _)| std::mem::size_of::<(StateKey, f64)>() + 8 * k.len())
                                .sum::<usize>();
                            self.tree.c[c as usize].enumerated = Some(dist.into());
                        }
                        // NaN when the step had too many paths: the chance
                        // node then backs up Monte-Carlo means.
                        let key = self.coder.key(&next);
                        let dist = self.tree.c[c as usize].enumerated.as_deref().unwrap_or(&[]);
                        dist.iter()
                            .find(|(k, _)| *k == key)
                            .map_or(f64::NAN, |e| e.1)
                    } else if pb {
                        let act = self.act_buf.clone();
                        let p = sim
                            .next_state_probabilities(&state, &act)
                            .expect("exact form was checked");
                        p.iter()
                            .zip(next.iter())
                            .map(|(p, v)| if *v != 0.0 { *p } else { 1.0 - p })
                            .product()
                    } else {
                        0.0
                    };
                    let cn = &mut self.tree.c[c as usize];
                    let o = cn.outcomes.len() as u32;
                    cn.outcomes.push(Outcome {
                        child,
                        prob,
                        reward: r,
                        n: 1,
                    });
                    cn.mass += prob;
                    self.tree.outcome_of.insert((c, child), o);
                    self.tree.bytes += std::mem::size_of::<Outcome>() + 32;
                    o
                }
            };
            tries += 1;
            // Unsolved Monte-Carlo: a solved outcome teaches nothing new, so
            // sample again (a few times) while unsolved mass remains.
            let solved = self.tree.d[child as usize].solved;
            if !pb || !solved || tries >= 8 || self.tree.c[c as usize].mass >= 1.0 - 1e-9 {
                return Ok((o, child, r));
            }
        }
    }

    fn update_decision(&mut self, d: u32) {
        let node = &self.tree.d[d as usize];
        let (mut best, mut any, mut all_solved) = (f64::NEG_INFINITY, false, true);
        for c in node.children.clone() {
            let cn = &self.tree.c[c as usize];
            all_solved &= cn.solved;
            if cn.visits > 0 || cn.solved {
                any = true;
                best = best.max(cn.value);
            }
        }
        let node = &mut self.tree.d[d as usize];
        if any {
            node.value = best;
        }
        node.solved = all_solved && !node.children.is_empty();
    }

    fn update_chance(&mut self, c: u32, ret: f64) {
        let g = self.discount;
        match self.cfg.backup {
            Backup::MonteCarlo => {
                let cn = &mut self.tree.c[c as usize];
                cn.visits += 1;
                cn.value += (ret - cn.value) / cn.visits as f64;
                // Monte-Carlo returns prove nothing, except when every
                // outcome is a solved leaf in a deterministic step; leave
                // it unsolved.
            }
            Backup::PartialBellman
                if self.tree.c[c as usize]
                    .outcomes
                    .iter()
                    .any(|o| o.prob.is_nan()) =>
            {
                // An outcome whose probability could not be enumerated.
                let cn = &mut self.tree.c[c as usize];
                cn.visits += 1;
                cn.value += (ret - cn.value) / cn.visits as f64;
            }
            Backup::PartialBellman => {
                let (mut sum, mut mass, mut all) = (0.0, 0.0, true);
                for o in &self.tree.c[c as usize].outcomes {
                    let child = &self.tree.d[o.child as usize];
                    sum += o.prob * (o.reward + g * child.value);
                    mass += o.prob;
                    all &= child.solved;
                }
                let cn = &mut self.tree.c[c as usize];
                cn.visits += 1;
                if mass > 0.0 {
                    cn.value = sum / mass;
                }
                cn.solved = all && mass >= 1.0 - 1e-9;
            }
        }
    }

    fn trial(
        &mut self,
        sim: &mut Simulator,
        rng: &mut SimRng,
    ) -> Result<(), relplan_task::sim::SimError> {
        let mut path = std::mem::take(&mut self.path);
        path.clear();
        let mut d = 0u32;
        let leaf = loop {
            let node = &self.tree.d[d as usize];
            if node.solved {
                break node.value;
            }
            if !node.expanded {
                self.expand(sim, rng, d)?;
                break self.tree.d[d as usize].value;
            }
            let c = self.select(d, rng);
            let (o, child, r) = self.sample(sim, rng, d, c)?;
            path.push((d, c, o, r));
            d = child;
        };
        let mut ret = leaf;
        for &(d, c, _, r) in path.iter().rev() {
            ret = r + self.discount * ret;
            self.update_chance(c, ret);
            self.tree.d[d as usize].visits += 1;
            self.update_decision(d);
        }
        self.path = path;
        Ok(())
    }

    fn recommend(&self, rng: &mut SimRng) -> u32 {
        let root = &self.tree.d[0];
        let key = |c: &CNode| match self.cfg.recommend {
            Recommendation::MostVisited => (c.visits as f64, c.value),
            Recommendation::BestValue => (c.value, c.visits as f64),
        };
        let (mut best, mut best_key, mut ties) = (root.children.start, (f64::NEG_INFINITY, 0.0), 0);
        for c in root.children.clone() {
            let k = key(&self.tree.c[c as usize]);
            if k.0 > best_key.0 + EPS || ((k.0 - best_key.0).abs() <= EPS && k.1 > best_key.1 + EPS)
            {
                (best, best_key, ties) = (c, k, 1);
            } else if (k.0 - best_key.0).abs() <= EPS && (k.1 - best_key.1).abs() <= EPS {
                ties += 1;
                if rng.random_range(0..ties) == 0 {
                    best = c;
                }
            }
        }
        self.tree.c[best as usize].action
    }

    /// Searches from `state` with `steps_left` steps to go and returns the
    /// recommended action set's id (see [`ActionSpace`]).
    fn decide(
        &mut self,
        sim: &mut Simulator,
        state: &[f64],
        steps_left: u64,
        rng: &mut SimRng,
    ) -> u32 {
        let start = Instant::now();
        if self.space.is_none() {
            self.space = Some(ActionSpace::new(sim));
        }
        self.tree.clear();
        self.ids_memo.clear();
        let steps0 = self.steps;
        let steps = steps_left.min(u32::MAX as u64) as u32;
        self.node(sim, state, steps);
        let mut trials = 0u64;
        let stopped_by;
        loop {
            let root = &self.tree.d[0];
            if root.solved && root.expanded {
                stopped_by = "solved";
                break;
            }
            if root.solved {
                // A terminal or locked root: any legal action will do.
                stopped_by = "solved";
                break;
            }
            if root.expanded && root.children.len() == 1 {
                stopped_by = "single action";
                break;
            }
            if trials > 0 {
                if self.cfg.iterations.is_some_and(|n| trials >= n) {
                    stopped_by = "iterations";
                    break;
                }
                if self
                    .cfg
                    .time_per_decision
                    .is_some_and(|t| start.elapsed() >= t)
                {
                    stopped_by = "time";
                    break;
                }
                if self.tree.bytes >= self.cfg.memory_bytes {
                    stopped_by = "memory";
                    break;
                }
            }
            if let Err(e) = self.trial(sim, rng) {
                tracing::warn!("search stopped: {e}");
                self.totals.errors += 1;
                stopped_by = "error";
                break;
            }
            trials += 1;
        }
        let action = if self.tree.d[0].expanded {
            self.recommend(rng)
        } else {
            let legal = self.legal(sim, state);
            legal[0]
        };
        let seconds = start.elapsed().as_secs_f64();
        let root = &self.tree.d[0];
        self.last = DecisionStats {
            trials,
            sim_steps: self.steps - steps0,
            decision_nodes: self.tree.d.len(),
            chance_nodes: self.tree.c.len(),
            seconds,
            root_value: root.value,
            root_solved: root.solved,
            stopped_by,
        };
        self.totals.decisions += 1;
        self.totals.trials += trials;
        self.totals.sim_steps += self.steps - steps0;
        self.totals.seconds += seconds;
        self.totals.reward_locks = self.lock_hits;
        action
    }
}

/// 1 + g + ... + g^(n-1).
fn geometric(g: f64, n: u32) -> f64 {
    if g == 1.0 {
        n as f64
    } else {
        (1.0 - g.powi(n as i32)) / (1.0 - g)
    }
}

impl Policy for Thts {
    fn name(&self) -> &str {
        &self.name
    }

    fn act(
        &mut self,
        sim: &mut Simulator,
        state: &[f64],
        steps_left: u64,
        rng: &mut SimRng,
        out: &mut [f64],
    ) {
        let a = self.decide(sim, state, steps_left, rng);
        self.space().write(a, out);
    }

    fn begin_round(&mut self) {
        // Reward locks and legality stay valid across rounds.
    }

    fn set_time_budget(&mut self, budget: Duration) {
        self.cfg.time_per_decision = Some(budget);
    }

    /// The last decision's figures, and the root's children (the actions
    /// switched on, visits, value estimate, solved), best value first.
    fn last_decision(&self) -> Option<serde_json::Value> {
        let mut v = serde_json::to_value(&self.last).ok()?;
        let mut kids = self.root_children();
        kids.sort_by(|a, b| b.2.total_cmp(&a.2));
        v["root"] = kids
            .into_iter()
            .map(|(set, n, q, solved)| {
                let names: Vec<&str> = set
                    .iter()
                    .map(|&i| self.action_names[i as usize].as_str())
                    .collect();
                serde_json::json!({ "actions": names, "visits": n, "value": q, "solved": solved })
            })
            .collect();
        Some(v)
    }
}
