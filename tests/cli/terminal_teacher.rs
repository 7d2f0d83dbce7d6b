//! The human teacher at the terminal, driven the way a person would use
//! it: `relplan rl --teacher human` runs in a tmux pane, and the test
//! reads the pane and types the answers. Bounded: at most 60 seconds and a
//! handful of keystrokes; the session is killed whatever happens.
//!
//! Without tmux the test says so and passes, unless
//! `RELPLAN_REQUIRE_TMUX` is set (as `.ci/run` does, having installed it).

use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

/// A tmux server of our own, on its own socket, run in the foreground
/// (`-D`: it needs no daemon, so it also runs where daemonising fails);
/// killed when dropped.
struct Server {
    socket: String,
    child: std::process::Child,
}

impl Server {
    fn start(socket: String) -> Server {
        let child = Command::new("tmux")
            .args(["-S", &socket, "-D"])
            .stdin(std::process::Stdio::null())
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .expect("tmux starts");
        let start = Instant::now();
        while !Path::new(&socket).exists() && start.elapsed() < Duration::from_secs(10) {
            std::thread::sleep(Duration::from_millis(20));
        }
        Server { socket, child }
    }

    fn run(&self, args: &[&str]) -> (bool, String) {
        let out = Command::new("tmux")
            .arg("-S")
            .arg(&self.socket)
            .args(args)
            .output()
            .expect("tmux runs");
        (
            out.status.success(),
            String::from_utf8_lossy(&out.stdout).into_owned(),
        )
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.run(&["kill-server"]);
        let _ = self.child.kill();
        let _ = self.child.wait();
        let _ = std::fs::remove_file(&self.socket);
    }
}

#[test]
fn a_human_teacher_answers_at_the_terminal() {
    if Command::new("tmux").arg("-V").output().is_err() {
        if std::env::var_os("RELPLAN_REQUIRE_TMUX").is_some() {
            panic!("tmux is required (RELPLAN_REQUIRE_TMUX is set) but not installed");
        }
        eprintln!("tmux is not installed: the terminal teacher's tmux test is skipped");
        return;
    }
    let root = crate::common::root();
    let out = std::env::temp_dir().join(format!("relplan-human-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let name = format!("relplan-test-{}", std::process::id());
    // ζ = 0: the agent knows nothing and plans at once, finds no plan and
    // asks; the pane stays open after the run so its end can be read.
    let cmd = format!(
        "cd '{}' && '{}' rl --algo rex-d --teacher human --zeta 0 --runs 1 --episodes 1 --max-actions 5 --samples 50 --domain domains/cranfield --problem cranfield_det -o '{}'; echo RL-EXIT=$?; sleep 60",
        root.display(),
        env!("CARGO_BIN_EXE_relplan"),
        out.display()
    );
    let server = Server::start(
        std::env::temp_dir()
            .join(format!("{name}.sock"))
            .display()
            .to_string(),
    );
    let (ok, _) = server.run(&[
        "new-session",
        "-d",
        "-s",
        &name,
        "-x",
        "200",
        "-y",
        "50",
        &cmd,
    ]);
    assert!(ok, "tmux could not open a session");
    let tmux = |args: &[&str]| server.run(args).1;
    let prompt = "teacher (action, number, `nothing` or `dead-end`)> ";
    let answers = ["1", "dead-end"];
    let mut answered = 0;
    let start = Instant::now();
    let pane = loop {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "the run did not end in 60 s; the pane shows:\n{}",
            tmux(&["capture-pane", "-p", "-t", &name, "-S", "-500"])
        );
        std::thread::sleep(Duration::from_millis(100));
        let pane = tmux(&["capture-pane", "-p", "-t", &name, "-S", "-500"]);
        if pane.contains("RL-EXIT=") {
            break pane;
        }
        let asked = pane.matches("the agent asks for a demonstration").count();
        let waiting = pane.trim_end().ends_with(prompt.trim_end());
        if waiting && asked > answered && answered < answers.len() {
            tmux(&["send-keys", "-t", &name, answers[answered], "Enter"]);
            answered += 1;
        }
    };
    assert!(pane.contains("RL-EXIT=0"), "{pane}");
    assert_eq!(answered, 2, "{pane}");
    assert!(pane.contains("state: "), "{pane}");
    assert!(pane.contains("actions:"), "{pane}");
    let csv = std::fs::read_to_string(out.join("episodes.csv")).expect("episodes.csv written");
    let row: Vec<&str> = csv
        .lines()
        .nth(1)
        .expect("one episode")
        .split(',')
        .collect();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let col = |n: &str| row[header.iter().position(|h| *h == n).unwrap()];
    // One demonstration followed, then the teacher called a dead end.
    assert_eq!(col("demonstrations"), "2", "{csv}");
    assert_eq!(col("actions"), "1", "{csv}");
    assert_eq!(col("dead_end"), "1", "{csv}");
    let _ = std::fs::remove_dir_all(&out);
}
