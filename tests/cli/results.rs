//! `relplan results`: the summary of a server's results log.

use relplan_cli::cmd::results::summarize;
use relplan_server::RoundRecord;

#[test]
fn the_results_summary_groups_by_client_and_instance() {
    let recs: Vec<RoundRecord> = (0..4)
        .map(|i| RoundRecord {
            instance: "a".into(),
            client: if i < 2 { "x".into() } else { "y".into() },
            session: 1,
            seed: 0,
            round: i,
            reward: i as f64,
            turns: 40,
            time_used_ms: 1,
            errors: 0,
            ended: relplan_server::Ended::Horizon,
            // Client y's rounds were valued against the optimum, x's not.
            regret: (i >= 2).then_some(i as f64 * 2.0),
        })
        .collect();
    let s = summarize(&recs);
    assert!(s.contains("0.5000 ± 0.5000"), "{s}");
    assert!(s.contains("2.5000 ± 0.5000"), "{s}");
    assert!(s.contains("5.0000 ± 1.0000"), "y's regret: {s}");
    let x = s.lines().find(|l| l.starts_with('x')).unwrap();
    assert!(x.trim_end().ends_with('–'), "x has no regret: {x}");
}

/// A single round has no standard error: the summary prints "–", not 0.
#[test]
fn one_round_has_no_standard_error() {
    let rec = RoundRecord {
        instance: "a".into(),
        client: "x".into(),
        session: 1,
        seed: 0,
        round: 0,
        reward: 7.0,
        turns: 40,
        time_used_ms: 1,
        errors: 0,
        ended: relplan_server::Ended::Horizon,
        regret: Some(1.5),
    };
    let s = summarize(&[rec]);
    let x = s.lines().find(|l| l.starts_with('x')).unwrap();
    assert!(x.contains("7.0000 ± –"), "{x}");
    assert!(x.contains("1.5000 ± –"), "{x}");
    assert!(!x.contains("± 0.0000"), "{x}");
}
