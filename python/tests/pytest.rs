//! The Python package's tests (pytest), run from `cargo test` so that the
//! README's one test command covers Rust and Python alike.
//!
//! The test makes a virtual environment in `target/python/venv` (once),
//! installs what the package and its tests need from PyPI into it
//! (`python/requirements-test.txt`: maturin, pytest, gymnasium, numpy, and
//! pyRDDLGym with rddlrepository to compare against), builds the package's
//! wheel with maturin into `target/python/wheels` (with a target directory
//! of its own: this test runs while `cargo test` holds the workspace's;
//! `.ci/run` builds it beforehand and names it in `RELPLAN_PYTHON_WHEELS`),
//! installs it, and runs `pytest python/tests`. Without network or a Python 3 with `venv`, it
//! fails with what is missing; `RELPLAN_SKIP_PYTHON=1` skips it on purpose.

use std::path::{Path, PathBuf};
use std::process::Command;

/// What the tests install (`python/requirements-test.txt`), pinned to the
/// versions the comparisons were made with.
const REQUIREMENTS: &str = include_str!("../requirements-test.txt");

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("python/ is inside the repository")
        .to_path_buf()
}

fn run(what: &str, cmd: &mut Command) {
    let out = cmd
        .output()
        .unwrap_or_else(|e| panic!("{what}: could not start {cmd:?}: {e}"));
    if !out.status.success() {
        panic!(
            "{what} failed ({}):\n{}\n{}",
            out.status,
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
    }
}

#[test]
fn python_package_tests_pass() {
    if std::env::var_os("RELPLAN_SKIP_PYTHON").is_some() {
        eprintln!("RELPLAN_SKIP_PYTHON is set: the Python package's tests are skipped");
        return;
    }
    let root = root();
    let dir = root.join("target/python");
    let venv = dir.join("venv");
    let python = venv.join("bin/python");
    let stamp = venv.join("relplan-requirements.txt");
    let wanted = REQUIREMENTS;
    if !python.exists() {
        let base = std::env::var("RELPLAN_PYTHON").unwrap_or_else(|_| "python3".into());
        run(
            "making the virtual environment",
            Command::new(base).args(["-m", "venv"]).arg(&venv),
        );
    }
    if std::fs::read_to_string(&stamp).ok().as_deref() != Some(wanted) {
        run(
            "installing the test requirements from PyPI",
            Command::new(&python)
                .args([
                    "-m",
                    "pip",
                    "install",
                    "--quiet",
                    "--disable-pip-version-check",
                    "-r",
                ])
                .arg(root.join("python/requirements-test.txt")),
        );
        std::fs::write(&stamp, wanted).expect("writing the requirements stamp");
    }
    // `.ci/run` builds the wheel before `cargo test` (with the workspace's
    // target folder, so the two builds share their dependencies) and names
    // its folder here; otherwise it is built now.
    let wheels = match std::env::var_os("RELPLAN_PYTHON_WHEELS") {
        Some(w) => PathBuf::from(w),
        None => {
            let wheels = dir.join("wheels");
            let _ = std::fs::remove_dir_all(&wheels);
            run(
                "building the wheel with maturin",
                Command::new(venv.join("bin/maturin"))
                    .args(["build", "--quiet", "--profile", "dev", "-m"])
                    .arg(root.join("python/Cargo.toml"))
                    .arg("-i")
                    .arg(&python)
                    .arg("-o")
                    .arg(&wheels)
                    .env("CARGO_TARGET_DIR", dir.join("build")),
            );
            wheels
        }
    };
    let wheel = std::fs::read_dir(&wheels)
        .expect("the wheel folder")
        .filter_map(Result::ok)
        .map(|e| e.path())
        .find(|p| p.extension().is_some_and(|x| x == "whl"))
        .expect("maturin wrote a wheel");
    run(
        "installing the wheel",
        Command::new(&python)
            .args([
                "-m",
                "pip",
                "install",
                "--quiet",
                "--disable-pip-version-check",
                "--force-reinstall",
                "--no-deps",
            ])
            .arg(&wheel),
    );
    let status = Command::new(&python)
        .args(["-m", "pytest", "-q", "-p", "no:cacheprovider"])
        .arg(root.join("python/tests"))
        .current_dir(&root)
        .env("RELPLAN_REQUIRE_PYRDDLGYM", "1")
        .status()
        .expect("running pytest");
    assert!(
        status.success(),
        "the Python package's tests failed (pytest's report is above)"
    );
}
