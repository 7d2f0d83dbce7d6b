//! No input panics the parser, the checker or the printer: mutated and
//! truncated corpus files (a bounded property test), and the regression
//! inputs in `tests/data/fuzz/`.

use proptest::prelude::*;
use relplan_front::diag::Diagnostics;
use relplan_front::frontend::{check_texts, collect_sets, with_big_stack};
use relplan_front::model::CheckOptions;
use relplan_front::source::FileId;
use relplan_front::syntax::{parse_file, printer, sexpr};
use std::sync::LazyLock;

static CORPUS: LazyLock<Vec<String>> = LazyLock::new(|| {
    let root = crate::common::root().join("../shared/corpus/rddl");
    let sets = collect_sets(&[root]).expect("corpus");
    // Domains and a few instances of each set, to keep cases cheap.
    sets.iter()
        .flat_map(|s| s.iter().take(3))
        // Some corpus files are Latin-1; they are read as the loader reads them.
        .map(|p| String::from_utf8_lossy(&std::fs::read(p).unwrap()).into_owned())
        .collect()
});

/// Every diagnostic's span lies inside the one file checked, and it renders.
fn diagnostics_point_into(r: &relplan_front::frontend::SetReport, text: &str) {
    for d in &r.diags.items {
        assert!(
            d.span.lo <= d.span.hi && d.span.hi as usize <= text.len(),
            "span out of the file: {d:?}"
        );
        let _ = relplan_front::diag::render(d, &r.sources, false);
    }
}

/// Parses and checks a text; if it parses cleanly, printing must round-trip.
fn exercise(text: &str) {
    let r = check_texts(&[("fuzz.rddl", text)], &CheckOptions::default());
    diagnostics_point_into(&r, text);
    let mut diags = Diagnostics::new();
    let ast = parse_file(FileId(0), text, &mut diags);
    if !diags.has_errors() {
        let printed = printer::print_file(&ast);
        let mut d2 = Diagnostics::new();
        let back = parse_file(FileId(0), &printed, &mut d2);
        assert!(
            !d2.has_errors(),
            "printed text does not parse:\n{printed}\n{:?}",
            d2.items
        );
        assert_eq!(sexpr::file(&back), sexpr::file(&ast));
    }
}

#[derive(Debug, Clone)]
enum Mutation {
    Delete(usize, usize),
    Insert(usize, &'static str),
    Duplicate(usize, usize),
    Truncate(usize),
    Byte(usize, u8),
}

const TOKENS: &[&str] = &[
    "(",
    ")",
    "[",
    "]",
    "{",
    "}",
    ";",
    ",",
    "=",
    "==",
    "~",
    "^",
    "|",
    "=>",
    "?x",
    "@a",
    "$o",
    "sum_{?z : t} ",
    "exists_{",
    "if ",
    " then ",
    " else ",
    "'",
    "-",
    "99999999999999999999999",
    "1e999",
    "\0",
    "é",
    "//",
    "/*",
    "\n",
    "Bernoulli(",
    "Discrete(",
    "KronDelta(",
    "pos-inf",
    "domain ",
    "instance ",
    "non-fluents ",
    "cpfs {",
    "max[",
    "switch (",
    "case @a : ",
    "level = 1",
];

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (any::<usize>(), 1usize..40).prop_map(|(p, n)| Mutation::Delete(p, n)),
        (any::<usize>(), prop::sample::select(TOKENS)).prop_map(|(p, t)| Mutation::Insert(p, t)),
        (any::<usize>(), 1usize..200).prop_map(|(p, n)| Mutation::Duplicate(p, n)),
        any::<usize>().prop_map(Mutation::Truncate),
        (any::<usize>(), any::<u8>()).prop_map(|(p, b)| Mutation::Byte(p, b)),
    ]
}

fn apply(text: &str, muts: &[Mutation]) -> String {
    let mut b = text.as_bytes().to_vec();
    for m in muts {
        let len = b.len().max(1);
        match m {
            Mutation::Delete(p, n) => {
                let p = p % len;
                let e = (p + n).min(b.len());
                if p < e {
                    b.drain(p..e);
                }
            }
            Mutation::Insert(p, t) => {
                let p = p % (b.len() + 1);
                b.splice(p..p, t.bytes());
            }
            Mutation::Duplicate(p, n) => {
                let p = p % len;
                let e = (p + n).min(b.len());
                if p < e {
                    let chunk = b[p..e].to_vec();
                    b.splice(e..e, chunk);
                }
            }
            Mutation::Truncate(p) => b.truncate(p % len),
            Mutation::Byte(p, x) => {
                if !b.is_empty() {
                    let p = p % b.len();
                    b[p] = *x;
                }
            }
        }
    }
    // Files are read the same way (invalid UTF-8 replaced).
    String::from_utf8_lossy(&b).into_owned()
}

