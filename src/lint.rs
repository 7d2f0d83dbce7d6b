//! The driver behind `rddl-check` and `relplan check`: finds the files,
//! forms the sets that are checked together, runs the front end and renders
//! what it found.
//!
//! Sets: files named together on the command line form one set; a directory
//! is searched recursively and the `.rddl` files of each folder form a set of
//! their own (the corpus has domains of one name in different folders).

use crate::diag::{self, Diagnostics, JsonDiagnostic};
use crate::model::{self, CheckOptions, Model};
use crate::source::SourceMap;
use crate::syntax;
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Exit codes (see `docs/exit-codes.md`).
pub const EXIT_OK: i32 = 0;
pub const EXIT_WARNINGS: i32 = 1;
pub const EXIT_ERRORS: i32 = 2;
pub const EXIT_USAGE: i32 = 3;

/// Whether a path names an RDDL file.
pub fn is_rddl(p: &Path) -> bool {
    p.extension().is_some_and(|e| e == "rddl" || e == "rddl2")
}

/// Whether a path names a file the checker reads (RDDL or PPDDL).
pub fn is_checked(p: &Path) -> bool {
    is_rddl(p) || crate::ppddl::is_ppddl(p) || crate::ndr::is_ndr(p)
}

/// Groups the paths into sets of files to check together.
pub fn collect_sets(paths: &[PathBuf]) -> std::io::Result<Vec<Vec<PathBuf>>> {
    let mut named: Vec<PathBuf> = Vec::new();
    let mut sets: Vec<Vec<PathBuf>> = Vec::new();
    for p in paths {
        let meta = std::fs::metadata(p)
            .map_err(|e| std::io::Error::new(e.kind(), format!("{}: {e}", p.display())))?;
        if meta.is_dir() {
            let mut by_dir: BTreeMap<PathBuf, Vec<PathBuf>> = BTreeMap::new();
            for entry in walkdir::WalkDir::new(p).sort_by_file_name() {
                let entry =
                    entry.map_err(|e| std::io::Error::other(format!("{}: {e}", p.display())))?;
                if entry.file_type().is_file() && is_checked(entry.path()) {
                    let dir = entry.path().parent().unwrap_or(Path::new("")).to_path_buf();
                    by_dir
                        .entry(dir)
                        .or_default()
                        .push(entry.path().to_path_buf());
                }
            }
            sets.extend(by_dir.into_values());
        } else {
            named.push(p.clone());
        }
    }
    if !named.is_empty() {
        sets.insert(0, named);
    }
    Ok(sets)
}

/// The result of checking one set.
pub struct SetReport {
    pub sources: SourceMap,
    pub diags: Diagnostics,
    pub model: Model,
    pub files: Vec<syntax::ast::RddlFile>,
    /// The PPDDL files of the set, and their problems resolved.
    pub ppddl_files: Vec<(crate::source::FileId, crate::ppddl::ast::PddlFile)>,
    pub ppddl: crate::ppddl::check::PpddlModel,
    /// The NDR rule files of the set (`.rules`), parsed and checked.
    pub ndr_files: Vec<(crate::source::FileId, crate::ndr::RuleFile)>,
}

/// Loads, parses and checks one set of files.
pub fn check_files(files: &[PathBuf], opts: &CheckOptions) -> std::io::Result<SetReport> {
    let mut sources = SourceMap::new();
    let mut ids = Vec::new();
    for f in files {
        let id = sources
            .load(f)
            .map_err(|e| std::io::Error::new(e.kind(), format!("{}: {e}", f.display())))?;
        ids.push(id);
    }
    Ok(check_loaded(sources, &ids, opts))
}

/// Parses and checks texts given directly (tests, stdin).
pub fn check_texts(texts: &[(&str, &str)], opts: &CheckOptions) -> SetReport {
    let mut sources = SourceMap::new();
    let ids: Vec<_> = texts.iter().map(|(n, t)| sources.add(*n, *t)).collect();
    check_loaded(sources, &ids, opts)
}

