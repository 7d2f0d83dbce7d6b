//! The thesis learner (LFIT candidates and operator selection, thesis
//! chapter 5; `learn::lfit`) in the REX loop, in place of Pasula's rules.
//!
//! - Learning: the operators are written into the task's own domain (the
//!   skeleton: its types, fluents, reward and constraints), and that RDDL
//!   is grounded on the run's instance, so the agent plans on an ordinary
//!   [`GroundTask`].
//! - Planning: exact value iteration on the learned task from the current
//!   state (solved again only when the state leaves what the last solve
//!   reached); a plan exists when some action is worth more than doing
//!   nothing. `--planner uct` or `prada` plan with THTS UCT or PRADA on
//!   the learned task instead (and `auto` falls back to UCT when value
//!   iteration cannot enumerate the states).
//! - The count k(s, a) of Eq. 4.1, for operators: the experiences of the
//!   same action symbol to which exactly the same operators of that
//!   action apply, each to the same ground fluents. Operators are
//!   per-fluent changes, so the set of those that apply plays the part of
//!   Pasula's covering rule. Counting by operators alone (any fluent)
//!   generalised too far: on Triangle Tireworld the agent stopped
//!   exploring after a few moves and kept the risky road (60% success in
//!   episodes 16–20 over 10 runs, against 90–100% with the fluents).
//!
//! The loop does not normalise the experiences (the learner's n_max):
//! repeated failures of one (s, a) are what refutes an operator that is
//! too general.
//!
//! Excuses, rule alternatives and subgoals read NDR rules, and R_max
//! needs a rule to pay: with this learner the agent runs REX and REX-D
//! without them.
//!
//! Invariant: a [`Model`] belongs to one set of experiences; learning
//! again builds a new one.

use super::RlError;
use crate::experience::{literal_atom, Experience};
use crate::index::{GExp, Ground, Obj};
use crate::lfit;
use crate::operators::{Act, Operator};
use crate::skeleton::Skeleton;
use relplan_plan::vi::{Limits, ValueIteration};
use relplan_task::ground::GroundTask;
use relplan_task::sim::policy::Policy;
use relplan_task::sim::Simulator;
use rustc_hash::FxHashMap;
use std::collections::BTreeMap;
use std::path::PathBuf;

/// What the thesis learner needs besides the experiences.
#[derive(Clone, Debug)]
pub struct Setup {
    /// The domain the operators are written into.
    pub skeleton: Skeleton,
    /// The RDDL files of the domain and its instances (the learned domain
    /// replaces the domain).
    pub files: Vec<PathBuf>,
    pub params: lfit::Params,
}

impl Setup {
    /// The setup for the domain at `files`, with the learner's defaults
    /// and complexity penalty `alpha`.
    pub fn from_files(files: &[PathBuf], alpha: f64) -> Result<Setup, RlError> {
        Ok(Setup {
            skeleton: Skeleton::from_paths(files)?,
            files: files.to_vec(),
            params: lfit::Params {
                alpha,
                // No normalisation: in the loop, an action tried again and
                // again where it fails is the evidence that its operator is
                // too general (with 10 copies, Cranfield's agent kept
                // trying to place the separator on two round pegs).
                n_max: usize::MAX,
                ..Default::default()
            },
        })
    }
}

/// Which operators of the action apply, each with the groundings of its
/// head it applies to.
type Signature = Vec<(usize, Vec<Obj>)>;

/// The learned model of one set of experiences.
pub struct Model {
    /// The learned domain, grounded on the run's instance.
    pub task: GroundTask,
    pub operators: Vec<Operator>,
    /// The learned RDDL, for the run's files.
    pub rddl: String,
    g: Ground,
    /// The learner's object numbers by name.
    objects: FxHashMap<String, Obj>,
    counts: BTreeMap<(String, Signature), usize>,
    /// The true task's state fluent and action indices in the learned
    /// task.
    state_map: Vec<usize>,
    action_map: Vec<usize>,
    /// The last solve and the steps to go it was solved for.
    vi: Option<(ValueIteration, u32)>,
}

