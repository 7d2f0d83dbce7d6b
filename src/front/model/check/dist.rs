//! Distributions: each one's arity, parameter types and probability
//! arguments, with its usage in the error.

use super::*;

impl<'a> DomainChecker<'a> {
    pub(super) fn dist(
        &mut self,
        e: &Expr,
        kind: DistKind,
        type_arg: Option<&Ident>,
        args: &[Expr],
        cases: &[DistCase],
        scope: &mut Scope,
    ) -> Ty {
        let tys: Vec<Ty> = args.iter().map(|a| self.expr(a, scope)).collect();
        let spec = kind.spec();
        let arity = spec.arity;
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
        if spec.result == DistResult::Argument && kind == DistKind::KronDelta {
            return tys[0].clone();
        }
        for (a, t) in args.iter().zip(&tys) {
            if !t.is_numeric() {
                self.operand_error(a, t, &format!("`{}`", kind.name()), "numbers");
            }
        }
        // Constant probabilities must lie in [0, 1].
        if let Some(i) = spec.prob_arg {
            self.check_probability(&args[i], kind.name());
        }
        match spec.result {
            DistResult::Bool => Ty::Bool,
            DistResult::Int if !spec.typed => Ty::Int,
            DistResult::Member | DistResult::Int => {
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
            DistResult::Real if spec.typed => {
                if let Some(ta) = type_arg {
                    self.dist_type(ta);
                }
                // One share per member of the type (Dirichlet; see Multinomial).
                Ty::Real
            }
            // DiracDelta: a real, whatever its argument.
            DistResult::Real | DistResult::Argument => Ty::Real,
        }
    }

    pub(super) fn dist_type(&mut self, ta: &Ident) -> Option<TypeId> {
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

    pub(super) fn check_probability(&mut self, e: &Expr, what: &str) {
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

pub(super) fn dist_usage(kind: DistKind) -> String {
    kind.spec().usage.to_string()
}
