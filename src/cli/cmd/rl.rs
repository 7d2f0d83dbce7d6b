//! `relplan rl`: learning by acting with a teacher in the loop (REX,
//! REX-D, V-MIN).

use crate::error::{CliError, CliResult};
use crate::progress;
use relplan_learn::rl::{self, Algo, LearnerKind, Planner, TaskChange, TeacherKind, VminChange};
use relplan_task::ground::GroundTask;
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct RlArgs {
    /// The learning agent.
    #[arg(long, value_enum, default_value_t = Algo::RexD)]
    pub algo: Algo,
    /// V-MIN's V_min: the least value of a plan the agent accepts.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub vmin: f64,
    /// Changes to V_min during the run: EPISODE:VALUE, comma-separated
    /// (`21:2.2,41:3.2`: from episode 21 on 2.2, from 41 on 3.2).
    #[arg(long, value_name = "E:X,...", value_delimiter = ',')]
    pub vmin_at: Vec<VminChange>,
    /// The reward a plan earns for applying a rule the agent does not know
    /// yet (rex-rmax, v-min).
    #[arg(long, default_value_t = 100.0)]
    pub rmax: f64,
    /// PRADA's horizon on the learned rules.
    #[arg(long, default_value_t = 10)]
    pub horizon: usize,
    /// Do not look for excuses (no guidance, no rule alternatives).
    #[arg(long)]
    pub no_excuses: bool,
    /// Dead-end avoidance (thesis Alg. 5).
    #[arg(long)]
    pub dead_ends: bool,
    /// No subgoals (thesis Alg. 4): with no plan, ask at once instead of
    /// first doing what can be done without the missing literal.
    #[arg(long)]
    pub no_subgoals: bool,
    /// Change the task during each run: EPISODE:PROBLEM, comma-separated
    /// (`6:cranfield_fasten`: from episode 6 on, that instance of the same
    /// domain; the agent keeps what it has learned).
    #[arg(long, value_name = "E:PROBLEM,...", value_delimiter = ',')]
    pub change_at: Vec<TaskChange>,
    /// The agent's planner on its learned rules (uct: `--samples`
    /// iterations per decision).
    #[arg(long, value_enum, default_value_t = Planner::Auto)]
    pub planner: Planner,
    /// The learner (the thesis learner: rex and rex-d only).
    #[arg(long, value_enum, default_value_t = LearnerKind::Pasula)]
    pub learner: LearnerKind,
    /// The learner's complexity penalty α (default: 0.5 for pasula, 0.005
    /// for thesis).
    #[arg(long)]
    pub alpha: Option<f64>,
    /// Who answers the agent's requests.
    #[arg(long, value_enum, default_value_t = TeacherKind::Auto)]
    pub teacher: TeacherKind,
    /// RDDL (or translated PPDDL) files or a folder: the domain and its
    /// instances, as every command takes them.
    #[arg(value_name = "FILES", required_unless_present = "domain")]
    pub files: Vec<PathBuf>,
    /// The files, named as earlier versions took them (the same as FILES).
    #[arg(long, value_name = "FILES", num_args = 1.., conflicts_with = "files")]
    pub domain: Vec<PathBuf>,
    /// The instance (default: the files' first); `--problem` is the same.
    #[arg(long = "instance", visible_alias = "problem", value_name = "NAME")]
    pub problem: Option<String>,
    #[arg(long, default_value_t = 10)]
    pub episodes: usize,
    #[arg(long, default_value_t = 5)]
    pub runs: usize,
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// An action is known once its rule covers ζ experiences.
    #[arg(long, default_value_t = 2)]
    pub zeta: usize,
    #[arg(long, default_value_t = 100)]
    pub max_actions: usize,
    /// Actions the agent may still try where nothing is legal (a dead end)
    /// before the episode ends.
    #[arg(long, default_value_t = 1)]
    pub dead_end_tries: usize,
    /// REX and rex-rmax (no teacher): steps in a row with no plan, to the
    /// goal or (REX) to where the rules are not known, acted at random,
    /// before the agent takes the state for a dead end and ends the
    /// episode (0: never)
    #[arg(long, default_value_t = 0)]
    pub give_up: usize,
    /// PRADA's samples on the learned rules.
    #[arg(long, default_value_t = 1000)]
    pub samples: usize,
    /// The most states value iteration on the learned rules may reach
    /// before it gives up (then `--planner auto` plans with PRADA); also
    /// the bound of each determinized search.
    #[arg(long, default_value_t = relplan_learn::rl::vi::DEFAULT_MAX_STATES)]
    pub vi_states: usize,
    /// Pasula's learner names no objects in rule contexts (only the
    /// action's arguments and deictic variables).
    #[arg(long)]
    pub no_constants: bool,
    /// What a context literal naming an object costs in Pasula's score, in
    /// units of α (1 is Pasula's own score).
    #[arg(long, default_value_t = relplan_learn::rl::DEFAULT_CONSTANT_COST)]
    pub constant_cost: f64,
    /// Learn an action that takes no arguments but changes objects (such
    /// as `move-stacks`) as per-object rules, `move-stacks(X)`: what it
    /// does to each object X.
    #[arg(long)]
    pub per_object: bool,
    /// Runs in parallel (default: every core).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Write config.json, the per-episode CSV, the plots and each run's
    /// experiences and model into this directory (created if needed).
    #[arg(short, long, value_name = "DIR")]
    pub output: PathBuf,
    /// Continue the experiment in the output folder: its finished runs
    /// (`runs/`) are kept, the others run (the settings must be the same).
    #[arg(long)]
    pub resume: bool,
}

