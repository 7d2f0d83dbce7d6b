//! `relplan._relplan`, the extension module under the `relplan` Python
//! package: environments that step relplan's simulator with pyRDDLGym's
//! contract (grounded keys, return values, action checks), relplan's
//! planners as agents, the checker's diagnostics and the grounded task.
//! The Gymnasium classes themselves are Python (`relplan/env.py`); this
//! module gives them what they need, with the loops in Rust.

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

/// pyRDDLGym's grounded name of a fluent: `name___obj1__obj2`, enum
/// values without their `@` (pyRDDLGym drops it in names and values).
fn key(f: &relplan_task::ground::Fluent) -> String {
    if f.args.is_empty() {
        f.fluent.clone()
    } else {
        let args: Vec<&str> = f.args.iter().map(|a| bare(a)).collect();
        format!("{}___{}", f.fluent, args.join("__"))
    }
}

/// An object's or enum value's name as pyRDDLGym writes it (no `@`).
fn bare(name: &str) -> &str {
    name.strip_prefix('@').unwrap_or(name)
}

/// The symbol a Python value names: an object, or an enum value with or
/// without its `@`.
fn symbol_of(task: &GroundTask, members: &[u32], name: &str) -> Option<u32> {
    members
        .iter()
        .copied()
        .find(|&m| bare(&task.symbols[m as usize]) == bare(name))
}

/// Grounds as the environments need: every ground action kept, as in
/// pyRDDLGym's action spaces (relplan's planners drop the ones the
/// preconditions forbid in every state).
fn load_env_task(
    py: Python<'_>,
    files: Vec<PathBuf>,
    instance: Option<String>,
) -> PyResult<GroundTask> {
    let opts = relplan_task::ground::GroundOptions {
        prune_actions: false,
    };
    let task = py
        .detach(|| relplan_task::load::load_with(&files, instance.as_deref(), &opts))
        .map_err(|e| LoadError::new_err(e.message()))?;
    refuse_pomdp(task)
}

fn refuse_pomdp(task: GroundTask) -> PyResult<GroundTask> {
    if !task.observs.is_empty() {
        return Err(LoadError::new_err(format!(
            "{} is a POMDP (it has observation fluents); relplan's Python environments simulate MDPs only for now",
            task.instance
        )));
    }
    Ok(task)
}

fn load_task(
    py: Python<'_>,
    files: Vec<PathBuf>,
    instance: Option<String>,
) -> PyResult<GroundTask> {
    let task = py
        .detach(|| relplan_task::load::load(&files, instance.as_deref()))
        .map_err(|e| LoadError::new_err(e.message()))?;
    refuse_pomdp(task)
}

/// The numpy values pyRDDLGym's observations hold (`numpy.bool_`,
/// `numpy.int64`, `numpy.float64`), made once per environment.
struct NumpyValues {
    truth: [Py<PyAny>; 2],
    int64: Py<PyAny>,
    float64: Py<PyAny>,
    str_: Py<PyAny>,
}

impl NumpyValues {
    fn new(py: Python<'_>) -> PyResult<NumpyValues> {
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

    fn value<'py>(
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

/// Reads one action value from Python in the action's range.
fn action_value(task: &GroundTask, i: usize, key: &str, v: &Bound<'_, PyAny>) -> PyResult<f64> {
    let a = &task.actions[i];
    let bad = |what: &str| {
        InvalidActionError::new_err(format!(
            "action {key}: {what}, got {}",
            v.repr().map_or_else(|_| "?".to_string(), |r| r.to_string())
        ))
    };
    // A Gymnasium Box sample is an array of shape (1,): take its element.
    let scalar = |v: &Bound<'_, PyAny>| -> PyResult<f64> {
        match v.extract::<f64>() {
            Ok(x) => Ok(x),
            Err(_) => v
                .get_item(0)
                .and_then(|x| x.extract::<f64>())
                .map_err(|_| bad("expected a number")),
        }
    };
    match &a.range {
        Range::Bool => Ok(if v.is_truthy()? { 1.0 } else { 0.0 }),
        Range::Int => {
            let x = scalar(v)?;
            if x.fract() != 0.0 {
                return Err(bad("expected an integer"));
            }
            Ok(x)
        }
        Range::Real => scalar(v),
        Range::Object(t) | Range::Enum(t) => {
            let members = task.members(t);
            if let Ok(name) = v.extract::<String>() {
                symbol_of(task, members, &name)
                    .map(f64::from)
                    .ok_or_else(|| bad(&format!("expected a value of type {t}")))
            } else {
                // A Discrete sample: the index of the member.
                let k = v
                    .extract::<usize>()
                    .map_err(|_| bad("expected a name or an index"))?;
                members.get(k).map(|&m| f64::from(m)).ok_or_else(|| {
                    bad(&format!("index beyond the {} values of {t}", members.len()))
                })
            }
        }
    }
}

/// A seed from the operating system's randomness (hash map keys are
/// seeded from it), for an environment reset without a seed.
fn entropy() -> u64 {
    use std::hash::{BuildHasher, Hasher};
    std::collections::hash_map::RandomState::new()
        .build_hasher()
        .finish()
}

self_cell::self_cell!(
    /// A task and the simulator that reads it.
    struct Loaded {
        owner: GroundTask,
        #[not_covariant]
        dependent: Simulator,
    }
);

/// One environment: the state of an episode and a simulator on the task.
/// The Gymnasium class `relplan.RDDLEnv` wraps it.
#[pyclass(unsendable, module = "relplan._relplan")]
pub struct Env {
    loaded: Loaded,
    state: Vec<f64>,
    actions: Vec<f64>,
    rng: SimRng,
    t: u64,
    done: bool,
    enforce_action_constraints: bool,
    enforce_action_count_non_bool: bool,
    state_keys: Vec<Py<PyString>>,
    action_index: HashMap<String, usize>,
    np: NumpyValues,
}

impl Env {
    fn obs<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let task = self.loaded.borrow_owner();
        let d = PyDict::new(py);
        for ((k, f), &v) in self.state_keys.iter().zip(&task.state).zip(&self.state) {
            d.set_item(k.bind(py), self.np.value(py, task, &f.range, v)?)?;
        }
        Ok(d)
    }
}

