//! REX and REX-D with the automated teacher (thesis chapter 4): the loop
//! learns, explores what it does not know, plans with what it has learned
//! and asks the teacher only when it has no plan.

use relplan::ground::GroundTask;
use relplan::rl::{self, Algo, AutoTeacher, Config};
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).to_path_buf()
}

fn load(dir: &str, instance: &str) -> GroundTask {
    relplan::load::load(&[root().join(dir)], Some(instance))
        .unwrap_or_else(|e| panic!("{}", e.message))
}

/// Exploding Blocksworld with 3 blocks: the first episode explores (every
/// action is unknown), the teacher is asked only when the learned rules
/// give no plan, and once the rules are learned the agent reaches the goal
/// on its own.
#[test]
fn rex_d_learns_exploding_blocksworld_with_few_demonstrations() {
    let task = load(
        "domains/exploding-blocksworld",
        "exploding_blocksworld_3_s1",
    );
    let cfg = Config {
        algo: Algo::RexD,
        episodes: 5,
        samples: 500,
        seed: 3,
        ..Default::default()
    };
    let mut teacher = AutoTeacher::new(&task).unwrap();
    let eps = rl::run(&task, &cfg, 0, &mut teacher).unwrap();
    assert_eq!(eps.len(), 5);
    assert!(eps[0].exploratory >= 5, "{eps:?}");
    let later: usize = eps[3..]
        .iter()
        .map(|e| e.exploratory + e.demonstrations)
        .sum();
    assert!(later <= 2, "{eps:?}");
    assert!(
        eps[3..].iter().filter(|e| e.success).count() >= 1,
        "{eps:?}"
    );
    // Without a teacher, REX never counts a demonstration.
    let rex = rl::run(
        &task,
        &Config {
            algo: Algo::Rex,
            episodes: 2,
            ..cfg.clone()
        },
        0,
        &mut teacher,
    )
    .unwrap();
    assert!(rex.iter().all(|e| e.demonstrations == 0));
}

#[test]
fn runs_are_reproducible_and_the_experiment_writes_its_files() {
    let task = load("domains/triangle-tireworld", "triangle_tireworld_1");
    let cfg = Config {
        episodes: 4,
        samples: 300,
        seed: 8,
        ..Default::default()
    };
    let dir = std::env::temp_dir().join(format!("relplan-rl-{}", std::process::id()));
    let a = rl::experiment(&task, &cfg, 2, 2, &dir, &|| {}).unwrap();
    let csv = std::fs::read_to_string(dir.join("episodes.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 2 * 4);
    assert!(std::fs::read_to_string(dir.join("rl.svg"))
        .unwrap()
        .starts_with("<svg"));
    let b = rl::experiment(&task, &cfg, 2, 1, &dir, &|| {}).unwrap();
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
