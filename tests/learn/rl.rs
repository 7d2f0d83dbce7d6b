//! REX and REX-D with the automated teacher (thesis chapter 4): the loop
//! learns, explores what it does not know, plans with what it has learned
//! and asks the teacher only when it has no plan.

use crate::common::{load_dir as load, root};
use relplan_learn::rl::{self, Algo, AutoTeacher, Config};
use relplan_task::ground::GroundTask;

fn rules(name: &str) -> relplan_front::ndr::RuleFile {
    relplan_front::ndr::read_checked(&root().join("tests/data/rl").join(name))
        .unwrap_or_else(|e| panic!("{e}"))
}

/// Triangle Tireworld problem 1 (P(flat) = 0.5), and the state one move
/// from the goal (l-1-3): the car at l-1-2, the tire whole.
fn tireworld_near_the_goal() -> (GroundTask, Vec<f64>) {
    let task = load("domains/triangle-tireworld", "triangle_tireworld_1");
    let mut near = task.init.clone();
    near[fluent(&task, "vehicle-at(l-1-1)")] = 0.0;
    near[fluent(&task, "vehicle-at(l-1-2)")] = 1.0;
    (task, near)
}

fn fluent(task: &GroundTask, name: &str) -> usize {
    task.state
        .iter()
        .position(|f| f.name == name)
        .unwrap_or_else(|| panic!("no fluent {name}"))
}

/// Value iteration on NDR rules that are the true dynamics gives the
/// task's own optimum: the same value, from several states and horizons,
/// as value iteration on the RDDL.
#[test]
fn value_iteration_on_the_true_rules_is_the_tasks_optimum() {
    let task = load("domains/triangle-tireworld", "triangle_tireworld_1");
    let exact = relplan_plan::vi::ValueIteration::solve(&task, &Default::default()).unwrap();
    let vocab = rl::Vocab::new(&task).unwrap();
    let goal = Some(fluent(&task, "goal-reward-received"));
    let mut vi = rl::vi::RuleVi::new(&task, &rules("tireworld.rules"), goal).unwrap();
    // Reachable states: a flat tire where a spare lies, and where none
    // does (a dead end).
    let at = |from: &[f64], to: &str, flat: bool| {
        let mut s = from.to_vec();
        s[fluent(&task, "vehicle-at(l-1-1)")] = 0.0;
        s[fluent(&task, to)] = 1.0;
        s[fluent(&task, "not-flattire")] = (!flat) as u8 as f64;
        s
    };
    let spare = at(&task.init, "vehicle-at(l-2-1)", true);
    let flat = at(&task.init, "vehicle-at(l-1-2)", true);
    for (state, what) in [
        (&task.init, "the start"),
        (&spare, "a flat tire by a spare"),
        (&flat, "a flat tire, no spare"),
    ] {
        for h in [1usize, 3, 6, 10] {
            let c = vi
                .plan(state, h, task.discount, &[], &|_, _, _| 0.0, &vocab)
                .unwrap();
            let v = exact.value(state, h as u32).unwrap();
            assert!(
                (c.value - v).abs() < 1e-9,
                "{what}, horizon {h}: rules {} against the task's {v}",
                c.value
            );
        }
    }
    // UCT on the same rules, one move from the goal: it finds the move
    // (the only first action worth the optimum) and values it near it.
    let near = at(&task.init, "vehicle-at(l-1-2)", false);
    let h = 3usize;
    let best_v = exact.value(&near, h as u32).unwrap();
    let mut rng = relplan_task::sim::rng(4);
    let u = vi
        .uct(
            &near,
            h,
            task.discount,
            &[],
            &|_, _, _| 0.0,
            &vocab,
            20_000,
            &mut rng,
        )
        .unwrap();
    let first = u.first.expect("UCT moves");
    assert_eq!(task.actions[first].name, "move-car(l-1-2, l-1-3)");
    assert!(
        (u.value - best_v).abs() < 5.0,
        "UCT's estimate {} against {best_v}",
        u.value
    );
    // With a flat tire and no spare nothing helps: doing nothing is best,
    // and neither planner has a plan.
    let c = vi
        .plan(&flat, 10, task.discount, &[], &|_, _, _| 0.0, &vocab)
        .unwrap();
    assert_eq!(c.first, None);
    let u = vi
        .uct(
            &flat,
            10,
            task.discount,
            &[],
            &|_, _, _| 0.0,
            &vocab,
            2_000,
            &mut rng,
        )
        .unwrap();
    assert_eq!(u.first, None, "UCT plans {:?} from a dead end", u.first);
    // Forbidding the best first move makes the plan worse, never better.
    let best = vi
        .plan(&task.init, 10, task.discount, &[], &|_, _, _| 0.0, &vocab)
        .unwrap();
    let a = best.first.expect("a move");
    let other = vi
        .plan(&task.init, 10, task.discount, &[a], &|_, _, _| 0.0, &vocab)
        .unwrap();
    assert_ne!(other.first, Some(a));
    assert!(other.value <= best.value + 1e-9);
}

