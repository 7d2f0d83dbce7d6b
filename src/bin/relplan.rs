//! `relplan`: one command for the whole toolchain.

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use relplan::lint;
use std::io::Write;

// The server and client crates' code, compiled into this binary too (they
// depend on the core library, so the core package cannot depend on them).
#[path = "../../client/src/lib.rs"]
#[allow(dead_code)]
mod client;
#[path = "../../server/src/lib.rs"]
#[allow(dead_code)]
mod server;
use std::path::PathBuf;

/// relplan: relational probabilistic planning, and learning planning models
/// with a teacher in the loop.
#[derive(Parser, Debug)]
#[command(name = "relplan", version, propagate_version = true)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Check RDDL and PPDDL files (the same as `rddl-check`).
    ///
    /// Exit status: 0 clean, 1 warnings with --deny-warnings, 2 errors, 3 usage or I/O error.
    #[command(
        after_help = "Examples:\n  relplan check domains/\n  relplan check --format json domains/triangle-tireworld"
    )]
    Check(lint::CheckArgs),
    /// Print RDDL files in canonical form.
    ///
    /// Prints to standard output unless --write or --check is given. A file
    /// with syntax errors is never rewritten.
    #[command(
        after_help = "Examples:\n  relplan fmt domains/triangle-tireworld/domain.rddl\n  relplan fmt --check domains/*/*.rddl"
    )]
    Fmt(FmtArgs),
    /// Ground an instance into a task file (JSON, documented in docs/ground-task.md).
    #[command(
        after_help = "Examples:\n  relplan ground domains/triangle-tireworld --instance triangle_tireworld_1 -o task.json\n  relplan ground ../shared/corpus/rddl/ippc2011/sysadmin/mdp/domain.rddl ../shared/corpus/rddl/ippc2011/sysadmin/mdp/instance1.rddl --stats"
    )]
    Ground(GroundArgs),
    /// Draw the dynamic Bayes net of an instance (Graphviz DOT).
    #[command(
        after_help = "Examples:\n  relplan dbn domains/triangle-tireworld --instance triangle_tireworld_1 --dot | dot -Tsvg > dbn.svg"
    )]
    Dbn(DbnArgs),
    /// Simulate a baseline policy for a number of rounds.
    #[command(
        after_help = "Examples:\n  relplan simulate domains/triangle-tireworld --instance triangle_tireworld_2 --policy random --rounds 1000 --seed 1\n  relplan simulate domains/cranfield --instance cranfield_noisy --policy noop --json"
    )]
    Simulate(SimulateArgs),
    /// Plan and simulate in one process: a planner chooses every step's
    /// actions for a number of rounds; prints mean ± standard error.
    #[command(
        after_help = "Examples:\n  relplan plan domains/triangle-tireworld --instance triangle_tireworld_3 --planner uct --rounds 10\n  relplan plan domains/table-clearing --instance table_clearing_ch4_4 --planner vi --rounds 100 --json\n  relplan plan FILES --planner uct --iterations 2000 --time-per-decision 0 --seed 3"
    )]
    Plan(PlanArgs),
    /// Serve every instance of a directory over rddlsim's competition protocol.
    #[command(
        after_help = "Examples:\n  relplan serve --dir ../shared/corpus/rddl/ippc2011/sysadmin/mdp --rounds 30 --log results.jsonl\n  relplan serve --dir domains/ --port 2323 --time-limit-ms 600000"
    )]
    Serve(ServeArgs),
    /// Play a session against a competition server with a planner.
    #[command(
        after_help = "Examples:\n  relplan connect --port 2323 --instance sysadmin_inst_mdp__1 --planner uct\n  relplan connect --instance triangle_tireworld_1 --planner random --files domains/triangle-tireworld"
    )]
    Connect(ConnectArgs),
    /// Summarize a server's results log per client and instance.
    Results {
        /// The JSON-lines log written by `relplan serve --log`.
        log: PathBuf,
    },
    /// Measure the speed of relplan against the reference tools' figures.
    Bench(BenchArgs),
    /// Translate PPDDL problems to RDDL (or RDDL instances to PPDDL).
    ///
    /// The output is checked by the front end of its language before it is
    /// written. Without -o, everything goes to standard output.
    #[command(
        after_help = "Examples:\n  relplan convert ../shared/corpus/ppddl/ippc2008/triangle-tireworld --instance triangle-tire-1 --to rddl -o out/\n  relplan convert ../shared/corpus/rddl/ippc2011/sysadmin/mdp/domain.rddl ../shared/corpus/rddl/ippc2011/sysadmin/mdp/instance1.rddl --to ppddl"
    )]
    Convert(ConvertArgs),
    /// Generate instances of the bundled domains (domains/), of any size.
    ///
    /// Prints one instance (RDDL non-fluents and instance blocks, or a PPDDL
    /// problem) for the domain files in domains/<DOMAIN>/. With --bundled,
    /// rewrites every generated file of domains/ instead.
    #[command(
        after_help = "Examples:\n  relplan generate triangle-tireworld --size 12 -o domains/triangle-tireworld/instance12.rddl\n  relplan generate exploding-blocksworld --size 7 --seed 3 --to ppddl\n  relplan generate cranfield --variant exp5\n  relplan generate --bundled domains"
    )]
    Generate(GenerateArgs),
    /// Record experiences (s, a, s') from the simulator as JSON lines, for the learners.
    #[command(
        after_help = "Examples:\n  relplan record domains/triangle-tireworld --instance triangle_tireworld_1 --policy random --steps 500 -o exp.jsonl\n  relplan record domains/elevators --instance elevators_3 --random-experiences --steps 1000 --seed 2 -o exp.jsonl"
    )]
    Record(RecordArgs),
    /// Learn a model from experiences (JSON lines from `relplan record`).
    #[command(
        after_help = "Examples:\n  relplan learn exp.jsonl --learner pasula -o learned.rules\n  relplan learn exp.jsonl --learner pasula -o learned.pddl\n  relplan learn exp.jsonl --learner lfit --skeleton domains/crossing-traffic/domain.rddl -o learned.rddl\n  relplan learn exp.jsonl --learner lfit --skeleton domains/triangle-tireworld --omega 2 -o learned.rddl --eval domains/triangle-tireworld --instance triangle_tireworld_1"
    )]
    Learn(LearnArgs),
    /// A learning curve: the learned model's distance to the true one
    /// against the number of training experiences (CSV and SVG).
    #[command(
        name = "learn-eval",
        after_help = "Examples:\n  relplan learn-eval --domain domains/cleaning --instance cleaning_4 --sizes 25,50,100,200 -o curves/cleaning\n  relplan learn-eval --domain domains/crossing-traffic --instance crossing_traffic_3 --learner pasula,lfit -o curves/crossing\n  relplan learn-eval --domain domains/triangle-tireworld --instance triangle_tireworld_1 --runs 5 -o curves/tireworld"
    )]
    LearnEval(LearnEvalArgs),
    /// Run an experiment of the thesis; results go to CSV, JSON and SVG.
    #[command(subcommand)]
    Experiment(ExperimentWhat),
    /// Learn by acting with a teacher in the loop (REX, REX-D, V-MIN):
    /// per-episode CSV and an SVG plot.
    #[command(
        after_help = "Examples:\n  relplan rl --algo rex-d --domain domains/exploding-blocksworld --problem exploding_blocksworld_5_s1 --episodes 10 --runs 5 -o results/rexd\n  relplan rl --algo v-min --vmin 85 --zeta 3 --domain domains/triangle-tireworld --problem triangle_tireworld_vmin_1 --episodes 10 -o results/vmin\n  relplan rl --algo rex-d --dead-ends --domain domains/triangle-tireworld --problem triangle_tireworld_1 -o results/dead-ends\n  relplan rl --algo rex-d --teacher human --runs 1 --domain domains/cranfield --problem cranfield_det -o results/human"
    )]
    Rl(RlArgs),
}

#[derive(clap::Args, Debug)]
struct RecordArgs {
    #[command(flatten)]
    task: TaskArgs,
    /// The policy that acts (noop, random, or a planner of `relplan plan`).
    #[arg(long, default_value = "random")]
    policy: String,
    /// The thesis's random experiences (§5.3.2) instead of a policy's runs:
    /// states from random walks, and in at least half of the experiences an
    /// action that can change the state.
    #[arg(long)]
    random_experiences: bool,
    /// How many experiences.
    #[arg(long, default_value_t = 1000)]
    steps: usize,
    #[arg(long, default_value_t = 0)]
    seed: u64,
    #[command(flatten)]
    search: SearchArgs,
    /// Write the experiences here (JSON lines).
    #[arg(short, long, value_name = "FILE")]
    output: PathBuf,
}

#[derive(clap::Args, Debug)]
struct LearnArgs {
    /// Experiences, JSON lines.
    experiences: PathBuf,
    /// pasula (NDR rules; Pasula et al. 2007) or lfit (the thesis learner:
    /// planning operators with exogenous effects, written as RDDL).
    #[arg(long, default_value = "pasula")]
    learner: String,
    /// The RDDL domain whose types, fluents, reward and constraints the
    /// learned model is written into (lfit; pasula with `-o FILE.rddl`; a
    /// file or a folder).
    #[arg(long, value_name = "DOMAIN", num_args = 1..)]
    skeleton: Vec<PathBuf>,
    /// The complexity penalty per literal (default: 0.5 for pasula, 0.005
    /// for lfit).
    #[arg(long)]
    alpha: Option<f64>,
    /// pasula: learn an action that takes no arguments but changes objects
    /// (such as `move-stacks`) as per-object rules, `move-stacks(X)`: what
    /// it does to each object X (written as rules or PPDDL, not RDDL).
    #[arg(long)]
    per_object: bool,
    #[command(flatten)]
    lfit: LfitArgs,
    /// Write the learned model here (pasula: libPRADA's rule format, PPDDL
    /// for .pddl, RDDL for .rddl; lfit: an RDDL domain).
    #[arg(short, long, value_name = "FILE")]
    output: PathBuf,
    /// Also measure the average variational distance to this true model,
    /// on fresh random experiences of it.
    #[arg(long, value_name = "FILES")]
    eval: Option<PathBuf>,
    #[arg(long)]
    instance: Option<String>,
    /// Fresh experiences for --eval.
    #[arg(long, default_value_t = 1000)]
    eval_steps: usize,
}

