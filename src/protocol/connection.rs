//! A blocking connection that speaks the framed protocol over TCP: the
//! client plays through it, and the server's latency benchmark and tests
//! drive the server with it. (The server has its own, on tokio, over the
//! same [`Framer`].)

use crate::{ClientMessage, DecodeError, Frame, Framer, ServerMessage};
use std::io::{Read, Write};
use std::net::TcpStream;
use std::time::Duration;

/// Why a message could not be received.
#[derive(Debug, thiserror::Error)]
pub enum ConnectionError {
    #[error("connection: {0}")]
    Io(#[from] std::io::Error),
    #[error("the server sent something unreadable: {0}")]
    Decode(#[from] DecodeError),
    #[error("unexpected message from the server: a message of {0} bytes")]
    TooLarge(usize),
}

/// The largest message a connection accepts from a server.
pub const MAX_SERVER_MESSAGE: usize = 64 << 20;

/// A connection to a server.
pub struct Connection {
    stream: TcpStream,
    framer: Framer,
    ready: std::collections::VecDeque<Frame>,
    buf: Vec<u8>,
}

impl Connection {
    /// Connects, with Nagle off and `read_timeout` on every read.
    pub fn open(host: &str, port: u16, read_timeout: Duration) -> std::io::Result<Connection> {
        let stream = TcpStream::connect((host, port))?;
        stream.set_nodelay(true)?;
        stream.set_read_timeout(Some(read_timeout))?;
        Ok(Connection {
            stream,
            framer: Framer::new(MAX_SERVER_MESSAGE),
            ready: Default::default(),
            buf: vec![0; 64 * 1024],
        })
    }

    pub fn send(&mut self, m: &ClientMessage) -> std::io::Result<()> {
        self.stream.write_all(&m.encode())
    }

    /// Sends raw bytes (tests send malformed messages with it).
    pub fn send_raw(&mut self, bytes: &[u8]) -> std::io::Result<()> {
        self.stream.write_all(bytes)
    }

    /// The next message from the server.
    pub fn recv(&mut self) -> Result<ServerMessage, ConnectionError> {
        loop {
            if let Some(f) = self.ready.pop_front() {
                return match f {
                    Frame::Message(b) => Ok(ServerMessage::decode(&b)?),
                    Frame::TooLarge { bytes } => Err(ConnectionError::TooLarge(bytes)),
                };
            }
            let n = self.stream.read(&mut self.buf)?;
            if n == 0 {
                return Err(ConnectionError::Io(std::io::Error::new(
                    std::io::ErrorKind::UnexpectedEof,
                    "the server closed the connection",
                )));
            }
            let frames = self.framer.push(&self.buf[..n]);
            self.ready.extend(frames);
        }
    }
}
