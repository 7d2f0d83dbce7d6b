//! Learning: experiences on disk, the variational distance between models,
//! and NDR rules written as PPDDL (checked against the rules' own ground
//! semantics through the PPDDL front end and simulator).

use crate::common::{load, root, tmp};
use relplan_front::ndr::semantics::{transition, NState};
use relplan_learn::experience::{self, Codec, Experience};
use relplan_task::sim::{rng, Simulator};
use std::collections::BTreeMap;
use std::path::Path;

/// `pred(a, b)` -> ("pred", ["a", "b"]).
fn parse_atom(name: &str) -> (String, Vec<String>) {
    let (p, args) = experience::split_literal(name);
    (p.to_string(), args.into_iter().map(String::from).collect())
}

#[test]
fn literals_split_into_predicate_and_arguments() {
    use experience::split_literal;
    assert_eq!(
        split_literal("near(area1, area2)"),
        ("near", vec!["area1", "area2"])
    );
    assert_eq!(split_literal("on(b1 b2)"), ("on", vec!["b1", "b2"]));
    assert_eq!(split_literal("handempty"), ("handempty", vec![]));
    assert_eq!(split_literal("goal-reached()"), ("goal-reached", vec![]));
    assert_eq!(
        split_literal("vehicle-at(l-1-3)"),
        ("vehicle-at", vec!["l-1-3"])
    );
}