/// On five blocks, where the states within ten steps are too many for
/// value iteration, the search in the most-likely determinization of the
/// true rules finds a way to the goal: followed in the task itself (every
/// Bernoulli at its most likely value, no block detonates), each step is
/// legal and the goal is reached. It never plans a forbidden action, and
/// where the goal is lost (the block the goal stacks on is destroyed)
/// it finds nothing.
/// Value iteration takes a reward now rather than later when both are
/// worth the same. With γ = 1 and every step costing 1 whether the agent
/// acts or not, waiting one step and then acting is worth as much as
/// acting at once while the horizon leaves room; an agent that read the
/// empty plan as "doing nothing is best" stopped in a state where its own
/// values promised R_max from rules it did not know yet.
#[test]
fn value_iteration_acts_on_a_reward_it_can_take_now() {
    let task = load("domains/triangle-tireworld", "triangle_tireworld_1");
    let vocab = rl::Vocab::new(&task).unwrap();
    let goal = Some(fluent(&task, "goal-reward-received"));
    let mut vi = rl::vi::RuleVi::new(&task, &rules("tireworld-load-anywhere.rules"), goal).unwrap();
    // A flat tire at l-1-2, where no spare lies; spares lie at l-2-1,
    // l-2-2 and l-3-1.
    let mut flat = task.init.clone();
    flat[fluent(&task, "vehicle-at(l-1-1)")] = 0.0;
    flat[fluent(&task, "vehicle-at(l-1-2)")] = 1.0;
    flat[fluent(&task, "not-flattire")] = 0.0;
    // R_max = 100 on each step of the rule the agent does not know
    // (rule 2, load-tire).
    use relplan_front::ndr::semantics::Part;
    let bonus = |cover: &[Part], _a: usize, _here: bool| {
        if cover == [Part::Rule(2)] {
            100.0
        } else {
            0.0
        }
    };
    let c = vi.plan(&flat, 15, 1.0, &[], &bonus, &vocab).unwrap();
    // Three loads, one per spare, each worth 100, and 15 steps at -1
    // each, whatever is done: 285, by acting now or after waiting.
    assert!((c.value - 285.0).abs() < 1e-6, "worth {}", c.value);
    assert!(
        (c.nothing - 285.0).abs() < 1e-6,
        "waiting first is worth {}",
        c.nothing
    );
    let first = c.first.expect("a load now, not waiting for it");
    let name = &task.actions[first].name;
    assert!(
        ["load-tire(l-2-1)", "load-tire(l-2-2)", "load-tire(l-3-1)"].contains(&name.as_str()),
        "plans {name}"
    );
    // With the horizon too short for all three, waiting loses one: the
    // plan acts, as before.
    let c = vi.plan(&flat, 3, 1.0, &[], &bonus, &vocab).unwrap();
    assert!((c.value - 297.0).abs() < 1e-6, "worth {}", c.value);
    assert!(
        (c.nothing - 197.0).abs() < 1e-6,
        "waiting first is worth {}",
        c.nothing
    );
    assert!(c.first.is_some());
    // Doing nothing throughout is worth -3 whatever the bonus; acting now
    // is the plan.
    assert!((c.idle + 3.0).abs() < 1e-6, "idle: {}", c.idle);
    let (_, acting) = c.acting.expect("the best action");
    assert!((acting - 297.0).abs() < 1e-6, "acting: {acting}");
    // No bonus: nothing can be gained, and the plan is to do nothing.
    let c = vi
        .plan(&flat, 15, 1.0, &[], &|_, _, _| 0.0, &vocab)
        .unwrap();
    assert_eq!(c.first, None);
    assert!((c.value + 15.0).abs() < 1e-6, "worth {}", c.value);
    assert!((c.idle + 15.0).abs() < 1e-6, "idle: {}", c.idle);
    // Acting is worth the same; waiting is worth no more than never
    // acting, so V-MIN does not take it for a deferred plan.
    let (_, acting) = c.acting.expect("the best action");
    assert!((acting + 15.0).abs() < 1e-6, "acting: {acting}");
}

/// Tireworld pays the goal's reward on the step *from* the goal, so a
/// move onto the goal on the horizon's last step earns nothing within the
/// horizon. With `settle` (the episode goes on after the horizon) the
/// state a plan ends in is valued by one more step of doing nothing, and
/// the move is worth the goal. At the goal the episode ends: the R_max a
/// step after it would earn does not count, only that step's reward.
#[test]
fn planning_values_where_the_horizon_ends_and_stops_at_the_goal() {
    let (task, near) = tireworld_near_the_goal();
    let vocab = rl::Vocab::new(&task).unwrap();
    let goal = Some(fluent(&task, "goal-reward-received"));
    let to_goal = |c: &rl::vi::Choice| c.first.map(|a| task.actions[a].name.clone());
    let none = |_: &[relplan_front::ndr::semantics::Part], _: usize, _: bool| 0.0;
    // Horizon 1 without settle: moving and waiting both cost 1.
    let mut vi = rl::vi::RuleVi::new(&task, &rules("tireworld.rules"), goal).unwrap();
    let c = vi.plan(&near, 1, 1.0, &[], &none, &vocab).unwrap();
    assert!((c.value + 1.0).abs() < 1e-9, "worth {}", c.value);
    assert_eq!(c.first, None);
    let plan = vi
        .determinized(&near, 1, 1.0, &[], None, &none, &vocab)
        .unwrap();
    assert_eq!(plan, None);
    // With settle: -1 for the move, then 100 at the goal.
    vi.settle = true;
    let c = vi.plan(&near, 1, 1.0, &[], &none, &vocab).unwrap();
    assert!((c.value - 99.0).abs() < 1e-9, "worth {}", c.value);
    assert_eq!(to_goal(&c).as_deref(), Some("move-car(l-1-2, l-1-3)"));
    // The determinized search sees the same.
    let plan = vi
        .determinized(&near, 1, 1.0, &[], None, &none, &vocab)
        .unwrap();
    assert_eq!(plan.as_deref().map(|p| p.len()), Some(1), "{plan:?}");
    vi.settle = false;
    // R_max = 50 on every step of an action. Over two steps the move
    // earns it, then the episode ends at the goal (its 100) and the step
    // from there earns no bonus: -1 + 50 + 100, where planning on past
    // the goal would add 50.
    let all = |_: &[relplan_front::ndr::semantics::Part], _: usize, _: bool| 50.0;
    let c = vi.plan(&near, 2, 1.0, &[], &all, &vocab).unwrap();
    assert!((c.value - 149.0).abs() < 1e-9, "worth {}", c.value);
    assert_eq!(to_goal(&c).as_deref(), Some("move-car(l-1-2, l-1-3)"));
    // From the goal itself only its reward counts, whatever the horizon.
    let mut at_goal = near.clone();
    at_goal[fluent(&task, "vehicle-at(l-1-2)")] = 0.0;
    at_goal[fluent(&task, "vehicle-at(l-1-3)")] = 1.0;
    for h in [1usize, 3] {
        let c = vi.plan(&at_goal, h, 1.0, &[], &all, &vocab).unwrap();
        assert!(
            (c.value - 100.0).abs() < 1e-9,
            "horizon {h}: worth {}",
            c.value
        );
        assert_eq!(c.first, None);
    }
    // UCT on the same model agrees (a descent that moves first ends at
    // the goal after it).
    let mut rng = relplan_task::sim::rng(7);
    let u = vi
        .uct(&near, 2, 1.0, &[], &all, &vocab, 3_000, &mut rng)
        .unwrap();
    assert_eq!(to_goal(&u).as_deref(), Some("move-car(l-1-2, l-1-3)"));
    assert!((u.value - 149.0).abs() < 1e-9, "UCT: worth {}", u.value);
    // Doing nothing throughout: two steps at -1.
    assert!((u.idle + 2.0).abs() < 1e-9, "UCT: idle {}", u.idle);
    assert!((c.idle + 2.0).abs() < 1e-9, "idle {}", c.idle);
    // The bonus is told which steps are taken where the agent is: the
    // first only.
    let first_only = |_: &[relplan_front::ndr::semantics::Part], _: usize, here: bool| {
        if here {
            50.0
        } else {
            0.0
        }
    };
    // A flat tire and no spare: three steps at -1 whatever is done, and
    // one bonus.
    let mut flat = near.clone();
    flat[fluent(&task, "not-flattire")] = 0.0;
    let c = vi.plan(&flat, 3, 1.0, &[], &first_only, &vocab).unwrap();
    assert!((c.value - 47.0).abs() < 1e-9, "worth {}", c.value);
}

