//! PPDDL: the language of the IPPC 2004-2008 and of the thesis's NDR rules.
//!
//! - `ast`, `parser`, `printer`: text to a tree with spans and back (the
//!   printer's output parses to the same tree, up to spans).
//! - `check`: names, arities, probabilities; diagnostics as for RDDL.
//! - `semantics`: the ground meaning of a problem (ground actions, effect
//!   outcomes as mdpsim applies them), used as the reference the RDDL
//!   translation is tested against.
//! - `to_rddl`, `from_rddl`: translation both ways.
//!
//! Invariants: parsing and checking never panic; the translation to RDDL
//! is re-parsed and checked by the RDDL front end before anyone uses it.

pub mod ast;
pub mod check;
pub mod parser;
pub mod printer;
pub mod semantics;
pub mod to_rddl;

pub use parser::parse_file;

/// Whether a path names a PPDDL file (`.pddl` or `.ppddl`).
pub fn is_ppddl(p: &std::path::Path) -> bool {
    matches!(
        p.extension()
            .and_then(|e| e.to_str())
            .map(|e| e.to_ascii_lowercase())
            .as_deref(),
        Some("pddl") | Some("ppddl")
    )
}
