//! One client's socket: sending messages (with or without rddlsim's header)
//! and reading whole messages through the protocol's [`Framer`], with a
//! deadline for a message to start and a shorter one for a started message
//! to finish. The buffer is the connection's own; an oversized message is
//! counted and dropped by the framer, never stored.

use relplan_protocol::{ClientMessage, Frame, Framer, ServerMessage};
use std::collections::VecDeque;
use std::time::Duration;
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::TcpStream;
// Tokio's clock, so that tests can pause and advance it.
use tokio::time::Instant;

/// What waiting for a message gave.
#[derive(Debug)]
pub(crate) enum Read {
    Msg(ClientMessage),
    /// Not a message the protocol knows (the reason, for the log and the
    /// peer).
    Bad(String),
    Closed,
    TimedOut,
}

/// What waiting for a message gave, before decoding.
#[derive(Debug)]
pub(crate) enum Raw {
    Frame(Vec<u8>),
    /// Not a message (the reason, for the log and the peer).
    Bad(String),
    Closed,
    TimedOut,
}

/// A connection to one client.
pub(crate) struct Connection {
    stream: TcpStream,
    /// The client sent `<no-header/>`: messages go without declaration and NUL.
    pub(crate) no_header: bool,
    framer: Framer,
    /// Messages read but not yet asked for (one read can bring several).
    ready: VecDeque<Frame>,
    buf: Vec<u8>,
}

impl Connection {
    pub(crate) fn new(stream: TcpStream, max_message: usize) -> Connection {
        Connection {
            stream,
            no_header: false,
            framer: Framer::new(max_message),
            ready: VecDeque::new(),
            buf: vec![0; 64 * 1024],
        }
    }

    pub(crate) async fn send(&mut self, m: &ServerMessage) -> std::io::Result<()> {
        let bytes = if self.no_header {
            m.encode_without_header()
        } else {
            m.encode()
        };
        self.stream.write_all(&bytes).await
    }

    /// Sends one of mdpsim's messages (bare, with its newline).
    pub(crate) async fn send_mdpsim(
        &mut self,
        m: &relplan_protocol::mdpsim::Server,
    ) -> std::io::Result<()> {
        self.stream.write_all(&m.encode()).await
    }

    /// Waits for the next message of rddlsim's protocol (see
    /// [`Self::read_raw`]).
    pub(crate) async fn read(&mut self, idle: Duration, partial: Duration) -> Read {
        match self.read_raw(idle, partial).await {
            Raw::Frame(bytes) => match ClientMessage::decode(&bytes) {
                Ok(m) => Read::Msg(m),
                Err(e) => Read::Bad(e.to_string()),
            },
            Raw::Bad(why) => Read::Bad(why),
            Raw::Closed => Read::Closed,
            Raw::TimedOut => Read::TimedOut,
        }
    }

    /// Waits for the next message until `idle` passes (for a message to
    /// start) or, once one has started, `partial` more.
    ///
    /// Cancel-safe: dropped while waiting, it loses nothing (bytes are
    /// moved to the framer only after a read completes).
    pub(crate) async fn read_raw(&mut self, idle: Duration, partial: Duration) -> Raw {
        let start = Instant::now();
        let mut partial_since: Option<Instant> = None;
        loop {
            if let Some(f) = self.ready.pop_front() {
                return match f {
                    Frame::Message(bytes) => Raw::Frame(bytes),
                    Frame::TooLarge { bytes } => Raw::Bad(format!(
                        "a message of {bytes} bytes is over the limit; refused"
                    )),
                };
            }
            if self.framer.pending() && partial_since.is_none() {
                partial_since = Some(Instant::now());
            }
            let deadline = match partial_since {
                Some(p) => p + partial,
                None => start + idle,
            };
            let n = match tokio::time::timeout_at(deadline, self.stream.read(&mut self.buf)).await {
                Err(_) => return Raw::TimedOut,
                Ok(Err(_)) | Ok(Ok(0)) => return Raw::Closed,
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
