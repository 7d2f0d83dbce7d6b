//! The thesis learner (LFIT candidates and operator selection): what it
//! learns on the thesis's domains, judged against the domains' own
//! descriptions (their READMEs and RDDL), and the RDDL it writes.

use crate::common::{load_dir as load, root};
use relplan_learn::experience::{self, Experience};
use relplan_learn::lfit::{self, Params};
use relplan_learn::operators::{Act, Operator};
use relplan_learn::skeleton::Skeleton;
use relplan_task::ground::GroundTask;

fn skeleton(dir: &str) -> Skeleton {
    Skeleton::from_paths(&[root().join(dir).join("domain.rddl")]).unwrap()
}

struct Run {
    ops: Vec<Operator>,
    text: String,
    distance: f64,
    truth: GroundTask,
    model: GroundTask,
}

/// Learns from `n` random experiences and measures the distance on 500
/// fresh ones through the written RDDL.
fn learn(dir: &str, instance: &str, n: usize, seed: u64, params: &Params) -> Run {
    let truth = load(dir, instance);
    let exps = experience::record_random(&truth, n, seed, &mut || {}).unwrap();
    let skel = skeleton(dir);
    let Ok((learned, ground)) = lfit::learn(&exps, &skel, params, &mut |_, _| {}) else {
        panic!("learning failed")
    };
    let text =
        relplan_learn::operators::to_rddl(&skel, &ground, &learned.operators, "test").unwrap();
    let model = relplan_learn::ground_learned(&[root().join(dir)], &text, instance).unwrap();
    let test = experience::record_random(&truth, 500, 0xF00D, &mut || {}).unwrap();
    let (distance, _) = relplan_learn::variational_distance(&truth, &model, &test).unwrap();
    Run {
        ops: learned.operators,
        text,
        distance,
        truth,
        model,
    }
}

fn find<'a>(ops: &'a [Operator], head: &str, value: bool) -> Vec<&'a Operator> {
    ops.iter()
        .filter(|o| o.head_name.starts_with(head) && o.value == value)
        .collect()
}

#[test]
fn triangle_tireworld_is_learned_with_its_action_and_exogenous_effects() {
    let r = learn(
        "domains/triangle-tireworld",
        "triangle_tireworld_1",
        200,
        11,
        &Params {
            omega: 2,
            ..Default::default()
        },
    );
    // Thesis target: under 0.09.
    assert!(r.distance < 0.09, "distance {}", r.distance);
    // A move puts the car at its destination (the action's second place).
    let arrive = find(&r.ops, "vehicle-at", true);
    assert!(
        arrive
            .iter()
            .any(|o| matches!(&o.action, Act::Do(_, v) if v == &vec![1, 0])
                && o.action_name
                    .as_deref()
                    .is_some_and(|a| a.starts_with("move-car"))
                && (o.probability - 1.0).abs() < 1e-9),
        "{:?}",
        arrive.iter().map(|o| o.display()).collect::<Vec<_>>()
    );
    // A move flats the tire with FLAT-PROB = 0.5.
    let flat = find(&r.ops, "not-flattire", false);
    assert_eq!(
        flat.len(),
        1,
        "{:?}",
        flat.iter().map(|o| o.display()).collect::<Vec<_>>()
    );
    assert!(flat[0]
        .action_name
        .as_deref()
        .unwrap_or("")
        .starts_with("move-car"));
    assert!(
        (flat[0].probability - 0.5).abs() < 4.0 * (0.25 / flat[0].covered as f64).sqrt(),
        "{} over {}",
        flat[0].probability,
        flat[0].covered
    );
    // The goal's reward is paid whatever the agent does once the car is at
    // the goal: an exogenous effect over a location not in any action.
    let goal = find(&r.ops, "goal-reward-received", true);
    assert!(
        goal.iter().any(|o| o.action == Act::Any
            && o.body_names.iter().any(|b| b.starts_with("GOAL("))
            && o.body_names.iter().any(|b| b.starts_with("vehicle-at("))),
        "{:?}",
        goal.iter().map(|o| o.display()).collect::<Vec<_>>()
    );
}

