//! The agent's planning on what it has learned: value iteration, UCT,
//! PRADA and the determinized search on the rules, or the planner crate's
//! planners on the thesis learner's RDDL.

use super::*;

impl<'t> Agent<'t> {
    /// E³'s planned exploration (REX with no plan to the goal): a plan
    /// from `belief` on the learned rules with R_max for each rule known
    /// fewer than ζ times (and, where the agent is, each default rule), as
    /// R-MAX plans; and its value. Empty when no unknown rule is worth
    /// reaching. The agent is back to its own bonus afterwards.
    pub(super) fn exploration_plan(
        &mut self,
        belief: &[f64],
        steps_left: u64,
        rng: &mut SimRng,
    ) -> Result<(Vec<usize>, f64), RlError> {
        let was = self.optimistic;
        self.set_bonus(true)?;
        let planned = self.plan(belief, steps_left, &[], rng);
        self.set_bonus(was)?;
        let (plan, value, _) = planned?;
        Ok((plan, value))
    }

    /// PRADA on the learned rules from `s`, never choosing `forbidden`:
    /// the plan (task actions, which are model actions) and its value, and
    /// the value of doing nothing.
    pub(super) fn plan(
        &mut self,
        belief: &[f64],
        steps_left: u64,
        forbidden: &[usize],
        rng: &mut SimRng,
    ) -> Result<(Vec<usize>, f64, f64), RlError> {
        let horizon = self.cfg.horizon.min(steps_left as usize).max(1);
        // The episode goes on after the horizon: value the states plans
        // end in (what an action on the horizon's last step leads to).
        let settle = (horizon as u64) < steps_left;
        let params = relplan_plan::prada::Params {
            samples: self.cfg.samples,
            discount: self.cfg.discount.unwrap_or(self.task.discount),
            settle,
            ..Default::default()
        };
        if let Learner::Thesis(_) = self.cfg.learner {
            let s = &belief[..self.task.state.len()];
            let Some(m) = self.thesis.as_mut() else {
                return Ok((Vec::new(), 0.0, 0.0));
            };
            let other = match self.cfg.planner {
                Planner::Vi => None,
                Planner::Uct => Some("uct"),
                Planner::Prada => Some("prada"),
                Planner::Auto => match m.plan(s, horizon as u32, forbidden) {
                    Ok((a, value, nothing)) => {
                        return Ok((a.into_iter().collect(), value, nothing))
                    }
                    Err(e) => {
                        tracing::debug!("rl: value iteration on the learned RDDL: {e}; UCT");
                        Some("uct")
                    }
                },
            };
            return match other {
                None => {
                    let (a, value, nothing) = m.plan(s, horizon as u32, forbidden)?;
                    Ok((a.into_iter().collect(), value, nothing))
                }
                Some(p) => {
                    let a = m.act(s, horizon as u32, p, self.cfg.samples, rng)?;
                    Ok((a.into_iter().collect(), 0.0, 0.0))
                }
            };
        }
        if !self.prada_plans() {
            match self.plan_vi(belief, horizon, settle, params.discount, forbidden, rng) {
                Ok(c) => {
                    let (mut first, mut value) = (c.first, c.value);
                    if self.cfg.algo.capabilities().vmin {
                        if let Some((a, x)) = deferred(&c) {
                            (first, value) = (Some(a), x);
                        }
                    }
                    return Ok((first.into_iter().collect(), value, c.nothing));
                }
                Err(e) if self.cfg.planner == Planner::Auto => {
                    tracing::debug!(
                        "rl: value iteration gave up ({e}); PRADA until {} experiences",
                        2 * self.exps.len().max(10)
                    );
                    self.vi_failed = Some(self.exps.len());
                    self.vi = None;
                    self.set_bonus(self.optimistic)?;
                }
                Err(e) => return Err(e),
            }
        }
        let refused = self.refused_at(belief);
        let m = self.model()?;
        m.set_forbidden(forbidden)?;
        m.set_refused(&refused)?;
        let p = relplan_plan::prada::prada(m, belief, horizon, &params, rng)?;
        if p.actions.is_empty() && self.cfg.planner == Planner::Auto {
            // PRADA's random sequences miss long ways (five blocks): a plan
            // of the determinization, judged by PRADA's own value.
            if let Some(seq) =
                self.plan_determinized(belief, horizon, settle, params.discount, forbidden)?
            {
                let m = self.model()?;
                let steps = horizon + settle as usize;
                let value = relplan_plan::prada::evaluate(m, belief, &seq, steps, params.discount)?;
                tracing::debug!(
                    "rl: no PRADA plan; the determinization's {seq:?} is worth {value:.3} (nothing {:.3}; {} states)",
                    p.do_nothing,
                    self.det.as_ref().map_or(0, |d| d.states_len())
                );
                if value > p.do_nothing + params.threshold {
                    return Ok((seq, value, p.do_nothing));
                }
            }
        }
        Ok((p.actions, p.value, p.do_nothing))
    }

