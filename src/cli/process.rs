//! Process plumbing shared by the binaries: the flags every command takes
//! (`-v`, `-q`, `--color`), logging, the worker thread's stack, and
//! SIGPIPE.

use std::io::IsTerminal;
use std::sync::OnceLock;

/// When to colour output.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Color {
    /// When the stream is a terminal and `NO_COLOR` is not set
    Auto,
    Always,
    Never,
}

impl Color {
    /// Whether a stream that is (or is not) a terminal gets colour.
    pub fn enabled(self, terminal: bool) -> bool {
        match self {
            Color::Always => true,
            Color::Never => false,
            Color::Auto => terminal && std::env::var_os("NO_COLOR").is_none(),
        }
    }
}

/// The flags of every command (global: they go before or after the
/// subcommand).
#[derive(Clone, Debug, clap::Args)]
pub struct GlobalArgs {
    /// More log output on standard error: -v info, -vv debug, -vvv trace
    /// (RUST_LOG, when set, decides instead).
    #[arg(short, long, action = clap::ArgAction::Count, global = true)]
    pub verbose: u8,
    /// Errors only: no warnings in the log and no progress bars.
    #[arg(short, long, global = true, conflicts_with = "verbose")]
    pub quiet: bool,
    /// When to colour diagnostics and log lines.
    #[arg(long, value_enum, default_value_t = Color::Auto, global = true, value_name = "WHEN")]
    pub color: Color,
}

static GLOBAL: OnceLock<GlobalArgs> = OnceLock::new();

/// The global flags of this run (the defaults before they are parsed).
pub fn global() -> GlobalArgs {
    GLOBAL.get().cloned().unwrap_or(GlobalArgs {
        verbose: 0,
        quiet: false,
        color: Color::Auto,
    })
}

/// Records the global flags and sends `tracing` output to standard error:
/// filtered by `RUST_LOG` when it is set (for example `RUST_LOG=debug`, or
/// `RUST_LOG=relplan_learn=trace` for one crate; `RELPLAN_LOG` is read
/// when `RUST_LOG` is not set), else by `-q`/`-v` (warnings by default);
/// colour only on a terminal unless `--color` says otherwise.
pub fn init(g: &GlobalArgs) {
    let _ = GLOBAL.set(g.clone());
    let level = match (g.quiet, g.verbose) {
        (true, _) => "error",
        (false, 0) => "warn",
        (false, 1) => "info",
        (false, 2) => "debug",
        (false, _) => "trace",
    };
    let filter = tracing_subscriber::EnvFilter::try_from_env("RUST_LOG")
        .or_else(|_| tracing_subscriber::EnvFilter::try_from_env("RELPLAN_LOG"))
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new(level));
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_ansi(g.color.enabled(std::io::stderr().is_terminal()))
        .with_writer(std::io::stderr)
        .try_init();
}

/// For commands that keep their finished work (runs, rounds): the first
/// Ctrl-C asks them to start nothing new ([`relplan_task::interrupt`]),
/// so that what finished is kept and they say so; a second one stops at
/// once.
pub fn keep_finished_on_ctrl_c() {
    let _ = ctrlc::set_handler(|| {
        if relplan_task::interrupt::interrupted() {
            eprintln!("\nstopped");
            std::process::exit(crate::exit::INTERRUPTED);
        }
        relplan_task::interrupt::interrupt();
        eprintln!(
            "\nCtrl-C: finishing the work in progress and keeping what is finished (Ctrl-C again stops at once)"
        );
    });
}

/// The end of a command that plays rounds: success, or after Ctrl-C the
/// note that only `played` of `asked` rounds were played (their results
/// were printed) and exit 130.
pub fn rounds_kept(played: usize, asked: usize) -> crate::CliResult {
    if played < asked && relplan_task::interrupt::interrupted() {
        return Err(crate::CliError::Interrupted(format!(
            "interrupted: {played} of {asked} rounds played; their results are above"
        )));
    }
    Ok(0)
}

pub use relplan_front::frontend::with_big_stack;

/// Restores the default SIGPIPE disposition, so that a command whose reader
/// goes away (`relplan plan ... | head`) dies quietly as Unix tools do.
#[cfg(unix)]
pub fn restore_sigpipe() {
    // SAFETY: setting a signal's disposition to the default before any
    // other thread exists.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

#[cfg(not(unix))]
pub fn restore_sigpipe() {}

/// Prints clap's message (`--help`, `--version`, or a usage error) and
/// returns the exit status: 0 for help and version, 3 for usage errors.
pub fn clap_exit(e: clap::Error) -> i32 {
    let code = if e.use_stderr() {
        crate::exit::USAGE
    } else {
        crate::exit::OK
    };
    let _ = e.print();
    code
}
