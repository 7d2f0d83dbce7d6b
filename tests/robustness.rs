//! No input panics the parser, the checker or the printer: mutated and
//! truncated corpus files (a bounded property test), and the regression
//! inputs in `tests/data/fuzz/`.

use proptest::prelude::*;
use relplan::diag::Diagnostics;
use relplan::lint::{check_texts, collect_sets, with_big_stack};
use relplan::model::CheckOptions;
use relplan::source::FileId;
use relplan::syntax::{parse_file, printer, sexpr};
use std::path::Path;
use std::sync::LazyLock;

static CORPUS: LazyLock<Vec<String>> = LazyLock::new(|| {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/corpus/rddl");
    let sets = collect_sets(&[root]).expect("corpus");
    // Domains and a few instances of each set, to keep cases cheap.
    sets.iter()
        .flat_map(|s| s.iter().take(3))
        // Some corpus files are Latin-1; they are read as the loader reads them.
        .map(|p| String::from_utf8_lossy(&std::fs::read(p).unwrap()).into_owned())
        .collect()
});

/// Parses and checks a text; if it parses cleanly, printing must round-trip.
fn exercise(text: &str) {
    let r = check_texts(&[("fuzz.rddl", text)], &CheckOptions::default());
    for d in &r.diags.items {
        let len = text.len() as u32;
        assert!(
            d.span.lo <= d.span.hi && d.span.hi <= len,
            "span out of the file: {d:?}"
        );
        let _ = relplan::diag::render(d, &r.sources, false);
    }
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
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/fuzz");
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
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/fuzz");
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
