//! The results log: one JSON line per finished round. One writer thread
//! owns the file; a session hands it a round and waits for the ack, so a
//! round is on disk (written and flushed to the operating system, which
//! keeps it through a crash of the server) before the client hears of its
//! end. Unfinished rounds are not results and are never logged.

use serde::{Deserialize, Serialize};
use std::io::Write as _;
use std::path::Path;
use tokio::sync::{mpsc, oneshot};

/// Why a round ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Ended {
    /// Every turn of the horizon was played.
    Horizon,
    /// The instance's `terminate-when` held.
    Terminal,
    /// The session's time ran out during the round.
    Time,
    /// `--strict` and a bad action, or a simulation error in the model
    /// (mdpsim sessions: any bad or disabled action, as mdpsim ends them).
    Error,
    /// An mdpsim session's round reached the problem's goal.
    Goal,
    /// An mdpsim client ended the round with `<done/>`.
    Done,
}

impl std::fmt::Display for Ended {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Ended::Horizon => "horizon",
            Ended::Terminal => "terminal",
            Ended::Time => "time",
            Ended::Error => "error",
            Ended::Goal => "goal",
            Ended::Done => "done",
        })
    }
}

/// One line of the results log: a finished round.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct RoundRecord {
    pub instance: String,
    pub client: String,
    pub session: u64,
    pub seed: u64,
    /// 0-based.
    pub round: u64,
    pub reward: f64,
    pub turns: u64,
    pub time_used_ms: u64,
    /// Turns whose actions were replaced by noop (or, with --strict, that
    /// ended the round).
    pub errors: u64,
    pub ended: Ended,
    /// With the instance's optimum solved (`relplan serve --regret`): the
    /// sum over the round's turns of V*(s) − Q*(s, a), the expected loss of
    /// the actions taken against the optimal policy.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub regret: Option<f64>,
}

type Job = (RoundRecord, oneshot::Sender<std::io::Result<()>>);

/// The sending side of the log; cheap to clone, one per session.
#[derive(Clone)]
pub(crate) struct ResultsLog {
    /// `None` when the server keeps no log.
    jobs: Option<mpsc::UnboundedSender<Job>>,
}

impl ResultsLog {
    /// Opens (appending to) the log and starts its writer, which stops when
    /// the last handle is dropped. A file that cannot be opened is an error
    /// now, before the server listens.
    pub(crate) fn open(path: Option<&Path>) -> std::io::Result<ResultsLog> {
        let Some(path) = path else {
            return Ok(ResultsLog { jobs: None });
        };
        let mut file = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(path)?;
        let (tx, mut rx) = mpsc::unbounded_channel::<Job>();
        // A thread, not a task: the writes block, and the runtime's workers
        // are for sessions.
        std::thread::Builder::new()
            .name("results-log".into())
            .spawn(move || {
                while let Some((record, ack)) = rx.blocking_recv() {
                    let _ = ack.send(write_line(&mut file, &record));
                }
            })?;
        Ok(ResultsLog { jobs: Some(tx) })
    }

    /// Appends a round; returns once it is written and flushed.
    pub(crate) async fn append(&self, record: RoundRecord) -> std::io::Result<()> {
        let Some(jobs) = &self.jobs else {
            return Ok(());
        };
        let (ack, done) = oneshot::channel();
        jobs.send((record, ack))
            .map_err(|_| std::io::Error::other("the results log's writer has stopped"))?;
        done.await
            .map_err(|_| std::io::Error::other("the results log's writer has stopped"))?
    }
}

/// One record as one line, written in one call so that a crash leaves at
/// most a cut last line (which [`read_log`] counts and skips).
fn write_line(file: &mut std::fs::File, record: &RoundRecord) -> std::io::Result<()> {
    let mut line = serde_json::to_string(record).map_err(std::io::Error::other)?;
    line.push('\n');
    file.write_all(line.as_bytes())?;
    file.flush()
}

/// Reads a results log; lines that do not parse (a line cut by a crash)
/// are counted, not fatal.
pub fn read_log(path: &Path) -> std::io::Result<(Vec<RoundRecord>, usize)> {
    let text = std::fs::read_to_string(path)?;
    let mut out = Vec::new();
    let mut bad = 0;
    for line in text.lines().filter(|l| !l.trim().is_empty()) {
        match serde_json::from_str(line) {
            Ok(r) => out.push(r),
            Err(_) => bad += 1,
        }
    }
    Ok((out, bad))
}
