//! Syntax errors in words: what the parse expected where it failed, what
//! it found there, a hint for the usual slips, and the rule it was in.

use super::*;
use crate::pest_error;

/// Turns a pest error into a diagnostic that names what was expected in
/// words. The chunk is re-parsed with pest's error detail switched on to learn
/// the literal tokens it wanted.
pub(super) fn syntax_error(
    file: FileId,
    full: &str,
    base: usize,
    chunk: &str,
    err: pest::error::Error<Rule>,
) -> Diagnostic {
    let detailed = pest_error::detailed(|| RddlParser::parse(Rule::file, chunk));
    // Comments and character ranges (`a..z`) say nothing useful to a user;
    // nor does the `.` of rddlsim's struct member access, which relplan
    // only recognises in order to refuse it.
    let tried = pest_error::attempt(&err, detailed, |t| {
        t == "//" || t == "/*" || t == "." || (t.chars().count() == 4 && t.contains(".."))
    });
    let context = tried.deepest.as_deref().and_then(context_words);
    let expected = describe_expected(&tried.rules, &tried.tokens);
    let abs = base + tried.pos;
    let found = found_at(full, abs);
    let end = found
        .as_ref()
        .map(|_| abs + token_len(full, abs))
        .unwrap_or(abs);
    let mut d = pest_error::diagnostic((file, abs, end), expected.as_deref(), found.as_deref());
    // A `;` missing at the end of a line: point at the end of the line
    // that lacks it, as rustc does, not at the next line's first token.
    if expected.as_deref().is_some_and(|e| e.contains("`;`")) {
        let mut before = full[..abs.min(full.len())].trim_end();
        // Past line comments (`}  // note`) and lines that are only comments.
        loop {
            let line_start = before.rfind('\n').map_or(0, |i| i + 1);
            match before[line_start..].find("//") {
                Some(c) => before = before[..line_start + c].trim_end(),
                None => break,
            }
        }
        if !before.is_empty() && full[before.len()..abs].contains('\n') {
            let last = before.len() - before.chars().next_back().map_or(1, char::len_utf8);
            d.span = Span::new(file, last, before.len());
            d.label = Some("expected `;` after this".into());
        }
    }
    if let Some(h) = hint(&tried.rules, &tried.tokens, full, abs) {
        d = d.with_help(h);
    }
    if let Some(c) = context {
        d = d.with_note(format!("while parsing {c}"));
    }
    d
}

/// What the innermost rule that failed was reading, from pest's Debug text
/// of the attempt (`Rule(pvar_def)`).
pub(super) fn context_words(debug: &str) -> Option<&'static str> {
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
pub(super) fn found_at(text: &str, pos: usize) -> Option<String> {
    if pos >= text.len() {
        return None;
    }
    let n = token_len(text, pos);
    Some(format!("`{}`", &text[pos..pos + n]))
}

pub(super) fn token_len(text: &str, pos: usize) -> usize {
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

pub(super) fn rule_words(r: Rule) -> Option<&'static str> {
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

pub(super) const OPERATOR_TOKENS: &[&str] = &[
    "<=>", "=>", "~=", "==", "<=", ">=", "<", ">", "^", "&", "|", "+", "-", "*", "/",
];

pub(super) fn describe_expected(rules: &[Rule], tokens: &[String]) -> Option<String> {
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
    pest_error::or_list(&items)
}

pub(super) fn hint(rules: &[Rule], tokens: &[String], text: &str, pos: usize) -> Option<String> {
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
