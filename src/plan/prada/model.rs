//! What PRADA plans over, whatever the model: [`BeliefModel`].

use super::{GoalLiteral, PradaError};

/// What PRADA plans over: a *current belief* (one probability per
/// variable) that the planner moves forward action by action and sends
/// back to the start for every sample, the model's actions (each one task
/// action), and the expected reward of a step.
pub trait BeliefModel {
    /// The number of belief variables.
    fn num_vars(&self) -> usize;
    /// The task action index of each model action.
    fn actions(&self) -> &[usize];
    /// The name of a model action.
    fn action_name(&self, action: usize) -> String;
    /// The belief of an observed task state.
    fn belief_of(&self, state: &[f64]) -> Vec<f64>;
    /// Makes `belief` the current belief and the start.
    fn set_start(&mut self, belief: &[f64]) -> Result<(), PradaError>;
    /// Makes the start the current belief again.
    fn restart(&mut self);
    fn belief(&self) -> &[f64];
    /// PRADA's sampling weight of every action in the current belief.
    fn weights(&mut self) -> Result<&[f64], PradaError>;
    /// Moves the current belief one step under `action` (`None`: doing
    /// nothing); returns the step's expected reward.
    fn advance(&mut self, action: Option<usize>) -> Result<f64, PradaError>;
    /// Whether `action` surely applies in the current belief (A-PRADA keeps
    /// a plan only if its first action has a unique covering rule).
    fn surely_applies(&mut self, action: usize) -> Result<bool, PradaError>;
    /// Plan for a goal instead of the task's reward: the reward of a step
    /// is the probability that every literal holds after it (libPRADA's
    /// literal-list reward).
    fn set_goal(&mut self, literals: &[GoalLiteral]) -> Result<(), PradaError>;
    /// Whether doing nothing leaves the belief as it is (then PRADA values
    /// the rest of a horizon from one step).
    fn noop_is_stationary(&self) -> bool {
        true
    }
}

pub(super) fn same_size(belief: &[f64], vars: usize) -> Result<(), PradaError> {
    if belief.len() != vars {
        return Err(PradaError::BeliefSize {
            got: belief.len(),
            want: vars,
        });
    }
    Ok(())
}

/// A literal over belief variables: (variable, value).
pub type Lit = (usize, bool);

pub(super) fn lit_prob(belief: &[f64], (v, pos): Lit) -> f64 {
    if pos {
        belief[v]
    } else {
        1.0 - belief[v]
    }
}

/// `flags[a]` set for the `actions` given, cleared for the others.
pub(super) fn mark(flags: &mut [bool], actions: &[usize]) {
    flags.iter_mut().for_each(|f| *f = false);
    for &a in actions {
        if let Some(f) = flags.get_mut(a) {
            *f = true;
        }
    }
}
