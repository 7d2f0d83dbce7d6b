//! PRADA and A-PRADA (Lang & Toussaint 2010), the planner of Martínez
//! (2016) chapter 3, as `../shared/design/algorithms.md` §2 specifies them
//! from libPRADA.
//!
//! PRADA samples whole action sequences and scores each by approximate
//! inference: a *belief* gives every ground boolean fluent its probability
//! of being true, the fluents taken as independent, and each sampled action
//! moves the belief forward. The best-scoring sequence is the plan.
//!
//! One planner, two models behind [`BeliefModel`]:
//! - [`RuleModel`]: NDR rules (with their noise outcome, read as no change)
//!   grounded over the task's objects, with PRADA's update: the probability
//!   that a rule is the unique covering one, `u_r = φ_r Π (1 − φ_r')`, and
//!   `P'(v) = P(v) + Σ_r u_r (I_r(v) − (I_r(v) + I_r(¬v)) P(v))`.
//! - [`DbnModel`]: the grounded DBN of an RDDL or PPDDL task, through the
//!   factored frontier of [`Frontier`].
//!
//! A plan's value is `Σ_t γ^t r_t` over the horizon, `r_t` the expected
//! reward of step t: the task's reward over the belief (each term's
//! expectation), or, with a goal, the probability of the goal's literal
//! list after the step (libPRADA's literal-list reward, counted on arrival
//! as RDDL counts a goal read primed). A sequence that ends early is
//! padded with doing nothing, so a short plan does not escape the costs of
//! the steps it leaves out.
//!
//! Invariants: a plan is a function of the model, the belief, the
//! parameters and the generator's state (no time limit); every action in
//! a plan is a single task action; "no plan" (do nothing) when no sample
//! beats doing nothing by the threshold.

use crate::PlanError;
use rand::RngExt;
use relplan_front::ndr::{OutcomeKind, RuleFile, Term};
use relplan_task::ground::GroundTask;
use relplan_task::sim::belief::Frontier;
use relplan_task::sim::policy::Policy;
use relplan_task::sim::{SimRng, Simulator};
use rustc_hash::FxHashMap;
use std::sync::Arc;

/// libPRADA's cut: a rule context's running probability below this counts
/// as zero, and so does a rule's probability of being the unique cover.
pub const RULE_MIN_PROB: f64 = 0.03;

/// PRADA's parameters; the defaults are the thesis's (γ = 0.95, 10⁴
/// samples).
#[derive(Clone, Debug, serde::Serialize)]
pub struct Params {
    pub samples: usize,
    /// Plan length (clamped to the steps left); `None`: 10.
    pub horizon: Option<usize>,
    pub discount: f64,
    /// How much a sample must beat doing nothing by to count as a plan.
    pub threshold: f64,
    /// Actions of a plan executed before replanning (thesis §3.4.2: 1, 2
    /// or 3).
    pub replan_every: usize,
    /// A-PRADA's rounds of plan-then-shorten (0: plain PRADA).
    pub refine_rounds: usize,
    /// The NDR rules to plan with; `None`: the task's DBN.
    #[serde(skip)]
    pub rules: Option<Arc<RuleFile>>,
    /// Where the rules were read from, for reports.
    pub rules_path: Option<String>,
    /// Plan for this goal instead of the task's reward.
    pub goal: Option<Vec<GoalLiteral>>,
    /// Value the state a sequence ends in by one more step of doing
    /// nothing, for when the episode goes on after the horizon: a reward
    /// that reads the state (the goal's, a break's) charges an action's
    /// consequences a step later, and without this an action on the
    /// horizon's last step is valued without them.
    pub settle: bool,
}

impl Default for Params {
    fn default() -> Params {
        Params {
            samples: 10_000,
            horizon: None,
            discount: 0.95,
            threshold: 1e-3,
            replan_every: 1,
            refine_rounds: 0,
            rules: None,
            rules_path: None,
            goal: None,
            settle: false,
        }
    }
}

/// What PRADA plans over: a *current belief* (one probability per
/// variable) that the planner moves forward action by action and sends
/// back to the start for every sample, the model's actions (each one task
/// action), and the expected reward of a step.
pub trait BeliefModel {
    /// The number of belief variables.
    fn num_vars(&self) -> usize;
    /// The task action index of each model action.
    fn actions(&self) -> &[usize];
    /// The name of a model action.
    fn action_name(&self, action: usize) -> String;
    /// The belief of an observed task state.
    fn belief_of(&self, state: &[f64]) -> Vec<f64>;
    /// Makes `belief` the current belief and the start.
    fn set_start(&mut self, belief: &[f64]) -> Result<(), String>;
    /// Makes the start the current belief again.
    fn restart(&mut self);
    fn belief(&self) -> &[f64];
    /// PRADA's sampling weight of every action in the current belief.
    fn weights(&mut self) -> Result<&[f64], String>;
    /// Moves the current belief one step under `action` (`None`: doing
    /// nothing); returns the step's expected reward.
    fn advance(&mut self, action: Option<usize>) -> Result<f64, String>;
    /// Whether `action` surely applies in the current belief (A-PRADA keeps
    /// a plan only if its first action has a unique covering rule).
    fn surely_applies(&mut self, action: usize) -> Result<bool, String>;
    /// Plan for a goal instead of the task's reward: the reward of a step
    /// is the probability that every literal holds after it (libPRADA's
    /// literal-list reward).
    fn set_goal(&mut self, literals: &[GoalLiteral]) -> Result<(), String>;
    /// Whether doing nothing leaves the belief as it is (then PRADA values
    /// the rest of a horizon from one step).
    fn noop_is_stationary(&self) -> bool {
        true
    }
}

/// A goal literal: (positive, predicate, arguments).
pub type GoalLiteral = (bool, String, Vec<String>);

/// Parses a goal written as NDR literals: `-dirty(area1) -dirty(area2)`,
/// `on(b1 b2)`, arguments separated by spaces or commas.
pub fn parse_goal(text: &str) -> Result<Vec<GoalLiteral>, String> {
    let mut out = Vec::new();
    let mut rest = text.trim();
    while !rest.is_empty() {
        let (pos, r) = match rest.strip_prefix('-') {
            Some(r) => (false, r),
            None => (true, rest),
        };
        let end = r
            .find(|c: char| c == '(' || c.is_whitespace())
            .unwrap_or(r.len());
        let name = &r[..end];
        if name.is_empty()
            || !name
                .chars()
                .all(|c| c.is_alphanumeric() || c == '_' || c == '-')
        {
            return Err(format!(
                "expected a literal such as `-dirty(area1)`, found `{rest}`"
            ));
        }
        let mut r = &r[end..];
        let mut args = Vec::new();
        if let Some(inner) = r.strip_prefix('(') {
            let close = inner
                .find(')')
                .ok_or_else(|| format!("`{name}(` is not closed: expected `)`"))?;
            args = inner[..close]
                .split(|c: char| c == ',' || c.is_whitespace())
                .filter(|a| !a.is_empty())
                .map(String::from)
                .collect();
            r = &inner[close + 1..];
        }
        out.push((pos, name.to_string(), args));
        rest = r.trim_start();
    }
    if out.is_empty() {
        return Err("the goal has no literal".into());
    }
    Ok(out)
}

