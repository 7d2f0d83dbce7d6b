//! The protocol codec: rddlsim's own capture decodes and re-encodes to the
//! same bytes, random messages round-trip, numbers are written as Java
//! writes them, the framing splits and refuses as documented, and the task
//! text of session-init is what rddlsim sends.

use crate::common::shared;
use proptest::prelude::*;
use relplan_protocol::task::{self as ptask, ActionError, Names};
use relplan_protocol::{
    java_double, ActionValue, ClientMessage, FluentValue, Frame, Framer, ServerMessage,
};

/// The raw capture: a header line `C->S 161 t=1.95`, that many bytes, a
/// newline.
fn capture() -> Vec<(String, Vec<u8>)> {
    let d =
        std::fs::read(shared().join("reference/transcripts/rddlsim-sysadmin-inst1-2rounds.raw"))
            .unwrap();
    let mut out = Vec::new();
    let mut i = 0;
    while i < d.len() {
        let j = i + d[i..].iter().position(|&b| b == b'\n').unwrap();
        let header = String::from_utf8(d[i..j].to_vec()).unwrap();
        let mut parts = header.split_whitespace();
        let dir = parts.next().unwrap().to_string();
        let len: usize = parts.next().unwrap().parse().unwrap();
        out.push((dir, d[j + 1..j + 1 + len].to_vec()));
        i = j + 1 + len + 1;
    }
    out
}

#[test]
fn rddlsim_capture_decodes_and_reencodes_byte_for_byte() {
    let msgs = capture();
    assert_eq!(msgs.len(), 169);
    let mut kinds = std::collections::BTreeMap::new();
    for (dir, bytes) in &msgs {
        assert_eq!(bytes.last(), Some(&0), "every message ends with one NUL");
        let (again, debug) = if dir == "C->S" {
            let m = ClientMessage::decode(bytes).unwrap();
            (m.encode(), format!("{m:?}"))
        } else {
            let m = ServerMessage::decode(bytes).unwrap();
            (m.encode(), format!("{m:?}"))
        };
        let kind = debug.split(['{', '(']).next().unwrap().trim().to_string();
        *kinds.entry(kind).or_insert(0) += 1;
        assert_eq!(
            String::from_utf8_lossy(&again),
            String::from_utf8_lossy(bytes),
            "re-encoding changed a {dir} message"
        );
    }
    assert_eq!(kinds["Turn"], 80);
    assert_eq!(kinds["Actions"], 80);
    assert_eq!(kinds["RoundEnd"], 2);
    // The round rewards add up to the session's total.
    let (mut rounds, mut total) = (0.0, None);
    for (dir, bytes) in &msgs {
        if dir == "S->C" {
            match ServerMessage::decode(bytes).unwrap() {
                ServerMessage::RoundEnd { round_reward, .. } => rounds += round_reward,
                ServerMessage::SessionEnd { total_reward, .. } => total = Some(total_reward),
                _ => {}
            }
        }
    }
    assert_eq!(total, Some(rounds));
}

#[test]
fn session_init_task_is_domain_and_instance_text() {
    let msgs = capture();
    let ServerMessage::SessionInit { task, .. } = ServerMessage::decode(&msgs[1].1).unwrap() else {
        panic!("the second message is session-init");
    };
    let text = ptask::decode_task(&task).unwrap();
    // rddlsim's copy of the files differs from the corpus in bracketing and
    // line ends, so compare what they mean: the same grounded task.
    let report = relplan_front::frontend::check_texts(
        &[("task", text.as_str())],
        &relplan_front::model::CheckOptions { warnings: false },
    );
    assert!(!report.diags.has_errors());
    let theirs = relplan_task::ground::ground(&report.model, 0).unwrap();
    let dir = shared().join("corpus/rddl/ippc2011/sysadmin/mdp");
    let ours =
        relplan_task::load::load(&[dir.join("domain.rddl"), dir.join("instance1.rddl")], None)
            .unwrap();
    assert_eq!(
        serde_json::to_string(&theirs).unwrap(),
        serde_json::to_string(&ours).unwrap()
    );
    // The layout: domain, a blank line, instance, a newline.
    assert!(text.starts_with("//") && text.ends_with("}\r\n\n"));
    let domain = std::fs::read_to_string(dir.join("domain.rddl")).unwrap();
    let instance = std::fs::read_to_string(dir.join("instance1.rddl")).unwrap();
    let ours = ptask::decode_task(&ptask::encode_task(&domain, &instance)).unwrap();
    assert_eq!(ours, format!("{domain}\n\n{instance}\n"));
}

