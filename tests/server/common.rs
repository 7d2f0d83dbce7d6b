//! Helpers shared by this binary's tests: the workspace's own
//! (`relplan-test-support`) and those only these tests need.

pub use relplan_test_support::*;

use relplan_server::{Catalog, RoundRecord};
use std::path::{Path, PathBuf};

/// A minimal async client for the paused-clock tests (it must run on the
/// server's runtime for tokio's clock to be shared).
pub async fn send_async(s: &mut tokio::net::TcpStream, m: &relplan_protocol::ClientMessage) {
    use tokio::io::AsyncWriteExt;
    s.write_all(&m.encode()).await.unwrap();
}

/// The frames read so far on an async connection.
pub struct AsyncFrames {
    pub framer: relplan_protocol::Framer,
    pub ready: std::collections::VecDeque<relplan_protocol::Frame>,
}

impl Default for AsyncFrames {
    fn default() -> AsyncFrames {
        AsyncFrames {
            framer: relplan_protocol::Framer::new(1 << 20),
            ready: Default::default(),
        }
    }
}

/// The next message; `None` when the server closed the connection.
pub async fn try_recv_async(
    s: &mut tokio::net::TcpStream,
    f: &mut AsyncFrames,
) -> Option<relplan_protocol::ServerMessage> {
    use tokio::io::AsyncReadExt;
    let mut buf = vec![0u8; 65536];
    loop {
        if let Some(relplan_protocol::Frame::Message(b)) = f.ready.pop_front() {
            return Some(relplan_protocol::ServerMessage::decode(&b).unwrap());
        }
        let n = s.read(&mut buf).await.ok()?;
        if n == 0 {
            return None;
        }
        let frames = f.framer.push(&buf[..n]);
        f.ready.extend(frames);
    }
}

/// The next message, which must come.
pub async fn recv_async(
    s: &mut tokio::net::TcpStream,
    f: &mut AsyncFrames,
) -> relplan_protocol::ServerMessage {
    try_recv_async(s, f)
        .await
        .expect("the server closed the connection")
}

pub fn catalog() -> Catalog {
    let mut cat = Catalog::default();
    for dir in [
        root().join("../shared/corpus/rddl/ippc2011/sysadmin/mdp"),
        root().join("domains/triangle-tireworld"),
    ] {
        let (c, problems) = Catalog::load(&dir).unwrap();
        assert!(problems.is_empty(), "{problems:?}");
        cat.instances.extend(c.instances);
    }
    cat
}

pub fn temp_log(name: &str) -> PathBuf {
    let p = std::env::temp_dir().join(format!(
        "relplan-e2e-{name}-{}-{}.jsonl",
        std::process::id(),
        std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .unwrap()
            .as_nanos()
    ));
    let _ = std::fs::remove_file(&p);
    p
}

pub fn records(log: &Path) -> Vec<RoundRecord> {
    let (r, bad) = relplan_server::read_log(log).unwrap();
    assert_eq!(bad, 0);
    r
}
