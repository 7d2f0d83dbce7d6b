//! Experiences (s, a, s′): what the learners learn from. On disk they are
//! JSON lines, one experience per line:
//!
//! ```json
//! {"state":["dirty(area1)","small(area1)"],"action":"wipe(area1)","next":["small(area1)"]}
//! ```
//!
//! `state` and `next` list the ground literals that hold (closed world:
//! every other boolean fluent is false), written as the task's fluent
//! names: the state fluents, then the instance's boolean non-fluents (the
//! relations a relational learner reads, such as `near(a1, a2)`); `action` is one ground action, or `noop`. An optional
//! `reward` keeps the step's reward.
//!
//! Recording draws them from the simulator, either along the runs of a
//! policy or as the thesis's random experiences (§5.3.2): states drawn from
//! random walks, and in at least half of the experiences an action that can
//! change the state there.

use rand::RngExt;
use relplan_task::ground::GroundTask;
use relplan_task::sim::policy::Policy;
use relplan_task::sim::{rng, SimRng, Simulator};
use serde::{Deserialize, Serialize};
use std::path::Path;

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Experience {
    pub state: Vec<String>,
    pub action: String,
    pub next: Vec<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reward: Option<f64>,
    /// The world refused the action: its preconditions did not hold, so
    /// nothing was done (`next` is `state`), and would not be in this
    /// state however often it were tried.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub refused: bool,
}

#[derive(Debug, thiserror::Error)]
pub enum ExperienceError {
    #[error("{file}:{line}:{col}: error: {message}\n  help: {help}")]
    Parse {
        file: String,
        line: usize,
        col: usize,
        message: String,
        help: String,
    },
    #[error("{0}: {1}")]
    Io(String, std::io::Error),
    #[error("{0}")]
    Task(String),
}

/// A literal's predicate and arguments: `near(area1, area2)` ->
/// (`near`, [`area1`, `area2`]); `p(a b)` and `p` too.
pub fn split_literal(text: &str) -> (&str, Vec<&str>) {
    let (p, rest) = text.split_once('(').unwrap_or((text, ")"));
    let args = rest
        .trim_end_matches(')')
        .split(|c: char| c == ',' || c.is_whitespace())
        .filter(|s| !s.is_empty())
        .collect();
    (p.trim(), args)
}

/// The name of the noop action in experiences.
pub const NOOP: &str = "noop";

/// [`split_literal`], owned: the form of the NDR semantics' ground atoms.
pub fn literal_atom(text: &str) -> (String, Vec<String>) {
    let (p, args) = split_literal(text);
    (p.to_string(), args.into_iter().map(String::from).collect())
}

/// Reads experiences; a bad line is reported with its position and what a
/// line must look like. Blank lines and lines starting with `#` are
/// skipped.
pub fn read(path: &Path) -> Result<Vec<Experience>, ExperienceError> {
    let text =
        std::fs::read(path).map_err(|e| ExperienceError::Io(path.display().to_string(), e))?;
    parse(&path.display().to_string(), &String::from_utf8_lossy(&text))
}

pub fn parse(file: &str, text: &str) -> Result<Vec<Experience>, ExperienceError> {
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let t = line.trim();
        if t.is_empty() || t.starts_with('#') {
            continue;
        }
        match serde_json::from_str::<Experience>(t) {
            Ok(e) => out.push(e),
            Err(e) => {
                let lead = line.len() - line.trim_start().len();
                return Err(ExperienceError::Parse {
                    file: file.to_string(),
                    line: i + 1,
                    col: lead + e.column().max(1),
                    message: format!("not an experience: {e}"),
                    help: "each line is one JSON object: {\"state\": [literals that hold], \"action\": \"a(x)\" or \"noop\", \"next\": [literals]}".into(),
                });
            }
        }
    }
    Ok(out)
}

/// Writes experiences as JSON lines, to a temporary file renamed into
/// place, so a reader never sees half a file.
pub fn write(path: &Path, exps: &[Experience]) -> Result<(), ExperienceError> {
    let mut text = String::new();
    for e in exps {
        text.push_str(&serde_json::to_string(e).expect("experiences serialize"));
        text.push('\n');
    }
    let tmp = path.with_extension("jsonl.tmp");
    let io = |e| ExperienceError::Io(path.display().to_string(), e);
    std::fs::write(&tmp, text).map_err(io)?;
    std::fs::rename(&tmp, path).map_err(io)
}

