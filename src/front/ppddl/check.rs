//! Checks of PPDDL definitions, and the resolved model of each problem.
//!
//! Every name is resolved: types (with supertypes and `either`), constants
//! and objects, predicates and their arities, variables, the numeric fluent
//! of `increase`/`decrease` (`reward`, or a declared function); outcome
//! probabilities are checked (none negative, sum at most 1). A problem uses
//! the domain of its name in its own file when there is one, otherwise the
//! domain of that name among the files checked with it (IPPC folders hold
//! problem files with their own, sometimes different, copies of a domain).

use super::ast::*;
use crate::diag::{Code, Diagnostic, Diagnostics};
use crate::source::{FileId, Span};
use std::collections::HashMap;

/// Object types: index 0 is `object`, the root.
#[derive(Clone, Debug, Default)]
pub struct TypeTable {
    pub names: Vec<String>,
    /// The supertypes of each type (more than one only through `either`).
    pub parents: Vec<Vec<usize>>,
    pub index: HashMap<String, usize>,
}

impl TypeTable {
    fn new() -> TypeTable {
        let mut t = TypeTable::default();
        t.add("object");
        t
    }

    fn add(&mut self, name: &str) -> usize {
        if let Some(&i) = self.index.get(name) {
            return i;
        }
        self.names.push(name.to_string());
        self.parents.push(Vec::new());
        self.index.insert(name.to_string(), self.names.len() - 1);
        self.names.len() - 1
    }

    /// Whether `a` is `b` or below it.
    pub fn is_subtype(&self, a: usize, b: usize) -> bool {
        let mut stack = vec![a];
        let mut seen = vec![false; self.names.len()];
        while let Some(t) = stack.pop() {
            if t == b || b == 0 {
                return true;
            }
            if std::mem::replace(&mut seen[t], true) {
                continue;
            }
            stack.extend(self.parents[t].iter().copied());
        }
        false
    }

    /// Whether `a` is below any type of the set.
    pub fn in_set(&self, a: usize, set: &[usize]) -> bool {
        set.iter().any(|&b| self.is_subtype(a, b))
    }
}

/// A predicate: name and the type set of each parameter.
#[derive(Clone, Debug)]
pub struct Pred {
    pub name: String,
    pub params: Vec<Vec<usize>>,
    pub span: Span,
}

/// A problem with its domain, every name resolved.
#[derive(Clone, Debug)]
pub struct ProblemModel {
    pub domain: Domain,
    pub problem: Problem,
    pub types: TypeTable,
    /// Domain constants first, then the problem's objects.
    pub objects: Vec<String>,
    pub object_types: Vec<usize>,
    pub object_index: HashMap<String, usize>,
    pub preds: Vec<Pred>,
    pub pred_index: HashMap<String, usize>,
}

impl ProblemModel {
    /// The objects of a type set, in declaration order.
    pub fn objects_of(&self, set: &[usize]) -> Vec<usize> {
        (0..self.objects.len())
            .filter(|&o| self.types.in_set(self.object_types[o], set))
            .collect()
    }

    /// Type set of a typed-list group.
    pub fn type_set(&self, g: &Typed) -> Vec<usize> {
        type_set_of(&self.types, g)
    }

    /// The groundings of action schema `a` (saturating).
    pub fn groundings(&self, a: &Action) -> usize {
        a.param_groups()
            .iter()
            .flat_map(|g| g.names.iter().map(move |_| g))
            .map(|g| self.objects_of(&self.type_set(g)).len())
            .fold(1usize, |x, y| x.saturating_mul(y))
    }

    /// Ground actions of the problem before any pruning (saturating).
    pub fn ground_action_count(&self) -> usize {
        self.domain
            .actions
            .iter()
            .map(|a| self.groundings(a))
            .fold(0usize, |x, y| x.saturating_add(y))
    }

    /// The goal reward paid once when the goal is reached.
    pub fn goal_reward(&self) -> Option<f64> {
        self.problem.goal_reward.as_ref().map(|q| q.value)
    }
}

fn type_set_of(types: &TypeTable, g: &Typed) -> Vec<usize> {
    match &g.ty {
        None => vec![0],
        Some(TypeSpec::Name(t)) => vec![types.index.get(&t.name).copied().unwrap_or(0)],
        Some(TypeSpec::Either(ts)) => ts
            .iter()
            .map(|t| types.index.get(&t.name).copied().unwrap_or(0))
            .collect(),
    }
}