/// The thesis learner's parameters.
#[derive(clap::Args, Debug, Clone)]
struct LfitArgs {
    /// At most this many variables per operator (ω).
    #[arg(long, default_value_t = 3)]
    omega: usize,
    /// The confidence term's ε.
    #[arg(long, default_value_t = 0.1)]
    epsilon: f64,
    /// The selection heuristic's δ.
    #[arg(long, default_value_t = 0.05)]
    delta: f64,
    /// Operator selection keeps the κ most promising sets.
    #[arg(long, default_value_t = 500)]
    kappa: usize,
    /// Select over all candidates at once (Alg. 8) instead of the
    /// subsumption tree (Alg. 9).
    #[arg(long)]
    no_tree: bool,
    /// Stop operator selection after this many seconds (anytime).
    #[arg(long, value_name = "SECONDS")]
    time_limit: Option<f64>,
}

impl LfitArgs {
    fn params(&self, alpha: Option<f64>) -> relplan::learn::lfit::Params {
        relplan::learn::lfit::Params {
            alpha: alpha.unwrap_or(relplan::learn::lfit::Params::default().alpha),
            epsilon: self.epsilon,
            omega: self.omega,
            delta: self.delta,
            kappa: self.kappa,
            tree: !self.no_tree,
            time_limit: self
                .time_limit
                .map(|t| std::time::Duration::from_secs_f64(t.max(0.0))),
            ..Default::default()
        }
    }
}

#[derive(clap::Args, Debug)]
struct LearnEvalArgs {
    /// The true model: RDDL files or a domain folder.
    #[arg(long, value_name = "FILES", num_args = 1.., required = true)]
    domain: Vec<PathBuf>,
    #[arg(long)]
    instance: Option<String>,
    /// pasula, lfit, or both (`pasula,lfit`: one curve each, in one plot).
    #[arg(long, value_delimiter = ',', default_value = "pasula")]
    learner: Vec<String>,
    /// Numbers of training experiences.
    #[arg(long, value_delimiter = ',', default_value = "25,50,100,200,400")]
    sizes: Vec<usize>,
    /// Runs per size.
    #[arg(long, default_value_t = 10)]
    runs: usize,
    /// Fresh experiences the distance is measured on.
    #[arg(long, default_value_t = 1000)]
    test: usize,
    /// Pasula's complexity penalty per literal.
    #[arg(long, default_value_t = 0.5)]
    alpha: f64,
    /// The thesis learner's complexity penalty per literal.
    #[arg(long, default_value_t = relplan::learn::lfit::Params::default().alpha)]
    lfit_alpha: f64,
    #[command(flatten)]
    lfit: LfitArgs,
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Runs in parallel (default: every core).
    #[arg(long)]
    jobs: Option<usize>,
    /// The folder for curve.csv, summary.csv and curve.svg.
    #[arg(short, long, value_name = "DIR")]
    output: PathBuf,
}

#[derive(clap::Args, Debug)]
struct RlArgs {
    /// rex (E³, no teacher), rex-rmax (R-MAX, no teacher), rex-d (asks the
    /// teacher when it has no plan) or v-min (asks when no plan is worth
    /// V_min).
    #[arg(long, default_value = "rex-d")]
    algo: String,
    /// V-MIN's V_min: the least value of a plan the agent accepts.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    vmin: f64,
    /// Changes to V_min during the run: EPISODE:VALUE, comma-separated
    /// (`21:2.2,41:3.2`: from episode 21 on 2.2, from 41 on 3.2).
    #[arg(long, value_name = "E:X,...", value_delimiter = ',')]
    vmin_at: Vec<String>,
    /// The reward a plan earns for applying a rule the agent does not know
    /// yet (rex-rmax, v-min).
    #[arg(long, default_value_t = 100.0)]
    rmax: f64,
    /// PRADA's horizon on the learned rules.
    #[arg(long, default_value_t = 10)]
    horizon: usize,
    /// Do not look for excuses (no guidance, no rule alternatives).
    #[arg(long)]
    no_excuses: bool,
    /// Dead-end avoidance (thesis Alg. 5).
    #[arg(long)]
    dead_ends: bool,
    /// No subgoals (thesis Alg. 4): with no plan, ask at once instead of
    /// first doing what can be done without the missing literal.
    #[arg(long)]
    no_subgoals: bool,
    /// Change the task during each run: EPISODE:PROBLEM, comma-separated
    /// (`6:cranfield_fasten`: from episode 6 on, that instance of the same
    /// domain; the agent keeps what it has learned).
    #[arg(long, value_name = "E:PROBLEM,...", value_delimiter = ',')]
    change_at: Vec<String>,
    /// The agent's planner on its learned rules: auto (value iteration
    /// when the reachable states are few, else PRADA, and where PRADA finds
    /// no plan, a search in the rules' most-likely determinization whose
    /// plan PRADA then values), prada, vi or uct (`--samples` iterations
    /// per decision).
    #[arg(long, default_value = "auto")]
    planner: String,
    /// The learner: pasula (NDR rules) or thesis (LFIT and operator
    /// selection, written into the domain as RDDL; rex and rex-d only).
    #[arg(long, default_value = "pasula")]
    learner: String,
    /// The learner's complexity penalty α (default: 0.5 for pasula, 0.005
    /// for thesis).
    #[arg(long)]
    alpha: Option<f64>,
    /// auto (plans with the true model) or human (asks at the terminal;
    /// one run at a time).
    #[arg(long, default_value = "auto")]
    teacher: String,
    /// The domain: RDDL files or a folder.
    #[arg(long, value_name = "FILES", num_args = 1.., required = true)]
    domain: Vec<PathBuf>,
    /// The instance (default: the domain's first).
    #[arg(long)]
    problem: Option<String>,
    #[arg(long, default_value_t = 10)]
    episodes: usize,
    #[arg(long, default_value_t = 5)]
    runs: usize,
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// An action is known once its rule covers ζ experiences.
    #[arg(long, default_value_t = 2)]
    zeta: usize,
    #[arg(long, default_value_t = 100)]
    max_actions: usize,
    /// Actions the agent may still try where nothing is legal (a dead end)
    /// before the episode ends.
    #[arg(long, default_value_t = 1)]
    dead_end_tries: usize,
    /// REX and rex-rmax (no teacher): steps in a row with no plan, to the
    /// goal or (REX) to where the rules are not known, acted at random,
    /// before the agent takes the state for a dead end and ends the
    /// episode (0: never)
    #[arg(long, default_value_t = 0)]
    give_up: usize,
    /// PRADA's samples on the learned rules.
    #[arg(long, default_value_t = 1000)]
    samples: usize,
    /// The most states value iteration on the learned rules may reach
    /// before it gives up (then `--planner auto` plans with PRADA); also
    /// the bound of each determinized search.
    #[arg(long, default_value_t = relplan::rl::vi::DEFAULT_MAX_STATES)]
    vi_states: usize,
    /// Pasula's learner names no objects in rule contexts (only the
    /// action's arguments and deictic variables).
    #[arg(long)]
    no_constants: bool,
    /// What a context literal naming an object costs in Pasula's score, in
    /// units of α (1 is Pasula's own score).
    #[arg(long, default_value_t = relplan::rl::DEFAULT_CONSTANT_COST)]
    constant_cost: f64,
    /// Learn an action that takes no arguments but changes objects (such
    /// as `move-stacks`) as per-object rules, `move-stacks(X)`: what it
    /// does to each object X.
    #[arg(long)]
    per_object: bool,
    /// Runs in parallel (default: every core).
    #[arg(long)]
    jobs: Option<usize>,
    #[arg(short, long, value_name = "DIR")]
    output: PathBuf,
}

#[derive(Subcommand, Debug)]
enum ExperimentWhat {
    /// Thesis §3.5: actions to clean layouts of 2 to 40 dirty areas, PRADA
    /// replanning after 1, 2 and 3 actions against a reactive strategy and
    /// a zig-zag sweep (see docs/experiments.md).
    #[command(
        after_help = "Examples:\n  relplan experiment cleaning -o results/cleaning\n  relplan experiment cleaning --sizes 2,4,6 --runs 5 --samples 1000 -o /tmp/cleaning"
    )]
    Cleaning(CleaningArgs),
}

#[derive(clap::Args, Debug)]
struct CleaningArgs {
    /// The folder with domain.rddl and cleaning.rules.
    #[arg(long, default_value = "domains/cleaning")]
    domain: PathBuf,
    /// Numbers of dirty areas of the layouts (2 to 40).
    #[arg(long, value_delimiter = ',', default_value = "2,4,6,10,20,40")]
    sizes: Vec<usize>,
    /// Runs per layout and strategy.
    #[arg(long, default_value_t = 30)]
    runs: usize,
    /// PRADA's samples per plan.
    #[arg(long, default_value_t = 10_000)]
    samples: usize,
    /// PRADA's replanning intervals (actions executed per plan).
    #[arg(long, value_delimiter = ',', default_value = "1,2,3")]
    replan: Vec<usize>,
    /// Leave out the reactive and zig-zag strategies.
    #[arg(long)]
    no_baselines: bool,
    /// Seed of the layouts (1: the layouts in domains/cleaning).
    #[arg(long, default_value_t = 1)]
    layout_seed: u64,
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Stop a run after this many actions (default: 20 per area).
    #[arg(long)]
    max_actions: Option<usize>,
    /// Runs in parallel (default: every core).
    #[arg(long)]
    jobs: Option<usize>,
    /// The folder to write runs.csv, summary.csv, summary.json and cleaning.svg to.
    #[arg(short, long, value_name = "DIR")]
    output: PathBuf,
}

