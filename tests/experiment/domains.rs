//! The bundled domains of `domains/`: every file checks clean, every
//! instance grounds and simulates legally, the generated files are what the
//! generators write, and each domain behaves as its README says. Expected
//! values come from the domains' descriptions (worked by hand in comments)
//! or from independent sources (the IPPC 2008 problem files, the PPDDL
//! reference semantics), never from the code under test.

use crate::common::{corpus, root};
use relplan_domains as domains;
use relplan_front::frontend;
use relplan_front::model::CheckOptions;
use relplan_front::ppddl::semantics::{GAtom, Semantics, State};
use relplan_plan::vi::{Limits, ValueIteration};
use relplan_task::ground::GroundTask;
use relplan_task::load::load;
use relplan_task::sim::policy::{Policy, RandomBool};
use relplan_task::sim::{rng, Simulator};
use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::path::{Path, PathBuf};

fn domain_dirs() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(root().join("domains"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_dir())
        .collect();
    v.sort();
    v
}

fn task(domain: &str, instance: &str) -> GroundTask {
    load(&[root().join("domains").join(domain)], Some(instance))
        .unwrap_or_else(|e| panic!("{domain}/{instance}: {e}"))
}

#[test]
fn bundled_files_are_what_the_generators_write() {
    let bundled = domains::bundled();
    let mut listed = BTreeSet::new();
    for f in &bundled {
        let path = root().join("domains").join(&f.path);
        let on_disk =
            std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert!(
            on_disk == f.text,
            "{} differs from its generator's output: run `relplan generate --bundled domains`",
            f.path
        );
        listed.insert(f.path.clone());
    }
    // Every instance on disk comes from a generator (domain files, rule
    // files and READMEs are written by hand).
    for dir in domain_dirs() {
        for e in std::fs::read_dir(&dir).unwrap() {
            let p = e.unwrap().path();
            let name = p.file_name().unwrap().to_string_lossy().to_string();
            if name.starts_with("domain") || name.ends_with(".rules") || !frontend::is_checked(&p) {
                continue;
            }
            let rel = format!("{}/{name}", dir.file_name().unwrap().to_string_lossy());
            assert!(listed.contains(&rel), "{rel} is not generated");
        }
    }
}

#[test]
fn every_domain_checks_clean_has_a_readme_and_every_instance_simulates_legally() {
    let dirs = domain_dirs();
    let names: Vec<String> = dirs
        .iter()
        .map(|d| d.file_name().unwrap().to_string_lossy().to_string())
        .collect();
    for want in [
        "triangle-tireworld",
        "exploding-blocksworld",
        "crossing-traffic",
        "elevators",
        "cranfield",
        "table-clearing",
        "cleaning",
    ] {
        assert!(names.iter().any(|n| n == want), "domains/{want} is missing");
    }
    let mut instances = 0;
    for dir in &dirs {
        assert!(
            dir.join("README.md").is_file(),
            "{} has no README",
            dir.display()
        );
        let files = relplan_task::load::files(std::slice::from_ref(dir)).unwrap();
        let report = frontend::check_files(&files, &CheckOptions { warnings: true }).unwrap();
        assert!(
            report.diags.items.is_empty(),
            "{}: {:?}",
            dir.display(),
            report.diags.items
        );
        let mut names: Vec<String> = report
            .model
            .instances
            .iter()
            .map(|i| i.name.clone())
            .collect();
        names.extend(
            report
                .ppddl
                .problems
                .iter()
                .map(|p| p.problem.name.name.clone()),
        );
        assert!(names.len() >= 4, "{}: too few instances", dir.display());
        for name in names {
            let t = load(std::slice::from_ref(dir), Some(&name))
                .unwrap_or_else(|e| panic!("{name}: {e}"));
            let mut sim = Simulator::new(&t);
            let mut policy = RandomBool::new();
            let mut r = rng(7);
            let h = t.horizon.unwrap_or(40).min(60);
            for _ in 0..2 {
                let mut s = t.init.clone();
                let mut a = t.noop();
                for k in 0..h {
                    policy.act(&mut sim, &s, h - k, &mut r, &mut a);
                    sim.step_checked(&s, &a, &mut r)
                        .unwrap_or_else(|e| panic!("{name}: {e:?}"));
                    s.copy_from_slice(&sim.next);
                }
            }
            instances += 1;
        }
    }
    assert!(instances >= 70, "{instances}");
}

// ---------------------------------------------------------------- tireworld

/// The `(pred a b)` atoms of a PPDDL problem file, found by scanning.
fn atoms(text: &str, pred: &str) -> BTreeSet<Vec<String>> {
    let mut out = BTreeSet::new();
    let pat = format!("({pred} ");
    let mut rest = text;
    while let Some(i) = rest.find(&pat) {
        rest = &rest[i + pat.len()..];
        let end = rest.find(')').unwrap();
        let args: Vec<String> = rest[..end].split_whitespace().map(String::from).collect();
        // Problem atoms only, not the domain's declarations.
        if args.iter().all(|a| !a.starts_with('?') && a != "-") {
            out.insert(args);
        }
    }
    out
}

#[test]
fn tireworld_layouts_are_those_of_the_ippc_2008_problems() {
    // Our generator is written from the layout's description; the IPPC 2008
    // files p01-p10 are triangles of sizes 1-10 and an independent source.
    for n in 1..=10 {
        let text = std::fs::read_to_string(corpus(&format!(
            "ppddl/ippc2008/triangle-tireworld/p{n:02}.pddl"
        )))
        .unwrap();
        let spec = domains::tireworld::Spec::new(n);
        let name = |(i, j): (usize, usize)| format!("l-{i}-{j}");
        let mut ours: BTreeSet<Vec<String>> = domains::tireworld::roads(&spec)
            .into_iter()
            .map(|(a, b)| vec![name(a), name(b)])
            .collect();
        if n == 5 {
            // IPPC 2008's p05 alone departs from the regular layout: it
            // lacks the road l-3-5 -> l-2-6 and the spare at l-6-2, which
            // every other size has at those places. Ours stays regular.
            assert!(ours.remove(&vec!["l-3-5".to_string(), "l-2-6".to_string()]));
        }
        assert_eq!(ours, atoms(&text, "road"), "roads of size {n}");
        let mut ours: BTreeSet<Vec<String>> = domains::tireworld::spares(&spec)
            .into_iter()
            .map(|a| vec![name(a)])
            .collect();
        if n == 5 {
            assert!(ours.remove(&vec!["l-6-2".to_string()]));
        }
        assert_eq!(ours, atoms(&text, "spare-in"), "spares of size {n}");
        assert!(text.contains(&format!("(vehicle-at l-1-{})", 2 * n + 1)));
    }
}

