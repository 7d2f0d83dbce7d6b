//! NDR rules (Pasula et al. 2007): the rule model of PRADA and of the
//! thesis's learners, in libPRADA's rule-file format
//! (`../shared/design/algorithms.md` §1).
//!
//! - this module: the tree (with spans), the parser (`grammar/ndr.pest`) and
//!   the printer, whose output parses back to the same tree;
//! - `check`: diagnostics (probabilities, arities, unbound variables), with
//!   the codes RDDL and PPDDL use;
//! - `semantics`: the ground meaning: which rule covers an action in a
//!   state, and the distribution over next states.
//!
//! Invariants: parsing and checking never panic; the printer writes what
//! libPRADA reads. (Per-object rules, `semantics`' extension, are written
//! in the same format; libPRADA would read them as rules of an action
//! with one argument more.)

pub mod check;
pub mod semantics;
pub mod to_ppddl;

use crate::diag::{Code, Diagnostic, Diagnostics};
use crate::source::{FileId, Span};
use pest::iterators::Pair;
use pest::Parser as _;
use std::fmt::Write;

/// Whether a path names an NDR rule file (`.rules`).
pub fn is_ndr(p: &std::path::Path) -> bool {
    p.extension().is_some_and(|e| e == "rules")
}

#[derive(Clone, Debug, PartialEq, Default)]
pub struct RuleFile {
    pub rules: Vec<NdrRule>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct NdrRule {
    pub action: Atom,
    pub context: Vec<Literal>,
    pub outcomes: Vec<Outcome>,
    pub span: Span,
}

impl NdrRule {
    /// The context literals, then every outcome's changes.
    pub fn literals(&self) -> impl Iterator<Item = &Literal> {
        self.context
            .iter()
            .chain(self.outcomes.iter().flat_map(|o| match &o.kind {
                OutcomeKind::Changes(ls) => ls.as_slice(),
                _ => &[],
            }))
    }

