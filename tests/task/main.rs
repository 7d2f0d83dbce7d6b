//! The integration tests of `relplan-task`, in one binary.

mod common;
mod ground;
mod ppddl;
mod robustness;
mod sim;
