//! The simulator: one step of a grounded task, legal-action and invariant
//! checks, the exact next-state distribution of boolean DBNs, policies and
//! seeded runs.
//!
//! [`Simulator`] and its step are here; the parts are apart: `table`
//! (the precomputed tables, the step's plan of lookups and every `unsafe`
//! function), `interp` (the code's interpreter), `enumerate` (exact
//! outcome distributions), `legal` (preconditions and invariants),
//! `lock` (reward locks, inert actions), `error`, and beside them
//! [`belief`] (the factored frontier), [`policy`] and [`run`].
//!
//! Invariants: the simulator does no I/O; the same task, seed and policy give
//! the same run; a step never walks the AST (it runs the task's compiled
//! code).

pub mod belief;
mod enumerate;
mod error;
mod interp;
mod legal;
mod lock;
pub mod policy;
pub mod run;
mod table;

pub use enumerate::Outcome;
pub use error::{SimError, Violation};
pub use table::{default_table_index, MAX_TABLE_BITS, TABLE_BUDGET};

use crate::ground::{Code, GroundTask, Op};
use interp::{eval, Ctx, Mode};
use rand::Rng;
use relplan_front::syntax::ast::DistKind;
use table::{default_bit_index, kernel_value, Kernel, Lookup, REWARD_GROUP_BITS};

/// The random generator of simulations: PCG (MCG 128/64), fast and
/// reproducible across platforms.
pub type SimRng = rand_pcg::Pcg64Mcg;

pub fn rng(seed: u64) -> SimRng {
    rand::SeedableRng::seed_from_u64(seed)
}

/// Where each kind of value sits in the simulator's one value buffer.
#[derive(Clone, Copy)]
struct Layout {
    actions: usize,
    interm: usize,
    next: usize,
}

/// Reusable buffers and precomputed tables for stepping one task.
pub struct Simulator<'t> {
    pub task: &'t GroundTask,
    stack: Vec<f64>,
    /// Interm values of the last step.
    pub interm: Vec<f64>,
    /// Next state of the last step.
    pub next: Vec<f64>,
    /// Observations of the last step.
    pub observ: Vec<f64>,
    noop: Vec<f64>,
    /// `[state | actions | interm | next]`: tables read their parents here.
    vals: Vec<f64>,
    /// A packed mirror of `vals` (bit `p % 64` of word `p / 64` is whether
    /// `vals[p]` is nonzero), kept only during a step on the bit-extract path.
    bits: Vec<u64>,
    /// The same as one byte per value (0 or 1), for the parent-by-parent
    /// path: a byte is read with one load, where a value needs a compare.
    bytes: Vec<u8>,
    /// Whether steps index tables by extracting bits from `bits` (on
    /// processors where that is fast) instead of reading each parent.
    bit_index: bool,
    /// The interm and next values some table reads, as a mask over `bits`:
    /// only those are mirrored as a step computes them (a store to a word
    /// the next table reads would chain every lookup to the one before).
    watched: Vec<u64>,
    /// The interm, next and reward kernels as a step runs them: interms in
    /// level order, then next values in `next_order`. The plan points into
    /// `kernels`' tables, which are built in `new` and never change after;
    /// so a simulator must not be `Clone` (a copy's plan would point into
    /// the original's tables).
    plan_values: Vec<Lookup>,
    plan_reward: Vec<Lookup>,
    /// Whether the action preconditions read only the state and actions,
    /// so that a checked step on the bit-extract path can check them from
    /// the packed mirror without loading interm and next values.
    plain_preconds: bool,
    lay: Layout,
    kernels: Vec<Kernel<'t>>,
    interm_k: std::ops::Range<usize>,
    next_k: std::ops::Range<usize>,
    observ_k: std::ops::Range<usize>,
    reward_k: std::ops::Range<usize>,
    precond_k: std::ops::Range<usize>,
    invariant_k: std::ops::Range<usize>,
    table_entries: usize,
    /// Per action, the precondition kernels that read it (made on the first
    /// reward-lock check).
    /// Per action, every precondition kernel that reads it (built on first use).
    precond_readers: Vec<Vec<usize>>,
    /// Per action, the kernels its effect goes through (made on the first
    /// inertness check).
    effects: Option<Vec<Option<Vec<usize>>>>,
    /// For constraints, which are checked many times a step by the random
    /// policy: seeding a generator per check would cost more than the check.
    check_rng: SimRng,
}