fn same_size(belief: &[f64], vars: usize) -> Result<(), String> {
    if belief.len() != vars {
        return Err(format!(
            "a belief of {} variables for a model of {vars}",
            belief.len()
        ));
    }
    Ok(())
}

/// A literal over belief variables: (variable, value).
pub type Lit = (usize, bool);

fn lit_prob(belief: &[f64], (v, pos): Lit) -> f64 {
    if pos {
        belief[v]
    } else {
        1.0 - belief[v]
    }
}

/// One ground NDR rule.
#[derive(Clone, Debug)]
pub struct GroundRule {
    /// The model action.
    pub action: usize,
    /// Context literals over dynamic variables (static ones are folded).
    pub context: Vec<Lit>,
    /// Per variable its outcome mass: (variable, P(set true), P(set false)).
    pub impacts: Vec<(usize, f64, f64)>,
    /// Has a non-empty, non-noise outcome of positive probability.
    pub manipulating: bool,
    /// The abstract rule it grounds (index in the file).
    pub source: usize,
    /// 0 for a rule of the action itself; 1 + o for a per-object rule
    /// grounded on object o (`ndr::semantics`): rules of one group compete
    /// to be the unique cover, groups apply together.
    pub group: usize,
}

fn norm(s: &str) -> String {
    s.to_ascii_lowercase().replace('-', "_")
}

fn key(name: &str, args: &[String]) -> (String, Vec<String>) {
    (norm(name), args.iter().map(|a| norm(a)).collect())
}

/// The task action a rule's ground action names, and its group (see
/// [`GroundRule::group`]): the action itself (group 0), or, for a
/// per-object rule, the action without its last argument o, in group
/// 1 + o's index in `object_of` (normalized names).
fn task_action(
    act_of: &FxHashMap<(String, Vec<String>), usize>,
    object_of: &FxHashMap<String, usize>,
    name: &str,
    mut args: Vec<String>,
) -> Option<(usize, usize)> {
    let name = norm(name);
    if let Some(&ta) = act_of.get(&(name.clone(), args.clone())) {
        return Some((ta, 0));
    }
    let o = args.pop()?;
    if args.contains(&o) {
        return None;
    }
    let &ta = act_of.get(&(name, args))?;
    Some((ta, 1 + object_of.get(&o)?))
}

/// NDR rules grounded over a task's objects: PRADA's model of chapter 3.
pub struct RuleModel<'t> {
    frontier: Frontier<'t>,
    /// Belief variables past the task's state fluents: atoms rules change
    /// that the task does not have, with their initial value.
    extra_init: Vec<f64>,
    extra_names: Vec<String>,
    names: Vec<String>,
    /// The task action of each model action.
    acts: Vec<usize>,
    rules: Vec<GroundRule>,
    by_action: Vec<Vec<usize>>,
    goal: Option<Vec<Lit>>,
    act_buf: Vec<f64>,
    ns: usize,
    /// Per variable, the rules whose context reads it.
    readers: Vec<Vec<usize>>,
    /// The current belief, each rule's φ and u, each action's weight; and
    /// the same at the start.
    cur: Cover,
    start: Cover,
    /// What moved since the start (to restore it cheaply), with marks.
    touched_vars: Vec<usize>,
    touched_rules: Vec<usize>,
    touched_actions: Vec<usize>,
    var_mark: Vec<bool>,
    rule_mark: Vec<bool>,
    action_mark: Vec<bool>,
    dirty_actions: Vec<usize>,
    changed: Vec<(usize, f64)>,
    rule_stamp: Vec<u32>,
    action_stamp: Vec<u32>,
    epoch: u32,
    /// The belief before a step, for rewards that read both sides.
    before: Vec<f64>,
    /// Every rule's context, flattened: `ctx[ctx_at[r]..ctx_at[r + 1]]`.
    ctx: Vec<(u32, bool)>,
    ctx_at: Vec<u32>,
    /// R-MAX's optimism (see [`RuleModel::set_bonus`]): the extra reward of
    /// applying each ground rule, and of each action's default rule.
    bonus: Vec<f64>,
    default_bonus: Vec<f64>,
    /// Model actions the planner may not choose (dead-end avoidance's
    /// "replan without r").
    forbidden: Vec<bool>,
    /// Model actions never chosen first ([`RuleModel::set_refused`]).
    refused: Vec<bool>,
    /// State fluents that follow the task's own cpfs instead of the rules.
    known: Vec<usize>,
    /// The known fluent whose next value says the episode has ended (see
    /// [`RuleModel::set_episode_end`]).
    ends_at: Option<usize>,
    /// Steps advanced since the start belief (default rules earn their
    /// bonus on the first only).
    depth: usize,
}

/// A belief with every rule's cover probabilities and every action's weight.
#[derive(Clone, Default)]
struct Cover {
    b: Vec<f64>,
    phi: Vec<f64>,
    u: Vec<f64>,
    w: Vec<f64>,
}

impl<'t> RuleModel<'t> {
    /// Grounds `rules` over the objects of `task`. Rule atoms name task
    /// fluents (`-` and `_` are the same, case is ignored); an atom of a
    /// predicate no rule changes and the task does not have as a state
    /// fluent is static, true when a non-fluent of the instance says so.
    /// Ground rules whose action is not a task action are dropped.
    pub fn new(task: &'t GroundTask, rules: &RuleFile) -> Result<RuleModel<'t>, PlanError> {
        RuleModel::build(task, rules, false)
    }

    /// As [`RuleModel::new`], but every task action is a model action, in
    /// the task's order (model action i is task action i), also those no
    /// rule grounds to: a learner's model must be able to try what it has
    /// not seen yet (see [`RuleModel::set_bonus`]).
    pub fn with_all_actions(
        task: &'t GroundTask,
        rules: &RuleFile,
    ) -> Result<RuleModel<'t>, PlanError> {
        RuleModel::build(task, rules, true)
    }

