//! What every integration-test binary of the workspace shares (each
//! crate's `tests/<crate>/common.rs` re-exports it and adds what only its
//! tests need): where the repository, its test data, the bundled domains
//! and the shared corpus are, and temporary folders that remove
//! themselves. It depends on no relplan crate, so any crate's tests can
//! use it.

use std::path::{Path, PathBuf};

/// The top of the repository.
pub fn root() -> PathBuf {
    // This crate is at tests/support.
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR"));
    manifest
        .parent()
        .and_then(Path::parent)
        .map(Path::to_path_buf)
        .unwrap_or_else(|| manifest.to_path_buf())
}

/// `../shared` beside the repository: the corpus, the reference figures
/// and the design notes.
pub fn shared() -> PathBuf {
    root().join("../shared")
}

/// A path in the shared corpus (`rddl/ippc2011/...`, `ppddl/...`); read in
/// place, never copied into the project.
pub fn corpus(rel: &str) -> PathBuf {
    shared().join("corpus").join(rel)
}

/// A path under `tests/data`.
pub fn data(rel: &str) -> PathBuf {
    root().join("tests/data").join(rel)
}

/// A bundled domain's folder (`domains/<name>`).
pub fn domain(name: &str) -> PathBuf {
    root().join("domains").join(name)
}

/// A fresh temporary folder named after the test, removed when dropped.
pub fn tmp(name: &str) -> tempfile::TempDir {
    tempfile::Builder::new()
        .prefix(&format!("relplan-{name}-"))
        .tempdir()
        .expect("a temporary folder")
}

/// The roots of the shared RDDL corpus: IPPC 2011 and 2014 (`rddl/`), and
/// IPPC 2018 and 2023 (`rddl-newer/`).
pub fn rddl_roots() -> Vec<PathBuf> {
    vec![corpus("rddl"), corpus("rddl-newer")]
}
