//! Seeded runs of a policy over many rounds.

use super::policy::Policy;
use super::{rng, SimError, Simulator};
use crate::ground::GroundTask;
use serde::Serialize;

/// Steps of a round when the horizon is not fixed (`pos-inf` or
/// `terminate-when`), so that a run always ends.
pub const UNBOUNDED_ROUND_CAP: u64 = 10_000;

#[derive(Clone, Debug, Serialize)]
pub struct RunStats {
    pub instance: String,
    pub policy: String,
    /// Rounds played (fewer than asked only after Ctrl-C).
    pub rounds: usize,
    pub seed: u64,
    /// Discounted return of each round.
    pub returns: Vec<f64>,
    pub mean: f64,
    pub sd: f64,
    pub se: f64,
    pub steps: u64,
    pub seconds: f64,
    pub steps_per_second: f64,
}

pub use crate::stats::summary;

/// Runs `rounds` rounds from the initial state. Round `r` samples from a
/// generator seeded with `seed` and `r`, and the policy from another, so a
/// round's outcome does not depend on how many rounds came before.
pub fn run(
    task: &GroundTask,
    policy: &mut dyn Policy,
    rounds: usize,
    seed: u64,
) -> Result<RunStats, SimError> {
    run_with(task, policy, rounds, seed, &mut |_, _| {})
}

/// One step of a run, as [`run_traced`] reports it.
pub struct Step<'a> {
    pub round: usize,
    /// 0 for the first step of a round.
    pub step: u64,
    pub state: &'a [f64],
    pub actions: &'a [f64],
    pub reward: f64,
    pub next: &'a [f64],
    pub policy: &'a dyn Policy,
}

impl Step<'_> {
    /// The step as one line of `relplan plan --trace`: round and step
    /// (1-based), the actions taken (booleans by name, others with their
    /// value), the reward, the state fluents that changed, and what the
    /// policy's search did for this decision.
    pub fn trace(&self, task: &GroundTask) -> serde_json::Value {
        let actions: Vec<serde_json::Value> = task
            .actions
            .iter()
            .zip(self.actions)
            .filter(|(a, v)| **v != a.default)
            .map(|(a, v)| match a.range {
                crate::ground::Range::Bool => serde_json::json!(a.name),
                _ => serde_json::json!({ "action": a.name, "value": v }),
            })
            .collect();
        let changed: Vec<serde_json::Value> = task
            .state
            .iter()
            .zip(self.state.iter().zip(self.next))
            .filter(|(_, (a, b))| a != b)
            .map(|(f, (a, b))| serde_json::json!({ "fluent": f.name, "from": a, "to": b }))
            .collect();
        serde_json::json!({
            "round": self.round + 1,
            "step": self.step + 1,
            "actions": actions,
            "reward": self.reward,
            "changed": changed,
            "decision": self.policy.last_decision(),
        })
    }
}

/// [`run`], calling `on_round(round, return)` after each round (for
/// progress bars and logs).
pub fn run_with(
    task: &GroundTask,
    policy: &mut dyn Policy,
    rounds: usize,
    seed: u64,
    on_round: &mut dyn FnMut(usize, f64),
) -> Result<RunStats, SimError> {
    run_traced(task, policy, rounds, seed, on_round, None)
}

/// [`run_with`], also calling `on_step` after every step (for traces).
/// The trace does not change the run: the same seed gives the same steps.
pub fn run_traced(
    task: &GroundTask,
    policy: &mut dyn Policy,
    rounds: usize,
    seed: u64,
    on_round: &mut dyn FnMut(usize, f64),
    mut on_step: Option<&mut dyn FnMut(&Step)>,
) -> Result<RunStats, SimError> {
    // Precomputing the tables is not part of the timed run.
    let mut sim = Simulator::new(task);
    let mut returns = Vec::with_capacity(rounds.min(1 << 16));
    let mut steps = 0u64;
    let start = std::time::Instant::now();
    let horizon = task.horizon.unwrap_or(UNBOUNDED_ROUND_CAP);
    let mut state = task.init.clone();
    let mut actions = task.noop();
    for r in 0..rounds {
        // Ctrl-C: the rounds played so far are the run.
        if crate::interrupt::stop_here() {
            break;
        }
        let mut sim_rng = rng(seed
            .wrapping_mul(0x9E37_79B9_7F4A_7C15)
            .wrapping_add(2 * r as u64));
        let mut pol_rng = rng(seed
            .wrapping_mul(0x9E37_79B9_7F4A_7C15)
            .wrapping_add(2 * r as u64 + 1));
        state.copy_from_slice(&task.init);
        let mut total = 0.0;
        let mut discount = 1.0;
        policy.begin_round();
        for t in 0..horizon {
            if let Some(t) = &task.terminate_when {
                if sim.evaluate(&t.ops, &state) != 0.0 {
                    break;
                }
            }
            policy.act(&mut sim, &state, horizon - t, &mut pol_rng, &mut actions);
            let reward = sim.step_checked(&state, &actions, &mut sim_rng)?;
            total += discount * reward;
            discount *= task.discount;
            if let Some(f) = on_step.as_mut() {
                f(&Step {
                    round: r,
                    step: t,
                    state: &state,
                    actions: &actions,
                    reward,
                    next: &sim.next,
                    policy: &*policy,
                });
            }
            std::mem::swap(&mut state, &mut sim.next);
            steps += 1;
        }
        returns.push(total);
        on_round(r, total);
    }
    let seconds = start.elapsed().as_secs_f64();
    let (mean, sd, se) = summary(&returns);
    Ok(RunStats {
        instance: task.instance.clone(),
        policy: policy.name().to_string(),
        rounds: returns.len(),
        seed,
        returns,
        mean,
        sd,
        se,
        steps,
        seconds,
        steps_per_second: if seconds > 0.0 {
            steps as f64 / seconds
        } else {
            f64::INFINITY
        },
    })
}
