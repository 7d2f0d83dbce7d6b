//! Argument groups that several commands share.

use crate::error::CliError;
use std::path::PathBuf;

/// The task to load: RDDL files (a directory stands for the `.rddl` files
/// below it), all read as one set, and the instance to use.
#[derive(clap::Args, Debug)]
pub struct TaskArgs {
    /// RDDL files or directories: domain, non-fluents and instance.
    #[arg(required = true, value_name = "FILES")]
    pub files: Vec<PathBuf>,
    /// The instance, when the files have more than one.
    #[arg(long)]
    pub instance: Option<String>,
}

/// Budgets and components of the search planners.
#[derive(clap::Args, Debug, Clone)]
pub struct SearchArgs {
    /// Search time per decision in seconds (0: no time limit; then give --iterations).
    #[arg(long, default_value_t = 0.5)]
    pub time_per_decision: f64,
    /// Trials per decision. With --time-per-decision 0 the search is deterministic for a seed.
    #[arg(long)]
    pub iterations: Option<u64>,
    /// Backup function: pb (partial Bellman) or mc (Monte-Carlo).
    #[arg(long)]
    pub backup: Option<relplan_plan::Backup>,
    /// Initialization of new nodes: ids, random-walk or none.
    #[arg(long)]
    pub init: Option<relplan_plan::Initializer>,
    /// Recommendation: best-value or most-visited.
    #[arg(long)]
    pub recommend: Option<relplan_plan::Recommendation>,
    /// UCB1 exploration constant (times the magnitude of the node's value).
    #[arg(long)]
    pub exploration: Option<f64>,
    /// Choose a node's least visited action when the most visited one has
    /// more than this many times its visits (default 20; 0: never).
    #[arg(long)]
    pub max_visit_ratio: Option<u32>,
    /// Memory bound of the search tree, in MiB.
    #[arg(long, default_value_t = 2048)]
    pub memory_mb: usize,
    /// Simulated steps one IDS initialization may spend.
    #[arg(long)]
    pub ids_budget: Option<u64>,
    /// What IDS assumes beyond the depth it searched: average (the searched
    /// path's mean reward goes on, as PROST scales it; the default) or
    /// persist (the last step's reward goes on).
    #[arg(long)]
    pub ids_leaf: Option<relplan_plan::IdsLeaf>,
    /// Keep IDS's values per state for the whole run, whatever the steps to
    /// go, scaled to the steps left (PROST's reward cache): true (the
    /// default) or false.
    #[arg(long)]
    pub ids_cache: Option<bool>,
    /// The factor on IDS's values when they initialize a node (PROST's
    /// heuristic weight; default 1).
    #[arg(long)]
    pub heuristic_weight: Option<f64>,
    /// PRADA: plan with these NDR rules (libPRADA's format) instead of the task's DBN.
    #[arg(long, value_name = "FILE")]
    pub rules: Option<PathBuf>,
    /// PRADA: action sequences sampled per plan.
    #[arg(long, default_value_t = 10_000)]
    pub samples: usize,
    /// PRADA: plan length (default 10; never more than the steps left).
    #[arg(long)]
    pub horizon: Option<usize>,
    /// PRADA: actions of a plan executed before replanning.
    #[arg(long, default_value_t = 1)]
    pub replan_every: usize,
    /// PRADA: discount of the plan value.
    #[arg(long, default_value_t = 0.95)]
    pub gamma: f64,
    /// PRADA: how much a plan must beat doing nothing by.
    #[arg(long, default_value_t = 1e-3)]
    pub threshold: f64,
    /// PRADA: plan for this goal (NDR literals, e.g. "-dirty(area1) -dirty(area2)")
    /// instead of the task's reward.
    #[arg(long, value_name = "LITERALS")]
    pub goal: Option<String>,
}

impl SearchArgs {
    /// The planners' configuration these arguments give.
    pub fn config(&self) -> Result<relplan_plan::Config, CliError> {
        let mut c = relplan_plan::Config::default();
        if !(self.time_per_decision >= 0.0) || !self.time_per_decision.is_finite() {
            return Err(CliError::usage(
                "--time-per-decision must be a number of seconds, 0 or more",
            ));
        }
        c.time_per_decision = (self.time_per_decision > 0.0)
            .then(|| std::time::Duration::from_secs_f64(self.time_per_decision));
        c.iterations = self.iterations;
        if c.time_per_decision.is_none() && c.iterations.is_none() {
            return Err(CliError::usage(
                "with --time-per-decision 0, give --iterations",
            ));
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
                return Err(CliError::usage(
                    "--heuristic-weight must be a finite number",
                ));
            }
            c.heuristic_weight = w;
        }
        if let Some(b) = self.ids_budget {
            c.ids_budget = b;
        }
        if !(0.0..=1.0).contains(&self.gamma) {
            return Err(CliError::usage("--gamma must be between 0 and 1"));
        }
        c.prada.samples = self.samples;
        c.prada.horizon = self.horizon;
        c.prada.replan_every = self.replan_every.max(1);
        c.prada.discount = self.gamma;
        c.prada.threshold = self.threshold;
        if let Some(g) = &self.goal {
            c.prada.goal = Some(
                relplan_plan::prada::parse_goal(g)
                    .map_err(|e| CliError::usage(format!("--goal: {e}")))?,
            );
        }
        if let Some(path) = &self.rules {
            c.prada.rules = Some(std::sync::Arc::new(
                relplan_front::ndr::read_checked(path)
                    .map_err(|e| CliError::Rendered(e.to_string()))?,
            ));
            c.prada.rules_path = Some(path.display().to_string());
        }
        Ok(c)
    }
}