#[pymethods]
impl Env {
    #[new]
    #[pyo3(signature = (files, instance=None, enforce_action_constraints=false, enforce_action_count_non_bool=true))]
    fn new(
        py: Python<'_>,
        files: Vec<PathBuf>,
        instance: Option<String>,
        enforce_action_constraints: bool,
        enforce_action_count_non_bool: bool,
    ) -> PyResult<Env> {
        let task = load_env_task(py, files, instance)?;
        let state_keys = task
            .state
            .iter()
            .map(|f| PyString::intern(py, &key(f)).unbind())
            .collect();
        let action_index = task
            .actions
            .iter()
            .enumerate()
            .map(|(i, a)| (key(a), i))
            .collect();
        let state = task.init.clone();
        let actions = task.noop();
        Ok(Env {
            loaded: Loaded::new(task, |t| Simulator::new(t)),
            state,
            actions,
            rng: rng(entropy()),
            t: 0,
            done: false,
            enforce_action_constraints,
            enforce_action_count_non_bool,
            state_keys,
            action_index,
            np: NumpyValues::new(py)?,
        })
    }

    /// Starts an episode from the initial state; `seed` reseeds the
    /// simulator's generator (without one, the stream goes on). Returns the
    /// observation (the state, as a dict of pyRDDLGym's grounded names).
    #[pyo3(signature = (seed=None))]
    fn reset<'py>(&mut self, py: Python<'py>, seed: Option<u64>) -> PyResult<Bound<'py, PyDict>> {
        if let Some(s) = seed {
            self.rng = rng(s);
        }
        let init = self.loaded.borrow_owner().init.clone();
        self.state = init;
        self.t = 0;
        self.done = self.loaded.with_dependent_mut(|task, sim| {
            task.terminate_when
                .as_ref()
                .is_some_and(|c| sim.evaluate(&c.ops, &self.state) != 0.0)
        });
        self.obs(py)
    }

    /// One step under `actions` (a dict of grounded action names; missing
    /// ones take their default): (observation, reward, terminated,
    /// truncated), as pyRDDLGym's `step` returns them without its `info`.
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: &Bound<'py, PyDict>,
    ) -> PyResult<(Bound<'py, PyDict>, f64, bool, bool)> {
        if self.done {
            return Err(EpisodeEndedError::new_err(
                "the step() function has been called even though the current episode has terminated or truncated: call reset()",
            ));
        }
        let task = self.loaded.borrow_owner();
        for (a, f) in self.actions.iter_mut().zip(&task.actions) {
            *a = f.default;
        }
        for (k, v) in actions.iter() {
            let name: String = k.extract()?;
            let Some(&i) = self.action_index.get(&name) else {
                let hint = relplan_front::diag::suggest(
                    &name,
                    self.action_index.keys().map(String::as_str),
                )
                .map(|s| format!("; did you mean {s}?"))
                .unwrap_or_default();
                return Err(InvalidActionError::new_err(format!(
                    "{name} is not an action of {}{hint}",
                    task.instance
                )));
            };
            self.actions[i] = action_value(task, i, &name, &v)?;
        }
        if let Some(max) = task.max_nondef_actions {
            let set = self
                .actions
                .iter()
                .zip(&task.actions)
                .filter(|(v, a)| {
                    **v != a.default
                        && (self.enforce_action_count_non_bool || a.range == Range::Bool)
                })
                .count();
            if set > max as usize {
                return Err(InvalidActionError::new_err(format!(
                    "expected at most {max} non-default actions, got {set}"
                )));
            }
        }
        let Env {
            loaded,
            state,
            actions: acts,
            rng,
            enforce_action_constraints,
            ..
        } = self;
        let (reward, terminated, truncated) =
            loaded.with_dependent_mut(|task, sim| -> PyResult<(f64, bool, bool)> {
                if *enforce_action_constraints {
                    sim.check_actions(state, acts)
                        .map_err(|v| PreconditionError::new_err(v.to_string()))?;
                }
                let reward = sim
                    .step(state, acts, rng)
                    .map_err(|e| RelplanError::new_err(e.to_string()))?;
                state.copy_from_slice(&sim.next);
                let terminated = task
                    .terminate_when
                    .as_ref()
                    .is_some_and(|c| sim.evaluate(&c.ops, state) != 0.0);
                // pyRDDLGym ends the episode (truncated) when the next state
                // breaks a state invariant.
                let truncated = sim.check_invariants(state).is_err();
                Ok((reward, terminated, truncated))
            })?;
        self.t += 1;
        let horizon = self.loaded.borrow_owner().horizon;
        let truncated = truncated || horizon.is_some_and(|h| self.t >= h);
        self.done = terminated || truncated;
        Ok((self.obs(py)?, reward, terminated, truncated))
    }

    /// The state as a list of floats, in the order of `state_keys`.
    fn state_vector(&self) -> Vec<f64> {
        self.state.clone()
    }

    /// The number of steps taken in this episode.
    #[getter]
    fn timestep(&self) -> u64 {
        self.t
    }

    /// Whether the episode has ended.
    #[getter]
    fn done(&self) -> bool {
        self.done
    }

    /// The grounded task.
    fn task(&self) -> Task {
        Task {
            task: self.loaded.borrow_owner().clone(),
        }
    }
}

