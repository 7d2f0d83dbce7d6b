//! The competition server: rddlsim's Server, byte-compatible on the wire,
//! built to stay up. Each connection is one session on its own tokio task;
//! a session's faults (bad actions, malformed or oversized messages, a
//! stalled or vanished peer) stay inside it. Every finished round is
//! appended to a JSON-lines log and flushed before the next round begins.

use relplan_protocol::task::{self as ptask, Names};
use relplan_protocol::{ClientMessage, DecodeError, Frame, Framer, ServerMessage};
use relplan_task::ground::GroundTask;
use relplan_task::sim::{rng, SimRng, Simulator};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::io::Write as _;
use std::net::{IpAddr, Ipv4Addr, SocketAddr};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;
// Tokio's clock, so that tests can pause and advance it.
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::{TcpListener, TcpStream};
use tokio::time::Instant;

/// How the server runs.
#[derive(Clone, Debug)]
pub struct Config {
    pub bind: IpAddr,
    pub port: u16,
    pub rounds: u64,
    /// Session `k` (0-based, in order of arrival) simulates with seed
    /// `seed + k`, as rddlsim seeds its sessions.
    pub seed: u64,
    /// The session time limit in milliseconds, counted from the accept.
    pub time_limit_ms: u64,
    pub log: Option<PathBuf>,
    pub max_connections: usize,
    /// A message that has started must be finished within this.
    pub message_timeout: Duration,
    /// Waiting for a message to start: at most the session's time left plus this.
    pub idle_grace: Duration,
    pub max_message: usize,
    /// rddlsim's behaviour: a bad action or a violated constraint ends the
    /// round (instead of noop for the turn).
    pub strict: bool,
}

impl Default for Config {
    fn default() -> Config {
        Config {
            bind: IpAddr::V4(Ipv4Addr::LOCALHOST),
            port: 2323,
            rounds: 30,
            seed: 0,
            time_limit_ms: 1_080_000,
            log: None,
            max_connections: 512,
            message_timeout: Duration::from_secs(10),
            idle_grace: Duration::from_secs(10),
            max_message: relplan_protocol::DEFAULT_MAX_MESSAGE,
            strict: false,
        }
    }
}

/// An instance the server can serve: its grounded task and the text sent
/// in session-init.
pub struct Entry {
    pub task: GroundTask,
    pub task_b64: String,
    /// The instance's exact optimum, when [`Catalog::solve_optima`] found
    /// it: every round's regret is then logged.
    pub optimum: Option<relplan_plan::vi::Optimum>,
}

