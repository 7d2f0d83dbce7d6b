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
                    Err(e) => diags.push(syntax_error(file, text, lo, chunk, e)),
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

/// Turns a pest error into a diagnostic that names what was expected in
/// words. The chunk is re-parsed with pest's error detail switched on to learn
/// the literal tokens it wanted.
fn syntax_error(
    file: FileId,
    full: &str,
    base: usize,
    chunk: &str,
    err: pest::error::Error<Rule>,
) -> Diagnostic {
    let mut pos = match err.location {
        pest::error::InputLocation::Pos(p) => p,
        pest::error::InputLocation::Span((p, _)) => p,
    };
    let mut rules: Vec<Rule> = match &err.variant {
        pest::error::ErrorVariant::ParsingError { positives, .. } => positives.clone(),
        _ => Vec::new(),
    };
    pest::set_error_detail(true);
    let detailed = RddlParser::parse(Rule::file, chunk).err();
    pest::set_error_detail(false);
    let mut tokens: Vec<String> = Vec::new();
    let mut context: Option<&'static str> = None;
    if let Some(attempts) = detailed.as_ref().and_then(|e| e.parse_attempts()) {
        // The token type is not exported; its text is enough. Layout tokens,
        // ranges (`a..z`) and built-in rules say nothing useful to a user.
        let wanted: Vec<String> = attempts
            .expected_tokens()
            .iter()
            .map(|t| t.to_string())
            .filter(|t| {
                !(t.trim().is_empty()
                    || t == "\u{feff}"
                    || t == "//"
                    || t == "/*"
                    || t == "BUILTIN_RULE"
                    || (t.chars().count() == 4 && t.contains("..")))
            })
            .collect();
        if attempts.max_position >= pos && !wanted.is_empty() {
            if attempts.max_position > pos {
                rules.clear();
            }
            pos = attempts.max_position;
            tokens = wanted;
            // `ParseAttempt` is not exported either: read the rule from its Debug text.
            context = attempts
                .call_stacks()
                .first()
                .and_then(|c| context_words(&format!("{:?}", c.deepest)));
        }
    }
    rules.dedup();
    let expected = describe_expected(&rules, &tokens);
    let abs = base + pos;
    let found = found_at(full, abs);
    let (message, label) = match (&expected, &found) {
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
    let end = found
        .as_ref()
        .map(|_| abs + token_len(full, abs))
        .unwrap_or(abs);
    let mut d = Diagnostic::new(Code::Syntax, Span::new(file, abs, end), message).with_label(label);
    if let Some(h) = hint(&rules, &tokens, full, abs) {
        d = d.with_help(h);
    }
    if let Some(c) = context {
        d = d.with_note(format!("while parsing {c}"));
    }
    d
}

/// What the innermost rule that failed was reading, from pest's Debug text
/// of the attempt (`Rule(pvar_def)`).
fn context_words(debug: &str) -> Option<&'static str> {
    let name = debug.strip_prefix("Rule(")?.strip_suffix(')')?;
    Some(match name {
        "pvar_def" => "a pvariable declaration",
        "type_def" => "a type definition",
        "cpf_def" => "a cpf",
        "cpfs_section" => "the cpfs section",
        "reward_section" => "the reward",
        "pvar_inst" => "a fluent value",
        "object_def" => "an object list",
        "requirements" => "the requirements",
        "domain" => "a domain block",
        "instance" => "an instance block",
        "non_fluents" => "a non-fluents block",
        "aggregation" => "a quantifier or aggregation",
        "if_expr" => "an if-then-else",
        "switch_expr" => "a switch",
        "distribution" | "typed_distribution" | "plain_distribution" => "a distribution",
        "func_call" => "a function call",
        "pvar" | "pvar_args" => "a fluent reference",
        _ => return None,
    })
}

/// A word, number or single character at `pos`, in backticks.
fn found_at(text: &str, pos: usize) -> Option<String> {
    if pos >= text.len() {
        return None;
    }
    let n = token_len(text, pos);
    Some(format!("`{}`", &text[pos..pos + n]))
}

fn token_len(text: &str, pos: usize) -> usize {
    let rest = &text[pos.min(text.len())..];
    let mut chars = rest.char_indices();
    match chars.next() {
        None => 0,
        Some((_, c)) if c.is_alphanumeric() || c == '?' || c == '@' || c == '$' || c == '.' => rest
            .char_indices()
            .skip(1)
            .find(|(_, c)| !(c.is_alphanumeric() || *c == '_' || *c == '-' || *c == '.'))
            .map(|(i, _)| i)
            .unwrap_or(rest.len()),
        Some((_, c)) => c.len_utf8(),
    }
}