/// PRADA's model of the learned rules: a default rule's bonus (no
/// learned rule covers the step) is earned on the first step only, and a
/// step from where the episode has ended (the goal) earns no bonus.
#[test]
fn prada_pays_a_default_rules_bonus_where_the_agent_is_and_none_past_the_goal() {
    use relplan_plan::prada::{BeliefModel, RuleModel};
    let task = load("domains/triangle-tireworld", "triangle_tireworld_1");
    let marker = fluent(&task, "goal-reward-received");
    let mut m = RuleModel::with_all_actions(&task, &rules("tireworld.rules")).unwrap();
    m.set_known_fluents(&[marker]);
    m.set_episode_end(Some(marker));
    let action = |name: &str| {
        task.actions
            .iter()
            .position(|a| a.name == name)
            .unwrap_or_else(|| panic!("no action {name}"))
    };
    // change-tire without a spare: no learned rule covers it.
    let change = action("change-tire");
    m.set_bonus(&|_| 0.0, &|_| 7.0).unwrap();
    let b = m.belief_of(&task.init);
    m.set_start(&b).unwrap();
    let r1 = m.advance(Some(change)).unwrap();
    let r2 = m.advance(Some(change)).unwrap();
    assert!((r1 - 6.0).abs() < 1e-9, "first step: {r1}");
    assert!((r2 + 1.0).abs() < 1e-9, "second step: {r2}");
    m.restart();
    let r = m.advance(Some(change)).unwrap();
    assert!((r - 6.0).abs() < 1e-9, "first step again: {r}");
    // At the goal, its 100 and no bonus; one step before it, the bonus.
    let mut at_goal = task.init.clone();
    at_goal[fluent(&task, "vehicle-at(l-1-1)")] = 0.0;
    at_goal[fluent(&task, "vehicle-at(l-1-3)")] = 1.0;
    let b = m.belief_of(&at_goal);
    m.set_start(&b).unwrap();
    let r = m.advance(Some(change)).unwrap();
    assert!((r - 100.0).abs() < 1e-9, "at the goal: {r}");
    // Without the episode's end, the same step earns the bonus too.
    m.set_episode_end(None);
    m.set_start(&b).unwrap();
    let r = m.advance(Some(change)).unwrap();
    assert!(
        (r - 107.0).abs() < 1e-9,
        "at the goal, the episode going on: {r}"
    );
}

/// PRADA never samples first an action the world refused in the state
/// it plans from: its weight there is 0, again after a restart, and what
/// the rules give (1: the car is at l-1-2, the tire whole) when the
/// refusal is lifted.
#[test]
fn prada_never_starts_with_a_refused_action() {
    use relplan_plan::prada::{BeliefModel, RuleModel};
    let (task, near) = tireworld_near_the_goal();
    let mut m = RuleModel::with_all_actions(&task, &rules("tireworld.rules")).unwrap();
    let action = |name: &str| task.actions.iter().position(|a| a.name == name).unwrap();
    let onto_goal = action("move-car(l-1-2, l-1-3)");
    let b = m.belief_of(&near);
    m.set_start(&b).unwrap();
    assert_eq!(m.weights().unwrap()[onto_goal], 1.0);
    m.set_refused(&[onto_goal]).unwrap();
    assert_eq!(m.weights().unwrap()[onto_goal], 0.0);
    m.restart();
    assert_eq!(m.weights().unwrap()[onto_goal], 0.0);
    m.set_refused(&[]).unwrap();
    assert_eq!(m.weights().unwrap()[onto_goal], 1.0);
}

/// Exploding Blocksworld with 5 blocks, its goal marker and goal
/// literals, and the domain's true rules.
fn five_blocks() -> (
    GroundTask,
    usize,
    Vec<rl::excuse::Lit>,
    relplan_front::ndr::RuleFile,
) {
    let task = load(
        "domains/exploding-blocksworld",
        "exploding_blocksworld_5_s1",
    );
    let g = fluent(&task, "goal-reward-received");
    let goal = rl::excuse::goal_literals(&task, g)
        .unwrap()
        .expect("a conjunctive goal");
    (task, g, goal, rules("exploding-blocksworld.rules"))
}

/// Where `plan` leads from `s` in the world when every action takes its
/// most likely outcome; panics on an illegal action.
fn most_likely(task: &GroundTask, s: &[f64], plan: &[usize]) -> Vec<f64> {
    let mut sim = relplan_task::sim::Simulator::new(task);
    let mut s = s.to_vec();
    for &a in plan {
        let mut act = task.noop();
        act[a] = 1.0;
        sim.check_actions(&s, &act)
            .unwrap_or_else(|v| panic!("{} is illegal: {v}", task.actions[a].name));
        sim.step_most_likely(&s, &act).unwrap();
        s = sim.next.clone();
    }
    s
}

