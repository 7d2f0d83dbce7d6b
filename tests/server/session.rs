//! The session's states one at a time, with an async client on the
//! server's own runtime: resource requests in every state, shutdown
//! between rounds and within one, a zero-round session, and the message
//! timeout measured on tokio's paused clock. Bounded: every wait is a
//! tokio timeout or a paused-clock deadline.

use crate::common::{
    catalog, records, recv_async, send_async, temp_log, try_recv_async, AsyncFrames,
};
use relplan_protocol::{ClientMessage, ServerMessage};
use relplan_server::{Config, Ended};
use std::time::Duration;
use tokio::net::TcpStream;

const INSTANCE: &str = "sysadmin_inst_mdp__1";

async fn connect(addr: std::net::SocketAddr) -> (TcpStream, AsyncFrames) {
    (
        TcpStream::connect(addr).await.unwrap(),
        AsyncFrames::default(),
    )
}

async fn open_session(s: &mut TcpStream, f: &mut AsyncFrames) -> ServerMessage {
    send_async(
        s,
        &ClientMessage::SessionRequest {
            problem: INSTANCE.into(),
            client: "states".into(),
            input_language: None,
            no_header: false,
        },
    )
    .await;
    recv_async(s, f).await
}

async fn request_round(s: &mut TcpStream, f: &mut AsyncFrames) -> ServerMessage {
    send_async(
        s,
        &ClientMessage::RoundRequest {
            execute_policy: None,
        },
    )
    .await;
    recv_async(s, f).await
}

/// Bounds a test step in wall time.
async fn within<T>(what: &str, fut: impl std::future::Future<Output = T>) -> T {
    tokio::time::timeout(Duration::from_secs(30), fut)
        .await
        .unwrap_or_else(|_| panic!("{what}: no answer in 30 s"))
}

#[tokio::test]
async fn resource_requests_are_answered_between_rounds_and_within_a_turn() {
    let cfg = Config {
        port: 0,
        rounds: 1,
        ..Config::default()
    };
    let running = relplan_server::start(cfg, catalog()).await.unwrap();
    let (mut s, mut f) = connect(running.addr).await;
    within("session", async {
        assert!(matches!(
            open_session(&mut s, &mut f).await,
            ServerMessage::SessionInit { .. }
        ));
        // Between rounds.
        send_async(&mut s, &ClientMessage::ResourceRequest).await;
        match recv_async(&mut s, &mut f).await {
            ServerMessage::ResourceNotification {
                time_left,
                memory_left,
            } => {
                assert!(time_left > 0.0 && time_left <= 1_080_000.0);
                assert_eq!(memory_left, "enough");
            }
            m => panic!("expected a resource notification, got {m:?}"),
        }
        assert!(matches!(
            request_round(&mut s, &mut f).await,
            ServerMessage::RoundInit { round_num: 1, .. }
        ));
        assert!(matches!(
            recv_async(&mut s, &mut f).await,
            ServerMessage::Turn { turn_num: 1, .. }
        ));
        // Within a turn: answered, and the turn still waits for actions
        // (it is not a fault: the next turn is turn 2, with no error).
        send_async(&mut s, &ClientMessage::ResourceRequest).await;
        assert!(matches!(
            recv_async(&mut s, &mut f).await,
            ServerMessage::ResourceNotification { .. }
        ));
        send_async(&mut s, &ClientMessage::Actions(vec![])).await;
        assert!(matches!(
            recv_async(&mut s, &mut f).await,
            ServerMessage::Turn { turn_num: 2, .. }
        ));
    })
    .await;
    running.shutdown(Duration::from_millis(10)).await;
}

