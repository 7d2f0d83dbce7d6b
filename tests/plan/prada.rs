//! PRADA and A-PRADA: plan values worked out by hand from PRADA's update,
//! the belief update against exact enumeration, the rule and DBN models
//! against each other, determinism, "no plan", and planning quality on the
//! cleaning domain against value iteration.

use crate::common::{load, root};
use relplan_front::ndr::RuleFile;
use relplan_plan::prada::{
    a_prada, evaluate, prada, shorten, BeliefModel, DbnModel, Params, Plan, RuleModel,
};
use relplan_task::ground::GroundTask;
use relplan_task::sim::belief::Frontier;
use relplan_task::sim::{rng, Simulator};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

fn data(name: &str) -> PathBuf {
    root().join("tests/data/prada").join(name)
}

fn rules(path: &Path) -> RuleFile {
    relplan_front::ndr::read_checked(path).unwrap_or_else(|e| panic!("{e}"))
}

fn areas(instance: &str) -> GroundTask {
    load(&[data("areas.rddl")], Some(instance))
}

fn action(m: &dyn BeliefModel, name: &str) -> usize {
    (0..m.actions().len())
        .find(|&a| m.action_name(a) == name)
        .unwrap_or_else(|| panic!("no action {name}"))
}

fn lit(pos: bool, name: &str, args: &[&str]) -> (bool, String, Vec<String>) {
    (
        pos,
        name.to_string(),
        args.iter().map(|s| s.to_string()).collect(),
    )
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-12
}

#[test]
fn joining_two_scattered_groups_before_cleaning_wins() {
    // Thesis ch. 3: with two scattered areas, grouping them and wiping the
    // group (0.62 x 0.5 = 0.31) beats wiping each (0.5 x 0.5 = 0.25). The
    // goal is both areas clean; γ = 1 and two steps.
    let t = areas("areas_2");
    let f = rules(&data("areas.rules"));
    let mut m = RuleModel::new(&t, &f).unwrap();
    m.set_goal(&[lit(false, "dirty", &["a1"]), lit(false, "dirty", &["a2"])])
        .unwrap();
    let b0 = m.belief_of(&t.init);
    let (w1, w2) = (action(&m, "wipe(a1)"), action(&m, "wipe(a2)"));
    let g12 = action(&m, "group(a1, a2)");
    // Goal probability after step 1, then after step 2.
    let wipe_both = evaluate(&mut m, &b0, &[w1, w2], 2, 1.0).unwrap();
    assert!(close(wipe_both, 0.0 + 0.5 * 0.5), "{wipe_both}");
    let group_first = evaluate(&mut m, &b0, &[g12, w2], 2, 1.0).unwrap();
    assert!(close(group_first, 0.0 + 0.62 * 0.5), "{group_first}");
    // After grouping, area1 is clean with 0.62 and area2 no longer
    // scattered with 0.62 (P'(v) = P(v) + u (I(v) - (I(v) + I(-v)) P(v))).
    m.set_start(&b0).unwrap();
    m.advance(Some(g12)).unwrap();
    let d1 = index(&t, "dirty(a1)");
    let s2 = index(&t, "scattered(a2)");
    assert!(close(m.belief()[d1], 0.38) && close(m.belief()[s2], 0.38));
    // PRADA finds it: the best plan starts by grouping (either way round).
    let params = Params {
        samples: 500,
        horizon: Some(2),
        discount: 1.0,
        ..Params::default()
    };
    let p = prada(&mut m, &b0, 2, &params, &mut rng(1)).unwrap();
    assert!(close(p.value, 0.31), "{p:?}");
    let first = m.action_name(p.actions[0]);
    assert!(first.starts_with("group("), "{first}");
    assert!(close(p.do_nothing, 0.0));
}

fn index(t: &GroundTask, name: &str) -> usize {
    t.state
        .iter()
        .position(|f| f.name == name)
        .unwrap_or_else(|| panic!("no fluent {name}"))
}

