//! Loading a task for every command that runs one, for the server's
//! catalog and for the learners: every file named (a directory contributes
//! the files below it) forms one set; it is checked, one instance is
//! chosen, and that instance is grounded (a PPDDL problem through its RDDL
//! translation, checked by the RDDL front end).

use crate::ground::{self, GroundTask};
use relplan_front::diag;
use relplan_front::frontend::{self, SetReport};
use relplan_front::model::CheckOptions;
use std::path::PathBuf;

/// Why a task could not be loaded. Each message is ready to print, with the
/// input's diagnostics rendered into it.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum LoadError {
    /// What was asked for is not there: no files, no such instance, or
    /// several instances and none chosen.
    #[error("{0}")]
    Usage(String),
    /// A file or folder could not be read.
    #[error("{0}")]
    Io(String),
    /// The input has errors (syntax, names, types, values): all of them,
    /// rendered.
    #[error("{0}")]
    Input(String),
    /// A PPDDL problem that cannot be translated to RDDL, or whose
    /// translation does not check.
    #[error("{0}")]
    Translate(String),
    /// The instance checks but does not ground.
    #[error("{0}")]
    Ground(String),
    /// The grounded task cannot be written in the language asked for.
    #[error("{0}")]
    Convert(String),
}

impl LoadError {
    /// The message, as printed.
    pub fn message(&self) -> String {
        self.to_string()
    }
}

fn usage(message: String) -> LoadError {
    LoadError::Usage(message)
}

/// The files of all `paths`, as one set.
pub fn files(paths: &[PathBuf]) -> Result<Vec<PathBuf>, LoadError> {
    let sets = frontend::collect_sets(paths).map_err(|e| LoadError::Io(e.to_string()))?;
    let files: Vec<PathBuf> = sets.into_iter().flatten().collect();
    if files.is_empty() {
        return Err(usage("no RDDL or PPDDL files given".into()));
    }
    Ok(files)
}

/// The report's errors, rendered into one message ("cannot `verb`: N
/// error(s) in the input"), if it has any.
fn refuse_errors(report: &SetReport, verb: &str) -> Result<(), LoadError> {
    if !report.diags.has_errors() {
        return Ok(());
    }
    let mut msg = String::new();
    for d in report.diags.items.iter().filter(|d| d.is_error()) {
        msg.push_str(&diag::render(d, &report.sources, false));
        msg.push('\n');
    }
    msg.push_str(&format!(
        "cannot {verb}: {} error(s) in the input",
        report.diags.error_count()
    ));
    Err(LoadError::Input(msg))
}

/// Reads and checks the files as one set; errors are rendered into the
/// message ("cannot `verb`: N error(s) in the input").
fn checked(paths: &[PathBuf], verb: &str) -> Result<SetReport, LoadError> {
    let files = files(paths)?;
    let report = frontend::check_files(&files, &CheckOptions { warnings: false })
        .map_err(|e| LoadError::Io(e.to_string()))?;
    refuse_errors(&report, verb)?;
    Ok(report)
}

/// The names of the instances (RDDL instances, then PPDDL problems) among
/// the files, in the files' order.
pub fn instance_names(paths: &[PathBuf]) -> Result<Vec<String>, LoadError> {
    let report = checked(paths, "read")?;
    Ok(names_of(&report).into_iter().map(String::from).collect())
}

/// The report's RDDL instances, then its PPDDL problems.
fn names_of(report: &SetReport) -> Vec<&str> {
    let mut names: Vec<&str> = report
        .model
        .instances
        .iter()
        .map(|i| i.name.as_str())
        .collect();
    names.extend(
        report
            .ppddl
            .problems
            .iter()
            .map(|p| p.problem.name.name.as_str()),
    );
    names
}

/// Checks the files and grounds the named instance (or the only one).
pub fn load(paths: &[PathBuf], instance: Option<&str>) -> Result<GroundTask, LoadError> {
    load_with(paths, instance, &ground::GroundOptions::default())
}

