//! The planner client: connects to an rddlsim-protocol server (ours,
//! rddlsim's, or any other), reads the task from session-init (or from
//! local files), grounds it, and plays every round with a planner chosen by
//! name, budgeting time per turn from the time left and the turns to come.

use relplan_plan::Config as SearchConfig;
use relplan_protocol::task::{self as ptask, Names};
use relplan_protocol::{ClientMessage, ServerMessage};
use relplan_task::ground::GroundTask;
use relplan_task::sim::policy::Policy;
use relplan_task::sim::{rng, Simulator};
use std::path::PathBuf;
use std::time::Duration;

/// What to connect to and how to play.
#[derive(Clone, Debug)]
pub struct Config {
    pub host: String,
    pub port: u16,
    pub instance: String,
    pub client_name: String,
    pub planner: relplan_plan::PlannerKind,
    pub search: SearchConfig,
    /// Read the task from these files instead of session-init's text.
    pub files: Option<Vec<PathBuf>>,
    pub seed: u64,
    /// Give up on a server that sends nothing for this long.
    pub read_timeout: Duration,
    /// The share of the time left per turn that the planner may use.
    pub time_share: f64,
}

impl Default for Config {
    fn default() -> Config {
        Config {
            host: "127.0.0.1".into(),
            port: 2323,
            instance: String::new(),
            client_name: "relplan".into(),
            planner: relplan_plan::PlannerKind::Uct,
            search: SearchConfig::default(),
            files: None,
            seed: 0,
            read_timeout: Duration::from_secs(600),
            time_share: 0.9,
        }
    }
}

