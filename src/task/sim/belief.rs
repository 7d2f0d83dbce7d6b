//! Approximate inference over a grounded task: the *factored frontier*
//! (Murphy & Weiss 2001), the belief update PRADA plans with (Lang &
//! Toussaint 2010).
//!
//! A belief gives every boolean state fluent its probability of being true,
//! and the fluents are taken to be independent. One step under known
//! actions computes the marginal of every interm fluent (in level order),
//! then of every next-state fluent, from the marginals of their parents:
//! the expectation of the cpf over the product of its parents' marginals.
//! Only parents whose value is uncertain are enumerated; a cpf's own draws
//! (a Bernoulli at a leaf, a Discrete anywhere) are enumerated exactly.
//! When a cpf has more than [`ENUMERATION_LIMIT`] joint parent values, its
//! expectation is estimated from [`FALLBACK_SAMPLES`] draws of them (a
//! fixed generator per fluent, so the result is still a function of the
//! belief).
//!
//! The update is exact for one step from a known state (every marginal is
//! then the true one); over several steps it ignores the correlations the
//! dynamics create, as the factored frontier does.

use super::{eval, rng, Kernel, Mode, Simulator};
use crate::ground::{GroundTask, Op, Range};
use rand::RngExt;

/// Joint parent values a cpf's expectation enumerates before it samples.
pub const ENUMERATION_LIMIT: usize = 4096;
/// Draws of the parents' joint values when there are more than that.
pub const FALLBACK_SAMPLES: usize = 512;

/// A distribution over values: (value, probability), values distinct.
type Dist = Vec<(f64, f64)>;

/// The probability that a distribution's value is true (non-zero).
fn p_true(d: &Dist) -> f64 {
    d.iter().filter(|(v, _)| *v != 0.0).map(|e| e.1).sum()
}

fn add_mass(d: &mut Dist, v: f64, p: f64) {
    if p <= 0.0 {
        return;
    }
    match d.iter_mut().find(|(x, _)| *x == v) {
        Some(e) => e.1 += p,
        None => d.push((v, p)),
    }
}

/// Why a belief cannot be updated on a task.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BeliefError {
    #[error("belief updates need boolean state fluents and actions")]
    NotBoolean,
    #[error("a cpf draws from a continuous distribution")]
    Continuous,
    #[error("a cpf has too many outcomes to enumerate")]
    TooManyOutcomes,
    /// The code failed where it was evaluated (a bad distribution parameter).
    #[error("{0}")]
    Sim(#[from] super::SimError),
}

/// The factored-frontier belief update of one task.
pub struct Frontier<'t> {
    pub sim: Simulator<'t>,
    /// P(true) of every boolean slot of the simulator's value buffer
    /// (state, actions, boolean interms, next state).
    ptrue: Vec<f64>,
    /// The marginal of every interm fluent in the last step.
    interm: Vec<Dist>,
    refs: Vec<Vec<Op>>,
    /// The reward's terms, each on its own: an expectation of a sum is the
    /// sum of the terms' expectations, and a term reads few fluents.
    terms: Vec<Term<'t>>,
    reward_reads_interms: bool,
    /// A reward term reads the next state or an interm fluent (decided once:
    /// planners ask at every step).
    reward_reads_next: bool,
    /// Every reward term is a table of state, action and next-state slots.
    tables_only: bool,
    /// The incremental step: each kernel's and reward term's parent slots,
    /// which slots changed in this step, the last step's inputs and term
    /// values, and whether the cached marginals are those of that step.
    kernel_slots: Vec<Vec<usize>>,
    term_slots: Vec<Vec<usize>>,
    changed: Vec<bool>,
    prev_belief: Vec<f64>,
    prev_actions: Vec<f64>,
    term_vals: Vec<f64>,
    valid: bool,
}

