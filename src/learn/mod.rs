//! Learning planning models from experience (thesis chapter 5): the
//! experiences themselves (`experience`), and how far a learned model is
//! from the true one (the average variational distance of Eq. 5.4).
//!
//! Invariants: experiences on disk are JSON lines whose literals are the
//! task's fluent names; a model's probability of an experience is computed
//! exactly (by enumerating the step), never estimated by sampling.

pub mod experience;

use crate::ground::GroundTask;
use crate::sim::Simulator;
use experience::{Codec, Experience, ExperienceError};

/// The average variational distance between two models of the same
/// fluents on fresh experiences (thesis Eq. 5.4, after Pasula et al.):
/// `(1/|E|) Σ_e |P(e | truth) − P(e | learned)|`, where P(e | M) is the
/// probability M gives the experience's next state after its state and
/// action. Experiences a model cannot enumerate are skipped (and counted in
/// the second value).
pub fn variational_distance(
    truth: &GroundTask,
    learned: &GroundTask,
    exps: &[Experience],
) -> Result<(f64, usize), ExperienceError> {
    let (ct, cl) = (Codec::new(truth)?, Codec::new(learned)?);
    let (mut st, mut sl) = (Simulator::new(truth), Simulator::new(learned));
    let mut total = 0.0;
    let mut n = 0usize;
    let mut skipped = 0usize;
    for e in exps {
        match (
            experience::probability(&mut st, &ct, e)?,
            experience::probability(&mut sl, &cl, e)?,
        ) {
            (Some(p), Some(q)) => {
                total += (p - q).abs();
                n += 1;
            }
            _ => skipped += 1,
        }
    }
    Ok((if n == 0 { 0.0 } else { total / n as f64 }, skipped))
}
