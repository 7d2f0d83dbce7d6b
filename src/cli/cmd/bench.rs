//! `relplan bench`: speed and planning quality against the reference
//! tools' figures in `../shared/reference/anchors.md`.

use crate::bench;
use crate::error::{CliError, CliResult};
use crate::output::write_output;
use anyhow::Context;
use clap::Subcommand;
use relplan_plan::PlannerKind;
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct BenchArgs {
    #[command(subcommand)]
    pub what: BenchWhat,
}

#[derive(Subcommand, Debug)]
pub enum BenchWhat {
    /// Parse and check every RDDL file of a corpus; prints time per file and
    /// the ratio to rddlsim's and pyRDDLGym's figures.
    Frontend {
        /// The corpus directory.
        #[arg(long, default_value = "../shared/corpus/rddl")]
        corpus: PathBuf,
        /// How many timed passes over the corpus (the median is reported).
        #[arg(long, default_value_t = 5)]
        repeat: usize,
    },
    /// The PPDDL front end on the corpus (goal: under 0.5 s), and with
    /// --ground every IPPC 2008 problem translated to RDDL and grounded.
    Ppddl {
        #[arg(long, default_value = "../shared/corpus/ppddl")]
        corpus: PathBuf,
        #[arg(long, default_value_t = 5)]
        repeat: usize,
        #[arg(long)]
        ground: bool,
    },
    /// PRADA's time for one plan (10^4 samples, horizon 10, 10 dirty areas
    /// of the cleaning domain) on NDR rules and on the DBN, against the
    /// thesis's 4 s (goal: under 0.2 s).
    Prada {
        #[arg(long, default_value = "domains/cleaning")]
        domain: PathBuf,
        #[arg(long, default_value = "cleaning_10")]
        instance: String,
        #[arg(long, default_value_t = 10_000)]
        samples: usize,
        /// Samples for the (slower) DBN model; its time is scaled to --samples.
        #[arg(long, default_value_t = 200)]
        dbn_samples: usize,
        #[arg(long, default_value_t = 10)]
        horizon: usize,
        #[arg(long, default_value_t = 5)]
        repeat: usize,
    },
    /// The thesis learner's time on Elevators with 25 experiences per
    /// action, against the thesis's "over 3 minutes" (goal: under 10 s).
    Learn {
        #[arg(long, default_value = "domains/elevators")]
        domain: PathBuf,
        #[arg(long, value_delimiter = ',', default_value = "elevators_3,elevators_5")]
        instances: Vec<String>,
        #[arg(long, default_value_t = 25)]
        per_action: usize,
        #[arg(long, default_value_t = 3)]
        repeat: usize,
    },
    /// Simulator steps per second (noop and random) on six IPPC 2011 domains,
    /// with the ratio to rddlsim's and pyRDDLGym's figures.
    Sim {
        /// The shared folder (corpus and reference figures).
        #[arg(long, default_value = "../shared")]
        shared: PathBuf,
        /// Roughly how long to time each line, in seconds.
        #[arg(long, default_value_t = 0.5)]
        seconds: f64,
        /// Instead, noop on the IPPC 2018 and 2023 instances of
        /// tests/data/reference/newer.md, against rddlsim's and pyRDDLGym's
        /// steps/s measured there.
        #[arg(long)]
        newer: bool,
    },
    /// Planning quality on IPPC 2011 and 2014 instances: our mean reward
    /// beside PROST's, rddlsim's noop and random, and the IPPC score.
    Plan {
        #[arg(long, default_value = "../shared")]
        shared: PathBuf,
        #[arg(long, value_enum, default_value_t = PlannerKind::Uct)]
        planner: PlannerKind,
        #[command(flatten)]
        search: crate::args::SearchArgs,
        /// Instance numbers, comma-separated (1 to 10).
        #[arg(long, value_delimiter = ',', default_value = "1")]
        instances: Vec<u32>,
        /// Domain folders (e.g. sysadmin,elevators); default every one.
        #[arg(long, value_delimiter = ',')]
        domains: Vec<String>,
        #[arg(long, default_value_t = 10)]
        rounds: usize,
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Instances planned at once (each on its own thread).
        #[arg(long, default_value_t = 1)]
        jobs: usize,
        /// Also write the rows as JSON here.
        #[arg(long, value_name = "FILE")]
        json: Option<PathBuf>,
    },
    /// Per-turn latency (p50, p99) through our server with a trivial client,
    /// and the throughput of many concurrent sessions, on loopback.
    Serve {
        #[arg(long, default_value = "../shared/corpus/rddl/ippc2011/sysadmin/mdp")]
        dir: PathBuf,
        #[arg(long, default_value = "sysadmin_inst_mdp__10")]
        instance: String,
        /// Rounds of the timed single session.
        #[arg(long, default_value_t = 50)]
        rounds: u64,
        #[arg(long, default_value_t = 100)]
        sessions: usize,
    },
    /// What relplan makes of a collection of RDDL files (rddlrepository's,
    /// say): the sets that check, the instances that ground and simulate
    /// (one round of the random policy each, in a child process under --timeout), every
    /// refusal with its diagnostic codes. Writes survey.csv and
    /// summary.json to --output.
    Survey {
        /// Folders to survey.
        #[arg(default_values = ["../shared/corpus/rddl", "../shared/corpus/rddl-newer"])]
        roots: Vec<PathBuf>,
        /// Seconds an instance may take (grounding and one round).
        #[arg(long, default_value_t = 10.0)]
        timeout: f64,
        /// The folder for survey.csv and summary.json.
        #[arg(short, long, value_name = "DIR")]
        output: Option<PathBuf>,
    },
    /// Grounding time of every corpus instance, and peak memory.
    Ground {
        #[arg(long, default_value = "../shared/corpus/rddl")]
        corpus: PathBuf,
        #[arg(long, default_value_t = 5)]
        repeat: usize,
        /// Only the instances whose name contains this text.
        #[arg(long)]
        only: Option<String>,
    },
}

