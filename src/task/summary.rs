//! A grounded task in numbers (`relplan ground --stats`): its fluents,
//! pruned actions, constraints, code size and how much of it the
//! simulator tabulates.

use crate::ground::GroundTask;
use crate::sim::Simulator;

/// The counts of `relplan ground --stats`.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
pub struct TaskSummary {
    pub instance: String,
    pub state_fluents: usize,
    pub constant_state_fluents: usize,
    pub action_fluents: usize,
    /// Actions the preconditions forbid in every state.
    pub pruned_actions: usize,
    pub interm_fluents: usize,
    pub observ_fluents: usize,
    pub preconditions: usize,
    pub invariants: usize,
    /// Instructions of the cpfs and reward terms.
    pub instructions: usize,
    /// Kernels (cpfs, reward groups, constraints) the simulator runs from
    /// tables, and all kernels.
    pub tables: usize,
    pub kernels: usize,
}

impl TaskSummary {
    pub fn of(task: &GroundTask) -> TaskSummary {
        let instructions = task
            .next_cpfs
            .iter()
            .chain(&task.interm_cpfs)
            .map(|c| c.ops.len())
            .sum::<usize>()
            + task.reward.iter().map(|c| c.ops.len()).sum::<usize>();
        let (tables, kernels) = Simulator::new(task).tabulated();
        TaskSummary {
            instance: task.instance.clone(),
            state_fluents: task.state.len(),
            constant_state_fluents: task.constant_state.len(),
            action_fluents: task.actions.len(),
            pruned_actions: task.pruned_actions.len(),
            interm_fluents: task.interms.len(),
            observ_fluents: task.observs.len(),
            preconditions: task.preconditions.len(),
            invariants: task.invariants.len(),
            instructions,
            tables,
            kernels,
        }
    }
}

impl std::fmt::Display for TaskSummary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(f, "instance           {}", self.instance)?;
        writeln!(
            f,
            "state fluents      {} ({} constant)",
            self.state_fluents, self.constant_state_fluents
        )?;
        writeln!(
            f,
            "action fluents     {} ({} pruned as never legal)",
            self.action_fluents, self.pruned_actions
        )?;
        writeln!(f, "interm fluents     {}", self.interm_fluents)?;
        writeln!(f, "observ fluents     {}", self.observ_fluents)?;
        writeln!(
            f,
            "constraints        {} on actions, {} invariants",
            self.preconditions, self.invariants
        )?;
        writeln!(f, "code               {} instructions", self.instructions)?;
        writeln!(
            f,
            "simulator tables   {} of {} cpfs, reward groups and constraints",
            self.tables, self.kernels
        )
    }
}
