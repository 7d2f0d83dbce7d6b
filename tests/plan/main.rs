//! The integration tests of `relplan-plan`, in one binary.

mod common;
mod plan;
mod prada;
mod prost;
