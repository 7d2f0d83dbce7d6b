//! Between the protocol's names and values and a grounded task: the state
//! as a turn carries it, actions as a client sends them, and the task text
//! of session-init.

use super::{normalize_name, ActionValue, FluentValue};
use base64::Engine;
use relplan_task::ground::{Fluent, GroundTask, Range};
use std::collections::HashMap;

/// The value of a fluent as rddlsim writes it: `true`/`false`, ints as
/// `5`, reals as Java doubles, objects by name, enum values with `@`.
pub fn format_value(task: &GroundTask, range: &Range, v: f64) -> String {
    match range {
        Range::Real => super::java_double(v),
        _ => task.format_value(range, v),
    }
}

/// Every ground state fluent and its value, as a turn carries them.
pub fn state_fluents(task: &GroundTask, state: &[f64]) -> Vec<FluentValue> {
    fluent_values(task, &task.state, state)
}

/// Observation fluents (POMDP turns after the first).
pub fn observ_fluents(task: &GroundTask, observ: &[f64]) -> Vec<FluentValue> {
    fluent_values(task, &task.observs, observ)
}

fn fluent_values(task: &GroundTask, fluents: &[Fluent], values: &[f64]) -> Vec<FluentValue> {
    fluents
        .iter()
        .zip(values)
        .map(|(f, &v)| FluentValue {
            name: f.fluent.clone(),
            args: f.args.clone(),
            value: format_value(task, &f.range, v),
        })
        .collect()
}

/// The non-default actions of an action vector, as a client sends them.
pub fn actions_message(task: &GroundTask, actions: &[f64]) -> Vec<ActionValue> {
    task.actions
        .iter()
        .zip(actions)
        .filter(|(f, &v)| v != f.default)
        .map(|(f, &v)| ActionValue {
            name: f.fluent.clone(),
            args: f.args.clone(),
            value: format_value(task, &f.range, v),
        })
        .collect()
}

/// Why one sent action was not applied.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ActionError {
    #[error("unknown action `{0}`")]
    UnknownName(String),
    #[error("`{name}` takes {expected} argument(s), {given} given")]
    WrongArity {
        name: String,
        expected: usize,
        given: usize,
    },
    #[error("`{name}` has no grounding with arguments ({args})")]
    UnknownObject { name: String, args: String },
    #[error("`{value}` is not a {range} value for `{name}`")]
    BadValue {
        name: String,
        value: String,
        range: String,
    },
}

/// Reads clients' actions into action vectors, and turns' fluents into
/// states, by name.
pub struct Names {
    /// Normalised action name → (arity, ground index by args).
    actions: HashMap<String, (usize, HashMap<Vec<String>, usize>)>,
    state: HashMap<(String, Vec<String>), usize>,
    symbols: HashMap<String, usize>,
}

impl Names {
    pub fn new(task: &GroundTask) -> Names {
        let mut actions: HashMap<String, (usize, HashMap<Vec<String>, usize>)> = HashMap::new();
        for (i, a) in task.actions.iter().enumerate() {
            let e = actions
                .entry(normalize_name(&a.fluent))
                .or_insert_with(|| (a.args.len(), HashMap::new()));
            e.1.insert(a.args.clone(), i);
        }
        // Pruned actions (never legal) still have a name and an arity.
        for p in &task.pruned_actions {
            let (name, args) = split_ground_name(p);
            actions
                .entry(normalize_name(&name))
                .or_insert_with(|| (args.len(), HashMap::new()));
        }
        let state = task
            .state
            .iter()
            .enumerate()
            .map(|(i, f)| ((normalize_name(&f.fluent), f.args.clone()), i))
            .collect();
        let symbols = task
            .symbols
            .iter()
            .enumerate()
            .map(|(i, s)| (s.clone(), i))
            .collect();
        Names {
            actions,
            state,
            symbols,
        }
    }

    fn parse_value(&self, f: &Fluent, text: &str) -> Option<f64> {
        let t = text.trim();
        match &f.range {
            // rddlsim reads `true` in any case as true and anything else as
            // false; a value that is neither `true` nor `false` is refused
            // here, since it is almost surely a client's mistake.
            Range::Bool if t.eq_ignore_ascii_case("true") => Some(1.0),
            Range::Bool if t.eq_ignore_ascii_case("false") => Some(0.0),
            Range::Bool => None,
            Range::Int => t.parse::<i64>().ok().map(|v| v as f64),
            Range::Real => t.parse::<f64>().ok().filter(|v| v.is_finite()),
            Range::Object(_) => self.symbols.get(strip_dollar(t)).map(|&i| i as f64),
            Range::Enum(_) => self.symbols.get(t).map(|&i| i as f64),
        }
    }