    fn build(
        task: &'t GroundTask,
        rules: &RuleFile,
        all_actions: bool,
    ) -> Result<RuleModel<'t>, PlanError> {
        let frontier = Frontier::new(task).map_err(PlanError::Unsupported)?;
        let ns = task.state.len();
        let mut var_of: FxHashMap<(String, Vec<String>), usize> = FxHashMap::default();
        for (i, f) in task.state.iter().enumerate() {
            var_of.insert(key(&f.fluent, &f.args), i);
        }
        let mut statics: std::collections::HashSet<(String, Vec<String>)> = Default::default();
        for nf in &task.non_fluents {
            if nf.value != 0.0 {
                statics.insert(key(&nf.fluent.fluent, &nf.fluent.args));
            }
        }
        let mut act_of: FxHashMap<(String, Vec<String>), usize> = FxHashMap::default();
        for (i, a) in task.actions.iter().enumerate() {
            act_of.insert(key(&a.fluent, &a.args), i);
        }
        let dynamic: std::collections::HashSet<String> = rules
            .rules
            .iter()
            .flat_map(|r| r.outcomes.iter())
            .filter_map(|o| match &o.kind {
                OutcomeKind::Changes(ls) => Some(ls.iter().map(|l| norm(&l.atom.name))),
                _ => None,
            })
            .flatten()
            .collect();
        let objects: Vec<String> = task
            .symbols
            .iter()
            .filter(|s| !s.starts_with('@'))
            .cloned()
            .collect();
        let object_of: FxHashMap<String, usize> = objects
            .iter()
            .enumerate()
            .map(|(i, o)| (norm(o), i))
            .collect();
        let mut m = RuleModel {
            frontier,
            extra_init: Vec::new(),
            extra_names: Vec::new(),
            names: Vec::new(),
            acts: Vec::new(),
            rules: Vec::new(),
            by_action: Vec::new(),
            goal: None,
            act_buf: task.noop(),
            ns,
            readers: Vec::new(),
            cur: Cover::default(),
            start: Cover::default(),
            touched_vars: Vec::new(),
            touched_rules: Vec::new(),
            touched_actions: Vec::new(),
            var_mark: Vec::new(),
            rule_mark: Vec::new(),
            action_mark: Vec::new(),
            dirty_actions: Vec::new(),
            changed: Vec::new(),
            rule_stamp: Vec::new(),
            action_stamp: Vec::new(),
            epoch: 0,
            before: Vec::new(),
            ctx: Vec::new(),
            ctx_at: vec![0],
            bonus: Vec::new(),
            default_bonus: Vec::new(),
            forbidden: Vec::new(),
            refused: Vec::new(),
            known: Vec::new(),
            ends_at: None,
            depth: 0,
        };
        let mut model_action: FxHashMap<usize, usize> = FxHashMap::default();
        if all_actions {
            for (i, a) in task.actions.iter().enumerate() {
                model_action.insert(i, i);
                m.acts.push(i);
                m.names.push(a.name.clone());
            }
        }
        for (ri, r) in rules.rules.iter().enumerate() {
            if r.is_default() {
                continue;
            }
            // Variables: the action's first, then the context's deictic ones.
            let mut vars: Vec<String> = Vec::new();
            let push = |t: &Term, vars: &mut Vec<String>| {
                if let Term::Var(v) = t {
                    if !vars.contains(v) {
                        vars.push(v.clone());
                    }
                }
            };
            for t in &r.action.args {
                push(t, &mut vars);
            }
            let n_action_vars = vars.len();
            for l in &r.context {
                for t in &l.atom.args {
                    push(t, &mut vars);
                }
            }
            let mut binding: Vec<Option<usize>> = vec![None; vars.len()];
            let ground_args = |args: &[Term], binding: &[Option<usize>]| -> Option<Vec<String>> {
                args.iter()
                    .map(|t| match t {
                        Term::Const(c) => Some(norm(c)),
                        Term::Var(v) => {
                            let i = vars.iter().position(|w| w == v)?;
                            binding[i].map(|o| norm(&objects[o]))
                        }
                    })
                    .collect()
            };
            // Depth-first over injective bindings, folding static literals
            // as soon as their variables are bound.
            let mut stack: Vec<usize> = vec![0];
            let mut depth = 0usize;
            loop {
                if depth == vars.len() {
                    // A complete binding.
                    let args = ground_args(&r.action.args, &binding).unwrap_or_default();
                    if let Some((ta, group)) =
                        task_action(&act_of, &object_of, &r.action.name, args)
                    {
                        if let Some(mut g) = m.ground_rule(
                            r,
                            ri,
                            ta,
                            &binding,
                            &ground_args,
                            &var_of,
                            &statics,
                            &dynamic,
                            &mut model_action,
                        ) {
                            g.group = group;
                            m.rules.push(g);
                        }
                    }
                    if depth == 0 {
                        break;
                    }
                    depth -= 1;
                    binding[depth] = None;
                    stack.truncate(depth + 1);
                    stack[depth] += 1;
                    continue;
                }
                let next = stack[depth];
                if next >= objects.len() {
                    if depth == 0 {
                        break;
                    }
                    stack.pop();
                    depth -= 1;
                    binding[depth] = None;
                    stack[depth] += 1;
                    continue;
                }
                if binding[..depth].contains(&Some(next)) {
                    stack[depth] += 1;
                    continue;
                }
                binding[depth] = Some(next);
                // Prune: a static context literal fully bound and false, or
                // the action's arguments bound to a non-action.
                let mut ok = true;
                if depth + 1 == n_action_vars {
                    let args = ground_args(&r.action.args, &binding).unwrap_or_default();
                    ok = task_action(&act_of, &object_of, &r.action.name, args).is_some();
                }
                if ok {
                    for l in &r.context {
                        let name = norm(&l.atom.name);
                        if dynamic.contains(&name) {
                            continue;
                        }
                        if let Some(args) = ground_args(&l.atom.args, &binding) {
                            let k = (name, args);
                            if var_of.contains_key(&k) {
                                continue;
                            }
                            if statics.contains(&k) != l.positive {
                                ok = false;
                                break;
                            }
                        }
                    }
                }
                if !ok {
                    binding[depth] = None;
                    stack[depth] += 1;
                    continue;
                }
                depth += 1;
                stack.push(0);
            }
        }
        m.by_action = vec![Vec::new(); m.acts.len()];
        let nv = ns + m.extra_init.len();
        m.readers = vec![Vec::new(); nv];
        for (i, g) in m.rules.iter().enumerate() {
            m.by_action[g.action].push(i);
            for &(v, _) in &g.context {
                if !m.readers[v].contains(&i) {
                    m.readers[v].push(i);
                }
            }
        }
        m.var_mark = vec![false; nv];
        m.rule_mark = vec![false; m.rules.len()];
        m.rule_stamp = vec![0; m.rules.len()];
        m.action_stamp = vec![0; m.acts.len()];
        for g in &m.rules {
            m.ctx.extend(g.context.iter().map(|&(v, p)| (v as u32, p)));
            m.ctx_at.push(m.ctx.len() as u32);
        }
        m.action_mark = vec![false; m.acts.len()];
        m.bonus = vec![0.0; m.rules.len()];
        m.default_bonus = vec![0.0; m.acts.len()];
        m.forbidden = vec![false; m.acts.len()];
        m.refused = vec![false; m.acts.len()];
        let b = m.belief_of(&task.init);
        m.set_start(&b).map_err(PlanError::Unsupported)?;
        Ok(m)
    }

    #[allow(clippy::too_many_arguments)]
    fn ground_rule(
        &mut self,
        r: &relplan_front::ndr::NdrRule,
        source: usize,
        task_action: usize,
        binding: &[Option<usize>],
        ground_args: &dyn Fn(&[Term], &[Option<usize>]) -> Option<Vec<String>>,
        var_of: &FxHashMap<(String, Vec<String>), usize>,
        statics: &std::collections::HashSet<(String, Vec<String>)>,
        dynamic: &std::collections::HashSet<String>,
        model_action: &mut FxHashMap<usize, usize>,
    ) -> Option<GroundRule> {
        let mut context = Vec::new();
        for l in &r.context {
            let k = (norm(&l.atom.name), ground_args(&l.atom.args, binding)?);
            match self.var(&k, var_of, statics, dynamic) {
                Some(v) => context.push((v, l.positive)),
                None if statics.contains(&k) == l.positive => {}
                None => return None,
            }
        }
        let mut impacts: Vec<(usize, f64, f64)> = Vec::new();
        let mut manipulating = false;
        for o in &r.outcomes {
            let OutcomeKind::Changes(ls) = &o.kind else {
                continue;
            };
            if o.prob > 0.0 && !ls.is_empty() {
                manipulating = true;
            }
            for l in ls {
                let k = (norm(&l.atom.name), ground_args(&l.atom.args, binding)?);
                let v = self.var(&k, var_of, statics, dynamic)?;
                let e = match impacts.iter_mut().find(|e| e.0 == v) {
                    Some(e) => e,
                    None => {
                        impacts.push((v, 0.0, 0.0));
                        impacts.last_mut().expect("pushed")
                    }
                };
                if l.positive {
                    e.1 += o.prob;
                } else {
                    e.2 += o.prob;
                }
            }
        }
        let n = self.acts.len();
        let action = *model_action.entry(task_action).or_insert(n);
        if action == n {
            self.acts.push(task_action);
            let t = self.frontier.sim.task;
            self.names.push(t.actions[task_action].name.clone());
        }
        Some(GroundRule {
            action,
            context,
            impacts,
            manipulating,
            source,
            group: 0,
        })
    }

    /// The belief variable of a ground atom, creating one for an atom
    /// rules change that the task lacks; `None` for a static atom.
    fn var(
        &mut self,
        k: &(String, Vec<String>),
        var_of: &FxHashMap<(String, Vec<String>), usize>,
        statics: &std::collections::HashSet<(String, Vec<String>)>,
        dynamic: &std::collections::HashSet<String>,
    ) -> Option<usize> {
        if let Some(&v) = var_of.get(k) {
            return Some(v);
        }
        if !dynamic.contains(&k.0) {
            return None;
        }
        // Extra variables are few; a linear search keeps `var_of` shared.
        let name = format!("{}({})", k.0, k.1.join(", "));
        if let Some(i) = self.extra_names.iter().position(|n| *n == name) {
            return Some(self.ns + i);
        }
        self.extra_init.push(statics.contains(k) as u8 as f64);
        self.extra_names.push(name);
        Some(self.ns + self.extra_init.len() - 1)
    }

    /// The ground rules.
    pub fn ground_rules(&self) -> &[GroundRule] {
        &self.rules
    }

    /// R-MAX's optimism for rules the agent does not know well enough
    /// (thesis Alg. 6, V-MIN; and REX's R-MAX variant): applying a ground
    /// rule of abstract rule `i` earns `per_rule(i)` more (weighted by the
    /// probability that it is the unique cover), and doing an action whose
    /// rules' contexts do not hold (its default rule) as the first step of
    /// a plan earns `per_action_default(task action)` more, weighted by
    /// 1 − Σ φ_r (not
    /// by 1 − Σ u_r: complementary contexts over an uncertain variable
    /// would leave mass on the default rule that no state has). An action
    /// with a bonus is sampled by PRADA even when it changes nothing.
    /// Resets the belief to the start's.
    pub fn set_bonus(
        &mut self,
        per_rule: &dyn Fn(usize) -> f64,
        per_action_default: &dyn Fn(usize) -> f64,
    ) -> Result<(), String> {
        self.bonus = self.rules.iter().map(|g| per_rule(g.source)).collect();
        self.default_bonus = self.acts.iter().map(|&a| per_action_default(a)).collect();
        let b = self.start.b.clone();
        self.set_start(&b)
    }

    /// State fluents whose next value comes from the task's cpf rather than
    /// from the rules: the bookkeeping of the reward (a goal's
    /// `goal-reward-received` marker), which belongs with the reward the
    /// planner is given, not with the dynamics it learns.
    pub fn set_known_fluents(&mut self, fluents: &[usize]) {
        self.known = fluents.iter().copied().filter(|&v| v < self.ns).collect();
        self.ends_at = self.ends_at.filter(|v| self.known.contains(v));
    }

    /// The episode ends where known fluent `v` (the goal's marker, set the
    /// step after the goal holds) is set next: a step's bonus counts only
    /// as likely as the episode has not ended before it, so that unknown
    /// rules planned after the goal earn nothing (they would never be
    /// tried). `v` must be a known fluent ([`Self::set_known_fluents`]).
    pub fn set_episode_end(&mut self, v: Option<usize>) {
        self.ends_at = v.filter(|v| self.known.contains(v));
    }

    /// Keeps the planner from choosing these model actions (all others
    /// allowed). Resets the belief to the start's.
    pub fn set_forbidden(&mut self, actions: &[usize]) -> Result<(), String> {
        mark(&mut self.forbidden, actions);
        let b = self.start.b.clone();
        self.set_start(&b)
    }

    /// Keeps the planner from choosing these model actions first, in the
    /// start belief (the world refused them in the state the agent is
    /// in). At later steps an action's weight is what the rules give once
    /// a step has changed what they read; a step that changes none of it
    /// leaves the weight at 0. Resets the belief to the start's.
    pub fn set_refused(&mut self, actions: &[usize]) -> Result<(), String> {
        mark(&mut self.refused, actions);
        let b = self.start.b.clone();
        self.set_start(&b)
    }

    /// The ground rule that surely covers model action `a` in the current
    /// belief, if one does.
    pub fn sure_cover(&self, a: usize) -> Option<usize> {
        self.by_action
            .get(a)?
            .iter()
            .copied()
            .find(|&r| self.cur.u[r] >= 1.0 - 1e-9)
    }

    /// The display name of a belief variable (`vehicle-at(l-1-1)`).
    pub fn var_name(&self, v: usize) -> String {
        if v < self.ns {
            self.frontier.sim.task.state[v].name.clone()
        } else {
            self.extra_names[v - self.ns].clone()
        }
    }

    /// The number of the task's state fluents (the first belief variables).
    pub fn num_state_vars(&self) -> usize {
        self.ns
    }

    /// The expected bonus of doing model action `a` in the current belief.
    fn bonus_of(&self, a: usize) -> f64 {
        let mut covered = 0.0;
        let mut x = 0.0;
        // Per-object groups: the most any one of them pays (R_max is paid
        // once for a step, however many of its parts are unknown).
        let mut each: Vec<(usize, f64, f64)> = Vec::new();
        for &r in &self.by_action[a] {
            let g = self.rules[r].group;
            if g == 0 {
                covered += self.cur.phi[r];
                x += self.cur.u[r] * self.bonus[r];
                continue;
            }
            match each.iter_mut().find(|e| e.0 == g) {
                Some(e) => {
                    e.1 += self.cur.phi[r];
                    e.2 += self.cur.u[r] * self.bonus[r];
                }
                None => each.push((g, self.cur.phi[r], self.cur.u[r] * self.bonus[r])),
            }
        }
        // A default rule (no learned rule covers the step) earns its bonus
        // in the start belief only, where the agent is and knows what it
        // can do; later, no rule says the step would do anything.
        let default = if self.depth == 0 {
            self.default_bonus[a]
        } else {
            0.0
        };
        let own = x + (1.0 - covered).max(0.0) * default;
        each.iter()
            .map(|&(_, c, x)| x + (1.0 - c).max(0.0) * default)
            .fold(own, f64::max)
    }

    /// φ_r of one rule in the current belief, cut at [`RULE_MIN_PROB`].
    fn phi(&self, r: usize) -> f64 {
        let mut phi = 1.0;
        let (lo, hi) = (self.ctx_at[r] as usize, self.ctx_at[r + 1] as usize);
        for &(v, pos) in &self.ctx[lo..hi] {
            phi *= lit_prob(&self.cur.b, (v as usize, pos));
            if phi < RULE_MIN_PROB {
                return 0.0;
            }
        }
        phi
    }

    /// u_r (the probability each rule of `a` is the unique cover, cut at
    /// [`RULE_MIN_PROB`]) and the weight of `a`, from the rules' φ.
    fn recover(&mut self, a: usize, mark: bool) {
        let mut w = 0.0;
        for i in 0..self.by_action[a].len() {
            let r = self.by_action[a][i];
            let mut u = self.cur.phi[r];
            if u > 0.0 {
                let g = self.rules[r].group;
                for &r2 in &self.by_action[a] {
                    if r2 != r && self.rules[r2].group == g {
                        u *= 1.0 - self.cur.phi[r2];
                    }
                }
            }
            let u = if u < RULE_MIN_PROB { 0.0 } else { u };
            if mark && !self.rule_mark[r] {
                self.rule_mark[r] = true;
                self.touched_rules.push(r);
            }
            self.cur.u[r] = u;
            if self.rules[r].manipulating || self.bonus.get(r).is_some_and(|&b| b != 0.0) {
                w += u;
            }
        }
        if self.default_bonus.get(a).is_some_and(|&b| b != 0.0) {
            let covered: f64 = self.by_action[a]
                .iter()
                .filter(|&&r| self.rules[r].group == 0)
                .map(|&r| self.cur.phi[r])
                .sum();
            w += (1.0 - covered).max(0.0);
        }
        // Per-object groups each add their chance of doing something.
        w = w.min(1.0);
        if mark && !self.action_mark[a] {
            self.action_mark[a] = true;
            self.touched_actions.push(a);
        }
        if self.forbidden.get(a).copied().unwrap_or(false)
            || (self.depth == 0 && self.refused.get(a).copied().unwrap_or(false))
        {
            w = 0.0;
        }
        self.cur.w[a] = w;
    }

    /// The expected reward of a step from `before` (`None`: the current
    /// belief) under `action` to the current belief.
    fn reward(&mut self, before: Option<&[f64]>, action: Option<usize>) -> Result<f64, String> {
        if let Some(goal) = &self.goal {
            return Ok(goal.iter().map(|&l| lit_prob(&self.cur.b, l)).product());
        }
        // `act_buf` is noop between calls: set the one action, then unset it.
        let task = self.frontier.sim.task;
        let ta = action.map(|a| self.acts[a]);
        if let Some(i) = ta {
            self.act_buf[i] = 1.0;
        }
        let ns = self.ns;
        let next = &self.cur.b[..ns];
        let r = self
            .frontier
            .reward(before.map_or(next, |b| &b[..ns]), &self.act_buf, next);
        if let Some(i) = ta {
            self.act_buf[i] = task.actions[i].default;
        }
        r
    }
}

