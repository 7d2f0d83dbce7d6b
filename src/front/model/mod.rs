//! Model: RDDL with names resolved and types checked.
//!
//! [`check`] takes the parsed files of one set (domains, non-fluents blocks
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

/// The candidate closest to `name` (case-insensitive Damerau-Levenshtein,
/// similarity at least 0.6), for "did you mean" help lines; ties go to the
/// smaller name.
pub fn suggest<'a>(name: &str, candidates: impl Iterator<Item = &'a str>) -> Option<&'a str> {
    let mut best: Option<(f64, &str)> = None;
    for c in candidates {
        if c == name {
            continue;
        }
        let score = strsim::normalized_damerau_levenshtein(&name.to_lowercase(), &c.to_lowercase());
        // Ties go to the smaller name, so the answer does not depend on
        // the order of the candidates (some come from hash maps).
        if score >= 0.6 && best.is_none_or(|(b, n)| score > b || (score == b && c < n)) {
            best = Some((score, c));
        }
    }
    best.map(|(_, c)| c)
}
