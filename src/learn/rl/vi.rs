//! The learned NDR rules as a model the planner crate's algorithms plan on
//! from the agent's current state ([`relplan_plan::mdp`]: value iteration
//! when the states the rules reach within the horizon are few enough,
//! PRADA otherwise, UCT, and the determinized search).
//!
//! Transitions are the rules' own semantics (`ndr::semantics::transition`:
//! the unique covering rule's outcomes, noise as no change), with the goal
//! marker from the task's cpf (it belongs to the reward the agent is
//! given); rewards are the task's reward on each outcome, plus R_max for a
//! step whose covering rule (or default rule) the agent does not know.
//! Unlike PRADA's factored frontier, this keeps every correlation (a flat
//! tire and the car's position stay together), so a risky road is valued
//! as risky.
//!
//! Toward a subgoal ([`RuleVi::toward`]) the reward is instead 1 on the
//! step that reaches it, 0 once there and a small cost per step before.
//!
//! Invariant: transitions are cached per rule set (and subgoal); a new
//! rule set needs a new [`RuleVi`].

use super::excuse::{holds, Lit};
use super::RlError;
use super::Vocab;
use relplan_front::ndr::semantics::{covered_transition_pruned, NState, Part};
use relplan_front::ndr::RuleFile;
use relplan_plan::mdp::{self, StepModel};
pub use relplan_plan::mdp::{Choice, Step, EARLIER};
use relplan_plan::{KeyCoder, StateKey};
use relplan_task::ground::GroundTask;
use relplan_task::sim::belief::Frontier;
use rustc_hash::{FxHashMap, FxHashSet};

/// Per-object outcomes less likely than this are left out of the
/// transitions planned on ([`covered_transition_pruned`]).
pub const MIN_EACH_PROB: f64 = 1e-3;

pub struct RuleVi<'t> {
    task: &'t GroundTask,
    rules: RuleFile,
    frontier: Frontier<'t>,
    coder: KeyCoder,
    states: Vec<Vec<f64>>,
    index: FxHashMap<StateKey, u32>,
    /// Per (state, action + 1; 0 is noop) the cached step.
    steps: FxHashMap<(u32, u32), Step<Vec<Part>>>,
    goal: Option<usize>,
    /// Per state, its NDR state (for covering), built on demand.
    nstates: FxHashMap<u32, NState>,
    /// Plan to reach these literals instead of for the task's reward.
    subgoal: Option<Vec<Lit>>,
    pub max_states: usize,
    /// Value the states a plan ends in by one more step of doing nothing
    /// (see [`relplan_plan::prada::Params::settle`]): for when the episode
    /// goes on after the horizon.
    pub settle: bool,
    /// What the world refused: (state, action) pairs, each a step of doing
    /// nothing ([`RuleVi::refuse`]); never planned first.
    refusals: FxHashSet<(StateKey, u32)>,
    refusals_given: usize,
}

/// How many states value iteration on the rules reaches before it gives up,
/// unless told otherwise.
pub const DEFAULT_MAX_STATES: usize = 3_000;

/// The cost of a step toward a subgoal (shorter ways first).
pub const SUBGOAL_STEP_COST: f64 = 1e-3;

impl<'t> RuleVi<'t> {
    pub fn new(
        task: &'t GroundTask,
        rules: &RuleFile,
        goal: Option<usize>,
    ) -> Result<Self, RlError> {
        Ok(RuleVi {
            task,
            rules: rules.clone(),
            frontier: Frontier::new(task)?,
            coder: KeyCoder::new(task),
            states: Vec::new(),
            index: FxHashMap::default(),
            steps: FxHashMap::default(),
            goal,
            nstates: FxHashMap::default(),
            subgoal: None,
            max_states: DEFAULT_MAX_STATES,
            settle: false,
            refusals: FxHashSet::default(),
            refusals_given: 0,
        })
    }

    /// Value iteration toward the subgoal `lits` (see the module's doc).
    pub fn toward(
        task: &'t GroundTask,
        rules: &RuleFile,
        goal: Option<usize>,
        lits: Vec<Lit>,
    ) -> Result<Self, RlError> {
        let mut vi = RuleVi::new(task, rules, goal)?;
        vi.subgoal = Some(lits);
        Ok(vi)
    }

