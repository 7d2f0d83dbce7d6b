//! rddlsim's competition protocol, without sockets: typed messages for both
//! directions, their XML encoding byte for byte as rddlsim writes it, a
//! decoder that accepts what rddlsim's peers send, and the NUL-terminated
//! framing. `../shared/design/protocol.md` is the specification.
//!
//! Invariants: `decode_*(encode(m)) == m` for every message (a property
//! test); decoding never panics, on any bytes; the encoder writes numbers as
//! Java's `Double.toString` does, because rddlsim's peers parse them.

pub mod connection;
pub mod task;

use quick_xml::events::Event;
use std::fmt::Write;

/// The XML declaration rddlsim puts before every message.
pub const XML_DECL: &str = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";

/// Messages over this size are refused (1 MiB, as the server's default).
pub const DEFAULT_MAX_MESSAGE: usize = 1 << 20;

/// One action in an `<actions>` message.
#[derive(Clone, Debug, PartialEq)]
pub struct ActionValue {
    pub name: String,
    pub args: Vec<String>,
    /// The value as sent (`true`, `3`, `0.5`, `@high`).
    pub value: String,
}

/// One `<observed-fluent>` of a turn.
#[derive(Clone, Debug, PartialEq)]
pub struct FluentValue {
    pub name: String,
    pub args: Vec<String>,
    pub value: String,
}

/// What a client (a planner) sends.
#[derive(Clone, Debug, PartialEq)]
pub enum ClientMessage {
    SessionRequest {
        problem: String,
        client: String,
        input_language: Option<String>,
        /// `<no-header/>`: rddlsim then drops the declaration and the NUL.
        no_header: bool,
    },
    RoundRequest {
        execute_policy: Option<String>,
    },
    /// `<actions/>` (empty) is noop.
    Actions(Vec<ActionValue>),
    ResourceRequest,
}

/// What the server (the simulator) sends.
#[derive(Clone, Debug, PartialEq)]
pub enum ServerMessage {
    SessionInit {
        /// Base64 of the domain text, two newlines, the instance text and
        /// a newline.
        task: String,
        session_id: u64,
        num_rounds: u64,
        /// Milliseconds.
        time_allowed: f64,
    },
    RoundInit {
        /// 1-based.
        round_num: u64,
        round_left: u64,
        time_left: f64,
    },
    Turn {
        /// 1-based.
        turn_num: u64,
        time_left: f64,
        /// The reward of the previous step (0.0 on turn 1).
        immediate_reward: f64,
        /// `None`: `<no-observed-fluents/>` (turn 1 of a POMDP).
        observed: Option<Vec<FluentValue>>,
    },
    RoundEnd {
        instance: String,
        client: String,
        /// 0-based, as rddlsim sends it.
        round_num: u64,
        round_reward: f64,
        turns_used: u64,
        time_left: i64,
        immediate_reward: f64,
    },
    SessionEnd {
        instance: String,
        total_reward: f64,
        rounds_used: u64,
        client: String,
        session_id: u64,
        time_left: i64,
    },
    ResourceNotification {
        time_left: f64,
        memory_left: String,
    },
    /// relplan's answer when a session cannot start (an unknown instance, a
    /// full server, a first message that is not a session request); rddlsim
    /// closes the connection without a word instead.
    Error {
        message: String,
    },
}

/// Why bytes are not a message.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DecodeError {
    #[error("malformed XML: {0}")]
    Xml(String),
    #[error("the message is empty")]
    Empty,
    #[error("unexpected root element <{found}> (expected {expected})")]
    UnexpectedRoot {
        found: String,
        expected: &'static str,
    },
    #[error("<{element}> lacks <{missing}>")]
    Missing {
        element: &'static str,
        missing: &'static str,
    },
    #[error("<{element}> holds `{text}`, which is not a number")]
    BadNumber { element: String, text: String },
    #[error("elements nested deeper than {0}")]
    TooDeep(usize),
}

