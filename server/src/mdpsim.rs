//! A session of mdpsim's protocol (IPPC 2004–2008 PPDDL planners), on the
//! same catalog, simulator, seeds and results log as rddlsim's sessions.
//!
//! ```text
//! session-init --round-request--> round-init, state --act--> state ... --> end-round
//!      ^                                                                      |
//!      +------------------------------------- round-request ------------------+
//!                          last round, time out or server stopping --> end-session
//! ```
//!
//! As mdpsim does: a state lists its true atoms (static predicates, folded
//! into non-fluents by grounding, are left out) and the cumulative reward
//! as the fluent `reward`; one action per turn; the round ends on the goal
//! (`<goal-reached/>`), at the turn limit (the horizon), on `<done/>`, or
//! on a bad or disabled action (`<error>` first, then end-round). A PPDDL
//! problem is spoken in its own names (its translation's goal marker is not
//! an atom); an RDDL instance in its fluents' names. relplan's additions:
//! `<act/>` is a turn without an action, and a message out of place
//! between rounds gets `<error>` and the session goes on.

use crate::connection::{Connection, Raw};
use crate::listener::Shared;
use crate::results::{Ended, RoundRecord};
use crate::session::{Clock, End};
use crate::shutdown::Shutdown;
use relplan_protocol::mdpsim::{Atom, Client, Server, State as WireState};
use relplan_protocol::normalize_name;
use relplan_task::ground::{GroundTask, Range};
use relplan_task::sim::{rng, Simulator};
use std::collections::HashMap;
use std::sync::atomic::Ordering;
use tokio::time::Instant;

/// The task's state fluents and actions under the names the client uses.
struct Wire {
    /// Per state fluent: its atom, or `None` for the goal marker.
    state: Vec<Option<Atom>>,
    goal: Option<usize>,
    /// (normalised action name, terms) → ground action.
    actions: HashMap<(String, Vec<String>), usize>,
    /// Ground actions the grounding dropped as never legal: disabled, not
    /// unknown.
    pruned: std::collections::HashSet<(String, Vec<String>)>,
}

impl Wire {
    fn new(task: &GroundTask, origin: Option<&relplan_task::load::PpddlOrigin>) -> Wire {
        let rename = |name: &str, map: Option<&HashMap<String, String>>| {
            map.and_then(|m| m.get(name))
                .cloned()
                .unwrap_or_else(|| name.to_string())
        };
        let goal_name = origin.and_then(|o| o.goal_fluent.as_deref());
        let mut goal = None;
        let state = task
            .state
            .iter()
            .enumerate()
            .map(|(i, f)| {
                if Some(f.fluent.as_str()) == goal_name && f.args.is_empty() {
                    goal = Some(i);
                    return None;
                }
                Some(Atom {
                    name: rename(&f.fluent, origin.map(|o| &o.predicates)),
                    terms: f.args.clone(),
                })
            })
            .collect();
        let actions = task
            .actions
            .iter()
            .enumerate()
            .map(|(i, a)| {
                let name = rename(&a.fluent, origin.map(|o| &o.actions));
                ((normalize_name(&name), a.args.clone()), i)
            })
            .collect();
        let pruned = task
            .pruned_actions
            .iter()
            .map(|p| {
                let (name, terms) = relplan_protocol::task::split_ground_name(p);
                let name = rename(name.trim(), origin.map(|o| &o.actions));
                (normalize_name(&name), terms)
            })
            .collect();
        Wire {
            state,
            goal,
            actions,
            pruned,
        }
    }

    fn state(&self, task: &GroundTask, values: &[f64], reward: f64) -> WireState {
        let mut s = WireState {
            is_goal: self.goal.is_some_and(|g| values[g] != 0.0),
            atoms: Vec::new(),
            fluents: Vec::new(),
        };
        for ((atom, f), &v) in self.state.iter().zip(&task.state).zip(values) {
            let Some(atom) = atom else { continue };
            match f.range {
                Range::Bool => {
                    if v != 0.0 {
                        s.atoms.push(atom.clone());
                    }
                }
                _ => s.fluents.push((atom.clone(), v)),
            }
        }
        s.fluents.push((
            Atom {
                name: "reward".into(),
                terms: Vec::new(),
            },
            reward,
        ));
        s
    }
}