#[test]
fn turns_carry_the_state_as_rddlsim_writes_it() {
    // Our encoding of the initial state of sysadmin 1 is byte for byte the
    // capture's first turn (which rddlsim wrote from the same state).
    let dir = shared().join("corpus/rddl/ippc2011/sysadmin/mdp");
    let task =
        relplan_task::load::load(&[dir.join("domain.rddl"), dir.join("instance1.rddl")], None)
            .unwrap();
    let msgs = capture();
    let first_turn = msgs
        .iter()
        .find(|(d, b)| d == "S->C" && String::from_utf8_lossy(b).contains("<turn>"))
        .unwrap();
    let ServerMessage::Turn { time_left, .. } = ServerMessage::decode(&first_turn.1).unwrap()
    else {
        panic!()
    };
    let ours = ServerMessage::Turn {
        turn_num: 1,
        time_left,
        immediate_reward: 0.0,
        observed: Some(ptask::state_fluents(&task, &task.init)),
    };
    assert_eq!(
        String::from_utf8_lossy(&ours.encode()),
        String::from_utf8_lossy(&first_turn.1)
    );
}

#[test]
fn numbers_are_written_as_java_writes_them() {
    // Java's Double.toString outputs, from the Java documentation's rules
    // and the capture.
    let cases = [
        (0.0, "0.0"),
        (-0.0, "-0.0"),
        (1080000.0, "1080000.0"),
        (1079782.0, "1079782.0"),
        (276.25, "276.25"),
        (9.25, "9.25"),
        (11.223117561270204, "11.223117561270204"),
        (-0.5, "-0.5"),
        (0.001, "0.001"),
        (0.0001, "1.0E-4"),
        (1.5e-7, "1.5E-7"),
        (9999999.0, "9999999.0"),
        (1e7, "1.0E7"),
        (1.08e7, "1.08E7"),
        (-2.5e10, "-2.5E10"),
        (f64::INFINITY, "Infinity"),
        (f64::NAN, "NaN"),
    ];
    for (x, java) in cases {
        assert_eq!(java_double(x), java, "{x:e}");
    }
}

#[test]
fn framing_splits_joins_and_refuses() {
    let a = ClientMessage::RoundRequest {
        execute_policy: None,
    }
    .encode();
    let b = ClientMessage::Actions(vec![]).encode();
    let mut both = a.clone();
    both.extend_from_slice(&b);
    // Any split of two messages gives the same two frames.
    for cut in 0..=both.len() {
        let mut f = Framer::new(1000);
        let mut frames = f.push(&both[..cut]);
        frames.extend(f.push(&both[cut..]));
        assert_eq!(
            frames,
            vec![
                Frame::Message(a[..a.len() - 1].to_vec()),
                Frame::Message(b[..b.len() - 1].to_vec())
            ]
        );
        assert!(!f.pending());
    }
    // Over the limit: refused, skipped up to its NUL, never stored; the
    // next message is read normally.
    let mut f = Framer::new(64);
    let big = vec![b'x'; 10_000];
    for chunk in big.chunks(100) {
        assert!(f.push(chunk).is_empty());
        assert!(f.pending_bytes() <= 10_000);
    }
    let mut rest = vec![0u8];
    rest.extend_from_slice(&a);
    let frames = f.push(&rest);
    assert_eq!(frames[0], Frame::TooLarge { bytes: 10_000 });
    assert_eq!(frames[1], Frame::Message(a[..a.len() - 1].to_vec()));
}