/// The expectation of a table over independent boolean parents, given
/// each parent slot's probability of being true.
fn table_expectation(parents: &[usize], table: &[f64], p: impl Fn(usize) -> f64) -> f64 {
    let mut base = 0usize;
    let mut uncertain = [(0usize, 0.0f64); TERM_TABLE_BITS];
    let mut n = 0;
    for (bit, &s) in parents.iter().enumerate() {
        let q = p(s);
        if q >= 1.0 {
            base |= 1 << bit;
        } else if q > 0.0 {
            uncertain[n] = (bit, q);
            n += 1;
        }
    }
    let mut total = 0.0;
    for combo in 0..(1usize << n) {
        let mut idx = base;
        let mut w = 1.0;
        for (j, &(bit, q)) in uncertain[..n].iter().enumerate() {
            if (combo >> j) & 1 == 1 {
                idx |= 1 << bit;
                w *= q;
            } else {
                w *= 1.0 - q;
            }
        }
        total += w * table[idx];
    }
    total
}

enum Term<'t> {
    /// A deterministic term of few boolean parents: its value on every
    /// assignment of them (slots of the value buffer).
    Table {
        parents: Vec<usize>,
        table: Vec<f64>,
    },
    Code {
        refs: Vec<Op>,
        code: &'t crate::ground::Code,
    },
}

/// Reward terms with at most this many boolean parents are tabulated.
const TERM_TABLE_BITS: usize = 12;

