//! One session of rddlsim's protocol as a state machine. A session starts
//! waiting for `<session-request>` (the handshake), then moves between
//! waiting for a round request and waiting for a turn's actions until it
//! is done:
//!
//! ```text
//! handshake --session-request--> AwaitRound --round-request--> AwaitActions
//!                                    ^                             |  actions: step, next turn
//!                                    +---- round-end (log first) --+
//!                       last round, time out or server stopping --> Done (session-end)
//! ```
//!
//! Each (state, message) pair has one handler in [`Session::handle`];
//! `<resource-request>` is answered the same way in every state after the
//! handshake. A session's faults stay in it: a bad message in a turn is a
//! noop turn (or, with `--strict`, the end of the round); a stray message
//! between rounds gets an `<error>` and the session goes on; a closed or
//! stalled peer ends only its own session, and an unfinished round is not
//! a result.

use crate::catalog::Entry;
use crate::connection::{Connection, Raw, Read};
use crate::listener::Shared;
use crate::results::{Ended, RoundRecord};
use crate::shutdown::Shutdown;
use relplan_plan::vi::Optimum;
use relplan_protocol::mdpsim::Client as MdpsimClient;
use relplan_protocol::task::{self as ptask, Names};
use relplan_protocol::{ActionValue, ClientMessage, ServerMessage};
use relplan_task::ground::GroundTask;
use relplan_task::sim::{rng, SimRng, Simulator};
use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::time::Duration;
use tokio::net::TcpStream;
use tokio::time::Instant;

/// How a session ended early (a session that ran its course is `Ok`).
#[derive(Debug)]
pub(crate) enum End {
    Closed,
    TimedOut,
    Protocol(String),
    Io(std::io::Error),
    /// The server stopped before the session began.
    Shutdown,
}

impl std::fmt::Display for End {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            End::Closed => write!(f, "the client disconnected"),
            End::TimedOut => write!(f, "the client sent nothing in time"),
            End::Protocol(m) => write!(f, "{m}"),
            End::Io(e) => write!(f, "{e}"),
            End::Shutdown => write!(f, "the server is shutting down"),
        }
    }
}

impl From<std::io::Error> for End {
    fn from(e: std::io::Error) -> End {
        End::Io(e)
    }
}

/// Where a session is, after the handshake.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum State {
    /// Between rounds: waiting for `<round-request>`.
    AwaitRound,
    /// A turn was sent: waiting for its `<actions>`.
    AwaitActions,
    /// Session-end was sent.
    Done,
}

/// The session's time, counted from the accept.
pub(crate) struct Clock {
    pub(crate) accepted: Instant,
    pub(crate) allowed_ms: f64,
}

impl Clock {
    /// Milliseconds left (negative once over).
    pub(crate) fn left(&self) -> f64 {
        self.allowed_ms - self.accepted.elapsed().as_millis() as f64
    }

    /// How long to wait for a message to start: the session's time left
    /// plus `grace`.
    pub(crate) fn idle(&self, grace: Duration) -> Duration {
        Duration::from_millis(self.left().max(0.0) as u64) + grace
    }
}

