//! Writing the translation: the domain (types, fluents, cpfs, reward,
//! preconditions), the non-fluents and the instance.
//!
//! The cpfs are written before the fluents they need are declared: writing
//! an occurrence's test may make an `<action>__any` fluent, and the
//! `pvariables` section must list it.

use super::*;
use std::fmt::Write as _;

/// `(t1, t2)`, or nothing for no parameters.
fn signature<S: AsRef<str>>(params: &[S]) -> String {
    if params.is_empty() {
        String::new()
    } else {
        let ps: Vec<&str> = params.iter().map(|p| p.as_ref()).collect();
        format!("({})", ps.join(", "))
    }
}

impl Tr<'_> {
    pub(super) fn emit(mut self, opts: &Options) -> Result<Translation, Unsupported> {
        let m = self.m;
        let dname = opts
            .domain_name
            .clone()
            .unwrap_or_else(|| m.domain.name.name.clone());
        let has_goal = matches!(m.problem.goal, Some(Some(_)));
        let goal_reward = match (&m.problem.goal_reward, &m.problem.metric) {
            (Some(q), _) => q.value,
            (None, None) => opts.default_goal_reward,
            (None, Some(mt)) if mt.fluent.name.name == "goal-achieved" => opts.default_goal_reward,
            (None, Some(_)) => 0.0,
        };
        let goal_fluent = has_goal.then(|| "goal-reached".to_string());
        let mut d = String::new();
        let _ = writeln!(
            d,
            "// Translated by relplan from PPDDL domain `{}`, problem `{}`.",
            m.domain.name.name, m.problem.name.name
        );
        let _ = writeln!(d, "domain {dname} {{");
        let _ = writeln!(
            d,
            "  requirements = {{ concurrent, reward-deterministic, intermediate-nodes }};"
        );
        self.types_section(&mut d);

        let occurrences = std::mem::take(&mut self.occurrences);
        let guard = goal_fluent.as_deref();
        let goal_next = match &m.problem.goal {
            Some(Some(g)) => Some(self.gd(g, &HashMap::new(), true)),
            _ => None,
        };
        let mut c = String::new();
        let _ = writeln!(c, "  cpfs {{");
        self.outcome_cpfs(&mut c);
        self.predicate_cpfs(&mut c, &occurrences, guard);
        if let (Some(g), Some(gn)) = (&goal_fluent, &goal_next) {
            let _ = writeln!(c, "    {g}' = {g} | {gn};");
        }
        let reward = self.reward(&occurrences, goal_next.as_deref(), goal_reward, guard);
        self.any_cpfs(&mut c);
        let _ = writeln!(c, "  }};");
        self.occurrences = occurrences;
        let _ = writeln!(c, "  reward = {reward};");

        self.pvariables_section(&mut d, goal_fluent.as_deref())?;
        d.push_str(&c);
        self.preconditions_section(&mut d)?;
        let _ = writeln!(d, "}}");

        let iname = m.problem.name.name.clone();
        let inst = self.instance_text(&dname, &iname, opts);
        let predicates = m
            .preds
            .iter()
            .zip(&self.pred_names)
            .map(|(p, n)| (p.name.clone(), n.clone()))
            .collect();
        let actions = m
            .domain
            .actions
            .iter()
            .zip(&self.action_names)
            .map(|(a, n)| (a.name.name.clone(), n.clone()))
            .collect();
        let outcome_fluents = self
            .blocks
            .iter()
            .map(|b| {
                (
                    b.name.clone(),
                    m.domain.actions[b.action].name.name.clone(),
                    b.probs.clone(),
                )
            })
            .collect();
        Ok(Translation {
            domain_name: dname,
            instance_name: iname,
            domain_text: d,
            instance_text: inst,
            predicates,
            actions,
            outcome_fluents,
            goal_fluent,
            goal_reward,
        })
    }

    /// `types { ... };`: PPDDL's types under `obj`, and the `outcome` enum
    /// when there are probabilistic blocks.
    fn types_section(&self, d: &mut String) {
        let m = self.m;
        let _ = writeln!(d, "  types {{");
        let _ = writeln!(d, "    obj : object;");
        for (i, n) in self.type_names.iter().enumerate().skip(1) {
            let parent = m.types.parents[i].first().copied().unwrap_or(0);
            let _ = writeln!(d, "    {n} : {};", self.type_names[parent]);
        }
        let max_outcomes = self.blocks.iter().map(|b| b.probs.len()).max().unwrap_or(0);
        if max_outcomes > 0 {
            let vals: Vec<String> = std::iter::once("@none".to_string())
                .chain((1..=max_outcomes).map(|i| format!("@o{i}")))
                .collect();
            let _ = writeln!(d, "    outcome : {{{}}};", vals.join(", "));
        }
        let _ = writeln!(d, "  }};");
    }

    /// One `Discrete` draw per probabilistic block.
    fn outcome_cpfs(&self, c: &mut String) {
        for b in &self.blocks {
            let head_args: Vec<String> = b.vars.iter().map(|(v, _)| v.clone()).collect();
            let head = self.apply(&b.name, head_args, false);
            let mut cases = Vec::new();
            let mut sum = 0.0;
            for (i, p) in b.probs.iter().enumerate() {
                cases.push(format!("@o{} : {}", i + 1, real(*p)));
                sum += p;
            }
            let rest = (1.0 - sum).max(0.0);
            cases.insert(0, format!("@none : {}", real(rest)));
            let _ = writeln!(c, "    {head} = Discrete(outcome, {});", cases.join(", "));
        }
    }

    /// A cpf per predicate some action changes: frozen once the goal is
    /// reached, then adds, then deletes, else the value stays.
    fn predicate_cpfs(&mut self, c: &mut String, occurrences: &[Occurrence], guard: Option<&str>) {
        let m = self.m;
        for (p, pred) in m.preds.iter().enumerate() {
            if !self.dynamic[p] {
                continue;
            }
            let heads: Vec<String> = (1..=pred.params.len()).map(|j| format!("?_{j}")).collect();
            let cur = self.apply(&self.pred_names[p], heads.clone(), false);
            let next = self.apply(&self.pred_names[p], heads, true);
            let mut adds = Vec::new();
            let mut dels = Vec::new();
            for o in occurrences {
                if let Some((q, _, pos)) = &o.atom {
                    if *q == p {
                        let t = self.occurrence_test(o);
                        if *pos {
                            adds.push(t);
                        } else {
                            dels.push(t);
                        }
                    }
                }
            }
            let mut body = String::new();
            if let Some(g) = guard {
                let _ = write!(body, "if ({g}) then {cur}\n      else ");
            }
            if !adds.is_empty() {
                let _ = write!(
                    body,
                    "if ({}) then true\n      else ",
                    adds.join("\n        | ")
                );
            }
            if !dels.is_empty() {
                let _ = write!(
                    body,
                    "if ({}) then false\n      else ",
                    dels.join("\n        | ")
                );
            }
            body.push_str(&cur);
            let _ = writeln!(c, "    {next} = {body};");
        }
    }

    /// The reward expression: the reward changes of the effects and the
    /// goal reward on entering the goal, negated for a minimised metric,
    /// and 0 once the goal is reached.
    fn reward(
        &mut self,
        occurrences: &[Occurrence],
        goal_next: Option<&str>,
        goal_reward: f64,
        guard: Option<&str>,
    ) -> String {
        let m = self.m;
        let mut terms = Vec::new();
        for o in occurrences.iter().filter(|o| o.atom.is_none()) {
            terms.push(self.reward_term(o));
        }
        if let Some(gn) = goal_next {
            if goal_reward != 0.0 {
                let amount = if goal_reward < 0.0 {
                    format!("({})", real(goal_reward))
                } else {
                    real(goal_reward)
                };
                terms.push(format!("{gn} * {amount}"));
            }
        }
        let sum = if terms.is_empty() {
            "0.0".to_string()
        } else {
            terms.join("\n    + ")
        };
        // `(:metric minimize (reward))` makes the reward a cost: RDDL
        // maximises, so the sum changes sign.
        let minimize = m
            .problem
            .metric
            .as_ref()
            .is_some_and(|mt| !mt.maximize && mt.fluent.name.name == "reward");
        let sum = if minimize && sum != "0.0" {
            format!("-[{sum}]")
        } else {
            sum
        };
        match guard {
            Some(g) => format!("if ({g}) then 0.0\n    else [{sum}]"),
            None => sum,
        }
    }

    /// `<action>__any = exists_{params} action(params)` for each action
    /// that needed one.
    fn any_cpfs(&self, c: &mut String) {
        let m = self.m;
        for (&ai, n) in &self.any {
            let a = &m.domain.actions[ai];
            let vars: Vec<String> = a
                .param_groups()
                .iter()
                .flat_map(|g| g.names.iter().map(move |v| (v, g)))
                .map(|(v, g)| format!("{} : {}", v.name, self.ty(m.type_set(g)[0])))
                .collect();
            let args: Vec<String> = a
                .param_groups()
                .iter()
                .flat_map(|g| g.names.iter())
                .map(|v| v.name.clone())
                .collect();
            let _ = writeln!(
                c,
                "    {n} = [exists_{{{}}} {}];",
                vars.join(", "),
                self.apply(&self.action_names[ai], args, false)
            );
        }
    }

    /// `pvariables { ... };`: predicates, the goal fluent, actions, outcome
    /// draws and `__any` fluents.
    fn pvariables_section(
        &self,
        d: &mut String,
        goal_fluent: Option<&str>,
    ) -> Result<(), Unsupported> {
        let m = self.m;
        let _ = writeln!(d, "  pvariables {{");
        for p in 0..m.preds.len() {
            let kind = if self.dynamic[p] {
                "state-fluent"
            } else {
                "non-fluent"
            };
            let params: Vec<&str> = self.ptypes[p].iter().map(|&t| self.ty(t)).collect();
            let _ = writeln!(
                d,
                "    {}{} : {{ {kind}, bool, default = false }};",
                self.pred_names[p],
                signature(&params)
            );
        }
        if let Some(g) = goal_fluent {
            let _ = writeln!(d, "    {g} : {{ state-fluent, bool, default = false }};");
        }
        for (ai, a) in m.domain.actions.iter().enumerate() {
            let mut params = Vec::new();
            for g in a.param_groups() {
                let t = single_type(m, g, a.span)?;
                for _ in &g.names {
                    params.push(self.ty(t).to_string());
                }
            }
            let _ = writeln!(
                d,
                "    {}{} : {{ action-fluent, bool, default = false }};",
                self.action_names[ai],
                signature(&params)
            );
        }
        for b in &self.blocks {
            let params: Vec<&str> = b.vars.iter().map(|(_, t)| self.ty(*t)).collect();
            let _ = writeln!(
                d,
                "    {}{} : {{ interm-fluent, outcome, level = 1 }};",
                b.name,
                signature(&params)
            );
        }
        for n in self.any.values() {
            let _ = writeln!(d, "    {n} : {{ interm-fluent, bool, level = 1 }};");
        }
        let _ = writeln!(d, "  }};");
        Ok(())
    }

    /// `action-preconditions { ... };`: `forall params (action => pre)`.
    fn preconditions_section(&self, d: &mut String) -> Result<(), Unsupported> {
        let m = self.m;
        let mut pre = Vec::new();
        for (ai, a) in m.domain.actions.iter().enumerate() {
            let Some(Some(g)) = &a.precondition else {
                continue;
            };
            let mut vars = Vec::new();
            let mut args = Vec::new();
            for grp in a.param_groups() {
                let t = single_type(m, grp, a.span)?;
                for v in &grp.names {
                    vars.push(format!("{} : {}", v.name, self.ty(t)));
                    args.push(v.name.clone());
                }
            }
            let body = format!(
                "({} => {})",
                self.apply(&self.action_names[ai], args, false),
                self.gd(g, &HashMap::new(), false)
            );
            pre.push(if vars.is_empty() {
                body
            } else {
                format!("forall_{{{}}} {body}", vars.join(", "))
            });
        }
        if !pre.is_empty() {
            let _ = writeln!(d, "  action-preconditions {{");
            for p in pre {
                let _ = writeln!(d, "    {p};");
            }
            let _ = writeln!(d, "  }};");
        }
        Ok(())
    }

    /// The non-fluents block (objects, and the atoms of predicates no
    /// action changes) and the instance (the other atoms, horizon,
    /// discount).
    fn instance_text(&self, dname: &str, iname: &str, opts: &Options) -> String {
        let m = self.m;
        let mut inst = String::new();
        let _ = writeln!(inst, "non-fluents nf_{iname} {{");
        let _ = writeln!(inst, "  domain = {dname};");
        let mut by_type: Vec<Vec<&str>> = vec![Vec::new(); self.type_names.len()];
        for (o, t) in m.objects.iter().zip(&m.object_types) {
            by_type[*t].push(o);
        }
        let _ = writeln!(inst, "  objects {{");
        for (t, objs) in by_type.iter().enumerate() {
            if !objs.is_empty() {
                let _ = writeln!(
                    inst,
                    "    {} : {{{}}};",
                    self.type_names[t],
                    objs.join(", ")
                );
            }
        }
        let _ = writeln!(inst, "  }};");
        let mut nf = Vec::new();
        let mut init = Vec::new();
        let mut seen = HashSet::new();
        for it in m.problem.init.iter().flatten() {
            let InitItem::Atom(a) = it else { continue };
            let p = m.pred_index[&a.pred.name];
            let args: Vec<String> = a.args.iter().map(|t| t.ident().name.clone()).collect();
            let text = self.apply(&self.pred_names[p], args, false);
            if !seen.insert(text.clone()) {
                continue;
            }
            if self.dynamic[p] {
                init.push(text);
            } else {
                nf.push(text);
            }
        }
        if !nf.is_empty() {
            let _ = writeln!(inst, "  non-fluents {{");
            for x in nf {
                let _ = writeln!(inst, "    {x};");
            }
            let _ = writeln!(inst, "  }};");
        }
        let _ = writeln!(inst, "}}\n");
        let _ = writeln!(inst, "instance {iname} {{");
        let _ = writeln!(inst, "  domain = {dname};");
        let _ = writeln!(inst, "  non-fluents = nf_{iname};");
        if !init.is_empty() {
            let _ = writeln!(inst, "  init-state {{");
            for x in init {
                let _ = writeln!(inst, "    {x};");
            }
            let _ = writeln!(inst, "  }};");
        }
        let horizon = m
            .problem
            .horizon
            .as_ref()
            .map(|q| q.value as u64)
            .unwrap_or(opts.horizon);
        let discount = m.problem.discount.as_ref().map(|q| q.value).unwrap_or(1.0);
        let _ = writeln!(inst, "  max-nondef-actions = 1;");
        let _ = writeln!(inst, "  horizon = {horizon};");
        let _ = writeln!(inst, "  discount = {};", real(discount));
        let _ = writeln!(inst, "}}");
        inst
    }
}