/// The simulators of a vector environment, one per stepping thread.
struct Sims<'t>(Vec<Simulator<'t>>);

self_cell::self_cell!(
    /// A task and the simulators that read it.
    struct VecLoaded {
        owner: GroundTask,
        #[not_covariant]
        dependent: Sims,
    }
);

/// Lets one simulator and its copies' slices into a thread of the pool.
/// A simulator is not `Send` because its step plan holds raw pointers into
/// its own tables (which move with it, and are only read), and nothing in
/// a sampling step touches thread-local state (only the enumeration mode
/// planners use does); the parallel iterator returns only once every job
/// is done, and each job has its own simulator and disjoint slices.
struct ToThread<T>(T);

// SAFETY: see above.
unsafe impl<T> Send for ToThread<T> {}

impl<T> ToThread<T> {
    fn into_inner(self) -> T {
        self.0
    }
}

/// `v` (n rows of `row` values) in chunks of `per` rows: as many chunks as
/// there are groups of copies, empty ones too when a row is empty (slice
/// `chunks` would give none and drop the copies).
fn rows_mut<T>(v: &mut [T], row: usize, per: usize, n: usize) -> Vec<&mut [T]> {
    let mut out = Vec::with_capacity(n.div_ceil(per));
    let mut rest = v;
    for k in 0..n.div_ceil(per) {
        let take = (per.min(n - k * per)) * row;
        let (head, tail) = rest.split_at_mut(take);
        out.push(head);
        rest = tail;
    }
    out
}

fn rows<T>(v: &[T], row: usize, per: usize, n: usize) -> Vec<&[T]> {
    (0..n.div_ceil(per))
        .map(|k| &v[k * per * row..(per * (k + 1)).min(n) * row])
        .collect()
}