#[test]
fn experiences_round_trip_and_bad_lines_are_located() {
    let t = load(
        &[root().join("domains/triangle-tireworld")],
        Some("triangle_tireworld_1"),
    );
    let exps = experience::record_random(&t, 200, 3, &mut || {}).unwrap();
    assert_eq!(exps.len(), 200);
    // At least half of them change the state (the thesis's bias).
    let changed = exps.iter().filter(|e| e.state != e.next).count();
    assert!(changed >= 100, "{changed}");
    let tmp = tmp("exp");
    let dir = tmp.path().to_path_buf();
    let p = dir.join("exp.jsonl");
    experience::write(&p, &exps).unwrap();
    assert_eq!(experience::read(&p).unwrap(), exps);
    // Same seed, same experiences.
    assert_eq!(
        experience::record_random(&t, 200, 3, &mut || {}).unwrap(),
        exps
    );
    // Every experience is a transition the simulator can make.
    let codec = Codec::new(&t).unwrap();
    let mut sim = Simulator::new(&t);
    for e in &exps {
        let p = experience::probability(&mut sim, &codec, e)
            .unwrap()
            .unwrap();
        assert!(p > 0.0, "{e:?}");
    }
    // A broken line: file, line and column, and what a line looks like.
    let bad = "{\"state\":[],\"action\":\"noop\",\"next\":[]}\n\n  {\"state\": [1], \"action\": \"noop\"}\n";
    let err = experience::parse("exp.jsonl", bad).unwrap_err().to_string();
    assert!(err.starts_with("exp.jsonl:3:"), "{err}");
    assert!(err.contains("help: each line is one JSON object"), "{err}");
    // A literal the task does not have.
    let e = Experience {
        state: vec!["flying(car)".into()],
        action: "noop".into(),
        next: vec![],
        reward: None,
        refused: false,
    };
    let err = experience::probability(&mut sim, &codec, &e)
        .unwrap_err()
        .to_string();
    assert!(err.contains("`flying(car)` is not a state fluent"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn variational_distance_is_zero_for_the_same_model_and_grows_with_the_difference() {
    // Triangle tireworld with P(flat) = 0.5 against itself and against the
    // V-MIN instance's 0.35: on the experiences whose action is a move, the
    // two models differ by |0.5 - 0.35| per outcome.
    let dir = root().join("domains/triangle-tireworld");
    let a = load(&[dir.clone()], Some("triangle_tireworld_1"));
    let b = load(&[dir], Some("triangle_tireworld_vmin_1"));
    let exps = experience::record_random(&a, 300, 5, &mut || {}).unwrap();
    let (d0, skipped) = relplan_learn::variational_distance(&a, &a, &exps).unwrap();
    assert_eq!((d0, skipped), (0.0, 0));
    let (d, _) = relplan_learn::variational_distance(&a, &b, &exps).unwrap();
    // Worked out from the experiences: each move (from a location the
    // two instances share) contributes 0.15, everything else 0.
    let codec = Codec::new(&a).unwrap();
    let mut sa = Simulator::new(&a);
    let mut sb = Simulator::new(&b);
    let mut expect = 0.0;
    for e in &exps {
        let pa = experience::probability(&mut sa, &codec, e)
            .unwrap()
            .unwrap();
        let pb = experience::probability(&mut sb, &Codec::new(&b).unwrap(), e)
            .unwrap()
            .unwrap();
        let diff = (pa - pb).abs();
        assert!(
            diff < 1e-12 || (diff - 0.15).abs() < 1e-12,
            "{e:?}: {pa} {pb}"
        );
        expect += diff;
    }
    expect /= exps.len() as f64;
    assert!((d - expect).abs() < 1e-12 && d > 0.01, "{d} {expect}");
}

/// Compares a rule file's ground semantics with its PPDDL translation,
/// simulated through the PPDDL front end, on `states`.
fn rules_and_ppddl_agree(
    rules: &Path,
    objects: &[&str],
    init: &str,
    goal: &str,
    states: usize,
) -> usize {
    let f = relplan_front::ndr::read_checked(rules).unwrap();
    let domain = relplan_front::ndr::to_ppddl::to_ppddl(&f, "learned").unwrap();
    let problem = format!(
        "(define (problem learned-p1) (:domain learned) (:objects {}) (:init {init}) (:goal {goal}))\n",
        objects.join(" ")
    );
    let tmp = tmp("ppddl");
    let dir = tmp.path().to_path_buf();
    std::fs::write(dir.join("domain.pddl"), &domain).unwrap();
    std::fs::write(dir.join("p1.pddl"), &problem).unwrap();
    let t = load(&[dir.clone()], Some("learned-p1"));
    let _ = std::fs::remove_dir_all(&dir);
    let objs: Vec<String> = objects.iter().map(|s| s.to_string()).collect();
    // The predicates of the rules among the task's state fluents.
    // (Fluents the grounder found constant keep their initial value: the
    // code has it folded in.)
    let preds: Vec<usize> = (0..t.state.len())
        .filter(|&i| t.state[i].fluent != "goal-reached")
        .collect();
    let constant: Vec<usize> = t.constant_state.iter().map(|&i| i as usize).collect();
    let mut sim = Simulator::new(&t);
    let mut r = rng(7);
    // Atoms of the problem's init whose predicate is not a state fluent:
    // static (the translation makes them non-fluents).
    let statics: Vec<(String, Vec<String>)> = init
        .split(')')
        .filter_map(|a| {
            let mut w = a.trim().trim_start_matches('(').split_whitespace();
            let p = w.next()?.to_string();
            Some((p, w.map(String::from).collect::<Vec<_>>()))
        })
        .filter(|(p, _)| !t.state.iter().any(|f| &f.fluent == p))
        .collect();
    let to_ndr = |v: &[f64]| -> NState {
        let mut n: NState = preds
            .iter()
            .filter(|&&i| v[i] != 0.0)
            .map(|&i| parse_atom(&t.state[i].name))
            .collect();
        n.extend(statics.iter().cloned());
        n
    };
    let mut compared = 0;
    for _ in 0..states {
        let mut s = vec![0.0; t.state.len()];
        for &i in &preds {
            s[i] = if constant.contains(&i) {
                t.init[i]
            } else {
                (rand::RngExt::random::<f64>(&mut r) < 0.4) as u8 as f64
            };
        }
        let ns = to_ndr(&s);
        for (ai, a) in t.actions.iter().enumerate() {
            let mut acts = t.noop();
            acts[ai] = 1.0;
            let mut ours: BTreeMap<Vec<(String, Vec<String>)>, f64> = BTreeMap::new();
            for o in sim.outcomes(&s, &acts, 1000).unwrap() {
                *ours
                    .entry(to_ndr(&o.next).into_iter().collect())
                    .or_default() += o.prob;
            }
            let mut theirs: BTreeMap<Vec<(String, Vec<String>)>, f64> = BTreeMap::new();
            for (p, n) in transition(&f, &ns, &parse_atom(&a.name), &objs) {
                *theirs.entry(n.into_iter().collect()).or_default() += p;
            }
            assert_eq!(
                ours.keys().collect::<Vec<_>>(),
                theirs.keys().collect::<Vec<_>>(),
                "{} in {ns:?}",
                a.name
            );
            for (k, p) in &ours {
                assert!(
                    (p - theirs[k]).abs() < 1e-9,
                    "{} in {ns:?}: {p} vs {}",
                    a.name,
                    theirs[k]
                );
            }
            compared += 1;
        }
    }
    compared
}

#[test]
fn ndr_rules_as_ppddl_keep_their_meaning() {
    // Deictic references: puton(X) covers only when exactly one block is
    // in hand; random states put zero, one or several in hand.
    let n = rules_and_ppddl_agree(
        &root().join("tests/data/learn/deictic.rules"),
        &["b1", "b2", "b3"],
        "(handempty)",
        "(on b1 b2)",
        40,
    );
    assert!(n >= 40 * 6, "{n}");
    // The cleaning rules, with the static near relation in the problem.
    let n = rules_and_ppddl_agree(
        &root().join("domains/cleaning/cleaning.rules"),
        &["area1", "area2", "area3"],
        "(near area1 area2) (near area2 area1) (near area2 area3) (near area3 area2)",
        "(medium area1)",
        10,
    );
    assert!(n > 10 * 9, "{n}");
    // Per-object rules: move-stacks(X) for every object at once, under a
    // forall; random states give piles, several bottoms, nothing at all.
    // (Two objects: the translation draws an outcome per object and per
    // deictic binding, and the harness enumerates every draw.)
    let n = rules_and_ppddl_agree(
        &root().join("tests/data/ok/carry.rules"),
        &["a", "b"],
        "(on-table a)",
        "(moved)",
        60,
    );
    assert!(n >= 60, "{n}");
}

/// Learns NDR rules from `n` random experiences of an instance; returns
/// the learned rules' distance to the instance on 400 fresh ones, and the
/// distance of the default rule alone (nothing learned).
fn learn_distance(dir: &str, inst: &str, n: usize, seed: u64, constants: bool) -> (f64, f64) {
    let t = load(&[root().join(dir)], Some(inst));
    let exps = experience::record_random(&t, n, seed, &mut || {}).unwrap();
    let params = relplan_learn::pasula::Params {
        constants,
        ..Default::default()
    };
    let learned = relplan_learn::pasula::learn(&exps, &params, &mut |_, _| {}).unwrap();
    let fresh = experience::record_random(&t, 400, seed + 1000, &mut || {}).unwrap();
    let d = relplan_learn::rules_distance(&t, &learned.rules, &fresh).unwrap();
    let nothing = relplan_front::ndr::RuleFile {
        rules: learned
            .rules
            .rules
            .iter()
            .filter(|r| r.is_default())
            .cloned()
            .collect(),
    };
    let d0 = relplan_learn::rules_distance(&t, &nothing, &fresh).unwrap();
    // What is learned prints as a rule file that reads back the same.
    let text = relplan_front::ndr::print(&learned.rules);
    let mut diags = relplan_front::diag::Diagnostics::new();
    let back = relplan_front::ndr::parse_file(relplan_front::source::FileId(0), &text, &mut diags);
    assert!(!diags.has_errors(), "{text}");
    assert_eq!(
        relplan_front::ndr::shape(&back),
        relplan_front::ndr::shape(&learned.rules)
    );
    (d, d0)
}

#[test]
fn pasula_learns_cleaning_exploding_blocksworld_and_tireworld() {
    // The thesis's bar for a model good enough to plan with is a distance
    // of about 0.1 (Tireworld 0.09, Elevators 0.1): these domains, whose
    // effects are all caused by actions, are learned below it from 300
    // random experiences; the default rule alone is far off.
    for (dir, inst, constants, bar) in [
        ("domains/cleaning", "cleaning_4", false, 0.1),
        (
            "domains/exploding-blocksworld",
            "exploding_blocksworld_3_s1",
            false,
            0.1,
        ),
        // Tireworld's goal-reward-received turns true at one location:
        // a rule needs a constant (vehicle-at(l-1-3)) to say so.
        (
            "domains/triangle-tireworld",
            "triangle_tireworld_1",
            true,
            0.09,
        ),
    ] {
        let (d, d0) = learn_distance(dir, inst, 300, 1, constants);
        assert!(d < bar, "{inst}: learned {d}");
        assert!(d0 > 0.3, "{inst}: nothing learned {d0}");
    }
    // Without constants, tireworld stays far from that bar.
    let (d, _) = learn_distance(
        "domains/triangle-tireworld",
        "triangle_tireworld_1",
        300,
        1,
        false,
    );
    assert!(d > 0.09, "{d}");
}

#[test]
fn per_object_rules_learn_what_carrying_every_pile_does() {
    // Table clearing's move-stacks takes no arguments and carries every
    // pile at once: no rule of Pasula's can name the objects it changes.
    // Learned per object, its rules predict the carry; each fresh
    // move-stacks experience's distance is |P(truth) - P(rules)|.
    let t = load(
        &[root().join("domains/table-clearing")],
        Some("table_clearing_ch4_3"),
    );
    // The carries among the thesis's random experiences (states from
    // random walks): about 3 in 100.
    let carries = |n: usize, seed: u64| -> Vec<_> {
        experience::record_random(&t, n, seed, &mut || {})
            .unwrap()
            .into_iter()
            .filter(|e| e.action == "move-stacks")
            .collect()
    };
    let exps = carries(2000, 1);
    let fresh = carries(2000, 2);
    assert!(
        exps.len() >= 30 && fresh.len() >= 30,
        "{} {}",
        exps.len(),
        fresh.len()
    );
    let distance = |per_object: bool| {
        let params = relplan_learn::pasula::Params {
            per_object,
            ..Default::default()
        };
        let learned = relplan_learn::pasula::learn(&exps, &params, &mut |_, _| {}).unwrap();
        let each = learned
            .rules
            .rules
            .iter()
            .filter(|r| r.action.name == "move-stacks" && r.action.args.len() == 1)
            .count();
        let d = relplan_learn::rules_distance(&t, &learned.rules, &fresh).unwrap();
        // What decides a fall: whether X sits well on what it rests on.
        let stability = learned.rules.rules.iter().any(|r| {
            r.action.args.len() == 1 && r.context.iter().any(|l| l.atom.name == "SITS-WELL")
        });
        (d, each, stability)
    };
    let (d_whole, each, _) = distance(false);
    assert_eq!(each, 0);
    let (d_each, each, stability) = distance(true);
    assert!(each >= 2 && stability, "{each} per-object rules");
    eprintln!("move-stacks distance: whole {d_whole:.3}, per object {d_each:.3}");
    assert!(d_each < 0.1, "{d_each}");
    assert!(d_whole > 0.5, "{d_whole}");
}
