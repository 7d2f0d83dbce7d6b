//! The integration tests of `relplan-task`, in one binary.

mod common;
mod ground;
mod newer;
mod ppddl;
mod robustness;
mod sim;
