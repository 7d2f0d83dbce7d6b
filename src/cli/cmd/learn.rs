//! `relplan learn`: a model learned from experiences, written to a file,
//! and optionally measured against the true model.

use crate::args::LfitArgs;
use crate::error::{CliError, CliResult};
use crate::output::write_file;
use crate::progress;
use relplan_front::ndr::RuleFile;
use relplan_learn::rl::LearnerKind;
use relplan_learn::write::{RulesFormat, WriteError};
use relplan_learn::{experience, lfit, operators, pasula, Model};
use std::path::{Path, PathBuf};

#[derive(clap::Args, Debug)]
pub struct LearnArgs {
    /// Experiences, JSON lines.
    pub experiences: PathBuf,
    /// The learner.
    #[arg(long, value_enum, default_value_t = LearnerKind::Pasula)]
    pub learner: LearnerKind,
    /// The RDDL domain whose types, fluents, reward and constraints the
    /// learned model is written into (lfit; pasula with `-o FILE.rddl`; a
    /// file or a folder).
    #[arg(long, value_name = "DOMAIN", num_args = 1..)]
    pub skeleton: Vec<PathBuf>,
    /// The complexity penalty per literal (default: 0.5 for pasula, 0.005
    /// for lfit).
    #[arg(long)]
    pub alpha: Option<f64>,
    /// pasula: learn an action that takes no arguments but changes objects
    /// (such as `move-stacks`) as per-object rules, `move-stacks(X)`: what
    /// it does to each object X (written as rules or PPDDL, not RDDL).
    #[arg(long)]
    pub per_object: bool,
    #[command(flatten)]
    pub lfit: LfitArgs,
    /// Write the learned model here (pasula: libPRADA's rule format, PPDDL
    /// for .pddl, RDDL for .rddl; lfit: an RDDL domain).
    #[arg(short, long, value_name = "FILE")]
    pub output: PathBuf,
    /// Also measure the average variational distance to this true model,
    /// on fresh random experiences of it.
    #[arg(long, value_name = "FILES")]
    pub eval: Option<PathBuf>,
    #[arg(long)]
    pub instance: Option<String>,
    /// Fresh experiences for --eval.
    #[arg(long, default_value_t = 1000)]
    pub eval_steps: usize,
}

const SKELETON_HELP: &str =
    "  help: add --skeleton DOMAIN.rddl (its types, fluents and reward are kept; its cpfs are not read)";

pub fn run(args: LearnArgs) -> CliResult {
    match args.learner {
        LearnerKind::Lfit => {
            if args.per_object {
                return Err(CliError::usage(
                    "--per-object is for the pasula learner (lfit's operators name their objects)",
                ));
            }
            learn_lfit(args)
        }
        LearnerKind::Pasula => learn_pasula(args),
    }
}

fn read_experiences(path: &Path) -> Result<Vec<experience::Experience>, CliError> {
    Ok(experience::read(path)?)
}

fn skeleton(paths: &[PathBuf]) -> Result<relplan_learn::skeleton::Skeleton, CliError> {
    Ok(relplan_learn::skeleton::Skeleton::from_paths(paths)?)
}

/// `--eval`: the distance of the learned model (rules, or an RDDL domain
/// given as text) to the true one.
fn evaluate(
    args: &LearnArgs,
    exps: &[experience::Experience],
    rules: Option<&RuleFile>,
    rddl: Option<&str>,
) -> Result<(), CliError> {
    let Some(dir) = &args.eval else {
        return Ok(());
    };
    let paths = std::slice::from_ref(dir);
    let truth = relplan_task::load::load(paths, args.instance.as_deref())?;
    // A distance to a task the experiences were not recorded on means
    // nothing: every fluent and action they name must be the task's.
    let codec = experience::Codec::new(&truth)?;
    for (k, e) in exps.iter().enumerate() {
        codec
            .state(&e.state)
            .and_then(|_| codec.state(&e.next))
            .and_then(|_| codec.action(&e.action))
            .map_err(|err| {
                CliError::usage(format!(
                    "experience {} does not belong to {}: {err}\n  help: --eval names the task the experiences were recorded on",
                    k + 1,
                    truth.instance
                ))
            })?;
    }
    let model = match (rules, rddl) {
        (Some(r), _) => Model::Rules(r),
        (None, Some(text)) => Model::Rddl { paths, text },
        (None, None) => return Ok(()),
    };
    let (d, n) = relplan_learn::distance_on_fresh(&truth, model, args.eval_steps)?;
    println!(
        "average variational distance to {} on {n} fresh experiences: {d:.4}",
        truth.instance
    );
    Ok(())
}