#[test]
fn a_prada_removes_an_action_that_undoes_progress() {
    // Goal: area1 clean, γ = 1, three steps. By PRADA's update (worked by
    // hand): wipe, mess, wipe gives 0.5 + 0.25 + 0.53125 = 1.28125; wipe,
    // wipe (then nothing) gives 0.5 + 0.625 + 0.625 = 1.75, and shortening
    // finds it; removing either wipe instead is worse (1.0, 1.5).
    let t = areas("areas_2");
    let f = rules(&data("areas.rules"));
    let mut m = RuleModel::new(&t, &f).unwrap();
    m.set_goal(&[lit(false, "dirty", &["a1"])]).unwrap();
    let b0 = m.belief_of(&t.init);
    let (w, x) = (action(&m, "wipe(a1)"), action(&m, "mess(a1)"));
    let v = evaluate(&mut m, &b0, &[w, x, w], 3, 1.0).unwrap();
    assert!(close(v, 1.28125), "{v}");
    let mut plan = Plan {
        actions: vec![w, x, w],
        value: v,
        do_nothing: 0.0,
        samples: 0,
    };
    shorten(&mut m, &b0, &mut plan, 3, 1.0).unwrap();
    assert_eq!(plan.actions, vec![w, w]);
    assert!(close(plan.value, 1.75), "{}", plan.value);
    // A-PRADA's plans are shortened, and start with an action that surely
    // applies.
    let params = Params {
        samples: 300,
        discount: 1.0,
        refine_rounds: 3,
        ..Params::default()
    };
    let p = a_prada(&mut m, &b0, 3, &params, &mut rng(4)).unwrap();
    assert!(p.value >= 1.75 - 1e-12, "{p:?}");
    assert!(!p.actions.contains(&x), "{p:?}");
    m.set_start(&b0).unwrap();
    assert!(m.surely_applies(p.actions[0]).unwrap());
}

#[test]
fn no_plan_when_nothing_beats_doing_nothing() {
    // Both areas already clean: no rule that helps applies (wipe and group
    // need dirt), and mess only makes things worse.
    let t = areas("areas_clean");
    let f = rules(&data("areas.rules"));
    let mut m = RuleModel::new(&t, &f).unwrap();
    let b0 = m.belief_of(&t.init);
    let p = prada(&mut m, &b0, 4, &Params::default(), &mut rng(0)).unwrap();
    assert!(p.actions.is_empty(), "{p:?}");
    // The task's reward: nothing dirty, so doing nothing is worth 0.
    assert!(close(p.do_nothing, 0.0));
    // From the dirty state, the task's reward (minus the dirty areas) is
    // improved by a plan.
    let t2 = areas("areas_2");
    let mut m2 = RuleModel::new(&t2, &f).unwrap();
    let b = m2.belief_of(&t2.init);
    let p = prada(&mut m2, &b, 4, &Params::default(), &mut rng(0)).unwrap();
    assert!(!p.actions.is_empty() && p.value > p.do_nothing, "{p:?}");
}

#[test]
fn plans_are_deterministic_for_a_seed() {
    let t = load(&[root().join("domains/cleaning")], Some("cleaning_6"));
    let f = rules(&root().join("domains/cleaning/cleaning.rules"));
    let mut m = RuleModel::new(&t, &f).unwrap();
    let b = m.belief_of(&t.init);
    let params = Params {
        samples: 400,
        horizon: Some(7),
        ..Params::default()
    };
    let p1 = prada(&mut m, &b, 7, &params, &mut rng(9)).unwrap();
    let p2 = prada(&mut m, &b, 7, &params, &mut rng(9)).unwrap();
    assert_eq!(p1, p2);
    assert!(!p1.actions.is_empty());
    // A fresh model gives the same plan (nothing carried between calls).
    let mut m3 = RuleModel::new(&t, &f).unwrap();
    assert_eq!(prada(&mut m3, &b, 7, &params, &mut rng(9)).unwrap(), p1);
}