#[test]
fn tireworld_flat_tire_probability_is_a_non_fluent() {
    for (inst, p) in [
        ("triangle_tireworld_1", 0.5),
        ("triangle_tireworld_vmin_1", 0.35),
        ("triangle_tireworld_vmin_2", 0.35),
    ] {
        let t = task("triangle-tireworld", inst);
        let mut sim = Simulator::new(&t);
        let mut a = t.noop();
        a[t.action_index("move-car(l-1-1, l-1-2)").unwrap()] = 1.0;
        let outs = sim.outcomes(&t.init, &a, 100).unwrap();
        let flat = t
            .state
            .iter()
            .position(|f| f.name == "not-flattire")
            .unwrap();
        let p_flat: f64 = outs
            .iter()
            .filter(|o| o.next[flat] == 0.0)
            .map(|o| o.prob)
            .sum();
        assert!((p_flat - p).abs() < 1e-12, "{inst}: {p_flat}");
    }
    // Horizons grow with the triangle: the long way round is 2(m - 1)
    // moves, each of which may need a load and a change.
    assert_eq!(
        task("triangle-tireworld", "triangle_tireworld_10").horizon,
        Some(120)
    );
    assert_eq!(
        task("triangle-tireworld", "triangle_tireworld_2").horizon,
        Some(40)
    );
}

/// An RDDL encoding and a PPDDL encoding of the same domain, stepped side
/// by side: in every state the RDDL instance reaches (up to a bound), an
/// action is legal in one iff it is applicable in the other, and its
/// outcomes (over the fluents both share) have the same probabilities. The
/// PPDDL side is the reference semantics, computed on the PPDDL tree.
fn encodings_agree(domain: &str, rddl: &str, ppddl: &str, max_states: usize) {
    let dir = root().join("domains").join(domain);
    let files = relplan_task::load::files(std::slice::from_ref(&dir)).unwrap();
    let report = frontend::check_files(&files, &CheckOptions::default()).unwrap();
    let m = report
        .ppddl
        .problems
        .iter()
        .find(|p| p.problem.name.name == ppddl)
        .unwrap();
    let sem = Semantics::new(m);
    let t = task(domain, rddl);
    let mut sim = Simulator::new(&t);
    let ident = |s: &str| s.to_string();
    // Every ground atom by its RDDL-style name.
    let mut atom_of: HashMap<String, GAtom> = HashMap::new();
    for (pi, p) in m.preds.iter().enumerate() {
        let n = m.objects.len();
        let arity = p.params.len();
        let mut args = vec![0usize; arity];
        loop {
            let a: GAtom = (pi, args.clone());
            atom_of.insert(sem.atom_name(&a, &ident), a);
            let mut k = 0;
            while k < arity {
                args[k] += 1;
                if args[k] < n {
                    break;
                }
                args[k] = 0;
                k += 1;
            }
            if k == arity {
                break;
            }
        }
    }
    let fluents: BTreeSet<&str> = t.state.iter().map(|f| f.name.as_str()).collect();
    // Atoms of predicates that never change (RDDL non-fluents, folded into
    // the grounded task) come from PPDDL's initial state.
    let statics: State = sem
        .initial_state()
        .into_iter()
        .filter(|a| !fluents.contains(sem.atom_name(a, &ident).as_str()))
        .collect();
    let to_ppddl = |s: &[f64]| -> State {
        let mut st: State = t
            .state
            .iter()
            .zip(s)
            .filter(|(f, &v)| v != 0.0 && f.name != "goal-reward-received")
            .map(|(f, _)| {
                atom_of
                    .get(&f.name)
                    .unwrap_or_else(|| panic!("{} has no PPDDL atom", f.name))
                    .clone()
            })
            .collect();
        st.extend(statics.iter().cloned());
        st
    };
    let names = |s: &State| -> Vec<String> {
        let mut v: Vec<String> = s
            .iter()
            .map(|a| sem.atom_name(a, &ident))
            .filter(|n| fluents.contains(n.as_str()))
            .collect();
        v.sort();
        v
    };
    // PPDDL's initial state has the atoms RDDL gets from defaults.
    assert_eq!(names(&to_ppddl(&t.init)), names(&sem.initial_state()));
    let actions = sem.ground_actions();
    let mut seen: HashMap<Vec<u64>, ()> = HashMap::new();
    let mut queue = vec![t.init.clone()];
    seen.insert(t.init.iter().map(|x| x.to_bits()).collect(), ());
    let mut compared = 0;
    while let Some(s) = queue.pop() {
        let ps = to_ppddl(&s);
        if sem.goal_holds(&ps) {
            continue; // PPDDL ends the episode here
        }
        for a in &actions {
            let an = sem.action_name(a, &ident);
            let applicable = sem.applicable(a, &ps);
            let Some(i) = t.action_index(&an) else {
                assert!(!applicable, "{an} is applicable but not an RDDL action");
                continue;
            };
            let mut acts = t.noop();
            acts[i] = 1.0;
            let legal = sim.check_actions(&s, &acts).is_ok();
            assert_eq!(legal, applicable, "{an} in {:?}", names(&ps));
            if !legal {
                continue;
            }
            let mut theirs: BTreeMap<Vec<String>, f64> = BTreeMap::new();
            for o in sem.outcomes(a, &ps, 10_000).unwrap() {
                *theirs.entry(names(&o.apply(&ps))).or_default() += o.prob;
                // Every action costs 1 in both encodings.
                assert_eq!(o.reward, -1.0);
            }
            let mut ours: BTreeMap<Vec<String>, f64> = BTreeMap::new();
            for o in sim.outcomes(&s, &acts, 10_000).unwrap() {
                assert_eq!(o.reward, -1.0, "{an}");
                *ours.entry(names(&to_ppddl(&o.next))).or_default() += o.prob;
                let key: Vec<u64> = o.next.iter().map(|x| x.to_bits()).collect();
                if seen.len() < max_states && !seen.contains_key(&key) {
                    seen.insert(key, ());
                    queue.push(o.next.clone());
                }
            }
            assert_eq!(
                ours.keys().collect::<Vec<_>>(),
                theirs.keys().collect::<Vec<_>>(),
                "{an}"
            );
            for (k, p) in &ours {
                assert!((p - theirs[k]).abs() < 1e-9, "{an}: {p} vs {}", theirs[k]);
            }
            compared += 1;
        }
    }
    assert!(compared > 20, "{compared}");
}

