//! Grounding: every corpus instance grounds, deterministically, into a task
//! that survives serialization; simplification does what it says.

use relplan_front::frontend::{check_files, check_texts, collect_sets};
use relplan_front::model::CheckOptions;
use relplan_task::ground::{self, dbn::Dbn, GroundTask, Op};

/// Tasks with more code than this are grounded and checked once, not
/// twice and serialized (RecSim's largest instance has 27 million
/// instructions: its JSON is gigabytes).
const LARGE: usize = 2_000_000;

fn code_size(t: &GroundTask) -> usize {
    t.next_cpfs
        .iter()
        .chain(&t.interm_cpfs)
        .chain(&t.reward)
        .map(|c| c.ops.len())
        .sum()
}

#[test]
fn every_corpus_instance_grounds_deterministically() {
    let mut n = 0;
    for set in collect_sets(&crate::common::rddl_roots()).unwrap() {
        let pomdp = set[0].to_string_lossy().contains("/pomdp/");
        let r = check_files(&set, &CheckOptions::default()).unwrap();
        for i in 0..r.model.instances.len() {
            let t = ground::ground(&r.model, i)
                .unwrap_or_else(|e| panic!("{}: {e:?}", r.model.instances[i].name));
            assert!(!t.state.is_empty());
            assert_eq!(t.next_cpfs.len(), t.state.len());
            assert_eq!(t.init.len(), t.state.len());
            if pomdp {
                assert!(
                    !t.observs.is_empty(),
                    "{}: POMDP without observations",
                    t.instance
                );
                assert_eq!(t.observ_cpfs.len(), t.observs.len());
            }
            n += 1;
            if code_size(&t) > LARGE {
                continue;
            }
            // Grounding twice gives byte-identical output.
            let again = ground::ground(&r.model, i).unwrap();
            let (a, b) = (
                serde_json::to_string(&t).unwrap(),
                serde_json::to_string(&again).unwrap(),
            );
            assert!(a == b, "{}: grounding is not deterministic", t.instance);
            // And the file form reads back to the same task.
            let back: GroundTask = serde_json::from_str(&a).unwrap();
            assert_eq!(back, t);
        }
    }
    // 320 of IPPC 2011 and 2014, 160 of 2018 and 49 of 2023.
    assert_eq!(n, 320 + 160 + 49);
}

fn ground_text(text: &str) -> GroundTask {
    let r = check_texts(&[("t.rddl", text)], &CheckOptions::default());
    assert!(!r.diags.has_errors(), "{:?}", r.diags.items);
    ground::ground(&r.model, 0).unwrap()
}

const TIRES: &str = "
domain t {
    types { loc : object; };
    pvariables {
        ROAD(loc, loc) : { non-fluent, bool, default = false };
        P : { non-fluent, real, default = 0.5 };
        at(loc) : { state-fluent, bool, default = false };
        spare : { state-fluent, bool, default = true };
        go(loc, loc) : { action-fluent, bool, default = false };
    };
    cpfs {
        at'(?l) = if (exists_{?f : loc} [go(?f, ?l)]) then Bernoulli(P) else at(?l) ^ ~exists_{?t : loc} [go(?l, ?t)];
        spare' = spare;
    };
    reward = sum_{?l : loc} [at(?l)] + spare;
    action-preconditions {
        forall_{?f : loc, ?t : loc} [go(?f, ?t) => at(?f) ^ ROAD(?f, ?t)];
    };
}
non-fluents nf { domain = t; objects { loc : {a, b, c}; }; non-fluents { ROAD(a, b); ROAD(b, c); P = 0.7; }; }
instance i { domain = t; non-fluents = nf; init-state { at(a); }; max-nondef-actions = 1; horizon = 5; discount = 1.0; }
";

#[test]
fn non_fluents_fold_and_impossible_actions_are_pruned() {
    let t = ground_text(TIRES);
    // 9 groundings of go, of which only go(a, b) and go(b, c) have a road.
    let names: Vec<&str> = t.actions.iter().map(|a| a.name.as_str()).collect();
    assert_eq!(names, vec!["go(a, b)", "go(b, c)"]);
    assert_eq!(t.pruned_actions.len(), 7);
    // `spare` never changes: a constant, folded into the reward.
    let spare = t.state.iter().position(|f| f.name == "spare").unwrap() as u32;
    assert_eq!(t.constant_state, vec![spare]);
    assert!(!t.reward.iter().any(|c| c.ops.contains(&Op::State(spare))));
    // The non-fluent P = 0.7 is a constant in the code.
    let at_b = t.state.iter().position(|f| f.name == "at(b)").unwrap();
    assert!(
        t.next_cpfs[at_b].ops.contains(&Op::Const(0.7)),
        "{:?}",
        t.next_cpfs[at_b]
    );
    // No ROAD or P lookups remain anywhere.
    assert_eq!(
        t.init[t.state.iter().position(|f| f.name == "at(a)").unwrap()],
        1.0
    );
}