/// Steps the copies of one chunk (see [`VecEnv::step`]).
#[allow(clippy::too_many_arguments)]
fn step_copies(
    task: &GroundTask,
    sim: &mut Simulator<'_>,
    states: &mut [f64],
    actions: &[f64],
    rngs: &mut [SimRng],
    t: &mut [u64],
    ended: &mut [bool],
    rewards: &mut [f64],
    term: &mut [u8],
    trunc: &mut [u8],
) -> Result<(), String> {
    let ns = task.state.len();
    let na = task.actions.len();
    for i in 0..rngs.len() {
        let state = &mut states[i * ns..(i + 1) * ns];
        if ended[i] {
            state.copy_from_slice(&task.init);
            t[i] = 0;
            ended[i] = false;
            continue;
        }
        let acts = &actions[i * na..(i + 1) * na];
        rewards[i] = sim
            .step(state, acts, &mut rngs[i])
            .map_err(|e| e.to_string())?;
        state.copy_from_slice(&sim.next);
        let done_t = task
            .terminate_when
            .as_ref()
            .is_some_and(|c| sim.evaluate(&c.ops, state) != 0.0);
        t[i] += 1;
        let done_h =
            sim.check_invariants(state).is_err() || task.horizon.is_some_and(|h| t[i] >= h);
        term[i] = u8::from(done_t);
        trunc[i] = u8::from(done_h);
        ended[i] = done_t || done_h;
    }
    Ok(())
}

/// Copies per stepping thread below which one thread steps them all
/// (handing work to the pool costs about what stepping a few dozen copies
/// does).
const COPIES_PER_THREAD: usize = 64;

/// `num_envs` copies of one instance stepped together (the Rust side of
/// `relplan.RDDLVecEnv`). States and actions cross as flat buffers of
/// little-endian f64 (`bytes`), one row per copy, which numpy reads with
/// `frombuffer` (so the package needs no array crate for this). Each copy
/// has its own random stream; a copy whose episode ended is reset by the
/// next `step` (Gymnasium's next-step autoreset), which then ignores its
/// actions and reports reward 0. The copies are stepped on up to as many
/// threads as there are cores (one per 64 copies), each with a simulator of
/// its own; the results do not depend on the number of threads.
#[pyclass(unsendable, module = "relplan._relplan")]
pub struct VecEnv {
    loaded: VecLoaded,
    n: usize,
    states: Vec<f64>,
    actions: Vec<f64>,
    rngs: Vec<SimRng>,
    t: Vec<u64>,
    ended: Vec<bool>,
    count_non_bool: bool,
}

fn f64_bytes<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, pyo3::types::PyBytes> {
    pyo3::types::PyBytes::new_with(py, v.len() * 8, |b| {
        for (chunk, x) in b.chunks_exact_mut(8).zip(v) {
            chunk.copy_from_slice(&x.to_le_bytes());
        }
        Ok(())
    })
    .expect("writing into a new bytes object cannot fail")
}

#[pymethods]
impl VecEnv {
    #[new]
    #[pyo3(signature = (files, instance=None, num_envs=1, enforce_action_count_non_bool=true))]
    fn new(
        py: Python<'_>,
        files: Vec<PathBuf>,
        instance: Option<String>,
        num_envs: usize,
        enforce_action_count_non_bool: bool,
    ) -> PyResult<VecEnv> {
        if num_envs == 0 {
            return Err(pyo3::exceptions::PyValueError::new_err(
                "num_envs must be at least 1",
            ));
        }
        let task = load_env_task(py, files, instance)?;
        let states = task.init.repeat(num_envs);
        let actions = task.noop().repeat(num_envs);
        let base = entropy();
        Ok(VecEnv {
            loaded: VecLoaded::new(task, |t| {
                let cores = std::thread::available_parallelism().map_or(1, |c| c.get());
                let threads = cores.min(num_envs.div_ceil(COPIES_PER_THREAD)).max(1);
                Sims((0..threads).map(|_| Simulator::new(t)).collect())
            }),
            n: num_envs,
            states,
            actions,
            rngs: (0..num_envs as u64)
                .map(|i| rng(base.wrapping_add(i)))
                .collect(),
            t: vec![0; num_envs],
            ended: vec![false; num_envs],
            count_non_bool: enforce_action_count_non_bool,
        })
    }

    #[getter]
    fn num_envs(&self) -> usize {
        self.n
    }