#[test]
fn tireworld_rddl_and_ppddl_agree() {
    encodings_agree(
        "triangle-tireworld",
        "triangle_tireworld_1",
        "triangle-tireworld-p1",
        5000,
    );
    encodings_agree(
        "triangle-tireworld",
        "triangle_tireworld_2",
        "triangle-tireworld-p2",
        3000,
    );
    encodings_agree(
        "triangle-tireworld",
        "triangle_tireworld_vmin_2",
        "triangle-tireworld-vmin-p2",
        3000,
    );
}

// ------------------------------------------------------ exploding blocksworld

#[test]
fn exploding_blocksworld_rddl_and_ppddl_agree() {
    encodings_agree(
        "exploding-blocksworld",
        "exploding_blocksworld_3_s1",
        "exploding-blocksworld-3-s1",
        5000,
    );
    encodings_agree(
        "exploding-blocksworld",
        "exploding_blocksworld_4_s1",
        "exploding-blocksworld-4-s1",
        3000,
    );
}

fn index(t: &GroundTask, name: &str) -> usize {
    t.state
        .iter()
        .position(|f| f.name == name)
        .unwrap_or_else(|| panic!("no fluent {name}"))
}

#[test]
fn an_explosion_destroys_what_is_beneath() {
    let t = task("exploding-blocksworld", "exploding_blocksworld_3_s1");
    let mut sim = Simulator::new(&t);
    // Three blocks alone on the table, b1 in the hand.
    let mut s = vec![0.0; t.state.len()];
    for b in ["b2", "b3"] {
        s[index(&t, &format!("on-table({b})"))] = 1.0;
        s[index(&t, &format!("clear({b})"))] = 1.0;
    }
    s[index(&t, "clear(b1)")] = 1.0;
    s[index(&t, "holding(b1)")] = 1.0;
    let put = |name: &str| {
        let mut a = t.noop();
        a[t.action_index(name).unwrap()] = 1.0;
        a
    };
    let prob = |outs: &[relplan_task::sim::Outcome], f: &str| -> f64 {
        let i = index(&t, f);
        outs.iter()
            .filter(|o| o.next[i] != 0.0)
            .map(|o| o.prob)
            .sum()
    };
    // On a block: detonates with 0.1, destroying that block and nothing else.
    let outs = sim.outcomes(&s, &put("put-on-block(b1, b2)"), 100).unwrap();
    assert_eq!(outs.len(), 2);
    assert!((prob(&outs, "destroyed(b2)") - 0.1).abs() < 1e-12);
    assert!((prob(&outs, "detonated(b1)") - 0.1).abs() < 1e-12);
    for o in &outs {
        let d = o.next[index(&t, "destroyed(b2)")];
        assert_eq!(d, o.next[index(&t, "detonated(b1)")], "the same draw");
        assert_eq!(o.next[index(&t, "destroyed(b3)")], 0.0);
        assert_eq!(o.next[index(&t, "table-destroyed")], 0.0);
        assert_eq!(o.next[index(&t, "on(b1, b2)")], 1.0);
    }
    // On the table: 0.4, destroying the table.
    let outs = sim.outcomes(&s, &put("put-down(b1)"), 100).unwrap();
    assert!((prob(&outs, "table-destroyed") - 0.4).abs() < 1e-12);
    // A block detonates once at most.
    s[index(&t, "detonated(b1)")] = 1.0;
    let outs = sim.outcomes(&s, &put("put-down(b1)"), 100).unwrap();
    assert_eq!(outs.len(), 1);
    assert_eq!(prob(&outs, "table-destroyed"), 0.0);
    // A destroyed block takes nothing, and a destroyed table neither.
    s[index(&t, "destroyed(b2)")] = 1.0;
    s[index(&t, "table-destroyed")] = 1.0;
    assert!(sim.check_actions(&s, &put("put-on-block(b1, b2)")).is_err());
    assert!(sim.check_actions(&s, &put("put-down(b1)")).is_err());
    assert!(sim.check_actions(&s, &put("put-on-block(b1, b3)")).is_ok());
}

#[test]
fn exploding_blocksworld_sizes_include_ippc_2008_problem_5() {
    let text = std::fs::read_to_string(corpus("ppddl/ippc2008/ex-blocksworld/p05.pddl")).unwrap();
    let objects = text.split("(:objects").nth(1).unwrap();
    let objects = &objects[..objects.find('-').unwrap()];
    let n = objects.split_whitespace().count();
    assert_eq!(n, 7);
    let t = task(
        "exploding-blocksworld",
        &format!("exploding_blocksworld_{n}_s1"),
    );
    assert_eq!(
        t.state
            .iter()
            .filter(|f| f.name.starts_with("clear("))
            .count(),
        n
    );
    for n in 3..=10 {
        task(
            "exploding-blocksworld",
            &format!("exploding_blocksworld_{n}_s1"),
        );
    }
}

// -------------------------------------------------- operators, exogenous effects