/// [`load`] with grounding options.
pub fn load_with(
    paths: &[PathBuf],
    instance: Option<&str>,
    opts: &ground::GroundOptions,
) -> Result<GroundTask, LoadError> {
    let report = checked(paths, "ground")?;
    let names = names_of(&report);
    let n_rddl = report.model.instances.len();
    let index = match instance {
        Some(n) => names.iter().position(|x| *x == n).ok_or_else(|| {
            let hint = diag::suggest(n, names.iter().copied())
                .map(|s| format!("did you mean `{s}`? "))
                .unwrap_or_default();
            let mut sorted = names.clone();
            sorted.sort_by(|a, b| natural_order(a, b));
            usage(format!(
                "no instance `{n}` in the files; {hint}they have: {}",
                sorted.join(", ")
            ))
        })?,
        None => match names.len() {
            0 => return Err(usage("the files have no instance".into())),
            1 => 0,
            _ => {
                return Err(usage(format!(
                    "the files have {} instances; choose one with --instance: {}",
                    names.len(),
                    names.join(", ")
                )))
            }
        },
    };
    if index >= n_rddl {
        let m = &report.ppddl.problems[index - n_rddl];
        let (_, rddl) = ppddl_to_rddl(m, &Default::default(), &report.sources)?;
        return ground_report_with(&rddl, 0, opts);
    }
    ground_report_with(&report, index, opts)
}

/// Translates a checked PPDDL problem to RDDL and checks the result with
/// the RDDL front end: the translation's text and its checked report.
pub fn ppddl_to_rddl(
    m: &relplan_front::ppddl::check::ProblemModel,
    opts: &relplan_front::ppddl::to_rddl::Options,
    sources: &relplan_front::source::SourceMap,
) -> Result<(relplan_front::ppddl::to_rddl::Translation, SetReport), LoadError> {
    let tr = relplan_front::ppddl::to_rddl::translate(m, opts).map_err(|e| {
        let f = sources.get(e.span.file);
        let (line, col) = f.line_col(e.span.lo as usize);
        LoadError::Translate(format!(
            "{}:{line}:{col}: error: cannot translate problem `{}` to RDDL: {}\n  help: {}",
            f.name, m.problem.name.name, e.message, e.help
        ))
    })?;
    let name = format!("{}.rddl (translated from PPDDL)", tr.instance_name);
    let text = tr.text();
    let rddl = frontend::check_texts(&[(&name, &text)], &CheckOptions { warnings: true });
    if rddl.diags.has_errors() {
        let mut msg = String::new();
        for d in rddl.diags.items.iter().filter(|d| d.is_error()) {
            msg.push_str(&diag::render(d, &rddl.sources, false));
            msg.push('\n');
        }
        msg.push_str("internal error: the RDDL translation of this PPDDL problem does not check; please report it");
        return Err(LoadError::Translate(msg));
    }
    Ok((tr, rddl))
}

fn ground_report(report: &SetReport, index: usize) -> Result<GroundTask, LoadError> {
    ground_report_with(report, index, &ground::GroundOptions::default())
}

fn ground_report_with(
    report: &SetReport,
    index: usize,
    opts: &ground::GroundOptions,
) -> Result<GroundTask, LoadError> {
    let t = std::time::Instant::now();
    let task = ground::ground_with(&report.model, index, opts).map_err(|ds| {
        let mut msg = String::new();
        for d in &ds {
            msg.push_str(&diag::render(d, &report.sources, false));
            msg.push('\n');
        }
        msg.push_str("cannot ground this instance");
        LoadError::Ground(msg)
    })?;
    tracing::debug!(instance = %task.instance, state = task.state.len(), actions = task.actions.len(), elapsed = ?t.elapsed(), "grounding ...finished");
    Ok(task)
}