fn rule_words(r: Rule) -> Option<&'static str> {
    Some(match r {
        Rule::ident => "a name",
        Rule::var => "a variable such as `?x`",
        Rule::enum_val => "an enum value such as `@a`",
        Rule::object => "an object such as `$o`",
        Rule::real | Rule::int | Rule::signed_number => "a number",
        Rule::expr
        | Rule::paren
        | Rule::bracket
        | Rule::aggregation
        | Rule::if_expr
        | Rule::switch_expr
        | Rule::distribution
        | Rule::func_call
        | Rule::pvar
        | Rule::op_not
        | Rule::op_neg
        | Rule::op_pos => "an expression",
        Rule::literal => "a value",
        Rule::pvar_kind => "a fluent kind (`state-fluent`, `action-fluent`, `non-fluent`, `interm-fluent`, `observ-fluent`)",
        Rule::cpf_def => "a cpf such as `p'(?x) = ...;`",
        Rule::type_def => "a type definition",
        Rule::pvar_def => "a pvariable declaration",
        Rule::pvar_inst => "a fluent value such as `p(a) = true;`",
        Rule::object_def => "an object list such as `t : {a, b};`",
        Rule::domain | Rule::non_fluents | Rule::instance => {
            "a `domain`, `non-fluents` or `instance` block"
        }
        Rule::EOI => "the end of the file",
        Rule::op_equiv
        | Rule::op_imply
        | Rule::op_neq
        | Rule::op_eq
        | Rule::op_le
        | Rule::op_ge
        | Rule::op_lt
        | Rule::op_gt
        | Rule::op_and
        | Rule::op_or
        | Rule::op_add
        | Rule::op_sub
        | Rule::op_mul
        | Rule::op_div => "an operator",
        Rule::requirements => "`requirements`",
        Rule::types_section => "`types`",
        Rule::pvariables_section => "`pvariables`",
        Rule::cpfs_section => "`cpfs`",
        Rule::reward_section => "`reward`",
        Rule::sac_section => "`state-action-constraints`",
        Rule::precond_section => "`action-preconditions`",
        Rule::invariant_section => "`state-invariants`",
        Rule::objects_section => "`objects`",
        Rule::domain_ref => "`domain = ...;`",
        Rule::nf_values => "`non-fluents { ... }`",
        Rule::nf_ref => "`non-fluents = ...;`",
        Rule::init_state => "`init-state`",
        Rule::max_nondef => "`max-nondef-actions`",
        Rule::horizon => "`horizon`",
        Rule::discount => "`discount`",
        Rule::default_opt => "`default = ...`",
        Rule::level_opt => "`level = ...`",
        Rule::switch_case => "`case`",
        Rule::typed_var => "a typed variable such as `?x : t`",
        Rule::dist_case => "a case such as `@a : 0.5`",
        Rule::object_name => "an object name",
        Rule::inst_arg => "an object name",
        Rule::true_kw | Rule::false_kw => "`true` or `false`",
        Rule::then_kw => "`then`",
        Rule::else_kw => "`else`",
        Rule::pos_inf | Rule::neg_inf => "`pos-inf` or `neg-inf`",
        Rule::terminate_when => "`terminate-when (...)`",
        Rule::prime => "`'`",
        _ => return None,
    })
}

const OPERATOR_TOKENS: &[&str] = &[
    "<=>", "=>", "~=", "==", "<=", ">=", "<", ">", "^", "&", "|", "+", "-", "*", "/",
];

fn describe_expected(rules: &[Rule], tokens: &[String]) -> Option<String> {
    let mut items: Vec<String> = Vec::new();
    let mut push = |s: String| {
        if !items.contains(&s) {
            items.push(s);
        }
    };
    let mut saw_operator = false;
    for t in tokens {
        if OPERATOR_TOKENS.contains(&t.as_str()) {
            saw_operator = true;
        } else if t == "~" || t == "!" {
            // `~` starts an expression.
        } else {
            push(format!("`{t}`"));
        }
    }
    for r in rules {
        if let Some(w) = rule_words(*r) {
            if w == "an operator" {
                saw_operator = true;
            } else {
                push(w.to_string());
            }
        }
    }
    if saw_operator {
        push("an operator".to_string());
    }
    match items.len() {
        0 => None,
        1 => Some(items.remove(0)),
        _ => {
            let last = items.pop().unwrap_or_default();
            Some(format!("{} or {}", items.join(", "), last))
        }
    }
}

