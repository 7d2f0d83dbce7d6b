//! Syntax: RDDL text to an AST with spans, and back.
//!
//! Invariants: this module knows nothing about the layers above it (model,
//! ground, sim); parsing never panics, and returns every block it could parse
//! together with diagnostics for the rest; `printer` output re-parses to an
//! equal tree.

pub mod ast;
pub mod parser;
pub mod printer;
pub mod sexpr;
pub mod visit;

pub use parser::{parse_expr, parse_file};
