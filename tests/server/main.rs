//! The integration tests of `relplan-server`, in one binary.

mod catalog;
mod common;
mod e2e;
mod gaps;
mod mdpsim;
mod session;