/// The result of checking a set of files.
#[derive(Default)]
pub struct PpddlModel {
    pub problems: Vec<ProblemModel>,
}

struct DomainInfo {
    types: TypeTable,
    constants: Vec<(String, usize, Span)>,
    preds: Vec<Pred>,
    pred_index: HashMap<String, usize>,
    functions: Vec<(String, usize)>,
}

/// Checks every definition of the files (each with the id it was parsed
/// from), reporting into `diags`, and resolves every problem.
pub fn check(files: &[(FileId, PddlFile)], diags: &mut Diagnostics) -> PpddlModel {
    let mut out = PpddlModel::default();
    // A problem whose file has syntax errors may have lost its domain
    // definition to them: no "unknown domain" on top.
    let broken: std::collections::HashSet<FileId> = diags
        .items
        .iter()
        .filter(|d| d.code == Code::Syntax)
        .map(|d| d.span.file)
        .collect();
    // Domains by name: (file, index in the file's definitions).
    let mut seen_domains: HashMap<(FileId, String), Span> = HashMap::new();
    for (fid, f) in files {
        for d in f.domains() {
            if let Some(prev) = seen_domains.insert((*fid, d.name.name.clone()), d.name.span) {
                diags.push(
                    Diagnostic::new(
                        Code::Duplicate,
                        d.name.span,
                        format!("domain `{}` is defined twice in this file", d.name.name),
                    )
                    .with_label("second definition")
                    .with_secondary(prev, "first definition"),
                );
            }
        }
    }
    let mut infos: Vec<(FileId, &Domain, Option<DomainInfo>)> = Vec::new();
    for (fid, f) in files {
        for d in f.domains() {
            let before = diags.error_count();
            let info = domain_info(d, diags);
            check_domain_body(d, &info, diags);
            let ok = diags.error_count() == before;
            infos.push((*fid, d, ok.then_some(info)));
        }
    }
    for (fid, f) in files {
        for p in f.problems() {
            let name = &p.domain.name;
            let own = infos
                .iter()
                .find(|(id, d, _)| id == fid && &d.name.name == name);
            let any = own.or_else(|| infos.iter().find(|(_, d, _)| &d.name.name == name));
            let Some((_, d, info)) = any else {
                if broken.contains(fid) {
                    continue;
                }
                let known: Vec<&str> = infos.iter().map(|(_, d, _)| d.name.name.as_str()).collect();
                let mut diag = Diagnostic::new(
                    Code::UnknownDomain,
                    p.domain.span,
                    format!(
                        "problem `{}` names domain `{name}`, which no file checked with it defines",
                        p.name.name
                    ),
                )
                .with_label("unknown domain");
                diag = with_suggestion(
                    diag,
                    name,
                    known.iter().copied(),
                    "check the domain file together with the problem file",
                );
                diags.push(diag);
                continue;
            };
            let Some(info) = info else {
                // The domain has errors of its own, already reported.
                continue;
            };
            if let Some(m) = check_problem(d, info, p, diags) {
                out.problems.push(m);
            }
        }
    }
    out
}

/// "did you mean" help when a close name exists, else `fallback`.
fn with_suggestion<'a>(
    d: Diagnostic,
    name: &str,
    candidates: impl Iterator<Item = &'a str>,
    fallback: &str,
) -> Diagnostic {
    match crate::diag::suggest(name, candidates) {
        Some(s) => d.with_help(format!("did you mean `{s}`?")),
        None => d.with_help(fallback),
    }
}

fn undefined_type(name: &Ident, types: &TypeTable) -> Diagnostic {
    let mut d = Diagnostic::new(
        Code::UndefinedType,
        name.span,
        format!("type `{}` is not declared", name.name),
    )
    .with_label("undefined type");
    d = with_suggestion(
        d,
        &name.name,
        types.names.iter().map(|s| s.as_str()),
        "declare it in the domain's `(:types ...)`",
    );
    d
}

fn check_type_spec(g: &Typed, types: &TypeTable, diags: &mut Diagnostics) {
    let names: Vec<&Ident> = match &g.ty {
        None => vec![],
        Some(TypeSpec::Name(t)) => vec![t],
        Some(TypeSpec::Either(ts)) => ts.iter().collect(),
    };
    for t in names {
        if !types.index.contains_key(&t.name) {
            diags.push(undefined_type(t, types));
        }
    }
}

