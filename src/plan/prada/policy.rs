//! PRADA or A-PRADA as a policy that replans every few actions.

use super::model::BeliefModel;
use super::{a_prada, prada, DbnModel, Params, Plan, PradaError, RuleModel};
use crate::PlanError;
use relplan_task::ground::GroundTask;
use relplan_task::sim::policy::Policy;
use relplan_task::sim::{SimRng, Simulator};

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
    pub error: Option<PradaError>,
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
            error: self.error.as_ref().map(|e| e.to_string()),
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
            model.set_goal(g)?;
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
    ) -> Result<Plan, PradaError> {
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
