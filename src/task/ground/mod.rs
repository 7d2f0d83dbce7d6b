//! Ground: from a checked model and one instance to a grounded task (a DBN
//! whose cpfs are compiled to stack-machine code), and the DBN's structure
//! as a petgraph graph.
//!
//! Invariants: grounding is deterministic (the same model gives a
//! byte-identical task); the task refers to nothing outside itself; `ground`
//! never runs on a model with errors (callers check first).

mod compile;
pub mod dbn;
mod task;

pub(crate) use compile::arg_pick;
pub use compile::{ground, ground_with, GroundOptions};
pub use task::*;
