//! Learning with a teacher (REX, REX-D, V-MIN) as an experiment: runs in
//! parallel, each with its own teacher, and what they did written as CSV,
//! an SVG plot, and each run's experiences and model.

use crate::harness::{fmt, Harness};
use crate::ExperimentError;
use relplan_learn::experience;
use relplan_learn::rl::{run_changing, AutoTeacher, Config, Episode, RlError, Teacher};
use relplan_task::ground::GroundTask;

/// Per-episode means over runs.
#[derive(Clone, Debug, serde::Serialize)]
pub struct EpisodeMean {
    pub episode: usize,
    pub runs: usize,
    pub actions: f64,
    pub exploratory: f64,
    pub exploratory_se: f64,
    pub demonstrations: f64,
    pub demonstrations_se: f64,
    pub reward: f64,
    pub reward_se: f64,
    pub success: f64,
}

/// `runs` independent runs in parallel (`jobs` threads), each with its own
/// automated teacher; writes `config.json`, `episodes.csv` (one line per
/// run and episode), `guidance.csv`, `summary.csv`, `rl.svg` and each run's
/// experiences and model into `out` before returning the means.
pub fn experiment(
    task: &GroundTask,
    cfg: &Config,
    runs: usize,
    jobs: usize,
    out: &std::path::Path,
    progress: &dyn crate::Progress,
) -> Result<Vec<EpisodeMean>, ExperimentError> {
    experiment_with(&[(1, task)], cfg, runs, jobs, out, false, progress, &|t| {
        Ok(Box::new(AutoTeacher::new(t)?))
    })
}

/// A teacher of one task for one run (built in the thread that runs it).
pub type MakeTeacher<'t> =
    dyn Fn(&'t GroundTask) -> Result<Box<dyn Teacher + 't>, RlError> + Sync + 't;

/// A line of `episodes.csv`.
#[derive(serde::Serialize)]
struct EpisodeRow<'a> {
    instance: &'a str,
    algo: &'a str,
    run: usize,
    episode: usize,
    actions: usize,
    exploratory: usize,
    demonstrations: usize,
    alternatives: usize,
    confirmations: usize,
    #[serde(serialize_with = "fmt::display")]
    reward: f64,
    #[serde(serialize_with = "fmt::bit")]
    success: bool,
    #[serde(serialize_with = "fmt::bit")]
    dead_end: bool,
    #[serde(serialize_with = "fmt::display")]
    vmin: f64,
    subgoal_actions: usize,
    refused: usize,
}

/// A line of `guidance.csv`: what the agent told the teacher.
#[derive(serde::Serialize)]
struct GuidanceRow<'a> {
    instance: &'a str,
    algo: &'a str,
    run: usize,
    episode: usize,
    guidance: &'a str,
}

/// A line of `summary.csv`.
#[derive(serde::Serialize)]
struct MeanRow<'a> {
    instance: &'a str,
    algo: &'a str,
    episode: usize,
    runs: usize,
    #[serde(serialize_with = "fmt::fixed4")]
    actions: f64,
    #[serde(serialize_with = "fmt::fixed4")]
    exploratory: f64,
    #[serde(serialize_with = "fmt::fixed4")]
    exploratory_se: f64,
    #[serde(serialize_with = "fmt::fixed4")]
    demonstrations: f64,
    #[serde(serialize_with = "fmt::fixed4")]
    demonstrations_se: f64,
    #[serde(serialize_with = "fmt::fixed4")]
    reward: f64,
    #[serde(serialize_with = "fmt::fixed4")]
    reward_se: f64,
    #[serde(serialize_with = "fmt::fixed4")]
    success_rate: f64,
}

