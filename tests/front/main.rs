//! The integration tests of `relplan-front`, in one binary.

mod common;
mod corpus;
mod diagnostics;
mod rddl_cup;
mod syntax;
