//! What the learning agent (`relplan_learn::rl`) sets on the rule model:
//! R-MAX's bonuses for rules it does not know, the fluents whose next value
//! it is given, where an episode ends, and the actions it may not choose.

use super::RuleModel;
use crate::prada::model::{mark, BeliefModel};
use crate::prada::PradaError;

impl<'t> RuleModel<'t> {
    /// R-MAX's optimism for rules the agent does not know well enough
    /// (thesis Alg. 6, V-MIN; and REX's R-MAX variant): applying a ground
    /// rule of abstract rule `i` earns `per_rule(i)` more (weighted by the
    /// probability that it is the unique cover), and doing an action whose
    /// rules' contexts do not hold (its default rule) as the first step of
    /// a plan earns `per_action_default(task action)` more, weighted by
    /// 1 − Σ φ_r (not
    /// by 1 − Σ u_r: complementary contexts over an uncertain variable
    /// would leave mass on the default rule that no state has). An action
    /// with a bonus is sampled by PRADA even when it changes nothing.
    /// Resets the belief to the start's.
    pub fn set_bonus(
        &mut self,
        per_rule: &dyn Fn(usize) -> f64,
        per_action_default: &dyn Fn(usize) -> f64,
    ) -> Result<(), PradaError> {
        self.bonus = self.rules.iter().map(|g| per_rule(g.source)).collect();
        self.default_bonus = self.acts.iter().map(|&a| per_action_default(a)).collect();
        let b = self.start.b.clone();
        self.set_start(&b)
    }

    /// State fluents whose next value comes from the task's cpf rather than
    /// from the rules: the bookkeeping of the reward (a goal's
    /// `goal-reward-received` marker), which belongs with the reward the
    /// planner is given, not with the dynamics it learns.
    pub fn set_known_fluents(&mut self, fluents: &[usize]) {
        self.known = fluents.iter().copied().filter(|&v| v < self.ns).collect();
        self.ends_at = self.ends_at.filter(|v| self.known.contains(v));
    }

    /// The episode ends where known fluent `v` (the goal's marker, set the
    /// step after the goal holds) is set next: a step's bonus counts only
    /// as likely as the episode has not ended before it, so that unknown
    /// rules planned after the goal earn nothing (they would never be
    /// tried). `v` must be a known fluent ([`Self::set_known_fluents`]).
    pub fn set_episode_end(&mut self, v: Option<usize>) {
        self.ends_at = v.filter(|v| self.known.contains(v));
    }

    /// Keeps the planner from choosing these model actions (all others
    /// allowed). Resets the belief to the start's.
    pub fn set_forbidden(&mut self, actions: &[usize]) -> Result<(), PradaError> {
        mark(&mut self.forbidden, actions);
        let b = self.start.b.clone();
        self.set_start(&b)
    }

    /// Keeps the planner from choosing these model actions first, in the
    /// start belief (the world refused them in the state the agent is
    /// in). At later steps an action's weight is what the rules give once
    /// a step has changed what they read; a step that changes none of it
    /// leaves the weight at 0. Resets the belief to the start's.
    pub fn set_refused(&mut self, actions: &[usize]) -> Result<(), PradaError> {
        mark(&mut self.refused, actions);
        let b = self.start.b.clone();
        self.set_start(&b)
    }

    /// The ground rule that surely covers model action `a` in the current
    /// belief, if one does.
    pub fn sure_cover(&self, a: usize) -> Option<usize> {
        self.by_action
            .get(a)?
            .iter()
            .copied()
            .find(|&r| self.cur.u[r] >= 1.0 - 1e-9)
    }

    /// The display name of a belief variable (`vehicle-at(l-1-1)`).
    pub fn var_name(&self, v: usize) -> String {
        if v < self.ns {
            self.frontier.sim.task.state[v].name.clone()
        } else {
            self.extra_names[v - self.ns].clone()
        }
    }

    /// The number of the task's state fluents (the first belief variables).
    pub fn num_state_vars(&self) -> usize {
        self.ns
    }
}
