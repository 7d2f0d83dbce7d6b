//! Translation, experience recording and the learners.

use super::*;

/// Translates files as `relplan convert` does: PPDDL problems to RDDL
/// (`to="rddl"`: a domain file and an instance file per problem), or an
/// RDDL instance (or NDR rule files) to PPDDL (`to="ppddl"`). Returns a
/// dict of file name to text; nothing is written.
#[pyfunction]
#[pyo3(signature = (files, to, instance=None))]
pub(crate) fn convert(
    py: Python<'_>,
    files: Vec<PathBuf>,
    to: &str,
    instance: Option<String>,
) -> PyResult<Vec<(String, String)>> {
    let lang = match to.to_ascii_lowercase().as_str() {
        "rddl" => relplan_front::Language::Rddl,
        "ppddl" | "pddl" => relplan_front::Language::Ppddl,
        other => {
            return Err(pyo3::exceptions::PyValueError::new_err(format!(
                "to must be \"rddl\" or \"ppddl\", not {other:?}"
            )))
        }
    };
    py.detach(|| {
        relplan_task::load::convert(&files, lang, instance.as_deref(), &Default::default())
    })
    .map_err(|e| LoadError::new_err(e.message()))
}

/// Records `steps` experiences (s, a, s') on an instance into `path` as
/// JSON lines, the learners' input, as `relplan record` does: with a
/// baseline policy (`"noop"`, `"random"`, `"random-concurrent"`), or, with
/// `policy=None`, the thesis's random experiences (a random legal action
/// from a random state). Returns how many were written.
#[pyfunction]
#[pyo3(signature = (files, path, instance=None, steps=1000, policy=None, seed=0))]
pub(crate) fn record(
    py: Python<'_>,
    files: Vec<PathBuf>,
    path: PathBuf,
    instance: Option<String>,
    steps: usize,
    policy: Option<&str>,
    seed: u64,
) -> PyResult<usize> {
    use relplan_learn::experience;
    let mut pol = match policy {
        None => None,
        Some(name) => Some(relplan_task::sim::policy::by_name(name).ok_or_else(|| {
            pyo3::exceptions::PyValueError::new_err(format!(
                "unknown policy {name:?}; the policies are {}",
                relplan_task::sim::policy::PolicyKind::NAMES.join(", ")
            ))
        })?),
    };
    let task = load_task(py, files, instance, true)?;
    let work = AssertSend((pol.take(), task));
    let exps = py
        .detach(move || {
            let (mut pol, task) = work.into_inner();
            match pol.as_mut() {
                None => experience::record_random(&task, steps, seed, &mut || {}),
                Some(p) => experience::record_policy(&task, p.as_mut(), steps, seed, &mut || {}),
            }
        })
        .map_err(|e| RelplanError::new_err(e.to_string()))?;
    experience::write(&path, &exps).map_err(|e| PyOSError::new_err(e.to_string()))?;
    Ok(exps.len())
}

/// Learns a model from experiences (JSON lines, as `record` writes them)
/// as `relplan learn` does, and returns its text: `learner="pasula"`
/// gives NDR rules (`format="rules"`, or `"ppddl"`, or `"rddl"` written
/// into the `skeleton` domain's files); `learner="lfit"` (the thesis's
/// learner) gives an RDDL domain written into `skeleton`'s.
#[pyfunction]
#[pyo3(signature = (experiences, learner="pasula", skeleton=None, format="rules", alpha=None))]
pub(crate) fn learn(
    py: Python<'_>,
    experiences: PathBuf,
    learner: &str,
    skeleton: Option<Vec<PathBuf>>,
    format: &str,
    alpha: Option<f64>,
) -> PyResult<String> {
    use relplan_learn::write::RulesFormat;
    use relplan_learn::{experience, lfit, operators, pasula};
    let value_err = |m: String| pyo3::exceptions::PyValueError::new_err(m);
    let exps = experience::read(&experiences).map_err(|e| PyOSError::new_err(e.to_string()))?;
    let skel = match &skeleton {
        Some(paths) => Some(
            relplan_learn::skeleton::Skeleton::from_paths(paths)
                .map_err(|e| LoadError::new_err(e.to_string()))?,
        ),
        None => None,
    };
    let header = format!(
        "Learned by relplan's Python package ({learner}) from {} experiences ({}).",
        exps.len(),
        experiences.display()
    );
    match learner {
        "pasula" => {
            let format = match format {
                "rules" => RulesFormat::Rules,
                "ppddl" | "pddl" => RulesFormat::Ppddl,
                "rddl" => RulesFormat::Rddl,
                other => {
                    return Err(value_err(format!(
                        "format must be \"rules\", \"ppddl\" or \"rddl\", not {other:?}"
                    )))
                }
            };
            if format == RulesFormat::Rddl && skel.is_none() {
                return Err(value_err(
                    "format=\"rddl\" writes the rules into a domain: give skeleton=[its files]"
                        .into(),
                ));
            }
            let params = pasula::Params {
                alpha: alpha.unwrap_or(pasula::Params::default().alpha),
                ..pasula::Params::default()
            };
            let learned = py
                .detach(|| pasula::learn(&exps, &params, &mut |_, _| {}))
                .map_err(|e| RelplanError::new_err(e.to_string()))?;
            relplan_learn::write::rules_text(
                &learned.rules,
                format,
                "learned",
                skel.as_ref(),
                &header,
            )
            .map_err(|e| RelplanError::new_err(e.to_string()))
        }
        "lfit" | "thesis" => {
            let Some(skel) = skel else {
                return Err(value_err(
                    "the lfit learner writes an RDDL domain: give skeleton=[its domain file]"
                        .into(),
                ));
            };
            let params = lfit::Params {
                alpha: alpha.unwrap_or(lfit::Params::default().alpha),
                ..Default::default()
            };
            let (learned, ground) = py
                .detach(|| lfit::learn(&exps, &skel, &params, &mut |_, _| {}))
                .map_err(|e| RelplanError::new_err(e.to_string()))?;
            operators::to_rddl(&skel, &ground, &learned.operators, &header)
                .map_err(|e| RelplanError::new_err(e.to_string()))
        }
        other => Err(value_err(format!(
            "learner must be \"pasula\" or \"lfit\", not {other:?}"
        ))),
    }
}
