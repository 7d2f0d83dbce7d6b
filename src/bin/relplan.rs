//! `relplan`: one command for the whole toolchain.

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use relplan::lint;
use std::io::Write;
use std::path::PathBuf;

/// relplan: relational probabilistic planning, and learning planning models
/// with a teacher in the loop.
#[derive(Parser, Debug)]
#[command(name = "relplan", version, propagate_version = true)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Check RDDL files (the same as `rddl-check`).
    ///
    /// Exit status: 0 clean, 1 warnings with --deny-warnings, 2 errors, 3 usage or I/O error.
    #[command(
        after_help = "Examples:\n  relplan check domains/\n  relplan check --format json domains/triangle-tireworld"
    )]
    Check(lint::CheckArgs),
    /// Print RDDL files in canonical form.
    ///
    /// Prints to standard output unless --write or --check is given. A file
    /// with syntax errors is never rewritten.
    #[command(
        after_help = "Examples:\n  relplan fmt domains/triangle-tireworld/domain.rddl\n  relplan fmt --check domains/*/*.rddl"
    )]
    Fmt(FmtArgs),
    /// Ground an instance into a task file (JSON, documented in docs/ground-task.md).
    #[command(
        after_help = "Examples:\n  relplan ground domains/triangle-tireworld -o task.json\n  relplan ground ../shared/corpus/rddl/ippc2011/sysadmin/mdp/domain.rddl ../shared/corpus/rddl/ippc2011/sysadmin/mdp/instance1.rddl --stats"
    )]
    Ground(GroundArgs),
    /// Draw the dynamic Bayes net of an instance (Graphviz DOT).
    #[command(
        after_help = "Examples:\n  relplan dbn domains/triangle-tireworld --dot | dot -Tsvg > dbn.svg"
    )]
    Dbn(DbnArgs),
    /// Simulate a baseline policy for a number of rounds.
    #[command(
        after_help = "Examples:\n  relplan simulate domains/triangle-tireworld --policy random --rounds 1000 --seed 1\n  relplan simulate domains/triangle-tireworld --policy noop --json"
    )]
    Simulate(SimulateArgs),
    /// Measure the speed of relplan against the reference tools' figures.
    Bench(BenchArgs),
}

/// The task to load: RDDL files (a directory stands for the `.rddl` files
/// below it), all read as one set, and the instance to use.
#[derive(clap::Args, Debug)]
struct TaskArgs {
    /// RDDL files or directories: domain, non-fluents and instance.
    #[arg(required = true, value_name = "FILES")]
    files: Vec<PathBuf>,
    /// The instance, when the files have more than one.
    #[arg(long)]
    instance: Option<String>,
}

#[derive(clap::Args, Debug)]
struct GroundArgs {
    #[command(flatten)]
    task: TaskArgs,
    /// Write the task here (default: standard output).
    #[arg(short, long, value_name = "FILE")]
    output: Option<PathBuf>,
    /// Print a summary (fluent counts, pruned actions) instead of the task.
    #[arg(long)]
    stats: bool,
}

#[derive(clap::Args, Debug)]
struct DbnArgs {
    #[command(flatten)]
    task: TaskArgs,
    /// Print Graphviz DOT (the only format for now; the flag keeps scripts explicit).
    #[arg(long)]
    dot: bool,
    /// Write here instead of standard output.
    #[arg(short, long, value_name = "FILE")]
    output: Option<PathBuf>,
}

#[derive(clap::Args, Debug)]
struct SimulateArgs {
    #[command(flatten)]
    task: TaskArgs,
    /// noop (every action at its default) or random (uniform over noop and each legal single action, as rddlsim's RandomBoolPolicy).
    #[arg(long, default_value = "noop")]
    policy: String,
    #[arg(long, default_value_t = 30)]
    rounds: usize,
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    json: bool,
}