    /// Each sent action's ground index and value, or why it has none.
    /// Object arguments and values may carry rddlsim's `$` prefix
    /// (`<action-arg>$c1</action-arg>`), which rddlsim strips.
    pub fn resolve(
        &self,
        task: &GroundTask,
        sent: &[ActionValue],
    ) -> Vec<Result<(usize, f64), ActionError>> {
        sent.iter().map(|a| self.resolve_one(task, a)).collect()
    }

    fn resolve_one(&self, task: &GroundTask, a: &ActionValue) -> Result<(usize, f64), ActionError> {
        let Some((arity, by_args)) = self.actions.get(&normalize_name(&a.name)) else {
            return Err(ActionError::UnknownName(a.name.clone()));
        };
        if a.args.len() != *arity {
            return Err(ActionError::WrongArity {
                name: a.name.clone(),
                expected: *arity,
                given: a.args.len(),
            });
        }
        let found = if a.args.iter().any(|x| x.starts_with('$')) {
            let bare: Vec<String> = a.args.iter().map(|x| strip_dollar(x).to_string()).collect();
            by_args.get(&bare)
        } else {
            by_args.get(&a.args)
        };
        let Some(&i) = found else {
            return Err(ActionError::UnknownObject {
                name: a.name.clone(),
                args: a.args.join(", "),
            });
        };
        let f = &task.actions[i];
        match self.parse_value(f, &a.value) {
            Some(v) => Ok((i, v)),
            None => Err(ActionError::BadValue {
                name: a.name.clone(),
                value: a.value.clone(),
                range: format!("{:?}", f.range).to_lowercase(),
            }),
        }
    }

    /// Applies the sent actions to `out` (which starts as noop): every
    /// problem is returned, and a problem leaves that action unapplied. An
    /// action sent twice takes its last value.
    pub fn read_actions(
        &self,
        task: &GroundTask,
        sent: &[ActionValue],
        out: &mut [f64],
    ) -> Vec<ActionError> {
        let mut errors = Vec::new();
        for r in self.resolve(task, sent) {
            match r {
                Ok((i, v)) => out[i] = v,
                Err(e) => errors.push(e),
            }
        }
        errors
    }

    /// The state a turn describes; fluents it does not mention keep the
    /// values in `out`. Returns the names it could not read.
    pub fn read_state(
        &self,
        task: &GroundTask,
        fluents: &[FluentValue],
        out: &mut [f64],
    ) -> Vec<String> {
        let mut bad = Vec::new();
        for f in fluents {
            let key = (normalize_name(&f.name), f.args.clone());
            match self.state.get(&key) {
                Some(&i) => match self.parse_value(&task.state[i], &f.value) {
                    Some(v) => out[i] = v,
                    None => bad.push(format!("{}({}) = {}", f.name, f.args.join(", "), f.value)),
                },
                None => {
                    // Constant state fluents are folded away by grounding;
                    // a value for one is no error.
                    let name = format!("{}({})", f.name, f.args.join(","));
                    if !task.state.iter().any(|s| s.name.replace(' ', "") == name) {
                        continue;
                    }
                    bad.push(name);
                }
            }
        }
        bad
    }
}

/// An object named as RDDL expressions name it (`$c1`) → its name (`c1`).
fn strip_dollar(s: &str) -> &str {
    s.strip_prefix('$').unwrap_or(s)
}

/// `reboot(c1, c2)` → (`reboot`, [`c1`, `c2`]).
pub fn split_ground_name(s: &str) -> (String, Vec<String>) {
    match s.split_once('(') {
        Some((n, rest)) => (
            n.to_string(),
            rest.trim_end_matches(')')
                .split(',')
                .map(|a| a.trim().to_string())
                .filter(|a| !a.is_empty())
                .collect(),
        ),
        None => (s.to_string(), Vec::new()),
    }
}

/// The task of session-init: base64 of the domain text, two newlines, the
/// instance text and a newline.
pub fn encode_task(domain: &str, instance: &str) -> String {
    encode_text(&format!("{domain}\n\n{instance}\n"))
}

/// A task text as session-init carries it (base64).
pub fn encode_text(text: &str) -> String {
    base64::engine::general_purpose::STANDARD.encode(text.as_bytes())
}

/// The text of a session-init task (lossy UTF-8, as files are read).
pub fn decode_task(b64: &str) -> Result<String, base64::DecodeError> {
    let clean: String = b64.chars().filter(|c| !c.is_whitespace()).collect();
    let bytes = base64::engine::general_purpose::STANDARD.decode(clean.as_bytes())?;
    Ok(String::from_utf8_lossy(&bytes).into_owned())
}
