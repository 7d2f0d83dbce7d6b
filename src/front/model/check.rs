//! Name resolution and type checking of one set of RDDL files.
//!
//! Each block is checked on its own, then instances are matched with their
//! domain and non-fluents block by name. Every problem becomes a diagnostic
//! and checking goes on, so one run reports everything. Expressions get a
//! type ([`Ty`]); `Ty::Unknown` marks an expression whose error has already
//! been reported, so that one mistake does not cascade into many.

use super::types::*;
use crate::diag::{Code, Diagnostic, Diagnostics};
use crate::source::Span;
use crate::syntax::ast::{self, *};
use crate::syntax::printer;
use petgraph::graph::DiGraph;
use std::collections::{HashMap, HashSet};

#[derive(Clone, Debug)]
pub struct CheckOptions {
    /// Report warnings (unused declarations and the like).
    pub warnings: bool,
}

impl Default for CheckOptions {
    fn default() -> Self {
        CheckOptions { warnings: true }
    }
}

/// Checks the blocks of one set of files and builds their model.
pub fn check(files: &[ast::RddlFile], diags: &mut Diagnostics, opts: &CheckOptions) -> Model {
    let mut domains: Vec<&ast::Domain> = Vec::new();
    let mut nfs: Vec<&ast::NonFluents> = Vec::new();
    let mut insts: Vec<&ast::Instance> = Vec::new();
    for f in files {
        for b in &f.blocks {
            match b {
                Block::Domain(d) => domains.push(d),
                Block::NonFluents(n) => nfs.push(n),
                Block::Instance(i) => insts.push(i),
            }
        }
    }
    report_duplicates(diags, "domain", domains.iter().map(|d| &d.name));
    report_duplicates(diags, "non-fluents block", nfs.iter().map(|d| &d.name));
    report_duplicates(diags, "instance", insts.iter().map(|d| &d.name));

    let mut model = Model::default();
    let mut facts = Vec::new();
    for d in &domains {
        let (dm, f) = DomainChecker::run(d, diags);
        model.domains.push(dm);
        facts.push(f);
    }
    let find_domain = |name: &Ident, diags: &mut Diagnostics, what: &str| -> Option<usize> {
        let i = model.domains.iter().position(|d| d.name == name.name);
        if i.is_none() {
            let known: Vec<&str> = model.domains.iter().map(|d| d.name.as_str()).collect();
            let mut diag = Diagnostic::new(
                Code::UnknownDomain,
                name.span,
                format!("{what} names unknown domain `{}`", name.name),
            )
            .with_label("no domain of this name in the files checked");
            diag = with_suggestion(diag, &name.name, known.iter().copied(), "domain")
                .unwrap_or_else(|d| {
                    d.with_help("check the domain's file together with this one (files of one folder form a set)")
                });
            diags.push(diag);
        }
        i
    };
    for n in &nfs {
        let domain = match &n.domain {
            Some(id) => find_domain(id, diags, "non-fluents block"),
            None => {
                diags.push(
                    Diagnostic::new(
                        Code::MissingField,
                        n.name.span,
                        format!("non-fluents block `{}` names no domain", n.name.name),
                    )
                    .with_label("needs `domain = ...;`")
                    .with_help("add `domain = <name>;` as the first line of the block"),
                );
                None
            }
        };
        let values = match domain {
            Some(di) => {
                let dm = &model.domains[di];
                let objects = collect_objects(dm, &[&dm.ast.objects, &n.objects], diags);
                check_object_refs(&facts[di], dm, &objects, diags, &n.name);
                let vals = n.values.as_deref().unwrap_or(&[]);
                check_assignments(dm, &objects, vals, FluentKind::NonFluent, diags)
            }
            None => Vec::new(),
        };
        model.non_fluents.push(NonFluentsModel {
            name: n.name.name.clone(),
            domain,
            ast: (*n).clone(),
            values,
        });
    }
    for inst in &insts {
        let im = check_instance(inst, &model, &facts, &nfs, diags, opts, find_domain);
        model.instances.push(im);
    }
    if opts.warnings {
        for (di, f) in facts.iter().enumerate() {
            unused_warnings(&model.domains[di], f, diags);
        }
    }
    model
}

/// "`what` `name` is defined twice", pointing at both definitions.
fn duplicate(what: &str, verb: &str, span: Span, name: &str, first: Span) -> Diagnostic {
    Diagnostic::new(
        Code::Duplicate,
        span,
        format!("{what} `{name}` is {verb} twice"),
    )
    .with_label(format!("{verb} again here"))
    .with_secondary(first, format!("first {verb} here"))
}

fn report_duplicates<'a>(
    diags: &mut Diagnostics,
    what: &str,
    names: impl Iterator<Item = &'a Ident>,
) {
    let mut seen: HashMap<&str, Span> = HashMap::new();
    for n in names {
        if let Some(first) = seen.get(n.name.as_str()) {
            diags.push(
                duplicate(what, "defined", n.span, &n.name, *first)
                    .with_help(format!("rename one of them: {what} names must be unique")),
            );
        } else {
            seen.insert(&n.name, n.span);
        }
    }
}

/// Adds "did you mean" help when a close name exists; returns the diagnostic
/// unchanged (as `Err`) when none does.
fn with_suggestion<'a>(
    d: Diagnostic,
    name: &str,
    candidates: impl Iterator<Item = &'a str>,
    what: &str,
) -> Result<Diagnostic, Diagnostic> {
    let mut best: Option<(f64, &str)> = None;
    for c in candidates {
        let score = strsim::normalized_damerau_levenshtein(&name.to_lowercase(), &c.to_lowercase());
        if score >= 0.6 && best.is_none_or(|(b, _)| score > b) {
            best = Some((score, c));
        }
    }
    match best {
        Some((_, c)) => {
            let article = if what.starts_with(['a', 'e', 'i', 'o', 'u']) {
                "an"
            } else {
                "a"
            };
            Ok(d.with_help(format!(
                "{article} {what} with a similar name exists: `{c}`"
            )))
        }
        None => Err(d),
    }
}

/// What checking a domain learned that instances need, and what the unused
/// warnings need.
#[derive(Default, Debug)]
pub struct DomainFacts {
    /// Object constants the domain's expressions mention, with the type
    /// expected where known; they must exist in every instance.
    object_refs: Vec<(String, Span, Option<TypeId>)>,
    used_pvars: HashSet<PVarId>,
    used_types: HashSet<TypeId>,
}

/// The type of an expression as the checker sees it.
#[derive(Clone, Debug, PartialEq)]
enum Ty {
    Bool,
    Int,
    Real,
    Object(TypeId),
    Enum(TypeId),
    /// An enum literal `@v`, compatible with every enum type that has `v`.
    EnumVal(String),
    /// An object constant whose type is known only in an instance.
    ObjConst,
    /// An error was already reported for this expression.
    Unknown,
}

impl Ty {
    fn is_numeric(&self) -> bool {
        matches!(self, Ty::Bool | Ty::Int | Ty::Real | Ty::Unknown)
    }
    fn is_bool(&self) -> bool {
        matches!(self, Ty::Bool | Ty::Unknown)
    }
}

fn value_ty(v: ValueType) -> Ty {
    match v {
        ValueType::Bool => Ty::Bool,
        ValueType::Int => Ty::Int,
        ValueType::Real => Ty::Real,
        ValueType::Object(t) => Ty::Object(t),
        ValueType::Enum(t) => Ty::Enum(t),
    }
}

fn describe(dm: &DomainModel, t: &Ty) -> String {
    match t {
        Ty::Bool => "a bool".into(),
        Ty::Int => "an int".into(),
        Ty::Real => "a real".into(),
        Ty::Object(id) => format!("an object of type `{}`", dm.ty(*id).name),
        Ty::Enum(id) => format!("a value of enum `{}`", dm.ty(*id).name),
        Ty::EnumVal(v) => format!("the enum value `@{v}`"),
        Ty::ObjConst => "an object".into(),
        Ty::Unknown => "an unknown type".into(),
    }
}

fn describe_vt(dm: &DomainModel, v: ValueType) -> String {
    describe(dm, &value_ty(v))
}

/// Whether a value of type `got` may be stored in (or passed as) `want`.
fn assignable(dm: &DomainModel, want: ValueType, got: &Ty) -> bool {
    match (want, got) {
        (_, Ty::Unknown) => true,
        (ValueType::Bool, Ty::Bool) => true,
        (ValueType::Int, Ty::Bool | Ty::Int) => true,
        (ValueType::Real, Ty::Bool | Ty::Int | Ty::Real) => true,
        (ValueType::Enum(t), Ty::Enum(u)) => t == *u,
        (ValueType::Enum(t), Ty::EnumVal(v)) => enum_has(dm, t, v),
        (ValueType::Object(t), Ty::Object(u)) => dm.is_subtype(*u, t),
        (ValueType::Object(_), Ty::ObjConst) => true,
        _ => false,
    }
}

fn enum_has(dm: &DomainModel, t: TypeId, v: &str) -> bool {
    matches!(&dm.ty(t).kind, TypeKind::Enum { values } if values.iter().any(|x| x == v))
}

struct DomainChecker<'a> {
    ast: &'a ast::Domain,
    dm: DomainModel,
    diags: &'a mut Diagnostics,
    facts: DomainFacts,
    /// Interm/derived fluent dependencies: (from, to, where).
    interm_edges: Vec<(PVarId, PVarId, Span)>,
    /// The fluent whose cpf is being checked.
    current: Option<PVarId>,
    /// Kinds of the fluents whose cpfs have been given, by name, for duplicates.
    cpf_spans: HashMap<PVarId, Span>,
}

/// Bound variables and their types; `None` when the type was undefined.
type Scope = Vec<(String, Option<TypeId>)>;