#[test]
fn the_determinized_search_finds_the_way_to_five_blocks() {
    let (task, g, goal, rules) = five_blocks();
    let vocab = rl::Vocab::new(&task).unwrap();
    let mut vi = rl::vi::RuleVi::new(&task, &rules, Some(g)).unwrap();
    let none = |_: &[relplan_front::ndr::semantics::Part], _: usize, _: bool| 0.0;
    assert!(
        vi.plan(&task.init, 10, 1.0, &[], &none, &vocab).is_err(),
        "value iteration should give up on five blocks"
    );
    let mut vi = rl::vi::RuleVi::new(&task, &rules, Some(g)).unwrap();
    let follow = |plan: &[usize]| -> bool {
        let s = most_likely(&task, &task.init, plan);
        s[g] == 1.0 || rl::excuse::holds(&s, &goal)
    };
    let plan = vi
        .determinized(&task.init, 10, 1.0, &[], Some(&goal), &none, &vocab)
        .unwrap()
        .expect("a plan");
    let names: Vec<&str> = plan
        .iter()
        .map(|&a| task.actions[a].name.as_str())
        .collect();
    // Three blocks must move (b4 off b1, then b1 and b3), two actions each.
    assert!((6..=10).contains(&plan.len()), "{names:?}");
    assert!(follow(&plan), "{names:?} does not reach the goal");
    // Without the goal literals the search is breadth-first: it still
    // finds a way, as short as any.
    let bfs = vi
        .determinized(&task.init, 10, 1.0, &[], None, &none, &vocab)
        .unwrap()
        .expect("a plan");
    assert_eq!(bfs.len(), 6, "{bfs:?}");
    assert!(follow(&bfs));
    // b4 sits on b1 and only pick-up(b4, b1) takes it off: forbidden, no
    // way at all.
    let off = task
        .actions
        .iter()
        .position(|a| a.name == "pick-up(b4, b1)")
        .unwrap();
    assert_eq!(plan[0], off);
    assert_eq!(
        vi.determinized(&task.init, 10, 1.0, &[off], Some(&goal), &none, &vocab)
            .unwrap(),
        None
    );
    // Too short a horizon: no way.
    assert_eq!(
        vi.determinized(&task.init, 5, 1.0, &[], Some(&goal), &none, &vocab)
            .unwrap(),
        None
    );
    // b2 destroyed: b1 can never be put on it.
    let mut lost = task.init.clone();
    lost[fluent(&task, "destroyed(b2)")] = 1.0;
    assert_eq!(
        vi.determinized(&lost, 10, 1.0, &[], Some(&goal), &none, &vocab)
            .unwrap(),
        None
    );
}

/// REX with no teacher in a dead end where actions are still legal: three
/// blocks, b2 in the hand and exploded, the table destroyed, so b2 can
/// never be on the table as the goal needs. Told to give up after 3
/// steps in a row with no plan (to the goal or to an unknown rule), the
/// agent ends the episode as a dead end once it has explored what it can
/// here; by default it acts at random to the last of its 40 actions.
#[test]
fn rex_gives_up_in_a_dead_end_only_when_told_to() {
    let mut task = load(
        "domains/exploding-blocksworld",
        "exploding_blocksworld_3_s1",
    );
    let mut s = vec![0.0; task.state.len()];
    for f in 0..task.state.len() {
        if task.state[f].name.starts_with("GOAL") {
            s[f] = task.init[f];
        }
    }
    for n in [
        "on(b3, b1)",
        "on-table(b1)",
        "clear(b2)",
        "clear(b3)",
        "holding(b2)",
        "detonated(b2)",
        "table-destroyed",
    ] {
        s[fluent(&task, n)] = 1.0;
    }
    task.init = s;
    let cfg = Config {
        algo: Algo::Rex,
        episodes: 1,
        samples: 200,
        seed: 1,
        give_up: 3,
        max_actions: 40,
        ..Default::default()
    };
    let mut teacher = AutoTeacher::new(&task).unwrap();
    let eps = rl::run(&task, &cfg, 0, &mut teacher).unwrap();
    let e = &eps[0];
    assert!(e.dead_end && !e.success, "{e:?}");
    assert!(e.actions < 40, "{e:?}");
    // Giving up is not an action: every exploratory one was taken.
    assert!(e.exploratory <= e.actions, "{e:?}");
    let eps = rl::run(
        &task,
        &Config {
            give_up: 0,
            ..cfg.clone()
        },
        0,
        &mut teacher,
    )
    .unwrap();
    let e = &eps[0];
    assert!(!e.dead_end && !e.success && e.actions == 40, "{e:?}");
}

/// Five blocks, b4 put on b2 (where b1 belongs), b1 in the hand: the way
/// to the goal first undoes (b1 down, b4 off b2 and down: three steps, the
/// goal no nearer), then puts b1 onto b2 and b3 onto b4. The search's bound
/// counts only the states it reaches, not the less likely outcomes it
/// never follows (put-down's explosions, kept in the model): within 50 it
/// finds the way. Counting every outcome, it needed 70 (measured).
#[test]
fn the_determinized_search_counts_only_the_states_it_reaches() {
    let (task, g, goal, rules) = five_blocks();
    let vocab = rl::Vocab::new(&task).unwrap();
    let action = |n: &str| {
        task.actions
            .iter()
            .position(|a| a.name == n)
            .unwrap_or_else(|| panic!("no action {n}"))
    };
    let there = ["pick-up(b4, b1)", "put-on-block(b4, b2)", "pick-up(b1, b3)"].map(action);
    let plateau = most_likely(&task, &task.init, &there);
    let none = |_: &[relplan_front::ndr::semantics::Part], _: usize, _: bool| 0.0;
    let mut vi = rl::vi::RuleVi::new(&task, &rules, Some(g)).unwrap();
    vi.max_states = 50;
    let plan = vi
        .determinized(&plateau, 10, 1.0, &[], Some(&goal), &none, &vocab)
        .unwrap()
        .expect("a plan within 50 states");
    let names: Vec<&str> = plan
        .iter()
        .map(|&a| task.actions[a].name.as_str())
        .collect();
    let end = most_likely(&task, &plateau, &plan);
    assert!(
        end[g] == 1.0 || rl::excuse::holds(&end, &goal),
        "{names:?} does not reach the goal"
    );
    // Seven actions at least: b1 away, b4 off b2 and down, b1 onto b2, b3
    // onto b4 (two each for the last two).
    assert!((7..=10).contains(&plan.len()), "{names:?}");
    // The model holds more states than the search may reach.
    assert!(vi.states_len() > 50, "{}", vi.states_len());
}

