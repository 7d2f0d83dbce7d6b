//! Helpers shared by this binary's tests.

use std::path::{Path, PathBuf};

/// The top of the repository (the corpus is at `../shared` beside it).
pub fn root() -> PathBuf {
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR"));
    manifest.to_path_buf()
}

/// A fresh folder for one test's files.
pub fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("relplan-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Runs `relplan` with `args` from the top of the repository.
pub fn run_relplan(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_relplan"))
        .args(args)
        .current_dir(root())
        .output()
        .unwrap()
}
