//! A run: episodes of the loop in which the agent, at each step, decides
//! (explore, plan, ask, stop, dead end) and then acts.

use super::*;

/// One run of `cfg.algo` on `task`: its episodes.
pub fn run(
    task: &GroundTask,
    cfg: &Config,
    run: usize,
    teacher: &mut dyn Teacher,
) -> Result<Vec<Episode>, RlError> {
    Ok(run_full(task, cfg, run, teacher)?.episodes)
}

/// A run's episodes, with what the agent saw and what it learned last.
pub struct RunResult {
    pub episodes: Vec<Episode>,
    pub experiences: Vec<Experience>,
    pub rules: RuleFile,
    /// The thesis learner's last model, as RDDL.
    pub rddl: Option<String>,
}

/// [`run`], keeping the experiences and the last rules.
pub fn run_full(
    task: &GroundTask,
    cfg: &Config,
    run: usize,
    teacher: &mut dyn Teacher,
) -> Result<RunResult, RlError> {
    run_changing(&[(1, task)], cfg, run, &mut [teacher])
}

/// What the agent does at a step, as [`Step::decide`] chooses it.
enum Decision {
    /// Take this task action.
    Act(usize),
    /// Do nothing for a step, as the teacher showed; the episode ends
    /// there when nothing changes.
    Wait,
    /// The agent stops: doing nothing is worth more than V_min.
    Stop,
    /// A dead end (nothing legal, the teacher says so, or REX gives up):
    /// the episode ends.
    DeadEnd,
}

/// One step of an episode: what the agent sees, and the world it acts in.
struct Step<'a, 't> {
    task: &'t GroundTask,
    cfg: &'t Config,
    run: usize,
    ep: usize,
    step: usize,
    s: &'a [f64],
    legal: Vec<usize>,
    steps_left: u64,
    vmin: f64,
    caps: Capabilities,
}

impl Step<'_, '_> {
    /// The agent's decision: explore (E³), plan (and, with dead-end
    /// avoidance, check the plan's risks), explore without a plan (REX),
    /// or ask the teacher (REX-D, V-MIN: after an excuse, a rule
    /// alternative or a subgoal has had its chance).
    fn decide(
        &self,
        agent: &mut Agent,
        e: &mut Episode,
        lost: &mut usize,
        lost_before: usize,
        teacher: &mut dyn Teacher,
        sim: &mut Simulator,
        rng: &mut SimRng,
    ) -> Result<Decision, RlError> {
        let (cfg, caps, s, steps_left) = (self.cfg, self.caps, self.s, self.steps_left);
        let ns = nstate(&agent.v.codec.literals(s));
        if let Some(a) = self.explore(agent, &ns, rng)? {
            e.exploratory += 1;
            return Ok(Decision::Act(a));
        }
        let b = agent.model()?.belief_of(s);
        let (mut choice, ask, no_plan) = self.plan(agent, e, &b, &ns, teacher, sim, rng)?;
        if choice.is_none() && !ask && !caps.asks {
            if self.legal.is_empty() {
                return Ok(Decision::DeadEnd);
            }
            // E³'s planned exploration: with no plan to the goal, a plan to
            // where the rules are not known yet (R_max for them, as R-MAX
            // pays); a random action only when there is none.
            let mut explore = None;
            if caps.plans_exploration {
                let (plan, value) = agent.exploration_plan(&b, steps_left, rng)?;
                tracing::debug!(
                    "rl: run {} episode {} step {}: exploration plan {:?} worth {value:.2}",
                    self.run,
                    self.ep + 1,
                    self.step,
                    plan.iter()
                        .map(|&a| self.task.actions[a].name.as_str())
                        .collect::<Vec<_>>()
                );
                explore = plan.first().copied();
            }
            if explore.is_none() {
                if cfg.give_up > 0 && lost_before >= cfg.give_up {
                    tracing::debug!(
                        "rl: run {} episode {}: no plan {lost_before} steps in a row; the agent gives up",
                        self.run,
                        self.ep + 1
                    );
                    return Ok(Decision::DeadEnd);
                }
                *lost = lost_before + 1;
            }
            e.exploratory += 1;
            choice = Some(explore.unwrap_or_else(|| {
                self.legal[rng.random_range(0..self.legal.len() as u64) as usize]
            }));
        }
        if ask {
            return self.ask(agent, e, choice, no_plan, teacher, sim, rng);
        }
        Ok(choice.map_or(Decision::Stop, Decision::Act))
    }

