//! When there is no plan: an excuse and its guidance, a rule alternative
//! that gives a plan (Alg. 2–3), a subgoal to reach first (Alg. 4).

use super::*;

impl<'t> Agent<'t> {
    /// An excuse for having no plan from `s` and its guidance.
    pub(super) fn excuse(
        &mut self,
        s: &[f64],
        steps_left: u64,
        rng: &mut SimRng,
    ) -> Result<Option<(excuse::Excuse, Guidance)>, RlError> {
        if self.rules.rules.is_empty() {
            return Ok(None);
        }
        let goal = self.goal_lits.clone().unwrap_or_default();
        let m = self.model()?;
        m.set_forbidden(&[])?;
        let b = m.belief_of(s);
        let mut best: Option<excuse::Excuse> = None;
        // A goal literal whose change reaches the goal outright needs no
        // plan: the excuse of last resort (the rest of the goal is done).
        let mut last_resort: Option<excuse::Excuse> = None;
        // The goal's own literals are tried only when no literal that a
        // rule needs gives a plan (an excuse should explain, not restate
        // the goal).
        let (goals, others): (Vec<Lit>, Vec<Lit>) = excuse::candidates(m, &b, &goal, 32)
            .into_iter()
            .partition(|l| goal.contains(l));
        for l in others.into_iter().chain(goals) {
            if best.is_some() && goal.contains(&l) {
                break;
            }
            let mut b2 = b.clone();
            b2[l.0] = l.1 as u8 as f64;
            let (plan, value, nothing) = self.plan(&b2, steps_left, &[], rng)?;
            if !plan.is_empty() && best.as_ref().is_none_or(|e| value > e.value) {
                best = Some(excuse::Excuse {
                    literal: l,
                    plan,
                    value,
                });
            } else if plan.is_empty()
                && last_resort.is_none()
                && goal.contains(&l)
                && excuse::holds(&b2, &goal)
            {
                last_resort = Some(excuse::Excuse {
                    literal: l,
                    plan,
                    value: nothing,
                });
            }
        }
        let Some(e) = best.or(last_resort) else {
            return Ok(None);
        };
        let g = excuse::guidance(self.model()?, &b, &e)?;
        Ok(Some((e, g)))
    }

    /// Subgoals (Alg. 4): with no plan and an excuse whose literal is
    /// `missing`, the first action toward the subgoal and the subgoal
    /// (value iteration on the rules, no R_max); `None` when the task's
    /// goal is no set of literals, the agent is at the subgoal already or
    /// finds no way there (then it asks).
    pub(super) fn toward_subgoal(
        &mut self,
        s: &[f64],
        missing: Lit,
        steps_left: u64,
    ) -> Result<Option<(usize, Vec<Lit>)>, RlError> {
        let Some(goal) = self.goal_lits.clone() else {
            return Ok(None);
        };
        let sub = excuse::subgoal(self.model()?, &goal, missing);
        if sub.is_empty() || excuse::holds(s, &sub) {
            return Ok(None);
        }
        let mut vi = match self.sub_vi.take() {
            Some((g, vi)) if g == sub => vi,
            _ => vi::RuleVi::toward(self.task, &self.rules, self.goal, sub.clone())?,
        };
        vi.max_states = self.cfg.vi_states;
        self.tell_refusals(&mut vi);
        let horizon = self.cfg.horizon.min(steps_left as usize).max(1);
        let choice = vi.plan(s, horizon, 1.0, &[], &|_, _, _| 0.0, &self.v);
        self.sub_vi = Some((sub.clone(), vi));
        match choice {
            Ok(c) if c.value > c.nothing + 1e-9 => Ok(c.first.map(|a| (a, sub))),
            Ok(_) => Ok(None),
            Err(e) => {
                tracing::debug!("rl: no way to the subgoal ({e})");
                Ok(None)
            }
        }
    }

    /// Rule alternatives (Alg. 2–3) for an excuse whose literal a rule
    /// requires: that rule with the literal replaced by one that holds in
    /// `s` (or dropped), kept if it explains the experiences as well as the
    /// learned rules and gives a plan from `s`. On success the agent plans
    /// with the alternative rules until it next relearns.
    pub(super) fn try_alternative(
        &mut self,
        s: &[f64],
        lit: Lit,
        steps_left: u64,
        rng: &mut SimRng,
    ) -> Result<Option<Vec<usize>>, RlError> {
        let Some(m) = self.model.as_ref() else {
            return Ok(None);
        };
        if lit.0 >= m.num_state_vars() {
            return Ok(None);
        }
        let required = experience::literal_atom(&self.task.state[lit.0].name);
        let mut sphi = s.to_vec();
        sphi[lit.0] = lit.1 as u8 as f64;
        let ns_phi = nstate(&self.v.codec.literals(&sphi));
        let ns = nstate(&self.v.codec.literals(s));
        let base = log_likelihood(&self.rules, &self.exps);
        let tol = 1e-6 * (1.0 + base.abs());
        let old = self.rules.clone();
        // The rules that cover some action in s_φ with the literal in their
        // context, with the binding.
        let mut tried = 0;
        for a in 0..self.v.atoms.len() {
            let cover = covering(&old, &ns_phi, &self.v.atoms[a], &self.v.objects);
            let [(ri, binding)] = cover.as_slice() else {
                continue;
            };
            let r = &old.rules[*ri];
            let Some(j) = r.context.iter().position(|l| {
                l.positive == lit.1 && {
                    let g: Vec<String> = l
                        .atom
                        .args
                        .iter()
                        .map(|t| match t {
                            relplan_front::ndr::Term::Var(v) => {
                                binding.get(v).cloned().unwrap_or_default()
                            }
                            relplan_front::ndr::Term::Const(c) => c.clone(),
                        })
                        .collect();
                    l.atom.name == required.0 && g == required.1
                }
            }) else {
                continue;
            };
            // Substitutes: dropping the literal, or any literal true in s
            // over objects the binding names (lifted back to its variables).
            let inverse: BTreeMap<&String, &String> = binding.iter().map(|(v, o)| (o, v)).collect();
            let mut subs: Vec<Option<relplan_front::ndr::Literal>> = vec![None];
            for (name, args) in &ns {
                let lifted: Option<Vec<relplan_front::ndr::Term>> = args
                    .iter()
                    .map(|o| {
                        inverse
                            .get(o)
                            .map(|v| relplan_front::ndr::Term::Var((*v).clone()))
                    })
                    .collect();
                if let Some(args) = lifted {
                    let mut l = r.context[j].clone();
                    l.positive = true;
                    l.atom.name = name.clone();
                    l.atom.args = args;
                    if !r.context.contains(&l) {
                        subs.push(Some(l));
                    }
                }
            }
            for sub in subs {
                tried += 1;
                if tried > 64 {
                    return Ok(None);
                }
                let mut alt = old.clone();
                match sub {
                    Some(l) => alt.rules[*ri].context[j] = l,
                    None => {
                        alt.rules[*ri].context.remove(j);
                    }
                }
                if log_likelihood(&alt, &self.exps) < base - tol {
                    continue;
                }
                self.set_rules(alt);
                self.set_bonus(self.cfg.algo.capabilities().pays_rmax)?;
                let b = self.model()?.belief_of(s);
                let (plan, _, _) = self.plan(&b, steps_left, &[], rng)?;
                if !plan.is_empty() {
                    return Ok(Some(plan));
                }
            }
        }
        self.set_rules(old);
        Ok(None)
    }
}
