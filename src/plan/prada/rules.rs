//! NDR rules grounded over a task's objects: PRADA's model of chapter 3.
//! Grounding is here; the belief update is in `update` and what the
//! learning agent sets on the model (bonuses, refusals) in `agent`.

mod agent;
mod update;

use super::model::{BeliefModel, Lit};
use crate::PlanError;
use relplan_front::ndr::{OutcomeKind, RuleFile, Term};
use relplan_task::ground::GroundTask;
use relplan_task::sim::belief::Frontier;
use rustc_hash::FxHashMap;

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

pub(super) fn norm(s: &str) -> String {
    s.to_ascii_lowercase().replace('-', "_")
}

pub(super) fn key(name: &str, args: &[String]) -> (String, Vec<String>) {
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
        let frontier = Frontier::new(task)?;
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
        m.set_start(&b)?;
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
}