/// The learned rules' domain transition graphs: a move joins two places
/// with a road, labelled with the rest of its context (a good tire); a
/// rule that loads a spare without naming `has-spare()` changes it from
/// false. What the graphs reach from a state, along arcs whose label the
/// rules' relaxed reach holds, is that relaxed reach.
#[test]
fn transition_graphs_follow_the_rules() {
    use relplan_learn::rl::excuse;
    use relplan_plan::prada::{BeliefModel, RuleModel};
    /// The literals that do not hold in `b` which the graphs reach, and
    /// those the relaxed reach holds.
    fn both(m: &RuleModel, b: &[f64]) -> (Vec<excuse::Lit>, Vec<excuse::Lit>) {
        let relaxed = excuse::reachable(m, b);
        let reach = excuse::dtg_reach(&excuse::transition_graphs(m), b, &relaxed);
        let changed = |set: std::collections::BTreeSet<excuse::Lit>| {
            set.into_iter()
                .filter(|l| (b[l.0] >= 0.5) != l.1)
                .collect::<Vec<_>>()
        };
        (changed(reach), changed(relaxed))
    }
    let task = load("domains/triangle-tireworld", "triangle_tireworld_1");
    let lit = |name: &str, val: bool| (fluent(&task, name), val);
    let m = RuleModel::with_all_actions(&task, &rules("tireworld-load-anywhere.rules")).unwrap();
    let dtgs = excuse::transition_graphs(&m);
    let at = &dtgs["vehicle-at"];
    let labels = at
        .edge_weight(
            lit("vehicle-at(l-1-1)", true),
            lit("vehicle-at(l-1-2)", true),
        )
        .expect("the road from l-1-1 to l-1-2");
    assert_eq!(labels, &vec![vec![lit("not-flattire", true)]]);
    assert!(at.contains_edge(
        lit("vehicle-at(l-1-1)", true),
        lit("vehicle-at(l-1-1)", false)
    ));
    // No road from l-1-1 to l-1-3.
    assert!(!at.contains_edge(
        lit("vehicle-at(l-1-1)", true),
        lit("vehicle-at(l-1-3)", true)
    ));
    let spare = &dtgs["has-spare"];
    let labels = spare
        .edge_weight(lit("has-spare", false), lit("has-spare", true))
        .expect("loading a spare");
    assert!(
        labels.contains(&vec![lit("spare-in(l-2-1)", true)]),
        "{labels:?}"
    );
    assert!(
        !dtgs.contains_key("not-flattire")
            || !dtgs["not-flattire"]
                .contains_edge(lit("not-flattire", false), lit("not-flattire", true))
    );

    // With a good tire the car reaches the goal's place, and no rule puts a
    // spare where there was none; with a flat tire it cannot move, but a
    // spare loads anywhere there is one (or, on the other rules, where the
    // car is), and no rule mends the tire.
    let mut flat = task.init.clone();
    flat[fluent(&task, "not-flattire")] = 0.0;
    let mut flat_at_spare = flat.clone();
    flat_at_spare[fluent(&task, "vehicle-at(l-1-1)")] = 0.0;
    flat_at_spare[fluent(&task, "vehicle-at(l-2-1)")] = 1.0;
    for (file, state, reached, unreached) in [
        (
            "tireworld-load-anywhere.rules",
            task.init.clone(),
            lit("vehicle-at(l-1-3)", true),
            lit("spare-in(l-1-1)", true),
        ),
        (
            "tireworld-load-anywhere.rules",
            flat.clone(),
            lit("has-spare", true),
            lit("vehicle-at(l-1-2)", true),
        ),
        (
            "tireworld-no-change.rules",
            flat_at_spare,
            lit("has-spare", true),
            lit("not-flattire", true),
        ),
    ] {
        let m = RuleModel::with_all_actions(&task, &rules(file)).unwrap();
        let (reach, relaxed) = both(&m, &m.belief_of(&state));
        assert_eq!(reach, relaxed, "{file}");
        assert!(reach.contains(&reached), "{file}");
        assert!(!reach.contains(&unreached), "{file}");
    }
    let task = load(
        "domains/exploding-blocksworld",
        "exploding_blocksworld_5_s1",
    );
    let m = RuleModel::with_all_actions(&task, &rules("exploding-blocksworld.rules")).unwrap();
    let (reach, relaxed) = both(&m, &m.belief_of(&task.init));
    assert!(relaxed.len() > 10);
    assert_eq!(reach, relaxed);
}

/// With a flat tire, a spare and rules that believe changing tires does
/// nothing, there is no plan; the excuse is a good tire, which the move
/// rule requires, and the guidance says so.
#[test]
fn an_excuse_names_the_literal_the_plan_lacks() {
    use relplan_learn::rl::excuse;
    use relplan_plan::prada::{BeliefModel, RuleModel};
    let task = load("domains/triangle-tireworld", "triangle_tireworld_1");
    let mut m = RuleModel::with_all_actions(&task, &rules("tireworld-no-change.rules")).unwrap();
    let mut s = task.init.clone();
    s[fluent(&task, "not-flattire")] = 0.0;
    s[fluent(&task, "has-spare")] = 1.0;
    let b = m.belief_of(&s);
    let good_tire = (fluent(&task, "not-flattire"), true);
    let cands = excuse::candidates(&m, &b, &[], 32);
    assert!(cands.contains(&good_tire), "{cands:?}");
    // The rules' relaxed reach from here has no good tire (no rule gives
    // it), so it comes before literals the rules can reach.
    assert_eq!(cands[0], good_tire, "{cands:?}");
    let mut rng = relplan_task::sim::rng(1);
    let params = relplan_plan::prada::Params {
        samples: 300,
        discount: 0.95,
        ..Default::default()
    };
    let none = relplan_plan::prada::prada(&mut m, &b, 6, &params, &mut rng).unwrap();
    assert!(
        none.actions.is_empty(),
        "a plan without a good tire: {none:?}"
    );
    let mut b2 = b.clone();
    b2[good_tire.0] = 1.0;
    let plan = relplan_plan::prada::prada(&mut m, &b2, 6, &params, &mut rng).unwrap();
    assert!(!plan.actions.is_empty());
    let e = excuse::Excuse {
        literal: good_tire,
        plan: plan.actions.clone(),
        value: plan.value,
    };
    let g = excuse::guidance(&mut m, &b, &e).unwrap();
    match &g {
        excuse::Guidance::Requires { action, literal } => {
            assert!(action.starts_with("move-car(l-1-1"), "{g}");
            assert_eq!(literal, "not-flattire");
        }
        other => panic!("expected a missing precondition, got {other}"),
    }
    assert!(
        g.to_string().ends_with("but this requires not-flattire()"),
        "{g}"
    );
}

fn vmin_cfg(vmin: f64) -> Config {
    Config {
        algo: Algo::VMin,
        episodes: 2,
        zeta: 2,
        samples: 200,
        horizon: 8,
        seed: 5,
        vmin,
        rmax: 10.0,
        ..Default::default()
    }
}

/// V-MIN asks the teacher exactly when no plan is worth V_min: with V_min
/// above anything the task pays, every step that is not R_max's
/// exploration is a request; with V_min below anything, none is.
#[test]
fn v_min_asks_only_when_no_plan_is_worth_v_min() {
    let task = load("domains/triangle-tireworld", "triangle_tireworld_vmin_1");
    let mut teacher = AutoTeacher::new(&task).unwrap();
    let high = rl::run(&task, &vmin_cfg(1e9), 0, &mut teacher).unwrap();
    for e in &high {
        assert!(e.demonstrations >= 1, "{high:?}");
        assert_eq!(e.exploratory, 0, "{high:?}");
    }
    let low = rl::run(&task, &vmin_cfg(-1e9), 0, &mut teacher).unwrap();
    assert!(low.iter().all(|e| e.demonstrations == 0), "{low:?}");
    assert!(low[0].exploratory >= 1, "{low:?}");
}

