//! The exact distribution of a step whose draws are discrete: the
//! interpreter runs in [`Mode::Enumerate`], each Bernoulli or Discrete takes
//! the value a replayed choice script gives (kept in a thread-local, touched
//! only in that mode) and the path's probability is multiplied; paths are
//! enumerated depth-first and merged by (next state, reward).

use super::interp::Mode;
use super::table::kernel_value;
use super::{exact_form, rng, Simulator};

/// One outcome of a step, from [`Simulator::outcomes`].
#[derive(Clone, Debug, PartialEq)]
pub struct Outcome {
    pub prob: f64,
    pub next: Vec<f64>,
    pub reward: f64,
}

/// The choices of one path of an exact enumeration of a step's outcomes
/// ([`Simulator::outcomes`]): the choices to replay, and those made.
#[derive(Default)]
pub(super) struct Branches {
    pub(super) script: Vec<usize>,
    /// (choice, number of alternatives with positive probability).
    pub(super) taken: Vec<(usize, usize)>,
    pub(super) prob: f64,
    pub(super) enumerable: bool,
}

thread_local! {
    /// The enumeration in progress on this thread. Only
    /// [`Simulator::outcomes`] sets it up; the interpreter reads it in
    /// [`Mode::Enumerate`] alone, so sampling never touches it.
    static BRANCHES: std::cell::RefCell<Branches> = std::cell::RefCell::default();
}

/// Chooses among alternatives of the given probabilities (summing to
/// `total`), following the enumeration's script; returns the index.
pub(super) fn branch(probs: &[f64], total: f64) -> usize {
    BRANCHES.with(|b| {
        let mut b = b.borrow_mut();
        let alts: Vec<usize> = (0..probs.len()).filter(|&i| probs[i] > 0.0).collect();
        if alts.is_empty() {
            return 0;
        }
        let k = b.taken.len();
        let c = b.script.get(k).copied().unwrap_or(0).min(alts.len() - 1);
        b.taken.push((c, alts.len()));
        b.prob *= probs[alts[c]] / total;
        alts[c]
    })
}

/// Starts a path of an enumeration that replays `script`.
pub(super) fn begin_path(script: Vec<usize>) {
    BRANCHES.with(|b| {
        *b.borrow_mut() = Branches {
            script,
            taken: Vec::new(),
            prob: 1.0,
            enumerable: true,
        }
    });
}

/// Ends the path: the choices it made and its probability.
pub(super) fn end_path() -> Branches {
    BRANCHES.with(|b| std::mem::take(&mut *b.borrow_mut()))
}

/// The script of the path after one that made the choices `taken`:
/// advance the last choice that has alternatives left and drop the
/// choices after it; `None` when every path has been walked.
pub(super) fn next_script(mut taken: Vec<(usize, usize)>) -> Option<Vec<usize>> {
    while let Some(&(c, n)) = taken.last() {
        if c + 1 < n {
            break;
        }
        taken.pop();
    }
    taken.last_mut()?.0 += 1;
    Some(taken.into_iter().map(|(c, _)| c).collect())
}

pub(super) fn unenumerable() {
    BRANCHES.with(|b| b.borrow_mut().enumerable = false);
}

impl<'t> Simulator<'t> {
    /// The exact distribution of the step from `state` under `actions`:
    /// every (next state, reward) with its probability, equal ones merged,
    /// in order of first appearance. Every discrete draw of the step (in
    /// interm fluents, next-state cpfs and the reward, wherever it sits in
    /// an expression) is enumerated, so draws that several fluents share
    /// through an interm fluent stay correlated. `None` when the step draws
    /// from a continuous distribution, or has more than `limit` paths
    /// (choice sequences) before merging.
    pub fn outcomes(
        &mut self,
        state: &[f64],
        actions: &[f64],
        limit: usize,
    ) -> Option<Vec<Outcome>> {
        let mut out: Vec<Outcome> = Vec::new();
        let mut seen: rustc_hash::FxHashMap<(Vec<u64>, u64), usize> = Default::default();
        let mut script: Vec<usize> = Vec::new();
        let mut r = rng(0);
        for _ in 0..limit {
            begin_path(std::mem::take(&mut script));
            self.load(state, Some(actions));
            let reward = self.step_loaded(&mut r, Mode::Enumerate);
            let b = end_path();
            let reward = reward.ok()?;
            if !b.enumerable {
                return None;
            }
            if b.prob > 0.0 {
                let key = (
                    self.next.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
                    reward.to_bits(),
                );
                match seen.get(&key) {
                    Some(&i) => out[i].prob += b.prob,
                    None => {
                        seen.insert(key, out.len());
                        out.push(Outcome {
                            prob: b.prob,
                            next: self.next.clone(),
                            reward,
                        });
                    }
                }
            }
            match next_script(b.taken) {
                None => return Some(out),
                Some(s) => script = s,
            }
        }
        None
    }

    /// The exact probability that each next-state fluent is true, for
    /// boolean tasks whose cpfs sample only at their leaves (an if-then-else
    /// of deterministic conditions ending in Bernoulli, KronDelta or a
    /// deterministic value): the next-state distribution is the product of
    /// these. `None` when the task is not of that form.
    pub fn next_state_probabilities(&mut self, state: &[f64], actions: &[f64]) -> Option<Vec<f64>> {
        if !self.task.is_boolean() || !exact_form(self.task) {
            return None;
        }
        self.load(state, Some(actions));
        let lay = self.lay;
        let mut r = rng(0);
        for (j, k) in self.interm_k.clone().enumerate() {
            let v = kernel_value(
                &self.kernels[k],
                &self.vals,
                lay,
                &mut self.stack,
                &mut r,
                Mode::Sample,
            )
            .ok()?;
            self.vals[lay.interm + j] = v;
        }
        let mut probs = vec![0.0; self.task.state.len()];
        for (i, k) in self.next_k.clone().enumerate() {
            probs[i] = kernel_value(
                &self.kernels[k],
                &self.vals,
                lay,
                &mut self.stack,
                &mut r,
                Mode::Probability,
            )
            .ok()?;
        }
        Some(probs)
    }
}