impl<'a> DomainChecker<'a> {
    fn run(d: &'a ast::Domain, diags: &'a mut Diagnostics) -> (DomainModel, DomainFacts) {
        let dm = DomainModel {
            name: d.name.name.clone(),
            ast: d.clone(),
            types: Vec::new(),
            type_index: HashMap::new(),
            pvars: Vec::new(),
            pvar_index: HashMap::new(),
            objects: Vec::new(),
        };
        let mut c = DomainChecker {
            ast: d,
            dm,
            diags,
            facts: DomainFacts::default(),
            interm_edges: Vec::new(),
            current: None,
            cpf_spans: HashMap::new(),
        };
        c.types();
        c.domain_objects();
        c.pvariables();
        c.cpfs();
        c.interm_cycles();
        if let Some(r) = &d.reward {
            let t = c.expr(r, &mut Vec::new());
            if !t.is_numeric() {
                let msg = format!("the reward must be a number, found {}", describe(&c.dm, &t));
                c.diags.push(
                    Diagnostic::new(Code::ValueType, r.span, msg)
                        .with_label("not a number")
                        .with_help(
                            "the reward is a real-valued expression; booleans count as 0 and 1",
                        ),
                );
            }
        }
        for (list, what) in [
            (&d.state_action_constraints, "state-action constraint"),
            (&d.action_preconditions, "action precondition"),
            (&d.state_invariants, "state invariant"),
        ] {
            for e in list.iter() {
                let t = c.expr(e, &mut Vec::new());
                c.expect_bool(e, &t, what);
            }
        }
        (c.dm, c.facts)
    }

    fn push(&mut self, d: Diagnostic) {
        self.diags.push(d);
    }

    // ---------------------------------------------------------------- types

    fn types(&mut self) {
        let mut seen: HashMap<String, Span> = HashMap::new();
        for t in &self.ast.types {
            if let Some(first) = seen.get(&t.name.name) {
                let d = duplicate("type", "defined", t.name.span, &t.name.name, *first);
                self.push(d);
                continue;
            }
            if matches!(t.name.name.as_str(), "bool" | "int" | "real" | "object") {
                let d = Diagnostic::new(
                    Code::Duplicate,
                    t.name.span,
                    format!(
                        "`{}` is a built-in type and cannot be redefined",
                        t.name.name
                    ),
                )
                .with_label("built-in type name");
                self.push(d);
                continue;
            }
            seen.insert(t.name.name.clone(), t.name.span);
            let id = TypeId(self.dm.types.len() as u32);
            let kind = match &t.kind {
                TypeDefKind::Enum(vals) => {
                    let mut vs: Vec<String> = Vec::new();
                    for v in vals {
                        if vs.contains(&v.name) {
                            let d = Diagnostic::new(
                                Code::Duplicate,
                                v.span,
                                format!(
                                    "enum value `@{}` appears twice in `{}`",
                                    v.name, t.name.name
                                ),
                            )
                            .with_label("repeated value");
                            self.diags.push(d);
                        } else {
                            vs.push(v.name.clone());
                        }
                    }
                    TypeKind::Enum { values: vs }
                }
                _ => TypeKind::Object { parent: None },
            };
            self.dm.types.push(TypeInfo {
                name: t.name.name.clone(),
                kind,
            });
            self.dm.type_index.insert(t.name.name.clone(), id);
        }
        // Parents, now that every name is known.
        for t in &self.ast.types {
            let TypeDefKind::Sub(parent) = &t.kind else {
                continue;
            };
            let Some(id) = self.dm.type_id(&t.name.name) else {
                continue;
            };
            match self.dm.type_id(&parent.name) {
                Some(p) if matches!(self.dm.ty(p).kind, TypeKind::Object { .. }) => {
                    self.facts.used_types.insert(p);
                    self.dm.types[id.0 as usize].kind = TypeKind::Object { parent: Some(p) };
                }
                Some(_) => {
                    let d = Diagnostic::new(
                        Code::UndefinedType,
                        parent.span,
                        format!("`{}` is an enum type and cannot be extended", parent.name),
                    )
                    .with_label("not an object type")
                    .with_help("only object types can have subtypes");
                    self.push(d);
                }
                None => {
                    let msg = if matches!(parent.name.as_str(), "bool" | "int" | "real") {
                        format!("`{}` is a value type and cannot be extended", parent.name)
                    } else {
                        format!("undefined type `{}`", parent.name)
                    };
                    let d = Diagnostic::new(Code::UndefinedType, parent.span, msg)
                        .with_label("not an object type of this domain");
                    let names: Vec<String> = self.dm.types.iter().map(|t| t.name.clone()).collect();
                    let d =
                        with_suggestion(d, &parent.name, names.iter().map(|s| s.as_str()), "type")
                            .unwrap_or_else(|d| {
                                d.with_help("declare it in `types { ... }`, e.g. `t : object;`")
                            });
                    self.push(d);
                }
            }
        }
        // Cycles in the parent relation.
        for t in &self.ast.types {
            let Some(start) = self.dm.type_id(&t.name.name) else {
                continue;
            };
            let mut cur = start;
            let mut steps = 0;
            while let TypeKind::Object { parent: Some(p) } = self.dm.ty(cur).kind {
                steps += 1;
                if p == start {
                    let d = Diagnostic::new(
                        Code::CyclicType,
                        t.name.span,
                        format!("type `{}` extends itself", t.name.name),
                    )
                    .with_label("part of a cycle of parent types")
                    .with_help("the parent types must end at `object`");
                    self.push(d);
                    // Break the cycle so later passes terminate.
                    self.dm.types[start.0 as usize].kind = TypeKind::Object { parent: None };
                    break;
                }
                if steps > self.dm.types.len() {
                    break;
                }
                cur = p;
            }
        }
    }

    fn domain_objects(&mut self) {
        for o in &self.ast.objects {
            let Some(t) = self.object_type(&o.ty) else {
                continue;
            };
            for n in &o.objects {
                self.dm.objects.push((t, n.name.clone()));
            }
        }
    }

    /// Resolves a type name used for objects (an object type).
    fn object_type(&mut self, id: &Ident) -> Option<TypeId> {
        match self.dm.type_id(&id.name) {
            Some(t) if matches!(self.dm.ty(t).kind, TypeKind::Object { .. }) => Some(t),
            Some(_) => {
                let d = Diagnostic::new(
                    Code::ValueType,
                    id.span,
                    format!(
                        "`{}` is an enum type; its values are declared with the type",
                        id.name
                    ),
                )
                .with_label("enum type")
                .with_help("objects can only be given for object types");
                self.push(d);
                None
            }
            None => {
                self.undefined_type(id);
                None
            }
        }
    }

    fn undefined_type(&mut self, id: &Ident) {
        let d = Diagnostic::new(
            Code::UndefinedType,
            id.span,
            format!("undefined type `{}`", id.name),
        )
        .with_label("not declared in `types`");
        let mut names: Vec<String> = self.dm.types.iter().map(|t| t.name.clone()).collect();
        names.extend(["bool", "int", "real"].map(String::from));
        let d = with_suggestion(d, &id.name, names.iter().map(|s| s.as_str()), "type")
            .unwrap_or_else(|d| d.with_help("declare it in `types { ... }`, e.g. `t : object;`"));
        self.push(d);
    }

    fn value_type(&mut self, id: &Ident) -> Option<ValueType> {
        match id.name.as_str() {
            "bool" => Some(ValueType::Bool),
            "int" => Some(ValueType::Int),
            "real" => Some(ValueType::Real),
            n => match self.dm.type_id(n) {
                Some(t) => {
                    self.facts.used_types.insert(t);
                    Some(match self.dm.ty(t).kind {
                        TypeKind::Object { .. } => ValueType::Object(t),
                        TypeKind::Enum { .. } => ValueType::Enum(t),
                    })
                }
                None => {
                    self.undefined_type(id);
                    None
                }
            },
        }
    }

    // ---------------------------------------------------------------- pvariables

    fn pvariables(&mut self) {
        let mut spans: HashMap<String, Span> = HashMap::new();
        for v in &self.ast.pvariables {
            if let Some(first) = spans.get(&v.name.name) {
                let d = duplicate("pvariable", "declared", v.name.span, &v.name.name, *first);
                self.push(d);
                continue;
            }
            spans.insert(v.name.name.clone(), v.name.span);
            let mut params = Vec::new();
            for p in &v.params {
                match self.dm.type_id(&p.name) {
                    Some(t) => {
                        self.facts.used_types.insert(t);
                        params.push(t);
                    }
                    None if matches!(p.name.as_str(), "bool" | "int" | "real") => {
                        let d = Diagnostic::new(
                            Code::ArgumentType,
                            p.span,
                            format!(
                                "parameters range over objects or enum values, not `{}`",
                                p.name
                            ),
                        )
                        .with_label("not an object or enum type");
                        self.push(d);
                    }
                    None => self.undefined_type(p),
                }
            }
            let range = self.value_type(&v.range).unwrap_or(ValueType::Real);
            let range_ok = self.dm.type_id(&v.range.name).is_some()
                || matches!(v.range.name.as_str(), "bool" | "int" | "real");
            let default = match (&v.default, v.kind) {
                (Some(lit), FluentKind::Observ | FluentKind::Interm | FluentKind::Derived) => {
                    let d = Diagnostic::new(
                        Code::BadDeclaration,
                        lit.span,
                        format!("{}s take no default value", v.kind.keyword()),
                    )
                    .with_label("remove this default")
                    .with_help("their value is always given by their cpf");
                    self.push(d);
                    None
                }
                (Some(lit), _) if range_ok => match literal_value(&self.dm, lit, range, None) {
                    Ok(val) => Some(val),
                    Err(msg) => {
                        let d = Diagnostic::new(Code::ValueType, lit.span, msg)
                            .with_label(format!("expected {}", describe_vt(&self.dm, range)));
                        self.push(d);
                        None
                    }
                },
                (None, FluentKind::State | FluentKind::NonFluent | FluentKind::Action) => {
                    let d = Diagnostic::new(
                        Code::BadDeclaration,
                        v.span,
                        format!(
                            "{} `{}` has no default value",
                            v.kind.keyword(),
                            v.name.name
                        ),
                    )
                    .with_label("needs `default = ...`")
                    .with_help(format!(
                        "write `{{ {}, {}, default = ... }}`",
                        v.kind.keyword(),
                        v.range.name
                    ));
                    self.push(d);
                    None
                }
                _ => None,
            };
            if let Some((_, span)) = &v.level {
                if !matches!(v.kind, FluentKind::Interm | FluentKind::Derived) {
                    let d = Diagnostic::new(
                        Code::BadDeclaration,
                        *span,
                        format!(
                            "only interm-fluents have a level, not {}s",
                            v.kind.keyword()
                        ),
                    )
                    .with_label("remove this level");
                    self.push(d);
                }
            }
            let id = PVarId(self.dm.pvars.len() as u32);
            self.dm.pvars.push(PVarSig {
                name: v.name.name.clone(),
                kind: v.kind,
                params,
                range,
                default,
                level: v.level.map(|(l, _)| l),
                cpf: None,
            });
            self.dm.pvar_index.insert(v.name.name.clone(), id);
        }
    }

