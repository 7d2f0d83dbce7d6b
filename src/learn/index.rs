//! Experiences indexed for the thesis learner: objects and atoms numbered,
//! states as bitsets ([`Ground`]), and the relational and propositional
//! views of steps 2 and 3 ([`propositional`]). The learner ([`crate::lfit`]),
//! operator selection ([`crate::select`]) and the operators' writer
//! ([`crate::operators`]) all read these.

use crate::experience::{split_literal, Experience};
use crate::skeleton::Skeleton;
use crate::LearnError;
use rustc_hash::FxHashMap;

pub type Obj = u16;

/// Ground experiences, indexed: atoms are numbered, a state is a bitset.
pub struct Ground {
    pub preds: Vec<String>,
    pub arity: Vec<usize>,
    /// Per predicate, the type of each parameter.
    pub param_types: Vec<Vec<String>>,
    /// Per predicate: a state fluent (it can be a head).
    pub is_state: Vec<bool>,
    pub actions: Vec<String>,
    /// Per action symbol, the type of each parameter.
    pub action_types: Vec<Vec<String>>,
    pub objects: Vec<String>,
    pub obj_type: Vec<String>,
    tables: Vec<Vec<u32>>,
    pub n_atoms: usize,
    pub exps: Vec<GExp>,
}

pub struct GExp {
    pub state: Vec<u64>,
    pub next: Vec<u64>,
    /// The action symbol and its objects; `None` for noop.
    pub action: Option<(u16, Vec<Obj>)>,
}

const NONE: u32 = u32::MAX;

fn bit(v: &[u64], i: u32) -> bool {
    i != NONE && (v[(i >> 6) as usize] >> (i & 63)) & 1 == 1
}

impl Ground {
    /// The atom's number, or NONE for an atom no experience makes true
    /// (false everywhere).
    pub fn atom(&self, pred: u16, args: &[Obj]) -> u32 {
        let n = self.objects.len();
        let mut k = 0usize;
        for &a in args {
            k = k * n + a as usize;
        }
        self.tables[pred as usize].get(k).copied().unwrap_or(NONE)
    }

    pub fn holds(&self, state: &[u64], pred: u16, args: &[Obj]) -> bool {
        bit(state, self.atom(pred, args))
    }

    pub fn objects_of(&self, ty: &str) -> Vec<Obj> {
        (0..self.objects.len() as Obj)
            .filter(|&o| self.obj_type[o as usize] == ty)
            .collect()
    }

