//! Teachers behind one interface: the automated teacher of the thesis's
//! experiments, which plans with the true model, and a human teacher at
//! the terminal.
//!
//! The agent asks for a demonstration (with guidance: what it would need,
//! from its excuses), for a confirmation that a dangerous action is safe
//! (dead-end avoidance), and at the start of every episode whether V_min
//! should change.

use super::excuse::Guidance;
use super::RlError;
use crate::experience::Codec;
use relplan_plan::vi::ValueIteration;
use relplan_task::ground::GroundTask;
use relplan_task::sim::policy::Policy;
use relplan_task::sim::{SimRng, Simulator};
use std::io::{BufRead, Write};

/// What the agent asks for a demonstration with.
pub struct Request<'a> {
    pub state: &'a [f64],
    /// Steps left in the episode.
    pub steps_left: u64,
    /// What the agent's excuses say it is missing (may be empty).
    pub guidance: &'a [Guidance],
}

/// A teacher's answer to a request for a demonstration.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Answer {
    /// Do this task action.
    Act(usize),
    /// Doing nothing is best here.
    Nothing,
    /// Nothing can reach the goal from here: the episode has failed.
    DeadEnd,
}

pub trait Teacher {
    /// A demonstration in `req.state`.
    fn demonstrate(&mut self, sim: &mut Simulator, req: &Request, rng: &mut SimRng) -> Answer;
    /// Dead-end avoidance asks whether `action` is safe in `state`; the
    /// agent estimates its risk of a dead end at `risk`. `true`: safe.
    fn confirm(
        &mut self,
        sim: &mut Simulator,
        state: &[f64],
        action: usize,
        risk: f64,
        rng: &mut SimRng,
    ) -> bool;
    /// Called before every episode (1-based) with the current V_min; a new
    /// value changes it from this episode on.
    fn vmin(&mut self, _episode: usize, _vmin: f64) -> Option<f64> {
        None
    }
}

/// The automated teacher: value iteration on the true task when the
/// instance is small enough (then it also breaks ties between equally good
/// actions by the agent's guidance, preferring the action most likely to
/// give the literal the agent is missing, and signals a dead end where the
/// goal cannot be reached any more), UCT with a fixed number of iterations
/// otherwise.
pub struct AutoTeacher<'t> {
    task: &'t GroundTask,
    vi: Option<ValueIteration>,
    uct: Option<relplan_plan::Planner<'t>>,
    out: Vec<f64>,
    codec: Codec<'t>,
}

