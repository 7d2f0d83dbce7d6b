//! The rule model's belief update (PRADA's, thesis §3.3): the probability
//! that each ground rule is the unique cover, and each variable's next
//! marginal, recomputed only where a step changed what they read.

use super::{key, RuleModel};
use crate::prada::model::{lit_prob, same_size, BeliefModel};
use crate::prada::RULE_MIN_PROB;
use crate::prada::{GoalLiteral, PradaError};
use relplan_task::sim::belief::Frontier;

impl<'t> RuleModel<'t> {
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
    fn reward(&mut self, before: Option<&[f64]>, action: Option<usize>) -> Result<f64, PradaError> {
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
        Ok(r?)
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
    fn set_start(&mut self, belief: &[f64]) -> Result<(), PradaError> {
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
    fn weights(&mut self) -> Result<&[f64], PradaError> {
        Ok(&self.cur.w)
    }
    fn advance(&mut self, action: Option<usize>) -> Result<f64, PradaError> {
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
                        return Err(e.into());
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
    fn surely_applies(&mut self, action: usize) -> Result<bool, PradaError> {
        Ok(self.by_action[action]
            .iter()
            .any(|&r| self.cur.u[r] >= 1.0 - 1e-9))
    }
    fn set_goal(&mut self, literals: &[GoalLiteral]) -> Result<(), PradaError> {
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
                .ok_or_else(|| PradaError::GoalName {
                    name: name.to_string(),
                    what: "fluent",
                })?;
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