    /// Indexes the experiences against the skeleton's declarations, after
    /// the normalisation (at most `n_max` copies of one (s, a)).
    pub fn build(exps: &[Experience], skel: &Skeleton, n_max: usize) -> Result<Ground, LearnError> {
        let mut preds: Vec<String> = Vec::new();
        let mut pred_ix: FxHashMap<String, u16> = FxHashMap::default();
        let mut param_types = Vec::new();
        let mut is_state = Vec::new();
        let mut actions: Vec<String> = Vec::new();
        let mut action_types: Vec<Vec<String>> = Vec::new();
        let mut action_ix: FxHashMap<String, u16> = FxHashMap::default();
        for p in &skel.fluents {
            if p.action {
                action_ix.insert(p.name.clone(), actions.len() as u16);
                actions.push(p.name.clone());
                action_types.push(p.params.clone());
            } else if p.boolean {
                pred_ix.insert(p.name.clone(), preds.len() as u16);
                preds.push(p.name.clone());
                param_types.push(p.params.clone());
                is_state.push(p.state);
            }
        }
        let mut objects: Vec<String> = Vec::new();
        let mut obj_ix: FxHashMap<String, Obj> = FxHashMap::default();
        let mut obj_type: Vec<String> = Vec::new();
        // Parsed literals, with the objects' types taken from where they
        // appear.
        let mut intern = |name: &str,
                          ty: &str,
                          objects: &mut Vec<String>,
                          obj_type: &mut Vec<String>|
         -> Result<Obj, LearnError> {
            if let Some(&o) = obj_ix.get(name) {
                if obj_type[o as usize] != ty {
                    return Err(LearnError::Mismatch(format!(
                        "object `{name}` appears as a `{}` and as a `{ty}`",
                        obj_type[o as usize]
                    )));
                }
                return Ok(o);
            }
            let o = objects.len() as Obj;
            objects.push(name.to_string());
            obj_type.push(ty.to_string());
            obj_ix.insert(name.to_string(), o);
            Ok(o)
        };
        type Lit = (u16, Vec<Obj>);
        let mut parsed: Vec<(Vec<Lit>, Option<Lit>, Vec<Lit>)> = Vec::new();
        for (i, e) in exps.iter().enumerate() {
            let mut lits = |list: &[String],
                            objects: &mut Vec<String>,
                            obj_type: &mut Vec<String>|
             -> Result<Vec<Lit>, LearnError> {
                let mut out = Vec::new();
                for l in list {
                    let (p, args) = split_literal(l);
                    let &pi = pred_ix.get(p).ok_or_else(|| {
                        LearnError::Mismatch(format!(
                            "experience {}: `{l}` is not a boolean fluent of the skeleton",
                            i + 1
                        ))
                    })?;
                    let types = &param_types[pi as usize];
                    if types.len() != args.len() {
                        return Err(LearnError::Mismatch(format!(
                            "experience {}: `{l}` has {} arguments; `{p}` takes {}",
                            i + 1,
                            args.len(),
                            types.len()
                        )));
                    }
                    let mut os = Vec::new();
                    for (a, t) in args.iter().zip(types) {
                        os.push(intern(a, t, objects, obj_type)?);
                    }
                    out.push((pi, os));
                }
                Ok(out)
            };
            let s = lits(&e.state, &mut objects, &mut obj_type)?;
            let n = lits(&e.next, &mut objects, &mut obj_type)?;
            let a = if e.action == "noop" {
                None
            } else {
                let (p, args) = split_literal(&e.action);
                let &ai = action_ix.get(p).ok_or_else(|| {
                    LearnError::Mismatch(format!(
                        "experience {}: `{}` is not an action of the skeleton",
                        i + 1,
                        e.action
                    ))
                })?;
                let types = &skel
                    .fluents
                    .iter()
                    .find(|f| f.action && f.name == p)
                    .map(|f| f.params.clone())
                    .unwrap_or_default();
                if types.len() != args.len() {
                    return Err(LearnError::Mismatch(format!(
                        "experience {}: `{}` has {} arguments; `{p}` takes {}",
                        i + 1,
                        e.action,
                        args.len(),
                        types.len()
                    )));
                }
                let mut os = Vec::new();
                for (a, t) in args.iter().zip(types) {
                    os.push(intern(a, t, &mut objects, &mut obj_type)?);
                }
                Some((ai, os))
            };
            parsed.push((s, a, n));
        }
        let n_obj = objects.len().max(1);
        let mut tables: Vec<Vec<u32>> = Vec::new();
        for (pi, types) in param_types.iter().enumerate() {
            let size = n_obj.checked_pow(types.len() as u32).unwrap_or(usize::MAX);
            if size > 1 << 22 {
                return Err(LearnError::TooLarge(format!(
                    "`{}` has too many groundings ({} objects, {} places) for the learner",
                    preds[pi],
                    n_obj,
                    types.len()
                )));
            }
            tables.push(vec![NONE; size]);
        }
        let mut n_atoms = 0u32;
        for (s, _, n) in &parsed {
            for (p, args) in s.iter().chain(n) {
                let mut k = 0usize;
                for &a in args {
                    k = k * n_obj + a as usize;
                }
                let slot = &mut tables[*p as usize][k];
                if *slot == NONE {
                    *slot = n_atoms;
                    n_atoms += 1;
                }
            }
        }
        let words = (n_atoms as usize).div_ceil(64).max(1);
        let mut g = Ground {
            preds,
            arity: param_types.iter().map(|t| t.len()).collect(),
            param_types,
            is_state,
            actions,
            action_types,
            objects,
            obj_type,
            tables,
            n_atoms: n_atoms as usize,
            exps: Vec::new(),
        };
        let mut copies: FxHashMap<(Vec<u64>, Option<(u16, Vec<Obj>)>), usize> =
            FxHashMap::default();
        for (s, a, n) in parsed {
            let mut sv = vec![0u64; words];
            let mut nv = vec![0u64; words];
            for (p, args) in &s {
                let i = g.atom(*p, args);
                sv[(i >> 6) as usize] |= 1 << (i & 63);
            }
            for (p, args) in &n {
                let i = g.atom(*p, args);
                nv[(i >> 6) as usize] |= 1 << (i & 63);
            }
            let c = copies.entry((sv.clone(), a.clone())).or_insert(0);
            *c += 1;
            if *c > n_max.max(1) {
                continue;
            }
            g.exps.push(GExp {
                state: sv,
                next: nv,
                action: a,
            });
        }
        Ok(g)
    }
}

/// A relational atom over variables: one propositional feature.
#[derive(Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Feature {
    pub pred: u16,
    pub vars: Vec<u8>,
}

/// The propositional data of step 3.
pub struct Propositional {
    pub features: Vec<Feature>,
    /// Index 0 is `noop`; others are (action symbol, variables).
    pub actions: Vec<Option<(u16, Vec<u8>)>>,
    /// (state, next, action) → count.
    pub rows: Vec<(u128, u128, u16, u32)>,
}

