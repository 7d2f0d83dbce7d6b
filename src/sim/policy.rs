//! Baseline policies: noop, and rddlsim's RandomBoolPolicy.

use super::{SimRng, Simulator};
use rand::RngExt;

/// Chooses the actions of one step.
pub trait Policy {
    fn name(&self) -> &str;
    fn act(&mut self, sim: &mut Simulator, state: &[f64], rng: &mut SimRng) -> Vec<f64>;
}

/// Every action at its default (rddlsim's NoopPolicy sends `<actions/>`).
pub struct Noop;

impl Policy for Noop {
    fn name(&self) -> &str {
        "noop"
    }
    fn act(&mut self, sim: &mut Simulator, _state: &[f64], _rng: &mut SimRng) -> Vec<f64> {
        sim.task.noop()
    }
}

/// rddlsim's RandomBoolPolicy: uniform over noop and every legal set of at
/// most max-nondef-actions boolean actions set to true (a set counts when
/// it can be built one action at a time through legal sets, as rddlsim's
/// ActionGenerator builds it). With max-nondef-actions = 1 this is noop and
/// every legal single action.
pub struct RandomBool;

/// Enumerations larger than this fall back to single actions, so a step
/// stays bounded on instances with many concurrent actions.
pub const MAX_ACTION_SETS: u64 = 1_000_000;

impl RandomBool {
    /// The boolean actions whose default is false, by index.
    fn switchable(sim: &Simulator) -> Vec<usize> {
        sim.task
            .actions
            .iter()
            .enumerate()
            .filter(|(_, a)| a.range == crate::ground::Range::Bool && a.default == 0.0)
            .map(|(i, _)| i)
            .collect()
    }

    /// Visits the legal non-empty action sets in a fixed order, each once;
    /// stops early when `visit` returns false. Returns how many it visited.
    fn walk(
        sim: &mut Simulator,
        state: &[f64],
        acts: &mut Vec<f64>,
        cands: &[usize],
        from: usize,
        left: usize,
        visit: &mut dyn FnMut(&[f64]) -> bool,
        count: &mut u64,
    ) -> bool {
        if left == 0 {
            return true;
        }
        for k in from..cands.len() {
            let i = cands[k];
            acts[i] = 1.0;
            if sim.check_actions(state, acts).is_ok() {
                *count += 1;
                if *count > MAX_ACTION_SETS || !visit(acts) {
                    acts[i] = 0.0;
                    return false;
                }
                if !Self::walk(sim, state, acts, cands, k + 1, left - 1, visit, count) {
                    acts[i] = 0.0;
                    return false;
                }
            }
            acts[i] = 0.0;
        }
        true
    }

    /// Noop (index 0) and the legal action sets, as action vectors. For tests
    /// and small instances; `act` does not build this list.
    pub fn candidates(sim: &mut Simulator, state: &[f64]) -> Vec<Vec<f64>> {
        let cands = Self::switchable(sim);
        let limit = sim
            .task
            .max_nondef_actions
            .map(|m| m as usize)
            .unwrap_or(cands.len());
        let mut acts = sim.task.noop();
        let mut out = vec![acts.clone()];
        let mut count = 0;
        Self::walk(
            sim,
            state,
            &mut acts,
            &cands,
            0,
            limit,
            &mut |a| {
                out.push(a.to_vec());
                true
            },
            &mut count,
        );
        out
    }
}

impl Policy for RandomBool {
    fn name(&self) -> &str {
        "random"
    }
    fn act(&mut self, sim: &mut Simulator, state: &[f64], rng: &mut SimRng) -> Vec<f64> {
        let cands = Self::switchable(sim);
        let mut limit = sim
            .task
            .max_nondef_actions
            .map(|m| m as usize)
            .unwrap_or(cands.len());
        let mut acts = sim.task.noop();
        // Count, then walk again to the chosen set.
        let mut count = 0;
        let complete = Self::walk(
            sim,
            state,
            &mut acts,
            &cands,
            0,
            limit,
            &mut |_| true,
            &mut count,
        );
        if !complete {
            tracing::warn!(
                "more than {MAX_ACTION_SETS} legal action sets; choosing among single actions"
            );
            limit = 1;
            count = 0;
            Self::walk(
                sim,
                state,
                &mut acts,
                &cands,
                0,
                limit,
                &mut |_| true,
                &mut count,
            );
        }
        let pick = rng.random_range(0..=count);
        if pick == 0 {
            return sim.task.noop();
        }
        let mut chosen = None;
        let mut seen = 0;
        Self::walk(
            sim,
            state,
            &mut acts,
            &cands,
            0,
            limit,
            &mut |a| {
                if seen + 1 == pick {
                    chosen = Some(a.to_vec());
                    return false;
                }
                seen += 1;
                true
            },
            &mut 0,
        );
        chosen.unwrap_or_else(|| sim.task.noop())
    }
}
/// A policy by name, for the command line.
pub fn by_name(name: &str) -> Option<Box<dyn Policy>> {
    match name {
        "noop" => Some(Box::new(Noop)),
        "random" => Some(Box::new(RandomBool)),
        _ => None,
    }
}
