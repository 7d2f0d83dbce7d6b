//! `relplan learn` and `rddl-check` on what it writes, end to end.

use crate::common::relplan;
use crate::common::tmp;
use std::path::Path;
use std::process::Command;

fn rddl_check_passes(file: &Path) {
    let check = Command::new(env!("CARGO_BIN_EXE_rddl-check"))
        .arg(file)
        .output()
        .unwrap();
    assert!(
        check.status.success(),
        "{}",
        String::from_utf8_lossy(&check.stdout)
    );
}

#[test]
fn cli_learns_rddl_that_rddl_check_passes_and_refuses_bad_input() {
    let tmp = tmp("cli");
    let dir = tmp.path().to_path_buf();
    let exp = dir.join("exp.jsonl");
    let out = dir.join("learned.rddl");
    let o = relplan(&[
        "record",
        "domains/triangle-tireworld",
        "--instance",
        "triangle_tireworld_1",
        "--random-experiences",
        "--steps",
        "100",
        "-o",
        exp.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    let o = relplan(&[
        "learn",
        exp.to_str().unwrap(),
        "--learner",
        "lfit",
        "--skeleton",
        "domains/triangle-tireworld/domain.rddl",
        "--omega",
        "2",
        "-o",
        out.to_str().unwrap(),
        "--eval",
        "domains/triangle-tireworld",
        "--instance",
        "triangle_tireworld_1",
        "--eval-steps",
        "200",
    ]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(stdout.contains("learned") && stdout.contains("average variational distance"));
    rddl_check_passes(&out);
    // Our planners run on it, with the instance's files.
    let o = relplan(&[
        "plan",
        out.to_str().unwrap(),
        "domains/triangle-tireworld/instance1.rddl",
        "--planner",
        "uct",
        "--time-per-decision",
        "0.01",
        "--rounds",
        "2",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // Pasula's rules as PPDDL, by the file's extension; they check.
    let pddl = dir.join("learned.pddl");
    let o = relplan(&["learn", exp.to_str().unwrap(), "-o", pddl.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(std::fs::read_to_string(&pddl)
        .unwrap()
        .contains("(define (domain"));
    rddl_check_passes(&pddl);
    // Without a skeleton: a usage error that says what to add.
    let o = relplan(&[
        "learn",
        exp.to_str().unwrap(),
        "--learner",
        "lfit",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(relplan_cli::exit::USAGE));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--skeleton"));
    // A skeleton with a syntax error: file:line:col.
    let bad = dir.join("bad.rddl");
    std::fs::write(&bad, "domain d {\n  types { t : object; };\n  pvariables { p : { state-fluent, bool, default = false } };\n}\n").unwrap();
    let o = relplan(&[
        "learn",
        exp.to_str().unwrap(),
        "--learner",
        "lfit",
        "--skeleton",
        bad.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(err.contains("bad.rddl:3:"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// `learn --eval` refuses a task the experiences were not recorded on
/// (a distance between Tireworld rules and Elevators means nothing), and
/// keeps the learned file it wrote.
#[test]
fn learn_eval_refuses_experiences_of_another_task() {
    let dir = crate::common::tmp("learn-eval-other");
    let exp = dir.path().join("exp.jsonl");
    let rules = dir.path().join("y.rules");
    let o = crate::common::relplan(&[
        "record",
        "domains/triangle-tireworld",
        "--instance",
        "triangle_tireworld_1",
        "--steps",
        "100",
        "-o",
        exp.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0));
    let o = crate::common::relplan(&[
        "learn",
        exp.to_str().unwrap(),
        "-o",
        rules.to_str().unwrap(),
        "--eval",
        "domains/elevators",
        "--instance",
        "elevators_3",
    ]);
    assert_eq!(o.status.code(), Some(3));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("does not belong to elevators_3"), "{err}");
    assert!(rules.exists());
}