/// Runs one session on `stream` to its end: rddlsim's protocol, or
/// mdpsim's when the first message is mdpsim's session request.
pub(crate) async fn run(
    stream: TcpStream,
    shared: &Shared,
    mut shutdown: Shutdown,
) -> Result<(), End> {
    let cfg = &shared.cfg;
    let clock = Clock {
        accepted: Instant::now(),
        allowed_ms: cfg.time_limit_ms as f64,
    };
    let mut conn = Connection::new(stream, cfg.max_message);
    // The first message has a deadline of its own: a silent connection
    // does not hold its slot for the session's whole time.
    let first_wait = clock.idle(cfg.idle_grace).min(cfg.first_message);
    let first = tokio::select! {
        biased;
        _ = shutdown.recv() => {
            let message = End::Shutdown.to_string();
            conn.send(&ServerMessage::Error { message }).await?;
            return Err(End::Shutdown);
        }
        r = conn.read_raw(first_wait, cfg.message_timeout) => r,
    };
    let first = match first {
        Raw::Frame(bytes) => {
            // mdpsim's session request names `<problem>`, rddlsim's
            // `<problem-name>`: the first message says which protocol the
            // client speaks.
            if let Ok(root) = relplan_protocol::parse_xml(&bytes) {
                if MdpsimClient::is_mdpsim_session_request(&root) {
                    if let Ok(MdpsimClient::SessionRequest { client, problem }) =
                        MdpsimClient::from_element(&root)
                    {
                        return crate::mdpsim::run(conn, shared, shutdown, clock, problem, client)
                            .await;
                    }
                }
            }
            match ClientMessage::decode(&bytes) {
                Ok(m) => Read::Msg(m),
                Err(e) => Read::Bad(e.to_string()),
            }
        }
        Raw::Bad(why) => Read::Bad(why),
        Raw::Closed => Read::Closed,
        Raw::TimedOut => {
            let message = format!(
                "no session-request within {} s of connecting; the connection is closed",
                first_wait.as_secs_f64()
            );
            let _ = conn.send(&ServerMessage::Error { message }).await;
            return Err(End::TimedOut);
        }
    };
    let (entry, problem, client, task_text) = handshake(&mut conn, shared, first).await?;
    let index = shared.sessions.fetch_add(1, Ordering::SeqCst);
    let seed = cfg.seed.wrapping_add(index);
    let mut s = Session::new(
        conn,
        shared,
        &entry,
        clock,
        problem,
        client,
        index + 1,
        seed,
    );
    tracing::info!(session_id = s.id, problem = %s.problem, client = %s.client, seed, "session starts");
    s.conn
        .send(&ServerMessage::SessionInit {
            task: task_text,
            session_id: s.id,
            num_rounds: cfg.rounds,
            time_allowed: s.clock.allowed_ms,
        })
        .await?;
    let mut state = if cfg.rounds == 0 {
        s.end_session().await?
    } else {
        State::AwaitRound
    };
    while state != State::Done {
        let read = if state == State::AwaitRound {
            // Between rounds, a stopping server ends the session at once.
            tokio::select! {
                biased;
                _ = shutdown.recv() => {
                    tracing::info!(session_id = s.id, "the server is stopping: the session ends");
                    state = s.end_session().await?;
                    continue;
                }
                r = s.conn.read(s.clock.idle(cfg.idle_grace), cfg.message_timeout) => r,
            }
        } else {
            s.conn
                .read(s.clock.idle(cfg.idle_grace), cfg.message_timeout)
                .await
        };
        state = s.handle(state, read).await?;
    }
    Ok(())
}

/// The handshake: the first message must be a session request for an
/// instance the server has; anything else gets `<error>` and the end.
async fn handshake(
    conn: &mut Connection,
    shared: &Shared,
    first: Read,
) -> Result<(Arc<Entry>, String, String, String), End> {
    let (problem, client, language) = match first {
        Read::Msg(ClientMessage::SessionRequest {
            problem,
            client,
            no_header,
            input_language,
        }) => {
            // rddlsim makes this switch global to the server (every session
            // then goes without headers); here it is the session's own.
            conn.no_header = no_header;
            (problem, client, input_language)
        }
        Read::Msg(other) => {
            return refuse(conn, format!("expected a session-request, got {other:?}")).await
        }
        Read::Bad(why) => return refuse(conn, why).await,
        Read::Closed => return Err(End::Closed),
        Read::TimedOut => return Err(End::TimedOut),
    };
    match shared.catalog.instances.get(&problem).cloned() {
        Some(entry) => {
            // rddlsim sends the task in PPDDL to a client that asks for it
            // (IPPC 2011 offered PPDDL planners a translation).
            let task = match language.as_deref().map(str::trim) {
                None | Some("") | Some("rddl") => entry.task_b64.clone(),
                Some("pddl") | Some("ppddl") => match entry.ppddl_task() {
                    Ok(b64) => b64.to_string(),
                    Err(why) => {
                        return refuse(
                            conn,
                            format!(
                                "instance `{problem}` has no PPDDL form: {why}; \
                                 ask for <input-language>rddl</input-language>"
                            ),
                        )
                        .await
                    }
                },
                Some(other) => {
                    return refuse(
                        conn,
                        format!(
                            "input-language `{other}` is not spoken here; \
                             this server sends rddl or pddl"
                        ),
                    )
                    .await
                }
            };
            Ok((entry, problem, client, task))
        }
        None => {
            refuse(
                conn,
                format!(
                    "no instance `{problem}` on this server; it has: {}",
                    shared.catalog.names()
                ),
            )
            .await
        }
    }
}