/// Between a task's state vectors and literal lists.
pub struct Codec<'t> {
    pub task: &'t GroundTask,
    index: std::collections::HashMap<&'t str, usize>,
    actions: std::collections::HashMap<&'t str, usize>,
    /// The instance's true boolean non-fluents: part of every state's
    /// literals (a relational learner needs them, e.g. `near(a1, a2)`),
    /// and skipped when a literal list becomes a state vector.
    statics: Vec<String>,
    static_set: std::collections::HashSet<String>,
}

impl<'t> Codec<'t> {
    /// For tasks whose state fluents and actions are boolean.
    pub fn new(task: &'t GroundTask) -> Result<Codec<'t>, ExperienceError> {
        let statics: Vec<String> = task
            .non_fluents
            .iter()
            .filter(|n| n.fluent.range == relplan_task::ground::Range::Bool && n.value != 0.0)
            .map(|n| n.fluent.name.clone())
            .collect();
        if !task.is_boolean() {
            return Err(ExperienceError::Task(
                "experiences are lists of literals: the task must have boolean state fluents and actions".into(),
            ));
        }
        Ok(Codec {
            task,
            index: task
                .state
                .iter()
                .enumerate()
                .map(|(i, f)| (f.name.as_str(), i))
                .collect(),
            actions: task
                .actions
                .iter()
                .enumerate()
                .map(|(i, f)| (f.name.as_str(), i))
                .collect(),
            static_set: statics.iter().cloned().collect(),
            statics,
        })
    }

    /// The literals that hold: the true state fluents, then the true
    /// boolean non-fluents.
    pub fn literals(&self, state: &[f64]) -> Vec<String> {
        let mut out: Vec<String> = self
            .task
            .state
            .iter()
            .zip(state)
            .filter(|(_, &v)| v != 0.0)
            .map(|(f, _)| f.name.clone())
            .collect();
        out.extend(self.statics.iter().cloned());
        out
    }

    pub fn state(&self, lits: &[String]) -> Result<Vec<f64>, ExperienceError> {
        let mut s = vec![0.0; self.task.state.len()];
        for l in lits {
            if self.static_set.contains(l) {
                continue;
            }
            let i = self.index.get(l.as_str()).ok_or_else(|| {
                ExperienceError::Task(format!(
                    "`{l}` is not a state fluent of {}",
                    self.task.instance
                ))
            })?;
            s[*i] = 1.0;
        }
        Ok(s)
    }

    /// The action vector of an action name (`noop`: every action at its default).
    pub fn action(&self, name: &str) -> Result<Vec<f64>, ExperienceError> {
        let mut a = self.task.noop();
        if name != NOOP {
            let i = self.actions.get(name).ok_or_else(|| {
                ExperienceError::Task(format!(
                    "`{name}` is not an action of {}",
                    self.task.instance
                ))
            })?;
            a[*i] = 1.0;
        }
        Ok(a)
    }

    /// One simulated step from `s`, as an experience.
    pub fn step(
        &self,
        sim: &mut Simulator,
        s: &[f64],
        actions: &[f64],
        rng: &mut SimRng,
    ) -> Result<Experience, ExperienceError> {
        let reward = sim
            .step(s, actions, rng)
            .map_err(|e| ExperienceError::Task(e.to_string()))?;
        Ok(Experience {
            state: self.literals(s),
            action: self.action_name(actions),
            next: self.literals(&sim.next),
            reward: Some(reward),
            refused: false,
        })
    }

    pub fn action_name(&self, actions: &[f64]) -> String {
        let on: Vec<&str> = self
            .task
            .actions
            .iter()
            .zip(actions)
            .filter(|(f, &v)| v != f.default)
            .map(|(f, _)| f.name.as_str())
            .collect();
        match on.as_slice() {
            [] => NOOP.to_string(),
            [one] => one.to_string(),
            many => many.join(" "),
        }
    }
}

/// Experiences along runs of `policy` from the initial state (each round
/// as long as the horizon), until there are `steps` of them.
pub fn record_policy(
    task: &GroundTask,
    policy: &mut dyn Policy,
    steps: usize,
    seed: u64,
    on_step: &mut dyn FnMut(),
) -> Result<Vec<Experience>, ExperienceError> {
    let codec = Codec::new(task)?;
    let mut sim = Simulator::new(task);
    let horizon = task.horizon.unwrap_or(100).max(1);
    let mut out = Vec::with_capacity(steps);
    let mut round = 0u64;
    let mut acts = task.noop();
    // Ctrl-C (relplan_task::interrupt): what was recorded is the result.
    while out.len() < steps && !relplan_task::interrupt::stop_here() {
        let mut world = rng(seed
            .wrapping_mul(0x9E37_79B9_7F4A_7C15)
            .wrapping_add(2 * round));
        let mut prng = rng(seed
            .wrapping_mul(0x9E37_79B9_7F4A_7C15)
            .wrapping_add(2 * round + 1));
        policy.begin_round();
        let mut s = task.init.clone();
        for t in 0..horizon {
            if out.len() >= steps {
                break;
            }
            policy.act(&mut sim, &s, horizon - t, &mut prng, &mut acts);
            out.push(codec.step(&mut sim, &s, &acts, &mut world)?);
            on_step();
            s.copy_from_slice(&sim.next);
        }
        round += 1;
    }
    Ok(out)
}

/// Doing nothing (`None`) and every single action that is legal in `s`.
pub fn legal_actions(sim: &mut Simulator, s: &[f64]) -> Vec<Option<usize>> {
    let task = sim.task;
    let mut out = vec![None];
    for i in 0..task.actions.len() {
        let mut a = task.noop();
        a[i] = 1.0;
        if sim.check_actions(s, &a).is_ok() {
            out.push(Some(i));
        }
    }
    out
}

/// The legal actions of `legal` that can change `s` (some outcome differs
/// from it; a step too big to enumerate counts as changing).
fn changing_actions(sim: &mut Simulator, s: &[f64], legal: &[Option<usize>]) -> Vec<Option<usize>> {
    let task = sim.task;
    legal
        .iter()
        .copied()
        .filter(|&a| {
            let mut v = task.noop();
            if let Some(i) = a {
                v[i] = 1.0;
            }
            sim.outcomes(s, &v, 4096)
                .is_none_or(|os| os.iter().any(|o| o.next != s))
        })
        .collect()
}

/// The thesis's random experiences (§5.3.2): a state drawn from a random
/// walk of random length from the initial state (so it is a valid state of
/// the domain; the walk stops before a state where nothing can change),
/// then an action: in half of the experiences (or more) one that can change
/// that state (some outcome differs from it), otherwise any legal action;
/// the next state is sampled.
pub fn record_random(
    task: &GroundTask,
    steps: usize,
    seed: u64,
    on_step: &mut dyn FnMut(),
) -> Result<Vec<Experience>, ExperienceError> {
    let codec = Codec::new(task)?;
    let mut sim = Simulator::new(task);
    let mut r: SimRng = rng(seed);
    let horizon = task.horizon.unwrap_or(100).max(1);
    let mut out = Vec::with_capacity(steps);
    let act = |i: Option<usize>| {
        let mut a = task.noop();
        if let Some(i) = i {
            a[i] = 1.0;
        }
        a
    };
    let mut tries = 0;
    while out.len() < steps && !relplan_task::interrupt::stop_here() {
        // Whether this experience must change the state (half of them).
        let want_change = r.random_bool(0.5);
        // A state: a random walk of 0..horizon steps.
        // The walk stops early rather than enter a state where nothing can
        // change (a dead end or the goal): random walks fall into those
        // far more often than the states a learner needs to see.
        let len = r.random_range(0..horizon);
        let mut s = task.init.clone();
        let mut legal = legal_actions(&mut sim, &s);
        let mut changing = changing_actions(&mut sim, &s, &legal);
        for _ in 0..len {
            let a = legal[r.random_range(0..legal.len() as u64) as usize];
            sim.step(&s, &act(a), &mut r)
                .map_err(|e| ExperienceError::Task(e.to_string()))?;
            let next = sim.next.clone();
            let l2 = legal_actions(&mut sim, &next);
            let c2 = changing_actions(&mut sim, &next, &l2);
            if c2.is_empty() {
                break;
            }
            s = next;
            legal = l2;
            changing = c2;
        }
        if want_change && changing.is_empty() && tries < 100 {
            // An absorbing state (the goal, a dead end): draw another.
            tries += 1;
            continue;
        }
        tries = 0;
        let pool = if want_change && !changing.is_empty() {
            &changing
        } else {
            &legal
        };
        let a = pool[r.random_range(0..pool.len() as u64) as usize];
        out.push(codec.step(&mut sim, &s, &act(a), &mut r)?);
        on_step();
    }
    Ok(out)
}

/// P(s′ | s, a) under a task's dynamics, exactly (by enumerating the
/// step's outcomes); `None` when the step cannot be enumerated.
pub fn probability(
    sim: &mut Simulator,
    codec: &Codec,
    e: &Experience,
) -> Result<Option<f64>, ExperienceError> {
    let s = codec.state(&e.state)?;
    let a = codec.action(&e.action)?;
    let next = codec.state(&e.next)?;
    Ok(sim
        .outcomes(&s, &a, 1 << 16)
        .map(|os| os.iter().filter(|o| o.next == next).map(|o| o.prob).sum()))
}
