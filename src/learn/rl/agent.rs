//! The learning agent: what it has seen and learned, its model of the
//! rules, and the bonuses R-MAX pays for what it does not know.

use super::*;

/// A task's names as the rules see them.
pub struct Vocab<'t> {
    pub codec: Codec<'t>,
    /// The objects deictic variables range over.
    pub objects: Vec<String>,
    /// Each task action as an NDR atom.
    pub atoms: Vec<(String, Vec<String>)>,
    /// Each state fluent's index by its NDR atom.
    pub fluent_of: BTreeMap<(String, Vec<String>), usize>,
}

impl<'t> Vocab<'t> {
    pub fn new(task: &'t GroundTask) -> Result<Vocab<'t>, RlError> {
        let codec = Codec::new(task)?;
        let atoms: Vec<(String, Vec<String>)> = task
            .actions
            .iter()
            .map(|a| experience::literal_atom(&a.name))
            .collect();
        let mut objects: Vec<String> = codec
            .literals(&task.init)
            .iter()
            .flat_map(|l| experience::literal_atom(l).1)
            .chain(atoms.iter().flat_map(|a| a.1.iter().cloned()))
            .collect();
        objects.sort();
        objects.dedup();
        let fluent_of = task
            .state
            .iter()
            .enumerate()
            .map(|(i, f)| (experience::literal_atom(&f.name), i))
            .collect();
        Ok(Vocab {
            codec,
            objects,
            atoms,
            fluent_of,
        })
    }
}

/// The agent of one run: what it has seen and what it has learned.
pub(super) struct Agent<'t> {
    pub(super) task: &'t GroundTask,
    pub(super) cfg: &'t Config,
    pub(super) v: Vocab<'t>,
    pub(super) exps: Vec<Experience>,
    pub(super) rules: RuleFile,
    /// The experiences the rules were learned from, and those counted.
    pub(super) learned_on: usize,
    pub(super) counted: usize,
    pub(super) count: Counts,
    pub(super) model: Option<RuleModel<'t>>,
    pub(super) vi: Option<vi::RuleVi<'t>>,
    /// The determinized search's cache of steps (for the current rules).
    pub(super) det: Option<vi::RuleVi<'t>>,
    /// Value iteration gave up (too many states) when the agent had this
    /// many experiences: PRADA plans (`Planner::Auto`) until it has twice
    /// as many (early rules, still wrong, reach states the world never
    /// does; retries double apart, so failures cost little).
    pub(super) vi_failed: Option<usize>,
    /// Whether planning pays R_max for unknown rules.
    pub(super) optimistic: bool,
    /// Dead-end avoidance's library: dangerous literal -> acceptable risk.
    pub(super) dangerous: BTreeMap<Lit, f64>,
    /// What the world refused (preconditions that did not hold): states
    /// and actions, in the order met, and each state's actions. A refusal
    /// is certain:
    /// planning takes the action in that state as doing nothing, with no
    /// R_max, and never as the first step there, so the agent never tries
    /// it there again.
    pub(super) refusals: Vec<(Vec<f64>, usize)>,
    pub(super) refused: std::collections::HashMap<Vec<u64>, Vec<usize>>,
    /// The goal marker, which the planner computes from the task's cpf:
    /// it is part of the reward the agent is given.
    pub(super) goal: Option<usize>,
    /// The goal as literals, when the marker's cpf is a conjunction.
    pub(super) goal_lits: Option<Vec<Lit>>,
    /// Value iteration toward the last subgoal, for the current rules.
    pub(super) sub_vi: Option<(Vec<Lit>, vi::RuleVi<'t>)>,
    /// The thesis learner's model (`Learner::Thesis`).
    pub(super) thesis: Option<thesis::Model>,
    pub(super) params: crate::pasula::Params,
}

impl<'t> Agent<'t> {
    pub(super) fn new(task: &'t GroundTask, cfg: &'t Config) -> Result<Agent<'t>, RlError> {
        let goal = task
            .state
            .iter()
            .position(|f| f.name == "goal-reward-received");
        let goal_lits = match goal {
            Some(g) => excuse::goal_literals(task, g)?,
            None => None,
        };
        Ok(Agent {
            task,
            cfg,
            v: Vocab::new(task)?,
            exps: Vec::new(),
            rules: RuleFile::default(),
            learned_on: usize::MAX,
            counted: 0,
            count: Counts::default(),
            model: None,
            vi: None,
            det: None,
            vi_failed: None,
            optimistic: false,
            dangerous: BTreeMap::new(),
            refusals: Vec::new(),
            refused: Default::default(),
            goal,
            goal_lits,
            sub_vi: None,
            thesis: None,
            params: crate::pasula::Params {
                alpha: cfg.alpha,
                constants: cfg.constants,
                constant_cost: cfg.constant_cost,
                per_object: cfg.per_object,
                ..Default::default()
            },
        })
    }