/// Why an instance's optimum was not solved.
#[derive(Debug, thiserror::Error)]
pub enum OptimumError {
    #[error("no such instance on this server")]
    NoSuchInstance,
    #[error("the instance is being served")]
    Serving,
    #[error("{0}")]
    Plan(#[from] relplan_plan::PlanError),
}

/// The instances of a directory, by name.
#[derive(Default)]
pub struct Catalog {
    pub instances: BTreeMap<String, Arc<Entry>>,
}

impl Catalog {
    /// Loads every RDDL and PPDDL file under `dir` (each folder a set of its
    /// own, as `rddl-check` forms sets) and grounds every instance, PPDDL
    /// problems through their RDDL translation. Problems are returned as
    /// messages; instances that ground are served regardless.
    pub fn load(dir: &Path) -> std::io::Result<(Catalog, Vec<String>)> {
        let sets = relplan_front::frontend::collect_sets(&[dir.to_path_buf()])?;
        let mut cat = Catalog::default();
        let mut problems = Vec::new();
        for files in sets {
            let report = relplan_front::frontend::check_files(
                &files,
                &relplan_front::model::CheckOptions { warnings: false },
            )?;
            if report.diags.has_errors() {
                problems.push(format!(
                    "{}: {} error(s); run rddl-check on it",
                    files
                        .first()
                        .and_then(|f| f.parent())
                        .unwrap_or(dir)
                        .display(),
                    report.diags.error_count()
                ));
                continue;
            }
            for (i, inst) in report.model.instances.iter().enumerate() {
                let task = match relplan_task::ground::ground(&report.model, i) {
                    Ok(t) => t,
                    Err(_) => {
                        problems.push(format!("{}: does not ground", inst.name));
                        continue;
                    }
                };
                let text =
                    |span: relplan_front::source::Span| report.sources.get(span.file).text.clone();
                let domain = inst
                    .domain
                    .map(|d| text(report.model.domains[d].ast.span))
                    .unwrap_or_default();
                let inst_file = inst.ast.span.file;
                let mut instance = String::new();
                if let Some(nf) = inst.non_fluents {
                    let nf_file = report.model.non_fluents[nf].ast.span.file;
                    if nf_file != inst_file {
                        instance.push_str(&report.sources.get(nf_file).text);
                        instance.push_str("\n\n");
                    }
                }
                instance.push_str(&report.sources.get(inst_file).text);
                let entry = Entry {
                    task_b64: ptask::encode_task(&domain, &instance),
                    task,
                    optimum: None,
                };
                cat.instances.insert(inst.name.clone(), Arc::new(entry));
            }
            // PPDDL problems are served through their RDDL translation (the
            // task description sent to clients is that RDDL).
            for m in &report.ppddl.problems {
                let name = m.problem.name.name.clone();
                let opts = relplan_front::ppddl::to_rddl::Options::default();
                let (tr, rddl) = match relplan_task::load::ppddl_to_rddl(m, &opts, &report.sources)
                {
                    Ok(x) => x,
                    Err(e) => {
                        problems.push(format!("{name}: {}", e.message()));
                        continue;
                    }
                };
                let Ok(task) = relplan_task::ground::ground(&rddl.model, 0) else {
                    problems.push(format!("{name}: its RDDL translation does not ground"));
                    continue;
                };
                if cat.instances.contains_key(&tr.instance_name) {
                    problems.push(format!(
                        "{}: two instances of this name; the first is served",
                        tr.instance_name
                    ));
                    continue;
                }
                let entry = Entry {
                    task_b64: ptask::encode_task(&tr.domain_text, &tr.instance_text),
                    task,
                    optimum: None,
                };
                cat.instances
                    .insert(tr.instance_name.clone(), Arc::new(entry));
            }
        }
        Ok((cat, problems))
    }

    /// Solves the instances named in `only` (every instance when it is
    /// empty) that value iteration can enumerate within `limits`, so that
    /// the server logs each round's regret against the optimum: the sum
    /// over the turns of V*(s) − Q*(s, a) for the actions the client sent
    /// (noop where they were refused). Returns, per instance tried, whether
    /// it was solved or why not. Call before serving.
    pub fn solve_optima(
        &mut self,
        only: &[String],
        limits: &relplan_plan::vi::Limits,
    ) -> Vec<(String, Result<(), OptimumError>)> {
        let mut out = Vec::new();
        for name in only {
            if !self.instances.contains_key(name) {
                out.push((name.clone(), Err(OptimumError::NoSuchInstance)));
            }
        }
        for (name, entry) in self.instances.iter_mut() {
            if !only.is_empty() && !only.contains(name) {
                continue;
            }
            let Some(e) = Arc::get_mut(entry) else {
                out.push((name.clone(), Err(OptimumError::Serving)));
                continue;
            };
            // Value iteration refuses a task without a finite horizon.
            match relplan_plan::ValueIteration::solve(&e.task, limits) {
                Ok(vi) => {
                    e.optimum = Some(vi.into_optimum());
                    out.push((name.clone(), Ok(())));
                }
                Err(err) => out.push((name.clone(), Err(OptimumError::Plan(err)))),
            }
        }
        out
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
    /// horizon, terminal, time, error or disconnect.
    pub ended: String,
    /// With the instance's optimum solved (`relplan serve --regret`): the
    /// sum over the round's turns of V*(s) − Q*(s, a), the expected loss of
    /// the actions taken against the optimal policy.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub regret: Option<f64>,
}

/// The JSON-lines results log: one line per finished round, flushed at once.
pub struct ResultsLog {
    file: Option<Mutex<std::fs::File>>,
}

impl ResultsLog {
    pub fn open(path: Option<&Path>) -> std::io::Result<ResultsLog> {
        let file = match path {
            Some(p) => Some(Mutex::new(
                std::fs::OpenOptions::new()
                    .create(true)
                    .append(true)
                    .open(p)?,
            )),
            None => None,
        };
        Ok(ResultsLog { file })
    }

