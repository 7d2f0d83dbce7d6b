//! The thesis learner (chapter 5): planning operators with action effects
//! and exogenous effects, from LFIT candidates and operator selection.
//!
//! The pipeline (`../shared/design/algorithms.md` §4–5, thesis §5.2):
//! 1. normalisation: at most `n_max` copies of one (s, a) are kept;
//! 2. grounded → relational: for every ordered choice of ω − m objects
//!    besides the m objects of the action, the action's objects and then the
//!    chosen ones become the variables 0, 1, …; literals that still name
//!    other objects are dropped;
//! 3. relational → propositional: every relational atom over the variables
//!    is one boolean feature, and the action (with the pattern of its
//!    variables, or `noop`) one multi-valued feature;
//! 4. LFIT: per target (a feature and the value it may change to), the
//!    minimal bodies in GULA's manner (see [`candidates`]);
//! 5. back to planning operators: `head : p ← body (, action)`, a body with
//!    no action being an exogenous effect; variables renamed canonically,
//!    duplicates merged; p is the frequency of the change over the ground
//!    instances the operator covers;
//! 6. operator selection per head (`super::select`).
//!
//! Invariants: the learner is deterministic for given experiences and
//! parameters (every map it iterates is ordered or indexed); it reads only
//! the experiences and the skeleton's declarations (never the skeleton's
//! cpfs).

use crate::experience::Experience;
use crate::index::{propositional, Body, Ground, Propositional};
use crate::operators::Operator;
use crate::skeleton::Skeleton;
use crate::LearnError;
use rustc_hash::{FxHashMap, FxHashSet};
use std::collections::VecDeque;
use std::time::Instant;

/// The learner's parameters (defaults: the thesis's Tireworld row of
/// algorithms.md §8, but ω = 3 so that Crossing and Elevators fit, and α
/// on our scale: 0.005 learns all three thesis domains, where the
/// thesis's 0.015–0.025 leaves the rarer changes of Elevators unexplained).
#[derive(Clone, Debug, serde::Serialize)]
pub struct Params {
    /// Complexity penalty per literal (α).
    pub alpha: f64,
    /// The confidence term's ε: Conf(n) = 1 − exp(−2ε²n).
    pub epsilon: f64,
    /// At most this many variables per operator (ω).
    pub omega: usize,
    /// The heuristic's likelihood for an uncovered change is 1 − δ.
    pub delta: f64,
    /// Operator selection keeps the κ most promising sets.
    pub kappa: usize,
    /// The likelihood of a change no operator explains, or that two
    /// operators with different probabilities claim.
    pub p_min: f64,
    /// Use the subsumption tree (Alg. 9) rather than one selection over
    /// every candidate (Alg. 8 alone).
    pub tree: bool,
    /// Copies of one (s, a) kept by the normalisation.
    pub n_max: usize,
    /// A one-literal split of a rule's instances refutes the rule when its
    /// likelihood-ratio statistic G² exceeds this (χ²₁; 10.83 is p = 0.001).
    pub significance: f64,
    /// At most this many body literals (the action counts as one).
    pub max_body: usize,
    /// At most this many rules examined per target.
    pub max_nodes: usize,
    /// At most this many sets expanded by one run of Alg. 8.
    pub max_rounds: usize,
    /// Stop the selection (anytime) when this much time has passed; in
    /// JSON, seconds.
    #[serde(serialize_with = "relplan_plan::thts::config::seconds")]
    pub time_limit: Option<std::time::Duration>,
}

impl Default for Params {
    fn default() -> Self {
        Params {
            alpha: 0.005,
            epsilon: 0.1,
            omega: 3,
            delta: 0.05,
            kappa: 500,
            p_min: 1e-10,
            tree: true,
            n_max: 10,
            significance: 10.83,
            max_body: 6,
            max_nodes: 4000,
            max_rounds: 500,
            time_limit: None,
        }
    }
}

