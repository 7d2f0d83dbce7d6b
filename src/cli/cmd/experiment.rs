//! `relplan experiment`: the thesis's experiments that are commands of
//! their own.

use crate::error::{CliError, CliResult};
use crate::progress;
use clap::Subcommand;
use std::path::PathBuf;

#[derive(Subcommand, Debug)]
pub enum ExperimentWhat {
    /// Thesis §3.5: actions to clean layouts of 2 to 40 dirty areas, PRADA
    /// replanning after 1, 2 and 3 actions against a reactive strategy and
    /// a zig-zag sweep (see docs/experiments.md).
    #[command(
        after_help = "Examples:\n  relplan experiment cleaning -o results/cleaning\n  relplan experiment cleaning --sizes 2,4,6 --runs 5 --samples 1000 -o /tmp/cleaning"
    )]
    Cleaning(CleaningArgs),
}

#[derive(clap::Args, Debug)]
pub struct CleaningArgs {
    /// The folder with domain.rddl and cleaning.rules.
    #[arg(long, default_value = "domains/cleaning")]
    pub domain: PathBuf,
    /// Numbers of dirty areas of the layouts (2 to 40).
    #[arg(long, value_delimiter = ',', default_value = "2,4,6,10,20,40")]
    pub sizes: Vec<usize>,
    /// Runs per layout and strategy.
    #[arg(long, default_value_t = 30)]
    pub runs: usize,
    /// PRADA's samples per plan.
    #[arg(long, default_value_t = 10_000)]
    pub samples: usize,
    /// PRADA's replanning intervals (actions executed per plan).
    #[arg(long, value_delimiter = ',', default_value = "1,2,3")]
    pub replan: Vec<usize>,
    /// Leave out the reactive and zig-zag strategies.
    #[arg(long)]
    pub no_baselines: bool,
    /// Seed of the layouts (1: the layouts in domains/cleaning).
    #[arg(long, default_value_t = 1)]
    pub layout_seed: u64,
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Stop a run after this many actions (default: 20 per area).
    #[arg(long)]
    pub max_actions: Option<usize>,
    /// Runs in parallel (default: every core).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// The folder to write runs.csv, summary.csv, summary.json and cleaning.svg to.
    #[arg(short, long, value_name = "DIR")]
    pub output: PathBuf,
    /// Continue the experiment in the output folder: its finished runs
    /// (`runs/`) are kept, the others run (the settings must be the same).
    #[arg(long)]
    pub resume: bool,
}

pub fn run(what: ExperimentWhat) -> CliResult {
    match what {
        ExperimentWhat::Cleaning(args) => cleaning(args),
    }
}

fn cleaning(args: CleaningArgs) -> CliResult {
    if args.replan.contains(&0) {
        return Err(CliError::usage("--replan intervals are 1 or more actions"));
    }
    if !args.domain.join("domain.rddl").is_file() {
        return Err(CliError::usage(format!(
            "{}: no domain.rddl there\n  help: run from the top of the repository (the default is domains/cleaning), or name the folder with --domain",
            args.domain.display()
        )));
    }
    let cfg = relplan_experiment::cleaning::CleaningConfig {
        domain: args.domain,
        sizes: args.sizes,
        runs: args.runs,
        samples: args.samples,
        replan: args.replan,
        baselines: !args.no_baselines,
        layout_seed: args.layout_seed,
        seed: args.seed,
        max_actions: args.max_actions,
        jobs: crate::cmd::learn_eval::jobs(args.jobs),
        out: args.output.clone(),
        resume: args.resume,
    };
    crate::process::keep_finished_on_ctrl_c();
    let bar = progress::Bar(progress::bar(0, "cleaning", "runs"));
    let sums = relplan_experiment::cleaning::cleaning(&cfg, &bar);
    bar.0.finish_and_clear();
    let sums = sums?;
    println!(
        "{:>6}  {:<10} {:>5} {:>10} {:>8} {:>8} {:>8}",
        "areas", "strategy", "runs", "actions", "se", "cleaned", "groups"
    );
    for s in &sums {
        println!(
            "{:>6}  {:<10} {:>5} {:>10.2} {:>8.2} {:>7.0}% {:>8.2}",
            s.areas,
            s.strategy,
            s.runs,
            s.mean_actions,
            s.se,
            100.0 * s.cleaned,
            s.mean_groups
        );
    }
    println!(
        "wrote {}/runs.csv, summary.csv, summary.json and cleaning.svg",
        args.output.display()
    );
    Ok(0)
}
