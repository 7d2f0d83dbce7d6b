//! One environment: an episode's state and a simulator on the task.

use super::*;

/// Reads one action value from Python in the action's range.
pub(crate) fn action_value(
    task: &GroundTask,
    i: usize,
    key: &str,
    v: &Bound<'_, PyAny>,
) -> PyResult<f64> {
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
        let task = load_task(py, files, instance, false)?;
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
        check_nondef(task, &self.actions, self.enforce_action_count_non_bool)
            .map_err(InvalidActionError::new_err)?;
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
                // pyRDDLGym ends the episode (truncated) when the next state
                // breaks a state invariant.
                let (reward, terminated, truncated) = advance(task, sim, state, acts, rng)
                    .map_err(|e| RelplanError::new_err(e.to_string()))?;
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
