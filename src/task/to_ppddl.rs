//! A grounded RDDL task to PPDDL, in the manner of rddlsim's translator
//! (`../shared/corpus/ppddl/rddlsim-translations` shows its output): one
//! predicate per ground state fluent (`running__c1`), one PPDDL action per
//! legal set of at most max-nondef-actions RDDL actions (`noop` for the
//! empty set, `a__x___b__y` for two), and every cpf written per action as
//! `(when <parent values> (probabilistic p (f) 1-p (not (f))))` over the
//! rows of its parents' values. Next-state fluents are independent given
//! the state and the action (no interm fluents), so the blocks of one
//! action are independent, as PPDDL reads them.
//!
//! What PPDDL cannot say is refused, with the reason: non-boolean fluents,
//! interm or observation fluents, cpfs that read next values or sample
//! anything but a Bernoulli at a leaf, rewards that are random or read
//! next values, cpfs with too many parents to tabulate.
//! Probabilities and rewards are written as short decimals (six places):
//! mdpsim reads numbers as fractions of 32-bit integers and rejects
//! 0.050000000000000044.

use crate::ground::{GroundTask, Op};
use crate::sim::Simulator;
use std::fmt::Write as _;

/// Most parents a cpf, reward term or constraint may have (rows are
/// written out, 2^parents of them).
pub const MAX_PARENTS: usize = 16;
/// Most PPDDL actions (legal action sets) written.
pub const MAX_ACTIONS: usize = 4096;

fn name_of(f: &crate::ground::Fluent) -> String {
    // rddlsim's spelling: `-` becomes `_`, arguments follow `__`.
    let mut s = f.fluent.replace('-', "_");
    if !f.args.is_empty() {
        s.push_str("__");
        let args: Vec<String> = f
            .args
            .iter()
            .map(|a| a.trim_start_matches('@').replace('-', "_"))
            .collect();
        s.push_str(&args.join("_"));
    }
    s
}

/// A number with at most six decimals, trailing zeros dropped.
pub fn short(x: f64) -> String {
    let mut s = format!("{:.6}", x);
    if s.contains('.') {
        while s.ends_with('0') {
            s.pop();
        }
        if s.ends_with('.') {
            s.pop();
        }
    }
    if s == "-0" {
        s = "0".into();
    }
    s
}

/// A probability in millionths, so that p and 1 - p are written exactly.
fn micro(p: f64) -> i64 {
    (p.clamp(0.0, 1.0) * 1e6).round() as i64
}

fn micro_text(m: i64) -> String {
    short(m as f64 / 1e6)
}

/// The state parents of codes once the actions are fixed.
/// What a grounded task has that PPDDL cannot express.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum Unsupported {
    #[error("it has non-boolean state or action fluents; PPDDL has only boolean predicates")]
    NotBoolean,
    #[error("it has interm fluents, which PPDDL cannot express")]
    Interms,
    #[error("it is a POMDP (observation fluents); PPDDL is fully observable")]
    Pomdp,
    #[error("a cpf samples something other than a Bernoulli at a leaf, or reads next values")]
    NotLeafBernoulli,
    #[error("the reward is random; PPDDL rewards are fixed per action and state")]
    RandomReward,
    #[error("a cpf or the reward reads next-state values, which PPDDL cannot express")]
    ReadsNext,
    /// Code that cannot be evaluated on a row of its parents' values
    /// (which code: a cpf, a constraint or a reward term).
    #[error("{0} cannot be evaluated")]
    Unevaluable(&'static str),
    #[error("a cpf, reward term or constraint depends on {0} state fluents (at most {MAX_PARENTS} can be written out as PPDDL conditions)")]
    TooManyParents(usize),
    #[error("its {actions} actions with max-nondef-actions = {max} make more than {MAX_ACTIONS} action sets, each of which would be a PPDDL action")]
    TooManyActionSets { actions: usize, max: usize },
}

fn state_parents(codes: &[&crate::ground::Code]) -> Result<Vec<usize>, Unsupported> {
    let mut out = Vec::new();
    for c in codes {
        for r in c.refs() {
            match r {
                Op::State(i) => {
                    if !out.contains(&(i as usize)) {
                        out.push(i as usize);
                    }
                }
                Op::Action(_) => {}
                Op::Interm(_) => return Err(Unsupported::Interms),
                Op::Next(_) => return Err(Unsupported::ReadsNext),
                _ => {}
            }
        }
    }
    out.sort();
    if out.len() > MAX_PARENTS {
        return Err(Unsupported::TooManyParents(out.len()));
    }
    Ok(out)
}

