//! Writing results: a file is written whole or not at all (a temporary file
//! beside it, then a rename), so a crash or Ctrl-C never leaves half a
//! result; standard output is written as it comes.

use anyhow::Context;
use std::io::Write;
use std::path::Path;

/// Writes `text` to `path` atomically, creating nothing but the file.
pub fn write_file(path: &Path, text: &str) -> anyhow::Result<()> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let mut tmp = tempfile::NamedTempFile::new_in(dir)
        .with_context(|| format!("writing {}", path.display()))?;
    tmp.write_all(text.as_bytes())
        .and_then(|_| tmp.flush())
        .with_context(|| format!("writing {}", path.display()))?;
    tmp.persist(path)
        .map_err(|e| e.error)
        .with_context(|| format!("writing {}", path.display()))?;
    Ok(())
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