    // ---------------------------------------------------------------- cpfs

    fn cpfs(&mut self) {
        for (ci, cpf) in self.ast.cpfs.iter().enumerate() {
            let head = &cpf.head;
            let Some(id) = self.dm.pvar_id(&head.name.name) else {
                let d = Diagnostic::new(
                    Code::CpfForUndeclared,
                    head.name.span,
                    format!("cpf for undeclared fluent `{}`", head.name.name),
                )
                .with_label("not declared in `pvariables`");
                let names: Vec<String> = self.dm.pvars.iter().map(|p| p.name.clone()).collect();
                let d = with_suggestion(
                    d,
                    &head.name.name,
                    names.iter().map(|s| s.as_str()),
                    "fluent",
                )
                .unwrap_or_else(|d| d.with_help("declare it in `pvariables { ... }`"));
                self.push(d);
                // Still check the body, with the head's variables untyped.
                let mut scope: Scope = head
                    .args()
                    .iter()
                    .filter_map(|a| match &a.kind {
                        ExprKind::Var(v) => Some((v.clone(), None)),
                        _ => None,
                    })
                    .collect();
                self.current = None;
                self.expr(&cpf.expr, &mut scope);
                continue;
            };
            let sig = self.dm.pvar(id).clone();
            if !sig.kind.has_cpf() {
                let d = Diagnostic::new(
                    Code::WrongFluentKind,
                    head.name.span,
                    format!(
                        "`{}` is a {} and cannot have a cpf",
                        sig.name,
                        sig.kind.keyword()
                    ),
                )
                .with_label("defined here")
                .with_help(match sig.kind {
                    FluentKind::Action => "action values are chosen by the planner",
                    _ => "non-fluent values are given in a `non-fluents` block",
                });
                self.push(d);
                continue;
            }
            if let Some(first) = self.cpf_spans.get(&id) {
                let d = Diagnostic::new(
                    Code::Duplicate,
                    head.name.span,
                    format!("`{}` has two cpfs", sig.name),
                )
                .with_label("second cpf")
                .with_secondary(*first, "first cpf");
                self.push(d);
                continue;
            }
            self.cpf_spans.insert(id, head.span);
            self.dm.pvars[id.0 as usize].cpf = Some(ci);
            let want_prime = sig.kind == FluentKind::State;
            if head.primed != want_prime {
                let msg = if want_prime {
                    format!(
                        "the cpf of state fluent `{}` must define its next value `{}'`",
                        sig.name, sig.name
                    )
                } else {
                    format!(
                        "{} `{}` is defined without a prime",
                        sig.kind.keyword(),
                        sig.name
                    )
                };
                let d = Diagnostic::new(Code::Priming, head.span, msg).with_label(if want_prime {
                    "add `'` after the name"
                } else {
                    "remove the `'`"
                });
                self.push(d);
            }
            let args = head.args();
            let mut scope: Scope = Vec::new();
            if args.len() != sig.params.len() {
                let d = Diagnostic::new(
                    Code::WrongArity,
                    head.span,
                    format!(
                        "`{}` takes {} argument{}, but its cpf head has {}",
                        sig.name,
                        sig.params.len(),
                        plural(sig.params.len()),
                        args.len()
                    ),
                )
                .with_label("wrong number of arguments");
                self.push(d);
            }
            for (a, t) in args.iter().zip(sig.params.iter()) {
                match &a.kind {
                    ExprKind::Var(v) => {
                        if scope.iter().any(|(n, _)| n == v) {
                            let d = Diagnostic::new(
                                Code::Duplicate,
                                a.span,
                                format!("variable `?{v}` appears twice in the cpf head"),
                            )
                            .with_label("repeated variable");
                            self.push(d);
                        }
                        scope.push((v.clone(), Some(*t)));
                    }
                    _ => {
                        let d = Diagnostic::new(
                            Code::ArgumentType,
                            a.span,
                            "cpf heads take variables such as `?x` as arguments",
                        )
                        .with_label("not a variable");
                        self.push(d);
                    }
                }
            }
            self.current = Some(id);
            let t = self.expr(&cpf.expr, &mut scope);
            self.current = None;
            if !assignable(&self.dm, sig.range, &t) {
                let hint = match (sig.range, &t) {
                    (ValueType::Bool, Ty::Real | Ty::Int) => {
                        "a bool fluent needs a bool expression: compare (`x > 0`) or sample with `Bernoulli(p)`"
                    }
                    (ValueType::Int, Ty::Real) => "round it with `round[...]` or `floor[...]`, or declare the fluent `real`",
                    _ => "change the expression or the fluent's range",
                };
                let d = Diagnostic::new(
                    Code::ValueType,
                    cpf.expr.span,
                    format!(
                        "cpf of `{}` gives {}, but `{}` is {}",
                        sig.name,
                        describe(&self.dm, &t),
                        sig.name,
                        describe_vt(&self.dm, sig.range)
                    ),
                )
                .with_label(format!("this is {}", describe(&self.dm, &t)))
                .with_help(hint);
                self.push(d);
            }
        }
        // Fluents that need a cpf and have none.
        for v in &self.ast.pvariables {
            let Some(id) = self.dm.pvar_id(&v.name.name) else {
                continue;
            };
            let sig = self.dm.pvar(id);
            if sig.kind.has_cpf() && sig.cpf.is_none() && !self.cpf_spans.contains_key(&id) {
                let (name, kind) = (sig.name.clone(), sig.kind);
                let prime = if kind == FluentKind::State { "'" } else { "" };
                let d = Diagnostic::new(
                    Code::MissingCpf,
                    v.name.span,
                    format!("{} `{}` has no cpf", kind.keyword(), name),
                )
                .with_label("declared here")
                .with_help(format!(
                    "add `{name}{prime}(...) = ...;` to the `cpfs` section"
                ));
                self.push(d);
            }
        }
    }

    fn interm_cycles(&mut self) {
        let n = self.dm.pvars.len();
        let mut g: DiGraph<PVarId, Span> = DiGraph::new();
        let nodes: Vec<_> = (0..n).map(|i| g.add_node(PVarId(i as u32))).collect();
        for (a, b, s) in &self.interm_edges {
            g.add_edge(nodes[a.0 as usize], nodes[b.0 as usize], *s);
        }
        for scc in petgraph::algo::tarjan_scc(&g) {
            let self_loop = scc.len() == 1 && g.find_edge(scc[0], scc[0]).is_some();
            if scc.len() < 2 && !self_loop {
                continue;
            }
            let mut ids: Vec<PVarId> = scc.iter().map(|&x| g[x]).collect();
            ids.sort();
            let names: Vec<String> = ids
                .iter()
                .map(|&i| format!("`{}`", self.dm.pvar(i).name))
                .collect();
            // Point at the edges inside the cycle.
            let mut edges: Vec<Span> = g
                .edge_indices()
                .filter(|&e| {
                    let (a, b) = g.edge_endpoints(e).expect("edge exists");
                    scc.contains(&a) && scc.contains(&b)
                })
                .map(|e| g[e])
                .collect();
            edges.sort();
            let mut d = Diagnostic::new(
                Code::CyclicInterm,
                edges[0],
                format!(
                    "interm fluents depend on each other in a cycle: {}",
                    names.join(" → ")
                ),
            )
            .with_label("this reference closes the cycle")
            .with_help(
                "an interm fluent may only read interm fluents computed before it (lower levels)",
            );
            for s in edges.iter().skip(1) {
                d = d.with_secondary(*s, "part of the cycle");
            }
            self.push(d);
        }
    }

    fn expect_bool(&mut self, e: &Expr, t: &Ty, what: &str) {
        if !t.is_bool() {
            let d = Diagnostic::new(
                Code::ValueType,
                e.span,
                format!("a {what} must be a bool, found {}", describe(&self.dm, t)),
            )
            .with_label("not a bool")
            .with_help("use a comparison such as `x <= 1`");
            self.push(d);
        }
    }

    // ---------------------------------------------------------------- expressions