/// Checks that every cpf of the domain is a chain of operators, "if
/// <conjunction of literals> then <outcome of the head literal>", ending in
/// persistence; returns (boolean predicates, actions, operators, operators
/// that name no action).
fn operator_form(path: &Path) -> (usize, usize, usize, usize) {
    use relplan_front::syntax::ast::{AggOp, BinOp, Block, DistKind, ExprKind, FluentKind, UnOp};
    let text = std::fs::read_to_string(path).unwrap();
    let mut sources = relplan_front::source::SourceMap::new();
    let id = sources.add(path.display().to_string(), text.clone());
    let mut diags = relplan_front::diag::Diagnostics::default();
    let file = relplan_front::syntax::parser::parse_file(id, &text, &mut diags);
    assert!(diags.items.is_empty());
    let Some(Block::Domain(d)) = file.blocks.first() else {
        panic!("no domain")
    };
    let actions: BTreeSet<&str> = d
        .pvariables
        .iter()
        .filter(|p| p.kind == FluentKind::Action)
        .map(|p| p.name.name.as_str())
        .collect();
    let predicates = d
        .pvariables
        .iter()
        .filter(|p| {
            p.range.name == "bool" && matches!(p.kind, FluentKind::State | FluentKind::NonFluent)
        })
        .count();
    // A conjunction of literals: fluents, negated fluents, existentials over
    // conjunctions, and object comparisons. Returns whether it names an action.
    fn conj(e: &relplan_front::syntax::ast::Expr, actions: &BTreeSet<&str>) -> bool {
        match &e.kind {
            ExprKind::Binary(BinOp::And, a, b) => conj(a, actions) | conj(b, actions),
            ExprKind::Unary(UnOp::Not, a) => conj(a, actions),
            ExprKind::PVar(p) => actions.contains(p.name.name.as_str()),
            ExprKind::Aggregation {
                op: AggOp::Exists,
                body,
                ..
            } => conj(body, actions),
            ExprKind::Binary(BinOp::Eq | BinOp::Neq, a, b) => {
                assert!(matches!(a.kind, ExprKind::Var(_)) && matches!(b.kind, ExprKind::Var(_)));
                false
            }
            other => panic!("not a literal: {other:?}"),
        }
    }
    let (mut ops, mut exogenous) = (0, 0);
    for c in &d.cpfs {
        let mut e = &c.expr;
        loop {
            match &e.kind {
                ExprKind::If {
                    cond,
                    then,
                    otherwise,
                } => {
                    if !conj(cond, &actions) {
                        exogenous += 1;
                    }
                    assert!(
                        matches!(
                            then.kind,
                            ExprKind::Bool(_)
                                | ExprKind::Dist {
                                    kind: DistKind::Bernoulli,
                                    ..
                                }
                        ),
                        "{}: outcome {:?}",
                        c.head.name.name,
                        then.kind
                    );
                    ops += 1;
                    e = otherwise;
                }
                ExprKind::PVar(p) => {
                    assert_eq!(p.name.name, c.head.name.name, "persistence");
                    assert!(!p.primed);
                    break;
                }
                other => panic!("{}: not an operator chain: {other:?}", c.head.name.name),
            }
        }
    }
    (predicates, actions.len(), ops, exogenous)
}

#[test]
fn crossing_and_elevators_are_written_as_operators() {
    let (p, a, o, x) = operator_form(&root().join("domains/elevators/domain.rddl"));
    // The thesis's table (§5.3.1): 10 predicates, 4 actions, 17 operators.
    assert_eq!((p, a, o), (10, 4, 17));
    // Operators that name no action: boarding and getting out follow from
    // the elevator's state (2 + 2 + 2 + 2), among them the two arrivals.
    assert_eq!(x, 8);
    let (p, a, o, x) = operator_form(&root().join("domains/crossing-traffic/domain.rddl"));
    assert_eq!((p, a), (8, 4));
    // Run over, 4 arrivals, 4 departures; cars enter, move in, move on.
    assert_eq!((o, x), (12, 4));
}

#[test]
fn cars_enter_at_the_east_end_and_move_west() {
    // Size 4: lanes y2 and y3, entering at x4. A car at (x4, y2), the robot
    // at the start (x4, y1). Under noop the car moves to (x3, y2) for sure;
    // no car can enter at (x4, y2), which is taken; one enters at (x4, y3)
    // with probability 0.3.
    let t = task("crossing-traffic", "crossing_traffic_4");
    let mut sim = Simulator::new(&t);
    let mut s = t.init.clone();
    s[index(&t, "obstacle-at(x4, y2)")] = 1.0;
    let outs = sim.outcomes(&s, &t.noop(), 100).unwrap();
    assert_eq!(outs.len(), 2);
    for o in &outs {
        let on: Vec<&str> = t
            .state
            .iter()
            .zip(&o.next)
            .filter(|(_, &v)| v != 0.0)
            .map(|(f, _)| f.name.as_str())
            .collect();
        if (o.prob - 0.3).abs() < 1e-12 {
            assert_eq!(
                on,
                [
                    "robot-at(x4, y1)",
                    "obstacle-at(x3, y2)",
                    "obstacle-at(x4, y3)"
                ]
            );
        } else {
            assert!((o.prob - 0.7).abs() < 1e-12);
            assert_eq!(on, ["robot-at(x4, y1)", "obstacle-at(x3, y2)"]);
        }
    }
    // The robot shares a cell with a car: it cannot move and is gone next.
    let mut s = t.init.clone();
    s[index(&t, "obstacle-at(x4, y1)")] = 1.0;
    let mut north = t.noop();
    north[t.action_index("move-north").unwrap()] = 1.0;
    let outs = sim.outcomes(&s, &north, 100).unwrap();
    for o in &outs {
        assert!(t
            .state
            .iter()
            .zip(&o.next)
            .all(|(f, &v)| !(f.name.starts_with("robot-at") && v != 0.0)));
    }
    // The goal is reachable: value iteration does better than the -1 per
    // step a robot that never gets there pays.
    let t = task("crossing-traffic", "crossing_traffic_3");
    let vi = ValueIteration::solve(&t, &Limits::default()).unwrap();
    assert!(vi.initial_value(40) > -10.0, "{}", vi.initial_value(40));
}

