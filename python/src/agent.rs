//! A planner (or a baseline) as an agent.

use super::*;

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
        let task = load_task(py, files, instance, true)?;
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
        let work = AssertSend((cell, rng, out, state));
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