    /// Resets every copy; `seed` seeds copy i with `seed + i`. Returns the
    /// states (num_envs rows of the state fluents, as bytes).
    #[pyo3(signature = (seed=None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seed: Option<u64>,
    ) -> Bound<'py, pyo3::types::PyBytes> {
        if let Some(s) = seed {
            for (i, r) in self.rngs.iter_mut().enumerate() {
                *r = rng(s.wrapping_add(i as u64));
            }
        }
        let init = &self.loaded.borrow_owner().init;
        for row in self.states.chunks_exact_mut(init.len().max(1)) {
            row.copy_from_slice(init);
        }
        self.t.fill(0);
        self.ended.fill(false);
        f64_bytes(py, &self.states)
    }

    /// One step of every copy under `actions` (num_envs rows of the action
    /// fluents, as bytes of f64): (states, rewards, terminated, truncated),
    /// the flags as bytes of 0 and 1.
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: &[u8],
    ) -> PyResult<(
        Bound<'py, pyo3::types::PyBytes>,
        Bound<'py, pyo3::types::PyBytes>,
        Bound<'py, pyo3::types::PyBytes>,
        Bound<'py, pyo3::types::PyBytes>,
    )> {
        if actions.len() != self.actions.len() * 8 {
            return Err(InvalidActionError::new_err(format!(
                "expected {} actions ({} copies of {}), got {} values",
                self.actions.len(),
                self.n,
                self.actions.len() / self.n,
                actions.len() / 8
            )));
        }
        for (a, chunk) in self.actions.iter_mut().zip(actions.chunks_exact(8)) {
            *a = f64::from_le_bytes(chunk.try_into().expect("8 bytes"));
        }
        let n = self.n;
        let VecEnv {
            loaded,
            states,
            actions,
            rngs,
            t,
            ended,
            count_non_bool,
            ..
        } = self;
        let mut rewards = vec![0.0; n];
        let mut term = vec![0u8; n];
        let mut trunc = vec![0u8; n];
        let work = OnThisThread((
            loaded,
            states,
            actions,
            rngs,
            t,
            ended,
            &mut rewards,
            &mut term,
            &mut trunc,
        ));
        let count_non_bool = *count_non_bool;
        py.detach(move || -> Result<(), String> {
            let (loaded, states, actions, rngs, t, ended, rewards, term, trunc) = work.into_inner();
            loaded.with_dependent_mut(|task, sims| {
                let ns = task.state.len();
                let na = task.actions.len();
                // Every copy's actions are checked before any copy steps, so
                // a refused step changes nothing.
                if let Some(max) = task.max_nondef_actions {
                    for (i, acts) in actions.chunks_exact(na.max(1)).enumerate().take(n) {
                        let set = acts
                            .iter()
                            .zip(&task.actions)
                            .filter(|(v, a)| {
                                **v != a.default && (count_non_bool || a.range == Range::Bool)
                            })
                            .count();
                        if set > max as usize {
                            return Err(format!(
                                "copy {i}: expected at most {max} non-default actions, got {set}"
                            ));
                        }
                    }
                }
                // The copies in as many contiguous chunks as there are
                // simulators, one thread each.
                let per = n.div_ceil(sims.0.len());
                let chunks = sims
                    .0
                    .iter_mut()
                    .zip(rows_mut(states, ns, per, n))
                    .zip(rows(actions, na, per, n))
                    .zip(rngs.chunks_mut(per))
                    .zip(t.chunks_mut(per))
                    .zip(ended.chunks_mut(per))
                    .zip(rewards.chunks_mut(per))
                    .zip(term.chunks_mut(per))
                    .zip(trunc.chunks_mut(per));
                // rayon's pool keeps its threads between steps (a thread
                // started per step would cost as much as the step).
                let jobs: Vec<_> = chunks
                    .map(|((((((((sim, st), ac), rg), tt), en), rw), te), tr)| {
                        ToThread((sim, st, ac, rg, tt, en, rw, te, tr))
                    })
                    .collect();
                let mut results: Vec<Result<(), String>> = Vec::new();
                if jobs.len() == 1 {
                    for job in jobs {
                        let (sim, st, ac, rg, tt, en, rw, te, tr) = job.into_inner();
                        results.push(step_copies(task, sim, st, ac, rg, tt, en, rw, te, tr));
                    }
                } else {
                    use rayon::prelude::*;
                    results = jobs
                        .into_par_iter()
                        .map(|job| {
                            let (sim, st, ac, rg, tt, en, rw, te, tr) = job.into_inner();
                            step_copies(task, sim, st, ac, rg, tt, en, rw, te, tr)
                        })
                        .collect();
                }
                results.into_iter().collect::<Result<(), String>>()
            })
        })
        .map_err(InvalidActionError::new_err)?;
        Ok((
            f64_bytes(py, &self.states),
            f64_bytes(py, &rewards),
            pyo3::types::PyBytes::new(py, &term),
            pyo3::types::PyBytes::new(py, &trunc),
        ))
    }

    /// The grounded task.
    fn task(&self) -> Task {
        Task {
            task: self.loaded.borrow_owner().clone(),
        }
    }
}

/// A grounded task: its fluents, actions, horizon, and the task JSON.
#[pyclass(frozen, module = "relplan._relplan")]
pub struct Task {
    task: GroundTask,
}

