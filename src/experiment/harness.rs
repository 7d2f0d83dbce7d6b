//! The one harness every experiment runs on: a folder whose `config.json`
//! says what is run before anything runs, a pool of worker threads that
//! runs independent jobs and reports progress, and the writers of the
//! results (CSV through the `csv` crate, JSON, SVG), each file written
//! whole through a temporary file and a rename.
//!
//! Each finished job's result is written at once to `runs/<key>.json`; a
//! harness started with `resume` reads those back instead of running their
//! jobs again (refusing a folder whose `config.json` says another
//! experiment), and [`interrupt`] (the command line calls it on Ctrl-C)
//! stops starting jobs, so what finished is kept and `--resume` continues.
//!
//! Invariant: a job's result does not depend on the pool's size or on the
//! order jobs are scheduled in (each job seeds its own generator); results
//! come back in the order of the jobs, the same whether they were run now
//! or read back.

use crate::{io, ExperimentError, Progress};
use rayon::prelude::*;
use serde::de::DeserializeOwned;
use serde::Serialize;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Asks every harness to start no more jobs (the jobs running finish and
/// are kept): the process-wide flag of [`relplan_task::interrupt`].
pub use relplan_task::interrupt::{interrupt, interrupted};

/// The folder of the finished jobs' results.
const RUNS: &str = "runs";

/// An experiment's folder and worker pool.
pub struct Harness<'p> {
    out: PathBuf,
    pool: rayon::ThreadPool,
    progress: &'p dyn Progress,
    resume: bool,
}

impl<'p> Harness<'p> {
    /// Creates `out` (and its parents) and writes `config` to
    /// `out/config.json`; jobs run on `jobs` threads. Results of an
    /// earlier start in `out/runs/` are removed, unless `resume`: then the
    /// experiment already in `out` continues, its `config.json` must say
    /// the same experiment (else an error names the first setting that
    /// differs), and the jobs whose results are in `out/runs/` are not run
    /// again.
    pub fn start(
        out: &Path,
        jobs: usize,
        config: &impl Serialize,
        progress: &'p dyn Progress,
        resume: bool,
    ) -> Result<Harness<'p>, ExperimentError> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(jobs.max(1))
            .build()
            .map_err(|e| ExperimentError::Run(e.to_string()))?;
        std::fs::create_dir_all(out).map_err(io(out))?;
        let h = Harness {
            out: out.to_path_buf(),
            pool,
            progress,
            resume,
        };
        let wanted = serde_json::to_value(config)
            .map_err(|e| ExperimentError::Run(format!("config.json: {e}")))?;
        let earlier = h.path("config.json");
        if resume && earlier.exists() {
            let text = std::fs::read_to_string(&earlier).map_err(io(&earlier))?;
            let had: serde_json::Value = serde_json::from_str(&text).map_err(|e| {
                ExperimentError::Input(format!("--resume: {}: {e}", earlier.display()))
            })?;
            if let Some(why) = config_difference(&had, &wanted) {
                return Err(ExperimentError::Input(format!(
                    "--resume: {} holds another experiment ({why}); give the same settings, or another -o",
                    out.display()
                )));
            }
        } else {
            let runs = h.path(RUNS);
            if runs.exists() {
                std::fs::remove_dir_all(&runs).map_err(io(&runs))?;
            }
        }
        h.write_json("config.json", config)?;
        let runs = h.path(RUNS);
        std::fs::create_dir_all(&runs).map_err(io(&runs))?;
        Ok(h)
    }

    /// A file of the experiment's folder.
    pub fn path(&self, name: &str) -> PathBuf {
        self.out.join(name)
    }

    /// Runs `f` on every job, in parallel; the results in the jobs' order,
    /// or the first error (in that order). Each result is written to
    /// `runs/<key>.json` as its job finishes; when resuming, a job whose
    /// file is there is read back instead of run. After [`interrupt`], jobs
    /// not yet started are not started, and the run ends with
    /// [`ExperimentError::Interrupted`] once those running have finished.
    /// Progress counts finished jobs (read-back ones at once).
    pub fn run<J: Sync, R: Send + Serialize + DeserializeOwned>(
        &self,
        jobs: &[J],
        key: impl Fn(&J) -> String + Sync,
        f: impl Fn(&J) -> Result<R, ExperimentError> + Sync,
    ) -> Result<Vec<R>, ExperimentError> {
        self.progress.start(jobs.len() as u64);
        let file = |j: &J| self.path(RUNS).join(format!("{}.json", key(j)));
        let results: Vec<Option<Result<R, ExperimentError>>> = self.pool.install(|| {
            jobs.par_iter()
                .map(|j| {
                    let path = file(j);
                    if self.resume {
                        if let Ok(text) = std::fs::read_to_string(&path) {
                            if let Ok(r) = serde_json::from_str::<R>(&text) {
                                self.progress.step();
                                return Some(Ok(r));
                            }
                        }
                    }
                    if interrupted() {
                        return None;
                    }
                    let r = f(j).and_then(|r| {
                        let text = serde_json::to_string(&r).map_err(|e| {
                            ExperimentError::Run(format!("{}: {e}", path.display()))
                        })?;
                        write_atomic(&path, text.as_bytes())?;
                        Ok(r)
                    });
                    self.progress.step();
                    Some(r)
                })
                .collect()
        });
        let finished = results.iter().filter(|r| matches!(r, Some(Ok(_)))).count();
        if results.iter().any(Option::is_none) {
            return Err(ExperimentError::Interrupted {
                kept: finished,
                total: jobs.len(),
                dir: self.path(RUNS),
            });
        }
        results
            .into_iter()
            .map(|r| r.expect("every job ran"))
            .collect()
    }

    /// Writes `bytes` to `name` whole, or not at all.
    pub fn write(&self, name: &str, bytes: &[u8]) -> Result<(), ExperimentError> {
        write_atomic(&self.path(name), bytes)
    }

    /// `value` as pretty JSON, with a final newline.
    pub fn write_json(&self, name: &str, value: &impl Serialize) -> Result<(), ExperimentError> {
        let text = serde_json::to_string_pretty(value)
            .map_err(|e| ExperimentError::Run(format!("{name}: {e}")))?;
        self.write(name, (text + "\n").as_bytes())
    }

    /// The rows as CSV, with a header from the row type's field names.
    pub fn write_csv<S: Serialize>(&self, name: &str, rows: &[S]) -> Result<(), ExperimentError> {
        let mut w = csv::WriterBuilder::new()
            .terminator(csv::Terminator::Any(b'\n'))
            .from_writer(Vec::new());
        for r in rows {
            w.serialize(r)
                .map_err(|e| ExperimentError::Run(format!("{name}: {e}")))?;
        }
        let mut bytes = w
            .into_inner()
            .map_err(|e| ExperimentError::Run(format!("{name}: {e}")))?;
        if rows.is_empty() {
            // No row, no header from serde: an empty file says as much.
            bytes.clear();
        }
        self.write(name, &bytes)
    }

    /// An SVG of panels of lines with error bars ([`crate::plot::lines`]).
    pub fn plot(
        &self,
        name: &str,
        title: &str,
        x: crate::plot::XAxis,
        panels: &[crate::plot::Panel],
    ) -> Result<(), ExperimentError> {
        let p = self.path(name);
        crate::plot::lines(&p, title, x, panels)
            .map_err(|e| ExperimentError::Plot(p.clone(), e.to_string()))
    }
}

