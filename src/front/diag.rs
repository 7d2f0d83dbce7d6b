//! Diagnostics: the one error and warning type of the whole front end.
//!
//! Every problem found in an input file is a [`Diagnostic`] with a stable
//! code, a severity, a lowercase message, a primary span, secondary labels and
//! an optional help line. Passes collect diagnostics into a [`Diagnostics`]
//! sink and keep going, so one run reports every problem. Rendering is
//! rustc-style (through `ariadne`) or JSON for editors and CI.
//!
//! The codes are listed, with an example each, in `docs/diagnostics.md`.

use crate::source::{SourceMap, Span};
use serde::Serialize;
use std::fmt;

#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Severity {
    Warning,
    Error,
}

/// Declares the diagnostic codes from one table: each code's variant, its
/// stable text and its explanation. `as_str`, `ALL`, `explain` and
/// `from_str` all come from it, so a code cannot be listed in one place and
/// missing from another.
macro_rules! codes {
    ($( $(#[doc = $doc:literal])* $variant:ident = $code:literal : $explain:literal, )+) => {
        /// Stable diagnostic codes. Errors are `E…`, warnings `W…`.
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
        pub enum Code {
            $( $(#[doc = $doc])* $variant, )+
        }

        impl Code {
            /// Every code, in order, for documentation and tests.
            pub const ALL: &'static [Code] = &[$(Code::$variant),+];

            pub fn as_str(self) -> &'static str {
                match self {
                    $(Code::$variant => $code,)+
                }
            }

            /// A short explanation, for `rddl-check --explain CODE` and the docs.
            pub fn explain(self) -> &'static str {
                match self {
                    $(Code::$variant => $explain,)+
                }
            }
        }
    };
}

codes! {
        /// The text does not follow the grammar.
        Syntax = "E0001": "The text does not follow the grammar (RDDL; PPDDL for `.pddl` files; NDR rules in libPRADA's format for `.rules` files). The message says what was expected at that point, in words; the help line names the usual cause (a missing `;`, `=` written for `==`, an unclosed bracket).",
        /// A numeric literal that does not fit.
        LiteralRange = "E0002": "A number does not fit: integers are 64-bit, reals must be finite (write `pos-inf` or `neg-inf` for infinities).",
        /// A section given twice where only one is allowed.
        DuplicateSection = "E0003": "A section or field that a block may have only once (the reward, a horizon, a default) is given twice.",
        NestingTooDeep = "E0004": "An expression is nested more deeply than the checker accepts (500 levels, or 20 000 operators in one chain). Split it with interm-fluents.",
        /// Two definitions of the same name.
        Duplicate = "E0100": "Two definitions of one name: two domains, instances or non-fluents blocks, two types, pvariables, objects or enum values, two cpfs for one fluent, or two different values for one ground fluent.",
        UndefinedType = "E0101": "A type name that the domain does not declare (or a parent type that is not an object type).",
        UndefinedFluent = "E0102": "A fluent name that the domain does not declare. A bare name outside an argument list is always a fluent; objects there are written `$o`.",
        UndefinedObject = "E0103": "An object name that the instance (with its non-fluents block and domain) does not declare.",
        UndefinedEnumValue = "E0104": "An enum value `@v` that no enum type has, or that is not a value of the enum it is used with.",
        UndefinedVariable = "E0105": "A variable `?x` that no cpf head or quantifier binds.",
        UndefinedFunction = "E0106": "A function `f[...]` that is not one of RDDL's built-ins (div, mod, min, max, abs, sgn, round, floor, ceil, pow, log, exp, ln, sqrt, pyRDDLGym's fmod and the trigonometric functions).",
        WrongArity = "E0107": "A fluent, function, distribution or aggregation applied to the wrong number of arguments.",
        ArgumentType = "E0108": "An argument of the wrong type: an object of another type, a value where a variable is needed, an object that is not an enum value.",
        ValueType = "E0109": "An expression of the wrong type: a real for a bool fluent, a Normal in a bool cpf, a number under `^`, a constraint that is not a bool, branches of different types.",
        MissingCpf = "E0110": "A state, interm, derived or observ fluent that no cpf defines.",
        CpfForUndeclared = "E0111": "A cpf for a fluent that the domain does not declare.",
        UnknownDomain = "E0112": "A non-fluents block or instance names a domain that is not in the files checked with it.",
        UnknownNonFluents = "E0113": "An instance names a non-fluents block that is not in the files checked with it, or one that belongs to another domain.",
        InstanceValue = "E0114": "A value in a non-fluents block or an init-state that does not fit its fluent, or a horizon, discount or max-nondef-actions out of range.",
        CyclicInterm = "E0115": "Interm fluents whose cpfs depend on each other in a cycle, so that no order computes them.",
        ProbabilityRange = "E0116": "A constant probability outside [0, 1] (Bernoulli, Geometric, Binomial, Discrete), constant Discrete probabilities that do not add up to 1, or PPDDL or NDR outcome probabilities that are negative or add up to more than 1.",
        CyclicType = "E0117": "Object types whose parents form a cycle.",
        WrongFluentKind = "E0118": "A fluent of the wrong kind for its place: a cpf for an action or non-fluent, a non-fluent in an init-state, a state fluent in a non-fluents block.",
        Priming = "E0119": "A prime in the wrong place: a state fluent's cpf must define `s'`, other cpfs are unprimed, and only state fluents have a next value.",
        BadDeclaration = "E0120": "A pvariable declaration that is not well formed: no default for a state, action or non-fluent, a default for an interm or observ fluent, a level on a fluent that is not interm.",
        MissingField = "E0121": "A block lacks a field it needs: a domain for a non-fluents block or instance, a horizon or a discount for an instance.",
        Unsupported = "E0122": "A construct that rddlsim or pyRDDLGym reads but relplan does not implement yet: rddlsim's RDDL2 structs (struct types, struct constants, vector expressions `<@a : e, ...>`, member access `p.m`), and pyRDDLGym's draws of an object (`Discrete_{?x : t}(p)`) and matrix operations (`cholesky[row = ?r, col = ?c][e]`). The message names the construct.",
        UnusedNonFluent = "W0001": "A non-fluent that no expression reads.",
        UnusedAction = "W0002": "An action fluent that no expression reads: taking it changes nothing.",
        UnusedType = "W0003": "A type that no pvariable, quantifier, distribution or subtype refers to.",
        StateNeverRead = "W0004": "A state fluent that no cpf, reward or constraint reads.",
        MaxNondefTooLarge = "W0005": "max-nondef-actions is larger than the number of ground actions of the instance, so it constrains nothing.",
        RepeatedValue = "W0006": "The same value given twice to one ground fluent (rddlsim keeps the last; the IPPC 2014 triangle-tireworld files do this).",
        AggregationExtent = "W0007": "`sum_{?x : t} [a] + b` sums `[a] + b`: quantifiers and aggregations take the longest expression after them, brackets notwithstanding. Reported when what follows does not use the bound variables, so the long body is unlikely to be meant. Bracket the whole aggregation to end it: `[sum_{?x : t} a] + b`.",
        UnusedPredicate = "W0008": "(PPDDL) A predicate that no action's precondition or effect mentions: it can never change and no action depends on it.",
        /// A file with nothing to check.
        EmptyFile = "W0009": "A file holds no domain, non-fluents block or instance (it is empty, or only comments): often a path that points at the wrong file, or a file not yet written.",
}

impl Code {
    pub fn severity(self) -> Severity {
        if self.as_str().starts_with('W') {
            Severity::Warning
        } else {
            Severity::Error
        }
    }

    pub fn from_str(s: &str) -> Option<Code> {
        Code::ALL.iter().copied().find(|c| c.as_str() == s)
    }
}

impl fmt::Display for Code {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// A secondary span with a message.
#[derive(Clone, Debug)]
pub struct Label {
    pub span: Span,
    pub message: String,
}

#[derive(Clone, Debug)]
pub struct Diagnostic {
    pub code: Code,
    pub severity: Severity,
    pub message: String,
    pub span: Span,
    /// What to say at the primary span.
    pub label: Option<String>,
    pub labels: Vec<Label>,
    pub help: Option<String>,
    pub notes: Vec<String>,
}

impl Diagnostic {
    pub fn new(code: Code, span: Span, message: impl Into<String>) -> Diagnostic {
        Diagnostic {
            code,
            severity: code.severity(),
            message: message.into(),
            span,
            label: None,
            labels: Vec::new(),
            help: None,
            notes: Vec::new(),
        }
    }

    pub fn with_label(mut self, label: impl Into<String>) -> Self {
        self.label = Some(label.into());
        self
    }

    pub fn with_secondary(mut self, span: Span, message: impl Into<String>) -> Self {
        self.labels.push(Label {
            span,
            message: message.into(),
        });
        self
    }

    pub fn with_help(mut self, help: impl Into<String>) -> Self {
        self.help = Some(help.into());
        self
    }

    pub fn with_note(mut self, note: impl Into<String>) -> Self {
        self.notes.push(note.into());
        self
    }

    pub fn is_error(&self) -> bool {
        self.severity == Severity::Error
    }
}

/// A sink that passes push into; it never stops a pass.
#[derive(Default, Debug, Clone)]
pub struct Diagnostics {
    pub items: Vec<Diagnostic>,
}

impl Diagnostics {
    pub fn new() -> Diagnostics {
        Diagnostics::default()
    }
    pub fn push(&mut self, d: Diagnostic) {
        self.items.push(d);
    }
    pub fn extend(&mut self, other: Diagnostics) {
        self.items.extend(other.items);
    }
    pub fn has_errors(&self) -> bool {
        self.items.iter().any(Diagnostic::is_error)
    }
    pub fn error_count(&self) -> usize {
        self.items.iter().filter(|d| d.is_error()).count()
    }
    pub fn warning_count(&self) -> usize {
        self.items.len() - self.error_count()
    }
    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
    }
    /// Sorts by file and position, so output does not depend on pass order.
    pub fn sort(&mut self) {
        self.items
            .sort_by_key(|d| (d.span.file, d.span.lo, d.span.hi, d.code, d.message.clone()));
    }
}

/// Renders one diagnostic rustc-style. `color` adds ANSI colours.
pub fn render(d: &Diagnostic, sources: &SourceMap, color: bool) -> String {
    use ariadne::{Config, IndexType, Label as ALabel, Report, ReportKind};
    let file = sources.get(d.span.file);
    let kind = match d.severity {
        Severity::Error => ReportKind::Error,
        Severity::Warning => ReportKind::Warning,
    };
    let name = file.name.clone();
    let clamp = |s: Span| {
        let f = sources.get(s.file);
        let lo = (s.lo as usize).min(f.text.len());
        let hi = (s.hi as usize).clamp(lo, f.text.len());
        (f.name.clone(), lo..hi)
    };
    let mut b = Report::build(kind, clamp(d.span))
        .with_code(d.code)
        .with_message(&d.message)
        .with_config(
            Config::default()
                .with_color(color)
                .with_index_type(IndexType::Byte),
        );
    let mut primary = ALabel::new(clamp(d.span)).with_order(0);
    if let Some(l) = &d.label {
        primary = primary.with_message(l);
    }
    if color {
        primary = primary.with_color(match d.severity {
            Severity::Error => ariadne::Color::Red,
            Severity::Warning => ariadne::Color::Yellow,
        });
    }
    b.add_label(primary);
    for (i, l) in d.labels.iter().enumerate() {
        let mut al = ALabel::new(clamp(l.span))
            .with_message(&l.message)
            .with_order(i as i32 + 1);
        if color {
            al = al.with_color(ariadne::Color::Blue);
        }
        b.add_label(al);
    }
    if let Some(h) = &d.help {
        b.set_help(h);
    }
    for n in &d.notes {
        b.add_note(n);
    }
    let mut files: Vec<(String, String)> = vec![(name, file.text.clone())];
    for l in &d.labels {
        let f = sources.get(l.span.file);
        if !files.iter().any(|(n, _)| n == &f.name) {
            files.push((f.name.clone(), f.text.clone()));
        }
    }
    let mut out = Vec::new();
    // Writing into a Vec cannot fail.
    let _ = b.finish().write(ariadne::sources(files), &mut out);
    String::from_utf8_lossy(&out).into_owned()
}

/// The JSON form of a diagnostic, for `--format json`.
#[derive(Serialize)]
pub struct JsonDiagnostic {
    pub code: &'static str,
    pub severity: Severity,
    pub message: String,
    pub file: String,
    pub line: usize,
    pub column: usize,
    pub end_line: usize,
    pub end_column: usize,
    pub label: Option<String>,
    pub labels: Vec<JsonLabel>,
    pub help: Option<String>,
    pub notes: Vec<String>,
}

#[derive(Serialize)]
pub struct JsonLabel {
    pub file: String,
    pub line: usize,
    pub column: usize,
    pub message: String,
}

impl JsonDiagnostic {
    pub fn new(d: &Diagnostic, sources: &SourceMap) -> JsonDiagnostic {
        let f = sources.get(d.span.file);
        let (line, column) = f.line_col(d.span.lo as usize);
        let (end_line, end_column) = f.line_col(d.span.hi as usize);
        JsonDiagnostic {
            code: d.code.as_str(),
            severity: d.severity,
            message: d.message.clone(),
            file: f.name.clone(),
            line,
            column,
            end_line,
            end_column,
            label: d.label.clone(),
            labels: d
                .labels
                .iter()
                .map(|l| {
                    let lf = sources.get(l.span.file);
                    let (line, column) = lf.line_col(l.span.lo as usize);
                    JsonLabel {
                        file: lf.name.clone(),
                        line,
                        column,
                        message: l.message.clone(),
                    }
                })
                .collect(),
            help: d.help.clone(),
            notes: d.notes.clone(),
        }
    }
}

/// `file:line:col: severity[code]: message`, one line, for logs and tests.
pub fn short(d: &Diagnostic, sources: &SourceMap) -> String {
    let f = sources.get(d.span.file);
    let (line, col) = f.line_col(d.span.lo as usize);
    let sev = match d.severity {
        Severity::Error => "error",
        Severity::Warning => "warning",
    };
    format!(
        "{}:{}:{}: {}[{}]: {}",
        f.name, line, col, sev, d.code, d.message
    )
}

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
