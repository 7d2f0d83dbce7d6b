//! The messages of both directions, each with its XML: what rddlsim
//! writes (`to_xml`) and what it accepts (`from_element`), side by side so
//! that a message's two forms are read and changed together.

use crate::xml::{elem, java_double, parse_xml, DecodeError, Element};
use crate::XML_DECL;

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

impl ClientMessage {
    /// The message's root element name.
    pub fn root(&self) -> &'static str {
        match self {
            ClientMessage::SessionRequest { .. } => "session-request",
            ClientMessage::RoundRequest { .. } => "round-request",
            ClientMessage::Actions(_) => "actions",
            ClientMessage::ResourceRequest => "resource-request",
        }
    }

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