fn domain_info(d: &Domain, diags: &mut Diagnostics) -> DomainInfo {
    let mut types = TypeTable::new();
    // Declare every type first, then the parents, so order does not matter.
    for g in d.types.iter().flatten() {
        for n in &g.names {
            types.add(&n.name);
        }
    }
    // Parents may be declared only as parents (`a - b` with `b` never listed):
    // PDDL accepts that, so they become types too.
    for g in d.types.iter().flatten() {
        match &g.ty {
            Some(TypeSpec::Name(t)) => {
                types.add(&t.name);
            }
            Some(TypeSpec::Either(ts)) => {
                for t in ts {
                    types.add(&t.name);
                }
            }
            None => {}
        }
    }
    for g in d.types.iter().flatten() {
        let set = type_set_of(&types, g);
        for n in &g.names {
            let i = types.index[&n.name];
            for &p in &set {
                if p != i && p != 0 {
                    if types.is_subtype(p, i) {
                        diags.push(
                            Diagnostic::new(
                                Code::CyclicType,
                                n.span,
                                format!("type `{}` is its own supertype", n.name),
                            )
                            .with_label("in a cycle of supertypes")
                            .with_help("remove one of the `- type` links of the cycle"),
                        );
                    } else if !types.parents[i].contains(&p) {
                        types.parents[i].push(p);
                    }
                }
            }
        }
    }
    let mut constants = Vec::new();
    let mut seen: HashMap<String, Span> = HashMap::new();
    for g in d.constants.iter().flatten() {
        check_type_spec(g, &types, diags);
        let set = type_set_of(&types, g);
        for n in &g.names {
            if let Some(prev) = seen.insert(n.name.clone(), n.span) {
                diags.push(dup(n, prev, "constant"));
                continue;
            }
            constants.push((n.name.clone(), set[0], n.span));
        }
    }
    let mut preds = Vec::new();
    let mut pred_index = HashMap::new();
    for s in d.predicates.iter().flatten() {
        if let Some(&i) = pred_index.get(&s.name.name) {
            let prev: &Pred = &preds[i];
            diags.push(dup(&s.name, prev.span, "predicate"));
            continue;
        }
        let mut params = Vec::new();
        for g in &s.params {
            check_type_spec(g, &types, diags);
            let set = type_set_of(&types, g);
            for _ in &g.names {
                params.push(set.clone());
            }
        }
        pred_index.insert(s.name.name.clone(), preds.len());
        preds.push(Pred {
            name: s.name.name.clone(),
            params,
            span: s.name.span,
        });
    }
    let mut functions = Vec::new();
    for s in d.functions.iter().flatten() {
        let n: usize = s.params.iter().map(|g| g.names.len()).sum();
        functions.push((s.name.name.clone(), n));
    }
    let mut seen_actions: HashMap<String, Span> = HashMap::new();
    for a in &d.actions {
        if let Some(prev) = seen_actions.insert(a.name.name.clone(), a.name.span) {
            diags.push(dup(&a.name, prev, "action"));
        }
    }
    DomainInfo {
        types,
        constants,
        preds,
        pred_index,
        functions,
    }
}

fn dup(n: &Ident, prev: Span, what: &str) -> Diagnostic {
    Diagnostic::new(
        Code::Duplicate,
        n.span,
        format!("{what} `{}` is declared twice", n.name),
    )
    .with_label("second declaration")
    .with_secondary(prev, "first declaration")
    .with_help(format!("remove or rename one of the two {what}s"))
}

/// What names a formula may use.
struct Scope<'a> {
    info: &'a DomainInfo,
    /// Objects (constants and, in a problem, its objects) with their types.
    objects: &'a HashMap<String, usize>,
    vars: Vec<(String, Vec<usize>)>,
    used_preds: &'a mut Vec<bool>,
}

