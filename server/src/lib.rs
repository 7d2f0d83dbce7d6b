//! The competition server: rddlsim's Server, byte-compatible on the wire,
//! built to stay up. Its layers, after mini-redis:
//!
//! - [`config`]: how it runs.
//! - [`catalog`]: the instances it serves, grounded once at start.
//! - `listener`: accepting, the connection cap, shutdown.
//! - `connection`: one client's socket, read in whole messages through the
//!   protocol crate's framer, with deadlines.
//! - `session`: rddlsim's protocol as a state machine, one handler per
//!   (state, message); it tells mdpsim's clients by their first message.
//! - `mdpsim`: a session of mdpsim's protocol (IPPC 2004–2008 PPDDL
//!   planners) on the same catalog, simulator and log.
//! - [`results`]: the JSON-lines log of finished rounds, written by one
//!   writer that acks.
//! - `shutdown`: how sessions learn that the server stops.
//!
//! Invariants: a session's faults (bad actions, malformed or oversized
//! messages, a stalled or vanished peer) stay inside it and every peer that
//! sent a message gets a protocol-level answer; every finished round is on
//! disk before its round-end is sent, and an unfinished round is never
//! logged; it binds loopback unless told otherwise.

pub mod catalog;
pub mod config;
mod connection;
mod listener;
mod mdpsim;
pub mod results;
mod session;
mod shutdown;

pub use catalog::{Catalog, Entry, OptimumError};
pub use config::Config;
pub use listener::{start, start_with_grace, Running};
pub use results::{read_log, Ended, RoundRecord};