/// What the learner returns.
#[derive(Clone, Debug)]
pub struct Learned {
    pub operators: Vec<Operator>,
    /// The candidates LFIT produced (after merging duplicates).
    pub candidates: usize,
    /// The selected operators' score (summed over heads).
    pub score: f64,
    /// Whether the time limit cut the selection short.
    pub timed_out: bool,
}

/// The likelihood-ratio statistic of splitting (n, k) into (n1, k1) and
/// the rest: 2 Σ [k ln(p̂_side / p̂) + (n − k) ln((1 − p̂_side) / (1 − p̂))].
pub fn g_squared(n: f64, k: f64, n1: f64, k1: f64) -> f64 {
    let xlogy = |x: f64, y: f64| if x <= 0.0 { 0.0 } else { x * y.ln() };
    let ll = |n: f64, k: f64| {
        if n <= 0.0 {
            return 0.0;
        }
        let p = k / n;
        xlogy(k, p) + xlogy(n - k, 1.0 - p)
    };
    (2.0 * (ll(n1, k1) + ll(n - n1, k - k1) - ll(n, k))).max(0.0)
}

/// Step 4 for one target: the feature `head` changing to `value`.
///
/// GULA starts from the most general rule and replaces every rule that
/// matches a negative example by its least specialisations, keeping only
/// rules no kept rule subsumes; what remains are the minimal rules. With
/// several outcomes per state (and one sample of most states), "matches a
/// negative" becomes: a one-literal split of the rule's instances changes
/// the frequency of the change significantly (G² above
/// `params.significance`); the rule is specialised on the literals whose
/// split is significant. Unlike GULA, this misses interactions that no
/// single literal shows (a change that needs two literals together, each
/// alone uninformative); [`gula`] runs beside it for those. The rules that
/// were refuted on the way (and saw the change) are returned too, marked
/// impure, when `params.tree` is set: they are the more general operators
/// the subsumption tree may prefer. Rules are
/// examined breadth-first, so each kept one is minimal; rules that never
/// see the change are dropped.
pub fn candidates(
    data: &Propositional,
    head: usize,
    value: bool,
    params: &Params,
    deadline: Option<Instant>,
) -> Vec<(Body, u32, u32, bool)> {
    // Instances: rows where the head differs from `value`, merged over
    // next states into (state, action) → (n, k).
    let hb = 1u128 << head;
    let mut inst: FxHashMap<(u128, u16), (u32, u32)> = FxHashMap::default();
    for &(s, n, a, c) in &data.rows {
        if (s & hb != 0) == value {
            continue;
        }
        let e = inst.entry((s, a)).or_insert((0, 0));
        e.0 += c;
        if (n & hb != 0) == value {
            e.1 += c;
        }
    }
    let mut inst: Vec<(u128, u16, u32, u32)> = inst
        .into_iter()
        .map(|((s, a), (n, k))| (s, a, n, k))
        .collect();
    inst.sort_unstable();
    let nf = data.features.len().min(128);
    let na = data.actions.len();
    let mut kept: Vec<(Body, u32, u32)> = Vec::new();
    let mut general: Vec<(Body, u32, u32)> = Vec::new();
    let mut seen: FxHashSet<Body> = FxHashSet::default();
    let mut queue: VecDeque<Body> = VecDeque::new();
    let root = Body {
        pos: 0,
        neg: 0,
        action: None,
    };
    queue.push_back(root);
    seen.insert(root);
    let mut nodes = 0usize;
    let mut fn_ = vec![0u64; nf];
    let mut fk = vec![0u64; nf];
    let mut an = vec![0u64; na];
    let mut ak = vec![0u64; na];
    while let Some(b) = queue.pop_front() {
        nodes += 1;
        if nodes > params.max_nodes || deadline.is_some_and(|d| Instant::now() > d) {
            break;
        }
        if kept.iter().any(|(k, _, _)| k.subsumes(&b)) {
            continue;
        }
        fn_.iter_mut().for_each(|x| *x = 0);
        fk.iter_mut().for_each(|x| *x = 0);
        an.iter_mut().for_each(|x| *x = 0);
        ak.iter_mut().for_each(|x| *x = 0);
        let (mut n, mut k) = (0u64, 0u64);
        for &(s, a, cn, ck) in &inst {
            if !b.matches(s, a) {
                continue;
            }
            n += cn as u64;
            k += ck as u64;
            an[a as usize] += cn as u64;
            ak[a as usize] += ck as u64;
            let mut x = s;
            while x != 0 {
                let f = x.trailing_zeros() as usize;
                fn_[f] += cn as u64;
                fk[f] += ck as u64;
                x &= x - 1;
            }
        }
        if k == 0 {
            continue;
        }
        let (nn, kk) = (n as f64, k as f64);
        let mut splits: Vec<Body> = Vec::new();
        let used = b.pos | b.neg | hb;
        for f in 0..nf {
            if used >> f & 1 == 1 || fn_[f] == 0 || fn_[f] == n {
                continue;
            }
            if g_squared(nn, kk, fn_[f] as f64, fk[f] as f64) > params.significance {
                splits.push(Body {
                    pos: b.pos | 1 << f,
                    ..b
                });
                splits.push(Body {
                    neg: b.neg | 1 << f,
                    ..b
                });
            }
        }
        if b.action.is_none() {
            for a in 0..na {
                if an[a] == 0 || an[a] == n {
                    continue;
                }
                if g_squared(nn, kk, an[a] as f64, ak[a] as f64) > params.significance {
                    splits.push(Body {
                        action: Some(a as u16),
                        ..b
                    });
                }
            }
        }
        if splits.is_empty() || b.len() >= params.max_body {
            kept.push((b, n as u32, k as u32));
            continue;
        }
        general.push((b, n as u32, k as u32));
        for c in splits {
            if seen.insert(c) && !kept.iter().any(|(k, _, _)| k.subsumes(&c)) {
                queue.push_back(c);
            }
        }
    }
    let mut out: Vec<(Body, u32, u32, bool)> =
        kept.into_iter().map(|(b, n, k)| (b, n, k, true)).collect();
    if params.tree {
        out.extend(general.into_iter().map(|(b, n, k)| (b, n, k, false)));
    }
    out
}

