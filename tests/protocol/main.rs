//! The integration tests of `relplan-protocol`, in one binary.

mod common;
mod protocol;
