//! Experiments of the thesis, one command each. `cleaning` is §3.5: on
//! cleaning layouts of 2 to 40 dirty areas, the number of actions until
//! the table is clean, for PRADA replanning after 1, 2 and 3 actions
//! against two strategies that do not plan.
//!
//! The strategies (names as in the CSV):
//! - `prada-1`, `prada-2`, `prada-3`: PRADA on the NDR rules of
//!   `cleaning.rules` (the model a learner would give), horizon 1 + the
//!   number of dirty areas, γ = 0.95; executes that many actions of its plan
//!   (fewer if the table is clean first) and plans again.
//! - `reactive`: the arm starts at the corner of the table (the position of
//!   area1); it first wipes the dirty area farthest from there, then always
//!   the dirty area nearest to the one it wiped last, each until it is
//!   clean (observing after every wipe). It never groups.
//! - `zigzag`: wipes the areas in a fixed boustrophedon sweep of the grid
//!   (first row left to right, the next right to left, ...), each until it
//!   is clean.
//!
//! The world is the RDDL simulator of `domain.rddl`, so the planner's model
//! and the world are written separately (a test checks they agree). A run
//! stops when the table is clean, or after `max_actions` (counted as not
//! cleaned). Run r of a layout and strategy draws from a generator seeded
//! by (seed, areas, r): runs do not depend on each other or on the order
//! they are scheduled in, and every strategy faces the same seeds.
//!
//! Results are written before they are reported: `runs.csv` (one line per
//! run), `summary.csv` and `summary.json` (mean, sd, se per layout and
//! strategy), and `cleaning.svg` (mean actions against dirty areas, with
//! standard errors).

use relplan_domains::cleaning;
use relplan_plan::prada::{Params, PradaPolicy};
use relplan_task::ground::GroundTask;
use relplan_task::sim::{rng, Simulator};
use std::path::PathBuf;

/// What `relplan experiment cleaning` runs.
#[derive(Clone, Debug, serde::Serialize)]
pub struct CleaningConfig {
    /// The folder with `domain.rddl` and `cleaning.rules`.
    pub domain: PathBuf,
    pub sizes: Vec<usize>,
    pub runs: usize,
    pub samples: usize,
    /// Replanning intervals of PRADA (thesis: 1, 2, 3).
    pub replan: Vec<usize>,
    pub baselines: bool,
    /// The layouts' generator seed (1: the bundled layouts).
    pub layout_seed: u64,
    pub seed: u64,
    /// A run that has not cleaned the table by then stops (default 20 per area).
    pub max_actions: Option<usize>,
    #[serde(skip)]
    pub jobs: usize,
    #[serde(skip)]
    pub out: PathBuf,
    /// Continue the experiment already in `out` (see
    /// [`crate::harness::Harness::start`]).
    #[serde(skip)]
    pub resume: bool,
}

/// One run.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Run {
    pub areas: usize,
    pub strategy: String,
    pub run: usize,
    pub actions: usize,
    pub cleaned: bool,
    /// Grouping actions among them.
    pub groups: usize,
    /// Planning calls (PRADA) that found no plan.
    pub no_plans: usize,
    pub seconds: f64,
}

/// Mean and spread of the actions to clean, per layout and strategy.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Summary {
    pub areas: usize,
    pub strategy: String,
    pub runs: usize,
    pub mean_actions: f64,
    pub sd: f64,
    pub se: f64,
    pub cleaned: f64,
    pub mean_groups: f64,
    pub seconds_per_run: f64,
}

use crate::harness::{fmt, Harness};
use crate::{io, ExperimentError};

/// Grid geometry of a layout: area i sits at (row, col) = (i / w, i % w).
fn grid(areas: usize) -> usize {
    (areas as f64).sqrt().ceil() as usize
}

fn dist(a: usize, b: usize, w: usize) -> usize {
    (a / w).abs_diff(b / w) + (a % w).abs_diff(b % w)
}

/// The zig-zag sweep of the grid.
fn zigzag_order(areas: usize) -> Vec<usize> {
    let w = grid(areas);
    let mut out = Vec::new();
    let mut row = 0;
    while row * w < areas {
        let mut cells: Vec<usize> = (row * w..((row + 1) * w).min(areas)).collect();
        if row % 2 == 1 {
            cells.reverse();
        }
        out.extend(cells);
        row += 1;
    }
    out
}

