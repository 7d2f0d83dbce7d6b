//! Non-fluents and instance blocks: objects, assignments against
//! their fluents' types, and what each instance sets (horizon, discount,
//! max-nondef-actions).

use super::*;

/// The objects of an instance by type, from its object lists (domain's,
/// non-fluents' and instance's), with subtypes' objects added to their
/// ancestors. Reports duplicates and bad types.
pub(super) fn collect_objects(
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

pub(super) fn object_type_of(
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
pub(super) fn check_object_refs(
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
pub(super) fn check_assignments(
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

pub(super) fn printer_inst_head(v: &PVarInst) -> String {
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
pub(super) fn check_instance(
    inst: &ast::Instance,
    model: &Model,
    facts: &[DomainFacts],
    nfs: &[&ast::NonFluents],
    diags: &mut Diagnostics,
    opts: &CheckOptions,
    find_domain: impl Fn(&Ident, &mut Diagnostics, &str) -> Option<usize>,
) -> (InstanceModel, Option<Vec<Assignment>>) {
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
        horizon: crate::model::types::Horizon::Infinite,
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
            im.horizon = crate::model::types::Horizon::Steps(*h);
        }
        Some((ast::Horizon::PosInf, _)) => im.horizon = crate::model::types::Horizon::Infinite,
        Some((ast::Horizon::TerminateWhen(_), _)) => {
            im.horizon = crate::model::types::Horizon::TerminateWhen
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
        return (im, None);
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
    let inline = inst
        .inline_non_fluents
        .as_ref()
        .map(|vals| check_assignments(dm, &objects, vals, FluentKind::NonFluent, diags));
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
    (im, inline)
}
