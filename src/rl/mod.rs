//! Learning by acting, with a teacher in the loop (thesis chapter 4,
//! algorithms.md §6): REX and REX-D (Alg. 1) so far.
//!
//! Each step the agent relearns its model (Pasula's NDR rules) from what
//! it has seen, counts how well it knows each legal action in the current
//! state (the relational count k(s, a) of Eq. 4.1: the experiences of the
//! rule that covers (s, a)), and:
//! - if some action is known fewer than ζ times, explores the least known
//!   one;
//! - otherwise plans with PRADA on the learned rules and the task's
//!   reward, and does the plan's first action;
//! - with no plan, REX-D asks the teacher for a demonstration; REX (the
//!   E³-style baseline without a teacher) explores a random legal action.
//!
//! A planned action whose preconditions do not hold in the world fails:
//! nothing is done that step, and the agent records the attempt with what
//! happened, so that it learns the precondition.
//!
//! An episode starts from the instance's initial state and ends at the
//! goal (when `goal-reward-received` is or surely becomes true), at a dead
//! end (no legal action, or the teacher shows doing nothing where nothing
//! changes), or after `max_actions`. The world is the task's simulator; the teacher (an
//! automated one here) plans with the true model.
//!
//! Invariants: a run is a function of (config, run index); the agent sees
//! only its experiences and the teacher's actions, never the true model.

use crate::ground::GroundTask;
use crate::learn::experience::{self, Codec, Experience};
use crate::ndr::semantics::{covering, NState};
use crate::ndr::RuleFile;
use crate::sim::policy::Policy;
use crate::sim::{SimRng, Simulator};
use rand::RngExt;
use std::collections::BTreeMap;

#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub enum Algo {
    Rex,
    RexD,
}

impl Algo {
    pub fn parse(s: &str) -> Option<Algo> {
        match s {
            "rex" => Some(Algo::Rex),
            "rex-d" => Some(Algo::RexD),
            _ => None,
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            Algo::Rex => "rex",
            Algo::RexD => "rex-d",
        }
    }
}

#[derive(Clone, Debug)]
pub struct Config {
    pub algo: Algo,
    pub episodes: usize,
    /// An action is known in a state when its rule covers ζ experiences.
    pub zeta: usize,
    pub max_actions: usize,
    /// PRADA's samples and horizon on the learned rules.
    pub samples: usize,
    pub horizon: usize,
    pub seed: u64,
}

impl Default for Config {
    fn default() -> Config {
        Config {
            algo: Algo::RexD,
            episodes: 10,
            zeta: 2,
            max_actions: 100,
            samples: 1000,
            horizon: 10,
            seed: 0,
        }
    }
}

/// What happened in one episode.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Episode {
    pub run: usize,
    pub episode: usize,
    pub actions: usize,
    pub exploratory: usize,
    pub demonstrations: usize,
    pub reward: f64,
    pub success: bool,
}

/// A teacher: given the state, the action to demonstrate (None: doing
/// nothing is best; where doing nothing changes nothing, that is the
/// teacher's sign of a dead end, and the episode ends).
pub trait Teacher {
    fn demonstrate(
        &mut self,
        sim: &mut Simulator,
        state: &[f64],
        steps_left: u64,
        rng: &mut SimRng,
    ) -> Option<usize>;
}

/// The automated teacher of the thesis's experiments: it plans with the
/// true model (value iteration when the instance is small enough, UCT
/// with a fixed number of iterations otherwise).
pub struct AutoTeacher<'t> {
    policy: Box<dyn Policy + 't>,
    out: Vec<f64>,
}

impl<'t> AutoTeacher<'t> {
    pub fn new(task: &'t GroundTask) -> Result<AutoTeacher<'t>, String> {
        let policy = match crate::plan::by_name("vi", task, &Default::default()) {
            Ok(p) => p,
            Err(_) => crate::plan::by_name(
                "uct",
                task,
                &crate::plan::thts::Config {
                    iterations: Some(2000),
                    time_per_decision: None,
                    ..Default::default()
                },
            )
            .map_err(|e| e.to_string())?,
        };
        Ok(AutoTeacher {
            policy,
            out: vec![0.0; task.actions.len()],
        })
    }
}

impl Teacher for AutoTeacher<'_> {
    fn demonstrate(
        &mut self,
        sim: &mut Simulator,
        state: &[f64],
        steps_left: u64,
        rng: &mut SimRng,
    ) -> Option<usize> {
        self.out.iter_mut().for_each(|x| *x = 0.0);
        self.policy
            .act(sim, state, steps_left.max(1), rng, &mut self.out);
        self.out.iter().position(|&x| x != 0.0)
    }
}

