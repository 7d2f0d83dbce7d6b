//! `relplan record`: experiences (s, a, s') from the simulator, as JSON lines.

use crate::args::{SearchArgs, TaskArgs};
use crate::error::{CliError, CliResult};
use crate::progress;
use relplan_learn::experience;
use relplan_plan::PlannerKind;
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct RecordArgs {
    #[command(flatten)]
    pub task: TaskArgs,
    /// The policy that acts (a planner of `relplan plan`, noop or random).
    #[arg(long, value_enum, default_value_t = PlannerKind::Random)]
    pub policy: PlannerKind,
    /// The thesis's random experiences (§5.3.2) instead of a policy's runs:
    /// states from random walks, and in at least half of the experiences an
    /// action that can change the state.
    #[arg(long)]
    pub random_experiences: bool,
    /// How many experiences.
    #[arg(long, default_value_t = 1000)]
    pub steps: usize,
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    #[command(flatten)]
    pub search: SearchArgs,
    /// Write the experiences here (JSON lines).
    #[arg(short, long, value_name = "FILE")]
    pub output: PathBuf,
}

pub fn run(args: RecordArgs) -> CliResult {
    let task = args.task.load()?;
    crate::process::keep_finished_on_ctrl_c();
    // Its rounds (experiences) run on this thread and may stop between two.
    relplan_task::interrupt::stop_on_this_thread();
    let bar = progress::bar(args.steps as u64, "recording", "experiences");
    let mut tick = || bar.inc(1);
    let exps = if args.random_experiences {
        experience::record_random(&task, args.steps, args.seed, &mut tick)
    } else {
        let config = args.search.config()?;
        let mut policy = relplan_plan::build(args.policy, &task, &config)?;
        experience::record_policy(&task, &mut policy, args.steps, args.seed, &mut tick)
    };
    bar.finish_and_clear();
    let exps = exps.map_err(|e| CliError::Sim(e.to_string()))?;
    experience::write(&args.output, &exps).map_err(|e| CliError::usage(e.to_string()))?;
    let changed = exps.iter().filter(|e| e.state != e.next).count();
    println!(
        "wrote {} experiences of {} to {} ({changed} change the state)",
        exps.len(),
        task.instance,
        args.output.display()
    );
    if exps.len() < args.steps && relplan_task::interrupt::interrupted() {
        return Err(CliError::Interrupted(format!(
            "interrupted: {} of {} experiences recorded and written to {}",
            exps.len(),
            args.steps,
            args.output.display()
        )));
    }
    Ok(0)
}