impl<'t> AutoTeacher<'t> {
    pub fn new(task: &'t GroundTask) -> Result<AutoTeacher<'t>, RlError> {
        let codec = Codec::new(task)?;
        let vi = ValueIteration::solve(task, &Default::default()).ok();
        let uct = match vi {
            Some(_) => None,
            None => Some(relplan_plan::build(
                relplan_plan::PlannerKind::Uct,
                task,
                &relplan_plan::thts::Config {
                    iterations: Some(2000),
                    time_per_decision: None,
                    ..Default::default()
                },
            )?),
        };
        Ok(AutoTeacher {
            task,
            vi,
            uct,
            out: vec![0.0; task.actions.len()],
            codec,
        })
    }

    /// Q(s, a) for every legal single action and noop (None) under value
    /// iteration with `t` steps to go.
    fn q_values(
        &self,
        vi: &ValueIteration,
        sim: &mut Simulator,
        s: &[f64],
        t: u32,
    ) -> Vec<(Option<usize>, f64)> {
        let g = self.task.discount;
        crate::experience::legal_actions(sim, s)
            .into_iter()
            .filter_map(|a| {
                let mut v = self.task.noop();
                if let Some(i) = a {
                    v[i] = 1.0;
                }
                let outs = sim.outcomes(s, &v, 1 << 16)?;
                let q = outs
                    .iter()
                    .map(|o| {
                        o.prob
                            * (o.reward + g * vi.value(&o.next, t.saturating_sub(1)).unwrap_or(0.0))
                    })
                    .sum();
                Some((a, q))
            })
            .collect()
    }

    /// Whether the goal marker can still be set within `t` steps from `s`
    /// (some sequence of legal actions, or doing nothing, reaches it with
    /// positive probability); `None` when the task has no marker or the
    /// states are too many to tell.
    fn goal_reachable(&self, sim: &mut Simulator, s: &[f64], t: u32) -> Option<bool> {
        let g = self
            .task
            .state
            .iter()
            .position(|f| f.name == "goal-reward-received")?;
        let coder = relplan_plan::KeyCoder::new(self.task);
        let mut seen: rustc_hash::FxHashSet<relplan_plan::StateKey> = Default::default();
        let mut layer: Vec<Vec<f64>> = vec![s.to_vec()];
        seen.insert(coder.key(s));
        for _ in 0..=t {
            if layer.iter().any(|x| x[g] != 0.0) {
                return Some(true);
            }
            let mut next = Vec::new();
            for x in &layer {
                for a in crate::experience::legal_actions(sim, x) {
                    let mut v = self.task.noop();
                    if let Some(i) = a {
                        v[i] = 1.0;
                    }
                    for o in sim.outcomes(x, &v, 1 << 16)? {
                        if o.prob > 0.0 && seen.insert(coder.key(&o.next)) {
                            next.push(o.next);
                        }
                    }
                }
            }
            if seen.len() > 200_000 {
                return None;
            }
            layer = next;
        }
        Some(false)
    }

    /// The probability that doing `a` in `s` makes the literal hold.
    fn gives(&self, sim: &mut Simulator, s: &[f64], a: Option<usize>, literal: &str) -> f64 {
        let mut v = self.task.noop();
        if let Some(i) = a {
            v[i] = 1.0;
        }
        let (neg, atom) = match literal.strip_prefix('-') {
            Some(rest) => (true, rest),
            None => (false, literal),
        };
        let Some(outs) = sim.outcomes(s, &v, 1 << 16) else {
            return 0.0;
        };
        outs.iter()
            .filter(|o| {
                let lits = self.codec.literals(&o.next);
                lits.iter().any(|l| same_atom(l, atom)) != neg
            })
            .map(|o| o.prob)
            .sum()
    }
}

/// Literal names compare as the protocol and NDR write them: `-` and `_`
/// alike, case ignored, `()` optional.
fn same_atom(a: &str, b: &str) -> bool {
    let n = |x: &str| {
        x.trim_end_matches("()")
            .to_ascii_lowercase()
            .replace('-', "_")
            .replace(' ', "")
    };
    n(a) == n(b)
}

impl Teacher for AutoTeacher<'_> {
    fn demonstrate(&mut self, sim: &mut Simulator, req: &Request, rng: &mut SimRng) -> Answer {
        let horizon = self.task.horizon.unwrap_or(req.steps_left) as u32;
        let t = (req.steps_left.min(horizon as u64).max(1)) as u32;
        if let Some(vi) = self.vi.take() {
            // Where the goal cannot be reached any more, the teacher says
            // so rather than show a hopeless action.
            if self.goal_reachable(sim, req.state, t) == Some(false) {
                self.vi = Some(vi);
                return Answer::DeadEnd;
            }
            let qs = self.q_values(&vi, sim, req.state, t);
            self.vi = Some(vi);
            let Some(best) = qs.iter().map(|q| q.1).reduce(f64::max) else {
                return Answer::DeadEnd;
            };
            let tol = 1e-6 * (1.0 + best.abs());
            // A demonstration shows an action: among the best, an action
            // before doing nothing (the first, unless the guidance points
            // at a literal some good action gives).
            let good: Vec<usize> = qs
                .iter()
                .filter(|q| q.1 >= best - tol)
                .filter_map(|q| q.0)
                .collect();
            let Some(&first) = good.first() else {
                // Doing nothing is better than anything: with nothing
                // legal, a dead end.
                return if qs.iter().any(|q| q.0.is_some()) {
                    Answer::Nothing
                } else {
                    Answer::DeadEnd
                };
            };
            let mut pick = first;
            if let Some(l) = req.guidance.first().map(|g| g.literal()) {
                let mut best_p = 0.0;
                for &a in &good {
                    let p = self.gives(sim, req.state, Some(a), &l);
                    if p > best_p + 1e-12 {
                        best_p = p;
                        pick = a;
                    }
                }
            }
            return Answer::Act(pick);
        }
        let uct = self.uct.as_mut().expect("one of the two planners");
        self.out.iter_mut().for_each(|x| *x = 0.0);
        uct.act(sim, req.state, req.steps_left.max(1), rng, &mut self.out);
        match self.out.iter().position(|&x| x != 0.0) {
            Some(a) => Answer::Act(a),
            None => Answer::Nothing,
        }
    }

    /// Safe when the action is as good as the best the teacher can do (its
    /// risk, if any, is worth taking); without value iteration, always
    /// safe.
    fn confirm(
        &mut self,
        sim: &mut Simulator,
        state: &[f64],
        action: usize,
        _risk: f64,
        _rng: &mut SimRng,
    ) -> bool {
        let Some(vi) = self.vi.take() else {
            return true;
        };
        let t = self.task.horizon.unwrap_or(1).max(1) as u32;
        let qs = self.q_values(&vi, sim, state, t);
        self.vi = Some(vi);
        let best = qs.iter().map(|q| q.1).fold(f64::NEG_INFINITY, f64::max);
        let mine = qs
            .iter()
            .find(|q| q.0 == Some(action))
            .map_or(f64::NEG_INFINITY, |q| q.1);
        mine >= best - 1e-6 * (1.0 + best.abs())
    }
}