/// [`experiment`] on tasks that change during each run (see
/// [`run_changing`]), with the teachers `make_teacher` builds; with
/// `resume`, the runs already finished in `out` are read back, not run.
#[allow(clippy::too_many_arguments)]
pub fn experiment_with<'t>(
    tasks: &[(usize, &'t GroundTask)],
    cfg: &Config,
    runs: usize,
    jobs: usize,
    out: &std::path::Path,
    resume: bool,
    progress: &dyn crate::Progress,
    make_teacher: &MakeTeacher<'t>,
) -> Result<Vec<EpisodeMean>, ExperimentError> {
    if runs == 0 || cfg.episodes == 0 {
        return Err(ExperimentError::Input(
            "give at least one run and one episode".into(),
        ));
    }
    let h = Harness::start(out, jobs, &cfg.record(tasks, runs), progress, resume)?;
    let run_ids: Vec<usize> = (0..runs).collect();
    let results: Vec<Vec<Episode>> = h.run(
        &run_ids,
        |r| format!("run-{r}"),
        |&r| {
            let mut teachers: Vec<Box<dyn Teacher + 't>> = tasks
                .iter()
                .map(|(_, t)| make_teacher(t))
                .collect::<Result<_, _>>()?;
            let mut refs: Vec<&mut dyn Teacher> = teachers
                .iter_mut()
                .map(|t| &mut **t as &mut dyn Teacher)
                .collect();
            let res = run_changing(tasks, cfg, r, &mut refs)?;
            // What each run saw and learned, for a closer look.
            experience::write(&h.path(&format!("run-{r}.jsonl")), &res.experiences)?;
            match &res.rddl {
                Some(rddl) => h.write(&format!("run-{r}.rddl"), rddl.as_bytes())?,
                None => h.write(
                    &format!("run-{r}.rules"),
                    relplan_front::ndr::print(&res.rules).as_bytes(),
                )?,
            }
            Ok(res.episodes)
        },
    )?;
    let all: Vec<Episode> = results.into_iter().flatten().collect();
    let means: Vec<EpisodeMean> = (1..=cfg.episodes)
        .map(|ep| {
            let mine: Vec<&Episode> = all.iter().filter(|e| e.episode == ep).collect();
            let stat = |f: &dyn Fn(&Episode) -> f64| {
                let xs: Vec<f64> = mine.iter().map(|e| f(e)).collect();
                relplan_task::stats::Summary::of(&xs)
            };
            let (ex, de, re) = (
                stat(&|e| e.exploratory as f64),
                stat(&|e| e.demonstrations as f64),
                stat(&|e| e.reward),
            );
            EpisodeMean {
                episode: ep,
                runs: mine.len(),
                actions: stat(&|e| e.actions as f64).mean,
                exploratory: ex.mean,
                exploratory_se: ex.se,
                demonstrations: de.mean,
                demonstrations_se: de.se,
                reward: re.mean,
                reward_se: re.se,
                success: stat(&|e| e.success as u8 as f64).mean,
            }
        })
        .collect();
    let algo = cfg.algo.name();
    let rows: Vec<EpisodeRow> = all
        .iter()
        .map(|e| EpisodeRow {
            instance: &e.instance,
            algo,
            run: e.run,
            episode: e.episode,
            actions: e.actions,
            exploratory: e.exploratory,
            demonstrations: e.demonstrations,
            alternatives: e.alternatives,
            confirmations: e.confirmations,
            reward: e.reward,
            success: e.success,
            dead_end: e.dead_end,
            vmin: e.vmin,
            subgoal_actions: e.subgoal_actions,
            refused: e.refused,
        })
        .collect();
    h.write_csv("episodes.csv", &rows)?;
    let rows: Vec<GuidanceRow> = all
        .iter()
        .flat_map(|e| {
            e.guidance.iter().map(move |g| GuidanceRow {
                instance: &e.instance,
                algo,
                run: e.run,
                episode: e.episode,
                guidance: g,
            })
        })
        .collect();
    if rows.is_empty() {
        h.write("guidance.csv", b"instance,algo,run,episode,guidance\n")?;
    } else {
        h.write_csv("guidance.csv", &rows)?;
    }
    // The instance of each episode (the same in every run).
    let instance_of = |ep: usize| {
        let at = tasks.iter().rev().find(|t| t.0 <= ep).unwrap_or(&tasks[0]);
        at.1.instance.as_str()
    };
    let rows: Vec<MeanRow> = means
        .iter()
        .map(|m| MeanRow {
            instance: instance_of(m.episode),
            algo,
            episode: m.episode,
            runs: m.runs,
            actions: m.actions,
            exploratory: m.exploratory,
            exploratory_se: m.exploratory_se,
            demonstrations: m.demonstrations,
            demonstrations_se: m.demonstrations_se,
            reward: m.reward,
            reward_se: m.reward_se,
            success_rate: m.success,
        })
        .collect();
    h.write_csv("summary.csv", &rows)?;
    let title = format!(
        "{} on {}: per episode (mean ± se)",
        algo,
        tasks
            .iter()
            .map(|t| if t.0 == 1 {
                t.1.instance.clone()
            } else {
                format!("{} from episode {}", t.1.instance, t.0)
            })
            .collect::<Vec<_>>()
            .join(", then ")
    );
    let per_episode = |f: &dyn Fn(&EpisodeMean) -> (f64, f64)| -> Vec<(f64, f64, f64)> {
        means
            .iter()
            .map(|m| {
                let (y, se) = f(m);
                (m.episode as f64, y, se)
            })
            .collect()
    };
    let counts = [
        crate::plot::Series {
            label: "exploratory actions".into(),
            points: per_episode(&|m| (m.exploratory, m.exploratory_se)),
        },
        crate::plot::Series {
            label: "demonstrations".into(),
            points: per_episode(&|m| (m.demonstrations, m.demonstrations_se)),
        },
    ];
    let reward = [crate::plot::Series {
        label: "reward".into(),
        points: per_episode(&|m| (m.reward, m.reward_se)),
    }];
    let success = [crate::plot::Series {
        label: "success rate".into(),
        points: per_episode(&|m| (m.success, 0.0)),
    }];
    h.plot(
        "rl.svg",
        &title,
        crate::plot::XAxis {
            desc: "episode",
            integer: true,
            log: false,
        },
        &[
            crate::plot::Panel {
                y_desc: "count (mean ± se)",
                series: &counts,
            },
            crate::plot::Panel {
                y_desc: "reward (mean ± se)",
                series: &reward,
            },
            crate::plot::Panel {
                y_desc: "success rate",
                series: &success,
            },
        ],
    )?;
    Ok(means)
}