impl BeliefModel for RuleModel<'_> {
    fn num_vars(&self) -> usize {
        self.ns + self.extra_init.len()
    }
    fn actions(&self) -> &[usize] {
        &self.acts
    }
    fn action_name(&self, action: usize) -> String {
        self.names[action].clone()
    }
    fn belief_of(&self, state: &[f64]) -> Vec<f64> {
        let mut b = Frontier::point(state);
        b.extend_from_slice(&self.extra_init);
        b
    }
    fn set_start(&mut self, belief: &[f64]) -> Result<(), String> {
        same_size(belief, self.num_vars())?;
        self.cur.b = belief.to_vec();
        self.cur.phi = (0..self.rules.len()).map(|r| self.phi(r)).collect();
        self.cur.u = vec![0.0; self.rules.len()];
        self.cur.w = vec![0.0; self.acts.len()];
        self.depth = 0;
        for a in 0..self.acts.len() {
            self.recover(a, false);
        }
        self.start = self.cur.clone();
        for &v in &self.touched_vars {
            self.var_mark[v] = false;
        }
        for &r in &self.touched_rules {
            self.rule_mark[r] = false;
        }
        for &a in &self.touched_actions {
            self.action_mark[a] = false;
        }
        self.touched_vars.clear();
        self.touched_rules.clear();
        self.touched_actions.clear();
        Ok(())
    }
    fn restart(&mut self) {
        self.depth = 0;
        for &v in &self.touched_vars {
            self.cur.b[v] = self.start.b[v];
            self.var_mark[v] = false;
        }
        for &r in &self.touched_rules {
            self.cur.phi[r] = self.start.phi[r];
            self.cur.u[r] = self.start.u[r];
            self.rule_mark[r] = false;
        }
        for &a in &self.touched_actions {
            self.cur.w[a] = self.start.w[a];
            self.action_mark[a] = false;
        }
        self.touched_vars.clear();
        self.touched_rules.clear();
        self.touched_actions.clear();
    }
    fn belief(&self) -> &[f64] {
        &self.cur.b
    }
    fn weights(&mut self) -> Result<&[f64], String> {
        Ok(&self.cur.w)
    }
    fn advance(&mut self, action: Option<usize>) -> Result<f64, String> {
        // The new values of the variables the action's rules touch, all
        // from the old belief.
        self.changed.clear();
        let mut bonus = action.map_or(0.0, |a| self.bonus_of(a));
        self.depth += 1;
        if let Some(a) = action {
            for &r in &self.by_action[a] {
                let u = self.cur.u[r];
                if u == 0.0 {
                    continue;
                }
                for &(v, on, off) in &self.rules[r].impacts {
                    let d = u * (on - (on + off) * self.cur.b[v]);
                    match self.changed.iter_mut().find(|e| e.0 == v) {
                        Some(e) => e.1 += d,
                        None => self.changed.push((v, d)),
                    }
                }
            }
        }
        if !self.known.is_empty() {
            let ta = action.map(|a| self.acts[a]);
            if let Some(i) = ta {
                self.act_buf[i] = 1.0;
            }
            for k in 0..self.known.len() {
                let v = self.known[k];
                let p = self
                    .frontier
                    .next_marginal(&self.cur.b[..self.ns], &self.act_buf, v);
                let p = match p {
                    Ok(p) => p,
                    Err(e) => {
                        if let Some(i) = ta {
                            self.act_buf[i] = self.frontier.sim.task.actions[i].default;
                        }
                        return Err(e);
                    }
                };
                if self.ends_at == Some(v) {
                    // Set next: the episode had ended by this step.
                    bonus *= 1.0 - p;
                }
                let d = p - self.cur.b[v];
                self.changed.retain(|e| e.0 != v);
                self.changed.push((v, d));
            }
            if let Some(i) = ta {
                self.act_buf[i] = self.frontier.sim.task.actions[i].default;
            }
        }
        let r = if self.goal.is_some() {
            // A goal is valued on the belief after the step alone.
            self.apply_changes();
            self.reward(None, action)
        } else if self.frontier.reward_reads_next() {
            let mut before = std::mem::take(&mut self.before);
            before.clone_from(&self.cur.b);
            self.apply_changes();
            let r = self.reward(Some(&before), action);
            self.before = before;
            r
        } else {
            // The reward reads the state before the step only.
            let r = self.reward(None, action);
            self.apply_changes();
            r
        };
        r.map(|r| r + bonus)
    }
    fn noop_is_stationary(&self) -> bool {
        self.known.is_empty()
    }
    fn surely_applies(&mut self, action: usize) -> Result<bool, String> {
        Ok(self.by_action[action]
            .iter()
            .any(|&r| self.cur.u[r] >= 1.0 - 1e-9))
    }
    fn set_goal(&mut self, literals: &[GoalLiteral]) -> Result<(), String> {
        let mut goal = Vec::new();
        for (pos, name, args) in literals {
            let k = key(name, args);
            let v = (0..self.ns)
                .find(|&i| {
                    let f = &self.frontier.sim.task.state[i];
                    key(&f.fluent, &f.args) == k
                })
                .or_else(|| {
                    let name = format!("{}({})", k.0, k.1.join(", "));
                    self.extra_names
                        .iter()
                        .position(|n| *n == name)
                        .map(|i| self.ns + i)
                })
                .ok_or_else(|| format!("the goal names `{name}`, which is not a fluent"))?;
            goal.push((v, *pos));
        }
        self.goal = Some(goal);
        Ok(())
    }
}

