//! Baseline policies: noop, rddlsim's RandomBoolPolicy and its
//! RandomConcurrentPolicy.

use super::{SimRng, Simulator};
use rand::RngExt;

/// Chooses the actions of one step.
pub trait Policy {
    fn name(&self) -> &str;
    /// Writes the actions for `state` into `out` (as long as the task's
    /// action list). `steps_left` counts this step: 1 on the last step of
    /// a round.
    fn act(
        &mut self,
        sim: &mut Simulator,
        state: &[f64],
        steps_left: u64,
        rng: &mut SimRng,
        out: &mut [f64],
    );
    /// Called before the first step of each round.
    fn begin_round(&mut self) {}
    /// The time the next decision may take (a client budgets it from the
    /// server's time left); policies that do not search ignore it.
    fn set_time_budget(&mut self, _budget: std::time::Duration) {}
    /// What the last decision of a searching policy did (its trials, root
    /// value, why it stopped), for step traces.
    fn last_decision(&self) -> Option<serde_json::Value> {
        None
    }
}

/// Every action at its default (rddlsim's NoopPolicy sends `<actions/>`).
pub struct Noop;

impl Policy for Noop {
    fn name(&self) -> &str {
        "noop"
    }
    fn act(
        &mut self,
        sim: &mut Simulator,
        _state: &[f64],
        _steps_left: u64,
        _rng: &mut SimRng,
        out: &mut [f64],
    ) {
        for (o, a) in out.iter_mut().zip(&sim.task.actions) {
            *o = a.default;
        }
    }
}

/// rddlsim's RandomBoolPolicy: uniform over noop and every legal set of at
/// most max-nondef-actions boolean actions set to true, where a set counts
/// when it can be built one action at a time through legal sets in some
/// order (rddlsim's ActionGenerator tries every order; so `{a, b}` counts
/// under `a => b` whichever of the two is declared first). Without
/// max-nondef-actions (IPPC 2018's instances) any number may be on.
///
/// The sets are enumerated level by level (by size) and cached per state
/// signature (the values of the state fluents the preconditions read).
/// When a state has more than [`MAX_ACTION_SETS`] of them, or enumerating
/// them would take more than [`MAX_SET_CHECKS`] legality checks, the policy
/// does not enumerate: it draws a size k uniformly from 0 to the limit,
/// then adds actions in a uniformly random order, keeping each that leaves
/// the set legal, until k are on or every action was tried. That draw is
/// not uniform over the sets (a set reachable in more orders is likelier),
/// but it costs one pass over the actions, and every set it returns is one
/// rddlsim could return. Noop is a candidate only where it is legal; where
/// it is not and no chain of legal sets leads anywhere, the same draw keeps
/// each action that does not raise the number of violated preconditions
/// until none is violated.
#[derive(Default)]
pub struct RandomBool {
    /// The boolean actions it may switch on, found on the first step.
    switchable: Option<Vec<usize>>,
    /// Which state values the preconditions read (`None`: they read interm
    /// fluents, so no signature is sound and nothing is cached).
    signature: Option<Option<Vec<usize>>>,
    cache: rustc_hash::FxHashMap<Vec<u64>, std::rc::Rc<Enumerated>>,
    warned: bool,
    order: Vec<usize>,
    /// The real- and int-valued actions with their bounds (see
    /// [`action_bounds`]), found on the first step.
    numeric: Option<Vec<(usize, f64, f64)>>,
}

/// Bounds of each real- or int-valued action (see
/// [`GroundTask::action_bounds`]): `(action index, low, high)`.
pub fn action_bounds(task: &crate::ground::GroundTask) -> Vec<(usize, f64, f64)> {
    use crate::ground::Range;
    task.action_bounds()
        .into_iter()
        .enumerate()
        .filter(|(i, _)| matches!(task.actions[*i].range, Range::Real | Range::Int))
        .map(|(i, (lo, hi))| (i, lo, hi))
        .collect()
}

/// The legal sets of one state signature, or too many to list.
struct Enumerated {
    /// Whether noop itself is legal there.
    noop_legal: bool,
    /// The candidate sets, `None` when there are too many to list.
    sets: Option<Vec<Vec<u32>>>,
}

/// A state with more legal sets than this is not enumerated (see
/// [`RandomBool`]).
pub const MAX_ACTION_SETS: u64 = 10_000;
/// Nor one whose enumeration would take more legality checks than this.
pub const MAX_SET_CHECKS: u64 = 5_000;
/// Cached state signatures above this are forgotten.
const CACHE_CAP: usize = 4096;

