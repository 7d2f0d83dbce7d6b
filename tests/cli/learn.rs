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

/// Ctrl-C keeps finished work: `learn-eval` interrupted by SIGINT exits
/// 130, says what it kept, and `--resume` finishes the same folder with
/// the results an uninterrupted run gives (timings aside), without
/// redoing the kept runs; `--resume` with other settings is refused.
#[cfg(unix)]
#[test]
fn ctrl_c_keeps_finished_runs_and_resume_continues_them() {
    let dir = crate::common::tmp("resume");
    let args = |out: &std::path::Path| -> Vec<String> {
        [
            "learn-eval",
            "--domain",
            "domains/triangle-tireworld",
            "--instance",
            "triangle_tireworld_1",
            "--sizes",
            "100,200,400,800",
            "--runs",
            "3",
            "--jobs",
            "1",
            "-o",
        ]
        .iter()
        .map(|s| s.to_string())
        .chain([out.to_string_lossy().into_owned()])
        .collect()
    };
    let cmd = |a: &[String]| {
        let mut c = std::process::Command::new(env!("CARGO_BIN_EXE_relplan"));
        c.args(a).current_dir(crate::common::root());
        c
    };
    // Without the seconds column: the results proper.
    let results = |out: &std::path::Path| -> Vec<String> {
        std::fs::read_to_string(out.join("curve.csv"))
            .unwrap()
            .lines()
            .map(|l| l.rsplit_once(',').unwrap().0.to_string())
            .collect()
    };
    let whole = dir.path().join("whole");
    let o = cmd(&args(&whole)).output().unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    // Interrupted once the first run is on disk.
    let part = dir.path().join("part");
    let child = cmd(&args(&part))
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let runs = part.join("runs");
    let started = std::time::Instant::now();
    while std::fs::read_dir(&runs).map_or(0, |d| d.count()) == 0 {
        assert!(started.elapsed().as_secs() < 60, "no run finished in 60 s");
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    let o = interrupt(child);
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(130), "{err}");
    let kept = std::fs::read_dir(&runs).unwrap().count();
    assert!(kept >= 1 && kept < 12, "{kept}");
    assert!(
        err.contains(&format!("interrupted: {kept} of 12 runs finished")),
        "{err}"
    );
    assert!(err.contains("--resume"), "{err}");
    assert!(!part.join("curve.csv").exists());
    let kept_times: Vec<_> = std::fs::read_dir(&runs)
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            (e.file_name(), e.metadata().unwrap().modified().unwrap())
        })
        .collect();
    // Other settings: refused, by name.
    let mut other = args(&part);
    let i = other.iter().position(|a| a == "--runs").unwrap();
    other[i + 1] = "4".into();
    other.push("--resume".into());
    let o = cmd(&other).output().unwrap();
    assert_eq!(o.status.code(), Some(3));
    assert!(String::from_utf8_lossy(&o.stderr).contains("runs: 3 → 4"));
    // The same settings: continued, the kept runs untouched.
    let mut again = args(&part);
    again.push("--resume".into());
    let o = cmd(&again).output().unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(results(&part), results(&whole));
    for (name, t) in kept_times {
        let now = runs.join(&name).metadata().unwrap().modified().unwrap();
        assert_eq!(now, t, "{name:?} was run again");
    }
}

/// Ctrl-C during `plan` with many rounds: the rounds played are reported
/// (here as JSON), with a note of how many, and the exit status is 130.
#[cfg(unix)]
#[test]
fn ctrl_c_during_plan_reports_the_rounds_played() {
    let child = std::process::Command::new(env!("CARGO_BIN_EXE_relplan"))
        .args([
            "plan",
            "domains/triangle-tireworld",
            "--instance",
            "triangle_tireworld_1",
            "--planner",
            "random",
            "--rounds",
            "100000000",
            "--json",
        ])
        .current_dir(crate::common::root())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(700));
    let o = interrupt(child);
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(130), "{err}");
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let played = v["rounds"].as_u64().unwrap();
    assert_eq!(v["returns"].as_array().unwrap().len() as u64, played);
    assert!(played > 0 && played < 100_000_000, "{played}");
    assert!(
        err.contains(&format!("interrupted: {played} of 100000000 rounds played")),
        "{err}"
    );
}

/// Ctrl-C during `record`: the experiences recorded so far are written
/// (and read back), the message says how many, and the exit status is 130.
#[cfg(unix)]
#[test]
fn ctrl_c_during_record_writes_what_was_recorded() {
    let dir = crate::common::tmp("record-interrupted");
    let out = dir.path().join("exp.jsonl");
    let child = std::process::Command::new(env!("CARGO_BIN_EXE_relplan"))
        .args([
            "record",
            "domains/triangle-tireworld",
            "--instance",
            "triangle_tireworld_1",
            "--policy",
            "uct",
            "--time-per-decision",
            "0.005",
            "--steps",
            "1000000",
            "-o",
        ])
        .arg(&out)
        .current_dir(crate::common::root())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(800));
    let o = interrupt(child);
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(130), "{err}");
    let exps = relplan_learn::experience::read(&out).unwrap();
    assert!(!exps.is_empty() && exps.len() < 1_000_000);
    assert!(
        err.contains(&format!(
            "interrupted: {} of 1000000 experiences recorded",
            exps.len()
        )),
        "{err}"
    );
}

/// Sends SIGINT (Ctrl-C) to a running command and waits for its output.
#[cfg(unix)]
fn interrupt(child: std::process::Child) -> std::process::Output {
    // SAFETY: a signal to a child process this test started and still owns.
    unsafe {
        libc::kill(child.id() as i32, libc::SIGINT);
    }
    child.wait_with_output().unwrap()
}