fn range_name(r: &Range) -> (&'static str, Option<&str>) {
    match r {
        Range::Bool => ("bool", None),
        Range::Int => ("int", None),
        Range::Real => ("real", None),
        Range::Object(t) => ("object", Some(t)),
        Range::Enum(t) => ("enum", Some(t)),
    }
}

fn fluent_infos<'py>(
    py: Python<'py>,
    task: &GroundTask,
    fluents: &[relplan_task::ground::Fluent],
    bounds: Option<Vec<(f64, f64)>>,
) -> PyResult<Bound<'py, PyList>> {
    let list = PyList::empty(py);
    for (i, f) in fluents.iter().enumerate() {
        let d = PyDict::new(py);
        let (range, ty) = range_name(&f.range);
        d.set_item("key", key(f))?;
        d.set_item("name", &f.name)?;
        d.set_item("fluent", &f.fluent)?;
        d.set_item("args", &f.args)?;
        d.set_item("range", range)?;
        d.set_item("type", ty)?;
        let (lo, hi) = bounds
            .as_ref()
            .map_or((f64::NEG_INFINITY, f64::INFINITY), |b| b[i]);
        d.set_item("low", lo)?;
        d.set_item("high", hi)?;
        // The value as the task stores it (a symbol index for objects and
        // enum values): what the vector environment's matrices hold.
        d.set_item("default_value", f.default)?;
        match ty {
            Some(t) => {
                let values: Vec<&str> = task
                    .members(t)
                    .iter()
                    .map(|&m| bare(&task.symbols[m as usize]))
                    .collect();
                let default = bare(
                    task.symbols
                        .get(f.default as usize)
                        .map_or("", String::as_str),
                );
                d.set_item("default", default)?;
                d.set_item("values", values)?;
            }
            None => {
                d.set_item("default", f.default)?;
                d.set_item("values", py.None())?;
            }
        }
        list.append(d)?;
    }
    Ok(list)
}

#[pymethods]
impl Task {
    #[getter]
    fn domain(&self) -> &str {
        &self.task.domain
    }
    #[getter]
    fn instance(&self) -> &str {
        &self.task.instance
    }
    /// The horizon (None: no fixed horizon).
    #[getter]
    fn horizon(&self) -> Option<u64> {
        self.task.horizon
    }
    #[getter]
    fn discount(&self) -> f64 {
        self.task.discount
    }
    /// max-nondef-actions (None: no limit).
    #[getter]
    fn max_nondef_actions(&self) -> Option<u32> {
        self.task.max_nondef_actions
    }
    /// The ground state fluents, each a dict: key (pyRDDLGym's grounded
    /// name), name, fluent, args, range, type, default, low and high (from
    /// the state invariants), values (of an object or enum type).
    fn state_fluents<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        fluent_infos(
            py,
            &self.task,
            &self.task.state,
            Some(self.task.state_bounds()),
        )
    }
    /// The ground action fluents, as `state_fluents` (bounds from the
    /// action preconditions).
    fn action_fluents<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        fluent_infos(
            py,
            &self.task,
            &self.task.actions,
            Some(self.task.action_bounds()),
        )
    }
    /// The ground interm fluents, in the order they are computed.
    fn interm_fluents<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        fluent_infos(py, &self.task, &self.task.interms, None)
    }
    /// The initial state, in the order of `state_fluents`.
    fn initial_state(&self) -> Vec<f64> {
        self.task.init.clone()
    }
    /// The task file (docs/ground-task.md) as JSON text.
    fn to_json(&self) -> PyResult<String> {
        serde_json::to_string(&self.task).map_err(|e| RelplanError::new_err(e.to_string()))
    }
    fn __repr__(&self) -> String {
        format!(
            "Task(domain={:?}, instance={:?}, {} state fluents, {} actions)",
            self.task.domain,
            self.task.instance,
            self.task.state.len(),
            self.task.actions.len()
        )
    }
}

/// Checks and grounds an instance (`files`: domain, non-fluents and
/// instance files or their folder).
#[pyfunction]
#[pyo3(signature = (files, instance=None))]
fn load(py: Python<'_>, files: Vec<PathBuf>, instance: Option<String>) -> PyResult<Task> {
    let task = py
        .detach(|| relplan_task::load::load(&files, instance.as_deref()))
        .map_err(|e| LoadError::new_err(e.message()))?;
    Ok(Task { task })
}

/// One diagnostic of the checker.
#[pyclass(frozen, get_all, module = "relplan._relplan")]
pub struct Diagnostic {
    /// Its code, such as `E0109` (`rddl-check --explain CODE`).
    code: String,
    /// `"error"` or `"warning"`.
    severity: String,
    message: String,
    file: String,
    line: usize,
    column: usize,
    end_line: usize,
    end_column: usize,
    /// What it says at the place it points to.
    label: Option<String>,
    help: Option<String>,
    notes: Vec<String>,
}

