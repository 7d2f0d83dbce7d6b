//! `relplan fmt`: RDDL files in canonical form.

use crate::error::{CliError, CliResult};
use crate::exit;
use anyhow::Context;
use std::io::Write;
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct FmtArgs {
    /// RDDL files to format.
    #[arg(required = true, value_name = "FILE")]
    pub files: Vec<PathBuf>,
    /// Print nothing; exit 1 if any file is not in canonical form.
    #[arg(long)]
    pub check: bool,
}

pub fn run(args: FmtArgs) -> CliResult {
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    let mut status = exit::OK;
    for f in &args.files {
        if relplan_front::ppddl::is_ppddl(f) || relplan_front::ndr::is_ndr(f) {
            return Err(CliError::usage(format!(
                "{}: relplan fmt formats RDDL files only (this is PPDDL or NDR rules)",
                f.display()
            )));
        }
        let mut sources = relplan_front::source::SourceMap::new();
        let id = sources
            .load(f)
            .with_context(|| format!("reading {}", f.display()))
            .map_err(CliError::Io)?;
        match relplan_front::syntax::format_source(&sources, id) {
            Err(diags) => {
                for d in &diags.items {
                    eprintln!("{}", relplan_front::diag::render(d, &sources, false));
                }
                eprintln!("{}: not formatted: it has syntax errors", f.display());
                status = exit::ERRORS;
            }
            Ok(text) => {
                if args.check {
                    if text != sources.get(id).text {
                        println!("{}: not in canonical form", f.display());
                        status = status.max(exit::WARNINGS);
                    }
                } else if out.write_all(text.as_bytes()).is_err() {
                    return Ok(status);
                }
            }
        }
    }
    Ok(status)
}