/// A human teacher at the terminal: shows the state, the request and the
/// guidance on `output`, and reads one answer per line from `input`:
/// an action (`move-car(l-1-1, l-1-2)`, as listed), its number in the
/// list, `nothing`, `dead-end`; for confirmations `safe` or `unsafe`; and,
/// before an episode, a new V_min or an empty line.
pub struct TerminalTeacher<'t, R: BufRead, W: Write> {
    task: &'t GroundTask,
    codec: Codec<'t>,
    input: R,
    output: W,
}

impl<'t, R: BufRead, W: Write> TerminalTeacher<'t, R, W> {
    pub fn new(task: &'t GroundTask, input: R, output: W) -> Result<Self, RlError> {
        Ok(TerminalTeacher {
            task,
            codec: Codec::new(task)?,
            input,
            output,
        })
    }

    /// One trimmed line; `None` at the end of the input.
    fn line(&mut self) -> Option<String> {
        let _ = self.output.flush();
        let mut s = String::new();
        match self.input.read_line(&mut s) {
            Ok(0) | Err(_) => None,
            Ok(_) => Some(s.trim().to_string()),
        }
    }

    fn show_state(&mut self, state: &[f64]) {
        let lits = self.codec.literals(state);
        let _ = writeln!(self.output, "state: {}", lits.join(" "));
    }
}

impl<R: BufRead, W: Write> Teacher for TerminalTeacher<'_, R, W> {
    fn demonstrate(&mut self, sim: &mut Simulator, req: &Request, _rng: &mut SimRng) -> Answer {
        let legal: Vec<usize> = crate::experience::legal_actions(sim, req.state)
            .into_iter()
            .flatten()
            .collect();
        let _ = writeln!(self.output, "\n== the agent asks for a demonstration ==");
        self.show_state(req.state);
        for g in req.guidance {
            let _ = writeln!(self.output, "agent: {g}");
        }
        let _ = writeln!(self.output, "actions:");
        for (i, &a) in legal.iter().enumerate() {
            let _ = writeln!(self.output, "  {:>3}  {}", i + 1, self.task.actions[a].name);
        }
        loop {
            let _ = write!(
                self.output,
                "teacher (action, number, `nothing` or `dead-end`)> "
            );
            let Some(ans) = self.line() else {
                return Answer::DeadEnd;
            };
            match ans.as_str() {
                "nothing" | "noop" => return Answer::Nothing,
                "dead-end" | "dead end" | "deadend" => return Answer::DeadEnd,
                _ => {}
            }
            if let Ok(n) = ans.parse::<usize>() {
                if (1..=legal.len()).contains(&n) {
                    return Answer::Act(legal[n - 1]);
                }
            }
            if let Some(&a) = legal
                .iter()
                .find(|&&a| same_atom(&self.task.actions[a].name, &ans))
            {
                return Answer::Act(a);
            }
            let _ = writeln!(
                self.output,
                "`{ans}` is not one of the listed actions; give its name or number, `nothing` or `dead-end`"
            );
        }
    }

    fn confirm(
        &mut self,
        _sim: &mut Simulator,
        state: &[f64],
        action: usize,
        risk: f64,
        _rng: &mut SimRng,
    ) -> bool {
        let _ = writeln!(
            self.output,
            "\n== the agent asks whether an action is safe =="
        );
        self.show_state(state);
        let _ = writeln!(
            self.output,
            "agent: I want to {}, but I estimate a {:.0}% risk of a dead end",
            self.task.actions[action].name,
            100.0 * risk
        );
        loop {
            let _ = write!(self.output, "teacher (`safe` or `unsafe`)> ");
            match self.line().as_deref() {
                Some("safe") => return true,
                Some("unsafe") | None => return false,
                Some(other) => {
                    let _ = writeln!(self.output, "`{other}`: answer `safe` or `unsafe`");
                }
            }
        }
    }

    fn vmin(&mut self, episode: usize, vmin: f64) -> Option<f64> {
        let _ = write!(
            self.output,
            "\n== episode {episode} == V_min is {vmin}; a new value, or Enter to keep it> "
        );
        loop {
            let ans = self.line()?;
            if ans.is_empty() {
                return None;
            }
            match ans.parse::<f64>() {
                Ok(x) if x.is_finite() => return Some(x),
                _ => {
                    let _ = write!(self.output, "`{ans}` is not a number; a value or Enter> ");
                }
            }
        }
    }
}
