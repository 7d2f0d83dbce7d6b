//! Grounding: from a checked model and one instance to a [`GroundTask`].
//!
//! Passes, in the manner of PROST's parser: instantiate every cpf, the
//! reward and the constraints over the instance's objects into a ground
//! tree (non-fluents folded in as constants, quantifiers, aggregations and
//! switches expanded); simplify (constant folding); turn state fluents whose
//! cpf is the identity into constants and prune action groundings that the
//! preconditions forbid in every state, simplifying again until nothing
//! changes; order interm fluents and next-state cpfs; and emit stack-machine
//! code.
//!
//! The [`Grounder`]'s state and helpers are here; [`passes`] runs the
//! passes in order, each timed; [`instantiate`] grounds expressions,
//! [`aggregate`] quantifiers and aggregations, [`vector`] Dirichlet and
//! Multinomial draws, and [`tree`] is the ground tree, its simplification
//! and its code.
//!
//! Invariant: grounding is deterministic. Nothing here iterates a hash map
//! into its output, so grounding twice gives byte-identical tasks.

mod aggregate;
mod instantiate;
mod passes;
mod tree;
mod vector;

use aggregate::{AggPlan, Combos, NfIndex};
use instantiate::has_free_var;
pub(crate) use tree::arg_pick;
use tree::*;

use crate::ground::task::*;
use relplan_front::diag::{Code as DCode, Diagnostic};
use relplan_front::model::{DomainModel, InstanceModel, Model, PVarId, TypeKind, Value, ValueType};
use relplan_front::syntax::ast::{
    self, AggOp, BinOp, DistKind, Expr, ExprKind, FluentKind, LitKind, UnOp,
};
use relplan_front::syntax::printer;
use std::collections::{BTreeSet, HashMap};

/// Grounds one instance of a checked model. The model must have no errors.
pub fn ground(model: &Model, instance: usize) -> Result<GroundTask, Vec<Diagnostic>> {
    ground_with(model, instance, &GroundOptions::default())
}

/// How to ground.
#[derive(Clone, Debug)]
pub struct GroundOptions {
    /// Remove the actions the preconditions forbid in every state (they
    /// are listed in `pruned_actions`). Off for an environment that must
    /// offer every ground action, as pyRDDLGym's action spaces do.
    pub prune_actions: bool,
}

impl Default for GroundOptions {
    fn default() -> GroundOptions {
        GroundOptions {
            prune_actions: true,
        }
    }
}

/// [`ground`] with options.
pub fn ground_with(
    model: &Model,
    instance: usize,
    opts: &GroundOptions,
) -> Result<GroundTask, Vec<Diagnostic>> {
    let im = &model.instances[instance];
    let Some(di) = im.domain else {
        return Err(vec![Diagnostic::new(
            DCode::UnknownDomain,
            im.ast.name.span,
            format!("instance `{}` has no domain to ground", im.name),
        )]);
    };
    let dm = &model.domains[di];
    let nf = im.non_fluents.map(|i| &model.non_fluents[i]);
    let mut g = Grounder::new(dm, im, nf.map(|n| n.values.as_slice()).unwrap_or(&[]));
    g.prune_actions = opts.prune_actions;
    let task = g.run();
    if g.errors.is_empty() {
        Ok(task)
    } else {
        Err(g.errors)
    }
}

struct Grounder<'a> {
    dm: &'a DomainModel,
    im: &'a InstanceModel,
    symbols: Vec<String>,
    sym_index: HashMap<String, u32>,
    /// Symbols of each type's members, by type id.
    members: Vec<Vec<u32>>,
    /// `member_pos[type][symbol]`: 1 + the symbol's position among the
    /// type's members, or 0.
    member_pos: Vec<Vec<u32>>,
    /// Every ground pvariable has a dense index: `pvar_base[p]` plus the
    /// mixed-radix index of its arguments' positions.
    pvar_base: Vec<usize>,
    /// By dense index: the ground fluent's index among its kind (state,
    /// action, interm, observ), or `u32::MAX`.
    slot: Vec<u32>,
    /// By dense index: non-fluent values.
    nfval: Vec<f64>,
    /// Resolved pvariable of each fluent reference in the AST, keyed by the
    /// reference's address: grounding visits the same references many times.
    pvar_cache: rustc_hash::FxHashMap<usize, Option<PVarId>>,
    /// What grounding an aggregation needs besides its AST, by the
    /// aggregation's address: built once, used at every instantiation.
    agg_plans: rustc_hash::FxHashMap<usize, std::rc::Rc<AggPlan<'a>>>,
    /// The ground tree of each aggregation (by address) that reads no
    /// outer variable.
    closed_ground: rustc_hash::FxHashMap<usize, G>,
    /// Indexes of non-fluents' true entries, for aggregation drivers.
    nf_indexes: Vec<NfIndex>,
    /// `nf_indexes` position of each (pvariable, driven argument).
    nf_index_of: rustc_hash::FxHashMap<(PVarId, usize), usize>,
    state: Vec<Fluent>,
    actions: Vec<Fluent>,
    interms: Vec<Fluent>,
    observs: Vec<Fluent>,
    errors: Vec<Diagnostic>,
    /// What is being grounded, for error messages.
    context: String,
    /// The ground cpf being grounded, named only when an error needs it.
    cpf_context: Option<(PVarId, Vec<u32>)>,
    /// The cpf being grounded: its head's variables and its body.
    cpf_vars: Vec<&'a str>,
    cpf_body: Option<&'a Expr>,
    /// Dirichlet and Multinomial nodes already checked (by address), and
    /// whether they can be grounded.
    vector_ok: rustc_hash::FxHashMap<usize, bool>,
    /// Interm fluents the grounder adds (inner sums of a factored
    /// aggregation, see `factored_sum`), their trees in order.
    hoisted: Vec<G>,
    /// The hoisted fluent (or constant) of each (aggregation, binding of
    /// the inner sum's free variables).
    hoisted_memo: rustc_hash::FxHashMap<(usize, Vec<u32>), G>,
    /// Whether a factored sum may become an interm fluent here: in cpfs
    /// and the reward, not in constraints or the termination condition,
    /// which are evaluated without computing interm fluents.
    allow_hoist: bool,
    /// See [`GroundOptions::prune_actions`].
    prune_actions: bool,
}

