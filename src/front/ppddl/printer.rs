//! The tree back to PPDDL text. Everything goes through one small
//! S-expression type: [`print_file`] lays it out on lines of at most 80
//! columns, [`sexpr`] writes it on one line (snapshot tests).

use super::ast::*;

/// An S-expression: a token, a list, or a `:keyword value` field of an action.
enum Sx {
    Tok(String),
    List(Vec<Sx>),
    Field(String, Box<Sx>),
}

fn tok(s: impl Into<String>) -> Sx {
    Sx::Tok(s.into())
}

fn list(items: Vec<Sx>) -> Sx {
    Sx::List(items)
}

fn typed(groups: &[Typed], out: &mut Vec<Sx>) {
    for g in groups {
        for n in &g.names {
            out.push(tok(&n.name));
        }
        match &g.ty {
            None => {}
            Some(TypeSpec::Name(t)) => {
                out.push(tok("-"));
                out.push(tok(&t.name));
            }
            Some(TypeSpec::Either(ts)) => {
                out.push(tok("-"));
                let mut v = vec![tok("either")];
                v.extend(ts.iter().map(|t| tok(&t.name)));
                out.push(list(v));
            }
        }
    }
}

fn typed_list(groups: &[Typed]) -> Sx {
    let mut v = Vec::new();
    typed(groups, &mut v);
    list(v)
}

fn term(t: &Term) -> Sx {
    tok(&t.ident().name)
}

fn atom(a: &Atom) -> Sx {
    if a.bare && a.args.is_empty() {
        return tok(&a.pred.name);
    }
    let mut v = vec![tok(&a.pred.name)];
    v.extend(a.args.iter().map(term));
    list(v)
}

fn fluent(f: &Fluent) -> Sx {
    if f.parens {
        let mut v = vec![tok(&f.name.name)];
        v.extend(f.args.iter().map(term));
        list(v)
    } else {
        tok(&f.name.name)
    }
}

fn gd(g: &Gd) -> Sx {
    match &g.kind {
        GdKind::And(xs) => {
            let mut v = vec![tok("and")];
            v.extend(xs.iter().map(gd));
            list(v)
        }
        GdKind::Or(xs) => {
            let mut v = vec![tok("or")];
            v.extend(xs.iter().map(gd));
            list(v)
        }
        GdKind::Not(x) => list(vec![tok("not"), gd(x)]),
        GdKind::Imply(a, b) => list(vec![tok("imply"), gd(a), gd(b)]),
        GdKind::Forall(vs, b) => list(vec![tok("forall"), typed_list(vs), gd(b)]),
        GdKind::Exists(vs, b) => list(vec![tok("exists"), typed_list(vs), gd(b)]),
        GdKind::Eq(a, b) => list(vec![tok("="), term(a), term(b)]),
        GdKind::Atom(a) => atom(a),
    }
}

fn eff(e: &Effect) -> Sx {
    match &e.kind {
        EffectKind::And(xs) => {
            let mut v = vec![tok("and")];
            v.extend(xs.iter().map(eff));
            list(v)
        }
        EffectKind::Add(a) => atom(a),
        EffectKind::Del(a) => list(vec![tok("not"), atom(a)]),
        EffectKind::Forall(vs, b) => list(vec![tok("forall"), typed_list(vs), eff(b)]),
        EffectKind::When(c, b) => list(vec![tok("when"), gd(c), eff(b)]),
        EffectKind::Prob(outs) => {
            let mut v = vec![tok("probabilistic")];
            for (q, o) in outs {
                // A probability and its outcome stay together on a line.
                v.push(Sx::Field(q.text.clone(), Box::new(eff(o))));
            }
            list(v)
        }
        EffectKind::Increase(f, q) => list(vec![tok("increase"), fluent(f), tok(&q.text)]),
        EffectKind::Decrease(f, q) => list(vec![tok("decrease"), fluent(f), tok(&q.text)]),
    }
}

fn section(key: &str, items: Vec<Sx>) -> Sx {
    let mut v = vec![tok(key)];
    v.extend(items);
    list(v)
}

fn domain(d: &Domain) -> Sx {
    let mut v = vec![tok("define"), list(vec![tok("domain"), tok(&d.name.name)])];
    if let Some(r) = &d.requirements {
        v.push(section(
            ":requirements",
            r.iter().map(|x| tok(&x.name)).collect(),
        ));
    }
    if let Some(t) = &d.types {
        let mut items = Vec::new();
        typed(t, &mut items);
        v.push(section(":types", items));
    }
    if let Some(t) = &d.constants {
        let mut items = Vec::new();
        typed(t, &mut items);
        v.push(section(":constants", items));
    }
    let skel = |s: &Skeleton| {
        let mut items = vec![tok(&s.name.name)];
        typed(&s.params, &mut items);
        list(items)
    };
    if let Some(ps) = &d.predicates {
        v.push(section(":predicates", ps.iter().map(skel).collect()));
    }
    if let Some(fs) = &d.functions {
        v.push(section(":functions", fs.iter().map(skel).collect()));
    }
    for a in &d.actions {
        let mut items = vec![tok(":action"), tok(&a.name.name)];
        if let Some(p) = &a.params {
            items.push(Sx::Field(":parameters".into(), Box::new(typed_list(p))));
        }
        if let Some(p) = &a.precondition {
            let body = p.as_ref().map(gd).unwrap_or_else(|| list(vec![]));
            items.push(Sx::Field(":precondition".into(), Box::new(body)));
        }
        if let Some(e) = &a.effect {
            let body = e.as_ref().map(eff).unwrap_or_else(|| list(vec![]));
            items.push(Sx::Field(":effect".into(), Box::new(body)));
        }
        v.push(list(items));
    }
    list(v)
}