pub fn run(mut args: RlArgs) -> CliResult {
    if args.files.is_empty() {
        args.files = std::mem::take(&mut args.domain);
    }
    let mut vmin_at: Vec<(usize, f64)> = args.vmin_at.iter().map(|c| (c.episode, c.vmin)).collect();
    vmin_at.sort_by_key(|p| p.0);
    let human = args.teacher == TeacherKind::Human;
    let problem = match &args.problem {
        Some(p) => p.clone(),
        None => relplan_task::load::instance_names(&args.files)?
            .into_iter()
            .next()
            .ok_or_else(|| CliError::usage("the domain has no instance"))?,
    };
    let task = relplan_task::load::load(&args.files, Some(&problem))?;
    let mut changes: Vec<(usize, GroundTask)> = Vec::new();
    for c in &args.change_at {
        if c.episode > args.episodes {
            return Err(CliError::usage(format!(
                "--change-at takes EPISODE:PROBLEM pairs with 2 <= EPISODE <= --episodes ({}), such as 6:cranfield_fasten, not `{}:{}`",
                args.episodes, c.episode, c.problem
            )));
        }
        if changes.iter().any(|(e, _)| *e == c.episode) {
            return Err(CliError::usage(format!(
                "--change-at names episode {} twice",
                c.episode
            )));
        }
        changes.push((
            c.episode,
            relplan_task::load::load(&args.files, Some(&c.problem))?,
        ));
    }
    if !(args.constant_cost.is_finite() && args.constant_cost >= 0.0) {
        return Err(CliError::usage(format!(
            "--constant-cost must be a number of at least 0 (got {}); 1 is Pasula's own score",
            args.constant_cost
        )));
    }
    changes.sort_by_key(|c| c.0);
    let tasks: Vec<(usize, &GroundTask)> = std::iter::once((1, &task))
        .chain(changes.iter().map(|(e, t)| (*e, t)))
        .collect();
    let learner = match args.learner {
        LearnerKind::Pasula => rl::Learner::Pasula,
        LearnerKind::Lfit => {
            let alpha = args
                .alpha
                .unwrap_or(relplan_learn::lfit::Params::default().alpha);
            let setup = rl::thesis::Setup::from_files(&args.files, alpha)?;
            rl::Learner::Thesis(std::sync::Arc::new(setup))
        }
    };
    let cfg = rl::Config {
        algo: args.algo,
        learner,
        episodes: args.episodes,
        zeta: args.zeta,
        vi_states: args.vi_states,
        constants: !args.no_constants,
        constant_cost: args.constant_cost,
        per_object: args.per_object,
        max_actions: args.max_actions,
        dead_end_tries: args.dead_end_tries,
        give_up: args.give_up,
        samples: args.samples,
        horizon: args.horizon,
        seed: args.seed,
        vmin: args.vmin,
        vmin_at,
        rmax: args.rmax,
        excuses: !args.no_excuses,
        dead_ends: args.dead_ends,
        subgoals: !args.no_subgoals,
        alpha: args
            .alpha
            .unwrap_or(relplan_learn::pasula::Params::default().alpha),
        planner: args.planner,
        ..Default::default()
    };
    let bar = progress::Bar(if human {
        indicatif::ProgressBar::hidden()
    } else {
        progress::bar(0, &format!("{} on {}", args.algo, task.instance), "runs")
    });
    if !human {
        // (A human teacher's terminal keeps Ctrl-C's usual meaning.)
        crate::process::keep_finished_on_ctrl_c();
    }
    let means = if human {
        // One run at a time, all on this terminal.
        relplan_experiment::rl::experiment_with(
            &tasks,
            &cfg,
            args.runs,
            1,
            &args.output,
            args.resume,
            &bar,
            &|t| {
                let t = rl::TerminalTeacher::new(t, SharedStdin::default(), std::io::stdout())?;
                Ok(Box::new(t))
            },
        )
    } else {
        relplan_experiment::rl::experiment_with(
            &tasks,
            &cfg,
            args.runs,
            crate::cmd::learn_eval::jobs(args.jobs),
            &args.output,
            args.resume,
            &bar,
            &|t| Ok(Box::new(rl::AutoTeacher::new(t)?)),
        )
    };
    bar.0.finish_and_clear();
    let means = means?;
    println!(
        "{} on {}, {} runs (means per episode)",
        args.algo, task.instance, args.runs
    );
    println!(
        "{:>8} {:>8} {:>12} {:>15} {:>9} {:>8}",
        "episode", "actions", "exploratory", "demonstrations", "reward", "success"
    );
    for m in &means {
        println!(
            "{:>8} {:>8.1} {:>12.2} {:>15.2} {:>9.2} {:>7.0}%",
            m.episode,
            m.actions,
            m.exploratory,
            m.demonstrations,
            m.reward,
            100.0 * m.success
        );
    }
    println!(
        "wrote {}/config.json, episodes.csv, summary.csv, guidance.csv, rl.svg and each run's experiences and rules",
        args.output.display()
    );
    Ok(0)
}

/// Standard input a line at a time through the process-wide buffer, so
/// that the teachers of a run's tasks (`--change-at`) share it: a
/// `BufReader` each would read ahead and keep lines from the next.
#[derive(Default)]
struct SharedStdin {
    line: Vec<u8>,
    pos: usize,
}

impl std::io::Read for SharedStdin {
    fn read(&mut self, out: &mut [u8]) -> std::io::Result<usize> {
        use std::io::BufRead;
        let n = {
            let b = self.fill_buf()?;
            let n = b.len().min(out.len());
            out[..n].copy_from_slice(&b[..n]);
            n
        };
        self.consume(n);
        Ok(n)
    }
}

impl std::io::BufRead for SharedStdin {
    fn fill_buf(&mut self) -> std::io::Result<&[u8]> {
        if self.pos >= self.line.len() {
            let mut s = String::new();
            std::io::stdin().read_line(&mut s)?;
            self.line = s.into_bytes();
            self.pos = 0;
        }
        Ok(&self.line[self.pos..])
    }

    fn consume(&mut self, n: usize) {
        self.pos += n;
    }
}
