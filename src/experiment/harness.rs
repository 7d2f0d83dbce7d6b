//! The one harness every experiment runs on: a folder whose `config.json`
//! says what is run before anything runs, a pool of worker threads that
//! runs independent jobs and reports progress, and the writers of the
//! results (CSV through the `csv` crate, JSON, SVG), each file written
//! whole through a temporary file and a rename.
//!
//! Invariant: a job's result does not depend on the pool's size or on the
//! order jobs are scheduled in (each job seeds its own generator); results
//! come back in the order of the jobs.

use crate::{io, ExperimentError, Progress};
use rayon::prelude::*;
use serde::Serialize;
use std::io::Write;
use std::path::{Path, PathBuf};

/// An experiment's folder and worker pool.
pub struct Harness<'p> {
    out: PathBuf,
    pool: rayon::ThreadPool,
    progress: &'p dyn Progress,
}

impl<'p> Harness<'p> {
    /// Creates `out` (and its parents) and writes `config` to
    /// `out/config.json`; jobs run on `jobs` threads.
    pub fn start(
        out: &Path,
        jobs: usize,
        config: &impl Serialize,
        progress: &'p dyn Progress,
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
        };
        h.write_json("config.json", config)?;
        Ok(h)
    }

    /// A file of the experiment's folder.
    pub fn path(&self, name: &str) -> PathBuf {
        self.out.join(name)
    }

    /// Runs `f` on every job, in parallel; the results in the jobs' order,
    /// or the first error (in that order). Progress counts finished jobs.
    pub fn run<J: Sync, R: Send>(
        &self,
        jobs: &[J],
        f: impl Fn(&J) -> Result<R, ExperimentError> + Sync,
    ) -> Result<Vec<R>, ExperimentError> {
        self.progress.start(jobs.len() as u64);
        let results: Vec<Result<R, ExperimentError>> = self.pool.install(|| {
            jobs.par_iter()
                .map(|j| {
                    let r = f(j);
                    self.progress.step();
                    r
                })
                .collect()
        });
        results.into_iter().collect()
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

    /// An SVG of lines with error bars ([`crate::plot::lines`]).
    pub fn plot(
        &self,
        name: &str,
        title: &str,
        x_desc: &str,
        y_desc: &str,
        series: &[crate::plot::Series],
        legend_left: bool,
    ) -> Result<(), ExperimentError> {
        let p = self.path(name);
        crate::plot::lines(&p, title, x_desc, y_desc, series, legend_left)
            .map_err(|e| ExperimentError::Plot(p.clone(), e.to_string()))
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