impl<'a> Grounder<'a> {
    fn new(
        dm: &'a DomainModel,
        im: &'a InstanceModel,
        nf_values: &[relplan_front::model::Assignment],
    ) -> Grounder<'a> {
        let mut g = Grounder {
            dm,
            im,
            symbols: Vec::new(),
            sym_index: HashMap::new(),
            members: Vec::new(),
            member_pos: Vec::new(),
            pvar_base: Vec::new(),
            slot: Vec::new(),
            nfval: Vec::new(),
            pvar_cache: Default::default(),
            agg_plans: Default::default(),
            closed_ground: Default::default(),
            nf_indexes: Vec::new(),
            nf_index_of: Default::default(),
            state: Vec::new(),
            actions: Vec::new(),
            interms: Vec::new(),
            observs: Vec::new(),
            errors: Vec::new(),
            context: String::new(),
            cpf_context: None,
            cpf_vars: Vec::new(),
            cpf_body: None,
            vector_ok: Default::default(),
            hoisted: Vec::new(),
            hoisted_memo: Default::default(),
            allow_hoist: true,
            prune_actions: true,
        };
        for (ti, t) in dm.types.iter().enumerate() {
            let names: Vec<String> = match &t.kind {
                TypeKind::Enum { values } => values.iter().map(|v| format!("@{v}")).collect(),
                TypeKind::Object { .. } => im
                    .objects
                    .get(&relplan_front::model::TypeId(ti as u32))
                    .cloned()
                    .unwrap_or_default(),
            };
            let ids = names.into_iter().map(|n| g.sym(&n)).collect();
            g.members.push(ids);
        }
        let nsym = g.symbols.len();
        for ms in &g.members {
            let mut pos = vec![0u32; nsym];
            for (k, &m) in ms.iter().enumerate() {
                pos[m as usize] = k as u32 + 1;
            }
            g.member_pos.push(pos);
        }
        let mut total = 0usize;
        for p in &dm.pvars {
            g.pvar_base.push(total);
            let size = p
                .params
                .iter()
                .map(|t| g.members[t.0 as usize].len())
                .product::<usize>();
            total += size;
        }
        g.slot = vec![u32::MAX; total];
        g.nfval = vec![0.0; total];
        // Non-fluents: defaults, then the block's values.
        for (pi, p) in dm.pvars.iter().enumerate() {
            if p.kind != FluentKind::NonFluent {
                continue;
            }
            let default = p
                .default
                .as_ref()
                .map(|v| g.value(v, p.range))
                .unwrap_or(0.0);
            let base = g.pvar_base[pi];
            let end = g.pvar_base.get(pi + 1).copied().unwrap_or(total);
            g.nfval[base..end].fill(default);
        }
        for a in nf_values {
            let args = g.arg_syms(a.pvar, &a.args);
            let v = g.value(&a.value, dm.pvar(a.pvar).range);
            if let Some(d) = g.dense(a.pvar, &args) {
                g.nfval[d] = v;
            }
        }
        g
    }

    /// The dense index of a ground pvariable, if every argument is a member
    /// of its parameter's type.
    fn dense(&self, pvar: PVarId, args: &[u32]) -> Option<usize> {
        let params = &self.dm.pvar(pvar).params;
        let mut idx = 0usize;
        for (t, &a) in params.iter().zip(args) {
            let t = t.0 as usize;
            let pos = *self.member_pos[t].get(a as usize)?;
            if pos == 0 {
                return None;
            }
            idx = idx * self.members[t].len() + (pos as usize - 1);
        }
        Some(self.pvar_base[pvar.0 as usize] + idx)
    }

    fn sym(&mut self, name: &str) -> u32 {
        if let Some(&i) = self.sym_index.get(name) {
            return i;
        }
        let i = self.symbols.len() as u32;
        self.symbols.push(name.to_string());
        self.sym_index.insert(name.to_string(), i);
        i
    }

    fn value(&mut self, v: &Value, range: ValueType) -> f64 {
        match v {
            Value::Bool(x) => b(*x),
            Value::Int(n) => *n as f64,
            Value::Real(x) => *x,
            Value::Symbol(s) => match range {
                ValueType::Enum(_) => self.sym(&format!("@{s}")) as f64,
                _ => self.sym(s) as f64,
            },
        }
    }

    fn arg_syms(&mut self, pvar: PVarId, args: &[String]) -> Vec<u32> {
        let params = self.dm.pvar(pvar).params.clone();
        args.iter()
            .zip(params)
            .map(|(a, t)| match self.dm.ty(t).kind {
                TypeKind::Enum { .. } => self.sym(&format!("@{a}")),
                TypeKind::Object { .. } => self.sym(a),
            })
            .collect()
    }

    /// Every combination of members of the given types, in order, as one
    /// flat list of `types.len()` symbols per combination.
    fn combos(&self, types: &[relplan_front::model::TypeId]) -> Combos {
        let arity = types.len();
        let sizes: Vec<usize> = types
            .iter()
            .map(|t| self.members[t.0 as usize].len())
            .collect();
        let count: usize = sizes.iter().product();
        let mut flat = Vec::with_capacity(count * arity);
        let mut digits = vec![0usize; arity];
        for _ in 0..count {
            for (k, t) in types.iter().enumerate() {
                flat.push(self.members[t.0 as usize][digits[k]]);
            }
            for k in (0..arity).rev() {
                digits[k] += 1;
                if digits[k] < sizes[k] {
                    break;
                }
                digits[k] = 0;
            }
        }
        Combos { flat, arity, count }
    }

    fn fluent(&self, pvar: PVarId, args: &[u32], default: f64) -> Fluent {
        let p = self.dm.pvar(pvar);
        let names: Vec<String> = args
            .iter()
            .map(|&a| self.symbols[a as usize].clone())
            .collect();
        let len = p.name.len() + 2 + names.iter().map(|n| n.len() + 2).sum::<usize>();
        let mut name = String::with_capacity(len);
        name.push_str(&p.name);
        if !names.is_empty() {
            name.push('(');
            for (i, n) in names.iter().enumerate() {
                if i > 0 {
                    name.push_str(", ");
                }
                name.push_str(n);
            }
            name.push(')');
        }
        let range = match p.range {
            ValueType::Bool => Range::Bool,
            ValueType::Int => Range::Int,
            ValueType::Real => Range::Real,
            ValueType::Object(t) => Range::Object(self.dm.ty(t).name.clone()),
            ValueType::Enum(t) => Range::Enum(self.dm.ty(t).name.clone()),
        };
        Fluent {
            name,
            fluent: p.name.clone(),
            args: names,
            range,
            default,
        }
    }

    /// What is being grounded, for an error's note.
    fn context_text(&self) -> String {
        match &self.cpf_context {
            Some(key) if self.dm.pvar(key.0).kind == FluentKind::State => {
                format!("`{}'`", self.name_of(key))
            }
            Some(key) => format!("`{}`", self.name_of(key)),
            None => self.context.clone(),
        }
    }

    fn error(&mut self, span: relplan_front::source::Span, msg: String, help: &str) {
        let d = Diagnostic::new(DCode::ValueType, span, msg)
            .with_note(format!("while grounding {}", self.context_text()))
            .with_help(help.to_string());
        self.errors.push(d);
    }

    /// Every ground non-fluent whose value is not its default, in
    /// declaration order.
    fn listed_non_fluents(&mut self) -> Vec<crate::ground::task::NonFluentValue> {
        let dm = self.dm;
        let mut out = Vec::new();
        for (pi, p) in dm.pvars.iter().enumerate() {
            if p.kind != FluentKind::NonFluent {
                continue;
            }
            let id = PVarId(pi as u32);
            let default = p
                .default
                .as_ref()
                .map(|v| self.value(v, p.range))
                .unwrap_or(0.0);
            let combos = self.combos(&p.params);
            for args in combos.iter() {
                let Some(d) = self.dense(id, args) else {
                    continue;
                };
                let value = self.nfval[d];
                if value != default {
                    out.push(crate::ground::task::NonFluentValue {
                        fluent: self.fluent(id, args, default),
                        value,
                    });
                }
            }
        }
        out
    }

    fn name_of(&self, key: &(PVarId, Vec<u32>)) -> String {
        let p = self.dm.pvar(key.0);
        if key.1.is_empty() {
            p.name.clone()
        } else {
            let a: Vec<&str> = key
                .1
                .iter()
                .map(|&s| self.symbols[s as usize].as_str())
                .collect();
            format!("{}({})", p.name, a.join(", "))
        }
    }
}
