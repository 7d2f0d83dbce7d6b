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

use crate::ground::GroundTask;
use crate::ndr::{OutcomeKind, RuleFile, Term};
use crate::plan::PlanError;
use crate::sim::belief::Frontier;
use crate::sim::policy::Policy;
use crate::sim::{SimRng, Simulator};
use rand::RngExt;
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
        }
    }
}

/// What PRADA plans over: beliefs (one probability per variable), the
/// model's actions (each one task action), and the expected reward of a
/// step.
pub trait BeliefModel {
    /// The number of belief variables.
    fn num_vars(&self) -> usize;
    /// The task action index of each model action.
    fn actions(&self) -> &[usize];
    /// The belief of an observed task state.
    fn belief(&self, state: &[f64]) -> Vec<f64>;
    /// PRADA's sampling weight of every action in `belief`.
    fn weights(&mut self, belief: &[f64], out: &mut [f64]) -> Result<(), String>;
    /// The belief after `action` (`None`: doing nothing) into `next`; the
    /// step's expected reward.
    fn step(
        &mut self,
        belief: &[f64],
        action: Option<usize>,
        next: &mut [f64],
    ) -> Result<f64, String>;
    /// Whether `action` surely applies in `belief` (A-PRADA keeps a plan
    /// only if its first action has a unique covering rule).
    fn surely_applies(&mut self, belief: &[f64], action: usize) -> Result<bool, String>;
    /// The name of a model action.
    fn action_name(&self, action: usize) -> String;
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
}

fn norm(s: &str) -> String {
    s.to_ascii_lowercase().replace('-', "_")
}

fn key(name: &str, args: &[String]) -> (String, Vec<String>) {
    (norm(name), args.iter().map(|a| norm(a)).collect())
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
    phi: Vec<f64>,
    u: Vec<f64>,
    act_buf: Vec<f64>,
    ns: usize,
}

