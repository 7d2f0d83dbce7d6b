//! Learning curves (thesis §5.3.2, Fig. 5.5): for a number of training
//! experiences, the average variational distance between the true model
//! and the learned one, on one fixed set of fresh random experiences.
//!
//! Run r at size n learns from the thesis's random experiences drawn with
//! seed (seed, n, r), the same for every learner; the test set is drawn
//! with its own seed. Runs are independent of each other and of the order
//! they are scheduled in. Pasula's rules are compared with the truth
//! through their own semantics; the thesis learner's operators through the
//! RDDL domain it writes, grounded on the instance. `curve.csv` (one line
//! per run), `summary.csv` and `curve.svg` (one line per learner) are
//! written before the summary is returned.

use crate::harness::{fmt, Harness};
use relplan_learn::experience;
use relplan_task::ground::GroundTask;
use std::path::PathBuf;

#[derive(Clone, Debug, serde::Serialize)]
pub struct CurveConfig {
    /// Pasula's, the thesis learner, or both.
    pub learners: Vec<relplan_learn::rl::LearnerKind>,
    pub sizes: Vec<usize>,
    pub runs: usize,
    /// Fresh experiences the distance is measured on.
    pub test: usize,
    pub seed: u64,
    /// Pasula's α (the thesis learner's is in `lfit`).
    pub alpha: f64,
    pub lfit: relplan_learn::lfit::Params,
    /// The true model's files: the thesis learner's skeleton is its domain,
    /// and its learned domain is grounded on the instance among them.
    pub domain: Vec<PathBuf>,
    #[serde(skip)]
    pub jobs: usize,
    #[serde(skip)]
    pub out: PathBuf,
    /// Continue the experiment already in `out` (see
    /// [`crate::harness::Harness::start`]).
    #[serde(skip)]
    pub resume: bool,
}

#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct CurveRun {
    pub learner: String,
    pub size: usize,
    pub run: usize,
    pub distance: f64,
    pub rules: usize,
    pub seconds: f64,
}

#[derive(Clone, Debug, serde::Serialize)]
pub struct CurvePoint {
    pub learner: String,
    pub size: usize,
    pub runs: usize,
    pub mean: f64,
    pub sd: f64,
    pub se: f64,
    pub seconds: f64,
}

/// A line of `curve.csv`.
#[derive(serde::Serialize)]
struct RunRow<'a> {
    instance: &'a str,
    learner: &'a str,
    size: usize,
    run: usize,
    #[serde(serialize_with = "fmt::fixed6")]
    distance: f64,
    rules: usize,
    #[serde(serialize_with = "fmt::fixed4")]
    seconds: f64,
}

/// A line of `summary.csv`.
#[derive(serde::Serialize)]
struct PointRow<'a> {
    instance: &'a str,
    learner: &'a str,
    size: usize,
    runs: usize,
    #[serde(serialize_with = "fmt::fixed6")]
    mean_distance: f64,
    #[serde(serialize_with = "fmt::fixed6")]
    sd: f64,
    #[serde(serialize_with = "fmt::fixed6")]
    se: f64,
    #[serde(serialize_with = "fmt::fixed4")]
    seconds_per_run: f64,
}