proptest! {
    // Bounded: 300 cases of at most 6 mutations each, a few seconds.
    #![proptest_config(ProptestConfig { cases: 300, max_shrink_iters: 2000, ..ProptestConfig::default() })]
    #[test]
    fn mutated_corpus_files_never_panic(
        idx in any::<prop::sample::Index>(),
        muts in prop::collection::vec(mutation(), 1..6),
    ) {
        let text = &CORPUS[idx.index(CORPUS.len())];
        let mutated = apply(text, &muts);
        exercise(&mutated);
    }
}

#[test]
fn regression_inputs_never_panic() {
    let dir = crate::common::root().join("tests/data/fuzz");
    let mut n = 0;
    for e in std::fs::read_dir(dir).unwrap() {
        let path = e.unwrap().path();
        let bytes = std::fs::read(&path).unwrap();
        let text = String::from_utf8_lossy(&bytes).into_owned();
        // The front end runs on a big stack in the binaries; so here.
        with_big_stack(move || exercise(&text));
        n += 1;
    }
    assert!(n >= 9);
}

#[test]
fn the_known_broken_inputs_get_errors_with_positions() {
    let dir = crate::common::root().join("tests/data/fuzz");
    for (name, code) in [
        ("deep-parens-unclosed.rddl", "E0001"),
        ("unterminated-comment.rddl", "E0001"),
        ("garbage.rddl", "E0001"),
        ("long-chain.rddl", "E0004"),
        ("huge-numbers.rddl", "E0001"),
    ] {
        let text = std::fs::read_to_string(dir.join(name)).unwrap();
        let codes = with_big_stack(move || {
            let r = check_texts(&[(name, &text)], &CheckOptions::default());
            r.diags
                .items
                .iter()
                .map(|d| d.code.as_str())
                .collect::<Vec<_>>()
        });
        assert!(codes.contains(&code), "{name}: {codes:?}");
    }
}

// ---------------------------------------------------------------- PPDDL

static PPDDL_CORPUS: LazyLock<Vec<String>> = LazyLock::new(|| {
    let root = crate::common::root().join("../shared/corpus/ppddl");
    let sets = collect_sets(&[root]).expect("corpus");
    // Small files (a domain and a problem in one, mostly), two per folder.
    sets.iter()
        .flat_map(|s| {
            s.iter()
                .filter(|p| {
                    std::fs::metadata(p)
                        .map(|m| m.len() < 12_000)
                        .unwrap_or(false)
                })
                .take(2)
        })
        .map(|p| String::from_utf8_lossy(&std::fs::read(p).unwrap()).into_owned())
        .collect()
});

const PPDDL_TOKENS: &[&str] = &[
    "(",
    ")",
    "(and ",
    "(or ",
    "(not ",
    "(forall (?z - t) ",
    "(exists (?z) ",
    "(when ",
    "(probabilistic ",
    "0.5 ",
    "1/0 ",
    "-3 ",
    ".7 ",
    "1e999 ",
    "?x ",
    "?undefined ",
    "- ",
    "(either a b) ",
    ":effect ",
    ":precondition ",
    ":parameters ",
    "(:action a ",
    "(:goal ",
    "(:goal-reward 5)",
    "(increase (reward) 1)",
    "(= ?x ?y)",
    "(define (problem q) (:domain d))",
    "\0",
    "é",
    ";",
    "\n",
    "object ",
];

/// Checks a PPDDL text; when it parses, printing round-trips; every problem
/// that checks is translated, and a translation that checks is grounded.
fn exercise_ppddl(text: &str) {
    let r = check_texts(&[("fuzz.pddl", text)], &CheckOptions::default());
    diagnostics_point_into(&r, text);
    let mut diags = Diagnostics::new();
    let f = relplan_front::ppddl::parse_file(FileId(0), text, &mut diags);
    if !diags.has_errors() {
        let printed = relplan_front::ppddl::printer::print_file(&f);
        let mut d2 = Diagnostics::new();
        let back = relplan_front::ppddl::parse_file(FileId(0), &printed, &mut d2);
        assert!(!d2.has_errors(), "printed text does not parse:\n{printed}");
        assert_eq!(
            relplan_front::ppddl::ast::shape(&back),
            relplan_front::ppddl::ast::shape(&f)
        );
    }
    for m in &r.ppddl.problems {
        if let Ok((_, rddl)) = relplan_task::load::ppddl_to_rddl(m, &Default::default(), &r.sources)
        {
            let _ = relplan_task::ground::ground(&rddl.model, 0);
        }
    }
}

fn ppddl_mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (any::<usize>(), 1usize..40).prop_map(|(p, n)| Mutation::Delete(p, n)),
        (any::<usize>(), prop::sample::select(PPDDL_TOKENS))
            .prop_map(|(p, t)| Mutation::Insert(p, t)),
        (any::<usize>(), 1usize..200).prop_map(|(p, n)| Mutation::Duplicate(p, n)),
        any::<usize>().prop_map(Mutation::Truncate),
        (any::<usize>(), any::<u8>()).prop_map(|(p, b)| Mutation::Byte(p, b)),
    ]
}

