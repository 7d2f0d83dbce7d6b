//! Baseline policies: noop, and rddlsim's RandomBoolPolicy.

use super::{SimRng, Simulator};
use rand::RngExt;

/// Chooses the actions of one step.
pub trait Policy {
    fn name(&self) -> &str;
    /// Writes the actions for `state` into `out` (as long as the task's
    /// action list). `steps_left` counts this step: 1 on the last step of
    /// a round.
    fn act(
        &mut self,
        sim: &mut Simulator,
        state: &[f64],
        steps_left: u64,
        rng: &mut SimRng,
        out: &mut [f64],
    );
    /// Called before the first step of each round.
    fn begin_round(&mut self) {}
    /// The time the next decision may take (a client budgets it from the
    /// server's time left); policies that do not search ignore it.
    fn set_time_budget(&mut self, _budget: std::time::Duration) {}
    /// What the last decision of a searching policy did (its trials, root
    /// value, why it stopped), for step traces.
    fn last_decision(&self) -> Option<serde_json::Value> {
        None
    }
}

/// Every action at its default (rddlsim's NoopPolicy sends `<actions/>`).
pub struct Noop;

impl Policy for Noop {
    fn name(&self) -> &str {
        "noop"
    }
    fn act(
        &mut self,
        sim: &mut Simulator,
        _state: &[f64],
        _steps_left: u64,
        _rng: &mut SimRng,
        out: &mut [f64],
    ) {
        for (o, a) in out.iter_mut().zip(&sim.task.actions) {
            *o = a.default;
        }
    }
}

/// rddlsim's RandomBoolPolicy: uniform over noop and every legal set of at
/// most max-nondef-actions boolean actions set to true (a set counts when
/// it can be built one action at a time through legal sets, as rddlsim's
/// ActionGenerator builds it). With max-nondef-actions = 1 this is noop and
/// every legal single action.
#[derive(Default)]
pub struct RandomBool {
    switchable: Vec<usize>,
    chosen: Vec<usize>,
}

/// Enumerations larger than this fall back to single actions, so a step
/// stays bounded on instances with many concurrent actions.
pub const MAX_ACTION_SETS: u64 = 1_000_000;

impl RandomBool {
    pub fn new() -> RandomBool {
        RandomBool::default()
    }

    /// The boolean actions whose default is false, by index.
    pub fn switchable(sim: &Simulator) -> Vec<usize> {
        sim.task
            .actions
            .iter()
            .enumerate()
            .filter(|(_, a)| a.range == crate::ground::Range::Bool && a.default == 0.0)
            .map(|(i, _)| i)
            .collect()
    }

    /// Visits the legal non-empty action sets (as the indices set, in
    /// increasing order), each once; stops when `visit` returns false or
    /// after [`MAX_ACTION_SETS`]. Returns whether it finished.
    pub fn walk(
        sim: &mut Simulator,
        cands: &[usize],
        from: usize,
        left: usize,
        set: &mut Vec<usize>,
        visit: &mut dyn FnMut(&[usize]) -> bool,
        count: &mut u64,
    ) -> bool {
        let legal = sim.preconditions_hold();
        Self::walk_in(sim, cands, from, left, set, visit, count, legal)
    }

    /// `legal`: whether the actions switched on so far are legal; then a
    /// candidate needs only the constraints that read it checked.
    #[allow(clippy::too_many_arguments)]
    fn walk_in(
        sim: &mut Simulator,
        cands: &[usize],
        from: usize,
        left: usize,
        set: &mut Vec<usize>,
        visit: &mut dyn FnMut(&[usize]) -> bool,
        count: &mut u64,
        legal: bool,
    ) -> bool {
        if left == 0 {
            return true;
        }
        for k in from..cands.len() {
            let i = cands[k];
            sim.set_action(i, 1.0);
            set.push(i);
            let ok = if legal {
                sim.preconditions_hold_with(i)
            } else {
                sim.preconditions_hold()
            };
            let go_on = !ok || {
                *count += 1;
                *count <= MAX_ACTION_SETS
                    && visit(set)
                    && Self::walk_in(sim, cands, k + 1, left - 1, set, visit, count, true)
            };
            set.pop();
            sim.set_action(i, 0.0);
            if !go_on {
                return false;
            }
        }
        true
    }