#[test]
fn dbn_parents_are_what_the_cpfs_read() {
    let t = ground_text(TIRES);
    let dbn = Dbn::new(&t);
    let at_b = t.state.iter().position(|f| f.name == "at(b)").unwrap();
    // at(b)' reads go(a, b) (arriving), at(b) and go(b, c) (leaving).
    let node = dbn
        .graph
        .node_indices()
        .find(|&n| dbn.graph[n] == ground::dbn::Node::Next(at_b as u32))
        .unwrap();
    let mut parents: Vec<String> = dbn
        .parents(node)
        .into_iter()
        .map(|p| match p {
            ground::dbn::Node::State(i) => t.state[*i as usize].name.clone(),
            ground::dbn::Node::Action(i) => t.actions[*i as usize].name.clone(),
            other => format!("{other:?}"),
        })
        .collect();
    parents.sort();
    assert_eq!(parents, vec!["at(b)", "go(a, b)", "go(b, c)"]);
    let dot = dbn.to_dot(&t);
    assert!(dot.starts_with("digraph dbn {"));
    assert!(dot.contains("label=\"at(b)'\""));
    // The two-slice drawing: one column per layer in the order state at t,
    // actions, state at t+1, reward (no interm fluents here), each column
    // a rank=same group (held inside clusters by newrank), chained in that
    // order by invisible edges; every node in exactly one column.
    assert!(dot.contains("newrank=true"));
    let titles: Vec<&str> = dot
        .lines()
        .filter_map(|l| {
            l.split("label=\"")
                .nth(1)
                .filter(|_| l.contains("subgraph cluster_"))
        })
        .map(|r| r.split('"').next().unwrap())
        .collect();
    assert_eq!(
        titles,
        ["state at t", "actions at t", "state at t+1", "reward"]
    );
    let columns: Vec<Vec<String>> = dot
        .lines()
        .filter_map(|l| l.trim().strip_prefix("{ rank=same;"))
        .map(|r| {
            r.trim_end_matches('}')
                .split(';')
                .map(|n| n.trim().to_string())
                .filter(|n| !n.is_empty())
                .collect()
        })
        .collect();
    assert_eq!(columns.len(), 4);
    assert_eq!(columns[0].len(), t.state.len());
    assert_eq!(columns[1].len(), t.actions.len());
    assert_eq!(columns[2].len(), t.state.len());
    let all: usize = columns.iter().map(Vec::len).sum();
    assert_eq!(all, dbn.graph.node_count());
    for w in columns.windows(2) {
        assert!(
            dot.contains(&format!(
                "{} -> {} [style=invis, weight=100];",
                w[0][0], w[1][0]
            )),
            "{dot}"
        );
    }
}