/// Formats a double as Java's `Double.toString` does: plain decimal with at
/// least one fractional digit between 10^-3 and 10^7, else computerized
/// scientific notation (`1.0E7`, `1.5E-4`); the shortest digits that read
/// back to the same double.
pub fn java_double(x: f64) -> String {
    if x.is_nan() {
        return "NaN".into();
    }
    if x.is_infinite() {
        return if x > 0.0 { "Infinity" } else { "-Infinity" }.into();
    }
    if x == 0.0 {
        return if x.is_sign_negative() { "-0.0" } else { "0.0" }.into();
    }
    let a = x.abs();
    if (1e-3..1e7).contains(&a) {
        let s = format!("{x}");
        if s.contains('.') {
            s
        } else {
            s + ".0"
        }
    } else {
        let s = format!("{x:e}");
        let (mant, exp) = s.split_once('e').unwrap_or((&s, "0"));
        let mant = if mant.contains('.') {
            mant.to_string()
        } else {
            format!("{mant}.0")
        };
        format!("{mant}E{exp}")
    }
}

/// Text content escaped for XML.
fn esc(s: &str, out: &mut String) {
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            c => out.push(c),
        }
    }
}

fn elem(out: &mut String, name: &str, text: &str) {
    let _ = write!(out, "<{name}>");
    esc(text, out);
    let _ = write!(out, "</{name}>");
}

impl ClientMessage {
    /// The XML document (without the NUL).
    pub fn to_xml(&self) -> String {
        let mut o = String::from(XML_DECL);
        match self {
            ClientMessage::SessionRequest {
                problem,
                client,
                input_language,
                no_header,
            } => {
                o.push_str("<session-request>");
                elem(&mut o, "problem-name", problem);
                elem(&mut o, "client-name", client);
                if let Some(l) = input_language {
                    elem(&mut o, "input-language", l);
                }
                if *no_header {
                    o.push_str("<no-header/>");
                }
                o.push_str("</session-request>");
            }
            ClientMessage::RoundRequest { execute_policy } => match execute_policy {
                None => o.push_str("<round-request/>"),
                Some(e) => {
                    o.push_str("<round-request>");
                    elem(&mut o, "execute-policy", e);
                    o.push_str("</round-request>");
                }
            },
            ClientMessage::Actions(acts) => {
                if acts.is_empty() {
                    o.push_str("<actions/>");
                } else {
                    o.push_str("<actions>");
                    for a in acts {
                        o.push_str("<action>");
                        elem(&mut o, "action-name", &a.name);
                        for arg in &a.args {
                            elem(&mut o, "action-arg", arg);
                        }
                        elem(&mut o, "action-value", &a.value);
                        o.push_str("</action>");
                    }
                    o.push_str("</actions>");
                }
            }
            ClientMessage::ResourceRequest => o.push_str("<resource-request/>"),
        }
        o
    }

    /// The framed message: the document and a NUL.
    pub fn encode(&self) -> Vec<u8> {
        let mut b = self.to_xml().into_bytes();
        b.push(0);
        b
    }
}

