//! Seeded-trajectory regressions of the learning agent: each test plays
//! one to three runs from fixed seeds and holds them to what the thesis
//! reports (few demonstrations, the goal reached in the later episodes,
//! the safe road, one demonstration after a goal change). The thresholds
//! are properties the thesis states, but whether a given run meets them
//! is a fact about that run's random stream: a change that draws random
//! numbers in another order (a planner's sampling, the learner's search,
//! the world's outcomes) can fail one of these without any bug. When one
//! fails after such a change, rerun the experiment over many seeds
//! (`relplan rl ... --runs 20`, docs/experiments.md) and adjust the test
//! only if the property still holds there. The statistics of these
//! experiments over many runs are the business of `relplan rl` and
//! `relplan experiment`, not of the test suite.

use crate::common::{load_dir as load, root};
use crate::rl::{keeps_to_the_safe_road, thesis_v_min};
use relplan_learn::rl::{self, Algo, AutoTeacher, Config};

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
        planner: rl::Planner::Prada,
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
    // Without a teacher, REX never counts a demonstration (a few actions
    // show it: REX explores the whole episode here, and learning after
    // each of 100 actions is what made this test take minutes).
    let rex = rl::run(
        &task,
        &Config {
            algo: Algo::Rex,
            episodes: 2,
            max_actions: 12,
            ..cfg.clone()
        },
        0,
        &mut teacher,
    )
    .unwrap();
    assert!(rex.iter().all(|e| e.demonstrations == 0), "{rex:?}");
    assert!(rex.iter().all(|e| e.exploratory > 0), "{rex:?}");
}

/// Exploding Blocksworld with 5 blocks (the thesis's problem size), where
/// value iteration on the rules gives up and PRADA's samples rarely hold
/// the six actions to the goal: with the determinized search behind PRADA
/// the agent asks within the thesis's 5–7 demonstrations, and not at all in
/// the last three of six episodes (before the search: 17.2 demonstrations
/// per run over 10 episodes, about one in every episode).
#[test]
fn rex_d_learns_five_blocks_with_few_demonstrations() {
    let task = load(
        "domains/exploding-blocksworld",
        "exploding_blocksworld_5_s1",
    );
    let cfg = Config {
        algo: Algo::RexD,
        episodes: 6,
        samples: 500,
        seed: 1,
        constants: false,
        ..Default::default()
    };
    for run in 0..2 {
        let mut teacher = AutoTeacher::new(&task).unwrap();
        let eps = rl::run(&task, &cfg, run, &mut teacher).unwrap();
        let asked: usize = eps.iter().map(|e| e.demonstrations).sum();
        assert!((1..=7).contains(&asked), "run {run}: {eps:?}");
        assert!(
            eps[3..].iter().all(|e| e.demonstrations == 0 && e.success),
            "run {run}: {eps:?}"
        );
    }
}

/// The thesis's V-MIN experiment (Triangle Tireworld problem 1, P(flat) =
/// 0.35, V_min 85, ζ = 3): the agent learns the safe road, asking the
/// teacher a few times. The thesis reports about 4 demonstrations and the
/// safe road in nearly every run; we hold two runs to success in five of
/// their six last three of 20 episodes, at most 10 demonstrations in all
/// and at most one in the last five episodes. An agent that never asked
/// would not learn the road with spares in time; one that always asked
/// would ask every episode. (One miss: run 1 takes the short road in
/// episodes 10-17, lucky eight times, and loses it to a flat tire in 18,
/// after which it keeps to the safe road.)
#[test]
fn v_min_learns_the_safe_road_with_few_demonstrations() {
    keeps_to_the_safe_road(&thesis_v_min(), 0..2, 17, 1, 10, 1);
}