/// The world refuses an action whose preconditions do not hold, and a
/// refusal is certain. Value iteration, UCT and the determinized search
/// plan a refused action as doing nothing in the state it was refused in,
/// with no R_max, and never as the first step there; elsewhere it is
/// planned as before. Triangle Tireworld's true rules, one move from the
/// goal, R_max = 50 on every step of an action, values worked by hand.
#[test]
fn a_refused_action_does_nothing_where_it_was_refused() {
    let (task, near) = tireworld_near_the_goal();
    let vocab = rl::Vocab::new(&task).unwrap();
    let goal = Some(fluent(&task, "goal-reward-received"));
    let all = |_: &[relplan_front::ndr::semantics::Part], _: usize, _: bool| 50.0;
    let mut vi = rl::vi::RuleVi::new(&task, &rules("tireworld.rules"), goal).unwrap();
    // Before any refusal: the move onto the goal, -1 + 50, then 100.
    let c = vi.plan(&near, 2, 1.0, &[], &all, &vocab).unwrap();
    assert!((c.value - 149.0).abs() < 1e-9, "worth {}", c.value);
    for a in 0..task.actions.len() {
        vi.refuse(&near, a);
    }
    assert_eq!(vi.refusals_given(), task.actions.len());
    // Every action refused here: the car stays, two steps at -1. Were a
    // refusal kept only from the first step, waiting a step and then
    // moving would be worth -1 + 149.
    let c = vi.plan(&near, 2, 1.0, &[], &all, &vocab).unwrap();
    assert_eq!(c.first, None, "{c:?}");
    assert!((c.value + 2.0).abs() < 1e-9, "worth {}", c.value);
    assert!(c.acting.is_none(), "{c:?}");
    let mut rng = relplan_task::sim::rng(3);
    let u = vi
        .uct(&near, 2, 1.0, &[], &all, &vocab, 500, &mut rng)
        .unwrap();
    assert_eq!(u.first, None, "UCT: {u:?}");
    let plan = vi
        .determinized(&near, 2, 1.0, &[], None, &all, &vocab)
        .unwrap();
    assert_eq!(plan, None);
    // Refusals belong to their state: from the start every action still
    // earns R_max for its step (-1 + 50).
    let c = vi.plan(&task.init, 1, 1.0, &[], &all, &vocab).unwrap();
    assert!(c.first.is_some(), "{c:?}");
    assert!((c.value - 49.0).abs() < 1e-9, "worth {}", c.value);
}

/// V-MIN on Triangle Tireworld tries actions whose preconditions do not
/// hold (it learns the preconditions from those failures), but never the
/// same action twice in a state where the world refused it: the
/// experiences say which attempts were refused, each changed nothing, and
/// no (state, action) is refused twice. Before the agent remembered
/// refusals, the ten runs of docs/experiences.md repeated 239 of them.
/// A refused experience keeps its flag through JSON.
#[test]
fn v_min_never_tries_again_what_the_world_refused() {
    let task = load("domains/triangle-tireworld", "triangle_tireworld_vmin_1");
    let mut teacher = AutoTeacher::new(&task).unwrap();
    let cfg = Config {
        episodes: 10,
        ..thesis_v_min()
    };
    let r = rl::run_full(&task, &cfg, 0, &mut teacher).unwrap();
    let refused: Vec<_> = r.experiences.iter().filter(|x| x.refused).collect();
    assert!(refused.len() >= 3, "{} refused", refused.len());
    let mut seen = std::collections::BTreeSet::new();
    for x in &refused {
        assert_eq!(x.state, x.next, "{x:?}");
        let mut key = x.state.clone();
        key.sort();
        assert!(seen.insert((key, x.action.clone())), "tried again: {x:?}");
    }
    let n: usize = r.episodes.iter().map(|e| e.refused).sum();
    assert_eq!(n, refused.len());
    let text = serde_json::to_string(refused[0]).unwrap();
    assert!(text.contains("\"refused\":true"), "{text}");
    let back: relplan_learn::experience::Experience = serde_json::from_str(&text).unwrap();
    assert_eq!(&back, refused[0]);
    let plain = r.experiences.iter().find(|x| !x.refused).unwrap();
    assert!(!serde_json::to_string(plain).unwrap().contains("refused"));
}

/// The thesis's V-MIN setting on Triangle Tireworld problem 1.
pub(crate) fn thesis_v_min() -> Config {
    Config {
        algo: Algo::VMin,
        episodes: 20,
        zeta: 3,
        samples: 500,
        horizon: 15,
        seed: 1,
        vmin: 85.0,
        rmax: 100.0,
        ..Default::default()
    }
}

/// `runs` of `cfg` succeed in every episode from index `from` on but
/// `misses` in all, each with 1 to `asked` demonstrations in all and at
/// most `late` in the last five episodes.
pub(crate) fn keeps_to_the_safe_road(
    cfg: &Config,
    runs: std::ops::Range<usize>,
    from: usize,
    misses: usize,
    asked: usize,
    late: usize,
) {
    let task = load("domains/triangle-tireworld", "triangle_tireworld_vmin_1");
    let mut teacher = AutoTeacher::new(&task).unwrap();
    let mut missed = 0;
    for run in runs {
        let eps = rl::run(&task, cfg, run, &mut teacher).unwrap();
        assert_eq!(eps.len(), 20);
        missed += eps[from..].iter().filter(|e| !e.success).count();
        assert!(missed <= misses, "run {run}: {eps:?}");
        let n: usize = eps.iter().map(|e| e.demonstrations).sum();
        assert!((1..=asked).contains(&n), "run {run}: {n} demonstrations");
        let n: usize = eps[15..].iter().map(|e| e.demonstrations).sum();
        assert!(n <= late, "run {run}: {n} demonstrations in episodes 16-20");
    }
}

