//! `relplan plan`: a planner chooses every step's actions for a number of
//! rounds, in one process with the simulator.

use crate::args::{SearchArgs, TaskArgs};
use crate::error::{CliError, CliResult};
use crate::progress;
use anyhow::Context;
use relplan_plan::report::{RunReport, SearchReport};
use std::io::Write;
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct PlanArgs {
    #[command(flatten)]
    pub task: TaskArgs,
    /// The planner: uct, mc-uct, vi, prada, a-prada, noop, random, ipc2011,
    /// ipc2014 (PROST's competition configurations), or a PROST planner
    /// string such as "[PROST -s 1 -se [IPC2014 -t 0.5]]" or "[PROST -se
    /// [THTS -act [UCB1] -out [UMC] -backup [PB] -init [Expand -h [IDS]]]]"
    /// (docs/planners.md says what each part maps to).
    #[arg(long, default_value = "uct", value_name = "PLANNER")]
    pub planner: crate::args::PlannerArg,
    #[command(flatten)]
    pub search: SearchArgs,
    /// How many rounds (episodes) to play.
    #[arg(long, default_value_t = 30, value_parser = crate::args::at_least_one, allow_hyphen_values = true)]
    pub rounds: usize,
    /// The random seed: the same seed gives the same run.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Write every step as a JSON line to FILE: round, step, the actions
    /// taken, the reward, the state fluents that changed, and what the
    /// search did for that decision.
    #[arg(long, value_name = "FILE")]
    pub trace: Option<PathBuf>,
    /// Solve the instance exactly first (as `--planner vi`) and report each
    /// round's regret: the sum over its steps of V*(s) − Q*(s, a) for the
    /// actions the planner took. Its mean estimates optimum − expected
    /// return without the outcomes' noise. Small boolean instances only.
    #[arg(long)]
    pub regret: bool,
}

pub fn run(args: PlanArgs) -> CliResult {
    let (planner, config, prost_seed) = args.planner.resolve(args.search.config()?)?;
    let seed = prost_seed.unwrap_or(args.seed);
    let task = args.task.load()?;
    if !task.observs.is_empty() {
        // The planners read the state, which a POMDP hides: planning on it
        // would be planning with knowledge the agent does not have.
        return Err(CliError::Planner(format!(
            "{} is partially observable (it has observation fluents); relplan's planners plan from the state, which a POMDP hides, so `plan` refuses it as `connect` does",
            task.instance
        )));
    }
    let mut policy = relplan_plan::build(planner, &task, &config)?;
    let mut regret = if args.regret {
        let vi =
            relplan_plan::ValueIteration::solve(&task, &relplan_plan::vi::Limits::default())
                .map_err(|e| CliError::Planner(format!("--regret needs the exact optimum: {e}")))?;
        Some(relplan_plan::vi::Regret::new(&task, vi))
    } else {
        None
    };
    crate::process::keep_finished_on_ctrl_c();
    // Its rounds (experiences) run on this thread and may stop between two.
    relplan_task::interrupt::stop_on_this_thread();
    let bar = progress::bar(
        args.rounds as u64,
        &format!("{} on {}", args.planner, task.instance),
        "rounds",
    );
    let mut trace = match &args.trace {
        Some(path) => Some(std::io::BufWriter::new(
            std::fs::File::create(path)
                .with_context(|| format!("creating the trace {}", path.display()))?,
        )),
        None => None,
    };
    let mut trace_error: Option<std::io::Error> = None;
    let mut on_step = |step: &relplan_task::sim::run::Step| {
        if let (Some(w), None) = (trace.as_mut(), trace_error.as_ref()) {
            if let Err(e) = writeln!(w, "{}", step.trace(&task)) {
                trace_error = Some(e);
            }
        }
        if let Some(r) = regret.as_mut() {
            r.record(step);
        }
    };
    let run = relplan_task::sim::run::run_traced(
        &task,
        &mut policy,
        args.rounds,
        seed,
        &mut |_, _| bar.inc(1),
        if args.trace.is_some() || args.regret {
            Some(&mut on_step)
        } else {
            None
        },
    );
    bar.finish_and_clear();
    let regret = regret.as_ref().map(|r| r.report());
    if let (Some(path), Some(w)) = (&args.trace, trace.as_mut()) {
        if let Some(e) = trace_error.take().or_else(|| w.flush().err()) {
            return Err(anyhow::Error::from(e)
                .context(format!("writing the trace {}", path.display()))
                .into());
        }
    }
    let stats = run?;
    let report = RunReport::new(&args.planner, stats, policy.report(), regret);
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&report).context("writing the report")?
        );
        return crate::process::rounds_kept(report.rounds, args.rounds);
    }
    for (i, r) in report.returns.iter().enumerate() {
        println!("round {:>4}  {r:.4}", i + 1);
    }
    println!(
        "{}: {} planner, {} rounds, mean {:.4} ± {:.4} (sd {:.4}), {:.1} s",
        report.instance,
        args.planner,
        report.rounds,
        report.mean,
        report.se,
        report.sd,
        report.seconds
    );
    if let Some(r) = &report.regret {
        println!(
            "regret against the optimum {:.4}: {:.4} ± {:.4} per round{}",
            r.optimum,
            r.mean,
            r.se,
            match r.steps_not_valued {
                0 => String::new(),
                k => format!(" ({k} steps in states value iteration did not reach)"),
            }
        );
    }
    if let Some(SearchReport::Thts(s)) = &report.search {
        println!(
            "search: {:.0} trials per decision, {:.0} simulated steps/s",
            s.trials_per_decision, s.sim_steps_per_second
        );
        for n in &s.notes {
            println!("note: {n}");
        }
    }
    crate::process::rounds_kept(report.rounds, args.rounds)
}
