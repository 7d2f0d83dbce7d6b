//! The grounded task: a checked instance compiled into a DBN whose cpfs
//! are stack-machine code ([`ground`]), and the simulator that runs it
//! ([`sim`]). [`load`] goes from files to a task (PPDDL problems through
//! their RDDL translation); [`to_ppddl`] writes a grounded task as PPDDL.
//!
//! Grounding and simulation are one crate because the simulator's hot path
//! reads the task's code directly (`ground::Op`).
//!
//! Invariants: grounding is deterministic; the simulator does no I/O.

pub mod ground;
pub mod interrupt;
pub mod load;
pub mod sim;
pub mod stats;
pub mod summary;
pub mod to_ppddl;
