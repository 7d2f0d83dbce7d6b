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
    /// SARIF 2.1.0, for code-scanning services
    Sarif,
    /// GitHub Actions workflow commands (`::error file=…,line=…::…`), which
    /// annotate pull requests
    Github,
}

/// The version of the `--format json` document (`docs/rddl-check-json.md`);
/// it changes when a field changes meaning or goes away.
pub const JSON_VERSION: u32 = 1;

pub use crate::process::Color;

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
        Err(e) => return input_error(args.format, None, &e.to_string(), out),
    };
    if sets.is_empty() {
        // A mistyped path must not pass a CI check.
        let what = format!(
            "nothing to check: {} hold{} no RDDL or PPDDL file",
            args.paths
                .iter()
                .map(|p| p.display().to_string())
                .collect::<Vec<_>>()
                .join(", "),
            if args.paths.len() == 1 { "s" } else { "" }
        );
        let first = args.paths.first().map(|p| p.display().to_string());
        return input_error(args.format, first.as_deref(), &what, out);
    }
    let opts = CheckOptions {
        warnings: !args.no_warnings,
    };
    let color = crate::process::global()
        .color
        .enabled(std::io::IsTerminal::is_terminal(&std::io::stdout()));
    let (mut errors, mut warnings, mut nfiles) = (0, 0, 0);
    let mut json: Vec<JsonDiagnostic> = Vec::new();
    for set in &sets {
        let report = match check_files(set, &opts) {
            Ok(r) => r,
            Err(e) => return input_error(args.format, None, &e.to_string(), out),
        };
        nfiles += set.len();
        errors += report.diags.error_count();
        warnings += report.diags.warning_count();
        for d in &report.diags.items {
            let r = match args.format {
                Format::Human => writeln!(out, "{}", diag::render(d, &report.sources, color)),
                Format::Short => writeln!(out, "{}", diag::short(d, &report.sources)),
                Format::Github => {
                    writeln!(out, "{}", github(&JsonDiagnostic::new(d, &report.sources)))
                }
                Format::Json | Format::Sarif => {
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
        Format::Json => writeln!(
            out,
            "{}",
            json_document(nfiles, sets.len(), errors, warnings, &json)
        ),
        Format::Sarif => writeln!(out, "{}", sarif(&json)),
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
            // GitHub's format keeps standard output for annotations.
            if args.format == Format::Github {
                eprintln!("{summary}");
                Ok(())
            } else {
                writeln!(out, "{summary}")
            }
        }
    };
    exit_code(errors, warnings, args.deny_warnings)
}

/// A path that cannot be read, or names nothing to check (exit 3): on
/// standard error, and in the machine formats as a diagnostic of code `io`
/// too, so that an editor or a CI service sees it. `file` is the path at
/// fault; by default the part of the message before its first `: ` (the
/// I/O errors read `path: reason`).
fn input_error(format: Format, file: Option<&str>, message: &str, out: &mut dyn Write) -> i32 {
    eprintln!("error: {message}");
    let file = file
        .map(str::to_string)
        .unwrap_or_else(|| message.split(": ").next().unwrap_or_default().to_string());
    let d = JsonDiagnostic {
        code: "io",
        severity: diag::Severity::Error,
        message: message.to_string(),
        file,
        line: 0,
        column: 0,
        end_line: 0,
        end_column: 0,
        label: None,
        labels: Vec::new(),
        help: Some("check the path; rddl-check reads .rddl, .pddl, .ppddl and .rules files".into()),
        notes: Vec::new(),
    };
    let _ = match format {
        Format::Json => writeln!(
            out,
            "{}",
            json_document(0, 0, 1, 0, std::slice::from_ref(&d))
        ),
        Format::Sarif => writeln!(out, "{}", sarif(std::slice::from_ref(&d))),
        Format::Github => writeln!(out, "{}", github(&d)),
        Format::Human | Format::Short => Ok(()),
    };
    exit::USAGE
}

fn json_document(
    files: usize,
    sets: usize,
    errors: usize,
    warnings: usize,
    diagnostics: &[JsonDiagnostic],
) -> String {
    let v = serde_json::json!({
        "version": JSON_VERSION,
        "files": files,
        "sets": sets,
        "errors": errors,
        "warnings": warnings,
        "diagnostics": diagnostics,
    });
    serde_json::to_string_pretty(&v).unwrap_or_default()
}

fn severity_word(d: &JsonDiagnostic) -> &'static str {
    match d.severity {
        diag::Severity::Error => "error",
        diag::Severity::Warning => "warning",
    }
}

