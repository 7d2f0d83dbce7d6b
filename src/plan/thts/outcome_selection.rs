//! Outcome selection: a chance node's outcome sampled from the model
//! (Monte-Carlo), sampled again a few times while it lands on solved
//! outcomes under partial Bellman backups (PROST's unsolved Monte-Carlo),
//! with each new outcome's exact probability where the model gives it.

use super::model::{Probabilities, SearchModel};
use super::tree::Outcome;
use super::{Backup, Search};
use relplan_task::sim::SimRng;

impl Search {
    /// Samples the outcome of chance node `c` under decision node `d`:
    /// returns the outcome's index, the child and the sampled reward.
    pub(super) fn sample<M: SearchModel>(
        &mut self,
        m: &mut M,
        rng: &mut SimRng,
        d: u32,
        c: u32,
    ) -> Result<(u32, u32, f64), M::Error> {
        let state = self.tree.d[d as usize].state.clone();
        let steps = self.tree.d[d as usize].steps;
        let action = self.tree.c[c as usize].action;
        let pb = self.cfg.backup == Backup::PartialBellman;
        let mut next = std::mem::take(&mut self.next);
        let mut tries = 0;
        let result = loop {
            let r = match m.step(&state, action, steps, rng, &mut next) {
                Ok(r) => r,
                Err(e) => break Err(e),
            };
            self.steps += 1;
            let child = self.node(m, &next, steps - 1);
            let o = match self.tree.outcome_of.get(&(c, child)) {
                Some(&o) => {
                    let out = &mut self.tree.c[c as usize].outcomes[o as usize];
                    out.n += 1;
                    out.reward += (r - out.reward) / out.n as f64;
                    o
                }
                None => {
                    let prob = if !pb {
                        0.0
                    } else {
                        match m.probabilities() {
                            Probabilities::Enumerated => {
                                if self.tree.c[c as usize].enumerated.is_none() {
                                    let dist = m.outcome_distribution(&state, action);
                                    self.tree.bytes += dist
                                        .iter()
                                        .map(|(k, _)| {
                                            std::mem::size_of::<(crate::StateKey, f64)>()
                                                + 8 * k.len()
                                        })
                                        .sum::<usize>();
                                    self.tree.c[c as usize].enumerated = Some(dist.into());
                                }
                                // NaN when the step had too many paths: the
                                // chance node then backs up Monte-Carlo means.
                                let key = m.key(&next);
                                let dist =
                                    self.tree.c[c as usize].enumerated.as_deref().unwrap_or(&[]);
                                dist.iter()
                                    .find(|(k, _)| *k == key)
                                    .map_or(f64::NAN, |e| e.1)
                            }
                            Probabilities::Factored => {
                                let p = m
                                    .next_probabilities(&state, action)
                                    .expect("the model said its steps factor");
                                p.iter()
                                    .zip(next.iter())
                                    .map(|(p, v)| if *v != 0.0 { *p } else { 1.0 - p })
                                    .product()
                            }
                            Probabilities::None => f64::NAN,
                        }
                    };
                    let cn = &mut self.tree.c[c as usize];
                    let o = cn.outcomes.len() as u32;
                    cn.outcomes.push(Outcome {
                        child,
                        prob,
                        reward: r,
                        n: 1,
                    });
                    cn.mass += prob;
                    self.tree.outcome_of.insert((c, child), o);
                    self.tree.bytes += std::mem::size_of::<Outcome>() + 32;
                    o
                }
            };
            tries += 1;
            // Unsolved Monte-Carlo: a solved outcome teaches nothing new, so
            // sample again (a few times) while unsolved mass remains.
            let solved = self.tree.d[child as usize].solved;
            if !pb || !solved || tries >= 8 || self.tree.c[c as usize].mass >= 1.0 - 1e-9 {
                break Ok((o, child, r));
            }
        };
        self.next = next;
        result
    }
}