fn learn_lfit(args: LearnArgs) -> CliResult {
    if args.skeleton.is_empty() {
        return Err(CliError::usage(format!(
            "--learner lfit writes an RDDL domain and needs one to write it into\n{SKELETON_HELP}"
        )));
    }
    let skel = skeleton(&args.skeleton)?;
    let exps = read_experiences(&args.experiences)?;
    let params = args.lfit.params(args.alpha);
    let bar = progress::bar(0, "selecting operators", "heads");
    let start = std::time::Instant::now();
    let learned = lfit::learn(&exps, &skel, &params, &mut |done, total| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
    });
    bar.finish_and_clear();
    let (learned, ground) = learned?;
    let header = format!(
        "Learned by `relplan learn --learner lfit` from {} experiences ({}):\n{} operators selected from {} candidates.\n{}",
        exps.len(),
        args.experiences.display(),
        learned.operators.len(),
        learned.candidates,
        learned
            .operators
            .iter()
            .map(|o| format!("  {}", o.display()))
            .collect::<Vec<_>>()
            .join("\n")
    );
    let text = operators::to_rddl(&skel, &ground, &learned.operators, &header)?;
    write_file(&args.output, &text)?;
    println!(
        "learned {} operators ({} candidates) from {} experiences in {:.2} s{} (score {:.4}); wrote {}",
        learned.operators.len(),
        learned.candidates,
        exps.len(),
        start.elapsed().as_secs_f64(),
        if learned.timed_out { ", cut short by --time-limit" } else { "" },
        learned.score,
        args.output.display()
    );
    evaluate(&args, &exps, None, Some(&text))?;
    Ok(0)
}

fn learn_pasula(args: LearnArgs) -> CliResult {
    let format = RulesFormat::of(&args.output);
    if args.per_object && format == RulesFormat::Rddl {
        return Err(CliError::usage(
            "per-object rules are not written as RDDL yet\n  help: write them as rules (.rules) or as PPDDL (.pddl), whose `forall` says what they mean",
        ));
    }
    let skel = match format {
        RulesFormat::Rddl if args.skeleton.is_empty() => {
            return Err(CliError::usage(format!(
                "{}\n{SKELETON_HELP}",
                WriteError::NoSkeleton
            )))
        }
        RulesFormat::Rddl => Some(skeleton(&args.skeleton)?),
        _ => None,
    };
    let exps = read_experiences(&args.experiences)?;
    let bar = progress::spinner("learning");
    let params = pasula::Params {
        alpha: args.alpha.unwrap_or(pasula::Params::default().alpha),
        per_object: args.per_object,
        ..pasula::Params::default()
    };
    let start = std::time::Instant::now();
    let learned = pasula::learn(&exps, &params, &mut |k, s| {
        bar.set_message(format!("{k} changes, score {s:.2}"));
        bar.tick();
    });
    bar.finish_and_clear();
    let learned = learned?;
    let stem = args
        .output
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "learned".into());
    let header = format!(
        "NDR rules learned by `relplan learn --learner pasula` from {} experiences ({}),\nwritten as RDDL (one outcome draw per rule).",
        exps.len(),
        args.experiences.display()
    );
    let text =
        relplan_learn::write::rules_text(&learned.rules, format, &stem, skel.as_ref(), &header)
            .map_err(|e| match e {
                WriteError::ReadBack(_) => CliError::Internal(e.to_string()),
                _ => CliError::Input(e.to_string()),
            })?;
    write_file(&args.output, &text)?;
    println!(
        "learned {} rules from {} experiences in {:.2} s ({} changes, score {:.3}); wrote {}",
        learned.rules.rules.len(),
        exps.len(),
        start.elapsed().as_secs_f64(),
        learned.steps,
        learned.score,
        args.output.display()
    );
    evaluate(&args, &exps, Some(&learned.rules), None)?;
    Ok(0)
}
