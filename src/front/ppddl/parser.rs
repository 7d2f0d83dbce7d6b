//! PPDDL text to the tree of [`super::ast`], through `grammar/ppddl.pest`.
//!
//! Parsing never panics: a file that does not parse is cut at its top-level
//! parentheses and each definition parsed alone, so every broken definition
//! gets its own error and the good ones still reach the checker.

use super::ast::*;
use crate::diag::{Code, Diagnostic, Diagnostics};
use crate::pest_error;
use crate::source::{FileId, Span};
use pest::iterators::Pair;
use pest::Parser as _;

#[derive(pest_derive::Parser)]
#[grammar = "../../grammar/ppddl.pest"]
pub struct PpddlParser;

type P<'i> = Pair<'i, Rule>;

/// Deepest nesting the builder accepts; pest itself recurses per level, so
/// the text is measured before it is parsed.
pub const MAX_DEPTH: usize = 400;

/// Parses one file; syntax errors go to `diags`.
pub fn parse_file(file: FileId, text: &str, diags: &mut Diagnostics) -> PddlFile {
    if let Some(pos) = too_deep(text) {
        diags.push(
            Diagnostic::new(
                Code::NestingTooDeep,
                Span::new(file, pos, pos + 1),
                format!("parentheses nested more than {MAX_DEPTH} deep"),
            )
            .with_label("too deep here"),
        );
        return PddlFile::default();
    }
    match PpddlParser::parse(Rule::file, text) {
        Ok(mut pairs) => {
            let b = Builder { file, base: 0 };
            b.file(pairs.next().expect("file rule"))
        }
        Err(_) => {
            let mut out = PddlFile::default();
            for (lo, hi) in split_definitions(text) {
                let chunk = &text[lo..hi];
                match PpddlParser::parse(Rule::file, chunk) {
                    Ok(mut pairs) => {
                        let b = Builder { file, base: lo };
                        let f = b.file(pairs.next().expect("file rule"));
                        out.definitions.extend(f.definitions);
                    }
                    Err(e) => diags.push(syntax_error(file, text, lo, chunk, e)),
                }
            }
            out
        }
    }
}

/// Byte offset of the first parenthesis nested deeper than [`MAX_DEPTH`].
/// Adds a repeated section's typed list to the one before. Names left
/// untyped at the end of the earlier list are of type `object`; once more
/// groups follow, that is written out, or one list would read them as of
/// the next group's type.
fn merge_typed(into: &mut Option<Vec<Typed>>, more: Vec<Typed>) {
    let list = into.get_or_insert_with(Vec::new);
    if let Some(last) = list.last_mut() {
        if last.ty.is_none() && !more.is_empty() {
            let span = last.names.first().map_or(Span::default(), |n| n.span);
            last.ty = Some(TypeSpec::Name(Ident {
                name: "object".into(),
                span,
            }));
        }
    }
    list.extend(more);
}

fn too_deep(text: &str) -> Option<usize> {
    let mut depth = 0usize;
    let mut in_comment = false;
    for (i, c) in text.bytes().enumerate() {
        match c {
            b'\n' => in_comment = false,
            _ if in_comment => {}
            b';' => in_comment = true,
            b'(' => {
                depth += 1;
                if depth > MAX_DEPTH {
                    return Some(i);
                }
            }
            b')' => depth = depth.saturating_sub(1),
            _ => {}
        }
    }
    None
}

/// The top-level parenthesised chunks of a text (comments skipped), plus
/// any text outside them that is not blank, as chunks of their own.
pub fn split_definitions(text: &str) -> Vec<(usize, usize)> {
    let bytes = text.as_bytes();
    let mut chunks = Vec::new();
    let mut depth = 0usize;
    let mut start = None::<usize>;
    let mut junk = None::<usize>;
    let mut i = 0;
    while i < bytes.len() {
        let c = bytes[i];
        if c == b';' {
            while i < bytes.len() && bytes[i] != b'\n' {
                i += 1;
            }
            continue;
        }
        match c {
            b'(' => {
                if depth == 0 {
                    if let Some(j) = junk.take() {
                        chunks.push((j, i));
                    }
                    start = Some(i);
                }
                depth += 1;
            }
            b')' => {
                if depth == 0 {
                    junk.get_or_insert(i);
                } else {
                    depth -= 1;
                    if depth == 0 {
                        if let Some(s) = start.take() {
                            chunks.push((s, i + 1));
                        }
                    }
                }
            }
            c if depth == 0 && !c.is_ascii_whitespace() => {
                junk.get_or_insert(i);
            }
            _ => {}
        }
        i += 1;
    }
    if let Some(s) = start {
        chunks.push((s, text.len()));
    }
    if let Some(j) = junk {
        chunks.push((j, text.len()));
    }
    chunks.sort();
    chunks
}

