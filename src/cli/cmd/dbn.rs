//! `relplan dbn`: the dynamic Bayes net of an instance, as Graphviz DOT.

use crate::args::TaskArgs;
use crate::error::CliResult;
use crate::output::write_output;
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct DbnArgs {
    #[command(flatten)]
    pub task: TaskArgs,
    /// Print Graphviz DOT (the only format, and the default; the flag keeps
    /// scripts explicit).
    #[arg(long)]
    pub dot: bool,
    /// Write here instead of standard output.
    #[arg(short, long, value_name = "FILE")]
    pub output: Option<PathBuf>,
}

pub fn run(args: DbnArgs) -> CliResult {
    let task = args.task.load()?;
    let dot = relplan_task::ground::dbn::Dbn::new(&task).to_dot(&task);
    write_output(args.output.as_deref(), &dot)?;
    Ok(0)
}
