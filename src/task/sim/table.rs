//! The simulator's tables (PROST's "Precomputing" pass) and every
//! `unsafe` function of the simulator, each with its SAFETY comment: code
//! with few boolean parents becomes a table from its parents' values to its
//! value; a step runs a flat plan of lookups, indexing a table either
//! parent by parent or, where the processor does it fast, by BMI2 bit
//! extracts from a packed mirror of the values (AVX2 compares).

use super::enumerate::branch;
use super::interp::b;
use super::interp::{eval, Ctx, Mode};
use super::leaf_random_only;
use super::rng;
use super::Violation;
use super::{Layout, SimError, Simulator};
use crate::ground::{Code, Op, Range};
use rand::{Rng, RngExt};

/// Largest number of boolean parents for which a cpf is tabulated
/// (2^16 entries).
pub const MAX_TABLE_BITS: usize = 16;
/// Reward terms are merged into tables of at most this many parents.
pub(super) const REWARD_GROUP_BITS: usize = 12;
/// Table entries a simulator may hold in all (32 MB of f64).
pub const TABLE_BUDGET: usize = 4 << 20;

/// How one cpf, group of reward terms or constraint is computed. This is
/// the "Precomputing" pass of PROST: code whose parents are all boolean and
/// few, and which samples only at its leaves, becomes a table from its
/// parents' values to its value (or to its probability of being true).
pub(super) enum Kernel<'t> {
    Table {
        /// Indices into the simulator's value buffer, in increasing order:
        /// bit `j` of a table index is the truth of `parents[j]`.
        parents: Box<[u32]>,
        /// The same parents as masks on the words of the packed mirror of
        /// the value buffer ([`Simulator::bits`]), for the bit-extract index.
        segs: Box<[Seg]>,
        table: Box<[f64]>,
        bernoulli: bool,
    },
    Code(&'t Code),
}

/// The parents of a table that sit in one 64-bit word of the packed value
/// mirror: extracting `mask`'s bits of the word (in increasing order) gives
/// the table index's bits from `shift` on.
#[derive(Clone, Copy, Debug)]
pub(super) struct Seg {
    pub(super) word: u32,
    pub(super) shift: u32,
    pub(super) mask: u64,
}

/// One kernel of a step, flattened so that a table is a few instructions
/// (its index from a mirror of the values, the lookup, maybe a draw, the
/// store) and only other kernels go through the kernel itself.
#[derive(Clone, Copy)]
pub(super) struct Lookup {
    /// The parents' mask on word `word` (single-word tables).
    pub(super) mask: u64,
    /// The table's entries (tables; null otherwise).
    pub(super) table: TablePtr,
    /// The table's parents (tables), for reading them one by one.
    pub(super) parents: ParentsPtr,
    pub(super) n_parents: u32,
    /// The table's segments (tables), for tables over several words.
    pub(super) segs: SegsPtr,
    pub(super) n_segs: u32,
    pub(super) word: u32,
    /// The value slot written (interm and next kernels).
    pub(super) dest: u32,
    /// The kernel, for every other case.
    pub(super) kernel: u32,
    pub(super) flags: u8,
}

/// A table whose parents sit in one word of the packed mirror.
pub(super) const L_SINGLE: u8 = 1;
/// A table (of any parents).
pub(super) const L_TABLE: u8 = 8;
/// A Bernoulli table: the entry is a probability to draw from.
pub(super) const L_BERNOULLI: u8 = 2;
/// Some table reads the slot written, so the value is mirrored.
pub(super) const L_WATCHED: u8 = 4;

/// A pointer to a kernel's table entries, which the simulator owns and
/// never changes after it is built.
#[derive(Clone, Copy)]
pub(super) struct TablePtr(*const f64);
// SAFETY: the entries are immutable for the simulator's whole life and are
// owned by it (`Simulator::kernels`), so sharing or sending the pointer
// with it is as safe as sharing or sending the boxed slice it points into.
unsafe impl Send for TablePtr {}
unsafe impl Sync for TablePtr {}