/// What one round came to.
struct Played {
    ended: Ended,
    turns: u64,
    ms: u64,
    /// Undiscounted (mdpsim's `reward` fluent) and discounted (the log's,
    /// as rddlsim sessions log it).
    reward: f64,
    discounted: f64,
}

/// Runs an mdpsim session whose request has been read.
pub(crate) async fn run(
    mut conn: Connection,
    shared: &Shared,
    mut shutdown: Shutdown,
    clock: Clock,
    problem: String,
    client: String,
) -> Result<(), End> {
    let cfg = &shared.cfg;
    let Some(entry) = shared.catalog.instances.get(&problem).cloned() else {
        let message = format!(
            "bad problem \"{problem}\" (this server has: {})",
            shared.catalog.names()
        );
        conn.send_mdpsim(&Server::Error(message.clone())).await?;
        return Err(End::Protocol(message));
    };
    let task = &entry.task;
    let wire = Wire::new(task, entry.ppddl.as_ref());
    let index = shared.sessions.fetch_add(1, Ordering::SeqCst);
    let id = index + 1;
    let seed = cfg.seed.wrapping_add(index);
    let horizon = task
        .horizon
        .unwrap_or(relplan_task::sim::run::UNBOUNDED_ROUND_CAP);
    tracing::info!(session_id = id, %problem, %client, seed, "mdpsim session starts");
    conn.send_mdpsim(&Server::SessionInit {
        session_id: id,
        rounds: cfg.rounds,
        allowed_time: cfg.time_limit_ms,
        allowed_turns: horizon,
    })
    .await?;
    let mut sim = Simulator::new(task);
    let mut rng = rng(seed);
    let mut state = task.init.clone();
    let mut actions = task.noop();
    let noop = task.noop();
    let mut played: Vec<Played> = Vec::new();
    let mut out_of_time = false;
    while (played.len() as u64) < cfg.rounds && !out_of_time {
        // Between rounds: a round request, or a stopping server.
        let raw = tokio::select! {
            biased;
            _ = shutdown.recv() => {
                tracing::info!(session_id = id, "the server is stopping: the session ends");
                break;
            }
            r = conn.read_raw(clock.idle(cfg.idle_grace), cfg.message_timeout) => r,
        };
        match decode(raw)? {
            Ok(Client::RoundRequest) => {}
            other => {
                let message = match other {
                    Ok(m) => format!(
                        "expected a round-request between rounds, got <{}>; ignored",
                        m.root()
                    ),
                    Err(why) => format!("expected a round-request between rounds: {why}; ignored"),
                };
                tracing::warn!(session_id = id, "{message}");
                conn.send_mdpsim(&Server::Error(message)).await?;
                continue;
            }
        }
        let round = played.len() as u64;
        conn.send_mdpsim(&Server::RoundInit {
            session_id: id,
            round: round + 1,
            time_left: clock.left().floor() as i64,
            rounds_left: cfg.rounds - round - 1,
        })
        .await?;
        state.copy_from_slice(&task.init);
        let started = Instant::now();
        let (mut reward, mut discounted, mut disc, mut turns) = (0.0, 0.0, 1.0, 0u64);
        let mut errors = 0u64;
        let ended = loop {
            let wire_state = wire.state(task, &state, reward);
            if wire_state.is_goal {
                break Ended::Goal;
            }
            if turns >= horizon {
                break Ended::Horizon;
            }
            if let Some(t) = &task.terminate_when {
                if sim.evaluate(&t.ops, &state) != 0.0 {
                    break Ended::Terminal;
                }
            }
            conn.send_mdpsim(&Server::State(wire_state)).await?;
            let raw = conn
                .read_raw(clock.idle(cfg.idle_grace), cfg.message_timeout)
                .await;
            let act = match decode(raw)? {
                Ok(Client::Done) => break Ended::Done,
                Ok(Client::Act(a)) => a,
                Ok(other) => {
                    errors += 1;
                    let message = format!("expected <act> or <done/>, got <{}>", other.root());
                    conn.send_mdpsim(&Server::Error(message)).await?;
                    break Ended::Error;
                }
                Err(why) => {
                    errors += 1;
                    conn.send_mdpsim(&Server::Error(why)).await?;
                    break Ended::Error;
                }
            };
            actions.copy_from_slice(&noop);
            if let Some(a) = &act {
                let key = (normalize_name(&a.name), a.terms.clone());
                match wire.actions.get(&key) {
                    Some(&i) if task.actions[i].range == Range::Bool => actions[i] = 1.0,
                    _ => {
                        errors += 1;
                        let word = if wire.pruned.contains(&key) {
                            "disabled"
                        } else {
                            "bad"
                        };
                        let message = format!("{word} action \"{a}\"");
                        tracing::warn!(session_id = id, round, "{message}; the round ends");
                        conn.send_mdpsim(&Server::Error(message)).await?;
                        break Ended::Error;
                    }
                }
            }
            if let Err(v) = sim.check_actions(&state, &actions) {
                errors += 1;
                let message = match &act {
                    Some(a) => format!("disabled action \"{a}\""),
                    None => format!("doing nothing is not allowed here: {v}"),
                };
                tracing::warn!(session_id = id, round, "{message} ({v}); the round ends");
                conn.send_mdpsim(&Server::Error(message)).await?;
                break Ended::Error;
            }
            let r = match sim.step_checked(&state, &actions, &mut rng) {
                Ok(r) => r,
                Err(e) => {
                    tracing::error!(
                        session_id = id,
                        round,
                        "simulation error: {e}; the round ends"
                    );
                    break Ended::Error;
                }
            };
            reward += r;
            discounted += disc * r;
            disc *= task.discount;
            turns += 1;
            std::mem::swap(&mut state, &mut sim.next);
            if clock.left() < 0.0 {
                out_of_time = true;
                break Ended::Time;
            }
        };
        let ms = started.elapsed().as_millis() as u64;
        let record = RoundRecord {
            instance: problem.clone(),
            client: client.clone(),
            session: id,
            seed,
            round,
            reward: discounted,
            turns,
            time_used_ms: ms,
            errors,
            ended,
            regret: None,
        };
        // On disk before the client hears of it.
        if let Err(e) = shared.log.append(record).await {
            tracing::error!("cannot write the results log: {e}");
        }
        conn.send_mdpsim(&Server::EndRound {
            session_id: id,
            round: round + 1,
            state: wire.state(task, &state, reward),
            goal_reached: ended == Ended::Goal,
            time_spent: ms,
            turns_used: turns,
        })
        .await?;
        played.push(Played {
            ended,
            turns,
            ms,
            reward,
            discounted,
        });
    }
    conn.send_mdpsim(&end_session(id, &played)).await?;
    tracing::info!(
        session_id = id,
        total = played.iter().map(|p| p.discounted).sum::<f64>(),
        rounds_used = played.len(),
        "mdpsim session ends"
    );
    Ok(())
}