#[pymethods]
impl Diagnostic {
    fn __str__(&self) -> String {
        format!(
            "{}:{}:{}: {}[{}]: {}",
            self.file, self.line, self.column, self.severity, self.code, self.message
        )
    }
    fn __repr__(&self) -> String {
        format!(
            "Diagnostic(code={:?}, severity={:?}, file={:?}, line={}, column={}, message={:?})",
            self.code, self.severity, self.file, self.line, self.column, self.message
        )
    }
}

/// Checks RDDL and PPDDL files and folders as `rddl-check` does (files
/// named together form one set; each folder under a directory a set of its
/// own); returns every diagnostic.
#[pyfunction]
#[pyo3(signature = (paths, warnings=true))]
fn check(py: Python<'_>, paths: Vec<PathBuf>, warnings: bool) -> PyResult<Vec<Diagnostic>> {
    py.detach(|| -> std::io::Result<Vec<Diagnostic>> {
        let sets = collect_sets(&paths)?;
        let mut out = Vec::new();
        for set in sets {
            let report = check_files(&set, &CheckOptions { warnings })?;
            for d in &report.diags.items {
                let j = JsonDiagnostic::new(d, &report.sources);
                out.push(Diagnostic {
                    code: j.code.to_string(),
                    severity: match j.severity {
                        Severity::Error => "error".into(),
                        Severity::Warning => "warning".into(),
                    },
                    message: j.message,
                    file: j.file,
                    line: j.line,
                    column: j.column,
                    end_line: j.end_line,
                    end_column: j.end_column,
                    label: j.label,
                    help: j.help,
                    notes: j.notes,
                });
            }
        }
        Ok(out)
    })
    .map_err(|e| PyOSError::new_err(e.to_string()))
}

/// A planner and the simulator it plans with, on a task.
struct Acting<'t> {
    sim: Simulator<'t>,
    planner: relplan_plan::Planner<'t>,
}

self_cell::self_cell!(
    struct PlannerCell {
        owner: GroundTask,
        #[not_covariant]
        dependent: Acting,
    }
);

/// One of relplan's planners (or a baseline) as an agent: it chooses the
/// actions of a state. The Python classes in `relplan.agents` wrap it.
#[pyclass(unsendable, module = "relplan._relplan")]
pub struct Agent {
    cell: PlannerCell,
    state_index: HashMap<String, usize>,
    action_keys: Vec<String>,
    rng: SimRng,
    out: Vec<f64>,
    np: NumpyValues,
}