/// The learning curves of `cfg.learners` on `task`.
pub fn learning_curve(
    task: &GroundTask,
    cfg: &CurveConfig,
    progress: &dyn crate::Progress,
) -> Result<Vec<CurvePoint>, crate::ExperimentError> {
    use relplan_learn::rl::LearnerKind;
    if cfg.learners.is_empty() || cfg.sizes.is_empty() || cfg.runs == 0 || cfg.test == 0 {
        return Err(crate::ExperimentError::Input(
            "give at least one learner, size, run and test experience".into(),
        ));
    }
    let skeleton = if cfg.learners.contains(&LearnerKind::Lfit) {
        Some(relplan_learn::skeleton::Skeleton::from_paths(&cfg.domain)?)
    } else {
        None
    };
    let test = experience::record_random(task, cfg.test, cfg.seed ^ 0x7E57_5E7, &mut || {})?;
    let mut jobs: Vec<(usize, usize, usize)> = Vec::new();
    for (li, _) in cfg.learners.iter().enumerate() {
        for &n in &cfg.sizes {
            for r in 0..cfg.runs {
                jobs.push((li, n, r));
            }
        }
    }
    jobs.sort_by_key(|&(li, n, r)| (std::cmp::Reverse(n), li, r));
    let h = Harness::start(&cfg.out, cfg.jobs, cfg, progress, cfg.resume)?;
    let params = relplan_learn::pasula::Params {
        alpha: cfg.alpha,
        ..Default::default()
    };
    let key = |&(li, n, r): &(usize, usize, usize)| format!("{}-{n}-{r}", cfg.learners[li].name());
    let mut runs: Vec<CurveRun> = h.run(&jobs, key, |&(li, n, r)| {
        let start = std::time::Instant::now();
        let seed = cfg
            .seed
            .wrapping_mul(1_000_003)
            .wrapping_add((n as u64) << 20)
            .wrapping_add(r as u64);
        let exps = experience::record_random(task, n, seed, &mut || {})?;
        let learner = cfg.learners[li].name().to_string();
        let (distance, rules) = if cfg.learners[li] == LearnerKind::Pasula {
            let learned = relplan_learn::pasula::learn(&exps, &params, &mut |_, _| {})?;
            let d = relplan_learn::rules_distance(task, &learned.rules, &test)?;
            (d, learned.rules.rules.len())
        } else {
            let skel = skeleton
                .as_ref()
                .expect("a skeleton is read when the thesis learner runs");
            let (learned, ground) =
                relplan_learn::lfit::learn(&exps, skel, &cfg.lfit, &mut |_, _| {})?;
            let text = relplan_learn::operators::to_rddl(skel, &ground, &learned.operators, "")?;
            let d = relplan_learn::learned_distance(&cfg.domain, &text, task, &test)?;
            (d, learned.operators.len())
        };
        Ok(CurveRun {
            learner,
            size: n,
            run: r,
            distance,
            rules,
            seconds: start.elapsed().as_secs_f64(),
        })
    })?;
    runs.sort_by(|a, b| (&a.learner, a.size, a.run).cmp(&(&b.learner, b.size, b.run)));
    let mut sizes = cfg.sizes.clone();
    sizes.sort_unstable();
    sizes.dedup();
    let mut points: Vec<CurvePoint> = Vec::new();
    for learner in cfg.learners.iter().map(|l| l.name().to_string()) {
        for &n in &sizes {
            let mine: Vec<&CurveRun> = runs
                .iter()
                .filter(|r| r.size == n && r.learner == learner)
                .collect();
            let ds: Vec<f64> = mine.iter().map(|r| r.distance).collect();
            let (mean, sd, se) = relplan_task::sim::run::summary(&ds);
            let secs = mine.iter().map(|r| r.seconds).sum::<f64>() / ds.len().max(1) as f64;
            points.push(CurvePoint {
                learner: learner.clone(),
                size: n,
                runs: ds.len(),
                mean,
                sd,
                se,
                seconds: secs,
            });
        }
    }
    let rows: Vec<RunRow> = runs
        .iter()
        .map(|r| RunRow {
            instance: &task.instance,
            learner: &r.learner,
            size: r.size,
            run: r.run,
            distance: r.distance,
            rules: r.rules,
            seconds: r.seconds,
        })
        .collect();
    h.write_csv("curve.csv", &rows)?;
    let rows: Vec<PointRow> = points
        .iter()
        .map(|p| PointRow {
            instance: &task.instance,
            learner: &p.learner,
            size: p.size,
            runs: p.runs,
            mean_distance: p.mean,
            sd: p.sd,
            se: p.se,
            seconds_per_run: p.seconds,
        })
        .collect();
    h.write_csv("summary.csv", &rows)?;
    let series: Vec<crate::plot::Series> = cfg
        .learners
        .iter()
        .map(|l| crate::plot::Series {
            label: l.name().to_string(),
            points: points
                .iter()
                .filter(|p| p.learner == l.name())
                .map(|p| (p.size as f64, p.mean, p.se))
                .collect(),
        })
        .collect();
    let xs: Vec<f64> = points.iter().map(|p| p.size as f64).collect();
    h.plot(
        "curve.svg",
        &format!(
            "{}: variational distance of the learned model",
            task.instance
        ),
        crate::plot::XAxis {
            desc: "training experiences",
            integer: true,
            log: crate::plot::doubling(&xs),
        },
        &[crate::plot::Panel {
            y_desc: "distance (mean ± se)",
            series: &series,
        }],
    )?;
    Ok(points)
}
