//! `relplan bench learn`: the thesis learner against the thesis's time.

use super::peak_rss;
use std::fmt::Write;
use std::path::Path;

/// The thesis's operator-selection time on Elevators with 25 experiences
/// per action (anchors.md: "over 3 minutes"), in seconds.
pub const THESIS_LEARN_SECONDS: f64 = 180.0;
/// The goal for the same learning run.
pub const LEARN_GOAL_SECONDS: f64 = 10.0;

/// The thesis learner's speed: `per_action` random experiences per action
/// of each instance (median of `repeat` runs, one core), the whole learner
/// (LFIT candidates and operator selection), against the thesis's time;
/// with the learned model's distance on 500 fresh experiences.
pub fn learn(
    domain: &Path,
    instances: &[String],
    per_action: usize,
    repeat: usize,
) -> Result<String, crate::CliError> {
    use relplan_learn::{experience, lfit, operators};
    let skel = relplan_learn::skeleton::Skeleton::from_paths(&[domain.to_path_buf()])?;
    let mut out = String::new();
    let _ = writeln!(
        out,
        "thesis learner (LFIT + operator selection, Alg. 9), {per_action} random experiences per action, median of {} runs, one core",
        repeat.max(1)
    );
    for instance in instances {
        let task = relplan_task::load::load(&[domain.to_path_buf()], Some(instance))?;
        let n = per_action * task.actions.len();
        let exps = experience::record_random(&task, n, 0xBE7C, &mut || {})?;
        let params = lfit::Params::default();
        let (timing, r) = super::timing::Timing::measure(repeat, || {
            lfit::learn(&exps, &skel, &params, &mut |_, _| {})
        });
        let (learned, ground) = r?;
        let t = timing.median();
        let text = operators::to_rddl(&skel, &ground, &learned.operators, "")?;
        let test = experience::record_random(&task, 500, 0x7E57, &mut || {})?;
        let d = relplan_learn::learned_distance(&[domain.to_path_buf()], &text, &task, &test)?;
        let _ = writeln!(
            out,
            "  {instance:<16} {n:>5} experiences {}   {:>6.1}x faster than the thesis's {THESIS_LEARN_SECONDS:.0} s (anchors.md), {:.2}x the goal of {LEARN_GOAL_SECONDS:.0} s: {}   ({} candidates, {} operators, distance {d:.3})",
            timing.describe(1.0, "s"),
            THESIS_LEARN_SECONDS / t,
            t / LEARN_GOAL_SECONDS,
            timing.verdict(LEARN_GOAL_SECONDS),
            learned.candidates,
            learned.operators.len()
        );
    }
    if let Some(rss) = peak_rss() {
        let _ = writeln!(out, "  peak memory       {:>9.0} MB", rss as f64 / 1e6);
    }
    Ok(out)
}
