//! End to end over loopback: our client against our server; rewards checked
//! by replaying the server's seeds; every bad input of the issue, with other
//! sessions running; timeouts, disconnects, the connection cap, the session
//! time limit on tokio's paused clock. Every test is bounded in count and
//! time (client read timeouts, tokio timeouts).

use crate::common::{catalog, records, recv_async, send_async, temp_log, AsyncFrames};
use relplan_client::Connection;
use relplan_protocol::{ClientMessage, ServerMessage};
use relplan_server::{Catalog, Config};
use relplan_task::ground::GroundTask;
use relplan_task::sim::{rng, Simulator};
use std::net::SocketAddr;
use std::time::Duration;

fn task(cat: &Catalog, name: &str) -> GroundTask {
    cat.instances[name].task.clone()
}

/// What the server's simulation gives a client that always sends noop:
/// the session's generator runs through every round in turn.
fn noop_replay(task: &GroundTask, seed: u64, rounds: u64) -> Vec<f64> {
    let mut sim = Simulator::new(task);
    let mut r = rng(seed);
    let noop = task.noop();
    let mut out = Vec::new();
    for _ in 0..rounds {
        let mut state = task.init.clone();
        let (mut acc, mut disc) = (0.0, 1.0);
        for _ in 0..task.horizon.unwrap() {
            let reward = sim.step_checked(&state, &noop, &mut r).unwrap();
            acc += disc * reward;
            disc *= task.discount;
            std::mem::swap(&mut state, &mut sim.next);
        }
        out.push(acc);
    }
    out
}

/// Runs `f` (blocking client code) against a server on an ephemeral port.
fn with_server<T>(cfg: Config, f: impl FnOnce(SocketAddr) -> T) -> T {
    with_catalog(cfg, catalog(), f)
}

/// [`with_server`] serving `cat`.
fn with_catalog<T>(cfg: Config, cat: Catalog, f: impl FnOnce(SocketAddr) -> T) -> T {
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .unwrap();
    let running = rt
        .block_on(relplan_server::start(Config { port: 0, ..cfg }, cat))
        .unwrap();
    let addr = running.addr;
    let out = f(addr);
    rt.block_on(running.shutdown(Duration::from_millis(200)));
    out
}

fn client_cfg(addr: SocketAddr, instance: &str, planner: &str) -> relplan_client::Config {
    relplan_client::Config {
        host: addr.ip().to_string(),
        port: addr.port(),
        instance: instance.into(),
        planner: planner.parse().unwrap(),
        search: relplan_plan::Config {
            time_per_decision: None,
            iterations: Some(30),
            ..relplan_plan::Config::default()
        },
        read_timeout: Duration::from_secs(30),
        ..relplan_client::Config::default()
    }
}

#[test]
fn our_client_plays_our_server_on_several_instances() {
    let log = temp_log("several");
    let cat = catalog();
    let cfg = Config {
        rounds: 3,
        seed: 40,
        log: Some(log.clone()),
        ..Config::default()
    };
    let results = with_server(cfg, |addr| {
        let mut out = Vec::new();
        for (inst, planner) in [
            ("sysadmin_inst_mdp__1", "noop"),
            ("sysadmin_inst_mdp__3", "random"),
            ("triangle_tireworld_1", "uct"),
            ("triangle_tireworld_1", "noop"),
            ("triangle-tireworld-p1", "uct"),
            ("triangle_tireworld_1", "prada"),
        ] {
            let mut c = client_cfg(addr, inst, planner);
            // PRADA on the DBN, with few samples: the session, not the plan,
            // is under test.
            c.search.prada.samples = 100;
            let r = relplan_client::play(&c, &mut |_, _| {}).unwrap();
            out.push((inst, planner, r));
        }
        out
    });
    let recs = records(&log);
    assert_eq!(recs.len(), 18);
    for (inst, planner, r) in &results {
        assert_eq!(r.rounds_used, 3);
        assert_eq!(r.round_rewards.len(), 3);
        let sum: f64 = r.round_rewards.iter().sum();
        assert!((sum - r.total_reward).abs() < 1e-9);
        // The log agrees with what the client was told.
        let logged: Vec<f64> = recs
            .iter()
            .filter(|x| x.session == r.session_id)
            .map(|x| x.reward)
            .collect();
        assert_eq!(&logged, &r.round_rewards, "{inst} {planner}");
        let seed = recs
            .iter()
            .find(|x| x.session == r.session_id)
            .unwrap()
            .seed;
        if *planner == "noop" {
            assert_eq!(
                r.round_rewards,
                noop_replay(&task(&cat, inst), seed, 3),
                "{inst}"
            );
        }
    }
    // The planner reached the goal: -1 a step until then, 100 on arrival
    // (noop never arrives).
    let (_, _, uct) = &results[2];
    assert!(
        uct.round_rewards.iter().all(|&x| x > 80.0),
        "{:?}",
        uct.round_rewards
    );
    assert!(results[3].2.round_rewards.iter().all(|&x| x == -40.0));
    // A PPDDL problem, served through its RDDL translation: 1 per action,
    // 100 at the goal.
    let (_, _, ppddl) = &results[4];
    assert!(
        ppddl.round_rewards.iter().all(|&x| x > 80.0),
        "{:?}",
        ppddl.round_rewards
    );
    let _ = std::fs::remove_file(&log);
}