impl ServerMessage {
    pub fn to_xml(&self) -> String {
        let mut o = String::from(XML_DECL);
        let d = java_double;
        match self {
            ServerMessage::SessionInit {
                task,
                session_id,
                num_rounds,
                time_allowed,
            } => {
                o.push_str("<session-init>");
                elem(&mut o, "task", task);
                elem(&mut o, "session-id", &session_id.to_string());
                elem(&mut o, "num-rounds", &num_rounds.to_string());
                elem(&mut o, "time-allowed", &d(*time_allowed));
                o.push_str("</session-init>");
            }
            ServerMessage::RoundInit {
                round_num,
                round_left,
                time_left,
            } => {
                o.push_str("<round-init>");
                elem(&mut o, "round-num", &round_num.to_string());
                elem(&mut o, "round-left", &round_left.to_string());
                elem(&mut o, "time-left", &d(*time_left));
                o.push_str("</round-init>");
            }
            ServerMessage::Turn {
                turn_num,
                time_left,
                immediate_reward,
                observed,
            } => {
                o.push_str("<turn>");
                elem(&mut o, "turn-num", &turn_num.to_string());
                elem(&mut o, "time-left", &d(*time_left));
                elem(&mut o, "immediate-reward", &d(*immediate_reward));
                match observed {
                    None => o.push_str("<no-observed-fluents/>"),
                    Some(fs) => {
                        for f in fs {
                            o.push_str("<observed-fluent>");
                            elem(&mut o, "fluent-name", &f.name);
                            for a in &f.args {
                                elem(&mut o, "fluent-arg", a);
                            }
                            elem(&mut o, "fluent-value", &f.value);
                            o.push_str("</observed-fluent>");
                        }
                    }
                }
                o.push_str("</turn>");
            }
            ServerMessage::RoundEnd {
                instance,
                client,
                round_num,
                round_reward,
                turns_used,
                time_left,
                immediate_reward,
            } => {
                o.push_str("<round-end>");
                elem(&mut o, "instance-name", instance);
                elem(&mut o, "client-name", client);
                elem(&mut o, "round-num", &round_num.to_string());
                elem(&mut o, "round-reward", &d(*round_reward));
                elem(&mut o, "turns-used", &turns_used.to_string());
                elem(&mut o, "time-left", &time_left.to_string());
                elem(&mut o, "immediate-reward", &d(*immediate_reward));
                o.push_str("</round-end>");
            }
            ServerMessage::SessionEnd {
                instance,
                total_reward,
                rounds_used,
                client,
                session_id,
                time_left,
            } => {
                o.push_str("<session-end>");
                elem(&mut o, "instance-name", instance);
                elem(&mut o, "total-reward", &d(*total_reward));
                elem(&mut o, "rounds-used", &rounds_used.to_string());
                elem(&mut o, "client-name", client);
                elem(&mut o, "session-id", &session_id.to_string());
                elem(&mut o, "time-left", &time_left.to_string());
                o.push_str("</session-end>");
            }
            ServerMessage::ResourceNotification {
                time_left,
                memory_left,
            } => {
                o.push_str("<resource-notification>");
                elem(&mut o, "time-left", &d(*time_left));
                elem(&mut o, "memory-left", memory_left);
                o.push_str("</resource-notification>");
            }
            ServerMessage::Error { message } => elem(&mut o, "error", message),
        }
        o
    }

    pub fn encode(&self) -> Vec<u8> {
        let mut b = self.to_xml().into_bytes();
        b.push(0);
        b
    }

    /// The message as rddlsim sends it after a client's `<no-header/>`
    /// (PROST asks for this): without the declaration and without the NUL.
    /// The client finds the end of a message by its closing root tag.
    pub fn encode_without_header(&self) -> Vec<u8> {
        self.to_xml().as_bytes()[XML_DECL.len()..].to_vec()
    }
}

/// A parsed XML element: name, text and children (attributes are ignored,
/// as rddlsim ignores them).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Element {
    pub name: String,
    pub text: String,
    pub children: Vec<Element>,
}

impl Element {
    fn child(&self, name: &str) -> Option<&Element> {
        self.children.iter().find(|c| c.name == name)
    }
    fn children_named<'a>(&'a self, name: &'a str) -> impl Iterator<Item = &'a Element> + 'a {
        self.children.iter().filter(move |c| c.name == name)
    }
    fn text_of(&self, name: &'static str, element: &'static str) -> Result<String, DecodeError> {
        self.child(name)
            .map(|c| c.text.trim().to_string())
            .ok_or(DecodeError::Missing {
                element,
                missing: name,
            })
    }
    fn num<T: std::str::FromStr>(
        &self,
        name: &'static str,
        element: &'static str,
    ) -> Result<T, DecodeError> {
        let t = self.text_of(name, element)?;
        t.parse().map_err(|_| DecodeError::BadNumber {
            element: name.to_string(),
            text: t,
        })
    }
}

/// Deepest nesting the decoder accepts (rddlsim's messages nest 3 deep).
pub const MAX_DEPTH: usize = 32;