/// The reactive strategy's next area: the one it wiped last while it is
/// dirty; at first the dirty area farthest from the corner (area1's
/// place); then the dirty area nearest to the last one wiped (ties: the
/// lowest index).
fn reactive_target(dirty: &[usize], last: Option<usize>, w: usize) -> usize {
    if let Some(x) = last.filter(|x| dirty.contains(x)) {
        return x;
    }
    let from = last.unwrap_or(0);
    let far = last.is_none();
    dirty
        .iter()
        .copied()
        .min_by_key(|&d| {
            let k = dist(from, d, w) as i64;
            (if far { -k } else { k }, d)
        })
        .expect("a dirty area")
}

struct Layout {
    areas: usize,
    task: GroundTask,
    dirty: Vec<usize>,
    wipe: Vec<usize>,
}

impl Layout {
    fn dirty_areas(&self, s: &[f64]) -> Vec<usize> {
        (0..self.areas)
            .filter(|&i| s[self.dirty[i]] != 0.0)
            .collect()
    }
}

fn layout(
    cfg: &CleaningConfig,
    domain_text: &str,
    areas: usize,
) -> Result<Layout, ExperimentError> {
    let spec = cleaning::Spec {
        areas,
        seed: cfg.layout_seed,
    };
    let text = cleaning::rddl(&spec);
    let name = format!("cleaning_{areas}");
    let domain_name = cfg.domain.join("domain.rddl").display().to_string();
    let task = relplan_task::load::load_texts(
        &[
            (&domain_name, domain_text),
            (&format!("{name}.rddl"), &text),
        ],
        &name,
    )
    .map_err(|e| ExperimentError::Input(e.message()))?;
    let find = |n: String, v: &[relplan_task::ground::Fluent]| {
        v.iter()
            .position(|f| f.name == n)
            .ok_or_else(|| ExperimentError::Input(format!("the domain has no `{n}`")))
    };
    let mut dirty = Vec::new();
    let mut wipe = Vec::new();
    for i in 0..areas {
        dirty.push(find(format!("dirty(area{})", i + 1), &task.state)?);
        wipe.push(find(format!("wipe(area{})", i + 1), &task.actions)?);
    }
    Ok(Layout {
        areas,
        task,
        dirty,
        wipe,
    })
}

/// One run of one strategy; `rules` for the PRADA strategies.
fn run_one(
    l: &Layout,
    strategy: &str,
    rules: &std::sync::Arc<relplan_front::ndr::RuleFile>,
    cfg: &CleaningConfig,
    run: usize,
) -> Result<Run, ExperimentError> {
    let start = std::time::Instant::now();
    let task = &l.task;
    let mut sim = Simulator::new(task);
    let seed = cfg
        .seed
        .wrapping_mul(1_000_003)
        .wrapping_add((l.areas as u64) << 20)
        .wrapping_add(run as u64);
    let mut world = rng(seed);
    let mut planner_rng = rng(seed ^ 0x9e37_79b9_7f4a_7c15);
    let max = cfg.max_actions.unwrap_or(20 * l.areas);
    let mut s = task.init.clone();
    let mut actions = 0usize;
    let mut groups = 0usize;
    let mut no_plans = 0usize;
    let w = grid(l.areas);
    let zig = zigzag_order(l.areas);
    let mut last: Option<usize> = None;
    let mut prada = match strategy.strip_prefix("prada-") {
        Some(k) => {
            let k: usize = k
                .parse()
                .map_err(|_| ExperimentError::Input(strategy.into()))?;
            let params = Params {
                samples: cfg.samples,
                replan_every: k,
                rules: Some(rules.clone()),
                ..Params::default()
            };
            Some((
                k,
                PradaPolicy::new(task, params, false)
                    .map_err(|e| ExperimentError::Run(e.to_string()))?,
            ))
        }
        None => None,
    };
    let mut queue: Vec<usize> = Vec::new(); // task actions still to execute
    let mut acts = task.noop();
    loop {
        let dirty = l.dirty_areas(&s);
        if dirty.is_empty() || actions >= max {
            break;
        }
        let a = match &mut prada {
            Some((k, p)) => {
                if queue.is_empty() {
                    let h = 1 + dirty.len();
                    p.set_horizon(h);
                    let plan = p
                        .plan_from(&s, h as u64, &mut planner_rng)
                        .map_err(|e| ExperimentError::Run(e.to_string()))?;
                    let model_actions = p.model().actions().to_vec();
                    queue = plan
                        .actions
                        .iter()
                        .take(*k)
                        .map(|&m| model_actions[m])
                        .rev()
                        .collect();
                    if queue.is_empty() {
                        // No plan: wipe the first dirty area, so the run
                        // goes on (counted).
                        no_plans += 1;
                        queue.push(l.wipe[dirty[0]]);
                    }
                }
                queue.pop().expect("filled above")
            }
            None if strategy == "reactive" => {
                let target = reactive_target(&dirty, last, w);
                last = Some(target);
                l.wipe[target]
            }
            None => {
                let target = zig
                    .iter()
                    .copied()
                    .find(|x| dirty.contains(x))
                    .expect("dirty is not empty");
                l.wipe[target]
            }
        };
        acts.copy_from_slice(&task.noop());
        acts[a] = 1.0;
        if task.actions[a].fluent == "group" {
            groups += 1;
        }
        sim.step(&s, &acts, &mut world)
            .map_err(|e| ExperimentError::Run(e.to_string()))?;
        s.copy_from_slice(&sim.next);
        actions += 1;
    }
    Ok(Run {
        areas: l.areas,
        strategy: strategy.to_string(),
        run,
        actions,
        cleaned: l.dirty_areas(&s).is_empty(),
        groups,
        no_plans,
        seconds: start.elapsed().as_secs_f64(),
    })
}

