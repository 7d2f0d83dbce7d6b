//! Initialization: a new decision node gives every reasonable action a
//! first value: none, the return of one random walk, or IDS, iterative
//! deepening on the most-likely determinization (PROST's heuristic), with
//! its per-state cache. A node with one step to go and a deterministic
//! reward is valued exactly.

use super::model::SearchModel;
use super::tree::CNode;
use super::{geometric, IdsLeaf, Initializer, Search};
use rand::RngExt;
use relplan_task::sim::SimRng;

/// The estimated size at which [`super::Config::ids_cache`] starts again.
const IDS_CACHE_BYTES: usize = 256 << 20;

impl Search {
    pub(super) fn expand<M: SearchModel>(
        &mut self,
        m: &mut M,
        rng: &mut SimRng,
        d: u32,
    ) -> Result<(), M::Error> {
        let state = self.tree.d[d as usize].state.clone();
        let steps = self.tree.d[d as usize].steps;
        let legal = m.reasonable(&state, steps);
        let mut init: Vec<(f64, bool, u32)> = Vec::with_capacity(legal.len());
        if steps == 1 && m.deterministic_reward() {
            let mut next = std::mem::take(&mut self.next);
            for &a in legal.iter() {
                let r = m.step(&state, a, steps, rng, &mut next)?;
                self.steps += 1;
                init.push((r, true, 1));
            }
            self.next = next;
        } else {
            match self.cfg.init {
                Initializer::None => init.extend(legal.iter().map(|_| (0.0, false, 0))),
                Initializer::RandomWalk => {
                    for &a in legal.iter() {
                        let v = self.random_walk(m, rng, &state, a, steps)?;
                        init.push((v, false, self.cfg.init_weight));
                    }
                }
                Initializer::Ids => {
                    let qs = if self.cfg.ids_cache {
                        self.ids_cached(m, &state, steps, &legal)?
                    } else {
                        self.ids(m, &state, steps, &legal)?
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

    fn random_walk<M: SearchModel>(
        &mut self,
        m: &mut M,
        rng: &mut SimRng,
        state: &[f64],
        first: u32,
        steps: u32,
    ) -> Result<f64, M::Error> {
        let mut s = state.to_vec();
        let mut next = Vec::with_capacity(s.len());
        let mut a = first;
        let (mut total, mut disc) = (0.0, 1.0);
        for t in 0..steps {
            if t > 0 {
                if m.leaf(&s, steps - t).is_some() {
                    break;
                }
                let legal = m.legal(&s, steps - t);
                a = legal[rng.random_range(0..legal.len())];
            }
            let r = m.step(&s, a, steps - t, rng, &mut next)?;
            self.steps += 1;
            total += disc * r;
            disc *= self.discount;
            s.copy_from_slice(&next);
        }
        Ok(total)
    }

    /// [`Search::ids`] through the state cache of
    /// [`super::Config::ids_cache`]: a state's values are searched once,
    /// kept per unit of the discounted steps left, and scaled to the steps
    /// left whenever it comes again.
    fn ids_cached<M: SearchModel>(
        &mut self,
        m: &mut M,
        state: &[f64],
        steps: u32,
        legal: &[u32],
    ) -> Result<Vec<f64>, M::Error> {
        let key = m.key(state);
        let length = geometric(self.discount, steps);
        if let Some(per_step) = self.ids_cache.get(&key) {
            if per_step.len() == legal.len() {
                return Ok(per_step.iter().map(|v| v * length).collect());
            }
        }
        let qs = self.ids(m, state, steps, legal)?;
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
    fn ids<M: SearchModel>(
        &mut self,
        m: &mut M,
        state: &[f64],
        steps: u32,
        legal: &[u32],
    ) -> Result<Vec<f64>, M::Error> {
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
                match self.dls_q(m, state, a, depth, steps, (depth, scale))? {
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
    fn dls_q<M: SearchModel>(
        &mut self,
        m: &mut M,
        state: &[f64],
        a: u32,
        depth: u32,
        steps: u32,
        top: (u32, f64),
    ) -> Result<Option<(f64, bool)>, M::Error> {
        self.ids_left -= 1;
        if self.ids_left < 0 {
            return Ok(None);
        }
        let mut next = Vec::with_capacity(state.len());
        let r = m.step_most_likely(state, a, steps, &mut next)?;
        self.steps += 1;
        if steps <= 1 {
            return Ok(Some((r, true)));
        }
        if let Some(v) = m.leaf(&next, steps - 1) {
            return Ok(Some((r + self.discount * v, true)));
        }
        let next_key = m.key(&next);
        if self.cfg.reward_locks {
            if let Some(lock) = m.reward_lock(&next_key, &next) {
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
        let legal = m.reasonable(&next, steps - 1);
        let mut best = (f64::NEG_INFINITY, true);
        for &b in legal.iter() {
            match self.dls_q(m, &next, b, depth - 1, steps - 1, top)? {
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
}