/// Parses one XML document (a declaration is optional; a trailing NUL is
/// ignored).
pub fn parse_xml(bytes: &[u8]) -> Result<Element, DecodeError> {
    let bytes = bytes.strip_suffix(&[0]).unwrap_or(bytes);
    let mut reader = quick_xml::Reader::from_reader(bytes);
    reader.config_mut().trim_text(false);
    let mut stack: Vec<Element> = Vec::new();
    let mut root: Option<Element> = None;
    let mut buf = Vec::new();
    let xml = |e: &dyn std::fmt::Display| DecodeError::Xml(e.to_string());
    loop {
        let ev = reader.read_event_into(&mut buf).map_err(|e| xml(&e))?;
        match ev {
            Event::Start(s) => {
                if root.is_some() {
                    return Err(DecodeError::Xml("content after the root element".into()));
                }
                if stack.len() >= MAX_DEPTH {
                    return Err(DecodeError::TooDeep(MAX_DEPTH));
                }
                stack.push(Element {
                    name: s.name().as_ref().to_string(),
                    ..Element::default()
                });
            }
            Event::Empty(s) => {
                let e = Element {
                    name: s.name().as_ref().to_string(),
                    ..Element::default()
                };
                match stack.last_mut() {
                    Some(p) => p.children.push(e),
                    None if root.is_none() => root = Some(e),
                    None => return Err(DecodeError::Xml("content after the root element".into())),
                }
            }
            Event::End(e) => {
                let name = e.name().as_ref().to_string();
                let done = stack
                    .pop()
                    .ok_or_else(|| DecodeError::Xml(format!("unmatched </{name}>")))?;
                if done.name != name {
                    return Err(DecodeError::Xml(format!(
                        "</{name}> closes <{}>",
                        done.name
                    )));
                }
                match stack.last_mut() {
                    Some(p) => p.children.push(done),
                    None => root = Some(done),
                }
            }
            Event::Text(t) => {
                // Entity references come as their own events.
                let s: &str = t.as_ref();
                if let Some(p) = stack.last_mut() {
                    p.text.push_str(s);
                } else if !s.trim().is_empty() {
                    return Err(DecodeError::Xml("text outside the root element".into()));
                }
            }
            Event::CData(t) => {
                if let Some(p) = stack.last_mut() {
                    p.text.push_str(t.as_ref());
                }
            }
            Event::GeneralRef(r) => {
                // An entity reference such as &amp; inside text.
                let name: String = AsRef::<str>::as_ref(&r).to_string();
                let text = match name.as_str() {
                    "amp" => "&".to_string(),
                    "lt" => "<".to_string(),
                    "gt" => ">".to_string(),
                    "quot" => "\"".to_string(),
                    "apos" => "'".to_string(),
                    n => match n
                        .strip_prefix("#x")
                        .and_then(|h| u32::from_str_radix(h, 16).ok())
                        .or_else(|| n.strip_prefix('#').and_then(|d| d.parse().ok()))
                        .and_then(char::from_u32)
                    {
                        Some(c) => c.to_string(),
                        None => return Err(DecodeError::Xml(format!("unknown entity &{n};"))),
                    },
                };
                if let Some(p) = stack.last_mut() {
                    p.text.push_str(&text);
                }
            }
            Event::Eof => break,
            Event::Decl(_) | Event::PI(_) | Event::Comment(_) | Event::DocType(_) => {}
        }
        buf.clear();
    }
    if !stack.is_empty() {
        return Err(DecodeError::Xml(format!(
            "<{}> is never closed",
            stack.last().map(|e| e.name.as_str()).unwrap_or("")
        )));
    }
    root.ok_or(DecodeError::Empty)
}

impl ClientMessage {
    pub fn decode(bytes: &[u8]) -> Result<ClientMessage, DecodeError> {
        let root = parse_xml(bytes)?;
        Self::from_element(&root)
    }

