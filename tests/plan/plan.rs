//! Planners: value iteration against values worked out by hand and against
//! simulation, THTS against value iteration, legality, concurrency,
//! determinism, budgets and reward locks.

use crate::common::{load, root};
use relplan_plan::vi::Limits;
use relplan_plan::{Backup, Config, Initializer, Recommendation, Thts, ValueIteration};
use relplan_task::ground::GroundTask;
use relplan_task::sim::policy::{Noop, Policy, RandomBool};
use relplan_task::sim::run::run;
use relplan_task::sim::{rng, Simulator};

fn lights(instance: &str) -> GroundTask {
    load(
        &[root().join("tests/data/plan/lights.rddl")],
        Some(instance),
    )
}

fn sysadmin4() -> GroundTask {
    load(
        &[
            root().join("../shared/corpus/rddl/ippc2011/sysadmin/mdp/domain.rddl"),
            root().join("tests/data/plan/sysadmin4.rddl"),
        ],
        None,
    )
}

fn tireworld() -> GroundTask {
    load(
        &[root().join("domains/triangle-tireworld")],
        Some("triangle_tireworld_1"),
    )
}

/// Our triangle tireworld with a short horizon (the search tests run many
/// decisions).
fn tireworld_short(h: u64) -> GroundTask {
    let mut t = tireworld();
    t.horizon = Some(h);
    t
}

fn iterations(n: u64) -> Config {
    Config {
        time_per_decision: None,
        iterations: Some(n),
        ..Config::default()
    }
}

/// Runs one decision from the initial state; returns the planner (for its
/// statistics) and the chosen action vector.
fn decide(task: &GroundTask, cfg: Config, seed: u64) -> (Thts, Vec<f64>) {
    let mut planner = Thts::new(task, cfg).unwrap();
    let mut sim = Simulator::new(task);
    let mut out = task.noop();
    planner.act(
        &mut sim,
        &task.init,
        task.horizon.unwrap(),
        &mut rng(seed),
        &mut out,
    );
    (planner, out)
}

fn switched_on(task: &GroundTask, a: &[f64]) -> Vec<String> {
    a.iter()
        .zip(&task.actions)
        .filter(|(v, f)| **v != f.default)
        .map(|(_, f)| f.name.clone())
        .collect()
}

// Hand-worked values (the lights domain, SUCCESS = 0.7, COST = 0.1, reward
// counted on the current state):
//
// one light, horizon 3, from dark. V1(dark) = 0 (pressing costs), V1(lit) = 1.
// V2(dark) = max(0 + V1(dark), -0.1 + 0.7 V1(lit) + 0.3 V1(dark)) = 0.6.
// V2(lit) = 2. V3(dark) = max(V2(dark) = 0.6, -0.1 + 0.7 * 2 + 0.3 * 0.6) = 1.48.
//
// two lights pressed together (max-nondef 2), horizon 2: -0.2 + 0.7 + 0.7 = 1.2;
// one at a time (max-nondef 1): -0.1 + 0.7 = 0.6.
//
// chained lights (b may be pressed only while a is lit), horizon 3,
// discount 0.9: V1 = lit count; V2(a lit, b dark) = max(noop 1.9, press b
// 0.9 + 0.9 * 1.7 = 2.43, press a 1.53, both 2.06) = 2.43; V2(dark, dark) =
// press a: -0.1 + 0.9 * 0.7 = 0.53; V3(dark, dark) = press a:
// -0.1 + 0.9 (0.7 * 2.43 + 0.3 * 0.53) = 1.574 (noop gives 0.477).
#[test]
fn value_iteration_matches_hand_worked_values() {
    let close = |a: f64, b: f64| (a - b).abs() < 1e-9;
    let vi = ValueIteration::solve(&lights("one_light"), &Limits::default()).unwrap();
    assert!(close(vi.initial_value(1), 0.0));
    assert!(close(vi.initial_value(2), 0.6), "{}", vi.initial_value(2));
    assert!(close(vi.initial_value(3), 1.48), "{}", vi.initial_value(3));
    assert_eq!(vi.states, 2);
    let vi = ValueIteration::solve(&lights("two_lights_together"), &Limits::default()).unwrap();
    assert!(close(vi.initial_value(2), 1.2), "{}", vi.initial_value(2));
    let vi =
        ValueIteration::solve(&lights("two_lights_one_at_a_time"), &Limits::default()).unwrap();
    assert!(close(vi.initial_value(2), 0.6), "{}", vi.initial_value(2));
    let vi = ValueIteration::solve(&lights("chained_lights"), &Limits::default()).unwrap();
    assert!(close(vi.initial_value(3), 1.574), "{}", vi.initial_value(3));
}

