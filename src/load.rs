//! Loading a task for the commands that run one (`ground`, `dbn`,
//! `simulate`): every RDDL file named (a directory contributes the `.rddl`
//! files below it) forms one set; it is checked, one instance is chosen, and
//! that instance is grounded.

use crate::diag;
use crate::ground::{self, GroundTask};
use crate::lint;
use crate::model::CheckOptions;
use std::path::PathBuf;

/// Why a task could not be loaded: the message is ready to print (rendered
/// diagnostics included), and `code` is the exit status.
#[derive(Debug)]
pub struct LoadError {
    pub code: i32,
    pub message: String,
}

impl std::fmt::Display for LoadError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for LoadError {}

fn usage(message: String) -> LoadError {
    LoadError {
        code: lint::EXIT_USAGE,
        message,
    }
}

/// The files of all `paths`, as one set.
pub fn files(paths: &[PathBuf]) -> Result<Vec<PathBuf>, LoadError> {
    let sets = lint::collect_sets(paths).map_err(|e| usage(e.to_string()))?;
    let files: Vec<PathBuf> = sets.into_iter().flatten().collect();
    if files.is_empty() {
        return Err(usage("no RDDL files given".into()));
    }
    Ok(files)
}

/// Checks the files and grounds the named instance (or the only one).
pub fn load(paths: &[PathBuf], instance: Option<&str>) -> Result<GroundTask, LoadError> {
    let files = files(paths)?;
    let report = lint::check_files(&files, &CheckOptions { warnings: false })
        .map_err(|e| usage(e.to_string()))?;
    if report.diags.has_errors() {
        let mut msg = String::new();
        for d in report.diags.items.iter().filter(|d| d.is_error()) {
            msg.push_str(&diag::render(d, &report.sources, false));
            msg.push('\n');
        }
        msg.push_str(&format!(
            "cannot ground: {} error(s) in the input",
            report.diags.error_count()
        ));
        return Err(LoadError {
            code: lint::EXIT_ERRORS,
            message: msg,
        });
    }
    let names: Vec<&str> = report
        .model
        .instances
        .iter()
        .map(|i| i.name.as_str())
        .collect();
    let index = match instance {
        Some(n) => names.iter().position(|x| *x == n).ok_or_else(|| {
            usage(format!(
                "no instance `{n}` in the files; they have: {}",
                names.join(", ")
            ))
        })?,
        None => match names.len() {
            0 => return Err(usage("the files have no instance".into())),
            1 => 0,
            _ => {
                return Err(usage(format!(
                    "the files have {} instances; choose one with --instance: {}",
                    names.len(),
                    names.join(", ")
                )))
            }
        },
    };
    let t = std::time::Instant::now();
    let task = ground::ground(&report.model, index).map_err(|ds| {
        let mut msg = String::new();
        for d in &ds {
            msg.push_str(&diag::render(d, &report.sources, false));
            msg.push('\n');
        }
        msg.push_str("cannot ground this instance");
        LoadError {
            code: lint::EXIT_ERRORS,
            message: msg,
        }
    })?;
    tracing::debug!(instance = %task.instance, state = task.state.len(), actions = task.actions.len(), elapsed = ?t.elapsed(), "grounding ...finished");
    Ok(task)
}