    /// The default rule, `default()`, which applies when no other rule (or
    /// more than one) covers an action.
    pub fn is_default(&self) -> bool {
        self.action.name == "default" && self.action.args.is_empty()
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct Literal {
    pub positive: bool,
    pub atom: Atom,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Atom {
    pub name: String,
    pub args: Vec<Term>,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Term {
    /// Starts with an upper-case letter.
    Var(String),
    Const(String),
}

impl Term {
    pub fn text(&self) -> &str {
        match self {
            Term::Var(s) | Term::Const(s) => s,
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct Outcome {
    pub prob: f64,
    pub kind: OutcomeKind,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub enum OutcomeKind {
    Changes(Vec<Literal>),
    NoChange,
    /// Pasula's noise outcome: something unmodelled happened. Planners
    /// read it as no change (libPRADA in practice).
    Noise,
}

#[derive(pest_derive::Parser)]
#[grammar = "../../grammar/ndr.pest"]
struct NdrParser;

type P<'i> = Pair<'i, Rule>;

/// Parses a rule file; a syntax error is reported (with what was expected)
/// and the rules before it are kept.
pub fn parse_file(file: FileId, text: &str, diags: &mut Diagnostics) -> RuleFile {
    match NdrParser::parse(Rule::file, text) {
        Ok(mut pairs) => {
            let f = pairs.next().expect("file rule");
            let f = RuleFile {
                rules: f
                    .into_inner()
                    .filter(|p| p.as_rule() == Rule::rule)
                    .map(|p| rule(file, p))
                    .collect(),
            };
            for o in f.rules.iter().flat_map(|r| &r.outcomes) {
                if !o.prob.is_finite() {
                    let lo = o.span.lo as usize;
                    let n = text[lo..].find(char::is_whitespace).unwrap_or(0);
                    diags.push(
                        Diagnostic::new(
                            Code::LiteralRange,
                            Span::new(file, lo, lo + n),
                            "this number does not fit in a 64-bit float",
                        )
                        .with_label("too large")
                        .with_help("outcome probabilities are between 0 and 1"),
                    );
                }
            }
            f
        }
        Err(e) => {
            let pos = match e.location {
                pest::error::InputLocation::Pos(p) => p,
                pest::error::InputLocation::Span((p, _)) => p,
            };
            let expected: Vec<&str> = match &e.variant {
                pest::error::ErrorVariant::ParsingError { positives, .. } => {
                    let mut v: Vec<&str> = positives.iter().filter_map(|r| words(*r)).collect();
                    v.sort();
                    v.dedup();
                    v
                }
                _ => Vec::new(),
            };
            let end = text[pos..]
                .find(char::is_whitespace)
                .map_or(text.len(), |k| pos + k.max(1));
            let found = if pos >= text.len() {
                "the end of the file".to_string()
            } else {
                format!("`{}`", &text[pos..end])
            };
            let expected = match expected.len() {
                0 => "a rule".to_string(),
                1 => expected[0].to_string(),
                n => format!("{} or {}", expected[..n - 1].join(", "), expected[n - 1]),
            };
            if let Some(open) = unclosed_paren(&text[..pos]) {
                // The parser read on past the line (arguments may be
                // separated by spaces): the cause is the open bracket.
                diags.push(
                    Diagnostic::new(
                        Code::Syntax,
                        Span::new(file, open, open + 1),
                        "unclosed `(`",
                    )
                    .with_label("this `(` is never closed")
                    .with_secondary(
                        Span::new(file, pos, end.max(pos)),
                        format!("the parser gave up here, expecting {expected}"),
                    )
                    .with_help("close the atom's arguments with `)`: `wipe(X)`"),
                );
            } else {
                diags.push(
                    Diagnostic::new(
                        Code::Syntax,
                        Span::new(file, pos, end.max(pos)),
                        format!("expected {expected}, found {found}"),
                    )
                    .with_label(format!("expected {expected}"))
                    .with_help(
                        "a rule is `ACTION:` an atom, `CONTEXT:` literals (or `--`), `OUTCOMES:` lines of a probability and literals, `<no-change>` or `<noise>`",
                    ),
                );
            }
            // Keep the rules that parse before the error.
            let mut out = RuleFile::default();
            if let Some(cut) = text[..pos].rfind("ACTION:") {
                if let Ok(mut pairs) = NdrParser::parse(Rule::file, &text[..cut]) {
                    let f = pairs.next().expect("file rule");
                    out.rules = f
                        .into_inner()
                        .filter(|p| p.as_rule() == Rule::rule)
                        .map(|p| rule(file, p))
                        .collect();
                }
            }
            out
        }
    }
}

/// The offset of the last `(` of `text` that no `)` closes (comments, from
/// `#` to the end of the line, skipped).
fn unclosed_paren(text: &str) -> Option<usize> {
    let mut open: Vec<usize> = Vec::new();
    let mut comment = false;
    for (i, c) in text.char_indices() {
        match c {
            '\n' => comment = false,
            _ if comment => {}
            '#' => comment = true,
            '(' => open.push(i),
            ')' => {
                open.pop();
            }
            _ => {}
        }
    }
    open.pop()
}

fn words(r: Rule) -> Option<&'static str> {
    Some(match r {
        Rule::rule | Rule::action_kw => "`ACTION:`",
        Rule::context_kw => "`CONTEXT:`",
        Rule::outcomes_kw => "`OUTCOMES:`",
        Rule::atom | Rule::name => "an atom such as `on(X Y)`",
        Rule::literal | Rule::negation => "a literal",
        Rule::context | Rule::empty_context => "the context (`--` when empty)",
        Rule::outcome | Rule::number => "an outcome probability",
        Rule::noise | Rule::no_change => "`<noise>` or `<no-change>`",
        Rule::term => "an argument",
        Rule::EOI => "the end of the file",
        _ => return None,
    })
}

fn span(file: FileId, p: &P) -> Span {
    let s = p.as_span();
    Span::new(file, s.start(), s.end())
}

fn rule(file: FileId, p: P) -> NdrRule {
    let sp = span(file, &p);
    let mut action = None;
    let mut context = Vec::new();
    let mut outcomes = Vec::new();
    for q in p.into_inner() {
        match q.as_rule() {
            Rule::atom => action = Some(atom(file, q)),
            Rule::context => {
                context = q
                    .into_inner()
                    .filter(|l| l.as_rule() == Rule::literal)
                    .map(|l| literal(file, l))
                    .collect()
            }
            Rule::outcome => outcomes.push(outcome(file, q)),
            _ => {}
        }
    }
    NdrRule {
        action: action.expect("grammar: a rule has an action"),
        context,
        outcomes,
        span: sp,
    }
}

fn atom(file: FileId, p: P) -> Atom {
    let sp = span(file, &p);
    let mut it = p.into_inner();
    let name = it.next().expect("grammar: name").as_str().to_string();
    let args = it
        .map(|t| {
            let s = t.as_str().to_string();
            if s.starts_with(|c: char| c.is_ascii_uppercase()) {
                Term::Var(s)
            } else {
                Term::Const(s)
            }
        })
        .collect();
    Atom {
        name,
        args,
        span: sp,
    }
}

fn literal(file: FileId, p: P) -> Literal {
    let sp = span(file, &p);
    let mut positive = true;
    let mut a = None;
    for q in p.into_inner() {
        match q.as_rule() {
            Rule::negation => positive = false,
            Rule::atom => a = Some(atom(file, q)),
            _ => {}
        }
    }
    Literal {
        positive,
        atom: a.expect("grammar: a literal has an atom"),
        span: sp,
    }
}

fn outcome(file: FileId, p: P) -> Outcome {
    // From the probability to the end of the last literal (the pair itself
    // runs on over the whitespace after it).
    let start = p.as_span().start();
    let end = p
        .clone()
        .into_inner()
        .last()
        .map_or(p.as_span().end(), |q| q.as_span().end());
    let sp = Span::new(file, start, end);
    let mut prob = f64::NAN;
    let mut lits = Vec::new();
    let mut kind = None;
    for q in p.into_inner() {
        match q.as_rule() {
            Rule::number => prob = q.as_str().parse().unwrap_or(f64::NAN),
            Rule::noise => kind = Some(OutcomeKind::Noise),
            Rule::no_change => kind = Some(OutcomeKind::NoChange),
            Rule::literal => lits.push(literal(file, q)),
            _ => {}
        }
    }
    Outcome {
        prob,
        kind: kind.unwrap_or(OutcomeKind::Changes(lits)),
        span: sp,
    }
}

/// `on(X Y)`, as libPRADA writes atoms.
pub fn atom_text(a: &Atom) -> String {
    let args: Vec<&str> = a.args.iter().map(Term::text).collect();
    format!("{}({})", a.name, args.join(" "))
}

pub fn literal_text(l: &Literal) -> String {
    format!(
        "{}{}",
        if l.positive { "" } else { "-" },
        atom_text(&l.atom)
    )
}

/// The rule file in libPRADA's format (as its `write` lays it out).
pub fn print(f: &RuleFile) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "#rules = {}", f.rules.len());
    for (i, r) in f.rules.iter().enumerate() {
        let _ = writeln!(s, "# Rule #{i}  ({} out of {})", i + 1, f.rules.len());
        s.push_str("ACTION:\n");
        let _ = writeln!(s, "  {}", atom_text(&r.action));
        s.push_str("CONTEXT:\n");
        if r.context.is_empty() {
            s.push_str("  --\n");
        } else {
            let lits: Vec<String> = r.context.iter().map(literal_text).collect();
            let _ = writeln!(s, "  {}", lits.join(" "));
        }
        s.push_str("OUTCOMES:\n");
        for o in &r.outcomes {
            let what = match &o.kind {
                OutcomeKind::Noise => "<noise>".to_string(),
                OutcomeKind::NoChange => "<no-change>".to_string(),
                OutcomeKind::Changes(ls) => {
                    ls.iter().map(literal_text).collect::<Vec<_>>().join(" ")
                }
            };
            let _ = writeln!(s, "  {} {what}", o.prob);
        }
        s.push_str("\n\n");
    }
    s
}

/// The tree without spans, for comparing a parse with a re-parse.
pub fn shape(f: &RuleFile) -> String {
    let mut s = String::new();
    for r in &f.rules {
        let ctx: Vec<String> = r.context.iter().map(literal_text).collect();
        let _ = write!(s, "{} | {} |", atom_text(&r.action), ctx.join(" "));
        for o in &r.outcomes {
            let _ = write!(s, " {:?}:", o.prob);
            match &o.kind {
                OutcomeKind::Noise => s.push_str("noise"),
                OutcomeKind::NoChange => s.push_str("no-change"),
                OutcomeKind::Changes(ls) => {
                    s.push_str(&ls.iter().map(literal_text).collect::<Vec<_>>().join(" "))
                }
            }
            s.push(';');
        }
        s.push('\n');
    }
    s
}

/// Why a rule file could not be used: its rendered diagnostics.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct RulesError(pub String);

/// Reads, parses and checks a rule file; any error comes back rendered
/// (file:line:col, what was expected, a hint).
pub fn read_checked(path: &std::path::Path) -> Result<RuleFile, RulesError> {
    let mut sources = crate::source::SourceMap::new();
    let id = sources
        .load(path)
        .map_err(|e| RulesError(format!("{}: {e}", path.display())))?;
    let mut diags = crate::diag::Diagnostics::new();
    let f = parse_file(id, &sources.get(id).text, &mut diags);
    check::check(&f, &mut diags);
    if diags.has_errors() {
        let mut msg = String::new();
        for d in diags.items.iter().filter(|d| d.is_error()) {
            msg.push_str(&crate::diag::render(d, &sources, false));
            msg.push('\n');
        }
        msg.push_str(&format!(
            "cannot use {}: {} error(s) in the rules",
            path.display(),
            diags.error_count()
        ));
        return Err(RulesError(msg));
    }
    Ok(f)
}
