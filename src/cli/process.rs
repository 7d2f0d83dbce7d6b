//! Process plumbing shared by the binaries: logging, the worker thread's
//! stack, and SIGPIPE.

/// Sends `tracing` output to standard error, filtered by `RUST_LOG` (for
/// example `RUST_LOG=debug`, or `RUST_LOG=relplan_learn=trace` for one
/// crate; `RELPLAN_LOG` is read when `RUST_LOG` is not set); warnings only
/// by default.
pub fn init_logging() {
    let filter = tracing_subscriber::EnvFilter::try_from_env("RUST_LOG")
        .or_else(|_| tracing_subscriber::EnvFilter::try_from_env("RELPLAN_LOG"))
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("warn"));
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .try_init();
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