/// Runs the experiment and writes its files; returns the summaries.
pub fn cleaning(
    cfg: &CleaningConfig,
    progress: &dyn crate::Progress,
) -> Result<Vec<Summary>, ExperimentError> {
    let domain_path = cfg.domain.join("domain.rddl");
    let rules_path = cfg.domain.join("cleaning.rules");
    let domain_text = std::fs::read_to_string(&domain_path).map_err(io(&domain_path))?;
    let rules = std::sync::Arc::new(
        relplan_front::ndr::read_checked(&rules_path)
            .map_err(|e| ExperimentError::Input(e.to_string()))?,
    );
    if cfg.sizes.is_empty() || cfg.runs == 0 {
        return Err(ExperimentError::Input(
            "give at least one layout size and one run".into(),
        ));
    }
    let layouts: Vec<Layout> = cfg
        .sizes
        .iter()
        .map(|&n| {
            if !(2..=40).contains(&n) {
                return Err(ExperimentError::Input(format!(
                    "layouts have 2 to 40 areas, not {n}"
                )));
            }
            layout(cfg, &domain_text, n)
        })
        .collect::<Result<_, _>>()?;
    let mut strategies: Vec<String> = cfg.replan.iter().map(|k| format!("prada-{k}")).collect();
    if cfg.baselines {
        strategies.push("reactive".into());
        strategies.push("zigzag".into());
    }
    let mut jobs: Vec<(usize, usize, usize)> = Vec::new();
    for (li, _) in layouts.iter().enumerate() {
        for si in 0..strategies.len() {
            for r in 0..cfg.runs {
                jobs.push((li, si, r));
            }
        }
    }
    // The biggest layouts first, so the pool does not end on one long job.
    jobs.sort_by_key(|&(li, si, r)| (std::cmp::Reverse(layouts[li].areas), si, r));
    let h = Harness::start(&cfg.out, cfg.jobs, cfg, progress, cfg.resume)?;
    let results = h.run(
        &jobs,
        |&(li, si, r)| format!("{}-{}-{r}", layouts[li].areas, strategies[si]),
        |&(li, si, r)| run_one(&layouts[li], &strategies[si], &rules, cfg, r),
    )?;
    let mut runs: Vec<Run> = results;
    runs.sort_by(|a, b| (a.areas, &a.strategy, a.run).cmp(&(b.areas, &b.strategy, b.run)));
    let summaries = summarize(&runs, &cfg.sizes, &strategies);
    write_files(&h, cfg, &runs, &summaries)?;
    Ok(summaries)
}

fn summarize(runs: &[Run], sizes: &[usize], strategies: &[String]) -> Vec<Summary> {
    let mut out = Vec::new();
    let mut sizes = sizes.to_vec();
    sizes.sort_unstable();
    sizes.dedup();
    for &n in &sizes {
        for s in strategies {
            let rs: Vec<&Run> = runs
                .iter()
                .filter(|r| r.areas == n && &r.strategy == s)
                .collect();
            let k = rs.len() as f64;
            let actions: Vec<f64> = rs.iter().map(|r| r.actions as f64).collect();
            let st = relplan_task::stats::Summary::of(&actions);
            out.push(Summary {
                areas: n,
                strategy: s.clone(),
                runs: rs.len(),
                mean_actions: st.mean,
                sd: st.sd,
                se: st.se,
                cleaned: rs.iter().filter(|r| r.cleaned).count() as f64 / k,
                mean_groups: rs.iter().map(|r| r.groups as f64).sum::<f64>() / k,
                seconds_per_run: rs.iter().map(|r| r.seconds).sum::<f64>() / k,
            });
        }
    }
    out
}

