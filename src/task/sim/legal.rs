//! Legality: action preconditions and state invariants, checked on the
//! loaded values, naming the violated constraint.

use super::interp::Mode;
use super::table::kernel_value;
use super::table::Kernel;
use super::{Simulator, Violation};
use crate::ground::Op;

impl<'t> Simulator<'t> {
    /// Checks max-nondef-actions, the action preconditions and the
    /// state-action constraints.
    pub fn check_actions(&mut self, state: &[f64], actions: &[f64]) -> Result<(), Violation> {
        if let Some(max) = self.task.max_nondef_actions {
            let set = actions
                .iter()
                .zip(&self.noop)
                .filter(|(v, d)| *v != *d)
                .count();
            if set > max as usize {
                return Err(Violation::TooManyActions { set, max });
            }
        }
        if self.precond_k.is_empty() {
            return Ok(());
        }
        self.load(state, Some(actions));
        self.check(self.precond_k.clone(), &self.task.preconditions)
    }

    /// Starts a series of legality checks of action sets in one state: the
    /// state and noop are loaded once, then actions are toggled with
    /// [`Self::set_action`] and checked with [`Self::preconditions_hold`]
    /// (which does not count max-nondef-actions: the caller does).
    pub fn begin_action_checks(&mut self, state: &[f64]) {
        self.load(state, None);
    }

    pub fn set_action(&mut self, i: usize, v: f64) {
        self.vals[self.lay.actions + i] = v;
    }

    /// Whether the action preconditions and state-action constraints hold
    /// for the loaded state and actions.
    pub fn preconditions_hold(&mut self) -> bool {
        self.precond_k.clone().all(|k| self.kernel_true(k))
    }

    /// How many preconditions (conjuncts, as the task splits them) the
    /// loaded state and actions violate.
    pub fn preconditions_violated(&mut self) -> usize {
        self.precond_k
            .clone()
            .filter(|&k| !self.kernel_true(k))
            .count()
    }

    /// Whether the preconditions hold after action `i` was switched on,
    /// given that they held before it was: only the constraints that read
    /// `i` can have changed, so only those are evaluated (the legal-action
    /// enumerations call this once per candidate).
    pub fn preconditions_hold_with(&mut self, i: usize) -> bool {
        (0..self.precond_readers[i].len()).all(|j| {
            let k = self.precond_readers[i][j];
            self.kernel_true(k)
        })
    }

    /// Whether the task has any action precondition or state-action
    /// constraint (when not, every action set within max-nondef-actions is
    /// legal).
    pub fn has_preconditions(&self) -> bool {
        !self.precond_k.is_empty()
    }

    /// Whether a constraint kernel is true on the loaded values.
    pub(super) fn kernel_true(&mut self, k: usize) -> bool {
        kernel_value(
            &self.kernels[k],
            &self.vals,
            self.lay,
            &mut self.stack,
            &mut self.check_rng,
            Mode::Sample,
        )
        .unwrap_or(0.0)
            != 0.0
    }

    /// For each action, every precondition kernel (table or code) that
    /// reads it.
    pub(super) fn precondition_readers(&self) -> Vec<Vec<usize>> {
        let lay = self.lay;
        let mut by = vec![Vec::new(); lay.interm - lay.actions];
        for k in self.precond_k.clone() {
            match &self.kernels[k] {
                Kernel::Table { parents, .. } => {
                    for &p in parents.iter() {
                        let p = p as usize;
                        if (lay.actions..lay.interm).contains(&p) {
                            by[p - lay.actions].push(k);
                        }
                    }
                }
                Kernel::Code(code) => {
                    for r in code.refs() {
                        if let Op::Action(a) = r {
                            by[a as usize].push(k);
                        }
                    }
                }
            }
        }
        for v in &mut by {
            v.sort_unstable();
            v.dedup();
        }
        by
    }

    /// Checks the state invariants.
    pub fn check_invariants(&mut self, state: &[f64]) -> Result<(), Violation> {
        if self.invariant_k.is_empty() {
            return Ok(());
        }
        self.load(state, None);
        self.check(self.invariant_k.clone(), &self.task.invariants)
    }

    /// Constraints are checked before the step (as rddlsim does), so they
    /// see no interm values.
    pub(super) fn check(
        &mut self,
        ks: std::ops::Range<usize>,
        cs: &[crate::ground::Constraint],
    ) -> Result<(), Violation> {
        for (j, k) in ks.enumerate() {
            if !self.kernel_true(k) {
                let c = &cs[j];
                return Err(Violation::Constraint {
                    kind: c.kind,
                    text: c.text.clone(),
                });
            }
        }
        Ok(())
    }
}
