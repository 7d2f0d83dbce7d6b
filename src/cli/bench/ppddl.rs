//! `relplan bench ppddl`: the PPDDL front end, and grounding translated problems.

use super::peak_rss;
use relplan_front::frontend;
use relplan_front::model::CheckOptions;
use relplan_front::source::SourceMap;
use std::fmt::Write;
use std::path::Path;
use std::time::Instant;

/// Problems with more ground actions than this are not grounded by
/// [`ppddl`] (IPPC 2008 rectangle-tireworld p15 has 13 million).
pub const PPDDL_GROUND_LIMIT: usize = 5_000_000;

/// The PPDDL front end on the corpus (parse + check of every file, median
/// of `repeat` passes, goal under 0.5 s), and, with `ground`, every IPPC
/// 2008 problem translated to RDDL and grounded, one by one.
pub fn ppddl(corpus: &Path, repeat: usize, ground: bool) -> std::io::Result<String> {
    let sets = frontend::collect_sets(&[corpus.to_path_buf()])?;
    let mut loaded: Vec<SourceMap> = Vec::new();
    let mut nfiles = 0;
    for set in &sets {
        let mut sm = SourceMap::new();
        for f in set.iter().filter(|f| relplan_front::ppddl::is_ppddl(f)) {
            sm.load(f)?;
            nfiles += 1;
        }
        loaded.push(sm);
    }
    let mut errors = 0;
    let mut problems = 0;
    let (timing, ()) = super::timing::Timing::measure(repeat, || {
        errors = 0;
        problems = 0;
        for sm in &loaded {
            let mut diags = relplan_front::diag::Diagnostics::new();
            let files: Vec<_> = sm
                .files()
                .map(|(id, f)| {
                    (
                        id,
                        relplan_front::ppddl::parse_file(id, &f.text, &mut diags),
                    )
                })
                .collect();
            let m = relplan_front::ppddl::check::check(&files, &mut diags);
            problems += m.problems.len();
            std::hint::black_box(&m);
            errors += diags.error_count();
        }
    });
    let median = timing.median();
    let mut out = String::new();
    let _ = writeln!(
        out,
        "PPDDL front end: parse + check {nfiles} files ({problems} problems) in {} sets, median of {} passes on one core",
        sets.len(),
        repeat.max(1)
    );
    let _ = writeln!(
        out,
        "  whole corpus      {}   (goal: under 500 ms: {})",
        timing.describe(1e-3, "ms"),
        timing.verdict(0.5)
    );
    let _ = writeln!(
        out,
        "  per file          {:>9.3} ms",
        median * 1000.0 / nfiles.max(1) as f64
    );
    let _ = writeln!(
        out,
        "  errors            {errors:>9}   (one expected: ippc2006/elevators/p07.pddl)"
    );
    if !ground {
        return Ok(out);
    }
    let dir = corpus.join("ippc2008");
    let sets = frontend::collect_sets(std::slice::from_ref(&dir))?;
    let (mut ok, mut failed, mut skipped) = (0, Vec::new(), Vec::new());
    let mut times: Vec<(f64, String, usize, usize)> = Vec::new();
    let total = Instant::now();
    for set in &sets {
        let r = frontend::check_files(set, &CheckOptions { warnings: false })?;
        for m in &r.ppddl.problems {
            let name = format!(
                "{}/{}",
                set[0]
                    .parent()
                    .and_then(|p| p.file_name())
                    .map(|n| n.to_string_lossy().to_string())
                    .unwrap_or_default(),
                m.problem.name.name
            );
            let n_actions = m.ground_action_count();
            if n_actions > PPDDL_GROUND_LIMIT {
                skipped.push(format!("{name} ({n_actions} ground actions)"));
                // Converting still works; only grounding is skipped.
                match relplan_task::load::ppddl_to_rddl(m, &Default::default(), &r.sources) {
                    Ok(_) => {}
                    Err(e) => failed.push(format!("{name}: {}", e.message())),
                }
                continue;
            }
            let t = Instant::now();
            let res = relplan_task::load::ppddl_to_rddl(m, &Default::default(), &r.sources)
                .map_err(|e| e.message())
                .and_then(|(_, rddl)| {
                    relplan_task::ground::ground(&rddl.model, 0)
                        .map_err(|_| "does not ground".to_string())
                });
            match res {
                Ok(task) => {
                    ok += 1;
                    times.push((
                        t.elapsed().as_secs_f64(),
                        name,
                        task.state.len(),
                        task.actions.len(),
                    ));
                }
                Err(e) => failed.push(format!("{name}: {e}")),
            }
        }
    }
    times.sort_by(|a, b| b.0.total_cmp(&a.0));
    let _ = writeln!(
        out,
        "IPPC 2008 problems translated to RDDL and grounded: {ok} ok, {} failed, {} not grounded, {:.1} s in all",
        failed.len(),
        skipped.len(),
        total.elapsed().as_secs_f64()
    );
    let under = times.iter().filter(|t| t.0 < 0.1).count();
    let _ = writeln!(out, "  under 100 ms      {under:>9} of {}", times.len());
    for (t, name, s, a) in times.iter().take(5) {
        let _ = writeln!(
            out,
            "  slowest           {:>9.2} s   {name} ({s} state fluents, {a} actions)",
            t
        );
    }
    for s in &skipped {
        let _ = writeln!(
            out,
            "  not grounded      {s}: converts; grounding needs more memory than this machine has"
        );
    }
    for f in &failed {
        let _ = writeln!(out, "  FAILED            {f}");
    }
    if let Some(rss) = peak_rss() {
        let _ = writeln!(out, "  peak memory       {:>9.0} MB", rss as f64 / 1e6);
    }
    Ok(out)
}