    /// The world refused action `a` in state `s` (its preconditions did
    /// not hold): planning takes it there as doing nothing, with no bonus,
    /// and never as the first step from `s`.
    pub fn refuse(&mut self, s: &[f64], a: usize) {
        self.refusals_given += 1;
        let k = self.coder.key(s);
        if let Some(&i) = self.index.get(&k) {
            self.steps.remove(&(i, a as u32 + 1));
        }
        self.refusals.insert((k, a as u32));
    }

    /// How many refusals [`RuleVi::refuse`] was given.
    pub fn refusals_given(&self) -> usize {
        self.refusals_given
    }

    fn refused(&self, s: u32, a: usize) -> bool {
        !self.refusals.is_empty()
            && self
                .refusals
                .contains(&(self.coder.key(&self.states[s as usize]), a as u32))
    }

    /// The actions refused in state `s`: never planned first from it.
    fn refused_in(&self, s: u32) -> Vec<usize> {
        (0..self.task.actions.len())
            .filter(|&a| self.refused(s, a))
            .collect()
    }

    /// How many states the model has reached so far.
    pub fn states_len(&self) -> usize {
        self.states.len()
    }

    fn id(&mut self, s: &[f64]) -> Result<u32, RlError> {
        let k = self.coder.key(s);
        if let Some(&i) = self.index.get(&k) {
            return Ok(i);
        }
        if self.states.len() >= self.max_states {
            return Err(RlError::TooManyStates(self.max_states));
        }
        let i = self.states.len() as u32;
        self.states.push(s.to_vec());
        self.index.insert(k, i);
        Ok(i)
    }

    fn step(&mut self, s: u32, a: Option<usize>, v: &Vocab) -> Result<(), RlError> {
        let (codec, atoms, objects, fluent_of) = (&v.codec, &v.atoms, &v.objects, &v.fluent_of);
        let key = (s, a.map_or(0, |a| a as u32 + 1));
        if self.steps.contains_key(&key) {
            return Ok(());
        }
        let state = self.states[s as usize].clone();
        self.nstates.entry(s).or_insert_with(|| {
            codec
                .literals(&state)
                .iter()
                .map(|l| crate::experience::literal_atom(l))
                .collect()
        });
        let ns = &self.nstates[&s];
        let mut act = self.task.noop();
        let refused = a.is_some_and(|a| self.refused(s, a));
        let (cover, outs) = match a {
            Some(_) if refused => (Vec::new(), vec![(1.0, ns.clone())]),
            Some(a) => {
                act[a] = 1.0;
                covered_transition_pruned(&self.rules, ns, &atoms[a], objects, MIN_EACH_PROB)
            }
            None => (Vec::new(), vec![(1.0, ns.clone())]),
        };
        let marker = match self.goal {
            Some(g) => Some((g, self.frontier.next_marginal(&state, &act, g)?)),
            None => None,
        };
        let mut reward = 0.0;
        let mut outcomes = Vec::with_capacity(outs.len());
        for (p, next) in outs {
            let mut s2 = state.clone();
            for (atom, &i) in fluent_of {
                s2[i] = next.contains(atom) as u8 as f64;
            }
            if let Some((g, x)) = marker {
                s2[g] = x;
            }
            reward += p * match &self.subgoal {
                Some(g) if holds(&state, g) => 0.0,
                Some(g) if holds(&s2, g) => 1.0,
                Some(_) => -SUBGOAL_STEP_COST,
                None => self.frontier.reward(&state, &act, &s2)?,
            };
            let j = self.id(&s2)?;
            outcomes.push((p, j));
        }
        self.steps.insert(
            key,
            Step {
                cover,
                reward,
                outcomes,
                refused,
            },
        );
        Ok(())
    }

    /// Whether plans end with a step of doing nothing past the horizon
    /// (`settle`; never toward a subgoal).
    fn settles(&self) -> bool {
        self.settle && self.subgoal.is_none()
    }

    /// Whether the episode has ended in state `s`: the task's goal marker
    /// is set, or is set next whatever happens (as the agent's episodes
    /// end). From such a state only one step of doing nothing counts (its
    /// reward reads the state: the goal's reward, a break's cost), and no
    /// bonus: an unknown rule tried after the goal would never be tried.
    /// Toward a subgoal nothing ends.
    fn ended(&mut self, s: u32, vocab: &Vocab) -> Result<bool, RlError> {
        let (Some(g), None) = (self.goal, &self.subgoal) else {
            return Ok(false);
        };
        // Also what the caller reads of a state that has ended.
        self.step(s, None, vocab)?;
        if self.states[s as usize][g] >= 0.5 {
            return Ok(true);
        }
        let st = &self.steps[&(s, 0)];
        Ok(st
            .outcomes
            .iter()
            .all(|&(_, j)| self.states[j as usize][g] >= 0.5))
    }