#[test]
fn value_iteration_policy_earns_its_value_in_simulation() {
    // The simulator samples independently of value iteration's arithmetic:
    // the optimal policy's mean return must match the optimal value, and no
    // baseline may beat it.
    for task in [sysadmin4(), tireworld(), lights("chained_lights")] {
        let mut vi = ValueIteration::solve(&task, &Limits::default()).unwrap();
        let v = vi.initial_value(task.horizon.unwrap() as u32);
        let stats = run(&task, &mut vi, 4000, 7).unwrap();
        let tol = 4.0 * stats.se + 1e-9;
        assert!(
            (stats.mean - v).abs() <= tol,
            "{}: simulated {} ± {} against the optimal value {v}",
            task.instance,
            stats.mean,
            stats.se
        );
        for mut baseline in [
            Box::new(Noop) as Box<dyn Policy>,
            Box::new(RandomBool::new()),
        ] {
            let b = run(&task, baseline.as_mut(), 2000, 8).unwrap();
            assert!(
                b.mean <= v + 4.0 * b.se + 1e-9,
                "{}: {} earns {} ± {}, above the optimum {v}",
                task.instance,
                baseline.name(),
                b.mean,
                b.se
            );
        }
    }
}

#[test]
fn value_iteration_refuses_what_it_cannot_enumerate() {
    let task = load(
        &[
            root().join("../shared/corpus/rddl/ippc2011/sysadmin/mdp/domain.rddl"),
            root().join("../shared/corpus/rddl/ippc2011/sysadmin/mdp/instance10.rddl"),
        ],
        None,
    );
    let limits = Limits {
        max_states: 10_000,
        ..Limits::default()
    };
    match ValueIteration::solve(&task, &limits) {
        Err(relplan_plan::PlanError::TooLarge(_)) => {}
        Err(e) => panic!("expected TooLarge, got {e}"),
        Ok(_) => panic!("sysadmin 10 cannot be enumerated within 10 000 states"),
    }
}

/// The tolerance for THTS's root estimate after `n` trials: a Hoeffding-style
/// bound, the range of returns over the horizon times sqrt(2 ln n / n).
fn tolerance(task: &GroundTask, per_step_range: f64, n: u64) -> f64 {
    let h = task.horizon.unwrap() as f64;
    per_step_range * h * (2.0 * (n as f64).ln() / n as f64).sqrt()
}

#[test]
fn uct_root_value_approaches_the_optimum_as_the_budget_grows() {
    // (task, range of one step's reward)
    let cases = [
        (sysadmin4(), 4.0),
        (tireworld_short(8), 101.0),
        (lights("chained_lights"), 2.2),
    ];
    for (task, range) in cases {
        let vi = ValueIteration::solve(&task, &Limits::default()).unwrap();
        let opt = vi.initial_value(task.horizon.unwrap() as u32);
        // Partial Bellman backups (DP-UCT, the `uct` planner). Monte-Carlo
        // backups converge too, but their running means carry the cost of
        // exploration for long; their decisions are tested in
        // `uct_mean_reward_is_within_noise_of_the_optimum`.
        {
            let backup = Backup::PartialBellman;
            let mut errors = Vec::new();
            for n in [30u64, 300, 3000] {
                let mut err = 0.0;
                let seeds = 3;
                for seed in 0..seeds {
                    let cfg = Config {
                        backup,
                        ..iterations(n)
                    };
                    let (p, _) = decide(&task, cfg, seed);
                    err += (p.last().root_value - opt).abs() / seeds as f64;
                }
                errors.push((n, err));
            }
            let (n, last) = *errors.last().unwrap();
            assert!(
                last <= tolerance(&task, range, n),
                "{} {backup:?}: mean error {last} after {n} trials is over the bound {} (errors {errors:?})",
                task.instance,
                tolerance(&task, range, n)
            );
            assert!(
                last <= errors[0].1 + 1e-9,
                "{} {backup:?}: the error grew with the budget: {errors:?}",
                task.instance
            );
        }
    }
}