/// A message read between or within rounds: the client's message, or why
/// it is none (`Err` of the outer result ends the session).
fn decode(raw: Raw) -> Result<Result<Client, String>, End> {
    match raw {
        Raw::Frame(bytes) => Ok(Client::decode(&bytes).map_err(|e| e.to_string())),
        Raw::Bad(why) => Ok(Err(why)),
        Raw::Closed => Err(End::Closed),
        Raw::TimedOut => Err(End::TimedOut),
    }
}

/// mdpsim's summary: goals reached and failed, the mean time and turns of
/// the successful rounds, and the mean final reward over all rounds.
fn end_session(id: u64, played: &[Played]) -> Server {
    let wins: Vec<&Played> = played.iter().filter(|p| p.ended == Ended::Goal).collect();
    let mean =
        |xs: &mut dyn Iterator<Item = f64>, n: usize| (n > 0).then(|| xs.sum::<f64>() / n as f64);
    Server::EndSession {
        session_id: id,
        rounds: played.len() as u64,
        failed: (played.len() - wins.len()) as u64,
        successes: wins.len() as u64,
        time_average: mean(&mut wins.iter().map(|p| p.ms as f64), wins.len()),
        turn_average: mean(&mut wins.iter().map(|p| p.turns as f64), wins.len()),
        metric_average: mean(&mut played.iter().map(|p| p.reward), played.len()).unwrap_or(0.0),
    }
}