#[derive(clap::Args, Debug)]
struct GenerateArgs {
    /// The domain (see --list).
    #[arg(required_unless_present_any = ["bundled", "list"])]
    domain: Option<String>,
    /// The instance's size (what it counts depends on the domain; see --list).
    #[arg(long, default_value_t = 3)]
    size: usize,
    /// Seed of domains whose layouts are random.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// A variant of the domain (see --list).
    #[arg(long)]
    variant: Option<String>,
    /// The language to write.
    #[arg(long, value_enum, default_value = "rddl")]
    to: Language,
    /// Write the PPDDL domain file of triangle-tireworld (its flat-tire
    /// probability depends on --variant) instead of a problem.
    #[arg(long)]
    domain_file: bool,
    /// Write to this file instead of standard output.
    #[arg(short, long, value_name = "FILE")]
    output: Option<PathBuf>,
    /// Rewrite every generated file below DIR (the bundled domains/ folder).
    #[arg(long, value_name = "DIR", conflicts_with = "domain")]
    bundled: Option<PathBuf>,
    /// List the domains, what --size means for each, and their variants.
    #[arg(long)]
    list: bool,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
enum Language {
    Rddl,
    Ppddl,
}

#[derive(clap::Args, Debug)]
struct ConvertArgs {
    /// Input files or directories.
    #[arg(required = true, value_name = "FILES")]
    files: Vec<PathBuf>,
    /// The problem or instance to convert (default: every PPDDL problem; for
    /// --to ppddl, the only RDDL instance).
    #[arg(long)]
    instance: Option<String>,
    /// The language to write.
    #[arg(long)]
    to: Language,
    /// Write the files into this directory (created if needed).
    #[arg(short, long, value_name = "DIR")]
    output: Option<PathBuf>,
    /// Horizon of translated PPDDL problems (PPDDL has none; mdpsim's turn limit).
    #[arg(long, default_value_t = 100)]
    horizon: u64,
}

#[derive(clap::Args, Debug)]
struct ServeArgs {
    /// Every RDDL and PPDDL file under this directory is loaded (PPDDL problems
    /// through their RDDL translation); sessions choose an instance by name.
    #[arg(long)]
    dir: PathBuf,
    #[arg(long, default_value_t = 2323)]
    port: u16,
    /// The address to bind (127.0.0.1 unless told otherwise).
    #[arg(long, default_value = "127.0.0.1")]
    bind: std::net::IpAddr,
    #[arg(long, default_value_t = 30)]
    rounds: u64,
    /// Session k (0-based, in order of arrival) simulates with seed + k.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// The time a session may take, in milliseconds (rddlsim's default).
    #[arg(long, default_value_t = 1_080_000)]
    time_limit_ms: u64,
    /// Append every finished round to this JSON-lines file.
    #[arg(long)]
    log: Option<PathBuf>,
    /// Most sessions at once; more connections get an error and are closed.
    #[arg(long, default_value_t = 512)]
    max_connections: usize,
    /// Largest message accepted, in bytes.
    #[arg(long, default_value_t = 1 << 20)]
    max_message: usize,
    /// Seconds a started message may take to arrive in full.
    #[arg(long, default_value_t = 10.0)]
    message_timeout: f64,
    /// rddlsim's behaviour: a bad action or violated constraint ends the round.
    #[arg(long)]
    strict: bool,
    /// Solve these instances (comma-separated; every instance when none is
    /// named) by value iteration before serving, and log each round's
    /// regret against the optimum: the sum over its turns of V*(s) −
    /// Q*(s, a) for the actions the client sent. Grades any planner (PROST,
    /// rddlsim's clients) without the outcomes' noise. Small boolean
    /// instances only; solving a large one can take a minute to fail.
    #[arg(long, value_name = "INSTANCES", num_args = 0.., value_delimiter = ',')]
    regret: Option<Vec<String>>,
}

#[derive(clap::Args, Debug)]
struct ConnectArgs {
    #[arg(long, default_value = "127.0.0.1")]
    host: String,
    #[arg(long, default_value_t = 2323)]
    port: u16,
    #[arg(long)]
    instance: String,
    #[arg(long, default_value = "uct")]
    planner: String,
    /// Read the task from these RDDL files instead of the server's session-init.
    #[arg(long, num_args = 1..)]
    files: Option<Vec<PathBuf>>,
    #[arg(long, default_value = "relplan")]
    client_name: String,
    #[command(flatten)]
    search: SearchArgs,
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Print the session's result as JSON.
    #[arg(long)]
    json: bool,
}

#[derive(clap::Args, Debug)]
struct PlanArgs {
    #[command(flatten)]
    task: TaskArgs,
    /// uct (DP-UCT as PROST ran it at IPPC 2014), mc-uct (plain UCT), vi
    /// (exact value iteration, small instances), noop or random.
    #[arg(long, default_value = "uct")]
    planner: String,
    #[command(flatten)]
    search: SearchArgs,
    #[arg(long, default_value_t = 30)]
    rounds: usize,
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    json: bool,
    /// Write every step as a JSON line to FILE: round, step, the actions
    /// taken, the reward, the state fluents that changed, and what the
    /// search did for that decision.
    #[arg(long, value_name = "FILE")]
    trace: Option<PathBuf>,
    /// Solve the instance exactly first (as `--planner vi`) and report each
    /// round's regret: the sum over its steps of V*(s) − Q*(s, a) for the
    /// actions the planner took. Its mean estimates optimum − expected
    /// return without the outcomes' noise. Small boolean instances only.
    #[arg(long)]
    regret: bool,
}

/// Budgets and components of the search planners.
#[derive(clap::Args, Debug, Clone)]
struct SearchArgs {
    /// Search time per decision in seconds (0: no time limit; then give --iterations).
    #[arg(long, default_value_t = 0.5)]
    time_per_decision: f64,
    /// Trials per decision. With --time-per-decision 0 the search is deterministic for a seed.
    #[arg(long)]
    iterations: Option<u64>,
    /// Backup function: pb (partial Bellman) or mc (Monte-Carlo).
    #[arg(long)]
    backup: Option<relplan::plan::Backup>,
    /// Initialization of new nodes: ids, random-walk or none.
    #[arg(long)]
    init: Option<relplan::plan::Initializer>,
    /// Recommendation: best-value or most-visited.
    #[arg(long)]
    recommend: Option<relplan::plan::Recommendation>,
    /// UCB1 exploration constant (times the magnitude of the node's value).
    #[arg(long)]
    exploration: Option<f64>,
    /// Choose a node's least visited action when the most visited one has
    /// more than this many times its visits (default 20; 0: never).
    #[arg(long)]
    max_visit_ratio: Option<u32>,
    /// Memory bound of the search tree, in MiB.
    #[arg(long, default_value_t = 2048)]
    memory_mb: usize,
    /// Simulated steps one IDS initialization may spend.
    #[arg(long)]
    ids_budget: Option<u64>,
    /// What IDS assumes beyond the depth it searched: average (the searched
    /// path's mean reward goes on, as PROST scales it; the default) or
    /// persist (the last step's reward goes on).
    #[arg(long)]
    ids_leaf: Option<relplan::plan::IdsLeaf>,
    /// Keep IDS's values per state for the whole run, whatever the steps to
    /// go, scaled to the steps left (PROST's reward cache): true (the
    /// default) or false.
    #[arg(long)]
    ids_cache: Option<bool>,
    /// The factor on IDS's values when they initialize a node (PROST's
    /// heuristic weight; default 1).
    #[arg(long)]
    heuristic_weight: Option<f64>,
    /// PRADA: plan with these NDR rules (libPRADA's format) instead of the task's DBN.
    #[arg(long, value_name = "FILE")]
    rules: Option<PathBuf>,
    /// PRADA: action sequences sampled per plan.
    #[arg(long, default_value_t = 10_000)]
    samples: usize,
    /// PRADA: plan length (default 10; never more than the steps left).
    #[arg(long)]
    horizon: Option<usize>,
    /// PRADA: actions of a plan executed before replanning.
    #[arg(long, default_value_t = 1)]
    replan_every: usize,
    /// PRADA: discount of the plan value.
    #[arg(long, default_value_t = 0.95)]
    gamma: f64,
    /// PRADA: how much a plan must beat doing nothing by.
    #[arg(long, default_value_t = 1e-3)]
    threshold: f64,
    /// PRADA: plan for this goal (NDR literals, e.g. "-dirty(area1) -dirty(area2)")
    /// instead of the task's reward.
    #[arg(long, value_name = "LITERALS")]
    goal: Option<String>,
}

impl SearchArgs {
    fn config(&self) -> Result<relplan::plan::Config> {
        let mut c = relplan::plan::Config::default();
        if !(self.time_per_decision >= 0.0) || !self.time_per_decision.is_finite() {
            anyhow::bail!("--time-per-decision must be a number of seconds, 0 or more");
        }
        c.time_per_decision = (self.time_per_decision > 0.0)
            .then(|| std::time::Duration::from_secs_f64(self.time_per_decision));
        c.iterations = self.iterations;
        if c.time_per_decision.is_none() && c.iterations.is_none() {
            anyhow::bail!("with --time-per-decision 0, give --iterations");
        }
        if let Some(b) = self.backup {
            c.backup = b;
        }
        if let Some(i) = self.init {
            c.init = i;
        }
        if let Some(r) = self.recommend {
            c.recommend = r;
        }
        if let Some(e) = self.exploration {
            c.exploration = e;
        }
        if let Some(m) = self.max_visit_ratio {
            c.max_visit_ratio = m;
        }
        c.memory_bytes = self.memory_mb.saturating_mul(1 << 20);
        if let Some(l) = self.ids_leaf {
            c.ids_leaf = l;
        }
        if let Some(b) = self.ids_cache {
            c.ids_cache = b;
        }
        if let Some(w) = self.heuristic_weight {
            if !w.is_finite() {
                anyhow::bail!("--heuristic-weight must be a finite number");
            }
            c.heuristic_weight = w;
        }
        if let Some(b) = self.ids_budget {
            c.ids_budget = b;
        }
        if !(0.0..=1.0).contains(&self.gamma) {
            anyhow::bail!("--gamma must be between 0 and 1");
        }
        c.prada.samples = self.samples;
        c.prada.horizon = self.horizon;
        c.prada.replan_every = self.replan_every.max(1);
        c.prada.discount = self.gamma;
        c.prada.threshold = self.threshold;
        if let Some(g) = &self.goal {
            c.prada.goal = Some(
                relplan::plan::prada::parse_goal(g).map_err(|e| anyhow::anyhow!("--goal: {e}"))?,
            );
        }
        if let Some(path) = &self.rules {
            c.prada.rules = Some(std::sync::Arc::new(relplan::ndr::read_checked(path)?));
            c.prada.rules_path = Some(path.display().to_string());
        }
        Ok(c)
    }
}

/// The task to load: RDDL files (a directory stands for the `.rddl` files
/// below it), all read as one set, and the instance to use.
#[derive(clap::Args, Debug)]
struct TaskArgs {
    /// RDDL files or directories: domain, non-fluents and instance.
    #[arg(required = true, value_name = "FILES")]
    files: Vec<PathBuf>,
    /// The instance, when the files have more than one.
    #[arg(long)]
    instance: Option<String>,
}

#[derive(clap::Args, Debug)]
struct GroundArgs {
    #[command(flatten)]
    task: TaskArgs,
    /// Write the task here (default: standard output).
    #[arg(short, long, value_name = "FILE")]
    output: Option<PathBuf>,
    /// Print a summary (fluent counts, pruned actions) instead of the task.
    #[arg(long)]
    stats: bool,
}

#[derive(clap::Args, Debug)]
struct DbnArgs {
    #[command(flatten)]
    task: TaskArgs,
    /// Print Graphviz DOT (the only format for now; the flag keeps scripts explicit).
    #[arg(long)]
    dot: bool,
    /// Write here instead of standard output.
    #[arg(short, long, value_name = "FILE")]
    output: Option<PathBuf>,
}

#[derive(clap::Args, Debug)]
struct SimulateArgs {
    #[command(flatten)]
    task: TaskArgs,
    /// noop (every action at its default) or random (uniform over noop and each legal single action, as rddlsim's RandomBoolPolicy).
    #[arg(long, default_value = "noop")]
    policy: String,
    #[arg(long, default_value_t = 30)]
    rounds: usize,
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    json: bool,
}

#[derive(clap::Args, Debug)]
struct FmtArgs {
    /// RDDL files to format.
    #[arg(required = true, value_name = "FILE")]
    files: Vec<PathBuf>,
    /// Print nothing; exit 1 if any file is not in canonical form.
    #[arg(long)]
    check: bool,
}

#[derive(clap::Args, Debug)]
struct BenchArgs {
    #[command(subcommand)]
    what: BenchWhat,
}

#[derive(Subcommand, Debug)]
enum BenchWhat {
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
    },
    /// Planning quality on IPPC 2011 and 2014 instances: our mean reward
    /// beside PROST's, rddlsim's noop and random, and the IPPC score.
    Plan {
        #[arg(long, default_value = "../shared")]
        shared: PathBuf,
        #[arg(long, default_value = "uct")]
        planner: String,
        #[command(flatten)]
        search: SearchArgs,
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

// Grounding builds and drops many small trees and strings; mimalloc makes
// that markedly cheaper than the system allocator.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() {
    relplan::lint::init_logging();
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { lint::EXIT_USAGE } else { 0 };
            let _ = e.print();
            std::process::exit(code);
        }
    };
    // Commands that only write output die quietly when their reader goes
    // away (`relplan plan ... | head`), as Unix tools do; those that use
    // sockets keep Rust's default (EPIPE as an error), or a vanished peer
    // would kill the server.
    let uses_sockets = matches!(
        cli.command,
        Command::Serve(_)
            | Command::Connect(_)
            | Command::Bench(BenchArgs {
                what: BenchWhat::Serve { .. }
            })
    );
    if !uses_sockets {
        restore_sigpipe();
    }
    let code = lint::with_big_stack(move || match run(cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            lint::EXIT_USAGE
        }
    });
    std::process::exit(code);
}

