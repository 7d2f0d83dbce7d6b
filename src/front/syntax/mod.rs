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

use crate::diag::Diagnostics;
use crate::source::{FileId, SourceMap};

/// The canonical text of a source file, or its syntax errors. A file with
/// syntax errors has no canonical form: printing only its good blocks would
/// lose the rest.
pub fn format_source(sources: &SourceMap, id: FileId) -> Result<String, Diagnostics> {
    let mut diags = Diagnostics::new();
    let file = parse_file(id, &sources.get(id).text, &mut diags);
    if diags.has_errors() {
        return Err(diags);
    }
    Ok(printer::print_file(&file))
}
