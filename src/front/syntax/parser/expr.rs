//! Expressions to the tree: a Pratt pass over pest's flat operator lists
//! with rddlsim's precedence, the primaries, and the depth limits.

use super::*;

impl Builder<'_> {
    pub(super) fn too_deep(&mut self, span: Span) -> Expr {
        self.diags.push(
            Diagnostic::new(
                Code::NestingTooDeep,
                span,
                "expression is nested too deeply",
            )
            .with_label(format!("more than {MAX_DEPTH} levels deep"))
            .with_help("split the expression with interm-fluents"),
        );
        Expr {
            kind: ExprKind::Bool(false),
            span,
        }
    }

    /// An `expr` pair: a flat list of prefix operators, operands and infix
    /// operators, folded by precedence.
    pub(super) fn expr(&mut self, p: P, depth: usize) -> Expr {
        let span = self.span(&p);
        if depth > MAX_DEPTH {
            return self.too_deep(span);
        }
        let items: Vec<P> = p.into_inner().collect();
        let mut pos = 0;
        self.pratt(&items, &mut pos, 0, depth)
    }

    pub(super) fn pratt(
        &mut self,
        items: &[P],
        pos: &mut usize,
        min_prec: u8,
        depth: usize,
    ) -> Expr {
        let mut lhs = self.prefix(items, pos, depth);
        let mut chain = 0;
        while let Some(op_pair) = items.get(*pos) {
            chain += 1;
            if chain > MAX_CHAIN {
                let span = self.span(op_pair);
                *pos = items.len();
                return self.too_deep(span);
            }
            if op_pair.as_rule() == Rule::member_access {
                let s = self.span(op_pair);
                self.unsupported(s, "struct member access (`p.member`)");
                *pos += 1;
                continue;
            }
            let Some(op) = binop(op_pair.as_rule()) else {
                break;
            };
            let prec = op.precedence();
            if prec < min_prec {
                break;
            }
            *pos += 1;
            let rhs = self.pratt(items, pos, prec + 1, depth + 1);
            let span = lhs.span.to(rhs.span);
            lhs = Expr {
                kind: ExprKind::Binary(op, Box::new(lhs), Box::new(rhs)),
                span,
            };
        }
        lhs
    }

    pub(super) fn prefix(&mut self, items: &[P], pos: &mut usize, depth: usize) -> Expr {
        let Some(p) = items.get(*pos) else {
            // The grammar guarantees an operand after every operator.
            return Expr::new(ExprKind::Bool(false));
        };
        if depth > MAX_DEPTH {
            let span = self.span(p);
            *pos = items.len();
            return self.too_deep(span);
        }
        let span = self.span(p);
        match p.as_rule() {
            Rule::op_not | Rule::op_neg => {
                let (op, prec) = if p.as_rule() == Rule::op_not {
                    (UnOp::Not, NOT_PRECEDENCE)
                } else {
                    (UnOp::Neg, NEG_PRECEDENCE)
                };
                *pos += 1;
                let operand = self.pratt(items, pos, prec + 1, depth + 1);
                let span = span.to(operand.span);
                Expr {
                    kind: ExprKind::Unary(op, Box::new(operand)),
                    span,
                }
            }
            Rule::op_pos => {
                *pos += 1;
                self.pratt(items, pos, NEG_PRECEDENCE + 1, depth + 1)
            }
            _ => {
                *pos += 1;
                self.primary(p.clone(), depth + 1)
            }
        }
    }

    pub(super) fn primary(&mut self, p: P, depth: usize) -> Expr {
        let span = self.span(&p);
        if depth > MAX_DEPTH {
            return self.too_deep(span);
        }
        let kind = match p.as_rule() {
            Rule::struct_expr => {
                self.unsupported(span, "vector expression (`<@a : e, ...>`)");
                ExprKind::Unsupported
            }
            Rule::ext_discrete | Rule::ext_matrix => {
                let what = if p.as_rule() == Rule::ext_discrete {
                    "`Discrete_{?x : t}(p)` (a draw of an object)"
                } else {
                    "matrix operation (`cholesky[row = ?r, col = ?c][e]` and the like)"
                };
                self.refuse(
                    span,
                    format!("pyRDDLGym's {what} is an extension relplan does not support yet"),
                    "a pyRDDLGym extension",
                    "pyRDDLGym 2.x runs this domain; relplan cannot ground it yet",
                );
                ExprKind::Unsupported
            }
            Rule::paren | Rule::bracket => {
                let inner = p.into_inner().next().expect("grammar: bracketed expr");
                let mut e = self.expr(inner, depth + 1);
                // The brackets belong to the node, so diagnostics underline them too.
                e.span = span;
                return e;
            }
            Rule::true_kw => ExprKind::Bool(true),
            Rule::false_kw => ExprKind::Bool(false),
            Rule::pos_inf => ExprKind::PosInf,
            Rule::neg_inf => ExprKind::NegInf,
            Rule::int => ExprKind::Int(self.int(&p)),
            Rule::real => ExprKind::Real(self.real(&p)),
            Rule::var => ExprKind::Var(p.as_str()[1..].to_string()),
            Rule::enum_val => ExprKind::Enum(p.as_str()[1..].to_string()),
            Rule::object => ExprKind::Object(p.as_str()[1..].to_string()),
            Rule::pvar => ExprKind::PVar(self.pvar(p, depth)),
            Rule::aggregation => {
                let mut it = p.into_inner();
                let op_text = it.next().expect("grammar: agg op").as_str();
                let op = match op_text.trim_end_matches('_') {
                    "sum" => AggOp::Sum,
                    "prod" => AggOp::Prod,
                    "min" | "minimum" => AggOp::Min,
                    "max" | "maximum" => AggOp::Max,
                    "argmin" => AggOp::Argmin,
                    "argmax" => AggOp::Argmax,
                    "forall" => AggOp::Forall,
                    _ => AggOp::Exists,
                };
                let mut vars = Vec::new();
                let mut body = None;
                for x in it {
                    match x.as_rule() {
                        Rule::typed_var => {
                            let mut ti = x.into_inner();
                            let v = ti.next().expect("grammar: var");
                            let vspan = self.span(&v);
                            let var = Ident {
                                name: v.as_str()[1..].to_string(),
                                span: vspan,
                            };
                            let ty = self.ident(ti.next().expect("grammar: var type"));
                            vars.push(TypedVar { var, ty });
                        }
                        Rule::expr => {
                            self.check_body_extent(&x, op_text, &vars);
                            body = Some(self.expr(x, depth + 1));
                        }
                        _ => {}
                    }
                }
                ExprKind::Aggregation {
                    op,
                    vars,
                    body: Box::new(body.unwrap_or_else(|| Expr::new(ExprKind::Bool(false)))),
                }
            }
            Rule::if_expr => {
                let mut es = p
                    .into_inner()
                    .filter(|x| x.as_rule() == Rule::expr)
                    .map(|x| self.expr(x, depth + 1));
                let cond = es.next().expect("grammar: if cond");
                let then = es.next().expect("grammar: then");
                let otherwise = es.next().expect("grammar: else");
                ExprKind::If {
                    cond: Box::new(cond),
                    then: Box::new(then),
                    otherwise: Box::new(otherwise),
                }
            }
            Rule::switch_expr => {
                let mut scrutinee = None;
                let mut cases = Vec::new();
                for x in p.into_inner() {
                    match x.as_rule() {
                        Rule::expr => scrutinee = Some(self.expr(x, depth + 1)),
                        Rule::switch_case => {
                            let cspan = self.span(&x);
                            let mut pattern = None;
                            let mut body = None;
                            for y in x.into_inner() {
                                match y.as_rule() {
                                    Rule::switch_pattern => pattern = Some(self.literal(y)),
                                    Rule::expr => body = Some(self.expr(y, depth + 1)),
                                    _ => {}
                                }
                            }
                            cases.push(SwitchCase {
                                pattern,
                                body: body.unwrap_or_else(|| Expr::new(ExprKind::Bool(false))),
                                span: cspan,
                            });
                        }
                        _ => {}
                    }
                }
                ExprKind::Switch {
                    scrutinee: Box::new(
                        scrutinee.unwrap_or_else(|| Expr::new(ExprKind::Bool(false))),
                    ),
                    cases,
                }
            }
            Rule::distribution => {
                let d = p.into_inner().next().expect("grammar: distribution");
                let typed = d.as_rule() == Rule::typed_distribution;
                let mut it = d.into_inner();
                let name = it.next().expect("grammar: dist name");
                let Some(kind) = DistKind::from_name(name.as_str()) else {
                    // The grammar names a distribution the table
                    // (`ast::DistKind`) does not have: a bug, which a test
                    // guards against; report it rather than guess.
                    let span = self.span(&name);
                    self.diags.push(
                        Diagnostic::new(
                            Code::Syntax,
                            span,
                            format!("`{}` is not a known distribution", name.as_str()),
                        )
                        .with_help("this is a bug in relplan (grammar and distribution table disagree); please report it"),
                    );
                    return Expr::new(ExprKind::Bool(false));
                };
                let mut type_arg = None;
                let mut args = Vec::new();
                let mut cases = Vec::new();
                let mut otherwise = Vec::new();
                for x in it {
                    match x.as_rule() {
                        Rule::ident if typed && type_arg.is_none() => {
                            type_arg = Some(self.ident(x))
                        }
                        Rule::expr => args.push(self.expr(x, depth + 1)),
                        Rule::dist_case => {
                            let mut ci = x.into_inner();
                            let v = ci.next().expect("grammar: case value");
                            let vspan = self.span(&v);
                            let vk = match v.as_rule() {
                                Rule::enum_val => LitKind::Enum(v.as_str()[1..].to_string()),
                                Rule::object => LitKind::Object(v.as_str()[1..].to_string()),
                                _ => LitKind::Name(v.as_str().to_string()),
                            };
                            let pp = ci.next().expect("grammar: case prob");
                            let prob = if pp.as_rule() == Rule::otherwise_kw {
                                // rddlsim's `otherwise`: one minus the cases before it,
                                // filled in below once they are all read.
                                otherwise.push((cases.len(), self.span(&pp)));
                                Expr {
                                    kind: ExprKind::Real(1.0),
                                    span: self.span(&pp),
                                }
                            } else {
                                self.expr(pp, depth + 1)
                            };
                            cases.push(DistCase {
                                value: Literal {
                                    kind: vk,
                                    span: vspan,
                                },
                                prob,
                            });
                        }
                        _ => {}
                    }
                }
                self.fill_otherwise(&mut cases, &otherwise);
                ExprKind::Dist {
                    kind,
                    type_arg,
                    args,
                    cases,
                }
            }
            Rule::func_call => {
                let mut it = p.into_inner();
                let func = self.ident(it.next().expect("grammar: function name"));
                let args = it.map(|x| self.expr(x, depth + 1)).collect();
                ExprKind::Call { func, args }
            }
            _ => ExprKind::Bool(false),
        };
        Expr { kind, span }
    }

    /// Warns about `sum_{?x : t} [a] + b`: the brackets look like they close
    /// the body, but the body runs on to the end of the expression (rddlsim
    /// and pyRDDLGym both read it as `sum_{?x : t} ([a] + b)`).
    pub(super) fn check_body_extent(&mut self, body: &P, op_text: &str, vars: &[TypedVar]) {
        let mut items = body.clone().into_inner();
        let Some(first) = items.next() else { return };
        if !matches!(first.as_rule(), Rule::bracket | Rule::paren) {
            return;
        }
        let Some(op) = items.next() else { return };
        if binop(op.as_rule()).is_none() {
            return;
        }
        // When what follows uses a bound variable, the long body is needed
        // (IPPC traffic: `exists_{?c2 : cell} (...) ^ FLOWS-INTO-CELL(?c2, ?c)`).
        let bound: Vec<&str> = vars.iter().map(|v| v.var.name.as_str()).collect();
        let uses_bound = items
            .clone()
            .flat_map(|p| p.into_inner().flatten())
            .chain(items.clone())
            .any(|p| p.as_rule() == Rule::var && bound.contains(&&p.as_str()[1..]));
        if uses_bound {
            return;
        }
        let (open, close) = if first.as_rule() == Rule::bracket {
            ("[", "]")
        } else {
            ("(", ")")
        };
        let op_span = self.span(&op);
        let body_span = self.span(body);
        let agg = op_text.trim_end_matches('_');
        self.diags.push(
            Diagnostic::new(
                Code::AggregationExtent,
                op_span,
                format!("the body of this `{agg}_` does not end at the `{close}`: it takes in `{}` and what follows", op.as_str()),
            )
            .with_label("still inside the body")
            .with_secondary(body_span, "the whole body")
            .with_help(format!(
                "quantifiers and aggregations bind loosest; to end the body at the `{close}`, bracket the whole aggregation: `{open}{agg}_{{...}} ...{close} {} ...`",
                op.as_str()
            )),
        );
    }

    pub(super) fn pvar(&mut self, p: P, depth: usize) -> PVarExpr {
        let span = self.span(&p);
        let mut it = p.into_inner();
        let name = self.ident(it.next().expect("grammar: fluent name"));
        let mut primed = false;
        let mut args = None;
        for x in it {
            match x.as_rule() {
                Rule::prime => primed = true,
                Rule::pvar_args => {
                    args = Some(x.into_inner().map(|a| self.expr(a, depth + 1)).collect());
                }
                _ => {}
            }
        }
        PVarExpr {
            name,
            primed,
            args,
            span,
        }
    }

    /// Reports one of rddlsim's RDDL2 struct constructs, which relplan
    /// does not implement.
    pub(super) fn unsupported(&mut self, span: Span, what: &str) {
        self.refuse(
            span,
            format!("rddlsim's RDDL2 {what} is not supported by relplan"),
            "an RDDL2 struct construct",
            "write the struct's members as separate fluents (one per member)",
        );
    }

    /// E0122: a construct another tool reads and relplan does not.
    fn refuse(&mut self, span: Span, message: String, label: &str, help: &str) {
        self.diags.push(
            Diagnostic::new(Code::Unsupported, span, message)
                .with_label(label)
                .with_help(help),
        );
    }

    /// Replaces the `otherwise` of the last case by one minus the other
    /// cases' probabilities, as rddlsim does (`((1 - p1) - p2) - ...`);
    /// `otherwise` anywhere else is an error.
    fn fill_otherwise(&mut self, cases: &mut [DistCase], otherwise: &[(usize, Span)]) {
        let last = cases.len().saturating_sub(1);
        for &(i, span) in otherwise {
            if i != last {
                self.diags.push(
                    Diagnostic::new(Code::Syntax, span, "`otherwise` is not the last case")
                        .with_label("only the last case may take the rest of the probability")
                        .with_help("move this case to the end, or write its probability"),
                );
                continue;
            }
            let mut prob = Expr {
                kind: ExprKind::Real(1.0),
                span,
            };
            for c in cases[..last].iter() {
                prob = Expr {
                    kind: ExprKind::Binary(BinOp::Sub, Box::new(prob), Box::new(c.prob.clone())),
                    span,
                };
            }
            cases[last].prob = prob;
        }
    }
}

pub(super) fn binop(r: Rule) -> Option<BinOp> {
    Some(match r {
        Rule::op_equiv => BinOp::Equiv,
        Rule::op_imply => BinOp::Imply,
        Rule::op_or => BinOp::Or,
        Rule::op_and => BinOp::And,
        Rule::op_eq => BinOp::Eq,
        Rule::op_neq => BinOp::Neq,
        Rule::op_lt => BinOp::Lt,
        Rule::op_le => BinOp::Le,
        Rule::op_gt => BinOp::Gt,
        Rule::op_ge => BinOp::Ge,
        Rule::op_add => BinOp::Add,
        Rule::op_sub => BinOp::Sub,
        Rule::op_mul => BinOp::Mul,
        Rule::op_div => BinOp::Div,
        _ => return None,
    })
}