/// The relational counts of a rule set over the experiences: per rule
/// (by index), and per action symbol for the default rule.
struct Counts {
    per_rule: BTreeMap<usize, usize>,
    default_per_action: BTreeMap<String, usize>,
}

fn counts(rules: &RuleFile, exps: &[Experience], objects: &[String]) -> Counts {
    let mut c = Counts {
        per_rule: BTreeMap::new(),
        default_per_action: BTreeMap::new(),
    };
    for e in exps {
        add_count(&mut c, rules, e, objects);
    }
    c
}

fn add_count(c: &mut Counts, rules: &RuleFile, e: &Experience, objects: &[String]) {
    let s: NState = e
        .state
        .iter()
        .map(|l| experience::literal_atom(l))
        .collect();
    let a = experience::literal_atom(&e.action);
    match covering(rules, &s, &a, objects).as_slice() {
        [(i, _)] => *c.per_rule.entry(*i).or_default() += 1,
        _ => *c.default_per_action.entry(a.0).or_default() += 1,
    }
}

/// k(s, a): the experiences of the rule that covers (s, a), or, when no
/// single rule does, those of the default rule with the same action.
fn known(
    c: &Counts,
    rules: &RuleFile,
    s: &NState,
    a: &(String, Vec<String>),
    objects: &[String],
) -> usize {
    match covering(rules, s, a, objects).as_slice() {
        [(i, _)] => c.per_rule.get(i).copied().unwrap_or(0),
        _ => c.default_per_action.get(&a.0).copied().unwrap_or(0),
    }
}