/// The files `relplan convert --to rddl` writes: for every PPDDL problem
/// of the set (or the one named), an RDDL domain file `<domain>.rddl` and
/// an instance file `<problem>.rddl` (non-fluents and instance), each
/// checked by the RDDL front end. Problems whose copies of a domain differ
/// get domains of their own, named `<domain>__<problem>`.
pub fn convert_to_rddl(
    paths: &[PathBuf],
    instance: Option<&str>,
    opts: &relplan_front::ppddl::to_rddl::Options,
) -> Result<Vec<(String, String)>, LoadError> {
    let report = checked(paths, "convert")?;
    let problems: Vec<_> = report
        .ppddl
        .problems
        .iter()
        .filter(|p| instance.is_none_or(|n| p.problem.name.name == n))
        .collect();
    if problems.is_empty() {
        let names: Vec<&str> = report
            .ppddl
            .problems
            .iter()
            .map(|p| p.problem.name.name.as_str())
            .collect();
        return Err(usage(match instance {
            Some(n) => format!(
                "no PPDDL problem `{n}` in the files; they have: {}",
                names.join(", ")
            ),
            None => "the files have no PPDDL problem".into(),
        }));
    }
    let mut out: Vec<(String, String)> = Vec::new();
    let mut domains: std::collections::HashMap<String, String> = std::collections::HashMap::new();
    for m in problems {
        let (mut tr, _) = ppddl_to_rddl(m, opts, &report.sources)?;
        if let Some(prev) = domains.get(&tr.domain_name) {
            if *prev != tr.domain_text {
                let mut o = opts.clone();
                o.domain_name = Some(format!("{}__{}", tr.domain_name, m.problem.name.name));
                tr = ppddl_to_rddl(m, &o, &report.sources)?.0;
            }
        }
        if !domains.contains_key(&tr.domain_name) {
            domains.insert(tr.domain_name.clone(), tr.domain_text.clone());
            out.push((format!("{}.rddl", tr.domain_name), tr.domain_text.clone()));
        }
        out.push((
            format!("{}.rddl", tr.instance_name),
            tr.instance_text.clone(),
        ));
    }
    Ok(out)
}

/// The file `relplan convert --to ppddl` writes for the RDDL instance of
/// the set: `<instance>.ppddl`, grounded (see [`crate::to_ppddl`]).
pub fn convert_to_ppddl(
    paths: &[PathBuf],
    instance: Option<&str>,
) -> Result<Vec<(String, String)>, LoadError> {
    let task = load(paths, instance)?;
    let text = crate::to_ppddl::translate(&task).map_err(|e| {
        LoadError::Convert(format!(
            "error: cannot convert instance `{}` to PPDDL: {e}",
            task.instance
        ))
    })?;
    Ok(vec![(format!("{}.ppddl", task.instance), text)])
}

/// One instance of a set, grounded, with the text it is written in (the
/// server sends that text in session-init).
pub struct SetInstance {
    /// The text of the domain's file; a PPDDL problem's is its RDDL
    /// translation's domain.
    pub domain_text: String,
    /// The text of the non-fluents' file (when it is not the instance's),
    /// then the instance's file.
    pub instance_text: String,
    pub task: GroundTask,
    /// A PPDDL problem's own PPDDL: the mdpsim protocol and rddlsim's
    /// `<input-language>pddl` speak it. `None` for RDDL instances.
    pub ppddl: Option<PpddlOrigin>,
}

/// How a PPDDL problem served through its RDDL translation is written in
/// PPDDL.
#[derive(Clone, Debug)]
pub struct PpddlOrigin {
    /// The domain's and the problem's `(define …)` as written.
    pub text: String,
    /// RDDL fluent name → the PPDDL predicate or function it translates.
    pub predicates: std::collections::HashMap<String, String>,
    /// RDDL action fluent name → PPDDL action name.
    pub actions: std::collections::HashMap<String, String>,
    /// The translation's own state fluent that marks the goal reached.
    pub goal_fluent: Option<String>,
}

/// Every instance of the files as one set, RDDL instances then PPDDL
/// problems (through their RDDL translation), each grounded or with the
/// reason it is not. A set with errors is refused as a whole.
pub fn every_instance(
    paths: &[PathBuf],
) -> Result<Vec<(String, Result<SetInstance, LoadError>)>, LoadError> {
    let report = checked(paths, "serve")?;
    let file_text = |span: relplan_front::source::Span| report.sources.get(span.file).text.clone();
    let mut out = Vec::new();
    for (i, inst) in report.model.instances.iter().enumerate() {
        let loaded = ground_report(&report, i).map(|task| {
            let domain_text = inst
                .domain
                .map(|d| file_text(report.model.domains[d].ast.span))
                .unwrap_or_default();
            let inst_file = inst.ast.span.file;
            let mut instance_text = String::new();
            if let Some(nf) = inst.non_fluents {
                let nf_file = report.model.non_fluents[nf].ast.span.file;
                if nf_file != inst_file {
                    instance_text.push_str(&report.sources.get(nf_file).text);
                    instance_text.push_str("\n\n");
                }
            }
            instance_text.push_str(&report.sources.get(inst_file).text);
            SetInstance {
                domain_text,
                instance_text,
                task,
                ppddl: None,
            }
        });
        out.push((inst.name.clone(), loaded));
    }
    for m in &report.ppddl.problems {
        let loaded =
            ppddl_to_rddl(m, &Default::default(), &report.sources).and_then(|(tr, rddl)| {
                let written = |span: relplan_front::source::Span| {
                    let text = &report.sources.get(span.file).text;
                    text.get(span.lo as usize..span.hi as usize)
                        .unwrap_or(text)
                        .to_string()
                };
                let invert = |m: &std::collections::HashMap<String, String>| {
                    m.iter().map(|(p, r)| (r.clone(), p.clone())).collect()
                };
                Ok(SetInstance {
                    task: ground_report(&rddl, 0)?,
                    ppddl: Some(PpddlOrigin {
                        text: format!(
                            "{}\n\n{}\n",
                            written(m.domain.span),
                            written(m.problem.span)
                        ),
                        predicates: invert(&tr.predicates),
                        actions: invert(&tr.actions),
                        goal_fluent: tr.goal_fluent.clone(),
                    }),
                    domain_text: tr.domain_text,
                    instance_text: tr.instance_text,
                })
            });
        out.push((m.problem.name.name.clone(), loaded));
    }
    Ok(out)
}