#[test]
fn hundred_concurrent_sessions_finish_with_correct_rewards() {
    let log = temp_log("hundred");
    let cat = catalog();
    let cfg = Config {
        rounds: 2,
        seed: 1000,
        log: Some(log.clone()),
        ..Config::default()
    };
    let results = with_server(cfg, |addr| {
        let handles: Vec<_> = (0..100)
            .map(|i| {
                let inst = if i % 2 == 0 {
                    "sysadmin_inst_mdp__1"
                } else {
                    "sysadmin_inst_mdp__5"
                };
                let cfg = client_cfg(addr, inst, "noop");
                std::thread::spawn(move || (inst, relplan_client::play(&cfg, &mut |_, _| {})))
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().unwrap())
            .collect::<Vec<_>>()
    });
    let recs = records(&log);
    assert_eq!(recs.len(), 200);
    let mut ids = std::collections::BTreeSet::new();
    for (inst, r) in results {
        let r = r.unwrap();
        assert!(ids.insert(r.session_id), "session ids are distinct");
        let seed = recs
            .iter()
            .find(|x| x.session == r.session_id)
            .unwrap()
            .seed;
        assert_eq!(seed, 1000 + r.session_id - 1, "seed + session index");
        assert_eq!(r.round_rewards, noop_replay(&task(&cat, inst), seed, 2));
    }
    let _ = std::fs::remove_file(&log);
}

/// Reads until the next turn or round-end; returns it.
fn next(c: &mut Connection) -> ServerMessage {
    c.recv().unwrap()
}

fn start_session(c: &mut Connection, instance: &str) -> u64 {
    c.send(&ClientMessage::SessionRequest {
        problem: instance.into(),
        client: "raw".into(),
        input_language: None,
        no_header: false,
    })
    .unwrap();
    let ServerMessage::SessionInit { session_id, .. } = next(c) else {
        panic!("expected session-init")
    };
    session_id
}

fn start_round(c: &mut Connection) {
    c.send(&ClientMessage::RoundRequest {
        execute_policy: None,
    })
    .unwrap();
    assert!(matches!(next(c), ServerMessage::RoundInit { .. }));
}

fn action(name: &str, args: &[&str], value: &str) -> String {
    let mut s = format!("<action><action-name>{name}</action-name>");
    for a in args {
        s.push_str(&format!("<action-arg>{a}</action-arg>"));
    }
    s.push_str(&format!("<action-value>{value}</action-value></action>"));
    s
}

fn framed(s: &str) -> Vec<u8> {
    let mut b = s.as_bytes().to_vec();
    b.push(0);
    b
}

#[test]
fn every_bad_input_gets_noop_while_other_sessions_finish() {
    let log = temp_log("bad");
    let cat = catalog();
    let cfg = Config {
        rounds: 1,
        seed: 7,
        log: Some(log.clone()),
        ..Config::default()
    };
    let mut oversized = b"<actions>".to_vec();
    oversized.extend(std::iter::repeat_n(b' ', 2 << 20));
    oversized.extend_from_slice(b"</actions>\0");
    let bad: Vec<(&str, Vec<u8>)> = vec![
        (
            "unknown action",
            framed(&format!(
                "<actions>{}</actions>",
                action("fly", &["c1"], "true")
            )),
        ),
        (
            "wrong arity",
            framed(&format!(
                "<actions>{}</actions>",
                action("reboot", &[], "true")
            )),
        ),
        (
            "unknown object",
            framed(&format!(
                "<actions>{}</actions>",
                action("reboot", &["c99"], "true")
            )),
        ),
        (
            "bad value",
            framed(&format!(
                "<actions>{}</actions>",
                action("reboot", &["c1"], "maybe")
            )),
        ),
        ("malformed XML", framed("<actions><action>")),
        ("unexpected root", framed("<hello/>")),
        (
            "too many actions",
            framed(&format!(
                "<actions>{}{}</actions>",
                action("reboot", &["c1"], "true"),
                action("reboot", &["c2"], "true")
            )),
        ),
        ("oversized", oversized),
    ];
    let n_bad = bad.len() as u64;
    let (bad_result, pre_result, other) = with_server(cfg, |addr| {
        // Another session runs meanwhile.
        let other_cfg = client_cfg(addr, "sysadmin_inst_mdp__2", "noop");
        let other = std::thread::spawn(move || relplan_client::play(&other_cfg, &mut |_, _| {}));
        let mut c =
            Connection::open(&addr.ip().to_string(), addr.port(), Duration::from_secs(30)).unwrap();
        let id = start_session(&mut c, "sysadmin_inst_mdp__1");
        start_round(&mut c);
        let mut turn = 0;
        let end = loop {
            match next(&mut c) {
                ServerMessage::Turn { .. } => {
                    match bad.get(turn) {
                        Some((_, bytes)) => c.send_raw(bytes).unwrap(),
                        None => c.send(&ClientMessage::Actions(vec![])).unwrap(),
                    }
                    turn += 1;
                }
                m @ ServerMessage::RoundEnd { .. } => break m,
                m => panic!("unexpected {m:?}"),
            }
        };
        assert!(matches!(next(&mut c), ServerMessage::SessionEnd { .. }));
        // A violated precondition (moving from where the car is not).
        let mut c =
            Connection::open(&addr.ip().to_string(), addr.port(), Duration::from_secs(30)).unwrap();
        let id2 = start_session(&mut c, "triangle_tireworld_1");
        start_round(&mut c);
        let mut first = true;
        let end2 = loop {
            match next(&mut c) {
                ServerMessage::Turn { .. } => {
                    if first {
                        c.send_raw(&framed(&format!(
                            "<actions>{}</actions>",
                            action("move-car", &["a12", "a13"], "true")
                        )))
                        .unwrap();
                        first = false;
                    } else {
                        c.send(&ClientMessage::Actions(vec![])).unwrap();
                    }
                }
                m @ ServerMessage::RoundEnd { .. } => break m,
                m => panic!("unexpected {m:?}"),
            }
        };
        ((id, end), (id2, end2), other.join().unwrap().unwrap())
    });
    let recs = records(&log);
    let rec = |id: u64| recs.iter().find(|r| r.session == id).unwrap().clone();
    let (id, end) = bad_result;
    let ServerMessage::RoundEnd {
        round_reward,
        turns_used,
        ..
    } = end
    else {
        unreachable!()
    };
    let r = rec(id);
    assert_eq!(turns_used, 40, "the round went on to the horizon");
    assert_eq!(r.errors, n_bad, "one error per bad turn");
    assert_eq!(
        vec![round_reward],
        noop_replay(&task(&cat, "sysadmin_inst_mdp__1"), r.seed, 1),
        "every bad turn was played as noop"
    );
    let (id2, end2) = pre_result;
    let ServerMessage::RoundEnd { round_reward, .. } = end2 else {
        unreachable!()
    };
    let r2 = rec(id2);
    assert_eq!(r2.errors, 1);
    assert_eq!(round_reward, -40.0);
    let other_seed = rec(other.session_id).seed;
    assert_eq!(
        other.round_rewards,
        noop_replay(&task(&cat, "sysadmin_inst_mdp__2"), other_seed, 1)
    );
    let _ = std::fs::remove_file(&log);
}

#[test]
fn strict_mode_ends_the_round_as_rddlsim_does() {
    let log = temp_log("strict");
    let cfg = Config {
        rounds: 2,
        strict: true,
        log: Some(log.clone()),
        ..Config::default()
    };
    with_server(cfg, |addr| {
        let mut c =
            Connection::open(&addr.ip().to_string(), addr.port(), Duration::from_secs(30)).unwrap();
        start_session(&mut c, "sysadmin_inst_mdp__1");
        for round in 0..2 {
            start_round(&mut c);
            let mut turn = 0;
            loop {
                match next(&mut c) {
                    ServerMessage::Turn { .. } => {
                        turn += 1;
                        if round == 0 && turn == 3 {
                            c.send_raw(&framed("<hello/>")).unwrap();
                        } else {
                            c.send(&ClientMessage::Actions(vec![])).unwrap();
                        }
                    }
                    ServerMessage::RoundEnd { turns_used, .. } => {
                        assert_eq!(turns_used, if round == 0 { 2 } else { 40 });
                        break;
                    }
                    m => panic!("unexpected {m:?}"),
                }
            }
        }
        assert!(matches!(next(&mut c), ServerMessage::SessionEnd { .. }));
    });
    let recs = records(&log);
    assert_eq!(recs.len(), 2);
    assert_eq!(recs[0].ended, relplan_server::Ended::Error);
    assert_eq!(recs[1].ended, relplan_server::Ended::Horizon);
    let _ = std::fs::remove_file(&log);
}

#[test]
fn stalled_and_vanished_peers_end_only_their_sessions() {
    let log = temp_log("stall");
    let cat = catalog();
    let cfg = Config {
        rounds: 1,
        message_timeout: Duration::from_millis(300),
        log: Some(log.clone()),
        ..Config::default()
    };
    let other = with_server(cfg, |addr| {
        let other_cfg = client_cfg(addr, "sysadmin_inst_mdp__4", "noop");
        let other = std::thread::spawn(move || relplan_client::play(&other_cfg, &mut |_, _| {}));
        let host = addr.ip().to_string();
        // A peer that starts a message and never finishes it.
        let mut c = Connection::open(&host, addr.port(), Duration::from_secs(10)).unwrap();
        start_session(&mut c, "sysadmin_inst_mdp__1");
        start_round(&mut c);
        assert!(matches!(next(&mut c), ServerMessage::Turn { .. }));
        c.send_raw(b"<actions><action>").unwrap();
        // When (after the message timeout) is checked on the paused clock
        // in `session::a_peer_stalled_mid_message_is_dropped_after_the_message_timeout`.
        assert!(c.recv().is_err(), "the server closes the stalled session");
        // A peer that disconnects mid-round.
        let mut c = Connection::open(&host, addr.port(), Duration::from_secs(10)).unwrap();
        start_session(&mut c, "sysadmin_inst_mdp__1");
        start_round(&mut c);
        assert!(matches!(next(&mut c), ServerMessage::Turn { .. }));
        c.send(&ClientMessage::Actions(vec![])).unwrap();
        drop(c);
        // The server still serves.
        let after = relplan_client::play(
            &client_cfg(addr, "sysadmin_inst_mdp__1", "noop"),
            &mut |_, _| {},
        )
        .unwrap();
        assert_eq!(after.rounds_used, 1);
        other.join().unwrap().unwrap()
    });
    let recs = records(&log);
    // Unfinished rounds are not results: only the two full sessions logged.
    assert_eq!(recs.len(), 2, "{recs:?}");
    let seed = recs
        .iter()
        .find(|r| r.session == other.session_id)
        .unwrap()
        .seed;
    assert_eq!(
        other.round_rewards,
        noop_replay(&task(&cat, "sysadmin_inst_mdp__4"), seed, 1)
    );
    let _ = std::fs::remove_file(&log);
}

#[test]
fn unknown_instances_and_a_full_server_get_an_answer() {
    let cfg = Config {
        max_connections: 2,
        ..Config::default()
    };
    with_server(cfg, |addr| {
        let host = addr.ip().to_string();
        let mut c = Connection::open(&host, addr.port(), Duration::from_secs(10)).unwrap();
        c.send(&ClientMessage::SessionRequest {
            problem: "no_such_instance".into(),
            client: "x".into(),
            input_language: None,
            no_header: false,
        })
        .unwrap();
        match c.recv().unwrap() {
            ServerMessage::Error { message } => assert!(message.contains("sysadmin_inst_mdp__1")),
            m => panic!("{m:?}"),
        }
        // Two sessions hold both slots; a third connection is told so.
        let mut a = Connection::open(&host, addr.port(), Duration::from_secs(10)).unwrap();
        start_session(&mut a, "sysadmin_inst_mdp__1");
        let mut b = Connection::open(&host, addr.port(), Duration::from_secs(10)).unwrap();
        start_session(&mut b, "sysadmin_inst_mdp__1");
        let mut third = Connection::open(&host, addr.port(), Duration::from_secs(10)).unwrap();
        match third.recv().unwrap() {
            ServerMessage::Error { message } => assert!(message.contains("full")),
            m => panic!("{m:?}"),
        }
        drop(a);
        // A slot frees up once a session ends.
        let t = std::time::Instant::now();
        loop {
            let mut c = Connection::open(&host, addr.port(), Duration::from_secs(10)).unwrap();
            c.send(&ClientMessage::SessionRequest {
                problem: "sysadmin_inst_mdp__1".into(),
                client: "x".into(),
                input_language: None,
                no_header: false,
            })
            .unwrap();
            if matches!(c.recv(), Ok(ServerMessage::SessionInit { .. })) {
                break;
            }
            assert!(
                t.elapsed() < Duration::from_secs(5),
                "the slot was never freed"
            );
            std::thread::sleep(Duration::from_millis(20));
        }
        drop(b);
    });
}

#[tokio::test(start_paused = true)]
async fn the_session_time_limit_ends_the_session_on_the_paused_clock() {
    let cfg = Config {
        port: 0,
        rounds: 5,
        time_limit_ms: 10_000,
        ..Config::default()
    };
    let running = relplan_server::start(cfg, catalog()).await.unwrap();
    let mut s = tokio::net::TcpStream::connect(running.addr).await.unwrap();
    let mut f = AsyncFrames::default();
    send_async(
        &mut s,
        &ClientMessage::SessionRequest {
            problem: "sysadmin_inst_mdp__1".into(),
            client: "slow".into(),
            input_language: None,
            no_header: false,
        },
    )
    .await;
    let ServerMessage::SessionInit { time_allowed, .. } = recv_async(&mut s, &mut f).await else {
        panic!()
    };
    assert_eq!(time_allowed, 10_000.0);
    send_async(
        &mut s,
        &ClientMessage::RoundRequest {
            execute_policy: None,
        },
    )
    .await;
    assert!(matches!(
        recv_async(&mut s, &mut f).await,
        ServerMessage::RoundInit { .. }
    ));
    // Think for 3 s a turn: the fourth step crosses the 10 s limit.
    let mut turns = 0;
    let end = loop {
        match recv_async(&mut s, &mut f).await {
            ServerMessage::Turn { time_left, .. } => {
                assert!(time_left <= 10_000.0 - 3_000.0 * turns as f64);
                turns += 1;
                tokio::time::sleep(Duration::from_secs(3)).await;
                send_async(&mut s, &ClientMessage::Actions(vec![])).await;
            }
            m => break m,
        }
    };
    let ServerMessage::RoundEnd {
        turns_used,
        time_left,
        ..
    } = end
    else {
        panic!("expected round-end, got {end:?}")
    };
    assert_eq!(turns_used, 4);
    assert!(time_left < 0, "round-end carries the negative time left");
    // Session-end follows at once, with one round used.
    match recv_async(&mut s, &mut f).await {
        ServerMessage::SessionEnd { rounds_used, .. } => assert_eq!(rounds_used, 1),
        m => panic!("{m:?}"),
    }
    running.shutdown(Duration::from_millis(10)).await;
}

/// With the instance's optimum solved (`relplan serve --regret`), every
/// logged round carries its regret, the sum of V*(s) − Q*(s, a) over the
/// turns: zero for a client that plays value iteration's policy, and for
/// noop on Triangle Tireworld (which changes nothing) exactly the optimum
/// minus its reward.
#[test]
fn the_server_logs_each_round_s_regret_against_the_optimum() {
    let (mut cat, _) =
        Catalog::load(&crate::common::root().join("domains/triangle-tireworld")).unwrap();
    let only = [
        "triangle_tireworld_1".to_string(),
        "no_such_instance".to_string(),
    ];
    let solved = cat.solve_optima(&only, &relplan_plan::vi::Limits::default());
    assert_eq!(solved.len(), 2, "{solved:?}");
    assert!(
        solved
            .iter()
            .any(|(n, r)| n == "triangle_tireworld_1" && r.is_ok()),
        "{solved:?}"
    );
    assert!(
        solved
            .iter()
            .any(|(n, r)| n == "no_such_instance" && r.is_err()),
        "{solved:?}"
    );
    let task = cat.instances["triangle_tireworld_1"].task.clone();
    let optimum = relplan_plan::ValueIteration::solve(&task, &Default::default())
        .unwrap()
        .initial_value(task.horizon.unwrap() as u32);
    let log = temp_log("regret");
    let cfg = Config {
        rounds: 3,
        seed: 7,
        log: Some(log.clone()),
        ..Config::default()
    };
    with_catalog(cfg, cat, |addr| {
        for planner in ["vi", "noop"] {
            relplan_client::play(
                &client_cfg(addr, "triangle_tireworld_1", planner),
                &mut |_, _| {},
            )
            .unwrap();
        }
    });
    let recs = records(&log);
    assert_eq!(recs.len(), 6);
    for r in &recs {
        let regret = r.regret.expect("every round is valued");
        if r.session == 1 {
            assert!(
                regret.abs() < 1e-9,
                "value iteration's policy lost {regret}"
            );
        } else {
            assert!(
                (regret - (optimum - r.reward)).abs() < 1e-6,
                "noop: regret {regret}, reward {}, optimum {optimum}",
                r.reward
            );
        }
    }
    let _ = std::fs::remove_file(&log);
}

#[test]
fn no_header_sessions_get_bare_messages_as_prost_expects() {
    use std::io::{Read, Write};
    with_server(
        Config {
            rounds: 1,
            ..Config::default()
        },
        |addr| {
            let mut s = std::net::TcpStream::connect(addr).unwrap();
            s.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
            // PROST's session request, byte for byte (no newline after the declaration).
            s.write_all(b"<?xml version=\"1.0\" encoding=\"UTF-8\"?><session-request><problem-name>sysadmin_inst_mdp__1</problem-name><client-name>prost</client-name><input-language>rddl</input-language><no-header/></session-request>\0").unwrap();
            let mut got = Vec::new();
            let mut read_until = |s: &mut std::net::TcpStream, end: &str| -> String {
                let mut buf = [0u8; 4096];
                loop {
                    let text = String::from_utf8_lossy(&got).into_owned();
                    if let Some(i) = text.find(end) {
                        let msg = text[..i + end.len()].to_string();
                        got.drain(..i + end.len());
                        return msg;
                    }
                    let n = s.read(&mut buf).unwrap();
                    assert!(n > 0, "closed");
                    got.extend_from_slice(&buf[..n]);
                }
            };
            let init = read_until(&mut s, "</session-init>");
            assert!(
                init.starts_with("<session-init>"),
                "no declaration: {}",
                &init[..40]
            );
            assert!(!init.contains('\0'));
            assert!(ServerMessage::decode(init.as_bytes()).is_ok());
            s.write_all(
                &ClientMessage::RoundRequest {
                    execute_policy: None,
                }
                .encode(),
            )
            .unwrap();
            assert!(read_until(&mut s, "</round-init>").starts_with("<round-init>"));
            let turn = read_until(&mut s, "</turn>");
            assert!(matches!(
                ServerMessage::decode(turn.as_bytes()),
                Ok(ServerMessage::Turn { .. })
            ));
            assert!(!turn.contains('\0'));
        },
    );
}
