//! rddl-check for editors and CI: the JSON document against its documented
//! schema (docs/rddl-check-json.md), SARIF 2.1.0, GitHub annotations, a
//! missing path in every machine format, the pre-commit hook as defined;
//! and the flags every command takes (-v, -q, --color).

use crate::common::{commands, data, rddl_check, relplan, root};
use std::collections::BTreeSet;
use std::path::Path;

fn p(path: &Path) -> &str {
    path.to_str().unwrap()
}

/// The field names of the table under `heading` in the JSON format's doc.
fn documented_fields(heading: &str) -> BTreeSet<String> {
    let doc = std::fs::read_to_string(root().join("docs/rddl-check-json.md")).unwrap();
    let at = doc.find(heading).unwrap_or_else(|| panic!("no {heading}"));
    doc[at..]
        .lines()
        .skip(1)
        .skip_while(|l| !l.starts_with('|'))
        .take_while(|l| l.starts_with('|'))
        .skip(2)
        .map(|l| {
            l.split('|')
                .nth(1)
                .unwrap()
                .trim()
                .trim_matches('`')
                .to_string()
        })
        .collect()
}

fn keys(v: &serde_json::Value) -> BTreeSet<String> {
    v.as_object().unwrap().keys().cloned().collect()
}

/// A file whose one error has a label elsewhere (a first definition),
/// with positions counted by hand.
fn duplicate_file(dir: &Path) -> std::path::PathBuf {
    let f = dir.join("dup.rddl");
    std::fs::write(
        &f,
        "domain d {\n  pvariables {\n    s : { state-fluent, bool, default = false };\n    s : { state-fluent, bool, default = false };\n  };\n  cpfs { s' = s; };\n  reward = 0;\n}\n",
    )
    .unwrap();
    f
}