/// Bare XML elements (mdpsim's framing, and rddlsim's after
/// `<no-header/>`) end where their root closes, wherever the stream is
/// cut; declarations, comments, CDATA and quoted `>` do not end them.
#[test]
fn framing_ends_bare_messages_at_their_root_close() {
    let msgs: [&[u8]; 6] = [
        b"<session-request><name>c</name><problem>p01</problem></session-request>",
        b"<round-request/>",
        b"<act><action><name>move-car</name><term>l-1-1</term></action></act>",
        b"<?xml version=\"1.0\"?><!-- <not/> a tag --><a x=\"1>2\" y='/>'><a/><![CDATA[</a>]]></a>",
        b"<done/>",
        b"<turn><a><b/></a><a></a></turn>",
    ];
    let mut stream = Vec::new();
    for m in msgs {
        stream.extend_from_slice(m);
        stream.extend_from_slice(b"\n");
    }
    for cut in 0..=stream.len() {
        let mut f = Framer::new(1000);
        let mut frames = f.push(&stream[..cut]);
        frames.extend(f.push(&stream[cut..]));
        let want: Vec<Frame> = msgs.iter().map(|m| Frame::Message(m.to_vec())).collect();
        assert_eq!(frames, want, "cut at {cut}");
        assert!(!f.pending());
    }
    // A NUL still ends a message whose root never closed, and NULs and
    // white space between messages are no messages.
    let mut f = Framer::new(1000);
    let frames = f.push(b"\0 \n<actions>\0\0<done/>\0");
    assert_eq!(
        frames,
        vec![
            Frame::Message(b"<actions>".to_vec()),
            Frame::Message(b"<done/>".to_vec())
        ]
    );
    // An oversized bare message is counted to its close, not stored.
    let mut f = Framer::new(64);
    let mut big = b"<act>".to_vec();
    big.extend(std::iter::repeat_n(b'x', 10_000));
    big.extend_from_slice(b"</act><done/>");
    let frames = f.push(&big);
    assert_eq!(frames[0], Frame::TooLarge { bytes: 10_011 });
    assert_eq!(frames[1], Frame::Message(b"<done/>".to_vec()));
}

#[test]
fn bad_messages_are_errors_not_panics() {
    for bad in [
        &b""[..],
        b"<actions>",
        b"<actions><action></actions>",
        b"<turn><turn-num>x</turn-num></turn>",
        b"<?xml version=\"1.0\"?><hello/>",
        b"<actions/><actions/>",
        b"\xff\xfe<actions/>",
        b"<actions>&bogus;</actions>",
        b"<session-request/>",
    ] {
        let _ = ServerMessage::decode(bad);
        assert!(
            ClientMessage::decode(bad).is_err() || bad.starts_with(b"\xff"),
            "{}",
            String::from_utf8_lossy(bad)
        );
    }
    // Nesting is bounded.
    let deep = "<a>".repeat(10_000);
    assert!(ClientMessage::decode(deep.as_bytes()).is_err());
    // Escaped text survives.
    let m = ClientMessage::SessionRequest {
        problem: "a<b&c>".into(),
        client: "x".into(),
        input_language: None,
        no_header: false,
    };
    assert_eq!(ClientMessage::decode(&m.encode()).unwrap(), m);
}

