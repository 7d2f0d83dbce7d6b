//! Trial-based heuristic tree search (Keller and Helmert, ICAPS 2013) in the
//! shape PROST gives it: decision nodes (a state and its steps to go) and
//! chance nodes (a decision node's action), each ingredient in a file of
//! its own as PROST lays them out: `action_selection` (UCB1),
//! `outcome_selection` (Monte-Carlo, or Monte-Carlo over unsolved
//! outcomes), `backup` (Monte-Carlo or partial Bellman), `initializer`
//! (none, one random walk, or iterative-deepening search on the most-likely
//! determinization) and `recommendation` (most visited or best value).
//! Decision nodes are shared through a transposition table keyed by state
//! and steps to go, so the tree is a DAG (`tree`).
//!
//! A trial walks down from the root, choosing an action at each decision
//! node and sampling its outcome, until it reaches a node that is solved or
//! not yet expanded; it expands that node (giving every legal action a
//! heuristic value) and backs up along the path it took.
//!
//! The search ([`Search`]) runs on any [`SearchModel`]: [`Thts`] is it on a
//! grounded task's simulator (the `uct` and `mc-uct` planners); the
//! learning agent runs it on its learned rules.

mod action_selection;
mod backup;
pub mod config;
mod initializer;
mod model;
mod outcome_selection;
mod recommendation;
mod tree;

pub use config::{
    Backup, Config, DecisionStats, IdsLeaf, Initializer, Recommendation, SearchTotals,
};
pub use model::{Probabilities, SearchModel, ENUMERATION_LIMIT};

use super::actions::ActionSpace;
use super::{check_actions_boolean, reward_is_deterministic, KeyCoder, PlanError, StateKey};
use model::{TaskModel, TaskParts};
use relplan_front::syntax::ast::DistKind;
use relplan_task::ground::{GroundTask, Op};
use relplan_task::sim::policy::Policy;
use relplan_task::sim::{exact_form, SimRng, Simulator};
use rustc_hash::FxHashMap;
use std::time::{Duration, Instant};
use tree::{DNode, Tree};

/// Values closer than this are ties.
const EPS: f64 = 1e-9;

/// The search engine: the tree and what the search keeps between
/// decisions (IDS's caches, the run's totals), over any [`SearchModel`].
pub struct Search {
    cfg: Config,
    discount: f64,
    tree: Tree,
    /// IDS values by (state, top depth, depth left, steps left): the value
    /// and whether it is exact (see [`IdsLeaf::Average`]).
    ids_memo: FxHashMap<(StateKey, u64), (f64, bool)>,
    /// With [`Config::ids_cache`]: per state, IDS's value of each of its
    /// reasonable actions divided by the discounted length of the steps
    /// left when it was searched.
    ids_cache: FxHashMap<StateKey, Box<[f64]>>,
    /// The estimated size of `ids_cache`; it is emptied past a bound.
    ids_cache_bytes: usize,
    ids_left: i64,
    path: Vec<(u32, u32, u32, f64)>,
    /// A next-state buffer.
    next: Vec<f64>,
    /// Simulated steps so far.
    steps: u64,
    /// The last decision's figures.
    pub last: DecisionStats,
    pub totals: SearchTotals,
}

impl Search {
    /// A search with configuration `cfg` on models of discount `discount`.
    pub fn new(cfg: Config, discount: f64) -> Search {
        Search {
            cfg,
            discount,
            tree: Tree::default(),
            ids_memo: FxHashMap::default(),
            ids_cache: FxHashMap::default(),
            ids_cache_bytes: 0,
            ids_left: 0,
            path: Vec::new(),
            next: Vec::new(),
            steps: 0,
            last: DecisionStats::default(),
            totals: SearchTotals::default(),
        }
    }

    pub fn config(&self) -> &Config {
        &self.cfg
    }

    /// Sets the time each decision may take.
    pub fn set_time_per_decision(&mut self, t: Duration) {
        self.cfg.time_per_decision = Some(t);
    }

    /// The root's children after the last decision: action id, visits,
    /// value and whether it is solved.
    pub fn root_children(&self) -> Vec<(u32, u32, f64, bool)> {
        let Some(root) = self.tree.d.first() else {
            return Vec::new();
        };
        root.children
            .clone()
            .map(|c| {
                let c = &self.tree.c[c as usize];
                (c.action, c.visits, c.value, c.solved)
            })
            .collect()
    }

