//! Expressions: names resolved against the scope, types joined and
//! checked operator by operator, builtin calls against their arities.

use super::*;

impl<'a> DomainChecker<'a> {
    pub(super) fn expect_bool(&mut self, e: &Expr, t: &Ty, what: &str) {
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

    pub(super) fn expr(&mut self, e: &Expr, scope: &mut Scope) -> Ty {
        match &e.kind {
            ExprKind::Bool(_) => Ty::Bool,
            ExprKind::Unsupported => Ty::Unknown,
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

    pub(super) fn undefined_enum(&mut self, v: &str, span: Span) {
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

    pub(super) fn object_ref(&mut self, name: &str, span: Span, expected: Option<TypeId>) {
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

    pub(super) fn operand_error(&mut self, x: &Expr, t: &Ty, op: &str, want: &str) {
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

    pub(super) fn join(&mut self, a: &Ty, b: &Ty, sa: Span, sb: Span, what: &str) -> Ty {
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

    pub(super) fn mismatch(&mut self, a: &Ty, b: &Ty, sa: Span, sb: Span, what: &str) -> Ty {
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

    pub(super) fn binary(&mut self, op: BinOp, a: &Expr, ta: &Ty, b: &Expr, tb: &Ty) -> Ty {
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

    pub(super) fn switch_pattern(&mut self, p: &Literal, scrutinee: &Ty) {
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

    pub(super) fn pvar(&mut self, p: &PVarExpr, scope: &mut Scope) -> Ty {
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

    pub(super) fn arg_object(&mut self, name: &str, span: Span, want: TypeId) {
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

    pub(super) fn signature(&self, sig: &PVarSig) -> String {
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

    pub(super) fn call(&mut self, e: &Expr, func: &Ident, args: &[Expr], scope: &mut Scope) -> Ty {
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
}

/// Built-in functions and their arities.
pub(super) const BUILTINS: &[(&str, usize, usize)] = &[
    ("div", 2, 2),
    ("mod", 2, 2),
    // pyRDDLGym's: the real remainder (C's fmod).
    ("fmod", 2, 2),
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

pub(super) fn builtin_arity(name: &str) -> Option<(usize, usize)> {
    BUILTINS.iter().find(|b| b.0 == name).map(|b| (b.1, b.2))
}

/// "`p` takes 2 arguments, but 1 is given".
pub(super) fn arity_message(name: &str, want: usize, got: usize) -> String {
    let verb = if got == 1 { "is" } else { "are" };
    format!(
        "`{name}` takes {want} argument{}, but {got} {verb} given",
        plural(want)
    )
}

pub(super) fn plural(n: usize) -> &'static str {
    if n == 1 {
        ""
    } else {
        "s"
    }
}
