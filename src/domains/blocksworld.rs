//! Exploding Blocksworld problems: random towers of n blocks to rearrange
//! into random goal towers, in RDDL and in PPDDL.
//!
//! A layout is a set of towers built from a shuffled list of blocks: each
//! block either starts a new tower (probability 1/3, and always for the
//! first) or goes on top of a random tower so far. The goal is a second
//! layout drawn the same way: every `on` relation of it, and `on-table` for
//! the bottom of each of its towers of two or more blocks. A goal that
//! already holds in the initial state is drawn again.

use super::{generated_by, Bundled, GenError, Lcg, Params, PpddlProblem, RddlInstance};

#[derive(Clone, Debug)]
pub struct Spec {
    pub blocks: usize,
    pub seed: u64,
}

impl Spec {
    pub fn from_params(p: &Params) -> Result<Spec, GenError> {
        p.no_variant("exploding-blocksworld")?;
        Ok(Spec {
            blocks: p.size_in("exploding-blocksworld", "blocks", 2..=40)?,
            seed: p.seed,
        })
    }
}

/// Towers, each listed bottom to top, of block indices.
pub type Layout = Vec<Vec<usize>>;

fn layout(n: usize, rng: &mut Lcg) -> Layout {
    let mut order: Vec<usize> = (0..n).collect();
    rng.shuffle(&mut order);
    let mut towers: Layout = Vec::new();
    for b in order {
        if towers.is_empty() || rng.chance(1, 3) {
            towers.push(vec![b]);
        } else {
            let k = rng.below(towers.len());
            towers[k].push(b);
        }
    }
    towers
}

/// Goal atoms of a layout: (on a b) for each pair, (on-table b) for the
/// bottom of each tower of two or more.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum GoalAtom {
    On(usize, usize),
    OnTable(usize),
}

/// The initial layout and the goal of a problem.
pub fn problem(spec: &Spec) -> (Layout, Vec<GoalAtom>) {
    let mut rng = Lcg::new(
        spec.seed
            .wrapping_mul(1000)
            .wrapping_add(spec.blocks as u64),
    );
    let init = layout(spec.blocks, &mut rng);
    loop {
        let target = layout(spec.blocks, &mut rng);
        let mut goal = Vec::new();
        for t in &target {
            if t.len() >= 2 {
                goal.push(GoalAtom::OnTable(t[0]));
                for w in t.windows(2) {
                    goal.push(GoalAtom::On(w[1], w[0]));
                }
            }
        }
        let holds = |g: &GoalAtom| match *g {
            GoalAtom::OnTable(b) => init.iter().any(|t| t[0] == b),
            GoalAtom::On(a, b) => init.iter().any(|t| t.windows(2).any(|w| w == [b, a])),
        };
        if !goal.is_empty() && !goal.iter().all(holds) {
            return (init, goal);
        }
    }
}

fn block(b: usize) -> String {
    format!("b{}", b + 1)
}

pub fn horizon(spec: &Spec) -> u64 {
    (10 * spec.blocks as u64).max(40)
}

fn comment(spec: &Spec, to: &str, init: &Layout) -> Vec<String> {
    let towers: Vec<String> = init
        .iter()
        .map(|t| t.iter().map(|&b| block(b)).collect::<Vec<_>>().join(" "))
        .collect();
    vec![
        generated_by(&format!(
            "exploding-blocksworld --size {} --seed {} --to {to}",
            spec.blocks, spec.seed
        )),
        String::new(),
        format!(
            "{} blocks; towers, bottom first: {}.",
            spec.blocks,
            towers.join(" | ")
        ),
    ]
}

fn name(spec: &Spec, sep: char) -> String {
    format!(
        "exploding{sep}blocksworld{sep}{}{sep}s{}",
        spec.blocks, spec.seed
    )
}

/// An atom: predicate and block arguments.
type Atom = (&'static str, Vec<usize>);

/// The initial atoms of a layout (every tower on the table, each block on
/// the one below, the top clear) and the goal's atoms.
fn atoms(init: &Layout, goal: &[GoalAtom]) -> (Vec<Atom>, Vec<Atom>) {
    let mut state = Vec::new();
    for t in init {
        state.push(("on-table", vec![t[0]]));
        for w in t.windows(2) {
            state.push(("on", vec![w[1], w[0]]));
        }
        state.push(("clear", vec![*t.last().expect("towers are not empty")]));
    }
    let goal = goal
        .iter()
        .map(|g| match *g {
            GoalAtom::On(a, b) => ("on", vec![a, b]),
            GoalAtom::OnTable(b) => ("on-table", vec![b]),
        })
        .collect();
    (state, goal)
}

fn rddl_atom((p, args): &Atom, upper: bool) -> String {
    let args: Vec<String> = args.iter().map(|&b| block(b)).collect();
    let p = if upper {
        format!("GOAL-{}", p.to_uppercase())
    } else {
        p.to_string()
    };
    format!("{p}({})", args.join(", "))
}

fn ppddl_atom((p, args): &Atom) -> String {
    let mut s = p.to_string();
    for &b in args {
        s.push(' ');
        s.push_str(&block(b));
    }
    s
}

pub fn rddl(spec: &Spec) -> String {
    let (init, goal) = problem(spec);
    let (state, goal) = atoms(&init, &goal);
    RddlInstance {
        comment: comment(spec, "rddl", &init),
        domain: "exploding_blocksworld",
        name: name(spec, '_'),
        objects: vec![("block", (0..spec.blocks).map(block).collect())],
        non_fluents: goal.iter().map(|a| rddl_atom(a, true)).collect(),
        init: state.iter().map(|a| rddl_atom(a, false)).collect(),
        max_nondef: Some(1),
        horizon: horizon(spec),
        discount: 1.0,
    }
    .text()
}

pub fn ppddl(spec: &Spec) -> String {
    let (init, goal) = problem(spec);
    let (state, goal) = atoms(&init, &goal);
    let mut init_atoms = vec!["hand-empty".to_string()];
    init_atoms.extend(state.iter().map(ppddl_atom));
    PpddlProblem {
        comment: comment(spec, "ppddl", &init),
        name: name(spec, '-'),
        domain: "exploding-blocksworld".into(),
        objects: vec![("block", (0..spec.blocks).map(block).collect())],
        init: init_atoms,
        goal: goal.iter().map(ppddl_atom).collect(),
        goal_reward: 100.0,
    }
    .text()
}

/// Bundled: one problem of each size from 3 to 10 blocks (7 is the size of
/// IPPC 2008's problem 5), seed 1.
pub fn bundled(out: &mut Vec<Bundled>) {
    for n in 3..=10 {
        let spec = Spec { blocks: n, seed: 1 };
        out.push(Bundled {
            path: format!("exploding-blocksworld/instance{n}.rddl"),
            text: rddl(&spec),
        });
        out.push(Bundled {
            path: format!("exploding-blocksworld/p{n:02}.pddl"),
            text: ppddl(&spec),
        });
    }
}