/// `constants: false` keeps objects out of the learned contexts (Pasula's
/// learner, scoring them as any other literal, otherwise names them: on
/// Triangle Tireworld, a location), so does a high enough
/// `constant_cost`, and `vi_states` bounds value iteration on the rules.
#[test]
fn the_learner_and_planner_limits_reach_the_loop() {
    let task = load("domains/triangle-tireworld", "triangle_tireworld_1");
    let cfg = Config {
        algo: Algo::RexD,
        episodes: 8,
        samples: 200,
        horizon: 8,
        seed: 2,
        constant_cost: 1.0,
        ..Default::default()
    };
    let has_constant = |rules: &relplan_front::ndr::RuleFile| {
        rules.rules.iter().any(|r| {
            r.context.iter().any(|l| {
                l.atom
                    .args
                    .iter()
                    .any(|t| matches!(t, relplan_front::ndr::Term::Const(_)))
            })
        })
    };
    let mut teacher = AutoTeacher::new(&task).unwrap();
    let with = rl::run_full(&task, &cfg, 0, &mut teacher).unwrap();
    assert!(has_constant(&with.rules), "{:?}", with.rules.rules);
    let without = Config {
        constants: false,
        ..cfg.clone()
    };
    let r = rl::run_full(&task, &without, 0, &mut teacher).unwrap();
    assert!(!has_constant(&r.rules), "{:?}", r.rules.rules);
    let costly = Config {
        constant_cost: 10.0,
        ..cfg.clone()
    };
    let r = rl::run_full(&task, &costly, 0, &mut teacher).unwrap();
    assert!(!has_constant(&r.rules), "{:?}", r.rules.rules);
    // Value iteration alone, allowed one state: it cannot plan, and says so.
    let tiny = Config {
        planner: rl::Planner::Vi,
        vi_states: 1,
        ..cfg.clone()
    };
    let err = rl::run(&task, &tiny, 0, &mut teacher).unwrap_err();
    assert!(matches!(err, rl::RlError::TooManyStates(1)), "{err}");
    assert!(err.to_string().contains("more than 1 states"), "{err}");
}

/// Where nothing is legal (a flat tire, no spare loaded and none where
/// the car is), the agent tries at most `dead_end_tries` actions before
/// the episode ends. Each try there is an experience from such a state;
/// consecutive ones belong to one dead end.
#[test]
fn a_dead_end_allows_as_many_tries_as_configured() {
    let task = load("domains/triangle-tireworld", "triangle_tireworld_vmin_1");
    let stuck = |e: &relplan_learn::experience::Experience| {
        let has = |l: &str| e.state.iter().any(|x| x == l);
        let at = e
            .state
            .iter()
            .find_map(|x| x.strip_prefix("vehicle-at("))
            .expect("the car is somewhere")
            .trim_end_matches(')')
            .to_string();
        !has("not-flattire") && !has("has-spare") && !has(&format!("spare-in({at})"))
    };
    let mut longest = Vec::new();
    for tries in [1usize, 3] {
        let cfg = Config {
            episodes: 12,
            dead_end_tries: tries,
            ..vmin_cfg(85.0)
        };
        let mut teacher = AutoTeacher::new(&task).unwrap();
        let r = rl::run_full(&task, &cfg, 0, &mut teacher).unwrap();
        let (mut run, mut most) = (0usize, 0usize);
        for e in &r.experiences {
            run = if stuck(e) { run + 1 } else { 0 };
            most = most.max(run);
        }
        assert!(
            most <= tries,
            "{most} tries in one dead end, {tries} allowed"
        );
        longest.push(most);
    }
    assert!(
        longest[1] > 1,
        "no dead end took more than one try: {longest:?}"
    );
}

/// V_min changes online: by the schedule, and by the teacher.
#[test]
fn v_min_follows_its_schedule_and_the_teacher() {
    struct Raising<'t>(AutoTeacher<'t>);
    impl rl::Teacher for Raising<'_> {
        fn demonstrate(
            &mut self,
            sim: &mut relplan_task::sim::Simulator,
            req: &rl::Request,
            rng: &mut relplan_task::sim::SimRng,
        ) -> rl::Answer {
            self.0.demonstrate(sim, req, rng)
        }
        fn confirm(
            &mut self,
            sim: &mut relplan_task::sim::Simulator,
            s: &[f64],
            a: usize,
            risk: f64,
            rng: &mut relplan_task::sim::SimRng,
        ) -> bool {
            self.0.confirm(sim, s, a, risk, rng)
        }
        fn vmin(&mut self, episode: usize, vmin: f64) -> Option<f64> {
            (episode == 4).then_some(vmin + 100.0)
        }
    }
    let task = load("domains/triangle-tireworld", "triangle_tireworld_vmin_1");
    let cfg = Config {
        episodes: 4,
        vmin: -50.0,
        vmin_at: vec![(2, 10.0), (3, 20.0)],
        ..vmin_cfg(0.0)
    };
    let mut teacher = Raising(AutoTeacher::new(&task).unwrap());
    let eps = rl::run(&task, &cfg, 0, &mut teacher).unwrap();
    let v: Vec<f64> = eps.iter().map(|e| e.vmin).collect();
    assert_eq!(v, vec![-50.0, 10.0, 20.0, 120.0]);
}

/// The terminal teacher reads actions by name or number, skips what it
/// cannot read, and answers confirmations and V_min prompts.
#[test]
fn the_terminal_teacher_reads_its_answers() {
    let task = load("domains/triangle-tireworld", "triangle_tireworld_1");
    let mut sim = relplan_task::sim::Simulator::new(&task);
    let mut rng = relplan_task::sim::rng(0);
    let input =
        "fly(l-1-1)\nmove-car(l-1-1, l-2-1)\n2\nmaybe\nunsafe\nsafe\nabc\n42.5\n\ndead-end\n";
    let mut out: Vec<u8> = Vec::new();
    {
        let mut t = rl::TerminalTeacher::new(&task, std::io::Cursor::new(input), &mut out).unwrap();
        let guidance = vec![relplan_learn::rl::excuse::Guidance::Obtain {
            literal: "-flat".into(),
        }];
        let req = rl::Request {
            state: &task.init,
            steps_left: 10,
            guidance: &guidance,
        };
        let by_name = t.demonstrate(&mut sim, &req, &mut rng);
        let a = task
            .actions
            .iter()
            .position(|a| a.name == "move-car(l-1-1, l-2-1)")
            .unwrap();
        assert_eq!(by_name, rl::Answer::Act(a));
        let by_number = t.demonstrate(&mut sim, &req, &mut rng);
        assert!(matches!(by_number, rl::Answer::Act(_)));
        assert!(!t.confirm(&mut sim, &task.init, a, 0.3, &mut rng));
        assert!(t.confirm(&mut sim, &task.init, a, 0.3, &mut rng));
        use rl::Teacher;
        assert_eq!(t.vmin(3, 1.0), Some(42.5));
        assert_eq!(t.vmin(4, 42.5), None);
        assert_eq!(t.demonstrate(&mut sim, &req, &mut rng), rl::Answer::DeadEnd);
        // The end of the input is a dead end, never a hang.
        assert_eq!(t.demonstrate(&mut sim, &req, &mut rng), rl::Answer::DeadEnd);
    }
    let shown = String::from_utf8(out).unwrap();
    assert!(
        shown.contains("agent: I don't know how to remove flat()"),
        "{shown}"
    );
    assert!(
        shown.contains("`fly(l-1-1)` is not one of the listed actions"),
        "{shown}"
    );
    assert!(
        shown.contains("`maybe`: answer `safe` or `unsafe`"),
        "{shown}"
    );
    assert!(shown.contains("30% risk of a dead end"), "{shown}");
    assert!(shown.contains("`abc` is not a number"), "{shown}");
}