/// The same experiment with rules that name no objects in their contexts
/// (`--no-constants`): the agent still asks for the road with spares, and
/// then keeps to it. Before value iteration preferred taking a reward now
/// to waiting for it, this agent stopped at its first flat tire, where its
/// values promised R_max from loading a spare somewhere else, never asked,
/// and ended on the safe road in 60-70% of the last episodes. The thesis:
/// about 4 demonstrations and the safe road in nearly every run; we hold
/// two runs to success in each of the last five episodes, with 1 to 6
/// demonstrations and none in the last five. (Run 2 asks 6 times, 3 in
/// episode 1 and one in each of 13-15, since the agent relearns on each
/// refusal; it asked 3 times before.)
#[test]
fn v_min_without_constants_keeps_to_the_safe_road() {
    let cfg = Config {
        constants: false,
        ..thesis_v_min()
    };
    keeps_to_the_safe_road(&cfg, 1..3, 15, 0, 6, 0);
}

/// The goal changes after five episodes of Cranfield: the faceplate must
/// now also be fastened, which the agent has never seen done. With
/// subgoals it assembles everything itself and asks once, for the
/// fastening; without, it asks at every step of the assembly.
#[test]
fn subgoals_cut_a_goal_change_to_one_demonstration() {
    let det = load("domains/cranfield", "cranfield_det");
    let fasten = load("domains/cranfield", "cranfield_fasten");
    let run = |subgoals: bool| {
        let cfg = Config {
            algo: Algo::RexD,
            episodes: 6,
            seed: 1,
            subgoals,
            ..Default::default()
        };
        let mut t1 = AutoTeacher::new(&det).unwrap();
        let mut t2 = AutoTeacher::new(&fasten).unwrap();
        rl::run_changing(&[(1, &det), (6, &fasten)], &cfg, 0, &mut [&mut t1, &mut t2])
            .unwrap()
            .episodes
    };
    let with = run(true);
    let last = &with[5];
    assert_eq!(last.instance, "cranfield_fasten");
    assert!(with[..5].iter().all(|e| e.instance == "cranfield_det"));
    assert!(last.success, "{last:?}");
    assert_eq!(last.demonstrations, 1, "{last:?}");
    // Eight assembly actions come before the faceplate can be fastened.
    assert!(last.subgoal_actions >= 8, "{last:?}");
    assert_eq!(
        last.guidance,
        vec!["I don't know how to obtain faceplate-fastened(front-faceplate)".to_string()]
    );
    let without = run(false);
    let last = &without[5];
    assert!(last.success, "{last:?}");
    assert_eq!(last.subgoal_actions, 0);
    assert!(last.demonstrations >= 5, "{last:?}");
    // The episodes before the change do not depend on subgoals here: the
    // goal's only literal is what the agent cannot yet obtain.
    assert_eq!(with[..5], without[..5]);
}