/// GULA proper (pylfit's `gula.py`, with LF1T's removal of subsumed
/// rules) on the target's instances: positives are (state, action) rows in
/// which the change happened at least once, negatives the others. Starting
/// from the most general rule, every rule that matches a negative is
/// replaced by its least specialisations that no longer match it (one
/// literal the negative lacks, or an action other than its), keeping those
/// that still match a positive, are within `max_body`, and that no kept
/// rule subsumes. The result is every minimal rule that matches positives
/// and no negative (up to `max_nodes` rules).
pub fn gula(
    data: &Propositional,
    head: usize,
    value: bool,
    params: &Params,
    deadline: Option<Instant>,
) -> Vec<Body> {
    let hb = 1u128 << head;
    let mut pos: FxHashSet<(u128, u16)> = FxHashSet::default();
    let mut all: FxHashSet<(u128, u16)> = FxHashSet::default();
    for &(s, n, a, _) in &data.rows {
        if (s & hb != 0) == value {
            continue;
        }
        all.insert((s, a));
        if (n & hb != 0) == value {
            pos.insert((s, a));
        }
    }
    let mut positives: Vec<(u128, u16)> = pos.iter().copied().collect();
    positives.sort_unstable();
    let mut negatives: Vec<(u128, u16)> = all.difference(&pos).copied().collect();
    negatives.sort_unstable();
    if positives.is_empty() {
        return Vec::new();
    }
    let nf = data.features.len().min(128);
    let na = data.actions.len() as u16;
    let mut rules: Vec<Body> = vec![Body {
        pos: 0,
        neg: 0,
        action: None,
    }];
    let useful = |b: &Body| positives.iter().any(|&(s, a)| b.matches(s, a));
    for &(ns, na_) in &negatives {
        if deadline.is_some_and(|d| Instant::now() > d) {
            break;
        }
        let (matching, rest): (Vec<Body>, Vec<Body>) =
            rules.into_iter().partition(|r| r.matches(ns, na_));
        rules = rest;
        for r in matching {
            let mut specs: Vec<Body> = Vec::new();
            if r.len() < params.max_body {
                for f in 0..nf {
                    let m = 1u128 << f;
                    if (r.pos | r.neg | hb) & m != 0 {
                        continue;
                    }
                    specs.push(if ns & m != 0 {
                        Body {
                            neg: r.neg | m,
                            ..r
                        }
                    } else {
                        Body {
                            pos: r.pos | m,
                            ..r
                        }
                    });
                }
                if r.action.is_none() {
                    for a in (0..na).filter(|&a| a != na_) {
                        specs.push(Body {
                            action: Some(a),
                            ..r
                        });
                    }
                }
            }
            for c in specs {
                if rules.len() >= params.max_nodes {
                    break;
                }
                if rules.iter().any(|k| k.subsumes(&c)) || !useful(&c) {
                    continue;
                }
                rules.retain(|k| !c.subsumes(k));
                rules.push(c);
            }
        }
    }
    rules
}