/// Steps 2 and 3: relational experiences over at most ω variables, as
/// propositional rows (identical rows merged, with their counts).
pub fn propositional(g: &Ground, omega: usize) -> Result<Propositional, LearnError> {
    let mut features: Vec<Feature> = Vec::new();
    let mut fix: FxHashMap<Feature, usize> = FxHashMap::default();
    let mut actions: Vec<Option<(u16, Vec<u8>)>> = vec![None];
    let mut aix: FxHashMap<Option<(u16, Vec<u8>)>, u16> = FxHashMap::default();
    aix.insert(None, 0);
    let mut rows: FxHashMap<(u128, u128, u16), u32> = FxHashMap::default();
    let n_obj = g.objects.len();
    // The true atoms of every state, decoded once.
    let mut atom_of: Vec<(u16, Vec<Obj>)> = vec![(0, Vec::new()); g.n_atoms];
    for (p, table) in g.tables.iter().enumerate() {
        for (k, &id) in table.iter().enumerate() {
            if id != NONE {
                let mut args = vec![0 as Obj; g.arity[p]];
                let mut r = k;
                for slot in args.iter_mut().rev() {
                    *slot = (r % n_obj.max(1)) as Obj;
                    r /= n_obj.max(1);
                }
                atom_of[id as usize] = (p as u16, args);
            }
        }
    }
    let ones = |v: &[u64]| -> Vec<u32> {
        let mut out = Vec::new();
        for (w, &x) in v.iter().enumerate() {
            let mut x = x;
            while x != 0 {
                let b = x.trailing_zeros();
                out.push((w as u32) * 64 + b);
                x &= x - 1;
            }
        }
        out
    };
    let mut overflow = false;
    for e in &g.exps {
        let mut var_of = vec![u8::MAX; n_obj];
        let mut bound: Vec<Obj> = Vec::new();
        let pattern = e.action.as_ref().map(|(a, os)| {
            let vars = os
                .iter()
                .map(|&o| {
                    if var_of[o as usize] == u8::MAX {
                        var_of[o as usize] = bound.len() as u8;
                        bound.push(o);
                    }
                    var_of[o as usize]
                })
                .collect::<Vec<u8>>();
            (*a, vars)
        });
        let act = *aix.entry(pattern.clone()).or_insert_with(|| {
            actions.push(pattern.clone());
            (actions.len() - 1) as u16
        });
        let s_atoms = ones(&e.state);
        let n_atoms = ones(&e.next);
        let rest: Vec<Obj> = (0..n_obj as Obj)
            .filter(|&o| var_of[o as usize] == u8::MAX)
            .collect();
        let free = omega.saturating_sub(bound.len()).min(rest.len());
        // Every ordered choice of `free` objects of `rest`.
        for choice in ordered_choices(rest.len(), free) {
            let mut vo = var_of.clone();
            for (i, &c) in choice.iter().enumerate() {
                vo[rest[c] as usize] = (bound.len() + i) as u8;
            }
            let mut enc = |atoms: &[u32]| -> u128 {
                let mut bits = 0u128;
                'a: for &id in atoms {
                    let (p, args) = &atom_of[id as usize];
                    let mut vars = Vec::with_capacity(args.len());
                    for &o in args {
                        let v = vo[o as usize];
                        if v == u8::MAX {
                            continue 'a;
                        }
                        vars.push(v);
                    }
                    let f = Feature { pred: *p, vars };
                    let i = match fix.get(&f) {
                        Some(&i) => i,
                        None => {
                            features.push(f.clone());
                            fix.insert(f, features.len() - 1);
                            features.len() - 1
                        }
                    };
                    if i >= 128 {
                        overflow = true;
                        continue;
                    }
                    bits |= 1u128 << i;
                }
                bits
            };
            let s = enc(&s_atoms);
            let n = enc(&n_atoms);
            *rows.entry((s, n, act)).or_insert(0) += 1;
        }
    }
    if overflow {
        return Err(LearnError::TooLarge(format!(
            "more than 128 relational atoms over {omega} variables ({}); lower --omega",
            features.len()
        )));
    }
    let mut rows: Vec<(u128, u128, u16, u32)> = rows
        .into_iter()
        .map(|((s, n, a), c)| (s, n, a, c))
        .collect();
    rows.sort_unstable();
    Ok(Propositional {
        features,
        actions,
        rows,
    })
}

/// Every ordered choice of `len` distinct indices below `n`.
pub fn ordered_choices(n: usize, len: usize) -> Vec<Vec<usize>> {
    fn go(n: usize, len: usize, cur: &mut Vec<usize>, out: &mut Vec<Vec<usize>>) {
        if cur.len() == len {
            out.push(cur.clone());
            return;
        }
        for i in 0..n {
            if !cur.contains(&i) {
                cur.push(i);
                go(n, len, cur, out);
                cur.pop();
            }
        }
    }
    let mut out = Vec::new();
    go(n, len.min(n), &mut Vec::new(), &mut out);
    out
}

/// A rule body over the features: positive and negative features, and the
/// action value (None: any action, an exogenous effect).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Body {
    pub pos: u128,
    pub neg: u128,
    pub action: Option<u16>,
}

impl Body {
    pub fn len(&self) -> usize {
        (self.pos.count_ones() + self.neg.count_ones()) as usize + self.action.is_some() as usize
    }
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    pub fn matches(&self, s: u128, a: u16) -> bool {
        s & self.pos == self.pos && s & self.neg == 0 && self.action.is_none_or(|x| x == a)
    }
    /// `self` is at least as general as `other`.
    pub fn subsumes(&self, other: &Body) -> bool {
        self.pos & !other.pos == 0
            && self.neg & !other.neg == 0
            && (self.action.is_none() || self.action == other.action)
    }
}