fn temp_dir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("relplan-formats-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn json_output_has_the_documented_fields_and_version() {
    let dir = temp_dir("json");
    let f = duplicate_file(&dir);
    let o = rddl_check(&["--format", "json", p(&f)]);
    assert_eq!(o.status.code(), Some(2));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(keys(&v), documented_fields("### The document"));
    assert_eq!(v["version"], 1);
    let d = &v["diagnostics"][0];
    assert_eq!(keys(d), documented_fields("### A diagnostic"));
    assert_eq!(d["code"], "E0100");
    // The second `s` (line 4, column 5: four spaces before it).
    assert_eq!(
        (d["line"].as_u64(), d["column"].as_u64()),
        (Some(4), Some(5))
    );
    let l = &d["labels"][0];
    assert_eq!(keys(l), documented_fields("### A label"));
    assert_eq!(
        (l["line"].as_u64(), l["column"].as_u64()),
        (Some(3), Some(5))
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn sarif_output_is_a_sarif_2_1_0_log_of_the_same_diagnostics() {
    let dir = temp_dir("sarif");
    let f = duplicate_file(&dir);
    let o = rddl_check(&["--format", "sarif", p(&f)]);
    assert_eq!(o.status.code(), Some(2));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["version"], "2.1.0");
    let run = &v["runs"][0];
    assert_eq!(run["tool"]["driver"]["name"], "rddl-check");
    assert_eq!(run["columnKind"], "unicodeCodePoints");
    let rules = run["tool"]["driver"]["rules"].as_array().unwrap();
    let results = run["results"].as_array().unwrap();
    assert_eq!(results.len(), 1);
    let r = &results[0];
    let index = r["ruleIndex"].as_u64().unwrap() as usize;
    assert_eq!(rules[index]["id"], r["ruleId"]);
    assert_eq!(r["ruleId"], "E0100");
    assert!(rules[index]["shortDescription"]["text"]
        .as_str()
        .unwrap()
        .contains("Two definitions"));
    assert!(["error", "warning", "note", "none"].contains(&r["level"].as_str().unwrap()));
    assert!(!r["message"]["text"].as_str().unwrap().is_empty());
    let region = &r["locations"][0]["physicalLocation"]["region"];
    assert_eq!(
        (region["startLine"].as_u64(), region["startColumn"].as_u64()),
        (Some(4), Some(5))
    );
    assert_eq!(
        r["locations"][0]["physicalLocation"]["artifactLocation"]["uri"],
        p(&f)
    );
    let related = &r["relatedLocations"][0];
    assert_eq!(related["physicalLocation"]["region"]["startLine"], 3);
    // A clean file: a log with no results.
    let o = rddl_check(&[
        "--format",
        "sarif",
        p(&data("ok/enums-switch-discrete.rddl")),
    ]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["runs"][0]["results"].as_array().unwrap().len(), 0);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn github_output_is_one_escaped_workflow_command_per_diagnostic() {
    let dir = temp_dir("github");
    // A comma in the path must be escaped in the `file` property.
    let f = dir.join("a,b.rddl");
    std::fs::rename(duplicate_file(&dir), &f).unwrap();
    let o = rddl_check(&["--format", "github", p(&f)]);
    assert_eq!(o.status.code(), Some(2));
    let out = String::from_utf8(o.stdout).unwrap();
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines.len(), 1, "{out}");
    let escaped = p(&f).replace(',', "%2C");
    assert!(
        lines[0].starts_with(&format!(
            "::error file={escaped},line=4,col=5,endLine=4,endColumn=6,title=E0100::"
        )),
        "{out}"
    );
    // A help goes on its own line inside the one command: an escaped LF.
    let o = rddl_check(&[
        "--format",
        "github",
        p(&data("err/E0001-missing-semicolon.rddl")),
    ]);
    let semi = String::from_utf8(o.stdout).unwrap();
    assert_eq!(semi.lines().count(), 1, "{semi}");
    assert!(
        semi.contains("title=E0001::expected `;`") && semi.contains("%0Ahelp: "),
        "{semi}"
    );
    // The summary is on standard error, not among the annotations.
    assert!(String::from_utf8_lossy(&o.stderr).contains("1 error"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_missing_path_is_a_diagnostic_in_every_machine_format() {
    for format in ["json", "sarif", "github"] {
        let o = rddl_check(&["--format", format, "no/such/file.rddl"]);
        assert_eq!(o.status.code(), Some(3), "{format}");
        let out = String::from_utf8_lossy(&o.stdout).into_owned();
        match format {
            "json" => {
                let v: serde_json::Value = serde_json::from_str(&out).unwrap();
                assert_eq!(v["errors"], 1);
                assert_eq!(v["diagnostics"][0]["code"], "io");
                assert_eq!(v["diagnostics"][0]["file"], "no/such/file.rddl");
            }
            "sarif" => {
                let v: serde_json::Value = serde_json::from_str(&out).unwrap();
                assert_eq!(v["runs"][0]["results"][0]["ruleId"], "io");
            }
            _ => assert!(
                out.starts_with("::error file=no/such/file.rddl,title=io::"),
                "{out}"
            ),
        }
    }
    // An empty folder too.
    let dir = temp_dir("empty");
    let o = rddl_check(&["--format", "json", p(&dir)]);
    assert_eq!(o.status.code(), Some(3));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["diagnostics"][0]["file"], p(&dir));
    let _ = std::fs::remove_dir_all(&dir);
}

/// The hook's `entry` and `args` from `.pre-commit-hooks.yaml`, run as
/// pre-commit runs them (from the top of a repository).
#[test]
fn the_pre_commit_hook_checks_a_repository_and_fails_on_an_error() {
    let yaml = std::fs::read_to_string(root().join(".pre-commit-hooks.yaml")).unwrap();
    let field = |name: &str| {
        yaml.lines()
            .find_map(|l| l.trim().strip_prefix(&format!("{name}: ")))
            .unwrap_or_else(|| panic!("no {name}"))
            .to_string()
    };
    assert_eq!(field("- id"), "rddl-check");
    assert_eq!(field("entry"), "rddl-check");
    assert_eq!(field("pass_filenames"), "false");
    let args: Vec<String> = serde_json::from_str(&field("args")).unwrap();
    let repo = temp_dir("hook");
    std::fs::create_dir_all(repo.join("tire")).unwrap();
    for f in ["domain.rddl", "instance1.rddl"] {
        std::fs::copy(
            root().join("domains/triangle-tireworld").join(f),
            repo.join("tire").join(f),
        )
        .unwrap();
    }
    let run = || {
        std::process::Command::new(env!("CARGO_BIN_EXE_rddl-check"))
            .args(&args)
            .current_dir(&repo)
            .output()
            .unwrap()
    };
    assert_eq!(run().status.code(), Some(0));
    std::fs::write(repo.join("tire/broken.rddl"), "domain {").unwrap();
    let o = run();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stdout).contains("broken.rddl:1:"));
    let _ = std::fs::remove_dir_all(&repo);
}

#[test]
fn every_command_takes_verbose_quiet_and_color() {
    let tire = root().join("domains/triangle-tireworld");
    let sim = |flags: &[&str], rust_log: Option<&str>| {
        let mut args: Vec<&str> = flags.to_vec();
        args.extend([
            "simulate",
            p(&tire),
            "--instance",
            "triangle_tireworld_1",
            "--policy",
            "noop",
            "--rounds",
            "1",
        ]);
        let mut c = std::process::Command::new(env!("CARGO_BIN_EXE_relplan"));
        c.args(&args)
            .current_dir(root())
            .env_remove("RUST_LOG")
            .env_remove("RELPLAN_LOG")
            .env_remove("NO_COLOR");
        if let Some(l) = rust_log {
            c.env("RUST_LOG", l);
        }
        let o = c.output().unwrap();
        assert_eq!(o.status.code(), Some(0), "{flags:?}");
        String::from_utf8_lossy(&o.stderr).into_owned()
    };
    // Warnings only by default; -v adds info lines, without colour codes
    // on a pipe unless asked for.
    assert!(!sim(&[], None).contains("grounded"));
    let v = sim(&["-v"], None);
    assert!(
        v.contains("INFO") && v.contains("grounded triangle_tireworld_1"),
        "{v}"
    );
    assert!(!v.contains('\u{1b}'), "{v}");
    assert!(sim(&["-v", "--color", "always"], None).contains('\u{1b}'));
    assert!(!sim(&["-q"], None).contains("grounded"));
    // RUST_LOG decides when it is set.
    assert!(sim(&[], Some("info")).contains("grounded"));
    // Every subcommand accepts the three after its name too (its --help
    // lists them).
    let commands = commands();
    assert!(commands.len() > 10, "{commands:?}");
    for c in &commands {
        let o = relplan(&[c, "--help"]);
        let h = String::from_utf8_lossy(&o.stdout).into_owned();
        for flag in ["--verbose", "--quiet", "--color <WHEN>"] {
            assert!(h.contains(flag), "{c} --help lacks {flag}");
        }
    }
    let o = rddl_check(&[
        "-q",
        "--color",
        "never",
        p(&data("ok/enums-switch-discrete.rddl")),
    ]);
    assert_eq!(o.status.code(), Some(0));
}

#[test]
fn completions_cover_every_command_and_parse_in_bash() {
    for shell in ["bash", "zsh", "fish", "elvish", "powershell"] {
        let o = relplan(&["completions", shell]);
        assert_eq!(o.status.code(), Some(0), "{shell}");
        let script = String::from_utf8(o.stdout).unwrap();
        for c in commands() {
            assert!(script.contains(&c), "{shell} completion lacks {c}");
        }
        let o = relplan(&["completions", shell, "--for", "rddl-check"]);
        let script = String::from_utf8(o.stdout).unwrap();
        assert!(script.contains("deny-warnings"), "{shell}");
    }
    // The bash script is valid bash (when bash is here).
    let script = relplan(&["completions", "bash"]).stdout;
    if let Ok(mut child) = std::process::Command::new("bash")
        .arg("-n")
        .stdin(std::process::Stdio::piped())
        .spawn()
    {
        use std::io::Write;
        child.stdin.take().unwrap().write_all(&script).unwrap();
        assert!(
            child.wait().unwrap().success(),
            "bash -n rejects the script"
        );
    }
    assert_eq!(relplan(&["completions", "tcsh"]).status.code(), Some(3));
}

#[test]
fn man_pages_are_written_for_every_command_and_rddl_check() {
    let dir = temp_dir("man");
    let o = relplan(&["man", "-o", p(&dir)]);
    assert_eq!(o.status.code(), Some(0));
    let mut want: BTreeSet<String> = commands()
        .iter()
        .map(|c| format!("relplan-{c}.1"))
        .collect();
    want.insert("relplan.1".into());
    want.insert("rddl-check.1".into());
    let got: BTreeSet<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(got, want);
    let plan = std::fs::read_to_string(dir.join("relplan-plan.1")).unwrap();
    assert!(
        plan.contains(".TH relplan-plan 1"),
        "{}",
        &plan[..200.min(plan.len())]
    );
    assert!(
        plan.contains("time\\-per\\-decision"),
        "the page lists plan's options"
    );
    let check = std::fs::read_to_string(dir.join("rddl-check.1")).unwrap();
    assert!(check.contains("deny\\-warnings"));
    // Without -o, relplan.1 on standard output.
    let o = relplan(&["man"]);
    assert!(String::from_utf8_lossy(&o.stdout).contains(".TH relplan 1"));
    let _ = std::fs::remove_dir_all(&dir);
}
