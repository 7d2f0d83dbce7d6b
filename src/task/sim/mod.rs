//! The simulator: one step of a grounded task, legal-action and invariant
//! checks, the exact next-state distribution of boolean DBNs, policies and
//! seeded runs.
//!
//! Invariants: the simulator does no I/O; the same task, seed and policy give
//! the same run; a step never walks the AST (it runs the task's compiled
//! code).

pub mod belief;
pub mod policy;
pub mod run;

use crate::ground::{Code, GroundTask, Op, Range};
use rand::{Rng, RngExt};
use rand_distr::Distribution;

/// The random generator of simulations: PCG (MCG 128/64), fast and
/// reproducible across platforms.
pub type SimRng = rand_pcg::Pcg64Mcg;

pub fn rng(seed: u64) -> SimRng {
    rand::SeedableRng::seed_from_u64(seed)
}

#[derive(Clone, Debug, PartialEq)]
pub enum SimError {
    /// A distribution got parameters outside its domain.
    BadParameter {
        distribution: &'static str,
        detail: String,
    },
    /// A constraint does not hold.
    Violation(Violation),
}

impl std::fmt::Display for SimError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SimError::BadParameter {
                distribution,
                detail,
            } => {
                write!(f, "{distribution}: {detail}")
            }
            SimError::Violation(v) => write!(f, "{v}"),
        }
    }
}

impl std::error::Error for SimError {}

/// Which constraint failed.
#[derive(Clone, Debug, PartialEq)]
pub enum Violation {
    /// More actions set than max-nondef-actions allows.
    TooManyActions { set: usize, max: u32 },
    Constraint {
        kind: crate::ground::ConstraintKind,
        text: String,
    },
}

impl std::fmt::Display for Violation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Violation::TooManyActions { set, max } => {
                write!(f, "{set} actions set, but max-nondef-actions is {max}")
            }
            Violation::Constraint { kind, text } => {
                let k = match kind {
                    crate::ground::ConstraintKind::ActionPrecondition => "action precondition",
                    crate::ground::ConstraintKind::StateActionConstraint => {
                        "state-action constraint"
                    }
                    crate::ground::ConstraintKind::StateInvariant => "state invariant",
                };
                write!(f, "{k} violated: {text}")
            }
        }
    }
}

/// Largest number of boolean parents for which a cpf is tabulated
/// (2^16 entries).
pub const MAX_TABLE_BITS: usize = 16;
/// Reward terms are merged into tables of at most this many parents.
const REWARD_GROUP_BITS: usize = 12;
/// Table entries a simulator may hold in all (32 MB of f64).
pub const TABLE_BUDGET: usize = 4 << 20;

/// How one cpf, group of reward terms or constraint is computed. This is
/// the "Precomputing" pass of PROST: code whose parents are all boolean and
/// few, and which samples only at its leaves, becomes a table from its
/// parents' values to its value (or to its probability of being true).
enum Kernel<'t> {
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
struct Seg {
    word: u32,
    shift: u32,
    mask: u64,
}

/// One kernel of a step, flattened so that a table is a few instructions
/// (its index from a mirror of the values, the lookup, maybe a draw, the
/// store) and only other kernels go through the kernel itself.
#[derive(Clone, Copy)]
struct Lookup {
    /// The parents' mask on word `word` (single-word tables).
    mask: u64,
    /// The table's entries (tables; null otherwise).
    table: TablePtr,
    /// The table's parents (tables), for reading them one by one.
    parents: ParentsPtr,
    n_parents: u32,
    /// The table's segments (tables), for tables over several words.
    segs: SegsPtr,
    n_segs: u32,
    word: u32,
    /// The value slot written (interm and next kernels).
    dest: u32,
    /// The kernel, for every other case.
    kernel: u32,
    flags: u8,
}

/// A table whose parents sit in one word of the packed mirror.
const L_SINGLE: u8 = 1;
/// A table (of any parents).
const L_TABLE: u8 = 8;
/// A Bernoulli table: the entry is a probability to draw from.
const L_BERNOULLI: u8 = 2;
/// Some table reads the slot written, so the value is mirrored.
const L_WATCHED: u8 = 4;

/// A pointer to a kernel's table entries, which the simulator owns and
/// never changes after it is built.
#[derive(Clone, Copy)]
struct TablePtr(*const f64);
// SAFETY: the entries are immutable for the simulator's whole life and are
// owned by it (`Simulator::kernels`), so sharing or sending the pointer
// with it is as safe as sharing or sending the boxed slice it points into.
unsafe impl Send for TablePtr {}
unsafe impl Sync for TablePtr {}

/// A pointer to a kernel's parents, owned and kept as [`TablePtr`]'s entries.
#[derive(Clone, Copy)]
struct ParentsPtr(*const u32);
// SAFETY: as for `TablePtr`.
unsafe impl Send for ParentsPtr {}
unsafe impl Sync for ParentsPtr {}

