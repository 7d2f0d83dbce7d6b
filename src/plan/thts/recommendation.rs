//! Recommendation: the root action played once the search stops, the most
//! visited (ties by value) or the best valued (ties by visits), remaining
//! ties broken at random.

use super::tree::CNode;
use super::{Recommendation, Search, EPS};
use rand::RngExt;
use relplan_task::sim::SimRng;

impl Search {
    pub(super) fn recommend(&self, rng: &mut SimRng) -> u32 {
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
}
