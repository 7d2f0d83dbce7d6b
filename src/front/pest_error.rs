//! A pest parse error as a syntax diagnostic in words, for every grammar
//! of the front end (RDDL, PPDDL): where the parse failed, what it
//! expected there (the rules it tried, and, from a re-parse with pest's
//! error detail on, the literal tokens and the farthest position reached),
//! and the message "expected …, found …". Each language says how its rules
//! and tokens read in words and what help to give.

use crate::diag::{Code, Diagnostic};
use crate::source::{FileId, Span};

/// What a failed parse tried, where.
pub struct Attempt<R> {
    /// The position in the chunk.
    pub pos: usize,
    /// The rules pest expected there (cleared when the detailed parse went
    /// farther than the plain one).
    pub rules: Vec<R>,
    /// The literal tokens the detailed parse expected there.
    pub tokens: Vec<String>,
    /// The Debug text of the innermost rule the detailed parse was in.
    pub deepest: Option<String>,
}

/// Reads `err` and, when given, the detailed error of the same input;
/// tokens for which `skip` holds say nothing useful (layout, ranges).
pub fn attempt<R: pest::RuleType>(
    err: &pest::error::Error<R>,
    detailed: Option<pest::error::Error<R>>,
    skip: impl Fn(&str) -> bool,
) -> Attempt<R> {
    let mut pos = match err.location {
        pest::error::InputLocation::Pos(p) => p,
        pest::error::InputLocation::Span((p, _)) => p,
    };
    let mut rules: Vec<R> = match &err.variant {
        pest::error::ErrorVariant::ParsingError { positives, .. } => positives.clone(),
        _ => Vec::new(),
    };
    let mut tokens = Vec::new();
    let mut deepest = None;
    if let Some(attempts) = detailed.as_ref().and_then(|e| e.parse_attempts()) {
        // The token type is not exported; its text is enough.
        let wanted: Vec<String> = attempts
            .expected_tokens()
            .iter()
            .map(|t| t.to_string())
            .filter(|t| !(t.trim().is_empty() || t == "\u{feff}" || t == "BUILTIN_RULE" || skip(t)))
            .collect();
        if attempts.max_position >= pos && !wanted.is_empty() {
            if attempts.max_position > pos {
                rules.clear();
            }
            pos = attempts.max_position;
            tokens = wanted;
            // `ParseAttempt` is not exported either: its Debug text names
            // the rule.
            deepest = attempts
                .call_stacks()
                .first()
                .map(|c| format!("{:?}", c.deepest));
        }
    }
    rules.dedup();
    Attempt {
        pos,
        rules,
        tokens,
        deepest,
    }
}

/// Re-parses with pest's error detail on (it is off otherwise: it costs).
pub fn detailed<R: pest::RuleType, T>(
    parse: impl FnOnce() -> Result<T, pest::error::Error<R>>,
) -> Option<pest::error::Error<R>> {
    pest::set_error_detail(true);
    let e = parse().err();
    pest::set_error_detail(false);
    e
}

/// `a`, `a or b`, `a, b or c`.
pub fn or_list(words: &[String]) -> Option<String> {
    match words {
        [] => None,
        [one] => Some(one.clone()),
        [init @ .., last] => Some(format!("{} or {last}", init.join(", "))),
    }
}

/// The syntax diagnostic at `span`: "expected {expected}, found {found}"
/// (or "unexpected …", or "… end of file"), with a label to match.
pub fn diagnostic(
    span: (FileId, usize, usize),
    expected: Option<&str>,
    found: Option<&str>,
) -> Diagnostic {
    let (message, label) = match (expected, found) {
        (Some(e), Some(f)) => (
            format!("expected {e}, found {f}"),
            format!("expected {e} here"),
        ),
        (Some(e), None) => (
            format!("expected {e}, found end of file"),
            format!("expected {e} here"),
        ),
        (None, Some(f)) => (format!("unexpected {f}"), "not expected here".to_string()),
        (None, None) => (
            "unexpected end of file".to_string(),
            "the text ends here".to_string(),
        ),
    };
    Diagnostic::new(Code::Syntax, Span::new(span.0, span.1, span.2), message).with_label(label)
}