impl<'t> Frontier<'t> {
    /// For tasks whose state fluents and actions are boolean (interm
    /// fluents may be enums or numbers computed from them). Continuous
    /// draws are refused when they are met.
    pub fn new(task: &'t GroundTask) -> Result<Frontier<'t>, BeliefError> {
        if !task.is_boolean() {
            return Err(BeliefError::NotBoolean);
        }
        let sim = Simulator::new(task);
        let refs = sim
            .kernels
            .iter()
            .map(|k| match k {
                Kernel::Table { .. } => Vec::new(),
                Kernel::Code(c) => c.refs(),
            })
            .collect();
        let lay = sim.lay;
        let slot = |r: Op| -> Option<usize> {
            let (s, range) = match r {
                Op::State(i) => (i as usize, &task.state[i as usize].range),
                Op::Next(i) => (lay.next + i as usize, &task.state[i as usize].range),
                Op::Action(i) => (lay.actions + i as usize, &task.actions[i as usize].range),
                Op::Interm(j) => (lay.interm + j as usize, &task.interms[j as usize].range),
                _ => return None,
            };
            (*range == Range::Bool).then_some(s)
        };
        let mut terms = Vec::new();
        let mut reward_reads_interms = false;
        let mut vals = vec![0.0; sim.vals.len()];
        let mut stack = Vec::new();
        for code in &task.reward {
            let refs = code.refs();
            reward_reads_interms |= refs.iter().any(|r| matches!(r, Op::Interm(_)));
            let slots: Option<Vec<usize>> = refs.iter().map(|&r| slot(r)).collect();
            let table = match slots {
                Some(parents) if !code.is_random() && parents.len() <= TERM_TABLE_BITS => {
                    let mut table = Vec::with_capacity(1 << parents.len());
                    let mut ok = true;
                    for idx in 0..(1usize << parents.len()) {
                        for (bit, &p) in parents.iter().enumerate() {
                            vals[p] = ((idx >> bit) & 1) as f64;
                        }
                        match eval(
                            &code.ops,
                            &super::Ctx::of(&vals, lay),
                            &mut stack,
                            &mut rng(0),
                            Mode::Sample,
                        ) {
                            Ok(v) => table.push(v),
                            Err(_) => {
                                ok = false;
                                break;
                            }
                        }
                    }
                    ok.then_some(Term::Table { parents, table })
                }
                _ => None,
            };
            terms.push(table.unwrap_or(Term::Code { refs, code }));
        }
        let tables_only =
            !reward_reads_interms && terms.iter().all(|t| matches!(t, Term::Table { .. }));
        let any_slot = |r: Op| -> usize {
            match r {
                Op::State(i) => i as usize,
                Op::Next(i) => lay.next + i as usize,
                Op::Action(i) => lay.actions + i as usize,
                Op::Interm(j) => lay.interm + j as usize,
                _ => 0,
            }
        };
        let kernel_slots = sim
            .kernels
            .iter()
            .map(|k| match k {
                Kernel::Table { parents, .. } => parents.iter().map(|&p| p as usize).collect(),
                Kernel::Code(c) => c.refs().into_iter().map(any_slot).collect(),
            })
            .collect();
        let term_slots = task
            .reward
            .iter()
            .map(|c| c.refs().into_iter().map(any_slot).collect())
            .collect();
        let reward_reads_next = reward_reads_interms
            || task
                .reward
                .iter()
                .any(|c| c.ops.iter().any(|o| matches!(o, Op::Next(_))));
        Ok(Frontier {
            reward_reads_next,
            kernel_slots,
            term_slots,
            changed: vec![true; sim.vals.len()],
            prev_belief: vec![0.0; task.state.len()],
            prev_actions: vec![0.0; task.actions.len()],
            term_vals: vec![0.0; task.reward.len()],
            valid: false,
            tables_only,
            ptrue: vec![0.0; sim.vals.len()],
            interm: vec![Vec::new(); task.interms.len()],
            sim,
            refs,
            terms,
            reward_reads_interms,
        })
    }

    fn load(&mut self, belief: &[f64], actions: &[f64]) {
        let lay = self.sim.lay;
        self.ptrue[..lay.actions].copy_from_slice(belief);
        self.ptrue[lay.actions..lay.interm].copy_from_slice(actions);
        self.ptrue[lay.interm..lay.next].fill(0.0);
        self.ptrue[lay.next..].copy_from_slice(belief);
        self.sim.vals[lay.actions..lay.interm].copy_from_slice(actions);
        // The cached marginals are no longer those of the last step.
        self.valid = false;
    }

    fn any_changed(&self, slots: &[usize]) -> bool {
        slots.iter().any(|&s| self.changed[s])
    }

    /// One step of the belief `belief` (P(true) per state fluent) under
    /// `actions`: writes the next belief into `next` and returns the
    /// expected reward of the step. `Err` when the step draws from a
    /// continuous distribution or a cpf fails to evaluate.
    ///
    /// Incremental: a fluent or reward term none of whose parents changed
    /// since the last step keeps its marginal (the result is the same as
    /// computing everything; PRADA's samples change few fluents a step).
    pub fn step(
        &mut self,
        belief: &[f64],
        actions: &[f64],
        next: &mut [f64],
    ) -> Result<f64, BeliefError> {
        let lay = self.sim.lay;
        let full = !self.valid;
        self.valid = false;
        for (i, &b) in belief.iter().enumerate() {
            self.changed[i] = full || b != self.prev_belief[i];
            self.ptrue[i] = b;
        }
        self.prev_belief.copy_from_slice(belief);
        for (j, &a) in actions.iter().enumerate() {
            self.changed[lay.actions + j] = full || a != self.prev_actions[j];
            self.ptrue[lay.actions + j] = a;
        }
        self.prev_actions.copy_from_slice(actions);
        self.sim.vals[lay.actions..lay.interm].copy_from_slice(actions);
        for j in 0..self.sim.task.interms.len() {
            let k = self.sim.interm_k.start + j;
            let slot = lay.interm + j;
            if !full && !self.any_changed(&self.kernel_slots[k]) {
                self.changed[slot] = false;
                continue;
            }
            let d = self.distribution(k)?;
            self.ptrue[slot] = p_true(&d);
            self.changed[slot] = full || d != self.interm[j];
            self.interm[j] = d;
        }
        for oi in 0..self.sim.task.next_order.len() {
            let i = self.sim.task.next_order[oi] as usize;
            let k = self.sim.next_k.start + i;
            let slot = lay.next + i;
            if !full && !self.any_changed(&self.kernel_slots[k]) {
                self.changed[slot] = false;
                continue;
            }
            let d = self.distribution(k)?;
            let p = p_true(&d).clamp(0.0, 1.0);
            self.changed[slot] = full || p != self.ptrue[slot];
            self.ptrue[slot] = p;
        }
        next.copy_from_slice(&self.ptrue[lay.next..]);
        let mut total = 0.0;
        for t in 0..self.terms.len() {
            if full || self.any_changed(&self.term_slots[t]) {
                self.term_vals[t] = self.term_expectation(t)?;
            }
            total += self.term_vals[t];
        }
        self.valid = true;
        Ok(total)
    }

    /// The probability that next-state fluent `i` is true after one step
    /// from `belief` under `actions`, from its own cpf alone (interm
    /// fluents are computed first if the task has any). The next
    /// incremental [`Frontier::step`] recomputes everything.
    pub fn next_marginal(
        &mut self,
        belief: &[f64],
        actions: &[f64],
        i: usize,
    ) -> Result<f64, BeliefError> {
        let lay = self.sim.lay;
        self.valid = false;
        self.ptrue[..belief.len()].copy_from_slice(belief);
        for (j, &a) in actions.iter().enumerate() {
            self.ptrue[lay.actions + j] = a;
        }
        self.sim.vals[lay.actions..lay.interm].copy_from_slice(actions);
        if !self.sim.task.interms.is_empty() {
            self.interms()?;
        }
        let d = self.distribution(self.sim.next_k.start + i)?;
        Ok(p_true(&d).clamp(0.0, 1.0))
    }

    fn interms(&mut self) -> Result<(), BeliefError> {
        let lay = self.sim.lay;
        for j in 0..self.sim.task.interms.len() {
            let k = self.sim.interm_k.start + j;
            let d = self.distribution(k)?;
            self.ptrue[lay.interm + j] = p_true(&d);
            self.interm[j] = d;
        }
        Ok(())
    }

    /// The expected reward of a step from `belief` under `actions` to
    /// `next` (a next belief computed elsewhere, e.g. by NDR rules): interm
    /// fluents are computed only if the reward reads them.
    pub fn reward(
        &mut self,
        belief: &[f64],
        actions: &[f64],
        next: &[f64],
    ) -> Result<f64, BeliefError> {
        if self.tables_only {
            // Read the few slots the terms read, without loading buffers.
            let lay = self.sim.lay;
            let at = |slot: usize| -> f64 {
                if slot < lay.actions {
                    belief[slot]
                } else if slot < lay.interm {
                    actions[slot - lay.actions]
                } else {
                    next[slot - lay.next]
                }
            };
            let mut total = 0.0;
            for t in &self.terms {
                let Term::Table { parents, table } = t else {
                    unreachable!("tables_only")
                };
                total += table_expectation(parents, table, at);
            }
            return Ok(total);
        }
        self.load(belief, actions);
        let lay = self.sim.lay;
        self.ptrue[lay.next..].copy_from_slice(next);
        if self.reward_reads_interms {
            self.interms()?;
        }
        self.expected_reward()
    }

    /// Whether a reward term reads the next state (or interm fluents).
    pub fn reward_reads_next(&self) -> bool {
        self.reward_reads_next
    }

    fn expected_reward(&mut self) -> Result<f64, BeliefError> {
        let mut total = 0.0;
        for t in 0..self.terms.len() {
            total += self.term_expectation(t)?;
        }
        Ok(total)
    }

    fn term_expectation(&mut self, t: usize) -> Result<f64, BeliefError> {
        match &self.terms[t] {
            Term::Table { parents, table } => {
                let ptrue = &self.ptrue;
                Ok(table_expectation(parents, table, |s| ptrue[s]))
            }
            Term::Code { refs, code } => {
                let (refs, code) = (refs.clone(), *code);
                let mut d = Dist::new();
                self.code_distribution(&refs, 1 << 40 | t as u64, &code.ops, &mut d)?;
                Ok(d.iter().map(|(v, p)| v * p).sum::<f64>())
            }
        }
    }

    /// The probability that every action precondition and state-action
    /// constraint holds for `actions` under the belief (constraints taken
    /// as independent).
    pub fn legal_probability(
        &mut self,
        belief: &[f64],
        actions: &[f64],
    ) -> Result<f64, BeliefError> {
        if self.sim.precond_k.is_empty() {
            return Ok(1.0);
        }
        // Only the state and action slots: constraints read nothing else,
        // and the step's cached marginals stay valid (the step compares its
        // inputs with its own last ones, not with these slots).
        let lay = self.sim.lay;
        self.ptrue[..lay.actions].copy_from_slice(belief);
        self.ptrue[lay.actions..lay.interm].copy_from_slice(actions);
        self.sim.vals[lay.actions..lay.interm].copy_from_slice(actions);
        let mut p = 1.0;
        for k in self.sim.precond_k.clone() {
            let d = self.distribution(k)?;
            p *= p_true(&d);
            if p == 0.0 {
                break;
            }
        }
        Ok(p)
    }

    /// The distribution of kernel `k`'s value under the current marginals.
    fn distribution(&mut self, k: usize) -> Result<Dist, BeliefError> {
        let mut out = Dist::new();
        match &self.sim.kernels[k] {
            Kernel::Table {
                parents,
                table,
                bernoulli,
                ..
            } => {
                let mut base = 0usize;
                let mut uncertain: Vec<(usize, f64)> = Vec::new();
                for (bit, &p) in parents.iter().enumerate() {
                    let q = self.ptrue[p as usize];
                    if q >= 1.0 {
                        base |= 1 << bit;
                    } else if q > 0.0 {
                        uncertain.push((bit, q));
                    }
                }
                let emit = |idx: usize, w: f64, out: &mut Dist| {
                    let v = table[idx];
                    if *bernoulli {
                        add_mass(out, 1.0, w * v);
                        add_mass(out, 0.0, w * (1.0 - v));
                    } else {
                        add_mass(out, v, w);
                    }
                };
                if uncertain.len() <= 12 {
                    for combo in 0..(1usize << uncertain.len()) {
                        let mut idx = base;
                        let mut w = 1.0;
                        for (j, &(bit, q)) in uncertain.iter().enumerate() {
                            if (combo >> j) & 1 == 1 {
                                idx |= 1 << bit;
                                w *= q;
                            } else {
                                w *= 1.0 - q;
                            }
                        }
                        emit(idx, w, &mut out);
                    }
                } else {
                    let mut r = rng(k as u64);
                    let w = 1.0 / FALLBACK_SAMPLES as f64;
                    for _ in 0..FALLBACK_SAMPLES {
                        let mut idx = base;
                        for &(bit, q) in &uncertain {
                            if r.random::<f64>() < q {
                                idx |= 1 << bit;
                            }
                        }
                        emit(idx, w, &mut out);
                    }
                }
            }
            Kernel::Code(code) => {
                let code = *code;
                let refs = std::mem::take(&mut self.refs[k]);
                let r = self.code_distribution(&refs, k as u64, &code.ops, &mut out);
                self.refs[k] = refs;
                r?;
            }
        }
        Ok(out)
    }

    /// The marginal of one reference, as (buffer slot, distribution).
    fn marginal(&self, r: Op) -> (usize, Dist) {
        let lay = self.sim.lay;
        let two = |slot: usize, q: f64| -> (usize, Dist) {
            let mut d = Dist::new();
            add_mass(&mut d, 0.0, 1.0 - q);
            add_mass(&mut d, 1.0, q);
            (slot, d)
        };
        match r {
            Op::State(i) => two(i as usize, self.ptrue[i as usize]),
            Op::Next(i) => {
                let s = lay.next + i as usize;
                two(s, self.ptrue[s])
            }
            Op::Action(i) => {
                let s = lay.actions + i as usize;
                (s, vec![(self.ptrue[s], 1.0)])
            }
            Op::Interm(j) => (lay.interm + j as usize, self.interm[j as usize].clone()),
            _ => (0, vec![(0.0, 1.0)]),
        }
    }

    /// The distribution of a code's value: enumerated over the joint
    /// values of its uncertain parents (sampled beyond the limit), and over
    /// its own draws.
    fn code_distribution(
        &mut self,
        refs: &[Op],
        seed: u64,
        ops: &[Op],
        out: &mut Dist,
    ) -> Result<(), BeliefError> {
        let margs: Vec<(usize, Dist)> = refs.iter().map(|&r| self.marginal(r)).collect();
        let mut combos = 1usize;
        for (_, d) in &margs {
            combos = combos.saturating_mul(d.len().max(1));
        }
        let random = ops.iter().any(Op::samples);
        if combos <= ENUMERATION_LIMIT {
            let mut digit = vec![0usize; margs.len()];
            loop {
                let mut w = 1.0;
                for (j, (slot, d)) in margs.iter().enumerate() {
                    let (v, p) = d.get(digit[j]).copied().unwrap_or((0.0, 1.0));
                    self.sim.vals[*slot] = v;
                    w *= p;
                }
                if w > 0.0 {
                    self.draws(ops, random, w, out)?;
                }
                // Next assignment (mixed radix).
                let mut j = 0;
                while j < margs.len() {
                    digit[j] += 1;
                    if digit[j] < margs[j].1.len() {
                        break;
                    }
                    digit[j] = 0;
                    j += 1;
                }
                if j == margs.len() {
                    break;
                }
            }
        } else {
            let mut r = rng(seed);
            let w = 1.0 / FALLBACK_SAMPLES as f64;
            for _ in 0..FALLBACK_SAMPLES {
                for (slot, d) in &margs {
                    let mut u = r.random::<f64>();
                    let mut v = d.last().map(|e| e.0).unwrap_or(0.0);
                    for &(x, p) in d {
                        if u < p {
                            v = x;
                            break;
                        }
                        u -= p;
                    }
                    self.sim.vals[*slot] = v;
                }
                self.draws(ops, random, w, out)?;
            }
        }
        Ok(())
    }

    /// Adds the distribution of `ops` on the loaded values, times `w`.
    fn draws(
        &mut self,
        ops: &[Op],
        random: bool,
        w: f64,
        out: &mut Dist,
    ) -> Result<(), BeliefError> {
        let lay = self.sim.lay;
        let mut r = rng(0);
        if !random {
            let v = eval(
                ops,
                &super::Ctx::of(&self.sim.vals, lay),
                &mut self.sim.stack,
                &mut r,
                Mode::Sample,
            )?;
            add_mass(out, v, w);
            return Ok(());
        }
        // Enumerate the code's own draws, as `Simulator::outcomes` does for
        // a whole step.
        let mut script: Vec<usize> = Vec::new();
        for _ in 0..ENUMERATION_LIMIT {
            super::enumerate::begin_path(std::mem::take(&mut script));
            let v = eval(
                ops,
                &super::Ctx::of(&self.sim.vals, lay),
                &mut self.sim.stack,
                &mut r,
                Mode::Enumerate,
            );
            let b = super::enumerate::end_path();
            let v = v?;
            if !b.enumerable {
                return Err(BeliefError::Continuous);
            }
            add_mass(out, v, w * b.prob);
            match super::enumerate::next_script(b.taken) {
                None => return Ok(()),
                Some(s) => script = s,
            }
        }
        Err(BeliefError::TooManyOutcomes)
    }

    /// The task's boolean state fluents as a belief of a known state.
    pub fn point(state: &[f64]) -> Vec<f64> {
        state.iter().map(|&x| (x != 0.0) as u8 as f64).collect()
    }
}
