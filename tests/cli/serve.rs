//! `relplan serve` as a process: the results log survives killing the
//! server between rounds, and Ctrl-C (SIGINT) stops it cleanly. Bounded:
//! every read has a timeout and the server is killed on every path.

use relplan_protocol::{ClientMessage, Frame, Framer, ServerMessage};
use std::io::{BufRead, Read, Write};
use std::net::TcpStream;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::Duration;

struct Server {
    child: Child,
    addr: String,
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn serve(log: &Path) -> Server {
    let dir = crate::common::root().join("../shared/corpus/rddl/ippc2011/sysadmin/mdp");
    let mut child = Command::new(env!("CARGO_BIN_EXE_relplan"))
        .args(["serve", "--dir"])
        .arg(&dir)
        .args(["--port", "0", "--rounds", "3", "--log"])
        .arg(log)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut line = String::new();
    std::io::BufReader::new(child.stderr.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    // "serving 10 instance(s) on 127.0.0.1:PORT (...)"
    let addr = line
        .split(" on ")
        .nth(1)
        .and_then(|s| s.split_whitespace().next())
        .unwrap_or_else(|| panic!("unexpected first line: {line}"))
        .to_string();
    assert!(
        addr.starts_with("127.0.0.1:"),
        "binds loopback by default: {addr}"
    );
    Server { child, addr }
}

struct Peer {
    s: TcpStream,
    f: Framer,
    ready: std::collections::VecDeque<Frame>,
}

impl Peer {
    fn send(&mut self, m: &ClientMessage) {
        self.s.write_all(&m.encode()).unwrap();
    }
    fn recv(&mut self) -> ServerMessage {
        let mut buf = [0u8; 65536];
        loop {
            if let Some(Frame::Message(b)) = self.ready.pop_front() {
                return ServerMessage::decode(&b).unwrap();
            }
            let n = self.s.read(&mut buf).unwrap();
            assert!(n > 0);
            let frames = self.f.push(&buf[..n]);
            self.ready.extend(frames);
        }
    }
}

fn temp(name: &str) -> PathBuf {
    let p = std::env::temp_dir().join(format!("relplan-serve-{name}-{}.jsonl", std::process::id()));
    let _ = std::fs::remove_file(&p);
    p
}

#[test]
fn the_log_survives_killing_the_server_between_rounds() {
    let log = temp("kill");
    let mut server = serve(&log);
    let s = TcpStream::connect(&server.addr).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(30))).unwrap();
    let mut peer = Peer {
        s,
        f: Framer::new(1 << 20),
        ready: Default::default(),
    };
    peer.send(&ClientMessage::SessionRequest {
        problem: "sysadmin_inst_mdp__1".into(),
        client: "killer".into(),
        input_language: None,
        no_header: false,
    });
    assert!(matches!(peer.recv(), ServerMessage::SessionInit { .. }));
    peer.send(&ClientMessage::RoundRequest {
        execute_policy: None,
    });
    assert!(matches!(peer.recv(), ServerMessage::RoundInit { .. }));
    let reward = loop {
        match peer.recv() {
            ServerMessage::Turn { .. } => peer.send(&ClientMessage::Actions(vec![])),
            ServerMessage::RoundEnd { round_reward, .. } => break round_reward,
            m => panic!("{m:?}"),
        }
    };
    // Killed (SIGKILL) before the second round.
    server.child.kill().unwrap();
    server.child.wait().unwrap();
    let text = std::fs::read_to_string(&log).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 1, "{text}");
    let rec: serde_json::Value = serde_json::from_str(lines[0]).unwrap();
    assert_eq!(rec["reward"].as_f64().unwrap(), reward);
    assert_eq!(rec["round"], 0);
    assert_eq!(rec["turns"], 40);
    assert_eq!(rec["client"], "killer");
    // `relplan results` reads it.
    let o = Command::new(env!("CARGO_BIN_EXE_relplan"))
        .arg("results")
        .arg(&log)
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("killer") && out.contains("sysadmin_inst_mdp__1"),
        "{out}"
    );
    let _ = std::fs::remove_file(&log);
}

#[test]
fn ctrl_c_stops_the_server_cleanly() {
    let log = temp("int");
    let mut server = serve(&log);
    let pid = server.child.id().to_string();
    assert!(Command::new("kill")
        .args(["-INT", &pid])
        .status()
        .unwrap()
        .success());
    let t = std::time::Instant::now();
    loop {
        if let Some(status) = server.child.try_wait().unwrap() {
            assert!(status.success(), "{status:?}");
            break;
        }
        assert!(
            t.elapsed() < Duration::from_secs(10),
            "still running 10 s after SIGINT"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    let _ = std::fs::remove_file(&log);
}