#[test]
fn people_arrive_on_each_floor_and_ride_to_the_end() {
    let t = task("elevators", "elevators_3");
    let mut sim = Simulator::new(&t);
    // From the start, under noop: arrivals up on f0 (0.3) and f1 (0.1),
    // down on f1 and f2 (0.15 each); nothing else changes.
    let outs = sim.outcomes(&t.init, &t.noop(), 1000).unwrap();
    assert_eq!(outs.len(), 16);
    let marg = |outs: &[relplan_task::sim::Outcome], f: &str| -> f64 {
        let i = index(&t, f);
        outs.iter()
            .filter(|o| o.next[i] != 0.0)
            .map(|o| o.prob)
            .sum()
    };
    for (f, p) in [
        (
            "person-waiting-up(f0)",
            domains::elevators::ARRIVE_GROUND_UP,
        ),
        ("person-waiting-up(f1)", domains::elevators::ARRIVE_UP),
        ("person-waiting-up(f2)", 0.0),
        ("person-waiting-down(f0)", 0.0),
        ("person-waiting-down(f1)", domains::elevators::ARRIVE_DOWN),
        ("person-waiting-down(f2)", domains::elevators::ARRIVE_DOWN),
    ] {
        assert!((marg(&outs, f) - p).abs() < 1e-12, "{f}");
    }
    // Someone waits to go up at f0; the elevator there opens upwards and
    // takes them.
    let mut s = t.init.clone();
    s[index(&t, "person-waiting-up(f0)")] = 1.0;
    let mut open = t.noop();
    open[t.action_index("open-door-going-up(e0)").unwrap()] = 1.0;
    sim.step_checked(&s, &open, &mut rng(1)).unwrap();
    let s1 = sim.next.clone();
    assert_eq!(s1[index(&t, "elevator-closed(e0)")], 0.0);
    let outs = sim.outcomes(&s1, &t.noop(), 1000).unwrap();
    assert!((marg(&outs, "person-in-elevator-going-up(e0)") - 1.0).abs() < 1e-12);
    assert_eq!(marg(&outs, "person-waiting-up(f0)"), 0.0);
    // Riding up: close, move, move; at the top floor they get out.
    let mut s = outs[0].next.clone();
    for a in [
        "close-door(e0)",
        "move-current-dir(e0)",
        "move-current-dir(e0)",
    ] {
        let mut act = t.noop();
        act[t.action_index(a).unwrap()] = 1.0;
        sim.step_checked(&s, &act, &mut rng(2)).unwrap();
        s = sim.next.clone();
    }
    assert_eq!(s[index(&t, "elevator-at-floor(e0, f2)")], 1.0);
    assert_eq!(s[index(&t, "elevator-at-floor(e0, f0)")], 0.0);
    let outs = sim.outcomes(&s, &t.noop(), 1000).unwrap();
    assert_eq!(marg(&outs, "person-in-elevator-going-up(e0)"), 0.0);
    // A second move at the top floor goes nowhere.
    let mut act = t.noop();
    act[t.action_index("move-current-dir(e0)").unwrap()] = 1.0;
    let outs = sim.outcomes(&s, &act, 1000).unwrap();
    assert!((marg(&outs, "elevator-at-floor(e0, f2)") - 1.0).abs() < 1e-12);
}

// ---------------------------------------------------------------- cranfield

#[test]
fn cranfield_optimal_values_follow_from_the_assembly_order() {
    // Goal reward 10, 0.1 per step until the faceplate is on. Deterministic:
    // the shortest assembly is 8 actions (4 pegs, separator, shaft,
    // pendulum, faceplate), so 10 - 0.8; one more to turn the peg upright,
    // take off the wrong separator or fasten the faceplate; one fewer
    // without the pendulum.
    for (inst, v) in [
        ("cranfield_det", 9.2),
        ("cranfield_exp4_peg", 9.1),
        ("cranfield_exp4_separator", 9.1),
        ("cranfield_exp5", 9.3),
        ("cranfield_fasten", 9.1),
    ] {
        let t = task("cranfield", inst);
        let vi = ValueIteration::solve(&t, &Limits::default()).unwrap();
        let got = vi.initial_value(t.horizon.unwrap() as u32);
        assert!((got - v).abs() < 1e-9, "{inst}: {got}");
    }
    // 60% success: the k-th success comes at try T with the negative
    // binomial probability C(T-1, 7) 0.6^8 0.4^(T-8); the reward comes at
    // step T + 1 <= 30, after T steps of cost. Whatever order the
    // constraints allow, every try is one action, so this is the optimum.
    let t = task("cranfield", "cranfield_noisy");
    let vi = ValueIteration::solve(&t, &Limits::default()).unwrap();
    let choose =
        |n: u64, k: u64| -> f64 { (0..k).map(|i| (n - i) as f64 / (i + 1) as f64).product() };
    let (mut v, mut done) = (0.0, 0.0);
    for big_t in 8..=29u64 {
        let p = choose(big_t - 1, 7) * 0.6f64.powi(8) * 0.4f64.powi(big_t as i32 - 8);
        v += p * (10.0 - 0.1 * big_t as f64);
        done += p;
    }
    v -= (1.0 - done) * 3.0;
    let got = vi.initial_value(30);
    assert!((got - v).abs() < 1e-9, "{got} vs {v}");
    // Out of order, nothing happens: the faceplate first, the separator
    // before the square pegs, the pendulum before the shaft.
    let t = task("cranfield", "cranfield_det");
    let mut sim = Simulator::new(&t);
    for a in [
        "place-faceplate(front-faceplate)",
        "place-separator(separator1)",
        "place-pendulum(pendulum1)",
    ] {
        let mut act = t.noop();
        act[t.action_index(a).unwrap()] = 1.0;
        let outs = sim.outcomes(&t.init, &act, 10).unwrap();
        assert_eq!(outs.len(), 1);
        assert_eq!(outs[0].next, t.init, "{a}");
    }
}

// ----------------------------------------------------------- table clearing

