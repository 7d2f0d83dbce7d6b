//! The legal action sets of a state, interned so that search nodes hold
//! small ids.

use super::{KeyCoder, StateKey};
use relplan_task::sim::policy::RandomBool;
use relplan_task::sim::Simulator;
use rustc_hash::FxHashMap;
use std::rc::Rc;

/// Interned action sets (the boolean actions switched on, by index) and a
/// per-state cache of which are legal.
pub struct ActionSpace {
    sets: Vec<Box<[u32]>>,
    ids: FxHashMap<Box<[u32]>, u32>,
    switchable: Vec<usize>,
    limit: usize,
    noop: Vec<f64>,
    cache: FxHashMap<StateKey, Rc<[u32]>>,
    /// Cached states above this are forgotten (the cache is a speed-up).
    pub cache_cap: usize,
}

/// Action set 0 is noop (nothing switched on).
pub const NOOP: u32 = 0;

impl ActionSpace {
    pub fn new(sim: &Simulator) -> ActionSpace {
        let switchable = RandomBool::switchable(sim);
        let limit = RandomBool::limit(sim, switchable.len());
        let mut s = ActionSpace {
            sets: Vec::new(),
            ids: FxHashMap::default(),
            switchable,
            limit,
            noop: sim.task.noop(),
            cache: FxHashMap::default(),
            cache_cap: 1 << 20,
        };
        s.intern(&[]);
        s
    }

    fn intern(&mut self, set: &[u32]) -> u32 {
        if let Some(&id) = self.ids.get(set) {
            return id;
        }
        let id = self.sets.len() as u32;
        self.sets.push(set.into());
        self.ids.insert(set.into(), id);
        id
    }

    /// The action indices switched on by set `id`.
    pub fn set(&self, id: u32) -> &[u32] {
        &self.sets[id as usize]
    }

    /// Writes the action vector of set `id` into `out`.
    pub fn write(&self, id: u32, out: &mut [f64]) {
        out.copy_from_slice(&self.noop);
        for &i in self.set(id) {
            out[i as usize] = 1.0;
        }
    }

    /// The legal action sets in `state`: noop first (when legal), then
    /// rddlsim's candidate sets by size (see `RandomBool::legal_sets`). Never empty: when nothing
    /// is legal, noop is returned alone (the simulator will report why).
    pub fn legal(&mut self, sim: &mut Simulator, coder: &KeyCoder, state: &[f64]) -> Rc<[u32]> {
        let key = coder.key(state);
        if let Some(l) = self.cache.get(&key) {
            return l.clone();
        }
        let l = self.compute(sim, state);
        if self.cache.len() >= self.cache_cap {
            self.cache.clear();
        }
        self.cache.insert(key, l.clone());
        l
    }

    fn compute(&mut self, sim: &mut Simulator, state: &[f64]) -> Rc<[u32]> {
        sim.begin_action_checks(state);
        let mut out = Vec::new();
        if sim.preconditions_hold() {
            out.push(NOOP);
        }
        // rddlsim's candidate sets, whatever the order the actions are
        // declared in; where there are too many to list, the sets built in
        // increasing index order, up to the walk's cap.
        let found: Vec<Vec<u32>> = match RandomBool::legal_sets(sim, &self.switchable, self.limit) {
            Some(sets) => sets,
            None => {
                let mut found = Vec::new();
                let mut set = Vec::new();
                RandomBool::walk(
                    sim,
                    &self.switchable,
                    0,
                    self.limit,
                    &mut set,
                    &mut |s| {
                        found.push(s.iter().map(|&i| i as u32).collect());
                        true
                    },
                    &mut 0,
                );
                found
            }
        };
        for f in found {
            out.push(self.intern(&f));
        }
        if out.is_empty() {
            out.push(NOOP);
        }
        out.into()
    }

    /// Forgets the legality cache (the interned sets stay).
    pub fn clear_cache(&mut self) {
        self.cache.clear();
    }

    pub fn cache_len(&self) -> usize {
        self.cache.len()
    }
}
