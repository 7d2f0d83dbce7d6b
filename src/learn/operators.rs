//! Planning operators as the thesis learner learns them (§5.2): `head : p
//! ← body (, action)`, where the head is one literal that changes (becomes
//! true, or false) with probability p when the body holds (and the action
//! is done); a body with no action is an exogenous effect, which happens
//! whatever the agent does. Variables are numbers: the head's first, then
//! the action's, then the others.
//!
//! Learned operators are written out as an RDDL domain: the skeleton's
//! declarations, reward and constraints, and one cpf per boolean state
//! fluent built from the operators with that head:
//!
//! ```text
//! p'(?x0) = if (p(?x0)) then [if (body of a "becomes false" operator)
//!                             then Bernoulli(1 − p) else … else true]
//!           else [if (body of a "becomes true" operator) then Bernoulli(p)
//!                 else … else false];
//! ```
//!
//! with the variables that are not the head's under `exists_` (distinct
//! objects for variables of one type), and operators of one head tried in
//! decreasing probability. The text is read back and checked before it is
//! returned.

use super::lfit::{Body, Ground, Propositional};
use relplan_front::diag::Diagnostics;
use relplan_front::source::FileId;
use relplan_front::syntax::ast::{Block, FluentKind, RddlFile};

/// One declared fluent of the skeleton.
#[derive(Clone, Debug)]
pub struct FluentDecl {
    pub name: String,
    pub params: Vec<String>,
    pub state: bool,
    pub action: bool,
    pub boolean: bool,
}

/// The domain a learned model is written into: its types, fluents, reward
/// and constraints (its cpfs are not read).
#[derive(Clone, Debug)]
pub struct Skeleton {
    pub file_name: String,
    pub text: String,
    pub ast: RddlFile,
    pub domain: String,
    pub fluents: Vec<FluentDecl>,
}

impl Skeleton {
    /// Reads a skeleton: an RDDL file with one domain, which must check
    /// clean (errors are rendered with file:line:col).
    pub fn parse(file_name: &str, text: &str) -> Result<Skeleton, String> {
        let report = relplan_front::frontend::check_texts(
            &[(file_name, text)],
            &relplan_front::model::CheckOptions { warnings: false },
        );
        if report.diags.has_errors() {
            let mut msg = String::new();
            for d in report.diags.items.iter().filter(|d| d.is_error()) {
                msg.push_str(&relplan_front::diag::render(d, &report.sources, false));
                msg.push('\n');
            }
            msg.push_str("cannot use the skeleton: it has errors");
            return Err(msg);
        }
        let mut diags = Diagnostics::new();
        let ast = relplan_front::syntax::parser::parse_file(FileId(0), text, &mut diags);
        let domains: Vec<_> = ast
            .blocks
            .iter()
            .filter_map(|b| match b {
                Block::Domain(d) => Some(d),
                _ => None,
            })
            .collect();
        let [d] = domains.as_slice() else {
            return Err(format!(
                "{file_name}: a skeleton is one RDDL domain; this file has {}",
                domains.len()
            ));
        };
        let fluents = d
            .pvariables
            .iter()
            .map(|p| FluentDecl {
                name: p.name.name.clone(),
                params: p.params.iter().map(|t| t.name.clone()).collect(),
                state: p.kind == FluentKind::State,
                action: p.kind == FluentKind::Action,
                boolean: p.range.name == "bool",
            })
            .collect();
        Ok(Skeleton {
            file_name: file_name.to_string(),
            text: text.to_string(),
            domain: d.name.name.clone(),
            ast,
            fluents,
        })
    }

    /// Reads the skeleton from a file, or from the one domain among RDDL
    /// files and folders.
    pub fn from_paths(paths: &[std::path::PathBuf]) -> Result<Skeleton, String> {
        for f in relplan_task::load::files(paths).map_err(|e| e.to_string())? {
            if f.extension().is_some_and(|x| x == "rddl") {
                let text =
                    std::fs::read_to_string(&f).map_err(|e| format!("{}: {e}", f.display()))?;
                if relplan_front::syntax::parser::split_blocks(&text)
                    .iter()
                    .any(|&(a, b)| text[a..b].trim_start().starts_with("domain"))
                {
                    return Skeleton::parse(&f.display().to_string(), &text);
                }
            }
        }
        Err("no RDDL domain among the files given as the skeleton".into())
    }
}