impl<'t> Simulator<'t> {
    pub fn new(task: &'t GroundTask) -> Simulator<'t> {
        let (ns, na, ni) = (task.state.len(), task.actions.len(), task.interms.len());
        let lay = Layout {
            actions: ns,
            interm: ns + na,
            next: ns + na + ni,
        };
        let mut sim = Simulator {
            task,
            stack: Vec::with_capacity(256),
            interm: vec![0.0; ni],
            next: task.init.clone(),
            observ: vec![0.0; task.observs.len()],
            noop: task.noop(),
            vals: vec![0.0; 2 * ns + na + ni],
            bits: vec![0; (2 * ns + na + ni).div_ceil(64)],
            bytes: vec![0; 2 * ns + na + ni],
            bit_index: default_bit_index(),
            watched: vec![0; (2 * ns + na + ni).div_ceil(64)],
            plan_values: Vec::new(),
            plan_reward: Vec::new(),
            plain_preconds: false,
            lay,
            kernels: Vec::new(),
            interm_k: 0..0,
            next_k: 0..0,
            observ_k: 0..0,
            reward_k: 0..0,
            precond_k: 0..0,
            invariant_k: 0..0,
            table_entries: 0,
            precond_readers: Vec::new(),
            effects: None,
            check_rng: rng(0),
        };
        let add = |sim: &mut Simulator<'t>, codes: Vec<&'t Code>| -> std::ops::Range<usize> {
            let start = sim.kernels.len();
            for c in codes {
                let k = sim.kernel(&[c]);
                sim.kernels.push(k);
            }
            start..sim.kernels.len()
        };
        sim.interm_k = add(&mut sim, task.interm_cpfs.iter().collect());
        sim.next_k = add(&mut sim, task.next_cpfs.iter().collect());
        sim.observ_k = add(&mut sim, task.observ_cpfs.iter().collect());
        // Reward terms: deterministic ones with boolean parents are summed
        // into shared tables; the others stay on their own.
        let start = sim.kernels.len();
        let mut group: Vec<&'t Code> = Vec::new();
        let mut group_parents: Vec<Op> = Vec::new();
        for term in &task.reward {
            let refs = term.refs();
            let mergeable =
                !term.is_random() && refs.len() <= REWARD_GROUP_BITS && sim.boolean_refs(&refs);
            if !mergeable {
                let k = sim.kernel(&[term]);
                sim.kernels.push(k);
                continue;
            }
            let mut union = group_parents.clone();
            for r in refs {
                if !union.contains(&r) {
                    union.push(r);
                }
            }
            if union.len() > REWARD_GROUP_BITS && !group.is_empty() {
                let k = sim.kernel(&group);
                sim.kernels.push(k);
                group.clear();
                group_parents = term.refs();
            } else {
                group_parents = union;
            }
            group.push(term);
        }
        if !group.is_empty() {
            let k = sim.kernel(&group);
            sim.kernels.push(k);
        }
        sim.reward_k = start..sim.kernels.len();
        sim.precond_k = add(
            &mut sim,
            task.preconditions.iter().map(|c| &c.code).collect(),
        );
        sim.invariant_k = add(&mut sim, task.invariants.iter().map(|c| &c.code).collect());
        sim.precond_readers = sim.precondition_readers();
        sim.plain_preconds = sim.precond_k.clone().all(|k| match &sim.kernels[k] {
            Kernel::Table { parents, .. } => parents.iter().all(|&p| (p as usize) < lay.interm),
            Kernel::Code(code) => code
                .refs()
                .iter()
                .all(|r| !matches!(r, Op::Interm(_) | Op::Next(_))),
        });
        for k in &sim.kernels {
            if let Kernel::Table { parents, .. } = k {
                for &p in parents.iter().filter(|&&p| p as usize >= lay.interm) {
                    sim.watched[p as usize / 64] |= 1 << (p % 64);
                }
            }
        }
        let values: Vec<(usize, usize)> = sim
            .interm_k
            .clone()
            .enumerate()
            .map(|(j, k)| (k, lay.interm + j))
            .chain(
                task.next_order
                    .iter()
                    .map(|&i| (sim.next_k.start + i as usize, lay.next + i as usize)),
            )
            .collect();
        sim.plan_values = values
            .iter()
            .map(|&(k, dest)| sim.lookup(k, dest))
            .collect();
        sim.plan_reward = sim.reward_k.clone().map(|k| sim.lookup(k, 0)).collect();
        sim
    }

    /// Advances one step from `state` under `actions`: computes the interm
    /// fluents, the next state (into `self.next`), the observations, and
    /// returns the reward. Does not check constraints (see [`Self::check_actions`]).
    pub fn step<R: Rng + ?Sized>(
        &mut self,
        state: &[f64],
        actions: &[f64],
        rng: &mut R,
    ) -> Result<f64, SimError> {
        let lay = self.lay;
        self.vals[..lay.actions].copy_from_slice(state);
        self.vals[lay.actions..lay.interm].copy_from_slice(actions);
        self.step_loaded(rng, Mode::Sample)
    }

    /// Like [`Self::step`] in the determinization where every random
    /// choice takes its most likely value (a Bernoulli is true when p >= 0.5).
    pub fn step_most_likely(&mut self, state: &[f64], actions: &[f64]) -> Result<f64, SimError> {
        let lay = self.lay;
        self.vals[..lay.actions].copy_from_slice(state);
        self.vals[lay.actions..lay.interm].copy_from_slice(actions);
        let mut r = std::mem::replace(&mut self.check_rng, rng(0));
        let out = self.step_loaded(&mut r, Mode::MostLikely);
        self.check_rng = r;
        out
    }

    /// Checks the actions (as [`Self::check_actions`]) and then steps, with
    /// the state and actions loaded once.
    pub fn step_checked<R: Rng + ?Sized>(
        &mut self,
        state: &[f64],
        actions: &[f64],
        rng: &mut R,
    ) -> Result<f64, SimError> {
        if let Some(max) = self.task.max_nondef_actions {
            let set = actions
                .iter()
                .zip(&self.noop)
                .filter(|(v, d)| *v != *d)
                .count();
            if set > max as usize {
                return Err(SimError::Violation(Violation::TooManyActions { set, max }));
            }
        }
        let lay = self.lay;
        self.vals[..lay.actions].copy_from_slice(state);
        self.vals[lay.actions..lay.interm].copy_from_slice(actions);
        if let Some(r) = self.step_checked_by_extract(rng) {
            return r;
        }
        if !self.precond_k.is_empty() {
            self.vals[lay.interm..lay.next].fill(0.0);
            self.vals[lay.next..].copy_from_slice(state);
            self.check(self.precond_k.clone(), &self.task.preconditions)
                .map_err(SimError::Violation)?;
        }
        self.step_loaded(rng, Mode::Sample)
    }

    /// Like [`Self::step`], with some interm fluents given instead of
    /// computed (`(index in task.interms, value)`): the conditional
    /// next-state distribution given those interms, for tests that
    /// enumerate random interm fluents.
    pub fn step_with_interms<R: Rng + ?Sized>(
        &mut self,
        state: &[f64],
        actions: &[f64],
        given: &[(usize, f64)],
        rng: &mut R,
    ) -> Result<f64, SimError> {
        let lay = self.lay;
        self.vals[..lay.actions].copy_from_slice(state);
        self.vals[lay.actions..lay.interm].copy_from_slice(actions);
        self.interms_loaded(rng, Mode::Sample, given)?;
        self.after_interms(rng, Mode::Sample)
    }

    fn interms_loaded<R: Rng + ?Sized>(
        &mut self,
        rng: &mut R,
        mode: Mode,
        given: &[(usize, f64)],
    ) -> Result<(), SimError> {
        let lay = self.lay;
        for (j, k) in self.interm_k.clone().enumerate() {
            let v = match given.iter().find(|(i, _)| *i == j) {
                Some(&(_, v)) => v,
                None => kernel_value(
                    &self.kernels[k],
                    &self.vals,
                    lay,
                    &mut self.stack,
                    rng,
                    mode,
                )?,
            };
            self.vals[lay.interm + j] = v;
        }
        Ok(())
    }

    fn after_interms<R: Rng + ?Sized>(&mut self, rng: &mut R, mode: Mode) -> Result<f64, SimError> {
        let lay = self.lay;
        // Next values are computed in order; a cpf reads the current state
        // and the next values computed before it.
        for &i in &self.task.next_order {
            let k = self.next_k.start + i as usize;
            let v = kernel_value(
                &self.kernels[k],
                &self.vals,
                lay,
                &mut self.stack,
                rng,
                mode,
            )?;
            self.vals[lay.next + i as usize] = v;
        }
        for (j, k) in self.observ_k.clone().enumerate() {
            self.observ[j] = kernel_value(
                &self.kernels[k],
                &self.vals,
                lay,
                &mut self.stack,
                rng,
                mode,
            )?;
        }
        let mut reward = 0.0;
        for k in self.reward_k.clone() {
            reward += kernel_value(
                &self.kernels[k],
                &self.vals,
                lay,
                &mut self.stack,
                rng,
                mode,
            )?;
        }
        self.next.copy_from_slice(&self.vals[lay.next..]);
        self.interm
            .copy_from_slice(&self.vals[lay.interm..lay.next]);
        Ok(reward)
    }

    /// Evaluates code on a state with every action at its default and no
    /// randomness (for conditions such as terminate-when).
    pub fn evaluate(&mut self, ops: &[Op], state: &[f64]) -> f64 {
        self.load(state, None);
        let ctx = Ctx::of(&self.vals, self.lay);
        eval(ops, &ctx, &mut self.stack, &mut rng(0), Mode::Sample).unwrap_or(0.0)
    }

    /// Puts a state and actions (noop when `None`) in the value buffer, with
    /// interm values zero and next values equal to the state.
    /// The value of code on a state and actions, with a Bernoulli leaf
    /// read as its probability (the probability that a boolean cpf of
    /// exact form is true). `None` when the code fails or reads interm or
    /// next values (which are not loaded).
    pub fn probability(&mut self, ops: &[Op], state: &[f64], actions: &[f64]) -> Option<f64> {
        if ops.iter().any(|o| matches!(o, Op::Interm(_) | Op::Next(_))) {
            return None;
        }
        self.load(state, Some(actions));
        let ctx = Ctx::of(&self.vals, self.lay);
        eval(ops, &ctx, &mut self.stack, &mut rng(0), Mode::Probability).ok()
    }

    fn load(&mut self, state: &[f64], actions: Option<&[f64]>) {
        let lay = self.lay;
        self.vals[..lay.actions].copy_from_slice(state);
        match actions {
            Some(a) => self.vals[lay.actions..lay.interm].copy_from_slice(a),
            None => self.vals[lay.actions..lay.interm].copy_from_slice(&self.noop),
        }
        self.vals[lay.interm..lay.next].fill(0.0);
        self.vals[lay.next..].copy_from_slice(state);
    }
}

/// Whether every next-state cpf samples only at a leaf, no interm fluent
/// samples, and no cpf reads next values: the case where the next state's
/// distribution factors into one Bernoulli per fluent.
pub fn exact_form(task: &GroundTask) -> bool {
    if task.interm_cpfs.iter().any(Code::is_random) {
        return false;
    }
    task.next_cpfs
        .iter()
        .all(|c| !c.ops.iter().any(|o| matches!(o, Op::Next(_))) && leaf_random_only(&c.ops))
}

/// Random ops other than Bernoulli are not allowed; a Bernoulli must be a
/// leaf: from it, only jumps lead to the end of the code (its value is the
/// cpf's value, not an operand of anything).
pub(super) fn leaf_random_only(ops: &[Op]) -> bool {
    for (i, op) in ops.iter().enumerate() {
        match op {
            Op::Draw(DistKind::Bernoulli) => {
                let mut j = i + 1;
                let mut hops = 0;
                while j < ops.len() {
                    match ops[j] {
                        Op::Jump(t) if hops <= ops.len() => {
                            j = t as usize;
                            hops += 1;
                        }
                        _ => return false,
                    }
                }
            }
            other if other.samples() => return false,
            _ => {}
        }
    }
    true
}
