//! The search tree: decision nodes (a state and its steps to go) shared
//! through a transposition table, so the tree is a DAG, and chance nodes
//! (a decision node's action) with the outcomes seen.

use crate::StateKey;
use rustc_hash::FxHashMap;

pub(super) struct DNode {
    pub(super) state: Box<[f64]>,
    pub(super) steps: u32,
    pub(super) visits: u32,
    pub(super) value: f64,
    pub(super) solved: bool,
    pub(super) expanded: bool,
    pub(super) children: std::ops::Range<u32>,
}

pub(super) struct CNode {
    pub(super) action: u32,
    pub(super) visits: u32,
    pub(super) value: f64,
    pub(super) solved: bool,
    /// Probability mass of the explored outcomes (partial Bellman only).
    pub(super) mass: f64,
    pub(super) outcomes: Vec<Outcome>,
    /// The step's whole distribution over next states, enumerated once when
    /// its first outcome is seen (partial Bellman on tasks that need
    /// enumeration); empty when the step had too many paths.
    pub(super) enumerated: Option<Box<[(StateKey, f64)]>>,
}

pub(super) struct Outcome {
    pub(super) child: u32,
    pub(super) prob: f64,
    /// Mean reward of the step to this outcome.
    pub(super) reward: f64,
    pub(super) n: u32,
}

#[derive(Default)]
pub(super) struct Tree {
    pub(super) d: Vec<DNode>,
    pub(super) c: Vec<CNode>,
    /// Keyed by the state's key with the steps to go as a last word.
    pub(super) tt: FxHashMap<StateKey, u32>,
    pub(super) outcome_of: FxHashMap<(u32, u32), u32>,
    pub(super) bytes: usize,
}

impl Tree {
    pub(super) fn clear(&mut self) {
        self.d.clear();
        self.c.clear();
        self.tt.clear();
        self.outcome_of.clear();
        self.bytes = 0;
    }
}