/// A pointer to a kernel's parents, owned and kept as [`TablePtr`]'s entries.
#[derive(Clone, Copy)]
pub(super) struct ParentsPtr(*const u32);
// SAFETY: as for `TablePtr`.
unsafe impl Send for ParentsPtr {}
unsafe impl Sync for ParentsPtr {}

/// A pointer to a kernel's segments, owned and kept as [`TablePtr`]'s entries.
#[derive(Clone, Copy)]
pub(super) struct SegsPtr(*const Seg);
// SAFETY: as for `TablePtr`.
unsafe impl Send for SegsPtr {}
unsafe impl Sync for SegsPtr {}

/// The entry of a single-word table of the plan for the packed values.
///
/// # Safety
/// `l` must be a single-word table made by `Simulator::lookup` of the
/// simulator that owns `bits`: its word is inside the mirror, and its table
/// has an entry for every subset of its mask's bits.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "bmi2")]
#[inline]
pub(super) unsafe fn plan_entry(l: &Lookup, bits: &[u64]) -> f64 {
    unsafe {
        let w = *bits.get_unchecked(l.word as usize);
        *l.table
            .0
            .add(std::arch::x86_64::_pext_u64(w, l.mask) as usize)
    }
}

#[cfg(not(target_arch = "x86_64"))]
pub(super) unsafe fn plan_entry(_: &Lookup, _: &[u64]) -> f64 {
    unreachable!("the bit-extract path is for x86-64 only")
}

/// [`extract_index`], where it exists.
///
/// # Safety
/// As for [`extract_index`].
#[inline(always)]
pub(super) unsafe fn plan_extract_index(segs: &[Seg], bits: &[u64]) -> usize {
    #[cfg(target_arch = "x86_64")]
    {
        unsafe { extract_index(segs, bits) }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let _ = (segs, bits);
        unreachable!("the bit-extract path is for x86-64 only")
    }
}

/// The segments of sorted parents.
pub(super) fn segments(parents: &[u32]) -> Box<[Seg]> {
    let mut segs: Vec<Seg> = Vec::new();
    for (j, &p) in parents.iter().enumerate() {
        let (word, bit) = (p / 64, p % 64);
        match segs.last_mut() {
            Some(s) if s.word == word => s.mask |= 1 << bit,
            _ => segs.push(Seg {
                word,
                shift: j as u32,
                mask: 1 << bit,
            }),
        }
    }
    segs.into_boxed_slice()
}

/// Whether steps index tables by bit extracts unless told otherwise: where
/// the processor does them fast, and `RELPLAN_TABLE_INDEX` is not `gather`.
/// Asked once per process (`cpuid` traps to the hypervisor in a guest).
pub(super) fn default_bit_index() -> bool {
    static ON: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *ON.get_or_init(|| {
        fast_bit_extract() && std::env::var_os("RELPLAN_TABLE_INDEX").is_none_or(|v| v != "gather")
    })
}

/// How a new simulator indexes its tables, as `simulate --json`, `plan
/// --json` and `bench sim` report it: "bit-extract" or "parent-by-parent".
pub fn default_table_index() -> &'static str {
    if default_bit_index() {
        "bit-extract"
    } else {
        "parent-by-parent"
    }
}

/// Whether this processor extracts bits (BMI2's `pext`) in a few cycles:
/// every x86-64 with BMI2 but AMD's before Zen 3 (family 0x19), where
/// `pext` is microcoded and slower than reading the parents one by one.
pub(super) fn fast_bit_extract() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        if !has_extract() {
            return false;
        }
        #[allow(unused_unsafe)]
        let (vendor, sig) = unsafe {
            let v = std::arch::x86_64::__cpuid(0);
            (v, std::arch::x86_64::__cpuid(1).eax)
        };
        let amd = (vendor.ebx, vendor.edx, vendor.ecx) == (0x6874_7541, 0x6974_6e65, 0x444d_4163);
        let base = (sig >> 8) & 0xf;
        let family = if base == 0xf {
            base + ((sig >> 20) & 0xff)
        } else {
            base
        };
        !amd || family >= 0x19
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// Whether the processor has what the bit-extract path is compiled for.
#[cfg(target_arch = "x86_64")]
pub(super) fn has_extract() -> bool {
    std::arch::is_x86_feature_detected!("bmi2") && std::arch::is_x86_feature_detected!("avx2")
}

