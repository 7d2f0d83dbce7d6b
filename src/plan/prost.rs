//! PROST's planner strings, as its users write them:
//! `[PROST -s 1 -se [IPC2014 -t 0.5]]`, or a search engine alone
//! (`[IPC2011]`, `[THTS -act [UCB1] -out [UMC] -backup [PB] -init [Expand -h [IDS]]]`).
//! They are read with PROST's own rules (a bracketed name and `-param value`
//! pairs, a value a word or a bracketed spec; the shortcuts IPC2011,
//! IPC2014, UCT, UCTStar and DP-UCT expand to PROST's THTS settings, and
//! parameters after a shortcut override its own), then mapped onto
//! relplan's THTS [`Config`]. What relplan does not implement is refused
//! by name (MaxUCT's `-backup [MaxMC]`, BFS action selection, Monte-Carlo
//! outcomes with partial Bellman backups, ...), never silently dropped.
//!
//! Written by hand: the syntax is PROST's own (no crate reads it), and
//! small.

use crate::thts::{Backup, Config, Initializer, Recommendation};
use std::time::Duration;

/// A bracketed spec: its name and parameters in order.
#[derive(Clone, Debug, PartialEq)]
pub struct Spec {
    pub name: String,
    pub params: Vec<(String, Value)>,
}

/// A parameter's value.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    Word(String),
    Spec(Spec),
}

impl std::fmt::Display for Value {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Value::Word(w) => f.write_str(w),
            Value::Spec(s) => write!(f, "{s}"),
        }
    }
}

impl std::fmt::Display for Spec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "[{}", self.name)?;
        for (p, v) in &self.params {
            write!(f, " {p} {v}")?;
        }
        write!(f, "]")
    }
}

/// Why a planner string cannot be used.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ProstError {
    #[error("not a PROST planner string: {0}")]
    Syntax(String),
    #[error("{0} is PROST's, and relplan does not implement it")]
    Unsupported(String),
    #[error("`{param}` takes {expected}, not `{value}`")]
    BadValue {
        param: String,
        expected: &'static str,
        value: String,
    },
}

/// Whether a `--planner` argument is a PROST string rather than a name.
pub fn is_prost_string(s: &str) -> bool {
    s.trim_start().starts_with('[')
}

/// Parses one bracketed spec (the whole string).
pub fn parse(s: &str) -> Result<Spec, ProstError> {
    let tokens = tokenize(s);
    let mut pos = 0;
    let spec = parse_spec(&tokens, &mut pos)?;
    if pos != tokens.len() {
        return Err(ProstError::Syntax(format!(
            "`{}` after the closing `]`",
            tokens[pos..].join(" ")
        )));
    }
    Ok(spec)
}

fn tokenize(s: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut word = String::new();
    for c in s.chars() {
        if c == '[' || c == ']' || c.is_whitespace() {
            if !word.is_empty() {
                out.push(std::mem::take(&mut word));
            }
            if !c.is_whitespace() {
                out.push(c.to_string());
            }
        } else {
            word.push(c);
        }
    }
    if !word.is_empty() {
        out.push(word);
    }
    out
}

fn parse_spec(t: &[String], pos: &mut usize) -> Result<Spec, ProstError> {
    if t.get(*pos).map(String::as_str) != Some("[") {
        return Err(ProstError::Syntax("a spec starts with `[`".into()));
    }
    *pos += 1;
    let name = match t.get(*pos) {
        Some(n) if n != "[" && n != "]" && !n.starts_with('-') => n.clone(),
        _ => return Err(ProstError::Syntax("a name after `[`".into())),
    };
    *pos += 1;
    let mut params = Vec::new();
    loop {
        match t.get(*pos).map(String::as_str) {
            Some("]") => {
                *pos += 1;
                return Ok(Spec { name, params });
            }
            Some(p) if p.starts_with('-') => {
                let p = p.to_string();
                *pos += 1;
                let v = match t.get(*pos).map(String::as_str) {
                    Some("[") => Value::Spec(parse_spec(t, pos)?),
                    Some("]") | None => {
                        return Err(ProstError::Syntax(format!("`{p}` has no value")))
                    }
                    Some(w) => {
                        *pos += 1;
                        Value::Word(w.to_string())
                    }
                };
                params.push((p, v));
            }
            Some(other) => {
                return Err(ProstError::Syntax(format!(
                    "`{other}` in [{name} …] where a `-parameter` was expected"
                )))
            }
            None => return Err(ProstError::Syntax(format!("[{name} … is never closed"))),
        }
    }
}

/// A planner string's settings: the THTS configuration and the seed
/// (`-s`), if it gives one.
#[derive(Clone, Debug)]
pub struct Settings {
    pub config: Config,
    pub seed: Option<u64>,
}

