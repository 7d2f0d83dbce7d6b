//! Learning curves: files written, the curve falls, runs reproduce.

use crate::common::{load, root, tmp};

#[test]
fn learning_curve_writes_its_files_and_falls() {
    let t = load(&[root().join("domains/cleaning")], Some("cleaning_2"));
    let tmp = tmp("curve");
    let dir = tmp.path().to_path_buf();
    let cfg = relplan_experiment::curves::CurveConfig {
        learners: vec![relplan_learn::rl::LearnerKind::Pasula],
        lfit: Default::default(),
        domain: vec![root().join("domains/cleaning")],
        sizes: vec![5, 150],
        runs: 2,
        test: 200,
        seed: 3,
        alpha: 0.5,
        jobs: 2,
        out: dir.clone(),
        resume: false,
    };
    let pts = relplan_experiment::curves::learning_curve(&t, &cfg, &()).unwrap();
    assert_eq!(pts.len(), 2);
    assert!(
        pts[1].mean < pts[0].mean,
        "{:?}",
        pts.iter().map(|p| p.mean).collect::<Vec<_>>()
    );
    let runs = std::fs::read_to_string(dir.join("curve.csv")).unwrap();
    assert_eq!(runs.lines().count(), 1 + 4);
    assert!(
        std::fs::read_to_string(dir.join("summary.csv"))
            .unwrap()
            .lines()
            .count()
            == 3
    );
    let svg = std::fs::read_to_string(dir.join("curve.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("pasula"));
    // Same seed, same curve.
    let again = relplan_experiment::curves::learning_curve(&t, &cfg, &()).unwrap();
    assert_eq!(
        again.iter().map(|p| p.mean.to_bits()).collect::<Vec<_>>(),
        pts.iter().map(|p| p.mean.to_bits()).collect::<Vec<_>>()
    );
    // A learner of no name is refused where the name is read.
    let bad = "gula"
        .parse::<relplan_learn::rl::LearnerKind>()
        .unwrap_err();
    assert!(bad.to_string().contains("unknown learner `gula`"), "{bad}");
    let _ = std::fs::remove_dir_all(&dir);
}