/// A table index from the packed mirror, with BMI2's bit extract.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "bmi2")]
#[inline]
pub(super) unsafe fn extract_index(segs: &[Seg], bits: &[u64]) -> usize {
    let mut idx = 0u64;
    for s in segs {
        // SAFETY: `Simulator::kernel` makes segments only for parents inside
        // the value buffer, whose mirror has a word for every 64 values.
        let w = unsafe { *bits.get_unchecked(s.word as usize) };
        idx |= std::arch::x86_64::_pext_u64(w, s.mask) << s.shift;
    }
    idx as usize
}

/// A table lookup: the hot path of every step, kept free of `Result`s.
#[inline(always)]
pub(super) fn table_value<R: Rng + ?Sized>(
    parents: &[u32],
    table: &[f64],
    bernoulli: bool,
    vals: &[f64],
    rng: &mut R,
    mode: Mode,
) -> f64 {
    debug_assert_eq!(table.len(), 1 << parents.len());
    let idx = gather_index(parents, vals);
    table_entry(table, idx, bernoulli, rng, mode)
}

/// A table index read parent by parent from the value buffer.
#[inline(always)]
pub(super) fn gather_index(parents: &[u32], vals: &[f64]) -> usize {
    parent_index(parents, vals, |v| (v != 0.0) as usize)
}

/// A table index read parent by parent from the byte mirror of the values.
#[inline(always)]
pub(super) fn byte_index(parents: &[u32], bytes: &[u8]) -> usize {
    parent_index(parents, bytes, |b| b as usize)
}

/// A table index from each parent's truth in `vals`, where bit `j` is
/// `parents[j]`'s.
#[inline(always)]
pub(super) fn parent_index<T: Copy>(
    parents: &[u32],
    vals: &[T],
    truth: impl Fn(T) -> usize,
) -> usize {
    debug_assert!(parents.iter().all(|&p| (p as usize) < vals.len()));
    // SAFETY: `Simulator::kernel` builds tables only with parents inside the
    // value buffer (checked there, once), the buffer never shrinks, and its
    // byte mirror is as long.
    let bit = |p: u32| truth(unsafe { *vals.get_unchecked(p as usize) });
    // Four parents at a time: independent loads.
    let mut idx = 0usize;
    let mut shift = 0;
    let mut quads = parents.chunks_exact(4);
    for q in &mut quads {
        idx |= (bit(q[0]) | bit(q[1]) << 1 | bit(q[2]) << 2 | bit(q[3]) << 3) << shift;
        shift += 4;
    }
    for &p in quads.remainder() {
        idx |= bit(p) << shift;
        shift += 1;
    }
    idx
}

/// A table's value at an index: the entry, or a draw from it for a
/// Bernoulli table.
#[inline(always)]
pub(super) fn table_entry<R: Rng + ?Sized>(
    table: &[f64],
    idx: usize,
    bernoulli: bool,
    rng: &mut R,
    mode: Mode,
) -> f64 {
    debug_assert!(idx < table.len());
    // SAFETY: `idx` has one bit per parent, and the table has 2^parents entries
    // (checked when it is built).
    let v = unsafe { *table.get_unchecked(idx) };
    if !bernoulli {
        return v;
    }
    bernoulli_entry(v, rng, mode)
}

/// The value of a Bernoulli table's entry `v` (its probability) in a mode.
#[inline(always)]
pub(super) fn bernoulli_entry<R: Rng + ?Sized>(v: f64, rng: &mut R, mode: Mode) -> f64 {
    match mode {
        Mode::Probability => v,
        Mode::MostLikely => b(v >= 0.5),
        _ if v <= 0.0 => 0.0,
        _ if v >= 1.0 => 1.0,
        Mode::Sample => b(rng.random::<f64>() < v),
        Mode::Enumerate => b(branch(&[1.0 - v, v], 1.0) == 1),
    }
}