/// Tells the peer why its session cannot start, and ends it.
async fn refuse<T>(conn: &mut Connection, message: String) -> Result<T, End> {
    conn.send(&ServerMessage::Error {
        message: message.clone(),
    })
    .await?;
    Err(End::Protocol(message))
}

/// The round being played.
struct Round {
    /// 0-based.
    index: u64,
    started: Instant,
    /// Turns played so far.
    turns: u64,
    /// Discounted reward so far, and the next step's discount.
    acc: f64,
    disc: f64,
    /// The last step's reward (sent with the next turn).
    last_reward: f64,
    errors: u64,
    /// `None` without an optimum, or once a state value iteration never
    /// reached makes it unknown.
    regret: Option<f64>,
}

impl Round {
    /// Round `index` (0-based) starting now; `regret` is `Some(0.0)` when
    /// the instance has an optimum to measure it against.
    fn new(index: u64, regret: Option<f64>) -> Round {
        Round {
            index,
            started: Instant::now(),
            turns: 0,
            acc: 0.0,
            disc: 1.0,
            last_reward: 0.0,
            errors: 0,
            regret,
        }
    }
}

/// A session after the handshake: the connection, the simulation and the
/// tallies.
struct Session<'e> {
    conn: Connection,
    shared: &'e Shared,
    clock: Clock,
    problem: String,
    client: String,
    id: u64,
    seed: u64,
    task: &'e GroundTask,
    names: Names,
    sim: Simulator<'e>,
    /// The optimum and a simulator of its own: valuing the actions must not
    /// touch the round's simulator.
    judge: Option<(&'e Optimum, Simulator<'e>)>,
    rng: SimRng,
    horizon: u64,
    state: Vec<f64>,
    actions: Vec<f64>,
    noop: Vec<f64>,
    /// Per action, whether this turn's message set it (all false between
    /// turns).
    applied: Vec<bool>,
    round: Round,
    total: f64,
    rounds_used: u64,
    out_of_time: bool,
}