impl RuleModel<'_> {
    /// Applies `self.changed` to the current belief, then brings φ, u and
    /// the weights of the rules that read a changed variable up to date.
    fn apply_changes(&mut self) {
        let mut changed = std::mem::take(&mut self.changed);
        changed.retain(|&(v, d)| {
            let x = (self.cur.b[v] + d).clamp(0.0, 1.0);
            if x == self.cur.b[v] {
                return false;
            }
            if !self.var_mark[v] {
                self.var_mark[v] = true;
                self.touched_vars.push(v);
            }
            self.cur.b[v] = x;
            true
        });
        // Each rule and action once per step (stamped with the step's epoch).
        self.epoch = self.epoch.wrapping_add(1);
        if self.epoch == 0 {
            self.rule_stamp.fill(0);
            self.action_stamp.fill(0);
            self.epoch = 1;
        }
        let epoch = self.epoch;
        self.dirty_actions.clear();
        for &(v, _) in &changed {
            for i in 0..self.readers[v].len() {
                let r = self.readers[v][i];
                if self.rule_stamp[r] == epoch {
                    continue;
                }
                self.rule_stamp[r] = epoch;
                let phi = self.phi(r);
                if phi != self.cur.phi[r] {
                    if !self.rule_mark[r] {
                        self.rule_mark[r] = true;
                        self.touched_rules.push(r);
                    }
                    self.cur.phi[r] = phi;
                    let a = self.rules[r].action;
                    if self.action_stamp[a] != epoch {
                        self.action_stamp[a] = epoch;
                        self.dirty_actions.push(a);
                    }
                }
            }
        }
        for i in 0..self.dirty_actions.len() {
            let a = self.dirty_actions[i];
            self.recover(a, true);
        }
        self.changed = changed;
    }
}