impl RandomBool {
    pub fn new() -> RandomBool {
        RandomBool::default()
    }

    /// The boolean actions whose default is false, by index.
    pub fn switchable(sim: &Simulator) -> Vec<usize> {
        sim.task
            .actions
            .iter()
            .enumerate()
            .filter(|(_, a)| a.range == crate::ground::Range::Bool && a.default == 0.0)
            .map(|(i, _)| i)
            .collect()
    }

    /// Visits the legal non-empty action sets that can be built in
    /// increasing index order (the indices set, in increasing order), each
    /// once; stops when `visit` returns false or after 1 000 000 sets.
    /// Returns whether it finished. The planners' action spaces use this;
    /// the random policy enumerates every order ([`RandomBool::legal_sets`]).
    pub fn walk(
        sim: &mut Simulator,
        cands: &[usize],
        from: usize,
        left: usize,
        set: &mut Vec<usize>,
        visit: &mut dyn FnMut(&[usize]) -> bool,
        count: &mut u64,
    ) -> bool {
        let legal = sim.preconditions_hold();
        Self::walk_in(sim, cands, from, left, set, visit, count, legal)
    }

    /// `legal`: whether the actions switched on so far are legal; then a
    /// candidate needs only the constraints that read it checked.
    #[allow(clippy::too_many_arguments)]
    fn walk_in(
        sim: &mut Simulator,
        cands: &[usize],
        from: usize,
        left: usize,
        set: &mut Vec<usize>,
        visit: &mut dyn FnMut(&[usize]) -> bool,
        count: &mut u64,
        legal: bool,
    ) -> bool {
        const WALK_CAP: u64 = 1_000_000;
        if left == 0 {
            return true;
        }
        for k in from..cands.len() {
            let i = cands[k];
            sim.set_action(i, 1.0);
            set.push(i);
            let ok = if legal {
                sim.preconditions_hold_with(i)
            } else {
                sim.preconditions_hold()
            };
            let go_on = !ok || {
                *count += 1;
                *count <= WALK_CAP
                    && visit(set)
                    && Self::walk_in(sim, cands, k + 1, left - 1, set, visit, count, true)
            };
            set.pop();
            sim.set_action(i, 0.0);
            if !go_on {
                return false;
            }
        }
        true
    }

    /// How many actions may be non-default at once (the task's max-nondef-actions, at most `cands`).
    pub fn limit(sim: &Simulator, cands: usize) -> usize {
        sim.task
            .max_nondef_actions
            .map(|m| m as usize)
            .unwrap_or(cands)
            .min(cands)
    }

    /// rddlsim's candidate sets in the state `begin_action_checks` loaded:
    /// every non-empty set of at most `limit` of `cands` that some order
    /// builds through legal sets. Level by level (all sets of one size,
    /// each in increasing index order, the sets sorted), so the result does
    /// not depend on the order the actions are declared in. `None` when
    /// there are more than [`MAX_ACTION_SETS`] or the enumeration would
    /// take more than [`MAX_SET_CHECKS`] legality checks.
    pub fn legal_sets(sim: &mut Simulator, cands: &[usize], limit: usize) -> Option<Vec<Vec<u32>>> {
        let mut checks = 0u64;
        let noop_legal = sim.preconditions_hold();
        let mut level: Vec<Vec<u32>> = Vec::new();
        for &i in cands {
            sim.set_action(i, 1.0);
            checks += 1;
            let ok = if noop_legal {
                sim.preconditions_hold_with(i)
            } else {
                sim.preconditions_hold()
            };
            sim.set_action(i, 0.0);
            if ok {
                level.push(vec![i as u32]);
            }
        }
        let mut all: Vec<Vec<u32>> = Vec::new();
        let mut size = 1;
        while !level.is_empty() {
            if all.len() as u64 + level.len() as u64 > MAX_ACTION_SETS {
                return None;
            }
            if size == limit {
                all.append(&mut level);
                break;
            }
            if checks + (level.len() * cands.len()) as u64 > MAX_SET_CHECKS {
                return None;
            }
            let mut next: rustc_hash::FxHashSet<Vec<u32>> = Default::default();
            for set in &level {
                for &a in set {
                    sim.set_action(a as usize, 1.0);
                }
                for &i in cands {
                    if set.binary_search(&(i as u32)).is_ok() {
                        continue;
                    }
                    sim.set_action(i, 1.0);
                    checks += 1;
                    // `set` is legal, so only the constraints reading `i` can fail.
                    if sim.preconditions_hold_with(i) {
                        let mut bigger = set.clone();
                        let at = bigger.partition_point(|&x| x < i as u32);
                        bigger.insert(at, i as u32);
                        next.insert(bigger);
                    }
                    sim.set_action(i, 0.0);
                    if next.len() as u64 + all.len() as u64 + level.len() as u64 > MAX_ACTION_SETS {
                        for &a in set {
                            sim.set_action(a as usize, 0.0);
                        }
                        return None;
                    }
                }
                for &a in set {
                    sim.set_action(a as usize, 0.0);
                }
            }
            all.append(&mut level);
            level = next.into_iter().collect();
            level.sort_unstable();
            size += 1;
        }
        Some(all)
    }

