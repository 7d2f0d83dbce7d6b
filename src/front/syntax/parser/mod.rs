//! Text to AST: the pest grammar in `grammar/rddl.pest`, a Pratt pass that
//! applies rddlsim's operator precedence, and syntax errors in words.
//!
//! Parsing never panics and never stops at the first broken block: a file
//! that fails to parse is split at its top-level blocks and each block is
//! parsed on its own, so the blocks that are fine still reach the checker and
//! every broken one gets its own error.

use super::ast::*;
use crate::diag::{Code, Diagnostic, Diagnostics};
use crate::source::{FileId, Span};
use pest::iterators::Pair;
use pest::Parser as _;

mod blocks;
mod errors;
mod expr;

use errors::syntax_error;

#[derive(pest_derive::Parser)]
#[grammar = "../../grammar/rddl.pest"]
pub struct RddlParser;

/// Deepest expression nesting the builder accepts; deeper input gets an
/// error instead of exhausting the stack of the passes that walk the tree.
pub const MAX_DEPTH: usize = 500;

/// Longest run of binary operators at one level (`a + b + c + ...`), which
/// builds a left-deep tree as deep as the run is long.
pub const MAX_CHAIN: usize = 20_000;

/// Parses one file. Syntax errors go to `diags`; the returned file holds
/// every block that parsed.
pub fn parse_file(file: FileId, text: &str, diags: &mut Diagnostics) -> RddlFile {
    match RddlParser::parse(Rule::file, text) {
        Ok(pairs) => {
            let mut b = Builder {
                file,
                base: 0,
                diags,
            };
            b.file(pairs)
        }
        Err(_) => {
            let mut out = RddlFile::default();
            for (lo, hi) in split_blocks(text) {
                let chunk = &text[lo..hi];
                match RddlParser::parse(Rule::file, chunk) {
                    Ok(pairs) => {
                        let mut b = Builder {
                            file,
                            base: lo,
                            diags,
                        };
                        out.blocks.extend(b.file(pairs).blocks);
                    }
                    Err(e) => {
                        diags.push(syntax_error(file, text, lo, chunk, e));
                        if let Some(head) = block_head(chunk) {
                            out.unparsed.push(head);
                        }
                    }
                }
            }
            out
        }
    }
}

/// Parses a lone expression (for tests and tools).
pub fn parse_expr(file: FileId, text: &str, diags: &mut Diagnostics) -> Option<Expr> {
    // An expression followed by the end of the input.
    let wrapped = format!("domain d {{ reward = {text}; }}");
    let base_shift = "domain d { reward = ".len();
    let first_new = diags.items.len();
    match RddlParser::parse(Rule::file, &wrapped) {
        Ok(pairs) => {
            let mut b = Builder {
                file,
                base: 0,
                diags,
            };
            let f = b.file(pairs);
            // Diagnostics of the builder are in the wrapped text's coordinates.
            for d in &mut diags.items[first_new..] {
                let shift = |s: &mut Span| {
                    s.lo = s.lo.saturating_sub(base_shift as u32);
                    s.hi = s.hi.saturating_sub(base_shift as u32);
                };
                shift(&mut d.span);
                for l in &mut d.labels {
                    shift(&mut l.span);
                }
            }
            let mut e = match f.blocks.into_iter().next() {
                Some(Block::Domain(d)) => d.reward,
                _ => None,
            }?;
            shift_spans(&mut e, base_shift);
            Some(e)
        }
        Err(e) => {
            let mut d = syntax_error(file, &wrapped, 0, &wrapped, e);
            d.span.lo = d.span.lo.saturating_sub(base_shift as u32);
            d.span.hi = d.span.hi.saturating_sub(base_shift as u32);
            diags.push(d);
            None
        }
    }
}

fn shift_spans(e: &mut Expr, by: usize) {
    super::visit::walk_expr_mut(e, &mut |x: &mut Expr| {
        x.span.lo = x.span.lo.saturating_sub(by as u32);
        x.span.hi = x.span.hi.saturating_sub(by as u32);
    });
}