#[test]
fn guarded_aggregations_skip_only_neutral_bodies() {
    // prod over (?a, ?b) of `if (LINK(?a) ^ on(?b)) then 0.5 else 1.0`: the
    // guard LINK(?a) is tested once per ?a. With LINK true for a1 and a2 (not
    // a3) and on(b1), on(b2) true, four bodies are 0.5: the product is 1/16.
    // The sum over the same pairs of `LINK(?a) ^ on(?b)` is 4.
    let text = "
domain g {
    types { t : object; u : object; };
    pvariables {
        LINK(t) : { non-fluent, bool, default = false };
        on(u) : { state-fluent, bool, default = false };
        a : { action-fluent, bool, default = false };
    };
    cpfs { on'(?b) = on(?b) | a; };
    reward = [prod_{?x : t, ?y : u} [if (LINK(?x) ^ on(?y)) then 0.5 else 1.0]]
        + 100 * [sum_{?x : t, ?y : u} (LINK(?x) ^ on(?y))];
}
non-fluents nf { domain = g; objects { t : {a1, a2, a3}; u : {b1, b2, b3}; }; non-fluents { LINK(a1); LINK(a2); }; }
instance i { domain = g; non-fluents = nf; init-state { on(b1); on(b2); }; max-nondef-actions = 1; horizon = 1; discount = 1.0; }
";
    let t = ground_text(text);
    let mut sim = relplan_task::sim::Simulator::new(&t);
    let r = sim
        .step(&t.init, &t.noop(), &mut relplan_task::sim::rng(0))
        .unwrap();
    assert_eq!(r, 1.0 / 16.0 + 400.0);
}

#[test]
fn aggregations_driven_by_a_non_fluent_visit_its_true_entries() {
    // R(?y, ?x) is true for (b1, a1), (b2, a1), (b2, a3); q(?x, ?y) for
    // (a1, b2), (a2, b2), (a3, b1). The only pair with both is x = a1,
    // y = b2. Each aggregation below is enumerated by R with its arguments
    // in another order than the variables: the driven variable first (with
    // the other bound outside), or last.
    let text = "
domain d {
    types { t : object; u : object; };
    pvariables {
        R(u, t) : { non-fluent, bool, default = false };
        q(t, u) : { state-fluent, bool, default = false };
        p(t) : { state-fluent, bool, default = false };
        a : { action-fluent, bool, default = false };
    };
    cpfs {
        q'(?x, ?y) = q(?x, ?y);
        p'(?x) = exists_{?y : u} [R(?y, ?x) ^ q(?x, ?y)];
    };
    reward = [sum_{?x : t, ?y : u} [R(?y, ?x) ^ q(?x, ?y)]]
        + 10 * [sum_{?x : t} [exists_{?y : u} [q(?x, ?y) ^ R(?y, ?x)]]]
        + 100 * [sum_{?y : u, ?x : t} [if (R(?y, ?x)) then q(?x, ?y) else 0]];
}
non-fluents nf { domain = d; objects { t : {a1, a2, a3}; u : {b1, b2}; };
    non-fluents { R(b1, a1); R(b2, a1); R(b2, a3); }; }
instance i { domain = d; non-fluents = nf; init-state { q(a1, b2); q(a2, b2); q(a3, b1); };
    max-nondef-actions = 1; horizon = 1; discount = 1.0; }
";
    let t = ground_text(text);
    let mut sim = relplan_task::sim::Simulator::new(&t);
    let r = sim
        .step(&t.init, &t.noop(), &mut relplan_task::sim::rng(0))
        .unwrap();
    assert_eq!(r, 1.0 + 10.0 + 100.0);
    let next = sim.next_state_probabilities(&t.init, &t.noop()).unwrap();
    let p = |name: &str| next[t.state.iter().position(|f| f.name == name).unwrap()];
    assert_eq!((p("p(a1)"), p("p(a2)"), p("p(a3)")), (1.0, 0.0, 0.0));
}

/// Each pass of the grounder is logged with its time at debug level, in
/// the order it runs (as PROST's parser prints `...finished`). The logging
/// runs in a child process of this test binary that runs only this test:
/// tracing caches each log site's interest process-wide, so a subscriber
/// scoped to one test thread can miss sites that other tests' threads hit
/// first.
#[test]
fn the_grounders_passes_are_logged_in_order_with_their_times() {
    const CHILD: &str = "RELPLAN_TEST_GROUNDING_LOG";
    let dir = crate::common::root().join("domains/triangle-tireworld");
    if std::env::var_os(CHILD).is_some() {
        tracing_subscriber::fmt()
            .with_max_level(tracing::Level::DEBUG)
            .with_ansi(false)
            .with_writer(std::io::stderr)
            .init();
        relplan_task::load::load(&[dir], Some("triangle_tireworld_1")).unwrap();
        return;
    }
    let out = std::process::Command::new(std::env::current_exe().unwrap())
        .args([
            "--exact",
            "ground::the_grounders_passes_are_logged_in_order_with_their_times",
            "--nocapture",
            "--test-threads=1",
        ])
        .env(CHILD, "1")
        .output()
        .unwrap();
    let log = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "the child failed:\n{log}");
    let passes = [
        "fluents",
        "initial state",
        "instantiate",
        "fixpoint",
        "prune actions",
        "order",
        "emit",
    ];
    let mut at = 0;
    for p in passes {
        let line = format!("grounding: {p} ...finished");
        let i = log[at..]
            .find(&line)
            .unwrap_or_else(|| panic!("no `{line}` after the passes before it:\n{log}"));
        at += i + line.len();
        assert!(
            log[at..].split('\n').next().unwrap().contains("elapsed="),
            "{log}"
        );
    }
}