impl<'e> Session<'e> {
    #[allow(clippy::too_many_arguments)]
    fn new(
        conn: Connection,
        shared: &'e Shared,
        entry: &'e Entry,
        clock: Clock,
        problem: String,
        client: String,
        id: u64,
        seed: u64,
    ) -> Session<'e> {
        let task = &entry.task;
        Session {
            conn,
            shared,
            clock,
            problem,
            client,
            id,
            seed,
            task,
            names: Names::new(task),
            sim: Simulator::new(task),
            judge: entry.optimum.as_ref().map(|o| (o, Simulator::new(task))),
            rng: rng(seed),
            horizon: task
                .horizon
                .unwrap_or(relplan_task::sim::run::UNBOUNDED_ROUND_CAP),
            state: task.init.clone(),
            actions: task.noop(),
            noop: task.noop(),
            applied: vec![false; task.actions.len()],
            round: Round::new(0, None),
            total: 0.0,
            rounds_used: 0,
            out_of_time: false,
        }
    }

    /// The one handler of each (state, message).
    async fn handle(&mut self, state: State, read: Read) -> Result<State, End> {
        match (state, read) {
            (_, Read::Closed) => Err(End::Closed),
            (_, Read::TimedOut) => Err(End::TimedOut),
            (_, Read::Msg(ClientMessage::ResourceRequest)) => {
                // rddlsim always says "enough" memory.
                self.conn
                    .send(&ServerMessage::ResourceNotification {
                        time_left: self.clock.left().floor(),
                        memory_left: "enough".into(),
                    })
                    .await?;
                Ok(state)
            }
            (State::AwaitRound, Read::Msg(ClientMessage::RoundRequest { .. })) => {
                self.start_round().await
            }
            // Between rounds, anything else is answered (rddlsim's clients
            // would otherwise wait for their own timeout) and the session
            // goes on.
            (State::AwaitRound, Read::Msg(other)) => {
                let message = format!(
                    "expected a round-request between rounds, got <{}>; ignored",
                    other.root()
                );
                tracing::warn!(session_id = self.id, "{message}");
                self.conn.send(&ServerMessage::Error { message }).await?;
                Ok(State::AwaitRound)
            }
            (State::AwaitRound, Read::Bad(why)) => {
                let message = format!("expected a round-request between rounds: {why}; ignored");
                tracing::warn!(session_id = self.id, "{message}");
                self.conn.send(&ServerMessage::Error { message }).await?;
                Ok(State::AwaitRound)
            }
            (State::AwaitActions, Read::Msg(ClientMessage::Actions(sent))) => {
                self.play_turn(Ok(&sent)).await
            }
            (State::AwaitActions, Read::Msg(other)) => {
                self.play_turn(Err(format!("expected actions, got {other:?}")))
                    .await
            }
            (State::AwaitActions, Read::Bad(why)) => self.play_turn(Err(why)).await,
            (State::Done, _) => Ok(State::Done),
        }
    }

    /// Round-init, then the first turn.
    async fn start_round(&mut self) -> Result<State, End> {
        let rounds = self.shared.cfg.rounds;
        let index = self.rounds_used;
        self.round = Round::new(index, self.judge.as_ref().map(|_| 0.0));
        self.conn
            .send(&ServerMessage::RoundInit {
                round_num: index + 1,
                round_left: rounds - index - 1,
                time_left: self.clock.left().floor(),
            })
            .await?;
        self.state.copy_from_slice(&self.task.init);
        self.next_turn().await
    }

    /// The next turn's state, or the end of the round at the horizon or in
    /// a terminal state.
    async fn next_turn(&mut self) -> Result<State, End> {
        let turn = self.round.turns;
        if turn >= self.horizon {
            return self.finish_round(Ended::Horizon).await;
        }
        if let Some(t) = &self.task.terminate_when {
            if self.sim.evaluate(&t.ops, &self.state) != 0.0 {
                return self.finish_round(Ended::Terminal).await;
            }
        }
        let observed = if !self.task.observs.is_empty() {
            // A POMDP: nothing is observed before the first step.
            (turn > 0).then(|| ptask::observ_fluents(self.task, &self.sim.observ))
        } else {
            Some(ptask::state_fluents(self.task, &self.state))
        };
        self.conn
            .send(&ServerMessage::Turn {
                turn_num: turn + 1,
                time_left: self.clock.left().floor(),
                immediate_reward: self.round.last_reward,
                observed,
            })
            .await?;
        Ok(State::AwaitActions)
    }

    /// A turn's actions (or why there are none): checked, replaced by noop
    /// when faulty (or, strict, the round ends), valued against the
    /// optimum, and simulated.
    async fn play_turn(&mut self, sent: Result<&[ActionValue], String>) -> Result<State, End> {
        let cfg = &self.shared.cfg;
        let task = self.task;
        self.actions.copy_from_slice(&self.noop);
        let mut fault = match sent {
            Ok(sent) => self.read_actions(sent),
            Err(why) => Some(why),
        };
        if fault.is_none() {
            if let Err(v) = self.sim.check_actions(&self.state, &self.actions) {
                fault = Some(v.to_string());
            }
        }
        if let Some(p) = &fault {
            self.round.errors += 1;
            tracing::warn!(
                session_id = self.id,
                round = self.round.index,
                turn = self.round.turns + 1,
                "{p}; {}",
                if cfg.strict {
                    "the round ends"
                } else {
                    "noop this turn"
                }
            );
            if cfg.strict {
                return self.finish_round(Ended::Error).await;
            }
            self.actions.copy_from_slice(&self.noop);
        }
        if let (Some((opt, vsim)), Some(regret)) = (self.judge.as_mut(), self.round.regret.as_mut())
        {
            let left = (self.horizon - self.round.turns).min(u32::MAX as u64) as u32;
            match opt.loss(vsim, &self.state, &self.actions, left) {
                Some(l) => *regret += l,
                // A state value iteration never reached: unknown.
                None => self.round.regret = None,
            }
        }
        let reward = match self
            .sim
            .step_checked(&self.state, &self.actions, &mut self.rng)
        {
            Ok(r) => r,
            Err(e) => {
                // A bad distribution parameter in the model itself: the
                // round cannot go on.
                tracing::error!(
                    session_id = self.id,
                    round = self.round.index,
                    "simulation error: {e}; the round ends"
                );
                return self.finish_round(Ended::Error).await;
            }
        };
        let r = &mut self.round;
        r.acc += r.disc * reward;
        r.disc *= task.discount;
        r.last_reward = reward;
        r.turns += 1;
        std::mem::swap(&mut self.state, &mut self.sim.next);
        if self.clock.left() < 0.0 {
            self.out_of_time = true;
            return self.finish_round(Ended::Time).await;
        }
        self.next_turn().await
    }

    /// Applies a turn's actions to `self.actions` (noop before); the faults
    /// found, if any. rddlsim counts every non-default action sent toward
    /// max-nondef-actions, the same action twice counting twice; `--strict`
    /// does the same. Otherwise an action sent twice is applied once, with
    /// its last value (logged), and the limit is checked on what is applied.
    fn read_actions(&mut self, sent: &[ActionValue]) -> Option<String> {
        let task = self.task;
        let mut faults = Vec::new();
        let mut nondefault = 0u64;
        let mut repeated = Vec::new();
        for r in self.names.resolve(task, sent) {
            match r {
                Ok((i, v)) => {
                    if v != task.actions[i].default {
                        nondefault += 1;
                    }
                    if std::mem::replace(&mut self.applied[i], true) {
                        repeated.push(task.actions[i].name.clone());
                    }
                    self.actions[i] = v;
                }
                Err(e) => faults.push(e.to_string()),
            }
        }
        self.applied.fill(false);
        if !repeated.is_empty() {
            if self.shared.cfg.strict {
                if let Some(max) = task.max_nondef_actions {
                    if nondefault > max as u64 {
                        faults.push(format!(
                            "{nondefault} non-default actions sent ({} sent more than once, \
                             each time counted, as rddlsim counts them); \
                             max-nondef-actions is {max}",
                            repeated.join(", ")
                        ));
                    }
                }
            } else {
                tracing::warn!(
                    session_id = self.id,
                    round = self.round.index,
                    turn = self.round.turns + 1,
                    "{} sent more than once: applied once, with the last value sent",
                    repeated.join(", ")
                );
            }
        }
        (!faults.is_empty()).then(|| faults.join("; "))
    }

    /// Logs the round (on disk before the client hears of it), sends
    /// round-end, and ends the session after the last round or when time
    /// is out.
    async fn finish_round(&mut self, ended: Ended) -> Result<State, End> {
        let r = &self.round;
        self.total += r.acc;
        self.rounds_used += 1;
        let record = RoundRecord {
            instance: self.problem.clone(),
            client: self.client.clone(),
            session: self.id,
            seed: self.seed,
            round: r.index,
            reward: r.acc,
            turns: r.turns,
            time_used_ms: r.started.elapsed().as_millis() as u64,
            errors: r.errors,
            ended,
            regret: r.regret,
        };
        if let Err(e) = self.shared.log.append(record).await {
            tracing::error!("cannot write the results log: {e}");
        }
        self.conn
            .send(&ServerMessage::RoundEnd {
                instance: self.problem.clone(),
                client: self.client.clone(),
                round_num: r.index,
                round_reward: r.acc,
                turns_used: r.turns,
                time_left: self.clock.left() as i64,
                immediate_reward: r.last_reward,
            })
            .await?;
        if self.out_of_time || self.rounds_used >= self.shared.cfg.rounds {
            return self.end_session().await;
        }
        Ok(State::AwaitRound)
    }

    /// Session-end, with the rounds played.
    async fn end_session(&mut self) -> Result<State, End> {
        self.conn
            .send(&ServerMessage::SessionEnd {
                instance: self.problem.clone(),
                total_reward: self.total,
                rounds_used: self.rounds_used,
                client: self.client.clone(),
                session_id: self.id,
                time_left: self.clock.left() as i64,
            })
            .await?;
        tracing::info!(
            session_id = self.id,
            total = self.total,
            rounds_used = self.rounds_used,
            "session ends"
        );
        Ok(State::Done)
    }
}