/// Steps 2–5: the candidate operators, lifted, renamed canonically and
/// merged.
pub fn lift_candidates(
    g: &Ground,
    data: &Propositional,
    params: &Params,
    deadline: Option<Instant>,
) -> Vec<Operator> {
    let mut out: Vec<Operator> = Vec::new();
    let mut seen: FxHashSet<String> = FxHashSet::default();
    for (h, f) in data.features.iter().enumerate().take(128) {
        if !g.is_state[f.pred as usize] {
            continue;
        }
        let mut distinct = f.vars.clone();
        distinct.sort_unstable();
        distinct.dedup();
        if distinct.len() != f.vars.len() {
            continue;
        }
        for value in [true, false] {
            let stat = candidates(data, h, value, params, deadline);
            let exact = gula(data, h, value, params, deadline);
            for b in stat.into_iter().map(|c| c.0).chain(exact) {
                if let Some(op) = Operator::lift(g, data, h, value, &b) {
                    if seen.insert(op.key()) {
                        out.push(op);
                    }
                }
            }
        }
    }
    out
}

/// The whole learner: the operators, and the indexed experiences their
/// numbers refer to.
pub fn learn(
    exps: &[Experience],
    skel: &Skeleton,
    params: &Params,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<(Learned, Ground), LearnError> {
    if exps.is_empty() {
        return Err(LearnError::NoExperiences);
    }
    if params.omega == 0 || params.omega > 8 {
        return Err(LearnError::Omega(params.omega));
    }
    let start = Instant::now();
    let deadline = params.time_limit.map(|t| start + t);
    let g = Ground::build(exps, skel, params.n_max)?;
    let data = propositional(&g, params.omega)?;
    let cands = lift_candidates(&g, &data, params, deadline);
    let n_cands = cands.len();
    let sel = super::select::select_all(&g, cands, params, deadline, progress);
    Ok((
        Learned {
            operators: sel.operators,
            candidates: n_cands,
            score: sel.score,
            timed_out: sel.timed_out,
        },
        g,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::index::{ordered_choices, Feature};
    use rand::{RngExt, SeedableRng};

    /// GULA's result is every minimal body that matches a positive and no
    /// negative: checked against brute force on random deterministic data
    /// (feature 0 is the head; the change is a random DNF of the others
    /// and the action).
    #[test]
    fn gula_finds_every_minimal_consistent_rule() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(3);
        let nf = 5usize;
        for round in 0..30 {
            // A random DNF over features 1..nf and action values 0..3.
            let terms: Vec<Body> = (0..rng.random_range(1..3u64))
                .map(|_| {
                    let mut b = Body {
                        pos: 0,
                        neg: 0,
                        action: None,
                    };
                    for f in 1..nf {
                        match rng.random_range(0..4u64) {
                            0 => b.pos |= 1 << f,
                            1 => b.neg |= 1 << f,
                            _ => {}
                        }
                    }
                    if rng.random_range(0..2u64) == 0 {
                        b.action = Some(rng.random_range(0..3u64) as u16);
                    }
                    b
                })
                .collect();
            let mut rows = Vec::new();
            for _ in 0..40 {
                let s = (rng.random_range(0..(1u64 << nf)) as u128) & !1;
                let a = rng.random_range(0..3u64) as u16;
                let n = if terms.iter().any(|t| t.matches(s, a)) {
                    s | 1
                } else {
                    s
                };
                rows.push((s, n, a, 1));
            }
            let data = Propositional {
                features: (0..nf)
                    .map(|i| Feature {
                        pred: i as u16,
                        vars: vec![],
                    })
                    .collect(),
                actions: vec![None, Some((0, vec![])), Some((1, vec![]))],
                rows,
            };
            let params = Params {
                max_nodes: 1_000_000,
                ..Default::default()
            };
            let mut got = gula(&data, 0, true, &params, None);
            // Brute force.
            let pos: Vec<(u128, u16)> = data
                .rows
                .iter()
                .filter(|r| r.1 & 1 == 1)
                .map(|r| (r.0, r.2))
                .collect();
            let neg: Vec<(u128, u16)> = data
                .rows
                .iter()
                .filter(|r| r.1 & 1 == 0)
                .map(|r| (r.0, r.2))
                .collect();
            let mut valid: Vec<Body> = Vec::new();
            for code in 0..3usize.pow((nf - 1) as u32) {
                let mut b = Body {
                    pos: 0,
                    neg: 0,
                    action: None,
                };
                let mut c = code;
                for f in 1..nf {
                    match c % 3 {
                        1 => b.pos |= 1 << f,
                        2 => b.neg |= 1 << f,
                        _ => {}
                    }
                    c /= 3;
                }
                for action in [None, Some(0), Some(1), Some(2)] {
                    let b = Body { action, ..b };
                    if b.len() <= params.max_body
                        && pos.iter().any(|&(s, a)| b.matches(s, a))
                        && !neg.iter().any(|&(s, a)| b.matches(s, a))
                    {
                        valid.push(b);
                    }
                }
            }
            let mut minimal: Vec<Body> = valid
                .iter()
                .filter(|b| !valid.iter().any(|o| o != *b && o.subsumes(b)))
                .copied()
                .collect();
            let key = |b: &Body| (b.pos, b.neg, b.action);
            got.sort_by_key(key);
            minimal.sort_by_key(key);
            if pos.is_empty() {
                assert!(got.is_empty());
            } else {
                assert_eq!(got, minimal, "round {round}");
            }
        }
    }

    #[test]
    fn g_squared_is_zero_without_a_difference_and_grows_with_one() {
        assert!(g_squared(100.0, 50.0, 50.0, 25.0).abs() < 1e-12);
        assert!(g_squared(100.0, 50.0, 50.0, 50.0) > 100.0);
        // 2 · (k ln …) by hand for a 10/0 against 0/10 split.
        let want = 2.0 * 20.0 * 2f64.ln();
        assert!((g_squared(20.0, 10.0, 10.0, 10.0) - want).abs() < 1e-9);
    }

    #[test]
    fn ordered_choices_are_all_the_permutations() {
        assert_eq!(ordered_choices(3, 2).len(), 6);
        assert_eq!(ordered_choices(4, 3).len(), 24);
        assert_eq!(ordered_choices(2, 0), vec![Vec::<usize>::new()]);
        let all = ordered_choices(4, 2);
        let mut uniq = all.clone();
        uniq.sort();
        uniq.dedup();
        assert_eq!(uniq.len(), all.len());
    }
}
