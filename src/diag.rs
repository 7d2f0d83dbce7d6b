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

/// Stable diagnostic codes. Errors are `E…`, warnings `W…`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Code {
    /// The text does not follow the grammar.
    Syntax,
    /// A numeric literal that does not fit.
    LiteralRange,
    /// A section given twice where only one is allowed.
    DuplicateSection,
    /// Two definitions of the same name.
    Duplicate,
    UndefinedType,
    UndefinedFluent,
    UndefinedObject,
    UndefinedEnumValue,
    UndefinedVariable,
    UndefinedFunction,
    WrongArity,
    ArgumentType,
    ValueType,
    MissingCpf,
    CpfForUndeclared,
    UnknownDomain,
    UnknownNonFluents,
    InstanceValue,
    CyclicInterm,
    ProbabilityRange,
    CyclicType,
    WrongFluentKind,
    Priming,
    BadDeclaration,
    MissingField,
    NestingTooDeep,
    // warnings
    /// (W0006, below) The same value given twice to one ground fluent.
    UnusedNonFluent,
    UnusedAction,
    UnusedType,
    StateNeverRead,
    MaxNondefTooLarge,
    RepeatedValue,
    AggregationExtent,
}

impl Code {
    pub fn as_str(self) -> &'static str {
        use Code::*;
        match self {
            Syntax => "E0001",
            LiteralRange => "E0002",
            DuplicateSection => "E0003",
            NestingTooDeep => "E0004",
            Duplicate => "E0100",
            UndefinedType => "E0101",
            UndefinedFluent => "E0102",
            UndefinedObject => "E0103",
            UndefinedEnumValue => "E0104",
            UndefinedVariable => "E0105",
            UndefinedFunction => "E0106",
            WrongArity => "E0107",
            ArgumentType => "E0108",
            ValueType => "E0109",
            MissingCpf => "E0110",
            CpfForUndeclared => "E0111",
            UnknownDomain => "E0112",
            UnknownNonFluents => "E0113",
            InstanceValue => "E0114",
            CyclicInterm => "E0115",
            ProbabilityRange => "E0116",
            CyclicType => "E0117",
            WrongFluentKind => "E0118",
            Priming => "E0119",
            BadDeclaration => "E0120",
            MissingField => "E0121",
            UnusedNonFluent => "W0001",
            UnusedAction => "W0002",
            UnusedType => "W0003",
            StateNeverRead => "W0004",
            MaxNondefTooLarge => "W0005",
            RepeatedValue => "W0006",
            AggregationExtent => "W0007",
        }
    }

    pub fn severity(self) -> Severity {
        if self.as_str().starts_with('W') {
            Severity::Warning
        } else {
            Severity::Error
        }
    }

    /// Every code, in order, for documentation and tests.
    pub const ALL: &'static [Code] = &[
        Code::Syntax,
        Code::LiteralRange,
        Code::DuplicateSection,
        Code::NestingTooDeep,
        Code::Duplicate,
        Code::UndefinedType,
        Code::UndefinedFluent,
        Code::UndefinedObject,
        Code::UndefinedEnumValue,
        Code::UndefinedVariable,
        Code::UndefinedFunction,
        Code::WrongArity,
        Code::ArgumentType,
        Code::ValueType,
        Code::MissingCpf,
        Code::CpfForUndeclared,
        Code::UnknownDomain,
        Code::UnknownNonFluents,
        Code::InstanceValue,
        Code::CyclicInterm,
        Code::ProbabilityRange,
        Code::CyclicType,
        Code::WrongFluentKind,
        Code::Priming,
        Code::BadDeclaration,
        Code::MissingField,
        Code::UnusedNonFluent,
        Code::UnusedAction,
        Code::UnusedType,
        Code::StateNeverRead,
        Code::MaxNondefTooLarge,
        Code::RepeatedValue,
        Code::AggregationExtent,
    ];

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