#[test]
fn sent_actions_are_read_by_name_with_every_problem_named() {
    let dir = shared().join("corpus/rddl/ippc2011/sysadmin/mdp");
    let task =
        relplan_task::load::load(&[dir.join("domain.rddl"), dir.join("instance1.rddl")], None)
            .unwrap();
    let names = Names::new(&task);
    let act = |name: &str, args: &[&str], value: &str| ActionValue {
        name: name.into(),
        args: args.iter().map(|s| s.to_string()).collect(),
        value: value.into(),
    };
    let mut out = task.noop();
    // rddlsim matches names case-insensitively, with - and _ alike.
    let errs = names.read_actions(&task, &[act("REBOOT", &["c7"], "TRUE")], &mut out);
    assert!(errs.is_empty());
    let i = task.action_index("reboot(c7)").unwrap();
    assert_eq!(out[i], 1.0);
    let mut out = task.noop();
    let errs = names.read_actions(
        &task,
        &[
            act("rebooot", &["c1"], "true"),
            act("reboot", &[], "true"),
            act("reboot", &["c99"], "true"),
        ],
        &mut out,
    );
    assert!(matches!(errs[0], ActionError::UnknownName(_)));
    assert!(matches!(
        errs[1],
        ActionError::WrongArity {
            expected: 1,
            given: 0,
            ..
        }
    ));
    assert!(matches!(errs[2], ActionError::UnknownObject { .. }));
    assert_eq!(out, task.noop());
    // Actions out and back.
    let mut a = task.noop();
    a[i] = 1.0;
    let sent = ptask::actions_message(&task, &a);
    let mut back = task.noop();
    assert!(names.read_actions(&task, &sent, &mut back).is_empty());
    assert_eq!(back, a);
    // A state out and back.
    let mut s = task.init.clone();
    s[3] = 0.0;
    let fs = ptask::state_fluents(&task, &s);
    let mut read = vec![1.0; s.len()];
    assert!(names.read_state(&task, &fs, &mut read).is_empty());
    assert_eq!(read, s);
}

fn name() -> impl Strategy<Value = String> {
    "[a-z][a-z0-9_-]{0,12}"
}

fn text() -> impl Strategy<Value = String> {
    // Any printable text, markup characters included.
    "[ -~]{0,20}".prop_map(|s| s.trim().to_string())
}

fn number() -> impl Strategy<Value = f64> {
    prop_oneof![
        any::<i32>().prop_map(|i| i as f64),
        (-1e12f64..1e12),
        (-1e-3f64..1e-3),
        any::<f64>().prop_filter("finite", |x| x.is_finite()),
    ]
}

fn fluent() -> impl Strategy<Value = FluentValue> {
    (name(), prop::collection::vec(name(), 0..3), text())
        .prop_map(|(name, args, value)| FluentValue { name, args, value })
}

fn client_message() -> impl Strategy<Value = ClientMessage> {
    prop_oneof![
        (text(), text(), prop::option::of(name()), any::<bool>()).prop_map(
            |(problem, client, input_language, no_header)| ClientMessage::SessionRequest {
                problem,
                client,
                input_language,
                no_header
            }
        ),
        prop::option::of(name())
            .prop_map(|execute_policy| ClientMessage::RoundRequest { execute_policy }),
        prop::collection::vec(
            (name(), prop::collection::vec(name(), 0..3), text())
                .prop_map(|(name, args, value)| ActionValue { name, args, value }),
            0..4
        )
        .prop_map(ClientMessage::Actions),
        Just(ClientMessage::ResourceRequest),
    ]
}

