//! `rddl-check`: the RDDL linter. The same as `relplan check`.

use clap::Parser;

/// Check RDDL and PPDDL (`.pddl`, `.ppddl`) files: syntax, names, types, arities and values, with
/// every problem reported rustc-style.
///
/// Exit status: 0 clean, 1 warnings with --deny-warnings, 2 errors, 3 usage or I/O error.
#[derive(Parser, Debug)]
#[command(
    name = "rddl-check",
    version,
    after_help = "Examples:\n  rddl-check domains/\n  rddl-check --format json domain.rddl instance1.rddl\n  rddl-check --deny-warnings ../shared/corpus/rddl\n  rddl-check ../shared/corpus/ppddl/ippc2008/triangle-tireworld"
)]
struct Cli {
    #[command(flatten)]
    check: relplan::lint::CheckArgs,
}

// Parsing and checking build and drop many small trees and strings;
// mimalloc makes that cheaper than the system allocator.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() {
    relplan::lint::init_logging();
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() {
                relplan::lint::EXIT_USAGE
            } else {
                0
            };
            let _ = e.print();
            std::process::exit(code);
        }
    };
    let code = relplan::lint::with_big_stack(move || {
        let stdout = std::io::stdout();
        let mut out = stdout.lock();
        relplan::lint::run_check(&cli.check, &mut out)
    });
    std::process::exit(code);
}