/// A pointer to a kernel's segments, owned and kept as [`TablePtr`]'s entries.
#[derive(Clone, Copy)]
struct SegsPtr(*const Seg);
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
unsafe fn plan_entry(l: &Lookup, bits: &[u64]) -> f64 {
    unsafe {
        let w = *bits.get_unchecked(l.word as usize);
        *l.table
            .0
            .add(std::arch::x86_64::_pext_u64(w, l.mask) as usize)
    }
}

#[cfg(not(target_arch = "x86_64"))]
unsafe fn plan_entry(_: &Lookup, _: &[u64]) -> f64 {
    unreachable!("the bit-extract path is for x86-64 only")
}

/// [`extract_index`], where it exists.
///
/// # Safety
/// As for [`extract_index`].
#[inline(always)]
unsafe fn plan_extract_index(segs: &[Seg], bits: &[u64]) -> usize {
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
fn segments(parents: &[u32]) -> Box<[Seg]> {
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
fn default_bit_index() -> bool {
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
fn fast_bit_extract() -> bool {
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
fn has_extract() -> bool {
    std::arch::is_x86_feature_detected!("bmi2") && std::arch::is_x86_feature_detected!("avx2")
}

/// A table index from the packed mirror, with BMI2's bit extract.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "bmi2")]
#[inline]
unsafe fn extract_index(segs: &[Seg], bits: &[u64]) -> usize {
    let mut idx = 0u64;
    for s in segs {
        // SAFETY: `Simulator::kernel` makes segments only for parents inside
        // the value buffer, whose mirror has a word for every 64 values.
        let w = unsafe { *bits.get_unchecked(s.word as usize) };
        idx |= std::arch::x86_64::_pext_u64(w, s.mask) << s.shift;
    }
    idx as usize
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

#[derive(Clone, Copy, PartialEq, Eq)]
enum Mode {
    Sample,
    /// Bernoulli(p) gives p: the probability of a boolean leaf.
    Probability,
    /// Every distribution gives its most likely value (its mean where the
    /// mode is not a useful point): the determinization of planners'
    /// heuristics.
    MostLikely,
    /// Every discrete draw (Bernoulli, Discrete) takes the value the
    /// enumeration in [`BRANCHES`] chooses, and multiplies the path's
    /// probability; continuous draws make the step unenumerable.
    Enumerate,
}

/// One outcome of a step, from [`Simulator::outcomes`].
#[derive(Clone, Debug, PartialEq)]
pub struct Outcome {
    pub prob: f64,
    pub next: Vec<f64>,
    pub reward: f64,
}

/// The choices of one path of an exact enumeration of a step's outcomes
/// ([`Simulator::outcomes`]): the choices to replay, and those made.
#[derive(Default)]
struct Branches {
    script: Vec<usize>,
    /// (choice, number of alternatives with positive probability).
    taken: Vec<(usize, usize)>,
    prob: f64,
    enumerable: bool,
}

thread_local! {
    /// The enumeration in progress on this thread. Only
    /// [`Simulator::outcomes`] sets it up; the interpreter reads it in
    /// [`Mode::Enumerate`] alone, so sampling never touches it.
    static BRANCHES: std::cell::RefCell<Branches> = std::cell::RefCell::default();
}

/// Chooses among alternatives of the given probabilities (summing to
/// `total`), following the enumeration's script; returns the index.
fn branch(probs: &[f64], total: f64) -> usize {
    BRANCHES.with(|b| {
        let mut b = b.borrow_mut();
        let alts: Vec<usize> = (0..probs.len()).filter(|&i| probs[i] > 0.0).collect();
        if alts.is_empty() {
            return 0;
        }
        let k = b.taken.len();
        let c = b.script.get(k).copied().unwrap_or(0).min(alts.len() - 1);
        b.taken.push((c, alts.len()));
        b.prob *= probs[alts[c]] / total;
        alts[c]
    })
}

/// Starts a path of an enumeration that replays `script`.
fn begin_path(script: Vec<usize>) {
    BRANCHES.with(|b| {
        *b.borrow_mut() = Branches {
            script,
            taken: Vec::new(),
            prob: 1.0,
            enumerable: true,
        }
    });
}

/// Ends the path: the choices it made and its probability.
fn end_path() -> Branches {
    BRANCHES.with(|b| std::mem::take(&mut *b.borrow_mut()))
}

/// The script of the path after one that made the choices `taken`:
/// advance the last choice that has alternatives left and drop the
/// choices after it; `None` when every path has been walked.
fn next_script(mut taken: Vec<(usize, usize)>) -> Option<Vec<usize>> {
    while let Some(&(c, n)) = taken.last() {
        if c + 1 < n {
            break;
        }
        taken.pop();
    }
    taken.last_mut()?.0 += 1;
    Some(taken.into_iter().map(|(c, _)| c).collect())
}

fn unenumerable() {
    BRANCHES.with(|b| b.borrow_mut().enumerable = false);
}

struct Ctx<'a> {
    state: &'a [f64],
    actions: &'a [f64],
    interm: &'a [f64],
    next: &'a [f64],
}

impl<'a> Ctx<'a> {
    fn of(vals: &'a [f64], lay: Layout) -> Ctx<'a> {
        Ctx {
            state: &vals[..lay.actions],
            actions: &vals[lay.actions..lay.interm],
            interm: &vals[lay.interm..lay.next],
            next: &vals[lay.next..],
        }
    }
}

/// A table lookup: the hot path of every step, kept free of `Result`s.
#[inline(always)]
fn table_value<R: Rng + ?Sized>(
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
fn gather_index(parents: &[u32], vals: &[f64]) -> usize {
    parent_index(parents, vals, |v| (v != 0.0) as usize)
}

/// A table index read parent by parent from the byte mirror of the values.
#[inline(always)]
fn byte_index(parents: &[u32], bytes: &[u8]) -> usize {
    parent_index(parents, bytes, |b| b as usize)
}

/// A table index from each parent's truth in `vals`, where bit `j` is
/// `parents[j]`'s.
#[inline(always)]
fn parent_index<T: Copy>(parents: &[u32], vals: &[T], truth: impl Fn(T) -> usize) -> usize {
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
fn table_entry<R: Rng + ?Sized>(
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
fn bernoulli_entry<R: Rng + ?Sized>(v: f64, rng: &mut R, mode: Mode) -> f64 {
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
fn kernel_value<R: Rng + ?Sized>(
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
unsafe fn extract_kernel_value<R: Rng + ?Sized>(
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
fn eval_boxed<R: Rng + ?Sized>(
    ops: &[Op],
    ctx: &Ctx,
    stack: &mut Vec<f64>,
    rng: &mut R,
    mode: Mode,
) -> Result<f64, SimError> {
    eval(ops, ctx, stack, rng, mode)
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

    /// Kernel `k` as a step's plan runs it, writing slot `dest` (reward
    /// groups write none, and pass 0, which no table reads as an interm or
    /// next value, so it is never mirrored).
    fn lookup(&self, k: usize, dest: usize) -> Lookup {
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

    fn boolean_refs(&self, refs: &[Op]) -> bool {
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
    fn kernel(&mut self, codes: &[&'t Code]) -> Kernel<'t> {
        let mut refs: Vec<Op> = Vec::new();
        for c in codes {
            for r in c.refs() {
                if !refs.contains(&r) {
                    refs.push(r);
                }
            }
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
        #[cfg(target_arch = "x86_64")]
        if self.bit_index && self.plain_preconds {
            // SAFETY: `bit_index` is set only where BMI2 and AVX2 were detected.
            return unsafe { self.step_checked_extract(rng) };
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

    fn step_loaded<R: Rng + ?Sized>(&mut self, rng: &mut R, mode: Mode) -> Result<f64, SimError> {
        #[cfg(target_arch = "x86_64")]
        if self.bit_index {
            // SAFETY: `bit_index` is set only where BMI2 and AVX2 were detected.
            return unsafe { self.step_loaded_extract(rng, mode) };
        }
        self.pack_bytes();
        self.plan_body::<false, R>(rng, mode)
    }

    /// Copies the truth of the loaded state and actions into `bytes`.
    #[inline(always)]
    fn pack_bytes(&mut self) {
        let n = self.lay.interm;
        for (b, &v) in self.bytes[..n].iter_mut().zip(&self.vals[..n]) {
            *b = (v != 0.0) as u8;
        }
    }

    /// [`Self::step_loaded`] with tables indexed by bit extracts from the
    /// packed mirror of the loaded state and actions.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "bmi2,avx2")]
    unsafe fn step_loaded_extract<R: Rng + ?Sized>(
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
    unsafe fn step_checked_extract<R: Rng + ?Sized>(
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
    unsafe fn run_plan<R: Rng + ?Sized>(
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
    fn plan_body<const EXTRACT: bool, R: Rng + ?Sized>(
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
    fn plan_value<const EXTRACT: bool, R: Rng + ?Sized>(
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
    fn plan_kernel<const EXTRACT: bool, R: Rng + ?Sized>(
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
    unsafe fn pack_loaded(&mut self) {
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

    /// Checks max-nondef-actions, the action preconditions and the
    /// state-action constraints.
    pub fn check_actions(&mut self, state: &[f64], actions: &[f64]) -> Result<(), Violation> {
        if let Some(max) = self.task.max_nondef_actions {
            let set = actions
                .iter()
                .zip(&self.noop)
                .filter(|(v, d)| *v != *d)
                .count();
            if set > max as usize {
                return Err(Violation::TooManyActions { set, max });
            }
        }
        if self.precond_k.is_empty() {
            return Ok(());
        }
        self.load(state, Some(actions));
        self.check(self.precond_k.clone(), &self.task.preconditions)
    }

    /// Starts a series of legality checks of action sets in one state: the
    /// state and noop are loaded once, then actions are toggled with
    /// [`Self::set_action`] and checked with [`Self::preconditions_hold`]
    /// (which does not count max-nondef-actions: the caller does).
    pub fn begin_action_checks(&mut self, state: &[f64]) {
        self.load(state, None);
    }

    pub fn set_action(&mut self, i: usize, v: f64) {
        self.vals[self.lay.actions + i] = v;
    }

    /// Whether the action preconditions and state-action constraints hold
    /// for the loaded state and actions.
    pub fn preconditions_hold(&mut self) -> bool {
        self.precond_k.clone().all(|k| self.kernel_true(k))
    }

    /// Whether the preconditions hold after action `i` was switched on,
    /// given that they held before it was: only the constraints that read
    /// `i` can have changed, so only those are evaluated (the legal-action
    /// enumerations call this once per candidate).
    pub fn preconditions_hold_with(&mut self, i: usize) -> bool {
        (0..self.precond_readers[i].len()).all(|j| {
            let k = self.precond_readers[i][j];
            self.kernel_true(k)
        })
    }

    /// Whether the task has any action precondition or state-action
    /// constraint (when not, every action set within max-nondef-actions is
    /// legal).
    pub fn has_preconditions(&self) -> bool {
        !self.precond_k.is_empty()
    }

    /// Whether a constraint kernel is true on the loaded values.
    fn kernel_true(&mut self, k: usize) -> bool {
        kernel_value(
            &self.kernels[k],
            &self.vals,
            self.lay,
            &mut self.stack,
            &mut self.check_rng,
            Mode::Sample,
        )
        .unwrap_or(0.0)
            != 0.0
    }

    /// For each action, every precondition kernel (table or code) that
    /// reads it.
    fn precondition_readers(&self) -> Vec<Vec<usize>> {
        let lay = self.lay;
        let mut by = vec![Vec::new(); lay.interm - lay.actions];
        for k in self.precond_k.clone() {
            match &self.kernels[k] {
                Kernel::Table { parents, .. } => {
                    for &p in parents.iter() {
                        let p = p as usize;
                        if (lay.actions..lay.interm).contains(&p) {
                            by[p - lay.actions].push(k);
                        }
                    }
                }
                Kernel::Code(code) => {
                    for r in code.refs() {
                        if let Op::Action(a) = r {
                            by[a as usize].push(k);
                        }
                    }
                }
            }
        }
        for v in &mut by {
            v.sort_unstable();
            v.dedup();
        }
        by
    }

    /// Checks the state invariants.
    pub fn check_invariants(&mut self, state: &[f64]) -> Result<(), Violation> {
        if self.invariant_k.is_empty() {
            return Ok(());
        }
        self.load(state, None);
        self.check(self.invariant_k.clone(), &self.task.invariants)
    }

    /// Constraints are checked before the step (as rddlsim does), so they
    /// see no interm values.
    fn check(
        &mut self,
        ks: std::ops::Range<usize>,
        cs: &[crate::ground::Constraint],
    ) -> Result<(), Violation> {
        for (j, k) in ks.enumerate() {
            if !self.kernel_true(k) {
                let c = &cs[j];
                return Err(Violation::Constraint {
                    kind: c.kind,
                    text: c.text.clone(),
                });
            }
        }
        Ok(())
    }

    /// The exact distribution of the step from `state` under `actions`:
    /// every (next state, reward) with its probability, equal ones merged,
    /// in order of first appearance. Every discrete draw of the step (in
    /// interm fluents, next-state cpfs and the reward, wherever it sits in
    /// an expression) is enumerated, so draws that several fluents share
    /// through an interm fluent stay correlated. `None` when the step draws
    /// from a continuous distribution, or has more than `limit` paths
    /// (choice sequences) before merging.
    pub fn outcomes(
        &mut self,
        state: &[f64],
        actions: &[f64],
        limit: usize,
    ) -> Option<Vec<Outcome>> {
        let mut out: Vec<Outcome> = Vec::new();
        let mut seen: rustc_hash::FxHashMap<(Vec<u64>, u64), usize> = Default::default();
        let mut script: Vec<usize> = Vec::new();
        let mut r = rng(0);
        for _ in 0..limit {
            begin_path(std::mem::take(&mut script));
            self.load(state, Some(actions));
            let reward = self.step_loaded(&mut r, Mode::Enumerate);
            let b = end_path();
            let reward = reward.ok()?;
            if !b.enumerable {
                return None;
            }
            if b.prob > 0.0 {
                let key = (
                    self.next.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
                    reward.to_bits(),
                );
                match seen.get(&key) {
                    Some(&i) => out[i].prob += b.prob,
                    None => {
                        seen.insert(key, out.len());
                        out.push(Outcome {
                            prob: b.prob,
                            next: self.next.clone(),
                            reward,
                        });
                    }
                }
            }
            match next_script(b.taken) {
                None => return Some(out),
                Some(s) => script = s,
            }
        }
        None
    }

    /// The exact probability that each next-state fluent is true, for
    /// boolean tasks whose cpfs sample only at their leaves (an if-then-else
    /// of deterministic conditions ending in Bernoulli, KronDelta or a
    /// deterministic value): the next-state distribution is the product of
    /// these. `None` when the task is not of that form.
    pub fn next_state_probabilities(&mut self, state: &[f64], actions: &[f64]) -> Option<Vec<f64>> {
        if !self.task.is_boolean() || !exact_form(self.task) {
            return None;
        }
        self.load(state, Some(actions));
        let lay = self.lay;
        let mut r = rng(0);
        for (j, k) in self.interm_k.clone().enumerate() {
            let v = kernel_value(
                &self.kernels[k],
                &self.vals,
                lay,
                &mut self.stack,
                &mut r,
                Mode::Sample,
            )
            .ok()?;
            self.vals[lay.interm + j] = v;
        }
        let mut probs = vec![0.0; self.task.state.len()];
        for (i, k) in self.next_k.clone().enumerate() {
            probs[i] = kernel_value(
                &self.kernels[k],
                &self.vals,
                lay,
                &mut self.stack,
                &mut r,
                Mode::Probability,
            )
            .ok()?;
        }
        Some(probs)
    }

    /// PROST's reward locks: when every state reachable from `state`, under
    /// any actions and any outcomes, gives the same reward, returns that
    /// reward (then the value of `state` is that reward times the steps to
    /// go). Sound and incomplete: reachability is over-approximated by
    /// three-valued (Kleene) evaluation of the tables, with every action
    /// unknown except those whose preconditions (as tables) are false all
    /// over the over-approximation; a cpf that is not a table makes its
    /// fluent unknown, and a reward term that is not a table gives `None`.
    /// For boolean tasks.
    pub fn reward_lock(&mut self, state: &[f64]) -> Option<f64> {
        if !self.task.is_boolean() {
            return None;
        }
        // Per slot of the value buffer: bit 0 "may be false", bit 1 "may be true".
        let mut sets = vec![3u8; self.vals.len()];
        for (i, &v) in state.iter().enumerate() {
            sets[i] = if v != 0.0 { 2 } else { 1 };
        }
        // Code kernels among the readers count as "may hold" (three-valued).
        self.reward_lock_from(sets, &self.precond_readers)
    }

    /// Whether switching on action `i` alone (from noop) in `state` changes
    /// nothing: every next-state cpf and reward group that reads it gives
    /// the same value or probability either way. Answers only from tables
    /// and only when the action feeds no interm fluent and no cpf reads
    /// next values (otherwise `false`, never a wrong `true`). The state must
    /// have been loaded with [`Self::begin_action_checks`].
    pub fn action_is_inert(&mut self, i: usize) -> bool {
        if self.effects.is_none() {
            self.effects = Some(self.effects_by_action());
        }
        let Some(Some(ks)) = self.effects.as_ref().map(|e| e[i].clone()) else {
            return false;
        };
        let slot = self.lay.actions + i;
        let mut r = rng(0);
        for k in ks {
            self.vals[slot] = 0.0;
            let off = kernel_value(
                &self.kernels[k],
                &self.vals,
                self.lay,
                &mut self.stack,
                &mut r,
                Mode::Probability,
            );
            self.vals[slot] = 1.0;
            let on = kernel_value(
                &self.kernels[k],
                &self.vals,
                self.lay,
                &mut self.stack,
                &mut r,
                Mode::Probability,
            );
            self.vals[slot] = self.noop[i];
            match (off, on) {
                (Ok(a), Ok(b)) if a == b => {}
                _ => return false,
            }
        }
        true
    }

    /// Per action, the next-state and reward kernels that read it (all
    /// tables), or `None` when its effect cannot be judged from them.
    fn effects_by_action(&self) -> Vec<Option<Vec<usize>>> {
        let lay = self.lay;
        let reads_next = self
            .task
            .next_cpfs
            .iter()
            .any(|c| c.ops.iter().any(|o| matches!(o, Op::Next(_))));
        let mut by: Vec<Option<Vec<usize>>> = vec![Some(Vec::new()); lay.interm - lay.actions];
        for k in self
            .interm_k
            .clone()
            .chain(self.next_k.clone())
            .chain(self.reward_k.clone())
        {
            let is_interm = self.interm_k.contains(&k);
            match &self.kernels[k] {
                Kernel::Table { parents, .. } => {
                    for &p in parents.iter() {
                        let p = p as usize;
                        if (lay.actions..lay.interm).contains(&p) {
                            let e = &mut by[p - lay.actions];
                            if is_interm || reads_next {
                                *e = None;
                            } else if let Some(v) = e {
                                v.push(k);
                            }
                        }
                    }
                }
                Kernel::Code(code) => {
                    for r in code.refs() {
                        if let Op::Action(a) = r {
                            by[a as usize] = None;
                        }
                    }
                }
            }
        }
        by
    }

    fn reward_lock_from(&self, mut sets: Vec<u8>, by_action: &[Vec<usize>]) -> Option<f64> {
        let lay = self.lay;
        loop {
            // An action whose preconditions are false in every state of the
            // over-approximation is never taken.
            for (i, ks) in by_action.iter().enumerate() {
                let a = lay.actions + i;
                if ks.is_empty() || self.noop[i] != 0.0 {
                    sets[a] = 3;
                    continue;
                }
                sets[a] = 2;
                let possible = ks.iter().all(|&k| self.kernel_set(k, &sets) & 2 != 0);
                sets[a] = if possible { 3 } else { 1 };
            }
            let reward = self.reward_over(&sets)?;
            for (j, k) in self.interm_k.clone().enumerate() {
                sets[lay.interm + j] = self.kernel_set(k, &sets);
            }
            for &i in &self.task.next_order {
                let k = self.next_k.start + i as usize;
                sets[lay.next + i as usize] = self.kernel_set(k, &sets);
            }
            let mut changed = false;
            for i in 0..lay.actions {
                let merged = sets[i] | sets[lay.next + i];
                changed |= merged != sets[i];
                sets[i] = merged;
            }
            if !changed {
                return Some(reward);
            }
        }
    }

    /// The boolean values kernel `k` can take when its parents range over
    /// `sets` (as a bit set, see [`Self::reward_lock`]).
    fn kernel_set(&self, k: usize, sets: &[u8]) -> u8 {
        let Kernel::Table {
            parents,
            table,
            bernoulli,
            ..
        } = &self.kernels[k]
        else {
            return 3;
        };
        let mut out = 0u8;
        table_completions(parents, table, sets, &mut |v| {
            out |= if *bernoulli && v > 0.0 && v < 1.0 {
                3
            } else if v != 0.0 {
                2
            } else {
                1
            };
            out != 3
        });
        out
    }

    /// The reward when it is the same for every completion of `sets`.
    fn reward_over(&self, sets: &[u8]) -> Option<f64> {
        let mut total = 0.0;
        for k in self.reward_k.clone() {
            let Kernel::Table { parents, table, .. } = &self.kernels[k] else {
                return None;
            };
            let mut value: Option<f64> = None;
            let mut same = true;
            table_completions(parents, table, sets, &mut |v| {
                match value {
                    None => value = Some(v),
                    Some(w) if (w - v).abs() > 1e-12 => same = false,
                    _ => {}
                }
                same
            });
            if !same {
                return None;
            }
            total += value.unwrap_or(0.0);
        }
        Some(total)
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

/// Calls `visit` with the table entry of every assignment of the parents
/// that `sets` allows, until it returns false.
fn table_completions(
    parents: &[u32],
    table: &[f64],
    sets: &[u8],
    visit: &mut dyn FnMut(f64) -> bool,
) {
    let (mut base, mut free) = (0usize, 0usize);
    for (bit, &p) in parents.iter().enumerate() {
        match sets[p as usize] {
            2 => base |= 1 << bit,
            3 => free |= 1 << bit,
            _ => {}
        }
    }
    // Every submask of `free`, counting down.
    let mut sub = free;
    loop {
        if !visit(table[base | sub]) {
            return;
        }
        if sub == 0 {
            return;
        }
        sub = (sub - 1) & free;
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
fn leaf_random_only(ops: &[Op]) -> bool {
    for (i, op) in ops.iter().enumerate() {
        match op {
            Op::Bernoulli => {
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

#[inline]
fn truth(x: f64) -> bool {
    x != 0.0
}

#[inline]
fn b(x: bool) -> f64 {
    if x {
        1.0
    } else {
        0.0
    }
}

/// A sample of `d`, or `point` (its most likely value, or the mean where
/// the mode is not a useful point) in the determinization.
#[inline]
fn draw<D: Distribution<f64>, R: Rng + ?Sized>(mode: Mode, point: f64, d: &D, rng: &mut R) -> f64 {
    if mode == Mode::Enumerate {
        unenumerable();
        point
    } else if mode == Mode::MostLikely {
        point
    } else {
        d.sample(rng)
    }
}

fn bad(distribution: &'static str, detail: String) -> SimError {
    SimError::BadParameter {
        distribution,
        detail,
    }
}

fn eval<R: Rng + ?Sized>(
    ops: &[Op],
    ctx: &Ctx,
    stack: &mut Vec<f64>,
    rng: &mut R,
    mode: Mode,
) -> Result<f64, SimError> {
    stack.clear();
    let mut pc = 0;
    macro_rules! pop {
        () => {
            stack.pop().unwrap_or(0.0)
        };
    }
    macro_rules! bin {
        ($f:expr) => {{
            let y = pop!();
            let x = pop!();
            stack.push($f(x, y));
        }};
    }
    while pc < ops.len() {
        match ops[pc] {
            Op::Const(c) => stack.push(c),
            Op::State(i) => stack.push(ctx.state[i as usize]),
            Op::Next(i) => stack.push(ctx.next[i as usize]),
            Op::Action(i) => stack.push(ctx.actions[i as usize]),
            Op::Interm(i) => stack.push(ctx.interm[i as usize]),
            Op::Not => {
                let x = pop!();
                stack.push(b(!truth(x)));
            }
            Op::Neg => {
                let x = pop!();
                stack.push(-x);
            }
            Op::Add => bin!(|x: f64, y: f64| x + y),
            Op::Sub => bin!(|x: f64, y: f64| x - y),
            Op::Mul => bin!(|x: f64, y: f64| x * y),
            Op::Div => bin!(|x: f64, y: f64| x / y),
            Op::Eq => bin!(|x: f64, y: f64| b(x == y)),
            Op::Neq => bin!(|x: f64, y: f64| b(x != y)),
            Op::Lt => bin!(|x: f64, y: f64| b(x < y)),
            Op::Le => bin!(|x: f64, y: f64| b(x <= y)),
            Op::Gt => bin!(|x: f64, y: f64| b(x > y)),
            Op::Ge => bin!(|x: f64, y: f64| b(x >= y)),
            Op::And => bin!(|x: f64, y: f64| b(truth(x) && truth(y))),
            Op::Or => bin!(|x: f64, y: f64| b(truth(x) || truth(y))),
            Op::Imply => bin!(|x: f64, y: f64| b(!truth(x) || truth(y))),
            Op::Equiv => bin!(|x: f64, y: f64| b(truth(x) == truth(y))),
            Op::Sum(n) | Op::Prod(n) | Op::Min(n) | Op::Max(n) | Op::All(n) | Op::Any(n) => {
                let base = stack.len().saturating_sub(n as usize);
                let items = &stack[base..];
                let v = match ops[pc] {
                    Op::Sum(_) => items.iter().sum(),
                    Op::Prod(_) => items.iter().product(),
                    Op::Min(_) => items.iter().copied().fold(f64::INFINITY, f64::min),
                    Op::Max(_) => items.iter().copied().fold(f64::NEG_INFINITY, f64::max),
                    Op::All(_) => b(items.iter().all(|x| truth(*x))),
                    _ => b(items.iter().any(|x| truth(*x))),
                };
                stack.truncate(base);
                stack.push(v);
            }
            Op::ArgMin(n) | Op::ArgMax(n) => {
                let max = matches!(ops[pc], Op::ArgMax(_));
                let base = stack.len().saturating_sub(2 * n as usize);
                let pairs: Vec<(f64, f64)> =
                    stack[base..].chunks(2).map(|c| (c[0], c[1])).collect();
                stack.truncate(base);
                stack.push(if pairs.is_empty() {
                    0.0
                } else {
                    crate::ground::arg_pick(max, &pairs)
                });
            }
            Op::JumpIfZero(t) => {
                if !truth(pop!()) {
                    pc = t as usize;
                    continue;
                }
            }
            Op::Jump(t) => {
                pc = t as usize;
                continue;
            }
            Op::Func(f) => {
                if f.arity() == 2 {
                    let y = pop!();
                    let x = pop!();
                    stack.push(f.apply(x, y));
                } else {
                    let x = pop!();
                    stack.push(f.apply(x, 0.0));
                }
            }
            Op::Bernoulli => {
                let p = pop!();
                if mode == Mode::Probability {
                    stack.push(p.clamp(0.0, 1.0));
                } else if mode == Mode::MostLikely {
                    stack.push(b(p >= 0.5));
                } else if mode == Mode::Enumerate {
                    let p = p.clamp(0.0, 1.0);
                    stack.push(if p == 0.0 || p == 1.0 {
                        p
                    } else {
                        b(branch(&[1.0 - p, p], 1.0) == 1)
                    });
                } else {
                    if !(0.0..=1.0).contains(&p) {
                        return Err(bad(
                            "Bernoulli",
                            format!("probability {p} is outside [0, 1]"),
                        ));
                    }
                    stack.push(b(rng.random::<f64>() < p));
                }
            }
            Op::Normal => {
                let var = pop!();
                let mean = pop!();
                if !(var >= 0.0) {
                    return Err(bad("Normal", format!("variance {var} is negative")));
                }
                let d = rand_distr::Normal::new(mean, var.sqrt())
                    .map_err(|e| bad("Normal", e.to_string()))?;
                stack.push(draw(mode, mean, &d, rng));
            }
            Op::Uniform => {
                let hi = pop!();
                let lo = pop!();
                if !(lo <= hi) {
                    return Err(bad(
                        "Uniform",
                        format!("lower bound {lo} is above upper bound {hi}"),
                    ));
                }
                if lo != hi && mode == Mode::Enumerate {
                    unenumerable();
                }
                stack.push(if lo == hi {
                    lo
                } else if mode == Mode::MostLikely {
                    (lo + hi) / 2.0
                } else {
                    lo + (hi - lo) * rng.random::<f64>()
                });
            }
            Op::Exponential => {
                let mean = pop!();
                let d = rand_distr::Exp::new(1.0 / mean)
                    .map_err(|e| bad("Exponential", e.to_string()))?;
                stack.push(draw(mode, mean, &d, rng));
            }
            Op::Poisson => {
                let l = pop!();
                if l == 0.0 {
                    stack.push(0.0);
                } else {
                    let d =
                        rand_distr::Poisson::new(l).map_err(|e| bad("Poisson", e.to_string()))?;
                    stack.push(draw(mode, l.floor(), &d, rng));
                }
            }
            Op::Gamma => {
                let scale = pop!();
                let shape = pop!();
                let d = rand_distr::Gamma::new(shape, scale)
                    .map_err(|e| bad("Gamma", e.to_string()))?;
                stack.push(draw(mode, shape * scale, &d, rng));
            }
            Op::Weibull => {
                let scale = pop!();
                let shape = pop!();
                let d = rand_distr::Weibull::new(scale, shape)
                    .map_err(|e| bad("Weibull", e.to_string()))?;
                stack.push(draw(
                    mode,
                    // The median.
                    scale * std::f64::consts::LN_2.powf(1.0 / shape),
                    &d,
                    rng,
                ));
            }
            Op::Binomial => {
                let p = pop!();
                let n = pop!();
                if !(n >= 0.0) {
                    return Err(bad("Binomial", format!("{n} trials")));
                }
                let d = rand_distr::Binomial::new(n as u64, p)
                    .map_err(|e| bad("Binomial", e.to_string()))?;
                if mode == Mode::Enumerate {
                    unenumerable();
                }
                stack.push(if mode != Mode::Sample {
                    ((n.floor() + 1.0) * p).floor().min(n.floor())
                } else {
                    d.sample(rng) as f64
                });
            }
            Op::Geometric => {
                let p = pop!();
                let d =
                    rand_distr::Geometric::new(p).map_err(|e| bad("Geometric", e.to_string()))?;
                if mode == Mode::Enumerate {
                    unenumerable();
                }
                stack.push(if mode != Mode::Sample {
                    1.0
                } else {
                    d.sample(rng) as f64 + 1.0
                });
            }
            Op::Beta => {
                let beta = pop!();
                let alpha = pop!();
                let d =
                    rand_distr::Beta::new(alpha, beta).map_err(|e| bad("Beta", e.to_string()))?;
                stack.push(draw(mode, alpha / (alpha + beta), &d, rng));
            }
            Op::Discrete(n, normalise) => {
                let base = stack.len().saturating_sub(2 * n as usize);
                let total: f64 = stack[base..].chunks(2).map(|c| c[1]).sum();
                if stack[base..].chunks(2).any(|c| !(c[1] >= 0.0)) {
                    return Err(bad("Discrete", "a negative probability".into()));
                }
                if !normalise && (total - 1.0).abs() > 1e-6 {
                    return Err(bad(
                        "Discrete",
                        format!("probabilities add up to {total}, not 1"),
                    ));
                }
                if mode == Mode::Enumerate {
                    let probs: Vec<f64> = stack[base..].chunks(2).map(|c| c[1]).collect();
                    let k = branch(&probs, total);
                    let pick = stack[base + 2 * k];
                    stack.truncate(base);
                    stack.push(pick);
                    pc += 1;
                    continue;
                }
                if mode == Mode::MostLikely {
                    let mut best = (0.0, f64::NEG_INFINITY);
                    for c in stack[base..].chunks(2) {
                        if c[1] > best.1 {
                            best = (c[0], c[1]);
                        }
                    }
                    stack.truncate(base);
                    stack.push(best.0);
                    pc += 1;
                    continue;
                }
                let mut u = rng.random::<f64>() * total;
                let mut pick = stack
                    .get(stack.len().saturating_sub(2))
                    .copied()
                    .unwrap_or(0.0);
                for c in stack[base..].chunks(2) {
                    if u < c[1] {
                        pick = c[0];
                        break;
                    }
                    u -= c[1];
                }
                stack.truncate(base);
                stack.push(pick);
            }
        }
        pc += 1;
    }
    Ok(stack.pop().unwrap_or(0.0))
}