fn check_loaded(
    sources: SourceMap,
    ids: &[crate::source::FileId],
    opts: &CheckOptions,
) -> SetReport {
    let mut diags = Diagnostics::new();
    // Each pass is timed and logged, in the manner of PROST's parser
    // (`RELPLAN_LOG=debug`).
    let t = std::time::Instant::now();
    let (ndr_ids, ids): (Vec<_>, Vec<_>) = ids
        .iter()
        .partition(|&&id| crate::ndr::is_ndr(Path::new(&sources.get(id).name)));
    let ndr_files: Vec<_> = ndr_ids
        .iter()
        .map(|&id| {
            let f = crate::ndr::parse_file(id, &sources.get(id).text, &mut diags);
            crate::ndr::check::check(&f, &mut diags);
            (id, f)
        })
        .collect();
    let (pddl_ids, rddl_ids): (Vec<_>, Vec<_>) = ids
        .iter()
        .partition(|&&id| crate::ppddl::is_ppddl(Path::new(&sources.get(id).name)));
    let files: Vec<_> = rddl_ids
        .iter()
        .map(|&id| syntax::parse_file(id, &sources.get(id).text, &mut diags))
        .collect();
    let ppddl_files: Vec<_> = pddl_ids
        .iter()
        .map(|&id| {
            (
                id,
                crate::ppddl::parse_file(id, &sources.get(id).text, &mut diags),
            )
        })
        .collect();
    let ppddl = crate::ppddl::check::check(&ppddl_files, &mut diags);
    tracing::debug!(files = ids.len(), elapsed = ?t.elapsed(), "parsing ...finished");
    let t = std::time::Instant::now();
    let model = model::check(&files, &mut diags, opts);
    tracing::debug!(
        domains = model.domains.len(),
        instances = model.instances.len(),
        elapsed = ?t.elapsed(),
        "checking ...finished"
    );
    if !opts.warnings {
        // Some warnings come from the parser; drop them all here, in one place.
        diags.items.retain(|d| d.is_error());
    }
    diags.sort();
    SetReport {
        sources,
        diags,
        model,
        files,
        ppddl_files,
        ndr_files,
        ppddl,
    }
}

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
pub fn run_check(args: &CheckArgs, out: &mut dyn Write) -> i32 {
    if let Some(code) = &args.explain {
        return match crate::diag::Code::from_str(&code.to_uppercase()) {
            Some(c) => {
                let kind = match c.severity() {
                    crate::diag::Severity::Error => "error",
                    crate::diag::Severity::Warning => "warning",
                };
                let _ = writeln!(out, "{c} ({kind}): {}", c.explain());
                EXIT_OK
            }
            None => {
                eprintln!(
                    "error: no diagnostic code `{code}`; codes are listed in docs/diagnostics.md"
                );
                EXIT_USAGE
            }
        };
    }
    let sets = match collect_sets(&args.paths) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return EXIT_USAGE;
        }
    };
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
                return EXIT_USAGE;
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
        EXIT_ERRORS
    } else if warnings > 0 && deny {
        EXIT_WARNINGS
    } else {
        EXIT_OK
    }
}

/// Sends `tracing` output to standard error, filtered by `RELPLAN_LOG`
/// (for example `RELPLAN_LOG=debug`); quiet by default.
pub fn init_logging() {
    let filter = tracing_subscriber::EnvFilter::try_from_env("RELPLAN_LOG")
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("warn"));
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .try_init();
}

/// Runs `f` on a thread with a large stack: the front end recurses on
/// nested expressions, and deep input must not overflow the default stack.
pub fn with_big_stack<T: Send + 'static>(f: impl FnOnce() -> T + Send + 'static) -> T {
    std::thread::Builder::new()
        .stack_size(256 << 20)
        .spawn(f)
        .expect("spawning the worker thread")
        .join()
        .unwrap_or_else(|e| std::panic::resume_unwind(e))
}
