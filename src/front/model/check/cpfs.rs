//! The cpfs: one per fluent that needs one, heads matching their
//! fluents, and no cycle among interm fluents.

use super::*;

impl<'a> DomainChecker<'a> {
    pub(super) fn cpfs(&mut self) {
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

    pub(super) fn interm_cycles(&mut self) {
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
}
