//! Framing. rddlsim ends every message with a NUL byte; mdpsim (and
//! rddlsim after a client's `<no-header/>`) sends bare XML elements, which
//! end where their root element closes. One framer reads both: a message
//! ends at its NUL or at the close of its root element, whichever comes
//! first, and NULs and white space between messages are skipped. The
//! server, the client and the benchmarks read with it.
//!
//! Written by hand rather than on an XML crate: the framer must work on a
//! stream cut anywhere (a tag can end in the next read), hold no more than
//! the size limit, and keep counting through an oversized message it does
//! not store, which the streaming parsers do not offer together.

/// What [`Framer::push`] found.
#[derive(Debug, PartialEq)]
pub enum Frame {
    /// A whole message (without its NUL).
    Message(Vec<u8>),
    /// A message longer than the limit, skipped up to its end; `bytes` is
    /// its length.
    TooLarge { bytes: usize },
}

/// Where the scanner is in the XML of the current message.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Scan {
    /// Character data (or before the root).
    Text,
    /// Just after `<`.
    Lt,
    /// In a start tag (`slash`: the last byte was `/`), in a quoted
    /// attribute value when `quote` is set.
    Start { quote: Option<u8>, slash: bool },
    /// In an end tag.
    End,
    /// `<?…?>`; `q`: the last byte was `?`.
    Pi { q: bool },
    /// `<!…>`: a comment, CDATA section or declaration; `tail` holds the
    /// last two bytes, to find `-->` and `]]>`.
    Bang {
        kind: Bang,
        tail: [u8; 2],
        len: usize,
    },
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Bang {
    /// Not yet known (`<!` seen).
    Open,
    Comment,
    Cdata,
    Decl,
}

/// Splits a byte stream into messages (see the module's text), holding at
/// most `max` bytes of an unfinished message (the rest of an oversized
/// message is counted and dropped, never stored).
#[derive(Debug)]
pub struct Framer {
    buf: Vec<u8>,
    max: usize,
    /// Bytes of an oversized message dropped so far (`Some` while skipping).
    skipping: Option<usize>,
    /// Whether a message has started (a byte other than NUL or white space).
    started: bool,
    scan: Scan,
    /// Open elements.
    depth: usize,
    /// Whether the root element has opened.
    rooted: bool,
}

impl Framer {
    pub fn new(max: usize) -> Framer {
        Framer {
            buf: Vec::new(),
            max,
            skipping: None,
            started: false,
            scan: Scan::Text,
            depth: 0,
            rooted: false,
        }
    }

    /// Adds bytes read from the peer.
    pub fn push(&mut self, data: &[u8]) -> Vec<Frame> {
        let mut out = Vec::new();
        let mut i = 0;
        while i < data.len() {
            if !self.started {
                // Between messages: NULs and white space are separators.
                match data[i..]
                    .iter()
                    .position(|&b| b != 0 && !b.is_ascii_whitespace())
                {
                    Some(k) => {
                        i += k;
                        self.started = true;
                    }
                    None => break,
                }
            }
            // Scan up to the end of this message (its NUL or its root's
            // close) or the end of the data.
            let mut end = None;
            let mut j = i;
            while j < data.len() {
                let b = data[j];
                if b == 0 {
                    end = Some((j, j + 1));
                    break;
                }
                j += 1;
                if self.step(b) {
                    end = Some((j, j));
                    break;
                }
            }
            let (chunk_end, next) = end.unwrap_or((data.len(), data.len()));
            self.keep(&data[i..chunk_end]);
            if end.is_some() {
                out.push(self.finish());
            }
            i = next;
        }
        out
    }

    /// Stores a part of the current message, or counts it once over the
    /// limit.
    fn keep(&mut self, chunk: &[u8]) {
        if let Some(n) = self.skipping.as_mut() {
            *n += chunk.len();
        } else if self.buf.len() + chunk.len() > self.max {
            self.skipping = Some(self.buf.len() + chunk.len());
            self.buf = Vec::new();
        } else {
            self.buf.extend_from_slice(chunk);
        }
    }