fn run(cli: Cli) -> Result<i32> {
    match cli.command {
        Command::Check(args) => {
            let stdout = std::io::stdout();
            let mut out = stdout.lock();
            Ok(lint::run_check(&args, &mut out))
        }
        Command::Fmt(args) => fmt(args),
        Command::Convert(args) => {
            let files: Vec<(String, String)> = match args.to {
                Language::Rddl => {
                    let opts = relplan::ppddl::to_rddl::Options {
                        horizon: args.horizon,
                        ..Default::default()
                    };
                    match relplan::load::convert_to_rddl(
                        &args.files,
                        args.instance.as_deref(),
                        &opts,
                    ) {
                        Ok(f) => f,
                        Err(e) => return Ok(report_load_error(e)),
                    }
                }
                Language::Ppddl
                    if !args.files.is_empty()
                        && args.files.iter().all(|f| relplan::ndr::is_ndr(f)) =>
                {
                    // NDR rules: a PPDDL domain per rule file.
                    let mut out = Vec::new();
                    for f in &args.files {
                        let rules = match relplan::ndr::read_checked(f) {
                            Ok(r) => r,
                            Err(e) => {
                                eprintln!("{e}");
                                return Ok(lint::EXIT_ERRORS);
                            }
                        };
                        let stem = f
                            .file_stem()
                            .map(|s| s.to_string_lossy().into_owned())
                            .unwrap_or_else(|| "rules".into());
                        match relplan::ndr::to_ppddl::to_ppddl(&rules, &stem) {
                            Ok(text) => out.push((format!("{stem}.pddl"), text)),
                            Err(e) => {
                                eprintln!("error: cannot write {} as PPDDL: {e}", f.display());
                                return Ok(lint::EXIT_ERRORS);
                            }
                        }
                    }
                    out
                }
                Language::Ppddl => {
                    match relplan::load::convert_to_ppddl(&args.files, args.instance.as_deref()) {
                        Ok(f) => f,
                        Err(e) => return Ok(report_load_error(e)),
                    }
                }
            };
            match &args.output {
                Some(dir) => {
                    std::fs::create_dir_all(dir)
                        .with_context(|| format!("creating {}", dir.display()))?;
                    for (name, text) in &files {
                        write_output(Some(&dir.join(name)), text)?;
                    }
                    eprintln!(
                        "wrote {} file{} to {}",
                        files.len(),
                        if files.len() == 1 { "" } else { "s" },
                        dir.display()
                    );
                }
                None => {
                    let mut all = String::new();
                    for (name, text) in &files {
                        all.push_str(&format!("// ---- {name}\n{text}\n"));
                    }
                    write_output(None, &all)?;
                }
            }
            Ok(0)
        }
        Command::Generate(args) => generate(args),
        Command::Ground(args) => {
            let task = match relplan::load::load(&args.task.files, args.task.instance.as_deref()) {
                Ok(t) => t,
                Err(e) => return Ok(report_load_error(e)),
            };
            if args.stats {
                println!("instance           {}", task.instance);
                println!(
                    "state fluents      {} ({} constant)",
                    task.state.len(),
                    task.constant_state.len()
                );
                println!(
                    "action fluents     {} ({} pruned as never legal)",
                    task.actions.len(),
                    task.pruned_actions.len()
                );
                println!("interm fluents     {}", task.interms.len());
                println!("observ fluents     {}", task.observs.len());
                println!(
                    "constraints        {} on actions, {} invariants",
                    task.preconditions.len(),
                    task.invariants.len()
                );
                let ops: usize = task
                    .next_cpfs
                    .iter()
                    .chain(&task.interm_cpfs)
                    .map(|c| c.ops.len())
                    .sum::<usize>()
                    + task.reward.iter().map(|c| c.ops.len()).sum::<usize>();
                println!("code               {ops} instructions");
                let (tables, kernels) = relplan::sim::Simulator::new(&task).tabulated();
                println!(
                    "simulator tables   {tables} of {kernels} cpfs, reward groups and constraints"
                );
                return Ok(0);
            }
            let json = serde_json::to_string_pretty(&task)?;
            write_output(args.output.as_deref(), &json)?;
            Ok(0)
        }
        Command::Dbn(args) => {
            let task = match relplan::load::load(&args.task.files, args.task.instance.as_deref()) {
                Ok(t) => t,
                Err(e) => return Ok(report_load_error(e)),
            };
            let _ = args.dot;
            let dot = relplan::ground::dbn::Dbn::new(&task).to_dot(&task);
            write_output(args.output.as_deref(), &dot)?;
            Ok(0)
        }
        Command::Simulate(args) => simulate(args),
        Command::Experiment(ExperimentWhat::Cleaning(args)) => experiment_cleaning(args),
        Command::Record(args) => record(args),
        Command::Learn(args) => learn(args),
        Command::Rl(args) => rl(args),
        Command::LearnEval(args) => learn_eval(args),
        Command::Plan(args) => plan(args),
        Command::Serve(args) => serve(args),
        Command::Connect(args) => connect(args),
        Command::Results { log } => {
            let (records, bad) =
                server::read_log(&log).with_context(|| format!("reading {}", log.display()))?;
            print!("{}", server::summarize(&records));
            if bad > 0 {
                println!("({bad} line(s) of the log could not be read)");
            }
            Ok(0)
        }
        Command::Bench(BenchArgs {
            what: BenchWhat::Frontend { corpus, repeat },
        }) => {
            let report = relplan::bench::frontend(&corpus, repeat.max(1))
                .with_context(|| format!("benchmarking the corpus at {}", corpus.display()))?;
            print!("{report}");
            Ok(0)
        }
        Command::Bench(BenchArgs {
            what:
                BenchWhat::Ppddl {
                    corpus,
                    repeat,
                    ground,
                },
        }) => {
            let report = relplan::bench::ppddl(&corpus, repeat, ground)
                .with_context(|| format!("benchmarking the corpus at {}", corpus.display()))?;
            print!("{report}");
            Ok(0)
        }
        Command::Bench(BenchArgs {
            what:
                BenchWhat::Learn {
                    domain,
                    instances,
                    per_action,
                    repeat,
                },
        }) => match relplan::bench::learn(&domain, &instances, per_action, repeat) {
            Ok(report) => {
                print!("{report}");
                Ok(0)
            }
            Err(e) => {
                eprintln!("error: {e}");
                Ok(EXIT_SIM_ERROR)
            }
        },
        Command::Bench(BenchArgs {
            what:
                BenchWhat::Prada {
                    domain,
                    instance,
                    samples,
                    dbn_samples,
                    horizon,
                    repeat,
                },
        }) => {
            match relplan::bench::prada(&domain, &instance, samples, dbn_samples, horizon, repeat) {
                Ok(report) => {
                    print!("{report}");
                    Ok(0)
                }
                Err(e) => {
                    eprintln!("error: {e}");
                    Ok(lint::EXIT_USAGE)
                }
            }
        }
        Command::Bench(BenchArgs {
            what: BenchWhat::Sim { shared, seconds },
        }) => {
            let report = relplan::bench::sim(&shared, seconds)
                .with_context(|| format!("benchmarking the simulator on {}", shared.display()))?;
            print!("{report}");
            Ok(0)
        }
        Command::Bench(BenchArgs {
            what:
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
                },
        }) => {
            let config = search.config()?;
            let b = relplan::bench::PlanBench {
                planner,
                config,
                instances,
                domains,
                rounds,
                seed,
                jobs,
            };
            let (report, rows) = relplan::bench::plan(&shared, &b)
                .with_context(|| format!("benchmarking planning on {}", shared.display()))?;
            if let Some(p) = json {
                write_output(Some(&p), &serde_json::to_string_pretty(&rows)?)?;
            }
            print!("{report}");
            Ok(0)
        }
        Command::Bench(BenchArgs {
            what:
                BenchWhat::Serve {
                    dir,
                    instance,
                    rounds,
                    sessions,
                },
        }) => {
            let (catalog, _) = server::Catalog::load(&dir)
                .with_context(|| format!("loading {}", dir.display()))?;
            let r = server::latency_bench(catalog, &instance, rounds, sessions)
                .context("running the server benchmark")?;
            println!(
                "server turn latency on {} ({} turns, noop client, loopback, planning excluded): p50 {:.0} µs, p99 {:.0} µs, max {:.0} µs; goal p99 < 1000 µs: {}",
                r.instance,
                r.turns,
                r.p50_us,
                r.p99_us,
                r.max_us,
                if r.p99_us < 1000.0 { "met" } else { "not met" }
            );
            println!(
                "{} concurrent sessions: {:.0} turns/s in all ({:.2} s)",
                r.sessions, r.concurrent_turns_per_second, r.concurrent_seconds
            );
            Ok(0)
        }
        Command::Bench(BenchArgs {
            what:
                BenchWhat::Ground {
                    corpus,
                    repeat,
                    only,
                },
        }) => {
            let report = relplan::bench::ground(&corpus, repeat.max(1), only.as_deref())
                .with_context(|| format!("benchmarking grounding on {}", corpus.display()))?;
            print!("{report}");
            Ok(0)
        }
    }
}