    fn expr(&mut self, e: &Expr, scope: &mut Scope) -> Ty {
        match &e.kind {
            ExprKind::Bool(_) => Ty::Bool,
            ExprKind::Int(_) => Ty::Int,
            ExprKind::Real(_) | ExprKind::PosInf | ExprKind::NegInf => Ty::Real,
            ExprKind::Var(v) => match scope.iter().rev().find(|(n, _)| n == v) {
                Some((_, None)) => Ty::Unknown,
                Some((_, Some(t))) => match self.dm.ty(*t).kind {
                    TypeKind::Object { .. } => Ty::Object(*t),
                    TypeKind::Enum { .. } => Ty::Enum(*t),
                },
                None => {
                    let d = Diagnostic::new(
                        Code::UndefinedVariable,
                        e.span,
                        format!("undefined variable `?{v}`"),
                    )
                    .with_label("not bound here");
                    let names: Vec<&str> = scope.iter().map(|(n, _)| n.as_str()).collect();
                    let d = with_suggestion(d, v, names.into_iter(), "variable").unwrap_or_else(|d| {
                        d.with_help("bind it in the cpf head or with a quantifier such as `exists_{?x : t}`")
                    });
                    self.push(d);
                    Ty::Unknown
                }
            },
            ExprKind::Enum(v) => {
                let known =
                    self.dm.types.iter().any(
                        |t| matches!(&t.kind, TypeKind::Enum { values } if values.contains(v)),
                    );
                if known {
                    Ty::EnumVal(v.clone())
                } else {
                    self.undefined_enum(v, e.span);
                    Ty::Unknown
                }
            }
            ExprKind::Object(o) => {
                self.object_ref(o, e.span, None);
                Ty::ObjConst
            }
            ExprKind::PVar(p) => self.pvar(p, scope),
            ExprKind::Unary(UnOp::Not, x) => {
                let t = self.expr(x, scope);
                if !t.is_bool() {
                    self.operand_error(x, &t, "`~`", "a bool");
                }
                Ty::Bool
            }
            ExprKind::Unary(UnOp::Neg, x) => {
                let t = self.expr(x, scope);
                match t {
                    Ty::Bool | Ty::Int => Ty::Int,
                    Ty::Real => Ty::Real,
                    Ty::Unknown => Ty::Unknown,
                    _ => {
                        self.operand_error(x, &t, "`-`", "a number");
                        Ty::Unknown
                    }
                }
            }
            ExprKind::Binary(op, a, b) => {
                let ta = self.expr(a, scope);
                let tb = self.expr(b, scope);
                self.binary(*op, a, &ta, b, &tb)
            }
            ExprKind::Aggregation { op, vars, body } => {
                let n = scope.len();
                let mut var_types = Vec::new();
                for v in vars {
                    match self.dm.type_id(&v.ty.name) {
                        Some(t) => {
                            self.facts.used_types.insert(t);
                            scope.push((v.var.name.clone(), Some(t)));
                            var_types.push(t);
                        }
                        None => {
                            self.undefined_type(&v.ty);
                            // Bound without a type, so its uses do not cascade.
                            scope.push((v.var.name.clone(), None));
                        }
                    }
                }
                if var_types.len() < vars.len() {
                    self.expr(body, scope);
                    scope.truncate(n);
                    return Ty::Unknown;
                }
                let t = self.expr(body, scope);
                scope.truncate(n);
                match op {
                    AggOp::Forall | AggOp::Exists => {
                        if !t.is_bool() {
                            self.operand_error(body, &t, &format!("`{}_`", op.keyword()), "a bool");
                        }
                        Ty::Bool
                    }
                    AggOp::Sum | AggOp::Prod | AggOp::Min | AggOp::Max => match t {
                        Ty::Bool | Ty::Int => {
                            if matches!(op, AggOp::Min | AggOp::Max) && t == Ty::Bool {
                                Ty::Bool
                            } else {
                                Ty::Int
                            }
                        }
                        Ty::Real => Ty::Real,
                        Ty::Unknown => Ty::Unknown,
                        _ => {
                            self.operand_error(
                                body,
                                &t,
                                &format!("`{}_`", op.keyword()),
                                "a number",
                            );
                            Ty::Unknown
                        }
                    },
                    AggOp::Argmin | AggOp::Argmax => {
                        if !t.is_numeric() {
                            self.operand_error(
                                body,
                                &t,
                                &format!("`{}_`", op.keyword()),
                                "a number",
                            );
                        }
                        if vars.len() != 1 {
                            let d = Diagnostic::new(
                                Code::WrongArity,
                                e.span,
                                format!("`{}_` takes exactly one variable", op.keyword()),
                            )
                            .with_label(format!("{} variables given", vars.len()));
                            self.push(d);
                            return Ty::Unknown;
                        }
                        let t = var_types[0];
                        match self.dm.ty(t).kind {
                            TypeKind::Object { .. } => Ty::Object(t),
                            TypeKind::Enum { .. } => Ty::Enum(t),
                        }
                    }
                }
            }
            ExprKind::If {
                cond,
                then,
                otherwise,
            } => {
                let tc = self.expr(cond, scope);
                if !tc.is_bool() {
                    self.operand_error(cond, &tc, "`if`", "a bool");
                }
                let tt = self.expr(then, scope);
                let te = self.expr(otherwise, scope);
                self.join(
                    &tt,
                    &te,
                    then.span,
                    otherwise.span,
                    "the branches of this if-then-else",
                )
            }
            ExprKind::Switch { scrutinee, cases } => {
                let ts = self.expr(scrutinee, scope);
                let mut result: Option<(Ty, Span)> = None;
                for c in cases {
                    if let Some(p) = &c.pattern {
                        self.switch_pattern(p, &ts);
                    }
                    let t = self.expr(&c.body, scope);
                    result = Some(match result {
                        None => (t, c.body.span),
                        Some((r, rs)) => {
                            let j = self.join(&r, &t, rs, c.body.span, "the cases of this switch");
                            (j, rs)
                        }
                    });
                }
                result.map(|r| r.0).unwrap_or(Ty::Unknown)
            }
            ExprKind::Call { func, args } => self.call(e, func, args, scope),
            ExprKind::Dist {
                kind,
                type_arg,
                args,
                cases,
            } => self.dist(e, *kind, type_arg.as_ref(), args, cases, scope),
        }
    }

    fn undefined_enum(&mut self, v: &str, span: Span) {
        let all: Vec<String> = self
            .dm
            .types
            .iter()
            .filter_map(|t| match &t.kind {
                TypeKind::Enum { values } => Some(values.clone()),
                _ => None,
            })
            .flatten()
            .collect();
        let d = Diagnostic::new(
            Code::UndefinedEnumValue,
            span,
            format!("undefined enum value `@{v}`"),
        )
        .with_label("not a value of any enum type");
        let d = with_suggestion(d, v, all.iter().map(|s| s.as_str()), "enum value").unwrap_or_else(
            |d| d.with_help("enum values are declared with their type: `t : {@a, @b};`"),
        );
        self.push(d);
    }

    fn object_ref(&mut self, name: &str, span: Span, expected: Option<TypeId>) {
        // Objects the domain declares itself are checked now.
        if let Some((t, _)) = self.dm.objects.iter().find(|(_, n)| n == name) {
            if let Some(exp) = expected {
                if !self.dm.is_subtype(*t, exp) {
                    let d = Diagnostic::new(
                        Code::ArgumentType,
                        span,
                        format!(
                            "object `{name}` is of type `{}`, but `{}` is expected",
                            self.dm.ty(*t).name,
                            self.dm.ty(exp).name
                        ),
                    )
                    .with_label("wrong type");
                    self.push(d);
                }
            }
            return;
        }
        self.facts
            .object_refs
            .push((name.to_string(), span, expected));
    }

    fn operand_error(&mut self, x: &Expr, t: &Ty, op: &str, want: &str) {
        if *t == Ty::Unknown {
            return;
        }
        let d = Diagnostic::new(
            Code::ValueType,
            x.span,
            format!("{op} needs {want}, found {}", describe(&self.dm, t)),
        )
        .with_label(format!("this is {}", describe(&self.dm, t)));
        self.push(d);
    }

    fn join(&mut self, a: &Ty, b: &Ty, sa: Span, sb: Span, what: &str) -> Ty {
        use Ty::*;
        match (a, b) {
            (Unknown, _) | (_, Unknown) => Unknown,
            (Bool, Bool) => Bool,
            (Bool | Int, Bool | Int) => Int,
            (Bool | Int | Real, Bool | Int | Real) => Real,
            (Enum(x), Enum(y)) if x == y => Enum(*x),
            (Enum(x), EnumVal(v)) | (EnumVal(v), Enum(x)) if enum_has(&self.dm, *x, v) => Enum(*x),
            (EnumVal(v), EnumVal(w)) => {
                if v == w {
                    EnumVal(v.clone())
                } else {
                    // Two literals: the enum type that has both.
                    match self.dm.types.iter().position(|t| {
                        matches!(&t.kind, TypeKind::Enum { values } if values.contains(v) && values.contains(w))
                    }) {
                        Some(i) => Enum(TypeId(i as u32)),
                        None => self.mismatch(a, b, sa, sb, what),
                    }
                }
            }
            (Object(x), Object(y)) => {
                if self.dm.is_subtype(*x, *y) {
                    Object(*y)
                } else if self.dm.is_subtype(*y, *x) {
                    Object(*x)
                } else {
                    self.mismatch(a, b, sa, sb, what)
                }
            }
            (Object(x), ObjConst) | (ObjConst, Object(x)) => Object(*x),
            (ObjConst, ObjConst) => ObjConst,
            _ => self.mismatch(a, b, sa, sb, what),
        }
    }

    fn mismatch(&mut self, a: &Ty, b: &Ty, sa: Span, sb: Span, what: &str) -> Ty {
        let d = Diagnostic::new(
            Code::ValueType,
            sb,
            format!(
                "{what} have different types: {} and {}",
                describe(&self.dm, a),
                describe(&self.dm, b)
            ),
        )
        .with_label(format!("this is {}", describe(&self.dm, b)))
        .with_secondary(sa, format!("this is {}", describe(&self.dm, a)));
        self.push(d);
        Ty::Unknown
    }

