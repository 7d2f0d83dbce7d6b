//! Operator selection (thesis Alg. 8 and 9, algorithms.md §5), on the
//! ground experiences.
//!
//! The score of a set O of operators is
//! `s(O) = (1/|E|) Σ_e log P(e | O) − α Σ_o size(o) / Conf(E, ε)`, with
//! `Conf(E, ε) = 1 − exp(−2ε²|E|)` over all the experiences (the thesis
//! leaves open whether |E| counts all of them or those an operator covers;
//! per operator, the term buries every rarely seen action). It
//! decomposes over heads (a predicate and the value it changes to), so
//! each head is selected on its own. An instance is a ground fluent that
//! could change to the head's value in one experience. Its likelihood:
//! - covered by one operator (or by several that agree on p): p if it
//!   changed, 1 − p if not;
//! - covered by operators that disagree (a conflict): `p_min`;
//! - covered by none: 1 if it did not change, `p_min` if it did (the
//!   heuristic s_h gives a change some candidate covers 1 − δ instead).
//!
//! Alg. 8 is a best-first search over unions of sets, bounded to the κ best
//! by s_h; Alg. 9 runs it on the leaves of the subsumption tree and on the
//! chosen leaves with their parents, pruning leaves until nothing changes.
//! Both stop at the deadline with the best set so far.

use crate::index::{GExp, Ground, Obj};
use crate::lfit::Params;
use crate::operators::{Act, Operator};
use rustc_hash::FxHashSet;
use std::time::Instant;

pub struct Selection {
    pub operators: Vec<Operator>,
    pub score: f64,
    pub timed_out: bool,
}

struct Inst {
    exp: u32,
    args: Vec<Obj>,
}

/// Does `o` apply to the ground fluent `args` of its head in experience
/// `e`? Variables bind distinct objects.
pub fn covers(g: &Ground, o: &Operator, e: &GExp, args: &[Obj]) -> bool {
    const FREE: Obj = Obj::MAX;
    let nv = o.var_types.len();
    let mut bind: Vec<Obj> = vec![FREE; nv];
    for (&v, &a) in o.head.1.iter().zip(args) {
        if bind[v as usize] != FREE && bind[v as usize] != a {
            return false;
        }
        bind[v as usize] = a;
    }
    match &o.action {
        Act::Any => {}
        Act::Noop => {
            if e.action.is_some() {
                return false;
            }
        }
        Act::Do(s, vars) => {
            let Some((es, eargs)) = &e.action else {
                return false;
            };
            if es != s {
                return false;
            }
            for (&v, &a) in vars.iter().zip(eargs) {
                if bind[v as usize] != FREE && bind[v as usize] != a {
                    return false;
                }
                bind[v as usize] = a;
            }
        }
    }
    // Distinct objects.
    for i in 0..nv {
        for j in i + 1..nv {
            if bind[i] != FREE && bind[i] == bind[j] {
                return false;
            }
        }
    }
    let free: Vec<usize> = (0..nv).filter(|&v| bind[v] == FREE).collect();
    // The literals whose variables are all bound hold.
    let check = |bind: &[Obj]| -> bool {
        o.body.iter().all(|(positive, p, vars)| {
            if vars.iter().any(|&v| bind[v as usize] == FREE) {
                return true;
            }
            let mut args = [0 as Obj; 8];
            for (slot, &v) in args.iter_mut().zip(vars) {
                *slot = bind[v as usize];
            }
            g.holds(&e.state, *p, &args[..vars.len()]) == *positive
        })
    };
    if !check(&bind) {
        return false;
    }
    fn go(
        g: &Ground,
        o: &Operator,
        free: &[usize],
        d: usize,
        bind: &mut Vec<Obj>,
        check: &dyn Fn(&[Obj]) -> bool,
    ) -> bool {
        if d == free.len() {
            return true;
        }
        let v = free[d];
        for obj in 0..g.objects.len() as Obj {
            if g.obj_type[obj as usize] != o.var_types[v] || bind.contains(&obj) {
                continue;
            }
            bind[v] = obj;
            if check(bind) && go(g, o, free, d + 1, bind, check) {
                bind[v] = Obj::MAX;
                return true;
            }
            bind[v] = Obj::MAX;
        }
        false
    }
    go(g, o, &free, 0, &mut bind, &check)
}

