//! A domain's declarations: types (and their cycles), domain objects,
//! pvariables with their ranges, defaults and parameters.

use super::*;

impl<'a> DomainChecker<'a> {
    pub(super) fn types(&mut self) {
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

    pub(super) fn domain_objects(&mut self) {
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
    pub(super) fn object_type(&mut self, id: &Ident) -> Option<TypeId> {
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

    pub(super) fn undefined_type(&mut self, id: &Ident) {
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

    pub(super) fn value_type(&mut self, id: &Ident) -> Option<ValueType> {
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

    pub(super) fn pvariables(&mut self) {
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
}