#[test]
fn uct_mean_reward_is_within_noise_of_the_optimum() {
    for (task, rounds, n) in [(sysadmin4(), 300, 400), (tireworld_short(10), 300, 400)] {
        let mut vi = ValueIteration::solve(&task, &Limits::default()).unwrap();
        let opt = vi.initial_value(task.horizon.unwrap() as u32);
        let vi_run = run(&task, &mut vi, rounds, 11).unwrap();
        for name in ["uct", "mc-uct"] {
            let mut uct = relplan_plan::by_name(name, &task, &iterations(n)).unwrap();
            let u = run(&task, &mut uct, rounds, 11).unwrap();
            let noise = 4.0 * (u.se.powi(2) + vi_run.se.powi(2)).sqrt();
            assert!(
                u.mean >= vi_run.mean - noise - 0.02 * opt.abs(),
                "{}: {name} {} ± {} against value iteration's {} ± {} (optimum {opt})",
                task.instance,
                u.mean,
                u.se,
                vi_run.mean,
                vi_run.se
            );
            assert!(
                u.mean <= opt + 4.0 * u.se + 1e-9,
                "{}: {name}'s {} beats the optimum {opt}",
                task.instance,
                u.mean
            );
        }
    }
}

#[test]
fn every_component_combination_plans_legally() {
    let task = lights("chained_lights");
    for backup in [Backup::MonteCarlo, Backup::PartialBellman] {
        for init in [Initializer::None, Initializer::RandomWalk, Initializer::Ids] {
            for recommend in [Recommendation::MostVisited, Recommendation::BestValue] {
                let cfg = Config {
                    backup,
                    init,
                    recommend,
                    ..iterations(2000)
                };
                let (p, a) = decide(&task, cfg, 1);
                let mut sim = Simulator::new(&task);
                assert!(sim.check_actions(&task.init, &a).is_ok());
                // From dark lights the only good first move is pressing a.
                assert_eq!(
                    switched_on(&task, &a),
                    vec!["press(a)".to_string()],
                    "{backup:?} {init:?} {recommend:?}: root {:?}",
                    p.root_children()
                );
            }
        }
    }
}

#[test]
fn concurrent_actions_are_enumerated_and_chosen() {
    let task = lights("two_lights_together");
    let (p, a) = decide(&task, iterations(500), 2);
    let sets: Vec<Vec<u32>> = p
        .root_children()
        .into_iter()
        .map(|(s, _, _, _)| s)
        .collect();
    assert_eq!(sets.len(), 4, "noop, a, b and both: {sets:?}");
    assert_eq!(switched_on(&task, &a), vec!["press(a)", "press(b)"]);
    let task = lights("two_lights_one_at_a_time");
    let (p, a) = decide(&task, iterations(500), 2);
    assert_eq!(p.root_children().len(), 3);
    assert_eq!(switched_on(&task, &a).len(), 1);
}