fn rule_words(r: Rule) -> Option<&'static str> {
    use Rule::*;
    Some(match r {
        name => "a name",
        variable => "a variable",
        number | quantity | rational => "a number",
        requirement => "a requirement such as `:typing`",
        kw_define => "`define`",
        kw_domain | kw_problem => "`domain` or `problem`",
        domain | problem => "`(define ...)`",
        requirements | types | constants | predicates | functions | action => {
            "a domain section (`:requirements`, `:types`, `:constants`, `:predicates`, `:functions`, `:action`)"
        }
        objects | init | goal | goal_reward | metric | horizon | discount => {
            "a problem section (`:objects`, `:init`, `:goal`, `:goal-reward`, `:metric`)"
        }
        parameters | precondition | effect => "`:parameters`, `:precondition`, `:effect` or `)`",
        kw_pdomain => "`(:domain NAME)`",
        gd_and | gd_or | gd_not | gd_imply | gd_forall | gd_exists | gd_eq => "a condition",
        atom => "an atom `(predicate args...)`",
        eff_and | eff_not | eff_forall | eff_when | eff_prob | eff_increase | eff_decrease => {
            "an effect"
        }
        outcome => "a probability and its outcome",
        fluent => "a numeric fluent such as `(reward)`",
        type_spec | either => "a type",
        var_group | typed_vars => "a variable",
        name_group | typed_names => "a name",
        skeleton => "a declaration `(name ?x - type)`",
        empty => "`()`",
        EOI => "the end of the file",
        kw_maximize | kw_minimize => "`maximize` or `minimize`",
        _ => return None,
    })
}

fn syntax_error(
    file: FileId,
    full: &str,
    base: usize,
    chunk: &str,
    err: pest::error::Error<Rule>,
) -> Diagnostic {
    // pest's error names rules only; re-parsing with error detail on also
    // gives the literal tokens (`)`) and the true farthest position.
    let detailed = pest_error::detailed(|| PpddlParser::parse(Rule::file, chunk));
    let tried = pest_error::attempt(&err, detailed, |t| t == ";" || t.contains(".."));
    let mut words: Vec<String> = Vec::new();
    for t in &tried.tokens {
        // Keyword literals are spelled as the grammar's case-insensitive
        // strings; only the parentheses read well as they are.
        let w = if t == ")" || t == "(" {
            format!("`{t}`")
        } else {
            continue;
        };
        if !words.contains(&w) {
            words.push(w);
        }
    }
    let mut named: Vec<String> = Vec::new();
    for r in &tried.rules {
        if let Some(w) = rule_words(*r) {
            let w = w.to_string();
            if !named.contains(&w) {
                named.push(w);
            }
        }
    }
    if !named.is_empty() {
        // Every rule named starts with `(`; saying so adds nothing.
        words.retain(|w| w != "`(`");
    }
    // Rules first, then the closing parenthesis.
    named.extend(words);
    let words = named;
    let abs = base + tried.pos;
    let n = token_len(full, abs);
    let found = if abs >= full.len() {
        None
    } else {
        Some(format!("`{}`", &full[abs..abs + n]))
    };
    let expected = pest_error::or_list(&words);
    let mut d = pest_error::diagnostic((file, abs, abs + n), expected.as_deref(), found.as_deref());
    let rest = &full[abs.min(full.len())..];
    let help = if rest.starts_with(|c: char| c.is_ascii_digit())
        && words.iter().any(|w| w.contains("section"))
    {
        Some("a number cannot stand here; is it left over from an edit?")
    } else if found.is_none() {
        Some("check that every parenthesis opened is closed")
    } else if rest.starts_with(')') {
        Some("this closes a list early, or is one parenthesis too many")
    } else if rest.starts_with('(') && words.iter().any(|w| w.contains("name")) {
        Some("a name was expected, not a list; check the parentheses around it")
    } else {
        None
    };
    if let Some(h) = help {
        d = d.with_help(h);
    }
    d
}

