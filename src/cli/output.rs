//! Writing results: a file is written whole or not at all (a temporary file
//! beside it, then a rename), so a crash or Ctrl-C never leaves half a
//! result; standard output is written as it comes.

use std::io::Write;
use std::path::Path;

/// Writes `text` to `path` atomically, creating nothing but the file (the
/// experiments' writer: one way to write a file whole).
pub fn write_file(path: &Path, text: &str) -> anyhow::Result<()> {
    relplan_experiment::harness::write_atomic(path, text.as_bytes()).map_err(|e| match e {
        relplan_experiment::ExperimentError::Io(p, e) => {
            anyhow::anyhow!("writing {}: {e}", p.display())
        }
        e => anyhow::anyhow!("writing {}: {e}", path.display()),
    })
}

/// Writes a finished result to `path`, or to standard output (with a
/// newline after it) when there is none. A closed standard output is not
/// an error: the reader went away.
pub fn write_output(path: Option<&Path>, text: &str) -> anyhow::Result<()> {
    match path {
        Some(p) => write_file(p, text),
        None => {
            let mut out = std::io::stdout().lock();
            let _ = out.write_all(text.as_bytes());
            let _ = out.write_all(b"\n");
            Ok(())
        }
    }
}