    /// Finite-horizon value iteration from `s0` ([`relplan_plan::mdp::plan`]).
    pub fn plan(
        &mut self,
        s0: &[f64],
        horizon: usize,
        discount: f64,
        forbidden: &[usize],
        bonus: &dyn Fn(&[Part], usize, bool) -> f64,
        vocab: &Vocab,
    ) -> Result<Choice, RlError> {
        let bonus = |c: &Vec<Part>, a: usize, first: bool| bonus(c, a, first);
        mdp::plan(
            &mut RuleSteps { vi: self, vocab },
            s0,
            horizon,
            discount,
            forbidden,
            &bonus,
        )
    }

    /// A plan in the rules' most-likely determinization
    /// ([`relplan_plan::mdp::determinized`]), toward the `goal` literals.
    #[allow(clippy::too_many_arguments)]
    pub fn determinized(
        &mut self,
        s0: &[f64],
        horizon: usize,
        discount: f64,
        forbidden: &[usize],
        goal: Option<&[Lit]>,
        bonus: &dyn Fn(&[Part], usize, bool) -> f64,
        vocab: &Vocab,
    ) -> Result<Option<Vec<usize>>, RlError> {
        let bonus = |c: &Vec<Part>, a: usize, first: bool| bonus(c, a, first);
        mdp::determinized(
            &mut RuleSteps { vi: self, vocab },
            s0,
            horizon,
            discount,
            forbidden,
            goal,
            &bonus,
        )
    }

    /// UCT on the rules ([`relplan_plan::mdp::uct`]: THTS with Monte-Carlo
    /// backups), `iterations` trials; for states too many to enumerate.
    #[allow(clippy::too_many_arguments)]
    pub fn uct(
        &mut self,
        s0: &[f64],
        horizon: usize,
        discount: f64,
        forbidden: &[usize],
        bonus: &dyn Fn(&[Part], usize, bool) -> f64,
        vocab: &Vocab,
        iterations: usize,
        rng: &mut relplan_task::sim::SimRng,
    ) -> Result<Choice, RlError> {
        let bonus = |c: &Vec<Part>, a: usize, first: bool| bonus(c, a, first);
        mdp::uct(
            &mut RuleSteps { vi: self, vocab },
            s0,
            horizon,
            discount,
            forbidden,
            &bonus,
            iterations,
            rng,
        )
    }
}

/// The rules with the vocabulary that reads their states: the planners'
/// [`StepModel`].
struct RuleSteps<'a, 't> {
    vi: &'a mut RuleVi<'t>,
    vocab: &'a Vocab<'a>,
}

impl StepModel for RuleSteps<'_, '_> {
    type Cover = Vec<Part>;
    type Error = RlError;

    fn num_actions(&self) -> usize {
        self.vi.task.actions.len()
    }

    fn id(&mut self, state: &[f64]) -> Result<u32, RlError> {
        self.vi.id(state)
    }

    fn state(&self, s: u32) -> &[f64] {
        &self.vi.states[s as usize]
    }

    fn key(&self, state: &[f64]) -> relplan_plan::StateKey {
        self.vi.coder.key(state)
    }

    fn step(&mut self, s: u32, a: Option<usize>) -> Result<&Step<Vec<Part>>, RlError> {
        self.vi.step(s, a, self.vocab)?;
        Ok(&self.vi.steps[&(s, a.map_or(0, |a| a as u32 + 1))])
    }

    fn ended(&mut self, s: u32) -> Result<bool, RlError> {
        self.vi.ended(s, self.vocab)
    }

    fn refused_in(&self, s: u32) -> Vec<usize> {
        self.vi.refused_in(s)
    }

    fn settles(&self) -> bool {
        self.vi.settles()
    }

    fn max_states(&self) -> usize {
        self.vi.max_states
    }

    fn set_max_states(&mut self, n: usize) {
        self.vi.max_states = n;
    }
}