#[inline(always)]
pub(super) fn kernel_value<R: Rng + ?Sized>(
    k: &Kernel,
    vals: &[f64],
    lay: Layout,
    stack: &mut Vec<f64>,
    rng: &mut R,
    mode: Mode,
) -> Result<f64, SimError> {
    match k {
        Kernel::Table {
            parents,
            table,
            bernoulli,
            ..
        } => Ok(table_value(parents, table, *bernoulli, vals, rng, mode)),
        Kernel::Code(code) => eval_boxed(&code.ops, &Ctx::of(vals, lay), stack, rng, mode),
    }
}

/// [`kernel_value`] on the bit-extract path: tables are indexed from the
/// packed mirror `bits`, which the caller keeps up to date.
///
/// # Safety
/// The processor must have BMI2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "bmi2")]
#[inline]
pub(super) unsafe fn extract_kernel_value<R: Rng + ?Sized>(
    k: &Kernel,
    vals: &[f64],
    bits: &[u64],
    lay: Layout,
    stack: &mut Vec<f64>,
    rng: &mut R,
    mode: Mode,
) -> Result<f64, SimError> {
    match k {
        Kernel::Table {
            segs,
            table,
            bernoulli,
            ..
        } => {
            // SAFETY: BMI2 is the caller's to check.
            let idx = unsafe { extract_index(segs, bits) };
            Ok(table_entry(table, idx, *bernoulli, rng, mode))
        }
        Kernel::Code(code) => eval_boxed(&code.ops, &Ctx::of(vals, lay), stack, rng, mode),
    }
}

/// The interpreter, out of line so that the table path stays small.
#[inline(never)]
pub(super) fn eval_boxed<R: Rng + ?Sized>(
    ops: &[Op],
    ctx: &Ctx,
    stack: &mut Vec<f64>,
    rng: &mut R,
    mode: Mode,
) -> Result<f64, SimError> {
    eval(ops, ctx, stack, rng, mode)
}

impl<'t> Simulator<'t> {
    /// A checked step of the loaded values by bit extracts, where this
    /// simulator uses them and no precondition needs the general check.
    pub(super) fn step_checked_by_extract<R: Rng + ?Sized>(
        &mut self,
        rng: &mut R,
    ) -> Option<Result<f64, SimError>> {
        #[cfg(target_arch = "x86_64")]
        if self.bit_index && self.plain_preconds {
            // SAFETY: `bit_index` is set only where BMI2 and AVX2 were detected.
            return Some(unsafe { self.step_checked_extract(rng) });
        }
        let _ = rng;
        None
    }

    /// A step of the loaded values: the plan of lookups, its tables indexed
    /// by bit extracts where this simulator uses them, else parent by parent.
    pub(super) fn step_loaded<R: Rng + ?Sized>(
        &mut self,
        rng: &mut R,
        mode: Mode,
    ) -> Result<f64, SimError> {
        #[cfg(target_arch = "x86_64")]
        if self.bit_index {
            // SAFETY: `bit_index` is set only where BMI2 and AVX2 were detected.
            return unsafe { self.step_loaded_extract(rng, mode) };
        }
        self.pack_bytes();
        self.plan_body::<false, R>(rng, mode)
    }

    /// Kernel `k` as a step's plan runs it, writing slot `dest` (reward
    /// groups write none, and pass 0, which no table reads as an interm or
    /// next value, so it is never mirrored).
    pub(super) fn lookup(&self, k: usize, dest: usize) -> Lookup {
        let watched = (self.watched[dest / 64] >> (dest % 64)) & 1 != 0;
        let mut l = Lookup {
            mask: 0,
            table: TablePtr(std::ptr::null()),
            parents: ParentsPtr(std::ptr::null()),
            n_parents: 0,
            segs: SegsPtr(std::ptr::null()),
            n_segs: 0,
            word: 0,
            dest: dest as u32,
            kernel: k as u32,
            flags: if watched { L_WATCHED } else { 0 },
        };
        if let Kernel::Table {
            parents,
            segs,
            table,
            bernoulli,
        } = &self.kernels[k]
        {
            l.table = TablePtr(table.as_ptr());
            l.parents = ParentsPtr(parents.as_ptr());
            l.n_parents = parents.len() as u32;
            l.segs = SegsPtr(segs.as_ptr());
            l.n_segs = segs.len() as u32;
            l.flags |= L_TABLE | if *bernoulli { L_BERNOULLI } else { 0 };
            match &segs[..] {
                [seg] => {
                    debug_assert_eq!(seg.shift, 0);
                    l.mask = seg.mask;
                    l.word = seg.word;
                    l.flags |= L_SINGLE;
                }
                // No parents: one entry, at index 0 of any word.
                [] => l.flags |= L_SINGLE,
                _ => {}
            }
        }
        l
    }

