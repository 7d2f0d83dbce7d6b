//! The integration tests of `relplan-cli`, in one binary.

mod cli;
mod bench;
mod common;
mod generate;
mod learn;
mod results;
mod serve;
mod terminal_teacher;
