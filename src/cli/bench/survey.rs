//! `relplan bench survey`: what relplan makes of a whole collection of
//! RDDL files (the rddlrepository package, say): how many sets check, and
//! how many instances ground and simulate, each refusal with its
//! diagnostic codes. Every instance runs in a child process (`relplan
//! simulate`) under a time limit, so a slow or crashing instance is
//! recorded, not fatal.

use relplan_front::frontend;
use relplan_front::model::CheckOptions;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// What became of a set or an instance.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    /// The set has errors.
    Refused,
    /// Grounded and simulated for one round.
    Simulated,
    /// The simulate command reported an error.
    Failed,
    /// Over the time limit.
    Timeout,
    /// A panic or a signal.
    Crashed,
}

impl Status {
    pub fn name(self) -> &'static str {
        match self {
            Status::Refused => "refused",
            Status::Simulated => "simulated",
            Status::Failed => "failed",
            Status::Timeout => "timeout",
            Status::Crashed => "crashed",
        }
    }
}

/// One row of the survey: a set that did not check, or an instance.
#[derive(Debug, Serialize)]
pub struct SurveyRow {
    /// The set's folder, relative to the root it was found under.
    pub set: String,
    /// The instance (empty for a set that did not check).
    pub instance: String,
    pub status: Status,
    /// Diagnostic codes of a refused set, or the error of a failed one.
    pub detail: String,
    pub seconds: f64,
}

/// The totals the survey's summary reports.
#[derive(Debug, Default, Serialize)]
pub struct SurveySummary {
    pub sets: usize,
    pub sets_checked: usize,
    pub instances: usize,
    pub simulated: usize,
    pub failed: usize,
    pub timeouts: usize,
    pub crashed: usize,
    /// How many refused sets report each diagnostic code.
    pub refusals: BTreeMap<String, usize>,
}

/// Surveys every set under `roots`; each instance is simulated with
/// `policy` for one round by `exe` within `limit`.
pub fn survey(
    exe: &Path,
    roots: &[PathBuf],
    limit: Duration,
    on_row: &mut dyn FnMut(&SurveyRow),
) -> std::io::Result<(Vec<SurveyRow>, SurveySummary)> {
    let mut rows = Vec::new();
    let mut sum = SurveySummary::default();
    for root in roots {
        for set in frontend::collect_sets(std::slice::from_ref(root))? {
            sum.sets += 1;
            let folder = set[0].parent().unwrap_or(root);
            let name = folder
                .strip_prefix(root)
                .unwrap_or(folder)
                .display()
                .to_string();
            let t = Instant::now();
            let report = frontend::check_files(&set, &CheckOptions { warnings: false })?;
            if report.diags.has_errors() {
                let mut codes: Vec<String> = report
                    .diags
                    .items
                    .iter()
                    .filter(|d| d.is_error())
                    .map(|d| d.code.to_string())
                    .collect();
                codes.sort();
                codes.dedup();
                for c in &codes {
                    *sum.refusals.entry(c.clone()).or_default() += 1;
                }
                let row = SurveyRow {
                    set: name.clone(),
                    instance: String::new(),
                    status: Status::Refused,
                    detail: codes.join(" "),
                    seconds: t.elapsed().as_secs_f64(),
                };
                on_row(&row);
                rows.push(row);
                continue;
            }
            sum.sets_checked += 1;
            for inst in &report.model.instances {
                sum.instances += 1;
                let row = simulate_one(exe, &set, &name, &inst.name, limit)?;
                match row.status {
                    Status::Simulated => sum.simulated += 1,
                    Status::Timeout => sum.timeouts += 1,
                    Status::Crashed => sum.crashed += 1,
                    Status::Failed | Status::Refused => sum.failed += 1,
                }
                on_row(&row);
                rows.push(row);
            }
        }
    }
    Ok((rows, sum))
}

fn simulate_one(
    exe: &Path,
    set: &[PathBuf],
    name: &str,
    instance: &str,
    limit: Duration,
) -> std::io::Result<SurveyRow> {
    let t = Instant::now();
    let mut child = Command::new(exe)
        .arg("simulate")
        .args(set)
        .args([
            "--instance",
            instance,
            "--policy",
            "random",
            "--rounds",
            "1",
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()?;
    // Polled rather than waited on, so that the limit holds.
    let status = loop {
        if let Some(s) = child.try_wait()? {
            break Some(s);
        }
        if t.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            break None;
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    let mut err = String::new();
    if let Some(mut e) = child.stderr.take() {
        use std::io::Read;
        let _ = e.read_to_string(&mut err);
    }
    let last = err
        .lines()
        .rev()
        .find(|l| !l.trim().is_empty())
        .unwrap_or("")
        .trim()
        .to_string();
    let (status, detail) = match status {
        None => (Status::Timeout, format!("over {} s", limit.as_secs_f64())),
        Some(s) if s.success() => (Status::Simulated, String::new()),
        // A panic exits with 101; a signal (stack overflow, out of memory) has no code.
        Some(s) if s.code() == Some(101) || s.code().is_none() => (Status::Crashed, last),
        Some(_) => (Status::Failed, last),
    };
    Ok(SurveyRow {
        set: name.to_string(),
        instance: instance.to_string(),
        status,
        detail,
        seconds: t.elapsed().as_secs_f64(),
    })
}