#[test]
fn crossing_traffic_is_learned_where_pasulas_learner_cannot() {
    let truth = load("domains/crossing-traffic", "crossing_traffic_3");
    let r = learn(
        "domains/crossing-traffic",
        "crossing_traffic_3",
        200,
        5,
        &Params::default(),
    );
    assert!(r.distance < 0.15, "distance {}", r.distance);
    // Cars enter the input lane with INPUT-RATE 0.3, whatever the robot
    // does.
    let enter = find(&r.ops, "obstacle-at", true);
    let input: Vec<_> = enter
        .iter()
        .filter(|o| o.action == Act::Any && o.body_names.iter().any(|b| b.starts_with("INPUT(")))
        .collect();
    assert_eq!(
        input.len(),
        1,
        "{:?}",
        enter.iter().map(|o| o.display()).collect::<Vec<_>>()
    );
    let se = (0.21 / input[0].covered as f64).sqrt();
    assert!(
        (input[0].probability - 0.3).abs() < 4.0 * se,
        "{}",
        input[0].display()
    );
    // Pasula's rules on the same experiences: far worse.
    let exps = experience::record_random(&truth, 200, 5, &mut || {}).unwrap();
    let rules = relplan_learn::pasula::learn(&exps, &Default::default(), &mut |_, _| {}).unwrap();
    let test = experience::record_random(&truth, 500, 0xF00D, &mut || {}).unwrap();
    let pasula = relplan_learn::rules_distance(&truth, &rules.rules, &test).unwrap();
    assert!(
        pasula > 2.0 * r.distance,
        "pasula {pasula}, lfit {}",
        r.distance
    );
}

#[test]
fn elevators_is_learned_under_the_thesis_bar() {
    let r = learn(
        "domains/elevators",
        "elevators_3",
        200,
        1,
        &Params::default(),
    );
    assert!(r.distance < 0.1, "distance {}", r.distance);
    // Waiting people board when the doors open in their direction: an
    // exogenous effect (no action) on person-waiting-up.
    let board = find(&r.ops, "person-waiting-up", false);
    assert!(
        board.iter().any(|o| o.action == Act::Any
            && o.body_names.iter().any(|b| b == "~elevator-closed(?x1)")
            && o.body_names.iter().any(|b| b == "elevator-dir-up(?x1)")),
        "{:?}",
        board.iter().map(|o| o.display()).collect::<Vec<_>>()
    );
}

#[test]
fn the_written_domain_reads_back_checks_and_plans_well_in_the_true_world() {
    let r = learn(
        "domains/triangle-tireworld",
        "triangle_tireworld_1",
        200,
        2,
        &Params {
            omega: 2,
            ..Default::default()
        },
    );
    // Checked with warnings on, as `rddl-check` does.
    let report = relplan_front::frontend::check_texts(
        &[("learned.rddl", &r.text)],
        &relplan_front::model::CheckOptions { warnings: true },
    );
    assert!(!report.diags.has_errors());
    // The skeleton's declarations are kept: same fluents, same order.
    let names = |t: &GroundTask| t.state.iter().map(|f| f.name.clone()).collect::<Vec<_>>();
    assert_eq!(names(&r.truth), names(&r.model));
    // Value iteration on the learned model, acting in the true world, comes
    // within 3% of value iteration on the true model (the optimum).
    let mut vi_learned = relplan_plan::by_name("vi", &r.model, &Default::default()).unwrap();
    let mut vi_true = relplan_plan::by_name("vi", &r.truth, &Default::default()).unwrap();
    let a = relplan_task::sim::run::run(&r.truth, &mut vi_learned, 400, 9).unwrap();
    let b = relplan_task::sim::run::run(&r.truth, &mut vi_true, 400, 9).unwrap();
    assert!(
        a.mean > b.mean - 0.03 * b.mean.abs() - 4.0 * (a.se * a.se + b.se * b.se).sqrt(),
        "learned {} ± {}, true {} ± {}",
        a.mean,
        a.se,
        b.mean,
        b.se
    );
    // And far better than doing nothing.
    let mut noop = relplan_plan::by_name("noop", &r.truth, &Default::default()).unwrap();
    let c = relplan_task::sim::run::run(&r.truth, &mut noop, 100, 9).unwrap();
    assert!(a.mean > c.mean + 10.0, "learned {} noop {}", a.mean, c.mean);
}

#[test]
fn learning_is_deterministic_and_the_time_limit_still_gives_a_valid_model() {
    let p = Params {
        omega: 2,
        ..Default::default()
    };
    let a = learn(
        "domains/triangle-tireworld",
        "triangle_tireworld_1",
        80,
        4,
        &p,
    );
    let b = learn(
        "domains/triangle-tireworld",
        "triangle_tireworld_1",
        80,
        4,
        &p,
    );
    assert_eq!(a.text, b.text);
    let truth = load("domains/triangle-tireworld", "triangle_tireworld_1");
    let exps = experience::record_random(&truth, 80, 4, &mut || {}).unwrap();
    let skel = skeleton("domains/triangle-tireworld");
    let quick = Params {
        time_limit: Some(std::time::Duration::ZERO),
        ..p
    };
    let Ok((learned, ground)) = lfit::learn(&exps, &skel, &quick, &mut |_, _| {}) else {
        panic!("learning failed")
    };
    assert!(learned.timed_out);
    let text = relplan_learn::operators::to_rddl(&skel, &ground, &learned.operators, "").unwrap();
    relplan_learn::ground_learned(
        &[root().join("domains/triangle-tireworld")],
        &text,
        "triangle_tireworld_1",
    )
    .unwrap();
}

