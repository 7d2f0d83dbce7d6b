//! The blocks of a file (domain, non-fluents, instance) and their sections
//! to the tree, with the checks only the builder can make (a section given
//! twice, an integer that does not fit).

use super::*;

impl Builder<'_> {
    pub(super) fn domain(&mut self, p: P) -> Domain {
        let span = self.span(&p);
        let mut it = p.into_inner();
        it.next(); // keyword
        let name = self.ident(it.next().expect("grammar: domain name"));
        let mut d = Domain {
            name,
            span,
            ..Domain::default()
        };
        let mut seen_cpfs = false;
        for s in it {
            let sspan = self.span(&s);
            match s.as_rule() {
                Rule::requirements => {
                    let reqs: Vec<Ident> = s
                        .into_inner()
                        .filter(|x| x.as_rule() == Rule::ident)
                        .map(|x| self.ident(x))
                        .collect();
                    if d.requirements.is_some() {
                        self.dup_section(sspan, "requirements");
                    }
                    d.requirements.get_or_insert_with(Vec::new).extend(reqs);
                }
                Rule::types_section => {
                    for t in s.into_inner().filter(|x| x.as_rule() == Rule::type_def) {
                        let tspan = self.span(&t);
                        let mut ti = t.into_inner();
                        let name = self.ident(ti.next().expect("grammar: type name"));
                        let k = ti.next().expect("grammar: type kind");
                        let kind = match k.as_rule() {
                            Rule::object_kw => TypeDefKind::Object,
                            Rule::enum_def => TypeDefKind::Enum(
                                k.into_inner().map(|v| self.enum_ident(v)).collect(),
                            ),
                            Rule::enum_range => TypeDefKind::Enum(self.enum_range(k)),
                            Rule::struct_type => {
                                let s = self.span(&k);
                                self.unsupported(s, "struct type");
                                TypeDefKind::Object
                            }
                            _ => TypeDefKind::Sub(self.ident(k)),
                        };
                        d.types.push(TypeDef {
                            name,
                            kind,
                            span: tspan,
                        });
                    }
                }
                Rule::pvariables_section => {
                    for v in s.into_inner().filter(|x| x.as_rule() == Rule::pvar_def) {
                        if let Some(def) = self.pvar_def(v) {
                            d.pvariables.push(def);
                        }
                    }
                }
                Rule::cpfs_section => {
                    let mut si = s.into_inner();
                    let kw = si.next().expect("grammar: cpfs keyword");
                    let kwd = if kw.as_str() == "cdfs" {
                        CpfsKeyword::Cdfs
                    } else {
                        CpfsKeyword::Cpfs
                    };
                    if seen_cpfs && kwd != d.cpfs_keyword {
                        self.dup_section(sspan, "cpfs");
                    }
                    seen_cpfs = true;
                    d.cpfs_keyword = kwd;
                    for c in si {
                        let cspan = self.span(&c);
                        let mut ci = c.into_inner();
                        let head = self.pvar(ci.next().expect("grammar: cpf head"), 0);
                        let expr = self.expr(ci.next().expect("grammar: cpf body"), 0);
                        d.cpfs.push(Cpf {
                            head,
                            expr,
                            span: cspan,
                        });
                    }
                }
                Rule::reward_section => {
                    let mut si = s.into_inner();
                    si.next();
                    let e = self.expr(si.next().expect("grammar: reward expr"), 0);
                    if d.reward.is_some() {
                        self.dup_section(sspan, "reward");
                    }
                    d.reward = Some(e);
                }
                Rule::sac_section
                | Rule::precond_section
                | Rule::invariant_section
                | Rule::termination_section => {
                    let rule = s.as_rule();
                    let exprs: Vec<Expr> = s
                        .into_inner()
                        .filter(|x| x.as_rule() == Rule::expr)
                        .map(|x| self.expr(x, 0))
                        .collect();
                    let target = match rule {
                        Rule::sac_section => &mut d.state_action_constraints,
                        Rule::precond_section => &mut d.action_preconditions,
                        Rule::termination_section => &mut d.termination,
                        _ => &mut d.state_invariants,
                    };
                    target.extend(exprs);
                }
                Rule::objects_section => {
                    let objs = self.objects_section(s);
                    d.objects.extend(objs);
                }
                _ => {}
            }
        }
        d
    }

    /// `{@1 .. @5}`: the values `@1`, `@2`, ..., `@5`, as rddlsim expands
    /// an integer range of enum values.
    fn enum_range(&mut self, p: P) -> Vec<Ident> {
        let span = self.span(&p);
        let mut it = p.into_inner();
        let lo = self.enum_ident(it.next().expect("grammar: range start"));
        let hi = self.enum_ident(it.next().expect("grammar: range end"));
        match (lo.name.parse::<i64>(), hi.name.parse::<i64>()) {
            (Ok(a), Ok(b)) if a <= b && b - a < 1_000_000 => (a..=b)
                .map(|i| Ident {
                    name: i.to_string(),
                    span,
                })
                .collect(),
            _ => {
                self.diags.push(
                    Diagnostic::new(
                        Code::Syntax,
                        span,
                        format!("`@{} .. @{}` is not a range of integers", lo.name, hi.name),
                    )
                    .with_label("expected `{@m .. @n}` with integers m <= n")
                    .with_help("list the values instead: `{@a, @b, @c}`"),
                );
                vec![lo, hi]
            }
        }
    }

    pub(super) fn enum_ident(&self, p: P) -> Ident {
        let span = self.span(&p);
        Ident {
            name: p.as_str().trim_start_matches('@').to_string(),
            span,
        }
    }

    pub(super) fn pvar_def(&mut self, p: P) -> Option<PVarDef> {
        let span = self.span(&p);
        let mut it = p.into_inner();
        let name = self.ident(it.next()?);
        let mut params = Vec::new();
        let mut next = it.next()?;
        if next.as_rule() == Rule::param_types {
            params = next.into_inner().map(|x| self.ident(x)).collect();
            next = it.next()?;
        }
        let kind_span = self.span(&next);
        let kind = FluentKind::from_keyword(next.as_str())?;
        let range = self.ident(it.next()?);
        let mut def = PVarDef {
            name,
            params,
            kind,
            kind_span,
            range,
            default: None,
            level: None,
            span,
        };
        for o in it {
            let ospan = self.span(&o);
            match o.as_rule() {
                Rule::default_opt => {
                    let lit = o.into_inner().nth(1).map(|l| self.literal(l));
                    if def.default.is_some() {
                        self.dup_section(ospan, "default");
                    }
                    def.default = lit;
                }
                Rule::level_opt => {
                    if let Some(l) = o.into_inner().nth(1) {
                        let lspan = self.span(&l);
                        let n = self.int(&l);
                        if def.level.is_some() {
                            self.dup_section(ospan, "level");
                        }
                        def.level = Some((n, lspan));
                    }
                }
                _ => {}
            }
        }
        Some(def)
    }

    pub(super) fn int(&mut self, p: &P) -> i64 {
        match p.as_str().parse::<i64>() {
            Ok(n) => n,
            Err(_) => {
                let span = self.span(p);
                self.diags.push(
                    Diagnostic::new(Code::LiteralRange, span, "integer literal is too large")
                        .with_label("does not fit in 64 bits")
                        .with_help("integers range from -9223372036854775808 to 9223372036854775807; write a real (`1.0e20`) for larger values"),
                );
                0
            }
        }
    }

    pub(super) fn real(&mut self, p: &P) -> f64 {
        let v: f64 = p.as_str().parse().unwrap_or(f64::NAN);
        if !v.is_finite() {
            let span = self.span(p);
            self.diags.push(
                Diagnostic::new(Code::LiteralRange, span, "real literal is out of range")
                    .with_label("not a finite number")
                    .with_help("write `pos-inf` or `neg-inf` for infinities"),
            );
            return 0.0;
        }
        v
    }

    pub(super) fn literal(&mut self, p: P) -> Literal {
        // `literal` wraps one alternative; `switch_pattern` likewise.
        let span = self.span(&p);
        let inner = p.into_inner().next();
        let kind = match inner {
            None => LitKind::Bool(true),
            Some(x) => match x.as_rule() {
                Rule::true_kw => LitKind::Bool(true),
                Rule::false_kw => LitKind::Bool(false),
                Rule::pos_inf => LitKind::PosInf,
                Rule::neg_inf => LitKind::NegInf,
                Rule::enum_val => LitKind::Enum(x.as_str()[1..].to_string()),
                Rule::object => LitKind::Object(x.as_str()[1..].to_string()),
                Rule::ident => LitKind::Name(x.as_str().to_string()),
                Rule::struct_literal => {
                    let s = self.span(&x);
                    self.unsupported(s, "struct constant (`<? : v>`)");
                    LitKind::Real(0.0)
                }
                Rule::signed_number => {
                    let mut neg = false;
                    let mut kind = LitKind::Int(0);
                    for y in x.into_inner() {
                        match y.as_rule() {
                            Rule::neg_sign => neg = true,
                            Rule::int => {
                                let txt = if neg {
                                    format!("-{}", y.as_str())
                                } else {
                                    y.as_str().to_string()
                                };
                                kind = match txt.parse::<i64>() {
                                    Ok(n) => LitKind::Int(n),
                                    Err(_) => LitKind::Int(self.int(&y)),
                                };
                            }
                            Rule::real => {
                                let v = self.real(&y);
                                kind = LitKind::Real(if neg { -v } else { v });
                            }
                            _ => {}
                        }
                    }
                    kind
                }
                _ => LitKind::Name(x.as_str().to_string()),
            },
        };
        Literal { kind, span }
    }

    pub(super) fn objects_section(&mut self, p: P) -> Vec<ObjectsDef> {
        p.into_inner()
            .filter(|x| x.as_rule() == Rule::object_def)
            .map(|o| {
                let span = self.span(&o);
                let mut it = o.into_inner();
                let ty = self.ident(it.next().expect("grammar: object type"));
                let objects = it
                    .map(|n| {
                        let span = self.span(&n);
                        Ident {
                            name: n.as_str().trim_start_matches('$').to_string(),
                            span,
                        }
                    })
                    .collect();
                ObjectsDef { ty, objects, span }
            })
            .collect()
    }

    pub(super) fn pvar_insts(&mut self, p: P) -> Vec<PVarInst> {
        p.into_inner()
            .filter(|x| x.as_rule() == Rule::pvar_inst)
            .map(|x| self.pvar_inst(x))
            .collect()
    }

    pub(super) fn pvar_inst(&mut self, p: P) -> PVarInst {
        let span = self.span(&p);
        let mut inst = PVarInst {
            name: Ident::default(),
            negated: false,
            args: None,
            value: None,
            span,
        };
        for x in p.into_inner() {
            match x.as_rule() {
                Rule::neg_flag => inst.negated = true,
                Rule::ident => inst.name = self.ident(x),
                Rule::inst_args => {
                    let args = x
                        .into_inner()
                        .map(|a| {
                            let span = self.span(&a);
                            let inner = a.into_inner().next();
                            let kind = match inner {
                                Some(i) if i.as_rule() == Rule::object => {
                                    LitKind::Object(i.as_str()[1..].to_string())
                                }
                                Some(i) if i.as_rule() == Rule::enum_val => {
                                    LitKind::Enum(i.as_str()[1..].to_string())
                                }
                                Some(i) => LitKind::Name(i.as_str().to_string()),
                                None => LitKind::Name(String::new()),
                            };
                            Literal { kind, span }
                        })
                        .collect();
                    inst.args = Some(args);
                }
                Rule::literal => inst.value = Some(self.literal(x)),
                _ => {}
            }
        }
        inst
    }

    pub(super) fn non_fluents(&mut self, p: P) -> NonFluents {
        let span = self.span(&p);
        let mut it = p.into_inner();
        it.next();
        let name = self.ident(it.next().expect("grammar: non-fluents name"));
        let mut nf = NonFluents {
            name,
            span,
            ..NonFluents::default()
        };
        for s in it {
            let sspan = self.span(&s);
            match s.as_rule() {
                Rule::domain_ref => {
                    let id = self.ident(s.into_inner().nth(1).expect("grammar: domain name"));
                    if nf.domain.is_some() {
                        self.dup_section(sspan, "domain");
                    }
                    nf.domain = Some(id);
                }
                Rule::objects_section => {
                    let o = self.objects_section(s);
                    nf.objects.extend(o);
                }
                Rule::nf_values => {
                    let v = self.pvar_insts(s);
                    if nf.values.is_some() {
                        self.dup_section(sspan, "non-fluents");
                    }
                    nf.values.get_or_insert_with(Vec::new).extend(v);
                }
                _ => {}
            }
        }
        nf
    }

    pub(super) fn instance(&mut self, p: P) -> Instance {
        let span = self.span(&p);
        let mut it = p.into_inner();
        it.next();
        let name = self.ident(it.next().expect("grammar: instance name"));
        let mut inst = Instance {
            name,
            span,
            ..Instance::default()
        };
        for s in it {
            let sspan = self.span(&s);
            match s.as_rule() {
                Rule::domain_ref => {
                    let id = self.ident(s.into_inner().nth(1).expect("grammar: domain name"));
                    if inst.domain.is_some() {
                        self.dup_section(sspan, "domain");
                    }
                    inst.domain = Some(id);
                }
                Rule::nf_ref => {
                    let id = self.ident(s.into_inner().nth(1).expect("grammar: non-fluents name"));
                    if inst.non_fluents.is_some() || inst.inline_non_fluents.is_some() {
                        self.dup_section(sspan, "non-fluents");
                    }
                    inst.non_fluents = Some(id);
                }
                Rule::nf_values => {
                    let v = self.pvar_insts(s);
                    if inst.non_fluents.is_some() || inst.inline_non_fluents.is_some() {
                        self.dup_section(sspan, "non-fluents");
                    }
                    inst.inline_non_fluents = Some(v);
                }
                Rule::terminal => {
                    let e = s
                        .into_inner()
                        .find(|x| x.as_rule() == Rule::expr)
                        .expect("grammar: terminal expr");
                    let h = Horizon::TerminateWhen(self.expr(e, 0));
                    if inst.horizon.is_some() {
                        self.dup_section(sspan, "horizon");
                    }
                    inst.horizon = Some((h, sspan));
                }
                Rule::objects_section => {
                    let o = self.objects_section(s);
                    inst.objects.extend(o);
                }
                Rule::init_state => {
                    let v = self.pvar_insts(s);
                    if inst.init_state.is_some() {
                        self.dup_section(sspan, "init-state");
                    }
                    inst.init_state.get_or_insert_with(Vec::new).extend(v);
                }
                Rule::max_nondef => {
                    let v = s.into_inner().nth(1).expect("grammar: max-nondef value");
                    let m = match v.as_rule() {
                        Rule::pos_inf => MaxNondef::PosInf,
                        _ => MaxNondef::Int(self.int(&v)),
                    };
                    if inst.max_nondef_actions.is_some() {
                        self.dup_section(sspan, "max-nondef-actions");
                    }
                    inst.max_nondef_actions = Some((m, sspan));
                }
                Rule::horizon => {
                    let v = s.into_inner().nth(1).expect("grammar: horizon value");
                    let h = match v.as_rule() {
                        Rule::pos_inf => Horizon::PosInf,
                        Rule::terminate_when => {
                            let e = v
                                .into_inner()
                                .find(|x| x.as_rule() == Rule::expr)
                                .expect("grammar: terminate-when expr");
                            Horizon::TerminateWhen(self.expr(e, 0))
                        }
                        _ => Horizon::Int(self.int(&v)),
                    };
                    if inst.horizon.is_some() {
                        self.dup_section(sspan, "horizon");
                    }
                    inst.horizon = Some((h, sspan));
                }
                Rule::discount => {
                    let v = s.into_inner().nth(1).expect("grammar: discount value");
                    let x = match v.as_rule() {
                        Rule::int => self.int(&v) as f64,
                        _ => self.real(&v),
                    };
                    if inst.discount.is_some() {
                        self.dup_section(sspan, "discount");
                    }
                    inst.discount = Some((x, sspan));
                }
                _ => {}
            }
        }
        inst
    }
}