/// The exact distribution over states after each action of `seq`, by
/// enumerating every step's outcomes.
fn exact_marginals(t: &GroundTask, seq: &[Option<usize>]) -> Vec<(Vec<f64>, f64)> {
    let mut sim = Simulator::new(t);
    let mut dist: BTreeMap<Vec<u64>, f64> = BTreeMap::new();
    dist.insert(t.init.iter().map(|x| x.to_bits()).collect(), 1.0);
    let mut out = Vec::new();
    for a in seq {
        let mut acts = t.noop();
        if let Some(a) = a {
            acts[*a] = 1.0;
        }
        let mut next: BTreeMap<Vec<u64>, f64> = BTreeMap::new();
        let mut reward = 0.0;
        for (s, p) in &dist {
            let s: Vec<f64> = s.iter().map(|&b| f64::from_bits(b)).collect();
            for o in sim.outcomes(&s, &acts, 10_000).unwrap() {
                *next
                    .entry(o.next.iter().map(|x| x.to_bits()).collect())
                    .or_default() += p * o.prob;
                reward += p * o.prob * o.reward;
            }
        }
        let mut marg = vec![0.0; t.state.len()];
        for (s, p) in &next {
            for (i, &b) in s.iter().enumerate() {
                if f64::from_bits(b) != 0.0 {
                    marg[i] += p;
                }
            }
        }
        out.push((marg, reward));
        dist = next;
    }
    out
}

#[test]
fn frontier_is_exact_where_fluents_are_independent() {
    // Coins evolve independently (a Discrete interm per coin, read by the
    // next state and the reward): the factored frontier's marginals and
    // expected rewards equal exact enumeration over several steps, from
    // uncertain beliefs on.
    let t = load(&[data("coins.rddl")], None);
    let flip = |c: &str| t.action_index(&format!("flip({c})"));
    let seq = [flip("c1"), None, flip("c2"), flip("c1"), None];
    let exact = exact_marginals(&t, &seq);
    let mut fr = Frontier::new(&t).unwrap();
    let mut b = Frontier::point(&t.init);
    let mut next = vec![0.0; b.len()];
    for (k, a) in seq.iter().enumerate() {
        let mut acts = t.noop();
        if let Some(a) = a {
            acts[*a] = 1.0;
        }
        let r = fr.step(&b, &acts, &mut next).unwrap();
        let (marg, er) = &exact[k];
        for i in 0..b.len() {
            assert!(
                (next[i] - marg[i]).abs() < 1e-12,
                "step {k}, {}: {} vs exact {}",
                t.state[i].name,
                next[i],
                marg[i]
            );
        }
        assert!((r - er).abs() < 1e-12, "step {k}: reward {r} vs exact {er}");
        std::mem::swap(&mut b, &mut next);
    }
    // Not a constant: the marginals moved away from a point.
    assert!(b.iter().any(|&p| p > 0.01 && p < 0.99));
}

