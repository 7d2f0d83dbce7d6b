//! The integration tests of `relplan-learn`, in one binary.

mod common;
mod learn;
mod lfit;
mod rl;
mod seeded_trajectories;