    pub(super) fn boolean_refs(&self, refs: &[Op]) -> bool {
        let task = self.task;
        refs.iter().all(|r| {
            let range = match *r {
                Op::State(i) | Op::Next(i) => &task.state[i as usize].range,
                Op::Action(i) => &task.actions[i as usize].range,
                Op::Interm(i) => &task.interms[i as usize].range,
                _ => return false,
            };
            *range == Range::Bool
        })
    }

    /// A table for the sum of `codes` when they have few boolean parents
    /// (one code may sample at its leaves), else the code itself.
    pub(super) fn kernel(&mut self, codes: &[&'t Code]) -> Kernel<'t> {
        let mut refs: Vec<Op> = Vec::new();
        for c in codes {
            crate::ground::push_new_refs(&mut refs, &c.ops);
        }
        let fallback = |codes: &[&'t Code]| {
            debug_assert_eq!(codes.len(), 1);
            Kernel::Code(codes[0])
        };
        let bernoulli = codes.iter().any(|c| c.is_random());
        if refs.len() > MAX_TABLE_BITS
            || self.table_entries + (1 << refs.len()) > TABLE_BUDGET
            || !self.boolean_refs(&refs)
            || (bernoulli && (codes.len() > 1 || !leaf_random_only(&codes[0].ops)))
        {
            return fallback(codes);
        }
        let lay = self.lay;
        let mut parents: Vec<u32> = refs
            .iter()
            .map(|r| match *r {
                Op::State(i) => i,
                Op::Action(i) => (lay.actions + i as usize) as u32,
                Op::Interm(i) => (lay.interm + i as usize) as u32,
                Op::Next(i) => (lay.next + i as usize) as u32,
                _ => 0,
            })
            .collect();
        // In buffer order, so that the bits of each word of the packed
        // mirror come out of a bit extract in the table's order.
        parents.sort_unstable();
        // Evaluate on every assignment of the parents.
        let mut vals = vec![0.0; self.vals.len()];
        let mut table = Vec::with_capacity(1 << parents.len());
        let mut r = rng(0);
        for idx in 0..(1usize << parents.len()) {
            for (bit, &p) in parents.iter().enumerate() {
                vals[p as usize] = ((idx >> bit) & 1) as f64;
            }
            let ctx = Ctx::of(&vals, lay);
            let mut sum = 0.0;
            for c in codes {
                match eval(&c.ops, &ctx, &mut self.stack, &mut r, Mode::Probability) {
                    Ok(v) => sum += v,
                    // A bad parameter under some assignment: keep the code, so
                    // the error is reported if that assignment ever happens.
                    Err(_) if codes.len() == 1 => return fallback(codes),
                    // Groups hold deterministic terms only, whose evaluation
                    // cannot fail (only sampling can).
                    Err(_) => sum = f64::NAN,
                }
            }
            table.push(sum);
        }
        self.table_entries += table.len();
        // What `table_value` and `extract_index` rely on to index without
        // bounds checks (a parent inside the buffer has its word in the
        // mirror).
        assert!(parents.iter().all(|&p| (p as usize) < self.vals.len()));
        assert_eq!(table.len(), 1 << parents.len());
        Kernel::Table {
            segs: segments(&parents),
            parents: parents.into_boxed_slice(),
            table: table.into_boxed_slice(),
            bernoulli,
        }
    }

    /// Copies the truth of the loaded state and actions into `bytes`.
    #[inline(always)]
    pub(super) fn pack_bytes(&mut self) {
        let n = self.lay.interm;
        for (b, &v) in self.bytes[..n].iter_mut().zip(&self.vals[..n]) {
            *b = (v != 0.0) as u8;
        }
    }

    /// [`Self::step_loaded`] with tables indexed by bit extracts from the
    /// packed mirror of the loaded state and actions.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "bmi2,avx2")]
    pub(super) unsafe fn step_loaded_extract<R: Rng + ?Sized>(
        &mut self,
        rng: &mut R,
        mode: Mode,
    ) -> Result<f64, SimError> {
        self.pack_loaded();
        self.run_plan(rng, mode)
    }

    /// [`Self::step_checked`] on the bit-extract path, with the state and
    /// actions loaded: packs them once for the preconditions and the step.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "bmi2,avx2")]
    pub(super) unsafe fn step_checked_extract<R: Rng + ?Sized>(
        &mut self,
        rng: &mut R,
    ) -> Result<f64, SimError> {
        self.pack_loaded();
        for (j, k) in self.precond_k.clone().enumerate() {
            let holds = extract_kernel_value(
                &self.kernels[k],
                &self.vals,
                &self.bits,
                self.lay,
                &mut self.stack,
                &mut self.check_rng,
                Mode::Sample,
            )
            .unwrap_or(0.0)
                != 0.0;
            if !holds {
                let c = &self.task.preconditions[j];
                return Err(SimError::Violation(Violation::Constraint {
                    kind: c.kind,
                    text: c.text.clone(),
                }));
            }
        }
        self.run_plan(rng, Mode::Sample)
    }

    /// The step's kernels on the bit-extract path, from the packed mirror
    /// of the loaded state and actions.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "bmi2,avx2")]
    #[inline]
    pub(super) unsafe fn run_plan<R: Rng + ?Sized>(
        &mut self,
        rng: &mut R,
        mode: Mode,
    ) -> Result<f64, SimError> {
        self.plan_body::<true, R>(rng, mode)
    }

    /// The step's kernels from the loaded values, as the plan lists them:
    /// interm and next values, observations, the reward. With `EXTRACT`
    /// (on processors with BMI2 only) tables are indexed from the packed
    /// mirror, and each value a table reads is mirrored as it is computed;
    /// otherwise each parent is read in turn.
    #[inline(always)]
    pub(super) fn plan_body<const EXTRACT: bool, R: Rng + ?Sized>(
        &mut self,
        rng: &mut R,
        mode: Mode,
    ) -> Result<f64, SimError> {
        let lay = self.lay;
        for i in 0..self.plan_values.len() {
            // SAFETY: `i` is inside the plan.
            let l = unsafe { *self.plan_values.get_unchecked(i) };
            let v = self.plan_value::<EXTRACT, R>(&l, rng, mode)?;
            let p = l.dest as usize;
            self.vals[p] = v;
            if l.flags & L_WATCHED != 0 {
                if EXTRACT {
                    self.bits[p / 64] |= ((v != 0.0) as u64) << (p % 64);
                } else {
                    self.bytes[p] = (v != 0.0) as u8;
                }
            }
        }
        for (j, k) in self.observ_k.clone().enumerate() {
            self.observ[j] = self.plan_kernel::<EXTRACT, R>(k as u32, rng, mode)?;
        }
        let mut reward = 0.0;
        for i in 0..self.plan_reward.len() {
            // SAFETY: `i` is inside the plan.
            let l = unsafe { *self.plan_reward.get_unchecked(i) };
            reward += self.plan_value::<EXTRACT, R>(&l, rng, mode)?;
        }
        self.next.copy_from_slice(&self.vals[lay.next..]);
        self.interm
            .copy_from_slice(&self.vals[lay.interm..lay.next]);
        Ok(reward)
    }

    /// One kernel of the plan: a table looked up inline, or any other kernel.
    #[inline(always)]
    pub(super) fn plan_value<const EXTRACT: bool, R: Rng + ?Sized>(
        &mut self,
        l: &Lookup,
        rng: &mut R,
        mode: Mode,
    ) -> Result<f64, SimError> {
        if l.flags & L_TABLE == 0 {
            return self.plan_kernel::<EXTRACT, R>(l.kernel, rng, mode);
        }
        // SAFETY: `Simulator::lookup` took the table, parents, segments and
        // word from kernel `l.kernel` of this simulator, which owns and never
        // changes them; `plan_entry` and `extract_index` need BMI2, which
        // EXTRACT implies.
        let v = unsafe {
            if EXTRACT && l.flags & L_SINGLE != 0 {
                plan_entry(l, &self.bits)
            } else if EXTRACT {
                let segs = std::slice::from_raw_parts(l.segs.0, l.n_segs as usize);
                *l.table.0.add(plan_extract_index(segs, &self.bits))
            } else {
                let parents = std::slice::from_raw_parts(l.parents.0, l.n_parents as usize);
                let idx = byte_index(parents, &self.bytes);
                *l.table.0.add(idx)
            }
        };
        Ok(if l.flags & L_BERNOULLI == 0 {
            v
        } else {
            bernoulli_entry(v, rng, mode)
        })
    }

    /// A kernel of the plan that is not looked up inline.
    #[inline(never)]
    pub(super) fn plan_kernel<const EXTRACT: bool, R: Rng + ?Sized>(
        &mut self,
        k: u32,
        rng: &mut R,
        mode: Mode,
    ) -> Result<f64, SimError> {
        let k = &self.kernels[k as usize];
        #[cfg(target_arch = "x86_64")]
        if EXTRACT {
            // SAFETY: EXTRACT is set only on processors with BMI2.
            return unsafe {
                extract_kernel_value(
                    k,
                    &self.vals,
                    &self.bits,
                    self.lay,
                    &mut self.stack,
                    rng,
                    mode,
                )
            };
        }
        kernel_value(k, &self.vals, self.lay, &mut self.stack, rng, mode)
    }

    /// Packs the loaded state and actions into `bits`, with every interm
    /// and next bit clear (they are set as the step computes them).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    #[inline]
    pub(super) unsafe fn pack_loaded(&mut self) {
        use std::arch::x86_64::*;
        let n = self.lay.interm;
        self.bits.fill(0);
        let zero = _mm256_setzero_pd();
        // Sixty-four values to a word, built in a register.
        for (w, vals) in self.vals[..n].chunks(64).enumerate() {
            let mut acc = 0u64;
            let mut chunks = vals.chunks_exact(4);
            let mut b = 0;
            for c in &mut chunks {
                // SAFETY: `c` has four values; unaligned loads are allowed.
                let v = unsafe { _mm256_loadu_pd(c.as_ptr()) };
                // Not equal or unordered: NaN is true, as `!= 0.0` is.
                let m = _mm256_movemask_pd(_mm256_cmp_pd::<_CMP_NEQ_UQ>(v, zero)) as u64;
                acc |= m << b;
                b += 4;
            }
            for &v in chunks.remainder() {
                acc |= ((v != 0.0) as u64) << b;
                b += 1;
            }
            self.bits[w] = acc;
        }
    }

    /// Whether steps index tables by bit extracts (on processors where
    /// that is fast, unless `RELPLAN_TABLE_INDEX=gather` is set) rather
    /// than by reading each parent.
    pub fn bit_index(&self) -> bool {
        self.bit_index
    }

    /// Chooses how steps index tables: `true` asks for bit extracts, which
    /// are used only where the processor has BMI2; returns the choice in
    /// force. Both give the same steps (a test checks it); the default is
    /// the faster one for this processor.
    pub fn set_bit_index(&mut self, on: bool) -> bool {
        #[cfg(target_arch = "x86_64")]
        {
            self.bit_index = on && has_extract();
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            let _ = on;
        }
        self.bit_index
    }

    /// How many kernels (cpfs, reward groups, constraints) run from
    /// tables, and how many there are.
    pub fn tabulated(&self) -> (usize, usize) {
        let tables = self
            .kernels
            .iter()
            .filter(|k| matches!(k, Kernel::Table { .. }))
            .count();
        (tables, self.kernels.len())
    }
}