#[derive(clap::Args, Debug)]
struct FmtArgs {
    /// RDDL files to format.
    #[arg(required = true, value_name = "FILE")]
    files: Vec<PathBuf>,
    /// Print nothing; exit 1 if any file is not in canonical form.
    #[arg(long)]
    check: bool,
}

#[derive(clap::Args, Debug)]
struct BenchArgs {
    #[command(subcommand)]
    what: BenchWhat,
}

#[derive(Subcommand, Debug)]
enum BenchWhat {
    /// Parse and check every RDDL file of a corpus; prints time per file and
    /// the ratio to rddlsim's and pyRDDLGym's figures.
    Frontend {
        /// The corpus directory.
        #[arg(long, default_value = "../shared/corpus/rddl")]
        corpus: PathBuf,
        /// How many timed passes over the corpus (the median is reported).
        #[arg(long, default_value_t = 5)]
        repeat: usize,
    },
    /// Simulator steps per second (noop and random) on six IPPC 2011 domains,
    /// with the ratio to rddlsim's and pyRDDLGym's figures.
    Sim {
        /// The shared folder (corpus and reference figures).
        #[arg(long, default_value = "../shared")]
        shared: PathBuf,
        /// Roughly how long to time each line, in seconds.
        #[arg(long, default_value_t = 0.5)]
        seconds: f64,
    },
    /// Grounding time of every corpus instance, and peak memory.
    Ground {
        #[arg(long, default_value = "../shared/corpus/rddl")]
        corpus: PathBuf,
        #[arg(long, default_value_t = 5)]
        repeat: usize,
    },
}

fn main() {
    relplan::lint::init_logging();
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { lint::EXIT_USAGE } else { 0 };
            let _ = e.print();
            std::process::exit(code);
        }
    };
    let code = lint::with_big_stack(move || match run(cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            lint::EXIT_USAGE
        }
    });
    std::process::exit(code);
}

fn run(cli: Cli) -> Result<i32> {
    match cli.command {
        Command::Check(args) => {
            let stdout = std::io::stdout();
            let mut out = stdout.lock();
            Ok(lint::run_check(&args, &mut out))
        }
        Command::Fmt(args) => fmt(args),
        Command::Ground(args) => {
            let task = match relplan::load::load(&args.task.files, args.task.instance.as_deref()) {
                Ok(t) => t,
                Err(e) => return Ok(report_load_error(e)),
            };
            if args.stats {
                println!("instance           {}", task.instance);
                println!(
                    "state fluents      {} ({} constant)",
                    task.state.len(),
                    task.constant_state.len()
                );
                println!(
                    "action fluents     {} ({} pruned as never legal)",
                    task.actions.len(),
                    task.pruned_actions.len()
                );
                println!("interm fluents     {}", task.interms.len());
                println!("observ fluents     {}", task.observs.len());
                println!(
                    "constraints        {} on actions, {} invariants",
                    task.preconditions.len(),
                    task.invariants.len()
                );
                let ops: usize = task
                    .next_cpfs
                    .iter()
                    .chain(&task.interm_cpfs)
                    .map(|c| c.ops.len())
                    .sum::<usize>()
                    + task.reward.iter().map(|c| c.ops.len()).sum::<usize>();
                println!("code               {ops} instructions");
                let (tables, kernels) = relplan::sim::Simulator::new(&task).tabulated();
                println!(
                    "simulator tables   {tables} of {kernels} cpfs, reward groups and constraints"
                );
                return Ok(0);
            }
            let json = serde_json::to_string_pretty(&task)?;
            write_output(args.output.as_deref(), &json)?;
            Ok(0)
        }
        Command::Dbn(args) => {
            let task = match relplan::load::load(&args.task.files, args.task.instance.as_deref()) {
                Ok(t) => t,
                Err(e) => return Ok(report_load_error(e)),
            };
            let _ = args.dot;
            let dot = relplan::ground::dbn::Dbn::new(&task).to_dot(&task);
            write_output(args.output.as_deref(), &dot)?;
            Ok(0)
        }
        Command::Simulate(args) => simulate(args),
        Command::Bench(BenchArgs {
            what: BenchWhat::Frontend { corpus, repeat },
        }) => {
            let report = relplan::bench::frontend(&corpus, repeat.max(1))
                .with_context(|| format!("benchmarking the corpus at {}", corpus.display()))?;
            print!("{report}");
            Ok(0)
        }
        Command::Bench(BenchArgs {
            what: BenchWhat::Sim { shared, seconds },
        }) => {
            let report = relplan::bench::sim(&shared, seconds)
                .with_context(|| format!("benchmarking the simulator on {}", shared.display()))?;
            print!("{report}");
            Ok(0)
        }
        Command::Bench(BenchArgs {
            what: BenchWhat::Ground { corpus, repeat },
        }) => {
            let report = relplan::bench::ground(&corpus, repeat.max(1))
                .with_context(|| format!("benchmarking grounding on {}", corpus.display()))?;
            print!("{report}");
            Ok(0)
        }
    }
}

