//! RDDL text for formulas: terms, atoms, goal descriptions, the test that
//! an occurrence fires, and reward terms.

use super::*;

impl Tr<'_> {
    pub(super) fn ty(&self, t: usize) -> &str {
        &self.type_names[t]
    }

    pub(super) fn obj(&self, o: &str) -> String {
        format!("${o}")
    }

    pub(super) fn term(&self, t: &Term, env: &HashMap<String, String>) -> String {
        match t {
            Term::Var(v) => env.get(&v.name).cloned().unwrap_or_else(|| v.name.clone()),
            Term::Const(c) => self.obj(&c.name),
        }
    }

    pub(super) fn apply(&self, name: &str, args: Vec<String>, primed: bool) -> String {
        let p = if primed { "'" } else { "" };
        if args.is_empty() {
            format!("{name}{p}")
        } else {
            format!("{name}{p}({})", args.join(", "))
        }
    }

    /// A PPDDL formula as an RDDL boolean expression; `primed` reads the
    /// dynamic predicates on the next state.
    pub(super) fn gd(&self, g: &Gd, env: &HashMap<String, String>, primed: bool) -> String {
        match &g.kind {
            GdKind::And(xs) if xs.is_empty() => "true".into(),
            GdKind::Or(xs) if xs.is_empty() => "false".into(),
            GdKind::And(xs) => format!(
                "({})",
                xs.iter()
                    .map(|x| self.gd(x, env, primed))
                    .collect::<Vec<_>>()
                    .join(" ^ ")
            ),
            GdKind::Or(xs) => format!(
                "({})",
                xs.iter()
                    .map(|x| self.gd(x, env, primed))
                    .collect::<Vec<_>>()
                    .join(" | ")
            ),
            GdKind::Not(x) => format!("~{}", self.gd(x, env, primed)),
            GdKind::Imply(a, b) => format!(
                "({} => {})",
                self.gd(a, env, primed),
                self.gd(b, env, primed)
            ),
            GdKind::Forall(vs, b) | GdKind::Exists(vs, b) => {
                let kw = if matches!(g.kind, GdKind::Forall(..)) {
                    "forall"
                } else {
                    "exists"
                };
                let mut env2 = env.clone();
                let mut bound = Vec::new();
                for grp in vs {
                    let t = self.m.type_set(grp).first().copied().unwrap_or(0);
                    for v in &grp.names {
                        env2.remove(&v.name);
                        bound.push(format!("{} : {}", v.name, self.ty(t)));
                    }
                }
                format!(
                    "[{kw}_{{{}}} {}]",
                    bound.join(", "),
                    self.gd(b, &env2, primed)
                )
            }
            GdKind::Eq(a, b) => format!("({} == {})", self.term(a, env), self.term(b, env)),
            GdKind::Atom(a) => {
                let p = self.m.pred_index[&a.pred.name];
                let args = a.args.iter().map(|t| self.term(t, env)).collect();
                self.apply(&self.pred_names[p], args, primed && self.dynamic[p])
            }
        }
    }

    pub(super) fn cond(&self, c: &Cond, env: &HashMap<String, String>) -> String {
        match c {
            Cond::Gd(g) => self.gd(g, env, false),
            Cond::Draw(k, i) => {
                let b = &self.blocks[*k];
                let args = b
                    .vars
                    .iter()
                    .map(|(v, _)| env.get(v).cloned().unwrap_or_else(|| v.clone()))
                    .collect();
                format!("({} == @o{})", self.apply(&b.name, args, false), i + 1)
            }
        }
    }

    pub(super) fn bound_list(&self, vars: &[(String, usize)]) -> String {
        vars.iter()
            .map(|(v, t)| format!("{v} : {}", self.ty(*t)))
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// `exists_{free vars} [action(params) ^ equalities ^ conditions]` for
    /// an occurrence, with the head variables `?_1 ...` of its predicate
    /// unified with its arguments where the types agree, split into
    /// independent quantifiers where the conjuncts allow it.
    pub(super) fn occurrence_test(&mut self, o: &Occurrence) -> String {
        let mut env: HashMap<String, String> = HashMap::new();
        let mut eqs = Vec::new();
        if let Some((p, args, _)) = &o.atom {
            let ptypes = &self.ptypes[*p];
            let vtype: HashMap<&str, usize> =
                o.vars.iter().map(|(v, t)| (v.as_str(), *t)).collect();
            for (j, a) in args.iter().enumerate() {
                let head = format!("?_{}", j + 1);
                if let Term::Var(v) = a {
                    if !env.contains_key(&v.name) && vtype.get(v.name.as_str()) == Some(&ptypes[j])
                    {
                        env.insert(v.name.clone(), head);
                    }
                }
            }
            for (j, a) in args.iter().enumerate() {
                let head = format!("?_{}", j + 1);
                let t = self.term(a, &env);
                if t != head {
                    let mut f = HashSet::new();
                    if let Term::Var(v) = a {
                        if !env.contains_key(&v.name) {
                            f.insert(v.name.clone());
                        }
                    }
                    eqs.push((format!("({head} == {t})"), f));
                }
            }
        }
        let conj = self.occurrence_conjuncts(o, &env, eqs);
        let vars: Vec<(String, usize)> = o
            .vars
            .iter()
            .filter(|(v, _)| !env.contains_key(v))
            .cloned()
            .collect();
        let parts = self.factors(o, &vars, conj, Aggregate::Exists);
        format!("({})", parts.join(" ^ "))
    }

    /// The conjuncts grouped by the quantified variables they share, each
    /// group under its own `exists` (conjoined) or `sum` (multiplied), a
    /// group that only says "some grounding of the action runs" as
    /// `<action>__any`, and a variable no conjunct reads as
    /// `exists_{?v} true` or `sum_{?v} 1`. The first part holds the
    /// conjuncts without quantified variables, conjoined.
    pub(super) fn factors(
        &mut self,
        o: &Occurrence,
        vars: &[(String, usize)],
        conj: Vec<Conj>,
        agg: Aggregate,
    ) -> Vec<String> {
        let unread: Vec<(String, usize)> = vars
            .iter()
            .filter(|(v, _)| !conj.iter().any(|c| c.vars.contains(v)))
            .cloned()
            .collect();
        let (kw, unit) = match agg {
            Aggregate::Exists => ("exists", "true"),
            Aggregate::Sum => ("sum", "1"),
        };
        let mut out = Vec::new();
        for (i, (vs, cs)) in Self::components(vars, conj).into_iter().enumerate() {
            let texts = |cs: Vec<Conj>| {
                cs.into_iter()
                    .map(|c| c.text)
                    .collect::<Vec<_>>()
                    .join(" ^ ")
            };
            if i == 0 {
                if !cs.is_empty() {
                    out.push(format!("({})", texts(cs)));
                }
            } else if let Some(any) = self.any_action(o, &vs, &cs) {
                // At most one grounding runs: as a sum, 0 or 1.
                out.push(any);
            } else {
                out.push(format!(
                    "[{kw}_{{{}}} ({})]",
                    self.bound_list(&vs),
                    texts(cs)
                ));
            }
        }
        for (v, t) in &unread {
            out.push(format!("[{kw}_{{{v} : {}}} {unit}]", self.ty(*t)));
        }
        out
    }

    /// A reward change as a sum over its variables, factored into a
    /// product of sums over independent groups of variables.
    pub(super) fn reward_term(&mut self, o: &Occurrence) -> String {
        let env = HashMap::new();
        let conj = self.occurrence_conjuncts(o, &env, Vec::new());
        let mut factors = self.factors(o, &o.vars, conj, Aggregate::Sum);
        let amount = if o.amount < 0.0 {
            format!("({})", real(o.amount))
        } else {
            real(o.amount)
        };
        factors.push(amount);
        factors.join(" * ")
    }
}