#[cfg(unix)]
fn restore_sigpipe() {
    // SAFETY: setting a signal's disposition to the default before any
    // other thread exists.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

#[cfg(not(unix))]
fn restore_sigpipe() {}

fn report_load_error(e: relplan::load::LoadError) -> i32 {
    eprintln!("{}", e.message);
    e.code
}

/// Writes a finished result: to a file through a temporary one and a
/// rename (a crash never leaves half a file), or to standard output.
fn generate(args: GenerateArgs) -> Result<i32> {
    use relplan::domains;
    if args.list {
        let mut out = String::new();
        for (d, size) in domains::GENERATORS {
            out.push_str(&format!("{d:<22} --size: {size}\n"));
        }
        out.push_str("variants: triangle-tireworld ippc|vmin; cranfield det|noisy|exp4-peg|exp4-separator|exp5|fasten; table-clearing ch4|ch5\n");
        write_output(None, &out)?;
        return Ok(0);
    }
    if let Some(dir) = &args.bundled {
        let files = domains::bundled();
        for f in &files {
            let path = dir.join(&f.path);
            if let Some(parent) = path.parent() {
                std::fs::create_dir_all(parent)
                    .with_context(|| format!("creating {}", parent.display()))?;
            }
            write_output(Some(&path), &f.text)?;
        }
        eprintln!("wrote {} files below {}", files.len(), dir.display());
        return Ok(0);
    }
    let domain = args.domain.as_deref().unwrap_or_default();
    let params = domains::Params {
        size: args.size,
        seed: args.seed,
        variant: args.variant.clone(),
    };
    let text = if args.domain_file {
        if domain != "triangle-tireworld" || args.to != Language::Ppddl {
            eprintln!("error: --domain-file is for triangle-tireworld --to ppddl (the other domain files are written by hand, in domains/)");
            return Ok(lint::EXIT_USAGE);
        }
        match domains::tireworld::Spec::from_params(&params) {
            Ok(s) => domains::tireworld::ppddl_domain(&s),
            Err(e) => {
                eprintln!("error: {e}");
                return Ok(lint::EXIT_USAGE);
            }
        }
    } else {
        let to = match args.to {
            Language::Rddl => "rddl",
            Language::Ppddl => "ppddl",
        };
        match domains::generate(domain, to, &params) {
            Ok(t) => t,
            Err(e) => {
                eprintln!("error: {e}");
                return Ok(lint::EXIT_USAGE);
            }
        }
    };
    write_output(args.output.as_deref(), &text)?;
    Ok(0)
}

fn write_output(path: Option<&std::path::Path>, text: &str) -> Result<()> {
    match path {
        Some(p) => {
            let tmp = p.with_extension("partial");
            std::fs::write(&tmp, text).with_context(|| format!("writing {}", tmp.display()))?;
            std::fs::rename(&tmp, p).with_context(|| format!("writing {}", p.display()))?;
        }
        None => {
            let mut out = std::io::stdout().lock();
            let _ = out.write_all(text.as_bytes());
            let _ = out.write_all(b"\n");
        }
    }
    Ok(())
}

fn simulate(args: SimulateArgs) -> Result<i32> {
    let Some(mut policy) = relplan::sim::policy::by_name(&args.policy) else {
        eprintln!(
            "error: unknown policy `{}`: use noop or random",
            args.policy
        );
        return Ok(lint::EXIT_USAGE);
    };
    let task = match relplan::load::load(&args.task.files, args.task.instance.as_deref()) {
        Ok(t) => t,
        Err(e) => return Ok(report_load_error(e)),
    };
    let stats = match relplan::sim::run::run(&task, policy.as_mut(), args.rounds, args.seed) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: simulation stopped: {e}");
            return Ok(EXIT_SIM_ERROR);
        }
    };
    if args.json {
        let v = serde_json::json!({
            "instance": stats.instance,
            "policy": stats.policy,
            "rounds": stats.rounds,
            "seed": stats.seed,
            "mean": stats.mean,
            "sd": stats.sd,
            "se": stats.se,
            "returns": stats.returns,
            "steps": stats.steps,
            "steps_per_second": stats.steps_per_second,
            // How the simulator indexed its tables, for comparing speeds.
            "table_index": relplan::sim::default_table_index(),
        });
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        for (i, r) in stats.returns.iter().enumerate() {
            println!("round {:>4}  {r:.4}", i + 1);
        }
        println!(
            "{}: {} policy, {} rounds, mean {:.4} ± {:.4} (sd {:.4}), {:.0} steps/s",
            stats.instance,
            stats.policy,
            stats.rounds,
            stats.mean,
            stats.se,
            stats.sd,
            stats.steps_per_second
        );
    }
    Ok(0)
}

/// Standard input a line at a time through the process-wide buffer, so
/// that the teachers of a run's tasks (`--change-at`) share it: a
/// `BufReader` each would read ahead and keep lines from the next.
#[derive(Default)]
struct SharedStdin {
    line: Vec<u8>,
    pos: usize,
}

impl std::io::Read for SharedStdin {
    fn read(&mut self, out: &mut [u8]) -> std::io::Result<usize> {
        use std::io::BufRead;
        let n = {
            let b = self.fill_buf()?;
            let n = b.len().min(out.len());
            out[..n].copy_from_slice(&b[..n]);
            n
        };
        self.consume(n);
        Ok(n)
    }
}

impl std::io::BufRead for SharedStdin {
    fn fill_buf(&mut self) -> std::io::Result<&[u8]> {
        if self.pos >= self.line.len() {
            let mut s = String::new();
            std::io::stdin().read_line(&mut s)?;
            self.line = s.into_bytes();
            self.pos = 0;
        }
        Ok(&self.line[self.pos..])
    }

    fn consume(&mut self, n: usize) {
        self.pos += n;
    }
}