/// PROST's shortcut for a search engine, expanded as PROST expands it
/// (`search_engine.cc`), or the spec itself.
fn expand(se: &Spec) -> Result<Spec, ProstError> {
    let prefix = match se.name.as_str() {
        "IPC2011" => "[THTS -act [UCB1] -out [MC] -backup [MC] -init [Expand -h [IDS -sd 15] -iv 5 -hw 1.0] -ndn H -sd 15]",
        "IPC2014" => "[THTS -act [UCB1] -out [UMC] -backup [PB] -init [Expand -h [IDS]]]",
        "UCT" => "[THTS -act [UCB1] -out [MC] -backup [MC]]",
        "UCTStar" => "[THTS -act [UCB1] -out [UMC] -backup [PB]]",
        "DP-UCT" => "[THTS -act [UCB1] -out [UMC] -backup [PB] -ndn H]",
        "MaxUCT" => {
            return Err(ProstError::Unsupported(
                "MaxUCT (its -backup [MaxMC], MaxMonteCarlo)".into(),
            ))
        }
        "BFS" => return Err(ProstError::Unsupported("BFS (its -act [BFS])".into())),
        "THTS" => return Ok(se.clone()),
        "IDS" | "DFS" | "MLS" | "Uniform" | "RandomWalk" => {
            return Err(ProstError::Unsupported(format!(
                "the search engine {} on its own (relplan runs it only as THTS's initializer)",
                se.name
            )))
        }
        other => return Err(ProstError::Unsupported(format!("the search engine `{other}`"))),
    };
    let mut s = parse(prefix)?;
    s.params.extend(se.params.iter().cloned());
    Ok(s)
}

fn word<'a>(p: &str, v: &'a Value, expected: &'static str) -> Result<&'a str, ProstError> {
    match v {
        Value::Word(w) => Ok(w),
        Value::Spec(s) => Err(ProstError::BadValue {
            param: p.into(),
            expected,
            value: s.to_string(),
        }),
    }
}

fn spec<'a>(p: &str, v: &'a Value, expected: &'static str) -> Result<&'a Spec, ProstError> {
    match v {
        Value::Spec(s) => Ok(s),
        Value::Word(w) => Err(ProstError::BadValue {
            param: p.into(),
            expected,
            value: w.clone(),
        }),
    }
}

fn number<T: std::str::FromStr>(
    p: &str,
    v: &Value,
    expected: &'static str,
) -> Result<T, ProstError> {
    let w = word(p, v, expected)?;
    w.parse().map_err(|_| ProstError::BadValue {
        param: p.into(),
        expected,
        value: w.into(),
    })
}

fn flag(p: &str, v: &Value) -> Result<bool, ProstError> {
    match word(p, v, "0 or 1")? {
        "0" => Ok(false),
        "1" => Ok(true),
        w => Err(ProstError::BadValue {
            param: p.into(),
            expected: "0 or 1",
            value: w.into(),
        }),
    }
}