impl<'t> RuleModel<'t> {
    /// Grounds `rules` over the objects of `task`. Rule atoms name task
    /// fluents (`-` and `_` are the same, case is ignored); an atom of a
    /// predicate no rule changes and the task does not have as a state
    /// fluent is static, true when a non-fluent of the instance says so.
    /// Ground rules whose action is not a task action are dropped.
    pub fn new(task: &'t GroundTask, rules: &RuleFile) -> Result<RuleModel<'t>, PlanError> {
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
        let mut m = RuleModel {
            frontier,
            extra_init: Vec::new(),
            extra_names: Vec::new(),
            names: Vec::new(),
            acts: Vec::new(),
            rules: Vec::new(),
            by_action: Vec::new(),
            goal: None,
            phi: Vec::new(),
            u: Vec::new(),
            act_buf: task.noop(),
            ns,
        };
        let mut model_action: FxHashMap<usize, usize> = FxHashMap::default();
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
                    if let Some(&ta) = act_of.get(&(norm(&r.action.name), args)) {
                        if let Some(g) = m.ground_rule(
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
                    ok = act_of.contains_key(&(norm(&r.action.name), args));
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
        m.phi = vec![0.0; m.rules.len()];
        m.u = vec![0.0; m.rules.len()];
        m.by_action = vec![Vec::new(); m.acts.len()];
        for (i, g) in m.rules.iter().enumerate() {
            m.by_action[g.action].push(i);
        }
        Ok(m)
    }

    #[allow(clippy::too_many_arguments)]
    fn ground_rule(
        &mut self,
        r: &crate::ndr::NdrRule,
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

    /// Plan for a goal instead of the task's reward: the probability that
    /// every literal holds, after each step. Literals are written as NDR
    /// atoms, `-` in front for a negated one (`-dirty(area1)`).
    pub fn set_goal(&mut self, literals: &[(bool, String, Vec<String>)]) -> Result<(), String> {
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

    /// The ground rules.
    pub fn ground_rules(&self) -> &[GroundRule] {
        &self.rules
    }

    /// φ_r for every rule of `a`, then u_r (the probability the rule is the
    /// unique cover), both cut at [`RULE_MIN_PROB`].
    fn cover(&mut self, belief: &[f64], a: usize) {
        let rs = &self.by_action[a];
        for &r in rs {
            let mut phi = 1.0;
            for &l in &self.rules[r].context {
                phi *= lit_prob(belief, l);
                if phi < RULE_MIN_PROB {
                    phi = 0.0;
                    break;
                }
            }
            self.phi[r] = phi;
        }
        for &r in rs {
            let mut u = self.phi[r];
            if u > 0.0 {
                for &r2 in rs {
                    if r2 != r {
                        u *= 1.0 - self.phi[r2];
                    }
                }
            }
            self.u[r] = if u < RULE_MIN_PROB { 0.0 } else { u };
        }
    }

    fn reward(
        &mut self,
        belief: &[f64],
        action: Option<usize>,
        next: &[f64],
    ) -> Result<f64, String> {
        if let Some(goal) = &self.goal {
            return Ok(goal.iter().map(|&l| lit_prob(next, l)).product());
        }
        let noop = &self.frontier.sim.task;
        for (o, a) in self.act_buf.iter_mut().zip(&noop.actions) {
            *o = a.default;
        }
        if let Some(a) = action {
            self.act_buf[self.acts[a]] = 1.0;
        }
        let acts = std::mem::take(&mut self.act_buf);
        let r = self
            .frontier
            .reward(&belief[..self.ns], &acts, &next[..self.ns]);
        self.act_buf = acts;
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
    fn belief(&self, state: &[f64]) -> Vec<f64> {
        let mut b = Frontier::point(state);
        b.extend_from_slice(&self.extra_init);
        b
    }
    fn weights(&mut self, belief: &[f64], out: &mut [f64]) -> Result<(), String> {
        for a in 0..self.acts.len() {
            self.cover(belief, a);
            out[a] = self.by_action[a]
                .iter()
                .filter(|&&r| self.rules[r].manipulating)
                .map(|&r| self.u[r])
                .sum();
        }
        Ok(())
    }
    fn step(
        &mut self,
        belief: &[f64],
        action: Option<usize>,
        next: &mut [f64],
    ) -> Result<f64, String> {
        next.copy_from_slice(belief);
        if let Some(a) = action {
            self.cover(belief, a);
            for &r in &self.by_action[a] {
                let u = self.u[r];
                if u == 0.0 {
                    continue;
                }
                for &(v, on, off) in &self.rules[r].impacts {
                    next[v] += u * (on - (on + off) * belief[v]);
                }
            }
            for &r in &self.by_action[a] {
                for &(v, _, _) in &self.rules[r].impacts {
                    next[v] = next[v].clamp(0.0, 1.0);
                }
            }
        }
        self.reward(belief, action, next)
    }
    fn surely_applies(&mut self, belief: &[f64], action: usize) -> Result<bool, String> {
        self.cover(belief, action);
        Ok(self.by_action[action]
            .iter()
            .any(|&r| self.u[r] >= 1.0 - 1e-9))
    }
    fn action_name(&self, action: usize) -> String {
        self.names[action].clone()
    }
}

/// The grounded DBN of a task as PRADA's model: every legal single action,
/// weighted by the probability that its preconditions hold (actions that
/// can change nothing get no weight), and the factored frontier.
pub struct DbnModel<'t> {
    frontier: Frontier<'t>,
    acts: Vec<usize>,
    act_buf: Vec<f64>,
}

impl<'t> DbnModel<'t> {
    pub fn new(task: &'t GroundTask) -> Result<DbnModel<'t>, PlanError> {
        let mut frontier = Frontier::new(task).map_err(PlanError::Unsupported)?;
        let acts = (0..task.actions.len())
            .filter(|&i| !frontier.sim.action_is_inert(i))
            .collect();
        Ok(DbnModel {
            frontier,
            acts,
            act_buf: task.noop(),
        })
    }

    fn load_action(&mut self, action: Option<usize>) -> Vec<f64> {
        let mut acts = std::mem::take(&mut self.act_buf);
        for (o, a) in acts.iter_mut().zip(&self.frontier.sim.task.actions) {
            *o = a.default;
        }
        if let Some(a) = action {
            acts[self.acts[a]] = 1.0;
        }
        acts
    }
}

impl BeliefModel for DbnModel<'_> {
    fn num_vars(&self) -> usize {
        self.frontier.sim.task.state.len()
    }
    fn actions(&self) -> &[usize] {
        &self.acts
    }
    fn belief(&self, state: &[f64]) -> Vec<f64> {
        Frontier::point(state)
    }
    fn weights(&mut self, belief: &[f64], out: &mut [f64]) -> Result<(), String> {
        for a in 0..self.acts.len() {
            let acts = self.load_action(Some(a));
            let r = self.frontier.legal_probability(belief, &acts);
            self.act_buf = acts;
            out[a] = r?;
        }
        Ok(())
    }
    fn step(
        &mut self,
        belief: &[f64],
        action: Option<usize>,
        next: &mut [f64],
    ) -> Result<f64, String> {
        let acts = self.load_action(action);
        let r = self.frontier.step(belief, &acts, next);
        self.act_buf = acts;
        r
    }
    fn surely_applies(&mut self, belief: &[f64], action: usize) -> Result<bool, String> {
        let acts = self.load_action(Some(action));
        let r = self.frontier.legal_probability(belief, &acts);
        self.act_buf = acts;
        Ok(r? >= 1.0 - 1e-9)
    }
    fn action_name(&self, action: usize) -> String {
        self.frontier.sim.task.actions[self.acts[action]]
            .name
            .clone()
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

/// The value of a fixed sequence over `horizon` steps (padded with doing
/// nothing): `Σ_t γ^t r_t`.
pub fn evaluate(
    model: &mut dyn BeliefModel,
    belief: &[f64],
    seq: &[usize],
    horizon: usize,
    discount: f64,
) -> Result<f64, String> {
    let mut b = belief.to_vec();
    let mut nb = vec![0.0; b.len()];
    let mut value = 0.0;
    let mut g = 1.0;
    for t in 0..horizon {
        let r = model.step(&b, seq.get(t).copied(), &mut nb)?;
        value += g * r;
        g *= discount;
        std::mem::swap(&mut b, &mut nb);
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
    let mut nb = vec![0.0; belief.len()];
    let r0 = model.step(belief, None, &mut nb)?;
    let mut do_nothing = 0.0;
    let mut g = 1.0;
    let mut discounts = Vec::with_capacity(horizon);
    for _ in 0..horizon {
        discounts.push(g);
        do_nothing += g * r0;
        g *= params.discount;
    }
    let mut best: Option<(f64, Vec<usize>)> = None;
    let mut sensible = false;
    let mut w = vec![0.0; n];
    let mut b = belief.to_vec();
    let mut seq: Vec<usize> = Vec::with_capacity(horizon);
    for _ in 0..params.samples {
        b.copy_from_slice(belief);
        seq.clear();
        let mut value = 0.0;
        let mut t = 0;
        while t < horizon {
            model.weights(&b, &mut w)?;
            let total: f64 = w.iter().sum();
            if total <= 0.0 {
                break;
            }
            let mut x = rng.random::<f64>() * total;
            let mut a = n - 1;
            for (i, &wi) in w.iter().enumerate() {
                if x < wi {
                    a = i;
                    break;
                }
                x -= wi;
            }
            while w[a] <= 0.0 && a > 0 {
                a -= 1;
            }
            let r = model.step(&b, Some(a), &mut nb)?;
            if r - r0 > params.threshold {
                sensible = true;
            }
            value += discounts[t] * r;
            seq.push(a);
            std::mem::swap(&mut b, &mut nb);
            t += 1;
        }
        if t < horizon {
            // Doing nothing for the rest: the belief stays as it is.
            let r = model.step(&b, None, &mut nb)?;
            value += discounts[t..].iter().sum::<f64>() * r;
        }
        if best.as_ref().is_none_or(|(v, _)| value > *v) {
            best = Some((value, seq.clone()));
        }
    }
    match best {
        Some((value, actions))
            if sensible && value > do_nothing + params.threshold && !actions.is_empty() =>
        {
            Ok(Plan {
                actions,
                value,
                do_nothing,
                samples: params.samples,
            })
        }
        _ => Ok(Plan {
            actions: Vec::new(),
            value: do_nothing,
            do_nothing,
            samples: params.samples,
        }),
    }
}

/// A-PRADA: up to `params.refine_rounds` rounds of PRADA, each plan
/// shortened by removing actions while that improves its value (over the
/// same horizon); a round's plan is kept only if its first action surely
/// applies. The best kept plan wins.
pub fn a_prada(
    model: &mut dyn BeliefModel,
    belief: &[f64],
    horizon: usize,
    params: &Params,
    rng: &mut SimRng,
) -> Result<Plan, String> {
    let mut best: Option<Plan> = None;
    for _ in 0..params.refine_rounds.max(1) {
        let mut p = prada(model, belief, horizon, params, rng)?;
        if p.actions.is_empty() {
            best.get_or_insert(p);
            continue;
        }
        let mut t = 0;
        while t + 1 < horizon && t < p.actions.len() && p.actions.len() > 1 {
            let mut shorter = p.actions.clone();
            shorter.remove(t);
            let v = evaluate(model, belief, &shorter, horizon, params.discount)?;
            if v > p.value + 1e-12 {
                p.actions = shorter;
                p.value = v;
            } else {
                t += 1;
            }
        }
        if !model.surely_applies(belief, p.actions[0])? {
            continue;
        }
        if best
            .as_ref()
            .is_none_or(|b| b.actions.is_empty() || p.value > b.value)
        {
            best = Some(p);
        }
    }
    Ok(best.unwrap_or(Plan {
        actions: Vec::new(),
        value: f64::NEG_INFINITY,
        do_nothing: f64::NEG_INFINITY,
        samples: 0,
    }))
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
    /// `a_prada` selects A-PRADA (with `params.refine_rounds`, 3 if 0).
    pub fn new(
        task: &'t GroundTask,
        mut params: Params,
        a_prada: bool,
    ) -> Result<PradaPolicy<'t>, PlanError> {
        crate::plan::check_actions_boolean(task, "PRADA")?;
        let model: Box<dyn BeliefModel + 't> = match &params.rules {
            Some(r) => Box::new(RuleModel::new(task, r)?),
            None => Box::new(DbnModel::new(task)?),
        };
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
        let belief = self.model.belief(state);
        if self.params.refine_rounds > 0 {
            a_prada(self.model.as_mut(), &belief, horizon, &self.params, rng)
        } else {
            prada(self.model.as_mut(), &belief, horizon, &self.params, rng)
        }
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

    fn search_report(&self) -> Option<serde_json::Value> {
        let t = &self.totals;
        Some(serde_json::json!({
            "params": self.params,
            "decisions": t.decisions,
            "plans": t.plans,
            "no_plans": t.no_plans,
            "samples": t.samples,
            "planning_seconds": t.seconds,
            "samples_per_second": t.samples as f64 / t.seconds.max(1e-9),
            "error": self.error,
        }))
    }
}