    /// E³: the least known legal action (not a too risky one), while some
    /// action is known fewer than ζ times.
    fn explore(
        &self,
        agent: &mut Agent,
        ns: &NState,
        rng: &mut SimRng,
    ) -> Result<Option<usize>, RlError> {
        if !self.caps.explores_by_count {
            return Ok(None);
        }
        let mut pool: Vec<usize> = Vec::new();
        let mut least = usize::MAX;
        for &a in &self.legal {
            let k = agent.k(ns, a);
            if k >= self.cfg.zeta || (self.cfg.dead_ends && agent.too_risky(self.s, a)?) {
                continue;
            }
            if k < least {
                least = k;
                pool.clear();
            }
            if k == least {
                pool.push(a);
            }
        }
        Ok((!pool.is_empty()).then(|| pool[rng.random_range(0..pool.len() as u64) as usize]))
    }

    /// A plan's first action, or a request to ask: (the action, whether to
    /// ask, whether the rules gave no plan at all, not only none worth
    /// V_min).
    #[allow(clippy::too_many_arguments)]
    fn plan(
        &self,
        agent: &mut Agent,
        e: &mut Episode,
        b: &[f64],
        ns: &NState,
        teacher: &mut dyn Teacher,
        sim: &mut Simulator,
        rng: &mut SimRng,
    ) -> Result<(Option<usize>, bool, bool), RlError> {
        let (cfg, caps, s, steps_left) = (self.cfg, self.caps, self.s, self.steps_left);
        let mut forbidden: Vec<usize> = Vec::new();
        loop {
            let (plan, value, nothing) = agent.plan(b, steps_left, &forbidden, rng)?;
            tracing::debug!(
                "rl: run {} episode {} step {}: plan {:?} worth {value:.2} (nothing {nothing:.2}, V_min {})",
                self.run,
                self.ep + 1,
                self.step,
                plan.iter().map(|&a| self.task.actions[a].name.as_str()).collect::<Vec<_>>(),
                self.vmin
            );
            // T_vmin: the request is worth V_min.
            let best_other = if plan.is_empty() { nothing } else { value };
            if caps.vmin && self.vmin > best_other {
                return Ok((None, true, plan.is_empty()));
            }
            let Some(&a) = plan.first() else {
                if caps.vmin && forbidden.is_empty() {
                    // Doing nothing is worth more than V_min: stop.
                    tracing::debug!(
                        "rl: run {} episode {}: the agent stops",
                        self.run,
                        self.ep + 1
                    );
                    return Ok((None, false, false));
                }
                return Ok((None, caps.asks, true));
            };
            if cfg.dead_ends {
                let risks = agent.risks(s, a, steps_left, rng)?;
                if !risks.is_empty() {
                    forbidden.push(a);
                    let (alt, _, _) = agent.plan(b, steps_left, &forbidden, rng)?;
                    if !alt.is_empty() && forbidden.len() < 8 {
                        continue; // analyse the new plan the same way
                    }
                    if caps.asks {
                        e.confirmations += 1;
                        let risk = risks.iter().map(|r| r.1).fold(0.0, f64::max);
                        if teacher.confirm(sim, s, a, risk, rng) {
                            for (l, r) in risks {
                                let d = agent.dangerous.entry(l).or_insert(0.0);
                                *d = d.max(r + 1e-3);
                            }
                        } else {
                            return Ok((None, true, false));
                        }
                    }
                }
            }
            let k = agent.k(ns, a);
            if k < cfg.zeta {
                tracing::debug!(
                    "rl: run {} episode {} step {}: explores {} (known {k} times){}",
                    self.run,
                    self.ep + 1,
                    self.step,
                    self.task.actions[a].name,
                    if self.legal.is_empty() {
                        "; nothing is legal"
                    } else if !self.legal.contains(&a) {
                        "; not legal here"
                    } else {
                        ""
                    }
                );
                e.exploratory += 1;
            }
            return Ok((Some(a), false, false));
        }
    }

