//! mdpsim's protocol (IPPC 2004–2008, PPDDL planners): its messages for
//! both directions and their XML as mdpsim writes them. Framing is bare
//! elements (no declaration, no NUL; a message ends where its root closes,
//! which [`crate::Framer`] finds); the server ends each message with a
//! newline. `../shared/design/protocol.md` describes it; the transcripts in
//! `../shared/reference/transcripts/` show it.
//!
//! Invariant: `decode(encode(m)) == m` for every message of both
//! directions (a test).

use crate::xml::{elem, parse_xml, DecodeError, Element};
use std::fmt::Write;

/// A ground atom or action: a name and its terms.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Atom {
    pub name: String,
    pub terms: Vec<String>,
}

impl std::fmt::Display for Atom {
    /// As mdpsim names atoms in its errors: `(move-car l-1-1 l-1-2)`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "({}", self.name)?;
        for t in &self.terms {
            write!(f, " {t}")?;
        }
        write!(f, ")")
    }
}

/// A state as mdpsim sends it: its true atoms (static predicates left
/// out), its numeric fluents (the cumulative `reward` among them), and
/// whether it satisfies the goal.
#[derive(Clone, Debug, PartialEq)]
pub struct State {
    pub is_goal: bool,
    pub atoms: Vec<Atom>,
    pub fluents: Vec<(Atom, f64)>,
}

/// What an mdpsim client sends.
#[derive(Clone, Debug, PartialEq)]
pub enum Client {
    /// `<session-request><name>client</name><problem>p</problem></session-request>`.
    SessionRequest {
        client: String,
        problem: String,
    },
    RoundRequest,
    /// `<act><action>…</action></act>`; `None` for `<act/>`, which relplan
    /// takes as doing nothing this turn (mdpsim has no such action).
    Act(Option<Atom>),
    /// `<done/>`: the client ends the round.
    Done,
}

/// What an mdpsim server sends.
#[derive(Clone, Debug, PartialEq)]
pub enum Server {
    SessionInit {
        session_id: u64,
        rounds: u64,
        allowed_time: u64,
        allowed_turns: u64,
    },
    RoundInit {
        session_id: u64,
        round: u64,
        time_left: i64,
        rounds_left: u64,
    },
    State(State),
    EndRound {
        session_id: u64,
        round: u64,
        state: State,
        goal_reached: bool,
        time_spent: u64,
        turns_used: u64,
    },
    EndSession {
        session_id: u64,
        rounds: u64,
        failed: u64,
        successes: u64,
        /// Mean time and turns of the successful rounds (absent when none
        /// succeeded).
        time_average: Option<f64>,
        turn_average: Option<f64>,
        /// The mean over the rounds of the final `reward`.
        metric_average: f64,
    },
    Error(String),
}

/// A number as mdpsim's C++ streams write it (`%g`: six significant
/// digits, no trailing zeros).
pub fn format_number(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return if x.is_nan() {
            "nan".into()
        } else if x.is_infinite() {
            if x > 0.0 { "inf" } else { "-inf" }.into()
        } else {
            "0".into()
        };
    }
    let exp = x.abs().log10().floor() as i32;
    let trim = |s: String| -> String {
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    };
    // %g: scientific when the exponent is below -4 or at least the precision.
    let sci = format!("{:.5e}", x);
    let (mant, e) = sci.split_once('e').unwrap_or((&sci, "0"));
    let e: i32 = e.parse().unwrap_or(exp);
    if !(-4..6).contains(&e) {
        let sign = if e < 0 { '-' } else { '+' };
        format!("{}e{sign}{:02}", trim(mant.to_string()), e.abs())
    } else {
        let decimals = (5 - e).max(0) as usize;
        trim(format!("{:.*}", decimals, x))
    }
}

fn atom_xml(o: &mut String, tag: &str, name_tag: &str, a: &Atom) {
    let _ = write!(o, "<{tag}>");
    elem(o, name_tag, &a.name);
    for t in &a.terms {
        elem(o, "term", t);
    }
    let _ = write!(o, "</{tag}>");
}

fn state_xml(o: &mut String, s: &State) {
    o.push_str("<state>");
    if s.is_goal {
        o.push_str("<is-goal/>");
    }
    for a in &s.atoms {
        atom_xml(o, "atom", "predicate", a);
    }
    for (f, v) in &s.fluents {
        o.push_str("<fluent>");
        elem(o, "function", &f.name);
        for t in &f.terms {
            elem(o, "term", t);
        }
        elem(o, "value", &format_number(*v));
        o.push_str("</fluent>");
    }
    o.push_str("</state>");
}