    /// Noop (first) and rddlsim's candidate sets, as action vectors (see
    /// [`RandomBool::legal_sets`]); `None` when there are too many.
    pub fn candidates(sim: &mut Simulator, state: &[f64]) -> Option<Vec<Vec<f64>>> {
        let cands = Self::switchable(sim);
        let limit = Self::limit(sim, cands.len());
        let noop = sim.task.noop();
        sim.begin_action_checks(state);
        let sets = Self::legal_sets(sim, &cands, limit)?;
        let mut out = vec![noop.clone()];
        for s in sets {
            let mut a = noop.clone();
            for i in s {
                a[i as usize] = 1.0;
            }
            out.push(a);
        }
        Some(out)
    }

    /// The state fluents the preconditions read, or `None` when they read
    /// interm fluents (which depend on the actions and the state at large).
    fn signature_of(sim: &Simulator) -> Option<Vec<usize>> {
        let mut refs = Vec::new();
        for c in &sim.task.preconditions {
            crate::ground::push_new_refs(&mut refs, &c.code.ops);
        }
        let mut out = Vec::new();
        for r in refs {
            match r {
                crate::ground::Op::State(i) => out.push(i as usize),
                crate::ground::Op::Action(_) => {}
                _ => return None,
            }
        }
        out.sort_unstable();
        Some(out)
    }

    /// Values for the real- and int-valued actions, after the boolean ones
    /// are chosen: each is drawn within its bounds ([`action_bounds`]):
    /// uniformly when both are finite (integers: uniformly among the
    /// integers between), `lo + Exp(1)` or `hi - Exp(1)` with one bound,
    /// `Normal(0, 1)` with none (the rule of Gymnasium's `Box.sample`,
    /// which pyRDDLGym's action spaces use). Under max-nondef-actions, only
    /// as many as the boolean actions leave room for are drawn, chosen
    /// uniformly; the others stay at their defaults. A draw that breaks a
    /// precondition is drawn again, up to 20 times, then the numeric
    /// actions are left at their defaults.
    fn numeric_actions(
        &mut self,
        sim: &mut Simulator,
        state: &[f64],
        rng: &mut SimRng,
        out: &mut [f64],
    ) {
        // Taken out and put back, so that the bounds are not copied each step.
        let bounds = match self.numeric.take() {
            Some(b) => b,
            None => action_bounds(sim.task),
        };
        if !bounds.is_empty() {
            self.draw_numeric(&bounds, sim, state, rng, out);
        }
        self.numeric = Some(bounds);
    }

    fn draw_numeric(
        &mut self,
        bounds: &[(usize, f64, f64)],
        sim: &mut Simulator,
        state: &[f64],
        rng: &mut SimRng,
        out: &mut [f64],
    ) {
        use rand_distr::{Distribution, Exp1, StandardNormal};
        let on = out
            .iter()
            .zip(&sim.task.actions)
            .filter(|(v, a)| **v != a.default)
            .count();
        let room = sim
            .task
            .max_nondef_actions
            .map_or(usize::MAX, |m| m as usize)
            .saturating_sub(on);
        if room == 0 {
            return;
        }
        let saved = out.to_vec();
        let mut which: Vec<usize> = (0..bounds.len()).collect();
        for _ in 0..20 {
            if room < which.len() {
                // A uniform subset of `room` of them (partial Fisher-Yates).
                for k in 0..room {
                    let j = rng.random_range(k as u64..which.len() as u64) as usize;
                    which.swap(k, j);
                }
            }
            for &w in which.iter().take(room) {
                let (i, lo, hi) = bounds[w];
                let int = sim.task.actions[i].range == crate::ground::Range::Int;
                let v = match (lo.is_finite(), hi.is_finite()) {
                    (true, true) if int => {
                        let (a, b) = (lo.ceil(), hi.floor());
                        if a > b {
                            lo
                        } else {
                            a + rng.random_range(0..=(b - a) as u64) as f64
                        }
                    }
                    (true, true) => lo + (hi - lo) * rng.random::<f64>(),
                    (true, false) => lo + Distribution::<f64>::sample(&Exp1, rng),
                    (false, true) => hi - Distribution::<f64>::sample(&Exp1, rng),
                    (false, false) => Distribution::<f64>::sample(&StandardNormal, rng),
                };
                out[i] = if int && !(lo.is_finite() && hi.is_finite()) {
                    v.round()
                } else {
                    v
                };
            }
            if sim.check_actions(state, out).is_ok() {
                return;
            }
            out.copy_from_slice(&saved);
        }
    }

