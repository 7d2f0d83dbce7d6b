//! The grounder's passes, in order, each timed and logged at debug level
//! (`RUST_LOG=debug`) as PROST's parser logs its own: fluents, initial
//! state, instantiate, fixpoint (constant state fluents and never-legal
//! actions), prune actions, order, emit.

use super::tree::*;
use super::*;

/// The ground trees of an instance, as the passes hand them on.
pub(super) struct Trees {
    pub(super) next: Vec<G>,
    pub(super) interm: Vec<G>,
    pub(super) observ: Vec<G>,
    pub(super) reward: G,
    pub(super) constraints: Vec<(ConstraintKind, String, G)>,
    pub(super) terminate: Option<G>,
}

impl Trees {
    /// Every tree, in a fixed order: next-state cpfs, interms, observations,
    /// the reward, the constraints, terminate-when.
    fn all_mut(&mut self) -> Vec<&mut G> {
        self.next
            .iter_mut()
            .chain(self.interm.iter_mut())
            .chain(self.observ.iter_mut())
            .chain(std::iter::once(&mut self.reward))
            .chain(self.constraints.iter_mut().map(|c| &mut c.2))
            .chain(self.terminate.iter_mut())
            .collect()
    }
}

/// What the fixpoint found: state fluents that never change, and actions
/// the preconditions forbid in every state.
pub(super) struct Fixed {
    constant_state: BTreeSet<u32>,
    pruned: BTreeSet<u32>,
}

/// The dependency orders of interm fluents and next-state cpfs.
pub(super) struct Order {
    interm: Vec<usize>,
    next: Vec<usize>,
}

/// Runs one pass and logs its time.
fn timed<T>(pass: &str, f: impl FnOnce() -> T) -> T {
    let t = std::time::Instant::now();
    let out = f();
    tracing::debug!(pass, elapsed = ?t.elapsed(), "grounding: {pass} ...finished");
    out
}

impl<'a> Grounder<'a> {
    /// Every pass, in order.
    pub(super) fn run(&mut self) -> GroundTask {
        timed("fluents", || self.fluents());
        let init = timed("initial state", || self.initial_state());
        let mut trees = timed("instantiate", || self.instantiate());
        let fixed = timed("fixpoint", || self.fixpoint(&mut trees, &init));
        let (kept, pruned_names) = timed("prune actions", || {
            self.prune_actions(&mut trees, &fixed.pruned)
        });
        let order = timed("order", || self.order(&mut trees));
        timed("emit", || {
            self.emit(trees, order, init, kept, pruned_names, fixed.constant_state)
        })
    }

    /// The ground fluents, in declaration order of their pvariables, each
    /// given its slot among its kind.
    fn fluents(&mut self) {
        let dm = self.dm;
        // Ground fluents, in declaration order of their pvariables.
        for (pi, p) in dm.pvars.iter().enumerate() {
            if p.kind == FluentKind::NonFluent {
                // Folded into constants; `listed_non_fluents` names them.
                continue;
            }
            let id = PVarId(pi as u32);
            let default = p.default.clone();
            let combos = self.combos(&p.params);
            for args in combos.iter() {
                let d = default
                    .as_ref()
                    .map(|v| self.value(v, p.range))
                    .unwrap_or(0.0);
                let f = self.fluent(id, args, d);
                let d = self.dense(id, args).expect("members of their own types");
                match p.kind {
                    FluentKind::State => {
                        self.slot[d] = self.state.len() as u32;
                        self.state.push(f);
                    }
                    FluentKind::Action => {
                        self.slot[d] = self.actions.len() as u32;
                        self.actions.push(f);
                    }
                    FluentKind::Interm | FluentKind::Derived => {
                        self.slot[d] = self.interms.len() as u32;
                        self.interms.push(f);
                    }
                    FluentKind::Observ => {
                        self.slot[d] = self.observs.len() as u32;
                        self.observs.push(f);
                    }
                    FluentKind::NonFluent => {}
                }
            }
        }
    }