fn conj(task: &GroundTask, parents: &[usize], row: usize) -> String {
    let lits: Vec<String> = parents
        .iter()
        .enumerate()
        .map(|(b, &i)| {
            let n = name_of(&task.state[i]);
            if (row >> b) & 1 == 1 {
                format!("({n})")
            } else {
                format!("(not ({n}))")
            }
        })
        .collect();
    match lits.len() {
        0 => "(and)".into(),
        1 => lits[0].clone(),
        _ => format!("(and {})", lits.join(" ")),
    }
}

/// The legal sets of at most `max` actions (noop first), as index lists:
/// those that some state allows is not decided here; each gets the
/// precondition the constraints give it.
fn action_sets(n: usize, max: usize) -> Result<Vec<Vec<usize>>, Unsupported> {
    let mut out: Vec<Vec<usize>> = vec![Vec::new()];
    let mut frontier: Vec<Vec<usize>> = vec![Vec::new()];
    for _ in 0..max.min(n) {
        let mut next = Vec::new();
        for s in &frontier {
            let start = s.last().map(|&x| x + 1).unwrap_or(0);
            for a in start..n {
                let mut t = s.clone();
                t.push(a);
                next.push(t);
            }
        }
        out.extend(next.iter().cloned());
        if out.len() > MAX_ACTIONS {
            return Err(Unsupported::TooManyActionSets { actions: n, max });
        }
        frontier = next;
    }
    Ok(out)
}