    /// Asking: an excuse gives guidance and, for REX-D, maybe a rule
    /// alternative to try first; with subgoals, the agent does what can be
    /// done without the missing literal, and asks only then.
    #[allow(clippy::too_many_arguments)]
    fn ask(
        &self,
        agent: &mut Agent,
        e: &mut Episode,
        mut choice: Option<usize>,
        no_plan: bool,
        teacher: &mut dyn Teacher,
        sim: &mut Simulator,
        rng: &mut SimRng,
    ) -> Result<Decision, RlError> {
        let (cfg, s, steps_left) = (self.cfg, self.s, self.steps_left);
        let mut guidance: Vec<Guidance> = Vec::new();
        let mut missing: Option<Lit> = None;
        if cfg.excuses {
            if let Some((x, g)) = agent.excuse(s, steps_left, rng)? {
                if matches!(g, Guidance::Requires { .. }) {
                    if let Some(plan) = agent.try_alternative(s, x.literal, steps_left, rng)? {
                        e.alternatives += 1;
                        choice = plan.first().copied();
                    }
                }
                missing = Some(x.literal);
                guidance.push(g);
            }
        }
        if let Some(l) = missing.filter(|_| choice.is_none() && no_plan && cfg.subgoals) {
            if let Some((a, sub)) = agent.toward_subgoal(s, l, steps_left)? {
                tracing::debug!(
                    "rl: run {} episode {}: toward the subgoal {:?} with {}",
                    self.run,
                    self.ep + 1,
                    sub.iter()
                        .map(|&l| excuse::literal_text(agent.model().expect("built"), l))
                        .collect::<Vec<_>>(),
                    self.task.actions[a].name
                );
                e.subgoal_actions += 1;
                choice = Some(a);
            }
        }
        if let Some(a) = choice {
            return Ok(Decision::Act(a));
        }
        e.demonstrations += 1;
        e.guidance.extend(guidance.iter().map(|g| g.to_string()));
        let req = Request {
            state: s,
            steps_left,
            guidance: &guidance,
        };
        Ok(match teacher.demonstrate(sim, &req, rng) {
            Answer::Act(a) => Decision::Act(a),
            Answer::DeadEnd => {
                tracing::debug!(
                    "rl: run {} episode {}: the teacher signals a dead end",
                    self.run,
                    self.ep + 1
                );
                Decision::DeadEnd
            }
            Answer::Nothing => Decision::Wait,
        })
    }
}

/// Takes action `a` in the world from `s`: an action whose preconditions
/// do not hold fails (the world refuses it and goes on as if nothing was
/// done), and the agent is told so. Returns the next state.
#[allow(clippy::too_many_arguments)]
fn act(
    agent: &mut Agent,
    task: &GroundTask,
    sim: &mut Simulator,
    s: &[f64],
    a: usize,
    legal: &[usize],
    e: &mut Episode,
    rng: &mut SimRng,
) -> Result<Vec<f64>, RlError> {
    let mut v = task.noop();
    if legal.contains(&a) {
        v[a] = 1.0;
    }
    let mut x = agent.v.codec.step(sim, s, &v, rng)?;
    x.action = task.actions[a].name.clone();
    x.refused = !legal.contains(&a);
    if x.refused {
        agent.refuse(s, a);
        e.refused += 1;
    }
    e.reward += x.reward.unwrap_or(0.0);
    e.actions += 1;
    agent.exps.push(x);
    Ok(sim.next.clone())
}

