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

use crate::index::{Body, Ground, Propositional};
use crate::skeleton::{FluentDecl, Skeleton};
use crate::LearnError;
use relplan_front::diag::Diagnostics;
use relplan_front::source::FileId;
use relplan_front::syntax::ast::Block;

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
        for perm in crate::index::ordered_choices(rest.len(), rest.len()) {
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
) -> Result<String, LearnError> {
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
) -> Result<String, LearnError> {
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
pub(crate) fn state_bools(skel: &Skeleton) -> Vec<&FluentDecl> {
    skel.fluents
        .iter()
        .filter(|f| f.state && f.boolean)
        .collect()
}

/// The skeleton's domain with the generated types, fluents and cpfs (RDDL
/// text) in place of its boolean state fluents' cpfs; printed with the
/// header as comments, read back and checked.
pub(crate) fn assemble(
    skel: &Skeleton,
    types: &str,
    pvars: &str,
    cpfs: &str,
    header: &str,
    keep: &[&str],
) -> Result<String, LearnError> {
    let snippet = format!(
        "domain learned_parts {{\ntypes {{\n{types}}};\npvariables {{\n{pvars}}};\ncpfs {{\n{cpfs}}};\n}}\n"
    );
    let mut diags = Diagnostics::new();
    let parts = relplan_front::syntax::parser::parse_file(FileId(0), &snippet, &mut diags);
    if diags.has_errors() {
        return Err(LearnError::Internal(format!(
            "the generated RDDL does not parse:\n{snippet}"
        )));
    }
    let Some(Block::Domain(pd)) = parts.blocks.into_iter().next() else {
        return Err(LearnError::Internal(
            "no domain in the generated parts".into(),
        ));
    };
    let mut ast = skel.ast.clone();
    ast.blocks.retain(|b| matches!(b, Block::Domain(_)));
    let Some(Block::Domain(d)) = ast.blocks.first_mut() else {
        return Err(LearnError::Skeleton("the skeleton has no domain".into()));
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
        let mut msg = String::from("the learned domain does not check:\n");
        for d in report.diags.items.iter().filter(|d| d.is_error()) {
            msg.push_str(&relplan_front::diag::render(d, &report.sources, false));
            msg.push('\n');
        }
        return Err(LearnError::Internal(msg));
    }
    Ok(text)
}

/// `name` or `name(a, b, …)`: a fluent over its arguments, as RDDL and
/// people write it.
pub(crate) fn call<S: AsRef<str>>(name: &str, args: &[S]) -> String {
    if args.is_empty() {
        name.to_string()
    } else {
        let args: Vec<&str> = args.iter().map(|a| a.as_ref()).collect();
        format!("{name}({})", args.join(", "))
    }
}

pub(crate) fn vars(vs: &[u8]) -> Vec<String> {
    vs.iter().map(|v| format!("?x{v}")).collect()
}

pub(crate) fn bernoulli(p: f64) -> String {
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