/// The grounded DBN of a task as PRADA's model: every single action that
/// can change something, weighted by the probability that its
/// preconditions hold, and the factored frontier.
pub struct DbnModel<'t> {
    frontier: Frontier<'t>,
    acts: Vec<usize>,
    act_buf: Vec<f64>,
    cur: Vec<f64>,
    start: Vec<f64>,
    next: Vec<f64>,
    w: Vec<f64>,
    /// Whether `w` is that of the current belief.
    w_valid: bool,
    /// The weights of the start belief, once computed.
    start_w: Option<Vec<f64>>,
    goal: Option<Vec<Lit>>,
}

impl<'t> DbnModel<'t> {
    pub fn new(task: &'t GroundTask) -> Result<DbnModel<'t>, PlanError> {
        let frontier = Frontier::new(task).map_err(PlanError::Unsupported)?;
        // Actions that no cpf and no reward term reads can change nothing.
        let mut read = vec![false; task.actions.len()];
        for code in task
            .interm_cpfs
            .iter()
            .chain(&task.next_cpfs)
            .chain(&task.reward)
        {
            for op in &code.ops {
                if let relplan_task::ground::Op::Action(i) = op {
                    read[*i as usize] = true;
                }
            }
        }
        let acts: Vec<usize> = (0..task.actions.len()).filter(|&i| read[i]).collect();
        let n = acts.len();
        let init = Frontier::point(&task.init);
        Ok(DbnModel {
            frontier,
            acts,
            act_buf: task.noop(),
            cur: init.clone(),
            start: init,
            next: vec![0.0; task.state.len()],
            w: vec![0.0; n],
            w_valid: false,
            start_w: None,
            goal: None,
        })
    }

    fn load_action(&mut self, action: Option<usize>) {
        for (o, a) in self.act_buf.iter_mut().zip(&self.frontier.sim.task.actions) {
            *o = a.default;
        }
        if let Some(a) = action {
            self.act_buf[self.acts[a]] = 1.0;
        }
    }
}

impl BeliefModel for DbnModel<'_> {
    fn num_vars(&self) -> usize {
        self.frontier.sim.task.state.len()
    }
    fn actions(&self) -> &[usize] {
        &self.acts
    }
    fn action_name(&self, action: usize) -> String {
        self.frontier.sim.task.actions[self.acts[action]]
            .name
            .clone()
    }
    fn belief_of(&self, state: &[f64]) -> Vec<f64> {
        Frontier::point(state)
    }
    fn set_start(&mut self, belief: &[f64]) -> Result<(), String> {
        same_size(belief, self.num_vars())?;
        self.start = belief.to_vec();
        self.cur.copy_from_slice(belief);
        self.start_w = None;
        self.w_valid = false;
        Ok(())
    }
    fn restart(&mut self) {
        self.cur.copy_from_slice(&self.start);
        match &self.start_w {
            Some(w) => {
                self.w.copy_from_slice(w);
                self.w_valid = true;
            }
            None => self.w_valid = false,
        }
    }
    fn belief(&self) -> &[f64] {
        &self.cur
    }
    fn weights(&mut self) -> Result<&[f64], String> {
        if !self.w_valid {
            for a in 0..self.acts.len() {
                self.load_action(Some(a));
                self.w[a] = self.frontier.legal_probability(&self.cur, &self.act_buf)?;
            }
            self.w_valid = true;
            if self.start_w.is_none() && self.cur == self.start {
                self.start_w = Some(self.w.clone());
            }
        }
        Ok(&self.w)
    }
    fn advance(&mut self, action: Option<usize>) -> Result<f64, String> {
        self.load_action(action);
        let r = self
            .frontier
            .step(&self.cur, &self.act_buf, &mut self.next)?;
        std::mem::swap(&mut self.cur, &mut self.next);
        self.w_valid = false;
        Ok(match &self.goal {
            Some(g) => g.iter().map(|&l| lit_prob(&self.cur, l)).product(),
            None => r,
        })
    }
    fn set_goal(&mut self, literals: &[GoalLiteral]) -> Result<(), String> {
        let task = self.frontier.sim.task;
        let mut goal = Vec::new();
        for (pos, name, args) in literals {
            let k = key(name, args);
            let v = task
                .state
                .iter()
                .position(|f| key(&f.fluent, &f.args) == k)
                .ok_or_else(|| format!("the goal names `{name}`, which is not a state fluent"))?;
            goal.push((v, *pos));
        }
        self.goal = Some(goal);
        Ok(())
    }