    /// A model of the current rules for value iteration, UCT and the
    /// determinized search, limited to `--vi-states` states.
    pub(super) fn rule_vi(&self) -> Result<vi::RuleVi<'t>, RlError> {
        let mut vi = vi::RuleVi::new(self.task, &self.rules, self.goal)?;
        vi.max_states = self.cfg.vi_states;
        Ok(vi)
    }

    /// A plan in the most-likely-outcome determinization of the rules, the
    /// first the greedy search finds ([`vi::RuleVi::determinized`]), over at most as many states
    /// as value iteration may reach (`--vi-states`); its steps are kept for
    /// the current rules.
    pub(super) fn plan_determinized(
        &mut self,
        belief: &[f64],
        horizon: usize,
        settle: bool,
        discount: f64,
        forbidden: &[usize],
    ) -> Result<Option<Vec<usize>>, RlError> {
        if self.det.is_none() {
            self.det = Some(self.rule_vi()?);
        }
        let mut det = self.det.take().expect("just built");
        det.settle = settle;
        self.tell_refusals(&mut det);
        let this = &*self;
        let bonus = |parts: &[Part], a: usize, here: bool| this.bonus(parts, a, here);
        let s = &belief[..self.task.state.len()];
        let goal = self.goal_lits.as_deref();
        let plan = det.determinized(s, horizon, discount, forbidden, goal, &bonus, &self.v);
        // Each search is bounded by the limit; the model it fills, with the
        // outcomes the searches did not follow, is kept up to ten times
        // that, then the next search starts afresh.
        if det.states_len() < det.max_states.saturating_mul(10) {
            self.det = Some(det);
        }
        plan
    }

    /// Value iteration on the rules (see [`vi`]).
    pub(super) fn plan_vi(
        &mut self,
        belief: &[f64],
        horizon: usize,
        settle: bool,
        discount: f64,
        forbidden: &[usize],
        rng: &mut SimRng,
    ) -> Result<vi::Choice, RlError> {
        if self.vi.is_none() {
            self.vi = Some(self.rule_vi()?);
        }
        let mut vi = self.vi.take().expect("just built");
        vi.settle = settle;
        self.tell_refusals(&mut vi);
        let this = &*self;
        let bonus = |parts: &[Part], a: usize, here: bool| this.bonus(parts, a, here);
        let s = &belief[..self.task.state.len()];
        let choice = if self.cfg.planner == Planner::Uct {
            vi.uct(
                s,
                horizon,
                discount,
                forbidden,
                &bonus,
                &self.v,
                self.cfg.samples,
                rng,
            )
        } else {
            vi.plan(s, horizon, discount, forbidden, &bonus, &self.v)
        };
        self.vi = Some(vi);
        choice
    }
}

/// The plan a choice of doing nothing first only defers, if it does: V-MIN
/// reads an empty plan worth V_min as "stop here", but when waiting is
/// worth more than never acting, it is a plan to act later. In the agent's
/// model waiting changes nothing, so waiting and then acting is worth more
/// than acting now only by where the horizon cuts the plan (a break that
/// costs a step after the carry falls past it): the agent acts now, with
/// the best action, if that too beats never acting.
pub(super) fn deferred(c: &vi::Choice) -> Option<(usize, f64)> {
    let (a, x) = c.acting?;
    (c.first.is_none() && x > c.idle + 1e-9 && c.value > c.idle + 1e-9).then_some((a, x))
}