    fn binary(&mut self, op: BinOp, a: &Expr, ta: &Ty, b: &Expr, tb: &Ty) -> Ty {
        let sym = format!("`{}`", op.symbol());
        if op.is_logical() {
            if !ta.is_bool() {
                self.operand_error(a, ta, &sym, "bool operands");
            }
            if !tb.is_bool() {
                self.operand_error(b, tb, &sym, "bool operands");
            }
            return Ty::Bool;
        }
        if op.is_comparison() {
            let both_numeric = ta.is_numeric() && tb.is_numeric();
            if matches!(op, BinOp::Eq | BinOp::Neq) {
                if !both_numeric {
                    // Enums and objects compare for equality with their own kind.
                    let t = self.join(ta, tb, a.span, b.span, &format!("the two sides of {sym}"));
                    let _ = t;
                }
            } else if !both_numeric {
                if !ta.is_numeric() {
                    self.operand_error(a, ta, &sym, "numbers");
                }
                if !tb.is_numeric() {
                    self.operand_error(b, tb, &sym, "numbers");
                }
            }
            return Ty::Bool;
        }
        // Arithmetic.
        let mut bad = false;
        for (x, t) in [(a, ta), (b, tb)] {
            if !t.is_numeric() {
                self.operand_error(x, t, &sym, "numbers");
                bad = true;
            }
        }
        if bad || *ta == Ty::Unknown || *tb == Ty::Unknown {
            return Ty::Unknown;
        }
        if op == BinOp::Div || *ta == Ty::Real || *tb == Ty::Real {
            Ty::Real
        } else {
            Ty::Int
        }
    }

    fn switch_pattern(&mut self, p: &Literal, scrutinee: &Ty) {
        match (&p.kind, scrutinee) {
            (LitKind::Enum(v), Ty::Enum(t)) => {
                if !enum_has(&self.dm, *t, v) {
                    let d = Diagnostic::new(
                        Code::UndefinedEnumValue,
                        p.span,
                        format!("`@{v}` is not a value of enum `{}`", self.dm.ty(*t).name),
                    )
                    .with_label("not in this enum");
                    self.push(d);
                }
            }
            (LitKind::Enum(v), _) => {
                let known =
                    self.dm.types.iter().any(
                        |t| matches!(&t.kind, TypeKind::Enum { values } if values.contains(v)),
                    );
                if !known {
                    self.undefined_enum(v, p.span);
                }
            }
            (LitKind::Object(o) | LitKind::Name(o), t) => {
                let exp = match t {
                    Ty::Object(t) => Some(*t),
                    _ => None,
                };
                self.object_ref(o, p.span, exp);
            }
            _ => {}
        }
    }

    fn pvar(&mut self, p: &PVarExpr, scope: &mut Scope) -> Ty {
        let Some(id) = self.dm.pvar_id(&p.name.name) else {
            // (Bare names in argument position, where rddlsim takes them for
            // objects, never reach here: see the argument loop below.)
            let d = Diagnostic::new(
                Code::UndefinedFluent,
                p.name.span,
                format!("undefined fluent `{}`", p.name.name),
            )
            .with_label("not declared in `pvariables`");
            let names: Vec<String> = self.dm.pvars.iter().map(|p| p.name.clone()).collect();
            let bare = p.args.is_none() && !p.primed;
            let d = with_suggestion(d, &p.name.name, names.iter().map(|s| s.as_str()), "fluent")
                .unwrap_or_else(|d| {
                    d.with_help(if bare {
                        format!("declare it in `pvariables {{ ... }}`; an object is written `${}` outside argument lists", p.name.name)
                    } else {
                        "declare it in `pvariables { ... }`".to_string()
                    })
                });
            self.push(d);
            for a in p.args() {
                self.expr(a, scope);
            }
            return Ty::Unknown;
        };
        let sig = self.dm.pvar(id).clone();
        self.facts.used_pvars.insert(id);
        if p.primed && sig.kind != FluentKind::State {
            let d = Diagnostic::new(
                Code::Priming,
                p.span,
                format!("`{}'`: only state fluents have a next value", sig.name),
            )
            .with_label(format!("`{}` is a {}", sig.name, sig.kind.keyword()))
            .with_help("remove the `'`");
            self.push(d);
        }
        if let Some(cur) = self.current {
            let cur_kind = self.dm.pvar(cur).kind;
            if matches!(cur_kind, FluentKind::Interm | FluentKind::Derived)
                && matches!(sig.kind, FluentKind::Interm | FluentKind::Derived)
            {
                self.interm_edges.push((cur, id, p.span));
            }
        }
        let args = p.args();
        if args.len() != sig.params.len() {
            let d = Diagnostic::new(
                Code::WrongArity,
                p.span,
                arity_message(&sig.name, sig.params.len(), args.len()),
            )
            .with_label(format!(
                "expected {} argument{}",
                sig.params.len(),
                plural(sig.params.len())
            ))
            .with_help(format!(
                "`{}` is declared as `{}`",
                sig.name,
                self.signature(&sig)
            ));
            self.push(d);
        }
        for (i, a) in args.iter().enumerate() {
            let want = sig.params.get(i).copied();
            // Bare names in argument position are objects or nullary fluents.
            let t = match (&a.kind, want) {
                (ExprKind::PVar(q), Some(w))
                    if q.args.is_none() && !q.primed && self.dm.pvar_id(&q.name.name).is_none() =>
                {
                    self.arg_object(&q.name.name, a.span, w);
                    continue;
                }
                (ExprKind::Object(o), Some(w)) => {
                    self.arg_object(o, a.span, w);
                    continue;
                }
                _ => self.expr(a, scope),
            };
            let Some(w) = want else { continue };
            let want_vt = match self.dm.ty(w).kind {
                TypeKind::Object { .. } => ValueType::Object(w),
                TypeKind::Enum { .. } => ValueType::Enum(w),
            };
            if !assignable(&self.dm, want_vt, &t) {
                let d = Diagnostic::new(
                    Code::ArgumentType,
                    a.span,
                    format!(
                        "argument {} of `{}` must be {}, found {}",
                        i + 1,
                        sig.name,
                        describe_vt(&self.dm, want_vt),
                        describe(&self.dm, &t)
                    ),
                )
                .with_label(format!("this is {}", describe(&self.dm, &t)))
                .with_help(format!(
                    "`{}` is declared as `{}`",
                    sig.name,
                    self.signature(&sig)
                ));
                self.push(d);
            }
        }
        value_ty(sig.range)
    }

    fn arg_object(&mut self, name: &str, span: Span, want: TypeId) {
        match &self.dm.ty(want).kind {
            TypeKind::Enum { values } => {
                if !values.iter().any(|v| v == name) {
                    let d = Diagnostic::new(
                        Code::ArgumentType,
                        span,
                        format!(
                            "`{name}` is not a value of enum `{}`",
                            self.dm.ty(want).name
                        ),
                    )
                    .with_label("expected an enum value")
                    .with_help("enum values are written with `@`");
                    self.push(d);
                }
            }
            TypeKind::Object { .. } => self.object_ref(name, span, Some(want)),
        }
    }

    fn signature(&self, sig: &PVarSig) -> String {
        let params: Vec<&str> = sig
            .params
            .iter()
            .map(|t| self.dm.ty(*t).name.as_str())
            .collect();
        let range = match sig.range {
            ValueType::Bool => "bool".to_string(),
            ValueType::Int => "int".to_string(),
            ValueType::Real => "real".to_string(),
            ValueType::Object(t) | ValueType::Enum(t) => self.dm.ty(t).name.clone(),
        };
        if params.is_empty() {
            format!("{} : {{ {}, {} }}", sig.name, sig.kind.keyword(), range)
        } else {
            format!(
                "{}({}) : {{ {}, {} }}",
                sig.name,
                params.join(", "),
                sig.kind.keyword(),
                range
            )
        }
    }

    fn call(&mut self, e: &Expr, func: &Ident, args: &[Expr], scope: &mut Scope) -> Ty {
        let tys: Vec<Ty> = args.iter().map(|a| self.expr(a, scope)).collect();
        let Some((min, max)) = builtin_arity(&func.name) else {
            let d = Diagnostic::new(
                Code::UndefinedFunction,
                func.span,
                format!("unknown function `{}`", func.name),
            )
            .with_label("not a built-in function");
            let d = with_suggestion(d, &func.name, BUILTINS.iter().map(|b| b.0), "function")
                .unwrap_or_else(|d| {
                    d.with_help(format!(
                        "the built-in functions are {}",
                        BUILTINS.iter().map(|b| b.0).collect::<Vec<_>>().join(", ")
                    ))
                });
            self.push(d);
            return Ty::Unknown;
        };
        if args.len() < min || args.len() > max {
            let n = if min == max {
                min.to_string()
            } else {
                format!("{min} or {max}")
            };
            let d = Diagnostic::new(
                Code::WrongArity,
                e.span,
                format!(
                    "`{}` takes {n} argument{}, but {} given",
                    func.name,
                    plural(max),
                    args.len()
                ),
            )
            .with_label("wrong number of arguments");
            self.push(d);
            return Ty::Unknown;
        }
        for (a, t) in args.iter().zip(&tys) {
            if !t.is_numeric() {
                self.operand_error(a, t, &format!("`{}`", func.name), "numbers");
                return Ty::Unknown;
            }
        }
        let widest = if tys.contains(&Ty::Unknown) {
            Ty::Unknown
        } else if tys.contains(&Ty::Real) {
            Ty::Real
        } else {
            Ty::Int
        };
        match func.name.as_str() {
            "div" | "mod" | "sgn" | "round" | "floor" | "ceil" => Ty::Int,
            "min" | "max" | "abs" => widest,
            _ => Ty::Real,
        }
    }