fn report_load_error(e: relplan::load::LoadError) -> i32 {
    eprintln!("{}", e.message);
    e.code
}

/// Writes a finished result: to a file through a temporary one and a
/// rename (a crash never leaves half a file), or to standard output.
fn write_output(path: Option<&std::path::Path>, text: &str) -> Result<()> {
    match path {
        Some(p) => {
            let tmp = p.with_extension("partial");
            std::fs::write(&tmp, text).with_context(|| format!("writing {}", tmp.display()))?;
            std::fs::rename(&tmp, p).with_context(|| format!("writing {}", p.display()))?;
        }
        None => {
            let mut out = std::io::stdout().lock();
            let _ = out.write_all(text.as_bytes());
            let _ = out.write_all(b"\n");
        }
    }
    Ok(())
}

fn simulate(args: SimulateArgs) -> Result<i32> {
    let Some(mut policy) = relplan::sim::policy::by_name(&args.policy) else {
        eprintln!(
            "error: unknown policy `{}`: use noop or random",
            args.policy
        );
        return Ok(lint::EXIT_USAGE);
    };
    let task = match relplan::load::load(&args.task.files, args.task.instance.as_deref()) {
        Ok(t) => t,
        Err(e) => return Ok(report_load_error(e)),
    };
    let stats = match relplan::sim::run::run(&task, policy.as_mut(), args.rounds, args.seed) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: simulation stopped: {e}");
            return Ok(EXIT_SIM_ERROR);
        }
    };
    if args.json {
        let v = serde_json::json!({
            "instance": stats.instance,
            "policy": stats.policy,
            "rounds": stats.rounds,
            "seed": stats.seed,
            "mean": stats.mean,
            "sd": stats.sd,
            "se": stats.se,
            "returns": stats.returns,
            "steps": stats.steps,
            "steps_per_second": stats.steps_per_second,
        });
        println!("{}", serde_json::to_string_pretty(&v)?);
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
    Ok(0)
}

/// A run stopped by the simulator itself (a violated constraint, a bad
/// distribution parameter): see docs/exit-codes.md.
const EXIT_SIM_ERROR: i32 = 10;

fn fmt(args: FmtArgs) -> Result<i32> {
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    let mut status = 0;
    for f in &args.files {
        let mut sources = relplan::source::SourceMap::new();
        let id = sources
            .load(f)
            .with_context(|| format!("reading {}", f.display()))?;
        match relplan::syntax::format_source(&sources, id) {
            Err(diags) => {
                for d in &diags.items {
                    eprintln!("{}", relplan::diag::render(d, &sources, false));
                }
                eprintln!("{}: not formatted: it has syntax errors", f.display());
                status = lint::EXIT_ERRORS;
            }
            Ok(text) => {
                if args.check {
                    if text != sources.get(id).text {
                        println!("{}: not in canonical form", f.display());
                        status = status.max(1);
                    }
                } else if out.write_all(text.as_bytes()).is_err() {
                    return Ok(status);
                }
            }
        }
    }
    Ok(status)
}