    /// The initial state: defaults, then init-state.
    fn initial_state(&mut self) -> Vec<f64> {
        let dm = self.dm;
        // Initial state: defaults, then init-state.
        let mut init: Vec<f64> = self.state.iter().map(|f| f.default).collect();
        for a in &self.im.init_state {
            let args = self.arg_syms(a.pvar, &a.args);
            let v = self.value(&a.value, dm.pvar(a.pvar).range);
            if let Some(d) = self.dense(a.pvar, &args) {
                init[self.slot[d] as usize] = v;
            }
        }
        init
    }

    /// Every cpf, the reward, the constraints and terminate-when,
    /// instantiated over the objects into ground trees.
    fn instantiate(&mut self) -> Trees {
        let dm = self.dm;
        // Instantiate the cpfs.
        let mut next: Vec<G> = vec![G::Const(0.0); self.state.len()];
        let mut interm: Vec<G> = vec![G::Const(0.0); self.interms.len()];
        let mut observ: Vec<G> = vec![G::Const(0.0); self.observs.len()];
        for (pi, p) in dm.pvars.iter().enumerate() {
            let id = PVarId(pi as u32);
            let Some(ci) = p.cpf else { continue };
            let cpf = &dm.ast.cpfs[ci];
            let vars: Vec<&'a str> = cpf
                .head
                .args()
                .iter()
                .map(|a| match &a.kind {
                    ExprKind::Var(v) => v.as_str(),
                    _ => "",
                })
                .collect();
            self.cpf_vars = vars.clone();
            self.cpf_body = Some(&cpf.expr);
            let combos = self.combos(&p.params);
            for args in combos.iter() {
                let mut env: Vec<(&'a str, u32)> =
                    vars.iter().copied().zip(args.iter().copied()).collect();
                match &mut self.cpf_context {
                    Some((cid, cargs)) => {
                        *cid = id;
                        cargs.clear();
                        cargs.extend_from_slice(args);
                    }
                    None => self.cpf_context = Some((id, args.to_vec())),
                }
                let gexpr = self.expr(&cpf.expr, &mut env);
                let slot = self.slot[self.dense(id, args).expect("ground fluent")] as usize;
                match p.kind {
                    FluentKind::State => next[slot] = gexpr,
                    FluentKind::Interm | FluentKind::Derived => interm[slot] = gexpr,
                    FluentKind::Observ => observ[slot] = gexpr,
                    _ => {}
                }
            }
        }
        self.cpf_context = None;
        self.cpf_body = None;
        self.context = "the reward".into();
        let reward = match &dm.ast.reward {
            Some(r) => self.expr(r, &mut Vec::new()),
            None => G::Const(0.0),
        };
        // Constraints and the termination condition are evaluated on the
        // state and actions alone (no interm fluents computed): no hoisting.
        self.allow_hoist = false;
        let mut constraints: Vec<(ConstraintKind, String, G)> = Vec::new();
        for (kind, list) in [
            (
                ConstraintKind::ActionPrecondition,
                &dm.ast.action_preconditions,
            ),
            (
                ConstraintKind::StateActionConstraint,
                &dm.ast.state_action_constraints,
            ),
            (ConstraintKind::StateInvariant, &dm.ast.state_invariants),
        ] {
            for e in list.iter() {
                let text = printer::expr(e);
                self.context = format!("the constraint `{text}`");
                let g = self.expr(e, &mut Vec::new());
                constraints.push((kind, text, g));
            }
        }
        // The round ends when the instance's terminate-when or any of the
        // domain's termination conditions (pyRDDLGym) holds: one condition,
        // their disjunction.
        let mut conditions: Vec<&ast::Expr> = dm.ast.termination.iter().collect();
        if let Some((ast::Horizon::TerminateWhen(e), _)) = &self.im.ast.horizon {
            conditions.push(e);
        }
        self.context = "the termination condition".into();
        let mut grounded: Vec<G> = conditions
            .into_iter()
            .map(|e| self.expr(e, &mut Vec::new()))
            .collect();
        let terminate = match grounded.len() {
            0 => None,
            1 => grounded.pop(),
            _ => Some(G::Nary(Nary::Any, grounded)),
        };
        // The grounder's own interms (factored sums) come after the
        // declared ones; `order` puts each before its readers.
        interm.append(&mut self.hoisted);
        debug_assert_eq!(interm.len(), self.interms.len());
        Trees {
            next,
            interm,
            observ,
            reward,
            constraints,
            terminate,
        }
    }

    /// Simplifies to a fixed point: state fluents whose cpf is the identity
    /// (or their initial value) become constants, and actions the
    /// preconditions forbid in every state are pruned, which may simplify
    /// more.
    fn fixpoint(&mut self, t: &mut Trees, init: &[f64]) -> Fixed {
        // Simplify to a fixed point: constant state fluents and statically
        // illegal actions become constants, which may simplify more.
        let mut constant_state: BTreeSet<u32> = BTreeSet::new();
        let mut pruned: BTreeSet<u32> = BTreeSet::new();
        let noop: Vec<f64> = self.actions.iter().map(|a| a.default).collect();
        let n_next = t.next.len();
        let kinds: Vec<ConstraintKind> = t.constraints.iter().map(|c| c.0).collect();
        let first_constraint = n_next + t.interm.len() + t.observ.len() + 1;
        let mut trees: Vec<&mut G> = t.all_mut();
        // Every tree was simplified as it was built (`shallow` at each
        // node), so a pass is needed only for the trees that read what
        // became constant. Simplification only removes references, so the
        // readers found before the first pass are a superset of the readers
        // at any later pass.
        let mut dirty: Vec<bool> = vec![false; trees.len()];
        debug_assert!(
            trees.iter().all(|g| simplify((**g).clone()) == **g),
            "a ground tree was built without simplifying a node"
        );
        let mut readers: Option<(Vec<Vec<u32>>, Vec<Vec<u32>>)> = None;
        loop {
            let consts = &constant_state;
            let pr = &pruned;
            let init_ref = init;
            let noop_ref = &noop;
            for (g, _) in trees.iter_mut().zip(&dirty).filter(|(_, d)| **d) {
                g.substitute(&|x: &G| match x {
                    G::State(i) | G::Next(i) if consts.contains(i) => Some(init_ref[*i as usize]),
                    G::Action(i) if pr.contains(i) => Some(noop_ref[*i as usize]),
                    _ => None,
                });
                **g = simplify(std::mem::replace(&mut **g, G::Const(0.0)));
            }
            let mut new_state = Vec::new();
            for (i, n) in trees[..n_next].iter().enumerate() {
                let i = i as u32;
                if !constant_state.contains(&i)
                    && (**n == G::State(i) || **n == G::Const(init[i as usize]))
                {
                    new_state.push(i);
                }
            }
            constant_state.extend(new_state.iter().copied());
            let mut new_pruned = Vec::new();
            for (c, kind) in kinds.iter().enumerate() {
                if *kind == ConstraintKind::StateInvariant {
                    continue;
                }
                let g: &G = trees[first_constraint + c];
                let conjuncts: Vec<&G> = match g {
                    G::Nary(Nary::All, items) => items.iter().collect(),
                    other => vec![other],
                };
                for c in conjuncts {
                    if let G::Not(x) = c {
                        if let G::Action(k) = **x {
                            if self.prune_actions
                                && self.actions[k as usize].range == Range::Bool
                                && noop[k as usize] == 0.0
                                && pruned.insert(k)
                            {
                                new_pruned.push(k);
                            }
                        }
                    }
                }
            }
            if new_state.is_empty() && new_pruned.is_empty() {
                break;
            }
            let (by_state, by_action) = readers.get_or_insert_with(|| {
                let mut by_state = vec![Vec::new(); n_next];
                let mut by_action = vec![Vec::new(); noop.len()];
                let mut refs = Vec::new();
                for (t, g) in trees.iter().enumerate() {
                    refs.clear();
                    g.visit_refs(&mut refs);
                    for r in &refs {
                        match r {
                            G::State(i) | G::Next(i) => by_state[*i as usize].push(t as u32),
                            G::Action(k) => by_action[*k as usize].push(t as u32),
                            _ => {}
                        }
                    }
                }
                (by_state, by_action)
            });
            dirty.fill(false);
            for &i in &new_state {
                for &t in &by_state[i as usize] {
                    dirty[t as usize] = true;
                }
            }
            for &k in &new_pruned {
                for &t in &by_action[k as usize] {
                    dirty[t as usize] = true;
                }
            }
        }
        drop(trees);
        Fixed {
            constant_state,
            pruned,
        }
    }

    /// Removes the pruned actions and renumbers the rest: the actions kept,
    /// and the names of those pruned.
    fn prune_actions(
        &mut self,
        t: &mut Trees,
        pruned: &BTreeSet<u32>,
    ) -> (Vec<Fluent>, Vec<String>) {
        // Remove pruned actions and renumber the rest.
        let mut remap = vec![u32::MAX; self.actions.len()];
        let mut kept = Vec::with_capacity(self.actions.len() - pruned.len());
        let mut pruned_names = Vec::new();
        for (i, a) in std::mem::take(&mut self.actions).into_iter().enumerate() {
            if pruned.contains(&(i as u32)) {
                pruned_names.push(a.name);
            } else {
                remap[i] = kept.len() as u32;
                kept.push(a);
            }
        }
        for g in t.all_mut() {
            renumber_actions(g, &remap);
        }
        (kept, pruned_names)
    }

    /// Orders interm fluents by dependency (and stores them in that order)
    /// and next-state cpfs by their primed references.
    fn order(&mut self, t: &mut Trees) -> Order {
        let dm = self.dm;
        // Order interm fluents by dependency, and next-state cpfs by their
        // primed references.
        let interm_order = topo_order(t.interm.len(), |i| {
            refs(&t.interm[i]).into_iter().filter_map(|r| match r {
                G::Interm(j) => Some(j as usize),
                _ => None,
            })
        });
        let next_order = match topo_order_checked(t.next.len(), |i| {
            refs(&t.next[i]).into_iter().filter_map(|r| match r {
                G::Next(j) => Some(j as usize),
                _ => None,
            })
        }) {
            Some(o) => o,
            None => {
                self.errors.push(Diagnostic::new(
                    DCode::CyclicInterm,
                    dm.ast.name.span,
                    "state cpfs read each other's next values in a cycle",
                ).with_help("a state fluent's cpf may read `s'` of another only if that one does not read it back"));
                (0..t.next.len()).collect()
            }
        };
        // Interms are stored in computation order.
        let mut pos = vec![0u32; t.interm.len()];
        for (k, &i) in interm_order.iter().enumerate() {
            pos[i] = k as u32;
        }
        for g in t.all_mut() {
            renumber_interms(g, &pos);
        }
        Order {
            interm: interm_order,
            next: next_order,
        }
    }

    /// The task: code for every tree, conjunctive constraints and the
    /// reward's sum cut into parts the simulator can tabulate.
    fn emit(
        &mut self,
        t: Trees,
        order: Order,
        init: Vec<f64>,
        kept: Vec<Fluent>,
        pruned_names: Vec<String>,
        constant_state: BTreeSet<u32>,
    ) -> GroundTask {
        let dm = self.dm;
        let Trees {
            next,
            interm,
            observ,
            reward,
            constraints,
            terminate,
        } = t;
        let (interm_order, next_order) = (order.interm, order.next);
        let mut unordered: Vec<Option<Fluent>> = std::mem::take(&mut self.interms)
            .into_iter()
            .map(Some)
            .collect();
        let interms: Vec<Fluent> = interm_order
            .iter()
            .filter_map(|&i| unordered[i].take())
            .collect();
        let interm_cpfs: Vec<Code> = interm_order.iter().map(|&i| code(&interm[i])).collect();
        // A constraint that is a conjunction becomes one constraint per
        // conjunct (with the text of the whole): each reads few fluents, so
        // the simulator can tabulate it.
        let mut preconditions = Vec::new();
        let mut invariants = Vec::new();
        for (kind, text, g) in &constraints {
            let parts: Vec<&G> = match g {
                G::Nary(Nary::All, items) if !g.is_random() => items.iter().collect(),
                other => vec![other],
            };
            for part in parts {
                if *part == G::Const(1.0) {
                    continue; // always satisfied
                }
                let c = Constraint {
                    kind: *kind,
                    text: text.clone(),
                    code: code(part),
                };
                if *kind == ConstraintKind::StateInvariant {
                    invariants.push(c);
                } else {
                    preconditions.push(c);
                }
            }
        }
        // The reward as a sum of terms, for the same reason.
        let mut terms = Vec::new();
        reward_terms(reward, false, &mut terms);
        let reward: Vec<Code> = if terms.is_empty() {
            vec![code(&G::Const(0.0))]
        } else {
            terms.iter().map(code).collect()
        };
        GroundTask {
            version: TASK_VERSION,
            domain: dm.name.clone(),
            instance: self.im.name.clone(),
            symbols: self.symbols.clone(),
            state: std::mem::take(&mut self.state),
            actions: kept,
            interms,
            observs: std::mem::take(&mut self.observs),
            interm_cpfs,
            next_cpfs: next.iter().map(code).collect(),
            next_order: next_order.into_iter().map(|i| i as u32).collect(),
            observ_cpfs: observ.iter().map(code).collect(),
            reward,
            preconditions,
            invariants,
            terminate_when: terminate.as_ref().map(code),
            init,
            max_nondef_actions: self
                .im
                .max_nondef_actions
                .map(|n| n.clamp(0, u32::MAX as i64) as u32),
            horizon: match self.im.horizon {
                relplan_front::model::Horizon::Steps(h) => Some(h.max(0) as u64),
                _ => None,
            },
            discount: self.im.discount,
            pruned_actions: pruned_names,
            constant_state: constant_state.into_iter().collect(),
            non_fluents: self.listed_non_fluents(),
            pvariables: dm.pvars.iter().map(|p| p.name.clone()).collect(),
            types: dm
                .types
                .iter()
                .zip(&self.members)
                .map(|(t, m)| crate::ground::task::TypeMembers {
                    name: t.name.clone(),
                    members: m.clone(),
                })
                .collect(),
        }
    }
}

pub(super) fn topo_order<I: Iterator<Item = usize>>(
    n: usize,
    deps: impl Fn(usize) -> I,
) -> Vec<usize> {
    match topo_order_checked(n, &deps) {
        Some(o) => o,
        None => (0..n).collect(),
    }
}

pub(super) fn topo_order_checked<I: Iterator<Item = usize>>(
    n: usize,
    deps: impl Fn(usize) -> I,
) -> Option<Vec<usize>> {
    let mut indeg = vec![0usize; n];
    let mut users: Vec<Vec<usize>> = vec![Vec::new(); n];
    for i in 0..n {
        let mut ds: Vec<usize> = deps(i).filter(|&d| d < n).collect();
        ds.sort_unstable();
        ds.dedup();
        for d in ds {
            if d == i {
                return None;
            }
            indeg[i] += 1;
            users[d].push(i);
        }
    }
    let mut ready: BTreeSet<usize> = (0..n).filter(|&i| indeg[i] == 0).collect();
    let mut out = Vec::with_capacity(n);
    while let Some(i) = ready.pop_first() {
        out.push(i);
        for &u in &users[i] {
            indeg[u] -= 1;
            if indeg[u] == 0 {
                ready.insert(u);
            }
        }
    }
    if out.len() == n {
        Some(out)
    } else {
        None
    }
}
