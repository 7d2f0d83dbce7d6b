//! Learning with a teacher as an experiment: its files, and runs that reproduce.

use crate::common::{load, root};
use relplan_experiment::rl;
use relplan_learn::rl::Config;

#[test]
fn runs_are_reproducible_and_the_experiment_writes_its_files() {
    let task = load(
        &[root().join("domains/triangle-tireworld")],
        Some("triangle_tireworld_1"),
    );
    let cfg = Config {
        episodes: 4,
        samples: 300,
        seed: 8,
        ..Default::default()
    };
    let dir = std::env::temp_dir().join(format!("relplan-rl-{}", std::process::id()));
    let a = rl::experiment(&task, &cfg, 2, 2, &dir, &()).unwrap();
    let csv = std::fs::read_to_string(dir.join("episodes.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 2 * 4);
    let svg = std::fs::read_to_string(dir.join("rl.svg")).unwrap();
    assert!(svg.starts_with("<svg"));
    // Reward and success per episode beside exploration and demonstrations.
    for panel in [
        "count (mean ± se)",
        "reward (mean ± se)",
        "success rate",
        "demonstrations",
    ] {
        assert!(svg.contains(panel), "rl.svg lacks {panel}");
    }
    assert!(std::fs::read_to_string(dir.join("guidance.csv"))
        .unwrap()
        .starts_with("instance,algo,run,episode,guidance\n"));
    // Each run's experiences: one per action it took (the goal's payment
    // is the world's, not an action), and its rules, both readable.
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let col = |n: &str| header.iter().position(|h| *h == n).unwrap();
    let run0_actions: usize = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect::<Vec<_>>())
        .filter(|r| r[col("run")] == "0")
        .map(|r| r[col("actions")].parse::<usize>().unwrap())
        .sum();
    let exps = relplan_learn::experience::read(&dir.join("run-0.jsonl")).unwrap();
    assert_eq!(exps.len(), run0_actions);
    relplan_front::ndr::read_checked(&dir.join("run-0.rules")).unwrap();
    // What was run: every setting, as given.
    let c: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("config.json")).unwrap()).unwrap();
    assert_eq!(c["tasks"][0]["instance"], "triangle_tireworld_1");
    assert_eq!(c["runs"], 2);
    assert_eq!(c["seed"], 8);
    assert_eq!(c["samples"], 300);
    assert_eq!(c["episodes"], 4);
    // Choices as the command line spells them (`--planner auto`).
    assert_eq!(c["algo"], "rex-d");
    assert_eq!(c["planner"], "auto");
    assert_eq!(c["learner"], "pasula");
    assert_eq!(c["constant_cost"], cfg.constant_cost);
    assert_eq!(c["dead_end_tries"], cfg.dead_end_tries);
    assert_eq!(c["give_up"], cfg.give_up);
    let b = rl::experiment(&task, &cfg, 2, 1, &dir, &()).unwrap();
    assert_eq!(
        a.iter()
            .map(|m| (m.actions.to_bits(), m.reward.to_bits()))
            .collect::<Vec<_>>(),
        b.iter()
            .map(|m| (m.actions.to_bits(), m.reward.to_bits()))
            .collect::<Vec<_>>()
    );
    // Every episode starts again from the initial state, where some action
    // is legal: no episode is empty.
    assert!(a.iter().all(|m| m.actions >= 1.0));
    let _ = std::fs::remove_dir_all(&dir);
}
