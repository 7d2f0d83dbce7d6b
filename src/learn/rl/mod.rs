//! Learning by acting, with a teacher in the loop (thesis chapter 4,
//! algorithms.md §6): REX (E³ and R-MAX variants), REX-D (Alg. 1) and
//! V-MIN (Alg. 6–7), with planning excuses and guidance, rule alternatives
//! (Alg. 2–3) and dead-end avoidance (Alg. 5).
//!
//! Each step the agent relearns its model (Pasula's NDR rules) from what
//! it has seen, counts how well it knows each action in the current state
//! (the relational count k(s, a) of Eq. 4.1: the experiences of the rule
//! that covers (s, a); of the action's default rule when no single rule
//! does), and then:
//! - **REX (E³) and REX-D:** if some legal action is known fewer than ζ
//!   times, explores the least known one; otherwise plans with PRADA on the
//!   learned rules and the task's reward and does the plan's first action.
//!   With no plan, REX-D looks for an excuse, tries a rule alternative if
//!   one explains the data as well and gives a plan, and otherwise asks the
//!   teacher, with the excuse's guidance. REX, with no teacher, plans
//!   its exploration (E³): a plan toward the rules it does not know yet,
//!   R_max for each; a random legal action only when there is none
//!   either, and after `give_up` such steps in a row (if set) it takes
//!   the state for a dead end and ends the episode.
//! - **REX (R-MAX) and V-MIN:** plan with rules the agent does not know
//!   yet (fewer than ζ experiences) paying R_max, so that planning itself
//!   explores. V-MIN plans in T_vmin, the learned model plus a
//!   `TeacherRequest()` action worth V_min: every rule gets the
//!   precondition ¬finished() and the effect started(), and the request
//!   needs ¬started() and gives finished(). A plan of T_vmin is therefore
//!   either the request alone, worth V_min, or a plan of the learned model
//!   worth its own value, or doing nothing; the agent takes the best of the
//!   three (plan, then request, on ties), which is what planning in T_vmin
//!   picks, without building it.
//!
//! A planned action whose preconditions do not hold in the world fails:
//! nothing is done that step, and the agent records the attempt with what
//! happened, so that it learns the precondition.
//!
//! An episode starts from the instance's initial state and ends at the
//! goal (when `goal-reward-received` is or surely becomes true), at a dead
//! end (no legal action, after `dead_end_tries` more attempts; or the
//! teacher says so, or shows doing nothing where nothing changes; or REX
//! gives up, with `give_up`), or after `max_actions`.
//!
//! The parts: [`config`] (the algorithms as [`Capabilities`], which the
//! loop reads instead of their names), `agent` (what the agent has seen
//! and learned, its counts in `counts`), `planning`, `asking` (excuses,
//! rule alternatives, subgoals), `dead_ends`, and `episode`, the loop: at
//! each step the agent decides (explore, plan, ask, stop, dead end) and
//! then acts. [`vi`] is the learned rules as a model for the planner
//! crate's planners; [`teacher`] and [`excuse`] speak to the teacher.
//!
//! Invariants: a run is a function of (config, run index, the teacher's
//! answers); the agent sees only its experiences, the task's reward and
//! the teacher's answers, never the true dynamics.

mod agent;
mod asking;
pub mod config;
mod counts;
mod dead_ends;
mod episode;
pub mod excuse;
mod planning;
pub mod teacher;
pub mod thesis;
pub mod vi;

pub use agent::Vocab;
pub use config::*;
pub use episode::{run, run_changing, run_full, RunResult};
pub use teacher::{Answer, AutoTeacher, Request, Teacher, TerminalTeacher};

use agent::Agent;
use counts::*;
#[cfg(test)]
use planning::deferred;

use crate::experience::{self, Codec, Experience};
use excuse::{Guidance, Lit};
use rand::RngExt;
use relplan_front::ndr::semantics::{covering, parts, NState, Part};
use relplan_front::ndr::RuleFile;
use relplan_plan::prada::{BeliefModel, RuleModel};
use relplan_task::ground::GroundTask;
use relplan_task::sim::{SimRng, Simulator};
use std::collections::BTreeMap;

#[cfg(test)]
mod tests {
    use super::*;

    /// A Triangle Tireworld instance of the bundled domain.
    fn tireworld(instance: &str) -> GroundTask {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        relplan_task::load::load(&[root.join("domains/triangle-tireworld")], Some(instance))
            .unwrap_or_else(|e| panic!("{}", e.message()))
    }

    /// Rules from their text, parsed and checked.
    fn rules_from(text: &str) -> relplan_front::ndr::RuleFile {
        let mut diags = relplan_front::diag::Diagnostics::new();
        let f = relplan_front::ndr::parse_file(relplan_front::source::FileId(0), text, &mut diags);
        relplan_front::ndr::check::check(&f, &mut diags);
        assert!(!diags.has_errors(), "{:?}", diags.items);
        f
    }

