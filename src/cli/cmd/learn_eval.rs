//! `relplan learn-eval`: learning curves, as CSV and SVG.

use crate::args::LfitArgs;
use crate::error::CliResult;
use crate::progress;
use relplan_learn::rl::LearnerKind;
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct LearnEvalArgs {
    /// The true model: RDDL files or a domain folder.
    #[arg(long, value_name = "FILES", num_args = 1.., required = true)]
    pub domain: Vec<PathBuf>,
    #[arg(long)]
    pub instance: Option<String>,
    /// The learners, comma-separated (`pasula,lfit`: one curve each, in one plot).
    #[arg(long, value_enum, value_delimiter = ',', default_value = "pasula")]
    pub learner: Vec<LearnerKind>,
    /// Numbers of training experiences.
    #[arg(long, value_delimiter = ',', default_value = "25,50,100,200,400")]
    pub sizes: Vec<usize>,
    /// Runs per size.
    #[arg(long, default_value_t = 10)]
    pub runs: usize,
    /// Fresh experiences the distance is measured on.
    #[arg(long, default_value_t = 1000)]
    pub test: usize,
    /// Pasula's complexity penalty per literal.
    #[arg(long, default_value_t = relplan_learn::pasula::Params::default().alpha)]
    pub alpha: f64,
    /// The thesis learner's complexity penalty per literal.
    #[arg(long, default_value_t = relplan_learn::lfit::Params::default().alpha)]
    pub lfit_alpha: f64,
    #[command(flatten)]
    pub lfit: LfitArgs,
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Runs in parallel (default: every core).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// The folder for curve.csv, summary.csv and curve.svg.
    #[arg(short, long, value_name = "DIR")]
    pub output: PathBuf,
    /// Continue the experiment in the output folder: its finished runs
    /// (`runs/`) are kept, the others run (the settings must be the same).
    #[arg(long)]
    pub resume: bool,
}

/// `--jobs`, or every core.
pub fn jobs(j: Option<usize>) -> usize {
    j.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
}

pub fn run(args: LearnEvalArgs) -> CliResult {
    let task = relplan_task::load::load(&args.domain, args.instance.as_deref())?;
    let cfg = relplan_experiment::curves::CurveConfig {
        learners: args.learner,
        lfit: args.lfit.params(Some(args.lfit_alpha)),
        domain: args.domain.clone(),
        sizes: args.sizes,
        runs: args.runs,
        test: args.test,
        seed: args.seed,
        alpha: args.alpha,
        jobs: jobs(args.jobs),
        out: args.output.clone(),
        resume: args.resume,
    };
    crate::process::keep_finished_on_ctrl_c();
    let bar = progress::Bar(progress::bar(0, "learning curve", "runs"));
    let points = relplan_experiment::curves::learning_curve(&task, &cfg, &bar);
    bar.0.finish_and_clear();
    let points = points?;
    println!(
        "{}: distance of the learned model on {} fresh experiences",
        task.instance, cfg.test
    );
    println!(
        "{:>8} {:>8} {:>5} {:>10} {:>8} {:>9}",
        "learner", "size", "runs", "distance", "se", "s/run"
    );
    for p in &points {
        println!(
            "{:>8} {:>8} {:>5} {:>10.4} {:>8.4} {:>9.2}",
            p.learner, p.size, p.runs, p.mean, p.se, p.seconds
        );
    }
    println!(
        "wrote {}/curve.csv, summary.csv and curve.svg",
        args.output.display()
    );
    Ok(0)
}