#[test]
fn table_clearing_rewards_follow_the_thesis() {
    // Three objects (a plate, a cup, cutlery): the cup on the plate and the
    // cutlery on the cup are stable, then one pile is carried:
    // 3 actions at -0.05, -1 for the pile, +5 when clear = 3.85. Carrying
    // three piles at once would give 5 - 0.05 - 3 = 1.95.
    let t = task("table-clearing", "table_clearing_ch4_3");
    let vi = ValueIteration::solve(&t, &Limits::default()).unwrap();
    assert!(
        (vi.initial_value(40) - 3.85).abs() < 1e-9,
        "{}",
        vi.initial_value(40)
    );
    // Four: plate2 on plate1 first, one more action: 3.8.
    let t4 = task("table-clearing", "table_clearing_ch4_4");
    let vi = ValueIteration::solve(&t4, &Limits::default()).unwrap();
    assert!(
        (vi.initial_value(40) - 3.8).abs() < 1e-9,
        "{}",
        vi.initial_value(40)
    );
    // A plate on a cup is unstable: carried, it falls with probability 0.5
    // and breaks, costing 5 on the next step and leaving the table
    // uncleared for good.
    let mut sim = Simulator::new(&t);
    let mut act = t.noop();
    act[t.action_index("put-on(plate1, cup1)").unwrap()] = 1.0;
    sim.step_checked(&t.init, &act, &mut rng(1)).unwrap();
    let s = sim.next.clone();
    let mut carry = t.noop();
    carry[t.action_index("move-stacks").unwrap()] = 1.0;
    let outs = sim.outcomes(&s, &carry, 100).unwrap();
    assert_eq!(outs.len(), 2);
    for o in &outs {
        assert!((o.prob - 0.5).abs() < 1e-12);
        // Two piles carried (plate-on-cup, cutlery), one action.
        assert!((o.reward - (-0.05 - 2.0)).abs() < 1e-12);
        let broken = o.next[index(&t, "broken(plate1)")] != 0.0;
        assert_eq!(o.next[index(&t, "on-table(plate1)")] != 0.0, broken);
        assert_eq!(o.next[index(&t, "in-kitchen(cup1)")], 1.0);
        let mut s2 = o.next.clone();
        let r = sim.step_checked(&s2, &t.noop(), &mut rng(2)).unwrap();
        if broken {
            assert!((r - -5.0).abs() < 1e-12, "{r}");
            s2 = sim.next.clone();
            let r = sim.step_checked(&s2, &t.noop(), &mut rng(3)).unwrap();
            assert_eq!(r, 0.0, "no goal reward, ever");
        } else {
            assert!((r - 5.0).abs() < 1e-12, "{r}");
        }
    }
}

#[test]
fn other_agents_bring_and_take_tableware() {
    // Chapter 5 version, 4 objects: plate1 and cup1 on the table, cutlery1
    // and plate2 away. Under noop, each away object arrives with 0.3 and
    // each lone object on the table is taken with 0.1, independently.
    let t = task("table-clearing", "table_clearing_ch5_4");
    let mut sim = Simulator::new(&t);
    let outs = sim.outcomes(&t.init, &t.noop(), 1000).unwrap();
    assert_eq!(outs.len(), 16);
    let marg = |f: &str| -> f64 {
        let i = index(&t, f);
        outs.iter()
            .filter(|o| o.next[i] != 0.0)
            .map(|o| o.prob)
            .sum()
    };
    assert!((marg("away(cutlery1)") - 0.7).abs() < 1e-12);
    assert!((marg("on-table(plate2)") - 0.3).abs() < 1e-12);
    assert!((marg("in-kitchen(plate1)") - 0.1).abs() < 1e-12);
    assert!((marg("on-table(cup1)") - 0.9).abs() < 1e-12);
    // The chapter 4 instances have no other agents.
    let t = task("table-clearing", "table_clearing_ch4_4");
    let outs = Simulator::new(&t).outcomes(&t.init, &t.noop(), 10).unwrap();
    assert_eq!(outs.len(), 1);
}

// ----------------------------------------------------------------- cleaning

#[test]
fn wiping_and_grouping_have_the_documented_outcomes() {
    let t = task("cleaning", "cleaning_2");
    let mut sim = Simulator::new(&t);
    // Both areas dirty, area1 medium, area2 small, nothing else.
    let mut s = vec![0.0; t.state.len()];
    for f in [
        "dirty(area1)",
        "dirty(area2)",
        "medium(area1)",
        "small(area2)",
    ] {
        s[index(&t, f)] = 1.0;
    }
    let act = |name: &str| {
        let mut a = t.noop();
        a[t.action_index(name).unwrap()] = 1.0;
        a
    };
    let dist = |outs: Vec<relplan_task::sim::Outcome>| -> BTreeMap<Vec<String>, f64> {
        let mut d = BTreeMap::new();
        for o in outs {
            let on: Vec<String> = t
                .state
                .iter()
                .zip(&o.next)
                .filter(|(_, &v)| v != 0.0)
                .map(|(f, _)| f.name.clone())
                .collect();
            let mut on = on;
            on.sort();
            *d.entry(on).or_insert(0.0) += o.prob;
        }
        d
    };
    let v = |x: &[&str]| {
        let mut v: Vec<String> = x.iter().map(|s| s.to_string()).collect();
        v.sort();
        v
    };
    // Wiping a medium area: cleaned 0.6, reduced to small 0.3, nothing 0.1.
    let d = dist(sim.outcomes(&s, &act("wipe(area1)"), 100).unwrap());
    let want = BTreeMap::from([
        (v(&["dirty(area2)", "medium(area1)", "small(area2)"]), 0.6),
        (
            v(&[
                "dirty(area1)",
                "dirty(area2)",
                "small(area1)",
                "small(area2)",
            ]),
            0.3,
        ),
        (
            v(&[
                "dirty(area1)",
                "dirty(area2)",
                "medium(area1)",
                "small(area2)",
            ]),
            0.1,
        ),
    ]);
    assert_eq!(
        d.keys().collect::<Vec<_>>(),
        want.keys().collect::<Vec<_>>()
    );
    for (k, p) in &want {
        assert!((d[k] - p).abs() < 1e-12, "{k:?}");
    }
    // Grouping area2's dirt onto area1 (they are near): 0.8, and area1
    // grows from medium to big.
    let d = dist(sim.outcomes(&s, &act("group(area2, area1)"), 100).unwrap());
    let done = v(&["dirty(area1)", "big(area1)", "small(area2)"]);
    assert!((d[&done] - 0.8).abs() < 1e-12, "{d:?}");
    // Areas are near their grid neighbours only: in a 4-area layout (2 x 2)
    // area1 and area4 are not near, and grouping them does nothing.
    let t4 = task("cleaning", "cleaning_4");
    let near: Vec<&str> = t4
        .state
        .iter()
        .map(|f| f.name.as_str())
        .filter(|n| n.starts_with("near"))
        .collect();
    assert!(near.is_empty(), "near is a non-fluent, folded in");
    let (areas, pairs) = domains::cleaning::layout(&domains::cleaning::Spec { areas: 4, seed: 1 });
    assert_eq!(areas.len(), 4);
    let pairs: BTreeSet<(usize, usize)> = pairs.into_iter().collect();
    let want: BTreeSet<(usize, usize)> = [
        (0, 1),
        (1, 0),
        (0, 2),
        (2, 0),
        (1, 3),
        (3, 1),
        (2, 3),
        (3, 2),
    ]
    .into_iter()
    .collect();
    assert_eq!(pairs, want);
    // Value iteration solves the small layouts, and beats doing nothing.
    let vi = ValueIteration::solve(&t, &Limits::default()).unwrap();
    let h = t.horizon.unwrap() as u32;
    assert!(vi.initial_value(h) > -2.0 * h as f64);
}