    /// Relearns when the newest experience surprises the rules (less than
    /// 5% likely; or an action that changed nothing where the rules gave
    /// that less than even odds), when the world refused it (a refusal is
    /// certain: the rules should say so before the agent acts again), or
    /// every 10 experiences; otherwise only counts it.
    pub(super) fn relearn(&mut self) -> Result<(), RlError> {
        if self.exps.is_empty() || self.counted == self.exps.len() {
            return Ok(());
        }
        let last = self.exps.last().expect("not empty");
        if let Learner::Thesis(setup) = &self.cfg.learner {
            let surprise = self
                .thesis
                .as_ref()
                .is_none_or(|m| m.probability(last) < 0.05);
            if surprise || self.exps.len() >= self.learned_on.saturating_add(10) {
                self.thesis = Some(thesis::Model::learn(setup, &self.exps, self.task)?);
                self.learned_on = self.exps.len();
            }
            self.counted = self.exps.len();
            return Ok(());
        }
        let p = crate::rules_probability(&self.rules, last);
        let surprise = p < 0.05 || (last.state == last.next && p < 0.5) || last.refused;
        if surprise
            || self.learned_on == usize::MAX
            || self.exps.len() >= self.learned_on.saturating_add(10)
        {
            let rules = crate::pasula::learn(&self.exps, &self.params, &mut |_, _| {})?.rules;
            self.set_rules(rules);
            self.learned_on = self.exps.len();
        } else {
            for e in &self.exps[self.counted..] {
                self.count
                    .add(&self.rules, e, &self.v.objects, self.cfg.zeta);
            }
        }
        self.counted = self.exps.len();
        Ok(())
    }

    pub(super) fn set_rules(&mut self, rules: RuleFile) {
        self.count = Counts::new(&rules, &self.exps, &self.v.objects, self.cfg.zeta);
        self.rules = rules;
        self.model = None;
        self.vi = None;
        self.det = None;
        self.sub_vi = None;
    }

    /// The agent on a changed task (same fluents and actions): what it
    /// has seen and its library of dangerous literals go with it, and it
    /// relearns from all of it before it next acts.
    pub(super) fn moved_to(self, task: &'t GroundTask) -> Result<Agent<'t>, RlError> {
        let same = |a: &[relplan_task::ground::Fluent], b: &[relplan_task::ground::Fluent]| {
            a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.name == y.name)
        };
        if !same(&self.task.state, &task.state) || !same(&self.task.actions, &task.actions) {
            return Err(RlError::Setup(format!(
                "{} and {} differ in their state fluents or actions: the agent cannot carry what it learned from one to the other",
                self.task.instance, task.instance
            )));
        }
        let mut next = Agent::new(task, self.cfg)?;
        next.refusals = self.refusals;
        next.refused = self.refused;
        next.exps = self.exps;
        next.dangerous = self.dangerous;
        Ok(next)
    }

    /// The world refused action `a` in state `s`.
    pub(super) fn refuse(&mut self, s: &[f64], a: usize) {
        let here = self.refused.entry(bits(s)).or_default();
        if !here.contains(&a) {
            here.push(a);
            self.refusals.push((s.to_vec(), a));
        }
    }

    /// Tells a rule model for value iteration, UCT or the determinized
    /// search the refusals it has not been told yet.
    pub(super) fn tell_refusals(&self, vi: &mut vi::RuleVi) {
        for (s, a) in &self.refusals[vi.refusals_given()..] {
            vi.refuse(s, *a);
        }
    }

