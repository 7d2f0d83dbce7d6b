//! The integration tests of `relplan-cli`, in one binary.

mod architecture;
mod bench;
mod cli;
mod common;
mod figures;
mod formats;
mod generate;
mod learn;
mod results;
mod serve;
mod terminal_teacher;
