//! mdpsim's protocol, from the transcripts of real mdpsim sessions in
//! `../shared/reference/transcripts/`: every message there decodes and
//! re-encodes to its bytes, and a client written from them plays relplan's
//! server on the same problem (IPPC 2008 triangle-tireworld p01) and sees
//! what mdpsim showed: the same initial state, atom for atom, the same
//! errors, the goal and the summary. Bounded: a few rounds of a few turns,
//! every wait a tokio timeout.

use crate::common::{records, root, temp_log};
use relplan_protocol::mdpsim::{Atom, Client, Server, State};
use relplan_protocol::Framer;
use relplan_server::{Catalog, Config, Ended};
use std::collections::BTreeSet;
use std::time::Duration;
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::TcpStream;

fn transcript(name: &str) -> String {
    std::fs::read_to_string(root().join("../shared/reference/transcripts").join(name)).unwrap()
}

/// The transcript's messages: (from the client, the line).
fn messages(text: &str) -> Vec<(bool, String)> {
    let mut out = Vec::new();
    for line in text.lines() {
        if let Some(m) = line.strip_prefix("C->S ") {
            out.push((true, m.to_string()));
        } else if let Some(m) = line.strip_prefix("S->C ") {
            out.push((false, m.to_string()));
        } else if line.starts_with('<') {
            out.push((false, line.to_string()));
        }
    }
    out
}

#[test]
fn every_transcript_message_decodes_and_reencodes_to_its_bytes() {
    let mut seen = 0;
    for name in ["mdpsim-triangle-tire-p01.log", "mdpsim-errors.log"] {
        for (from_client, line) in messages(&transcript(name)) {
            let again = if from_client {
                Client::decode(line.as_bytes()).unwrap().to_xml()
            } else {
                Server::decode(line.as_bytes()).unwrap().to_xml()
            };
            assert_eq!(again, line, "{name}");
            seen += 1;
        }
    }
    assert!(seen > 50, "{seen}");
}

/// A client on a socket, reading mdpsim's bare, newline-ended messages.
struct Peer {
    s: TcpStream,
    framer: Framer,
    ready: std::collections::VecDeque<relplan_protocol::Frame>,
}

impl Peer {
    async fn connect(addr: std::net::SocketAddr) -> Peer {
        Peer {
            s: TcpStream::connect(addr).await.unwrap(),
            framer: Framer::new(1 << 20),
            ready: Default::default(),
        }
    }

    async fn send(&mut self, m: &Client) {
        self.s.write_all(&m.encode()).await.unwrap();
    }

    async fn recv(&mut self) -> Server {
        let fut = async {
            let mut buf = vec![0u8; 65536];
            loop {
                if let Some(relplan_protocol::Frame::Message(b)) = self.ready.pop_front() {
                    assert!(!b.contains(&0), "mdpsim messages carry no NUL");
                    return Server::decode(&b).unwrap();
                }
                let n = self.s.read(&mut buf).await.unwrap();
                assert!(n > 0, "the server closed the connection");
                let frames = self.framer.push(&buf[..n]);
                self.ready.extend(frames);
            }
        };
        tokio::time::timeout(Duration::from_secs(30), fut)
            .await
            .expect("no answer in 30 s")
    }
}

fn act(name: &str, terms: &[&str]) -> Client {
    Client::Act(Some(Atom {
        name: name.into(),
        terms: terms.iter().map(|t| t.to_string()).collect(),
    }))
}

fn atoms(s: &State) -> BTreeSet<String> {
    s.atoms.iter().map(|a| a.to_string()).collect()
}

fn reward(s: &State) -> f64 {
    s.fluents
        .iter()
        .find(|(f, _)| f.name == "reward")
        .expect("a reward fluent")
        .1
}

async fn tire_server(rounds: u64, log: &std::path::Path) -> relplan_server::Running {
    let dir = root().join("../shared/corpus/ppddl/ippc2008/triangle-tireworld");
    let (cat, problems) = Catalog::load(&dir).unwrap();
    assert!(problems.is_empty(), "{problems:?}");
    let cfg = Config {
        port: 0,
        rounds,
        seed: 7,
        log: Some(log.to_path_buf()),
        ..Config::default()
    };
    relplan_server::start(cfg, cat).await.unwrap()
}

