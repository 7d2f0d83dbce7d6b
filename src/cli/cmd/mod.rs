//! One module per command, each with its arguments and its `run`.

use crate::error::CliResult;
use clap::{Parser, Subcommand};

pub mod bench;
pub mod check;
pub mod connect;
pub mod convert;
pub mod dbn;
pub mod experiment;
pub mod fmt;
pub mod generate;
pub mod ground;
pub mod learn;
pub mod learn_eval;
pub mod plan;
pub mod record;
pub mod results;
pub mod rl;
pub mod serve;
pub mod shell;
pub mod simulate;

/// relplan: relational probabilistic planning, and learning planning models
/// with a teacher in the loop.
#[derive(Parser, Debug)]
#[command(name = "relplan", version, propagate_version = true)]
pub struct Cli {
    #[command(flatten)]
    pub global: crate::process::GlobalArgs,
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Check RDDL and PPDDL files (the same as `rddl-check`).
    ///
    /// Exit status: 0 clean, 1 warnings with --deny-warnings, 2 errors, 3 usage or I/O error.
    #[command(
        after_help = "Examples:\n  relplan check domains/\n  relplan check --format json domains/triangle-tireworld"
    )]
    Check(check::CheckArgs),
    /// Print RDDL files in canonical form.
    ///
    /// Prints the canonical text to standard output (it never writes a
    /// file); with --check it prints nothing and says by its exit status
    /// whether every file is in canonical form.
    #[command(
        after_help = "Examples:\n  relplan fmt domains/triangle-tireworld/domain.rddl\n  relplan fmt --check domains/*/*.rddl"
    )]
    Fmt(fmt::FmtArgs),
    /// Ground an instance into a task file (JSON, documented in docs/ground-task.md).
    #[command(
        after_help = "Examples:\n  relplan ground domains/triangle-tireworld --instance triangle_tireworld_1 -o task.json\n  relplan ground ../shared/corpus/rddl/ippc2011/sysadmin/mdp/domain.rddl ../shared/corpus/rddl/ippc2011/sysadmin/mdp/instance1.rddl --stats"
    )]
    Ground(ground::GroundArgs),
    /// Draw the dynamic Bayes net of an instance (Graphviz DOT).
    #[command(
        after_help = "Examples:\n  relplan dbn domains/triangle-tireworld --instance triangle_tireworld_1 --dot | dot -Tsvg > dbn.svg"
    )]
    Dbn(dbn::DbnArgs),
    /// Simulate a baseline policy for a number of rounds.
    #[command(
        after_help = "Examples:\n  relplan simulate domains/triangle-tireworld --instance triangle_tireworld_2 --policy random --rounds 1000 --seed 1\n  relplan simulate domains/cranfield --instance cranfield_noisy --policy noop --json"
    )]
    Simulate(simulate::SimulateArgs),
    /// Plan and simulate in one process: a planner chooses every step's
    /// actions for a number of rounds; prints mean ± standard error.
    #[command(
        after_help = "Examples:\n  relplan plan domains/triangle-tireworld --instance triangle_tireworld_3 --planner uct --rounds 10\n  relplan plan domains/table-clearing --instance table_clearing_ch4_4 --planner vi --rounds 100 --json\n  relplan plan FILES --planner uct --iterations 2000 --time-per-decision 0 --seed 3"
    )]
    Plan(plan::PlanArgs),
    /// Serve every instance of a directory over rddlsim's competition protocol.
    #[command(
        after_help = "Examples:\n  relplan serve --dir ../shared/corpus/rddl/ippc2011/sysadmin/mdp --rounds 30 --log results.jsonl\n  relplan serve --dir domains/ --port 2323 --time-limit-ms 600000"
    )]
    Serve(serve::ServeArgs),
    /// Play a session against a competition server with a planner.
    #[command(
        after_help = "Examples:\n  relplan connect --port 2323 --instance sysadmin_inst_mdp__1 --planner uct\n  relplan connect --instance triangle_tireworld_1 --planner random --files domains/triangle-tireworld"
    )]
    Connect(connect::ConnectArgs),
    /// Summarize a server's results log per client and instance.
    Results(results::ResultsArgs),
    /// Measure the speed of relplan against the reference tools' figures.
    Bench(bench::BenchArgs),
    /// Translate PPDDL problems to RDDL (or RDDL instances to PPDDL).
    ///
    /// The output is checked by the front end of its language before it is
    /// written. Without -o, everything goes to standard output.
    #[command(
        after_help = "Examples:\n  relplan convert ../shared/corpus/ppddl/ippc2008/triangle-tireworld --instance p01 --to rddl -o out/\n  relplan convert ../shared/corpus/rddl/ippc2011/sysadmin/mdp/domain.rddl ../shared/corpus/rddl/ippc2011/sysadmin/mdp/instance1.rddl --to ppddl"
    )]
    Convert(convert::ConvertArgs),
    /// Generate instances of the bundled domains (domains/), of any size.
    ///
    /// Prints one instance (RDDL non-fluents and instance blocks, or a PPDDL
    /// problem) for the domain files in `domains/<DOMAIN>/`. With --bundled,
    /// rewrites every generated file of domains/ instead.
    #[command(
        after_help = "Examples:\n  relplan generate triangle-tireworld --size 12 -o domains/triangle-tireworld/instance12.rddl\n  relplan generate exploding-blocksworld --size 7 --seed 3 --to ppddl\n  relplan generate cranfield --variant exp5\n  relplan generate --bundled domains"
    )]
    Generate(generate::GenerateArgs),
    /// Record experiences (s, a, s') from the simulator as JSON lines, for the learners.
    #[command(
        after_help = "Examples:\n  relplan record domains/triangle-tireworld --instance triangle_tireworld_1 --policy random --steps 500 -o exp.jsonl\n  relplan record domains/elevators --instance elevators_3 --random-experiences --steps 1000 --seed 2 -o exp.jsonl"
    )]
    Record(record::RecordArgs),
    /// Learn a model from experiences (JSON lines from `relplan record`).
    #[command(
        after_help = "Examples:\n  relplan learn exp.jsonl --learner pasula -o learned.rules\n  relplan learn exp.jsonl --learner pasula -o learned.pddl\n  relplan learn exp.jsonl --learner lfit --skeleton domains/crossing-traffic/domain.rddl -o learned.rddl\n  relplan learn exp.jsonl --learner lfit --skeleton domains/triangle-tireworld --omega 2 -o learned.rddl --eval domains/triangle-tireworld --instance triangle_tireworld_1"
    )]
    Learn(learn::LearnArgs),
    /// A learning curve: the learned model's distance to the true one
    /// against the number of training experiences (CSV and SVG).
    #[command(
        name = "learn-eval",
        after_help = "Examples:\n  relplan learn-eval --domain domains/cleaning --instance cleaning_4 --sizes 25,50,100,200 -o curves/cleaning\n  relplan learn-eval --domain domains/crossing-traffic --instance crossing_traffic_3 --learner pasula,lfit -o curves/crossing\n  relplan learn-eval --domain domains/triangle-tireworld --instance triangle_tireworld_1 --runs 5 -o curves/tireworld"
    )]
    LearnEval(learn_eval::LearnEvalArgs),
    /// Run an experiment of the thesis; results go to CSV, JSON and SVG.
    #[command(subcommand)]
    Experiment(experiment::ExperimentWhat),
    /// Learn by acting with a teacher in the loop (REX, REX-D, V-MIN):
    /// per-episode CSV and an SVG plot.
    #[command(
        after_help = "Examples:\n  relplan rl domains/exploding-blocksworld --instance exploding_blocksworld_5_s1 --algo rex-d --episodes 10 --runs 5 -o results/rexd\n  relplan rl domains/triangle-tireworld --instance triangle_tireworld_vmin_1 --algo v-min --vmin 85 --zeta 3 --episodes 10 -o results/vmin\n  relplan rl domains/triangle-tireworld --instance triangle_tireworld_1 --algo rex-d --dead-ends -o results/dead-ends\n  relplan rl domains/cranfield --instance cranfield_det --algo rex-d --teacher human --runs 1 -o results/human\n  (--domain DIR --problem NAME, the older spelling, is the same as DIR --instance NAME)"
    )]
    Rl(rl::RlArgs),
    /// Print a shell completion script (bash, zsh, fish, elvish, powershell).
    #[command(
        after_help = "Examples:\n  relplan completions bash > ~/.local/share/bash-completion/completions/relplan\n  relplan completions zsh --for rddl-check > ~/.zfunc/_rddl-check\n  relplan completions fish > ~/.config/fish/completions/relplan.fish"
    )]
    Completions(shell::CompletionsArgs),
    /// Write man pages for relplan, each of its commands and rddl-check.
    #[command(
        after_help = "Examples:\n  relplan man -o target/man && man -l target/man/relplan-plan.1"
    )]
    Man(shell::ManArgs),
}