/// One run of `cfg.algo` on `task`: its episodes.
pub fn run(
    task: &GroundTask,
    cfg: &Config,
    run: usize,
    teacher: &mut dyn Teacher,
) -> Result<Vec<Episode>, String> {
    let codec = Codec::new(task).map_err(|e| e.to_string())?;
    let mut sim = Simulator::new(task);
    let mut rng = crate::sim::rng(cfg.seed.wrapping_mul(1_000_003).wrapping_add(run as u64));
    let goal = task
        .state
        .iter()
        .position(|f| f.name == "goal-reward-received");
    let mut objects: Vec<String> = codec
        .literals(&task.init)
        .iter()
        .flat_map(|l| experience::literal_atom(l).1)
        .chain(
            task.actions
                .iter()
                .flat_map(|a| experience::literal_atom(&a.name).1),
        )
        .collect();
    objects.sort();
    objects.dedup();
    let mut exps: Vec<Experience> = Vec::new();
    let mut rules = RuleFile::default();
    let mut learned_on = usize::MAX;
    let mut model: Option<crate::plan::prada::RuleModel> = None;
    let mut count = Counts {
        per_rule: BTreeMap::new(),
        default_per_action: BTreeMap::new(),
    };
    let mut out = Vec::new();
    let params = crate::learn::pasula::Params::default();
    for ep in 0..cfg.episodes {
        let mut s = task.init.clone();
        let mut e = Episode {
            run,
            episode: ep + 1,
            actions: 0,
            exploratory: 0,
            demonstrations: 0,
            reward: 0.0,
            success: false,
        };
        for step in 0..cfg.max_actions {
            if at_goal(&mut sim, goal, &s) {
                break;
            }
            let legal: Vec<usize> = experience::legal_actions(&mut sim, &s)
                .into_iter()
                .flatten()
                .collect();
            if legal.is_empty() {
                tracing::debug!(
                    "rl: run {run} episode {}: a dead end after {step} actions",
                    ep + 1
                );
                break; // a dead end
            }
            // Relearn when the newest experience surprises the rules (or
            // every 10 experiences); otherwise only count it.
            if !exps.is_empty() && learned_on != exps.len() {
                let last = exps.last().expect("not empty");
                let surprise = crate::learn::rules_probability(&rules, last) < 0.05;
                if surprise
                    || exps.len() >= learned_on.saturating_add(10)
                    || learned_on == usize::MAX
                {
                    rules = crate::learn::pasula::learn(&exps, &params, &mut |_, _| {})?.rules;
                    model = None;
                    learned_on = exps.len();
                    count = counts(&rules, &exps, &objects);
                } else {
                    add_count(&mut count, &rules, last, &objects);
                }
            }
            let c = &count;
            let ns: NState = codec
                .literals(&s)
                .iter()
                .map(|l| experience::literal_atom(l))
                .collect();
            let ks: Vec<usize> = legal
                .iter()
                .map(|&a| {
                    known(
                        c,
                        &rules,
                        &ns,
                        &experience::literal_atom(&task.actions[a].name),
                        &objects,
                    )
                })
                .collect();
            let least = *ks.iter().min().unwrap_or(&0);
            let steps_left = (cfg.max_actions - step) as u64;
            let choice = if least < cfg.zeta {
                let pool: Vec<usize> = legal
                    .iter()
                    .zip(&ks)
                    .filter(|(_, &k)| k == least)
                    .map(|(&a, _)| a)
                    .collect();
                e.exploratory += 1;
                Some(pool[rng.random_range(0..pool.len() as u64) as usize])
            } else {
                // The planning model is built once per learned rule set.
                if model.is_none() && !rules.rules.is_empty() {
                    model = Some(
                        crate::plan::prada::RuleModel::new(task, &rules)
                            .map_err(|e| e.to_string())?,
                    );
                }
                let planned = match model.as_mut() {
                    Some(m) => plan_first(m, &s, cfg, steps_left, &mut rng)?,
                    None => None,
                };
                match planned {
                    Some(a) => Some(a),
                    None => {
                        match cfg.algo {
                            Algo::RexD => {
                                e.demonstrations += 1;
                                let d = teacher.demonstrate(&mut sim, &s, steps_left, &mut rng);
                                if d.is_none() {
                                    // Doing nothing, as the teacher shows.
                                    let x = codec
                                        .step(&mut sim, &s, &task.noop(), &mut rng)
                                        .map_err(|e| e.to_string())?;
                                    e.reward += x.reward.unwrap_or(0.0);
                                    e.actions += 1;
                                    let same = sim.next == s;
                                    s = sim.next.clone();
                                    exps.push(x);
                                    if same {
                                        tracing::debug!("rl: run {run} episode {}: the teacher signals a dead end", ep + 1);
                                        break;
                                    }
                                    continue;
                                }
                                d
                            }
                            Algo::Rex => {
                                e.exploratory += 1;
                                Some(legal[rng.random_range(0..legal.len() as u64) as usize])
                            }
                        }
                    }
                }
            };
            let Some(a) = choice else {
                tracing::debug!(
                    "rl: run {run} episode {}: the teacher sees no way on after {step} actions in {:?}",
                    ep + 1,
                    codec.literals(&s)
                );
                break; // the teacher sees no way on
            };
            // An action whose preconditions do not hold fails: the world
            // goes on as if nothing was done, and the agent sees that.
            let mut v = task.noop();
            if legal.contains(&a) {
                v[a] = 1.0;
            }
            let mut x = codec
                .step(&mut sim, &s, &v, &mut rng)
                .map_err(|e| e.to_string())?;
            x.action = task.actions[a].name.clone();
            e.reward += x.reward.unwrap_or(0.0);
            e.actions += 1;
            s = sim.next.clone();
            exps.push(x);
        }
        e.success = at_goal(&mut sim, goal, &s);
        out.push(e);
    }
    Ok(out)
}

/// The goal holds in `s`: its marker is set, or is set next whatever
/// happens (our domains set `goal-reward-received` one step after the goal
/// holds; the world tells the agent it has arrived).
fn at_goal(sim: &mut Simulator, goal: Option<usize>, s: &[f64]) -> bool {
    let Some(g) = goal else {
        return false;
    };
    s[g] != 0.0
        || sim
            .outcomes(s, &sim.task.noop(), 4096)
            .is_some_and(|os| !os.is_empty() && os.iter().all(|o| o.next[g] != 0.0))
}

/// PRADA on the learned rules from `s`: the plan's first action, if there
/// is a plan.
fn plan_first(
    model: &mut crate::plan::prada::RuleModel,
    s: &[f64],
    cfg: &Config,
    steps_left: u64,
    rng: &mut SimRng,
) -> Result<Option<usize>, String> {
    use crate::plan::prada::{prada, BeliefModel, Params};
    let b = model.belief_of(s);
    let params = Params {
        samples: cfg.samples,
        ..Params::default()
    };
    let horizon = cfg.horizon.min(steps_left as usize).max(1);
    let plan = prada(model, &b, horizon, &params, rng)?;
    Ok(plan.actions.first().map(|&m| model.actions()[m]))
}

