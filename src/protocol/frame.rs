//! Framing: rddlsim ends every message with a NUL byte. The one framer
//! the server, the client and the benchmarks read with.

/// What [`Framer::push`] found.
#[derive(Debug, PartialEq)]
pub enum Frame {
    /// A whole message (without its NUL).
    Message(Vec<u8>),
    /// A message longer than the limit, skipped up to its NUL; `bytes` is
    /// its length.
    TooLarge { bytes: usize },
}

/// Splits a byte stream into NUL-terminated messages, holding at most
/// `max` bytes of an unfinished message (the rest of an oversized message
/// is counted and dropped, never stored).
#[derive(Debug)]
pub struct Framer {
    buf: Vec<u8>,
    max: usize,
    /// Bytes of an oversized message dropped so far (`Some` while skipping).
    skipping: Option<usize>,
}

impl Framer {
    pub fn new(max: usize) -> Framer {
        Framer {
            buf: Vec::new(),
            max,
            skipping: None,
        }
    }

    /// Adds bytes read from the peer.
    pub fn push(&mut self, mut data: &[u8]) -> Vec<Frame> {
        let mut out = Vec::new();
        while !data.is_empty() {
            let nul = data.iter().position(|&b| b == 0);
            let (chunk, rest, ends) = match nul {
                Some(i) => (&data[..i], &data[i + 1..], true),
                None => (data, &data[data.len()..], false),
            };
            if let Some(n) = self.skipping.as_mut() {
                *n += chunk.len();
            } else if self.buf.len() + chunk.len() > self.max {
                self.skipping = Some(self.buf.len() + chunk.len());
                self.buf = Vec::new();
            } else {
                self.buf.extend_from_slice(chunk);
            }
            if ends {
                match self.skipping.take() {
                    Some(bytes) => out.push(Frame::TooLarge { bytes }),
                    None => out.push(Frame::Message(std::mem::take(&mut self.buf))),
                }
            }
            data = rest;
        }
        out
    }

    /// Whether part of a message has been received.
    pub fn pending(&self) -> bool {
        !self.buf.is_empty() || self.skipping.is_some()
    }

    /// Bytes of the unfinished message received so far.
    pub fn pending_bytes(&self) -> usize {
        self.skipping.unwrap_or(self.buf.len())
    }
}
