//! How the server runs: every knob of `relplan serve`, with rddlsim's
//! defaults where rddlsim has one.

use std::net::{IpAddr, Ipv4Addr};
use std::path::PathBuf;
use std::time::Duration;

/// How the server runs.
#[derive(Clone, Debug)]
pub struct Config {
    /// The address to listen on; loopback unless asked otherwise.
    pub bind: IpAddr,
    /// 0 picks a free port (tests); rddlsim listens on 2323.
    pub port: u16,
    /// Rounds per session.
    pub rounds: u64,
    /// Session `k` (0-based, in order of arrival) simulates with seed
    /// `seed + k`, as rddlsim seeds its sessions.
    pub seed: u64,
    /// The session time limit in milliseconds, counted from the accept.
    pub time_limit_ms: u64,
    /// The JSON-lines results log; none when `None`.
    pub log: Option<PathBuf>,
    /// Sessions at once; a connection beyond them is told the server is
    /// full and closed.
    pub max_connections: usize,
    /// A message that has started must be finished within this.
    pub message_timeout: Duration,
    /// A new connection must send its first message (the session request)
    /// within this, or it is told so and closed: a silent socket does not
    /// hold a slot for the session's whole time.
    pub first_message: Duration,
    /// Waiting for a message to start: at most the session's time left plus this.
    pub idle_grace: Duration,
    /// Messages longer than this are refused (and never stored).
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
            first_message: Duration::from_secs(10),
            idle_grace: Duration::from_secs(10),
            max_message: relplan_protocol::DEFAULT_MAX_MESSAGE,
            strict: false,
        }
    }
}