    /// The documented fallback: a size drawn uniformly, then actions added
    /// in a random order while the set stays legal.
    fn greedy(
        &mut self,
        sim: &mut Simulator,
        cands: &[usize],
        limit: usize,
        legal_noop: bool,
        rng: &mut SimRng,
        out: &mut [f64],
    ) {
        let least = if legal_noop { 0 } else { 1.min(limit) };
        let target = rng.random_range(least as u64..=limit as u64) as usize;
        if target == 0 {
            return;
        }
        self.order.clear();
        self.order.extend_from_slice(cands);
        shuffle(&mut self.order, rng);
        // While the set is illegal (noop is not legal in some domains:
        // every ranger must defend one area; every die must be rolled), an
        // action is kept when it does not raise the number of violated
        // preconditions, so sets that no chain of legal sets reaches are
        // found too.
        let mut violated = if legal_noop {
            0
        } else {
            sim.preconditions_violated()
        };
        let mut on = 0;
        for k in 0..self.order.len() {
            let i = self.order[k];
            sim.set_action(i, 1.0);
            let keep = if violated == 0 {
                sim.preconditions_hold_with(i)
            } else {
                let v = sim.preconditions_violated();
                let no_worse = v <= violated;
                if no_worse {
                    violated = v;
                }
                no_worse
            };
            if keep {
                out[i] = 1.0;
                on += 1;
                if violated == 0 && on >= target {
                    break;
                }
            } else {
                sim.set_action(i, 0.0);
            }
        }
        for k in 0..self.order.len() {
            sim.set_action(self.order[k], 0.0);
        }
    }
}

impl Policy for RandomBool {
    fn name(&self) -> &str {
        "random"
    }
    fn act(
        &mut self,
        sim: &mut Simulator,
        state: &[f64],
        _steps_left: u64,
        rng: &mut SimRng,
        out: &mut [f64],
    ) {
        Noop.act(sim, state, 0, rng, out);
        let cands = match self.switchable.take() {
            Some(c) => c,
            None => Self::switchable(sim),
        };
        let limit = Self::limit(sim, cands.len());
        if limit == 1 && !sim.has_preconditions() {
            // Every single action is legal: choose one directly (drawn as
            // a u64, as the general case draws, for the same choices).
            let pick = rng.random_range(0..=cands.len() as u64) as usize;
            if pick > 0 {
                out[cands[pick - 1]] = 1.0;
            }
            self.switchable = Some(cands);
            self.numeric_actions(sim, state, rng, out);
            return;
        }
        if self.signature.is_none() {
            self.signature = Some(Self::signature_of(sim));
        }
        let key: Option<Vec<u64>> = match &self.signature {
            Some(Some(idx)) => Some(idx.iter().map(|&i| state[i].to_bits()).collect()),
            _ => None,
        };
        let cached = key.as_ref().and_then(|k| self.cache.get(k)).cloned();
        sim.begin_action_checks(state);
        let found = match cached {
            Some(e) => e,
            None => {
                // Noop is a candidate when it is legal (rddlsim's policy
                // offers it even when it is not, and then stops on the
                // violation).
                let e = std::rc::Rc::new(Enumerated {
                    noop_legal: sim.preconditions_hold(),
                    sets: Self::legal_sets(sim, &cands, limit),
                });
                if let Some(k) = key {
                    if self.cache.len() >= CACHE_CAP {
                        self.cache.clear();
                    }
                    self.cache.insert(k, e.clone());
                }
                e
            }
        };
        let noop_legal = found.noop_legal;
        match &found.sets {
            Some(sets) if !noop_legal && !sets.is_empty() => {
                let pick = rng.random_range(0..sets.len() as u64) as usize;
                for &i in &sets[pick] {
                    out[i as usize] = 1.0;
                }
            }
            Some(sets) if noop_legal => {
                let pick = rng.random_range(0..=sets.len() as u64) as usize;
                if pick > 0 {
                    for &i in &sets[pick - 1] {
                        out[i as usize] = 1.0;
                    }
                }
            }
            // Too many sets, or none reachable through legal sets while noop
            // is illegal.
            listed => {
                if !self.warned {
                    self.warned = true;
                    if listed.is_none() {
                        tracing::info!(
                            "more than {MAX_ACTION_SETS} legal action sets in a state: the random policy builds one at random instead of choosing uniformly (see RandomBool)"
                        );
                    } else {
                        tracing::info!(
                            "noop is illegal and no legal action set is built one action at a time: the random policy builds one at random (see RandomBool)"
                        );
                    }
                }
                self.greedy(sim, &cands, limit, noop_legal, rng, out);
            }
        }
        self.switchable = Some(cands);
        self.numeric_actions(sim, state, rng, out);
    }
}