/// One head's instances and candidates, with everything the score needs.
struct Group {
    words: usize,
    /// The changes among the instances; every instance here is covered by
    /// some candidate.
    changed: Vec<u64>,
    /// Changes no candidate covers (a constant of the score).
    hopeless: f64,
    covers: Vec<Vec<u64>>,
    p: Vec<f64>,
    /// ln p and ln(1 − p), floored at p_min.
    lp: Vec<f64>,
    lq: Vec<f64>,
    pen: Vec<f64>,
    scratch: std::cell::RefCell<(Vec<u64>, Vec<u64>)>,
    n_exps: f64,
    ln_pmin: f64,
    ln_heur: f64,
    alpha: f64,
}

fn popcnt(v: impl Iterator<Item = u64>) -> f64 {
    v.map(|x| x.count_ones() as f64).sum()
}

impl Group {
    /// The score s and the heuristic s_h of a set.
    fn scores(&self, set: &[usize]) -> (f64, f64) {
        let w = self.words;
        let mut scratch = self.scratch.borrow_mut();
        let (once, multi) = &mut *scratch;
        once.clear();
        once.resize(w, 0);
        multi.clear();
        multi.resize(w, 0);
        for &o in set {
            for (i, &c) in self.covers[o].iter().enumerate() {
                multi[i] |= once[i] & c;
                once[i] |= c;
            }
        }
        let mut ll = 0.0;
        for &o in set {
            let c = &self.covers[o];
            let (mut n, mut k) = (0u32, 0u32);
            for i in 0..w {
                let sole = c[i] & once[i] & !multi[i];
                n += sole.count_ones();
                k += (sole & self.changed[i]).count_ones();
            }
            ll += k as f64 * self.lp[o] + (n - k) as f64 * self.lq[o];
        }
        for (i, &m) in multi.iter().enumerate() {
            let mut m = m;
            while m != 0 {
                let b = m.trailing_zeros() as usize;
                m &= m - 1;
                let mut first: Option<usize> = None;
                let mut agree = true;
                for &o in set {
                    if self.covers[o][i] >> b & 1 == 1 {
                        match first {
                            None => first = Some(o),
                            Some(f) => agree &= (self.p[o] - self.p[f]).abs() < 1e-9,
                        }
                    }
                }
                let f = first.unwrap_or(0);
                let ch = self.changed[i] >> b & 1 == 1;
                ll += if !agree {
                    self.ln_pmin
                } else if ch {
                    self.lp[f]
                } else {
                    self.lq[f]
                };
            }
        }
        let unc = popcnt((0..w).map(|i| self.changed[i] & !once[i]));
        ll += self.hopeless * self.ln_pmin;
        let pen: f64 = set.iter().map(|&o| self.pen[o]).sum();
        let base = ll / self.n_exps - self.alpha * pen;
        (
            base + unc * self.ln_pmin / self.n_exps,
            base + unc * self.ln_heur / self.n_exps,
        )
    }

    fn score(&self, set: &[usize], heuristic: bool) -> f64 {
        let (s, h) = self.scores(set);
        if heuristic {
            h
        } else {
            s
        }
    }
}