/// Translates a grounded task, or says why PPDDL cannot express it.
pub fn translate(task: &GroundTask) -> Result<String, Unsupported> {
    if !task.is_boolean() {
        return Err(Unsupported::NotBoolean);
    }
    if !task.interms.is_empty() {
        return Err(Unsupported::Interms);
    }
    if !task.observs.is_empty() {
        return Err(Unsupported::Pomdp);
    }
    if !crate::sim::exact_form(task) {
        return Err(Unsupported::NotLeafBernoulli);
    }
    if task.reward.iter().any(|c| c.is_random()) {
        return Err(Unsupported::RandomReward);
    }
    let max = task
        .max_nondef_actions
        .map(|m| m as usize)
        .unwrap_or(task.actions.len());
    let sets = action_sets(task.actions.len(), max)?;
    let mut sim = Simulator::new(task);
    let next_parents: Vec<Vec<usize>> = task
        .next_cpfs
        .iter()
        .map(|c| state_parents(&[c]))
        .collect::<Result<_, _>>()?;
    let reward_parents: Vec<Vec<usize>> = task
        .reward
        .iter()
        .map(|c| state_parents(&[c]))
        .collect::<Result<_, _>>()?;
    let pre_parents: Vec<Vec<usize>> = task
        .preconditions
        .iter()
        .map(|c| state_parents(&[&c.code]))
        .collect::<Result<_, _>>()?;
    let domain = task.domain.clone();
    let mut d = String::new();
    let _ = writeln!(
        d,
        ";; Translated by relplan from RDDL instance `{}` of domain `{}`.",
        task.instance, task.domain
    );
    let _ = writeln!(d, "(define (domain {domain})");
    let _ = writeln!(d, "  (:requirements :adl :probabilistic-effects :rewards)");
    let _ = writeln!(d, "  (:predicates");
    for f in &task.state {
        let _ = writeln!(d, "    ({})", name_of(f));
    }
    let _ = writeln!(d, "  )");
    let noop: Vec<f64> = task.actions.iter().map(|a| a.default).collect();
    let mut state = task.init.clone();
    for set in &sets {
        let mut acts = noop.clone();
        for &a in set {
            acts[a] = 1.0;
        }
        let name = if set.is_empty() {
            "noop".to_string()
        } else {
            set.iter()
                .map(|&a| name_of(&task.actions[a]))
                .collect::<Vec<_>>()
                .join("___")
        };
        // Precondition: the rows of each constraint's parents where it fails.
        let mut fails = Vec::new();
        let mut never = false;
        for (c, ps) in task.preconditions.iter().zip(&pre_parents) {
            for row in 0..(1usize << ps.len()) {
                for (b, &i) in ps.iter().enumerate() {
                    state[i] = ((row >> b) & 1) as f64;
                }
                let v = sim
                    .probability(&c.code.ops, &state, &acts)
                    .ok_or(Unsupported::Unevaluable("a constraint"))?;
                if v == 0.0 {
                    if ps.is_empty() {
                        never = true;
                    }
                    fails.push(conj(task, ps, row));
                }
            }
        }
        if never {
            // Illegal in every state: rddlsim's enumeration leaves it out too.
            continue;
        }
        let _ = writeln!(d, "  (:action {name}");
        if !fails.is_empty() {
            fails.sort();
            fails.dedup();
            let _ = writeln!(
                d,
                "    :precondition (and {})",
                fails
                    .iter()
                    .map(|f| format!("(not {f})"))
                    .collect::<Vec<_>>()
                    .join(" ")
            );
        }
        let _ = writeln!(d, "    :effect (and");
        for (i, (c, ps)) in task.next_cpfs.iter().zip(&next_parents).enumerate() {
            let f = name_of(&task.state[i]);
            for row in 0..(1usize << ps.len()) {
                for (b, &j) in ps.iter().enumerate() {
                    state[j] = ((row >> b) & 1) as f64;
                }
                let p = sim
                    .probability(&c.ops, &state, &acts)
                    .ok_or(Unsupported::Unevaluable("a cpf"))?;
                let pm = micro(p);
                let own = ps.iter().position(|&j| j == i).map(|b| (row >> b) & 1 == 1);
                let eff = match (own, pm) {
                    (Some(true), 1_000_000) | (Some(false), 0) => continue,
                    (Some(true), _) => {
                        format!("(probabilistic {} (not ({f})))", micro_text(1_000_000 - pm))
                    }
                    (Some(false), 1_000_000) | (None, 1_000_000) => format!("({f})"),
                    (Some(false), _) => format!("(probabilistic {} ({f}))", micro_text(pm)),
                    (None, 0) => format!("(not ({f}))"),
                    (None, _) => format!(
                        "(probabilistic {} ({f}) {} (not ({f})))",
                        micro_text(pm),
                        micro_text(1_000_000 - pm)
                    ),
                };
                if ps.is_empty() {
                    let _ = writeln!(d, "      {eff}");
                } else {
                    let _ = writeln!(d, "      (when {} {eff})", conj(task, ps, row));
                }
            }
        }
        for (c, ps) in task.reward.iter().zip(&reward_parents) {
            for row in 0..(1usize << ps.len()) {
                for (b, &j) in ps.iter().enumerate() {
                    state[j] = ((row >> b) & 1) as f64;
                }
                let r = sim
                    .probability(&c.ops, &state, &acts)
                    .ok_or(Unsupported::Unevaluable("a reward term"))?;
                let text = short(r.abs());
                if text == "0" {
                    continue;
                }
                let eff = if r > 0.0 {
                    format!("(increase (reward) {text})")
                } else {
                    format!("(decrease (reward) {text})")
                };
                if ps.is_empty() {
                    let _ = writeln!(d, "      {eff}");
                } else {
                    let _ = writeln!(d, "      (when {} {eff})", conj(task, ps, row));
                }
            }
        }
        let _ = writeln!(d, "    ))");
    }
    let _ = writeln!(d, ")");
    let _ = writeln!(d);
    let _ = writeln!(d, "(define (problem {})", task.instance);
    let _ = writeln!(d, "  (:domain {domain})");
    let _ = writeln!(d, "  (:init");
    for (f, v) in task.state.iter().zip(&task.init) {
        if *v != 0.0 {
            let _ = writeln!(d, "    ({})", name_of(f));
        }
    }
    let _ = writeln!(d, "  )");
    let _ = writeln!(d, "  (:metric maximize (reward))");
    if let Some(h) = task.horizon {
        let _ = writeln!(d, "  ;; (:horizon {h})");
    }
    let _ = writeln!(d, "  ;; (:discount {})", task.discount);
    let _ = writeln!(d, ")");
    Ok(d)
}
