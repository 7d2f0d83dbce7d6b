//! `relplan serve`: the competition server over every instance of a folder.

use crate::error::{CliError, CliResult};
use anyhow::Context;
use std::io::Write;
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct ServeArgs {
    /// Every RDDL and PPDDL file under this directory is loaded (PPDDL problems
    /// through their RDDL translation); sessions choose an instance by name.
    #[arg(long)]
    pub dir: PathBuf,
    #[arg(long, default_value_t = 2323)]
    pub port: u16,
    /// The address to bind (127.0.0.1 unless told otherwise).
    #[arg(long, default_value = "127.0.0.1")]
    pub bind: std::net::IpAddr,
    #[arg(long, default_value_t = 30)]
    pub rounds: u64,
    /// Session k (0-based, in order of arrival) simulates with seed + k.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// The time a session may take, in milliseconds (rddlsim's default).
    #[arg(long, default_value_t = 1_080_000)]
    pub time_limit_ms: u64,
    /// Append every finished round to this JSON-lines file.
    #[arg(long)]
    pub log: Option<PathBuf>,
    /// Most sessions at once; more connections get an error and are closed.
    #[arg(long, default_value_t = 512)]
    pub max_connections: usize,
    /// Largest message accepted, in bytes.
    #[arg(long, default_value_t = 1 << 20)]
    pub max_message: usize,
    /// Seconds a started message may take to arrive in full.
    #[arg(long, default_value_t = 10.0)]
    pub message_timeout: f64,
    /// Seconds a new connection has to send its session request; a silent
    /// connection is then closed (with an error), freeing its slot.
    #[arg(long, default_value_t = 10.0, value_name = "SECONDS")]
    pub first_message_timeout: f64,
    /// rddlsim's behaviour: a bad action or violated constraint ends the
    /// round, and an action sent twice counts twice toward
    /// max-nondef-actions.
    #[arg(long)]
    pub strict: bool,
    /// Solve these instances (comma-separated; every instance when none is
    /// named) by value iteration before serving, and log each round's
    /// regret against the optimum: the sum over its turns of V*(s) −
    /// Q*(s, a) for the actions the client sent. Grades any planner (PROST,
    /// rddlsim's clients) without the outcomes' noise. Small boolean
    /// instances only; solving a large one can take a minute to fail.
    #[arg(long, value_name = "INSTANCES", num_args = 0.., value_delimiter = ',')]
    pub regret: Option<Vec<String>>,
}

pub fn run(args: ServeArgs) -> CliResult {
    // The error names the path already (`DIR: No such file or directory`).
    let (mut catalog, problems) = relplan_server::Catalog::load(&args.dir)
        .map_err(|e| anyhow::anyhow!("cannot serve {e}"))?;
    for p in &problems {
        eprintln!("warning: {p}");
    }
    if let Some(only) = &args.regret {
        for (name, solved) in catalog.solve_optima(only, &relplan_plan::vi::Limits::default()) {
            match solved {
                Ok(()) => tracing::info!("{name}: solved; its rounds' regret is logged"),
                Err(e) => eprintln!("warning: {name}: no regret logged: {e}"),
            }
        }
    }
    if catalog.instances.is_empty() {
        return Err(CliError::usage(format!(
            "no instance to serve under {}",
            args.dir.display()
        )));
    }
    for (flag, secs) in [
        ("--message-timeout", args.message_timeout),
        ("--first-message-timeout", args.first_message_timeout),
    ] {
        if !(secs > 0.0) || !secs.is_finite() || secs > 1e9 {
            return Err(CliError::usage(format!(
                "{flag} must be a positive number of seconds"
            )));
        }
    }
    let cfg = relplan_server::Config {
        bind: args.bind,
        port: args.port,
        rounds: args.rounds,
        seed: args.seed,
        time_limit_ms: args.time_limit_ms,
        log: args.log.clone(),
        max_connections: args.max_connections.max(1),
        message_timeout: std::time::Duration::from_secs_f64(args.message_timeout),
        first_message: std::time::Duration::from_secs_f64(args.first_message_timeout),
        max_message: args.max_message,
        strict: args.strict,
        ..relplan_server::Config::default()
    };
    let count = catalog.instances.len();
    let rt = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .context("starting the runtime")?;
    rt.block_on(async move {
        let running = relplan_server::start(cfg, catalog)
            .await
            .with_context(|| format!("binding {}:{}", args.bind, args.port))?;
        // The handler is in place before the line that tells a supervisor
        // the server is up (`ctrl_c()` would register it only when first
        // polled, after the line).
        #[cfg(unix)]
        let mut interrupt =
            tokio::signal::unix::signal(tokio::signal::unix::SignalKind::interrupt())
                .context("listening for Ctrl-C")?;
        eprintln!(
            "serving {} instance(s) on {} ({} rounds per session); Ctrl-C stops",
            count, running.addr, args.rounds
        );
        #[cfg(unix)]
        interrupt.recv().await;
        #[cfg(not(unix))]
        let _ = tokio::signal::ctrl_c().await;
        let _ = writeln!(
            std::io::stderr(),
            "shutting down: waiting up to 5 s for running sessions"
        );
        running.shutdown(std::time::Duration::from_secs(5)).await;
        anyhow::Ok(())
    })?;
    Ok(0)
}
