//! `cargo bench --bench frontend`: parse and check the whole IPPC corpus
//! (criterion), then print the ratio to the reference tools' figures in
//! `../shared/reference/anchors.md` (the same report as `relplan bench frontend`).

use criterion::{criterion_group, Criterion};
use relplan_front::diag::Diagnostics;
use relplan_front::frontend::collect_sets;
use relplan_front::model::{check, CheckOptions};
use relplan_front::source::SourceMap;
use relplan_front::syntax::parse_file;
use std::path::Path;

fn corpus() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/corpus/rddl")
}

fn frontend(c: &mut Criterion) {
    let sets: Vec<SourceMap> = collect_sets(&[corpus()])
        .expect("corpus")
        .iter()
        .map(|set| {
            let mut sm = SourceMap::new();
            for f in set {
                sm.load(f).unwrap();
            }
            sm
        })
        .collect();
    c.bench_function("parse+check whole corpus", |b| {
        b.iter(|| {
            for sm in &sets {
                let mut d = Diagnostics::new();
                let files: Vec<_> = sm
                    .files()
                    .map(|(id, f)| parse_file(id, &f.text, &mut d))
                    .collect();
                std::hint::black_box(check(&files, &mut d, &CheckOptions::default()));
            }
        })
    });
}

criterion_group!(benches, frontend);

fn main() {
    benches();
    Criterion::default().configure_from_args().final_summary();
    match relplan_cli::bench::frontend(&corpus(), 5) {
        Ok(report) => print!("\n{report}"),
        Err(e) => eprintln!("no corpus for the ratio report: {e}"),
    }
}
