//! `relplan bench`: every benchmark runs to its report on a small input
//! (speed is measured by running them for real, never asserted here), and
//! inputs that give nothing to measure get an answer, not a panic.

use crate::common::relplan;

fn ok(args: &[&str], says: &str) {
    let o = relplan(args);
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{args:?}: {out}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(out.contains(says), "{args:?}: {out}");
}

#[test]
fn every_benchmark_reports_on_a_small_input() {
    ok(
        &[
            "bench",
            "frontend",
            "--corpus",
            "tests/data/ok",
            "--repeat",
            "1",
        ],
        "vs rddlsim",
    );
    ok(
        &[
            "bench",
            "ppddl",
            "--corpus",
            "../shared/corpus/ppddl/ippc2008/triangle-tireworld",
            "--repeat",
            "1",
        ],
        "per file",
    );
    ok(
        &[
            "bench",
            "ground",
            "--only",
            "sysadmin_inst_mdp__1",
            "--repeat",
            "1",
        ],
        "sysadmin_inst_mdp__1",
    );
    ok(
        &["bench", "sim", "--seconds", "0.001"],
        "smallest ratio to rddlsim",
    );
    ok(
        &[
            "bench",
            "plan",
            "--domains",
            "sysadmin",
            "--rounds",
            "1",
            "--time-per-decision",
            "0",
            "--iterations",
            "5",
        ],
        "mean IPPC score",
    );
    ok(
        &[
            "bench",
            "prada",
            "--instance",
            "cleaning_4",
            "--samples",
            "50",
            "--dbn-samples",
            "5",
            "--repeat",
            "1",
        ],
        "NDR rules",
    );
    ok(
        &[
            "bench",
            "learn",
            "--instances",
            "elevators_3",
            "--per-action",
            "3",
            "--repeat",
            "1",
        ],
        "elevators_3",
    );
    ok(
        &[
            "bench",
            "serve",
            "--instance",
            "sysadmin_inst_mdp__1",
            "--rounds",
            "1",
            "--sessions",
            "2",
        ],
        "(40 turns, noop client",
    );
}

/// No rounds means no turns to time: the report says so (this panicked in
/// the percentile code once).
#[test]
fn a_serve_benchmark_without_rounds_reports_no_turns() {
    ok(
        &["bench", "serve", "--rounds", "0", "--sessions", "1"],
        "no turns were played",
    );
    let o = relplan(&["bench", "serve", "--instance", "no_such_instance"]);
    assert_eq!(o.status.code(), Some(3));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no_such_instance"));
}
