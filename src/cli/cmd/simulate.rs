//! `relplan simulate`: a baseline policy for a number of rounds.

use crate::args::TaskArgs;
use crate::error::CliResult;
use anyhow::Context;
use relplan_task::sim::policy::PolicyKind;

#[derive(clap::Args, Debug)]
pub struct SimulateArgs {
    #[command(flatten)]
    pub task: TaskArgs,
    /// The policy.
    #[arg(long, value_enum, default_value_t = PolicyKind::Noop)]
    pub policy: PolicyKind,
    /// How many rounds (episodes) to run.
    #[arg(long, default_value_t = 30, value_parser = crate::args::at_least_one, allow_hyphen_values = true)]
    pub rounds: usize,
    /// The random seed: the same seed gives the same run.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// `--json`'s object (keys in alphabetical order, as it has always had).
#[derive(serde::Serialize)]
struct Report<'a> {
    instance: &'a str,
    mean: f64,
    policy: &'a str,
    returns: &'a [f64],
    rounds: usize,
    sd: f64,
    se: f64,
    seed: u64,
    steps: u64,
    steps_per_second: f64,
    /// How the simulator indexed its tables, for comparing speeds.
    table_index: &'static str,
}

pub fn run(args: SimulateArgs) -> CliResult {
    let task = args.task.load()?;
    let mut policy = args.policy.build();
    crate::process::keep_finished_on_ctrl_c();
    // Its rounds (experiences) run on this thread and may stop between two.
    relplan_task::interrupt::stop_on_this_thread();
    let stats = relplan_task::sim::run::run(&task, policy.as_mut(), args.rounds, args.seed)?;
    if args.json {
        let r = Report {
            instance: &stats.instance,
            mean: stats.mean,
            policy: &stats.policy,
            returns: &stats.returns,
            rounds: stats.rounds,
            sd: stats.sd,
            se: stats.se,
            seed: stats.seed,
            steps: stats.steps,
            steps_per_second: stats.steps_per_second,
            table_index: relplan_task::sim::default_table_index(),
        };
        println!(
            "{}",
            serde_json::to_string_pretty(&r).context("writing the report")?
        );
    } else {
        for (i, r) in stats.returns.iter().enumerate() {
            println!("round {:>4}  {r:.4}", i + 1);
        }
        println!(
            "{}: {} policy, {} rounds, mean {:.4} ± {:.4} (sd {:.4}), {:.0} steps/s",
            stats.instance,
            stats.policy,
            stats.rounds,
            stats.mean,
            stats.se,
            stats.sd,
            stats.steps_per_second
        );
    }
    crate::process::rounds_kept(stats.rounds, args.rounds)
}