/// rddlsim's RandomConcurrentPolicy, the random baseline of IPPC 2018 and
/// the one rddlsim can run where max-nondef-actions is absent or large.
/// Its rule, followed step for step: the action fluents in the order of
/// rddlsim's hash map of pvariables ([`java_hash_map_order`]); each fluent's ground actions in a uniformly random order; each
/// ground action with probability 1/2 left alone, otherwise set to a
/// non-default value (bool: true; int: uniform on 0..=5; real: uniform on
/// [-5, 5), rddlsim's fixed ranges, not the action's bounds) and kept when
/// the set so far is legal (preconditions, state-action constraints and
/// max-nondef-actions); it stops once min(20, max-nondef-actions) actions
/// are kept. When none is kept the step is noop, illegal or not (rddlsim
/// then stops the run; relplan's simulator refuses the step the same way).
/// Object- and enum-valued actions take a member of their type uniformly
/// (as rddlsim does; no IPPC domain has one).
#[derive(Default)]
pub struct RandomConcurrent {
    /// Ground action indices by fluent, fluents in declaration order.
    groups: Vec<Vec<usize>>,
    order: Vec<usize>,
}

/// A uniform permutation in place (Fisher-Yates), drawn from the policy's
/// generator, as both random policies draw it.
fn shuffle(v: &mut [usize], rng: &mut SimRng) {
    for k in (1..v.len()).rev() {
        let j = rng.random_range(0..=k as u64) as usize;
        v.swap(k, j);
    }
}

/// rddlsim's `RandomConcurrentPolicy.MAX_CONCURRENT_ACTIONS`.
const CONCURRENT_MAX: usize = 20;
/// rddlsim's `MAX_INT_VALUE` and `MAX_REAL_VALUE` for that policy.
const CONCURRENT_INT_MAX: u64 = 5;
const CONCURRENT_REAL_MAX: f64 = 5.0;

impl RandomConcurrent {
    /// The ground actions by fluent, fluents in rddlsim's order.
    fn groups_of(task: &crate::ground::GroundTask) -> Vec<Vec<usize>> {
        let mut groups: Vec<(&str, Vec<usize>)> = Vec::new();
        for (i, a) in task.actions.iter().enumerate() {
            match groups.iter_mut().find(|(f, _)| *f == a.fluent) {
                Some((_, g)) => g.push(i),
                None => groups.push((a.fluent.as_str(), vec![i])),
            }
        }
        let order = java_hash_map_order(&task.pvariables);
        let rank = |f: &str| {
            task.pvariables
                .iter()
                .position(|p| p == f)
                .map_or(usize::MAX, |i| order[i])
        };
        // A task written before `pvariables` was recorded keeps its
        // declaration order (the sort is stable).
        groups.sort_by_key(|(f, _)| rank(f));
        groups.into_iter().map(|(_, g)| g).collect()
    }
}