#[test]
fn only_legal_action_sets_are_searched() {
    // In the chained domain press(b) needs a lit: from dark it is illegal.
    let task = lights("chained_lights");
    let (p, _) = decide(&task, iterations(200), 3);
    let b = task.action_index("press(b)").unwrap() as u32;
    for (set, _, _, _) in p.root_children() {
        assert!(!set.contains(&b), "press(b) searched while illegal");
    }
    // On IPPC instances, the root's children are exactly the random
    // policy's legal candidates.
    for dir in [
        "ippc2011/elevators",
        "ippc2011/crossingtraffic",
        "ippc2011/navigation",
        "ippc2014/triangletireworld",
    ] {
        let d = root().join("../shared/corpus/rddl").join(dir).join("mdp");
        let task = load(&[d.join("domain.rddl"), d.join("instance1.rddl")], None);
        let (p, _) = decide(&task, iterations(50), 4);
        let mut sim = Simulator::new(&task);
        let mut ours: Vec<Vec<f64>> = p
            .root_children()
            .into_iter()
            .map(|(s, _, _, _)| {
                let mut a = task.noop();
                for i in s {
                    a[i as usize] = 1.0;
                }
                a
            })
            .collect();
        let theirs = RandomBool::candidates(&mut sim, &task.init).expect("few legal sets");
        let key = |v: &Vec<f64>| format!("{v:?}");
        ours.sort_by_key(key);
        // Every child is legal ...
        for a in &ours {
            assert!(theirs.contains(a), "{dir}: {a:?} is not a legal action set");
        }
        // ... and every legal set is a child or does exactly what one does
        // (the same reward and next-state distribution: merged as PROST's
        // reasonable actions are).
        let effect = |sim: &mut Simulator, a: &Vec<f64>| {
            let r = sim.step(&task.init, a, &mut rng(0)).unwrap();
            let p = sim.next_state_probabilities(&task.init, a).unwrap();
            (r, p)
        };
        for a in &theirs {
            if ours.contains(a) {
                continue;
            }
            let e = effect(&mut sim, a);
            assert!(
                ours.iter().any(|b| effect(&mut sim, b) == e),
                "{dir}: the legal set {a:?} is neither searched nor equivalent to one searched"
            );
        }
        assert!(ours.len() <= theirs.len());
        if dir == "ippc2014/triangletireworld" {
            // No preconditions: all 43 moves, loads and changes are legal,
            // and all but the two real moves from the start do nothing;
            // most of those are recognised as inert and not searched.
            assert_eq!(theirs.len(), 44);
            assert!(ours.len() * 4 <= theirs.len(), "{} children", ours.len());
        }
    }
}

#[test]
fn search_is_deterministic_for_a_seed() {
    let task = sysadmin4();
    let (a, x) = decide(&task, iterations(700), 9);
    let (b, y) = decide(&task, iterations(700), 9);
    assert_eq!(x, y);
    assert_eq!(a.last().root_value, b.last().root_value);
    assert_eq!(a.last().decision_nodes, b.last().decision_nodes);
    assert_eq!(a.last().sim_steps, b.last().sim_steps);
    let mut p = Thts::new(&task, iterations(200)).unwrap();
    let r1 = run(&task, &mut p, 5, 3).unwrap();
    let mut q = Thts::new(&task, iterations(200)).unwrap();
    let r2 = run(&task, &mut q, 5, 3).unwrap();
    assert_eq!(r1.returns, r2.returns);
}

#[test]
fn budgets_stop_the_search() {
    let d = root().join("../shared/corpus/rddl/ippc2011/sysadmin/mdp");
    let task = load(&[d.join("domain.rddl"), d.join("instance10.rddl")], None);
    // Memory: a bound of 64 KiB stops the search after a few trials.
    let cfg = Config {
        memory_bytes: 64 << 10,
        ..iterations(1_000_000)
    };
    let (p, a) = decide(&task, cfg, 1);
    assert_eq!(p.last().stopped_by, "memory");
    assert!(p.last().trials < 1_000_000);
    assert!(Simulator::new(&task).check_actions(&task.init, &a).is_ok());
    // Time: 30 ms (a lower bound on the time taken is safe to test).
    let cfg = Config {
        time_per_decision: Some(std::time::Duration::from_millis(30)),
        iterations: None,
        ..Config::default()
    };
    let (p, _) = decide(&task, cfg, 1);
    assert_eq!(p.last().stopped_by, "time");
    assert!(p.last().seconds >= 0.03);
    // Iterations.
    let (p, _) = decide(&task, iterations(17), 1);
    assert_eq!((p.last().stopped_by, p.last().trials), ("iterations", 17));
}