/// The first setting in which two `config.json` documents differ, as
/// `name: was → now` (the version of relplan that wrote them is not a
/// setting).
fn config_difference(had: &serde_json::Value, now: &serde_json::Value) -> Option<String> {
    use serde_json::Value;
    match (had, now) {
        (Value::Object(a), Value::Object(b)) => {
            let mut keys: Vec<&String> = a.keys().chain(b.keys()).collect();
            keys.sort();
            keys.dedup();
            keys.into_iter()
                .filter(|k| k.as_str() != "relplan")
                .find_map(|k| match (a.get(k), b.get(k)) {
                    (Some(x), Some(y)) => config_difference(x, y).map(|d| {
                        if d.contains(':') {
                            format!("{k}.{d}")
                        } else {
                            format!("{k}: {d}")
                        }
                    }),
                    (x, y) => Some(format!(
                        "{k}: {} → {}",
                        x.map_or("(none)".into(), Value::to_string),
                        y.map_or("(none)".into(), Value::to_string)
                    )),
                })
        }
        (a, b) if a == b => None,
        (a, b) => Some(format!("{a} → {b}")),
    }
}

/// Writes `bytes` to `path` through a temporary file beside it and a
/// rename, so that a crash or Ctrl-C never leaves half a file.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), ExperimentError> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    // tempfile's error names its own temporary file, which the user never
    // asked for: say what is wrong with the folder instead.
    let mut tmp = tempfile::NamedTempFile::new_in(dir).map_err(|e| {
        let why = match e.kind() {
            std::io::ErrorKind::NotFound => format!("the folder {} does not exist", dir.display()),
            std::io::ErrorKind::PermissionDenied => {
                format!("permission denied in {}", dir.display())
            }
            kind => kind.to_string(),
        };
        io(path)(std::io::Error::new(e.kind(), why))
    })?;
    tmp.write_all(bytes)
        .and_then(|_| tmp.flush())
        .map_err(io(path))?;
    tmp.persist(path).map_err(|e| io(path)(e.error))?;
    Ok(())
}

/// How numbers are written in the CSV files: `#[serde(serialize_with =
/// "fixed4")]` and the like, so that a column keeps the digits it has
/// always had.
pub mod fmt {
    use serde::Serializer;

    pub fn fixed2<S: Serializer>(x: &f64, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(&format_args!("{x:.2}"))
    }
    pub fn fixed4<S: Serializer>(x: &f64, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(&format_args!("{x:.4}"))
    }
    pub fn fixed6<S: Serializer>(x: &f64, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(&format_args!("{x:.6}"))
    }
    /// Rust's own shortest form (`87`, `-6`, `0.5`), not the `87.0` serde
    /// would write.
    pub fn display<S: Serializer>(x: &f64, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(x)
    }
    /// `0` or `1`.
    pub fn bit<S: Serializer>(b: &bool, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_u8(*b as u8)
    }
}
