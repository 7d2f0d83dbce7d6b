//! `rddl-check` and `relplan check`: check the sets of files the paths
//! name and print what the front end found, in one of three formats.

use crate::exit;
use relplan_front::diag::{self, JsonDiagnostic};
use relplan_front::frontend::{check_files, collect_sets};
use relplan_front::model::CheckOptions;
use std::io::Write;
use std::path::PathBuf;

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// rustc-style reports with source excerpts
    Human,
    /// One JSON object with every diagnostic, for editors and CI
    Json,
    /// One line per diagnostic: `file:line:col: severity[code]: message`
    Short,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Color {
    Auto,
    Always,
    Never,
}

/// Options of `rddl-check` and `relplan check`.
#[derive(Clone, Debug, clap::Args)]
pub struct CheckArgs {
    /// RDDL and PPDDL files and directories. Files named together form one set;
    /// each folder found under a directory forms a set of its own.
    #[arg(required_unless_present = "explain", value_name = "PATH")]
    pub paths: Vec<PathBuf>,
    /// Explain a diagnostic code (such as E0109) and exit.
    #[arg(long, value_name = "CODE")]
    pub explain: Option<String>,
    /// How to print diagnostics.
    #[arg(long, value_enum, default_value_t = Format::Human)]
    pub format: Format,
    /// Exit with status 1 when there are warnings (and no errors).
    #[arg(long)]
    pub deny_warnings: bool,
    /// Do not report warnings at all.
    #[arg(long, conflicts_with = "deny_warnings")]
    pub no_warnings: bool,
    /// When to colour human output.
    #[arg(long, value_enum, default_value_t = Color::Auto)]
    pub color: Color,
}

/// Runs a check and prints its report to `out`; returns the exit code.
pub fn run(args: &CheckArgs, out: &mut dyn Write) -> i32 {
    if let Some(code) = &args.explain {
        return match diag::Code::from_str(&code.to_uppercase()) {
            Some(c) => {
                let kind = match c.severity() {
                    diag::Severity::Error => "error",
                    diag::Severity::Warning => "warning",
                };
                let _ = writeln!(out, "{c} ({kind}): {}", c.explain());
                exit::OK
            }
            None => {
                eprintln!(
                    "error: no diagnostic code `{code}`; codes are listed in docs/diagnostics.md"
                );
                exit::USAGE
            }
        };
    }
    let sets = match collect_sets(&args.paths) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return exit::USAGE;
        }
    };
    if sets.is_empty() {
        // A mistyped path must not pass a CI check.
        eprintln!(
            "error: nothing to check: {} hold{} no RDDL or PPDDL file",
            args.paths
                .iter()
                .map(|p| p.display().to_string())
                .collect::<Vec<_>>()
                .join(", "),
            if args.paths.len() == 1 { "s" } else { "" }
        );
        return exit::USAGE;
    }
    let opts = CheckOptions {
        warnings: !args.no_warnings,
    };
    let color = match args.color {
        Color::Always => true,
        Color::Never => false,
        Color::Auto => {
            std::io::IsTerminal::is_terminal(&std::io::stdout())
                && std::env::var_os("NO_COLOR").is_none()
        }
    };
    let (mut errors, mut warnings, mut nfiles) = (0, 0, 0);
    let mut json: Vec<JsonDiagnostic> = Vec::new();
    for set in &sets {
        let report = match check_files(set, &opts) {
            Ok(r) => r,
            Err(e) => {
                eprintln!("error: {e}");
                return exit::USAGE;
            }
        };
        nfiles += set.len();
        errors += report.diags.error_count();
        warnings += report.diags.warning_count();
        for d in &report.diags.items {
            let r = match args.format {
                Format::Human => writeln!(out, "{}", diag::render(d, &report.sources, color)),
                Format::Short => writeln!(out, "{}", diag::short(d, &report.sources)),
                Format::Json => {
                    json.push(JsonDiagnostic::new(d, &report.sources));
                    Ok(())
                }
            };
            if r.is_err() {
                // A closed pipe: stop quietly.
                return exit_code(errors, warnings, args.deny_warnings);
            }
        }
    }
    let _ = match args.format {
        Format::Json => {
            let v = serde_json::json!({
                "files": nfiles,
                "sets": sets.len(),
                "errors": errors,
                "warnings": warnings,
                "diagnostics": json,
            });
            writeln!(
                out,
                "{}",
                serde_json::to_string_pretty(&v).unwrap_or_default()
            )
        }
        _ => {
            let summary = if errors == 0 && warnings == 0 {
                format!(
                    "checked {nfiles} file{} in {} set{}: no problems",
                    s(nfiles),
                    sets.len(),
                    s(sets.len())
                )
            } else {
                format!(
                    "checked {nfiles} file{} in {} set{}: {errors} error{}, {warnings} warning{}",
                    s(nfiles),
                    sets.len(),
                    s(sets.len()),
                    s(errors),
                    s(warnings)
                )
            };
            writeln!(out, "{summary}")
        }
    };
    exit_code(errors, warnings, args.deny_warnings)
}

fn s(n: usize) -> &'static str {
    if n == 1 {
        ""
    } else {
        "s"
    }
}

fn exit_code(errors: usize, warnings: usize, deny: bool) -> i32 {
    if errors > 0 {
        exit::ERRORS
    } else if warnings > 0 && deny {
        exit::WARNINGS
    } else {
        exit::OK
    }
}

/// [`run`] on standard output.
pub fn run_stdout(args: &CheckArgs) -> crate::error::CliResult {
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    Ok(run(args, &mut out))
}