fn token_len(text: &str, pos: usize) -> usize {
    let rest = &text[pos.min(text.len())..];
    match rest.chars().next() {
        None => 0,
        Some(c) if c.is_alphanumeric() || c == '?' || c == ':' || c == '.' => rest
            .char_indices()
            .skip(1)
            .find(|(_, c)| {
                !(c.is_alphanumeric() || *c == '_' || *c == '-' || *c == '.' || *c == '/')
            })
            .map(|(i, _)| i)
            .unwrap_or(rest.len()),
        Some(c) => c.len_utf8(),
    }
}

struct Builder {
    file: FileId,
    base: usize,
}

impl Builder {
    fn span(&self, p: &P) -> Span {
        let s = p.as_span();
        Span::new(self.file, self.base + s.start(), self.base + s.end())
    }

    fn ident(&self, p: P) -> Ident {
        Ident {
            name: p.as_str().to_ascii_lowercase(),
            span: self.span(&p),
        }
    }

    fn file(&self, p: P) -> PddlFile {
        let mut out = PddlFile::default();
        for d in p.into_inner() {
            match d.as_rule() {
                Rule::domain => out.definitions.push(Definition::Domain(self.domain(d))),
                Rule::problem => out.definitions.push(Definition::Problem(self.problem(d))),
                _ => {}
            }
        }
        out
    }

    fn names(&self, p: P) -> Vec<Ident> {
        p.into_inner()
            .filter(|x| x.as_rule() == Rule::requirement || x.as_rule() == Rule::name)
            .map(|x| self.ident(x))
            .collect()
    }

    fn type_spec(&self, p: P) -> TypeSpec {
        let inner = p.into_inner().next().expect("type_spec has one child");
        match inner.as_rule() {
            Rule::either => TypeSpec::Either(
                inner
                    .into_inner()
                    .filter(|x| x.as_rule() == Rule::name)
                    .map(|x| self.ident(x))
                    .collect(),
            ),
            _ => TypeSpec::Name(self.ident(inner)),
        }
    }

    /// `typed_names` or `typed_vars`.
    fn typed(&self, p: P) -> Vec<Typed> {
        let mut out = Vec::new();
        for g in p.into_inner() {
            let mut names = Vec::new();
            let mut ty = None;
            for x in g.into_inner() {
                match x.as_rule() {
                    Rule::type_spec => ty = Some(self.type_spec(x)),
                    _ => names.push(self.ident(x)),
                }
            }
            out.push(Typed { names, ty });
        }
        out
    }

    fn domain(&self, p: P) -> Domain {
        let span = self.span(&p);
        let mut d = Domain {
            span,
            ..Domain::default()
        };
        for x in p.into_inner() {
            match x.as_rule() {
                Rule::name => d.name = self.ident(x),
                Rule::requirements => d
                    .requirements
                    .get_or_insert_with(Vec::new)
                    .extend(self.names(x)),
                Rule::types => {
                    let t = self.typed(x.into_inner().nth(1).expect("typed list"));
                    merge_typed(&mut d.types, t)
                }
                Rule::constants => {
                    let t = self.typed(x.into_inner().nth(1).expect("typed list"));
                    merge_typed(&mut d.constants, t)
                }
                Rule::predicates => {
                    let v: Vec<Skeleton> = x
                        .into_inner()
                        .filter(|s| s.as_rule() == Rule::skeleton)
                        .map(|s| self.skeleton(s))
                        .collect();
                    d.predicates.get_or_insert_with(Vec::new).extend(v)
                }
                Rule::functions => {
                    let v: Vec<Skeleton> = x
                        .into_inner()
                        .filter(|s| s.as_rule() == Rule::skeleton)
                        .map(|s| self.skeleton(s))
                        .collect();
                    d.functions.get_or_insert_with(Vec::new).extend(v)
                }
                Rule::action => d.actions.push(self.action(x)),
                _ => {}
            }
        }
        d
    }