/// Checks RDDL texts given directly (name, text) as one set and grounds
/// the named instance: for commands that generate instances on the fly.
pub fn load_texts(texts: &[(&str, &str)], instance: &str) -> Result<GroundTask, LoadError> {
    let report = frontend::check_texts(texts, &CheckOptions { warnings: false });
    refuse_errors(&report, "ground")?;
    let index = report
        .model
        .instances
        .iter()
        .position(|i| i.name == instance)
        .ok_or_else(|| usage(format!("no instance `{instance}` in the texts")))?;
    ground_report(&report, index)
}

/// The files `relplan convert` writes, as (file name, text): PPDDL
/// problems to RDDL ([`convert_to_rddl`]), NDR rule files to a PPDDL domain
/// each, or the RDDL instance to PPDDL ([`convert_to_ppddl`]).
pub fn convert(
    paths: &[PathBuf],
    to: relplan_front::Language,
    instance: Option<&str>,
    opts: &relplan_front::ppddl::to_rddl::Options,
) -> Result<Vec<(String, String)>, LoadError> {
    use relplan_front::{ndr, Language};
    match to {
        Language::Rddl => convert_to_rddl(paths, instance, opts),
        Language::Ppddl if !paths.is_empty() && paths.iter().all(|f| ndr::is_ndr(f)) => {
            let mut out = Vec::new();
            for f in paths {
                let rules = ndr::read_checked(f).map_err(|e| LoadError::Input(e.to_string()))?;
                let stem = f
                    .file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_else(|| "rules".into());
                let text = ndr::to_ppddl::to_ppddl(&rules, &stem).map_err(|e| {
                    LoadError::Convert(format!("error: cannot write {} as PPDDL: {e}", f.display()))
                })?;
                out.push((format!("{stem}.pddl"), text));
            }
            Ok(out)
        }
        Language::Ppddl => convert_to_ppddl(paths, instance),
    }
}

/// Names in natural order: runs of digits compare as numbers, so that
/// `__2` comes before `__10`.
pub fn natural_order(a: &str, b: &str) -> std::cmp::Ordering {
    fn chunks(s: &str) -> Vec<(bool, &str)> {
        let mut out = Vec::new();
        let mut start = 0;
        let bytes = s.as_bytes();
        for i in 1..=bytes.len() {
            if i == bytes.len() || bytes[i].is_ascii_digit() != bytes[start].is_ascii_digit() {
                out.push((bytes[start].is_ascii_digit(), &s[start..i]));
                start = i;
            }
        }
        out
    }
    let (ca, cb) = (chunks(a), chunks(b));
    for ((da, xa), (db, xb)) in ca.iter().zip(&cb) {
        let o = if *da && *db {
            let (ta, tb) = (xa.trim_start_matches('0'), xb.trim_start_matches('0'));
            ta.len().cmp(&tb.len()).then_with(|| ta.cmp(tb))
        } else {
            xa.cmp(xb)
        };
        if o != std::cmp::Ordering::Equal {
            return o;
        }
    }
    ca.len().cmp(&cb.len()).then_with(|| a.cmp(b))
}
