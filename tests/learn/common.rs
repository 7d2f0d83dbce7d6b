//! Helpers shared by this binary's tests: the workspace's own
//! (`relplan-test-support`) and those only these tests need.

pub use relplan_test_support::*;

use std::path::PathBuf;

/// Checks the files as one set and grounds the instance (or the only one),
/// or panics with the rendered diagnostics.
pub fn load(files: &[PathBuf], instance: Option<&str>) -> relplan_task::ground::GroundTask {
    relplan_task::load::load(files, instance).unwrap_or_else(|e| panic!("{}", e.message()))
}

/// The named instance of a folder of the repository (`domains/cranfield`).
pub fn load_dir(dir: &str, instance: &str) -> relplan_task::ground::GroundTask {
    load(&[root().join(dir)], Some(instance))
}