#[pymethods]
impl Agent {
    #[new]
    #[pyo3(signature = (files, instance=None, planner="uct", time_per_decision=None, iterations=None, seed=None))]
    fn new(
        py: Python<'_>,
        files: Vec<PathBuf>,
        instance: Option<String>,
        planner: &str,
        time_per_decision: Option<f64>,
        iterations: Option<u64>,
        seed: Option<u64>,
    ) -> PyResult<Agent> {
        let kind: relplan_plan::PlannerKind = planner.parse().map_err(|_| {
            pyo3::exceptions::PyValueError::new_err(format!(
                "unknown planner {planner:?}; the planners are {}",
                relplan_plan::PLANNERS.join(", ")
            ))
        })?;
        let task = load_task(py, files, instance)?;
        let mut config = relplan_plan::Config::default();
        if let Some(t) = time_per_decision {
            if !(t.is_finite() && t > 0.0) {
                return Err(pyo3::exceptions::PyValueError::new_err(
                    "time_per_decision must be a positive number of seconds",
                ));
            }
            config.time_per_decision = Some(std::time::Duration::from_secs_f64(t));
        }
        if iterations.is_some() {
            config.iterations = iterations;
        }
        let state_index = task
            .state
            .iter()
            .enumerate()
            .map(|(i, f)| (key(f), i))
            .collect();
        let action_keys = task.actions.iter().map(key).collect();
        let out = task.noop();
        let cell = PlannerCell::try_new(task, |t| -> Result<Acting<'_>, relplan_plan::PlanError> {
            Ok(Acting {
                sim: Simulator::new(t),
                planner: relplan_plan::build(kind, t, &config)?,
            })
        })
        .map_err(|e| RelplanError::new_err(e.to_string()))?;
        Ok(Agent {
            cell,
            state_index,
            action_keys,
            rng: rng(seed.unwrap_or_else(entropy)),
            out,
            np: NumpyValues::new(py)?,
        })
    }

    /// Called at the start of each episode.
    fn begin_episode(&mut self) {
        self.cell.with_dependent_mut(|_, a| a.planner.begin_round());
    }

    /// The actions for `observation` (a dict of grounded state names, as
    /// the environments return it) with `steps_left` steps to go: a dict
    /// of the actions not at their default, as pyRDDLGym expects them.
    /// Releases the GIL while it plans; Ctrl-C interrupts between calls.
    fn act<'py>(
        &mut self,
        py: Python<'py>,
        observation: &Bound<'py, PyDict>,
        steps_left: u64,
    ) -> PyResult<Bound<'py, PyDict>> {
        let mut state = self.cell.borrow_owner().init.clone();
        for (k, v) in observation.iter() {
            let name: String = k.extract()?;
            let Some(&i) = self.state_index.get(&name) else {
                continue;
            };
            let task = self.cell.borrow_owner();
            state[i] = match &task.state[i].range {
                Range::Bool => f64::from(u8::from(v.is_truthy()?)),
                Range::Int | Range::Real => v.extract::<f64>()?,
                Range::Object(t) | Range::Enum(t) => {
                    let s: String = v.extract()?;
                    symbol_of(task, task.members(t), &s).ok_or_else(|| {
                        InvalidActionError::new_err(format!("{name}: unknown value {s}"))
                    })? as f64
                }
            };
        }
        py.check_signals()?;
        let Agent { cell, rng, out, .. } = self;
        let steps_left = steps_left.max(1);
        let work = OnThisThread((cell, rng, out, state));
        py.detach(move || {
            // Through a method, so that the closure takes the whole wrapper
            // (a pattern would capture its fields one by one).
            let (cell, rng, out, state) = work.into_inner();
            cell.with_dependent_mut(|_, a| {
                a.planner.act(&mut a.sim, &state, steps_left, rng, out);
            })
        });
        if py.check_signals().is_err() {
            return Err(PyKeyboardInterrupt::new_err("interrupted while planning"));
        }
        let task = self.cell.borrow_owner();
        let d = PyDict::new(py);
        for (i, a) in task.actions.iter().enumerate() {
            if self.out[i] != a.default {
                let v = match a.range {
                    Range::Bool => true.into_pyobject(py)?.to_owned().into_any(),
                    _ => self.np.value(py, task, &a.range, self.out[i])?,
                };
                d.set_item(&self.action_keys[i], v)?;
            }
        }
        Ok(d)
    }

    /// What the planner's last decision did (its trials, root value), as
    /// JSON text, for planners that search.
    fn last_decision(&self) -> Option<String> {
        self.cell
            .with_dependent(|_, a| a.planner.last_decision())
            .map(|v| v.to_string())
    }
}

/// Lets a planner's state into `Python::detach`, which asks for `Send`
/// because a closure could in principle move to another thread. It does
/// not: `detach` runs the closure on the calling thread with the GIL
/// released, and what is wrapped here is plain Rust data of an unsendable
/// object that touches no Python object while it runs.
struct OnThisThread<T>(T);

// SAFETY: see above; the value never leaves the thread that made it.
unsafe impl<T> Send for OnThisThread<T> {}

impl<T> OnThisThread<T> {
    fn into_inner(self) -> T {
        self.0
    }
}

/// Translates files as `relplan convert` does: PPDDL problems to RDDL
/// (`to="rddl"`: a domain file and an instance file per problem), or an
/// RDDL instance (or NDR rule files) to PPDDL (`to="ppddl"`). Returns a
/// dict of file name to text; nothing is written.
#[pyfunction]
#[pyo3(signature = (files, to, instance=None))]
fn convert(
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
fn record(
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
    let task = load_task(py, files, instance)?;
    let work = OnThisThread((pol.take(), task));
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
fn learn(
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
    m.add_function(wrap_pyfunction!(load, m)?)?;
    m.add_function(wrap_pyfunction!(check, m)?)?;
    m.add_function(wrap_pyfunction!(planners, m)?)?;
    m.add_function(wrap_pyfunction!(convert, m)?)?;
    m.add_function(wrap_pyfunction!(record, m)?)?;
    m.add_function(wrap_pyfunction!(learn, m)?)?;
    let py = m.py();
    m.add("RelplanError", py.get_type::<RelplanError>())?;
    m.add("LoadError", py.get_type::<LoadError>())?;
    m.add("InvalidActionError", py.get_type::<InvalidActionError>())?;
    m.add("PreconditionError", py.get_type::<PreconditionError>())?;
    m.add("EpisodeEndedError", py.get_type::<EpisodeEndedError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