#[test]
fn reward_locks_are_found_and_sound() {
    let task = tireworld();
    let mut sim = Simulator::new(&task);
    assert_eq!(sim.reward_lock(&task.init), None);
    let idx = |name: &str| task.state.iter().position(|f| f.name == name).unwrap();
    // Goal reward received: the reward is 0 whatever happens.
    let mut done = task.init.clone();
    done[idx("goal-reward-received")] = 1.0;
    assert_eq!(sim.reward_lock(&done), Some(0.0));
    // A flat tire at l-1-2, which has no spare: nothing can be done, and
    // every step costs 1.
    let mut stuck = task.init.clone();
    stuck[idx("vehicle-at(l-1-1)")] = 0.0;
    stuck[idx("vehicle-at(l-1-2)")] = 1.0;
    stuck[idx("not-flattire")] = 0.0;
    assert_eq!(sim.reward_lock(&stuck), Some(-1.0));
    // Soundness: random walks from the locked states earn the lock's reward
    // on every step.
    let mut r = rng(5);
    let mut policy = RandomBool::new();
    for (s0, lock) in [(done, 0.0), (stuck, -1.0)] {
        for _ in 0..50 {
            let mut s = s0.clone();
            let mut a = task.noop();
            for t in 0..20 {
                policy.act(&mut sim, &s, 20 - t, &mut r, &mut a);
                let reward = sim.step_checked(&s, &a, &mut r).unwrap();
                assert_eq!(reward, lock);
                s.copy_from_slice(&sim.next);
            }
        }
    }
    // A running sysadmin network is no lock.
    let task = sysadmin4();
    assert_eq!(Simulator::new(&task).reward_lock(&task.init), None);
}

#[test]
fn planners_by_name() {
    let task = sysadmin4();
    for name in relplan_plan::PLANNERS {
        let mut p = relplan_plan::by_name(name, &task, &iterations(50)).unwrap();
        let s = run(&task, &mut p, 2, 1).unwrap();
        assert_eq!(s.returns.len(), 2);
    }
    assert!(relplan_plan::by_name("prost", &task, &iterations(5)).is_err());
}

#[test]
fn partial_bellman_backups_run_on_correlated_draws() {
    // Table clearing: whether an object falls is drawn once, in an interm
    // fluent that several next-state fluents read, so next states do not
    // factor per fluent; outcome probabilities come from enumerating the
    // step. Short horizon: the optimum (3.85: two stable put-ons, one
    // pile carried, the goal reward) fits in 6 steps.
    let mut t = load(
        &[root().join("domains/table-clearing")],
        Some("table_clearing_ch4_3"),
    );
    t.horizon = Some(6);
    let vi = ValueIteration::solve(&t, &Limits::default()).unwrap();
    let opt = vi.initial_value(6);
    assert!((opt - 3.85).abs() < 1e-9, "{opt}");
    for seed in 0..3 {
        let cfg = Config {
            backup: Backup::PartialBellman,
            ..iterations(3000)
        };
        let (p, _) = decide(&t, cfg, seed);
        assert!(p.notes.is_empty(), "{:?}", p.notes);
        assert!(
            (p.last().root_value - opt).abs() < 0.05,
            "seed {seed}: root value {} against the optimum {opt}",
            p.last().root_value
        );
    }
}