    /// The message that just ended; the framer is then between messages.
    fn finish(&mut self) -> Frame {
        self.started = false;
        self.scan = Scan::Text;
        self.depth = 0;
        self.rooted = false;
        match self.skipping.take() {
            Some(bytes) => Frame::TooLarge { bytes },
            None => {
                let mut m = std::mem::take(&mut self.buf);
                while m.last().is_some_and(|b| b.is_ascii_whitespace()) {
                    m.pop();
                }
                Frame::Message(m)
            }
        }
    }

    /// Moves the scanner over one byte; true when the byte closed the root
    /// element.
    fn step(&mut self, b: u8) -> bool {
        match self.scan {
            Scan::Text => {
                if b == b'<' {
                    self.scan = Scan::Lt;
                }
                false
            }
            Scan::Lt => {
                self.scan = match b {
                    b'/' => Scan::End,
                    b'?' => Scan::Pi { q: false },
                    b'!' => Scan::Bang {
                        kind: Bang::Open,
                        tail: [0; 2],
                        len: 0,
                    },
                    b'>' => Scan::Text,
                    _ => Scan::Start {
                        quote: None,
                        slash: false,
                    },
                };
                false
            }
            Scan::Start { quote: Some(q), .. } => {
                if b == q {
                    self.scan = Scan::Start {
                        quote: None,
                        slash: false,
                    };
                }
                false
            }
            Scan::Start { quote: None, slash } => match b {
                b'"' | b'\'' => {
                    self.scan = Scan::Start {
                        quote: Some(b),
                        slash: false,
                    };
                    false
                }
                b'>' => {
                    self.scan = Scan::Text;
                    self.rooted = true;
                    if slash {
                        self.depth == 0
                    } else {
                        self.depth += 1;
                        false
                    }
                }
                _ => {
                    self.scan = Scan::Start {
                        quote: None,
                        slash: b == b'/',
                    };
                    false
                }
            },
            Scan::End => {
                if b == b'>' {
                    self.scan = Scan::Text;
                    self.depth = self.depth.saturating_sub(1);
                    return self.rooted && self.depth == 0;
                }
                false
            }
            Scan::Pi { q } => {
                self.scan = if q && b == b'>' {
                    Scan::Text
                } else {
                    Scan::Pi { q: b == b'?' }
                };
                false
            }
            Scan::Bang { kind, tail, len } => {
                let len = len + 1;
                let kind = match kind {
                    // `<!--` and `<![CDATA[` are told apart by their first
                    // bytes; anything else is a declaration up to `>`.
                    Bang::Open if len == 1 && b == b'-' => Bang::Open,
                    Bang::Open if len == 2 && tail[1] == b'-' && b == b'-' => Bang::Comment,
                    Bang::Open if len == 1 && b == b'[' => Bang::Cdata,
                    Bang::Open if b == b'>' => {
                        self.scan = Scan::Text;
                        return false;
                    }
                    Bang::Open => Bang::Decl,
                    k => k,
                };
                let done = b == b'>'
                    && match kind {
                        Bang::Comment => len > 4 && tail == [b'-', b'-'],
                        Bang::Cdata => len > 8 && tail == [b']', b']'],
                        Bang::Decl | Bang::Open => true,
                    };
                self.scan = if done {
                    Scan::Text
                } else {
                    Scan::Bang {
                        kind,
                        tail: [tail[1], b],
                        len,
                    }
                };
                false
            }
        }
    }

    /// Whether part of a message has been received.
    pub fn pending(&self) -> bool {
        self.started
    }

    /// Bytes of the unfinished message received so far.
    pub fn pending_bytes(&self) -> usize {
        self.skipping.unwrap_or(self.buf.len())
    }
}
