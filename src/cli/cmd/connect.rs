//! `relplan connect`: play a session against a competition server.

use crate::args::SearchArgs;
use crate::error::{CliError, CliResult};
use anyhow::Context;
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct ConnectArgs {
    #[arg(long, default_value = "127.0.0.1")]
    pub host: String,
    #[arg(long, default_value_t = 2323)]
    pub port: u16,
    #[arg(long)]
    pub instance: String,
    /// The planner: uct, mc-uct, vi, prada, a-prada, noop, random, ipc2011,
    /// ipc2014 (PROST's competition configurations), or a PROST planner
    /// string such as "[PROST -s 1 -se [IPC2014 -t 0.5]]" or "[PROST -se
    /// [THTS -act [UCB1] -out [UMC] -backup [PB] -init [Expand -h [IDS]]]]"
    /// (docs/planners.md says what each part maps to).
    #[arg(long, default_value = "uct", value_name = "PLANNER")]
    pub planner: crate::args::PlannerArg,
    /// Read the task from these RDDL files instead of the server's session-init.
    #[arg(long, num_args = 1..)]
    pub files: Option<Vec<PathBuf>>,
    #[arg(long, default_value = "relplan")]
    pub client_name: String,
    #[command(flatten)]
    pub search: SearchArgs,
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Print the session's result as JSON.
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: ConnectArgs) -> CliResult {
    let (planner, search, prost_seed) = args.planner.resolve(args.search.config()?)?;
    let files = match &args.files {
        Some(f) => Some(relplan_task::load::files(f).map_err(|e| CliError::usage(e.message()))?),
        None => None,
    };
    let cfg = relplan_client::Config {
        host: args.host.clone(),
        port: args.port,
        instance: args.instance.clone(),
        client_name: args.client_name.clone(),
        planner,
        search,
        files,
        seed: prost_seed.unwrap_or(args.seed),
        ..relplan_client::Config::default()
    };
    let r = relplan_client::play(&cfg, &mut |round, reward| {
        if !args.json {
            println!("round {:>4}  {reward:.4}", round + 1);
        }
    })
    .map_err(|e| CliError::Session(e.to_string()))?;
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&r).context("writing the result")?
        );
    } else {
        let (mean, _, se) = relplan_task::sim::run::summary(&r.round_rewards);
        println!(
            "{}: {} planner, session {}, {} rounds, total {:.4}, mean {mean:.4} ± {se:.4}, {} ms left",
            r.instance, args.planner, r.session_id, r.rounds_used, r.total_reward, r.time_left_ms
        );
    }
    Ok(0)
}
