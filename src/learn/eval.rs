//! Learning curves (thesis §5.3.2, Fig. 5.5): for a number of training
//! experiences, the average variational distance between the true model
//! and the learned one, on one fixed set of fresh random experiences.
//!
//! Run r at size n learns from the thesis's random experiences drawn with
//! seed (seed, n, r); the test set is drawn with its own seed. Runs are
//! independent of each other and of the order they are scheduled in.
//! `curve.csv` (one line per run), `summary.csv` and `curve.svg` are
//! written before the summary is returned.

use super::experience;
use crate::ground::GroundTask;
use rayon::prelude::*;
use std::path::PathBuf;

#[derive(Clone, Debug)]
pub struct CurveConfig {
    pub learner: String,
    pub sizes: Vec<usize>,
    pub runs: usize,
    /// Fresh experiences the distance is measured on.
    pub test: usize,
    pub seed: u64,
    pub alpha: f64,
    pub jobs: usize,
    pub out: PathBuf,
}

#[derive(Clone, Debug, serde::Serialize)]
pub struct CurveRun {
    pub size: usize,
    pub run: usize,
    pub distance: f64,
    pub rules: usize,
    pub seconds: f64,
}

#[derive(Clone, Debug, serde::Serialize)]
pub struct CurvePoint {
    pub size: usize,
    pub runs: usize,
    pub mean: f64,
    pub sd: f64,
    pub se: f64,
    pub seconds: f64,
}

/// The learning curve of `cfg.learner` on `task`.
pub fn learning_curve(
    task: &GroundTask,
    cfg: &CurveConfig,
    on_run: &(dyn Fn() + Sync),
) -> Result<Vec<CurvePoint>, String> {
    if cfg.learner != "pasula" {
        return Err(format!(
            "unknown learner `{}` (expected: pasula)",
            cfg.learner
        ));
    }
    if cfg.sizes.is_empty() || cfg.runs == 0 || cfg.test == 0 {
        return Err("give at least one size, one run and one test experience".into());
    }
    let test = experience::record_random(task, cfg.test, cfg.seed ^ 0x7E57_5E7, &mut || {})
        .map_err(|e| e.to_string())?;
    let mut jobs: Vec<(usize, usize)> = Vec::new();
    for &n in &cfg.sizes {
        for r in 0..cfg.runs {
            jobs.push((n, r));
        }
    }
    jobs.sort_by_key(|&(n, r)| (std::cmp::Reverse(n), r));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(cfg.jobs.max(1))
        .build()
        .map_err(|e| e.to_string())?;
    let params = super::pasula::Params {
        alpha: cfg.alpha,
        ..Default::default()
    };
    let results: Vec<Result<CurveRun, String>> = pool.install(|| {
        jobs.par_iter()
            .map(|&(n, r)| {
                let start = std::time::Instant::now();
                let seed = cfg
                    .seed
                    .wrapping_mul(1_000_003)
                    .wrapping_add((n as u64) << 20)
                    .wrapping_add(r as u64);
                let exps = experience::record_random(task, n, seed, &mut || {})
                    .map_err(|e| e.to_string())?;
                let learned = super::pasula::learn(&exps, &params, &mut |_, _| {})?;
                let distance = super::rules_distance(task, &learned.rules, &test)
                    .map_err(|e| e.to_string())?;
                on_run();
                Ok(CurveRun {
                    size: n,
                    run: r,
                    distance,
                    rules: learned.rules.rules.len(),
                    seconds: start.elapsed().as_secs_f64(),
                })
            })
            .collect()
    });
    let mut runs: Vec<CurveRun> = results.into_iter().collect::<Result<_, _>>()?;
    runs.sort_by_key(|r| (r.size, r.run));
    let mut sizes = cfg.sizes.clone();
    sizes.sort_unstable();
    sizes.dedup();
    let points: Vec<CurvePoint> = sizes
        .iter()
        .map(|&n| {
            let ds: Vec<f64> = runs
                .iter()
                .filter(|r| r.size == n)
                .map(|r| r.distance)
                .collect();
            let (mean, sd, se) = crate::sim::run::summary(&ds);
            let secs = runs
                .iter()
                .filter(|r| r.size == n)
                .map(|r| r.seconds)
                .sum::<f64>()
                / ds.len().max(1) as f64;
            CurvePoint {
                size: n,
                runs: ds.len(),
                mean,
                sd,
                se,
                seconds: secs,
            }
        })
        .collect();
    std::fs::create_dir_all(&cfg.out).map_err(|e| format!("{}: {e}", cfg.out.display()))?;
    let write = |name: &str, text: String| -> Result<(), String> {
        let p = cfg.out.join(name);
        std::fs::write(&p, text).map_err(|e| format!("{}: {e}", p.display()))
    };
    let mut csv = String::from("instance,learner,size,run,distance,rules,seconds\n");
    for r in &runs {
        csv.push_str(&format!(
            "{},{},{},{},{:.6},{},{:.4}\n",
            task.instance, cfg.learner, r.size, r.run, r.distance, r.rules, r.seconds
        ));
    }
    write("curve.csv", csv)?;
    let mut csv = String::from("instance,learner,size,runs,mean_distance,sd,se,seconds_per_run\n");
    for p in &points {
        csv.push_str(&format!(
            "{},{},{},{},{:.6},{:.6},{:.6},{:.4}\n",
            task.instance, cfg.learner, p.size, p.runs, p.mean, p.sd, p.se, p.seconds
        ));
    }
    write("summary.csv", csv)?;
    let svg = cfg.out.join("curve.svg");
    crate::plot::lines(
        &svg,
        &format!(
            "{}: variational distance of the learned model",
            task.instance
        ),
        "training experiences",
        "distance (mean ± se)",
        &[crate::plot::Series {
            label: cfg.learner.clone(),
            points: points
                .iter()
                .map(|p| (p.size as f64, p.mean, p.se))
                .collect(),
        }],
        false,
    )
    .map_err(|e| format!("{}: {e}", svg.display()))?;
    Ok(points)
}