    fn surely_applies(&mut self, action: usize) -> Result<bool, String> {
        self.load_action(Some(action));
        Ok(self.frontier.legal_probability(&self.cur, &self.act_buf)? >= 1.0 - 1e-9)
    }
}

/// The result of one planning call.
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    /// Model actions; empty: no plan (do nothing).
    pub actions: Vec<usize>,
    /// The plan's value (that of doing nothing when there is no plan).
    pub value: f64,
    /// The value of doing nothing over the horizon.
    pub do_nothing: f64,
    /// Samples drawn.
    pub samples: usize,
}

/// The value of a fixed sequence from `belief` over `horizon` steps
/// (padded with doing nothing): `Σ_t γ^t r_t`. Leaves the model's current
/// belief at the end of the sequence.
pub fn evaluate(
    model: &mut dyn BeliefModel,
    belief: &[f64],
    seq: &[usize],
    horizon: usize,
    discount: f64,
) -> Result<f64, String> {
    model.set_start(belief)?;
    let mut value = 0.0;
    let mut g = 1.0;
    for t in 0..horizon {
        value += g * model.advance(seq.get(t).copied())?;
        g *= discount;
    }
    Ok(value)
}

/// PRADA: the best of `params.samples` sampled sequences of `horizon`
/// actions from `belief`.
pub fn prada(
    model: &mut dyn BeliefModel,
    belief: &[f64],
    horizon: usize,
    params: &Params,
    rng: &mut SimRng,
) -> Result<Plan, String> {
    let n = model.actions().len();
    let stationary = model.noop_is_stationary();
    model.set_start(belief)?;
    let r0 = model.advance(None)?;
    let mut do_nothing = 0.0;
    let mut g = 1.0;
    // Steps valued: the horizon's actions, then one of doing nothing when
    // the episode goes on (`Params::settle`).
    let steps = horizon + params.settle as usize;
    let mut discounts = Vec::with_capacity(steps + 1);
    for t in 0..steps {
        discounts.push(g);
        do_nothing += g * if t == 0 || stationary {
            r0
        } else {
            model.advance(None)?
        };
        g *= params.discount;
    }
    // tail[t]: the discount mass of steps t.. (padding with doing nothing).
    let mut tail = vec![0.0; steps + 1];
    for t in (0..steps).rev() {
        tail[t] = tail[t + 1] + discounts[t];
    }
    let mut best: Option<(f64, Vec<usize>)> = None;
    let mut sensible = false;
    let mut seq: Vec<usize> = Vec::with_capacity(horizon);
    for _ in 0..params.samples {
        model.restart();
        seq.clear();
        let mut value = 0.0;
        let mut t = 0;
        while t < horizon {
            let w = model.weights()?;
            let total: f64 = w.iter().sum();
            if !(total > 0.0) {
                break;
            }
            let mut x = rng.random::<f64>() * total;
            let mut a = n;
            for (i, &wi) in w.iter().enumerate() {
                if wi > 0.0 {
                    a = i;
                    if x < wi {
                        break;
                    }
                    x -= wi;
                }
            }
            let r = model.advance(Some(a))?;
            if r - r0 > params.threshold {
                sensible = true;
            }
            value += discounts[t] * r;
            seq.push(a);
            t += 1;
        }
        if stationary {
            if t < steps {
                // Doing nothing for the rest: the belief stays as it is.
                value += tail[t] * model.advance(None)?;
            }
        } else {
            // Doing nothing for the rest, step by step.
            for d in &discounts[t..] {
                value += d * model.advance(None)?;
            }
        }
        if best.as_ref().is_none_or(|(v, _)| value > *v) {
            best = Some((value, seq.clone()));
        }
    }
    Ok(match best {
        Some((value, actions))
            if sensible && value > do_nothing + params.threshold && !actions.is_empty() =>
        {
            Plan {
                actions,
                value,
                do_nothing,
                samples: params.samples,
            }
        }
        _ => Plan {
            actions: Vec::new(),
            value: do_nothing,
            do_nothing,
            samples: params.samples,
        },
    })
}

/// A-PRADA's refinement: removes actions from `plan` while that improves
/// its value over the same horizon (libPRADA's `shorten`).
pub fn shorten(
    model: &mut dyn BeliefModel,
    belief: &[f64],
    plan: &mut Plan,
    horizon: usize,
    discount: f64,
) -> Result<(), String> {
    let mut t = 0;
    while t + 1 < horizon && t < plan.actions.len() && plan.actions.len() > 1 {
        let mut shorter = plan.actions.clone();
        shorter.remove(t);
        let v = evaluate(model, belief, &shorter, horizon, discount)?;
        if v > plan.value + 1e-12 {
            plan.actions = shorter;
            plan.value = v;
        } else {
            t += 1;
        }
    }
    Ok(())
}