#[test]
fn experiences_the_skeleton_does_not_declare_are_refused() {
    let skel = skeleton("domains/triangle-tireworld");
    let bad = vec![Experience {
        state: vec!["vehicle-at(l-1-1)".into(), "flying(l-1-1)".into()],
        action: "noop".into(),
        next: vec![],
        reward: None,
        refused: false,
    }];
    let Err(err) = lfit::learn(&bad, &skel, &Params::default(), &mut |_, _| {}) else {
        panic!("accepted")
    };
    assert!(
        matches!(err, relplan_learn::LearnError::Mismatch(_)),
        "{err}"
    );
    let err = err.to_string();
    assert!(
        err.contains("flying(l-1-1)") && err.contains("experience 1"),
        "{err}"
    );
    let bad = vec![Experience {
        state: vec!["vehicle-at(l-1-1)".into()],
        action: "teleport(l-1-1)".into(),
        next: vec![],
        reward: None,
        refused: false,
    }];
    let Err(err) = lfit::learn(&bad, &skel, &Params::default(), &mut |_, _| {}) else {
        panic!("accepted")
    };
    assert!(
        matches!(err, relplan_learn::LearnError::Mismatch(_)),
        "{err}"
    );
    assert!(err.to_string().contains("teleport(l-1-1)"), "{err}");
}

/// Compares NDR rules' ground semantics with their RDDL translation on the
/// skeleton, simulated exactly, on the states and actions of `n` random
/// experiences.
fn rules_and_rddl_agree(
    dir: &str,
    instance: &str,
    rules: &relplan_front::ndr::RuleFile,
    n: usize,
) -> usize {
    use relplan_front::ndr::semantics::{transition, NState};
    use std::collections::BTreeMap;
    let truth = load(dir, instance);
    let text = relplan_learn::rules_rddl::rules_to_rddl(&skeleton(dir), rules, "").unwrap();
    let model = relplan_learn::ground_learned(&[root().join(dir)], &text, instance).unwrap();
    let codec = experience::Codec::new(&model).unwrap();
    let mut sim = relplan_task::sim::Simulator::new(&model);
    let atom = experience::literal_atom;
    let exps = experience::record_random(&truth, n, 21, &mut || {}).unwrap();
    let mut objects: Vec<String> = exps
        .iter()
        .flat_map(|e| e.state.iter().chain(&e.next))
        .flat_map(|l| atom(l).1)
        .collect();
    objects.sort();
    objects.dedup();
    let mut compared = 0;
    for e in &exps {
        let s = codec.state(&e.state).unwrap();
        let a = codec.action(&e.action).unwrap();
        let mut ours: BTreeMap<Vec<(String, Vec<String>)>, f64> = BTreeMap::new();
        for o in sim.outcomes(&s, &a, 100_000).unwrap() {
            let next: NState = codec.literals(&o.next).iter().map(|l| atom(l)).collect();
            *ours.entry(next.into_iter().collect()).or_default() += o.prob;
        }
        let ns: NState = e.state.iter().map(|l| atom(l)).collect();
        let mut theirs: BTreeMap<Vec<(String, Vec<String>)>, f64> = BTreeMap::new();
        for (p, next) in transition(rules, &ns, &atom(&e.action), &objects) {
            *theirs.entry(next.into_iter().collect()).or_default() += p;
        }
        theirs.retain(|_, p| *p > 1e-12);
        ours.retain(|_, p| *p > 1e-12);
        assert_eq!(
            ours.keys().collect::<Vec<_>>(),
            theirs.keys().collect::<Vec<_>>(),
            "{} in {:?}",
            e.action,
            e.state
        );
        for (k, p) in &ours {
            assert!(
                (p - theirs[k]).abs() < 1e-6,
                "{} in {:?}: {p} vs {}",
                e.action,
                e.state,
                theirs[k]
            );
        }
        compared += 1;
    }
    compared
}

#[test]
fn ndr_rules_written_as_rddl_keep_their_meaning() {
    // The hand-written cleaning rules (deictic variables, several rules per
    // action) on the cleaning skeleton.
    let rules =
        relplan_front::ndr::read_checked(&root().join("domains/cleaning/cleaning.rules")).unwrap();
    assert_eq!(
        rules_and_rddl_agree("domains/cleaning", "cleaning_4", &rules, 60),
        60
    );
    // Pasula's rules learned on Triangle Tireworld (constants, noop).
    let truth = load("domains/triangle-tireworld", "triangle_tireworld_1");
    let exps = experience::record_random(&truth, 150, 3, &mut || {}).unwrap();
    let learned = relplan_learn::pasula::learn(&exps, &Default::default(), &mut |_, _| {}).unwrap();
    assert_eq!(
        rules_and_rddl_agree(
            "domains/triangle-tireworld",
            "triangle_tireworld_1",
            &learned.rules,
            80
        ),
        80
    );
}