    /// The decision node for `state` with `steps` to go, made if new.
    fn node<M: SearchModel>(&mut self, m: &mut M, state: &[f64], steps: u32) -> u32 {
        let key = m.key_with(state, steps);
        if let Some(&d) = self.tree.tt.get(&key) {
            return d;
        }
        let id = self.tree.d.len() as u32;
        let (mut solved, mut value) = (false, 0.0);
        if let Some(v) = m.leaf(state, steps) {
            solved = true;
            value = v;
        } else if self.cfg.reward_locks {
            if let Some(r) = m.reward_lock(&key[..key.len() - 1], state) {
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

    fn trial<M: SearchModel>(&mut self, m: &mut M, rng: &mut SimRng) -> Result<(), M::Error> {
        let mut path = std::mem::take(&mut self.path);
        path.clear();
        let mut d = 0u32;
        // PROST's -ndn (new decision nodes per trial; `None`: the whole
        // path) and THTS's -sd (the deepest a trial goes; its last node's
        // value is the leaf's).
        let mut new_nodes = 0u32;
        let leaf = loop {
            let node = &self.tree.d[d as usize];
            if node.solved {
                break node.value;
            }
            if !node.expanded {
                self.expand(m, rng, d)?;
                new_nodes += 1;
                let node = &self.tree.d[d as usize];
                if node.solved || self.cfg.new_nodes_per_trial.is_some_and(|n| new_nodes >= n) {
                    break node.value;
                }
            }
            if self
                .cfg
                .max_search_depth
                .is_some_and(|sd| path.len() as u32 >= sd)
            {
                break self.tree.d[d as usize].value;
            }
            let c = self.select(d, rng);
            let (o, child, r) = self.sample(m, rng, d, c)?;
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

    /// Searches from `state` with `steps_left` steps to go and returns the
    /// recommended action's id.
    pub fn decide<M: SearchModel>(
        &mut self,
        m: &mut M,
        state: &[f64],
        steps_left: u64,
        rng: &mut SimRng,
    ) -> u32 {
        let start = Instant::now();
        self.tree.clear();
        self.ids_memo.clear();
        let steps0 = self.steps;
        let steps = steps_left.min(u32::MAX as u64) as u32;
        self.node(m, state, steps);
        let mut trials = 0u64;
        let stopped_by;
        loop {
            let root = &self.tree.d[0];
            if root.solved {
                // Expanded and every child solved, or a terminal or locked
                // root (then any legal action will do).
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
            if let Err(e) = self.trial(m, rng) {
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
            m.legal(state, steps)[0]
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
        action
    }
}

/// 1 + g + ... + g^(n-1).
pub(crate) fn geometric(g: f64, n: u32) -> f64 {
    if g == 1.0 {
        n as f64
    } else {
        (1.0 - g.powi(n as i32)) / (1.0 - g)
    }
}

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

/// THTS on a grounded task: the planners `uct` and `mc-uct`.
pub struct Thts {
    search: Search,
    parts: TaskParts,
    name: String,
    /// The task's action names, for reports.
    action_names: Vec<String>,
    /// Why the configuration was changed for this task, if it was.
    pub notes: Vec<String>,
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
        let parts = TaskParts {
            coder: KeyCoder::new(task),
            space: None,
            act_buf: task.noop(),
            discount: task.discount,
            reward_det: reward_is_deterministic(task),
            terminate: task.terminate_when.clone(),
            probabilities: if exact {
                Probabilities::Factored
            } else if enumerate {
                Probabilities::Enumerated
            } else {
                Probabilities::None
            },
            prune: exact && reward_is_deterministic(task),
            locks: FxHashMap::default(),
            reasonable: FxHashMap::default(),
            lock_checks: 0,
            lock_hits: 0,
        };
        Ok(Thts {
            search: Search::new(cfg, task.discount),
            parts,
            action_names: task.actions.iter().map(|a| a.name.clone()).collect(),
            notes,
            name,
        })
    }

    /// What the search did over the run so far.
    pub fn report(&self) -> crate::report::ThtsReport {
        let t = &self.search.totals;
        crate::report::ThtsReport {
            config: self.search.cfg.clone(),
            decisions: t.decisions,
            trials: t.trials,
            trials_per_decision: t.trials as f64 / t.decisions.max(1) as f64,
            sim_steps: t.sim_steps,
            search_seconds: t.seconds,
            sim_steps_per_second: t.steps_per_second(),
            reward_locks_found: self.parts.lock_hits,
            reward_lock_checks: self.parts.lock_checks,
            errors: t.errors,
            notes: self.notes.clone(),
        }
    }

    pub fn config(&self) -> &Config {
        &self.search.cfg
    }

    /// The last decision's figures.
    pub fn last(&self) -> &DecisionStats {
        &self.search.last
    }

    /// The root's children after the last decision: action set (indices
    /// switched on), visits, value and whether it is solved.
    pub fn root_children(&self) -> Vec<(Vec<u32>, u32, f64, bool)> {
        let Some(space) = &self.parts.space else {
            return Vec::new();
        };
        self.search
            .root_children()
            .into_iter()
            .map(|(a, n, q, solved)| (space.set(a).to_vec(), n, q, solved))
            .collect()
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
        if self.parts.space.is_none() {
            self.parts.space = Some(ActionSpace::new(sim));
        }
        let mut m = TaskModel {
            sim,
            parts: &mut self.parts,
        };
        let a = self.search.decide(&mut m, state, steps_left, rng);
        self.search.totals.reward_locks = self.parts.lock_hits;
        self.parts
            .space
            .as_ref()
            .expect("action space is made on the first decision")
            .write(a, out);
    }

    fn begin_round(&mut self) {
        // Reward locks and legality stay valid across rounds.
    }

    fn set_time_budget(&mut self, budget: Duration) {
        self.search.set_time_per_decision(budget);
    }

    /// The last decision's figures, and the root's children (the actions
    /// switched on, visits, value estimate, solved), best value first.
    fn last_decision(&self) -> Option<serde_json::Value> {
        let mut v = serde_json::to_value(&self.search.last).ok()?;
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