/// What an operator's action condition is.
#[derive(Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Act {
    /// Whatever the agent does: an exogenous effect.
    Any,
    /// Only when the agent does nothing.
    Noop,
    /// The action symbol (index into `Ground::actions`) over variables.
    Do(u16, Vec<u8>),
}

/// A learned planning operator.
#[derive(Clone, Debug)]
pub struct Operator {
    /// Head predicate (index into `Ground::preds`) over variables.
    pub head: (u16, Vec<u8>),
    /// The value the head changes to.
    pub value: bool,
    pub action: Act,
    /// Body literals: (positive, predicate, variables), sorted.
    pub body: Vec<(bool, u16, Vec<u8>)>,
    /// The type of every variable.
    pub var_types: Vec<String>,
    /// The probability of the change when the operator applies.
    pub probability: f64,
    /// Ground instances (a fluent that could change, in one experience)
    /// the operator applies to, in the training data.
    pub covered: usize,
    /// Names, for printing.
    pub head_name: String,
    pub action_name: Option<String>,
    pub body_names: Vec<String>,
}

impl Operator {
    /// Step 5: the propositional rule `head = value ← body` as an operator
    /// with canonical variables; None when its literals cannot hold
    /// together for the skeleton's types.
    pub fn lift(
        g: &Ground,
        data: &Propositional,
        head: usize,
        value: bool,
        body: &Body,
    ) -> Option<Operator> {
        let hf = &data.features[head];
        let action = match body.action {
            None => Act::Any,
            Some(a) => match &data.actions[a as usize] {
                None => Act::Noop,
                Some((sym, vars)) => Act::Do(*sym, vars.clone()),
            },
        };
        let mut lits: Vec<(bool, u16, Vec<u8>)> = Vec::new();
        for f in 0..data.features.len().min(128) {
            for (positive, mask) in [(true, body.pos), (false, body.neg)] {
                if mask >> f & 1 == 1 {
                    let x = &data.features[f];
                    lits.push((positive, x.pred, x.vars.clone()));
                }
            }
        }
        // Types: the head's, the action's, then positive literals; a
        // negative literal whose types disagree can never be true, so it
        // says nothing and is dropped.
        let mut ty: Vec<Option<String>> = vec![None; 32];
        let assign = |vars: &[u8], types: &[String], ty: &mut Vec<Option<String>>| -> bool {
            for (v, t) in vars.iter().zip(types) {
                match &ty[*v as usize] {
                    Some(x) if x != t => return false,
                    Some(_) => {}
                    None => ty[*v as usize] = Some(t.clone()),
                }
            }
            true
        };
        assign(&hf.vars, &g.param_types[hf.pred as usize], &mut ty);
        if let Act::Do(sym, vars) = &action {
            let types = g.action_types[*sym as usize].clone();
            if !assign(vars, &types, &mut ty) {
                return None;
            }
        }
        for (positive, p, vars) in &lits {
            if *positive && !assign(vars, &g.param_types[*p as usize], &mut ty) {
                return None;
            }
        }
        lits.retain(|(positive, p, vars)| {
            *positive || {
                let mut t2 = ty.clone();
                assign(vars, &g.param_types[*p as usize], &mut t2) && {
                    ty = t2;
                    true
                }
            }
        });
        // Canonical names: head variables, action variables, then the
        // order of the others that gives the smallest body.
        let mut order: Vec<u8> = Vec::new();
        for &v in &hf.vars {
            if !order.contains(&v) {
                order.push(v);
            }
        }
        if let Act::Do(_, vars) = &action {
            for &v in vars {
                if !order.contains(&v) {
                    order.push(v);
                }
            }
        }
        let mut rest: Vec<u8> = Vec::new();
        for (_, _, vars) in &lits {
            for &v in vars {
                if !order.contains(&v) && !rest.contains(&v) {
                    rest.push(v);
                }
            }
        }
        rest.sort_unstable();
        let mut best: Option<(Vec<(bool, u16, Vec<u8>)>, Vec<u8>)> = None;
        for perm in super::lfit::ordered_choices(rest.len(), rest.len()) {
            let full: Vec<u8> = order
                .iter()
                .copied()
                .chain(perm.iter().map(|&i| rest[i]))
                .collect();
            let rename = |v: u8| full.iter().position(|&x| x == v).unwrap_or(0) as u8;
            let mut b: Vec<(bool, u16, Vec<u8>)> = lits
                .iter()
                .map(|(s, p, vars)| (*s, *p, vars.iter().map(|&v| rename(v)).collect()))
                .collect();
            b.sort();
            if best.as_ref().is_none_or(|(bb, _)| b < *bb) {
                best = Some((b, full));
            }
        }
        let (body, full) = best.unwrap_or_default();
        let rename = |v: u8| full.iter().position(|&x| x == v).unwrap_or(0) as u8;
        let head_vars: Vec<u8> = hf.vars.iter().map(|&v| rename(v)).collect();
        let action = match action {
            Act::Do(s, vars) => Act::Do(s, vars.iter().map(|&v| rename(v)).collect()),
            x => x,
        };
        let var_types: Vec<String> = full
            .iter()
            .map(|&v| ty[v as usize].clone().unwrap_or_default())
            .collect();
        let name = |p: u16, vs: &[u8], names: &[String]| call(&names[p as usize], &vars(vs));
        let head_name = name(hf.pred, &head_vars, &g.preds);
        let action_name = match &action {
            Act::Any => None,
            Act::Noop => Some("noop".to_string()),
            Act::Do(s, vars) => Some(name(*s, vars, &g.actions)),
        };
        let body_names = body
            .iter()
            .map(|(s, p, vars)| {
                format!("{}{}", if *s { "" } else { "~" }, name(*p, vars, &g.preds))
            })
            .collect();
        Some(Operator {
            head: (hf.pred, head_vars),
            value,
            action,
            body,
            var_types,
            probability: 0.0,
            covered: 0,
            head_name,
            action_name,
            body_names,
        })
    }