/// The diagnostics as a SARIF 2.1.0 log: one run, the rules that fired
/// with their explanations, columns counted in Unicode code points as
/// rddl-check counts them.
fn sarif(ds: &[JsonDiagnostic]) -> String {
    let mut rules: Vec<&'static str> = ds.iter().map(|d| d.code).collect();
    rules.sort_unstable();
    rules.dedup();
    let rule = |code: &'static str| {
        let text = diag::Code::from_str(code)
            .map(|c| c.explain())
            .unwrap_or("A file or directory that cannot be read, or holds nothing to check.");
        serde_json::json!({
            "id": code,
            "shortDescription": { "text": text },
        })
    };
    let location = |file: &str, line: usize, column: usize, end: Option<(usize, usize)>| {
        let mut phys = serde_json::json!({ "artifactLocation": { "uri": file } });
        if line > 0 {
            let mut region = serde_json::json!({ "startLine": line, "startColumn": column });
            if let Some((el, ec)) = end {
                region["endLine"] = el.into();
                region["endColumn"] = ec.into();
            }
            phys["region"] = region;
        }
        serde_json::json!({ "physicalLocation": phys })
    };
    let results: Vec<serde_json::Value> = ds
        .iter()
        .map(|d| {
            let mut text = d.message.clone();
            if let Some(h) = &d.help {
                text.push_str(&format!("\nhelp: {h}"));
            }
            let mut r = serde_json::json!({
                "ruleId": d.code,
                "ruleIndex": rules.iter().position(|c| *c == d.code).unwrap_or(0),
                "level": severity_word(d),
                "message": { "text": text },
                "locations": [location(&d.file, d.line, d.column, Some((d.end_line, d.end_column)))],
            });
            if !d.labels.is_empty() {
                r["relatedLocations"] = d
                    .labels
                    .iter()
                    .enumerate()
                    .map(|(i, l)| {
                        let mut loc = location(&l.file, l.line, l.column, None);
                        loc["id"] = i.into();
                        loc["message"] = serde_json::json!({ "text": l.message });
                        loc
                    })
                    .collect();
            }
            r
        })
        .collect();
    let v = serde_json::json!({
        "$schema": "https://json.schemastore.org/sarif-2.1.0.json",
        "version": "2.1.0",
        "runs": [{
            "tool": { "driver": {
                "name": "rddl-check",
                "version": env!("CARGO_PKG_VERSION"),
                "rules": rules.iter().map(|c| rule(c)).collect::<Vec<_>>(),
            }},
            "columnKind": "unicodeCodePoints",
            "results": results,
        }],
    });
    serde_json::to_string_pretty(&v).unwrap_or_default()
}

/// One GitHub Actions workflow command: `::error file=F,line=L,col=C,
/// endLine=…,endColumn=…,title=CODE::message`, escaped as the runner
/// reads them (`%`, CR and LF in the message; also `:` and `,` in values).
fn github(d: &JsonDiagnostic) -> String {
    fn data(s: &str) -> String {
        s.replace('%', "%25")
            .replace('\r', "%0D")
            .replace('\n', "%0A")
    }
    fn prop(s: &str) -> String {
        data(s).replace(':', "%3A").replace(',', "%2C")
    }
    let mut props = vec![format!("file={}", prop(&d.file))];
    if d.line > 0 {
        props.push(format!("line={}", d.line));
        props.push(format!("col={}", d.column));
        props.push(format!("endLine={}", d.end_line));
        props.push(format!("endColumn={}", d.end_column));
    }
    props.push(format!("title={}", prop(d.code)));
    let mut message = d.message.clone();
    if let Some(h) = &d.help {
        message.push_str(&format!("\nhelp: {h}"));
    }
    format!(
        "::{} {}::{}",
        severity_word(d),
        props.join(","),
        data(&message)
    )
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
