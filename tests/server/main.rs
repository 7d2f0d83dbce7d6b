//! The integration tests of `relplan-server`, in one binary.

mod common;
mod e2e;
mod session;