fn rl(args: RlArgs) -> Result<i32> {
    let Some(algo) = relplan::rl::Algo::parse(&args.algo) else {
        eprintln!(
            "error: unknown algorithm `{}` (expected: {})",
            args.algo,
            relplan::rl::Algo::NAMES
        );
        return Ok(lint::EXIT_USAGE);
    };
    let mut vmin_at = Vec::new();
    for x in &args.vmin_at {
        let parsed = x.split_once(':').and_then(|(e, v)| {
            Some((
                e.trim().parse::<usize>().ok()?,
                v.trim().parse::<f64>().ok()?,
            ))
        });
        match parsed {
            Some((e, v)) if e >= 1 && v.is_finite() => vmin_at.push((e, v)),
            _ => {
                eprintln!("error: --vmin-at takes EPISODE:VALUE pairs such as 21:2.2, not `{x}`");
                return Ok(lint::EXIT_USAGE);
            }
        }
    }
    vmin_at.sort_by_key(|p| p.0);
    let Some(planner) = relplan::rl::Planner::parse(&args.planner) else {
        eprintln!(
            "error: unknown planner `{}` (expected: auto, prada, vi or uct)",
            args.planner
        );
        return Ok(lint::EXIT_USAGE);
    };
    let human = match args.teacher.as_str() {
        "auto" => false,
        "human" => true,
        other => {
            eprintln!("error: unknown teacher `{other}` (expected: auto or human)");
            return Ok(lint::EXIT_USAGE);
        }
    };
    let problem = match &args.problem {
        Some(p) => p.clone(),
        None => match relplan::load::instance_names(&args.domain) {
            Ok(names) if !names.is_empty() => names[0].clone(),
            Ok(_) => {
                eprintln!("error: the domain has no instance");
                return Ok(lint::EXIT_USAGE);
            }
            Err(e) => return Ok(report_load_error(e)),
        },
    };
    let task = match relplan::load::load(&args.domain, Some(&problem)) {
        Ok(t) => t,
        Err(e) => return Ok(report_load_error(e)),
    };
    let mut changes: Vec<(usize, relplan::ground::GroundTask)> = Vec::new();
    for x in &args.change_at {
        let parsed = x
            .split_once(':')
            .and_then(|(e, p)| Some((e.trim().parse::<usize>().ok()?, p.trim())));
        match parsed {
            Some((e, p)) if e >= 2 && e <= args.episodes && !p.is_empty() => {
                if changes.iter().any(|c| c.0 == e) {
                    eprintln!("error: --change-at names episode {e} twice");
                    return Ok(lint::EXIT_USAGE);
                }
                match relplan::load::load(&args.domain, Some(p)) {
                    Ok(t) => changes.push((e, t)),
                    Err(e) => return Ok(report_load_error(e)),
                }
            }
            _ => {
                eprintln!(
                    "error: --change-at takes EPISODE:PROBLEM pairs with 2 <= EPISODE <= --episodes ({}), such as 6:cranfield_fasten, not `{x}`",
                    args.episodes
                );
                return Ok(lint::EXIT_USAGE);
            }
        }
    }
    if !(args.constant_cost.is_finite() && args.constant_cost >= 0.0) {
        eprintln!(
            "error: --constant-cost must be a number of at least 0 (got {}); 1 is Pasula's own score",
            args.constant_cost
        );
        return Ok(lint::EXIT_USAGE);
    }
    changes.sort_by_key(|c| c.0);
    let tasks: Vec<(usize, &relplan::ground::GroundTask)> = std::iter::once((1, &task))
        .chain(changes.iter().map(|(e, t)| (*e, t)))
        .collect();
    let learner = match args.learner.as_str() {
        "pasula" => relplan::rl::Learner::Pasula,
        "thesis" | "lfit" => {
            let alpha = args
                .alpha
                .unwrap_or(relplan::learn::lfit::Params::default().alpha);
            match relplan::rl::thesis::Setup::from_files(&args.domain, alpha) {
                Ok(s) => relplan::rl::Learner::Thesis(std::sync::Arc::new(s)),
                Err(e) => {
                    eprintln!("{e}");
                    return Ok(lint::EXIT_ERRORS);
                }
            }
        }
        other => {
            eprintln!("error: unknown learner `{other}` (expected: pasula or thesis)");
            return Ok(lint::EXIT_USAGE);
        }
    };
    let cfg = relplan::rl::Config {
        algo,
        learner,
        episodes: args.episodes,
        zeta: args.zeta,
        vi_states: args.vi_states,
        constants: !args.no_constants,
        constant_cost: args.constant_cost,
        per_object: args.per_object,
        max_actions: args.max_actions,
        dead_end_tries: args.dead_end_tries,
        give_up: args.give_up,
        samples: args.samples,
        horizon: args.horizon,
        seed: args.seed,
        vmin: args.vmin,
        vmin_at,
        rmax: args.rmax,
        excuses: !args.no_excuses,
        dead_ends: args.dead_ends,
        subgoals: !args.no_subgoals,
        alpha: args.alpha.unwrap_or(0.5),
        planner,
        ..Default::default()
    };
    let bar = if human {
        indicatif::ProgressBar::hidden()
    } else {
        indicatif::ProgressBar::new(args.runs as u64)
    };
    bar.set_style(
        indicatif::ProgressStyle::with_template("{msg} [{bar:30}] {pos}/{len} runs, {elapsed}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar.set_message(format!("{} on {}", algo.name(), task.instance));
    let tick = || bar.inc(1);
    let jobs = args
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let means = if human {
        // One run at a time, all on this terminal.
        relplan::rl::experiment_with(&tasks, &cfg, args.runs, 1, &args.output, &tick, &|t| {
            let t =
                relplan::rl::TerminalTeacher::new(t, SharedStdin::default(), std::io::stdout())?;
            Ok(Box::new(t))
        })
    } else {
        relplan::rl::experiment_with(&tasks, &cfg, args.runs, jobs, &args.output, &tick, &|t| {
            Ok(Box::new(relplan::rl::AutoTeacher::new(t)?))
        })
    };
    bar.finish_and_clear();
    let means = match means {
        Ok(m) => m,
        Err(e) => {
            eprintln!("error: {e}");
            return Ok(EXIT_SIM_ERROR);
        }
    };
    println!(
        "{} on {}, {} runs (means per episode)",
        algo.name(),
        task.instance,
        args.runs
    );
    println!(
        "{:>8} {:>8} {:>12} {:>15} {:>9} {:>8}",
        "episode", "actions", "exploratory", "demonstrations", "reward", "success"
    );
    for m in &means {
        println!(
            "{:>8} {:>8.1} {:>12.2} {:>15.2} {:>9.2} {:>7.0}%",
            m.episode,
            m.actions,
            m.exploratory,
            m.demonstrations,
            m.reward,
            100.0 * m.success
        );
    }
    println!(
        "wrote {}/config.json, episodes.csv, summary.csv, guidance.csv, rl.svg and each run's experiences and rules",
        args.output.display()
    );
    Ok(0)
}

fn learn_eval(args: LearnEvalArgs) -> Result<i32> {
    let task = match relplan::load::load(&args.domain, args.instance.as_deref()) {
        Ok(t) => t,
        Err(e) => return Ok(report_load_error(e)),
    };
    let cfg = relplan::learn::eval::CurveConfig {
        learners: args.learner,
        lfit: args.lfit.params(Some(args.lfit_alpha)),
        domain: args.domain.clone(),
        sizes: args.sizes,
        runs: args.runs,
        test: args.test,
        seed: args.seed,
        alpha: args.alpha,
        jobs: args
            .jobs
            .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get())),
        out: args.output.clone(),
    };
    let bar = indicatif::ProgressBar::new((cfg.learners.len() * cfg.sizes.len() * cfg.runs) as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "learning curve [{bar:30}] {pos}/{len} runs, {elapsed}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let tick = || bar.inc(1);
    let points = relplan::learn::eval::learning_curve(&task, &cfg, &tick);
    bar.finish_and_clear();
    let points = match points {
        Ok(p) => p,
        Err(e) => {
            eprintln!("error: {e}");
            return Ok(lint::EXIT_USAGE);
        }
    };
    println!(
        "{}: distance of the learned model on {} fresh experiences",
        task.instance, cfg.test
    );
    println!(
        "{:>8} {:>8} {:>5} {:>10} {:>8} {:>9}",
        "learner", "size", "runs", "distance", "se", "s/run"
    );
    for p in &points {
        println!(
            "{:>8} {:>8} {:>5} {:>10.4} {:>8.4} {:>9.2}",
            p.learner, p.size, p.runs, p.mean, p.se, p.seconds
        );
    }
    println!(
        "wrote {}/curve.csv, summary.csv and curve.svg",
        args.output.display()
    );
    Ok(0)
}

fn learn_lfit(args: LearnArgs) -> Result<i32> {
    use relplan::learn::{experience, lfit, operators};
    if args.skeleton.is_empty() {
        eprintln!(
            "error: --learner lfit writes an RDDL domain and needs one to write it into\n  help: add --skeleton DOMAIN.rddl (its types, fluents and reward are kept; its cpfs are not read)"
        );
        return Ok(lint::EXIT_USAGE);
    }
    let skel = match operators::Skeleton::from_paths(&args.skeleton) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("{e}");
            return Ok(lint::EXIT_ERRORS);
        }
    };
    let exps = match experience::read(&args.experiences) {
        Ok(x) => x,
        Err(e) => {
            eprintln!("{e}");
            return Ok(lint::EXIT_ERRORS);
        }
    };
    let params = args.lfit.params(args.alpha);
    let bar = indicatif::ProgressBar::new(0);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "selecting operators [{bar:30}] {pos}/{len} heads, {elapsed}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let start = std::time::Instant::now();
    let learned = lfit::learn(&exps, &skel, &params, &mut |done, total| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
    });
    bar.finish_and_clear();
    let (learned, ground) = match learned {
        Ok(l) => l,
        Err(e) => {
            eprintln!("error: {e}");
            return Ok(lint::EXIT_USAGE);
        }
    };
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
    let text = match operators::to_rddl(&skel, &ground, &learned.operators, &header) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("{e}");
            return Ok(EXIT_SIM_ERROR);
        }
    };
    write_output(Some(&args.output), &text)?;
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
    if let Some(dir) = &args.eval {
        let truth = match relplan::load::load(std::slice::from_ref(dir), args.instance.as_deref()) {
            Ok(t) => t,
            Err(e) => return Ok(report_load_error(e)),
        };
        let fresh = match experience::record_random(&truth, args.eval_steps, 0xE7A1, &mut || {}) {
            Ok(x) => x,
            Err(e) => {
                eprintln!("error: {e}");
                return Ok(EXIT_SIM_ERROR);
            }
        };
        match relplan::learn::learned_distance(std::slice::from_ref(dir), &text, &truth, &fresh) {
            Ok(d) => println!(
                "average variational distance to {} on {} fresh experiences: {d:.4}",
                truth.instance,
                fresh.len()
            ),
            Err(e) => {
                eprintln!("error: {e}");
                return Ok(EXIT_SIM_ERROR);
            }
        }
    }
    Ok(0)
}