/// The thesis learner's parameters.
#[derive(clap::Args, Debug, Clone)]
pub struct LfitArgs {
    /// At most this many variables per operator (ω).
    #[arg(long, default_value_t = 3)]
    pub omega: usize,
    /// The confidence term's ε.
    #[arg(long, default_value_t = 0.1)]
    pub epsilon: f64,
    /// The selection heuristic's δ.
    #[arg(long, default_value_t = 0.05)]
    pub delta: f64,
    /// Operator selection keeps the κ most promising sets.
    #[arg(long, default_value_t = 500)]
    pub kappa: usize,
    /// Select over all candidates at once (Alg. 8) instead of the
    /// subsumption tree (Alg. 9).
    #[arg(long)]
    pub no_tree: bool,
    /// Stop operator selection after this many seconds (anytime).
    #[arg(long, value_name = "SECONDS")]
    pub time_limit: Option<f64>,
}

impl LfitArgs {
    /// The thesis learner's parameters, with `alpha` when given.
    pub fn params(&self, alpha: Option<f64>) -> relplan_learn::lfit::Params {
        relplan_learn::lfit::Params {
            alpha: alpha.unwrap_or(relplan_learn::lfit::Params::default().alpha),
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

impl TaskArgs {
    /// Checks the files and grounds the instance.
    pub fn load(&self) -> Result<relplan_task::ground::GroundTask, CliError> {
        let start = std::time::Instant::now();
        let task = relplan_task::load::load(&self.files, self.instance.as_deref())?;
        tracing::info!(
            "grounded {} ({}): {} state fluents, {} actions, {} interm fluents in {:.1} ms",
            task.instance,
            task.domain,
            task.state.len(),
            task.actions.len(),
            task.interms.len(),
            start.elapsed().as_secs_f64() * 1e3
        );
        Ok(task)
    }
}

/// A count that must be at least 1 (`--rounds`): a plain message for 0 or
/// a negative number, where clap would suggest `-- -1`.
pub fn at_least_one(s: &str) -> Result<usize, String> {
    match s.trim().parse::<i64>() {
        Ok(n) if n >= 1 => Ok(n as usize),
        Ok(_) => Err("must be at least 1".into()),
        Err(_) => Err(format!(
            "`{s}` is not a whole number (it must be at least 1)"
        )),
    }
}

/// `--planner`: a planner's name, or a PROST planner string
/// (`"[PROST -s 1 -se [IPC2014 -t 0.5]]"`), which runs relplan's THTS with
/// the settings the string gives (`relplan_plan::prost`).
#[derive(Clone, Debug)]
pub enum PlannerArg {
    Named(relplan_plan::PlannerKind),
    Prost(String),
}

impl std::str::FromStr for PlannerArg {
    type Err = String;
    fn from_str(s: &str) -> Result<PlannerArg, String> {
        if relplan_plan::prost::is_prost_string(s) {
            // Checked now, so a bad string is a usage error before any work.
            relplan_plan::prost::settings(s, &relplan_plan::Config::default())
                .map_err(|e| e.to_string())?;
            return Ok(PlannerArg::Prost(s.trim().to_string()));
        }
        s.parse().map(PlannerArg::Named).map_err(|_| {
            format!(
                "no planner `{s}`; planners: {}, or a PROST planner string such as \"[PROST -se [IPC2014 -t 0.5]]\"",
                relplan_plan::PLANNERS.join(", ")
            )
        })
    }
}

impl std::fmt::Display for PlannerArg {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            PlannerArg::Named(k) => write!(f, "{k}"),
            PlannerArg::Prost(s) => f.write_str(s),
        }
    }
}

impl PlannerArg {
    /// The planner to build and its configuration (a PROST string's
    /// settings over `config`), and the seed a PROST string's `-s` gives.
    pub fn resolve(
        &self,
        config: relplan_plan::Config,
    ) -> Result<(relplan_plan::PlannerKind, relplan_plan::Config, Option<u64>), CliError> {
        match self {
            PlannerArg::Named(k) => Ok((*k, config, None)),
            PlannerArg::Prost(s) => {
                let st = relplan_plan::prost::settings(s, &config)
                    .map_err(|e| CliError::usage(e.to_string()))?;
                Ok((relplan_plan::PlannerKind::Uct, st.config, st.seed))
            }
        }
    }
}