/// REX-D with the thesis learner (LFIT and operator selection) on
/// Triangle Tireworld: it learns operators written into the domain as
/// RDDL, plans on them with value iteration, and reaches the goal in most
/// of the later episodes; its relational count knows every experience it
/// learned from, and nothing of an action never taken. V-MIN needs R_max
/// for unknown rules, which operators do not have, and is refused.
#[test]
fn rex_d_learns_with_the_thesis_learner() {
    use relplan_learn::rl::thesis::{Model, Setup};
    let files = vec![root().join("domains/triangle-tireworld")];
    let task = load("domains/triangle-tireworld", "triangle_tireworld_1");
    let setup = std::sync::Arc::new(Setup::from_files(&files, 0.005).unwrap());
    let cfg = Config {
        algo: Algo::RexD,
        learner: rl::Learner::Thesis(setup.clone()),
        episodes: 15,
        horizon: 15,
        seed: 1,
        ..Default::default()
    };
    let (mut ok, mut asked, mut acted) = (0, 0, 0);
    let mut last_exps = Vec::new();
    for run in 0..3 {
        let mut teacher = AutoTeacher::new(&task).unwrap();
        let res = rl::run_full(&task, &cfg, run, &mut teacher).unwrap();
        assert!(res.rddl.is_some(), "the thesis learner's model as RDDL");
        assert!(res.episodes.iter().map(|e| e.demonstrations).sum::<usize>() > 0);
        let later = &res.episodes[10..];
        ok += later.iter().filter(|e| e.success).count();
        asked += later.iter().map(|e| e.demonstrations).sum::<usize>();
        acted += later.iter().map(|e| e.actions).sum::<usize>();
        last_exps = res.experiences;
    }
    // 15 later episodes in all; P(flat) = 0.5 on the risky road.
    assert!(ok >= 9, "{ok} of 15 later episodes reached the goal");
    // Most later actions are its own plans, not demonstrations (a request
    // at a dead end counts as one too).
    assert!(
        2 * asked < acted,
        "{asked} demonstrations in {acted} actions"
    );
    let m = Model::learn(&setup, &last_exps, &task).unwrap();
    for e in &last_exps {
        assert!(m.k(&e.state, &e.action) >= 1, "{e:?}");
    }
    // The counts partition each action symbol's experiences into classes
    // (those the same operators apply to): a class of n experiences has k
    // = n for each, so Σ 1/k over them is a whole number of classes.
    let symbol = |a: &str| a.split('(').next().unwrap().to_string();
    for sym in ["move-car", "load-tire", "change-tire"] {
        let mine: Vec<_> = last_exps
            .iter()
            .filter(|e| symbol(&e.action) == sym)
            .collect();
        let classes: f64 = mine
            .iter()
            .map(|e| 1.0 / m.k(&e.state, &e.action) as f64)
            .sum();
        assert!((classes - classes.round()).abs() < 1e-9, "{sym}: {classes}");
        assert!(classes.round() as usize <= mine.len(), "{sym}");
    }
    // UCT on the learned RDDL plans too: the agent acts on its own more
    // often than it asks.
    let uct = Config {
        planner: rl::Planner::Uct,
        episodes: 8,
        samples: 300,
        ..cfg.clone()
    };
    let mut teacher = AutoTeacher::new(&task).unwrap();
    let eps = rl::run(&task, &uct, 0, &mut teacher).unwrap();
    let asked: usize = eps[4..].iter().map(|e| e.demonstrations).sum();
    let acted: usize = eps[4..].iter().map(|e| e.actions).sum();
    assert!(
        2 * asked < acted,
        "UCT: {asked} demonstrations in {acted} actions"
    );
    let vmin = Config {
        algo: Algo::VMin,
        ..cfg.clone()
    };
    let mut teacher = AutoTeacher::new(&task).unwrap();
    let err = rl::run(&task, &vmin, 0, &mut teacher).unwrap_err();
    assert!(matches!(err, rl::RlError::Setup(_)), "{err}");
    assert!(err.to_string().contains("R_max"), "{err}");
}

/// After a dead end (a flat tire and no spare), dead-end avoidance keeps
/// the literal an excuse would have changed, the flat tire, as dangerous,
/// from the end of that episode on. (An excuse needs rules that know a
/// flat tire stops the car; the first dead end may come before them.)
#[test]
fn dead_ends_make_the_flat_tire_dangerous() {
    let task = load("domains/triangle-tireworld", "triangle_tireworld_1");
    let cfg = Config {
        algo: Algo::RexD,
        episodes: 10,
        samples: 200,
        horizon: 8,
        seed: 2,
        dead_ends: true,
        ..Default::default()
    };
    let mut teacher = AutoTeacher::new(&task).unwrap();
    let eps = rl::run(&task, &cfg, 0, &mut teacher).unwrap();
    let flat = |e: &rl::Episode| e.dangerous.iter().any(|(l, _)| l == "-not-flattire");
    let Some(k) = eps.iter().position(flat) else {
        panic!("the flat tire never became dangerous: {eps:?}");
    };
    assert!(
        eps[k].dead_end,
        "it became dangerous in episode {}, no dead end",
        k + 1
    );
    assert!(eps[k..].iter().all(flat), "{eps:?}");
    // Nothing is dangerous before the first dead end.
    let first = eps.iter().position(|e| e.dead_end).unwrap();
    assert!(eps[..first].iter().all(|e| e.dangerous.is_empty()));
}