fn server_message() -> impl Strategy<Value = ServerMessage> {
    prop_oneof![
        ("[A-Za-z0-9+/=]{0,40}", any::<u64>(), any::<u64>(), number()).prop_map(
            |(task, session_id, num_rounds, time_allowed)| ServerMessage::SessionInit {
                task,
                session_id,
                num_rounds,
                time_allowed
            }
        ),
        (any::<u64>(), any::<u64>(), number()).prop_map(|(round_num, round_left, time_left)| {
            ServerMessage::RoundInit {
                round_num,
                round_left,
                time_left,
            }
        }),
        (
            any::<u64>(),
            number(),
            number(),
            prop::option::of(prop::collection::vec(fluent(), 0..4))
        )
            .prop_map(|(turn_num, time_left, immediate_reward, observed)| {
                ServerMessage::Turn {
                    turn_num,
                    time_left,
                    immediate_reward,
                    observed,
                }
            }),
        (
            text(),
            text(),
            any::<u64>(),
            number(),
            any::<u64>(),
            any::<i64>(),
            number()
        )
            .prop_map(
                |(
                    instance,
                    client,
                    round_num,
                    round_reward,
                    turns_used,
                    time_left,
                    immediate_reward,
                )| {
                    ServerMessage::RoundEnd {
                        instance,
                        client,
                        round_num,
                        round_reward,
                        turns_used,
                        time_left,
                        immediate_reward,
                    }
                }
            ),
        (
            text(),
            number(),
            any::<u64>(),
            text(),
            any::<u64>(),
            any::<i64>()
        )
            .prop_map(
                |(instance, total_reward, rounds_used, client, session_id, time_left)| {
                    ServerMessage::SessionEnd {
                        instance,
                        total_reward,
                        rounds_used,
                        client,
                        session_id,
                        time_left,
                    }
                }
            ),
        (number(), text()).prop_map(|(time_left, memory_left)| {
            ServerMessage::ResourceNotification {
                time_left,
                memory_left,
            }
        }),
        text().prop_map(|message| ServerMessage::Error { message }),
    ]
}

/// Which message a client message is. No wildcard: a new message does not
/// compile here until the strategies above generate it too.
fn client_kind(m: &ClientMessage) -> usize {
    match m {
        ClientMessage::SessionRequest { .. } => 0,
        ClientMessage::RoundRequest { .. } => 1,
        ClientMessage::Actions(_) => 2,
        ClientMessage::ResourceRequest => 3,
    }
}
const CLIENT_KINDS: usize = 4;

/// Which message a server message is (no wildcard, as [`client_kind`]).
fn server_kind(m: &ServerMessage) -> usize {
    match m {
        ServerMessage::SessionInit { .. } => 0,
        ServerMessage::RoundInit { .. } => 1,
        ServerMessage::Turn { .. } => 2,
        ServerMessage::RoundEnd { .. } => 3,
        ServerMessage::SessionEnd { .. } => 4,
        ServerMessage::ResourceNotification { .. } => 5,
        ServerMessage::Error { .. } => 6,
    }
}
const SERVER_KINDS: usize = 7;

/// The round-trip properties cover every message of both directions.
#[test]
fn the_round_trip_strategies_generate_every_message() {
    use proptest::strategy::ValueTree;
    let mut runner = proptest::test_runner::TestRunner::deterministic();
    let (mut client, mut server) = (vec![false; CLIENT_KINDS], vec![false; SERVER_KINDS]);
    for _ in 0..500 {
        let c = client_message().new_tree(&mut runner).unwrap().current();
        client[client_kind(&c)] = true;
        let m = server_message().new_tree(&mut runner).unwrap().current();
        server[server_kind(&m)] = true;
    }
    assert!(
        client.iter().all(|&x| x),
        "client messages never generated: {client:?}"
    );
    assert!(
        server.iter().all(|&x| x),
        "server messages never generated: {server:?}"
    );
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    #[test]
    fn client_messages_round_trip(m in client_message()) {
        prop_assert_eq!(ClientMessage::decode(&m.encode()).unwrap(), m);
    }

    #[test]
    fn server_messages_round_trip(m in server_message()) {
        prop_assert_eq!(ServerMessage::decode(&m.encode()).unwrap(), m);
    }

    #[test]
    fn java_doubles_read_back_exactly(x in number()) {
        let s = java_double(x);
        prop_assert_eq!(s.replace('E', "e").parse::<f64>().unwrap(), x);
        prop_assert!(s.contains('.') || !s.chars().any(|c| c.is_ascii_digit()));
    }

    #[test]
    fn arbitrary_bytes_never_panic_the_decoder(bytes in prop::collection::vec(any::<u8>(), 0..200)) {
        let _ = ClientMessage::decode(&bytes);
        let _ = ServerMessage::decode(&bytes);
    }
}
