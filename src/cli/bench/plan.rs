//! `relplan bench plan`: planning quality beside PROST's, with the IPPC score.

use super::anchors::*;
use std::fmt::Write;
use std::path::Path;

/// What `relplan bench plan` runs.
#[derive(Clone, Debug)]
pub struct PlanBench {
    pub planner: relplan_plan::PlannerKind,
    pub config: relplan_plan::Config,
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
    /// steps (see [`relplan_plan::vi::Regret`]): the loss against the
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
    let task = match relplan_task::load::load(&files, None) {
        Ok(t) => t,
        Err(e) => {
            row.error = Some(e.message());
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
            use relplan_task::sim::policy::{Noop, RandomBool};
            let n = relplan_task::sim::run::run(&task, &mut Noop, 200, b.seed);
            let r = relplan_task::sim::run::run(&task, &mut RandomBool::new(), 200, b.seed);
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
    let mut policy = match relplan_plan::build(b.planner, &task, &b.config) {
        Ok(p) => p,
        Err(e) => {
            row.error = Some(e.to_string());
            return row;
        }
    };
    let limits = relplan_plan::vi::Limits {
        max_states: 200_000,
        max_transitions: 10_000_000,
        max_uncertain: 20,
    };
    // Value iteration refuses a task without a finite horizon.
    let mut regret = relplan_plan::ValueIteration::solve(&task, &limits)
        .ok()
        .map(|vi| relplan_plan::vi::Regret::new(&task, vi));
    let mut record = |step: &relplan_task::sim::run::Step| {
        if let Some(r) = regret.as_mut() {
            r.record(step);
        }
    };
    let run = relplan_task::sim::run::run_traced(
        &task,
        &mut policy,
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
    if let Some(relplan_plan::report::SearchReport::Thts(rep)) = policy.report() {
        row.trials_per_decision = rep.trials_per_decision;
        row.sim_steps_per_second = rep.sim_steps_per_second;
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