/// Alg. 8 over the candidates `cands` (indices into the group): the best
/// set found, its score, and whether the deadline stopped it.
fn alg8(
    grp: &Group,
    cands: &[usize],
    kappa: usize,
    max_rounds: usize,
    deadline: Option<Instant>,
) -> (Vec<usize>, f64, bool) {
    struct Entry {
        set: Vec<usize>,
        sh: f64,
    }
    let mut best: (Vec<usize>, f64) = (Vec::new(), grp.score(&[], false));
    let mut seen: FxHashSet<Vec<usize>> = FxHashSet::default();
    let mut gamma: Vec<Entry> = Vec::new();
    for &c in cands {
        let set = vec![c];
        if !seen.insert(set.clone()) {
            continue;
        }
        let (s, sh) = grp.scores(&set);
        if s > best.1 {
            best = (set.clone(), s);
        }
        gamma.push(Entry { sh, set });
    }
    // A greedy incumbent (add the operator that raises the score most,
    // while one does): Alg. 8 then only expands sets whose heuristic beats
    // it, and never returns less.
    let mut greedy: Vec<usize> = Vec::new();
    let mut greedy_s = grp.score(&[], false);
    loop {
        let mut step: Option<(usize, f64)> = None;
        for &c in cands {
            if greedy.contains(&c) {
                continue;
            }
            let mut t = greedy.clone();
            t.push(c);
            t.sort_unstable();
            let s = grp.score(&t, false);
            if s > greedy_s + 1e-12 && step.is_none_or(|(_, b)| s > b) {
                step = Some((c, s));
            }
        }
        let Some((c, s)) = step else {
            break;
        };
        greedy.push(c);
        greedy.sort_unstable();
        greedy_s = s;
    }
    if greedy_s > best.1 {
        best = (greedy.clone(), greedy_s);
    }
    seen.insert(greedy);
    gamma.retain(|e| e.sh > best.1);
    let mut timed_out = false;
    let mut rounds = 0usize;
    loop {
        if deadline.is_some_and(|d| Instant::now() > d) {
            timed_out = true;
            break;
        }
        rounds += 1;
        if rounds > max_rounds {
            break;
        }
        let Some((ix, top)) = gamma
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.sh.total_cmp(&b.1.sh).then(b.0.cmp(&a.0)))
            .map(|(i, e)| (i, e.sh))
        else {
            break;
        };
        if top <= best.1 + 1e-12 {
            break;
        }
        let o = gamma.swap_remove(ix);
        let mut fresh: Vec<Entry> = Vec::new();
        for other in &gamma {
            let mut n: Vec<usize> = o.set.iter().chain(&other.set).copied().collect();
            n.sort_unstable();
            n.dedup();
            if !seen.insert(n.clone()) {
                continue;
            }
            let (s, sh) = grp.scores(&n);
            if s > best.1 {
                best = (n.clone(), s);
            }
            if sh > best.1 {
                fresh.push(Entry { set: n, sh });
            }
        }
        gamma.extend(fresh);
        let bar = best.1;
        gamma.retain(|e| e.sh > bar);
        if gamma.len() > kappa {
            gamma.sort_by(|a, b| b.sh.total_cmp(&a.sh).then_with(|| a.set.cmp(&b.set)));
            gamma.truncate(kappa);
        }
    }
    (best.0, best.1, timed_out)
}

/// o_j is more specific than o_i: the same head, o_i's action condition is
/// "any" or the same, and o_i's body literals are among o_j's.
fn more_specific(ops: &[Operator], i: usize, j: usize) -> bool {
    let (a, b) = (&ops[i], &ops[j]);
    i != j
        && (a.action == Act::Any || a.action == b.action)
        && a.body.iter().all(|l| b.body.contains(l))
        && a.size() < b.size()
}

/// Alg. 9 over the group's candidates (`ops`, all of one head).
fn alg9(
    grp: &Group,
    ops: &[Operator],
    kappa: usize,
    max_rounds: usize,
    deadline: Option<Instant>,
) -> (Vec<usize>, bool) {
    let n = ops.len();
    let mut alive = vec![true; n];
    // The tree's edges (algorithms.md §5): i → j when j's body (with its
    // action) extends i's by exactly one literal.
    let mut edges: Vec<Vec<usize>> = vec![Vec::new(); n];
    for (i, e) in edges.iter_mut().enumerate() {
        for j in 0..n {
            if ops[j].size() == ops[i].size() + 1 && more_specific(ops, i, j) {
                e.push(j);
            }
        }
    }
    let children = |alive: &[bool]| -> Vec<Vec<usize>> {
        (0..n)
            .map(|i| {
                if alive[i] {
                    edges[i].iter().copied().filter(|&j| alive[j]).collect()
                } else {
                    Vec::new()
                }
            })
            .collect()
    };
    let mut timed_out = false;
    for _round in 0..64 {
        let ch = children(&alive);
        let leaves: Vec<usize> = (0..n).filter(|&i| alive[i] && ch[i].is_empty()).collect();
        let (l_star, _, t1) = alg8(grp, &leaves, kappa, max_rounds, deadline);
        let mut changed = false;
        for &l in &leaves {
            if !l_star.contains(&l) {
                alive[l] = false;
                changed = true;
            }
        }
        let ch = children(&alive);
        let mut p: Vec<usize> = l_star.clone();
        for i in (0..n).filter(|&i| alive[i]) {
            if ch[i].iter().any(|c| l_star.contains(c)) && !p.contains(&i) {
                p.push(i);
            }
        }
        p.sort_unstable();
        let (p_star, _, t2) = alg8(grp, &p, kappa, max_rounds, deadline);
        // "The leaves" here are L*: a chosen leaf whose parent serves
        // better goes. (Leaves that the first pruning uncovered wait for
        // the next round, where they are considered.)
        for &l in &l_star {
            if !p_star.contains(&l) {
                alive[l] = false;
                changed = true;
            }
        }
        if t1 || t2 {
            timed_out = true;
            break;
        }
        if !changed {
            break;
        }
    }
    let ch = children(&alive);
    let leaves: Vec<usize> = (0..n).filter(|&i| alive[i] && ch[i].is_empty()).collect();
    // The leaves are the answer; a leaf set that a final Alg. 8 can
    // improve on (conflicts among leaves) is narrowed by it.
    let (best, _, t) = alg8(grp, &leaves, kappa, max_rounds, deadline);
    (best, timed_out || t)
}

