//! `relplan ground`: an instance grounded into a task file.

use crate::args::TaskArgs;
use crate::error::CliResult;
use crate::output::write_output;
use anyhow::Context;
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct GroundArgs {
    #[command(flatten)]
    pub task: TaskArgs,
    /// Write the task here (default: standard output).
    #[arg(short, long, value_name = "FILE")]
    pub output: Option<PathBuf>,
    /// Print a summary (fluent counts, pruned actions) instead of the task.
    #[arg(long)]
    pub stats: bool,
}

pub fn run(args: GroundArgs) -> CliResult {
    let task = args.task.load()?;
    if args.stats {
        print!("{}", relplan_task::summary::TaskSummary::of(&task));
        return Ok(0);
    }
    let json = serde_json::to_string_pretty(&task).context("writing the task as JSON")?;
    write_output(args.output.as_deref(), &json)?;
    Ok(0)
}
