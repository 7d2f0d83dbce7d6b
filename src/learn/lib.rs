//! Learning planning models from experience (thesis chapters 4 and 5): the
//! experiences themselves ([`experience`]); Pasula et al.'s learner of NDR
//! rules ([`pasula`]); the thesis learner of operators with action and
//! exogenous effects ([`index`], [`lfit`], [`select`], [`operators`]);
//! learned models written into a [`skeleton`] domain ([`rules_rddl`],
//! [`write`](mod@write)); the learning agent with a teacher in the loop ([`rl`]); and
//! how far a learned model is from the true one (the average variational
//! distance of Eq. 5.4).
//!
//! Invariants: experiences on disk are JSON lines whose literals are the
//! task's fluent names; a model's probability of an experience is computed
//! exactly (by enumerating the step), never estimated by sampling.

pub mod experience;
pub mod index;
pub mod lfit;
pub mod operators;
pub mod pasula;
pub mod rl;
pub mod rules_rddl;
pub mod select;
pub mod skeleton;
pub mod write;

use relplan_task::load::LoadError;

/// Why a model could not be learned, written or measured.
#[derive(Debug, thiserror::Error)]
pub enum LearnError {
    #[error("no experiences to learn from")]
    NoExperiences,
    /// The thesis learner's ω out of its range.
    #[error("ω = {0} variables: give 1 to 8")]
    Omega(usize),
    /// An experience that does not fit the skeleton (which, and why).
    #[error("{0}")]
    Mismatch(String),
    /// The experiences make a problem too large for the learner.
    #[error("{0}")]
    TooLarge(String),
    /// The skeleton cannot be used (its rendered diagnostics, or why).
    #[error("{0}")]
    Skeleton(String),
    /// Learned rules that cannot be written on the skeleton (an action or
    /// fluent it does not have, a rule RDDL cannot say).
    #[error("{0}")]
    Unwritable(String),
    /// What was written does not read back as meant: a bug.
    #[error("internal error: {0}")]
    Internal(String),
    #[error("{0}")]
    Experience(#[from] ExperienceError),
    #[error("{0}")]
    Load(#[from] LoadError),
    /// The learned domain does not ground on the true model's instance.
    #[error("the learned domain does not ground on {instance}: {source}")]
    Ground { instance: String, source: LoadError },
}

use experience::{Codec, Experience, ExperienceError};
use relplan_task::ground::GroundTask;
use relplan_task::sim::Simulator;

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

/// The probability NDR rules give an experience's next state (noise read
/// as no change, as the planners read it), over the objects the experience
/// mentions.
pub fn rules_probability(rules: &relplan_front::ndr::RuleFile, e: &Experience) -> f64 {
    use relplan_front::ndr::semantics::{transition, NState};
    let atom = |l: &String| experience::literal_atom(l);
    let s: NState = e.state.iter().map(atom).collect();
    let next: NState = e.next.iter().map(atom).collect();
    let a = atom(&e.action);
    let mut objects: Vec<String> = s
        .iter()
        .chain(&next)
        .flat_map(|x| x.1.iter().cloned())
        .chain(a.1.iter().cloned())
        .collect();
    objects.sort();
    objects.dedup();
    transition(rules, &s, &a, &objects)
        .into_iter()
        .filter(|(_, n)| *n == next)
        .map(|(p, _)| p)
        .sum()
}

/// [`variational_distance`] between a task and NDR rules.
pub fn rules_distance(
    truth: &GroundTask,
    rules: &relplan_front::ndr::RuleFile,
    exps: &[Experience],
) -> Result<f64, ExperienceError> {
    let ct = Codec::new(truth)?;
    let mut st = Simulator::new(truth);
    let mut total = 0.0;
    let mut n = 0usize;
    for e in exps {
        if let Some(p) = experience::probability(&mut st, &ct, e)? {
            total += (p - rules_probability(rules, e)).abs();
            n += 1;
        }
    }
    Ok(if n == 0 { 0.0 } else { total / n as f64 })
}

/// Grounds a learned RDDL domain on the instances among `paths` (every
/// RDDL file there but the domain, which `learned` replaces).
pub fn ground_learned(
    paths: &[std::path::PathBuf],
    learned: &str,
    instance: &str,
) -> Result<GroundTask, LoadError> {
    let mut texts: Vec<(String, String)> = vec![("learned.rddl".into(), learned.to_string())];
    for f in relplan_task::load::files(paths)? {
        if f.extension().is_none_or(|x| x != "rddl") {
            continue;
        }
        let text = std::fs::read_to_string(&f)
            .map_err(|e| LoadError::Io(format!("{}: {e}", f.display())))?;
        let has_domain = relplan_front::syntax::parser::split_blocks(&text)
            .iter()
            .any(|&(a, b)| text[a..b].trim_start().starts_with("domain"));
        if !has_domain {
            texts.push((f.display().to_string(), text));
        }
    }
    let refs: Vec<(&str, &str)> = texts
        .iter()
        .map(|(a, b)| (a.as_str(), b.as_str()))
        .collect();
    relplan_task::load::load_texts(&refs, instance)
}

/// [`variational_distance`] between the true task and a learned RDDL
/// domain grounded on the same instance (from the files at `paths`).
pub fn learned_distance(
    paths: &[std::path::PathBuf],
    learned: &str,
    truth: &GroundTask,
    exps: &[Experience],
) -> Result<f64, LearnError> {
    let model =
        ground_learned(paths, learned, &truth.instance).map_err(|source| LearnError::Ground {
            instance: truth.instance.clone(),
            source,
        })?;
    let (d, _) = variational_distance(truth, &model, exps)?;
    Ok(d)
}

/// The seed of the fresh random experiences a learned model is measured on
/// (`relplan learn --eval`), fixed so that two models are measured alike.
pub const EVAL_SEED: u64 = 0xE7A1;

/// A learned model, as [`distance_on_fresh`] compares it with the truth.
pub enum Model<'a> {
    /// NDR rules, through their own semantics.
    Rules(&'a relplan_front::ndr::RuleFile),
    /// An RDDL domain, grounded on the truth's instance from the instance
    /// files among `paths`.
    Rddl {
        paths: &'a [std::path::PathBuf],
        text: &'a str,
    },
}

/// The average variational distance between `truth` and `model` on
/// `steps` fresh random experiences of the truth ([`EVAL_SEED`]), and how
/// many experiences that was.
pub fn distance_on_fresh(
    truth: &GroundTask,
    model: Model<'_>,
    steps: usize,
) -> Result<(f64, usize), LearnError> {
    let fresh = experience::record_random(truth, steps, EVAL_SEED, &mut || {})?;
    let d = match model {
        Model::Rules(rules) => rules_distance(truth, rules, &fresh)?,
        Model::Rddl { paths, text } => learned_distance(paths, text, truth, &fresh)?,
    };
    Ok((d, fresh.len()))
}