/// IDS's two leaf assumptions, on a deterministic task whose depth-2
/// values are worked out by hand. The budget (10 simulated steps per
/// depth) lets depth 2 finish (8 steps: noop and its 3 successors, grab and
/// the 2 reasonable ones after it, work, whose successor state is noop's)
/// but not depth 3 (15), and one trial only expands the root, so the root's
/// value is the best IDS value at depth 2, with 10 steps to go:
/// - persist (the last step's reward goes on for the steps left):
///   work then grab, 0.6 + 1 × 9 = 9.6 (grab then work: 1 + 0.6 × 9 = 6.4;
///   noop then grab: 9);
/// - average (the path's mean reward goes on, × 10 / 2): grab then work and
///   work then grab are both 5 × 1.6 = 8 (noop then grab: 5).
///
/// The optimum is 6.4; both overestimate, persist more.
#[test]
fn ids_values_beyond_the_searched_depth_follow_the_leaf_assumption() {
    let task = load(&[root().join("tests/data/plan/grab.rddl")], None);
    for (leaf, want) in [
        (relplan_plan::IdsLeaf::Persist, 9.6),
        (relplan_plan::IdsLeaf::Average, 8.0),
    ] {
        let cfg = Config {
            ids_budget: 10,
            ids_leaf: leaf,
            ..iterations(1)
        };
        let (planner, _) = decide(&task, cfg, 1);
        let d = planner
            .last_decision()
            .expect("a search reports its decision");
        let v = d["root_value"].as_f64().unwrap();
        assert!(
            (v - want).abs() < 1e-9,
            "{leaf:?}: root value {v}, want {want}"
        );
    }
    // The heuristic weight scales the values IDS gives a new node:
    // 0.5 × 9.6 under persist.
    let cfg = Config {
        ids_budget: 10,
        heuristic_weight: 0.5,
        ids_leaf: relplan_plan::IdsLeaf::Persist,
        ..iterations(1)
    };
    let (planner, _) = decide(&task, cfg, 1);
    let v = planner.last_decision().unwrap()["root_value"]
        .as_f64()
        .unwrap();
    assert!((v - 4.8).abs() < 1e-9, "weighted root value {v}");
}

/// With `ids_cache` IDS's values are kept per state, whatever the steps
/// to go, as values per step, and scaled to the steps left (PROST's reward
/// cache). On the grab task (see the test above; budget 10, one trial per
/// decision, persist), the initial state searched with 10 steps to go is
/// valued 9.6, 0.96 per step. Asked again with 5 steps to go, a fresh
/// search gives work then grab, 0.6 + 1 × 4 = 4.6; the cache gives
/// 0.96 × 5 = 4.8 and simulates nothing.
#[test]
fn the_ids_cache_scales_a_state_s_values_to_the_steps_left() {
    let task = load(&[root().join("tests/data/plan/grab.rddl")], None);
    let run = |cache: bool| {
        let cfg = Config {
            ids_budget: 10,
            ids_cache: cache,
            ids_leaf: relplan_plan::IdsLeaf::Persist,
            ..iterations(1)
        };
        let mut planner = Thts::new(&task, cfg).unwrap();
        let mut sim = Simulator::new(&task);
        let mut out = task.noop();
        let mut values = Vec::new();
        let mut steps = Vec::new();
        for left in [10, 5] {
            planner.act(&mut sim, &task.init, left, &mut rng(1), &mut out);
            let d = planner.last_decision().unwrap();
            values.push(d["root_value"].as_f64().unwrap());
            steps.push(planner.last().sim_steps);
        }
        (values, steps)
    };
    let (fresh, fresh_steps) = run(false);
    let (cached, cached_steps) = run(true);
    for (got, want) in [
        (fresh[0], 9.6),
        (fresh[1], 4.6),
        (cached[0], 9.6),
        (cached[1], 4.8),
    ] {
        assert!((got - want).abs() < 1e-9, "root value {got}, want {want}");
    }
    assert_eq!(
        cached_steps[0], fresh_steps[0],
        "a first search is the same"
    );
    assert_eq!(cached_steps[1], 0, "a cached state is not searched again");
    assert!(fresh_steps[1] > 0);
}