#[test]
fn frontier_one_step_from_a_state_is_the_exact_marginal() {
    // From a known state one step of the factored frontier gives the true
    // marginals, whatever the correlations: on cleaning (an enum interm
    // with correlated effects) and triangle tireworld, for every action in
    // states along random walks.
    for (dir, inst) in [
        ("domains/cleaning", "cleaning_4"),
        ("domains/triangle-tireworld", "triangle_tireworld_2"),
    ] {
        let t = load(&[root().join(dir)], Some(inst));
        let mut sim = Simulator::new(&t);
        let mut fr = Frontier::new(&t).unwrap();
        let mut r = rng(5);
        let mut s = t.init.clone();
        let mut next = vec![0.0; s.len()];
        let mut checked = 0;
        for step in 0..20 {
            for a in 0..t.actions.len() {
                let mut acts = t.noop();
                acts[a] = 1.0;
                if sim.check_actions(&s, &acts).is_err() {
                    continue;
                }
                let rew = fr.step(&Frontier::point(&s), &acts, &mut next).unwrap();
                let mut marg = vec![0.0; s.len()];
                let mut er = 0.0;
                for o in sim.outcomes(&s, &acts, 10_000).unwrap() {
                    er += o.prob * o.reward;
                    for (i, &v) in o.next.iter().enumerate() {
                        if v != 0.0 {
                            marg[i] += o.prob;
                        }
                    }
                }
                for i in 0..s.len() {
                    assert!(
                        (next[i] - marg[i]).abs() < 1e-12,
                        "{inst} {}",
                        t.state[i].name
                    );
                }
                assert!((rew - er).abs() < 1e-9, "{inst}: {rew} vs {er}");
                checked += 1;
            }
            // Move on along a random legal action.
            let mut acts = t.noop();
            let legal: Vec<usize> = (0..t.actions.len())
                .filter(|&a| {
                    let mut x = t.noop();
                    x[a] = 1.0;
                    sim.check_actions(&s, &x).is_ok()
                })
                .collect();
            if legal.is_empty() {
                // Stuck (a flat tire and no spare): start again.
                s = t.init.clone();
                continue;
            }
            acts[legal[(step * 7 + s.len()) % legal.len()]] = 1.0;
            sim.step(&s, &acts, &mut r).unwrap();
            s = sim.next.clone();
        }
        assert!(checked >= 15, "{inst}: {checked}");
    }
}

#[test]
fn rule_and_dbn_models_agree_on_cleaning() {
    // cleaning.rules and domain.rddl describe the same dynamics, and from
    // a known state exactly one rule covers each action, so PRADA's rule
    // update is exact there, as the frontier is: the two models give the
    // same next belief and reward for every action.
    let t = load(&[root().join("domains/cleaning")], Some("cleaning_4"));
    let f = rules(&root().join("domains/cleaning/cleaning.rules"));
    let mut rm = RuleModel::new(&t, &f).unwrap();
    let mut dm = DbnModel::new(&t).unwrap();
    let mut sim = Simulator::new(&t);
    let mut r = rng(2);
    let mut s = t.init.clone();
    let mut compared = 0;
    for _ in 0..8 {
        let b = Frontier::point(&s);
        for ra in 0..rm.actions().len() {
            let name = rm.action_name(ra);
            let Some(da) = (0..dm.actions().len()).find(|&a| dm.action_name(a) == name) else {
                continue;
            };
            rm.set_start(&b).unwrap();
            dm.set_start(&b).unwrap();
            let r1 = rm.advance(Some(ra)).unwrap();
            let r2 = dm.advance(Some(da)).unwrap();
            assert!(close(r1, r2), "{name}: {r1} vs {r2}");
            for i in 0..t.state.len() {
                assert!(
                    (rm.belief()[i] - dm.belief()[i]).abs() < 1e-12,
                    "{name}, {}: {} vs {}",
                    t.state[i].name,
                    rm.belief()[i],
                    dm.belief()[i]
                );
            }
            compared += 1;
        }
        // The grouping actions of areas that are not near have no ground
        // rule (the static literal near() is false): the rule model leaves
        // them out.
        assert!(rm.actions().len() < t.actions.len());
        let mut acts = t.noop();
        acts[compared % t.actions.len()] = 1.0;
        sim.step(&s, &acts, &mut r).unwrap();
        s = sim.next.clone();
    }
    assert!(compared >= 8 * 10, "{compared}");
}