/// The position of each name in the iteration order of a Java `HashMap`
/// into which `names` were put in this order, keyed as rddlsim's
/// `PVAR_NAME` is (its hash is that of the name with `-` as `_`, in lower
/// case). Written out because rddlsim's policies iterate that map: a
/// `HashMap` grows from 16 buckets, doubling past a load of 3/4, and is
/// walked bucket by bucket (`hash ^ hash >>> 16`, masked), each bucket in
/// insertion order.
pub fn java_hash_map_order(names: &[String]) -> Vec<usize> {
    let mut buckets = 16usize;
    while names.len() * 4 > buckets * 3 {
        buckets *= 2;
    }
    let bucket = |name: &str| {
        let h = name
            .chars()
            .map(|c| if c == '-' { '_' } else { c })
            .flat_map(char::to_lowercase)
            .flat_map(|c| {
                let mut utf16 = [0u16; 2];
                c.encode_utf16(&mut utf16).to_vec()
            })
            .fold(0u32, |h, u| h.wrapping_mul(31).wrapping_add(u32::from(u)));
        ((h ^ (h >> 16)) as usize) & (buckets - 1)
    };
    let mut by: Vec<usize> = (0..names.len()).collect();
    by.sort_by_key(|&i| (bucket(&names[i]), i));
    let mut pos = vec![0; names.len()];
    for (k, &i) in by.iter().enumerate() {
        pos[i] = k;
    }
    pos
}

impl Policy for RandomConcurrent {
    fn name(&self) -> &str {
        "random-concurrent"
    }
    fn act(
        &mut self,
        sim: &mut Simulator,
        state: &[f64],
        _steps_left: u64,
        rng: &mut SimRng,
        out: &mut [f64],
    ) {
        use crate::ground::Range;
        Noop.act(sim, state, 0, rng, out);
        if self.groups.is_empty() {
            self.groups = Self::groups_of(sim.task);
        }
        let max = sim
            .task
            .max_nondef_actions
            .map_or(usize::MAX, |m| m as usize);
        let limit = CONCURRENT_MAX.min(max);
        if limit == 0 {
            return;
        }
        sim.begin_action_checks(state);
        // Whether the set so far is legal: then only the constraints that
        // read the next action can change.
        let mut legal = sim.preconditions_hold();
        let (mut kept, mut nondef) = (0usize, 0usize);
        for g in 0..self.groups.len() {
            self.order.clear();
            self.order.extend_from_slice(&self.groups[g]);
            shuffle(&mut self.order, rng);
            for k in 0..self.order.len() {
                if rng.random::<f64>() < 0.5 {
                    continue;
                }
                let i = self.order[k];
                let action = &sim.task.actions[i];
                let (default, v) = match &action.range {
                    Range::Bool => (action.default, 1.0),
                    Range::Int => (
                        action.default,
                        rng.random_range(0..=CONCURRENT_INT_MAX) as f64,
                    ),
                    Range::Real => (
                        action.default,
                        -CONCURRENT_REAL_MAX + 2.0 * CONCURRENT_REAL_MAX * rng.random::<f64>(),
                    ),
                    Range::Object(t) | Range::Enum(t) => {
                        let members = sim.task.members(t);
                        if members.is_empty() {
                            continue;
                        }
                        let k = rng.random_range(0..members.len() as u64) as usize;
                        (action.default, members[k] as f64)
                    }
                };
                let counts = usize::from(v != default);
                sim.set_action(i, v);
                let ok = nondef + counts <= max
                    && if legal {
                        sim.preconditions_hold_with(i)
                    } else {
                        sim.preconditions_hold()
                    };
                if ok {
                    out[i] = v;
                    legal = true;
                    kept += 1;
                    nondef += counts;
                    if kept == limit {
                        return;
                    }
                } else {
                    sim.set_action(i, default);
                }
            }
        }
    }
}

relplan_front::choices! {
    /// The baseline policies, by name.
    pub enum PolicyKind: "policy" {
        /// Every action at its default.
        Noop = "noop",
        /// Uniform over noop and each legal action set, as rddlsim's
        /// RandomBoolPolicy.
        Random = "random",
        /// rddlsim's RandomConcurrentPolicy (IPPC 2018's random baseline):
        /// each ground action, fluent by fluent, set with probability 1/2
        /// where the set stays legal, up to 20.
        RandomConcurrent = "random-concurrent",
    }
}

impl PolicyKind {
    /// The policy.
    pub fn build(self) -> Box<dyn Policy> {
        match self {
            PolicyKind::Noop => Box::new(Noop),
            PolicyKind::Random => Box::new(RandomBool::new()),
            PolicyKind::RandomConcurrent => Box::<RandomConcurrent>::default(),
        }
    }
}

/// A policy by name.
pub fn by_name(name: &str) -> Option<Box<dyn Policy>> {
    name.parse::<PolicyKind>().ok().map(PolicyKind::build)
}