    fn skeleton(&self, p: P) -> Skeleton {
        let span = self.span(&p);
        let mut it = p.into_inner();
        let name = self.ident(it.next().expect("skeleton name"));
        let params = it.next().map(|t| self.typed(t)).unwrap_or_default();
        Skeleton { name, params, span }
    }

    fn action(&self, p: P) -> Action {
        let span = self.span(&p);
        let mut a = Action {
            name: Ident::default(),
            params: None,
            precondition: None,
            effect: None,
            span,
        };
        for x in p.into_inner() {
            match x.as_rule() {
                Rule::name => a.name = self.ident(x),
                Rule::parameters => {
                    a.params = Some(self.typed(x.into_inner().nth(1).expect("typed vars")))
                }
                Rule::precondition => {
                    let body = x.into_inner().nth(1).expect("precondition body");
                    a.precondition = Some(match body.as_rule() {
                        Rule::empty => None,
                        _ => Some(self.gd(body)),
                    });
                }
                Rule::effect => {
                    let body = x.into_inner().nth(1).expect("effect body");
                    a.effect = Some(match body.as_rule() {
                        Rule::empty => None,
                        _ => Some(self.eff(body)),
                    });
                }
                _ => {}
            }
        }
        a
    }

    fn term(&self, p: P) -> Term {
        match p.as_rule() {
            Rule::variable => Term::Var(self.ident(p)),
            _ => Term::Const(self.ident(p)),
        }
    }

    fn atom(&self, p: P) -> Atom {
        let span = self.span(&p);
        let bare = p.as_rule() == Rule::bare_atom;
        let mut it = p.into_inner();
        let pred = self.ident(it.next().expect("atom name"));
        let args = it.map(|t| self.term(t)).collect();
        Atom {
            pred,
            args,
            span,
            bare,
        }
    }

    fn fluent(&self, p: P) -> Fluent {
        let span = self.span(&p);
        let parens = p.as_str().starts_with('(');
        let mut it = p.into_inner();
        let name = self.ident(it.next().expect("fluent name"));
        let args = it.map(|t| self.term(t)).collect();
        Fluent {
            name,
            args,
            parens,
            span,
        }
    }

    fn quantity(&self, p: P) -> Quantity {
        let span = self.span(&p);
        let text = p.as_str().to_string();
        let value = match text.split_once('/') {
            Some((a, b)) => {
                let a: f64 = a.parse().unwrap_or(f64::NAN);
                let b: f64 = b.parse().unwrap_or(f64::NAN);
                a / b
            }
            None => text.parse().unwrap_or(f64::NAN),
        };
        Quantity { text, value, span }
    }

