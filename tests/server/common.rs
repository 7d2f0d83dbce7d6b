//! Helpers shared by this binary's tests.

use std::path::{Path, PathBuf};

/// The top of the repository (the corpus is at `../shared` beside it).
pub fn root() -> PathBuf {
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR"));
    manifest
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| manifest.to_path_buf())
}