impl Scope<'_> {
    fn push_vars(&mut self, groups: &[Typed], diags: &mut Diagnostics) -> usize {
        let n = self.vars.len();
        for g in groups {
            check_type_spec(g, &self.info.types, diags);
            let set = type_set_of(&self.info.types, g);
            for v in &g.names {
                self.vars.push((v.name.clone(), set.clone()));
            }
        }
        n
    }

    fn term_type(&self, t: &Term, diags: &mut Diagnostics) -> Option<Vec<usize>> {
        match t {
            Term::Var(v) => match self.vars.iter().rev().find(|(n, _)| n == &v.name) {
                Some((_, set)) => Some(set.clone()),
                None => {
                    let mut d = Diagnostic::new(
                        Code::UndefinedVariable,
                        v.span,
                        format!("variable `{}` is not bound here", v.name),
                    )
                    .with_label("unbound variable");
                    d = with_suggestion(
                        d,
                        &v.name,
                        self.vars.iter().map(|(n, _)| n.as_str()),
                        "bind it in `:parameters`, `forall` or `exists`",
                    );
                    diags.push(d);
                    None
                }
            },
            Term::Const(c) => match self.objects.get(&c.name) {
                Some(&t) => Some(vec![t]),
                None => {
                    let mut d = Diagnostic::new(
                        Code::UndefinedObject,
                        c.span,
                        format!("object `{}` is not declared", c.name),
                    )
                    .with_label("undefined object");
                    d = with_suggestion(d, &c.name, self.objects.keys().map(|s| s.as_str()), "declare it in `(:constants ...)` of the domain or `(:objects ...)` of the problem");
                    diags.push(d);
                    None
                }
            },
        }
    }

    fn atom(&mut self, a: &Atom, diags: &mut Diagnostics) {
        let Some(&pi) = self.info.pred_index.get(&a.pred.name) else {
            let mut d = Diagnostic::new(
                Code::UndefinedFluent,
                a.pred.span,
                format!("predicate `{}` is not declared", a.pred.name),
            )
            .with_label("undefined predicate");
            d = with_suggestion(
                d,
                &a.pred.name,
                self.info.preds.iter().map(|p| p.name.as_str()),
                "declare it in the domain's `(:predicates ...)`",
            );
            diags.push(d);
            for t in &a.args {
                self.term_type(t, diags);
            }
            return;
        };
        self.used_preds[pi] = true;
        let pred = &self.info.preds[pi];
        if pred.params.len() != a.args.len() {
            diags.push(
                Diagnostic::new(
                    Code::WrongArity,
                    a.span,
                    format!(
                        "predicate `{}` takes {} argument{}, given {}",
                        a.pred.name,
                        pred.params.len(),
                        if pred.params.len() == 1 { "" } else { "s" },
                        a.args.len()
                    ),
                )
                .with_label("wrong number of arguments")
                .with_secondary(pred.span, "declared here"),
            );
        }
        for (k, t) in a.args.iter().enumerate() {
            let Some(ty) = self.term_type(t, diags) else {
                continue;
            };
            let Some(want) = pred.params.get(k) else {
                continue;
            };
            // A constant must be of the parameter's type; a variable's type
            // must overlap it (mdpsim is no stricter).
            let fits = ty.iter().any(|&a| {
                self.info.types.in_set(a, want)
                    || want.iter().any(|&w| self.info.types.is_subtype(w, a))
            });
            if !fits {
                let want_names: Vec<&str> = want
                    .iter()
                    .map(|&w| self.info.types.names[w].as_str())
                    .collect();
                let have: Vec<&str> = ty
                    .iter()
                    .map(|&w| self.info.types.names[w].as_str())
                    .collect();
                diags.push(
                    Diagnostic::new(
                        Code::ArgumentType,
                        t.ident().span,
                        format!(
                            "argument {} of `{}` must be of type `{}`, this is of type `{}`",
                            k + 1,
                            a.pred.name,
                            want_names.join(" or "),
                            have.join(" or ")
                        ),
                    )
                    .with_label("wrong type")
                    .with_secondary(pred.span, "declared here"),
                );
            }
        }
    }

    fn gd(&mut self, g: &Gd, diags: &mut Diagnostics) {
        match &g.kind {
            GdKind::And(xs) | GdKind::Or(xs) => {
                for x in xs {
                    self.gd(x, diags);
                }
            }
            GdKind::Not(x) => self.gd(x, diags),
            GdKind::Imply(a, b) => {
                self.gd(a, diags);
                self.gd(b, diags);
            }
            GdKind::Forall(vs, b) | GdKind::Exists(vs, b) => {
                let n = self.push_vars(vs, diags);
                self.gd(b, diags);
                self.vars.truncate(n);
            }
            GdKind::Eq(a, b) => {
                self.term_type(a, diags);
                self.term_type(b, diags);
            }
            GdKind::Atom(a) => self.atom(a, diags),
        }
    }

    fn fluent(&mut self, f: &Fluent, diags: &mut Diagnostics) {
        let known =
            f.name.name == "reward" || self.info.functions.iter().any(|(n, _)| n == &f.name.name);
        if !known {
            diags.push(
                Diagnostic::new(
                    Code::UndefinedFunction,
                    f.name.span,
                    format!("numeric fluent `{}` is not declared", f.name.name),
                )
                .with_label("undefined function")
                .with_help(
                    "effects may change `(reward)`, or a function declared in `(:functions ...)`",
                ),
            );
        }
        for t in &f.args {
            self.term_type(t, diags);
        }
    }

    fn eff(&mut self, e: &Effect, diags: &mut Diagnostics) {
        match &e.kind {
            EffectKind::And(xs) => {
                for x in xs {
                    self.eff(x, diags);
                }
            }
            EffectKind::Add(a) | EffectKind::Del(a) => self.atom(a, diags),
            EffectKind::Forall(vs, b) => {
                let n = self.push_vars(vs, diags);
                self.eff(b, diags);
                self.vars.truncate(n);
            }
            EffectKind::When(c, b) => {
                self.gd(c, diags);
                self.eff(b, diags);
            }
            EffectKind::Prob(outs) => {
                let mut sum = 0.0;
                for (q, o) in outs {
                    if !(q.value >= 0.0) || !q.value.is_finite() {
                        diags.push(
                            Diagnostic::new(
                                Code::ProbabilityRange,
                                q.span,
                                format!("outcome probability {} is not a number in [0, 1]", q.text),
                            )
                            .with_label("not a probability")
                            .with_help("write a probability between 0 and 1, as a decimal or a fraction like 1/3"),
                        );
                    } else {
                        sum += q.value;
                    }
                    self.eff(o, diags);
                }
                if sum > 1.0 + 1e-9 {
                    diags.push(
                        Diagnostic::new(
                            Code::ProbabilityRange,
                            e.span,
                            format!("the outcome probabilities add up to {sum}, more than 1"),
                        )
                        .with_label("probabilities above 1 in all")
                        .with_help("the outcomes of one `probabilistic` exclude each other; their probabilities may add up to at most 1 (the rest is \"no change\")"),
                    );
                }
            }
            EffectKind::Increase(f, q) | EffectKind::Decrease(f, q) => {
                self.fluent(f, diags);
                finite(q, "an amount", diags);
            }
        }
    }
}

