//! What the server serves: every instance of a directory, grounded once at
//! start and shared by all sessions (read-only while serving).

use relplan_protocol::task as ptask;
use relplan_task::ground::GroundTask;
use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;

/// An instance the server can serve: its grounded task and the text sent
/// in session-init.
pub struct Entry {
    pub task: GroundTask,
    pub task_b64: String,
    /// The instance's exact optimum, when [`Catalog::solve_optima`] found
    /// it: every round's regret is then logged.
    pub optimum: Option<relplan_plan::vi::Optimum>,
    /// For a PPDDL problem, its PPDDL and the names its translation gave.
    pub ppddl: Option<relplan_task::load::PpddlOrigin>,
    /// The task as PPDDL, for `<input-language>pddl</input-language>`:
    /// translated on first request (RDDL instances through relplan's RDDL
    /// → PPDDL translation), or why it cannot be.
    ppddl_b64: std::sync::OnceLock<Result<String, String>>,
}

impl Entry {
    /// An instance as served, from its grounded task and texts.
    pub fn new(
        task: GroundTask,
        domain_text: &str,
        instance_text: &str,
        ppddl: Option<relplan_task::load::PpddlOrigin>,
    ) -> Entry {
        Entry {
            task_b64: ptask::encode_task(domain_text, instance_text),
            task,
            optimum: None,
            ppddl,
            ppddl_b64: Default::default(),
        }
    }

    /// The task text of session-init for a client that asked for PPDDL: a
    /// PPDDL problem's own domain and problem, or the RDDL instance's PPDDL
    /// translation (boolean instances without interm fluents); the reason
    /// when there is none.
    pub fn ppddl_task(&self) -> Result<&str, &str> {
        let r = self.ppddl_b64.get_or_init(|| {
            let text = match &self.ppddl {
                Some(p) => p.text.clone(),
                None => relplan_task::to_ppddl::translate(&self.task).map_err(|e| e.to_string())?,
            };
            Ok(ptask::encode_text(&text))
        });
        r.as_deref().map_err(String::as_str)
    }
}

/// Why an instance's optimum was not solved.
#[derive(Debug, thiserror::Error)]
pub enum OptimumError {
    #[error("no such instance on this server")]
    NoSuchInstance,
    #[error("the instance is being served")]
    Serving,
    #[error("{0}")]
    Plan(#[from] relplan_plan::PlanError),
}

/// The instances of a directory, by name.
#[derive(Default)]
pub struct Catalog {
    pub instances: BTreeMap<String, Arc<Entry>>,
}

impl Catalog {
    /// The instances' names, comma-separated (for the message that names
    /// what a server has).
    pub fn names(&self) -> String {
        self.instances
            .keys()
            .map(String::as_str)
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// Loads every RDDL and PPDDL file under `dir` (each folder a set of its
    /// own, as `rddl-check` forms sets) and grounds every instance, PPDDL
    /// problems through their RDDL translation (the text clients are sent
    /// is that RDDL). Sets with errors, instances that do not ground and a
    /// second instance of a name already served are returned as messages
    /// (with the diagnostics rendered); the rest is served regardless.
    pub fn load(dir: &Path) -> std::io::Result<(Catalog, Vec<String>)> {
        let sets = relplan_front::frontend::collect_sets(&[dir.to_path_buf()])?;
        let mut cat = Catalog::default();
        let mut problems = Vec::new();
        for files in sets {
            let folder = files
                .first()
                .and_then(|f| f.parent())
                .unwrap_or(dir)
                .display()
                .to_string();
            let instances = match relplan_task::load::every_instance(&files) {
                Ok(x) => x,
                Err(e) => {
                    problems.push(format!("{folder} is not served:\n{e}"));
                    continue;
                }
            };
            for (name, loaded) in instances {
                let loaded = match loaded {
                    Ok(x) => x,
                    Err(e) => {
                        problems.push(format!("{name} is not served: {e}"));
                        continue;
                    }
                };
                if cat.instances.contains_key(&name) {
                    problems.push(format!(
                        "{name} (in {folder}): two instances of this name; the first is served"
                    ));
                    continue;
                }
                let entry = Entry::new(
                    loaded.task,
                    &loaded.domain_text,
                    &loaded.instance_text,
                    loaded.ppddl,
                );
                cat.instances.insert(name, Arc::new(entry));
            }
        }
        Ok((cat, problems))
    }

    /// Solves the instances named in `only` (every instance when it is
    /// empty) that value iteration can enumerate within `limits`, so that
    /// the server logs each round's regret against the optimum: the sum
    /// over the turns of V*(s) − Q*(s, a) for the actions the client sent
    /// (noop where they were refused). Returns, per instance tried, whether
    /// it was solved or why not. Call before serving.
    pub fn solve_optima(
        &mut self,
        only: &[String],
        limits: &relplan_plan::vi::Limits,
    ) -> Vec<(String, Result<(), OptimumError>)> {
        let mut out = Vec::new();
        for name in only {
            if !self.instances.contains_key(name) {
                out.push((name.clone(), Err(OptimumError::NoSuchInstance)));
            }
        }
        for (name, entry) in self.instances.iter_mut() {
            if !only.is_empty() && !only.contains(name) {
                continue;
            }
            let Some(e) = Arc::get_mut(entry) else {
                out.push((name.clone(), Err(OptimumError::Serving)));
                continue;
            };
            // Value iteration refuses a task without a finite horizon.
            match relplan_plan::ValueIteration::solve(&e.task, limits) {
                Ok(vi) => {
                    e.optimum = Some(vi.into_optimum());
                    out.push((name.clone(), Ok(())));
                }
                Err(err) => out.push((name.clone(), Err(OptimumError::Plan(err)))),
            }
        }
        out
    }
}