    /// The canonical form, for merging duplicates.
    pub fn key(&self) -> String {
        format!(
            "{}={} <- {:?} | {}",
            self.head_name,
            self.value,
            self.action_name,
            self.body_names.join(" ^ ")
        )
    }

    /// Penalty: one for the operator and one per literal (the action
    /// counting as one).
    pub fn size(&self) -> usize {
        1 + self.body.len() + usize::from(!matches!(self.action, Act::Any))
    }

    /// `head = value : p <- body, action`, for people.
    pub fn display(&self) -> String {
        let mut conds: Vec<String> = Vec::new();
        if let Some(a) = &self.action_name {
            conds.push(a.clone());
        }
        conds.push(format!(
            "{}{}",
            if self.value { "~" } else { "" },
            self.head_name
        ));
        conds.extend(self.body_names.iter().cloned());
        format!(
            "{}{} : {:.3} <- {}{}",
            if self.value { "" } else { "~" },
            self.head_name,
            self.probability,
            conds.join(", "),
            if self.action_name.is_none() {
                "   (exogenous)"
            } else {
                ""
            }
        )
    }
}

/// The operators as an RDDL domain on the skeleton. The result is read
/// back and checked; an error means a bug here, and says what failed.
pub fn to_rddl(
    skel: &Skeleton,
    g: &Ground,
    ops: &[Operator],
    header: &str,
) -> Result<String, String> {
    to_rddl_keeping(skel, g, ops, header, &[])
}