impl Model {
    /// Learns from `exps` and grounds the result on `truth`'s instance.
    pub fn learn(setup: &Setup, exps: &[Experience], truth: &GroundTask) -> Result<Model, RlError> {
        let (learned, g) = lfit::learn(exps, &setup.skeleton, &setup.params, &mut |_, _| {})?;
        let header = format!(
            "Learned in the REX loop from {} experiences: {} operators.",
            exps.len(),
            learned.operators.len()
        );
        // The goal marker belongs to the reward the agent is given (as for
        // Pasula's rules): its cpf is the domain's, not learned.
        let rddl = crate::operators::to_rddl_keeping(
            &setup.skeleton,
            &g,
            &learned.operators,
            &header,
            &["goal-reward-received"],
        )?;
        let task = crate::ground_learned(&setup.files, &rddl, &truth.instance)?;
        let index = |names: &[relplan_task::ground::Fluent],
                     of: &[relplan_task::ground::Fluent]| {
            of.iter()
                .map(|f| {
                    names.iter().position(|x| x.name == f.name).ok_or_else(|| {
                        RlError::Setup(format!(
                            "the learned model of {} has no {}",
                            truth.instance, f.name
                        ))
                    })
                })
                .collect::<Result<Vec<usize>, RlError>>()
        };
        let state_map = index(&task.state, &truth.state)?;
        let action_map = index(&task.actions, &truth.actions)?;
        let objects = g
            .objects
            .iter()
            .enumerate()
            .map(|(i, o)| (o.clone(), i as Obj))
            .collect();
        let mut m = Model {
            task,
            operators: learned.operators,
            rddl,
            g,
            objects,
            counts: BTreeMap::new(),
            state_map,
            action_map,
            vi: None,
        };
        for e in exps {
            let key = m.signature(&e.state, &e.action);
            *m.counts.entry(key).or_insert(0) += 1;
        }
        Ok(m)
    }

    /// The experience's state and action in the learner's indexing (atoms
    /// no experience made true stay false).
    fn gexp(&self, state: &[String], action: &str) -> Option<GExp> {
        let g = &self.g;
        let obj = &self.objects;
        let words = g.n_atoms.div_ceil(64).max(1);
        let mut bits = vec![0u64; words];
        for l in state {
            let (name, args) = literal_atom(l);
            let Some(p) = g.preds.iter().position(|x| *x == name) else {
                continue;
            };
            let Some(args) = args
                .iter()
                .map(|a| obj.get(a.as_str()).copied())
                .collect::<Option<Vec<Obj>>>()
            else {
                continue;
            };
            let k = g.atom(p as u16, &args);
            if (k as usize) < g.n_atoms {
                bits[k as usize / 64] |= 1 << (k % 64);
            }
        }
        let (name, args) = literal_atom(action);
        let act = match g.actions.iter().position(|x| *x == name) {
            Some(sym) => Some((
                sym as u16,
                args.iter()
                    .map(|a| obj.get(a.as_str()).copied())
                    .collect::<Option<Vec<Obj>>>()?,
            )),
            None => None,
        };
        Some(GExp {
            state: bits.clone(),
            next: bits,
            action: act,
        })
    }