    /// How many actions may be non-default at once (the task's max-nondef-actions, at most `cands`).
    pub fn limit(sim: &Simulator, cands: usize) -> usize {
        sim.task
            .max_nondef_actions
            .map(|m| m as usize)
            .unwrap_or(cands)
            .min(cands)
    }

    /// Noop (first) and the legal action sets, as action vectors. For tests
    /// and small instances; `act` does not build this list.
    pub fn candidates(sim: &mut Simulator, state: &[f64]) -> Vec<Vec<f64>> {
        let cands = Self::switchable(sim);
        let limit = Self::limit(sim, cands.len());
        let noop = sim.task.noop();
        let mut out = vec![noop.clone()];
        sim.begin_action_checks(state);
        let mut set = Vec::new();
        Self::walk(
            sim,
            &cands,
            0,
            limit,
            &mut set,
            &mut |s| {
                let mut a = noop.clone();
                for &i in s {
                    a[i] = 1.0;
                }
                out.push(a);
                true
            },
            &mut 0,
        );
        out
    }
}

impl Policy for RandomBool {
    fn name(&self) -> &str {
        "random"
    }
    fn act(
        &mut self,
        sim: &mut Simulator,
        state: &[f64],
        _steps_left: u64,
        rng: &mut SimRng,
        out: &mut [f64],
    ) {
        Noop.act(sim, state, 0, rng, out);
        if self.switchable.is_empty() {
            self.switchable = Self::switchable(sim);
        }
        let cands = std::mem::take(&mut self.switchable);
        let mut limit = Self::limit(sim, cands.len());
        if limit == 1 && !sim.has_preconditions() {
            // Every single action is legal: the walk would count them all
            // and visit them in order; choose the same one directly.
            // Drawn as a u64, as the walk's count is, for the same choices.
            let pick = rng.random_range(0..=cands.len() as u64) as usize;
            if pick > 0 {
                out[cands[pick - 1]] = 1.0;
            }
            self.switchable = cands;
            return;
        }
        sim.begin_action_checks(state);
        let mut set = Vec::new();
        // Count, then walk again to the chosen set.
        let mut count = 0;
        if !Self::walk(sim, &cands, 0, limit, &mut set, &mut |_| true, &mut count) {
            tracing::warn!(
                "more than {MAX_ACTION_SETS} legal action sets; choosing among single actions"
            );
            limit = 1;
            count = 0;
            Self::walk(sim, &cands, 0, limit, &mut set, &mut |_| true, &mut count);
        }
        let pick = rng.random_range(0..=count);
        if pick > 0 {
            let mut seen = 0;
            let chosen = &mut self.chosen;
            chosen.clear();
            Self::walk(
                sim,
                &cands,
                0,
                limit,
                &mut set,
                &mut |s| {
                    seen += 1;
                    if seen == pick {
                        chosen.extend_from_slice(s);
                        return false;
                    }
                    true
                },
                &mut 0,
            );
            for &i in chosen.iter() {
                out[i] = 1.0;
            }
        }
        self.switchable = cands;
    }
}

relplan_front::choices! {
    /// The baseline policies, by name.
    pub enum PolicyKind: "policy" {
        /// Every action at its default.
        Noop = "noop",
        /// Uniform over noop and each legal action set, as rddlsim's
        /// RandomBoolPolicy.
        Random = "random",
    }
}

impl PolicyKind {
    /// The policy.
    pub fn build(self) -> Box<dyn Policy> {
        match self {
            PolicyKind::Noop => Box::new(Noop),
            PolicyKind::Random => Box::new(RandomBool::new()),
        }
    }
}

/// A policy by name.
pub fn by_name(name: &str) -> Option<Box<dyn Policy>> {
    name.parse::<PolicyKind>().ok().map(PolicyKind::build)
}