fn read_atom(
    e: &Element,
    name_tag: &'static str,
    element: &'static str,
) -> Result<Atom, DecodeError> {
    Ok(Atom {
        name: e.text_of(name_tag, element)?,
        terms: e
            .children_named("term")
            .map(|t| t.text.trim().to_string())
            .collect(),
    })
}

fn read_state(e: &Element) -> Result<State, DecodeError> {
    let mut s = State {
        is_goal: e.child("is-goal").is_some(),
        atoms: Vec::new(),
        fluents: Vec::new(),
    };
    for c in &e.children {
        match c.name.as_str() {
            "atom" => s.atoms.push(read_atom(c, "predicate", "atom")?),
            "fluent" => {
                let f = read_atom(c, "function", "fluent")?;
                s.fluents.push((f, c.num("value", "fluent")?));
            }
            _ => {}
        }
    }
    Ok(s)
}

impl Client {
    /// The message's root element name.
    pub fn root(&self) -> &'static str {
        match self {
            Client::SessionRequest { .. } => "session-request",
            Client::RoundRequest => "round-request",
            Client::Act(_) => "act",
            Client::Done => "done",
        }
    }

    pub fn to_xml(&self) -> String {
        let mut o = String::new();
        match self {
            Client::SessionRequest { client, problem } => {
                o.push_str("<session-request>");
                elem(&mut o, "name", client);
                elem(&mut o, "problem", problem);
                o.push_str("</session-request>");
            }
            Client::RoundRequest => o.push_str("<round-request/>"),
            Client::Act(None) => o.push_str("<act/>"),
            Client::Act(Some(a)) => {
                o.push_str("<act>");
                atom_xml(&mut o, "action", "name", a);
                o.push_str("</act>");
            }
            Client::Done => o.push_str("<done/>"),
        }
        o
    }

    pub fn encode(&self) -> Vec<u8> {
        self.to_xml().into_bytes()
    }

    pub fn decode(bytes: &[u8]) -> Result<Client, DecodeError> {
        Self::from_element(&parse_xml(bytes)?)
    }

    pub fn from_element(root: &Element) -> Result<Client, DecodeError> {
        match root.name.as_str() {
            "session-request" => Ok(Client::SessionRequest {
                client: root
                    .child("name")
                    .map(|c| c.text.trim().to_string())
                    .unwrap_or_default(),
                problem: root.text_of("problem", "session-request")?,
            }),
            "round-request" => Ok(Client::RoundRequest),
            "act" => match root.child("action") {
                Some(a) => Ok(Client::Act(Some(read_atom(a, "name", "action")?))),
                None => Ok(Client::Act(None)),
            },
            "done" => Ok(Client::Done),
            other => Err(DecodeError::UnexpectedRoot {
                found: other.to_string(),
                expected: "session-request, round-request, act or done",
            }),
        }
    }

    /// Whether a parsed session request is mdpsim's (`<problem>`) rather
    /// than rddlsim's (`<problem-name>`): how a server tells the two
    /// protocols apart on a connection's first message.
    pub fn is_mdpsim_session_request(root: &Element) -> bool {
        root.name == "session-request"
            && root.child("problem").is_some()
            && root.child("problem-name").is_none()
    }
}