    fn signature(&self, state: &[String], action: &str) -> (String, Signature) {
        let sym = literal_atom(action).0;
        let Some(e) = self.gexp(state, action) else {
            return (sym, Vec::new());
        };
        let mut sig = Signature::new();
        let g = &self.g;
        for (i, o) in self.operators.iter().enumerate() {
            let Act::Do(s, _) = &o.action else {
                continue;
            };
            if e.action.as_ref().is_none_or(|a| a.0 != *s) {
                continue;
            }
            let types = &g.param_types[o.head.0 as usize];
            let mut args: Vec<Obj> = vec![0; types.len()];
            let choices: Vec<Vec<Obj>> = types.iter().map(|t| g.objects_of(t)).collect();
            // Every grounding of the head.
            let mut idx = vec![0usize; types.len()];
            'all: loop {
                if choices.iter().any(|c| c.is_empty()) {
                    break;
                }
                for (k, c) in choices.iter().enumerate() {
                    args[k] = c[idx[k]];
                }
                if crate::select::covers(g, o, &e, &args) {
                    sig.push((i, args.clone()));
                }
                let mut k = 0;
                loop {
                    if k == idx.len() {
                        break 'all;
                    }
                    idx[k] += 1;
                    if idx[k] < choices[k].len() {
                        break;
                    }
                    idx[k] = 0;
                    k += 1;
                }
            }
        }
        (sym, sig)
    }

    /// k(s, a): the experiences to which the same operators apply as to
    /// (`state`, `action`) (literals and the action as experiences write
    /// them).
    pub fn k(&self, state: &[String], action: &str) -> usize {
        self.counts
            .get(&self.signature(state, action))
            .copied()
            .unwrap_or(0)
    }

    /// The learned task's state for the true task's `s`.
    fn to_learned(&self, s: &[f64]) -> Vec<f64> {
        let mut x = self.task.init.clone();
        for (i, &j) in self.state_map.iter().enumerate() {
            x[j] = s[i];
        }
        x
    }

    /// The best first action from `s` (true task's indices) with `steps`
    /// to go, its value and that of doing nothing, among the legal actions
    /// not `forbidden`; `None` as the action when doing nothing is as good
    /// as anything.
    pub fn plan(
        &mut self,
        s: &[f64],
        steps: u32,
        forbidden: &[usize],
    ) -> Result<(Option<usize>, f64, f64), RlError> {
        let x = self.to_learned(s);
        let stale = match &self.vi {
            Some((vi, t)) => *t < steps || vi.value(&x, steps).is_none(),
            None => true,
        };
        if stale {
            let mut t = self.task.clone();
            t.init = x.clone();
            t.horizon = Some(steps as u64);
            let vi = ValueIteration::solve(&t, &Limits::default())?;
            self.vi = Some((vi, steps));
        }
        let (vi, _) = self.vi.as_ref().expect("solved");
        let mut sim = Simulator::new(&self.task);
        let g = self.task.discount;
        let q = |a: Option<usize>, sim: &mut Simulator| -> Option<f64> {
            let mut v = self.task.noop();
            if let Some(i) = a {
                v[self.action_map[i]] = 1.0;
            }
            let outs = sim.outcomes(&x, &v, 1 << 16)?;
            Some(
                outs.iter()
                    .map(|o| {
                        o.prob
                            * (o.reward
                                + g * vi.value(&o.next, steps.saturating_sub(1)).unwrap_or(0.0))
                    })
                    .sum(),
            )
        };
        let nothing = q(None, &mut sim).ok_or(RlError::Setup(
            "the learned model's step has too many outcomes".into(),
        ))?;
        let legal: Vec<usize> = crate::experience::legal_actions(&mut sim, &x)
            .into_iter()
            .flatten()
            .filter_map(|j| self.action_map.iter().position(|&m| m == j))
            .collect();
        let mut best = (None, nothing);
        for &a in legal.iter().filter(|a| !forbidden.contains(a)) {
            if let Some(v) = q(Some(a), &mut sim) {
                if v > best.1 + 1e-9 * (1.0 + best.1.abs()) {
                    best = (Some(a), v);
                }
            }
        }
        Ok((best.0, best.1, nothing))
    }

    /// The first action of UCT or PRADA (`planner`, as `relplan plan`
    /// names them, with `samples` iterations or samples) on the learned
    /// task from `s` (true task's indices), with `steps` to go; `None`
    /// when it would do nothing. These planners report no values.
    pub fn act(
        &self,
        s: &[f64],
        steps: u32,
        planner: &str,
        samples: usize,
        rng: &mut relplan_task::sim::SimRng,
    ) -> Result<Option<usize>, RlError> {
        let x = self.to_learned(s);
        let mut config = relplan_plan::thts::Config {
            iterations: Some(samples as u64),
            time_per_decision: None,
            ..Default::default()
        };
        config.prada.samples = samples;
        config.prada.horizon = Some(steps as usize);
        let mut policy = relplan_plan::by_name(planner, &self.task, &config)?;
        let mut sim = Simulator::new(&self.task);
        let noop = self.task.noop();
        let mut out = noop.clone();
        policy.act(&mut sim, &x, steps.max(1) as u64, rng, &mut out);
        Ok(out
            .iter()
            .zip(&noop)
            .position(|(a, b)| a != b)
            .and_then(|j| self.action_map.iter().position(|&m| m == j)))
    }

    /// The probability the learned model gives the experience.
    pub fn probability(&self, e: &Experience) -> f64 {
        let Ok(codec) = crate::experience::Codec::new(&self.task) else {
            return 0.0;
        };
        let mut sim = Simulator::new(&self.task);
        crate::experience::probability(&mut sim, &codec, e)
            .ok()
            .flatten()
            .unwrap_or(0.0)
    }
}
