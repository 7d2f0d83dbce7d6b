//! The grounded task, and the checker's diagnostics.

use super::*;

/// A grounded task: its fluents, actions, horizon, and the task JSON.
#[pyclass(frozen, module = "relplan._relplan")]
pub struct Task {
    pub(crate) task: GroundTask,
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
pub(crate) fn load(
    py: Python<'_>,
    files: Vec<PathBuf>,
    instance: Option<String>,
) -> PyResult<Task> {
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
pub(crate) fn check(
    py: Python<'_>,
    paths: Vec<PathBuf>,
    warnings: bool,
) -> PyResult<Vec<Diagnostic>> {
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
