//! `relplan._relplan`, the extension module under the `relplan` Python
//! package: environments that step relplan's simulator with pyRDDLGym's
//! contract (grounded keys, return values, action checks), relplan's
//! planners as agents, the checker's diagnostics and the grounded task.
//! The Gymnasium classes themselves are Python (`relplan/env.py`); this
//! module gives them what they need, with the loops in Rust: `env` (one
//! environment), `vec_env` (many, stepped together), `agent` (a planner as
//! an agent), `task` (the grounded task, the checker), `learn` (convert,
//! record, learn); this file the exceptions and what they share.

use std::collections::HashMap;
use std::path::PathBuf;

use pyo3::create_exception;
use pyo3::exceptions::{PyException, PyKeyboardInterrupt, PyOSError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString};

use relplan_front::diag::{JsonDiagnostic, Severity};
use relplan_front::frontend::{check_files, collect_sets};
use relplan_front::model::CheckOptions;
use relplan_task::ground::{GroundTask, Range};
use relplan_task::sim::policy::Policy;
use relplan_task::sim::{rng, SimRng, Simulator};

create_exception!(relplan, RelplanError, PyException, "An error of relplan.");
create_exception!(
    relplan,
    LoadError,
    RelplanError,
    "The files could not be read, checked or grounded (the message has the diagnostics)."
);
create_exception!(
    relplan,
    InvalidActionError,
    RelplanError,
    "An action the environment cannot take: an unknown name, a value outside its range, or more non-default actions than max-nondef-actions allows."
);
create_exception!(
    relplan,
    PreconditionError,
    RelplanError,
    "An action precondition or state-action constraint is violated (checked when enforce_action_constraints is on)."
);
create_exception!(
    relplan,
    EpisodeEndedError,
    RelplanError,
    "step() was called after the episode ended; call reset() first."
);

mod agent;
mod env;
mod learn;
mod task;
mod vec_env;

pub use agent::Agent;
pub use env::Env;
pub use task::{Diagnostic, Task};
pub use vec_env::VecEnv;

/// pyRDDLGym's grounded name of a fluent: `name___obj1__obj2`, enum
/// values without their `@` (pyRDDLGym drops it in names and values).
pub(crate) fn key(f: &relplan_task::ground::Fluent) -> String {
    if f.args.is_empty() {
        f.fluent.clone()
    } else {
        let args: Vec<&str> = f.args.iter().map(|a| bare(a)).collect();
        format!("{}___{}", f.fluent, args.join("__"))
    }
}

/// An object's or enum value's name as pyRDDLGym writes it (no `@`).
pub(crate) fn bare(name: &str) -> &str {
    name.strip_prefix('@').unwrap_or(name)
}

/// The symbol a Python value names: an object, or an enum value with or
/// without its `@`.
pub(crate) fn symbol_of(task: &GroundTask, members: &[u32], name: &str) -> Option<u32> {
    members
        .iter()
        .copied()
        .find(|&m| bare(&task.symbols[m as usize]) == bare(name))
}

/// Checks and grounds the files' instance. `prune_actions`: drop the
/// actions the preconditions forbid in every state, as relplan's planners
/// do; environments keep them, as pyRDDLGym's action spaces do. POMDPs are
/// refused: the environments and agents work from the state.
pub(crate) fn load_task(
    py: Python<'_>,
    files: Vec<PathBuf>,
    instance: Option<String>,
    prune_actions: bool,
) -> PyResult<GroundTask> {
    let opts = relplan_task::ground::GroundOptions { prune_actions };
    let task = py
        .detach(|| relplan_task::load::load_with(&files, instance.as_deref(), &opts))
        .map_err(|e| LoadError::new_err(e.message()))?;
    if !task.observs.is_empty() {
        return Err(LoadError::new_err(format!(
            "{} is a POMDP (it has observation fluents); relplan's Python environments simulate MDPs only for now",
            task.instance
        )));
    }
    Ok(task)
}

/// How many of `actions` are not at their default, counting only boolean
/// ones unless `count_non_bool` (pyRDDLGym's enforce_action_count_non_bool);
/// an error when that is more than max-nondef-actions allows.
pub(crate) fn check_nondef(
    task: &GroundTask,
    actions: &[f64],
    count_non_bool: bool,
) -> Result<(), String> {
    let Some(max) = task.max_nondef_actions else {
        return Ok(());
    };
    let set = actions
        .iter()
        .zip(&task.actions)
        .filter(|(v, a)| **v != a.default && (count_non_bool || a.range == Range::Bool))
        .count();
    if set > max as usize {
        return Err(format!(
            "expected at most {max} non-default actions, got {set}"
        ));
    }
    Ok(())
}

