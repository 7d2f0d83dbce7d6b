//! ARCHITECTURE.md stays the true map: every path it (or the README, or a
//! page of docs/) names exists, and every source file of the workspace is
//! named in it (a module folder's `mod.rs` or `lib.rs` by its folder).

use crate::common::root;
use std::path::Path;

fn map() -> String {
    std::fs::read_to_string(root().join("ARCHITECTURE.md")).unwrap()
}

/// The backticked words of the text.
fn quoted(text: &str) -> Vec<String> {
    text.split('`')
        .skip(1)
        .step_by(2)
        .map(str::to_string)
        .collect()
}

#[test]
fn every_path_the_map_and_the_docs_name_exists() {
    let tops = [
        "src/", "server/", "client/", "benches/", "grammar/", "tests/", "docs/", "domains/",
        "python/",
    ];
    let mut missing = Vec::new();
    let mut n = 0;
    let mut texts = vec![("ARCHITECTURE.md".to_string(), map())];
    for f in std::iter::once(root().join("README.md")).chain(
        std::fs::read_dir(root().join("docs"))
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|x| x == "md")),
    ) {
        let name = f.strip_prefix(root()).unwrap().display().to_string();
        texts.push((name, std::fs::read_to_string(&f).unwrap()));
    }
    for (file, q) in texts
        .iter()
        .flat_map(|(file, text)| quoted(text).into_iter().map(move |q| (file, q)))
    {
        // `server/src/session.rs` and `src/cli/bin/relplan.rs`, not
        // `tests/<crate>/main.rs` or `relplan bench ...`.
        let path = q.trim_end_matches(['.', ',']);
        if !tops.iter().any(|t| path.starts_with(t)) || path.contains(['<', ' ', '*', '|']) {
            continue;
        }
        n += 1;
        if !root().join(path).exists() {
            missing.push(format!("{file}: {path}"));
        }
    }
    assert!(n > 50, "only {n} paths found: is the map still there?");
    assert!(
        missing.is_empty(),
        "paths named that do not exist: {missing:?}"
    );
}

fn sources(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            sources(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The map's sections, by the folder their heading names (`### `x` (`src/x/`)`).
fn sections(text: &str) -> Vec<(String, String)> {
    text.split("\n### ")
        .skip(1)
        .filter_map(|sec| {
            let heading = sec.lines().next()?;
            let folder = quoted(heading).into_iter().rfind(|q| q.ends_with('/'))?;
            Some((folder, sec.to_string()))
        })
        .collect()
}

#[test]
fn every_source_file_is_on_the_map() {
    let secs = sections(&map());
    assert!(secs.len() > 8, "{} sections", secs.len());
    let mut files = Vec::new();
    for d in [
        "src",
        "server/src",
        "client/src",
        "benches",
        "python/src",
        "python/tests",
        "tests/support",
    ] {
        sources(&root().join(d), &mut files);
    }
    assert!(files.len() > 100);
    let mut missing = Vec::new();
    for f in &files {
        let rel = f
            .strip_prefix(root())
            .unwrap()
            .to_string_lossy()
            .replace('\\', "/");
        // The section of the longest folder that holds the file.
        let Some((_, sec)) = secs
            .iter()
            .filter(|(folder, _)| rel.starts_with(folder.as_str()))
            .max_by_key(|(folder, _)| folder.len())
        else {
            missing.push(format!("{rel} (no section)"));
            continue;
        };
        let words = quoted(sec).join(" ");
        let name = f.file_name().unwrap().to_string_lossy().to_string();
        let named = if name == "mod.rs" || name == "lib.rs" {
            let folder = f.parent().unwrap().file_name().unwrap().to_string_lossy();
            words.contains(&format!("{folder}/"))
        } else {
            words.contains(&name)
        };
        if !named {
            missing.push(rel);
        }
    }
    assert!(
        missing.is_empty(),
        "source files ARCHITECTURE.md does not name in their crate's section: {missing:?}"
    );
}

/// The workspace's `rust-version` is the true minimum, by cargo-msrv's
/// reasoning: no lower than the highest `rust-version` any locked
/// dependency declares (their sources are in cargo's registry after a
/// build), and every member inherits it. (The code itself was checked
/// with that toolchain: `cargo +1.88 check --workspace --all-targets
/// --locked`, README.)
#[test]
fn rust_version_is_the_locked_dependencies_minimum() {
    let manifest = std::fs::read_to_string(root().join("Cargo.toml")).unwrap();
    let ours = manifest
        .lines()
        .find_map(|l| l.strip_prefix("rust-version = \""))
        .and_then(|v| v.strip_suffix('"'))
        .expect("a workspace rust-version");
    let parse = |v: &str| -> Vec<u32> { v.split('.').map(|x| x.parse().unwrap()).collect() };
    let lock = std::fs::read_to_string(root().join("Cargo.lock")).unwrap();
    let home = std::env::var_os("CARGO_HOME")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| Path::new(&std::env::var_os("HOME").unwrap()).join(".cargo"));
    let registries: Vec<_> = std::fs::read_dir(home.join("registry/src"))
        .map(|d| d.map(|e| e.unwrap().path()).collect())
        .unwrap_or_default();
    let mut highest: Option<(Vec<u32>, String)> = None;
    let mut read = 0;
    for block in lock.split("[[package]]").skip(1) {
        let field = |k: &str| {
            block
                .lines()
                .find_map(|l| l.strip_prefix(&format!("{k} = \"")))
                .map(|v| v.trim_end_matches('"').to_string())
        };
        if !field("source").is_some_and(|s| s.starts_with("registry")) {
            continue;
        }
        let (name, version) = (field("name").unwrap(), field("version").unwrap());
        let Some(text) = registries.iter().find_map(|r| {
            std::fs::read_to_string(r.join(format!("{name}-{version}/Cargo.toml"))).ok()
        }) else {
            continue;
        };
        read += 1;
        if let Some(v) = text
            .lines()
            .find_map(|l| l.strip_prefix("rust-version = \""))
            .map(|v| v.trim_end_matches('"'))
        {
            let v = parse(v);
            if highest.as_ref().is_none_or(|(h, _)| v > *h) {
                highest = Some((v, format!("{name} {version}")));
            }
        }
    }
    if read == 0 {
        eprintln!("no registry sources found; nothing to compare");
        return;
    }
    let (needed, by) = highest.unwrap();
    let mut ours_v = parse(ours);
    ours_v.resize(needed.len().max(ours_v.len()), 0);
    let mut needed_v = needed.clone();
    needed_v.resize(ours_v.len(), 0);
    assert_eq!(
        ours_v, needed_v,
        "rust-version {ours}: the locked dependencies need {needed:?} ({by})"
    );
    // Every member inherits it.
    for m in [
        "src/front",
        "src/task",
        "src/plan",
        "src/protocol",
        "src/learn",
        "src/domains",
        "src/experiment",
        "server",
        "client",
        "benches",
        "python",
        "tests/support",
    ] {
        let t = std::fs::read_to_string(root().join(m).join("Cargo.toml")).unwrap();
        assert!(t.contains("rust-version.workspace = true"), "{m}");
    }
    assert!(manifest.contains("rust-version.workspace = true"));
}