impl Command {
    /// Whether the command talks over sockets (a vanished peer must not
    /// kill it through SIGPIPE).
    pub fn uses_sockets(&self) -> bool {
        matches!(
            self,
            Command::Serve(_)
                | Command::Connect(_)
                | Command::Bench(bench::BenchArgs {
                    what: bench::BenchWhat::Serve { .. }
                })
        )
    }

    /// Runs the command.
    pub fn run(self) -> CliResult {
        match self {
            Command::Check(a) => check::run_stdout(&a),
            Command::Fmt(a) => fmt::run(a),
            Command::Ground(a) => ground::run(a),
            Command::Dbn(a) => dbn::run(a),
            Command::Simulate(a) => simulate::run(a),
            Command::Plan(a) => plan::run(a),
            Command::Serve(a) => serve::run(a),
            Command::Connect(a) => connect::run(a),
            Command::Results(a) => results::run(a),
            Command::Bench(a) => bench::run(a),
            Command::Convert(a) => convert::run(a),
            Command::Generate(a) => generate::run(a),
            Command::Record(a) => record::run(a),
            Command::Learn(a) => learn::run(a),
            Command::LearnEval(a) => learn_eval::run(a),
            Command::Experiment(a) => experiment::run(a),
            Command::Rl(a) => rl::run(a),
            Command::Completions(a) => shell::completions(a),
            Command::Man(a) => shell::man(a),
        }
    }
}