/// Per-episode means over runs.
#[derive(Clone, Debug, serde::Serialize)]
pub struct EpisodeMean {
    pub episode: usize,
    pub runs: usize,
    pub actions: f64,
    pub exploratory: f64,
    pub exploratory_se: f64,
    pub demonstrations: f64,
    pub demonstrations_se: f64,
    pub reward: f64,
    pub reward_se: f64,
    pub success: f64,
}

/// `runs` independent runs in parallel (`jobs` threads), each with its own
/// automated teacher; writes `episodes.csv` (one line per run and
/// episode), `summary.csv` and `rl.svg` into `out` before returning the
/// means.
pub fn experiment(
    task: &GroundTask,
    cfg: &Config,
    runs: usize,
    jobs: usize,
    out: &std::path::Path,
    on_run: &(dyn Fn() + Sync),
) -> Result<Vec<EpisodeMean>, String> {
    use rayon::prelude::*;
    if runs == 0 || cfg.episodes == 0 {
        return Err("give at least one run and one episode".into());
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.max(1))
        .build()
        .map_err(|e| e.to_string())?;
    let results: Vec<Result<Vec<Episode>, String>> = pool.install(|| {
        (0..runs)
            .into_par_iter()
            .map(|r| {
                let mut teacher = AutoTeacher::new(task)?;
                let eps = run(task, cfg, r, &mut teacher);
                on_run();
                eps
            })
            .collect()
    });
    let mut all: Vec<Episode> = Vec::new();
    for r in results {
        all.extend(r?);
    }
    let means: Vec<EpisodeMean> = (1..=cfg.episodes)
        .map(|ep| {
            let mine: Vec<&Episode> = all.iter().filter(|e| e.episode == ep).collect();
            let stat = |f: &dyn Fn(&Episode) -> f64| {
                let xs: Vec<f64> = mine.iter().map(|e| f(e)).collect();
                crate::sim::run::summary(&xs)
            };
            let (ex, _, ex_se) = stat(&|e| e.exploratory as f64);
            let (de, _, de_se) = stat(&|e| e.demonstrations as f64);
            let (re, _, re_se) = stat(&|e| e.reward);
            EpisodeMean {
                episode: ep,
                runs: mine.len(),
                actions: stat(&|e| e.actions as f64).0,
                exploratory: ex,
                exploratory_se: ex_se,
                demonstrations: de,
                demonstrations_se: de_se,
                reward: re,
                reward_se: re_se,
                success: stat(&|e| e.success as u8 as f64).0,
            }
        })
        .collect();
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    let write = |name: &str, text: String| -> Result<(), String> {
        let p = out.join(name);
        std::fs::write(&p, text).map_err(|e| format!("{}: {e}", p.display()))
    };
    let mut csv = String::from(
        "instance,algo,run,episode,actions,exploratory,demonstrations,reward,success\n",
    );
    for e in &all {
        csv.push_str(&format!(
            "{},{},{},{},{},{},{},{},{}\n",
            task.instance,
            cfg.algo.name(),
            e.run,
            e.episode,
            e.actions,
            e.exploratory,
            e.demonstrations,
            e.reward,
            e.success as u8
        ));
    }
    write("episodes.csv", csv)?;
    let mut csv = String::from(
        "instance,algo,episode,runs,actions,exploratory,exploratory_se,demonstrations,demonstrations_se,reward,reward_se,success_rate\n",
    );
    for m in &means {
        csv.push_str(&format!(
            "{},{},{},{},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4}\n",
            task.instance,
            cfg.algo.name(),
            m.episode,
            m.runs,
            m.actions,
            m.exploratory,
            m.exploratory_se,
            m.demonstrations,
            m.demonstrations_se,
            m.reward,
            m.reward_se,
            m.success
        ));
    }
    write("summary.csv", csv)?;
    let svg = out.join("rl.svg");
    crate::plot::lines(
        &svg,
        &format!(
            "{} on {}: per episode (mean ± se)",
            cfg.algo.name(),
            task.instance
        ),
        "episode",
        "count",
        &[
            crate::plot::Series {
                label: "exploratory actions".into(),
                points: means
                    .iter()
                    .map(|m| (m.episode as f64, m.exploratory, m.exploratory_se))
                    .collect(),
            },
            crate::plot::Series {
                label: "demonstrations".into(),
                points: means
                    .iter()
                    .map(|m| (m.episode as f64, m.demonstrations, m.demonstrations_se))
                    .collect(),
            },
        ],
        false,
    )
    .map_err(|e| format!("{}: {e}", svg.display()))?;
    Ok(means)
}
