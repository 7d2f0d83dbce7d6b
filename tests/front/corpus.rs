//! Conformance on the RDDL corpus in `../shared/corpus` (IPPC 2011 and
//! 2014 in `rddl/`, IPPC 2018 and 2023 in `rddl-newer/`): every file
//! parses, checks without errors and round-trips through the printer.

use relplan_front::diag::{self, Diagnostics};
use relplan_front::frontend::{check_files, collect_sets};
use relplan_front::model::CheckOptions;
use relplan_front::source::SourceMap;
use relplan_front::syntax::{parse_file, printer, sexpr};
use std::path::PathBuf;

fn corpus() -> PathBuf {
    crate::common::corpus("rddl")
}

fn roots() -> Vec<PathBuf> {
    crate::common::rddl_roots()
}

fn all_files() -> Vec<PathBuf> {
    let sets = collect_sets(&roots()).expect("the corpus is at ../shared/corpus");
    sets.into_iter().flatten().collect()
}

#[test]
fn the_whole_corpus_is_there() {
    // IPPC 2011 and 2014: 352 files, 16 domains, each with an MDP and a
    // POMDP folder of one domain file and ten instances.
    assert_eq!(
        collect_sets(&[corpus()])
            .unwrap()
            .into_iter()
            .flatten()
            .count(),
        352
    );
    assert_eq!(collect_sets(&[corpus()]).unwrap().len(), 32);
    // IPPC 2018: 7 folders of a domain and 20 instances, and wildlife
    // preserve's 20 folders of a domain and one instance; IPPC 2023: 8
    // domains with 49 instances between them.
    let newer = crate::common::corpus("rddl-newer");
    assert_eq!(
        collect_sets(&[newer.join("ippc2018")])
            .unwrap()
            .into_iter()
            .flatten()
            .count(),
        187
    );
    assert_eq!(
        collect_sets(&[newer.join("ippc2023")])
            .unwrap()
            .into_iter()
            .flatten()
            .count(),
        57
    );
    assert_eq!(all_files().len(), 352 + 187 + 57);
    assert_eq!(collect_sets(&roots()).unwrap().len(), 32 + 27 + 8);
}

#[test]
fn every_file_checks_without_errors() {
    for set in collect_sets(&roots()).unwrap() {
        let r = check_files(&set, &CheckOptions::default()).unwrap();
        let errors: Vec<String> = r
            .diags
            .items
            .iter()
            .filter(|d| d.is_error())
            .map(|d| diag::short(d, &r.sources))
            .collect();
        assert!(errors.is_empty(), "{}", errors.join("\n"));
        // Every instance found its domain and its non-fluents block.
        assert!(!r.model.instances.is_empty());
        for i in &r.model.instances {
            assert!(i.domain.is_some(), "{}", i.name);
            assert!(i.non_fluents.is_some(), "{}", i.name);
        }
    }
}

#[test]
fn every_file_round_trips_through_the_printer() {
    for path in all_files() {
        let mut sm = SourceMap::new();
        let id = sm.load(&path).unwrap();
        let mut d = Diagnostics::new();
        let ast = parse_file(id, &sm.get(id).text, &mut d);
        assert!(d.is_empty(), "{}", path.display());
        let printed = printer::print_file(&ast);
        let id2 = sm.add("printed", printed.clone());
        let ast2 = parse_file(id2, &printed, &mut d);
        assert!(
            d.is_empty(),
            "{}: printed text does not parse:\n{printed}",
            path.display()
        );
        assert_eq!(sexpr::file(&ast), sexpr::file(&ast2), "{}", path.display());
        assert_eq!(
            printer::print_file(&ast2),
            printed,
            "{}: printing is not idempotent",
            path.display()
        );
    }
}

/// A handful of printed files and trees, reviewed by hand.
#[test]
fn snapshots_of_printed_corpus_files() {
    for rel in [
        "ippc2011/sysadmin/mdp/domain.rddl",
        "ippc2011/sysadmin/mdp/instance1.rddl",
        "ippc2011/elevators/pomdp/domain.rddl",
        "ippc2014/academicadvising/mdp/domain.rddl",
        "ippc2014/triangletireworld/mdp/domain.rddl",
    ] {
        let path = corpus().join(rel);
        let mut sm = SourceMap::new();
        let id = sm.load(&path).unwrap();
        let mut d = Diagnostics::new();
        let ast = parse_file(id, &sm.get(id).text, &mut d);
        let name = rel.replace('/', "__");
        insta::assert_snapshot!(format!("print__{name}"), printer::print_file(&ast));
        insta::assert_snapshot!(format!("sexpr__{name}"), sexpr::file(&ast));
    }
}