#[tokio::test]
async fn an_mdpsim_client_plays_a_ppddl_problem_as_mdpsim_serves_it() {
    let log = temp_log("mdpsim");
    let rounds = 10;
    let server = tire_server(rounds, &log).await;
    let mut p = Peer::connect(server.addr).await;
    // A problem the server does not have: mdpsim's error, and the end.
    p.send(&Client::SessionRequest {
        client: "raw".into(),
        problem: "nosuch-problem".into(),
    })
    .await;
    match p.recv().await {
        Server::Error(m) => assert!(m.starts_with("bad problem \"nosuch-problem\""), "{m}"),
        other => panic!("{other:?}"),
    }
    let mut p = Peer::connect(server.addr).await;
    p.send(&Client::SessionRequest {
        client: "johnclient".into(),
        problem: "p01".into(),
    })
    .await;
    let Server::SessionInit {
        rounds: r,
        allowed_turns,
        ..
    } = p.recv().await
    else {
        panic!("expected session-init")
    };
    assert_eq!(r, rounds);
    assert_eq!(allowed_turns, 100, "the translation's horizon");
    // mdpsim's initial state of p01, from the transcript.
    let want_init: BTreeSet<String> = [
        "(not-flattire)",
        "(vehicle-at l-1-1)",
        "(spare-in l-2-1)",
        "(spare-in l-2-2)",
        "(spare-in l-3-1)",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let mut goals = 0u64;
    let mut finals = Vec::new();
    let mut goal_turns = Vec::new();
    for round in 1..=rounds {
        p.send(&Client::RoundRequest).await;
        match p.recv().await {
            Server::RoundInit {
                round: n,
                rounds_left,
                ..
            } => assert_eq!((n, rounds_left), (round, rounds - round)),
            other => panic!("{other:?}"),
        }
        let Server::State(init) = p.recv().await else {
            panic!("expected the initial state")
        };
        assert_eq!(atoms(&init), want_init);
        assert_eq!(reward(&init), 0.0);
        assert!(!init.is_goal);
        let end = match round {
            // The transcript's errors: a disabled action and an unknown one
            // end the round with turns-used 0.
            1 | 2 => {
                let (a, text) = if round == 1 {
                    (act("changetire", &[]), "disabled action \"(changetire)\"")
                } else {
                    (act("fly", &["l-1-1"]), "bad action \"(fly l-1-1)\"")
                };
                p.send(&a).await;
                assert_eq!(p.recv().await, Server::Error(text.into()));
                p.recv().await
            }
            // The transcript's first round: one move, then done.
            3 => {
                p.send(&act("move-car", &["l-1-1", "l-1-2"])).await;
                let Server::State(s) = p.recv().await else {
                    panic!("expected a state")
                };
                assert!(atoms(&s).contains("(vehicle-at l-1-2)"), "{s:?}");
                p.send(&Client::Done).await;
                p.recv().await
            }
            // Straight for the goal: l-1-1 → l-1-2 → l-1-3, unless a flat
            // tire stops the car at l-1-2 (no spare there).
            _ => {
                p.send(&act("move-car", &["l-1-1", "l-1-2"])).await;
                let Server::State(s) = p.recv().await else {
                    panic!("expected a state")
                };
                if atoms(&s).contains("(not-flattire)") {
                    p.send(&act("move-car", &["l-1-2", "l-1-3"])).await;
                } else {
                    p.send(&Client::Done).await;
                }
                p.recv().await
            }
        };
        let Server::EndRound {
            round: n,
            state,
            goal_reached,
            turns_used,
            ..
        } = end
        else {
            panic!("expected end-round, got {end:?}")
        };
        assert_eq!(n, round);
        assert_eq!(goal_reached, state.is_goal);
        match round {
            1 | 2 => assert_eq!((turns_used, atoms(&state)), (0, want_init.clone())),
            3 => assert_eq!((turns_used, goal_reached), (1, false)),
            _ => {}
        }
        if goal_reached {
            goals += 1;
            goal_turns.push(turns_used);
            assert!(atoms(&state).contains("(vehicle-at l-1-3)"));
            // p01's (:goal-reward 100).
            assert_eq!(reward(&state), 100.0);
        }
        finals.push(reward(&state));
    }
    // Seven tries at a coin flip each (seed 7): some reached the goal.
    assert!(goals > 0 && goals < 7, "{goals}");
    match p.recv().await {
        Server::EndSession {
            rounds: r,
            failed,
            successes,
            turn_average,
            metric_average,
            ..
        } => {
            assert_eq!((r, successes, failed), (rounds, goals, rounds - goals));
            assert_eq!(turn_average, Some(2.0));
            assert_eq!(goal_turns, vec![2; goals as usize]);
            let mean = finals.iter().sum::<f64>() / rounds as f64;
            assert!(
                (metric_average - mean).abs() < 1e-3,
                "{metric_average} {mean}"
            );
        }
        other => panic!("expected end-session, got {other:?}"),
    }
    server.shutdown(Duration::from_secs(1)).await;
    // Every round is in the log, ended as it was played.
    let recs = records(&log);
    assert_eq!(recs.len() as u64, rounds);
    assert_eq!(recs[0].ended, Ended::Error);
    assert_eq!(recs[1].ended, Ended::Error);
    assert_eq!(recs[2].ended, Ended::Done);
    assert_eq!(
        recs.iter().filter(|r| r.ended == Ended::Goal).count() as u64,
        goals
    );
}

#[tokio::test]
async fn an_rddl_instance_is_played_in_its_fluents_names() {
    let log = temp_log("mdpsim-rddl");
    let cfg = Config {
        port: 0,
        rounds: 1,
        log: Some(log.clone()),
        ..Config::default()
    };
    let server = relplan_server::start(cfg, crate::common::catalog())
        .await
        .unwrap();
    let mut p = Peer::connect(server.addr).await;
    p.send(&Client::SessionRequest {
        client: "old".into(),
        problem: "sysadmin_inst_mdp__1".into(),
    })
    .await;
    assert!(matches!(
        p.recv().await,
        Server::SessionInit {
            allowed_turns: 40,
            ..
        }
    ));
    p.send(&Client::RoundRequest).await;
    assert!(matches!(p.recv().await, Server::RoundInit { .. }));
    let Server::State(s) = p.recv().await else {
        panic!("expected a state")
    };
    // Every computer runs at the start.
    let want: BTreeSet<String> = (1..=10).map(|i| format!("(running c{i})")).collect();
    assert_eq!(atoms(&s), want);
    p.send(&act("reboot", &["c3"])).await;
    let Server::State(_) = p.recv().await else {
        panic!("expected a state")
    };
    p.send(&Client::Act(None)).await;
    let Server::State(s) = p.recv().await else {
        panic!("expected a state")
    };
    assert!(reward(&s) > 0.0);
    p.send(&Client::Done).await;
    let Server::EndRound { turns_used, .. } = p.recv().await else {
        panic!("expected end-round")
    };
    assert_eq!(turns_used, 2);
    assert!(matches!(
        p.recv().await,
        Server::EndSession { rounds: 1, .. }
    ));
    server.shutdown(Duration::from_secs(1)).await;
    assert_eq!(records(&log)[0].ended, Ended::Done);
}