    /// The actions the world refused in the state `belief` is sure of (a
    /// plan from it must not start with them).
    pub(super) fn refused_at(&self, belief: &[f64]) -> Vec<usize> {
        belief
            .get(..self.task.state.len())
            .and_then(|s| self.refused.get(&bits(s)))
            .cloned()
            .unwrap_or_default()
    }

    /// The planning model of the current rules (every task action is a
    /// model action, with the same index), built once per rule set.
    pub(super) fn model(&mut self) -> Result<&mut RuleModel<'t>, RlError> {
        if self.model.is_none() {
            let mut m = RuleModel::with_all_actions(self.task, &self.rules)?;
            m.set_known_fluents(&self.goal.into_iter().collect::<Vec<_>>());
            m.set_episode_end(self.goal);
            self.model = Some(m);
        }
        Ok(self.model.as_mut().expect("just built"))
    }

    pub(super) fn k(&self, ns: &NState, a: usize) -> usize {
        if let Learner::Thesis(_) = self.cfg.learner {
            let lits: Vec<String> = ns
                .iter()
                .map(|(n, args)| {
                    if args.is_empty() {
                        n.clone()
                    } else {
                        format!("{n}({})", args.join(", "))
                    }
                })
                .collect();
            return self
                .thesis
                .as_ref()
                .map_or(0, |m| m.k(&lits, &self.task.actions[a].name));
        }
        let atom = &self.v.atoms[a];
        self.count
            .get(&parts(&self.rules, ns, atom, &self.v.objects), &atom.0)
    }

    /// The extra reward of a step of action `a` whose effect `parts` give
    /// ([`parts`]): R_max when planning is optimistic and one of their
    /// rules is known fewer than ζ times. A default part (no learned rule
    /// covers the step, or one of its objects) counts only `here`, in the
    /// state the agent is in: elsewhere no rule says the step would do
    /// anything, and in states the rules only imagine (after a break, the
    /// objects gone) the agent would never be able to try it.
    pub(super) fn bonus(&self, parts: &[Part], a: usize, here: bool) -> f64 {
        if !self.optimistic {
            return 0.0;
        }
        let symbol = &self.v.atoms[a].0;
        let k = if here {
            self.count.get(parts, symbol)
        } else {
            self.count.get_rules(parts, symbol)
        };
        if k < self.cfg.zeta {
            self.cfg.rmax
        } else {
            0.0
        }
    }

    /// Whether the next plan is PRADA's.
    pub(super) fn prada_plans(&self) -> bool {
        self.cfg.planner == Planner::Prada
            || (self.cfg.planner == Planner::Auto
                && self
                    .vi_failed
                    .is_some_and(|n| self.exps.len() < 2 * n.max(10)))
    }

    /// R_max on the rules and default rules known fewer than ζ times (or
    /// no bonus at all), in PRADA's model when PRADA plans (value
    /// iteration and UCT read [`Agent::bonus`] as they go).
    pub(super) fn set_bonus(&mut self, optimistic: bool) -> Result<(), RlError> {
        self.optimistic = optimistic;
        if !self.prada_plans() {
            return Ok(());
        }
        let one = |p: Part, a: usize| self.bonus(&[p], a, true);
        // A rule's bonus, wherever it applies (PRADA keeps the refused
        // actions from its first step).
        let per_rule: Vec<f64> = (0..self.rules.rules.len())
            .map(|i| {
                let k = self.count.part(Part::Rule(i), "");
                if self.optimistic && k < self.cfg.zeta {
                    self.cfg.rmax
                } else {
                    0.0
                }
            })
            .collect();
        let per_action: Vec<f64> = (0..self.v.atoms.len())
            .map(|a| one(Part::Default, a).max(one(Part::EachDefault, a)))
            .collect();
        let m = self.model()?;
        Ok(
            m.set_bonus(&|i| per_rule.get(i).copied().unwrap_or(0.0), &|a| {
                per_action[a]
            })?,
        )
    }
}