/// PROST's guard against starving an action: once the most visited of a
/// node's unsolved children has more than `max_visit_ratio` times the
/// visits of the least visited, the least visited is chosen, so at the
/// root (checked after a decision) most ≤ ratio × least + 1. On academic
/// advising, where IDS values every action but the one first explored
/// deeply at the penalty for 40 steps, UCB1 alone leaves the others far
/// behind.
#[test]
fn no_root_action_is_starved_beyond_the_visit_ratio() {
    let d = root().join("../shared/corpus/rddl/ippc2014/academicadvising/mdp");
    let task = load(&[d.join("domain.rddl"), d.join("instance1.rddl")], None);
    let spread = |ratio: u32| {
        let cfg = Config {
            max_visit_ratio: ratio,
            ..iterations(2000)
        };
        let (planner, _) = decide(&task, cfg, 3);
        let d = planner.last_decision().unwrap();
        let visits: Vec<u64> = d["root"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|k| !k["solved"].as_bool().unwrap())
            .map(|k| k["visits"].as_u64().unwrap())
            .collect();
        assert!(visits.len() > 2);
        (*visits.iter().min().unwrap(), *visits.iter().max().unwrap())
    };
    let (least, most) = spread(20);
    assert!(
        most <= 20 * least + 1,
        "ratio 20: {least} and {most} visits"
    );
    let (least, most) = spread(0);
    assert!(
        most > 20 * least + 1,
        "without the guard: {least} and {most} visits"
    );
}

/// With `a => b` (a needs b) and two actions at once, THTS searches
/// `{a, b}` whichever of the two is declared first, as rddlsim's
/// ActionGenerator offers it (adding b, then a); it is the only set that
/// earns the reward, so the search chooses it.
#[test]
fn linked_preconditions_do_not_hide_action_sets() {
    for order in [["a", "b"], ["b", "a"]] {
        let text = format!(
            "domain d {{
                pvariables {{
                    s : {{ state-fluent, bool, default = false }};
                    {} : {{ action-fluent, bool, default = false }};
                    {} : {{ action-fluent, bool, default = false }};
                }};
                cpfs {{ s' = s; }};
                reward = 40 * (a ^ b);
                action-preconditions {{ a => b; }};
            }}
            instance i {{ domain = d; max-nondef-actions = 2; horizon = 2; discount = 1.0; }}",
            order[0], order[1]
        );
        let r =
            relplan_front::frontend::check_texts(&[("t.rddl", text.as_str())], &Default::default());
        assert!(!r.diags.has_errors(), "{:?}", r.diags.items);
        let task = relplan_task::ground::ground(&r.model, 0).unwrap();
        let (p, a) = decide(&task, iterations(300), 1);
        // {b} does what noop does, so the search merges the two (PROST's
        // reasonable actions): noop and {a, b} remain.
        assert_eq!(p.root_children().len(), 2, "declared {order:?}");
        let mut on = switched_on(&task, &a);
        on.sort();
        assert_eq!(on, vec!["a", "b"], "declared {order:?}");
    }
}

/// PROST's `-ndn` and THTS's `-sd`: a trial that may expand every node of
/// its path builds more of the tree in as many trials than one that
/// expands one node per trial; cut at depth 1, less.
#[test]
fn new_nodes_per_trial_and_search_depth_shape_the_tree() {
    let task = sysadmin4();
    let trials = 60;
    let nodes = |ndn: Option<u32>, sd: Option<u32>| {
        let cfg = Config {
            new_nodes_per_trial: ndn,
            max_search_depth: sd,
            ..iterations(trials)
        };
        decide(&task, cfg, 3).0.last().decision_nodes
    };
    let one = nodes(Some(1), None);
    let whole = nodes(None, None);
    // One new node per trial (and the root): never more than trials + 1.
    assert!(one <= trials as usize + 1, "{one}");
    assert!(whole > one, "-ndn H {whole} against -ndn 1 {one}");
    // Cut at depth 1, whole-path trials stop one step below the root.
    let shallow = nodes(None, Some(1));
    assert!(shallow < whole, "-sd 1 {shallow} against none {whole}");
}