/// The goal as literals, read off the goal marker's cpf: the faceplate on,
/// and fastened when the instance says it must be. Two faceplates make the
/// goal a disjunction (either one on), which is no set of literals.
#[test]
fn goal_literals_come_from_the_goal_marker() {
    use relplan_learn::rl::excuse;
    let lits = |task: &GroundTask| {
        let g = fluent(task, "goal-reward-received");
        excuse::goal_literals(task, g).unwrap().map(|mut v| {
            v.sort();
            v
        })
    };
    let det = load("domains/cranfield", "cranfield_det");
    assert_eq!(
        lits(&det),
        Some(vec![(
            fluent(&det, "faceplate-placed(front-faceplate)"),
            true
        )])
    );
    let fasten = load("domains/cranfield", "cranfield_fasten");
    let mut want = vec![
        (fluent(&fasten, "faceplate-placed(front-faceplate)"), true),
        (fluent(&fasten, "faceplate-fastened(front-faceplate)"), true),
    ];
    want.sort();
    assert_eq!(lits(&fasten), Some(want));
    let dir = std::env::temp_dir().join(format!("relplan-rl-goal-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let inst = dir.join("two.rddl");
    std::fs::write(
        &inst,
        "non-fluents nf_two { domain = cranfield; objects { peg : {p1}; separator : {s1}; \
         shaft : {h1}; pendulum : {d1}; faceplate : {f1, f2}; }; }\n\
         instance two { domain = cranfield; non-fluents = nf_two; max-nondef-actions = 1; \
         horizon = 30; discount = 1.0; }\n",
    )
    .unwrap();
    let two = relplan_task::load::load(
        &[root().join("domains/cranfield/domain.rddl"), inst],
        Some("two"),
    )
    .unwrap_or_else(|e| panic!("{}", e.message()));
    let _ = std::fs::remove_dir_all(&dir);
    assert_eq!(lits(&two), None);
}

/// Alg. 4 on the true Cranfield rules: when the excuse is the goal's own
/// fastening, the subgoal is the rest of the goal; when it is a peg that
/// must be upright, the faceplate's requirements stand in for the goal,
/// with that peg's own requirements (not yet in, and upright, which is
/// dropped: it is what the teacher is asked for) in place of the peg.
#[test]
fn subgoals_replace_what_depends_on_the_missing_literal() {
    use relplan_learn::rl::excuse;
    use relplan_plan::prada::RuleModel;
    let rules = rules("cranfield.rules");
    let task = load("domains/cranfield", "cranfield_fasten");
    let m = RuleModel::with_all_actions(&task, &rules).unwrap();
    let f = |n: &str| fluent(&task, n);
    let goal = vec![
        (f("faceplate-placed(front-faceplate)"), true),
        (f("faceplate-fastened(front-faceplate)"), true),
    ];
    let sub = excuse::subgoal(&m, &goal, goal[1]);
    assert_eq!(sub, vec![goal[0]]);

    let task = load("domains/cranfield", "cranfield_exp4_peg");
    let m = RuleModel::with_all_actions(&task, &rules).unwrap();
    let f = |n: &str| fluent(&task, n);
    let goal = vec![(f("faceplate-placed(front-faceplate)"), true)];
    let upright = (f("horizontal(round-peg1)"), false);
    let mut sub = excuse::subgoal(&m, &goal, upright);
    sub.sort();
    let mut want = vec![
        (f("faceplate-placed(front-faceplate)"), false),
        (f("peg-placed(square-peg1)"), true),
        (f("peg-placed(square-peg2)"), true),
        (f("peg-placed(round-peg1)"), false),
        (f("peg-placed(round-peg2)"), true),
        (f("separator-placed(separator1)"), true),
        (f("shaft-placed(shaft1)"), true),
        (f("pendulum-placed(pendulum1)"), true),
    ];
    want.sort();
    assert_eq!(sub, want);
    // Nothing depends on a literal no rule reads (every rule reads a
    // faceplate that is not fastened yet): the goal stays.
    let other = (f("faceplate-fastened(front-faceplate)"), true);
    assert_eq!(excuse::subgoal(&m, &goal, other), goal);
}

/// The automated teacher signals a dead end where the goal can no longer
/// be reached, even with legal actions left: on 3 blocks, b2 must end on
/// the table, and a destroyed table takes no more blocks. From the start
/// it shows an action instead.
#[test]
fn the_teacher_signals_a_dead_end_where_the_goal_is_lost() {
    use relplan_learn::rl::{Answer, Request, Teacher};
    let task = load(
        "domains/exploding-blocksworld",
        "exploding_blocksworld_3_s1",
    );
    let mut teacher = AutoTeacher::new(&task).unwrap();
    let mut sim = relplan_task::sim::Simulator::new(&task);
    let mut rng = relplan_task::sim::rng(1);
    fn ask(
        teacher: &mut AutoTeacher,
        sim: &mut relplan_task::sim::Simulator,
        s: &[f64],
        rng: &mut relplan_task::sim::SimRng,
    ) -> Answer {
        let req = Request {
            state: s,
            steps_left: 40,
            guidance: &[],
        };
        teacher.demonstrate(sim, &req, rng)
    }
    let start = ask(&mut teacher, &mut sim, &task.init, &mut rng);
    assert!(matches!(start, Answer::Act(_)), "{start:?}");
    let mut lost = task.init.clone();
    lost[fluent(&task, "table-destroyed")] = 1.0;
    let legal = relplan_learn::experience::legal_actions(&mut sim, &lost);
    assert!(legal.iter().any(|a| a.is_some()), "actions are still legal");
    let answer = ask(&mut teacher, &mut sim, &lost, &mut rng);
    assert!(matches!(answer, Answer::DeadEnd), "{answer:?}");
}