    pub fn append(&self, r: &RoundRecord) -> std::io::Result<()> {
        if let Some(f) = &self.file {
            let mut line = serde_json::to_string(r).map_err(std::io::Error::other)?;
            line.push('\n');
            let mut f = f.lock().unwrap_or_else(|e| e.into_inner());
            f.write_all(line.as_bytes())?;
            f.flush()?;
        }
        Ok(())
    }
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

/// Shared by all sessions.
struct Shared {
    cfg: Config,
    catalog: Catalog,
    log: ResultsLog,
    sessions: AtomicU64,
    slots: Arc<tokio::sync::Semaphore>,
}

/// A server that is listening.
pub struct Running {
    pub addr: SocketAddr,
    shutdown: Option<tokio::sync::oneshot::Sender<()>>,
    handle: tokio::task::JoinHandle<()>,
}

impl Running {
    /// Stops accepting, lets running sessions finish for up to `grace`, and
    /// returns.
    pub async fn shutdown(mut self, grace: Duration) {
        if let Some(s) = self.shutdown.take() {
            let _ = s.send(());
        }
        let _ = tokio::time::timeout(grace + Duration::from_secs(1), &mut self.handle).await;
        self.handle.abort();
    }

    /// Waits until the server stops (it stops only when shut down).
    pub async fn wait(self) {
        let _ = self.handle.await;
    }
}

/// Binds and starts serving; returns at once with the address bound.
pub async fn start(cfg: Config, catalog: Catalog) -> std::io::Result<Running> {
    start_with_grace(cfg, catalog, Duration::from_secs(5)).await
}

pub async fn start_with_grace(
    cfg: Config,
    catalog: Catalog,
    grace: Duration,
) -> std::io::Result<Running> {
    let log = ResultsLog::open(cfg.log.as_deref())?;
    let listener = TcpListener::bind((cfg.bind, cfg.port)).await?;
    let addr = listener.local_addr()?;
    let shared = Arc::new(Shared {
        slots: Arc::new(tokio::sync::Semaphore::new(cfg.max_connections)),
        cfg,
        catalog,
        log,
        sessions: AtomicU64::new(0),
    });
    let (tx, mut rx) = tokio::sync::oneshot::channel::<()>();
    let handle = tokio::spawn(async move {
        let mut tasks = tokio::task::JoinSet::new();
        loop {
            tokio::select! {
                _ = &mut rx => break,
                acc = listener.accept() => {
                    let Ok((stream, peer)) = acc else { continue };
                    let _ = stream.set_nodelay(true);
                    let shared = shared.clone();
                    match shared.slots.clone().try_acquire_owned() {
                        Ok(permit) => {
                            tasks.spawn(async move {
                                let _permit = permit;
                                if let Err(e) = session(stream, &shared).await {
                                    tracing::info!(%peer, "session ended: {e}");
                                }
                            });
                        }
                        Err(_) => {
                            tracing::warn!(%peer, "connection refused: the server is full");
                            tasks.spawn(async move {
                                let mut s = stream;
                                let msg = ServerMessage::Error { message: "the server is full; try again later".into() };
                                let _ = tokio::time::timeout(Duration::from_secs(1), s.write_all(&msg.encode())).await;
                            });
                        }
                    }
                }
                Some(_) = tasks.join_next(), if !tasks.is_empty() => {}
            }
        }
        // Graceful: running sessions get a grace period, then are dropped.
        let _ =
            tokio::time::timeout(grace, async { while tasks.join_next().await.is_some() {} }).await;
        tasks.abort_all();
    });
    Ok(Running {
        addr,
        shutdown: Some(tx),
        handle,
    })
}

/// One connection's reading and writing.
struct Conn {
    stream: TcpStream,
    /// The client sent `<no-header/>`: messages go without declaration and NUL.
    no_header: bool,
    framer: Framer,
    ready: std::collections::VecDeque<Frame>,
    buf: Vec<u8>,
}

/// What waiting for a message gave.
enum Read {
    Msg(ClientMessage),
    /// Not a message the protocol knows (reason for the log).
    Bad(String),
    Closed,
    TimedOut,
}

impl Conn {
    async fn send(&mut self, m: &ServerMessage) -> std::io::Result<()> {
        let bytes = if self.no_header {
            m.encode_without_header()
        } else {
            m.encode()
        };
        self.stream.write_all(&bytes).await
    }

