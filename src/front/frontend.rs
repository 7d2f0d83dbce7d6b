//! The file-set driver: finds the files, forms the sets that are checked
//! together, and runs the front end (parse, then check) on each set. Every
//! command that reads files goes through here (`rddl-check`, loading a
//! task, the learners' skeletons, the server's catalog).
//!
//! Sets: files named together on the command line form one set; a directory
//! is searched recursively and the `.rddl` files of each folder form a set of
//! their own (the corpus has domains of one name in different folders).

use crate::diag::Diagnostics;
use crate::model::{self, CheckOptions, Model};
use crate::source::SourceMap;
use crate::syntax;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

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
    // (`RUST_LOG=debug`).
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
        .map(|&id| {
            let f = syntax::parse_file(id, &sources.get(id).text, &mut diags);
            if f.blocks.is_empty() && f.unparsed.is_empty() && !diags.items.iter().any(|d| d.span.file == id) {
                diags.push(crate::diag::Diagnostic::new(
                    crate::diag::Code::EmptyFile,
                    crate::source::Span { file: id, lo: 0, hi: 0 },
                    "this file holds no domain, non-fluents block or instance",
                ).with_help("check the path; an RDDL file holds `domain`, `non-fluents` or `instance` blocks"));
            }
            f
        })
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