/// [`to_rddl`], keeping the skeleton's own cpfs of the fluents named in
/// `keep` (those the agent is given rather than learns, such as a goal
/// marker that belongs with the reward).
pub fn to_rddl_keeping(
    skel: &Skeleton,
    g: &Ground,
    ops: &[Operator],
    header: &str,
    keep: &[&str],
) -> Result<String, String> {
    let mut cpfs = String::new();
    for f in state_bools(skel) {
        if keep.contains(&f.name.as_str()) {
            continue;
        }
        let params: Vec<String> = (0..f.params.len()).map(|i| format!("?x{i}")).collect();
        let head = call(&format!("{}'", f.name), &params);
        let cur = call(&f.name, &params);
        let Some(pi) = g.preds.iter().position(|p| *p == f.name) else {
            cpfs.push_str(&format!("{head} = {cur};\n"));
            continue;
        };
        let chain = |value: bool| -> String {
            let mut mine: Vec<&Operator> = ops
                .iter()
                .filter(|o| o.head.0 as usize == pi && o.value == value)
                .collect();
            mine.sort_by(|a, b| {
                b.probability
                    .total_cmp(&a.probability)
                    .then_with(|| a.key().cmp(&b.key()))
            });
            let mut text = String::new();
            for o in &mine {
                let outcome = if value {
                    bernoulli(o.probability)
                } else {
                    bernoulli(1.0 - o.probability)
                };
                text.push_str(&format!("if ({}) then {outcome} else ", condition(g, o)));
            }
            text.push_str(if value { "false" } else { "true" });
            text
        };
        cpfs.push_str(&format!(
            "{head} = if ({cur}) then [{}] else [{}];\n",
            chain(false),
            chain(true)
        ));
    }
    assemble(skel, "", "", &cpfs, header, keep)
}

/// The skeleton's boolean state fluents: the ones a learned model gives
/// cpfs to.
fn state_bools(skel: &Skeleton) -> Vec<&FluentDecl> {
    skel.fluents
        .iter()
        .filter(|f| f.state && f.boolean)
        .collect()
}

/// The skeleton's domain with the generated types, fluents and cpfs (RDDL
/// text) in place of its boolean state fluents' cpfs; printed with the
/// header as comments, read back and checked.
fn assemble(
    skel: &Skeleton,
    types: &str,
    pvars: &str,
    cpfs: &str,
    header: &str,
    keep: &[&str],
) -> Result<String, String> {
    let snippet = format!(
        "domain learned_parts {{\ntypes {{\n{types}}};\npvariables {{\n{pvars}}};\ncpfs {{\n{cpfs}}};\n}}\n"
    );
    let mut diags = Diagnostics::new();
    let parts = relplan_front::syntax::parser::parse_file(FileId(0), &snippet, &mut diags);
    if diags.has_errors() {
        return Err(format!(
            "internal error: the generated RDDL does not parse:\n{snippet}"
        ));
    }
    let Some(Block::Domain(pd)) = parts.blocks.into_iter().next() else {
        return Err("internal error: no domain in the generated parts".into());
    };
    let mut ast = skel.ast.clone();
    ast.blocks.retain(|b| matches!(b, Block::Domain(_)));
    let Some(Block::Domain(d)) = ast.blocks.first_mut() else {
        return Err("the skeleton has no domain".into());
    };
    let learned = state_bools(skel);
    d.cpfs.retain(|c| {
        keep.contains(&c.head.name.name.as_str())
            || !learned.iter().any(|f| f.name == c.head.name.name)
    });
    d.types.extend(pd.types);
    d.pvariables.extend(pd.pvariables);
    d.cpfs.extend(pd.cpfs);
    let mut text = String::new();
    for line in header.lines() {
        text.push_str(&format!("// {line}\n"));
    }
    text.push_str(&relplan_front::syntax::printer::print_file(&ast));
    let report = relplan_front::frontend::check_texts(
        &[("learned.rddl", &text)],
        &relplan_front::model::CheckOptions { warnings: false },
    );
    if report.diags.has_errors() {
        let mut msg = String::from("internal error: the learned domain does not check:\n");
        for d in report.diags.items.iter().filter(|d| d.is_error()) {
            msg.push_str(&relplan_front::diag::render(d, &report.sources, false));
            msg.push('\n');
        }
        return Err(msg);
    }
    Ok(text)
}

/// `name` or `name(a, b, …)`: a fluent over its arguments, as RDDL and
/// people write it.
fn call<S: AsRef<str>>(name: &str, args: &[S]) -> String {
    if args.is_empty() {
        name.to_string()
    } else {
        let args: Vec<&str> = args.iter().map(|a| a.as_ref()).collect();
        format!("{name}({})", args.join(", "))
    }
}