#[tokio::test]
async fn a_stopping_server_ends_idle_sessions_at_once_and_lets_a_round_in_play_finish() {
    let log = temp_log("shutdown");
    let cfg = Config {
        port: 0,
        rounds: 5,
        log: Some(log.clone()),
        ..Config::default()
    };
    let running = relplan_server::start(cfg, catalog()).await.unwrap();
    let addr = running.addr;
    // `idle` is between rounds; `busy` is in round 1.
    let (mut idle, mut fi) = connect(addr).await;
    let (mut busy, mut fb) = connect(addr).await;
    within("start", async {
        assert!(matches!(
            open_session(&mut idle, &mut fi).await,
            ServerMessage::SessionInit { .. }
        ));
        assert!(matches!(
            open_session(&mut busy, &mut fb).await,
            ServerMessage::SessionInit { .. }
        ));
        assert!(matches!(
            request_round(&mut busy, &mut fb).await,
            ServerMessage::RoundInit { .. }
        ));
        assert!(matches!(
            recv_async(&mut busy, &mut fb).await,
            ServerMessage::Turn { .. }
        ));
    })
    .await;
    let stopping = tokio::spawn(running.shutdown(Duration::from_secs(20)));
    within("the idle session", async {
        match recv_async(&mut idle, &mut fi).await {
            ServerMessage::SessionEnd { rounds_used, .. } => assert_eq!(rounds_used, 0),
            m => panic!("expected session-end, got {m:?}"),
        }
    })
    .await;
    // The busy session plays its round to the horizon, then ends.
    let turns = within("the busy session", async {
        let mut turns = 0;
        loop {
            send_async(&mut busy, &ClientMessage::Actions(vec![])).await;
            turns += 1;
            match recv_async(&mut busy, &mut fb).await {
                ServerMessage::Turn { .. } => {}
                ServerMessage::RoundEnd { turns_used, .. } => {
                    assert_eq!(turns_used, turns);
                    break turns;
                }
                m => panic!("expected a turn or round-end, got {m:?}"),
            }
        }
    })
    .await;
    within("session-end", async {
        match recv_async(&mut busy, &mut fb).await {
            ServerMessage::SessionEnd { rounds_used, .. } => assert_eq!(rounds_used, 1),
            m => panic!("expected session-end, got {m:?}"),
        }
    })
    .await;
    within("the server", stopping).await.unwrap();
    let recs = records(&log);
    assert_eq!(recs.len(), 1, "{recs:?}");
    assert_eq!(recs[0].turns, turns);
    assert_eq!(recs[0].ended, Ended::Horizon);
    // The server no longer accepts.
    assert!(TcpStream::connect(addr).await.is_err());
    let _ = std::fs::remove_file(&log);
}

#[tokio::test]
async fn a_session_of_zero_rounds_ends_after_its_init() {
    let cfg = Config {
        port: 0,
        rounds: 0,
        ..Config::default()
    };
    let running = relplan_server::start(cfg, catalog()).await.unwrap();
    let (mut s, mut f) = connect(running.addr).await;
    within("session", async {
        assert!(matches!(
            open_session(&mut s, &mut f).await,
            ServerMessage::SessionInit { num_rounds: 0, .. }
        ));
        match recv_async(&mut s, &mut f).await {
            ServerMessage::SessionEnd { rounds_used, .. } => assert_eq!(rounds_used, 0),
            m => panic!("expected session-end, got {m:?}"),
        }
    })
    .await;
    running.shutdown(Duration::from_millis(10)).await;
}

#[tokio::test(start_paused = true)]
async fn a_peer_stalled_mid_message_is_dropped_after_the_message_timeout() {
    let cfg = Config {
        port: 0,
        rounds: 1,
        message_timeout: Duration::from_millis(300),
        ..Config::default()
    };
    let running = relplan_server::start(cfg, catalog()).await.unwrap();
    let (mut s, mut f) = connect(running.addr).await;
    assert!(matches!(
        open_session(&mut s, &mut f).await,
        ServerMessage::SessionInit { .. }
    ));
    assert!(matches!(
        request_round(&mut s, &mut f).await,
        ServerMessage::RoundInit { .. }
    ));
    assert!(matches!(
        recv_async(&mut s, &mut f).await,
        ServerMessage::Turn { .. }
    ));
    {
        use tokio::io::AsyncWriteExt;
        s.write_all(b"<actions><action>").await.unwrap();
    }
    let t = tokio::time::Instant::now();
    assert!(
        try_recv_async(&mut s, &mut f).await.is_none(),
        "the server closes the stalled session"
    );
    // On the paused clock: the message timeout, not the session's (far
    // longer) idle deadline.
    let waited = t.elapsed();
    assert!(
        waited >= Duration::from_millis(300) && waited < Duration::from_secs(2),
        "closed after {waited:?}"
    );
    running.shutdown(Duration::from_millis(10)).await;
}
