//! What rddlsim-era clients tripped on, one test each: a silent connection
//! holding a slot, `$`-prefixed objects, duplicate actions under
//! `--strict`, a wrong message between rounds, and
//! `<input-language>pddl</input-language>`. Bounded: every wait is a tokio
//! timeout, every session a few turns.

use crate::common::{
    catalog, records, recv_async, root, send_async, temp_log, try_recv_async, AsyncFrames,
};
use relplan_protocol::{ActionValue, ClientMessage, ServerMessage};
use relplan_server::{Catalog, Config, Ended};
use std::time::Duration;
use tokio::io::AsyncReadExt;
use tokio::net::TcpStream;

const INSTANCE: &str = "sysadmin_inst_mdp__1";

async fn within<T>(what: &str, fut: impl std::future::Future<Output = T>) -> T {
    tokio::time::timeout(Duration::from_secs(30), fut)
        .await
        .unwrap_or_else(|_| panic!("{what}: no answer in 30 s"))
}

fn session_request(problem: &str, language: Option<&str>) -> ClientMessage {
    ClientMessage::SessionRequest {
        problem: problem.into(),
        client: "gaps".into(),
        input_language: language.map(str::to_string),
        no_header: false,
    }
}

fn round_request() -> ClientMessage {
    ClientMessage::RoundRequest {
        execute_policy: None,
    }
}

fn reboot(arg: &str) -> ActionValue {
    ActionValue {
        name: "reboot".into(),
        args: vec![arg.into()],
        value: "true".into(),
    }
}

/// Plays one round of sysadmin 1 sending `actions` every turn; returns the
/// turns the round-end reports and the round's log record.
async fn play_round(cfg: Config, actions: Vec<ActionValue>) -> (u64, relplan_server::RoundRecord) {
    let log = cfg.log.clone().unwrap();
    let server = relplan_server::start(cfg, catalog()).await.unwrap();
    let mut s = TcpStream::connect(server.addr).await.unwrap();
    let mut f = AsyncFrames::default();
    send_async(&mut s, &session_request(INSTANCE, None)).await;
    within("session-init", recv_async(&mut s, &mut f)).await;
    send_async(&mut s, &round_request()).await;
    within("round-init", recv_async(&mut s, &mut f)).await;
    let turns = loop {
        match within("turn", recv_async(&mut s, &mut f)).await {
            ServerMessage::Turn { .. } => {
                send_async(&mut s, &ClientMessage::Actions(actions.clone())).await
            }
            ServerMessage::RoundEnd { turns_used, .. } => break turns_used,
            other => panic!("unexpected {other:?}"),
        }
    };
    assert!(matches!(
        within("session-end", recv_async(&mut s, &mut f)).await,
        ServerMessage::SessionEnd { .. }
    ));
    server.shutdown(Duration::from_secs(1)).await;
    let mut r = records(&log);
    assert_eq!(r.len(), 1);
    (turns, r.remove(0))
}

fn config(name: &str, strict: bool) -> Config {
    Config {
        port: 0,
        rounds: 1,
        strict,
        log: Some(temp_log(name)),
        ..Config::default()
    }
}

#[tokio::test]
async fn a_silent_connection_loses_its_slot_after_the_first_message_deadline() {
    let cfg = Config {
        port: 0,
        rounds: 1,
        max_connections: 1,
        first_message: Duration::from_millis(300),
        ..Config::default()
    };
    let server = relplan_server::start(cfg, catalog()).await.unwrap();
    // The silent socket holds the only slot: a client now is told the
    // server is full.
    let mut silent = TcpStream::connect(server.addr).await.unwrap();
    tokio::time::sleep(Duration::from_millis(50)).await;
    let mut early = TcpStream::connect(server.addr).await.unwrap();
    let mut fe = AsyncFrames::default();
    send_async(&mut early, &session_request(INSTANCE, None)).await;
    match within("full", recv_async(&mut early, &mut fe)).await {
        ServerMessage::Error { message } => assert!(message.contains("full"), "{message}"),
        other => panic!("expected the server to be full, got {other:?}"),
    }
    // The silent one is told why and closed once its deadline passes ...
    let mut fs = AsyncFrames::default();
    match within("deadline", try_recv_async(&mut silent, &mut fs)).await {
        Some(ServerMessage::Error { message }) => {
            assert!(message.contains("no session-request within"), "{message}")
        }
        other => panic!("expected an error, got {other:?}"),
    }
    let mut rest = Vec::new();
    let n = within("close", silent.read_to_end(&mut rest))
        .await
        .unwrap();
    assert_eq!(n, 0, "the silent connection is closed");
    // ... and its slot is free: a real client gets its session.
    tokio::time::sleep(Duration::from_millis(50)).await;
    let mut late = TcpStream::connect(server.addr).await.unwrap();
    let mut fl = AsyncFrames::default();
    send_async(&mut late, &session_request(INSTANCE, None)).await;
    assert!(matches!(
        within("session-init", recv_async(&mut late, &mut fl)).await,
        ServerMessage::SessionInit { .. }
    ));
    server.shutdown(Duration::from_secs(1)).await;
}

