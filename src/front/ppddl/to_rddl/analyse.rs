//! Reading the actions' effects: every add, delete and reward change as
//! an occurrence with its bound variables and conditions, outcome blocks,
//! and a condition's conjuncts grouped by the variables they share.

use super::*;

impl Tr<'_> {
    pub(super) fn collect(
        &mut self,
        action: usize,
        e: &Effect,
        vars: &mut Vec<(String, usize)>,
        nparams: usize,
        conds: &mut Vec<Cond>,
    ) -> Result<(), Unsupported> {
        match &e.kind {
            EffectKind::And(xs) => {
                for x in xs {
                    self.collect(action, x, vars, nparams, conds)?;
                }
            }
            EffectKind::Add(a) | EffectKind::Del(a) => {
                let p = self.m.pred_index[&a.pred.name];
                let positive = matches!(e.kind, EffectKind::Add(_));
                self.occurrences.push(Occurrence {
                    action,
                    atom: Some((p, a.args.clone(), positive)),
                    amount: 0.0,
                    vars: vars.clone(),
                    conds: conds.clone(),
                });
            }
            EffectKind::Forall(groups, body) => {
                let n = vars.len();
                for g in groups {
                    let t = single_type(self.m, g, e.span)?;
                    for v in &g.names {
                        if vars.iter().any(|(x, _)| x == &v.name) {
                            return Err(unsupported(
                                v.span,
                                format!("`forall` binds `{}` again inside its own scope", v.name),
                                "rename the inner variable",
                            ));
                        }
                        vars.push((v.name.clone(), t));
                    }
                }
                self.collect(action, body, vars, nparams, conds)?;
                vars.truncate(n);
            }
            EffectKind::When(c, body) => {
                conds.push(Cond::Gd(c.clone()));
                self.collect(action, body, vars, nparams, conds)?;
                conds.pop();
            }
            EffectKind::Prob(outs) => {
                let k = self.blocks.len();
                let aname = self.action_names[action].clone();
                let name = self.names.fresh(&format!("{aname}__p{}", k + 1));
                self.blocks.push(Block {
                    name,
                    action,
                    vars: vars[nparams..].to_vec(),
                    probs: outs.iter().map(|(q, _)| q.value).collect(),
                });
                for (i, (_, o)) in outs.iter().enumerate() {
                    conds.push(Cond::Draw(k, i));
                    self.collect(action, o, vars, nparams, conds)?;
                    conds.pop();
                }
            }
            EffectKind::Increase(f, q) | EffectKind::Decrease(f, q) => {
                if f.name.name != "reward" || !f.args.is_empty() {
                    return Err(unsupported(
                        f.span,
                        format!("effects on the numeric fluent `{}` cannot be translated; only `(reward)` can", f.name.name),
                        "numeric fluents other than the reward are not supported",
                    ));
                }
                let sign = if matches!(e.kind, EffectKind::Increase(..)) {
                    1.0
                } else {
                    -1.0
                };
                self.occurrences.push(Occurrence {
                    action,
                    atom: None,
                    amount: sign * q.value,
                    vars: vars.clone(),
                    conds: conds.clone(),
                });
            }
        }
        Ok(())
    }

    /// The variables a formula reads and does not bind itself.
    pub(super) fn free_vars(g: &Gd, bound: &mut Vec<String>, out: &mut HashSet<String>) {
        let term = |t: &Term, bound: &Vec<String>, out: &mut HashSet<String>| {
            if let Term::Var(v) = t {
                if !bound.contains(&v.name) {
                    out.insert(v.name.clone());
                }
            }
        };
        match &g.kind {
            GdKind::And(xs) | GdKind::Or(xs) => {
                xs.iter().for_each(|x| Self::free_vars(x, bound, out))
            }
            GdKind::Not(x) => Self::free_vars(x, bound, out),
            GdKind::Imply(a, b) => {
                Self::free_vars(a, bound, out);
                Self::free_vars(b, bound, out);
            }
            GdKind::Forall(vs, b) | GdKind::Exists(vs, b) => {
                let n = bound.len();
                bound.extend(
                    vs.iter()
                        .flat_map(|g| g.names.iter().map(|v| v.name.clone())),
                );
                Self::free_vars(b, bound, out);
                bound.truncate(n);
            }
            GdKind::Eq(a, b) => {
                term(a, bound, out);
                term(b, bound, out);
            }
            GdKind::Atom(a) => a.args.iter().for_each(|t| term(t, bound, out)),
        }
    }

    /// The conjuncts of a formula, with `exists` bodies' conjuncts that do
    /// not read the bound variables moved out of the quantifier (they need
    /// not be grounded once per object).
    pub(super) fn conjuncts(g: &Gd, out: &mut Vec<Gd>) {
        match &g.kind {
            GdKind::And(xs) => xs.iter().for_each(|x| Self::conjuncts(x, out)),
            GdKind::Exists(vs, body) => {
                let names: Vec<String> = vs
                    .iter()
                    .flat_map(|g| g.names.iter().map(|v| v.name.clone()))
                    .collect();
                let mut parts = Vec::new();
                Self::conjuncts(body, &mut parts);
                let (inner, outer): (Vec<Gd>, Vec<Gd>) = parts.into_iter().partition(|c| {
                    let mut f = HashSet::new();
                    Self::free_vars(c, &mut Vec::new(), &mut f);
                    names.iter().any(|n| f.contains(n))
                });
                if inner.is_empty() {
                    out.push(g.clone());
                    return;
                }
                out.extend(outer);
                out.push(Gd {
                    kind: GdKind::Exists(
                        vs.clone(),
                        Box::new(Gd {
                            kind: GdKind::And(inner),
                            span: body.span,
                        }),
                    ),
                    span: g.span,
                });
            }
            _ => out.push(g.clone()),
        }
    }

    /// The conjunction that an occurrence's effect happens: the action
    /// fluent, equalities binding the head, and its conditions, each with
    /// the quantified variables it reads.
    pub(super) fn occurrence_conjuncts(
        &self,
        o: &Occurrence,
        env: &HashMap<String, String>,
        eqs: Vec<(String, HashSet<String>)>,
    ) -> Vec<Conj> {
        let free = |names: &mut dyn Iterator<Item = String>| -> HashSet<String> {
            names.filter(|n| !env.contains_key(n)).collect()
        };
        let a = &self.m.domain.actions[o.action];
        let pnames: Vec<String> = a
            .param_groups()
            .iter()
            .flat_map(|g| g.names.iter())
            .map(|v| v.name.clone())
            .collect();
        let params: Vec<String> = pnames
            .iter()
            .map(|v| env.get(v).cloned().unwrap_or_else(|| v.clone()))
            .collect();
        let mut conj = vec![Conj {
            text: self.apply(&self.action_names[o.action], params, false),
            vars: free(&mut pnames.iter().cloned()),
            kind: ConjKind::Action,
        }];
        conj.extend(eqs.into_iter().map(|(text, vars)| Conj {
            text,
            vars,
            kind: ConjKind::Other,
        }));
        for c in &o.conds {
            match c {
                Cond::Gd(g) => {
                    let mut parts = Vec::new();
                    Self::conjuncts(g, &mut parts);
                    for part in parts {
                        let mut f = HashSet::new();
                        Self::free_vars(&part, &mut Vec::new(), &mut f);
                        let vars = free(&mut f.into_iter());
                        // `~(?x == t)` with only `?x` quantified.
                        let mut kind = ConjKind::Other;
                        if let GdKind::Not(inner) = &part.kind {
                            if let GdKind::Eq(a, b) = &inner.kind {
                                for (x, t) in [(a, b), (b, a)] {
                                    if let Term::Var(v) = x {
                                        if vars.len() == 1 && vars.contains(&v.name) {
                                            kind =
                                                ConjKind::NotEq(v.name.clone(), self.term(t, env));
                                        }
                                    }
                                }
                            }
                        }
                        let one = Cond::Gd(part);
                        conj.push(Conj {
                            text: self.cond(&one, env),
                            vars,
                            kind,
                        });
                    }
                }
                Cond::Draw(k, _) => {
                    let vars = self.blocks[*k].vars.iter().map(|(v, _)| v.clone());
                    conj.push(Conj {
                        text: self.cond(c, env),
                        vars: free(&mut vars.into_iter()),
                        kind: ConjKind::Other,
                    });
                }
            }
        }
        conj
    }

    /// A component that only says "some grounding of the action runs"
    /// (possibly "... other than `t`"), for an action with many
    /// groundings: `<action>__any` (an interm fluent) instead of a
    /// disjunction over every grounding, which each cpf would repeat.
    pub(super) fn any_action(
        &mut self,
        o: &Occurrence,
        vs: &[(String, usize)],
        cs: &[Conj],
    ) -> Option<String> {
        let a = &self.m.domain.actions[o.action];
        let params: Vec<&str> = a
            .param_groups()
            .iter()
            .flat_map(|g| g.names.iter())
            .map(|v| v.name.as_str())
            .collect();
        let groundings = self.m.groundings(a);
        if params.is_empty()
            || groundings < ANY_ACTION_MIN
            || vs.len() != params.len()
            || !vs.iter().all(|(v, _)| params.contains(&v.as_str()))
        {
            return None;
        }
        let mut not = Vec::new();
        for c in cs {
            match &c.kind {
                ConjKind::Action => {}
                ConjKind::NotEq(v, t) if params.len() == 1 && v == params[0] => not.push(t.clone()),
                _ => return None,
            }
        }
        if cs
            .iter()
            .filter(|c| matches!(c.kind, ConjKind::Action))
            .count()
            != 1
        {
            return None;
        }
        let any = match self.any.get(&o.action) {
            Some(n) => n.clone(),
            None => {
                let n = self
                    .names
                    .fresh(&format!("{}__any", self.action_names[o.action]));
                self.any.insert(o.action, n.clone());
                n
            }
        };
        let mut parts = vec![any];
        for t in not {
            parts.push(format!(
                "~{}",
                self.apply(&self.action_names[o.action], vec![t], false)
            ));
        }
        Some(format!("({})", parts.join(" ^ ")))
    }

    /// Groups conjuncts into connected components of the quantified
    /// variables they share: `(vars, conjuncts)`, the first with no variables.
    pub(super) fn components(
        vars: &[(String, usize)],
        conj: Vec<Conj>,
    ) -> Vec<(Vec<(String, usize)>, Vec<Conj>)> {
        let quantified: Vec<&(String, usize)> = vars
            .iter()
            .filter(|(v, _)| conj.iter().any(|c| c.vars.contains(v)))
            .collect();
        let idx: HashMap<&str, usize> = quantified
            .iter()
            .enumerate()
            .map(|(i, (v, _))| (v.as_str(), i))
            .collect();
        let mut parent: Vec<usize> = (0..quantified.len()).collect();
        pub(super) fn find(p: &mut [usize], x: usize) -> usize {
            let mut r = x;
            while p[r] != r {
                r = p[r];
            }
            p[x] = r;
            r
        }
        for c in &conj {
            let ids: Vec<usize> = c
                .vars
                .iter()
                .filter_map(|v| idx.get(v.as_str()).copied())
                .collect();
            for w in ids.windows(2) {
                let (a, b) = (find(&mut parent, w[0]), find(&mut parent, w[1]));
                parent[a] = b;
            }
        }
        let mut groups: Vec<(Vec<(String, usize)>, Vec<Conj>)> = vec![(Vec::new(), Vec::new())];
        let mut root_group: HashMap<usize, usize> = HashMap::new();
        for (i, v) in quantified.iter().enumerate() {
            let r = find(&mut parent, i);
            let g = *root_group.entry(r).or_insert_with(|| {
                groups.push((Vec::new(), Vec::new()));
                groups.len() - 1
            });
            groups[g].0.push((*v).clone());
        }
        for c in conj {
            let g = c
                .vars
                .iter()
                .find_map(|v| idx.get(v.as_str()))
                .map(|&i| root_group[&find(&mut parent, i)])
                .unwrap_or(0);
            groups[g].1.push(c);
        }
        groups
    }
}