fn vars(vs: &[u8]) -> Vec<String> {
    vs.iter().map(|v| format!("?x{v}")).collect()
}

fn bernoulli(p: f64) -> String {
    if p >= 1.0 - 1e-12 {
        "true".into()
    } else if p <= 1e-12 {
        "false".into()
    } else {
        format!(
            "Bernoulli({})",
            relplan_front::syntax::printer::real((p * 1e6).round() / 1e6)
        )
    }
}

/// The operator's condition over the cpf's parameters `?x0…`.
fn condition(g: &Ground, o: &Operator) -> String {
    let nh = o.head.1.len();
    let mut conj: Vec<String> = Vec::new();
    let atom = |name: &str, vs: &[u8]| call(name, &vars(vs));
    // Distinct objects for variables of one type.
    for i in 0..o.var_types.len() {
        for j in (i + 1)..o.var_types.len() {
            if o.var_types[i] == o.var_types[j] {
                conj.push(format!("(?x{i} ~= ?x{j})"));
            }
        }
    }
    match &o.action {
        Act::Any => {}
        Act::Noop => {
            for (s, name) in g.actions.iter().enumerate() {
                let types = g.action_types[s].clone();
                if types.is_empty() {
                    conj.push(format!("~{name}"));
                } else {
                    let vs: Vec<String> = (0..types.len()).map(|i| format!("?n{i}")).collect();
                    conj.push(format!(
                        "(~exists_{{{}}} [{name}({})])",
                        vs.iter()
                            .zip(&types)
                            .map(|(v, t)| format!("{v} : {t}"))
                            .collect::<Vec<_>>()
                            .join(", "),
                        vs.join(", ")
                    ));
                }
            }
        }
        Act::Do(s, vars) => conj.push(atom(&g.actions[*s as usize], vars)),
    }
    for (positive, p, vars) in &o.body {
        conj.push(format!(
            "{}{}",
            if *positive { "" } else { "~" },
            atom(&g.preds[*p as usize], vars)
        ));
    }
    if conj.is_empty() {
        conj.push("true".into());
    }
    let body = conj.join(" ^ ");
    if o.var_types.len() > nh {
        let vars: Vec<String> = (nh..o.var_types.len())
            .map(|v| format!("?x{v} : {}", o.var_types[v]))
            .collect();
        format!("exists_{{{}}} [{body}]", vars.join(", "))
    } else {
        body
    }
}

