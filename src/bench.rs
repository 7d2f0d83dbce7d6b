//! `relplan bench`: speed measured against the reference tools' figures in
//! `../shared/reference/anchors.md`. Timings are taken here, never asserted
//! in unit tests.

use crate::lint;
use crate::model::{self, CheckOptions};
use crate::source::SourceMap;
use crate::syntax;
use std::fmt::Write;
use std::path::Path;
use std::time::Instant;

/// rddlsim's warm parse of one instance (domain + instance), in ms
/// (anchors.md: "parse ≈ 31–38 ms per instance"; the issue quotes ≈ 35 ms).
pub const RDDLSIM_PARSE_MS: f64 = 35.0;
/// pyRDDLGym 2.7 `make()` (parse + compile) per instance, in ms (anchors.md).
pub const PYRDDLGYM_MAKE_MS: (f64, f64) = (46.0, 290.0);

/// Parses and checks every RDDL file of a corpus `repeat` times and reports
/// the median pass.
pub fn frontend(corpus: &Path, repeat: usize) -> std::io::Result<String> {
    let sets = lint::collect_sets(&[corpus.to_path_buf()])?;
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
    let mut passes = Vec::new();
    let mut errors = 0;
    for _ in 0..repeat {
        let start = Instant::now();
        errors = 0;
        for sm in &loaded {
            let mut diags = crate::diag::Diagnostics::new();
            let files: Vec<_> = sm
                .files()
                .map(|(id, f)| syntax::parse_file(id, &f.text, &mut diags))
                .collect();
            let m = model::check(&files, &mut diags, &CheckOptions::default());
            std::hint::black_box(&m);
            errors += diags.error_count();
        }
        passes.push(start.elapsed().as_secs_f64());
    }
    passes.sort_by(f64::total_cmp);
    let median = passes[passes.len() / 2];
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
        "  whole corpus      {:>9.1} ms   (goal: under 500 ms)",
        median * 1000.0
    );
    let _ = writeln!(out, "  per file          {:>9.3} ms", per_file_ms);
    let _ = writeln!(out, "  per instance      {:>9.3} ms", per_inst_ms);
    let _ = writeln!(
        out,
        "  vs rddlsim        {:>9.0}x faster   (warm parse ≈ {RDDLSIM_PARSE_MS} ms per instance)",
        RDDLSIM_PARSE_MS / per_inst_ms
    );
    let _ = writeln!(
        out,
        "  vs pyRDDLGym      {:>4.0}x–{:.0}x faster   (make() {}–{} ms per instance)",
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

/// A speed figure from anchors.md: steps per second, `None` where the table
/// has none. Ranges (`4.4k–4.6k`) give their upper end, so ratios are
/// against the reference tool's best.
fn parse_rate(s: &str) -> Option<f64> {
    let s = s.trim();
    let last = s.split('–').next_back()?.trim();
    if last.is_empty() || last == "-" || last == "–" {
        return None;
    }
    let (num, mult) = match last.strip_suffix('k') {
        Some(n) => (n, 1000.0),
        None => (last, 1.0),
    };
    num.trim().parse::<f64>().ok().map(|v| v * mult)
}

/// rddlsim noop, rddlsim random and pyRDDLGym random steps/s by instance name,
/// from the speed table of `anchors.md`.
pub fn speed_anchors(anchors: &Path) -> std::io::Result<Vec<(String, [Option<f64>; 3])>> {
    let text = std::fs::read_to_string(anchors)?;
    let mut out = Vec::new();
    let mut in_table = false;
    for line in text.lines() {
        if line.starts_with("| instance | rddlsim steps/s") {
            in_table = true;
            continue;
        }
        if !in_table {
            continue;
        }
        if !line.starts_with('|') {
            break;
        }
        let cols: Vec<&str> = line.trim_matches('|').split('|').map(str::trim).collect();
        if cols.len() < 4 || cols[0].starts_with("---") {
            continue;
        }
        out.push((
            cols[0].to_string(),
            [
                parse_rate(cols[1]),
                parse_rate(cols[2]),
                parse_rate(cols[3]),
            ],
        ));
    }
    Ok(out)
}

/// Steps per second of the simulator with the noop and random policies, on
/// instance 1 and the largest instance of six IPPC 2011 domains (and any
/// other instance the anchors name), against rddlsim and pyRDDLGym.
pub fn sim(shared: &Path, seconds: f64) -> std::io::Result<String> {
    use crate::sim::policy::{Noop, Policy, RandomBool};
    let anchors = speed_anchors(&shared.join("reference/anchors.md")).unwrap_or_default();
    let mut out = String::new();
    let _ = writeln!(
        out,
        "simulator steps/s on one core, about {seconds} s per line (ratio = ours / theirs; anchors: ../shared/reference/anchors.md)"
    );
    let mut worst: Option<(f64, String)> = None;
    let mut index_shown = false;
    for domain in [
        "sysadmin",
        "gameoflife",
        "traffic",
        "navigation",
        "crossingtraffic",
        "elevators",
    ] {
        let dir = shared.join("corpus/rddl/ippc2011").join(domain).join("mdp");
        let mut instances = vec![1, 10];
        for (name, _) in &anchors {
            if let Some(n) = name.rsplit("__").next().and_then(|n| n.parse::<u32>().ok()) {
                let prefix = name.split("_inst_").next().unwrap_or("").replace('_', "");
                if prefix == domain && !instances.contains(&n) {
                    instances.push(n);
                }
            }
        }
        for n in instances {
            let files = vec![
                dir.join("domain.rddl"),
                dir.join(format!("instance{n}.rddl")),
            ];
            let report = lint::check_files(&files, &CheckOptions { warnings: false })?;
            let Ok(task) = crate::ground::ground(&report.model, 0) else {
                continue;
            };
            if !index_shown {
                index_shown = true;
                let how = if crate::sim::default_table_index() == "bit-extract" {
                    "bit extracts from a packed mirror of the values (BMI2)"
                } else {
                    "each parent read in turn (no fast bit extract here, or RELPLAN_TABLE_INDEX=gather)"
                };
                let _ = writeln!(out, "table index: {how}");
                let _ = writeln!(
                    out,
                    "{:<34} {:>7} {:>12} {:>14} {:>16}",
                    "instance", "policy", "steps/s", "vs rddlsim", "vs pyRDDLGym"
                );
            }
            let anchor = anchors
                .iter()
                .find(|(a, _)| *a == task.instance)
                .map(|(_, r)| *r);
            for (pi, mut policy) in [
                Box::new(Noop) as Box<dyn Policy>,
                Box::new(RandomBool::new()),
            ]
            .into_iter()
            .enumerate()
            {
                // Grow the run until it takes long enough to time.
                let mut rounds = 10;
                let stats = loop {
                    let s = crate::sim::run::run(&task, policy.as_mut(), rounds, 1)
                        .map_err(|e| std::io::Error::other(e.to_string()))?;
                    if s.seconds >= seconds || rounds >= 1 << 22 {
                        break s;
                    }
                    rounds *= 4;
                };
                let rate = stats.steps_per_second;
                let theirs = anchor.and_then(|a| if pi == 0 { a[0] } else { a[1] });
                let py = anchor.and_then(|a| if pi == 1 { a[2] } else { None });
                let fmt_ratio = |t: Option<f64>| match t {
                    Some(t) => format!("{:.0}x", rate / t),
                    None => "–".to_string(),
                };
                if let Some(t) = theirs {
                    let r = rate / t;
                    if worst.as_ref().is_none_or(|(w, _)| r < *w) {
                        worst = Some((r, format!("{} {}", task.instance, policy.name())));
                    }
                }
                let _ = writeln!(
                    out,
                    "{:<34} {:>7} {:>12.0} {:>14} {:>16}",
                    task.instance,
                    policy.name(),
                    rate,
                    fmt_ratio(theirs),
                    fmt_ratio(py)
                );
            }
        }
    }
    if let Some((r, what)) = worst {
        let _ = writeln!(
            out,
            "smallest ratio to rddlsim: {r:.0}x ({what}); goal: at least 100x"
        );
    }
    Ok(out)
}

/// Peak resident memory of this process so far, in bytes (Linux; `None`
/// elsewhere).
pub fn peak_rss() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// Grounding time of every instance of the corpus (median of `repeat`
/// runs each), and the process's peak memory.
pub fn ground(corpus: &Path, repeat: usize, only: Option<&str>) -> std::io::Result<String> {
    let sets = lint::collect_sets(&[corpus.to_path_buf()])?;
    let mut times: Vec<(f64, String)> = Vec::new();
    let mut fastest: Vec<f64> = Vec::new();
    for set in &sets {
        let report = lint::check_files(set, &CheckOptions { warnings: false })?;
        for i in 0..report.model.instances.len() {
            if only.is_some_and(|o| !report.model.instances[i].name.contains(o)) {
                continue;
            }
            let mut ts = Vec::new();
            let mut name = String::new();
            for _ in 0..repeat {
                let t = Instant::now();
                let task = crate::ground::ground(&report.model, i)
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

/// One instance's row of the anchors: rddlsim's noop and random means and
/// PROST's mean, where the tables give them.
#[derive(Clone, Debug, Default)]
pub struct QualityAnchor {
    /// The IPPC year the baseline table gives (PROST's table names none; its
    /// runs are on the same files).
    pub year: Option<String>,
    pub noop: Option<f64>,
    pub random: Option<f64>,
    pub prost: Option<f64>,
    /// The standard deviation of PROST's returns, and over how many rounds.
    pub prost_sd: Option<f64>,
    pub prost_rounds: Option<u32>,
}

/// The standard deviation in a cell such as "336.10 ± 13.62" (the PROST
/// table gives mean ± sd).
fn cell_sd(s: &str) -> Option<f64> {
    let m = s.split('±').nth(1)?.trim().replace('−', "-");
    m.split_whitespace().next()?.parse().ok()
}

/// How a mean compares with PROST's: "ahead" or "behind" when the gap is
/// more than two standard errors of the difference, else "level".
pub fn verdict(mean: f64, se: f64, prost: f64, prost_sd: f64, prost_rounds: u32) -> &'static str {
    let sigma = (se * se + prost_sd * prost_sd / prost_rounds.max(1) as f64).sqrt();
    if mean - 2.0 * sigma > prost {
        "ahead"
    } else if mean + 2.0 * sigma < prost {
        "behind"
    } else {
        "level"
    }
}

/// The mean in a cell such as "159.60 ± 6.81 (37.32)", "−41.48 ± 11.82" or "-40.00 ± 0".
fn cell_mean(s: &str) -> Option<f64> {
    let m = s.split('±').next()?.trim().replace('−', "-");
    m.parse().ok()
}

/// The rddlsim baseline and PROST tables of `anchors.md`, by instance name.
pub fn quality_anchors(anchors: &Path) -> std::io::Result<Vec<(String, QualityAnchor)>> {
    let text = std::fs::read_to_string(anchors)?;
    let mut out: Vec<(String, QualityAnchor)> = Vec::new();
    let mut table = 0;
    let mut prost_rounds = None;
    for line in text.lines() {
        if line.starts_with("| instance (IPPC) | noop") {
            table = 1;
            continue;
        }
        if line.starts_with("| instance | PROST mean") {
            table = 2;
            // "PROST mean ± sd (10 rounds)"
            prost_rounds = line
                .split('(')
                .nth(1)
                .and_then(|r| r.split_whitespace().next())
                .and_then(|n| n.parse().ok());
            continue;
        }
        if !line.starts_with('|') {
            table = 0;
            continue;
        }
        if table == 0 {
            continue;
        }
        let cols: Vec<&str> = line.trim_matches('|').split('|').map(str::trim).collect();
        if cols.len() < 2 || cols[0].starts_with("---") {
            continue;
        }
        let name = cols[0].split_whitespace().next().unwrap_or("").to_string();
        let i = match out.iter().position(|(n, _)| *n == name) {
            Some(i) => i,
            None => {
                out.push((name, QualityAnchor::default()));
                out.len() - 1
            }
        };
        let a = &mut out[i].1;
        if table == 1 && cols.len() >= 3 {
            a.year = cols[0]
                .split_whitespace()
                .nth(1)
                .map(|y| y.trim_matches(|c| c == '(' || c == ')').to_string());
            a.noop = cell_mean(cols[1]);
            a.random = cell_mean(cols[2]);
        } else if table == 2 {
            a.prost = cell_mean(cols[1]);
            a.prost_sd = cell_sd(cols[1]);
            a.prost_rounds = prost_rounds;
        }
    }
    Ok(out)
}

/// The IPPC score: (mean − baseline) / (best − baseline), clipped to [0, 1].
pub fn ippc_score(mean: f64, baseline: f64, best: f64) -> f64 {
    if best <= baseline {
        return if mean >= baseline { 1.0 } else { 0.0 };
    }
    ((mean - baseline) / (best - baseline)).clamp(0.0, 1.0)
}

/// What `relplan bench plan` runs.
#[derive(Clone, Debug)]
pub struct PlanBench {
    pub planner: String,
    pub config: crate::plan::Config,
    pub instances: Vec<u32>,
    /// Domain folder names to run (empty: every IPPC 2011 and 2014 domain).
    pub domains: Vec<String>,
    pub rounds: usize,
    pub seed: u64,
    pub jobs: usize,
}

/// One line of the planning benchmark.
#[derive(Clone, Debug, serde::Serialize)]
pub struct PlanRow {
    pub domain: String,
    pub instance: String,
    pub mean: f64,
    pub se: f64,
    pub noop: f64,
    pub random: f64,
    /// Where the baselines come from: rddlsim's figures or our simulator.
    pub baseline_source: &'static str,
    pub prost: Option<f64>,
    /// The optimal expected return, where value iteration can enumerate
    /// the instance.
    pub optimum: Option<f64>,
    /// Where the optimum is known, the mean and standard error over the
    /// rounds of each round's regret, the sum of V*(s) − Q*(s, a) over its
    /// steps (see [`crate::plan::vi::Regret`]): the loss against the
    /// optimum without the outcomes' noise.
    pub regret: Option<(f64, f64)>,
    pub score: Option<f64>,
    pub prost_score: Option<f64>,
    /// Ours against PROST's mean, given both runs' noise (see [`verdict`]).
    pub vs_prost: Option<&'static str>,
    pub trials_per_decision: f64,
    pub sim_steps_per_second: f64,
    pub seconds: f64,
    pub error: Option<String>,
}

/// Plans on IPPC 2011 and 2014 instances and reports the mean reward beside
/// PROST's, rddlsim's noop and random, and the IPPC score.
pub fn plan(shared: &Path, b: &PlanBench) -> std::io::Result<(String, Vec<PlanRow>)> {
    let anchors = quality_anchors(&shared.join("reference/anchors.md")).unwrap_or_default();
    let mut jobs: Vec<(String, std::path::PathBuf, u32)> = Vec::new();
    for year in ["ippc2011", "ippc2014"] {
        let root = shared.join("corpus/rddl").join(year);
        let mut dirs: Vec<_> = std::fs::read_dir(&root)?
            .filter_map(|e| e.ok())
            .map(|e| e.path())
            .filter(|p| p.join("mdp/domain.rddl").exists())
            .collect();
        dirs.sort();
        for d in dirs {
            let name = d
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default();
            if !b.domains.is_empty() && !b.domains.contains(&name) {
                continue;
            }
            for &i in &b.instances {
                if d.join(format!("mdp/instance{i}.rddl")).exists() {
                    jobs.push((format!("{year}/{name}"), d.join("mdp"), i));
                }
            }
        }
    }
    let next = std::sync::atomic::AtomicUsize::new(0);
    let rows = std::sync::Mutex::new(Vec::new());
    std::thread::scope(|s| {
        for _ in 0..b.jobs.max(1) {
            s.spawn(|| loop {
                let j = next.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
                let Some((domain, dir, i)) = jobs.get(j) else {
                    break;
                };
                let row = plan_one(domain, dir, *i, b, &anchors);
                rows.lock()
                    .unwrap_or_else(|e| e.into_inner())
                    .push((j, row));
            });
        }
    });
    let mut rows = rows.into_inner().unwrap_or_else(|e| e.into_inner());
    rows.sort_by_key(|(j, _)| *j);
    let rows: Vec<PlanRow> = rows.into_iter().map(|(_, r)| r).collect();
    let mut out = String::new();
    let t = b.config.time_per_decision.map(|d| d.as_secs_f64());
    let _ = writeln!(
        out,
        "planner {} ({} s per decision), {} rounds per instance; PROST, noop and random from anchors.md where given (else our simulator, marked *); optimum: value iteration, where the instance is small enough; regret: the loss per round against it, V*(s) − Q*(s, a) summed over the steps taken",
        b.planner,
        t.map(|t| t.to_string()).unwrap_or("no time limit".into()),
        b.rounds
    );
    let _ = writeln!(
        out,
        "{:<39} {:>18} {:>9} {:>9} {:>15} {:>9} {:>9} {:>6} {:>6} {:>8} {:>9} {:>10}",
        "instance",
        "ours mean ± se",
        "PROST",
        "optimum",
        "regret ± se",
        "noop",
        "random",
        "score",
        "PROST",
        "vs PROST",
        "trials/d",
        "steps/s"
    );
    let f = |v: Option<f64>| v.map(|v| format!("{v:.2}")).unwrap_or("–".into());
    for r in &rows {
        if let Some(e) = &r.error {
            let _ = writeln!(out, "{:<34} error: {e}", r.instance);
            continue;
        }
        let star = if r.baseline_source == "rddlsim" {
            ""
        } else {
            "*"
        };
        let _ = writeln!(
            out,
            "{:<39} {:>18} {:>9} {:>9} {:>15} {:>9} {:>9} {:>6} {:>6} {:>8} {:>9.0} {:>10.0}",
            format!("{} {}", r.domain.get(4..8).unwrap_or(""), r.instance),
            format!("{:.2} ± {:.2}", r.mean, r.se),
            f(r.prost),
            f(r.optimum),
            r.regret
                .map(|(m, se)| format!("{m:.2} ± {se:.2}"))
                .unwrap_or("–".into()),
            format!("{:.2}{star}", r.noop),
            format!("{:.2}{star}", r.random),
            f(r.score),
            f(r.prost_score),
            r.vs_prost.unwrap_or("–"),
            r.trials_per_decision,
            r.sim_steps_per_second
        );
    }
    let scored: Vec<&PlanRow> = rows.iter().filter(|r| r.score.is_some()).collect();
    if !scored.is_empty() {
        let ours: f64 = scored.iter().filter_map(|r| r.score).sum::<f64>() / scored.len() as f64;
        let below: Vec<&str> = scored
            .iter()
            .filter(|r| r.score.unwrap_or(0.0) + 1e-9 < r.prost_score.unwrap_or(0.0))
            .map(|r| r.instance.as_str())
            .collect();
        let _ = writeln!(
            out,
            "mean IPPC score (best = PROST) over {} instances: ours {ours:.3}, PROST 1.000; below PROST on: {}",
            scored.len(),
            if below.is_empty() { "none".to_string() } else { below.join(", ") }
        );
        let of = |v: &str| -> String {
            let names: Vec<&str> = scored
                .iter()
                .filter(|r| r.vs_prost == Some(v))
                .map(|r| r.instance.as_str())
                .collect();
            if names.is_empty() {
                "none".into()
            } else {
                names.join(", ")
            }
        };
        let _ = writeln!(
            out,
            "beyond two standard errors of the difference: behind PROST on {}; ahead on {}",
            of("behind"),
            of("ahead")
        );
    }
    Ok((out, rows))
}

fn plan_one(
    domain: &str,
    dir: &Path,
    i: u32,
    b: &PlanBench,
    anchors: &[(String, QualityAnchor)],
) -> PlanRow {
    let mut row = PlanRow {
        domain: domain.to_string(),
        instance: format!("{domain} {i}"),
        mean: 0.0,
        se: 0.0,
        noop: 0.0,
        random: 0.0,
        baseline_source: "relplan",
        prost: None,
        optimum: None,
        regret: None,
        score: None,
        prost_score: None,
        vs_prost: None,
        trials_per_decision: 0.0,
        sim_steps_per_second: 0.0,
        seconds: 0.0,
        error: None,
    };
    let files = vec![
        dir.join("domain.rddl"),
        dir.join(format!("instance{i}.rddl")),
    ];
    let task = match crate::load::load(&files, None) {
        Ok(t) => t,
        Err(e) => {
            row.error = Some(e.message);
            return row;
        }
    };
    row.instance = task.instance.clone();
    // IPPC 2014 reused some 2011 instance names for other files: the year
    // must match too.
    let year = domain
        .strip_prefix("ippc")
        .and_then(|d| d.split('/').next());
    let anchor = anchors
        .iter()
        .find(|(n, a)| *n == task.instance && (a.year.is_none() || a.year.as_deref() == year))
        .map(|(_, a)| a.clone())
        .unwrap_or_default();
    match (anchor.noop, anchor.random) {
        (Some(n), Some(r)) => {
            row.noop = n;
            row.random = r;
            row.baseline_source = "rddlsim";
        }
        _ => {
            use crate::sim::policy::{Noop, RandomBool};
            let n = crate::sim::run::run(&task, &mut Noop, 200, b.seed);
            let r = crate::sim::run::run(&task, &mut RandomBool::new(), 200, b.seed);
            match (n, r) {
                (Ok(n), Ok(r)) => {
                    row.noop = n.mean;
                    row.random = r.mean;
                }
                (Err(e), _) | (_, Err(e)) => {
                    row.error = Some(e.to_string());
                    return row;
                }
            }
        }
    }
    let mut policy = match crate::plan::by_name(&b.planner, &task, &b.config) {
        Ok(p) => p,
        Err(e) => {
            row.error = Some(e.to_string());
            return row;
        }
    };
    let limits = crate::plan::vi::Limits {
        max_states: 200_000,
        max_transitions: 10_000_000,
        max_uncertain: 20,
    };
    // Value iteration refuses a task without a finite horizon.
    let mut regret = crate::plan::ValueIteration::solve(&task, &limits)
        .ok()
        .map(|vi| crate::plan::vi::Regret::new(&task, vi));
    let mut record = |step: &crate::sim::run::Step| {
        if let Some(r) = regret.as_mut() {
            r.record(step);
        }
    };
    let run = crate::sim::run::run_traced(
        &task,
        policy.as_mut(),
        b.rounds,
        b.seed,
        &mut |_, _| {},
        Some(&mut record),
    );
    match run {
        Ok(s) => {
            row.mean = s.mean;
            row.se = s.se;
            row.seconds = s.seconds;
        }
        Err(e) => {
            row.error = Some(e.to_string());
            return row;
        }
    }
    if let Some(rep) = policy.search_report() {
        row.trials_per_decision = rep["trials_per_decision"].as_f64().unwrap_or(0.0);
        row.sim_steps_per_second = rep["sim_steps_per_second"].as_f64().unwrap_or(0.0);
    }
    row.prost = anchor.prost;
    if let Some(r) = &regret {
        row.optimum = Some(r.optimum());
        let (mean, _, se) = r.summary();
        row.regret = Some((mean, se));
    }
    let base = row.noop.max(row.random);
    if let Some(p) = anchor.prost {
        row.score = Some(ippc_score(row.mean, base, p));
        row.prost_score = Some(ippc_score(p, base, p));
        if let (Some(sd), Some(n)) = (anchor.prost_sd, anchor.prost_rounds) {
            row.vs_prost = Some(verdict(row.mean, row.se, p, sd, n));
        }
    }
    row
}

/// Problems with more ground actions than this are not grounded by
/// [`ppddl`] (IPPC 2008 rectangle-tireworld p15 has 13 million).
pub const PPDDL_GROUND_LIMIT: usize = 5_000_000;

/// The PPDDL front end on the corpus (parse + check of every file, median
/// of `repeat` passes, goal under 0.5 s), and, with `ground`, every IPPC
/// 2008 problem translated to RDDL and grounded, one by one.
pub fn ppddl(corpus: &Path, repeat: usize, ground: bool) -> std::io::Result<String> {
    let sets = lint::collect_sets(&[corpus.to_path_buf()])?;
    let mut loaded: Vec<SourceMap> = Vec::new();
    let mut nfiles = 0;
    for set in &sets {
        let mut sm = SourceMap::new();
        for f in set.iter().filter(|f| crate::ppddl::is_ppddl(f)) {
            sm.load(f)?;
            nfiles += 1;
        }
        loaded.push(sm);
    }
    let mut passes = Vec::new();
    let mut errors = 0;
    let mut problems = 0;
    for _ in 0..repeat.max(1) {
        let start = Instant::now();
        errors = 0;
        problems = 0;
        for sm in &loaded {
            let mut diags = crate::diag::Diagnostics::new();
            let files: Vec<_> = sm
                .files()
                .map(|(id, f)| (id, crate::ppddl::parse_file(id, &f.text, &mut diags)))
                .collect();
            let m = crate::ppddl::check::check(&files, &mut diags);
            problems += m.problems.len();
            std::hint::black_box(&m);
            errors += diags.error_count();
        }
        passes.push(start.elapsed().as_secs_f64());
    }
    passes.sort_by(f64::total_cmp);
    let median = passes[passes.len() / 2];
    let mut out = String::new();
    let _ = writeln!(
        out,
        "PPDDL front end: parse + check {nfiles} files ({problems} problems) in {} sets, median of {} passes on one core",
        sets.len(),
        repeat.max(1)
    );
    let _ = writeln!(
        out,
        "  whole corpus      {:>9.1} ms   (goal: under 500 ms)",
        median * 1000.0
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
    let sets = lint::collect_sets(std::slice::from_ref(&dir))?;
    let (mut ok, mut failed, mut skipped) = (0, Vec::new(), Vec::new());
    let mut times: Vec<(f64, String, usize, usize)> = Vec::new();
    let total = Instant::now();
    for set in &sets {
        let r = lint::check_files(set, &CheckOptions { warnings: false })?;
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
                match crate::load::ppddl_to_rddl(m, &Default::default(), &r.sources) {
                    Ok(_) => {}
                    Err(e) => failed.push(format!("{name}: {}", e.message)),
                }
                continue;
            }
            let t = Instant::now();
            let res = crate::load::ppddl_to_rddl(m, &Default::default(), &r.sources)
                .map_err(|e| e.message)
                .and_then(|(_, rddl)| {
                    crate::ground::ground(&rddl.model, 0).map_err(|_| "does not ground".to_string())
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

/// The thesis's PRADA timing (anchors.md: "10⁴ samples in at most about
/// 4 s", cleaning, ch. 3), in seconds.
pub const THESIS_PRADA_SECONDS: f64 = 4.0;
/// The goal for the same plan.
pub const PRADA_GOAL_SECONDS: f64 = 0.2;

/// PRADA's speed: one plan of `samples` sampled sequences of `horizon`
/// actions from the initial state of `instance` in the cleaning domain at
/// `domain` (median of `repeat` plans), on the NDR rules and on the DBN
/// (with `dbn_samples`, scaled to `samples`), against the thesis's figure.
pub fn prada(
    domain: &Path,
    instance: &str,
    samples: usize,
    dbn_samples: usize,
    horizon: usize,
    repeat: usize,
) -> Result<String, String> {
    use crate::plan::prada::{prada, BeliefModel, DbnModel, Params, RuleModel};
    let task = crate::load::load(&[domain.to_path_buf()], Some(instance)).map_err(|e| e.message)?;
    let rules = crate::ndr::read_checked(&domain.join("cleaning.rules")).map_err(|e| e.0)?;
    let mut out = String::new();
    let _ = writeln!(
        out,
        "PRADA: one plan from the initial state of {instance} ({} dirty areas, {} state fluents, {} actions), horizon {horizon}, median of {} plans, one core",
        task.state.iter().filter(|f| f.fluent == "dirty").count(),
        task.state.len(),
        task.actions.len(),
        repeat.max(1)
    );
    let time = |model: &mut dyn BeliefModel, n: usize| -> Result<(f64, f64), String> {
        let b = model.belief_of(&task.init);
        let params = Params {
            samples: n,
            ..Params::default()
        };
        let mut times = Vec::new();
        let mut value = 0.0;
        for k in 0..repeat.max(1) {
            let start = Instant::now();
            let p = prada(model, &b, horizon, &params, &mut crate::sim::rng(k as u64))?;
            times.push(start.elapsed().as_secs_f64());
            value = p.value;
        }
        times.sort_by(f64::total_cmp);
        Ok((times[times.len() / 2], value))
    };
    let mut rm = RuleModel::new(&task, &rules).map_err(|e| e.to_string())?;
    let (t, v) = time(&mut rm, samples)?;
    let _ = writeln!(
        out,
        "  NDR rules  {samples:>6} samples {:>9.1} ms   {:>6.1}x faster than the thesis's {THESIS_PRADA_SECONDS} s, {:.2}x the goal of {PRADA_GOAL_SECONDS} s   ({} ground rules; plan value {v:.3}; {:.0} sampled steps/s)",
        t * 1e3,
        THESIS_PRADA_SECONDS / t,
        t / PRADA_GOAL_SECONDS,
        rm.ground_rules().len(),
        (samples * horizon) as f64 / t
    );
    let mut dm = DbnModel::new(&task).map_err(|e| e.to_string())?;
    let (t, v) = time(&mut dm, dbn_samples)?;
    let scaled = t * samples as f64 / dbn_samples.max(1) as f64;
    let _ = writeln!(
        out,
        "  DBN        {dbn_samples:>6} samples {:>9.1} ms   ({:.2} s per {samples} samples, scaled; {:.1}x the thesis's time; plan value {v:.3})",
        t * 1e3,
        scaled,
        scaled / THESIS_PRADA_SECONDS
    );
    Ok(out)
}

/// The thesis's operator-selection time on Elevators with 25 experiences
/// per action (anchors.md: "over 3 minutes"), in seconds.
pub const THESIS_LEARN_SECONDS: f64 = 180.0;
/// The goal for the same learning run.
pub const LEARN_GOAL_SECONDS: f64 = 10.0;

/// The thesis learner's speed: `per_action` random experiences per action
/// of each instance (median of `repeat` runs, one core), the whole learner
/// (LFIT candidates and operator selection), against the thesis's time;
/// with the learned model's distance on 500 fresh experiences.
pub fn learn(
    domain: &Path,
    instances: &[String],
    per_action: usize,
    repeat: usize,
) -> Result<String, String> {
    use crate::learn::{experience, lfit, operators};
    let skel = operators::Skeleton::from_paths(&[domain.to_path_buf()])?;
    let mut out = String::new();
    let _ = writeln!(
        out,
        "thesis learner (LFIT + operator selection, Alg. 9), {per_action} random experiences per action, median of {} runs, one core",
        repeat.max(1)
    );
    for instance in instances {
        let task =
            crate::load::load(&[domain.to_path_buf()], Some(instance)).map_err(|e| e.message)?;
        let n = per_action * task.actions.len();
        let exps =
            experience::record_random(&task, n, 0xBE7C, &mut || {}).map_err(|e| e.to_string())?;
        let params = lfit::Params::default();
        let mut times = Vec::new();
        let mut last = None;
        for _ in 0..repeat.max(1) {
            let start = Instant::now();
            let r = lfit::learn(&exps, &skel, &params, &mut |_, _| {})?;
            times.push(start.elapsed().as_secs_f64());
            last = Some(r);
        }
        times.sort_by(f64::total_cmp);
        let t = times[times.len() / 2];
        let Some((learned, ground)) = last else {
            continue;
        };
        let text = operators::to_rddl(&skel, &ground, &learned.operators, "")?;
        let test =
            experience::record_random(&task, 500, 0x7E57, &mut || {}).map_err(|e| e.to_string())?;
        let d = crate::learn::learned_distance(&[domain.to_path_buf()], &text, &task, &test)?;
        let _ = writeln!(
            out,
            "  {instance:<16} {n:>5} experiences {:>8.2} s   {:>6.1}x faster than the thesis's {THESIS_LEARN_SECONDS:.0} s, {:.2}x the goal of {LEARN_GOAL_SECONDS:.0} s   ({} candidates, {} operators, distance {d:.3})",
            t,
            THESIS_LEARN_SECONDS / t,
            t / LEARN_GOAL_SECONDS,
            learned.candidates,
            learned.operators.len()
        );
    }
    if let Some(rss) = peak_rss() {
        let _ = writeln!(out, "  peak memory       {:>9.0} MB", rss as f64 / 1e6);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// PROST's table gives mean ± sd over the rounds its header names;
    /// the baseline table gives mean ± se (sd). Figures as anchors.md
    /// writes them.
    #[test]
    fn anchors_give_prost_means_deviations_and_rounds() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/reference/anchors.md");
        let a = quality_anchors(&path).unwrap();
        let get = |n: &str| {
            a.iter()
                .find(|(m, _)| m == n)
                .map(|(_, a)| a.clone())
                .unwrap()
        };
        let s = get("sysadmin_inst_mdp__1");
        assert_eq!(
            (s.prost, s.prost_sd, s.prost_rounds),
            (Some(336.10), Some(13.62), Some(10))
        );
        assert_eq!((s.noop, s.random), (Some(159.60), Some(222.77)));
        let e = get("elevators_inst_mdp__1");
        assert_eq!((e.prost, e.prost_sd), (Some(-41.48), Some(11.82)));
        let n = get("navigation_inst_mdp__1");
        assert_eq!((n.prost, n.prost_sd), (Some(-8.0), Some(0.0)));
    }

    /// Two standard errors of the difference: with se 3 and PROST's sd
    /// 13.62 over 10 rounds, σ = sqrt(9 + 18.55) = 5.25, so the band is
    /// PROST's 336.1 ± 10.5.
    #[test]
    fn verdict_needs_a_gap_beyond_the_noise() {
        assert_eq!(verdict(320.0, 3.0, 336.1, 13.62, 10), "behind");
        assert_eq!(verdict(330.0, 3.0, 336.1, 13.62, 10), "level");
        assert_eq!(verdict(342.0, 3.0, 336.1, 13.62, 10), "level");
        assert_eq!(verdict(350.0, 3.0, 336.1, 13.62, 10), "ahead");
        // No noise on either side: any gap counts.
        assert_eq!(verdict(-8.0, 0.0, -8.0, 0.0, 10), "level");
        assert_eq!(verdict(-7.9, 0.0, -8.0, 0.0, 10), "ahead");
    }
}
