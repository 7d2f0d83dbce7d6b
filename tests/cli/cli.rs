//! The binaries as a user runs them: exit codes, output formats, sets.

use crate::common::{data, rddl_check, relplan};
use std::path::Path;
use std::process::{Command, Output};

fn p(path: &Path) -> &str {
    path.to_str().unwrap()
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

#[test]
fn exit_codes_are_as_documented() {
    assert_eq!(rddl_check(&[p(&data("ok"))]).status.code(), Some(0));
    let warn = data("err/W0001-unused-non-fluent.rddl");
    assert_eq!(rddl_check(&[p(&warn)]).status.code(), Some(0));
    assert_eq!(
        rddl_check(&["--deny-warnings", p(&warn)]).status.code(),
        Some(1)
    );
    assert_eq!(
        rddl_check(&["--no-warnings", p(&warn)]).status.code(),
        Some(0)
    );
    let err = data("err/E0101-undefined-type.rddl");
    assert_eq!(rddl_check(&[p(&err)]).status.code(), Some(2));
    assert_eq!(rddl_check(&["no/such/file.rddl"]).status.code(), Some(3));
    assert_eq!(
        rddl_check(&["--format", "yaml", p(&err)]).status.code(),
        Some(3)
    );
    assert_eq!(rddl_check(&[]).status.code(), Some(3));
    // `relplan check` is the same thing.
    assert_eq!(relplan(&["check", p(&err)]).status.code(), Some(2));
    assert_eq!(
        relplan(&["check", "--deny-warnings", p(&warn)])
            .status
            .code(),
        Some(1)
    );
}

#[test]
fn human_output_points_at_file_line_col() {
    let err = data("err/E0102-undefined-fluent.rddl");
    let o = rddl_check(&["--color", "never", p(&err)]);
    let out = stdout(&o);
    assert!(out.contains("E0102-undefined-fluent.rddl:7:40"), "{out}");
    assert!(out.contains("undefined fluent `runing`"), "{out}");
    assert!(out.contains("`running`"), "{out}");
    assert!(out.contains("1 error, 0 warnings"), "{out}");
    assert!(!out.contains('\u{1b}'), "no colour when asked for none");
}

#[test]
fn json_output_is_one_object() {
    let o = rddl_check(&["--format", "json", p(&data("err/E0107-wrong-arity.rddl"))]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["errors"], 1);
    assert_eq!(v["warnings"], 0);
    assert_eq!(v["diagnostics"][0]["code"], "E0107");
    assert_eq!(v["diagnostics"][0]["line"], 8);
}

#[test]
fn folders_form_sets_of_their_own_and_named_files_one_set() {
    let tmp = std::env::temp_dir().join(format!("relplan-sets-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&tmp);
    let dom = "domain d { pvariables { s : { state-fluent, bool, default = false }; a : { action-fluent, bool, default = false }; }; cpfs { s' = a; }; reward = s; }";
    for sub in ["one", "two"] {
        std::fs::create_dir_all(tmp.join(sub)).unwrap();
        std::fs::write(tmp.join(sub).join("domain.rddl"), dom).unwrap();
    }
    // Two folders with a domain of the same name: fine.
    let o = rddl_check(&["--format", "short", p(&tmp)]);
    assert_eq!(o.status.code(), Some(0), "{}", stdout(&o));
    assert!(stdout(&o).contains("2 files in 2 sets"));
    // The same two files named together: one set, a duplicate domain.
    let o = rddl_check(&[
        "--format",
        "short",
        p(&tmp.join("one/domain.rddl")),
        p(&tmp.join("two/domain.rddl")),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stdout(&o).contains("E0100"), "{}", stdout(&o));
    let _ = std::fs::remove_dir_all(&tmp);
}

#[test]
fn fmt_prints_canonical_text_and_refuses_broken_files() {
    let ok = data("ok/enums-switch-discrete.rddl");
    let o = relplan(&["fmt", p(&ok)]);
    assert_eq!(o.status.code(), Some(0));
    let text = stdout(&o);
    assert!(text.starts_with("domain weather {\n"), "{text}");
    // Canonical text is a fixed point of `fmt --check`.
    let tmp = std::env::temp_dir().join(format!("relplan-fmt-{}.rddl", std::process::id()));
    std::fs::write(&tmp, &text).unwrap();
    assert_eq!(relplan(&["fmt", "--check", p(&tmp)]).status.code(), Some(0));
    assert_eq!(relplan(&["fmt", "--check", p(&ok)]).status.code(), Some(1));
    let _ = std::fs::remove_file(&tmp);
    let broken = data("err/E0001-missing-semicolon.rddl");
    let o = relplan(&["fmt", p(&broken)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(o.stdout.is_empty());
    assert!(String::from_utf8_lossy(&o.stderr).contains("E0001-missing-semicolon.rddl:4:56"));
}

#[test]
fn help_points_at_examples() {
    let o = rddl_check(&["--help"]);
    assert_eq!(o.status.code(), Some(0));
    assert!(stdout(&o).contains("Examples:"));
    assert!(stdout(&o).contains("--deny-warnings"));
}

#[test]
fn ground_writes_a_task_file_and_dbn_draws_dot() {
    let dom = crate::common::root().join("domains/triangle-tireworld");
    let out = std::env::temp_dir().join(format!("relplan-task-{}.json", std::process::id()));
    let o = relplan(&[
        "ground",
        p(&dom),
        "--instance",
        "triangle_tireworld_1",
        "-o",
        p(&out),
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    // Version 2: draws are `{"Draw": name}`; the format's document says so.
    assert_eq!(v["version"], 2);
    let doc = std::fs::read_to_string(crate::common::root().join("docs/ground-task.md")).unwrap();
    assert!(doc.starts_with("# The grounded task format (version 2)"));
    assert_eq!(v["instance"], "triangle_tireworld_1");
    assert_eq!(v["horizon"], 40);
    let _ = std::fs::remove_file(&out);
    let o = relplan(&[
        "dbn",
        p(&dom),
        "--instance",
        "triangle_tireworld_1",
        "--dot",
    ]);
    let dot = stdout(&o);
    assert!(dot.starts_with("digraph dbn {"), "{dot}");
    assert!(dot.contains("vehicle-at(l-1-3)'"));
    assert!(dot.contains(" -> "));
}

#[test]
fn simulate_prints_json_with_the_documented_fields() {
    let dom = crate::common::root().join("domains/triangle-tireworld");
    let args = [
        "simulate",
        p(&dom),
        "--instance",
        "triangle_tireworld_1",
        "--policy",
        "random",
        "--rounds",
        "50",
        "--seed",
        "3",
        "--json",
    ];
    let o = relplan(&args);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for k in [
        "instance",
        "policy",
        "rounds",
        "mean",
        "sd",
        "se",
        "steps_per_second",
    ] {
        assert!(!v[k].is_null(), "missing {k}");
    }
    assert_eq!(v["policy"], "random");
    assert_eq!(v["rounds"], 50);
    assert!(
        ["bit-extract", "parent-by-parent"].contains(&v["table_index"].as_str().unwrap()),
        "{}",
        v["table_index"]
    );
    // The parent-by-parent index asked for, and the same run.
    let gather = Command::new(env!("CARGO_BIN_EXE_relplan"))
        .args(args)
        .env("RELPLAN_TABLE_INDEX", "gather")
        .output()
        .unwrap();
    let g: serde_json::Value = serde_json::from_slice(&gather.stdout).unwrap();
    assert_eq!(g["table_index"], "parent-by-parent");
    assert_eq!(g["returns"], v["returns"]);
    // The same seed gives the same run.
    let again = relplan(&args);
    let w: serde_json::Value = serde_json::from_slice(&again.stdout).unwrap();
    assert_eq!(v["returns"], w["returns"]);
    // Errors: an unknown policy, files with errors, an ambiguous instance.
    assert_eq!(
        relplan(&[
            "simulate",
            p(&dom),
            "--instance",
            "triangle_tireworld_1",
            "--policy",
            "smart"
        ])
        .status
        .code(),
        Some(3)
    );
    let bad = data("err/E0102-undefined-fluent.rddl");
    assert_eq!(relplan(&["simulate", p(&bad)]).status.code(), Some(2));
    let two = data("ok");
    let o = relplan(&["simulate", p(&two)]);
    assert_eq!(o.status.code(), Some(3));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--instance"));
    assert_eq!(
        relplan(&[
            "simulate",
            p(&two),
            "--instance",
            "weather_1",
            "--rounds",
            "5"
        ])
        .status
        .code(),
        Some(0)
    );
}

#[test]
fn plan_prints_json_and_reports_what_it_cannot_do() {
    let tw = crate::common::root().join("domains/triangle-tireworld");
    let args = &[
        "plan",
        p(&tw),
        "--instance",
        "triangle_tireworld_1",
        "--planner",
        "uct",
        "--rounds",
        "2",
        "--time-per-decision",
        "0",
        "--iterations",
        "200",
        "--json",
    ];
    let o = relplan(args);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    for k in [
        "instance", "planner", "mean", "se", "sd", "returns", "rounds", "seed", "search",
    ] {
        assert!(v.get(k).is_some(), "missing {k}");
    }
    assert_eq!(v["planner"], "uct");
    assert!(v["search"]["sim_steps_per_second"].as_f64().unwrap() > 0.0);
    // The same seed and trial budget give the same returns.
    let again = relplan(args);
    let w: serde_json::Value = serde_json::from_str(&stdout(&again)).unwrap();
    assert_eq!(v["returns"], w["returns"]);
    // Usage errors and planners that cannot run.
    assert_eq!(
        relplan(&[
            "plan",
            p(&tw),
            "--instance",
            "triangle_tireworld_1",
            "--planner",
            "prost"
        ])
        .status
        .code(),
        Some(3)
    );
    assert_eq!(
        relplan(&[
            "plan",
            p(&tw),
            "--instance",
            "triangle_tireworld_1",
            "--time-per-decision",
            "0"
        ])
        .status
        .code(),
        Some(3),
        "no budget at all"
    );
    let sa = crate::common::root().join("../shared/corpus/rddl/ippc2011/sysadmin/mdp");
    let o = relplan(&[
        "plan",
        p(&sa.join("domain.rddl")),
        p(&sa.join("instance10.rddl")),
        "--planner",
        "vi",
    ]);
    assert_eq!(o.status.code(), Some(11));
    assert!(String::from_utf8_lossy(&o.stderr).contains("too large"));
}

/// `relplan plan --regret` values every step against the exact optimum:
/// V*(s) − Q*(s, a) summed over a round. Value iteration's own actions
/// lose nothing; noop on Triangle Tireworld changes nothing, so its regret
/// is the optimum minus its return, exactly; and for any policy the mean
/// regret estimates optimum − expected return (the difference of the two
/// is a sum of zero-mean terms), so random's agrees with its returns
/// within their noise.
#[test]
fn plan_regret_is_the_loss_against_the_optimum() {
    let tw = crate::common::root().join("domains/triangle-tireworld");
    let run = |planner: &str, rounds: &str| -> serde_json::Value {
        let o = relplan(&[
            "plan",
            p(&tw),
            "--instance",
            "triangle_tireworld_1",
            "--planner",
            planner,
            "--rounds",
            rounds,
            "--seed",
            "3",
            "--regret",
            "--json",
        ]);
        assert_eq!(
            o.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
        serde_json::from_str(&stdout(&o)).unwrap()
    };
    let vi = run("vi", "50");
    let optimum = vi["regret"]["optimum"].as_f64().unwrap();
    assert_eq!(
        vi["search"]["initial_value"].as_f64().unwrap(),
        optimum,
        "the optimum is value iteration's"
    );
    assert_eq!(vi["regret"]["steps_not_valued"], 0);
    for r in vi["regret"]["per_round"].as_array().unwrap() {
        assert!(r.as_f64().unwrap().abs() < 1e-9, "value iteration lost {r}");
    }
    let noop = run("noop", "3");
    for (r, ret) in noop["regret"]["per_round"]
        .as_array()
        .unwrap()
        .iter()
        .zip(noop["returns"].as_array().unwrap())
    {
        let (r, ret) = (r.as_f64().unwrap(), ret.as_f64().unwrap());
        assert!(
            (r - (optimum - ret)).abs() < 1e-6,
            "noop: regret {r}, return {ret}"
        );
    }
    let random = run("random", "400");
    let regret = random["regret"]["mean"].as_f64().unwrap();
    let loss = optimum - random["mean"].as_f64().unwrap();
    let se = random["regret"]["se"]
        .as_f64()
        .unwrap()
        .hypot(random["se"].as_f64().unwrap());
    assert!(regret > 1.0, "random loses against the optimum");
    assert!(
        (regret - loss).abs() <= 4.0 * se,
        "random: regret {regret}, optimum − mean {loss}, se {se}"
    );
    // An instance value iteration cannot solve is refused.
    let sa = crate::common::root().join("../shared/corpus/rddl/ippc2011/sysadmin/mdp");
    let o = relplan(&[
        "plan",
        p(&sa.join("domain.rddl")),
        p(&sa.join("instance10.rddl")),
        "--planner",
        "noop",
        "--regret",
    ]);
    assert_eq!(o.status.code(), Some(11));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--regret"));
}

/// `relplan convert` both ways through files on disk, and PPDDL problems
/// run by `simulate` and `plan` like RDDL instances.
#[test]
fn convert_and_run_ppddl() {
    let dir = std::env::temp_dir().join(format!("relplan-convert-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let tw = Path::new("../shared/corpus/ppddl/ippc2008/triangle-tireworld");
    let (dom, prob) = (tw.join("domain.pddl"), tw.join("p01.pddl"));
    let out = relplan(&["convert", p(&dom), p(&prob), "--to", "rddl", "-o", p(&dir)]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let domain = dir.join("triangle-tire.rddl");
    let instance = dir.join("p01.rddl");
    assert!(domain.exists() && instance.exists());
    // The RDDL written checks clean (warnings too) and simulates.
    assert_eq!(
        rddl_check(&["--deny-warnings", p(&domain), p(&instance)])
            .status
            .code(),
        Some(0)
    );
    let sim = relplan(&[
        "simulate",
        p(&domain),
        p(&instance),
        "--policy",
        "random",
        "--rounds",
        "50",
        "--json",
    ]);
    assert_eq!(sim.status.code(), Some(0));
    let v: serde_json::Value = serde_json::from_str(&stdout(&sim)).unwrap();
    let mean = v["mean"].as_f64().unwrap();
    // The goal pays 100 once; nothing else does.
    assert!((0.0..=100.0).contains(&mean), "{mean}");
    // The PPDDL itself, directly.
    let sim = relplan(&[
        "simulate",
        p(&dom),
        p(&prob),
        "--instance",
        "p01",
        "--policy",
        "noop",
        "--rounds",
        "3",
        "--json",
    ]);
    assert_eq!(
        sim.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&sim.stderr)
    );
    let v: serde_json::Value = serde_json::from_str(&stdout(&sim)).unwrap();
    assert_eq!(v["mean"].as_f64(), Some(0.0));
    let plan = relplan(&[
        "plan",
        p(&dom),
        p(&prob),
        "--instance",
        "p01",
        "--planner",
        "uct",
        "--rounds",
        "3",
        "--time-per-decision",
        "0.02",
        "--json",
    ]);
    assert_eq!(
        plan.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&plan.stderr)
    );
    // The translation draws outcomes in interm fluents: no way back to
    // PPDDL, and the refusal says why.
    let out = relplan(&["convert", p(&domain), p(&instance), "--to", "ppddl"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("interm fluents"));
    // RDDL that PPDDL can express goes through, and checks.
    let sa = Path::new("../shared/corpus/rddl/ippc2011/sysadmin/mdp");
    let out = relplan(&[
        "convert",
        p(&sa.join("domain.rddl")),
        p(&sa.join("instance1.rddl")),
        "--to",
        "ppddl",
        "-o",
        p(&dir),
    ]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let back = dir.join("sysadmin_inst_mdp__1.ppddl");
    assert_eq!(
        rddl_check(&["--deny-warnings", p(&back)]).status.code(),
        Some(0)
    );
    // A problem that is not there is a usage error, naming the ones that are.
    let out = relplan(&[
        "convert",
        p(&dom),
        p(&prob),
        "--to",
        "rddl",
        "--instance",
        "p02",
    ]);
    assert_eq!(out.status.code(), Some(3));
    assert!(String::from_utf8_lossy(&out.stderr).contains("p01"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn experiment_cleaning_writes_its_files() {
    let dir = std::env::temp_dir().join(format!("relplan-cleaning-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let domain = crate::common::root().join("domains/cleaning");
    let o = relplan(&[
        "experiment",
        "cleaning",
        "--domain",
        p(&domain),
        "--sizes",
        "2,4",
        "--runs",
        "2",
        "--samples",
        "200",
        "--jobs",
        "2",
        "-o",
        p(&dir),
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let runs = std::fs::read_to_string(dir.join("runs.csv")).unwrap();
    // Header, then 2 layouts x 5 strategies x 2 runs, every one cleaned.
    let lines: Vec<&str> = runs.lines().collect();
    assert_eq!(
        lines[0],
        "areas,strategy,run,actions,cleaned,groups,no_plans,seconds"
    );
    assert_eq!(lines.len(), 1 + 2 * 5 * 2);
    assert!(
        lines[1..]
            .iter()
            .all(|l| l.split(',').nth(4) == Some("true")),
        "{runs}"
    );
    let summary = std::fs::read_to_string(dir.join("summary.csv")).unwrap();
    assert_eq!(summary.lines().count(), 1 + 2 * 5);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(json["summary"].as_array().unwrap().len(), 10);
    let svg = std::fs::read_to_string(dir.join("cleaning.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("prada-2") && svg.contains("zigzag"));
    // Bad input: a size out of range is a usage error, and nothing is run.
    let o = relplan(&[
        "experiment",
        "cleaning",
        "--domain",
        p(&domain),
        "--sizes",
        "1",
        "-o",
        p(&dir),
    ]);
    assert_eq!(o.status.code(), Some(3));
    assert!(String::from_utf8_lossy(&o.stderr).contains("2 to 40 areas"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn plan_with_prada_reads_rules_and_reports_bad_ones() {
    let domain = crate::common::root().join("domains/cleaning");
    let rules = domain.join("cleaning.rules");
    let o = relplan(&[
        "plan",
        p(&domain),
        "--instance",
        "cleaning_2",
        "--planner",
        "a-prada",
        "--rules",
        p(&rules),
        "--samples",
        "200",
        "--rounds",
        "3",
        "--json",
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(v["planner"], "a-prada");
    assert!(v["search"]["plans"].as_u64().unwrap() > 0);
    // A rule file with an error: the diagnostic names file:line:col.
    let bad = data("err/E0116-ndr-outcomes-above-one.rules");
    let o = relplan(&[
        "plan",
        p(&domain),
        "--instance",
        "cleaning_2",
        "--planner",
        "prada",
        "--rules",
        p(&bad),
        "--rounds",
        "1",
    ]);
    assert_ne!(o.status.code(), Some(0));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("E0116") && err.contains(".rules:"), "{err}");
}

#[test]
fn record_then_learn_and_bad_experiences_are_located() {
    let dir = std::env::temp_dir().join(format!("relplan-learn-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let domain = crate::common::root().join("domains/cleaning");
    let exp = dir.join("exp.jsonl");
    let o = relplan(&[
        "record",
        p(&domain),
        "--instance",
        "cleaning_2",
        "--random-experiences",
        "--steps",
        "60",
        "-o",
        p(&exp),
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(std::fs::read_to_string(&exp).unwrap().lines().count(), 60);
    let rules = dir.join("learned.rules");
    let o = relplan(&[
        "learn",
        p(&exp),
        "-o",
        p(&rules),
        "--eval",
        p(&domain),
        "--instance",
        "cleaning_2",
        "--eval-steps",
        "50",
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(
        stdout(&o).contains("average variational distance"),
        "{}",
        stdout(&o)
    );
    // The learned rules check clean and convert to PPDDL.
    assert_eq!(rddl_check(&[p(&rules)]).status.code(), Some(0));
    let o = relplan(&["convert", p(&rules), "--to", "ppddl"]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(
        stdout(&o).contains("(define (domain learned)"),
        "{}",
        stdout(&o)
    );
    // A broken experience file: file:line:col and no rules written.
    let bad = dir.join("bad.jsonl");
    std::fs::write(
        &bad,
        "{\"state\": [], \"action\": \"noop\", \"next\": []}\n{\"state\": 3}\n",
    )
    .unwrap();
    let out = dir.join("never.rules");
    let o = relplan(&["learn", p(&bad), "-o", p(&out)]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("bad.jsonl:2:"), "{err}");
    assert!(!out.exists());
    let _ = std::fs::remove_dir_all(&dir);
}

/// `relplan rl`'s new options refuse what they cannot do with a message
/// and a status, before any run starts: a change at episode 1 or past the
/// last, an instance the domain does not have, an unknown learner, and
/// V-MIN with the thesis learner (its operators have no rules to pay
/// R_max on). A good change runs and writes the instance of each episode.
#[test]
fn rl_changes_and_learners_are_checked() {
    let cranfield = crate::common::root().join("domains/cranfield");
    let out = std::env::temp_dir().join(format!("relplan-cli-rl-{}", std::process::id()));
    let o_arg = out.to_str().unwrap().to_string();
    let base = |extra: &[&str]| -> Output {
        let mut args = vec![
            "rl",
            "--domain",
            p(&cranfield),
            "--problem",
            "cranfield_det",
            "--runs",
            "1",
            "--episodes",
            "2",
            "--samples",
            "50",
            "-o",
            &o_arg,
        ];
        args.extend_from_slice(extra);
        relplan(&args)
    };
    for (extra, code, says) in [
        (vec!["--change-at", "1:cranfield_fasten"], 3, "--change-at"),
        (vec!["--change-at", "3:cranfield_fasten"], 3, "--change-at"),
        (
            vec!["--change-at", "2:no_such_instance"],
            3,
            "no_such_instance",
        ),
        (
            vec!["--learner", "gula"],
            3,
            "invalid value 'gula' for '--learner",
        ),
    ] {
        let o = base(&extra);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(code), "{extra:?}: {err}");
        assert!(err.contains(says), "{extra:?}: {err}");
    }
    let o = base(&["--learner", "thesis", "--algo", "v-min"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_ne!(o.status.code(), Some(0), "{err}");
    assert!(err.contains("R_max"), "{err}");
    let o = base(&["--change-at", "2:cranfield_fasten"]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let csv = std::fs::read_to_string(out.join("episodes.csv")).unwrap();
    let instances: Vec<&str> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap())
        .collect();
    assert_eq!(instances, ["cranfield_det", "cranfield_fasten"]);
    let _ = std::fs::remove_dir_all(&out);
}

/// `relplan plan --trace`: one line per step, whose rewards add up to each
/// round's return, whose changes chain (each change starts from the value
/// the earlier lines left, from the initial state on), and whose decisions
/// say what the search did.
#[test]
fn plan_trace_replays_the_run() {
    let tw = crate::common::root().join("domains/triangle-tireworld");
    let trace = std::env::temp_dir().join(format!("relplan-trace-{}.jsonl", std::process::id()));
    let o = relplan(&[
        "plan",
        p(&tw),
        "--instance",
        "triangle_tireworld_1",
        "--rounds",
        "3",
        "--time-per-decision",
        "0",
        "--iterations",
        "50",
        "--seed",
        "4",
        "--json",
        "--trace",
        p(&trace),
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    let text = std::fs::read_to_string(&trace).unwrap();
    let _ = std::fs::remove_file(&trace);
    let lines: Vec<serde_json::Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len() as u64, v["steps"].as_u64().unwrap());
    let task = relplan_task::load::load(&[tw.clone()], Some("triangle_tireworld_1"))
        .unwrap_or_else(|e| panic!("{}", e.message()));
    let returns = v["returns"].as_array().unwrap();
    let mut state: std::collections::HashMap<String, f64> = Default::default();
    let mut sums = vec![0.0; returns.len()];
    let mut last_step = 0;
    for l in &lines {
        let round = l["round"].as_u64().unwrap() as usize;
        let step = l["step"].as_u64().unwrap();
        if step == 1 {
            state = task
                .state
                .iter()
                .zip(&task.init)
                .map(|(f, v)| (f.name.clone(), *v))
                .collect();
        } else {
            assert_eq!(step, last_step + 1);
        }
        last_step = step;
        sums[round - 1] += l["reward"].as_f64().unwrap();
        for c in l["changed"].as_array().unwrap() {
            let name = c["fluent"].as_str().unwrap();
            assert_eq!(state[name], c["from"].as_f64().unwrap(), "{name} in {l}");
            state.insert(name.to_string(), c["to"].as_f64().unwrap());
        }
        assert!(
            l["actions"].as_array().unwrap().len() <= 1,
            "max-nondef-actions is 1"
        );
        assert!(l["decision"]["trials"].as_u64().unwrap() <= 50);
    }
    for (s, r) in sums.iter().zip(returns) {
        assert!((s - r.as_f64().unwrap()).abs() < 1e-9, "{s} vs {r}");
    }
}

/// `relplan learn --per-object`: table clearing's carries learned per
/// object, written as rules that check clean and as PPDDL; refused, before
/// any learning, for lfit and for RDDL output.
#[test]
fn learn_per_object_writes_rules_and_ppddl() {
    let domain = crate::common::root().join("domains/table-clearing");
    let dir = std::env::temp_dir().join(format!("relplan-cli-per-object-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let exp = dir.join("exp.jsonl");
    let o = relplan(&[
        "record",
        p(&domain),
        "--instance",
        "table_clearing_ch4_3",
        "--random-experiences",
        "--steps",
        "400",
        "-o",
        p(&exp),
    ]);
    succeeded(&o);
    let rules = dir.join("carry.rules");
    let o = relplan(&["learn", p(&exp), "--per-object", "-o", p(&rules)]);
    succeeded(&o);
    let text = std::fs::read_to_string(&rules).unwrap();
    assert!(text.contains("move-stacks(X)"), "{text}");
    assert_eq!(rddl_check(&[p(&rules)]).status.code(), Some(0));
    let o = relplan(&["convert", p(&rules), "--to", "ppddl"]);
    succeeded(&o);
    assert!(stdout(&o).contains("(forall (?a1)"), "{}", stdout(&o));
    for extra in [&["--learner", "lfit"][..], &["-o", "never.rddl"][..]] {
        let never = dir.join("never.rules");
        let mut args = vec!["learn", p(&exp), "--per-object", "-o", p(&never)];
        args.extend_from_slice(extra);
        let o = relplan(&args);
        assert_eq!(
            o.status.code(),
            Some(3),
            "{extra:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert!(!never.exists() && !Path::new("never.rddl").exists());
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Exit status 0, or the command's standard error in the failure.
fn succeeded(o: &Output) {
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// A path with nothing to check is an error (exit 3), so that a mistyped
/// path cannot pass a CI check.
#[test]
fn a_folder_with_nothing_to_check_is_an_error() {
    let dir = crate::common::tmp("empty-check");
    let o = rddl_check(&[p(dir.path())]);
    assert_eq!(o.status.code(), Some(3));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("nothing to check"), "{err}");
    assert_eq!(relplan(&["check", p(dir.path())]).status.code(), Some(3));
}

/// An empty `.rddl` file (no bytes at all) is a warning, not "no problems".
#[test]
fn an_empty_rddl_file_is_a_warning() {
    let dir = crate::common::tmp("empty-file");
    let f = dir.path().join("empty.rddl");
    std::fs::write(&f, "").unwrap();
    let o = rddl_check(&["--color", "never", p(&f)]);
    assert_eq!(o.status.code(), Some(0));
    let out = stdout(&o);
    assert!(
        out.contains("W0009") && out.contains("empty.rddl:1:1"),
        "{out}"
    );
    assert!(out.contains("0 errors, 1 warning"), "{out}");
    assert_eq!(
        rddl_check(&["--deny-warnings", p(&f)]).status.code(),
        Some(1)
    );
}

/// `convert --to ppddl` without `-o` writes each file's name in a PPDDL
/// comment, so the output reads back as PPDDL.
#[test]
fn converted_ppddl_on_stdout_is_ppddl() {
    let d = crate::common::corpus("rddl/ippc2011/sysadmin/mdp");
    let o = relplan(&[
        "convert",
        p(&d.join("domain.rddl")),
        p(&d.join("instance1.rddl")),
        "--to",
        "ppddl",
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let text = stdout(&o);
    assert!(
        text.starts_with(";; ---- "),
        "{}",
        &text[..text.len().min(80)]
    );
    let dir = crate::common::tmp("converted-ppddl");
    let f = dir.path().join("x.ppddl");
    std::fs::write(&f, &text).unwrap();
    let check = rddl_check(&[p(&f)]);
    assert_eq!(check.status.code(), Some(0), "{}", stdout(&check));
}

/// A results log none of whose lines is a round record is an error.
#[test]
fn a_results_log_with_no_readable_line_is_an_error() {
    let dir = crate::common::tmp("junk-log");
    let f = dir.path().join("junk.jsonl");
    std::fs::write(&f, "junk\n{\"not\": \"a round\"}\n").unwrap();
    let o = relplan(&["results", p(&f)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("none of its 2 line"));
}

/// `plan` refuses a POMDP as `connect` does (its planners read the state,
/// which a POMDP hides), with exit 11.
#[test]
fn plan_refuses_a_pomdp() {
    let d = crate::common::corpus("rddl/ippc2011/sysadmin/pomdp");
    let o = relplan(&[
        "plan",
        p(&d),
        "--instance",
        "sysadmin_inst_pomdp__1",
        "--planner",
        "noop",
        "--rounds",
        "1",
    ]);
    assert_eq!(o.status.code(), Some(11));
    assert!(String::from_utf8_lossy(&o.stderr).contains("partially observable"));
}

/// The examples `convert --help` gives run, and every variant
/// `generate --list` offers is one `generate` accepts.
#[test]
fn help_examples_and_listed_variants_work() {
    let help = stdout(&relplan(&["convert", "--help"]));
    let examples: Vec<&str> = help
        .lines()
        .filter_map(|l| l.trim().strip_prefix("relplan convert "))
        .collect();
    assert!(examples.len() >= 2, "{help}");
    let dir = crate::common::tmp("convert-examples");
    for e in examples {
        let mut args: Vec<String> = std::iter::once("convert".to_string())
            .chain(e.split_whitespace().map(String::from))
            .collect();
        // Write into a temporary folder instead of out/.
        if let Some(i) = args.iter().position(|a| a == "-o") {
            args[i + 1] = dir.path().to_string_lossy().into_owned();
        }
        let a: Vec<&str> = args.iter().map(String::as_str).collect();
        let o = relplan(&a);
        assert_eq!(
            o.status.code(),
            Some(0),
            "{e}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
    let list = stdout(&relplan(&["generate", "--list"]));
    let line = list
        .lines()
        .find(|l| l.starts_with("cranfield"))
        .expect("cranfield in the list");
    let offered = line.rsplit("with it ").next().unwrap();
    let names: Vec<&str> = offered
        .split([',', ' '])
        .filter(|w| !w.is_empty() && *w != "or")
        .collect();
    assert!(names.len() >= 6, "{names:?}");
    for v in names {
        let out = dir.path().join(format!("cranfield-{v}.rddl"));
        let o = relplan(&["generate", "cranfield", "--variant", v, "-o", p(&out)]);
        assert_eq!(
            o.status.code(),
            Some(0),
            "variant {v}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
}

/// `experiment cleaning` away from the repository's top says where its
/// domain is expected and how to name it (exit 3, before any work).
#[test]
fn experiment_outside_the_repository_says_how_to_find_its_domain() {
    let dir = crate::common::tmp("experiment-elsewhere");
    let out = dir.path().join("out");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_relplan"))
        .args(["experiment", "cleaning", "-o", p(&out)])
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(3));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("--domain"), "{err}");
    // `fmt --help` names no option that does not exist.
    let help = stdout(&relplan(&["fmt", "--help"]));
    assert!(
        !help.contains("--write") && !help.contains("rewritten"),
        "{help}"
    );
}

/// A mistyped `--instance` gets the nearest name and the instances in
/// natural order; `--rounds` below 1 is a usage error with a plain message.
#[test]
fn instance_names_and_round_counts_are_checked_plainly() {
    let d = crate::common::corpus("rddl/ippc2011/sysadmin/mdp");
    let o = relplan(&[
        "simulate",
        p(&d),
        "--instance",
        "sysadmin_inst_mdp__l",
        "--rounds",
        "1",
    ]);
    assert_eq!(o.status.code(), Some(3));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("did you mean `sysadmin_inst_mdp__1`?"),
        "{err}"
    );
    let i2 = err.find("sysadmin_inst_mdp__2,").expect("__2 listed");
    let i10 = err.find("sysadmin_inst_mdp__10").expect("__10 listed");
    assert!(i2 < i10, "natural order: {err}");
    for bad in ["0", "-1"] {
        for cmd in ["simulate", "plan"] {
            let o = relplan(&[
                cmd,
                p(&d),
                "--instance",
                "sysadmin_inst_mdp__1",
                "--rounds",
                bad,
            ]);
            assert_eq!(o.status.code(), Some(3), "{cmd} --rounds {bad}");
            let err = String::from_utf8_lossy(&o.stderr);
            assert!(
                err.contains("must be at least 1") && !err.contains("-- -1"),
                "{err}"
            );
        }
    }
}

/// A binary file is "not a text file" (exit 3) without its bytes echoed;
/// `fmt` on a PPDDL file says it formats RDDL only.
#[test]
fn binary_files_and_fmt_on_ppddl_are_refused_plainly() {
    let dir = crate::common::tmp("binary-file");
    let f = dir.path().join("bin.rddl");
    std::fs::write(&f, b"\x7fELF\x02\x01\x01\x00\x00\x00\x00\x00garbage").unwrap();
    let o = rddl_check(&[p(&f)]);
    assert_eq!(o.status.code(), Some(3));
    let all = format!("{}{}", stdout(&o), String::from_utf8_lossy(&o.stderr));
    assert!(all.contains("not a text file"), "{all}");
    assert!(!all.contains("ELF"), "{all}");
    let pddl = crate::common::corpus("ppddl/ippc2008/ex-blocksworld/domain.pddl");
    let o = relplan(&["fmt", p(&pddl)]);
    assert_eq!(o.status.code(), Some(3));
    assert!(String::from_utf8_lossy(&o.stderr).contains("formats RDDL files only"));
}

/// Messages name what the user named: a write into a folder that does not
/// exist names the file asked for (not a temporary file beside it), and
/// `serve --dir` names its path once.
#[test]
fn errors_name_the_users_paths_once() {
    let o = relplan(&[
        "ground",
        "domains/triangle-tireworld",
        "--instance",
        "triangle_tireworld_1",
        "-o",
        "/nonexistent/dir/task.json",
    ]);
    assert_eq!(o.status.code(), Some(3));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains(
            "writing /nonexistent/dir/task.json: the folder /nonexistent/dir does not exist"
        ),
        "{err}"
    );
    assert!(!err.contains(".tmp"), "{err}");
    let o = relplan(&["serve", "--dir", "/nonexistent"]);
    assert_eq!(o.status.code(), Some(3));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.matches("/nonexistent").count(), 1, "{err}");
}

/// `plan --json` writes durations as seconds, as `--time-per-decision`
/// takes them.
#[test]
fn plan_json_writes_durations_in_seconds() {
    let o = relplan(&[
        "plan",
        "domains/triangle-tireworld",
        "--instance",
        "triangle_tireworld_1",
        "--rounds",
        "1",
        "--time-per-decision",
        "0.01",
        "--json",
    ]);
    assert_eq!(o.status.code(), Some(0));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["search"]["config"]["time_per_decision"], 0.01);
    // Choices as `--backup` takes them.
    let backup = v["search"]["config"]["backup"]
        .as_str()
        .unwrap()
        .to_string();
    let help = stdout(&relplan(&["plan", "--help"]));
    assert!(
        help.contains(&format!("- {backup}:")),
        "`{backup}` is not a --backup value"
    );
}

/// Every example in every `--help` (relplan's commands, their
/// subcommands, rddl-check) is one the command line accepts, and the
/// inputs it names exist: each file or folder under `domains/` or
/// `../shared/`, and each `--instance`/`--problem` among the instances of
/// the files the example names. (Running them all would take minutes:
/// convert's are run above, the others are run by their own tests.)
#[test]
fn every_help_example_parses_and_names_existing_inputs() {
    use clap::{CommandFactory, Parser};
    fn examples(cmd: &clap::Command, out: &mut Vec<String>) {
        let mut c = cmd.clone();
        if let Some(h) = c.get_after_help() {
            for line in h.to_string().lines() {
                let l = line.trim();
                if l.starts_with("relplan ") || l.starts_with("rddl-check ") {
                    // Up to a pipe, a redirection or a second command.
                    let end = l.find(['|', '>', '&']).unwrap_or(l.len());
                    out.push(l[..end].trim().to_string());
                }
            }
        }
        for sub in c.get_subcommands_mut() {
            examples(sub, out);
        }
    }
    let mut all = Vec::new();
    examples(&relplan_cli::cmd::Cli::command(), &mut all);
    examples(&relplan_cli::RddlCheckCli::command(), &mut all);
    assert!(all.len() > 40, "{}", all.len());
    let mut problems = Vec::new();
    for e in &all {
        let words: Vec<&str> = e.split_whitespace().collect();
        let parsed = if words[0] == "relplan" {
            relplan_cli::cmd::Cli::try_parse_from(&words).map(|_| ())
        } else {
            relplan_cli::RddlCheckCli::try_parse_from(&words).map(|_| ())
        };
        if let Err(err) = parsed {
            problems.push(format!("{e}: {}", err.kind()));
            continue;
        }
        let mut inputs = Vec::new();
        let mut instance = None;
        for (i, w) in words.iter().enumerate() {
            let prev = if i > 0 { words[i - 1] } else { "" };
            if ["-o", "--output", "--bundled"].contains(&prev) {
                continue;
            }
            if ["--instance", "--problem"].contains(&prev) {
                instance = Some(*w);
            } else if (w.starts_with("domains/") || w.starts_with("../shared/")) && !w.contains('*')
            {
                let path = crate::common::root().join(w);
                if !path.exists() {
                    problems.push(format!("{e}: `{w}` does not exist"));
                }
                // A skeleton is not where the instance is.
                if prev != "--skeleton" && !inputs.contains(&path) {
                    inputs.push(path);
                }
            }
        }
        if let (Some(name), false) = (instance, inputs.is_empty()) {
            match relplan_task::load::instance_names(&inputs) {
                Ok(names) if names.iter().any(|n| n == name) => {}
                Ok(names) => problems.push(format!("{e}: no instance `{name}` in {names:?}")),
                Err(err) => problems.push(format!("{e}: {err}")),
            }
        }
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

/// `rl` names its inputs as every command does (FILES, `--instance`), and
/// still as it used to (`--domain`, `--problem`), not both at once.
#[test]
fn rl_takes_files_and_instance_like_every_command() {
    let dir = crate::common::tmp("rl-inputs");
    let run = |args: &[&str], out: &str| {
        let out = dir.path().join(out);
        let mut a = vec![
            "rl",
            "--algo",
            "rex",
            "--episodes",
            "1",
            "--runs",
            "1",
            "--samples",
            "50",
        ];
        a.extend_from_slice(args);
        a.extend(["-o", p(&out)]);
        (relplan(&a), out)
    };
    for (args, name) in [
        (
            &[
                "domains/triangle-tireworld",
                "--instance",
                "triangle_tireworld_2",
            ][..],
            "new",
        ),
        (
            &[
                "--domain",
                "domains/triangle-tireworld",
                "--problem",
                "triangle_tireworld_2",
            ][..],
            "old",
        ),
    ] {
        let (o, out) = run(args, name);
        assert_eq!(
            o.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
        let c: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("config.json")).unwrap())
                .unwrap();
        assert_eq!(c["tasks"][0]["instance"], "triangle_tireworld_2");
    }
    let (o, _) = run(
        &[
            "domains/triangle-tireworld",
            "--domain",
            "domains/cranfield",
        ],
        "both",
    );
    assert_eq!(o.status.code(), Some(3));
}

/// Every command with a bad argument exits with the code
/// docs/exit-codes.md gives it: an unknown flag, a missing input, a bad
/// choice are usage or I/O errors (3); an input with errors is 2.
#[test]
fn every_command_exits_with_its_documented_code_on_bad_arguments() {
    let commands = crate::common::commands();
    let mut wrong = Vec::new();
    // An unknown flag, on every command (new ones included).
    for c in &commands {
        let code = relplan(&[c, "--no-such-flag"]).status.code();
        if code != Some(3) {
            wrong.push(format!("{c} --no-such-flag: {code:?}"));
        }
    }
    let err = data("err/E0101-undefined-type.rddl");
    let err = p(&err);
    let syntax_err = data("err/E0001-missing-semicolon.rddl");
    let syntax_err = p(&syntax_err);
    let dir = crate::common::tmp("bad-arguments");
    let out = dir.path().join("out");
    let out = p(&out);
    let cases: Vec<(Vec<&str>, i32)> = vec![
        (vec!["check", "nosuch.rddl"], 3),
        (vec!["check", err], 2),
        (vec!["fmt", "nosuch.rddl"], 3),
        // fmt reads syntax only (as rustfmt formats code that does not
        // type-check): a syntax error is its 2.
        (vec!["fmt", syntax_err], 2),
        (vec!["ground", "nosuch.rddl"], 3),
        (vec!["ground", err], 2),
        (vec!["dbn", "nosuch.rddl", "--dot"], 3),
        (vec!["simulate", "nosuch.rddl", "--policy", "noop"], 3),
        (
            vec![
                "simulate",
                "domains/triangle-tireworld",
                "--policy",
                "nosuch",
            ],
            3,
        ),
        (vec!["simulate", err, "--policy", "noop"], 2),
        (vec!["plan", "nosuch.rddl"], 3),
        (
            vec!["plan", "domains/triangle-tireworld", "--planner", "nosuch"],
            3,
        ),
        (
            vec!["plan", "domains/triangle-tireworld", "--instance", "nosuch"],
            3,
        ),
        (vec!["plan", err], 2),
        (vec!["serve", "--dir", "nosuch"], 3),
        (vec!["connect", "--instance", "x", "--planner", "nosuch"], 3),
        (vec!["results", "nosuch.jsonl"], 3),
        (vec!["bench", "nosuch"], 3),
        (vec!["convert", "nosuch.pddl", "--to", "rddl"], 3),
        (
            vec!["convert", "domains/triangle-tireworld", "--to", "klingon"],
            3,
        ),
        (vec!["generate", "nosuch-domain"], 3),
        (
            vec![
                "record",
                "nosuch.rddl",
                "--policy",
                "random",
                "--steps",
                "1",
                "-o",
                out,
            ],
            3,
        ),
        (vec!["learn", "nosuch.jsonl", "-o", out], 3),
        (vec!["learn-eval", "--domain", "nosuch", "-o", out], 3),
        (vec!["experiment", "nosuch"], 3),
        (vec!["rl", "nosuch", "--algo", "rex", "-o", out], 3),
        (
            vec![
                "rl",
                "domains/triangle-tireworld",
                "--algo",
                "nosuch",
                "-o",
                out,
            ],
            3,
        ),
        (
            vec![
                "rl",
                "domains/triangle-tireworld",
                "--algo",
                "rex",
                "--episodes",
                "0",
                "-o",
                out,
            ],
            3,
        ),
        (vec!["completions", "tcsh"], 3),
        (vec!["man", "-o"], 3),
    ];
    // Every command is tried with a bad input of its own too.
    for c in &commands {
        assert!(
            cases.iter().any(|(a, _)| a[0] == c.as_str()),
            "no bad-input case for `{c}`"
        );
    }
    for (args, want) in &cases {
        let code = relplan(args).status.code();
        if code != Some(*want) {
            wrong.push(format!("{}: {code:?}, documented {want}", args.join(" ")));
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}

/// `--planner` takes PROST's planner strings and its presets by name; a
/// part relplan does not implement is a usage error that names it.
#[test]
fn planner_takes_prost_strings_and_presets() {
    let run = |planner: &str| {
        relplan(&[
            "plan",
            "domains/triangle-tireworld",
            "--instance",
            "triangle_tireworld_1",
            "--planner",
            planner,
            "--rounds",
            "2",
            "--time-per-decision",
            "0.02",
            "--json",
        ])
    };
    for planner in ["[PROST -s 1 -se [IPC2014 -t 0.02]]", "ipc2011", "ipc2014"] {
        let o = run(planner);
        assert_eq!(
            o.status.code(),
            Some(0),
            "{planner}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(v["planner"], planner);
    }
    let o = run("[PROST -se [IPC2011 -t 0.02]]");
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["search"]["config"]["backup"], "mc");
    assert_eq!(v["search"]["config"]["max_search_depth"], 15);
    let o = run("[PROST -se [MaxUCT]]");
    assert_eq!(o.status.code(), Some(3));
    assert!(String::from_utf8_lossy(&o.stderr).contains("MaxUCT"));
}