/// One step of an episode in `state` (overwritten with the next state):
/// the reward, whether the termination condition holds in the next state,
/// and whether the next state breaks a state invariant (pyRDDLGym then
/// truncates the episode).
pub(crate) fn advance(
    task: &GroundTask,
    sim: &mut Simulator<'_>,
    state: &mut [f64],
    actions: &[f64],
    rng: &mut SimRng,
) -> Result<(f64, bool, bool), relplan_task::sim::SimError> {
    let reward = sim.step(state, actions, rng)?;
    state.copy_from_slice(&sim.next);
    let terminated = task
        .terminate_when
        .as_ref()
        .is_some_and(|c| sim.evaluate(&c.ops, state) != 0.0);
    let broken = sim.check_invariants(state).is_err();
    Ok((reward, terminated, broken))
}

/// The numpy values pyRDDLGym's observations hold (`numpy.bool_`,
/// `numpy.int64`, `numpy.float64`), made once per environment.
pub(crate) struct NumpyValues {
    truth: [Py<PyAny>; 2],
    int64: Py<PyAny>,
    float64: Py<PyAny>,
    str_: Py<PyAny>,
}

impl NumpyValues {
    pub(crate) fn new(py: Python<'_>) -> PyResult<NumpyValues> {
        let np = py.import("numpy")?;
        Ok(NumpyValues {
            truth: [
                np.getattr("False_")?.unbind(),
                np.getattr("True_")?.unbind(),
            ],
            int64: np.getattr("int64")?.unbind(),
            float64: np.getattr("float64")?.unbind(),
            str_: np.getattr("str_")?.unbind(),
        })
    }

    pub(crate) fn value<'py>(
        &self,
        py: Python<'py>,
        task: &GroundTask,
        range: &Range,
        v: f64,
    ) -> PyResult<Bound<'py, PyAny>> {
        Ok(match range {
            Range::Bool => self.truth[usize::from(v != 0.0)].bind(py).clone(),
            Range::Int => self.int64.bind(py).call1((v as i64,))?,
            Range::Real => self.float64.bind(py).call1((v,))?,
            Range::Object(_) | Range::Enum(_) => self.str_.bind(py).call1((bare(
                task.symbols.get(v as usize).map_or("", String::as_str),
            ),))?,
        })
    }
}

/// A seed from the operating system's randomness (hash map keys are
/// seeded from it), for an environment reset without a seed.
pub(crate) fn entropy() -> u64 {
    use std::hash::{BuildHasher, Hasher};
    std::collections::hash_map::RandomState::new()
        .build_hasher()
        .finish()
}

/// Lets data of an unsendable object through an API that asks for `Send`.
/// Two uses, both sound: `Python::detach` runs its closure on the calling
/// thread (with the GIL released), so nothing moves; and the vector
/// environment hands each thread of rayon's pool a simulator of its own
/// with disjoint slices, joined before the data is used again. A simulator
/// is not `Send` only because its step plan holds raw pointers into its own
/// tables (which move with it and are only read); a sampling step touches
/// no thread-local state (only the planners' enumeration mode does), and
/// nothing wrapped touches a Python object.
pub(crate) struct AssertSend<T>(pub(crate) T);

// SAFETY: see above.
unsafe impl<T> Send for AssertSend<T> {}

impl<T> AssertSend<T> {
    /// Through a method, so that a closure takes the whole wrapper (a
    /// pattern would capture its fields one by one).
    pub(crate) fn into_inner(self) -> T {
        self.0
    }
}

/// The names of relplan's planners.
#[pyfunction]
fn planners() -> Vec<&'static str> {
    relplan_plan::PLANNERS.to_vec()
}

#[pymodule]
fn _relplan(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Env>()?;
    m.add_class::<VecEnv>()?;
    m.add_class::<Task>()?;
    m.add_class::<Diagnostic>()?;
    m.add_class::<Agent>()?;
    m.add_function(wrap_pyfunction!(task::load, m)?)?;
    m.add_function(wrap_pyfunction!(task::check, m)?)?;
    m.add_function(wrap_pyfunction!(planners, m)?)?;
    m.add_function(wrap_pyfunction!(learn::convert, m)?)?;
    m.add_function(wrap_pyfunction!(learn::record, m)?)?;
    m.add_function(wrap_pyfunction!(learn::learn, m)?)?;
    let py = m.py();
    m.add("RelplanError", py.get_type::<RelplanError>())?;
    m.add("LoadError", py.get_type::<LoadError>())?;
    m.add("InvalidActionError", py.get_type::<InvalidActionError>())?;
    m.add("PreconditionError", py.get_type::<PreconditionError>())?;
    m.add("EpisodeEndedError", py.get_type::<EpisodeEndedError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
