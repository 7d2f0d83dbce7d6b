//! The thesis's cleaning experiment (§3.5): PRADA against strategies that do not plan.

use crate::common::root;

#[test]
fn planning_beats_the_strategies_that_do_not_plan_on_a_hard_layout() {
    // The layout of 6 areas has big areas next to small ones (see
    // domains/cleaning/instance6.rddl). Wiping a big area takes about 2.5
    // wipes and a small one 1.1; pushing the big one's dirt onto the small
    // one (1.25 actions) leaves a medium area (1.5 wipes). PRADA finds
    // that; the reactive and zig-zag strategies only wipe. 30 runs each;
    // the gap must be well beyond the noise.
    let dir = std::env::temp_dir().join(format!("relplan-prada-exp-{}", std::process::id()));
    let cfg = relplan_experiment::cleaning::CleaningConfig {
        domain: root().join("domains/cleaning"),
        sizes: vec![6],
        runs: 30,
        samples: 500,
        replan: vec![1, 2],
        baselines: true,
        layout_seed: 1,
        seed: 0,
        max_actions: None,
        jobs: 2,
        out: dir.clone(),
        resume: false,
    };
    let sums = relplan_experiment::cleaning::cleaning(&cfg, &()).unwrap();
    let get = |s: &str| sums.iter().find(|x| x.strategy == s).unwrap().clone();
    for planned in ["prada-1", "prada-2"] {
        let p = get(planned);
        assert_eq!(p.cleaned, 1.0);
        assert!(p.mean_groups > 0.5, "{p:?}");
        for base in ["reactive", "zigzag"] {
            let b = get(base);
            let gap = b.mean_actions - p.mean_actions;
            assert!(
                gap > 4.0 * (p.se.powi(2) + b.se.powi(2)).sqrt(),
                "{planned} {p:?} against {base} {b:?}"
            );
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}