/// A line of `runs.csv`.
#[derive(serde::Serialize)]
struct RunRow<'a> {
    areas: usize,
    strategy: &'a str,
    run: usize,
    actions: usize,
    cleaned: bool,
    groups: usize,
    no_plans: usize,
    #[serde(serialize_with = "fmt::fixed4")]
    seconds: f64,
}

/// A line of `summary.csv`.
#[derive(serde::Serialize)]
struct SummaryRow<'a> {
    areas: usize,
    strategy: &'a str,
    runs: usize,
    #[serde(serialize_with = "fmt::fixed4")]
    mean_actions: f64,
    #[serde(serialize_with = "fmt::fixed4")]
    sd: f64,
    #[serde(serialize_with = "fmt::fixed4")]
    se: f64,
    #[serde(serialize_with = "fmt::fixed4")]
    cleaned: f64,
    #[serde(serialize_with = "fmt::fixed4")]
    mean_groups: f64,
    #[serde(serialize_with = "fmt::fixed4")]
    seconds_per_run: f64,
}

fn write_files(
    h: &Harness,
    cfg: &CleaningConfig,
    runs: &[Run],
    sums: &[Summary],
) -> Result<(), ExperimentError> {
    let rows: Vec<RunRow> = runs
        .iter()
        .map(|r| RunRow {
            areas: r.areas,
            strategy: &r.strategy,
            run: r.run,
            actions: r.actions,
            cleaned: r.cleaned,
            groups: r.groups,
            no_plans: r.no_plans,
            seconds: r.seconds,
        })
        .collect();
    h.write_csv("runs.csv", &rows)?;
    let rows: Vec<SummaryRow> = sums
        .iter()
        .map(|s| SummaryRow {
            areas: s.areas,
            strategy: &s.strategy,
            runs: s.runs,
            mean_actions: s.mean_actions,
            sd: s.sd,
            se: s.se,
            cleaned: s.cleaned,
            mean_groups: s.mean_groups,
            seconds_per_run: s.seconds_per_run,
        })
        .collect();
    h.write_csv("summary.csv", &rows)?;
    h.write_json(
        "summary.json",
        &serde_json::json!({
            "experiment": "cleaning",
            "samples": cfg.samples,
            "runs": cfg.runs,
            "seed": cfg.seed,
            "layout_seed": cfg.layout_seed,
            "summary": sums,
        }),
    )?;
    let series = series(sums);
    let xs: Vec<f64> = sums.iter().map(|s| s.areas as f64).collect();
    h.plot(
        "cleaning.svg",
        "Cleaning: actions until the table is clean",
        crate::plot::XAxis {
            desc: "dirty areas",
            integer: true,
            log: crate::plot::doubling(&xs),
        },
        &[crate::plot::Panel {
            y_desc: "actions (mean ± se)",
            series: &series,
        }],
    )
}

/// Mean actions to clean against the number of dirty areas, one line per
/// strategy, with ± one standard error.
fn series(sums: &[Summary]) -> Vec<crate::plot::Series> {
    let mut strategies: Vec<&str> = sums.iter().map(|s| s.strategy.as_str()).collect();
    strategies.sort_unstable();
    strategies.dedup();
    strategies
        .iter()
        .map(|st| crate::plot::Series {
            label: st.to_string(),
            points: sums
                .iter()
                .filter(|s| s.strategy == *st)
                .map(|s| (s.areas as f64, s.mean_actions, s.se))
                .collect(),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zigzag_sweeps_rows_alternately() {
        assert_eq!(zigzag_order(9), vec![0, 1, 2, 5, 4, 3, 6, 7, 8]);
        // 10 areas on a grid 4 wide: the last row is short.
        assert_eq!(zigzag_order(10), vec![0, 1, 2, 3, 7, 6, 5, 4, 8, 9]);
        assert_eq!(zigzag_order(2), vec![0, 1]);
    }

    #[test]
    fn reactive_starts_far_then_stays_near() {
        // A 3 x 3 grid: from the corner (0), the farthest dirty area is 8.
        let all: Vec<usize> = (0..9).collect();
        assert_eq!(reactive_target(&all, None, 3), 8);
        // It keeps wiping 8 while 8 is dirty.
        assert_eq!(reactive_target(&all, Some(8), 3), 8);
        // 8 clean: the nearest to 8 is 5 or 7 (distance 1); the lower index.
        let rest: Vec<usize> = (0..8).collect();
        assert_eq!(reactive_target(&rest, Some(8), 3), 5);
        // Only far areas left: the nearest of them to the last one.
        assert_eq!(reactive_target(&[0, 2], Some(8), 3), 2);
    }
}