fn hint(rules: &[Rule], tokens: &[String], text: &str, pos: usize) -> Option<String> {
    let rest = &text[pos.min(text.len())..];
    let wants = |t: &str| tokens.iter().any(|x| x == t);
    if rest.starts_with('=')
        && !rest.starts_with("==")
        && !rest.starts_with("=>")
        && (rules.contains(&Rule::op_eq) || wants("=="))
    {
        return Some("comparison is written `==`; a single `=` only defines a value".into());
    }
    if rest.starts_with("!=") {
        return Some("inequality is written `~=`".into());
    }
    if rest.starts_with("&&") || rest.starts_with("||") {
        return Some("conjunction is `^` (or `&`) and disjunction is `|`".into());
    }
    if wants(";") {
        return Some("every definition, and every section, ends with `;`".into());
    }
    if wants("}") || wants(")") || wants("]") {
        return Some("check that every bracket opened here is closed".into());
    }
    if rules.contains(&Rule::EOI) {
        return Some("a file holds only `domain`, `non-fluents` and `instance` blocks".into());
    }
    if rules.contains(&Rule::pvar_kind) {
        return Some("write the fluent kind first, then its range: `{ state-fluent, bool, default = false }`".into());
    }
    None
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

    fn domain(&mut self, p: P) -> Domain {
        let span = self.span(&p);
        let mut it = p.into_inner();
        it.next(); // keyword
        let name = self.ident(it.next().expect("grammar: domain name"));
        let mut d = Domain {
            name,
            span,
            ..Domain::default()
        };
        let mut seen_cpfs = false;
        for s in it {
            let sspan = self.span(&s);
            match s.as_rule() {
                Rule::requirements => {
                    let reqs: Vec<Ident> = s
                        .into_inner()
                        .filter(|x| x.as_rule() == Rule::ident)
                        .map(|x| self.ident(x))
                        .collect();
                    if d.requirements.is_some() {
                        self.dup_section(sspan, "requirements");
                    }
                    d.requirements.get_or_insert_with(Vec::new).extend(reqs);
                }
                Rule::types_section => {
                    for t in s.into_inner().filter(|x| x.as_rule() == Rule::type_def) {
                        let tspan = self.span(&t);
                        let mut ti = t.into_inner();
                        let name = self.ident(ti.next().expect("grammar: type name"));
                        let k = ti.next().expect("grammar: type kind");
                        let kind = match k.as_rule() {
                            Rule::object_kw => TypeDefKind::Object,
                            Rule::enum_def => TypeDefKind::Enum(
                                k.into_inner().map(|v| self.enum_ident(v)).collect(),
                            ),
                            _ => TypeDefKind::Sub(self.ident(k)),
                        };
                        d.types.push(TypeDef {
                            name,
                            kind,
                            span: tspan,
                        });
                    }
                }
                Rule::pvariables_section => {
                    for v in s.into_inner().filter(|x| x.as_rule() == Rule::pvar_def) {
                        if let Some(def) = self.pvar_def(v) {
                            d.pvariables.push(def);
                        }
                    }
                }
                Rule::cpfs_section => {
                    let mut si = s.into_inner();
                    let kw = si.next().expect("grammar: cpfs keyword");
                    let kwd = if kw.as_str() == "cdfs" {
                        CpfsKeyword::Cdfs
                    } else {
                        CpfsKeyword::Cpfs
                    };
                    if seen_cpfs && kwd != d.cpfs_keyword {
                        self.dup_section(sspan, "cpfs");
                    }
                    seen_cpfs = true;
                    d.cpfs_keyword = kwd;
                    for c in si {
                        let cspan = self.span(&c);
                        let mut ci = c.into_inner();
                        let head = self.pvar(ci.next().expect("grammar: cpf head"), 0);
                        let expr = self.expr(ci.next().expect("grammar: cpf body"), 0);
                        d.cpfs.push(Cpf {
                            head,
                            expr,
                            span: cspan,
                        });
                    }
                }
                Rule::reward_section => {
                    let mut si = s.into_inner();
                    si.next();
                    let e = self.expr(si.next().expect("grammar: reward expr"), 0);
                    if d.reward.is_some() {
                        self.dup_section(sspan, "reward");
                    }
                    d.reward = Some(e);
                }
                Rule::sac_section | Rule::precond_section | Rule::invariant_section => {
                    let rule = s.as_rule();
                    let exprs: Vec<Expr> = s
                        .into_inner()
                        .filter(|x| x.as_rule() == Rule::expr)
                        .map(|x| self.expr(x, 0))
                        .collect();
                    let target = match rule {
                        Rule::sac_section => &mut d.state_action_constraints,
                        Rule::precond_section => &mut d.action_preconditions,
                        _ => &mut d.state_invariants,
                    };
                    target.extend(exprs);
                }
                Rule::objects_section => {
                    let objs = self.objects_section(s);
                    d.objects.extend(objs);
                }
                _ => {}
            }
        }
        d
    }

    fn enum_ident(&self, p: P) -> Ident {
        let span = self.span(&p);
        Ident {
            name: p.as_str().trim_start_matches('@').to_string(),
            span,
        }
    }

    fn pvar_def(&mut self, p: P) -> Option<PVarDef> {
        let span = self.span(&p);
        let mut it = p.into_inner();
        let name = self.ident(it.next()?);
        let mut params = Vec::new();
        let mut next = it.next()?;
        if next.as_rule() == Rule::param_types {
            params = next.into_inner().map(|x| self.ident(x)).collect();
            next = it.next()?;
        }
        let kind_span = self.span(&next);
        let kind = FluentKind::from_keyword(next.as_str())?;
        let range = self.ident(it.next()?);
        let mut def = PVarDef {
            name,
            params,
            kind,
            kind_span,
            range,
            default: None,
            level: None,
            span,
        };
        for o in it {
            let ospan = self.span(&o);
            match o.as_rule() {
                Rule::default_opt => {
                    let lit = o.into_inner().nth(1).map(|l| self.literal(l));
                    if def.default.is_some() {
                        self.dup_section(ospan, "default");
                    }
                    def.default = lit;
                }
                Rule::level_opt => {
                    if let Some(l) = o.into_inner().nth(1) {
                        let lspan = self.span(&l);
                        let n = self.int(&l);
                        if def.level.is_some() {
                            self.dup_section(ospan, "level");
                        }
                        def.level = Some((n, lspan));
                    }
                }
                _ => {}
            }
        }
        Some(def)
    }

    fn int(&mut self, p: &P) -> i64 {
        match p.as_str().parse::<i64>() {
            Ok(n) => n,
            Err(_) => {
                let span = self.span(p);
                self.diags.push(
                    Diagnostic::new(Code::LiteralRange, span, "integer literal is too large")
                        .with_label("does not fit in 64 bits")
                        .with_help("integers range from -9223372036854775808 to 9223372036854775807; write a real (`1.0e20`) for larger values"),
                );
                0
            }
        }
    }

    fn real(&mut self, p: &P) -> f64 {
        let v: f64 = p.as_str().parse().unwrap_or(f64::NAN);
        if !v.is_finite() {
            let span = self.span(p);
            self.diags.push(
                Diagnostic::new(Code::LiteralRange, span, "real literal is out of range")
                    .with_label("not a finite number")
                    .with_help("write `pos-inf` or `neg-inf` for infinities"),
            );
            return 0.0;
        }
        v
    }

    fn literal(&mut self, p: P) -> Literal {
        // `literal` wraps one alternative; `switch_pattern` likewise.
        let span = self.span(&p);
        let inner = p.into_inner().next();
        let kind = match inner {
            None => LitKind::Bool(true),
            Some(x) => match x.as_rule() {
                Rule::true_kw => LitKind::Bool(true),
                Rule::false_kw => LitKind::Bool(false),
                Rule::pos_inf => LitKind::PosInf,
                Rule::neg_inf => LitKind::NegInf,
                Rule::enum_val => LitKind::Enum(x.as_str()[1..].to_string()),
                Rule::object => LitKind::Object(x.as_str()[1..].to_string()),
                Rule::ident => LitKind::Name(x.as_str().to_string()),
                Rule::signed_number => {
                    let mut neg = false;
                    let mut kind = LitKind::Int(0);
                    for y in x.into_inner() {
                        match y.as_rule() {
                            Rule::neg_sign => neg = true,
                            Rule::int => {
                                let txt = if neg {
                                    format!("-{}", y.as_str())
                                } else {
                                    y.as_str().to_string()
                                };
                                kind = match txt.parse::<i64>() {
                                    Ok(n) => LitKind::Int(n),
                                    Err(_) => LitKind::Int(self.int(&y)),
                                };
                            }
                            Rule::real => {
                                let v = self.real(&y);
                                kind = LitKind::Real(if neg { -v } else { v });
                            }
                            _ => {}
                        }
                    }
                    kind
                }
                _ => LitKind::Name(x.as_str().to_string()),
            },
        };
        Literal { kind, span }
    }

    fn objects_section(&mut self, p: P) -> Vec<ObjectsDef> {
        p.into_inner()
            .filter(|x| x.as_rule() == Rule::object_def)
            .map(|o| {
                let span = self.span(&o);
                let mut it = o.into_inner();
                let ty = self.ident(it.next().expect("grammar: object type"));
                let objects = it
                    .map(|n| {
                        let span = self.span(&n);
                        Ident {
                            name: n.as_str().trim_start_matches('$').to_string(),
                            span,
                        }
                    })
                    .collect();
                ObjectsDef { ty, objects, span }
            })
            .collect()
    }

    fn pvar_insts(&mut self, p: P) -> Vec<PVarInst> {
        p.into_inner()
            .filter(|x| x.as_rule() == Rule::pvar_inst)
            .map(|x| self.pvar_inst(x))
            .collect()
    }

    fn pvar_inst(&mut self, p: P) -> PVarInst {
        let span = self.span(&p);
        let mut inst = PVarInst {
            name: Ident::default(),
            negated: false,
            args: None,
            value: None,
            span,
        };
        for x in p.into_inner() {
            match x.as_rule() {
                Rule::neg_flag => inst.negated = true,
                Rule::ident => inst.name = self.ident(x),
                Rule::inst_args => {
                    let args = x
                        .into_inner()
                        .map(|a| {
                            let span = self.span(&a);
                            let inner = a.into_inner().next();
                            let kind = match inner {
                                Some(i) if i.as_rule() == Rule::object => {
                                    LitKind::Object(i.as_str()[1..].to_string())
                                }
                                Some(i) if i.as_rule() == Rule::enum_val => {
                                    LitKind::Enum(i.as_str()[1..].to_string())
                                }
                                Some(i) => LitKind::Name(i.as_str().to_string()),
                                None => LitKind::Name(String::new()),
                            };
                            Literal { kind, span }
                        })
                        .collect();
                    inst.args = Some(args);
                }
                Rule::literal => inst.value = Some(self.literal(x)),
                _ => {}
            }
        }
        inst
    }

    fn non_fluents(&mut self, p: P) -> NonFluents {
        let span = self.span(&p);
        let mut it = p.into_inner();
        it.next();
        let name = self.ident(it.next().expect("grammar: non-fluents name"));
        let mut nf = NonFluents {
            name,
            span,
            ..NonFluents::default()
        };
        for s in it {
            let sspan = self.span(&s);
            match s.as_rule() {
                Rule::domain_ref => {
                    let id = self.ident(s.into_inner().nth(1).expect("grammar: domain name"));
                    if nf.domain.is_some() {
                        self.dup_section(sspan, "domain");
                    }
                    nf.domain = Some(id);
                }
                Rule::objects_section => {
                    let o = self.objects_section(s);
                    nf.objects.extend(o);
                }
                Rule::nf_values => {
                    let v = self.pvar_insts(s);
                    if nf.values.is_some() {
                        self.dup_section(sspan, "non-fluents");
                    }
                    nf.values.get_or_insert_with(Vec::new).extend(v);
                }
                _ => {}
            }
        }
        nf
    }

    fn instance(&mut self, p: P) -> Instance {
        let span = self.span(&p);
        let mut it = p.into_inner();
        it.next();
        let name = self.ident(it.next().expect("grammar: instance name"));
        let mut inst = Instance {
            name,
            span,
            ..Instance::default()
        };
        for s in it {
            let sspan = self.span(&s);
            match s.as_rule() {
                Rule::domain_ref => {
                    let id = self.ident(s.into_inner().nth(1).expect("grammar: domain name"));
                    if inst.domain.is_some() {
                        self.dup_section(sspan, "domain");
                    }
                    inst.domain = Some(id);
                }
                Rule::nf_ref => {
                    let id = self.ident(s.into_inner().nth(1).expect("grammar: non-fluents name"));
                    if inst.non_fluents.is_some() {
                        self.dup_section(sspan, "non-fluents");
                    }
                    inst.non_fluents = Some(id);
                }
                Rule::objects_section => {
                    let o = self.objects_section(s);
                    inst.objects.extend(o);
                }
                Rule::init_state => {
                    let v = self.pvar_insts(s);
                    if inst.init_state.is_some() {
                        self.dup_section(sspan, "init-state");
                    }
                    inst.init_state.get_or_insert_with(Vec::new).extend(v);
                }
                Rule::max_nondef => {
                    let v = s.into_inner().nth(1).expect("grammar: max-nondef value");
                    let m = match v.as_rule() {
                        Rule::pos_inf => MaxNondef::PosInf,
                        _ => MaxNondef::Int(self.int(&v)),
                    };
                    if inst.max_nondef_actions.is_some() {
                        self.dup_section(sspan, "max-nondef-actions");
                    }
                    inst.max_nondef_actions = Some((m, sspan));
                }
                Rule::horizon => {
                    let v = s.into_inner().nth(1).expect("grammar: horizon value");
                    let h = match v.as_rule() {
                        Rule::pos_inf => Horizon::PosInf,
                        Rule::terminate_when => {
                            let e = v
                                .into_inner()
                                .find(|x| x.as_rule() == Rule::expr)
                                .expect("grammar: terminate-when expr");
                            Horizon::TerminateWhen(self.expr(e, 0))
                        }
                        _ => Horizon::Int(self.int(&v)),
                    };
                    if inst.horizon.is_some() {
                        self.dup_section(sspan, "horizon");
                    }
                    inst.horizon = Some((h, sspan));
                }
                Rule::discount => {
                    let v = s.into_inner().nth(1).expect("grammar: discount value");
                    let x = match v.as_rule() {
                        Rule::int => self.int(&v) as f64,
                        _ => self.real(&v),
                    };
                    if inst.discount.is_some() {
                        self.dup_section(sspan, "discount");
                    }
                    inst.discount = Some((x, sspan));
                }
                _ => {}
            }
        }
        inst
    }

    // ------------------------------------------------------------ expressions

    fn too_deep(&mut self, span: Span) -> Expr {
        self.diags.push(
            Diagnostic::new(
                Code::NestingTooDeep,
                span,
                "expression is nested too deeply",
            )
            .with_label(format!("more than {MAX_DEPTH} levels deep"))
            .with_help("split the expression with interm-fluents"),
        );
        Expr {
            kind: ExprKind::Bool(false),
            span,
        }
    }

    /// An `expr` pair: a flat list of prefix operators, operands and infix
    /// operators, folded by precedence.
    fn expr(&mut self, p: P, depth: usize) -> Expr {
        let span = self.span(&p);
        if depth > MAX_DEPTH {
            return self.too_deep(span);
        }
        let items: Vec<P> = p.into_inner().collect();
        let mut pos = 0;
        self.pratt(&items, &mut pos, 0, depth)
    }

    fn pratt(&mut self, items: &[P], pos: &mut usize, min_prec: u8, depth: usize) -> Expr {
        let mut lhs = self.prefix(items, pos, depth);
        let mut chain = 0;
        while let Some(op_pair) = items.get(*pos) {
            chain += 1;
            if chain > MAX_CHAIN {
                let span = self.span(op_pair);
                *pos = items.len();
                return self.too_deep(span);
            }
            let Some(op) = binop(op_pair.as_rule()) else {
                break;
            };
            let prec = op.precedence();
            if prec < min_prec {
                break;
            }
            *pos += 1;
            let rhs = self.pratt(items, pos, prec + 1, depth + 1);
            let span = lhs.span.to(rhs.span);
            lhs = Expr {
                kind: ExprKind::Binary(op, Box::new(lhs), Box::new(rhs)),
                span,
            };
        }
        lhs
    }

    fn prefix(&mut self, items: &[P], pos: &mut usize, depth: usize) -> Expr {
        let Some(p) = items.get(*pos) else {
            // The grammar guarantees an operand after every operator.
            return Expr::new(ExprKind::Bool(false));
        };
        if depth > MAX_DEPTH {
            let span = self.span(p);
            *pos = items.len();
            return self.too_deep(span);
        }
        let span = self.span(p);
        match p.as_rule() {
            Rule::op_not | Rule::op_neg => {
                let (op, prec) = if p.as_rule() == Rule::op_not {
                    (UnOp::Not, NOT_PRECEDENCE)
                } else {
                    (UnOp::Neg, NEG_PRECEDENCE)
                };
                *pos += 1;
                let operand = self.pratt(items, pos, prec + 1, depth + 1);
                let span = span.to(operand.span);
                Expr {
                    kind: ExprKind::Unary(op, Box::new(operand)),
                    span,
                }
            }
            Rule::op_pos => {
                *pos += 1;
                self.pratt(items, pos, NEG_PRECEDENCE + 1, depth + 1)
            }
            _ => {
                *pos += 1;
                self.primary(p.clone(), depth + 1)
            }
        }
    }

    fn primary(&mut self, p: P, depth: usize) -> Expr {
        let span = self.span(&p);
        if depth > MAX_DEPTH {
            return self.too_deep(span);
        }
        let kind = match p.as_rule() {
            Rule::paren | Rule::bracket => {
                let inner = p.into_inner().next().expect("grammar: bracketed expr");
                let mut e = self.expr(inner, depth + 1);
                // The brackets belong to the node, so diagnostics underline them too.
                e.span = span;
                return e;
            }
            Rule::true_kw => ExprKind::Bool(true),
            Rule::false_kw => ExprKind::Bool(false),
            Rule::pos_inf => ExprKind::PosInf,
            Rule::neg_inf => ExprKind::NegInf,
            Rule::int => ExprKind::Int(self.int(&p)),
            Rule::real => ExprKind::Real(self.real(&p)),
            Rule::var => ExprKind::Var(p.as_str()[1..].to_string()),
            Rule::enum_val => ExprKind::Enum(p.as_str()[1..].to_string()),
            Rule::object => ExprKind::Object(p.as_str()[1..].to_string()),
            Rule::pvar => ExprKind::PVar(self.pvar(p, depth)),
            Rule::aggregation => {
                let mut it = p.into_inner();
                let op_text = it.next().expect("grammar: agg op").as_str();
                let op = match op_text.trim_end_matches('_') {
                    "sum" => AggOp::Sum,
                    "prod" => AggOp::Prod,
                    "min" | "minimum" => AggOp::Min,
                    "max" | "maximum" => AggOp::Max,
                    "argmin" => AggOp::Argmin,
                    "argmax" => AggOp::Argmax,
                    "forall" => AggOp::Forall,
                    _ => AggOp::Exists,
                };
                let mut vars = Vec::new();
                let mut body = None;
                for x in it {
                    match x.as_rule() {
                        Rule::typed_var => {
                            let mut ti = x.into_inner();
                            let v = ti.next().expect("grammar: var");
                            let vspan = self.span(&v);
                            let var = Ident {
                                name: v.as_str()[1..].to_string(),
                                span: vspan,
                            };
                            let ty = self.ident(ti.next().expect("grammar: var type"));
                            vars.push(TypedVar { var, ty });
                        }
                        Rule::expr => {
                            self.check_body_extent(&x, op_text, &vars);
                            body = Some(self.expr(x, depth + 1));
                        }
                        _ => {}
                    }
                }
                ExprKind::Aggregation {
                    op,
                    vars,
                    body: Box::new(body.unwrap_or_else(|| Expr::new(ExprKind::Bool(false)))),
                }
            }
            Rule::if_expr => {
                let mut es = p
                    .into_inner()
                    .filter(|x| x.as_rule() == Rule::expr)
                    .map(|x| self.expr(x, depth + 1));
                let cond = es.next().expect("grammar: if cond");
                let then = es.next().expect("grammar: then");
                let otherwise = es.next().expect("grammar: else");
                ExprKind::If {
                    cond: Box::new(cond),
                    then: Box::new(then),
                    otherwise: Box::new(otherwise),
                }
            }
            Rule::switch_expr => {
                let mut scrutinee = None;
                let mut cases = Vec::new();
                for x in p.into_inner() {
                    match x.as_rule() {
                        Rule::expr => scrutinee = Some(self.expr(x, depth + 1)),
                        Rule::switch_case => {
                            let cspan = self.span(&x);
                            let mut pattern = None;
                            let mut body = None;
                            for y in x.into_inner() {
                                match y.as_rule() {
                                    Rule::switch_pattern => pattern = Some(self.literal(y)),
                                    Rule::expr => body = Some(self.expr(y, depth + 1)),
                                    _ => {}
                                }
                            }
                            cases.push(SwitchCase {
                                pattern,
                                body: body.unwrap_or_else(|| Expr::new(ExprKind::Bool(false))),
                                span: cspan,
                            });
                        }
                        _ => {}
                    }
                }
                ExprKind::Switch {
                    scrutinee: Box::new(
                        scrutinee.unwrap_or_else(|| Expr::new(ExprKind::Bool(false))),
                    ),
                    cases,
                }
            }
            Rule::distribution => {
                let d = p.into_inner().next().expect("grammar: distribution");
                let typed = d.as_rule() == Rule::typed_distribution;
                let mut it = d.into_inner();
                let name = it.next().expect("grammar: dist name");
                let Some(kind) = DistKind::from_name(name.as_str()) else {
                    // The grammar names a distribution the table
                    // (`ast::DistKind`) does not have: a bug, which a test
                    // guards against; report it rather than guess.
                    let span = self.span(&name);
                    self.diags.push(
                        Diagnostic::new(
                            Code::Syntax,
                            span,
                            format!("`{}` is not a known distribution", name.as_str()),
                        )
                        .with_help("this is a bug in relplan (grammar and distribution table disagree); please report it"),
                    );
                    return Expr::new(ExprKind::Bool(false));
                };
                let mut type_arg = None;
                let mut args = Vec::new();
                let mut cases = Vec::new();
                for x in it {
                    match x.as_rule() {
                        Rule::ident if typed && type_arg.is_none() => {
                            type_arg = Some(self.ident(x))
                        }
                        Rule::expr => args.push(self.expr(x, depth + 1)),
                        Rule::dist_case => {
                            let mut ci = x.into_inner();
                            let v = ci.next().expect("grammar: case value");
                            let vspan = self.span(&v);
                            let vk = match v.as_rule() {
                                Rule::enum_val => LitKind::Enum(v.as_str()[1..].to_string()),
                                Rule::object => LitKind::Object(v.as_str()[1..].to_string()),
                                _ => LitKind::Name(v.as_str().to_string()),
                            };
                            let prob = self.expr(ci.next().expect("grammar: case prob"), depth + 1);
                            cases.push(DistCase {
                                value: Literal {
                                    kind: vk,
                                    span: vspan,
                                },
                                prob,
                            });
                        }
                        _ => {}
                    }
                }
                ExprKind::Dist {
                    kind,
                    type_arg,
                    args,
                    cases,
                }
            }
            Rule::func_call => {
                let mut it = p.into_inner();
                let func = self.ident(it.next().expect("grammar: function name"));
                let args = it.map(|x| self.expr(x, depth + 1)).collect();
                ExprKind::Call { func, args }
            }
            _ => ExprKind::Bool(false),
        };
        Expr { kind, span }
    }

    /// Warns about `sum_{?x : t} [a] + b`: the brackets look like they close
    /// the body, but the body runs on to the end of the expression (rddlsim
    /// and pyRDDLGym both read it as `sum_{?x : t} ([a] + b)`).
    fn check_body_extent(&mut self, body: &P, op_text: &str, vars: &[TypedVar]) {
        let mut items = body.clone().into_inner();
        let Some(first) = items.next() else { return };
        if !matches!(first.as_rule(), Rule::bracket | Rule::paren) {
            return;
        }
        let Some(op) = items.next() else { return };
        if binop(op.as_rule()).is_none() {
            return;
        }
        // When what follows uses a bound variable, the long body is needed
        // (IPPC traffic: `exists_{?c2 : cell} (...) ^ FLOWS-INTO-CELL(?c2, ?c)`).
        let bound: Vec<&str> = vars.iter().map(|v| v.var.name.as_str()).collect();
        let uses_bound = items
            .clone()
            .flat_map(|p| p.into_inner().flatten())
            .chain(items.clone())
            .any(|p| p.as_rule() == Rule::var && bound.contains(&&p.as_str()[1..]));
        if uses_bound {
            return;
        }
        let (open, close) = if first.as_rule() == Rule::bracket {
            ("[", "]")
        } else {
            ("(", ")")
        };
        let op_span = self.span(&op);
        let body_span = self.span(body);
        let agg = op_text.trim_end_matches('_');
        self.diags.push(
            Diagnostic::new(
                Code::AggregationExtent,
                op_span,
                format!("the body of this `{agg}_` does not end at the `{close}`: it takes in `{}` and what follows", op.as_str()),
            )
            .with_label("still inside the body")
            .with_secondary(body_span, "the whole body")
            .with_help(format!(
                "quantifiers and aggregations bind loosest; to end the body at the `{close}`, bracket the whole aggregation: `{open}{agg}_{{...}} ...{close} {} ...`",
                op.as_str()
            )),
        );
    }

    fn pvar(&mut self, p: P, depth: usize) -> PVarExpr {
        let span = self.span(&p);
        let mut it = p.into_inner();
        let name = self.ident(it.next().expect("grammar: fluent name"));
        let mut primed = false;
        let mut args = None;
        for x in it {
            match x.as_rule() {
                Rule::prime => primed = true,
                Rule::pvar_args => {
                    args = Some(x.into_inner().map(|a| self.expr(a, depth + 1)).collect());
                }
                _ => {}
            }
        }
        PVarExpr {
            name,
            primed,
            args,
            span,
        }
    }
}

fn binop(r: Rule) -> Option<BinOp> {
    Some(match r {
        Rule::op_equiv => BinOp::Equiv,
        Rule::op_imply => BinOp::Imply,
        Rule::op_or => BinOp::Or,
        Rule::op_and => BinOp::And,
        Rule::op_eq => BinOp::Eq,
        Rule::op_neq => BinOp::Neq,
        Rule::op_lt => BinOp::Lt,
        Rule::op_le => BinOp::Le,
        Rule::op_gt => BinOp::Gt,
        Rule::op_ge => BinOp::Ge,
        Rule::op_add => BinOp::Add,
        Rule::op_sub => BinOp::Sub,
        Rule::op_mul => BinOp::Mul,
        Rule::op_div => BinOp::Div,
        _ => return None,
    })
}