fn learn(args: LearnArgs) -> Result<i32> {
    use relplan::learn::{experience, pasula};
    if args.learner == "lfit" {
        if args.per_object {
            eprintln!("error: --per-object is for the pasula learner (lfit's operators name their objects)");
            return Ok(lint::EXIT_USAGE);
        }
        return learn_lfit(args);
    }
    if args.learner != "pasula" {
        eprintln!(
            "error: unknown learner `{}` (expected: pasula or lfit)",
            args.learner
        );
        return Ok(lint::EXIT_USAGE);
    }
    if args.per_object
        && args
            .output
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("rddl"))
    {
        eprintln!(
            "error: per-object rules are not written as RDDL yet\n  help: write them as rules (.rules) or as PPDDL (.pddl), whose `forall` says what they mean"
        );
        return Ok(lint::EXIT_USAGE);
    }
    let exps = match experience::read(&args.experiences) {
        Ok(x) => x,
        Err(e) => {
            eprintln!("{e}");
            return Ok(lint::EXIT_ERRORS);
        }
    };
    let bar = indicatif::ProgressBar::new_spinner();
    bar.set_style(
        indicatif::ProgressStyle::with_template("learning {spinner} {msg} {elapsed}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_spinner()),
    );
    let params = pasula::Params {
        alpha: args.alpha.unwrap_or(0.5),
        per_object: args.per_object,
        ..pasula::Params::default()
    };
    let start = std::time::Instant::now();
    let learned = pasula::learn(&exps, &params, &mut |k, s| {
        bar.set_message(format!("{k} changes, score {s:.2}"));
        bar.tick();
    });
    bar.finish_and_clear();
    let learned = match learned {
        Ok(l) => l,
        Err(e) => {
            eprintln!("error: {e}");
            return Ok(lint::EXIT_USAGE);
        }
    };
    let text = relplan::ndr::print(&learned.rules);
    // What is written must read back as it was learned.
    let mut diags = relplan::diag::Diagnostics::new();
    let back = relplan::ndr::parse_file(relplan::source::FileId(0), &text, &mut diags);
    relplan::ndr::check::check(&back, &mut diags);
    if diags.has_errors() || relplan::ndr::shape(&back) != relplan::ndr::shape(&learned.rules) {
        eprintln!(
            "internal error: the learned rules do not read back as written; please report it"
        );
        return Ok(EXIT_SIM_ERROR);
    }
    // The file's extension chooses the format: PPDDL for .pddl/.ppddl, RDDL
    // on the skeleton for .rddl, libPRADA's rules otherwise.
    let ext = args
        .output
        .extension()
        .map(|e| e.to_string_lossy().to_lowercase())
        .unwrap_or_default();
    let text = if ext == "pddl" || ext == "ppddl" {
        let stem = args
            .output
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "learned".into());
        let pddl = match relplan::ndr::to_ppddl::to_ppddl(&learned.rules, &stem) {
            Ok(t) => t,
            Err(e) => {
                eprintln!("error: cannot write the rules as PPDDL: {e}");
                return Ok(lint::EXIT_ERRORS);
            }
        };
        let report = lint::check_texts(
            &[("learned.pddl", &pddl)],
            &relplan::model::CheckOptions { warnings: false },
        );
        if report.diags.has_errors() {
            eprintln!("internal error: the learned rules as PPDDL do not check; please report it");
            return Ok(EXIT_SIM_ERROR);
        }
        pddl
    } else if ext == "rddl" {
        if args.skeleton.is_empty() {
            eprintln!(
                "error: writing the rules as RDDL needs the domain to write them into\n  help: add --skeleton DOMAIN.rddl (its types, fluents and reward are kept; its cpfs are not read)"
            );
            return Ok(lint::EXIT_USAGE);
        }
        let skel = match relplan::learn::operators::Skeleton::from_paths(&args.skeleton) {
            Ok(s) => s,
            Err(e) => {
                eprintln!("{e}");
                return Ok(lint::EXIT_ERRORS);
            }
        };
        let header = format!(
            "NDR rules learned by `relplan learn --learner pasula` from {} experiences ({}),\nwritten as RDDL (one outcome draw per rule).",
            exps.len(),
            args.experiences.display()
        );
        match relplan::learn::operators::rules_to_rddl(&skel, &learned.rules, &header) {
            Ok(t) => t,
            Err(e) => {
                eprintln!("error: {e}");
                return Ok(EXIT_SIM_ERROR);
            }
        }
    } else {
        text
    };
    write_output(Some(&args.output), &text)?;
    println!(
        "learned {} rules from {} experiences in {:.2} s ({} changes, score {:.3}); wrote {}",
        learned.rules.rules.len(),
        exps.len(),
        start.elapsed().as_secs_f64(),
        learned.steps,
        learned.score,
        args.output.display()
    );
    if let Some(dir) = &args.eval {
        let task = match relplan::load::load(std::slice::from_ref(dir), args.instance.as_deref()) {
            Ok(t) => t,
            Err(e) => return Ok(report_load_error(e)),
        };
        let fresh = match experience::record_random(&task, args.eval_steps, 0xE7A1, &mut || {}) {
            Ok(x) => x,
            Err(e) => {
                eprintln!("error: {e}");
                return Ok(EXIT_SIM_ERROR);
            }
        };
        match relplan::learn::rules_distance(&task, &learned.rules, &fresh) {
            Ok(d) => println!(
                "average variational distance to {} on {} fresh experiences: {d:.4}",
                task.instance,
                fresh.len()
            ),
            Err(e) => {
                eprintln!("error: {e}");
                return Ok(EXIT_SIM_ERROR);
            }
        }
    }
    Ok(0)
}

fn record(args: RecordArgs) -> Result<i32> {
    let task = match relplan::load::load(&args.task.files, args.task.instance.as_deref()) {
        Ok(t) => t,
        Err(e) => return Ok(report_load_error(e)),
    };
    let bar = indicatif::ProgressBar::new(args.steps as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "recording [{bar:30}] {pos}/{len} experiences, {elapsed}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let mut tick = || bar.inc(1);
    use relplan::learn::experience;
    let exps = if args.random_experiences {
        experience::record_random(&task, args.steps, args.seed, &mut tick)
    } else {
        let config = match args.search.config() {
            Ok(c) => c,
            Err(e) => {
                eprintln!("error: {e}");
                return Ok(lint::EXIT_USAGE);
            }
        };
        let mut policy = match relplan::plan::by_name(&args.policy, &task, &config) {
            Ok(p) => p,
            Err(e) => {
                eprintln!("error: {e}");
                return Ok(EXIT_PLANNER);
            }
        };
        experience::record_policy(&task, policy.as_mut(), args.steps, args.seed, &mut tick)
    };
    bar.finish_and_clear();
    let exps = match exps {
        Ok(x) => x,
        Err(e) => {
            eprintln!("error: {e}");
            return Ok(EXIT_SIM_ERROR);
        }
    };
    if let Err(e) = experience::write(&args.output, &exps) {
        eprintln!("error: {e}");
        return Ok(lint::EXIT_USAGE);
    }
    let changed = exps.iter().filter(|e| e.state != e.next).count();
    println!(
        "wrote {} experiences of {} to {} ({changed} change the state)",
        exps.len(),
        task.instance,
        args.output.display()
    );
    Ok(0)
}

fn experiment_cleaning(args: CleaningArgs) -> Result<i32> {
    if args.replan.contains(&0) {
        eprintln!("error: --replan intervals are 1 or more actions");
        return Ok(lint::EXIT_USAGE);
    }
    let cfg = relplan::experiment::CleaningConfig {
        domain: args.domain,
        sizes: args.sizes,
        runs: args.runs,
        samples: args.samples,
        replan: args.replan,
        baselines: !args.no_baselines,
        layout_seed: args.layout_seed,
        seed: args.seed,
        max_actions: args.max_actions,
        jobs: args
            .jobs
            .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get())),
        out: args.output.clone(),
    };
    let sums = match relplan::experiment::cleaning(&cfg) {
        Ok(s) => s,
        Err(relplan::experiment::ExperimentError::Input(m)) => {
            eprintln!("error: {m}");
            return Ok(lint::EXIT_USAGE);
        }
        Err(e) => {
            eprintln!("error: {e}");
            return Ok(EXIT_SIM_ERROR);
        }
    };
    println!(
        "{:>6}  {:<10} {:>5} {:>10} {:>8} {:>8} {:>8}",
        "areas", "strategy", "runs", "actions", "se", "cleaned", "groups"
    );
    for s in &sums {
        println!(
            "{:>6}  {:<10} {:>5} {:>10.2} {:>8.2} {:>7.0}% {:>8.2}",
            s.areas,
            s.strategy,
            s.runs,
            s.mean_actions,
            s.se,
            100.0 * s.cleaned,
            s.mean_groups
        );
    }
    println!(
        "wrote {}/runs.csv, summary.csv, summary.json and cleaning.svg",
        args.output.display()
    );
    Ok(0)
}