/// Maps a planner string onto `base` (the budgets and settings given
/// otherwise; the string's own settings win).
pub fn settings(s: &str, base: &Config) -> Result<Settings, ProstError> {
    let top = parse(s)?;
    let mut seed = None;
    let se = if top.name == "PROST" {
        let mut se = None;
        for (p, v) in &top.params {
            match p.as_str() {
                "-s" => seed = Some(number(p, v, "a seed (a whole number)")?),
                "-se" => se = Some(spec(p, v, "a search engine, such as [IPC2014]")?.clone()),
                // Logging is RUST_LOG's here; the level changes no choice.
                "-log" => {}
                "-ram" | "-bit" | "-tm" => {
                    return Err(ProstError::Unsupported(format!("PROST's `{p} {v}`")))
                }
                _ => return Err(ProstError::Unsupported(format!("PROST's `{p}`"))),
            }
        }
        se.ok_or_else(|| ProstError::Syntax("[PROST …] without -se [search engine]".into()))?
    } else {
        top
    };
    let thts = expand(&se)?;
    let mut c = base.clone();
    // PROST's THTS defaults where the string does not say: one new node
    // per trial, UCB1, Monte-Carlo outcomes and backups, expected best arm.
    c.new_nodes_per_trial = Some(1);
    c.max_search_depth = None;
    c.backup = Backup::MonteCarlo;
    c.recommend = Recommendation::BestValue;
    let mut outcomes = "MC".to_string();
    for (p, v) in &thts.params {
        match p.as_str() {
            "-act" => {
                let a = spec(p, v, "an action selection, such as [UCB1]")?;
                if a.name != "UCB1" {
                    return Err(ProstError::Unsupported(format!("-act [{}]", a.name)));
                }
                for (q, w) in &a.params {
                    match q.as_str() {
                        "-ef" | "-e" => c.exploration = number(q, w, "a number")?,
                        _ => return Err(ProstError::Unsupported(format!("UCB1's `{q}`"))),
                    }
                }
            }
            "-out" => {
                let o = spec(p, v, "an outcome selection, [MC] or [UMC]")?;
                match o.name.as_str() {
                    "MC" | "UMC" if o.params.is_empty() => outcomes = o.name.clone(),
                    _ => return Err(ProstError::Unsupported(format!("-out {o}"))),
                }
            }
            "-backup" => {
                let b = spec(p, v, "a backup function, [MC] or [PB]")?;
                c.backup = match (b.name.as_str(), b.params.is_empty()) {
                    ("MC", true) => Backup::MonteCarlo,
                    ("PB", true) => Backup::PartialBellman,
                    ("MaxMC", _) => {
                        return Err(ProstError::Unsupported(
                            "-backup [MaxMC] (MaxMonteCarlo)".into(),
                        ))
                    }
                    _ => return Err(ProstError::Unsupported(format!("-backup {b}"))),
                };
            }
            "-init" => init(
                spec(p, v, "an initializer, such as [Expand -h [IDS]]")?,
                &mut c,
            )?,
            "-rec" => {
                let r = spec(p, v, "a recommendation, [EXPH] or [MPA]")?;
                c.recommend = match r.name.as_str() {
                    "EXPH" => Recommendation::BestValue,
                    "MPA" => Recommendation::MostVisited,
                    _ => return Err(ProstError::Unsupported(format!("-rec {r}"))),
                };
            }
            "-ndn" => {
                c.new_nodes_per_trial = match word(p, v, "a count or H")? {
                    "H" => None,
                    _ => Some(number(p, v, "a count or H")?),
                }
            }
            "-sd" => c.max_search_depth = Some(number(p, v, "a depth")?),
            "-t" => {
                let t: f64 = number(p, v, "seconds")?;
                if !(t >= 0.0 && t.is_finite()) {
                    return Err(ProstError::BadValue {
                        param: p.into(),
                        expected: "seconds",
                        value: t.to_string(),
                    });
                }
                c.time_per_decision = (t > 0.0).then(|| Duration::from_secs_f64(t));
            }
            "-r" => c.iterations = Some(number(p, v, "a number of trials")?),
            "-T" => match word(p, v, "TIME, TRIALS or TIME_AND_TRIALS")? {
                "TIME" => c.iterations = None,
                "TRIALS" => c.time_per_decision = None,
                "TIME_AND_TRIALS" => {}
                w => {
                    return Err(ProstError::BadValue {
                        param: p.into(),
                        expected: "TIME, TRIALS or TIME_AND_TRIALS",
                        value: w.into(),
                    })
                }
            },
            "-uc" => c.ids_cache = flag(p, v)?,
            "-rld" => c.reward_locks = flag(p, v)?,
            // relplan keeps what it found about reward locks either way.
            "-crl" => {
                flag(p, v)?;
            }
            _ => return Err(ProstError::Unsupported(format!("THTS's `{p}`"))),
        }
    }
    // relplan's outcome selection goes with its backup: Monte-Carlo
    // outcomes under Monte-Carlo backups, unsolved ones (UMC) under
    // partial Bellman backups.
    match (outcomes.as_str(), c.backup) {
        ("MC", Backup::PartialBellman) => {
            return Err(ProstError::Unsupported(
                "-out [MC] with -backup [PB] (relplan samples unsolved outcomes, UMC, under partial Bellman backups)".into(),
            ))
        }
        ("UMC", Backup::MonteCarlo) => {
            return Err(ProstError::Unsupported(
                "-out [UMC] with -backup [MC] (relplan samples every outcome, MC, under Monte-Carlo backups)".into(),
            ))
        }
        _ => {}
    }
    Ok(Settings { config: c, seed })
}

/// `-init [Expand -h [IDS -sd 15] -iv 5 -hw 1.0]` and its kin.
fn init(i: &Spec, c: &mut Config) -> Result<(), ProstError> {
    if i.name != "Expand" && i.name != "Single" {
        return Err(ProstError::Unsupported(format!("-init [{}]", i.name)));
    }
    if i.name == "Single" {
        // Single initializes the chosen action only; relplan gives every
        // action of a new node its value (Expand).
        return Err(ProstError::Unsupported(
            "-init [Single …] (relplan initializes every action of a new node, as Expand does)"
                .into(),
        ));
    }
    c.init = Initializer::None;
    for (p, v) in &i.params {
        match p.as_str() {
            "-h" => {
                let h = spec(p, v, "a heuristic, such as [IDS]")?;
                c.init = match h.name.as_str() {
                    "IDS" => Initializer::Ids,
                    "RandomWalk" => Initializer::RandomWalk,
                    "Uniform" => Initializer::None,
                    other => return Err(ProstError::Unsupported(format!("-h [{other}]"))),
                };
                for (q, w) in &h.params {
                    match (h.name.as_str(), q.as_str()) {
                        ("IDS", "-sd") => c.ids_max_depth = number(q, w, "a depth")?,
                        ("IDS", "-uc") => c.ids_cache = flag(q, w)?,
                        _ => return Err(ProstError::Unsupported(format!("{}'s `{q}`", h.name))),
                    }
                }
            }
            "-iv" => c.init_weight = number(p, v, "a number of visits")?,
            "-hw" => c.heuristic_weight = number(p, v, "a weight")?,
            _ => return Err(ProstError::Unsupported(format!("the initializer's `{p}`"))),
        }
    }
    Ok(())
}