impl Server {
    pub fn to_xml(&self) -> String {
        let mut o = String::new();
        match self {
            Server::SessionInit {
                session_id,
                rounds,
                allowed_time,
                allowed_turns,
            } => {
                o.push_str("<session-init>");
                elem(&mut o, "sessionID", &session_id.to_string());
                o.push_str("<setting>");
                elem(&mut o, "rounds", &rounds.to_string());
                elem(&mut o, "allowed-time", &allowed_time.to_string());
                elem(&mut o, "allowed-turns", &allowed_turns.to_string());
                o.push_str("</setting></session-init>");
            }
            Server::RoundInit {
                session_id,
                round,
                time_left,
                rounds_left,
            } => {
                o.push_str("<round-init>");
                elem(&mut o, "sessionID", &session_id.to_string());
                elem(&mut o, "round", &round.to_string());
                elem(&mut o, "time-left", &time_left.to_string());
                elem(&mut o, "rounds-left", &rounds_left.to_string());
                o.push_str("</round-init>");
            }
            Server::State(s) => state_xml(&mut o, s),
            Server::EndRound {
                session_id,
                round,
                state,
                goal_reached,
                time_spent,
                turns_used,
            } => {
                o.push_str("<end-round>");
                elem(&mut o, "sessionID", &session_id.to_string());
                elem(&mut o, "round", &round.to_string());
                state_xml(&mut o, state);
                if *goal_reached {
                    o.push_str("<goal-reached/>");
                }
                elem(&mut o, "time-spent", &time_spent.to_string());
                elem(&mut o, "turns-used", &turns_used.to_string());
                o.push_str("</end-round>");
            }
            Server::EndSession {
                session_id,
                rounds,
                failed,
                successes,
                time_average,
                turn_average,
                metric_average,
            } => {
                o.push_str("<end-session>");
                elem(&mut o, "sessionID", &session_id.to_string());
                elem(&mut o, "rounds", &rounds.to_string());
                o.push_str("<goals>");
                elem(&mut o, "failed", &failed.to_string());
                o.push_str("<reached>");
                elem(&mut o, "successes", &successes.to_string());
                if let Some(t) = time_average {
                    elem(&mut o, "time-average", &format_number(*t));
                }
                if let Some(t) = turn_average {
                    elem(&mut o, "turn-average", &format_number(*t));
                }
                o.push_str("</reached></goals>");
                elem(&mut o, "metric-average", &format_number(*metric_average));
                o.push_str("</end-session>");
            }
            Server::Error(m) => elem(&mut o, "error", m),
        }
        o
    }

    /// The message and its newline.
    pub fn encode(&self) -> Vec<u8> {
        let mut b = self.to_xml().into_bytes();
        b.push(b'\n');
        b
    }

    pub fn decode(bytes: &[u8]) -> Result<Server, DecodeError> {
        let r = parse_xml(bytes)?;
        const E: &str = "an mdpsim server message";
        Ok(match r.name.as_str() {
            "session-init" => {
                let s = r.child("setting").ok_or(DecodeError::Missing {
                    element: "session-init",
                    missing: "setting",
                })?;
                Server::SessionInit {
                    session_id: r.num("sessionID", "session-init")?,
                    rounds: s.num("rounds", "setting")?,
                    allowed_time: s.num("allowed-time", "setting")?,
                    allowed_turns: s.num("allowed-turns", "setting")?,
                }
            }
            "round-init" => Server::RoundInit {
                session_id: r.num("sessionID", "round-init")?,
                round: r.num("round", "round-init")?,
                time_left: r.num("time-left", "round-init")?,
                rounds_left: r.num("rounds-left", "round-init")?,
            },
            "state" => Server::State(read_state(&r)?),
            "end-round" => Server::EndRound {
                session_id: r.num("sessionID", "end-round")?,
                round: r.num("round", "end-round")?,
                state: read_state(r.child("state").ok_or(DecodeError::Missing {
                    element: "end-round",
                    missing: "state",
                })?)?,
                goal_reached: r.child("goal-reached").is_some(),
                time_spent: r.num("time-spent", "end-round")?,
                turns_used: r.num("turns-used", "end-round")?,
            },
            "end-session" => {
                let g = r.child("goals").ok_or(DecodeError::Missing {
                    element: "end-session",
                    missing: "goals",
                })?;
                let reached = g.child("reached").ok_or(DecodeError::Missing {
                    element: "goals",
                    missing: "reached",
                })?;
                Server::EndSession {
                    session_id: r.num("sessionID", "end-session")?,
                    rounds: r.num("rounds", "end-session")?,
                    failed: g.num("failed", "goals")?,
                    successes: reached.num("successes", "reached")?,
                    time_average: reached
                        .child("time-average")
                        .map(|_| reached.num("time-average", "reached"))
                        .transpose()?,
                    turn_average: reached
                        .child("turn-average")
                        .map(|_| reached.num("turn-average", "reached"))
                        .transpose()?,
                    metric_average: r.num("metric-average", "end-session")?,
                }
            }
            "error" => Server::Error(r.text.trim().to_string()),
            other => {
                return Err(DecodeError::UnexpectedRoot {
                    found: other.to_string(),
                    expected: E,
                })
            }
        })
    }
}