    /// A refusal is learned at once: the agent relearns, and the rule it
    /// learns says the action does nothing there, known after the one
    /// refusal, also for the action's other arguments in that state.
    /// Without the relearn, the default rule (no change even odds) would
    /// cover the refusal once, and load-tire(l-1-2) would be unknown.
    #[test]
    fn a_refusal_is_learned_before_the_agent_acts_again() {
        let task = tireworld("triangle_tireworld_vmin_1");
        let cfg = Config {
            algo: Algo::VMin,
            zeta: 3,
            ..Default::default()
        };
        let mut agent = Agent::new(&task, &cfg).unwrap();
        let mut sim = Simulator::new(&task);
        let mut rng = relplan_task::sim::rng(1);
        let act = |name: &str| task.actions.iter().position(|a| a.name == name).unwrap();
        // A move that works, then a load where no spare lies (refused).
        let s = task.init.clone();
        let mut v = task.noop();
        v[act("move-car(l-1-1, l-1-2)")] = 1.0;
        let x = agent.v.codec.step(&mut sim, &s, &v, &mut rng).unwrap();
        agent.exps.push(x);
        agent.relearn().unwrap();
        let s = sim.next.clone();
        let legal: Vec<usize> = experience::legal_actions(&mut sim, &s)
            .into_iter()
            .flatten()
            .collect();
        let load = act("load-tire(l-1-2)");
        assert!(!legal.contains(&load));
        let mut x = agent
            .v
            .codec
            .step(&mut sim, &s, &task.noop(), &mut rng)
            .unwrap();
        x.action = task.actions[load].name.clone();
        x.refused = true;
        agent.refuse(&s, load);
        agent.exps.push(x);
        agent.relearn().unwrap();
        assert_eq!(agent.learned_on, 2, "relearned on the refusal");
        let ns = nstate(&agent.v.codec.literals(&s));
        assert!(agent.k(&ns, load) >= 3, "k = {}", agent.k(&ns, load));
        assert_eq!(agent.refused_at(&s), vec![load]);
        assert!(agent.refused_at(&task.init).is_empty());
        let other = act("load-tire(l-1-1)");
        assert!(agent.k(&ns, other) >= 3, "k = {}", agent.k(&ns, other));
    }

    /// E³'s planned exploration. The agent believes every move flattens
    /// the tire and changing it does nothing (both known), so the goal, two
    /// moves away, is out of reach: no plan. It has never loaded a spare,
    /// so that rule is unknown, and a spare lies one move away at l-2-1 (none
    /// at l-1-2): the exploration plan drives there and loads it. Where
    /// the agent is, every action is known (the default rule too).
    #[test]
    fn rex_plans_its_way_to_a_rule_it_does_not_know() {
        let task = tireworld("triangle_tireworld_1");
        let cfg = Config {
            algo: Algo::Rex,
            horizon: 6,
            ..Default::default()
        };
        let mut agent = Agent::new(&task, &cfg).unwrap();
        let rules = rules_from(
            "ACTION:\n  default()\nCONTEXT:\n  --\nOUTCOMES:\n  1.0 <no-change>\n\n\
             ACTION:\n  move-car(X Y)\nCONTEXT:\n  vehicle-at(X) ROAD(X Y) not-flattire()\nOUTCOMES:\n  1.0 -vehicle-at(X) vehicle-at(Y) -not-flattire()\n\n\
             ACTION:\n  load-tire(X)\nCONTEXT:\n  vehicle-at(X) spare-in(X)\nOUTCOMES:\n  1.0 -spare-in(X) has-spare()\n\n\
             ACTION:\n  change-tire()\nCONTEXT:\n  --\nOUTCOMES:\n  1.0 <no-change>\n",
        );
        let start: Vec<String> = agent.v.codec.literals(&task.init);
        let x = |action: &str, next: Option<Vec<String>>| Experience {
            state: start.clone(),
            action: action.into(),
            next: next.unwrap_or_else(|| start.clone()),
            reward: Some(-1.0),
            refused: false,
        };
        let mut moved = start.clone();
        moved.retain(|l| l != "vehicle-at(l-1-1)" && l != "not-flattire");
        moved.push("vehicle-at(l-1-2)".into());
        for _ in 0..2 {
            agent
                .exps
                .push(x("move-car(l-1-1, l-1-2)", Some(moved.clone())));
            agent.exps.push(x("change-tire", None));
            // No road, no spare: the default rule, where the agent is.
            agent.exps.push(x("move-car(l-1-1, l-1-3)", None));
            agent.exps.push(x("load-tire(l-1-1)", None));
        }
        agent.counted = agent.exps.len();
        agent.set_rules(rules);
        let act = |name: &str| task.actions.iter().position(|a| a.name == name).unwrap();
        let ns = nstate(&agent.v.codec.literals(&task.init));
        for a in 0..task.actions.len() {
            assert!(
                agent.k(&ns, a) >= 2,
                "{} known {}",
                task.actions[a].name,
                agent.k(&ns, a)
            );
        }
        let mut rng = relplan_task::sim::rng(1);
        let b = agent.model().unwrap().belief_of(&task.init);
        let (plan, _, _) = agent.plan(&b, 40, &[], &mut rng).unwrap();
        assert!(plan.is_empty(), "a plan to the goal: {plan:?}");
        let (plan, value) = agent.exploration_plan(&b, 40, &mut rng).unwrap();
        let names: Vec<&str> = plan
            .iter()
            .map(|&a| task.actions[a].name.as_str())
            .collect();
        // Value iteration gives the first step of its policy.
        assert_eq!(
            plan.first(),
            Some(&act("move-car(l-1-1, l-2-1)")),
            "{names:?}"
        );
        // R_max one step on; every step away from the goal costs 1, the
        // horizon's 6 and one of doing nothing after it (γ = 1).
        assert!((value - (cfg.rmax - 7.0)).abs() < 1e-6, "{value}");
        // The bonus is gone again: still no plan to the goal.
        assert!(!agent.optimistic);
        let (plan, _, _) = agent.plan(&b, 40, &[], &mut rng).unwrap();
        assert!(plan.is_empty(), "{plan:?}");
    }

