//! Name resolution and type checking of one set of RDDL files.
//!
//! Each block is checked on its own, then instances are matched with their
//! domain and non-fluents block by name. Every problem becomes a diagnostic
//! and checking goes on, so one run reports everything. Expressions get a
//! type (`Ty`); `Ty::Unknown` marks an expression whose error has already
//! been reported, so that one mistake does not cascade into many.

mod consts;
mod cpfs;
mod decls;
mod dist;
mod expr;
mod instance;
mod ty;
mod unused;

pub use consts::const_value;
use consts::*;
use expr::*;
use instance::*;
use ty::*;
use unused::*;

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
    // Names of blocks whose text did not parse: their syntax errors are
    // reported, so a reference to one is not reported again as unknown.
    let unparsed: HashSet<(&str, &str)> = files
        .iter()
        .flat_map(|f| f.unparsed.iter().map(|(k, n)| (k.as_str(), n.as_str())))
        .collect();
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
        if i.is_none() && !unparsed.contains(&("domain", name.name.as_str())) {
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
        let (mut im, inline) = check_instance(inst, &model, &facts, &nfs, diags, opts, find_domain);
        if let Some(values) = inline {
            // The instance's own non-fluents (IPPC 2018) become a block of
            // the instance's name, so grounding reads one kind of source.
            im.non_fluents = Some(model.non_fluents.len());
            model.non_fluents.push(NonFluentsModel {
                name: inst.name.name.clone(),
                domain: im.domain,
                ast: ast::NonFluents {
                    name: inst.name.clone(),
                    span: inst.span,
                    domain: inst.domain.clone(),
                    objects: Vec::new(),
                    values: inst.inline_non_fluents.clone(),
                },
                values,
            });
        }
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
    match crate::diag::suggest(name, candidates) {
        Some(c) => {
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
            (&d.termination, "termination condition"),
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

    // ---------------------------------------------------------------- pvariables

    // ---------------------------------------------------------------- cpfs

    // ---------------------------------------------------------------- expressions
}