    fn dist(
        &mut self,
        e: &Expr,
        kind: DistKind,
        type_arg: Option<&Ident>,
        args: &[Expr],
        cases: &[DistCase],
        scope: &mut Scope,
    ) -> Ty {
        let tys: Vec<Ty> = args.iter().map(|a| self.expr(a, scope)).collect();
        let arity = match kind {
            DistKind::KronDelta
            | DistKind::DiracDelta
            | DistKind::Bernoulli
            | DistKind::Exponential
            | DistKind::Poisson
            | DistKind::Geometric => 1,
            DistKind::Normal
            | DistKind::Uniform
            | DistKind::Gamma
            | DistKind::Weibull
            | DistKind::Binomial
            | DistKind::Beta => 2,
            DistKind::Discrete | DistKind::UnnormDiscrete => 0,
            DistKind::Dirichlet => 1,
            DistKind::Multinomial => 1,
        };
        if args.len() != arity {
            let d = Diagnostic::new(
                Code::WrongArity,
                e.span,
                format!(
                    "`{}` takes {arity} {}argument{}, but {} given",
                    kind.name(),
                    if kind.is_typed() { "value " } else { "" },
                    plural(arity),
                    args.len()
                ),
            )
            .with_label("wrong number of arguments")
            .with_help(dist_usage(kind));
            self.push(d);
            return Ty::Unknown;
        }
        if kind == DistKind::KronDelta {
            return tys[0].clone();
        }
        for (a, t) in args.iter().zip(&tys) {
            if !t.is_numeric() {
                self.operand_error(a, t, &format!("`{}`", kind.name()), "numbers");
            }
        }
        // Constant probabilities must lie in [0, 1].
        let prob_arg = match kind {
            DistKind::Bernoulli | DistKind::Geometric => Some(0),
            DistKind::Binomial => Some(1),
            _ => None,
        };
        if let Some(i) = prob_arg {
            self.check_probability(&args[i], kind.name());
        }
        match kind {
            DistKind::Bernoulli => Ty::Bool,
            DistKind::Poisson | DistKind::Binomial | DistKind::Geometric => Ty::Int,
            DistKind::Discrete | DistKind::UnnormDiscrete | DistKind::Multinomial => {
                let Some(t) = type_arg.and_then(|ta| self.dist_type(ta)) else {
                    for c in cases {
                        self.expr(&c.prob, scope);
                    }
                    return Ty::Unknown;
                };
                let mut total = Some(0.0);
                for c in cases {
                    let name = match &c.value.kind {
                        LitKind::Enum(v) | LitKind::Object(v) | LitKind::Name(v) => v.clone(),
                        _ => String::new(),
                    };
                    match &self.dm.ty(t).kind {
                        TypeKind::Enum { values } => {
                            if !values.contains(&name) {
                                let d = Diagnostic::new(
                                    Code::UndefinedEnumValue,
                                    c.value.span,
                                    format!(
                                        "`@{name}` is not a value of enum `{}`",
                                        self.dm.ty(t).name
                                    ),
                                )
                                .with_label("not in this enum");
                                self.push(d);
                            }
                        }
                        TypeKind::Object { .. } => self.object_ref(&name, c.value.span, Some(t)),
                    }
                    let tp = self.expr(&c.prob, scope);
                    if !tp.is_numeric() {
                        self.operand_error(&c.prob, &tp, "a probability", "a number");
                    }
                    if kind != DistKind::UnnormDiscrete {
                        self.check_probability(&c.prob, kind.name());
                    }
                    total = match (total, const_value(&c.prob)) {
                        (Some(s), Some(p)) => Some(s + p),
                        _ => None,
                    };
                }
                if kind != DistKind::UnnormDiscrete {
                    if let Some(s) = total {
                        if (s - 1.0).abs() > 1e-6 && !cases.is_empty() {
                            let d = Diagnostic::new(
                                Code::ProbabilityRange,
                                e.span,
                                format!(
                                    "the probabilities of this {} add up to {s}, not 1",
                                    kind.name()
                                ),
                            )
                            .with_label("constant probabilities")
                            .with_help("use `UnnormDiscrete` for weights that are normalised at sampling time");
                            self.push(d);
                        }
                    }
                }
                if kind == DistKind::Multinomial {
                    // One count per member of the type: the cpf's fluent has
                    // a parameter of it (checked when grounding).
                    return Ty::Int;
                }
                match self.dm.ty(t).kind {
                    TypeKind::Enum { .. } => Ty::Enum(t),
                    TypeKind::Object { .. } => Ty::Object(t),
                }
            }
            DistKind::Dirichlet => {
                if let Some(ta) = type_arg {
                    self.dist_type(ta);
                }
                // One share per member of the type (see Multinomial).
                Ty::Real
            }
            _ => Ty::Real,
        }
    }

    fn dist_type(&mut self, ta: &Ident) -> Option<TypeId> {
        match self.dm.type_id(&ta.name) {
            Some(t) => {
                self.facts.used_types.insert(t);
                Some(t)
            }
            None => {
                self.undefined_type(ta);
                None
            }
        }
    }

    fn check_probability(&mut self, e: &Expr, what: &str) {
        if let Some(p) = const_value(e) {
            if !(0.0..=1.0).contains(&p) {
                let d = Diagnostic::new(
                    Code::ProbabilityRange,
                    e.span,
                    format!("{what} probability {} is outside [0, 1]", printer::real(p)),
                )
                .with_label("not a probability")
                .with_help("probabilities lie between 0 and 1");
                self.push(d);
            }
        }
    }
}

fn dist_usage(kind: DistKind) -> String {
    match kind {
        DistKind::KronDelta => "write `KronDelta(value)`".into(),
        DistKind::DiracDelta => "write `DiracDelta(value)`".into(),
        DistKind::Bernoulli => "write `Bernoulli(probability)`".into(),
        DistKind::Normal => "write `Normal(mean, variance)`".into(),
        DistKind::Uniform => "write `Uniform(lower, upper)`".into(),
        DistKind::Exponential => "write `Exponential(rate)`".into(),
        DistKind::Poisson => "write `Poisson(mean)`".into(),
        DistKind::Gamma => "write `Gamma(shape, scale)`".into(),
        DistKind::Weibull => "write `Weibull(shape, scale)`".into(),
        DistKind::Binomial => "write `Binomial(trials, probability)`".into(),
        DistKind::Geometric => "write `Geometric(probability)`".into(),
        DistKind::Beta => "write `Beta(alpha, beta)`".into(),
        DistKind::Discrete | DistKind::UnnormDiscrete => {
            format!("write `{}(type, @a : p1, @b : p2)`", kind.name())
        }
        DistKind::Dirichlet => "write `Dirichlet(type, alpha)`".into(),
        DistKind::Multinomial => "write `Multinomial(type, count, @a : p, @b : q, ...)`".into(),
    }
}

/// Built-in functions and their arities.
const BUILTINS: &[(&str, usize, usize)] = &[
    ("div", 2, 2),
    ("mod", 2, 2),
    ("min", 2, 2),
    ("max", 2, 2),
    ("abs", 1, 1),
    ("sgn", 1, 1),
    ("round", 1, 1),
    ("floor", 1, 1),
    ("ceil", 1, 1),
    ("pow", 2, 2),
    ("log", 1, 2),
    ("exp", 1, 1),
    ("ln", 1, 1),
    ("sqrt", 1, 1),
    ("cos", 1, 1),
    ("sin", 1, 1),
    ("tan", 1, 1),
    ("acos", 1, 1),
    ("asin", 1, 1),
    ("atan", 1, 1),
    ("cosh", 1, 1),
    ("sinh", 1, 1),
    ("tanh", 1, 1),
];

fn builtin_arity(name: &str) -> Option<(usize, usize)> {
    BUILTINS.iter().find(|b| b.0 == name).map(|b| (b.1, b.2))
}

/// "`p` takes 2 arguments, but 1 is given".
fn arity_message(name: &str, want: usize, got: usize) -> String {
    let verb = if got == 1 { "is" } else { "are" };
    format!(
        "`{name}` takes {want} argument{}, but {got} {verb} given",
        plural(want)
    )
}

fn plural(n: usize) -> &'static str {
    if n == 1 {
        ""
    } else {
        "s"
    }
}

/// The value of an expression made only of numeric literals.
pub fn const_value(e: &Expr) -> Option<f64> {
    match &e.kind {
        ExprKind::Int(n) => Some(*n as f64),
        ExprKind::Real(v) => Some(*v),
        ExprKind::Bool(b) => Some(if *b { 1.0 } else { 0.0 }),
        ExprKind::Unary(UnOp::Neg, x) => const_value(x).map(|v| -v),
        ExprKind::Binary(op, a, b) => {
            let (a, b) = (const_value(a)?, const_value(b)?);
            match op {
                BinOp::Add => Some(a + b),
                BinOp::Sub => Some(a - b),
                BinOp::Mul => Some(a * b),
                BinOp::Div if b != 0.0 => Some(a / b),
                _ => None,
            }
        }
        _ => None,
    }
}

/// Converts a literal to a value of type `want`. `objects` is the instance's
/// object table when known; without it object names are not checked.
fn literal_value(
    dm: &DomainModel,
    lit: &Literal,
    want: ValueType,
    objects: Option<&HashMap<TypeId, Vec<String>>>,
) -> Result<Value, String> {
    let found = match &lit.kind {
        LitKind::Bool(_) => "a bool",
        LitKind::Int(_) => "an int",
        LitKind::Real(_) => "a real",
        LitKind::PosInf | LitKind::NegInf => "an infinity",
        LitKind::Enum(_) => "an enum value",
        LitKind::Object(_) | LitKind::Name(_) => "an object",
    };
    let wrong = || {
        format!(
            "expected {} but found {found}, `{}`",
            describe_vt(dm, want),
            printer::literal(lit)
        )
    };
    match (want, &lit.kind) {
        (ValueType::Bool, LitKind::Bool(b)) => Ok(Value::Bool(*b)),
        (ValueType::Int, LitKind::Int(n)) => Ok(Value::Int(*n)),
        (ValueType::Int, LitKind::PosInf) => Ok(Value::Int(i64::MAX)),
        (ValueType::Int, LitKind::NegInf) => Ok(Value::Int(i64::MIN)),
        (ValueType::Real, LitKind::Int(n)) => Ok(Value::Real(*n as f64)),
        (ValueType::Real, LitKind::Real(v)) => Ok(Value::Real(*v)),
        (ValueType::Real, LitKind::PosInf) => Ok(Value::Real(f64::INFINITY)),
        (ValueType::Real, LitKind::NegInf) => Ok(Value::Real(f64::NEG_INFINITY)),
        (ValueType::Enum(t), LitKind::Enum(v)) => {
            if enum_has(dm, t, v) {
                Ok(Value::Symbol(v.clone()))
            } else {
                Err(format!("`@{v}` is not a value of enum `{}`", dm.ty(t).name))
            }
        }
        (ValueType::Enum(t), LitKind::Name(v)) if enum_has(dm, t, v) => Err(format!(
            "enum values are written with `@`: `@{v}`, not `{v}`"
        )),
        (ValueType::Object(t), LitKind::Object(o) | LitKind::Name(o)) => match objects {
            None => Ok(Value::Symbol(o.clone())),
            Some(objs) => {
                if objs.get(&t).is_some_and(|v| v.contains(o)) {
                    Ok(Value::Symbol(o.clone()))
                } else {
                    Err(format!(
                        "`{o}` is not an object of type `{}`",
                        dm.ty(t).name
                    ))
                }
            }
        },
        _ => Err(wrong()),
    }
}

