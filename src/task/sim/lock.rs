//! PROST's reward locks, by three-valued evaluation of the tables: states
//! from which no reachable state changes the reward; and inert actions,
//! whose effects change nothing.

use super::interp::Mode;
use super::rng;
use super::table::kernel_value;
use super::table::Kernel;
use super::Simulator;
use crate::ground::Op;

impl<'t> Simulator<'t> {
    /// PROST's reward locks: when every state reachable from `state`, under
    /// any actions and any outcomes, gives the same reward, returns that
    /// reward (then the value of `state` is that reward times the steps to
    /// go). Sound and incomplete: reachability is over-approximated by
    /// three-valued (Kleene) evaluation of the tables, with every action
    /// unknown except those whose preconditions (as tables) are false all
    /// over the over-approximation; a cpf that is not a table makes its
    /// fluent unknown, and a reward term that is not a table gives `None`.
    /// For boolean tasks.
    pub fn reward_lock(&mut self, state: &[f64]) -> Option<f64> {
        if !self.task.is_boolean() {
            return None;
        }
        // Per slot of the value buffer: bit 0 "may be false", bit 1 "may be true".
        let mut sets = vec![3u8; self.vals.len()];
        for (i, &v) in state.iter().enumerate() {
            sets[i] = if v != 0.0 { 2 } else { 1 };
        }
        // Code kernels among the readers count as "may hold" (three-valued).
        self.reward_lock_from(sets, &self.precond_readers)
    }

    /// Whether switching on action `i` alone (from noop) in `state` changes
    /// nothing: every next-state cpf and reward group that reads it gives
    /// the same value or probability either way. Answers only from tables
    /// and only when the action feeds no interm fluent and no cpf reads
    /// next values (otherwise `false`, never a wrong `true`). The state must
    /// have been loaded with [`Self::begin_action_checks`].
    pub fn action_is_inert(&mut self, i: usize) -> bool {
        if self.effects.is_none() {
            self.effects = Some(self.effects_by_action());
        }
        let Some(Some(ks)) = self.effects.as_ref().map(|e| e[i].clone()) else {
            return false;
        };
        let slot = self.lay.actions + i;
        let mut r = rng(0);
        for k in ks {
            self.vals[slot] = 0.0;
            let off = kernel_value(
                &self.kernels[k],
                &self.vals,
                self.lay,
                &mut self.stack,
                &mut r,
                Mode::Probability,
            );
            self.vals[slot] = 1.0;
            let on = kernel_value(
                &self.kernels[k],
                &self.vals,
                self.lay,
                &mut self.stack,
                &mut r,
                Mode::Probability,
            );
            self.vals[slot] = self.noop[i];
            match (off, on) {
                (Ok(a), Ok(b)) if a == b => {}
                _ => return false,
            }
        }
        true
    }

    /// Per action, the next-state and reward kernels that read it (all
    /// tables), or `None` when its effect cannot be judged from them.
    pub(super) fn effects_by_action(&self) -> Vec<Option<Vec<usize>>> {
        let lay = self.lay;
        let reads_next = self
            .task
            .next_cpfs
            .iter()
            .any(|c| c.ops.iter().any(|o| matches!(o, Op::Next(_))));
        let mut by: Vec<Option<Vec<usize>>> = vec![Some(Vec::new()); lay.interm - lay.actions];
        for k in self
            .interm_k
            .clone()
            .chain(self.next_k.clone())
            .chain(self.reward_k.clone())
        {
            let is_interm = self.interm_k.contains(&k);
            match &self.kernels[k] {
                Kernel::Table { parents, .. } => {
                    for &p in parents.iter() {
                        let p = p as usize;
                        if (lay.actions..lay.interm).contains(&p) {
                            let e = &mut by[p - lay.actions];
                            if is_interm || reads_next {
                                *e = None;
                            } else if let Some(v) = e {
                                v.push(k);
                            }
                        }
                    }
                }
                Kernel::Code(code) => {
                    for r in code.refs() {
                        if let Op::Action(a) = r {
                            by[a as usize] = None;
                        }
                    }
                }
            }
        }
        by
    }

    pub(super) fn reward_lock_from(
        &self,
        mut sets: Vec<u8>,
        by_action: &[Vec<usize>],
    ) -> Option<f64> {
        let lay = self.lay;
        loop {
            // An action whose preconditions are false in every state of the
            // over-approximation is never taken.
            for (i, ks) in by_action.iter().enumerate() {
                let a = lay.actions + i;
                if ks.is_empty() || self.noop[i] != 0.0 {
                    sets[a] = 3;
                    continue;
                }
                sets[a] = 2;
                let possible = ks.iter().all(|&k| self.kernel_set(k, &sets) & 2 != 0);
                sets[a] = if possible { 3 } else { 1 };
            }
            let reward = self.reward_over(&sets)?;
            for (j, k) in self.interm_k.clone().enumerate() {
                sets[lay.interm + j] = self.kernel_set(k, &sets);
            }
            for &i in &self.task.next_order {
                let k = self.next_k.start + i as usize;
                sets[lay.next + i as usize] = self.kernel_set(k, &sets);
            }
            let mut changed = false;
            for i in 0..lay.actions {
                let merged = sets[i] | sets[lay.next + i];
                changed |= merged != sets[i];
                sets[i] = merged;
            }
            if !changed {
                return Some(reward);
            }
        }
    }

    /// The boolean values kernel `k` can take when its parents range over
    /// `sets` (as a bit set, see [`Self::reward_lock`]).
    pub(super) fn kernel_set(&self, k: usize, sets: &[u8]) -> u8 {
        let Kernel::Table {
            parents,
            table,
            bernoulli,
            ..
        } = &self.kernels[k]
        else {
            return 3;
        };
        let mut out = 0u8;
        table_completions(parents, table, sets, &mut |v| {
            out |= if *bernoulli && v > 0.0 && v < 1.0 {
                3
            } else if v != 0.0 {
                2
            } else {
                1
            };
            out != 3
        });
        out
    }

    /// The reward when it is the same for every completion of `sets`.
    pub(super) fn reward_over(&self, sets: &[u8]) -> Option<f64> {
        let mut total = 0.0;
        for k in self.reward_k.clone() {
            let Kernel::Table { parents, table, .. } = &self.kernels[k] else {
                return None;
            };
            let mut value: Option<f64> = None;
            let mut same = true;
            table_completions(parents, table, sets, &mut |v| {
                match value {
                    None => value = Some(v),
                    Some(w) if (w - v).abs() > 1e-12 => same = false,
                    _ => {}
                }
                same
            });
            if !same {
                return None;
            }
            total += value.unwrap_or(0.0);
        }
        Some(total)
    }
}

/// Calls `visit` with the table entry of every assignment of the parents
/// that `sets` allows, until it returns false.
pub(super) fn table_completions(
    parents: &[u32],
    table: &[f64],
    sets: &[u8],
    visit: &mut dyn FnMut(f64) -> bool,
) {
    let (mut base, mut free) = (0usize, 0usize);
    for (bit, &p) in parents.iter().enumerate() {
        match sets[p as usize] {
            2 => base |= 1 << bit,
            3 => free |= 1 << bit,
            _ => {}
        }
    }
    // Every submask of `free`, counting down.
    let mut sub = free;
    loop {
        if !visit(table[base | sub]) {
            return;
        }
        if sub == 0 {
            return;
        }
        sub = (sub - 1) & free;
    }
}
