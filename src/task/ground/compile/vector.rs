//! Dirichlet and Multinomial samples: one member per ground fluent of a
//! fluent with a parameter of their type, drawn member by member given the
//! ones before (`docs/ground-task.md`).

use super::tree::*;
use super::*;
use relplan_front::syntax::ast::DistKind;

impl<'a> Grounder<'a> {
    /// One component of a Dirichlet or Multinomial sample. RDDL's are
    /// vectors over a type's members; relplan has no vector fluents, so the
    /// sample goes to a fluent with a parameter of that type, one member per
    /// ground fluent: `share'(?c) = Dirichlet(colour, 2.0)`. The components
    /// of one draw are sampled in member order, each given the ones before
    /// it (read as their next values): stick breaking for Dirichlet, binomial
    /// splits of the remaining count for Multinomial. Both give exactly the
    /// joint distribution.
    pub(super) fn vector_component(
        &mut self,
        e: &'a Expr,
        kind: DistKind,
        type_arg: Option<&ast::Ident>,
        gs: Vec<G>,
        cases: &'a [ast::DistCase],
        env: &mut Vec<(&'a str, u32)>,
    ) -> G {
        let Some(t) = type_arg.and_then(|ta| self.dm.type_id(&ta.name)) else {
            return G::Const(0.0);
        };
        let Some((head, head_args)) = self.cpf_context.clone() else {
            self.error(
                e.span,
                format!("`{}` is used outside a cpf", kind.name()),
                "its sample is one value per member of the type: write it as the cpf of a fluent with a parameter of that type",
            );
            return G::Const(0.0);
        };
        let sig = self.dm.pvar(head);
        let fkind = sig.kind;
        let pos = sig.params.iter().position(|&p| p == t);
        let key = e as *const Expr as usize;
        let ok = match self.vector_ok.get(&key) {
            Some(&ok) => ok,
            None => {
                let type_name = self.dm.ty(t).name.clone();
                let problem = match pos {
                    _ if !matches!(
                        fkind,
                        FluentKind::State | FluentKind::Interm | FluentKind::Derived
                    ) =>
                    {
                        Some(("the fluent is not a state or interm fluent".to_string(), format!("give `{}` to a state or interm fluent", kind.name())))
                    }
                    None => Some((
                        format!("`{}` has no parameter of type `{type_name}`", sig.name),
                        format!("the sample has one value per member of `{type_name}`: give the fluent a parameter `?x : {type_name}`, one ground fluent per member"),
                    )),
                    Some(pos) => {
                        let label = self.cpf_vars.get(pos).copied().unwrap_or("");
                        let mut used = false;
                        if let Some(body) = self.cpf_body {
                            relplan_front::syntax::visit::walk_expr(body, &mut |x| {
                                if let ExprKind::Var(v) = &x.kind {
                                    used |= v.as_str() == label;
                                }
                            });
                        }
                        used.then(|| (
                            format!("the cpf reads `?{label}`, the member of `{type_name}` this fluent holds"),
                            "every member's component must come from the same draw: the cpf may not depend on the member".to_string(),
                        ))
                    }
                };
                if let Some((msg, help)) = &problem {
                    self.error(
                        e.span,
                        format!("`{}` cannot be grounded here: {msg}", kind.name()),
                        help,
                    );
                }
                self.vector_ok.insert(key, problem.is_none());
                problem.is_none()
            }
        };
        let Some(pos) = pos.filter(|_| ok) else {
            return G::Const(0.0);
        };
        let members = self.members[t.0 as usize].clone();
        let k = members.len();
        let Some(i) = members.iter().position(|&m| m == head_args[pos]) else {
            return G::Const(0.0);
        };
        // The components of the members before this one, this step.
        let mut before = Vec::with_capacity(i);
        for &m in &members[..i] {
            let mut a = head_args.clone();
            a[pos] = m;
            before.push(self.ground_ref(e, head, true, &a));
        }
        let sum = |items: Vec<G>| shallow(G::Nary(Nary::Sum, items));
        let sub = |x: G, y: G| shallow(G::Bin(BinOp::Sub, Box::new(x), Box::new(y)));
        let max0 = |x: G| shallow(G::Nary(Nary::Max, vec![G::Const(0.0), x]));
        let last = i + 1 == k;
        let mut gs = gs.into_iter();
        match kind {
            DistKind::Dirichlet => {
                let alpha = gs.next().unwrap_or(G::Const(1.0));
                let rest = max0(sub(G::Const(1.0), sum(before)));
                if last {
                    return rest;
                }
                // X_i = (1 - X_0 - ... - X_{i-1}) * Beta(alpha, (k - 1 - i) * alpha)
                let others = shallow(G::Bin(
                    BinOp::Mul,
                    Box::new(G::Const((k - 1 - i) as f64)),
                    Box::new(alpha.clone()),
                ));
                let stick = shallow(G::Dist(Op::Draw(DistKind::Beta), vec![alpha, others]));
                shallow(G::Bin(BinOp::Mul, Box::new(rest), Box::new(stick)))
            }
            _ => {
                let count = gs.next().unwrap_or(G::Const(0.0));
                let left = max0(sub(count, sum(before)));
                if last {
                    return left;
                }
                // The members' probabilities, by member (0 where no case).
                let mut probs: Vec<Vec<G>> = vec![Vec::new(); k];
                for c in cases {
                    let sym = self.literal(&c.value);
                    if let Some(j) = members.iter().position(|&m| m as f64 == sym) {
                        let p = self.expr(&c.prob, env);
                        probs[j].push(p);
                    }
                }
                let prob = |j: usize| sum(probs[j].clone());
                let mass_left = sub(G::Const(1.0), sum((0..i).map(prob).collect()));
                // N_i ~ Binomial(n - N_0 - ... - N_{i-1}, p_i / (1 - p_0 - ... - p_{i-1}))
                let p = shallow(G::Nary(
                    Nary::Min,
                    vec![
                        G::Const(1.0),
                        max0(shallow(G::Bin(
                            BinOp::Div,
                            Box::new(prob(i)),
                            Box::new(mass_left.clone()),
                        ))),
                    ],
                ));
                let draw = shallow(G::Dist(Op::Draw(DistKind::Binomial), vec![left, p]));
                shallow(G::If(
                    Box::new(shallow(G::Bin(
                        BinOp::Le,
                        Box::new(mass_left),
                        Box::new(G::Const(1e-12)),
                    ))),
                    Box::new(G::Const(0.0)),
                    Box::new(draw),
                ))
            }
        }
    }
}