    /// A refused experience counts ζ times toward a rule that says the
    /// action does nothing, once otherwise.
    #[test]
    fn a_refusal_settles_a_rule_that_does_nothing() {
        let rules = rules_from(
            "ACTION:\n  load-tire(X)\nCONTEXT:\n  vehicle-at(X) spare-in(X)\nOUTCOMES:\n  1.0 -spare-in(X) has-spare()\n\n\
             ACTION:\n  load-tire(X)\nCONTEXT:\n  -spare-in(X)\nOUTCOMES:\n  1.0 <no-change>\n",
        );
        let nothing = (0..rules.rules.len())
            .find(|&i| does_nothing(&rules.rules[i]))
            .unwrap();
        let changes = (0..rules.rules.len())
            .find(|&i| !does_nothing(&rules.rules[i]) && !rules.rules[i].context.is_empty())
            .unwrap();
        let x = |state: &[&str], refused: bool| Experience {
            state: state.iter().map(|s| s.to_string()).collect(),
            action: "load-tire(l-1-1)".into(),
            next: state.iter().map(|s| s.to_string()).collect(),
            reward: None,
            refused,
        };
        let objects = vec!["l-1-1".to_string()];
        // A refusal where the rule says nothing happens: known at once.
        let c = Counts::new(&rules, &[x(&["vehicle-at(l-1-1)"], true)], &objects, 3);
        assert_eq!(c.per_rule.get(&nothing), Some(&3));
        // The same experience, not refused: once.
        let c = Counts::new(&rules, &[x(&["vehicle-at(l-1-1)"], false)], &objects, 3);
        assert_eq!(c.per_rule.get(&nothing), Some(&1));
        // A refusal where the rule says the action changes something: once
        // (the rule is wrong there; it stays to be learned).
        let c = Counts::new(
            &rules,
            &[x(&["vehicle-at(l-1-1)", "spare-in(l-1-1)"], true)],
            &objects,
            3,
        );
        assert_eq!(c.per_rule.get(&changes), Some(&1));
    }

    /// Where the agent is, a default part (no learned rule covers the
    /// step, or an object's) counts as what it has seen of it; away from
    /// it, only the parts learned rules give count.
    #[test]
    fn away_from_the_agent_only_learned_rules_count() {
        let mut c = Counts::default();
        c.per_rule.insert(1, 5);
        c.per_rule.insert(2, 2);
        c.each_default_per_action.insert("carry".into(), 1);
        let own_and_each = [Part::Rule(1), Part::EachDefault];
        assert_eq!(c.get(&own_and_each, "carry"), 1);
        assert_eq!(c.get_rules(&own_and_each, "carry"), 5);
        assert_eq!(c.get(&[Part::Rule(1), Part::Rule(2)], "carry"), 2);
        assert_eq!(c.get_rules(&[Part::Rule(1), Part::Rule(2)], "carry"), 2);
        assert_eq!(c.get(&[Part::Default], "carry"), 0);
        assert_eq!(c.get_rules(&[Part::Default], "carry"), usize::MAX);
    }

    /// Waiting that is worth more than never acting defers a plan (V-MIN
    /// then acts, if acting too beats never acting); waiting worth no more
    /// than never acting (a dead end) does not, nor does acting worth no
    /// more than never acting.
    #[test]
    fn waiting_that_only_defers_a_plan_is_not_a_stop() {
        let c = |first, value, acting, idle| vi::Choice {
            first,
            value,
            nothing: value,
            acting,
            idle,
        };
        assert_eq!(deferred(&c(None, 2.5, Some((3, 2.5)), 0.0)), Some((3, 2.5)));
        // Waiting to carry worth more than carrying now (table clearing's
        // break past the horizon): carry now.
        assert_eq!(
            deferred(&c(None, 2.521, Some((3, 2.514)), 0.0)),
            Some((3, 2.514))
        );
        assert_eq!(deferred(&c(None, 2.5, Some((3, -1.0)), 0.0)), None);
        assert_eq!(deferred(&c(None, -15.0, Some((3, -15.0)), -15.0)), None);
        assert_eq!(deferred(&c(Some(1), 2.5, Some((1, 2.5)), 0.0)), None);
        assert_eq!(deferred(&c(None, 2.5, None, 0.0)), None);
    }
}
