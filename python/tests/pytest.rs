//! The Python package's tests (pytest), run from `cargo test` so that the
//! README's one test command covers Rust and Python alike.
//!
//! The test makes a virtual environment in `target/python/venv` (once),
//! installs what the package's tests need from PyPI into it
//! (`python/requirements-test.txt`: pytest, gymnasium, numpy, pyRDDLGym and
//! rddlrepository to compare against, maturin for `.ci/run`'s wheel),
//! stages the package from `python/relplan/` and the extension module
//! `cargo test` built, and runs `pytest python/tests` on it. Without network or a Python 3 with `venv`, it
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
    // The package as `cargo test` built it: the extension module is this
    // crate's cdylib, staged with the Python sources and put first on
    // PYTHONPATH. No second
    // build: maturin builds the wheel from the same code (`.ci/run` does
    // after the tests; `pip install ./python` is the user's way).
    // Test builds leave it in `target/<profile>/deps/` (beside this test
    // binary); `cargo build` copies it up to `target/<profile>/`. The newer
    // of the two is this build's.
    let deps = std::env::current_exe()
        .expect("the test binary's path")
        .parent()
        .expect("target/<profile>/deps")
        .to_path_buf();
    let cdylib = [
        deps.clone(),
        deps.parent().expect("target/<profile>").to_path_buf(),
    ]
    .iter()
    .flat_map(|d| {
        ["lib_relplan.so", "lib_relplan.dylib", "_relplan.dll"]
            .iter()
            .map(move |n| d.join(n))
    })
    .filter(|p| p.exists())
    .max_by_key(|p| std::fs::metadata(p).and_then(|m| m.modified()).ok())
    .unwrap_or_else(|| panic!("no _relplan library in {} or above it", deps.display()));
    let stage = dir.join("stage");
    let pkg = stage.join("relplan");
    let _ = std::fs::remove_dir_all(&stage);
    std::fs::create_dir_all(&pkg).expect("making the staging folder");
    for e in std::fs::read_dir(root.join("python/relplan")).expect("python/relplan") {
        let f = e.expect("a directory entry").path();
        let keep = f
            .extension()
            .is_some_and(|x| x == "py" || x == "pyi" || x == "typed");
        if keep {
            std::fs::copy(&f, pkg.join(f.file_name().expect("a file name")))
                .expect("staging a source file");
        }
    }
    std::fs::copy(&cdylib, pkg.join("_relplan.abi3.so")).expect("staging the extension module");
    let status = Command::new(&python)
        .args(["-m", "pytest", "-q", "-p", "no:cacheprovider"])
        .arg(root.join("python/tests"))
        .current_dir(&root)
        .env("PYTHONPATH", &stage)
        .env("RELPLAN_REQUIRE_PYRDDLGYM", "1")
        .status()
        .expect("running pytest");
    assert!(
        status.success(),
        "the Python package's tests failed (pytest's report is above)"
    );
}