pub fn run(args: BenchArgs) -> CliResult {
    match args.what {
        BenchWhat::Frontend { corpus, repeat } => {
            let report = bench::frontend(&corpus, repeat.max(1))
                .with_context(|| format!("benchmarking the corpus at {}", corpus.display()))?;
            print!("{report}");
        }
        BenchWhat::Ppddl {
            corpus,
            repeat,
            ground,
        } => {
            let report = bench::ppddl(&corpus, repeat.max(1), ground)
                .with_context(|| format!("benchmarking the corpus at {}", corpus.display()))?;
            print!("{report}");
        }
        BenchWhat::Learn {
            domain,
            instances,
            per_action,
            repeat,
        } => {
            let report = bench::learn(&domain, &instances, per_action, repeat.max(1))?;
            print!("{report}");
        }
        BenchWhat::Prada {
            domain,
            instance,
            samples,
            dbn_samples,
            horizon,
            repeat,
        } => {
            let report = bench::prada(
                &domain,
                &instance,
                samples,
                dbn_samples,
                horizon,
                repeat.max(1),
            )?;
            print!("{report}");
        }
        BenchWhat::Sim {
            shared,
            seconds,
            newer,
        } => {
            let report = if newer {
                bench::sim_newer(
                    &shared,
                    std::path::Path::new("tests/data/reference/newer.md"),
                    seconds,
                )
            } else {
                bench::sim(&shared, seconds)
            }
            .with_context(|| format!("benchmarking the simulator on {}", shared.display()))?;
            print!("{report}");
        }
        BenchWhat::Plan {
            shared,
            planner,
            search,
            instances,
            domains,
            rounds,
            seed,
            jobs,
            json,
        } => {
            let b = bench::PlanBench {
                planner,
                config: search.config()?,
                instances,
                domains,
                rounds,
                seed,
                jobs,
            };
            let (report, rows) = bench::plan(&shared, &b)
                .with_context(|| format!("benchmarking planning on {}", shared.display()))?;
            if let Some(p) = json {
                write_output(
                    Some(&p),
                    &serde_json::to_string_pretty(&rows).context("writing the rows")?,
                )?;
            }
            print!("{report}");
        }
        BenchWhat::Serve {
            dir,
            instance,
            rounds,
            sessions,
        } => {
            let (catalog, _) = relplan_server::Catalog::load(&dir)
                .with_context(|| format!("loading {}", dir.display()))?;
            if !catalog.instances.contains_key(&instance) {
                return Err(CliError::usage(format!(
                    "no instance `{instance}` under {}",
                    dir.display()
                )));
            }
            let r = bench::serve::latency(catalog, &instance, rounds, sessions)
                .map_err(|e| CliError::Session(format!("running the server benchmark: {e}")))?;
            if r.turns == 0 {
                println!(
                    "server turn latency on {}: no turns were played (--rounds {rounds})",
                    r.instance
                );
            } else {
                println!(
                    "server turn latency on {} ({} turns, noop client, loopback, planning excluded): p50 {:.0} µs, p99 {:.0} µs, max {:.0} µs; goal p99 < 1000 µs: {}",
                    r.instance,
                    r.turns,
                    r.p50_us,
                    r.p99_us,
                    r.max_us,
                    if r.p99_us < 1000.0 { "met" } else { "not met" }
                );
            }
            println!(
                "{} concurrent sessions: {:.0} turns/s in all ({:.2} s)",
                r.sessions, r.concurrent_turns_per_second, r.concurrent_seconds
            );
        }
        BenchWhat::Survey {
            roots,
            timeout,
            output,
        } => {
            if !(timeout > 0.0 && timeout.is_finite()) {
                return Err(CliError::usage(
                    "--timeout must be a positive number of seconds",
                ));
            }
            let exe = std::env::current_exe().context("finding the relplan executable")?;
            let bar = crate::progress::spinner("surveying");
            let (rows, summary) = bench::survey(
                &exe,
                &roots,
                std::time::Duration::from_secs_f64(timeout),
                &mut |r: &bench::SurveyRow| {
                    bar.set_message(format!("{} {}", r.set, r.instance));
                    bar.tick();
                },
            )
            .context("surveying the files")?;
            bar.finish_and_clear();
            if let Some(dir) = output {
                std::fs::create_dir_all(&dir)
                    .with_context(|| format!("creating {}", dir.display()))?;
                let mut w = csv::Writer::from_writer(Vec::new());
                for r in &rows {
                    w.serialize(r).context("writing the survey")?;
                }
                let text = String::from_utf8(w.into_inner().context("writing the survey")?)
                    .context("writing the survey")?;
                crate::output::write_file(&dir.join("survey.csv"), &text)?;
                let json = serde_json::to_string_pretty(&summary).context("writing the summary")?;
                crate::output::write_file(&dir.join("summary.json"), &(json + "\n"))?;
            }
            println!(
                "{} sets, {} check; {} instances: {} ground and simulate, {} fail, {} time out, {} crash",
                summary.sets,
                summary.sets_checked,
                summary.instances,
                summary.simulated,
                summary.failed,
                summary.timeouts,
                summary.crashed
            );
            for (code, n) in &summary.refusals {
                println!(
                    "  refused: {n} set{} with {code}",
                    if *n == 1 { "" } else { "s" }
                );
            }
            for r in rows
                .iter()
                .filter(|r| r.status != bench::SurveyStatus::Simulated)
            {
                println!(
                    "  {:<9} {} {} {}",
                    r.status.name(),
                    r.set,
                    r.instance,
                    r.detail
                );
            }
        }
        BenchWhat::Ground {
            corpus,
            repeat,
            only,
        } => {
            let report = bench::ground(&corpus, repeat.max(1), only.as_deref())
                .with_context(|| format!("benchmarking grounding on {}", corpus.display()))?;
            print!("{report}");
        }
    }
    Ok(0)
}
