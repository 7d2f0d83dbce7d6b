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
    /// Measure the speed of relplan against the reference tools' figures.
    Bench(BenchArgs),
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
        Command::Bench(BenchArgs {
            what: BenchWhat::Frontend { corpus, repeat },
        }) => {
            let report = relplan::bench::frontend(&corpus, repeat.max(1))
                .with_context(|| format!("benchmarking the corpus at {}", corpus.display()))?;
            print!("{report}");
            Ok(0)
        }
    }
}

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
