//! Helpers shared by this binary's tests.

use std::path::{Path, PathBuf};

/// The top of the repository (the corpus is at `../shared` beside it).
pub fn root() -> PathBuf {
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR"));
    manifest
        .parent()
        .and_then(Path::parent)
        .map(Path::to_path_buf)
        .unwrap_or_else(|| manifest.to_path_buf())
}

/// Loads a task, or panics with the rendered diagnostics.
pub fn load(files: &[PathBuf], instance: Option<&str>) -> relplan_task::ground::GroundTask {
    relplan_task::load::load(files, instance).unwrap_or_else(|e| panic!("{e}"))
}

/// A fresh folder for one test's files.
pub fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("relplan-exp-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}