// ---------------------------------------------------------------- generate

// ------------------------------------------------------------- NDR rules

fn rules(path: &Path) -> relplan_front::ndr::RuleFile {
    let text = std::fs::read_to_string(path).unwrap();
    let mut diags = relplan_front::diag::Diagnostics::default();
    let mut sources = relplan_front::source::SourceMap::new();
    let id = sources.add(path.display().to_string(), text.clone());
    let f = relplan_front::ndr::parse_file(id, &text, &mut diags);
    relplan_front::ndr::check::check(&f, &mut diags);
    assert!(diags.items.is_empty(), "{:?}", diags.items);
    f
}

#[test]
fn cleaning_rules_and_rddl_agree_on_every_state() {
    // Every state of two near areas (each dirty or not, of one size, at
    // most one of scattered and traversal: 18 each) and every action: the
    // NDR rules' distribution equals the RDDL simulator's.
    let f = rules(&root().join("domains/cleaning/cleaning.rules"));
    let t = task("cleaning", "cleaning_2");
    let mut sim = Simulator::new(&t);
    let objects = vec!["area1".to_string(), "area2".to_string()];
    let statics: Vec<(String, Vec<String>)> = vec![
        ("near".into(), vec!["area1".into(), "area2".into()]),
        ("near".into(), vec!["area2".into(), "area1".into()]),
    ];
    let parse = |name: &str| -> (String, Vec<String>) {
        let (p, args) = relplan_learn::experience::split_literal(name);
        (p.to_string(), args.into_iter().map(String::from).collect())
    };
    let area_states: Vec<Vec<&str>> = {
        let mut v = Vec::new();
        for dirty in [false, true] {
            for size in ["small", "medium", "big"] {
                for extra in [None, Some("scattered"), Some("traversal")] {
                    let mut s = vec![size];
                    if dirty {
                        s.push("dirty");
                    }
                    s.extend(extra);
                    v.push(s);
                }
            }
        }
        v
    };
    let mut compared = 0;
    for a1 in &area_states {
        for a2 in &area_states {
            let mut s = vec![0.0; t.state.len()];
            for (area, fl) in [("area1", a1), ("area2", a2)] {
                for f in fl.iter() {
                    s[index(&t, &format!("{f}({area})"))] = 1.0;
                }
            }
            let to_ndr = |v: &[f64]| -> relplan_front::ndr::semantics::NState {
                let mut st: relplan_front::ndr::semantics::NState = t
                    .state
                    .iter()
                    .zip(v)
                    .filter(|(_, &x)| x != 0.0)
                    .map(|(f, _)| parse(&f.name))
                    .collect();
                st.extend(statics.iter().cloned());
                st
            };
            let ns = to_ndr(&s);
            for a in t.actions.iter().map(|a| a.name.clone()) {
                let mut acts = t.noop();
                acts[t.action_index(&a).unwrap()] = 1.0;
                let mut ours: BTreeMap<Vec<(String, Vec<String>)>, f64> = BTreeMap::new();
                for o in sim.outcomes(&s, &acts, 100).unwrap() {
                    *ours
                        .entry(to_ndr(&o.next).into_iter().collect())
                        .or_default() += o.prob;
                }
                let mut theirs: BTreeMap<Vec<(String, Vec<String>)>, f64> = BTreeMap::new();
                for (p, n) in
                    relplan_front::ndr::semantics::transition(&f, &ns, &parse(&a), &objects)
                {
                    *theirs.entry(n.into_iter().collect()).or_default() += p;
                }
                assert_eq!(
                    ours.keys().collect::<Vec<_>>(),
                    theirs.keys().collect::<Vec<_>>(),
                    "{a} in {a1:?} {a2:?}"
                );
                for (k, p) in &ours {
                    assert!((p - theirs[k]).abs() < 1e-9, "{a}: {p} vs {}", theirs[k]);
                }
                compared += 1;
            }
        }
    }
    assert_eq!(compared, 18 * 18 * 6);
}

#[test]
fn ndr_rules_print_as_libprada_writes_them_and_parse_back() {
    for p in [
        "domains/cleaning/cleaning.rules",
        "tests/data/ok/blocks.rules",
    ] {
        let f = rules(&root().join(p));
        let printed = relplan_front::ndr::print(&f);
        let mut diags = relplan_front::diag::Diagnostics::default();
        let mut sources = relplan_front::source::SourceMap::new();
        let id = sources.add("printed", printed.clone());
        let g = relplan_front::ndr::parse_file(id, &printed, &mut diags);
        assert!(diags.items.is_empty());
        assert_eq!(
            relplan_front::ndr::shape(&f),
            relplan_front::ndr::shape(&g),
            "{p}"
        );
        assert_eq!(
            printed,
            relplan_front::ndr::print(&g),
            "printing is idempotent"
        );
    }
    let f = rules(&root().join("domains/cleaning/cleaning.rules"));
    assert_eq!(f.rules.len(), 9);
    assert!(f.rules[0].is_default());
}

