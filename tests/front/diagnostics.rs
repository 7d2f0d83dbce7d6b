//! The data-driven diagnostics suite: `tests/data/err/CODE-name.rddl` must
//! produce at least one diagnostic, all of them with that code, and
//! `tests/data/ok/*.rddl` none at all. The rendered reports are snapshots.

use relplan_front::diag::{self, Code};
use relplan_front::frontend::{check_texts, with_big_stack};
use relplan_front::model::CheckOptions;
use std::collections::BTreeSet;
use std::path::Path;

/// Checks one file (on a big stack: one test nests 520 parentheses) and
/// returns its codes and its rendered report.
fn run(path: &Path) -> (Vec<Code>, String) {
    let name = format!(
        "tests/data/{}/{}",
        path.parent()
            .unwrap()
            .file_name()
            .unwrap()
            .to_string_lossy(),
        path.file_name().unwrap().to_string_lossy()
    );
    let text = std::fs::read_to_string(path).unwrap();
    with_big_stack(move || {
        let r = check_texts(&[(&name, &text)], &CheckOptions::default());
        let codes = r.diags.items.iter().map(|d| d.code).collect();
        let rendered: Vec<String> = r
            .diags
            .items
            .iter()
            .map(|d| diag::render(d, &r.sources, false))
            .collect();
        (codes, rendered.join("\n"))
    })
}

#[test]
fn each_error_file_fires_its_code_and_nothing_else() {
    insta::glob!("../data/err", "*.*", |path| {
        let stem = path.file_stem().unwrap().to_string_lossy().to_string();
        let code_str = stem.split('-').next().unwrap();
        let want = Code::from_str(code_str)
            .unwrap_or_else(|| panic!("{stem}: file name does not start with a known code"));
        let (codes, rendered) = run(path);
        assert!(!codes.is_empty(), "{stem}: no diagnostic at all");
        for c in &codes {
            assert_eq!(
                *c, want,
                "{stem}: unexpected {c} besides {want}\n{rendered}"
            );
        }
        insta::assert_snapshot!(rendered);
    });
}

#[test]
fn ok_files_are_clean() {
    insta::glob!("../data/ok", "*.*", |path| {
        let (codes, rendered) = run(path);
        assert!(codes.is_empty(), "{}:\n{rendered}", path.display());
    });
}

#[test]
fn every_code_has_a_test_file() {
    let dir = crate::common::root().join("tests/data/err");
    let tested: BTreeSet<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .filter_map(|n| n.split('-').next().map(String::from))
        .collect();
    for c in Code::ALL {
        assert!(tested.contains(c.as_str()), "no test file for {c}");
    }
}

#[test]
fn every_problem_of_a_run_is_reported() {
    // Three independent errors in one domain and one in a second block.
    let text = "domain d {
        pvariables {
            s : { state-fluent, bool, default = false };
            a : { action-fluent, bool, default = false };
        };
        cpfs { s' = a | t | u(?x); };
        reward = s + undefined_thing(1);
    }
    instance i { domain = nowhere; horizon = 1; discount = 1.0; }";
    let r = check_texts(&[("t.rddl", text)], &CheckOptions::default());
    let codes: Vec<&str> = r.diags.items.iter().map(|d| d.code.as_str()).collect();
    // `t` is an undefined fluent (a bare name outside an argument list),
    // `u(?x)` is another and `?x` is unbound, `undefined_thing(1)` is a third,
    // and `nowhere` is an unknown domain.
    assert_eq!(
        codes,
        vec!["E0102", "E0102", "E0105", "E0102", "E0112"],
        "{:#?}",
        r.diags.items
    );
}

#[test]
fn syntax_errors_in_two_blocks_are_both_reported() {
    let text = "domain d { pvariables { s : { state-fluent, bool, default = false } }; }
    instance i { domain = d horizon = 3; }";
    let r = check_texts(&[("t.rddl", text)], &CheckOptions::default());
    let lines: Vec<String> = r
        .diags
        .items
        .iter()
        .map(|d| diag::short(d, &r.sources))
        .collect();
    assert_eq!(
        lines,
        vec![
            "t.rddl:1:69: error[E0001]: expected `;`, found `}`",
            "t.rddl:2:29: error[E0001]: expected `;`, found `horizon`",
        ]
    );
}

#[test]
fn json_diagnostics_carry_positions() {
    let text = "domain d {\n  pvariables {\n    s : { state-fluent, bool, default = false };\n  };\n  cpfs { s' = q; };\n  reward = s;\n}\n";
    let r = check_texts(&[("j.rddl", text)], &CheckOptions::default());
    assert_eq!(r.diags.items.len(), 1, "{:?}", r.diags.items);
    let j = diag::JsonDiagnostic::new(&r.diags.items[0], &r.sources);
    let v = serde_json::to_value(&j).unwrap();
    assert_eq!(v["code"], "E0102");
    assert_eq!(v["severity"], "error");
    assert_eq!(v["file"], "j.rddl");
    assert_eq!(v["line"], 5);
    assert_eq!(v["column"], 15);
}

/// `docs/diagnostics.md` is generated from the codes' own explanations;
/// this test fails when it is stale (`UPDATE_DOCS=1 cargo test` rewrites it).
#[test]
fn diagnostics_doc_is_up_to_date() {
    let mut doc = String::from(
        "# Diagnostics\n\nEvery problem `rddl-check` reports has a stable code. Errors (`E…`) make the check fail (exit 2);\nwarnings (`W…`) only with `--deny-warnings` (exit 1). `rddl-check --explain CODE` prints the same text.\nEach code has an example under `tests/data/err/`, whose rendered report is snapshotted in `tests/front/snapshots/`.\n\nThis file is generated by `tests/front/diagnostics.rs` (`UPDATE_DOCS=1 cargo test -p relplan-front --test front diagnostics`).\n\n| code | severity | meaning |\n|---|---|---|\n",
    );
    for c in Code::ALL {
        let sev = match c.severity() {
            diag::Severity::Error => "error",
            diag::Severity::Warning => "warning",
        };
        doc.push_str(&format!(
            "| {c} | {sev} | {} |\n",
            c.explain().replace('|', "\\|")
        ));
    }
    let path = crate::common::root().join("docs/diagnostics.md");
    if std::env::var_os("UPDATE_DOCS").is_some() {
        std::fs::write(&path, &doc).unwrap();
    }
    let on_disk = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        on_disk == doc,
        "docs/diagnostics.md is stale: run UPDATE_DOCS=1 cargo test -p relplan-front --test front diagnostics"
    );
}