fn plan(args: PlanArgs) -> Result<i32> {
    let config = match args.search.config() {
        Ok(c) => c,
        Err(e) => {
            eprintln!("error: {e}");
            return Ok(lint::EXIT_USAGE);
        }
    };
    if !relplan::plan::PLANNERS.contains(&args.planner.as_str()) {
        eprintln!(
            "error: {}",
            relplan::plan::PlanError::UnknownPlanner(args.planner.clone())
        );
        return Ok(lint::EXIT_USAGE);
    }
    let task = match relplan::load::load(&args.task.files, args.task.instance.as_deref()) {
        Ok(t) => t,
        Err(e) => return Ok(report_load_error(e)),
    };
    let mut policy = match relplan::plan::by_name(&args.planner, &task, &config) {
        Ok(p) => p,
        Err(e) => {
            eprintln!("error: {e}");
            return Ok(EXIT_PLANNER);
        }
    };
    let mut regret = if args.regret {
        match relplan::plan::ValueIteration::solve(&task, &relplan::plan::vi::Limits::default()) {
            Ok(vi) => Some(relplan::plan::vi::Regret::new(&task, vi)),
            Err(e) => {
                eprintln!("error: --regret needs the exact optimum: {e}");
                return Ok(EXIT_PLANNER);
            }
        }
    } else {
        None
    };
    let bar = indicatif::ProgressBar::new(args.rounds as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{msg} [{bar:30}] {pos}/{len} rounds, {elapsed}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar.set_message(format!("{} on {}", args.planner, task.instance));
    let mut trace = match &args.trace {
        Some(path) => Some(std::io::BufWriter::new(
            std::fs::File::create(path)
                .with_context(|| format!("creating the trace {}", path.display()))?,
        )),
        None => None,
    };
    let mut trace_error: Option<std::io::Error> = None;
    let mut on_step = |step: &relplan::sim::run::Step| {
        if let (Some(w), None) = (trace.as_mut(), trace_error.as_ref()) {
            let line = trace_line(&task, step);
            if let Err(e) = writeln!(w, "{line}") {
                trace_error = Some(e);
            }
        }
        if let Some(r) = regret.as_mut() {
            r.record(step);
        }
    };
    let run = relplan::sim::run::run_traced(
        &task,
        policy.as_mut(),
        args.rounds,
        args.seed,
        &mut |_, _| bar.inc(1),
        if args.trace.is_some() || args.regret {
            Some(&mut on_step)
        } else {
            None
        },
    );
    bar.finish_and_clear();
    let regret = regret.as_ref().map(|r| r.to_json());
    if let (Some(path), Some(w)) = (&args.trace, trace.as_mut()) {
        if let Some(e) = trace_error.take().or_else(|| w.flush().err()) {
            return Err(e).with_context(|| format!("writing the trace {}", path.display()));
        }
    }
    let stats = match run {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: simulation stopped: {e}");
            return Ok(EXIT_SIM_ERROR);
        }
    };
    let search = policy.search_report();
    if args.json {
        let v = serde_json::json!({
            "instance": stats.instance,
            "planner": args.planner,
            "policy": stats.policy,
            "rounds": stats.rounds,
            "seed": stats.seed,
            "mean": stats.mean,
            "sd": stats.sd,
            "se": stats.se,
            "returns": stats.returns,
            "steps": stats.steps,
            "seconds": stats.seconds,
            "search": search,
            "table_index": relplan::sim::default_table_index(),
        });
        let mut v = v;
        if let Some(r) = &regret {
            v["regret"] = r.clone();
        }
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        for (i, r) in stats.returns.iter().enumerate() {
            println!("round {:>4}  {r:.4}", i + 1);
        }
        println!(
            "{}: {} planner, {} rounds, mean {:.4} ± {:.4} (sd {:.4}), {:.1} s",
            stats.instance,
            args.planner,
            stats.rounds,
            stats.mean,
            stats.se,
            stats.sd,
            stats.seconds
        );
        if let Some(r) = &regret {
            println!(
                "regret against the optimum {:.4}: {:.4} ± {:.4} per round{}",
                r["optimum"].as_f64().unwrap_or(0.0),
                r["mean"].as_f64().unwrap_or(0.0),
                r["se"].as_f64().unwrap_or(0.0),
                match r["steps_not_valued"].as_u64().unwrap_or(0) {
                    0 => String::new(),
                    k => format!(" ({k} steps in states value iteration did not reach)"),
                }
            );
        }
        if let Some(s) = search {
            if let Some(x) = s.get("sim_steps_per_second").and_then(|v| v.as_f64()) {
                println!(
                    "search: {:.0} trials per decision, {:.0} simulated steps/s",
                    s["trials_per_decision"].as_f64().unwrap_or(0.0),
                    x
                );
            }
            if let Some(notes) = s.get("notes").and_then(|v| v.as_array()) {
                for n in notes {
                    println!("note: {}", n.as_str().unwrap_or_default());
                }
            }
        }
    }
    Ok(0)
}

/// One step of `relplan plan --trace` as a JSON object.
fn trace_line(
    task: &relplan::ground::GroundTask,
    step: &relplan::sim::run::Step,
) -> serde_json::Value {
    let actions: Vec<serde_json::Value> = task
        .actions
        .iter()
        .zip(step.actions)
        .filter(|(a, v)| **v != a.default)
        .map(|(a, v)| match a.range {
            relplan::ground::Range::Bool => serde_json::json!(a.name),
            _ => serde_json::json!({ "action": a.name, "value": v }),
        })
        .collect();
    let changed: Vec<serde_json::Value> = task
        .state
        .iter()
        .zip(step.state.iter().zip(step.next))
        .filter(|(_, (a, b))| a != b)
        .map(|(f, (a, b))| serde_json::json!({ "fluent": f.name, "from": a, "to": b }))
        .collect();
    serde_json::json!({
        "round": step.round + 1,
        "step": step.step + 1,
        "actions": actions,
        "reward": step.reward,
        "changed": changed,
        "decision": step.policy.last_decision(),
    })
}

fn serve(args: ServeArgs) -> Result<i32> {
    let (mut catalog, problems) = server::Catalog::load(&args.dir)
        .with_context(|| format!("loading {}", args.dir.display()))?;
    for p in &problems {
        eprintln!("warning: {p}");
    }
    if let Some(only) = &args.regret {
        for (name, solved) in catalog.solve_optima(only, &relplan::plan::vi::Limits::default()) {
            match solved {
                Ok(()) => tracing::info!("{name}: solved; its rounds' regret is logged"),
                Err(e) => eprintln!("warning: {name}: no regret logged: {e}"),
            }
        }
    }
    if catalog.instances.is_empty() {
        eprintln!("error: no instance to serve under {}", args.dir.display());
        return Ok(lint::EXIT_USAGE);
    }
    if !(args.message_timeout > 0.0) || !args.message_timeout.is_finite() {
        anyhow::bail!("--message-timeout must be a positive number of seconds");
    }
    let cfg = server::Config {
        bind: args.bind,
        port: args.port,
        rounds: args.rounds,
        seed: args.seed,
        time_limit_ms: args.time_limit_ms,
        log: args.log.clone(),
        max_connections: args.max_connections.max(1),
        message_timeout: std::time::Duration::from_secs_f64(args.message_timeout),
        max_message: args.max_message,
        strict: args.strict,
        ..server::Config::default()
    };
    let count = catalog.instances.len();
    let rt = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .context("starting the runtime")?;
    rt.block_on(async move {
        let running = server::start(cfg, catalog)
            .await
            .with_context(|| format!("binding {}:{}", args.bind, args.port))?;
        // The handler is in place before the line that tells a supervisor
        // the server is up (`ctrl_c()` would register it only when first
        // polled, after the line).
        #[cfg(unix)]
        let mut interrupt =
            tokio::signal::unix::signal(tokio::signal::unix::SignalKind::interrupt())
                .context("listening for Ctrl-C")?;
        eprintln!(
            "serving {} instance(s) on {} ({} rounds per session); Ctrl-C stops",
            count, running.addr, args.rounds
        );
        #[cfg(unix)]
        interrupt.recv().await;
        #[cfg(not(unix))]
        let _ = tokio::signal::ctrl_c().await;
        let _ = writeln!(
            std::io::stderr(),
            "shutting down: waiting up to 5 s for running sessions"
        );
        running.shutdown(std::time::Duration::from_secs(5)).await;
        anyhow::Ok(())
    })?;
    Ok(0)
}

fn connect(args: ConnectArgs) -> Result<i32> {
    let search = match args.search.config() {
        Ok(c) => c,
        Err(e) => {
            eprintln!("error: {e}");
            return Ok(lint::EXIT_USAGE);
        }
    };
    let files = match &args.files {
        Some(f) => Some(relplan::load::files(f).map_err(|e| anyhow::anyhow!(e.message))?),
        None => None,
    };
    let cfg = client::Config {
        host: args.host.clone(),
        port: args.port,
        instance: args.instance.clone(),
        client_name: args.client_name.clone(),
        planner: args.planner.clone(),
        search,
        files,
        seed: args.seed,
        ..client::Config::default()
    };
    let result = client::play(&cfg, &mut |round, reward| {
        if !args.json {
            println!("round {:>4}  {reward:.4}", round + 1);
        }
    });
    match result {
        Ok(r) => {
            if args.json {
                println!("{}", serde_json::to_string_pretty(&r)?);
            } else {
                let (mean, _, se) = relplan::sim::run::summary(&r.round_rewards);
                println!(
                    "{}: {} planner, session {}, {} rounds, total {:.4}, mean {mean:.4} ± {se:.4}, {} ms left",
                    r.instance, args.planner, r.session_id, r.rounds_used, r.total_reward, r.time_left_ms
                );
            }
            Ok(0)
        }
        Err(e) => {
            eprintln!("error: {e}");
            Ok(EXIT_SESSION)
        }
    }
}

/// The session could not be played (connection, server error, bad task).
const EXIT_SESSION: i32 = 12;

/// The planner cannot run on this task (unsupported feature, too large).
const EXIT_PLANNER: i32 = 11;

/// A run stopped by the simulator itself (a violated constraint, a bad
/// distribution parameter): see docs/exit-codes.md.
const EXIT_SIM_ERROR: i32 = 10;

fn fmt(args: FmtArgs) -> Result<i32> {
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    let mut status = 0;
    for f in &args.files {
        let mut sources = relplan::source::SourceMap::new();
        let id = sources
            .load(f)
            .with_context(|| format!("reading {}", f.display()))?;
        match relplan::syntax::format_source(&sources, id) {
            Err(diags) => {
                for d in &diags.items {
                    eprintln!("{}", relplan::diag::render(d, &sources, false));
                }
                eprintln!("{}: not formatted: it has syntax errors", f.display());
                status = lint::EXIT_ERRORS;
            }
            Ok(text) => {
                if args.check {
                    if text != sources.get(id).text {
                        println!("{}: not in canonical form", f.display());
                        status = status.max(1);
                    }
                } else if out.write_all(text.as_bytes()).is_err() {
                    return Ok(status);
                }
            }
        }
    }
    Ok(status)
}