    /// Waits for the next message until `idle` passes (for a message to
    /// start) or, once one has started, `partial` more.
    async fn read(&mut self, idle: Duration, partial: Duration) -> Read {
        let start = tokio::time::Instant::now();
        let mut partial_since: Option<tokio::time::Instant> = None;
        loop {
            if let Some(f) = self.ready.pop_front() {
                return match f {
                    Frame::Message(bytes) => match ClientMessage::decode(&bytes) {
                        Ok(m) => Read::Msg(m),
                        Err(e) => Read::Bad(e.to_string()),
                    },
                    Frame::TooLarge { bytes } => Read::Bad(format!(
                        "a message of {bytes} bytes is over the limit; refused"
                    )),
                };
            }
            if self.framer.pending() && partial_since.is_none() {
                partial_since = Some(tokio::time::Instant::now());
            }
            let deadline = match partial_since {
                Some(p) => p + partial,
                None => start + idle,
            };
            let n = match tokio::time::timeout_at(deadline, self.stream.read(&mut self.buf)).await {
                Err(_) => return Read::TimedOut,
                Ok(Err(_)) | Ok(Ok(0)) => return Read::Closed,
                Ok(Ok(n)) => n,
            };
            let frames = self.framer.push(&self.buf[..n]);
            if !frames.is_empty() {
                partial_since = None;
            }
            self.ready.extend(frames);
        }
    }
}

#[derive(Debug)]
enum End {
    Closed,
    TimedOut,
    Protocol(String),
    Io(std::io::Error),
}

impl std::fmt::Display for End {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            End::Closed => write!(f, "the client disconnected"),
            End::TimedOut => write!(f, "the client sent nothing in time"),
            End::Protocol(m) => write!(f, "{m}"),
            End::Io(e) => write!(f, "{e}"),
        }
    }
}

impl From<std::io::Error> for End {
    fn from(e: std::io::Error) -> End {
        End::Io(e)
    }
}

async fn session(stream: TcpStream, sh: &Shared) -> Result<(), End> {
    let accepted = Instant::now();
    let cfg = &sh.cfg;
    let mut c = Conn {
        stream,
        no_header: false,
        framer: Framer::new(cfg.max_message),
        ready: Default::default(),
        buf: vec![0; 64 * 1024],
    };
    let allowed = cfg.time_limit_ms as f64;
    let time_left = || allowed - accepted.elapsed().as_millis() as f64;
    let idle = |left: f64| Duration::from_millis(left.max(0.0) as u64) + cfg.idle_grace;
    // The session request.
    let (problem, client) = match c.read(idle(time_left()), cfg.message_timeout).await {
        Read::Msg(ClientMessage::SessionRequest {
            problem,
            client,
            no_header,
            ..
        }) => {
            // rddlsim makes this switch global to the server (every session
            // then goes without headers); here it is the session's own.
            c.no_header = no_header;
            (problem, client)
        }
        Read::Msg(other) => {
            let msg = format!("expected a session-request, got {other:?}");
            c.send(&ServerMessage::Error {
                message: msg.clone(),
            })
            .await?;
            return Err(End::Protocol(msg));
        }
        Read::Bad(why) => {
            c.send(&ServerMessage::Error {
                message: why.clone(),
            })
            .await?;
            return Err(End::Protocol(why));
        }
        Read::Closed => return Err(End::Closed),
        Read::TimedOut => return Err(End::TimedOut),
    };
    let Some(entry) = sh.catalog.instances.get(&problem).cloned() else {
        let names: Vec<&str> = sh.catalog.instances.keys().map(String::as_str).collect();
        let msg = format!(
            "no instance `{problem}` on this server; it has: {}",
            names.join(", ")
        );
        c.send(&ServerMessage::Error {
            message: msg.clone(),
        })
        .await?;
        return Err(End::Protocol(msg));
    };
    let index = sh.sessions.fetch_add(1, Ordering::SeqCst);
    let session_id = index + 1;
    let seed = cfg.seed.wrapping_add(index);
    tracing::info!(session_id, %problem, %client, seed, "session starts");
    c.send(&ServerMessage::SessionInit {
        task: entry.task_b64.clone(),
        session_id,
        num_rounds: cfg.rounds,
        time_allowed: allowed,
    })
    .await?;
    let task = &entry.task;
    let names = Names::new(task);
    let mut sim = Simulator::new(task);
    // Valuing the actions must not touch the round's simulator.
    let mut judge = entry.optimum.as_ref().map(|o| (o, Simulator::new(task)));
    let mut r: SimRng = rng(seed);
    let pomdp = !task.observs.is_empty();
    let horizon = task
        .horizon
        .unwrap_or(relplan_task::sim::run::UNBOUNDED_ROUND_CAP);
    let mut total = 0.0;
    let mut rounds_used = 0u64;
    let mut out_of_time = false;
    let mut state = task.init.clone();
    let mut actions = task.noop();
    let noop = task.noop();
    for round in 0..cfg.rounds {
        // Wait for the round request; anything else is logged and skipped.
        loop {
            match c.read(idle(time_left()), cfg.message_timeout).await {
                Read::Msg(ClientMessage::RoundRequest { .. }) => break,
                Read::Msg(ClientMessage::ResourceRequest) => {
                    c.send(&resources(time_left())).await?;
                }
                Read::Msg(other) => {
                    tracing::warn!(
                        session_id,
                        "expected a round-request, got {other:?}; ignored"
                    )
                }
                Read::Bad(why) => tracing::warn!(session_id, "bad message ignored: {why}"),
                Read::Closed => return Err(End::Closed),
                Read::TimedOut => return Err(End::TimedOut),
            }
        }
        let round_start = Instant::now();
        c.send(&ServerMessage::RoundInit {
            round_num: round + 1,
            round_left: cfg.rounds - round - 1,
            time_left: time_left().floor(),
        })
        .await?;
        state.copy_from_slice(&task.init);
        let (mut acc, mut disc) = (0.0, 1.0);
        let mut last_reward = 0.0;
        let mut turns = 0u64;
        let mut errors = 0u64;
        let mut regret = judge.as_ref().map(|_| 0.0);
        let mut ended = "horizon";
        for turn in 0..horizon {
            if let Some(t) = &task.terminate_when {
                if sim.evaluate(&t.ops, &state) != 0.0 {
                    ended = "terminal";
                    break;
                }
            }
            let observed = if pomdp {
                (turn > 0).then(|| ptask::observ_fluents(task, &sim.observ))
            } else {
                Some(ptask::state_fluents(task, &state))
            };
            c.send(&ServerMessage::Turn {
                turn_num: turn + 1,
                time_left: time_left().floor(),
                immediate_reward: last_reward,
                observed,
            })
            .await?;
            // The actions for this turn.
            actions.copy_from_slice(&noop);
            let mut fault: Option<String> = None;
            loop {
                match c.read(idle(time_left()), cfg.message_timeout).await {
                    Read::Msg(ClientMessage::Actions(sent)) => {
                        let errs = names.read_actions(task, &sent, &mut actions);
                        if !errs.is_empty() {
                            fault = Some(
                                errs.iter()
                                    .map(|e| e.to_string())
                                    .collect::<Vec<_>>()
                                    .join("; "),
                            );
                        }
                        break;
                    }
                    Read::Msg(ClientMessage::ResourceRequest) => {
                        c.send(&resources(time_left())).await?;
                    }
                    Read::Msg(other) => {
                        fault = Some(format!("expected actions, got {other:?}"));
                        break;
                    }
                    Read::Bad(why) => {
                        fault = Some(why);
                        break;
                    }
                    // An unfinished round is not a result: nothing is logged.
                    Read::Closed => return Err(End::Closed),
                    Read::TimedOut => return Err(End::TimedOut),
                }
            }
            if fault.is_none() {
                if let Err(v) = sim.check_actions(&state, &actions) {
                    fault = Some(v.to_string());
                }
            }
            if let Some(p) = &fault {
                errors += 1;
                tracing::warn!(
                    session_id,
                    round,
                    turn = turn + 1,
                    "{p}; {}",
                    if cfg.strict {
                        "the round ends"
                    } else {
                        "noop this turn"
                    }
                );
                if cfg.strict {
                    ended = "error";
                    break;
                }
                actions.copy_from_slice(&noop);
            }
            if let (Some((opt, vsim)), Some(acc_regret)) = (judge.as_mut(), regret.as_mut()) {
                let left = (horizon - turn).min(u32::MAX as u64) as u32;
                match opt.loss(vsim, &state, &actions, left) {
                    Some(l) => *acc_regret += l,
                    // A state value iteration never reached: unknown.
                    None => regret = None,
                }
            }
            let reward = match sim.step_checked(&state, &actions, &mut r) {
                Ok(rw) => rw,
                Err(e) => {
                    // A bad distribution parameter in the model itself: the
                    // round cannot go on.
                    tracing::error!(session_id, round, "simulation error: {e}; the round ends");
                    ended = "error";
                    break;
                }
            };
            acc += disc * reward;
            disc *= task.discount;
            last_reward = reward;
            std::mem::swap(&mut state, &mut sim.next);
            turns += 1;
            if time_left() < 0.0 {
                ended = "time";
                out_of_time = true;
                break;
            }
        }
        total += acc;
        rounds_used += 1;
        // On disk before the client hears of it.
        log_round(
            sh,
            &problem,
            &client,
            session_id,
            seed,
            round,
            acc,
            turns,
            round_start,
            errors,
            ended,
            regret,
        );
        c.send(&ServerMessage::RoundEnd {
            instance: problem.clone(),
            client: client.clone(),
            round_num: round,
            round_reward: acc,
            turns_used: turns,
            time_left: time_left() as i64,
            immediate_reward: last_reward,
        })
        .await?;
        if out_of_time {
            break;
        }
    }
    c.send(&ServerMessage::SessionEnd {
        instance: problem.clone(),
        total_reward: total,
        rounds_used,
        client: client.clone(),
        session_id,
        time_left: time_left() as i64,
    })
    .await?;
    tracing::info!(session_id, total, rounds_used, "session ends");
    Ok(())
}

/// The answer to a resource request (rddlsim always says "enough" memory).
fn resources(time_left: f64) -> ServerMessage {
    ServerMessage::ResourceNotification {
        time_left: time_left.floor(),
        memory_left: "enough".into(),
    }
}

#[allow(clippy::too_many_arguments)]
fn log_round(
    sh: &Shared,
    instance: &str,
    client: &str,
    session: u64,
    seed: u64,
    round: u64,
    reward: f64,
    turns: u64,
    start: Instant,
    errors: u64,
    ended: &str,
    regret: Option<f64>,
) {
    let rec = RoundRecord {
        instance: instance.to_string(),
        client: client.to_string(),
        session,
        seed,
        round,
        reward,
        turns,
        time_used_ms: start.elapsed().as_millis() as u64,
        errors,
        ended: ended.to_string(),
        regret,
    };
    if let Err(e) = sh.log.append(&rec) {
        tracing::error!("cannot write the results log: {e}");
    }
}

/// For tests and the decoder's users: the error type of bad messages.
pub type MessageError = DecodeError;
