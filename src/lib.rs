//! relplan: relational probabilistic planning, and learning planning models
//! with a teacher in the loop.
//!
//! The data flows one way through the modules: text → [`syntax`] (AST with
//! spans, printer) → [`model`] (names resolved, types checked) → [`ground`]
//! (the grounded task and its DBN) → [`sim`] (steps, baselines, runs) →
//! [`plan`] (THTS/UCT, value iteration) and [`protocol`] (rddlsim's
//! competition messages, used by the `server/` and `client/` crates).
//! [`lint`] is the driver behind `rddl-check`; [`domains`] generates the
//! instances of the bundled domains.

pub mod bench;
pub mod diag;
pub mod domains;
pub mod experiment;
pub mod ground;
pub mod learn;
pub mod lint;
pub mod load;
pub mod model;
pub mod ndr;
pub mod plan;
pub mod plot;
pub mod ppddl;
pub mod protocol;
pub mod rl;
pub mod sim;
pub mod source;
pub mod syntax;