#[test]
fn prada_plans_cleaning_close_to_the_optimum() {
    // cleaning_4 is small enough for value iteration: PRADA replanning
    // after every action, on the NDR rules, comes within noise of the
    // optimum, and far from doing nothing.
    let t = load(&[root().join("domains/cleaning")], Some("cleaning_4"));
    let f = std::sync::Arc::new(rules(&root().join("domains/cleaning/cleaning.rules")));
    let vi = relplan_plan::ValueIteration::solve(&t, &Default::default()).unwrap();
    let optimum = vi.value(&t.init, t.horizon.unwrap() as u32).unwrap();
    let params = Params {
        samples: 1000,
        horizon: Some(5),
        rules: Some(f),
        ..Params::default()
    };
    let mut p = relplan_plan::prada::PradaPolicy::new(&t, params, false).unwrap();
    let stats = relplan_task::sim::run::run(&t, &mut p, 60, 3).unwrap();
    let noop = relplan_task::sim::run::run(&t, &mut relplan_task::sim::policy::Noop, 1, 0).unwrap();
    assert!(
        stats.mean > optimum - 4.0 * stats.se - 0.5,
        "PRADA {} ± {} vs optimum {optimum}",
        stats.mean,
        stats.se
    );
    assert!(
        stats.mean > noop.mean / 2.0,
        "{} vs noop {}",
        stats.mean,
        noop.mean
    );
}

#[test]
fn goals_parse_and_steer_both_models() {
    use relplan_plan::prada::parse_goal;
    assert_eq!(
        parse_goal("-dirty(a1) on(b1, b2) handempty").unwrap(),
        vec![
            lit(false, "dirty", &["a1"]),
            lit(true, "on", &["b1", "b2"]),
            lit(true, "handempty", &[]),
        ]
    );
    use relplan_plan::prada::GoalError;
    let unclosed = parse_goal("dirty(a1").unwrap_err();
    assert_eq!(unclosed, GoalError::Unclosed("dirty".into()));
    assert!(unclosed.to_string().contains("expected `)`"));
    assert_eq!(parse_goal("  "), Err(GoalError::Empty));
    assert!(matches!(parse_goal("(a1)"), Err(GoalError::NotALiteral(_))));
    // On the DBN of areas.rddl, wiping a1 cleans it with 0.5: one step
    // toward the goal "a1 clean" is worth 0.5, a second one 0.75.
    let t = areas("areas_2");
    let mut m = DbnModel::new(&t).unwrap();
    m.set_goal(&parse_goal("-dirty(a1)").unwrap()).unwrap();
    let b0 = m.belief_of(&t.init);
    let w = action(&m, "wipe(a1)");
    let v = evaluate(&mut m, &b0, &[w, w], 2, 1.0).unwrap();
    assert!(close(v, 0.5 + 0.75), "{v}");
    assert!(m.set_goal(&parse_goal("clean(a1)").unwrap()).is_err());
}

#[test]
fn incremental_frontier_steps_equal_steps_from_scratch() {
    // One frontier reused along sampled action sequences that restart from
    // a start belief (as PRADA's samples do), with constraint checks in
    // between, against a fresh frontier for every step (which computes
    // every fluent): the same beliefs and rewards, bit for bit.
    for (dir, inst) in [
        ("domains/cleaning", "cleaning_4"),
        ("domains/triangle-tireworld", "triangle_tireworld_2"),
        (
            "domains/exploding-blocksworld",
            "exploding_blocksworld_3_s1",
        ),
    ] {
        let t = load(&[root().join(dir)], Some(inst));
        let mut inc = Frontier::new(&t).unwrap();
        let start = Frontier::point(&t.init);
        let mut steps = 0;
        for sample in 0..6u64 {
            let mut b = start.clone();
            for k in 0..5u64 {
                let a = ((sample * 31 + k * 7) as usize) % t.actions.len();
                let mut acts = t.noop();
                if (sample + k) % 4 != 3 {
                    acts[a] = 1.0;
                }
                let _ = inc.legal_probability(&b, &acts).unwrap();
                let mut n1 = vec![0.0; b.len()];
                let mut n2 = vec![0.0; b.len()];
                let r1 = inc.step(&b, &acts, &mut n1).unwrap();
                let r2 = Frontier::new(&t).unwrap().step(&b, &acts, &mut n2).unwrap();
                assert_eq!(
                    r1.to_bits(),
                    r2.to_bits(),
                    "{inst} sample {sample} step {k}"
                );
                assert_eq!(n1, n2, "{inst} sample {sample} step {k}");
                b = n1;
                steps += 1;
            }
        }
        assert_eq!(steps, 30);
    }
}
