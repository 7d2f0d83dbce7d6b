//! Learning with a teacher (REX, REX-D, V-MIN) as an experiment: runs in
//! parallel, each with its own teacher, and what they did written as CSV,
//! an SVG plot, and each run's experiences and model.

use relplan_learn::experience;
use relplan_learn::rl::{run_changing, AutoTeacher, Config, Episode, Teacher};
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
/// automated teacher; writes `episodes.csv` (one line per run and
/// episode), `summary.csv` and `rl.svg` into `out` before returning the
/// means.
pub fn experiment(
    task: &GroundTask,
    cfg: &Config,
    runs: usize,
    jobs: usize,
    out: &std::path::Path,
    on_run: &(dyn Fn() + Sync),
) -> Result<Vec<EpisodeMean>, String> {
    experiment_with(&[(1, task)], cfg, runs, jobs, out, on_run, &|t| {
        Ok(Box::new(AutoTeacher::new(t)?))
    })
}

/// A teacher of one task for one run (built in the thread that runs it).
pub type MakeTeacher<'t> =
    dyn Fn(&'t GroundTask) -> Result<Box<dyn Teacher + 't>, String> + Sync + 't;

/// [`experiment`] on tasks that change during each run (see
/// [`run_changing`]), with the teachers `make_teacher` builds.
pub fn experiment_with<'t>(
    tasks: &[(usize, &'t GroundTask)],
    cfg: &Config,
    runs: usize,
    jobs: usize,
    out: &std::path::Path,
    on_run: &(dyn Fn() + Sync),
    make_teacher: &MakeTeacher<'t>,
) -> Result<Vec<EpisodeMean>, String> {
    use rayon::prelude::*;
    if runs == 0 || cfg.episodes == 0 {
        return Err("give at least one run and one episode".into());
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.max(1))
        .build()
        .map_err(|e| e.to_string())?;
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    // What is run, on disk before it runs.
    let p = out.join("config.json");
    let text = serde_json::to_string_pretty(&cfg.record(tasks, runs)).map_err(|e| e.to_string())?;
    std::fs::write(&p, text + "\n").map_err(|e| format!("{}: {e}", p.display()))?;
    let results: Vec<Result<Vec<Episode>, String>> = pool.install(|| {
        (0..runs)
            .into_par_iter()
            .map(|r| {
                let mut teachers: Vec<Box<dyn Teacher + 't>> = tasks
                    .iter()
                    .map(|(_, t)| make_teacher(t))
                    .collect::<Result<_, _>>()?;
                let mut refs: Vec<&mut dyn Teacher> = teachers
                    .iter_mut()
                    .map(|t| &mut **t as &mut dyn Teacher)
                    .collect();
                let res = run_changing(tasks, cfg, r, &mut refs);
                on_run();
                let res = res?;
                // What each run saw and learned, for a closer look.
                let p = out.join(format!("run-{r}.jsonl"));
                experience::write(&p, &res.experiences).map_err(|e| e.to_string())?;
                let (p, text) = match &res.rddl {
                    Some(rddl) => (out.join(format!("run-{r}.rddl")), rddl.clone()),
                    None => (
                        out.join(format!("run-{r}.rules")),
                        relplan_front::ndr::print(&res.rules),
                    ),
                };
                let tmp = p.with_extension("tmp");
                std::fs::write(&tmp, text)
                    .and_then(|_| std::fs::rename(&tmp, &p))
                    .map_err(|e| format!("{}: {e}", p.display()))?;
                Ok(res.episodes)
            })
            .collect()
    });
    let mut all: Vec<Episode> = Vec::new();
    for r in results {
        all.extend(r?);
    }
    let means: Vec<EpisodeMean> = (1..=cfg.episodes)
        .map(|ep| {
            let mine: Vec<&Episode> = all.iter().filter(|e| e.episode == ep).collect();
            let stat = |f: &dyn Fn(&Episode) -> f64| {
                let xs: Vec<f64> = mine.iter().map(|e| f(e)).collect();
                relplan_task::sim::run::summary(&xs)
            };
            let (ex, _, ex_se) = stat(&|e| e.exploratory as f64);
            let (de, _, de_se) = stat(&|e| e.demonstrations as f64);
            let (re, _, re_se) = stat(&|e| e.reward);
            EpisodeMean {
                episode: ep,
                runs: mine.len(),
                actions: stat(&|e| e.actions as f64).0,
                exploratory: ex,
                exploratory_se: ex_se,
                demonstrations: de,
                demonstrations_se: de_se,
                reward: re,
                reward_se: re_se,
                success: stat(&|e| e.success as u8 as f64).0,
            }
        })
        .collect();
    let write = |name: &str, text: String| -> Result<(), String> {
        let p = out.join(name);
        std::fs::write(&p, text).map_err(|e| format!("{}: {e}", p.display()))
    };
    let mut csv = String::from(
        "instance,algo,run,episode,actions,exploratory,demonstrations,alternatives,confirmations,reward,success,dead_end,vmin,subgoal_actions,refused\n",
    );
    for e in &all {
        csv.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n",
            e.instance,
            cfg.algo.name(),
            e.run,
            e.episode,
            e.actions,
            e.exploratory,
            e.demonstrations,
            e.alternatives,
            e.confirmations,
            e.reward,
            e.success as u8,
            e.dead_end as u8,
            e.vmin,
            e.subgoal_actions,
            e.refused
        ));
    }
    write("episodes.csv", csv)?;
    // What the agent told the teacher with each request.
    let mut csv = String::from("instance,algo,run,episode,guidance\n");
    for e in &all {
        for g in &e.guidance {
            csv.push_str(&format!(
                "{},{},{},{},\"{}\"\n",
                e.instance,
                cfg.algo.name(),
                e.run,
                e.episode,
                g.replace('"', "\"\"")
            ));
        }
    }
    write("guidance.csv", csv)?;
    let mut csv = String::from(
        "instance,algo,episode,runs,actions,exploratory,exploratory_se,demonstrations,demonstrations_se,reward,reward_se,success_rate\n",
    );
    // The instance of each episode (the same in every run).
    let instance_of = |ep: usize| {
        let at = tasks.iter().rev().find(|t| t.0 <= ep).unwrap_or(&tasks[0]);
        at.1.instance.as_str()
    };
    for m in &means {
        csv.push_str(&format!(
            "{},{},{},{},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4}\n",
            instance_of(m.episode),
            cfg.algo.name(),
            m.episode,
            m.runs,
            m.actions,
            m.exploratory,
            m.exploratory_se,
            m.demonstrations,
            m.demonstrations_se,
            m.reward,
            m.reward_se,
            m.success
        ));
    }
    write("summary.csv", csv)?;
    let svg = out.join("rl.svg");
    crate::plot::lines(
        &svg,
        &format!(
            "{} on {}: per episode (mean ± se)",
            cfg.algo.name(),
            tasks
                .iter()
                .map(|t| if t.0 == 1 {
                    t.1.instance.clone()
                } else {
                    format!("{} from episode {}", t.1.instance, t.0)
                })
                .collect::<Vec<_>>()
                .join(", then ")
        ),
        "episode",
        "count",
        &[
            crate::plot::Series {
                label: "exploratory actions".into(),
                points: means
                    .iter()
                    .map(|m| (m.episode as f64, m.exploratory, m.exploratory_se))
                    .collect(),
            },
            crate::plot::Series {
                label: "demonstrations".into(),
                points: means
                    .iter()
                    .map(|m| (m.episode as f64, m.demonstrations, m.demonstrations_se))
                    .collect(),
            },
        ],
        false,
    )
    .map_err(|e| format!("{}: {e}", svg.display()))?;
    Ok(means)
}
