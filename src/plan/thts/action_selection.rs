//! Action selection: UCB1 over a decision node's unsolved children,
//! untried ones first, with PROST's guard against starving a child.

use super::{Search, EPS};
use rand::RngExt;
use relplan_task::sim::SimRng;

impl Search {
    /// UCB1 over the unsolved children of `d`; untried ones first, ties
    /// broken at random. A child visited fewer than 1 / `max_visit_ratio`
    /// times as often as its most visited sibling is chosen first.
    pub(super) fn select(&self, d: u32, rng: &mut SimRng) -> u32 {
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
}