/// Why a session could not be played.
#[derive(Debug, thiserror::Error)]
pub enum ClientError {
    #[error("connection: {0}")]
    Io(#[from] std::io::Error),
    #[error("{0}")]
    Connection(#[from] ConnectionError),
    #[error("the server says: {0}")]
    Server(String),
    #[error("unexpected message from the server: {0}")]
    Unexpected(String),
    #[error("the task: {0}")]
    Task(String),
    #[error("the planner: {0}")]
    Planner(#[from] relplan_plan::PlanError),
}

/// The outcome of a session, as the server reported it.
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct SessionResult {
    pub instance: String,
    pub session_id: u64,
    pub round_rewards: Vec<f64>,
    pub turns: Vec<u64>,
    pub total_reward: f64,
    pub rounds_used: u64,
    pub time_left_ms: i64,
    /// Turns where the server's state could not be read in full.
    pub unread_fluents: u64,
}

pub use relplan_protocol::connection::{Connection, ConnectionError};

/// Records session-end in `result`; any other message is an error.
fn finish(result: &mut SessionResult, m: ServerMessage) -> Result<(), ClientError> {
    match m {
        ServerMessage::SessionEnd {
            total_reward,
            rounds_used,
            time_left,
            ..
        } => {
            result.total_reward = total_reward;
            result.rounds_used = rounds_used;
            result.time_left_ms = time_left;
            Ok(())
        }
        ServerMessage::Error { message } => Err(ClientError::Server(message)),
        other => Err(ClientError::Unexpected(format!("{other:?}"))),
    }
}

/// Grounds the task named `instance` from session-init's text.
pub fn task_from_text(text: &str, instance: &str) -> Result<GroundTask, ClientError> {
    let report = relplan_front::frontend::check_texts(
        &[("session-init task", text)],
        &relplan_front::model::CheckOptions { warnings: false },
    );
    if report.diags.has_errors() {
        let first = report
            .diags
            .items
            .iter()
            .find(|d| d.is_error())
            .map(|d| relplan_front::diag::render(d, &report.sources, false))
            .unwrap_or_default();
        return Err(ClientError::Task(format!(
            "the server's task text has {} error(s):\n{first}",
            report.diags.error_count()
        )));
    }
    let index = report
        .model
        .instances
        .iter()
        .position(|i| i.name == instance)
        .or(if report.model.instances.len() == 1 {
            Some(0)
        } else {
            None
        })
        .ok_or_else(|| ClientError::Task(format!("no instance `{instance}` in the task text")))?;
    relplan_task::ground::ground(&report.model, index)
        .map_err(|_| ClientError::Task("the task does not ground".into()))
}

/// Plays one session; `on_round(round, reward)` is called at each round end.
pub fn play(
    cfg: &Config,
    on_round: &mut dyn FnMut(u64, f64),
) -> Result<SessionResult, ClientError> {
    let mut conn = Connection::open(&cfg.host, cfg.port, cfg.read_timeout)?;
    conn.send(&ClientMessage::SessionRequest {
        problem: cfg.instance.clone(),
        client: cfg.client_name.clone(),
        input_language: Some("rddl".into()),
        no_header: false,
    })?;
    let (task_b64, session_id, num_rounds) = match conn.recv()? {
        ServerMessage::SessionInit {
            task,
            session_id,
            num_rounds,
            ..
        } => (task, session_id, num_rounds),
        ServerMessage::Error { message } => return Err(ClientError::Server(message)),
        other => return Err(ClientError::Unexpected(format!("{other:?}"))),
    };
    let task = match &cfg.files {
        Some(files) => relplan_task::load::load(files, Some(&cfg.instance))
            .map_err(|e| ClientError::Task(e.message()))?,
        None => {
            let text = ptask::decode_task(&task_b64)
                .map_err(|e| ClientError::Task(format!("base64: {e}")))?;
            task_from_text(&text, &cfg.instance)?
        }
    };
    if !task.observs.is_empty() {
        return Err(ClientError::Task(
            "the instance is partially observable; relplan's planners need the state".into(),
        ));
    }
    let mut policy = relplan_plan::build(cfg.planner, &task, &cfg.search)?;
    let names = Names::new(&task);
    let mut sim = Simulator::new(&task);
    let horizon = task
        .horizon
        .unwrap_or(relplan_task::sim::run::UNBOUNDED_ROUND_CAP);
    let mut result = SessionResult {
        instance: cfg.instance.clone(),
        session_id,
        ..SessionResult::default()
    };
    let mut state = task.init.clone();
    let mut actions = task.noop();
    let mut round = 0u64;
    loop {
        if round == num_rounds {
            // The server sends session-end right after the last round-end.
            let m = conn.recv()?;
            finish(&mut result, m)?;
            return Ok(result);
        }
        if let Err(e) = conn.send(&ClientMessage::RoundRequest {
            execute_policy: None,
        }) {
            // A server out of time has sent session-end and closed.
            return match conn.recv() {
                Ok(m) => finish(&mut result, m).map(|_| result),
                Err(_) => Err(e.into()),
            };
        }
        match conn.recv()? {
            ServerMessage::RoundInit { .. } => {}
            m => return finish(&mut result, m).map(|_| result),
        }
        policy.begin_round();
        let mut pol_rng = rng(cfg
            .seed
            .wrapping_mul(0x9E37_79B9_7F4A_7C15)
            .wrapping_add(round));
        let mut turn = 0u64;
        loop {
            match conn.recv()? {
                ServerMessage::Turn {
                    time_left,
                    observed,
                    turn_num,
                    ..
                } => {
                    turn = turn_num;
                    state.copy_from_slice(&task.init);
                    if let Some(fs) = &observed {
                        if !names.read_state(&task, fs, &mut state).is_empty() {
                            result.unread_fluents += 1;
                        }
                    }
                    let steps_left = horizon.saturating_sub(turn_num - 1).max(1);
                    // Time per turn: a share of the time left over the turns to come.
                    let rounds_after = num_rounds.saturating_sub(round + 1);
                    let turns_to_come = steps_left + rounds_after * horizon;
                    let per_turn = (time_left.max(0.0) / 1000.0) * cfg.time_share
                        / turns_to_come.max(1) as f64;
                    let budget = match cfg.search.time_per_decision {
                        Some(t) => t.as_secs_f64().min(per_turn),
                        None => per_turn,
                    };
                    policy.set_time_budget(Duration::from_secs_f64(budget.max(0.0)));
                    policy.act(&mut sim, &state, steps_left, &mut pol_rng, &mut actions);
                    conn.send(&ClientMessage::Actions(ptask::actions_message(
                        &task, &actions,
                    )))?;
                }
                ServerMessage::RoundEnd {
                    round_reward,
                    turns_used,
                    ..
                } => {
                    result.round_rewards.push(round_reward);
                    result.turns.push(turns_used);
                    on_round(round, round_reward);
                    break;
                }
                m @ (ServerMessage::SessionEnd { .. } | ServerMessage::Error { .. }) => {
                    return finish(&mut result, m).map(|_| result)
                }
                other => {
                    return Err(ClientError::Unexpected(format!(
                        "{other:?} during turn {turn}"
                    )))
                }
            }
        }
        round += 1;
    }
}
