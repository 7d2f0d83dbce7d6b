//! Backups: a decision node takes its best child's value (and is solved
//! when every child is); a chance node takes the running mean of its
//! trials' returns (Monte-Carlo) or the probability-weighted mean of its
//! explored outcomes' values (partial Bellman, DP-UCT), solved when every
//! outcome is and their mass is whole.

use super::{Backup, Search};

impl Search {
    pub(super) fn update_decision(&mut self, d: u32) {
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

    pub(super) fn update_chance(&mut self, c: u32, ret: f64) {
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
                // An outcome whose probability could not be had.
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
}