/// A run whose task changes (a new goal, a changed world): `tasks[i]`,
/// taught by `teachers[i]`, from its episode (1-based) on; the first
/// task's episode is 1. The agent keeps what it has seen across a change
/// and relearns from it; the tasks must have the same fluents and
/// actions.
pub fn run_changing(
    tasks: &[(usize, &GroundTask)],
    cfg: &Config,
    run: usize,
    teachers: &mut [&mut dyn Teacher],
) -> Result<RunResult, RlError> {
    if tasks.is_empty() || tasks[0].0 != 1 || tasks.len() != teachers.len() {
        return Err(RlError::Setup(
            "a run needs its first task from episode 1, and one teacher per task".into(),
        ));
    }
    let caps = cfg.algo.capabilities();
    if matches!(cfg.learner, Learner::Thesis(_)) && caps.pays_rmax {
        return Err(RlError::Setup(format!(
            "{} pays R_max for unknown rules, which the thesis learner's operators do not have: use rex or rex-d with it",
            cfg.algo.name()
        )));
    }
    let mut phase = 0;
    let mut task = tasks[0].1;
    let mut agent = Agent::new(task, cfg)?;
    let mut sim = Simulator::new(task);
    let mut rng = relplan_task::sim::rng(cfg.seed.wrapping_mul(1_000_003).wrapping_add(run as u64));
    let mut goal = agent.goal;
    let mut vmin = cfg.vmin;
    let mut out = Vec::new();
    for ep in 0..cfg.episodes {
        if tasks.get(phase + 1).is_some_and(|t| t.0 == ep + 1) {
            phase += 1;
            task = tasks[phase].1;
            tracing::debug!(
                "rl: run {run}: from episode {} on, {}",
                ep + 1,
                task.instance
            );
            agent = agent.moved_to(task)?;
            sim = Simulator::new(task);
            goal = agent.goal;
        }
        let teacher = &mut *teachers[phase];
        if let Some(&(_, x)) = cfg.vmin_at.iter().rev().find(|(e, _)| *e == ep + 1) {
            vmin = x;
        }
        if caps.vmin {
            if let Some(x) = teacher.vmin(ep + 1, vmin) {
                vmin = x;
            }
        }
        let mut s = task.init.clone();
        let mut stuck = 0;
        // Steps in a row with no plan at all (REX without a teacher).
        let mut lost = 0;
        let mut e = Episode {
            instance: task.instance.clone(),
            run,
            episode: ep + 1,
            actions: 0,
            exploratory: 0,
            demonstrations: 0,
            alternatives: 0,
            confirmations: 0,
            subgoal_actions: 0,
            refused: 0,
            reward: 0.0,
            success: false,
            dead_end: false,
            vmin,
            guidance: Vec::new(),
            dangerous: Vec::new(),
        };
        for step in 0..cfg.max_actions {
            if at_goal(&mut sim, goal, &s) {
                // The step that sets the marker pays the goal's reward,
                // whatever the agent does: the world pays it, not an action.
                if let Some(g) = goal.filter(|&g| s[g] == 0.0) {
                    e.reward += sim.step(&s, &task.noop(), &mut rng)?;
                    s = sim.next.clone();
                    debug_assert!(s[g] != 0.0);
                }
                break;
            }
            let legal: Vec<usize> = experience::legal_actions(&mut sim, &s)
                .into_iter()
                .flatten()
                .collect();
            let steps_left = (cfg.max_actions - step) as u64;
            // With nothing legal the agent may still try what it planned
            // (and learn from the failure), `dead_end_tries` times.
            if legal.is_empty() && stuck >= cfg.dead_end_tries {
                tracing::debug!(
                    "rl: run {run} episode {}: a dead end after {step} actions",
                    ep + 1
                );
                agent.dead_end(&mut e, &s, steps_left, &mut rng)?;
                break;
            }
            if legal.is_empty() {
                stuck += 1;
            }
            agent.relearn()?;
            agent.set_bonus(caps.pays_rmax)?;
            // Steps with no plan in a row: this one is counted only if it
            // ends up acting at random.
            let lost_before = std::mem::take(&mut lost);
            let here = Step {
                task,
                cfg,
                run,
                ep,
                step,
                s: &s,
                legal,
                steps_left,
                vmin,
                caps,
            };
            let decision = here.decide(
                &mut agent,
                &mut e,
                &mut lost,
                lost_before,
                teacher,
                &mut sim,
                &mut rng,
            )?;
            let legal = here.legal;
            match decision {
                Decision::Act(a) => {
                    s = act(&mut agent, task, &mut sim, &s, a, &legal, &mut e, &mut rng)?;
                }
                Decision::Stop => break,
                Decision::DeadEnd => {
                    agent.dead_end(&mut e, &s, steps_left, &mut rng)?;
                    break;
                }
                Decision::Wait => {
                    // Doing nothing, as the teacher shows.
                    let x = agent.v.codec.step(&mut sim, &s, &task.noop(), &mut rng)?;
                    e.reward += x.reward.unwrap_or(0.0);
                    e.actions += 1;
                    let same = sim.next == s;
                    s = sim.next.clone();
                    agent.exps.push(x);
                    if same {
                        tracing::debug!(
                            "rl: run {run} episode {}: the teacher shows a dead end",
                            ep + 1
                        );
                        agent.dead_end(&mut e, &s, steps_left, &mut rng)?;
                        break;
                    }
                }
            }
        }
        e.success = at_goal(&mut sim, goal, &s);
        e.dangerous = agent
            .dangerous
            .iter()
            .map(|(&(v, x), &d)| {
                let n = &task.state[v].name;
                (if x { n.clone() } else { format!("-{n}") }, d)
            })
            .collect();
        tracing::debug!(
            "rl: run {run} episode {} ends; rules (counts {:?}, default {:?}):\n{}",
            ep + 1,
            agent.count.per_rule,
            agent.count.default_per_action,
            relplan_front::ndr::print(&agent.rules)
        );
        out.push(e);
    }
    Ok(RunResult {
        episodes: out,
        experiences: agent.exps,
        rules: agent.rules,
        rddl: agent.thesis.map(|m| m.rddl),
    })
}

/// The goal holds in `s`: its marker is set, or is set next whatever
/// happens (our domains set `goal-reward-received` one step after the goal
/// holds; the world tells the agent it has arrived).
pub(super) fn at_goal(sim: &mut Simulator, goal: Option<usize>, s: &[f64]) -> bool {
    let Some(g) = goal else {
        return false;
    };
    s[g] != 0.0
        || sim
            .outcomes(s, &sim.task.noop(), 4096)
            .is_some_and(|os| !os.is_empty() && os.iter().all(|o| o.next[g] != 0.0))
}
