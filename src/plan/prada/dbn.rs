//! The grounded DBN of a task as PRADA's model, through the factored
//! frontier of [`relplan_task::sim::belief::Frontier`].

use super::model::{lit_prob, same_size, BeliefModel, Lit};
use super::rules::key;
use super::{GoalLiteral, PradaError};
use crate::PlanError;
use relplan_task::ground::GroundTask;
use relplan_task::sim::belief::Frontier;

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
        let frontier = Frontier::new(task)?;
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
    fn set_start(&mut self, belief: &[f64]) -> Result<(), PradaError> {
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
    fn weights(&mut self) -> Result<&[f64], PradaError> {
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
    fn advance(&mut self, action: Option<usize>) -> Result<f64, PradaError> {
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
    fn set_goal(&mut self, literals: &[GoalLiteral]) -> Result<(), PradaError> {
        let task = self.frontier.sim.task;
        let mut goal = Vec::new();
        for (pos, name, args) in literals {
            let k = key(name, args);
            let v = task
                .state
                .iter()
                .position(|f| key(&f.fluent, &f.args) == k)
                .ok_or_else(|| PradaError::GoalName {
                    name: name.to_string(),
                    what: "state fluent",
                })?;
            goal.push((v, *pos));
        }
        self.goal = Some(goal);
        Ok(())
    }

    fn surely_applies(&mut self, action: usize) -> Result<bool, PradaError> {
        self.load_action(Some(action));
        Ok(self.frontier.legal_probability(&self.cur, &self.act_buf)? >= 1.0 - 1e-9)
    }
}
