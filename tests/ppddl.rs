//! The PPDDL front end on the IPPC 2006/2008 corpus and on hand-written
//! inputs: parsing, round trips, checks, semantics and translation.

use relplan::diag::{Code, Diagnostics};
use relplan::ppddl::{ast, parse_file, printer};
use relplan::source::SourceMap;
use std::path::{Path, PathBuf};

const CORPUS: &str = "../shared/corpus/ppddl";
const KNOWN_BAD: &str = "ippc2006/elevators/p07.pddl";

fn corpus_files() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = walk(Path::new(CORPUS));
    v.sort();
    assert!(v.len() > 300, "corpus not found at {CORPUS}");
    v
}

fn walk(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            out.extend(walk(&p));
        } else if relplan::ppddl::is_ppddl(&p) {
            out.push(p);
        }
    }
    out
}

fn parse_text(name: &str, text: &str) -> (ast::PddlFile, Diagnostics, SourceMap) {
    let mut sources = SourceMap::new();
    let id = sources.add(name, text);
    let mut diags = Diagnostics::new();
    let f = parse_file(id, &sources.get(id).text.clone(), &mut diags);
    (f, diags, sources)
}

#[test]
fn corpus_parses_and_round_trips() {
    let mut n = 0;
    let mut failures = Vec::new();
    for p in corpus_files() {
        let rel = p
            .strip_prefix(CORPUS)
            .unwrap()
            .to_string_lossy()
            .to_string();
        if rel == KNOWN_BAD {
            continue;
        }
        let text = String::from_utf8_lossy(&std::fs::read(&p).unwrap()).to_string();
        let (f, diags, sources) = parse_text(&rel, &text);
        if diags.has_errors() {
            let msgs: Vec<String> = diags
                .items
                .iter()
                .map(|d| relplan::diag::short(d, &sources))
                .collect();
            failures.push(format!("{rel}: {}", msgs.join("\n")));
            continue;
        }
        assert!(!f.definitions.is_empty(), "{rel}: nothing parsed");
        let printed = printer::print_file(&f);
        let (g, d2, s2) = parse_text("printed", &printed);
        if d2.has_errors() {
            let msgs: Vec<String> = d2
                .items
                .iter()
                .map(|d| relplan::diag::short(d, &s2))
                .collect();
            panic!(
                "{rel}: printed text does not parse: {}\n{printed}",
                msgs.join("\n")
            );
        }
        assert_eq!(
            ast::shape(&f),
            ast::shape(&g),
            "{rel}: round trip changed the tree"
        );
        assert_eq!(
            printed,
            printer::print_file(&g),
            "{rel}: printing is not idempotent"
        );
        n += 1;
    }
    assert!(
        failures.is_empty(),
        "{} files fail:\n{}",
        failures.len(),
        failures.join("\n")
    );
    assert!(n >= 320, "only {n} files");
}

#[test]
fn known_bad_file_fails_at_line_33() {
    let p = Path::new(CORPUS).join(KNOWN_BAD);
    let text = String::from_utf8_lossy(&std::fs::read(&p).unwrap()).to_string();
    let (_, diags, sources) = parse_text("p07.pddl", &text);
    let errs: Vec<_> = diags.items.iter().filter(|d| d.is_error()).collect();
    assert_eq!(errs.len(), 1, "{errs:?}");
    assert_eq!(errs[0].code, Code::Syntax);
    let (line, col) = sources
        .get(errs[0].span.file)
        .line_col(errs[0].span.lo as usize);
    assert_eq!((line, col), (33, 4));
    let short = relplan::diag::short(errs[0], &sources);
    assert!(short.contains("`07`"), "{short}");
}

/// Every folder of the corpus, checked as one set (as `rddl-check DIR`
/// does): no errors but the known-bad file's, no warnings, and every
/// problem resolved against a domain.
#[test]
fn corpus_checks_clean_by_folder() {
    let sets = relplan::lint::collect_sets(&[PathBuf::from(CORPUS)]).unwrap();
    assert!(sets.len() >= 20);
    let mut problems = 0;
    for set in sets {
        let r = relplan::lint::check_files(&set, &relplan::model::CheckOptions::default()).unwrap();
        for d in &r.diags.items {
            let short = relplan::diag::short(d, &r.sources);
            assert!(
                short.contains(KNOWN_BAD) && short.contains(":33:4:"),
                "{short}"
            );
        }
        problems += r.ppddl.problems.len();
    }
    assert!(problems >= 280, "only {problems} problems resolved");
}