proptest! {
    // Bounded: 200 cases of at most 6 mutations each.
    #![proptest_config(ProptestConfig { cases: 200, max_shrink_iters: 1000, ..ProptestConfig::default() })]
    #[test]
    fn mutated_ppddl_files_never_panic(
        idx in any::<prop::sample::Index>(),
        muts in prop::collection::vec(ppddl_mutation(), 1..6),
    ) {
        let text = &PPDDL_CORPUS[idx.index(PPDDL_CORPUS.len())];
        let mutated = apply(text, &muts);
        exercise_ppddl(&mutated);
    }
}

#[test]
fn deep_and_odd_ppddl_gets_errors_not_panics() {
    assert!(
        PPDDL_CORPUS.len() >= 20,
        "only {} small PPDDL files",
        PPDDL_CORPUS.len()
    );
    // Unmutated, they translate and ground.
    for t in PPDDL_CORPUS.iter().take(5) {
        exercise_ppddl(t);
    }
    let deep = format!(
        "(define (domain d) (:predicates (p)) (:action a :effect {}(p){}))",
        "(and ".repeat(5000),
        ")".repeat(5000)
    );
    let unclosed = "(define (domain d) (:predicates (p)".to_string();
    let stray = ")))(define".to_string();
    let empty = String::new();
    for (name, text) in [
        ("deep", deep),
        ("unclosed", unclosed),
        ("stray", stray),
        ("empty", empty),
    ] {
        let codes = with_big_stack(move || {
            exercise_ppddl(&text);
            let r = check_texts(&[("t.pddl", &text)], &CheckOptions::default());
            r.diags
                .items
                .iter()
                .map(|d| d.code.as_str())
                .collect::<Vec<_>>()
        });
        if name != "empty" {
            assert!(!codes.is_empty(), "{name}: no diagnostic");
        }
    }
}

// ------------------------------------------------------------- NDR rules

const NDR_TOKENS: &[&str] = &[
    "ACTION:",
    "CONTEXT:",
    "OUTCOMES:",
    "--",
    "<noise>",
    "<no-change>",
    "(",
    ")",
    "-",
    "0.5",
    "1e400",
    "X",
    "default()",
    "\n",
    " ",
    ",",
    "#",
];

/// Checks an NDR text; when it parses, printing round-trips, and every
/// rule can be applied in a small state.
fn exercise_ndr(text: &str) {
    let r = check_texts(&[("fuzz.rules", text)], &CheckOptions::default());
    diagnostics_point_into(&r, text);
    let mut diags = Diagnostics::new();
    let f = relplan_front::ndr::parse_file(FileId(0), text, &mut diags);
    if !diags.has_errors() {
        let printed = relplan_front::ndr::print(&f);
        let mut d2 = Diagnostics::new();
        let back = relplan_front::ndr::parse_file(FileId(0), &printed, &mut d2);
        assert!(!d2.has_errors(), "printed text does not parse:\n{printed}");
        assert_eq!(
            relplan_front::ndr::shape(&back),
            relplan_front::ndr::shape(&f)
        );
    }
    let objects: Vec<String> = vec!["area1".into(), "area2".into()];
    let s: relplan_front::ndr::semantics::NState =
        [("dirty".to_string(), vec!["area1".to_string()])].into();
    for rule in &f.rules {
        let args: Vec<String> = rule
            .action
            .args
            .iter()
            .map(|_| "area1".to_string())
            .collect();
        let _ = relplan_front::ndr::semantics::transition(
            &f,
            &s,
            &(rule.action.name.clone(), args),
            &objects,
        );
    }
}

proptest! {
    // Bounded: 200 cases of at most 6 mutations each.
    #![proptest_config(ProptestConfig { cases: 200, max_shrink_iters: 1000, ..ProptestConfig::default() })]
    #[test]
    fn mutated_ndr_files_never_panic(
        muts in prop::collection::vec(prop_oneof![
            (any::<usize>(), 1usize..40).prop_map(|(p, n)| Mutation::Delete(p, n)),
            (any::<usize>(), prop::sample::select(NDR_TOKENS)).prop_map(|(p, t)| Mutation::Insert(p, t)),
            (any::<usize>(), 1usize..200).prop_map(|(p, n)| Mutation::Duplicate(p, n)),
            any::<usize>().prop_map(Mutation::Truncate),
            (any::<usize>(), any::<u8>()).prop_map(|(p, b)| Mutation::Byte(p, b)),
        ], 1..6),
    ) {
        let text = std::fs::read_to_string(
            &crate::common::root().join("domains/cleaning/cleaning.rules"),
        ).unwrap();
        exercise_ndr(&apply(&text, &muts));
    }
}

#[test]
fn repeated_typed_sections_print_back_to_the_same_tree() {
    // Two `:objects` sections, the first untyped: one printed list must keep
    // `a` of type object rather than give it the next group's type.
    let text = "(define (domain d) (:types block) (:predicates (p ?x - block)) \
                (:action a :parameters (?x - block) :effect (p ?x)))\n\
                (define (problem q) (:domain d) (:objects a) (:objects b c - block) \
                (:init (p b)) (:goal (p c)))";
    exercise_ppddl(text);
    let r = check_texts(&[("two.pddl", text)], &CheckOptions::default());
    assert!(!r.diags.has_errors(), "{:?}", r.diags.items);
}