    /// Skips the keyword child of a rule.
    fn rest<'i>(&self, p: P<'i>) -> impl Iterator<Item = P<'i>> {
        p.into_inner().filter(|x| {
            !matches!(
                x.as_rule(),
                Rule::kw_and
                    | Rule::kw_or
                    | Rule::kw_not
                    | Rule::kw_imply
                    | Rule::kw_forall
                    | Rule::kw_exists
                    | Rule::kw_when
                    | Rule::kw_probabilistic
                    | Rule::kw_increase
                    | Rule::kw_decrease
            )
        })
    }

    fn gd(&self, p: P) -> Gd {
        let span = self.span(&p);
        let kind = match p.as_rule() {
            Rule::gd_and => GdKind::And(self.rest(p).map(|x| self.gd(x)).collect()),
            Rule::gd_or => GdKind::Or(self.rest(p).map(|x| self.gd(x)).collect()),
            Rule::gd_not => GdKind::Not(Box::new(self.gd(self.rest(p).next().expect("not body")))),
            Rule::gd_imply => {
                let mut it = self.rest(p);
                let a = self.gd(it.next().expect("imply lhs"));
                let b = self.gd(it.next().expect("imply rhs"));
                GdKind::Imply(Box::new(a), Box::new(b))
            }
            Rule::gd_forall | Rule::gd_exists => {
                let forall = p.as_rule() == Rule::gd_forall;
                let mut it = self.rest(p);
                let vars = self.typed(it.next().expect("quantified vars"));
                let body = Box::new(self.gd(it.next().expect("quantified body")));
                if forall {
                    GdKind::Forall(vars, body)
                } else {
                    GdKind::Exists(vars, body)
                }
            }
            Rule::gd_eq => {
                let mut it = p.into_inner();
                let a = self.term(it.next().expect("lhs"));
                let b = self.term(it.next().expect("rhs"));
                GdKind::Eq(a, b)
            }
            _ => GdKind::Atom(self.atom(p)),
        };
        Gd { kind, span }
    }

    fn eff(&self, p: P) -> Effect {
        let span = self.span(&p);
        let kind = match p.as_rule() {
            Rule::eff_and => EffectKind::And(self.rest(p).map(|x| self.eff(x)).collect()),
            Rule::eff_not => EffectKind::Del(self.atom(self.rest(p).next().expect("not atom"))),
            Rule::eff_forall => {
                let mut it = self.rest(p);
                let vars = self.typed(it.next().expect("forall vars"));
                let body = Box::new(self.eff(it.next().expect("forall body")));
                EffectKind::Forall(vars, body)
            }
            Rule::eff_when => {
                let mut it = self.rest(p);
                let c = self.gd(it.next().expect("when condition"));
                let e = Box::new(self.eff(it.next().expect("when effect")));
                EffectKind::When(c, e)
            }
            Rule::eff_prob => EffectKind::Prob(
                self.rest(p)
                    .map(|o| {
                        let mut it = o.into_inner();
                        let q = self.quantity(it.next().expect("probability"));
                        let e = self.eff(it.next().expect("outcome"));
                        (q, e)
                    })
                    .collect(),
            ),
            Rule::eff_increase | Rule::eff_decrease => {
                let inc = p.as_rule() == Rule::eff_increase;
                let mut it = self.rest(p);
                let f = self.fluent(it.next().expect("fluent"));
                let q = self.quantity(it.next().expect("amount"));
                if inc {
                    EffectKind::Increase(f, q)
                } else {
                    EffectKind::Decrease(f, q)
                }
            }
            _ => EffectKind::Add(self.atom(p)),
        };
        Effect { kind, span }
    }

    fn problem(&self, p: P) -> Problem {
        let span = self.span(&p);
        let mut pr = Problem {
            span,
            ..Problem::default()
        };
        let mut names = 0;
        for x in p.into_inner() {
            match x.as_rule() {
                Rule::name => {
                    if names == 0 {
                        pr.name = self.ident(x);
                    } else {
                        pr.domain = self.ident(x);
                    }
                    names += 1;
                }
                Rule::requirements => pr
                    .requirements
                    .get_or_insert_with(Vec::new)
                    .extend(self.names(x)),
                Rule::objects => {
                    let t = self.typed(x.into_inner().nth(1).expect("typed list"));
                    merge_typed(&mut pr.objects, t)
                }
                Rule::init => {
                    let items: Vec<InitItem> = x
                        .into_inner()
                        .filter(|i| i.as_rule() != Rule::kw_init)
                        .map(|i| match i.as_rule() {
                            Rule::init_value => {
                                let mut it = i.into_inner();
                                let f = self.fluent(it.next().expect("fluent"));
                                let q = self.quantity(it.next().expect("value"));
                                InitItem::Value(f, q)
                            }
                            _ => InitItem::Atom(self.atom(i)),
                        })
                        .collect();
                    pr.init.get_or_insert_with(Vec::new).extend(items)
                }
                Rule::goal => {
                    let body = x.into_inner().nth(1).expect("goal body");
                    pr.goal = Some(match body.as_rule() {
                        Rule::empty => None,
                        _ => Some(self.gd(body)),
                    });
                }
                Rule::goal_reward => {
                    pr.goal_reward = Some(self.quantity(x.into_inner().nth(1).expect("reward")))
                }
                Rule::metric => {
                    let mut it = x.into_inner().skip(1);
                    let dir = it.next().expect("direction");
                    let maximize = dir.as_rule() == Rule::kw_maximize;
                    let fluent = self.fluent(it.next().expect("metric fluent"));
                    pr.metric = Some(Metric { maximize, fluent });
                }
                Rule::horizon => {
                    pr.horizon = Some(self.quantity(x.into_inner().nth(1).expect("horizon")))
                }
                Rule::discount => {
                    pr.discount = Some(self.quantity(x.into_inner().nth(1).expect("discount")))
                }
                _ => {}
            }
        }
        pr
    }
}
