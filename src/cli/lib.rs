//! The command line: the `relplan` and `rddl-check` binaries are thin
//! mains over this crate. Each command is a module of [`cmd`] with its
//! arguments and its `run`; they share the argument groups of [`args`],
//! the one error type [`CliError`] (whose variants map to the exit codes
//! of [`exit`], the only place they live), [`progress`] bars and the
//! atomic writes of [`output`]. [`bench`](mod@bench) is `relplan bench`.

pub mod args;
pub mod bench;
pub mod cmd;
pub mod error;
pub mod exit;
pub mod output;
pub mod process;
pub mod progress;

pub use error::{CliError, CliResult};

/// The `relplan` program: parses the command line, runs the command on a
/// thread with a big stack, prints the error if it failed, and returns the
/// exit status.
pub fn relplan_main() -> i32 {
    use clap::Parser;
    let cli = match cmd::Cli::try_parse() {
        Ok(c) => c,
        Err(e) => return process::clap_exit(e),
    };
    process::init(&cli.global);
    // Commands that only write output die quietly when their reader goes
    // away (`relplan plan ... | head`), as Unix tools do; those that use
    // sockets keep Rust's default (EPIPE as an error), or a vanished peer
    // would kill the server.
    if !cli.command.uses_sockets() {
        process::restore_sigpipe();
    }
    process::with_big_stack(move || match cli.command.run() {
        Ok(code) => code,
        Err(e) => {
            eprintln!("{e}");
            e.code()
        }
    })
}

/// Check RDDL and PPDDL (`.pddl`, `.ppddl`) files: syntax, names, types, arities and values, with
/// every problem reported rustc-style.
///
/// Exit status: 0 clean, 1 warnings with --deny-warnings, 2 errors, 3 usage or I/O error.
#[derive(clap::Parser, Debug)]
#[command(
    name = "rddl-check",
    version,
    after_help = "Examples:\n  rddl-check domains/\n  rddl-check --format json domain.rddl instance1.rddl\n  rddl-check --format github .\n  rddl-check --deny-warnings ../shared/corpus/rddl\n  rddl-check ../shared/corpus/ppddl/ippc2008/triangle-tireworld"
)]
pub struct RddlCheckCli {
    #[command(flatten)]
    check: cmd::check::CheckArgs,
    #[command(flatten)]
    global: process::GlobalArgs,
}

/// The `rddl-check` program.
pub fn rddl_check_main() -> i32 {
    use clap::Parser;
    let cli = match RddlCheckCli::try_parse() {
        Ok(c) => c,
        Err(e) => return process::clap_exit(e),
    };
    process::init(&cli.global);
    process::restore_sigpipe();
    process::with_big_stack(move || {
        let stdout = std::io::stdout();
        let mut out = stdout.lock();
        cmd::check::run(&cli.check, &mut out)
    })
}