/// A number that must be finite.
fn finite(q: &Quantity, what: &str, diags: &mut Diagnostics) -> bool {
    if q.value.is_finite() {
        return true;
    }
    diags.push(
        Diagnostic::new(
            Code::InstanceValue,
            q.span,
            format!("{what} must be a finite number, found {}", q.text),
        )
        .with_label("not a finite number")
        .with_help("write a decimal or a fraction with a non-zero denominator"),
    );
    false
}

fn constants_map(info: &DomainInfo) -> HashMap<String, usize> {
    info.constants
        .iter()
        .map(|(n, t, _)| (n.clone(), *t))
        .collect()
}

fn check_domain_body(d: &Domain, info: &DomainInfo, diags: &mut Diagnostics) {
    let objects = constants_map(info);
    let mut used = vec![false; info.preds.len()];
    for a in &d.actions {
        let mut scope = Scope {
            info,
            objects: &objects,
            vars: Vec::new(),
            used_preds: &mut used,
        };
        // Parameters of one action must differ.
        let mut names: HashMap<&str, Span> = HashMap::new();
        for g in a.param_groups() {
            for v in &g.names {
                if let Some(prev) = names.insert(v.name.as_str(), v.span) {
                    diags.push(dup(v, prev, "parameter"));
                }
            }
        }
        scope.push_vars(a.param_groups(), diags);
        if let Some(Some(g)) = &a.precondition {
            scope.gd(g, diags);
        }
        if let Some(Some(e)) = &a.effect {
            scope.eff(e, diags);
        }
    }
    for (k, p) in info.preds.iter().enumerate() {
        if !used[k] {
            diags.push(
                Diagnostic::new(
                    Code::UnusedPredicate,
                    p.span,
                    format!("predicate `{}` is never used by an action", p.name),
                )
                .with_label("declared but no precondition or effect mentions it")
                .with_help("remove it, or use it; a predicate only a goal reads can never change"),
            );
        }
    }
}