/// The objects of an instance by type, from its object lists (domain's,
/// non-fluents' and instance's), with subtypes' objects added to their
/// ancestors. Reports duplicates and bad types.
fn collect_objects(
    dm: &DomainModel,
    lists: &[&Vec<ObjectsDef>],
    diags: &mut Diagnostics,
) -> HashMap<TypeId, Vec<String>> {
    let mut out: HashMap<TypeId, Vec<String>> = HashMap::new();
    let mut seen: HashMap<String, Span> = HashMap::new();
    for list in lists {
        for od in list.iter() {
            let t = match dm.type_id(&od.ty.name) {
                Some(t) if matches!(dm.ty(t).kind, TypeKind::Object { .. }) => t,
                Some(_) => {
                    diags.push(
                        Diagnostic::new(
                            Code::ValueType,
                            od.ty.span,
                            format!(
                                "`{}` is an enum type; its values are declared with the type",
                                od.ty.name
                            ),
                        )
                        .with_label("enum type")
                        .with_help("objects can only be given for object types"),
                    );
                    continue;
                }
                None => {
                    let d = Diagnostic::new(
                        Code::UndefinedType,
                        od.ty.span,
                        format!("undefined type `{}` in domain `{}`", od.ty.name, dm.name),
                    )
                    .with_label("not a type of the domain");
                    let names: Vec<&str> = dm.types.iter().map(|t| t.name.as_str()).collect();
                    diags.push(
                        with_suggestion(d, &od.ty.name, names.into_iter(), "type")
                            .unwrap_or_else(|d| d),
                    );
                    continue;
                }
            };
            for o in &od.objects {
                if let Some(first) = seen.get(&o.name) {
                    diags.push(duplicate("object", "declared", o.span, &o.name, *first));
                    continue;
                }
                seen.insert(o.name.clone(), o.span);
                let mut cur = Some(t);
                let mut steps = 0;
                while let Some(c) = cur {
                    out.entry(c).or_default().push(o.name.clone());
                    steps += 1;
                    if steps > dm.types.len() {
                        break;
                    }
                    cur = match dm.ty(c).kind {
                        TypeKind::Object { parent } => parent,
                        _ => None,
                    };
                }
            }
        }
    }
    out
}

fn object_type_of(
    dm: &DomainModel,
    objects: &HashMap<TypeId, Vec<String>>,
    name: &str,
) -> Option<TypeId> {
    // The most specific type holding the object: the one with no subtype holding it.
    let holders: Vec<TypeId> = objects
        .iter()
        .filter(|(_, v)| v.iter().any(|o| o == name))
        .map(|(t, _)| *t)
        .collect();
    holders
        .iter()
        .copied()
        .find(|&t| holders.iter().all(|&u| u == t || !dm.is_subtype(u, t)))
}

/// Object constants of the domain's expressions must exist in each instance.
fn check_object_refs(
    facts: &DomainFacts,
    dm: &DomainModel,
    objects: &HashMap<TypeId, Vec<String>>,
    diags: &mut Diagnostics,
    block: &Ident,
) {
    for (name, span, expected) in &facts.object_refs {
        match object_type_of(dm, objects, name) {
            None => diags.push(
                Diagnostic::new(
                    Code::UndefinedObject,
                    *span,
                    format!("undefined fluent or object `{name}`"),
                )
                .with_label(format!(
                    "no fluent or object of this name in `{}`",
                    block.name
                ))
                .with_secondary(block.span, "in this block")
                .with_help(
                    "declare the object in `objects { ... }`, or the fluent in `pvariables`",
                ),
            ),
            Some(t) => {
                if let Some(exp) = expected {
                    if !dm.is_subtype(t, *exp) {
                        diags.push(
                            Diagnostic::new(
                                Code::ArgumentType,
                                *span,
                                format!(
                                    "object `{name}` is of type `{}`, but `{}` is expected",
                                    dm.ty(t).name,
                                    dm.ty(*exp).name
                                ),
                            )
                            .with_label("wrong type")
                            .with_secondary(block.span, "in this block"),
                        );
                    }
                }
            }
        }
    }
}

/// Checks the values of a non-fluents block (`kind` NonFluent) or an
/// init-state (`kind` State).
fn check_assignments(
    dm: &DomainModel,
    objects: &HashMap<TypeId, Vec<String>>,
    vals: &[PVarInst],
    kind: FluentKind,
    diags: &mut Diagnostics,
) -> Vec<Assignment> {
    let mut out = Vec::new();
    let mut seen: HashMap<(PVarId, Vec<String>), (Span, Value)> = HashMap::new();
    let section = if kind == FluentKind::NonFluent {
        "non-fluents"
    } else {
        "init-state"
    };
    for v in vals {
        let Some(id) = dm.pvar_id(&v.name.name) else {
            let d = Diagnostic::new(
                Code::UndefinedFluent,
                v.name.span,
                format!("undefined fluent `{}` in domain `{}`", v.name.name, dm.name),
            )
            .with_label("not declared in the domain");
            let names: Vec<&str> = dm
                .pvars
                .iter()
                .filter(|p| p.kind == kind)
                .map(|p| p.name.as_str())
                .collect();
            diags.push(
                with_suggestion(d, &v.name.name, names.into_iter(), "fluent").unwrap_or_else(|d| d),
            );
            continue;
        };
        let sig = dm.pvar(id);
        if sig.kind != kind {
            let want = kind.keyword();
            diags.push(
                Diagnostic::new(
                    Code::WrongFluentKind,
                    v.name.span,
                    format!(
                        "`{}` is a {}, but `{section}` only sets {want}s",
                        sig.name,
                        sig.kind.keyword()
                    ),
                )
                .with_label(format!("not a {want}"))
                .with_help(match kind {
                    FluentKind::NonFluent => "state fluents start in the instance's `init-state`",
                    _ => "non-fluents are set in a `non-fluents` block",
                }),
            );
            continue;
        }
        let args = v.args.as_deref().unwrap_or(&[]);
        if args.len() != sig.params.len() {
            diags.push(
                Diagnostic::new(
                    Code::WrongArity,
                    v.span,
                    arity_message(&sig.name, sig.params.len(), args.len()),
                )
                .with_label("wrong number of arguments"),
            );
            continue;
        }
        let mut names = Vec::new();
        let mut ok = true;
        for (a, &t) in args.iter().zip(&sig.params) {
            let name = match &a.kind {
                LitKind::Enum(s) | LitKind::Object(s) | LitKind::Name(s) => s.clone(),
                _ => String::new(),
            };
            match &dm.ty(t).kind {
                TypeKind::Enum { values } => {
                    if !values.contains(&name) {
                        ok = false;
                        diags.push(
                            Diagnostic::new(
                                Code::ArgumentType,
                                a.span,
                                format!("`{name}` is not a value of enum `{}`", dm.ty(t).name),
                            )
                            .with_label("not in this enum"),
                        );
                    }
                }
                TypeKind::Object { .. } => {
                    if !objects.get(&t).is_some_and(|os| os.contains(&name)) {
                        ok = false;
                        let d = match object_type_of(dm, objects, &name) {
                            Some(other) => Diagnostic::new(
                                Code::ArgumentType,
                                a.span,
                                format!(
                                    "`{name}` is of type `{}`, but `{}` takes `{}` here",
                                    dm.ty(other).name,
                                    sig.name,
                                    dm.ty(t).name
                                ),
                            )
                            .with_label("wrong type"),
                            None => {
                                let d = Diagnostic::new(
                                    Code::UndefinedObject,
                                    a.span,
                                    format!("undefined object `{name}`"),
                                )
                                .with_label(format!("not an object of type `{}`", dm.ty(t).name));
                                let cands: Vec<&str> = objects
                                    .get(&t)
                                    .map(|v| v.iter().map(|s| s.as_str()).collect())
                                    .unwrap_or_default();
                                with_suggestion(d, &name, cands.into_iter(), "object")
                                    .unwrap_or_else(|d| {
                                        d.with_help("declare it in the `objects` section")
                                    })
                            }
                        };
                        diags.push(d);
                    }
                }
            }
            names.push(name);
        }
        let value = match (&v.value, v.negated) {
            (Some(l), true) => {
                diags.push(
                    Diagnostic::new(
                        Code::InstanceValue,
                        l.span,
                        "a negated fluent cannot also be given a value",
                    )
                    .with_label("remove either the `~` or the value"),
                );
                continue;
            }
            (None, neg) => {
                if sig.range != ValueType::Bool {
                    diags.push(
                        Diagnostic::new(
                            Code::InstanceValue,
                            v.span,
                            format!(
                                "`{}` is {}, so it needs a value: `{} = ...;`",
                                sig.name,
                                describe_vt(dm, sig.range),
                                printer_inst_head(v)
                            ),
                        )
                        .with_label("no value given"),
                    );
                    continue;
                }
                Value::Bool(!neg)
            }
            (Some(l), false) => match literal_value(dm, l, sig.range, Some(objects)) {
                Ok(val) => val,
                Err(msg) => {
                    diags.push(
                        Diagnostic::new(
                            Code::InstanceValue,
                            l.span,
                            format!("wrong value for `{}`: {msg}", sig.name),
                        )
                        .with_label(format!("expected {}", describe_vt(dm, sig.range))),
                    );
                    continue;
                }
            },
        };
        if !ok {
            continue;
        }
        if let Some((first, prev)) = seen.get(&(id, names.clone())) {
            // rddlsim keeps the last value; the same value twice is harmless
            // (the IPPC 2014 triangle-tireworld files do it), two different
            // values are a contradiction.
            let d = if *prev == value {
                Diagnostic::new(
                    Code::RepeatedValue,
                    v.span,
                    format!("`{}` is given the same value twice", printer_inst_head(v)),
                )
                .with_label("repeated")
                .with_secondary(*first, "first given here")
                .with_help("remove one of the two lines")
            } else {
                Diagnostic::new(
                    Code::Duplicate,
                    v.span,
                    format!("`{}` is given two different values", printer_inst_head(v)),
                )
                .with_label("second value")
                .with_secondary(*first, "first value")
                .with_help("keep only the value you mean")
            };
            diags.push(d);
            continue;
        }
        seen.insert((id, names.clone()), (v.span, value.clone()));
        out.push(Assignment {
            pvar: id,
            args: names,
            value,
        });
    }
    out
}