/// Splits text into top-level chunks, each starting at a `domain`,
/// `non-fluents` or `instance` keyword outside braces (comments skipped).
/// Text before the first keyword forms a chunk of its own.
/// The keyword and name a block's text starts with (`domain sysadmin {`),
/// comments skipped.
fn block_head(chunk: &str) -> Option<(String, String)> {
    let mut words = chunk
        .lines()
        .map(|l| l.split("//").next().unwrap_or(""))
        .flat_map(|l| l.split(|c: char| c.is_whitespace() || c == '{'))
        .filter(|w| !w.is_empty());
    let kw = words.next()?;
    let name = words.next()?;
    matches!(kw, "domain" | "non-fluents" | "instance").then(|| (kw.to_string(), name.to_string()))
}

pub fn split_blocks(text: &str) -> Vec<(usize, usize)> {
    let bytes = text.as_bytes();
    let mut starts = Vec::new();
    let mut depth: i64 = 0;
    let mut i = 0;
    let is_name = |c: u8| c.is_ascii_alphanumeric() || c == b'_' || c == b'-';
    while i < bytes.len() {
        let c = bytes[i];
        if c == b'/' && bytes.get(i + 1) == Some(&b'/') {
            while i < bytes.len() && bytes[i] != b'\n' {
                i += 1;
            }
            continue;
        }
        if c == b'/' && bytes.get(i + 1) == Some(&b'*') {
            i += 2;
            while i + 1 < bytes.len() && !(bytes[i] == b'*' && bytes[i + 1] == b'/') {
                i += 1;
            }
            i += 2;
            continue;
        }
        match c {
            b'{' => depth += 1,
            b'}' => depth = (depth - 1).max(0),
            _ if depth == 0 && c.is_ascii_alphabetic() && (i == 0 || !is_name(bytes[i - 1])) => {
                let mut j = i;
                while j < bytes.len() && is_name(bytes[j]) {
                    j += 1;
                }
                let word = &text[i..j];
                if matches!(word, "domain" | "non-fluents" | "instance") {
                    starts.push(i);
                }
                i = j;
                continue;
            }
            _ => {}
        }
        i += 1;
    }
    let mut chunks = Vec::new();
    if starts.first().is_none_or(|&s| !text[..s].trim().is_empty()) {
        // Leading junk (or no block at all) is a chunk of its own, so it gets an error.
        let end = starts.first().copied().unwrap_or(text.len());
        if !strip_comments(&text[..end]).trim().is_empty() || starts.is_empty() {
            chunks.push((0, end));
        }
    }
    for (k, &s) in starts.iter().enumerate() {
        let e = starts.get(k + 1).copied().unwrap_or(text.len());
        chunks.push((s, e));
    }
    chunks
}

fn strip_comments(s: &str) -> String {
    s.lines()
        .map(|l| l.split("//").next().unwrap_or(""))
        .collect::<Vec<_>>()
        .join("\n")
}

struct Builder<'d> {
    file: FileId,
    base: usize,
    diags: &'d mut Diagnostics,
}

type P<'i> = Pair<'i, Rule>;

impl Builder<'_> {
    fn span(&self, p: &P) -> Span {
        let s = p.as_span();
        Span::new(self.file, self.base + s.start(), self.base + s.end())
    }

    fn ident(&self, p: P) -> Ident {
        Ident {
            span: self.span(&p),
            name: p.as_str().to_string(),
        }
    }

    fn dup_section(&mut self, span: Span, what: &str) {
        self.diags.push(
            Diagnostic::new(
                Code::DuplicateSection,
                span,
                format!("`{what}` is given twice"),
            )
            .with_label("second definition")
            .with_help(format!("a block may have only one `{what}`")),
        );
    }

    fn file(&mut self, mut pairs: pest::iterators::Pairs<Rule>) -> RddlFile {
        let mut out = RddlFile::default();
        let Some(file) = pairs.next() else {
            return out;
        };
        for p in file.into_inner() {
            match p.as_rule() {
                Rule::domain => out.blocks.push(Block::Domain(self.domain(p))),
                Rule::non_fluents => out.blocks.push(Block::NonFluents(self.non_fluents(p))),
                Rule::instance => out.blocks.push(Block::Instance(self.instance(p))),
                _ => {}
            }
        }
        out
    }
}