fn problem(p: &Problem) -> Sx {
    let mut v = vec![
        tok("define"),
        list(vec![tok("problem"), tok(&p.name.name)]),
        list(vec![tok(":domain"), tok(&p.domain.name)]),
    ];
    if let Some(r) = &p.requirements {
        v.push(section(
            ":requirements",
            r.iter().map(|x| tok(&x.name)).collect(),
        ));
    }
    if let Some(o) = &p.objects {
        let mut items = Vec::new();
        typed(o, &mut items);
        v.push(section(":objects", items));
    }
    if let Some(init) = &p.init {
        let items = init
            .iter()
            .map(|i| match i {
                InitItem::Atom(a) => atom(a),
                InitItem::Value(f, q) => list(vec![tok("="), fluent(f), tok(&q.text)]),
            })
            .collect();
        v.push(section(":init", items));
    }
    if let Some(g) = &p.goal {
        let body = g.as_ref().map(gd).unwrap_or_else(|| list(vec![]));
        v.push(section(":goal", vec![body]));
    }
    if let Some(q) = &p.goal_reward {
        v.push(section(":goal-reward", vec![tok(&q.text)]));
    }
    if let Some(m) = &p.metric {
        let dir = if m.maximize { "maximize" } else { "minimize" };
        v.push(section(":metric", vec![tok(dir), fluent(&m.fluent)]));
    }
    if let Some(q) = &p.horizon {
        v.push(section(":horizon", vec![tok(&q.text)]));
    }
    if let Some(q) = &p.discount {
        v.push(section(":discount", vec![tok(&q.text)]));
    }
    list(v)
}

fn flat(s: &Sx, out: &mut String) {
    match s {
        Sx::Tok(t) => out.push_str(t),
        Sx::List(xs) => {
            out.push('(');
            for (i, x) in xs.iter().enumerate() {
                if i > 0 {
                    out.push(' ');
                }
                flat(x, out);
            }
            out.push(')');
        }
        Sx::Field(k, v) => {
            out.push_str(k);
            out.push(' ');
            flat(v, out);
        }
    }
}

fn flat_len(s: &Sx) -> usize {
    let mut t = String::new();
    flat(s, &mut t);
    t.len()
}

const WIDTH: usize = 80;

/// Writes `s` starting at column `col` (the caller already wrote the
/// indentation); nested lines are indented by `indent`.
fn pretty(s: &Sx, indent: usize, col: usize, out: &mut String) {
    if col + flat_len(s) <= WIDTH {
        flat(s, out);
        return;
    }
    match s {
        Sx::Tok(t) => out.push_str(t),
        Sx::Field(k, v) => {
            out.push_str(k);
            out.push(' ');
            pretty(v, indent, col + k.len() + 1, out);
        }
        Sx::List(xs) => {
            out.push('(');
            let mut c = col + 1;
            let mut i = 0;
            // The head stays on the first line, with a name or a short
            // header list (`(domain d)`) right after it.
            if let Some(Sx::Tok(t)) = xs.first() {
                out.push_str(t);
                c += t.len();
                i = 1;
                if let Some(x) = xs.get(1) {
                    let short_list = matches!(x, Sx::List(v) if v.iter().all(|y| matches!(y, Sx::Tok(_))) && v.len() <= 3);
                    if matches!(x, Sx::Tok(_)) || short_list {
                        out.push(' ');
                        flat(x, out);
                        c += 1 + flat_len(x);
                        i = 2;
                    }
                }
            }
            let rest = &xs[i..];
            if rest.iter().all(|x| matches!(x, Sx::Tok(_))) {
                // Tokens only (requirements, objects): fill the lines.
                for x in rest {
                    let n = flat_len(x);
                    if c + 1 + n > WIDTH {
                        out.push('\n');
                        out.extend(std::iter::repeat_n(' ', indent + 2));
                        c = indent + 2;
                    } else {
                        out.push(' ');
                        c += 1;
                    }
                    flat(x, out);
                    c += n;
                }
            } else {
                for x in rest {
                    out.push('\n');
                    out.extend(std::iter::repeat_n(' ', indent + 2));
                    pretty(x, indent + 2, indent + 2, out);
                }
            }
            out.push(')');
        }
    }
}

/// The canonical text of a file: definitions separated by a blank line.
pub fn print_file(f: &PddlFile) -> String {
    let mut out = String::new();
    for (i, d) in f.definitions.iter().enumerate() {
        if i > 0 {
            out.push('\n');
        }
        let sx = match d {
            Definition::Domain(d) => domain(d),
            Definition::Problem(p) => problem(p),
        };
        pretty(&sx, 0, 0, &mut out);
        out.push('\n');
    }
    out
}

/// The file on one line per definition.
pub fn sexpr(f: &PddlFile) -> String {
    let mut out = String::new();
    for d in &f.definitions {
        let sx = match d {
            Definition::Domain(d) => domain(d),
            Definition::Problem(p) => problem(p),
        };
        flat(&sx, &mut out);
        out.push('\n');
    }
    out
}
