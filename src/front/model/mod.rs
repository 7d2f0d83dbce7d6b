//! Model: RDDL with names resolved and types checked.
//!
//! [`check()`](fn@check) takes the parsed files of one set (domains, non-fluents blocks
//! and instances matched by name) and builds a [`Model`] together with every
//! diagnostic it finds; it never stops at the first problem.
//!
//! Invariants: the model refers to the AST by index and never re-reads text;
//! a [`Model`] is produced even when there are errors (blocks with errors are
//! still listed, so tools can show what they can), and consumers that need a
//! sound model (grounding) must check `Diagnostics::has_errors` first.

pub mod check;
pub mod types;

pub use check::{check, CheckOptions};
pub use types::*;