#[test]
fn a_rule_covers_only_with_a_unique_deictic_binding() {
    // puton(X) needs block(X), clear(X) and exactly one Y with inhand(Y).
    let f = rules(&root().join("tests/data/ok/blocks.rules"));
    let atom = |p: &str, args: &[&str]| {
        (
            p.to_string(),
            args.iter().map(|s| s.to_string()).collect::<Vec<_>>(),
        )
    };
    let objects: Vec<String> = ["a", "b", "c"].map(String::from).to_vec();
    let mut s: relplan_front::ndr::semantics::NState = [
        atom("block", &["a"]),
        atom("clear", &["a"]),
        atom("inhand", &["b"]),
    ]
    .into();
    let act = atom("puton", &["a"]);
    let out = relplan_front::ndr::semantics::transition(&f, &s, &act, &objects);
    assert_eq!(out.len(), 2);
    assert!((out[0].0 - 0.71).abs() < 1e-12);
    assert!(out[0].1.contains(&atom("on", &["b", "a"])));
    assert!(out[0].1.contains(&atom("upright", &["b"])));
    assert!(!out[0].1.contains(&atom("inhand", &["b"])));
    assert!((out[1].0 - 0.29).abs() < 1e-12);
    assert_eq!(out[1].1, s, "noise changes nothing");
    // Two objects in hand: no unique Y, so the default rule: no change.
    s.insert(atom("inhand", &["c"]));
    let out = relplan_front::ndr::semantics::transition(&f, &s, &act, &objects);
    assert_eq!(out, vec![(1.0, s.clone())]);
    // Y may not be X itself: with only a in hand, nothing covers.
    let s: relplan_front::ndr::semantics::NState = [
        atom("block", &["a"]),
        atom("clear", &["a"]),
        atom("inhand", &["a"]),
    ]
    .into();
    assert!(relplan_front::ndr::semantics::covering(&f, &s, &act, &objects).is_empty());
}

#[test]
fn per_object_rules_apply_to_every_object_at_once() {
    use relplan_front::ndr::semantics::{covered_transition, Part};
    let f = rules(&root().join("tests/data/ok/carry.rules"));
    let atom = |p: &str, args: &[&str]| {
        (
            p.to_string(),
            args.iter().map(|s| s.to_string()).collect::<Vec<_>>(),
        )
    };
    let objects: Vec<String> = ["a", "b", "c"].map(String::from).to_vec();
    // a pile b-on-a on the table; c already in the kitchen.
    let s: relplan_front::ndr::semantics::NState = [
        atom("on-table", &["a"]),
        atom("bottom", &["a"]),
        atom("on-table", &["b"]),
        atom("on", &["b", "a"]),
        atom("in-kitchen", &["c"]),
    ]
    .into();
    let (parts, out) = covered_transition(&f, &s, &atom("move-stacks", &[]), &objects);
    // The action's own rule, then a, b and c: a's and b's rules, none for c.
    assert_eq!(
        parts,
        vec![
            Part::Rule(1),
            Part::Rule(2),
            Part::Rule(3),
            Part::EachDefault
        ]
    );
    // a always reaches the kitchen and moved() always holds; b's three
    // outcomes (noise changes nothing) give three states.
    let a_moved = [
        atom("moved", &[]),
        atom("in-kitchen", &["a"]),
        atom("bottom", &["a"]),
        atom("in-kitchen", &["c"]),
    ];
    let carried: relplan_front::ndr::semantics::NState = a_moved
        .iter()
        .cloned()
        .chain([atom("in-kitchen", &["b"])])
        .collect();
    let fell: relplan_front::ndr::semantics::NState = a_moved
        .iter()
        .cloned()
        .chain([atom("on-table", &["b"]), atom("bottom", &["b"])])
        .collect();
    let stayed: relplan_front::ndr::semantics::NState = a_moved
        .iter()
        .cloned()
        .chain([atom("on-table", &["b"]), atom("on", &["b", "a"])])
        .collect();
    assert_eq!(out.len(), 3, "{out:?}");
    let p = |n: &relplan_front::ndr::semantics::NState| {
        out.iter()
            .filter(|(_, m)| m == n)
            .map(|(p, _)| *p)
            .sum::<f64>()
    };
    assert!((p(&carried) - 0.5).abs() < 1e-12);
    assert!((p(&fell) - 0.3).abs() < 1e-12);
    assert!((p(&stayed) - 0.2).abs() < 1e-12);
    // A planner's approximation drops each object's unlikely outcomes (b's
    // noise, 0.2, below 0.25) and scales the rest: 0.5 and 0.3 of 0.8.
    let (_, pruned) = relplan_front::ndr::semantics::covered_transition_pruned(
        &f,
        &s,
        &atom("move-stacks", &[]),
        &objects,
        0.25,
    );
    assert_eq!(pruned.len(), 2, "{pruned:?}");
    let q = |n: &relplan_front::ndr::semantics::NState| {
        pruned
            .iter()
            .filter(|(_, m)| m == n)
            .map(|(p, _)| *p)
            .sum::<f64>()
    };
    assert!((q(&carried) - 0.625).abs() < 1e-12);
    assert!((q(&fell) - 0.375).abs() < 1e-12);
    // Without per-object rules the action means what it always did.
    let mut own = f.clone();
    own.rules.retain(|r| r.action.args.is_empty());
    let (parts, out) = covered_transition(&own, &s, &atom("move-stacks", &[]), &objects);
    assert_eq!(parts, vec![Part::Rule(1)]);
    let mut moved = s.clone();
    moved.insert(atom("moved", &[]));
    assert_eq!(out, vec![(1.0, moved)]);
}