fn printer_inst_head(v: &PVarInst) -> String {
    match &v.args {
        None => v.name.name.clone(),
        Some(a) => format!(
            "{}({})",
            v.name.name,
            a.iter()
                .map(printer::literal)
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

#[allow(clippy::too_many_arguments)]
fn check_instance(
    inst: &ast::Instance,
    model: &Model,
    facts: &[DomainFacts],
    nfs: &[&ast::NonFluents],
    diags: &mut Diagnostics,
    opts: &CheckOptions,
    find_domain: impl Fn(&Ident, &mut Diagnostics, &str) -> Option<usize>,
) -> InstanceModel {
    let missing = |diags: &mut Diagnostics, what: &str, example: &str| {
        diags.push(
            Diagnostic::new(
                Code::MissingField,
                inst.name.span,
                format!("instance `{}` has no `{what}`", inst.name.name),
            )
            .with_label(format!("needs `{example}`"))
            .with_help(format!("add `{example}` to the instance")),
        );
    };
    let domain = match &inst.domain {
        Some(id) => find_domain(id, diags, "instance"),
        None => {
            missing(diags, "domain", "domain = <name>;");
            None
        }
    };
    let mut non_fluents = None;
    if let Some(nf) = &inst.non_fluents {
        match nfs.iter().position(|n| n.name.name == nf.name) {
            None => {
                let d = Diagnostic::new(
                    Code::UnknownNonFluents,
                    nf.span,
                    format!("instance names unknown non-fluents block `{}`", nf.name),
                )
                .with_label("no non-fluents block of this name in the files checked");
                let names: Vec<&str> = nfs.iter().map(|n| n.name.name.as_str()).collect();
                diags.push(
                    with_suggestion(d, &nf.name, names.into_iter(), "non-fluents block")
                        .unwrap_or_else(|d| {
                            d.with_help(
                                "check the file with the non-fluents block together with this one",
                            )
                        }),
                );
            }
            Some(i) => {
                non_fluents = Some(i);
                if let (Some(di), Some(nd)) = (domain, &nfs[i].domain) {
                    if nd.name != model.domains[di].name {
                        diags.push(
                            Diagnostic::new(
                                Code::UnknownNonFluents,
                                nf.span,
                                format!(
                                    "non-fluents block `{}` is for domain `{}`, not `{}`",
                                    nf.name, nd.name, model.domains[di].name
                                ),
                            )
                            .with_label("belongs to another domain")
                            .with_secondary(nd.span, "its domain"),
                        );
                    }
                }
            }
        }
    }
    let mut im = InstanceModel {
        name: inst.name.name.clone(),
        domain,
        non_fluents,
        ast: inst.clone(),
        objects: HashMap::new(),
        init_state: Vec::new(),
        max_nondef_actions: None,
        horizon: super::types::Horizon::Infinite,
        discount: 1.0,
    };
    match &inst.horizon {
        Some((ast::Horizon::Int(h), span)) => {
            if *h < 0 {
                diags.push(
                    Diagnostic::new(
                        Code::InstanceValue,
                        *span,
                        format!("the horizon is negative ({h})"),
                    )
                    .with_label("must be 0 or more"),
                );
            }
            im.horizon = super::types::Horizon::Steps(*h);
        }
        Some((ast::Horizon::PosInf, _)) => im.horizon = super::types::Horizon::Infinite,
        Some((ast::Horizon::TerminateWhen(_), _)) => {
            im.horizon = super::types::Horizon::TerminateWhen
        }
        None => missing(diags, "horizon", "horizon = 40;"),
    }
    match &inst.discount {
        Some((d, span)) => {
            if !(0.0..=1.0).contains(d) {
                diags.push(
                    Diagnostic::new(
                        Code::InstanceValue,
                        *span,
                        format!("the discount {d} is outside [0, 1]"),
                    )
                    .with_label("not a discount factor")
                    .with_help("use 1.0 for no discounting"),
                );
            }
            im.discount = *d;
        }
        None => missing(diags, "discount", "discount = 1.0;"),
    }
    if let Some((m, span)) = &inst.max_nondef_actions {
        im.max_nondef_actions = match m {
            MaxNondef::Int(n) => {
                if *n < 0 {
                    diags.push(
                        Diagnostic::new(
                            Code::InstanceValue,
                            *span,
                            "max-nondef-actions is negative",
                        )
                        .with_label("must be 0 or more"),
                    );
                }
                Some(*n)
            }
            MaxNondef::PosInf => None,
        };
    }
    let Some(di) = domain else {
        return im;
    };
    let dm = &model.domains[di];
    let nf_objects: Vec<ObjectsDef> = non_fluents
        .map(|i| nfs[i].objects.clone())
        .unwrap_or_default();
    let objects = collect_objects(dm, &[&dm.ast.objects, &nf_objects, &inst.objects], diags);
    // Object constants of the domain are checked once per non-fluents block
    // when there is one; otherwise here.
    if non_fluents.is_none() || !inst.objects.is_empty() {
        check_object_refs(&facts[di], dm, &objects, diags, &inst.name);
    }
    if let Some(vals) = &inst.init_state {
        im.init_state = check_assignments(dm, &objects, vals, FluentKind::State, diags);
    }
    if let Some((ast::Horizon::TerminateWhen(e), _)) = &inst.horizon {
        // Checked as a domain-level bool expression.
        let mut tmp = Diagnostics::new();
        let (_, _) = DomainChecker::run(
            &ast::Domain {
                name: dm.ast.name.clone(),
                types: dm.ast.types.clone(),
                pvariables: dm.ast.pvariables.clone(),
                state_invariants: vec![e.clone()],
                ..ast::Domain::default()
            },
            &mut tmp,
        );
        // Only the problems located in the terminate-when expression belong to the instance.
        for d in tmp.items {
            if d.span.file == e.span.file && d.span.lo >= e.span.lo && d.span.hi <= e.span.hi {
                diags.push(d);
            }
        }
    }
    if opts.warnings {
        if let (Some((MaxNondef::Int(n), span)), true) = (&inst.max_nondef_actions, true) {
            let ground: u64 = dm
                .pvars
                .iter()
                .filter(|p| p.kind == FluentKind::Action)
                .map(|p| {
                    p.params
                        .iter()
                        .map(|t| match &dm.ty(*t).kind {
                            TypeKind::Enum { values } => values.len() as u64,
                            TypeKind::Object { .. } => objects.get(t).map_or(0, |v| v.len() as u64),
                        })
                        .product::<u64>()
                })
                .sum();
            if *n > 0 && (*n as u64) > ground {
                diags.push(
                    Diagnostic::new(
                        Code::MaxNondefTooLarge,
                        *span,
                        format!("max-nondef-actions is {n}, but the instance has only {ground} ground action{}", plural(ground as usize)),
                    )
                    .with_label("more than can ever be taken at once")
                    .with_help(format!("set it to at most {ground}, or to `pos-inf`")),
                );
            }
        }
    }
    im.objects = objects;
    im
}

fn unused_warnings(dm: &DomainModel, facts: &DomainFacts, diags: &mut Diagnostics) {
    for v in &dm.ast.pvariables {
        let Some(id) = dm.pvar_id(&v.name.name) else {
            continue;
        };
        if facts.used_pvars.contains(&id) {
            continue;
        }
        let sig = dm.pvar(id);
        let (code, msg, help) = match sig.kind {
            FluentKind::NonFluent => (
                Code::UnusedNonFluent,
                format!("non-fluent `{}` is never used", sig.name),
                "remove it, or use it in a cpf, the reward or a constraint",
            ),
            FluentKind::Action => (
                Code::UnusedAction,
                format!("action fluent `{}` is never used", sig.name),
                "an action that nothing reads has no effect; remove it or use it in a cpf",
            ),
            FluentKind::State => (
                Code::StateNeverRead,
                format!("state fluent `{}` is never read", sig.name),
                "nothing depends on it: not the reward, no cpf and no constraint",
            ),
            _ => continue,
        };
        diags.push(
            Diagnostic::new(code, v.name.span, msg)
                .with_label("declared here")
                .with_help(help),
        );
    }
    for t in &dm.ast.types {
        let Some(id) = dm.type_id(&t.name.name) else {
            continue;
        };
        if !facts.used_types.contains(&id) {
            diags.push(
                Diagnostic::new(
                    Code::UnusedType,
                    t.name.span,
                    format!("type `{}` is never used", t.name.name),
                )
                .with_label("declared here")
                .with_help("no pvariable, quantifier or subtype refers to it"),
            );
        }
    }
}