    pub fn from_element(root: &Element) -> Result<ClientMessage, DecodeError> {
        match root.name.as_str() {
            "session-request" => Ok(ClientMessage::SessionRequest {
                problem: root.text_of("problem-name", "session-request")?,
                client: root
                    .child("client-name")
                    .map(|c| c.text.trim().to_string())
                    .unwrap_or_default(),
                input_language: root.child("input-language").map(|c| c.text.trim().into()),
                no_header: root.child("no-header").is_some(),
            }),
            "round-request" => Ok(ClientMessage::RoundRequest {
                execute_policy: root.child("execute-policy").map(|c| c.text.trim().into()),
            }),
            "actions" => {
                let mut out = Vec::new();
                for a in root.children_named("action") {
                    out.push(ActionValue {
                        name: a.text_of("action-name", "action")?,
                        args: a
                            .children_named("action-arg")
                            .map(|c| c.text.trim().to_string())
                            .collect(),
                        value: a.text_of("action-value", "action")?,
                    });
                }
                Ok(ClientMessage::Actions(out))
            }
            "resource-request" => Ok(ClientMessage::ResourceRequest),
            other => Err(DecodeError::UnexpectedRoot {
                found: other.to_string(),
                expected: "session-request, round-request, actions or resource-request",
            }),
        }
    }
}

impl ServerMessage {
    pub fn decode(bytes: &[u8]) -> Result<ServerMessage, DecodeError> {
        let root = parse_xml(bytes)?;
        Self::from_element(&root)
    }

    pub fn from_element(r: &Element) -> Result<ServerMessage, DecodeError> {
        Ok(match r.name.as_str() {
            "session-init" => ServerMessage::SessionInit {
                task: r.text_of("task", "session-init")?,
                session_id: r.num("session-id", "session-init")?,
                num_rounds: r.num("num-rounds", "session-init")?,
                time_allowed: r.num("time-allowed", "session-init")?,
            },
            "round-init" => ServerMessage::RoundInit {
                round_num: r.num("round-num", "round-init")?,
                round_left: r.num("round-left", "round-init")?,
                time_left: r.num("time-left", "round-init")?,
            },
            "turn" => ServerMessage::Turn {
                turn_num: r.num("turn-num", "turn")?,
                time_left: r.num("time-left", "turn")?,
                immediate_reward: r.num("immediate-reward", "turn")?,
                observed: if r.child("no-observed-fluents").is_some() {
                    None
                } else {
                    let mut fs = Vec::new();
                    for f in r.children_named("observed-fluent") {
                        fs.push(FluentValue {
                            name: f.text_of("fluent-name", "observed-fluent")?,
                            args: f
                                .children_named("fluent-arg")
                                .map(|c| c.text.trim().to_string())
                                .collect(),
                            value: f.text_of("fluent-value", "observed-fluent")?,
                        });
                    }
                    Some(fs)
                },
            },
            "round-end" => ServerMessage::RoundEnd {
                instance: r.text_of("instance-name", "round-end")?,
                client: r.text_of("client-name", "round-end")?,
                round_num: r.num("round-num", "round-end")?,
                round_reward: r.num("round-reward", "round-end")?,
                turns_used: r.num("turns-used", "round-end")?,
                time_left: r.num("time-left", "round-end")?,
                immediate_reward: r.num("immediate-reward", "round-end")?,
            },
            "session-end" => ServerMessage::SessionEnd {
                instance: r.text_of("instance-name", "session-end")?,
                total_reward: r.num("total-reward", "session-end")?,
                rounds_used: r.num("rounds-used", "session-end")?,
                client: r.text_of("client-name", "session-end")?,
                session_id: r.num("session-id", "session-end")?,
                time_left: r.num("time-left", "session-end")?,
            },
            "resource-notification" => ServerMessage::ResourceNotification {
                time_left: r.num("time-left", "resource-notification")?,
                memory_left: r.text_of("memory-left", "resource-notification")?,
            },
            "error" => ServerMessage::Error {
                message: r.text.clone(),
            },
            other => {
                return Err(DecodeError::UnexpectedRoot {
                    found: other.to_string(),
                    expected: "a server message",
                })
            }
        })
    }
}

/// What [`Framer::next_frame`] found.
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

/// Normalises an action or fluent name as rddlsim matches them: case
/// folded, `_` and `-` the same.
pub fn normalize_name(s: &str) -> String {
    s.trim().to_lowercase().replace('_', "-")
}