/// A-PRADA: up to `params.refine_rounds` rounds of PRADA, each plan
/// shortened; a round's plan is kept only if its first action surely
/// applies in `belief`. The best kept plan wins; "no plan" if none is kept.
pub fn a_prada(
    model: &mut dyn BeliefModel,
    belief: &[f64],
    horizon: usize,
    params: &Params,
    rng: &mut SimRng,
) -> Result<Plan, String> {
    let mut best: Option<Plan> = None;
    let mut samples = 0;
    let mut do_nothing = f64::NEG_INFINITY;
    for _ in 0..params.refine_rounds.max(1) {
        let mut p = prada(model, belief, horizon, params, rng)?;
        samples += p.samples;
        do_nothing = p.do_nothing;
        if p.actions.is_empty() {
            continue;
        }
        shorten(model, belief, &mut p, horizon, params.discount)?;
        model.set_start(belief)?;
        if !model.surely_applies(p.actions[0])? {
            continue;
        }
        if best.as_ref().is_none_or(|b| p.value > b.value) {
            best = Some(p);
        }
    }
    Ok(match best {
        Some(mut b) => {
            b.samples = samples;
            b
        }
        None => Plan {
            actions: Vec::new(),
            value: do_nothing,
            do_nothing,
            samples,
        },
    })
}

/// Counts over a run, for reports.
#[derive(Default, Clone, Debug)]
struct Totals {
    decisions: u64,
    plans: u64,
    no_plans: u64,
    samples: u64,
    seconds: f64,
}

/// PRADA or A-PRADA as a policy: plans from the observed state, executes
/// `replan_every` actions of the plan, then plans again (sooner if the
/// plan runs out, or its next action is illegal).
pub struct PradaPolicy<'t> {
    model: Box<dyn BeliefModel + 't>,
    params: Params,
    name: String,
    plan: Vec<usize>,
    pos: usize,
    totals: Totals,
    /// The errors of the model (a continuous draw, a bad value): the
    /// policy does nothing then, and reports the first.
    pub error: Option<String>,
}

impl<'t> PradaPolicy<'t> {
    /// What planning did over the run so far.
    pub fn report(&self) -> crate::report::PradaReport {
        let t = &self.totals;
        crate::report::PradaReport {
            params: self.params.clone(),
            decisions: t.decisions,
            plans: t.plans,
            no_plans: t.no_plans,
            samples: t.samples,
            planning_seconds: t.seconds,
            samples_per_second: t.samples as f64 / t.seconds.max(1e-9),
            error: self.error.clone(),
        }
    }

    /// `a_prada` selects A-PRADA (with `params.refine_rounds`, 3 if 0).
    pub fn new(
        task: &'t GroundTask,
        mut params: Params,
        a_prada: bool,
    ) -> Result<PradaPolicy<'t>, PlanError> {
        crate::check_actions_boolean(task, "PRADA")?;
        let mut model: Box<dyn BeliefModel + 't> = match &params.rules {
            Some(r) => Box::new(RuleModel::new(task, r)?),
            None => Box::new(DbnModel::new(task)?),
        };
        if let Some(g) = &params.goal {
            model.set_goal(g).map_err(PlanError::Unsupported)?;
        }
        if model.actions().is_empty() {
            return Err(PlanError::Unsupported(
                "no action of the task has a rule (or an effect) to plan with".into(),
            ));
        }
        if a_prada && params.refine_rounds == 0 {
            params.refine_rounds = 3;
        }
        if !a_prada {
            params.refine_rounds = 0;
        }
        params.replan_every = params.replan_every.max(1);
        Ok(PradaPolicy {
            model,
            name: if a_prada { "a-prada" } else { "prada" }.into(),
            params,
            plan: Vec::new(),
            pos: 0,
            totals: Totals::default(),
            error: None,
        })
    }

    /// Plans from `state` with `steps_left` steps to go.
    pub fn plan_from(
        &mut self,
        state: &[f64],
        steps_left: u64,
        rng: &mut SimRng,
    ) -> Result<Plan, String> {
        let horizon = (self.params.horizon.unwrap_or(10) as u64)
            .min(steps_left)
            .max(1) as usize;
        let belief = self.model.belief_of(state);
        if self.params.refine_rounds > 0 {
            a_prada(self.model.as_mut(), &belief, horizon, &self.params, rng)
        } else {
            prada(self.model.as_mut(), &belief, horizon, &self.params, rng)
        }
    }

    /// Changes the plan length of later plans.
    pub fn set_horizon(&mut self, horizon: usize) {
        self.params.horizon = Some(horizon);
    }

    pub fn model(&mut self) -> &mut dyn BeliefModel {
        self.model.as_mut()
    }
}

impl Policy for PradaPolicy<'_> {
    fn name(&self) -> &str {
        &self.name
    }

    fn act(
        &mut self,
        sim: &mut Simulator,
        state: &[f64],
        steps_left: u64,
        rng: &mut SimRng,
        out: &mut [f64],
    ) {
        for (o, a) in out.iter_mut().zip(&sim.task.actions) {
            *o = a.default;
        }
        if self.pos >= self.plan.len() || self.pos >= self.params.replan_every {
            let start = std::time::Instant::now();
            match self.plan_from(state, steps_left, rng) {
                Ok(p) => {
                    self.totals.samples += p.samples as u64;
                    if p.actions.is_empty() {
                        self.totals.no_plans += 1;
                    } else {
                        self.totals.plans += 1;
                    }
                    self.plan = p.actions;
                }
                Err(e) => {
                    self.error.get_or_insert(e);
                    self.plan.clear();
                }
            }
            self.totals.seconds += start.elapsed().as_secs_f64();
            self.pos = 0;
        }
        self.totals.decisions += 1;
        let Some(&a) = self.plan.get(self.pos) else {
            return;
        };
        self.pos += 1;
        out[self.model.actions()[a]] = 1.0;
        if sim.check_actions(state, out).is_err() {
            // The plan went wrong: do nothing now, and plan afresh.
            for (o, a) in out.iter_mut().zip(&sim.task.actions) {
                *o = a.default;
            }
            self.plan.clear();
        }
    }

    fn begin_round(&mut self) {
        self.plan.clear();
        self.pos = 0;
    }
}

/// `flags[a]` set for the `actions` given, cleared for the others.
fn mark(flags: &mut [bool], actions: &[usize]) {
    flags.iter_mut().for_each(|f| *f = false);
    for &a in actions {
        if let Some(f) = flags.get_mut(a) {
            *f = true;
        }
    }
}
