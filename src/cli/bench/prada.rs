//! `relplan bench prada`: one PRADA plan against the thesis's time.

use std::fmt::Write;
use std::path::Path;
use std::time::Instant;

/// The thesis's PRADA timing (anchors.md: "10⁴ samples in at most about
/// 4 s", cleaning, ch. 3), in seconds.
pub const THESIS_PRADA_SECONDS: f64 = 4.0;
/// The goal for the same plan.
pub const PRADA_GOAL_SECONDS: f64 = 0.2;

/// PRADA's speed: one plan of `samples` sampled sequences of `horizon`
/// actions from the initial state of `instance` in the cleaning domain at
/// `domain` (median of `repeat` plans), on the NDR rules and on the DBN
/// (with `dbn_samples`, scaled to `samples`), against the thesis's figure.
pub fn prada(
    domain: &Path,
    instance: &str,
    samples: usize,
    dbn_samples: usize,
    horizon: usize,
    repeat: usize,
) -> Result<String, crate::CliError> {
    use relplan_plan::prada::{prada, BeliefModel, DbnModel, Params, RuleModel};
    let task = relplan_task::load::load(&[domain.to_path_buf()], Some(instance))?;
    let rules = relplan_front::ndr::read_checked(&domain.join("cleaning.rules"))
        .map_err(|e| crate::CliError::Rendered(e.to_string()))?;
    let mut out = String::new();
    let _ = writeln!(
        out,
        "PRADA: one plan from the initial state of {instance} ({} dirty areas, {} state fluents, {} actions), horizon {horizon}, median of {} plans, one core",
        task.state.iter().filter(|f| f.fluent == "dirty").count(),
        task.state.len(),
        task.actions.len(),
        repeat.max(1)
    );
    let time = |model: &mut dyn BeliefModel,
                n: usize|
     -> Result<(super::timing::Timing, f64), crate::CliError> {
        let b = model.belief_of(&task.init);
        let params = Params {
            samples: n,
            ..Params::default()
        };
        let mut timing = super::timing::Timing::default();
        let mut value = 0.0;
        for k in 0..repeat.max(1) {
            let (w, c) = (Instant::now(), super::timing::cpu_seconds());
            let p = prada(
                model,
                &b,
                horizon,
                &params,
                &mut relplan_task::sim::rng(k as u64),
            )?;
            timing.push(w.elapsed().as_secs_f64(), super::timing::cpu_seconds() - c);
            value = p.value;
        }
        Ok((timing, value))
    };
    let mut rm = RuleModel::new(&task, &rules)?;
    let (timing, v) = time(&mut rm, samples)?;
    let t = timing.median();
    let _ = writeln!(
        out,
        "  NDR rules  {samples:>6} samples {}   {:>6.1}x faster than the thesis's {THESIS_PRADA_SECONDS} s (anchors.md), {:.2}x the goal of {PRADA_GOAL_SECONDS} s: {}   ({} ground rules; plan value {v:.3}; {:.0} sampled steps/s)",
        timing.describe(1e-3, "ms"),
        THESIS_PRADA_SECONDS / t,
        t / PRADA_GOAL_SECONDS,
        timing.verdict(PRADA_GOAL_SECONDS),
        rm.ground_rules().len(),
        (samples * horizon) as f64 / t
    );
    let mut dm = DbnModel::new(&task)?;
    let (timing, v) = time(&mut dm, dbn_samples)?;
    let t = timing.median();
    let scaled = t * samples as f64 / dbn_samples.max(1) as f64;
    let _ = writeln!(
        out,
        "  DBN        {dbn_samples:>6} samples {}   ({:.2} s per {samples} samples, scaled; {:.1}x the thesis's time; plan value {v:.3})",
        timing.describe(1e-3, "ms"),
        scaled,
        scaled / THESIS_PRADA_SECONDS
    );
    Ok(out)
}
