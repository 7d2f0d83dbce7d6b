//! `relplan bench ground`: grounding time of every corpus instance, and peak memory.

use super::peak_rss;
use relplan_front::frontend;
use relplan_front::model::CheckOptions;
use std::fmt::Write;
use std::path::Path;
use std::time::Instant;

/// Grounding time of every instance of the corpus (median of `repeat`
/// runs each), and the process's peak memory.
pub fn ground(corpus: &Path, repeat: usize, only: Option<&str>) -> std::io::Result<String> {
    let sets = frontend::collect_sets(&[corpus.to_path_buf()])?;
    let mut times: Vec<(f64, String)> = Vec::new();
    let mut fastest: Vec<f64> = Vec::new();
    for set in &sets {
        let report = frontend::check_files(set, &CheckOptions { warnings: false })?;
        for i in 0..report.model.instances.len() {
            if only.is_some_and(|o| !report.model.instances[i].name.contains(o)) {
                continue;
            }
            let mut ts = Vec::new();
            let mut name = String::new();
            for _ in 0..repeat {
                let t = Instant::now();
                let task = relplan_task::ground::ground(&report.model, i)
                    .map_err(|_| std::io::Error::other("grounding failed"))?;
                ts.push(t.elapsed().as_secs_f64());
                name = task.instance.clone();
                std::hint::black_box(task);
            }
            ts.sort_by(f64::total_cmp);
            fastest.push(ts[0]);
            times.push((ts[ts.len() / 2], name));
        }
    }
    times.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut out = String::new();
    let n = times.len();
    let mean = times.iter().map(|t| t.0).sum::<f64>() / n.max(1) as f64;
    let _ = writeln!(
        out,
        "grounding: {n} corpus instances, median of {repeat} runs each"
    );
    let _ = writeln!(out, "  mean {:>8.3} ms", mean * 1000.0);
    let under = times.iter().filter(|t| t.0 < 0.002).count();
    let _ = writeln!(out, "  under 2 ms: {under} of {n} (the goal: all)");
    // The machines these run on are shared: their speed varies by a factor
    // of two or three over minutes. The fastest run is the least disturbed.
    let under_fastest = fastest.iter().filter(|&&t| t < 0.002).count();
    let max_fastest = fastest.iter().copied().fold(0.0, f64::max);
    let _ = writeln!(
        out,
        "  by each instance's fastest run: {under_fastest} of {n} under 2 ms, max {:.3} ms",
        max_fastest * 1000.0
    );
    if let Some((t, name)) = times.last() {
        let _ = writeln!(out, "  max  {:>8.3} ms   ({name})", t * 1000.0);
        let _ = writeln!(
            out,
            "  vs rddlsim's State.init (4–72 ms per instance): {:.1}x–{:.1}x on the slowest instance",
            0.004 / t,
            0.072 / t
        );
    }
    // Every instance over the goal (at least the five slowest), slowest first.
    let over = times.iter().filter(|t| t.0 >= 0.002).count().max(5);
    let _ = writeln!(out, "  slowest:");
    for (t, name) in times.iter().rev().take(over) {
        let _ = writeln!(out, "    {:>8.3} ms  {name}", t * 1000.0);
    }
    if let Some(p) = peak_rss() {
        let _ = writeln!(
            out,
            "  peak memory of the whole run {:.1} MB (an upper bound for any one instance; goal: under 50 MB)",
            p as f64 / 1e6
        );
    }
    Ok(out)
}
