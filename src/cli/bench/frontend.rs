//! `relplan bench frontend`: the RDDL front end on the corpus.

use relplan_front::frontend;
use relplan_front::model::{self, CheckOptions};
use relplan_front::source::SourceMap;
use relplan_front::syntax;
use std::fmt::Write;
use std::path::Path;

/// rddlsim's warm parse of one instance (domain + instance), in ms
/// (anchors.md: "parse ≈ 31–38 ms per instance"; the issue quotes ≈ 35 ms).
pub const RDDLSIM_PARSE_MS: f64 = 35.0;
/// pyRDDLGym 2.7 `make()` (parse + compile) per instance, in ms (anchors.md).
pub const PYRDDLGYM_MAKE_MS: (f64, f64) = (46.0, 290.0);

/// Parses and checks every RDDL file of a corpus `repeat` times and reports
/// the median pass.
pub fn frontend(corpus: &Path, repeat: usize) -> std::io::Result<String> {
    let sets = frontend::collect_sets(&[corpus.to_path_buf()])?;
    // Read everything first: the benchmark measures the front end, not the disk.
    let mut loaded: Vec<SourceMap> = Vec::new();
    let mut nfiles = 0;
    let mut ninstances = 0;
    for set in &sets {
        let mut sm = SourceMap::new();
        for f in set {
            sm.load(f)?;
            nfiles += 1;
            if !f
                .file_name()
                .is_some_and(|n| n.to_string_lossy().starts_with("domain"))
            {
                ninstances += 1;
            }
        }
        loaded.push(sm);
    }
    if nfiles == 0 {
        return Err(std::io::Error::new(
            std::io::ErrorKind::NotFound,
            format!("no .rddl files under {}", corpus.display()),
        ));
    }
    let mut errors = 0;
    let (timing, ()) = super::timing::Timing::measure(repeat, || {
        errors = 0;
        for sm in &loaded {
            let mut diags = relplan_front::diag::Diagnostics::new();
            let files: Vec<_> = sm
                .files()
                .map(|(id, f)| syntax::parse_file(id, &f.text, &mut diags))
                .collect();
            let m = model::check(&files, &mut diags, &CheckOptions::default());
            std::hint::black_box(&m);
            errors += diags.error_count();
        }
    });
    let median = timing.median();
    let per_file_ms = median * 1000.0 / nfiles as f64;
    let per_inst_ms = median * 1000.0 / ninstances.max(1) as f64;
    let mut out = String::new();
    let _ = writeln!(
        out,
        "front end: parse + check {nfiles} files ({ninstances} instances) in {} sets, median of {repeat} pass{} on one core",
        sets.len(),
        if repeat == 1 { "" } else { "es" }
    );
    let _ = writeln!(
        out,
        "  whole corpus      {}   (goal: under 500 ms: {})",
        timing.describe(1e-3, "ms"),
        timing.verdict(0.5)
    );
    let _ = writeln!(out, "  per file          {:>9.3} ms", per_file_ms);
    let _ = writeln!(out, "  per instance      {:>9.3} ms", per_inst_ms);
    let _ = writeln!(
        out,
        "  vs rddlsim        {:>9.0}x faster   (warm parse ≈ {RDDLSIM_PARSE_MS} ms per instance, anchors.md)",
        RDDLSIM_PARSE_MS / per_inst_ms
    );
    let _ = writeln!(
        out,
        "  vs pyRDDLGym      {:>4.0}x–{:.0}x faster   (make() {}–{} ms per instance, anchors.md)",
        PYRDDLGYM_MAKE_MS.0 / per_inst_ms,
        PYRDDLGYM_MAKE_MS.1 / per_inst_ms,
        PYRDDLGYM_MAKE_MS.0,
        PYRDDLGYM_MAKE_MS.1
    );
    if errors > 0 {
        let _ = writeln!(out, "  note: the corpus produced {errors} errors");
    }
    Ok(out)
}