/// NDR rules (Pasula's learner) as an RDDL domain on the skeleton, with
/// the rules' ground meaning (`ndr::semantics`) kept:
/// - per rule, an interm enum fluent `ndr_outcome_<i>` draws the rule's
///   outcome (its noise and no-change merged into `@r<i>_none`) at every
///   step; it matters only when the rule applies;
/// - rule i applies when the action is its action, its context holds under
///   exactly one binding of its deictic variables, and no other rule of
///   the same action applies (otherwise the default rule does: no change);
/// - a state fluent turns true if the applying rule's drawn outcome adds
///   it (under that binding), false if the outcome deletes it (adding
///   wins, as the semantics applies deletions first), and keeps its value
///   otherwise.
///
/// Variables range over the objects of their type (the type of the first
/// place they fill), where the rules' own semantics ranges over all
/// objects; the two agree whenever a deictic variable appears in a
/// positive context literal, as the learner's rules have it. The text is
/// read back and checked before it is returned.
pub fn rules_to_rddl(
    skel: &Skeleton,
    rules: &relplan_front::ndr::RuleFile,
    header: &str,
) -> Result<String, String> {
    use relplan_front::ndr::{NdrRule, OutcomeKind, Term};
    use std::collections::BTreeMap;
    let noop = FluentDecl {
        name: "noop".into(),
        params: Vec::new(),
        state: false,
        action: true,
        boolean: true,
    };
    let decl = |name: &str| {
        skel.fluents
            .iter()
            .find(|f| f.name == name)
            .or((name == "noop").then_some(&noop))
    };
    // `noop`: no action fluent is set.
    let no_action = skel
        .fluents
        .iter()
        .filter(|f| f.action)
        .map(|f| {
            if f.params.is_empty() {
                format!("~{}", f.name)
            } else {
                let vs: Vec<String> = (0..f.params.len()).map(|i| format!("?n{i}")).collect();
                format!(
                    "(~exists_{{{}}} [{}({})])",
                    vs.iter()
                        .zip(&f.params)
                        .map(|(v, t)| format!("{v} : {t}"))
                        .collect::<Vec<_>>()
                        .join(", "),
                    f.name,
                    vs.join(", ")
                )
            }
        })
        .collect::<Vec<_>>()
        .join(" ^ ");
    for r in &rules.rules {
        if r.is_default() {
            if r.outcomes
                .iter()
                .any(|o| matches!(&o.kind, OutcomeKind::Changes(ls) if !ls.is_empty()))
            {
                return Err(
                    "the default rule changes literals; only no-change and noise can be written"
                        .into(),
                );
            }
            continue;
        }
        if r.action.name == "noop" && r.action.args.is_empty() {
            continue;
        }
        let a = decl(&r.action.name)
            .filter(|f| f.action)
            .ok_or_else(|| format!("`{}` is not an action of the skeleton", r.action.name))?;
        if a.params.len() + 1 == r.action.args.len() {
            return Err(format!(
                "`{}` has per-object rules, which are not written as RDDL yet; write the rules as PPDDL (.pddl) instead",
                r.action.name
            ));
        }
        if a.params.len() != r.action.args.len() {
            return Err(format!(
                "`{}` takes {} arguments",
                r.action.name,
                a.params.len()
            ));
        }
    }
    let live: Vec<(usize, &NdrRule)> = rules
        .rules
        .iter()
        .enumerate()
        .filter(|(_, r)| !r.is_default())
        .collect();
    // Per rule: the type of each variable.
    let mut var_types: Vec<BTreeMap<String, String>> = Vec::new();
    for (_, r) in &live {
        let mut t: BTreeMap<String, String> = BTreeMap::new();
        let a = decl(&r.action.name).expect("checked above");
        for (arg, ty) in r.action.args.iter().zip(&a.params) {
            if let Term::Var(v) = arg {
                t.entry(v.clone()).or_insert_with(|| ty.clone());
            }
        }
        for l in r.literals() {
            let f = decl(&l.atom.name)
                .filter(|f| !f.action && f.boolean)
                .ok_or_else(|| {
                    format!("`{}` is not a boolean fluent of the skeleton", l.atom.name)
                })?;
            if f.params.len() != l.atom.args.len() {
                return Err(format!(
                    "`{}` takes {} arguments",
                    l.atom.name,
                    f.params.len()
                ));
            }
            for (arg, ty) in l.atom.args.iter().zip(&f.params) {
                if let Term::Var(v) = arg {
                    t.entry(v.clone()).or_insert_with(|| ty.clone());
                }
            }
        }
        var_types.push(t);
    }
    let term = |t: &Term, names: &BTreeMap<String, String>| -> String {
        match t {
            Term::Var(v) => names.get(v).cloned().unwrap_or_else(|| format!("?{v}")),
            Term::Const(c) => format!("${c}"),
        }
    };
    let atom = |name: &str, args: &[Term], names: &BTreeMap<String, String>| {
        call(
            name,
            &args.iter().map(|a| term(a, names)).collect::<Vec<_>>(),
        )
    };
    // The action's places are ?a1…; rule k's variables are named with
    // `prefix` for its deictic ones.
    let action_vars = |r: &NdrRule| -> Vec<String> {
        let mut out = Vec::new();
        for a in &r.action.args {
            if let Term::Var(v) = a {
                if !out.contains(v) {
                    out.push(v.clone());
                }
            }
        }
        out
    };
    let deictic = |r: &NdrRule| -> Vec<String> {
        let av = action_vars(r);
        let mut out: Vec<String> = Vec::new();
        for l in &r.context {
            for t in &l.atom.args {
                if let Term::Var(v) = t {
                    if !av.contains(v) && !out.contains(v) {
                        out.push(v.clone());
                    }
                }
            }
        }
        out
    };
    // The action's arguments as ?a1…: equalities for repeated variables and
    // constants, the names of the action variables, and distinctness.
    let bind_action = |r: &NdrRule| -> (Vec<String>, BTreeMap<String, String>) {
        let mut conds = Vec::new();
        let mut names: BTreeMap<String, String> = BTreeMap::new();
        for (p, a) in r.action.args.iter().enumerate() {
            let slot = format!("?a{}", p + 1);
            match a {
                Term::Const(c) => conds.push(format!("({slot} == ${c})")),
                Term::Var(v) => match names.get(v) {
                    Some(first) => conds.push(format!("({slot} == {first})")),
                    None => {
                        names.insert(v.clone(), slot);
                    }
                },
            }
        }
        (conds, names)
    };
    // "Rule k's context holds under exactly one binding of its deictic
    // variables", over the action's places.
    let covers = |k: usize,
                  prefix: &str,
                  with_binding: bool|
     -> (String, Vec<(String, String)>, BTreeMap<String, String>) {
        let (_, r) = live[k];
        let types = &var_types[k];
        let (mut conds, mut names) = bind_action(r);
        let av: Vec<String> = action_vars(r);
        for (i, x) in av.iter().enumerate() {
            for y in &av[i + 1..] {
                if types.get(x) == types.get(y) {
                    conds.push(format!("({} ~= {})", names[x], names[y]));
                }
            }
        }
        let d = deictic(r);
        let mut quant: Vec<(String, String)> = Vec::new();
        for (i, v) in d.iter().enumerate() {
            let n = format!("?{prefix}{}", i + 1);
            quant.push((n.clone(), types.get(v).cloned().unwrap_or_default()));
            names.insert(v.clone(), n);
        }
        let ctx = |names: &BTreeMap<String, String>| -> String {
            let mut parts: Vec<String> = Vec::new();
            // Distinct objects for distinct variables of one type.
            let all: Vec<&String> = av.iter().chain(&d).collect();
            for (i, x) in all.iter().enumerate() {
                for y in &all[i + 1..] {
                    if d.contains(y) && types.get(*x) == types.get(*y) {
                        parts.push(format!("({} ~= {})", names[*x], names[*y]));
                    }
                }
            }
            for l in &r.context {
                parts.push(format!(
                    "{}{}",
                    if l.positive { "" } else { "~" },
                    atom(&l.atom.name, &l.atom.args, names)
                ));
            }
            if parts.is_empty() {
                "true".into()
            } else {
                parts.join(" ^ ")
            }
        };
        let body = ctx(&names);
        let unique = if d.is_empty() {
            body.clone()
        } else {
            // Another binding D' ≠ D under which the context holds too.
            let mut other = names.clone();
            let mut q2 = Vec::new();
            let mut differs = Vec::new();
            for (i, v) in d.iter().enumerate() {
                let n = format!("?{prefix}{}b", i + 1);
                q2.push(format!(
                    "{n} : {}",
                    types.get(v).cloned().unwrap_or_default()
                ));
                differs.push(format!("({n} ~= {})", names[v]));
                other.insert(v.clone(), n);
            }
            let second = format!(
                "(~exists_{{{}}} [({}) ^ {}])",
                q2.join(", "),
                differs.join(" | "),
                ctx(&other)
            );
            if with_binding {
                format!("{body} ^ {second}")
            } else {
                format!(
                    "exists_{{{}}} [{body} ^ {second}]",
                    quant
                        .iter()
                        .map(|(n, t)| format!("{n} : {t}"))
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            }
        };
        conds.push(format!("({unique})"));
        let action = {
            let a = decl(&r.action.name).expect("checked above");
            if r.action.name == "noop" {
                if no_action.is_empty() {
                    "true".to_string()
                } else {
                    format!("({no_action})")
                }
            } else if a.params.is_empty() {
                r.action.name.clone()
            } else {
                format!(
                    "{}({})",
                    r.action.name,
                    (1..=a.params.len())
                        .map(|p| format!("?a{p}"))
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            }
        };
        conds.insert(0, action);
        (
            conds.join(" ^ "),
            if with_binding { quant } else { Vec::new() },
            names,
        )
    };
    // Rule k applies (and no other rule of its action does).
    let sole = |k: usize| -> (String, Vec<(String, String)>, BTreeMap<String, String>) {
        let (c, quant, names) = covers(k, "d", true);
        let mut parts = vec![c];
        for (j, (_, other)) in live.iter().enumerate() {
            if j != k && other.action.name == live[k].1.action.name {
                parts.push(format!("~({})", covers(j, &format!("o{j}_"), false).0));
            }
        }
        (parts.join(" ^ "), quant, names)
    };
    let mut types = String::new();
    let mut pvars = String::new();
    let mut cpfs = String::new();
    for (k, (i, r)) in live.iter().enumerate() {
        let mut values = Vec::new();
        let mut probs = Vec::new();
        let mut none = 0.0;
        for (j, o) in r.outcomes.iter().enumerate() {
            match &o.kind {
                OutcomeKind::Changes(ls) if !ls.is_empty() => {
                    values.push(format!("@r{i}_o{j}"));
                    probs.push(o.prob);
                }
                _ => none += o.prob,
            }
        }
        none += (1.0 - r.outcomes.iter().map(|o| o.prob).sum::<f64>()).max(0.0);
        values.push(format!("@r{i}_none"));
        probs.push(none);
        let _ = k;
        types.push_str(&format!("ndr_outcome_{i}_t : {{{}}};\n", values.join(", ")));
        pvars.push_str(&format!(
            "ndr_outcome_{i} : {{ interm-fluent, ndr_outcome_{i}_t, level = 1 }};\n"
        ));
        let total: f64 = probs.iter().sum();
        cpfs.push_str(&format!(
            "ndr_outcome_{i} = Discrete(ndr_outcome_{i}_t, {});\n",
            values
                .iter()
                .zip(&probs)
                .map(|(v, p)| format!(
                    "{v} : {}",
                    relplan_front::syntax::printer::real(p / total.max(1e-300))
                ))
                .collect::<Vec<_>>()
                .join(", ")
        ));
    }
    for f in state_bools(skel) {
        let ys: Vec<String> = (1..=f.params.len()).map(|p| format!("?y{p}")).collect();
        let cur = call(&f.name, &ys);
        let mut adds = Vec::new();
        let mut dels = Vec::new();
        for (k, (i, r)) in live.iter().enumerate() {
            for (j, o) in r.outcomes.iter().enumerate() {
                let OutcomeKind::Changes(ls) = &o.kind else {
                    continue;
                };
                for l in ls.iter().filter(|l| l.atom.name == f.name) {
                    let (cond, quant, names) = sole(k);
                    let mut eqs: Vec<String> = Vec::new();
                    for (t, y) in l.atom.args.iter().zip(&ys) {
                        eqs.push(format!("({} == {y})", term(t, &names)));
                    }
                    let a = decl(&r.action.name).expect("checked above");
                    let mut q: Vec<String> = a
                        .params
                        .iter()
                        .enumerate()
                        .map(|(p, t)| format!("?a{} : {t}", p + 1))
                        .collect();
                    q.extend(quant.iter().map(|(n, t)| format!("{n} : {t}")));
                    let inner = format!(
                        "{cond}{}{}",
                        if eqs.is_empty() { "" } else { " ^ " },
                        eqs.join(" ^ ")
                    );
                    let body = if q.is_empty() {
                        inner
                    } else {
                        format!("exists_{{{}}} [{inner}]", q.join(", "))
                    };
                    let c = format!("((ndr_outcome_{i} == @r{i}_o{j}) ^ {body})");
                    if l.positive {
                        adds.push(c);
                    } else {
                        dels.push(c);
                    }
                }
            }
        }
        let head = call(&format!("{}'", f.name), &ys);
        if adds.is_empty() && dels.is_empty() {
            cpfs.push_str(&format!("{head} = {cur};\n"));
            continue;
        }
        let or = |v: &[String]| {
            if v.is_empty() {
                "false".to_string()
            } else {
                v.join(" | ")
            }
        };
        cpfs.push_str(&format!(
            "{head} = if ({}) then true else if ({}) then false else {cur};\n",
            or(&adds),
            or(&dels)
        ));
    }
    assemble(skel, &types, &pvars, &cpfs, header, &[])
}