fn check_problem(
    d: &Domain,
    info: &DomainInfo,
    p: &Problem,
    diags: &mut Diagnostics,
) -> Option<ProblemModel> {
    let before = diags.error_count();
    let mut objects: Vec<String> = Vec::new();
    let mut object_types: Vec<usize> = Vec::new();
    let mut object_index: HashMap<String, usize> = HashMap::new();
    let mut spans: Vec<Span> = Vec::new();
    for (n, t, s) in &info.constants {
        object_index.insert(n.clone(), objects.len());
        objects.push(n.clone());
        object_types.push(*t);
        spans.push(*s);
    }
    for g in p.objects.iter().flatten() {
        check_type_spec(g, &info.types, diags);
        let set = type_set_of(&info.types, g);
        for n in &g.names {
            if let Some(&prev) = object_index.get(&n.name) {
                // IPPC files repeat objects (with the same type) now and then;
                // a different type is an error.
                if object_types[prev] != set[0] {
                    diags.push(dup(n, spans[prev], "object"));
                }
                continue;
            }
            object_index.insert(n.name.clone(), objects.len());
            objects.push(n.name.clone());
            object_types.push(set[0]);
            spans.push(n.span);
        }
    }
    let types_by_name: HashMap<String, usize> = object_index
        .iter()
        .map(|(n, &i)| (n.clone(), object_types[i]))
        .collect();
    let mut used = vec![false; info.preds.len()];
    let mut scope = Scope {
        info,
        objects: &types_by_name,
        vars: Vec::new(),
        used_preds: &mut used,
    };
    for i in p.init.iter().flatten() {
        match i {
            InitItem::Atom(a) => {
                for t in &a.args {
                    if let Term::Var(v) = t {
                        diags.push(
                            Diagnostic::new(
                                Code::ArgumentType,
                                v.span,
                                "the initial state holds ground atoms; this is a variable",
                            )
                            .with_label("variable in the initial state")
                            .with_help("name an object here"),
                        );
                    }
                }
                scope.atom(a, diags);
            }
            InitItem::Value(f, _) => scope.fluent(f, diags),
        }
    }
    if let Some(Some(g)) = &p.goal {
        scope.gd(g, diags);
    }
    if let Some(q) = &p.goal_reward {
        finite(q, "the goal reward", diags);
    }
    if let Some(q) = &p.horizon {
        if finite(q, "the horizon", diags) && (q.value < 1.0 || q.value.fract() != 0.0) {
            diags.push(
                Diagnostic::new(
                    Code::InstanceValue,
                    q.span,
                    format!(
                        "the horizon must be a positive whole number, found {}",
                        q.text
                    ),
                )
                .with_label("not a number of steps"),
            );
        }
    }
    if let Some(q) = &p.discount {
        if finite(q, "the discount", diags) && !(0.0..=1.0).contains(&q.value) {
            diags.push(
                Diagnostic::new(
                    Code::InstanceValue,
                    q.span,
                    format!("the discount must be in [0, 1], found {}", q.text),
                )
                .with_label("out of range"),
            );
        }
    }
    if let Some(m) = &p.metric {
        let n = &m.fluent.name.name;
        if n != "reward"
            && n != "goal-achieved"
            && n != "total-time"
            && !info.functions.iter().any(|(f, _)| f == n)
        {
            diags.push(
                Diagnostic::new(
                    Code::UndefinedFunction,
                    m.fluent.name.span,
                    format!(
                        "metric `{n}` is neither `reward`, `goal-achieved` nor a declared function"
                    ),
                )
                .with_label("unknown metric")
                .with_help("IPPC problems use `(:metric maximize (reward))`"),
            );
        }
    }
    if diags.error_count() != before {
        return None;
    }
    Some(ProblemModel {
        domain: d.clone(),
        problem: p.clone(),
        types: info.types.clone(),
        objects,
        object_types,
        object_index,
        preds: info.preds.clone(),
        pred_index: info.pred_index.clone(),
    })
}