/// Selection over every head.
pub fn select_all(
    g: &Ground,
    cands: Vec<Operator>,
    params: &Params,
    deadline: Option<Instant>,
    progress: &mut dyn FnMut(usize, usize),
) -> Selection {
    let mut heads: Vec<(u16, bool)> = cands.iter().map(|o| (o.head.0, o.value)).collect();
    heads.sort_unstable();
    heads.dedup();
    let mut out: Vec<Operator> = Vec::new();
    let mut total = 0.0;
    let mut timed_out = false;
    let n_exps = g.exps.len().max(1) as f64;
    for (hi, &(pred, value)) in heads.iter().enumerate() {
        progress(hi, heads.len());
        // Instances: every grounding of the head that could change.
        let types = &g.param_types[pred as usize];
        let pools: Vec<Vec<Obj>> = types.iter().map(|t| g.objects_of(t)).collect();
        let mut tuples: Vec<Vec<Obj>> = vec![Vec::new()];
        for pool in &pools {
            tuples = tuples
                .into_iter()
                .flat_map(|t| {
                    pool.iter().map(move |&o| {
                        let mut t = t.clone();
                        t.push(o);
                        t
                    })
                })
                .collect();
        }
        let mut insts: Vec<Inst> = Vec::new();
        let mut changed_flags: Vec<bool> = Vec::new();
        for (ei, e) in g.exps.iter().enumerate() {
            for t in &tuples {
                if g.holds(&e.state, pred, t) == value {
                    continue;
                }
                let next = g.holds(&e.next, pred, t);
                insts.push(Inst {
                    exp: ei as u32,
                    args: t.clone(),
                });
                changed_flags.push(next == value);
            }
        }
        // Each candidate's instances, then the bitsets over the instances
        // some candidate covers (the others score the same in every set:
        // an uncovered change is `p_min`, anything else 1).
        let mut ops: Vec<Operator> = Vec::new();
        let mut lists: Vec<Vec<u32>> = Vec::new();
        for o in cands
            .iter()
            .filter(|o| o.head.0 == pred && o.value == value)
        {
            let mut list = Vec::new();
            let mut k = 0usize;
            for (i, inst) in insts.iter().enumerate() {
                if covers(g, o, &g.exps[inst.exp as usize], &inst.args) {
                    list.push(i as u32);
                    k += changed_flags[i] as usize;
                }
            }
            if k == 0 {
                continue;
            }
            let mut o = o.clone();
            o.probability = k as f64 / list.len() as f64;
            o.covered = list.len();
            ops.push(o);
            lists.push(list);
        }
        let mut slot: Vec<u32> = vec![u32::MAX; insts.len()];
        let mut n_slots = 0u32;
        for list in &lists {
            for &i in list {
                if slot[i as usize] == u32::MAX {
                    slot[i as usize] = n_slots;
                    n_slots += 1;
                }
            }
        }
        let words = (n_slots as usize).div_ceil(64).max(1);
        let mut changed = vec![0u64; words];
        let mut hopeless = 0.0;
        for (i, &c) in changed_flags.iter().enumerate() {
            if c {
                match slot[i] {
                    u32::MAX => hopeless += 1.0,
                    j => changed[j as usize / 64] |= 1 << (j % 64),
                }
            }
        }
        let cover_sets: Vec<Vec<u64>> = lists
            .iter()
            .map(|list| {
                let mut c = vec![0u64; words];
                for &i in list {
                    let j = slot[i as usize] as usize;
                    c[j / 64] |= 1 << (j % 64);
                }
                c
            })
            .collect();
        // Conf(E, ε) over all the experiences: the fewer there are, the
        // more a literal costs.
        let conf = 1.0 - (-2.0 * params.epsilon * params.epsilon * n_exps).exp();
        let grp = Group {
            words,
            p: ops.iter().map(|o| o.probability).collect(),
            lp: ops
                .iter()
                .map(|o| o.probability.max(params.p_min).ln())
                .collect(),
            lq: ops
                .iter()
                .map(|o| (1.0 - o.probability).max(params.p_min).ln())
                .collect(),
            scratch: Default::default(),
            pen: ops
                .iter()
                .map(|o| o.size() as f64 / conf.max(1e-9))
                .collect(),
            changed,
            hopeless,
            covers: cover_sets,
            n_exps,
            ln_pmin: params.p_min.ln(),
            ln_heur: (1.0 - params.delta).max(1e-300).ln(),
            alpha: params.alpha,
        };
        let all: Vec<usize> = (0..ops.len()).collect();
        tracing::debug!(
            "lfit: head {}={value}: {} instances, {} changes, {} candidates",
            g.preds[pred as usize],
            insts.len(),
            popcnt(grp.changed.iter().copied()),
            ops.len()
        );
        for (i, o) in ops.iter().enumerate() {
            tracing::trace!(
                "  [{i}] s {:.4} s_h {:.4} {}",
                grp.score(&[i], false),
                grp.score(&[i], true),
                o.display()
            );
        }
        let (chosen, t) = if params.tree {
            alg9(&grp, &ops, params.kappa, params.max_rounds, deadline)
        } else {
            let (b, _, t) = alg8(&grp, &all, params.kappa, params.max_rounds, deadline);
            (b, t)
        };
        timed_out |= t;
        total += grp.score(&chosen, false);
        for i in chosen {
            out.push(ops[i].clone());
        }
    }
    progress(heads.len(), heads.len());
    Selection {
        operators: out,
        score: total,
        timed_out,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    fn group(rng: &mut rand::rngs::StdRng, n_ops: usize, delta: f64) -> Group {
        let n_inst = 60usize;
        let mut changed = 0u64;
        for i in 0..n_inst {
            if rng.random_range(0..3u64) == 0 {
                changed |= 1 << i;
            }
        }
        let mut covers = Vec::new();
        let mut p = Vec::new();
        for _ in 0..n_ops {
            let mut c = 0u64;
            for i in 0..n_inst {
                if rng.random_range(0..3u64) == 0 {
                    c |= 1 << i;
                }
            }
            let n = c.count_ones().max(1) as f64;
            p.push((c & changed).count_ones() as f64 / n);
            covers.push(vec![c]);
        }
        // As in `select_all`: the changes no candidate covers are counted
        // apart, and the instances are those some candidate covers.
        let covered = covers.iter().fold(0, |a, c| a | c[0]);
        let hopeless = (changed & !covered).count_ones() as f64;
        let changed = changed & covered;
        let p_min: f64 = 1e-10;
        Group {
            words: 1,
            changed: vec![changed],
            hopeless,
            covers,
            lp: p.iter().map(|&x: &f64| x.max(p_min).ln()).collect(),
            lq: p.iter().map(|&x: &f64| (1.0 - x).max(p_min).ln()).collect(),
            p,
            pen: (0..n_ops)
                .map(|_| rng.random_range(1..5u64) as f64)
                .collect(),
            scratch: Default::default(),
            n_exps: 20.0,
            ln_pmin: p_min.ln(),
            ln_heur: (1.0 - delta).ln(),
            alpha: 0.05,
        }
    }

    /// With δ = 0 the heuristic bounds every superset's score, so Alg. 8
    /// must find the best of all subsets (checked by enumerating them).
    #[test]
    fn alg8_with_an_admissible_heuristic_finds_the_best_subset() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(7);
        for _ in 0..40 {
            let n_ops = 7;
            let grp = group(&mut rng, n_ops, 0.0);
            let mut best = f64::NEG_INFINITY;
            for mask in 0u32..(1 << n_ops) {
                let set: Vec<usize> = (0..n_ops).filter(|&i| mask >> i & 1 == 1).collect();
                best = best.max(grp.score(&set, false));
            }
            let all: Vec<usize> = (0..n_ops).collect();
            let (set, s, timed_out) = alg8(&grp, &all, 10_000, 100_000, None);
            assert!(!timed_out);
            assert!((s - best).abs() < 1e-9, "alg8 {s} ({set:?}) vs best {best}");
            assert!((grp.score(&set, false) - s).abs() < 1e-12);
        }
    }

    /// The heuristic is an upper bound of the score of every superset.
    #[test]
    fn the_heuristic_bounds_supersets() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(8);
        for _ in 0..20 {
            let grp = group(&mut rng, 6, 0.0);
            for mask in 0u32..64 {
                let set: Vec<usize> = (0..6).filter(|&i| mask >> i & 1 == 1).collect();
                let h = grp.score(&set, true);
                for sup in 0u32..64 {
                    if sup & mask == mask {
                        let s2: Vec<usize> = (0..6).filter(|&i| sup >> i & 1 == 1).collect();
                        assert!(grp.score(&s2, false) <= h + 1e-9);
                    }
                }
            }
        }
    }
}