#[tokio::test]
async fn objects_may_carry_rddlsims_dollar_prefix() {
    // Strict: a refused action would end the round at its first turn.
    let (turns, rec) = play_round(config("dollar", true), vec![reboot("$c1")]).await;
    assert_eq!((turns, rec.errors, rec.ended), (40, 0, Ended::Horizon));
    // The control: an object that does not exist is refused.
    let (turns, rec) = play_round(config("dollar-bad", true), vec![reboot("$c99")]).await;
    assert_eq!((turns, rec.errors, rec.ended), (0, 1, Ended::Error));
}

#[tokio::test]
async fn strict_counts_an_action_sent_twice_twice_as_rddlsim_does() {
    let twice = vec![reboot("c1"), reboot("c1")];
    // sysadmin 1 allows one non-default action: rddlsim counts two and
    // ends the round.
    let (turns, rec) = play_round(config("twice-strict", true), twice.clone()).await;
    assert_eq!((turns, rec.errors, rec.ended), (0, 1, Ended::Error));
    // By default the action is applied once and the round goes on.
    let (turns, rec) = play_round(config("twice", false), twice).await;
    assert_eq!((turns, rec.errors, rec.ended), (40, 0, Ended::Horizon));
    // Two different actions are over the limit in both modes.
    let two = vec![reboot("c1"), reboot("c2")];
    let (_, rec) = play_round(config("two", false), two).await;
    assert_eq!(rec.errors, 40);
}

#[tokio::test]
async fn a_wrong_message_between_rounds_is_answered_and_the_session_goes_on() {
    let server = relplan_server::start(config("between", false), catalog())
        .await
        .unwrap();
    let mut s = TcpStream::connect(server.addr).await.unwrap();
    let mut f = AsyncFrames::default();
    send_async(&mut s, &session_request(INSTANCE, None)).await;
    within("session-init", recv_async(&mut s, &mut f)).await;
    for wrong in [
        ClientMessage::Actions(vec![reboot("c1")]).encode(),
        b"<hello/>\0".to_vec(),
    ] {
        use tokio::io::AsyncWriteExt;
        s.write_all(&wrong).await.unwrap();
        match within("error", recv_async(&mut s, &mut f)).await {
            ServerMessage::Error { message } => {
                assert!(message.contains("expected a round-request"), "{message}")
            }
            other => panic!("expected an error, got {other:?}"),
        }
    }
    send_async(&mut s, &round_request()).await;
    assert!(matches!(
        within("round-init", recv_async(&mut s, &mut f)).await,
        ServerMessage::RoundInit { round_num: 1, .. }
    ));
    server.shutdown(Duration::from_secs(1)).await;
}

/// The task text a session request gets, or the server's error.
async fn task_for(cat: Catalog, problem: &str, language: Option<&str>) -> Result<String, String> {
    let server = relplan_server::start(config("language", false), cat)
        .await
        .unwrap();
    let mut s = TcpStream::connect(server.addr).await.unwrap();
    let mut f = AsyncFrames::default();
    send_async(&mut s, &session_request(problem, language)).await;
    let got = match within("session-init", recv_async(&mut s, &mut f)).await {
        ServerMessage::SessionInit { task, .. } => {
            Ok(relplan_protocol::task::decode_task(&task).unwrap())
        }
        ServerMessage::Error { message } => Err(message),
        other => panic!("unexpected {other:?}"),
    };
    server.shutdown(Duration::from_secs(1)).await;
    got
}

#[tokio::test]
async fn input_language_pddl_gets_the_task_in_ppddl() {
    // A PPDDL problem gets its own domain and problem as written.
    let dir = root().join("../shared/corpus/ppddl/ippc2008/triangle-tireworld");
    let (tire, _) = Catalog::load(&dir).unwrap();
    let text = task_for(tire, "p01", Some("pddl")).await.unwrap();
    let written = std::fs::read_to_string(dir.join("p01.pddl")).unwrap();
    let problem = &written[written.find("(define").unwrap()..];
    assert!(text.contains(problem.trim()), "{text}");
    assert!(text.contains("(define (domain triangle-tire)"), "{text}");
    // An RDDL instance gets relplan's PPDDL translation, which checks as
    // PPDDL; without the element it gets the RDDL.
    let ppddl = task_for(catalog(), INSTANCE, Some("pddl")).await.unwrap();
    let report = relplan_front::frontend::check_texts(
        &[("sysadmin.pddl", ppddl.as_str())],
        &relplan_front::model::check::CheckOptions { warnings: false },
    );
    assert!(!report.diags.has_errors(), "{ppddl}");
    assert_eq!(report.ppddl.problems.len(), 1);
    let rddl = task_for(catalog(), INSTANCE, None).await.unwrap();
    assert!(rddl.contains("domain sysadmin_mdp"), "{rddl}");
    // A language the server does not speak is refused by name.
    let err = task_for(catalog(), INSTANCE, Some("klingon"))
        .await
        .unwrap_err();
    assert!(
        err.contains("`klingon`") && err.contains("rddl or pddl"),
        "{err}"
    );
}
