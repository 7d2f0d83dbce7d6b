//! `relplan bench`: speed measured against the reference tools' figures in
//! `../shared/reference/anchors.md`. Timings are taken here, never asserted
//! in tests.

pub mod anchors;
mod frontend;
mod ground;
mod learn;
mod plan;
mod ppddl;
mod prada;
pub mod serve;
mod sim;
mod survey;
pub mod timing;

pub use frontend::frontend;
pub use ground::ground;
pub use learn::learn;
pub use plan::{plan, PlanBench, PlanRow};
pub use ppddl::ppddl;
pub use prada::prada;
pub use sim::{sim, sim_newer};
pub use survey::{survey, Status as SurveyStatus, SurveyRow, SurveySummary};

/// Peak resident memory of this process so far, in bytes (Linux; `None`
/// elsewhere).
pub fn peak_rss() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}
