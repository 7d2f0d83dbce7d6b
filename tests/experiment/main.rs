//! The integration tests of `relplan-experiment`, in one binary.

mod cleaning;
mod common;
mod curves;
mod domains;
mod plot;
mod rl;
