//! `relplan bench sim`: simulator steps per second against rddlsim and pyRDDLGym.

use super::anchors::*;
use relplan_front::frontend;
use relplan_front::model::CheckOptions;
use std::fmt::Write;
use std::path::Path;

/// Steps per second of the simulator with the noop and random policies, on
/// instance 1 and the largest instance of six IPPC 2011 domains (and any
/// other instance the anchors name), against rddlsim and pyRDDLGym.
pub fn sim(shared: &Path, seconds: f64) -> std::io::Result<String> {
    use relplan_task::sim::policy::{Noop, Policy, RandomBool};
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
            let report = frontend::check_files(&files, &CheckOptions { warnings: false })?;
            let Ok(task) = relplan_task::ground::ground(&report.model, 0) else {
                continue;
            };
            if !index_shown {
                index_shown = true;
                let how = if relplan_task::sim::default_table_index() == "bit-extract" {
                    "bit extracts from a packed mirror of the values (BMI2)"
                } else {
                    "each parent read in turn (no fast bit extract here, or RELPLAN_TABLE_INDEX=gather)"
                };
                let _ = writeln!(out, "table index: {how}");
                let _ = writeln!(
                    out,
                    "{:<34} {:>7} {:>12} {:>21} {:>12} {:>14} {:>16}",
                    "instance",
                    "policy",
                    "median",
                    "range of 5 runs",
                    "CPU median",
                    "vs rddlsim",
                    "vs pyRDDLGym"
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
                let Rates {
                    median: rate,
                    lo,
                    hi,
                    cpu,
                } = rates(&task, policy.as_mut(), seconds)?;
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
                    "{:<34} {:>7} {:>12.0} {:>21} {:>12.0} {:>14} {:>16}",
                    task.instance,
                    policy.name(),
                    rate,
                    format!("{lo:.0}-{hi:.0}"),
                    cpu,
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

/// Noop steps per second on the IPPC 2018 and 2023 instances of
/// `tests/data/reference/newer.md` that carry the reference tool's own
/// steps/s (rddlsim for 2018, pyRDDLGym 2.7 for 2023), with the ratio.
pub fn sim_newer(shared: &Path, reference: &Path, seconds: f64) -> std::io::Result<String> {
    let text = std::fs::read_to_string(reference)?;
    let mut out = String::new();
    let _ = writeln!(
        out,
        "noop steps/s on one core: the median of {MEDIAN_RUNS} timed runs of about {} s each per line, after one to size them (theirs: {})",
        seconds / MEDIAN_RUNS as f64,
        reference.display()
    );
    let _ = writeln!(
        out,
        "{:<60} {:>12} {:>21} {:>12} {:>12} {:>8}",
        "instance", "median", "range of 5 runs", "CPU median", "theirs", "ratio"
    );
    let mut worst: Option<(f64, String)> = None;
    for line in text.lines().filter(|l| l.starts_with("| 20")) {
        let c: Vec<&str> = line.trim_matches('|').split('|').map(str::trim).collect();
        if c.len() < 9 || c[4] != "noop" && c[4] != "noop (differs)" {
            continue;
        }
        let Ok(theirs) = c[8].parse::<f64>() else {
            continue;
        };
        let dir = shared
            .join("corpus/rddl-newer")
            .join(format!("ippc{}", c[0]))
            .join(c[1]);
        let files = vec![dir.join("domain.rddl"), dir.join(c[2])];
        let report = frontend::check_files(&files, &CheckOptions { warnings: false })?;
        let Ok(task) = relplan_task::ground::ground(&report.model, 0) else {
            continue;
        };
        let Rates {
            median,
            lo,
            hi,
            cpu,
        } = rates(&task, &mut relplan_task::sim::policy::Noop, seconds)?;
        let r = median / theirs;
        let name = format!("{} ({} {})", task.instance, c[0], c[3]);
        if worst.as_ref().is_none_or(|(w, _)| r < *w) {
            worst = Some((r, name.clone()));
        }
        let _ = writeln!(
            out,
            "{name:<60} {median:>12.0} {:>21} {cpu:>12.0} {theirs:>12.0} {r:>7.0}x",
            format!("{lo:.0}-{hi:.0}")
        );
    }
    if let Some((r, what)) = worst {
        let _ = writeln!(out, "smallest ratio: {r:.0}x ({what}); goal: at least 100x");
    }
    Ok(out)
}

/// How many timed runs [`rates`] takes.
const MEDIAN_RUNS: usize = 5;

/// Steps per second of a policy on a task: over [`MEDIAN_RUNS`] runs of the
/// same number of rounds, the median and range on the wall clock and the
/// median on the process's CPU clock.
struct Rates {
    median: f64,
    lo: f64,
    hi: f64,
    cpu: f64,
}

/// [`Rates`] of `policy` on `task`, the rounds sized first so that each
/// run takes about `seconds / MEDIAN_RUNS`.
fn rates(
    task: &relplan_task::ground::GroundTask,
    policy: &mut dyn relplan_task::sim::policy::Policy,
    seconds: f64,
) -> std::io::Result<Rates> {
    let each = seconds / MEDIAN_RUNS as f64;
    let mut once = |rounds: usize| {
        relplan_task::sim::run::run(task, &mut *policy, rounds, 1)
            .map_err(|e| std::io::Error::other(e.to_string()))
    };
    let mut rounds = 1;
    loop {
        let s = once(rounds)?;
        if s.seconds >= each || rounds >= 1 << 20 {
            break;
        }
        // Aim straight at the target once a run is long enough to time.
        rounds = if s.seconds > 0.005 {
            ((rounds as f64 * each / s.seconds).ceil() as usize).max(rounds + 1)
        } else {
            rounds * 4
        };
    }
    let mut wall = Vec::new();
    let mut cpu = Vec::new();
    for _ in 0..MEDIAN_RUNS {
        let c = super::timing::cpu_seconds();
        let s = once(rounds)?;
        let c = super::timing::cpu_seconds() - c;
        wall.push(s.steps_per_second);
        cpu.push(if c > 0.0 {
            s.steps as f64 / c
        } else {
            f64::INFINITY
        });
    }
    wall.sort_by(f64::total_cmp);
    cpu.sort_by(f64::total_cmp);
    Ok(Rates {
        median: wall[MEDIAN_RUNS / 2],
        lo: wall[0],
        hi: wall[MEDIAN_RUNS - 1],
        cpu: cpu[MEDIAN_RUNS / 2],
    })
}
