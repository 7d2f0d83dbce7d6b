//! The PPDDL front end on the IPPC 2006/2008 corpus and on hand-written
//! inputs: parsing, round trips, checks, semantics and translation.

use relplan_front::diag::{Code, Diagnostics};
use relplan_front::ppddl::{ast, parse_file, printer};
use relplan_front::source::SourceMap;
use std::path::{Path, PathBuf};

/// The PPDDL corpus.
fn corpus() -> PathBuf {
    crate::common::corpus("ppddl")
}
const KNOWN_BAD: &str = "ippc2006/elevators/p07.pddl";

fn corpus_files() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = walk(&corpus());
    v.sort();
    assert!(v.len() > 300, "corpus not found at {}", corpus().display());
    v
}

fn walk(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            out.extend(walk(&p));
        } else if relplan_front::ppddl::is_ppddl(&p) {
            out.push(p);
        }
    }
    out
}

fn parse_text(name: &str, text: &str) -> (ast::PddlFile, Diagnostics, SourceMap) {
    let mut sources = SourceMap::new();
    let id = sources.add(name, text);
    let mut diags = Diagnostics::new();
    let f = parse_file(id, &sources.get(id).text.clone(), &mut diags);
    (f, diags, sources)
}

#[test]
fn corpus_parses_and_round_trips() {
    let mut n = 0;
    let mut failures = Vec::new();
    for p in corpus_files() {
        let rel = p
            .strip_prefix(corpus())
            .unwrap()
            .to_string_lossy()
            .to_string();
        if rel == KNOWN_BAD {
            continue;
        }
        let text = String::from_utf8_lossy(&std::fs::read(&p).unwrap()).to_string();
        let (f, diags, sources) = parse_text(&rel, &text);
        if diags.has_errors() {
            let msgs: Vec<String> = diags
                .items
                .iter()
                .map(|d| relplan_front::diag::short(d, &sources))
                .collect();
            failures.push(format!("{rel}: {}", msgs.join("\n")));
            continue;
        }
        assert!(!f.definitions.is_empty(), "{rel}: nothing parsed");
        let printed = printer::print_file(&f);
        let (g, d2, s2) = parse_text("printed", &printed);
        if d2.has_errors() {
            let msgs: Vec<String> = d2
                .items
                .iter()
                .map(|d| relplan_front::diag::short(d, &s2))
                .collect();
            panic!(
                "{rel}: printed text does not parse: {}\n{printed}",
                msgs.join("\n")
            );
        }
        assert_eq!(
            ast::shape(&f),
            ast::shape(&g),
            "{rel}: round trip changed the tree"
        );
        assert_eq!(
            printed,
            printer::print_file(&g),
            "{rel}: printing is not idempotent"
        );
        n += 1;
    }
    assert!(
        failures.is_empty(),
        "{} files fail:\n{}",
        failures.len(),
        failures.join("\n")
    );
    assert!(n >= 320, "only {n} files");
}

#[test]
fn known_bad_file_fails_at_line_33() {
    let p = corpus().join(KNOWN_BAD);
    let text = String::from_utf8_lossy(&std::fs::read(&p).unwrap()).to_string();
    let (_, diags, sources) = parse_text("p07.pddl", &text);
    let errs: Vec<_> = diags.items.iter().filter(|d| d.is_error()).collect();
    assert_eq!(errs.len(), 1, "{errs:?}");
    assert_eq!(errs[0].code, Code::Syntax);
    let (line, col) = sources
        .get(errs[0].span.file)
        .line_col(errs[0].span.lo as usize);
    assert_eq!((line, col), (33, 4));
    let short = relplan_front::diag::short(errs[0], &sources);
    assert!(short.contains("`07`"), "{short}");
}

/// Every folder of the corpus, checked as one set (as `rddl-check DIR`
/// does): no errors but the known-bad file's, no warnings, and every
/// problem resolved against a domain.
#[test]
fn corpus_checks_clean_by_folder() {
    let sets = relplan_front::frontend::collect_sets(&[corpus()]).unwrap();
    assert!(sets.len() >= 20);
    let mut problems = 0;
    for set in sets {
        let r = relplan_front::frontend::check_files(
            &set,
            &relplan_front::model::CheckOptions::default(),
        )
        .unwrap();
        for d in &r.diags.items {
            let short = relplan_front::diag::short(d, &r.sources);
            assert!(
                short.contains(KNOWN_BAD) && short.contains(":33:4:"),
                "{short}"
            );
        }
        problems += r.ppddl.problems.len();
    }
    assert!(problems >= 280, "only {problems} problems resolved");
}

// ---------------------------------------------------------------- semantics

use relplan_front::ppddl::check::ProblemModel;
use relplan_front::ppddl::semantics::{GAction, Semantics, State};
use relplan_front::ppddl::to_rddl::Translation;
use relplan_task::ground::GroundTask;
use relplan_task::sim::Simulator;
use std::collections::{BTreeMap, HashMap};

/// A problem, its translation and the grounded translation, with the maps
/// between PPDDL atoms/actions and RDDL fluent indices.
struct Pair<'m> {
    sem: Semantics<'m>,
    tr: Translation,
    task: GroundTask,
    state_index: HashMap<String, usize>,
    action_index: HashMap<String, usize>,
}

impl<'m> Pair<'m> {
    fn new(m: &'m ProblemModel, sources: &SourceMap) -> Pair<'m> {
        let (tr, rddl) = relplan_task::load::ppddl_to_rddl(m, &Default::default(), sources)
            .unwrap_or_else(|e| panic!("{}: {}", m.problem.name.name, e.message()));
        let task = relplan_task::ground::ground(&rddl.model, 0)
            .unwrap_or_else(|_| panic!("{}: does not ground", m.problem.name.name));
        let state_index = task
            .state
            .iter()
            .enumerate()
            .map(|(i, f)| (f.name.clone(), i))
            .collect();
        let action_index = task
            .actions
            .iter()
            .enumerate()
            .map(|(i, f)| (f.name.clone(), i))
            .collect();
        Pair {
            sem: Semantics::new(m),
            tr,
            task,
            state_index,
            action_index,
        }
    }

    fn pred(&self) -> impl Fn(&str) -> String + '_ {
        |p: &str| self.tr.predicates[p].clone()
    }

    fn act(&self) -> impl Fn(&str) -> String + '_ {
        |a: &str| self.tr.actions[a].clone()
    }

    /// The RDDL state of a PPDDL state (not yet at the goal).
    fn rddl_state(&self, s: &State) -> Vec<f64> {
        let mut v = vec![0.0; self.task.state.len()];
        let rename = self.pred();
        for a in s {
            if let Some(&i) = self.state_index.get(&self.sem.atom_name(a, &rename)) {
                v[i] = 1.0;
            }
        }
        v
    }

    fn rddl_action(&self, a: &GAction) -> Option<Vec<f64>> {
        let name = self.sem.action_name(a, &self.act());
        let i = *self.action_index.get(&name)?;
        let mut v: Vec<f64> = self.task.actions.iter().map(|f| f.default).collect();
        v[i] = 1.0;
        Some(v)
    }

    /// PPDDL's exact distribution over (RDDL next state, reward), goal
    /// reward and `goal-reached` included.
    fn ppddl_distribution(
        &self,
        s: &State,
        a: &GAction,
        limit: usize,
    ) -> Option<BTreeMap<(Vec<u8>, i64), f64>> {
        let outs = self.sem.outcomes(a, s, limit)?;
        let mut d = BTreeMap::new();
        for o in outs {
            let (key, _) = self.ppddl_key(s, &o);
            *d.entry(key).or_insert(0.0) += o.prob;
        }
        Some(d)
    }

    fn ppddl_key(
        &self,
        s: &State,
        o: &relplan_front::ppddl::semantics::Outcome,
    ) -> ((Vec<u8>, i64), State) {
        let next = o.apply(s);
        // What changes must be a state fluent of the translation.
        let rename = self.pred();
        for x in next.symmetric_difference(s) {
            let n = self.sem.atom_name(x, &rename);
            assert!(
                self.state_index.contains_key(&n),
                "{n} changes but is not a state fluent of the translation"
            );
        }
        let mut v = self.rddl_state(&next);
        let mut reward = o.reward;
        if let Some(g) = &self.tr.goal_fluent {
            if self.sem.goal_holds(&next) {
                v[self.state_index[g]] = 1.0;
                reward += self.tr.goal_reward;
            }
        }
        (
            (
                v.iter().map(|&x| x as u8).collect(),
                (reward * 1e6).round() as i64,
            ),
            next,
        )
    }

    /// The translation's exact distribution: the outcome draws of the
    /// action's schema enumerated (with their probabilities), every other
    /// draw sampled (they must not matter).
    fn rddl_distribution(
        &self,
        sim: &mut Simulator,
        s: &[f64],
        a: &GAction,
        rng: &mut relplan_task::sim::SimRng,
        limit: usize,
    ) -> Option<BTreeMap<(Vec<u8>, i64), f64>> {
        let schema = &self.sem.m.domain.actions[a.schema].name.name;
        let acts = self.rddl_action(a)?;
        let sym: HashMap<&str, f64> = self
            .task
            .symbols
            .iter()
            .enumerate()
            .map(|(i, s)| (s.as_str(), i as f64))
            .collect();
        // (interm index, [(value, probability)]) of this schema's draws.
        let mut draws: Vec<(usize, Vec<(f64, f64)>)> = Vec::new();
        for (i, f) in self.task.interms.iter().enumerate() {
            if let Some((_, _, probs)) = self
                .tr
                .outcome_fluents
                .iter()
                .find(|(n, act, _)| *n == f.fluent && act == schema)
            {
                let mut vals = vec![(sym["@none"], (1.0 - probs.iter().sum::<f64>()).max(0.0))];
                for (k, p) in probs.iter().enumerate() {
                    vals.push((sym[format!("@o{}", k + 1).as_str()], *p));
                }
                vals.retain(|(_, p)| *p > 0.0);
                draws.push((i, vals));
            }
        }
        let combos: usize = draws
            .iter()
            .map(|(_, v)| v.len())
            .fold(1usize, |a, b| a.saturating_mul(b));
        if combos > limit {
            return None;
        }
        let mut d = BTreeMap::new();
        for c in 0..combos {
            let mut given = Vec::new();
            let mut p = 1.0;
            let mut rest = c;
            for (i, vals) in &draws {
                let (v, q) = vals[rest % vals.len()];
                rest /= vals.len();
                given.push((*i, v));
                p *= q;
            }
            let r = sim.step_with_interms(s, &acts, &given, rng).expect("step");
            let key: Vec<u8> = sim.next.iter().map(|&x| x as u8).collect();
            *d.entry((key, (r * 1e6).round() as i64)).or_insert(0.0) += p;
        }
        Some(d)
    }
}

fn assert_same(
    name: &str,
    what: &str,
    a: &BTreeMap<(Vec<u8>, i64), f64>,
    b: &BTreeMap<(Vec<u8>, i64), f64>,
) {
    let keys: std::collections::BTreeSet<_> = a.keys().chain(b.keys()).collect();
    for k in keys {
        let (x, y) = (
            a.get(k).copied().unwrap_or(0.0),
            b.get(k).copied().unwrap_or(0.0),
        );
        assert!(
            (x - y).abs() < 1e-9,
            "{name}: {what}: outcome with reward {} has probability {x} in PPDDL, {y} in RDDL",
            k.1 as f64 / 1e6
        );
    }
}

/// For sampled states and actions of every IPPC 2006/2008 problem (up to
/// 200 000 ground actions, 100 objects and 100 000 instructions of grounded
/// code), the next-state distribution (with rewards) of
/// the PPDDL problem and of its RDDL translation are equal: exactly when
/// both can be enumerated, else in every fluent's marginal and the mean
/// reward, statistically. Inapplicable actions are illegal in the RDDL.
#[test]
fn translation_is_exact_on_sampled_states() {
    use rand::{RngExt as _, SeedableRng as _};
    let sets = relplan_front::frontend::collect_sets(&[
        corpus().join("ippc2006"),
        corpus().join("ippc2008"),
    ])
    .unwrap();
    let (mut exact, mut statistical, mut problems, mut skipped) = (0, 0, 0, Vec::new());
    for set in sets {
        let r = relplan_front::frontend::check_files(
            &set,
            &relplan_front::model::CheckOptions { warnings: false },
        )
        .unwrap();
        for m in &r.ppddl.problems {
            let name = format!(
                "{}/{}",
                set[0].parent().unwrap().display(),
                m.problem.name.name
            );
            if m.ground_action_count() > 200_000 || m.objects.len() > 100 {
                skipped.push(name);
                continue;
            }
            let t0 = std::time::Instant::now();
            let pair = Pair::new(m, &r.sources);
            let t_ground = t0.elapsed();
            let ops: usize = pair
                .task
                .next_cpfs
                .iter()
                .chain(&pair.task.reward)
                .map(|c| c.ops.len())
                .sum();
            if ops > 100_000 {
                skipped.push(name);
                continue;
            }
            problems += 1;
            let mut sim = Simulator::new(&pair.task);
            let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(7);
            let mut simrng = relplan_task::sim::rng(11);
            let actions = pair.sem.ground_actions();
            let mut s = pair.sem.initial_state();
            let mut stat_here = 0;
            // A random walk of applicable actions; at each of its first
            // states, up to three applicable actions and one that is not.
            for _step in 0..6 {
                if pair.sem.goal_holds(&s) {
                    break;
                }
                let applicable: Vec<&GAction> = actions
                    .iter()
                    .filter(|a| pair.sem.applicable(a, &s))
                    .collect();
                let rs = pair.rddl_state(&s);
                if let Some(bad) = actions.iter().find(|a| !pair.sem.applicable(a, &s)) {
                    if let Some(av) = pair.rddl_action(bad) {
                        assert!(
                            sim.check_actions(&rs, &av).is_err(),
                            "{name}: {} is inapplicable in PPDDL but legal in RDDL",
                            pair.sem.action_name(bad, &pair.act())
                        );
                    }
                }
                if applicable.is_empty() {
                    break;
                }
                for _ in 0..3 {
                    let a = applicable[rng.random_range(0..applicable.len())];
                    let an = pair.sem.action_name(a, &pair.act());
                    let av = pair.rddl_action(a).unwrap_or_else(|| {
                        panic!("{name}: {an} is applicable but missing from the RDDL task")
                    });
                    assert!(
                        sim.check_actions(&rs, &av).is_ok(),
                        "{name}: {an} is applicable in PPDDL but illegal in RDDL"
                    );
                    let what = format!("{an} in state {}", s.len());
                    match (
                        pair.ppddl_distribution(&s, a, 4096),
                        pair.rddl_distribution(&mut sim, &rs, a, &mut simrng, 4096),
                    ) {
                        (Some(p), Some(q)) => {
                            assert_same(&name, &what, &p, &q);
                            exact += 1;
                        }
                        _ if stat_here >= 3 => {}
                        _ => {
                            stat_here += 1;
                            // Marginals of every fluent and the mean reward over n draws each.
                            let n = 200;
                            let mut pm = vec![0.0; pair.task.state.len()];
                            let mut qm = vec![0.0; pair.task.state.len()];
                            let (mut pr, mut qr) = (0.0, 0.0);
                            for _ in 0..n {
                                let o = pair.sem.sample(a, &s, &mut rng);
                                let ((key, rew), _) = pair.ppddl_key(&s, &o);
                                for (i, b) in key.iter().enumerate() {
                                    pm[i] += *b as f64 / n as f64;
                                }
                                pr += rew as f64 / 1e6 / n as f64;
                                let rw = sim.step(&rs, &av, &mut simrng).unwrap();
                                for (i, b) in sim.next.iter().enumerate() {
                                    qm[i] += b / n as f64;
                                }
                                qr += rw / n as f64;
                            }
                            for i in 0..pm.len() {
                                let p = ((pm[i] + qm[i]) / 2.0).clamp(0.0, 1.0);
                                let tol = 5.0 * (2.0 * p * (1.0 - p) / n as f64).sqrt() + 1e-6;
                                assert!(
                                    (pm[i] - qm[i]).abs() <= tol,
                                    "{name}: {what}: P({}) is {} in PPDDL, {} in RDDL",
                                    pair.task.state[i].name,
                                    pm[i],
                                    qm[i]
                                );
                            }
                            assert!(
                                (pr - qr).abs() <= 0.2 * (pr.abs() + 1.0),
                                "{name}: {what}: mean reward {pr} vs {qr}"
                            );
                            statistical += 1;
                        }
                    }
                }
                let a = applicable[rng.random_range(0..applicable.len())];
                s = pair.sem.sample(a, &s, &mut rng).apply(&s);
            }
            if std::env::var_os("RELPLAN_TEST_VERBOSE").is_some() {
                eprintln!("{name}: ground {t_ground:?}, total {:?}", t0.elapsed());
            }
        }
    }
    eprintln!("{problems} problems: {exact} exact comparisons, {statistical} statistical; skipped (too many ground actions): {skipped:?}");
    assert!(problems >= 250, "only {problems} problems compared");
    assert!(exact > 1000);
}

// ---------------------------------------------------------------- RDDL to PPDDL

/// A PPDDL text parsed and checked, its one problem resolved.
fn ppddl_problem(name: &str, text: &str) -> ProblemModel {
    let r = relplan_front::frontend::check_texts(
        &[(name, text)],
        &relplan_front::model::CheckOptions::default(),
    );
    let msgs: Vec<String> = r
        .diags
        .items
        .iter()
        .map(|d| relplan_front::diag::short(d, &r.sources))
        .collect();
    assert!(msgs.is_empty(), "{name}: {}", msgs.join("\n"));
    assert_eq!(r.ppddl.problems.len(), 1, "{name}");
    r.ppddl.problems.into_iter().next().unwrap()
}

/// Each atom's probability of being true after `a` in `s`, and the expected reward.
fn marginals(sem: &Semantics, s: &State, a: &GAction, names: &[String]) -> (Vec<f64>, f64) {
    let outs = sem.outcomes(a, s, 1 << 16).expect("few outcomes");
    let id = |p: &str| p.to_string();
    let mut m = vec![0.0; names.len()];
    let mut r = 0.0;
    for o in outs {
        let next = o.apply(s);
        let true_names: std::collections::HashSet<String> =
            next.iter().map(|x| sem.atom_name(x, &id)).collect();
        for (i, n) in names.iter().enumerate() {
            if true_names.contains(n) {
                m[i] += o.prob;
            }
        }
        r += o.prob * o.reward;
    }
    (m, r)
}

fn ppddl_state(sem: &Semantics, names: &[String], v: &[f64]) -> State {
    let mut s = State::new();
    for (n, x) in names.iter().zip(v) {
        if *x != 0.0 {
            let p = sem.m.pred_index[n];
            s.insert((p, Vec::new()));
        }
    }
    s
}

/// `convert --to ppddl` on every IPPC 2011 instance 1: the PPDDL checks
/// clean, has rddlsim's names, and on states of random runs its
/// next-state marginals and rewards equal the RDDL simulator's exact ones
/// (to the six decimals written) and those of rddlsim's own translation
/// (`rddlsim-translations`), for every action both have.
#[test]
fn rddl_to_ppddl_matches_rddl_and_rddlsim() {
    use rand::{RngExt as _, SeedableRng as _};
    let pairs = [
        ("crossingtraffic", "crossing_traffic_inst_mdp__1"),
        ("elevators", "elevators_inst_mdp__1"),
        ("gameoflife", "game_of_life_inst_mdp__1"),
        ("navigation", "navigation_inst_mdp__1"),
        ("cooperativerecon", "recon_inst_mdp__1"),
        ("skillteaching", "skill_teaching_inst_mdp__1"),
        ("sysadmin", "sysadmin_inst_mdp__1"),
        ("traffic", "traffic_inst_mdp__1"),
    ];
    for (dir, inst) in pairs {
        let base = crate::common::root()
            .join("../shared/corpus/rddl/ippc2011")
            .join(dir)
            .join("mdp");
        let task = relplan_task::load::load(
            &[base.join("domain.rddl"), base.join("instance1.rddl")],
            None,
        )
        .unwrap();
        let text = relplan_task::to_ppddl::translate(&task).unwrap();
        for line in text.lines() {
            for w in line.split([' ', '(', ')']) {
                if w.starts_with("0.") || w.starts_with("1.") {
                    assert!(w.len() <= 8, "{inst}: long decimal {w}");
                }
            }
        }
        let ours = ppddl_problem(&format!("{inst}.ppddl"), &text);
        let theirs_text = std::fs::read_to_string(
            corpus()
                .join("rddlsim-translations")
                .join(format!("{inst}.ppddl")),
        )
        .unwrap();
        let theirs = ppddl_problem(&format!("rddlsim/{inst}.ppddl"), &theirs_text);
        let (so, st) = (Semantics::new(&ours), Semantics::new(&theirs));
        let names: Vec<String> = task
            .state
            .iter()
            .map(|f| {
                let n = f.fluent.replace('-', "_");
                let n = if f.args.is_empty() {
                    n
                } else {
                    format!("{n}__{}", f.args.join("_").replace('-', "_"))
                };
                // PDDL names are case-insensitive; the parser lowercases them.
                n.to_lowercase()
            })
            .collect();
        let mut pnames: Vec<&String> = ours.preds.iter().map(|p| &p.name).collect();
        let mut tnames: Vec<&String> = theirs.preds.iter().map(|p| &p.name).collect();
        pnames.sort();
        tnames.sort();
        assert_eq!(pnames, tnames, "{inst}: predicates differ from rddlsim's");
        let act_names = |m: &ProblemModel| -> Vec<String> {
            m.domain
                .actions
                .iter()
                .map(|a| a.name.name.clone())
                .collect()
        };
        let (oa, ta) = (act_names(&ours), act_names(&theirs));
        let common: Vec<&String> = oa.iter().filter(|a| ta.contains(a)).collect();
        assert!(
            common.len() * 2 >= ta.len(),
            "{inst}: few actions in common with rddlsim: ours {oa:?}, theirs {ta:?}"
        );
        let mut sim = Simulator::new(&task);
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(3);
        let mut simrng = relplan_task::sim::rng(5);
        let mut state = task.init.clone();
        let noop: Vec<f64> = task.actions.iter().map(|a| a.default).collect();
        let mut compared = 0;
        for _ in 0..12 {
            let s_o = ppddl_state(&so, &names, &state);
            let s_t = ppddl_state(&st, &names, &state);
            for _ in 0..3 {
                let ai = rng.random_range(0..ours.domain.actions.len());
                let aname = &oa[ai];
                // The RDDL action set this PPDDL action stands for.
                let mut acts = noop.clone();
                if aname != "noop" {
                    for part in aname.split("___") {
                        let i = task
                            .actions
                            .iter()
                            .position(|f| {
                                let n = f.fluent.replace('-', "_");
                                let full = if f.args.is_empty() {
                                    n
                                } else {
                                    format!("{n}__{}", f.args.join("_").replace('-', "_"))
                                };
                                full.to_lowercase() == *part
                            })
                            .unwrap_or_else(|| panic!("{inst}: action {part} unknown"));
                        acts[i] = 1.0;
                    }
                }
                let ga = GAction {
                    schema: ai,
                    args: vec![],
                };
                let legal_rddl = sim.check_actions(&state, &acts).is_ok();
                assert_eq!(
                    so.applicable(&ga, &s_o),
                    legal_rddl,
                    "{inst}: {aname}: applicability differs from the RDDL constraints"
                );
                if !legal_rddl {
                    continue;
                }
                let exact = sim
                    .next_state_probabilities(&state, &acts)
                    .expect("exact form");
                let reward = sim.step(&state, &acts, &mut simrng).unwrap();
                let (m, r) = marginals(&so, &s_o, &ga, &names);
                for i in 0..names.len() {
                    assert!(
                        (m[i] - exact[i]).abs() < 2e-6,
                        "{inst}: {aname}: P({}) = {} in PPDDL, {} in RDDL",
                        names[i],
                        m[i],
                        exact[i]
                    );
                }
                assert!(
                    (r - reward).abs() < 1e-5 * (1.0 + reward.abs()),
                    "{inst}: {aname}: reward {r} vs {reward}"
                );
                if let Some(ti) = ta.iter().position(|x| x == aname) {
                    let gt = GAction {
                        schema: ti,
                        args: vec![],
                    };
                    assert!(st.applicable(&gt, &s_t));
                    let (mt, rt) = marginals(&st, &s_t, &gt, &names);
                    for i in 0..names.len() {
                        assert!(
                            (m[i] - mt[i]).abs() < 2e-6,
                            "{inst}: {aname}: P({}) = {} ours, {} rddlsim's",
                            names[i],
                            m[i],
                            mt[i]
                        );
                    }
                    assert!(
                        (r - rt).abs() < 1e-5 * (1.0 + rt.abs()),
                        "{inst}: {aname}: reward {r} ours, {rt} rddlsim's"
                    );
                    compared += 1;
                }
            }
            // Move on with a random legal single action (or noop).
            let mut next_acts = noop.clone();
            let k = rng.random_range(0..=task.actions.len());
            if k < task.actions.len() {
                next_acts[k] = 1.0;
            }
            if sim.check_actions(&state, &next_acts).is_err() {
                next_acts = noop.clone();
            }
            sim.step(&state, &next_acts, &mut simrng).unwrap();
            state = sim.next.clone();
        }
        assert!(
            compared >= 5,
            "{inst}: only {compared} comparisons with rddlsim's translation"
        );
    }
}

/// What PPDDL cannot express is refused with the reason.
#[test]
fn rddl_to_ppddl_refuses_what_ppddl_cannot_say() {
    let refuse = |files: &[PathBuf], why: &str| {
        let task = relplan_task::load::load(files, None).unwrap();
        let e = relplan_task::to_ppddl::translate(&task).unwrap_err();
        assert!(e.to_string().contains(why), "{}: {e}", files[0].display());
    };
    let b = crate::common::root().join("../shared/corpus/rddl/ippc2011/elevators/pomdp");
    refuse(&[b.join("domain.rddl"), b.join("instance1.rddl")], "POMDP");
    let dir = std::env::temp_dir().join(format!("relplan-refuse-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let counter = dir.join("counter.rddl");
    std::fs::write(
        &counter,
        "domain counter { pvariables { n : { state-fluent, int, default = 0 }; inc : { action-fluent, bool, default = false }; };
           cpfs { n' = n + inc; }; reward = n; }
         instance c { domain = counter; max-nondef-actions = 1; horizon = 5; discount = 1.0; }",
    )
    .unwrap();
    refuse(&[counter], "non-boolean");
    let normal = dir.join("normal.rddl");
    std::fs::write(
        &normal,
        "domain noisy { pvariables { p : { state-fluent, bool, default = false }; a : { action-fluent, bool, default = false }; };
           cpfs { p' = if (a) then Bernoulli(0.5) else Bernoulli(0.1); }; reward = Normal(0.0, 1.0); }
         instance c { domain = noisy; max-nondef-actions = 1; horizon = 5; discount = 1.0; }",
    )
    .unwrap();
    refuse(&[normal], "the reward is random");
    let _ = std::fs::remove_dir_all(&dir);
}

/// mdpsim's random client (anchors.md: uniform over applicable actions,
/// 100-turn limit, 200 rounds) against the same client on the RDDL
/// translation in our simulator: the rate of reaching the goal agrees
/// within four standard errors of the difference.
#[test]
fn random_client_reaches_the_goal_as_often_as_under_mdpsim() {
    use rand::{RngExt as _, SeedableRng as _};
    let anchors =
        std::fs::read_to_string(crate::common::root().join("../shared/reference/anchors.md"))
            .unwrap();
    let rate = |key: &str| -> f64 {
        let line = anchors
            .lines()
            .find(|l| l.contains(key))
            .unwrap_or_else(|| panic!("no anchor for {key}"));
        // "... p01: goal reached in 117 of 200 rounds" / "... p01: 4 of 200": the pair before "of".
        let i = line.find(" of ").unwrap();
        let before: Vec<f64> = line[..i]
            .split(|c: char| !c.is_ascii_digit())
            .filter(|w| !w.is_empty())
            .map(|w| w.parse().unwrap())
            .collect();
        let after: Vec<f64> = line[i + 4..]
            .split(|c: char| !c.is_ascii_digit())
            .filter(|w| !w.is_empty())
            .map(|w| w.parse().unwrap())
            .collect();
        before.last().unwrap() / after.first().unwrap()
    };
    let cases = [
        (
            "ippc2008/triangle-tireworld",
            "p01.pddl",
            "triangle-tireworld p01",
        ),
        (
            "ippc2008/ex-blocksworld",
            "p01.pddl",
            "exploding-blocksworld p01",
        ),
    ];
    for (dir, file, key) in cases {
        let theirs = rate(key);
        let d = corpus().join(dir);
        let r = relplan_front::frontend::check_files(
            &[d.join("domain.pddl"), d.join(file)],
            &relplan_front::model::CheckOptions::default(),
        )
        .unwrap();
        let m = &r.ppddl.problems[0];
        let (tr, rddl) =
            relplan_task::load::ppddl_to_rddl(m, &Default::default(), &r.sources).unwrap();
        let task = relplan_task::ground::ground(&rddl.model, 0).unwrap();
        let goal = task
            .state
            .iter()
            .position(|f| Some(&f.name) == tr.goal_fluent.as_ref())
            .unwrap();
        let mut sim = Simulator::new(&task);
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(11);
        let mut simrng = relplan_task::sim::rng(11);
        let noop: Vec<f64> = task.actions.iter().map(|a| a.default).collect();
        let rounds = 2000;
        let mut goals = 0;
        for _ in 0..rounds {
            let mut s = task.init.clone();
            for _ in 0..100 {
                let legal: Vec<usize> = (0..task.actions.len())
                    .filter(|&i| {
                        let mut a = noop.clone();
                        a[i] = 1.0;
                        sim.check_actions(&s, &a).is_ok()
                    })
                    .collect();
                if legal.is_empty() || s[goal] != 0.0 {
                    break;
                }
                let mut a = noop.clone();
                a[legal[rng.random_range(0..legal.len())]] = 1.0;
                sim.step(&s, &a, &mut simrng).unwrap();
                s = sim.next.clone();
            }
            if s[goal] != 0.0 {
                goals += 1;
            }
        }
        let ours = goals as f64 / rounds as f64;
        let p = (ours + theirs) / 2.0;
        let se = (p * (1.0 - p) * (1.0 / 200.0 + 1.0 / rounds as f64)).sqrt();
        eprintln!("{key}: goal rate {ours:.3} (mdpsim {theirs:.3}, se {se:.3})");
        assert!(
            (ours - theirs).abs() <= 4.0 * se + 1e-9,
            "{key}: goal rate {ours} vs mdpsim's {theirs}"
        );
    }
}

/// The tree of a few corpus files as one-line S-expressions, and one file
/// as the printer lays it out (review changes with `cargo insta review`).
#[test]
fn sexpr_and_printer_snapshots() {
    for (name, rel) in [
        (
            "triangle_tireworld_domain",
            "ippc2008/triangle-tireworld/domain.pddl",
        ),
        ("ex_blocksworld_p01", "ippc2008/ex-blocksworld/p01.pddl"),
        ("sysadmin_slp_domain", "ippc2008/sysAdmin-SLP/domain.pddl"),
        ("elevators_p01", "ippc2006/elevators/p01.pddl"),
    ] {
        let text = std::fs::read_to_string(corpus().join(rel)).unwrap();
        let (f, diags, _) = parse_text(rel, &text);
        assert!(!diags.has_errors());
        insta::assert_snapshot!(format!("ppddl_sexpr_{name}"), printer::sexpr(&f));
    }
    let text =
        std::fs::read_to_string(corpus().join("ippc2008/rectangle-tireworld/domain.pddl")).unwrap();
    let (f, _, _) = parse_text("rect", &text);
    insta::assert_snapshot!(
        "ppddl_printed_rectangle_tireworld_domain",
        printer::print_file(&f)
    );
}

/// Every IPPC 2008 problem converts to RDDL that the RDDL front end checks
/// clean; the ones `translation_is_exact_on_sampled_states` leaves out for
/// their object count ground here too. (Rectangle-tireworld p13-p15, with
/// 800 000 to 65 million ground actions, are grounded by
/// `relplan bench ppddl --ground`; p15 does not fit in memory.)
#[test]
fn every_ippc2008_problem_converts() {
    let sets = relplan_front::frontend::collect_sets(&[corpus().join("ippc2008")]).unwrap();
    let (mut converted, mut grounded) = (0, 0);
    for set in sets {
        let r = relplan_front::frontend::check_files(
            &set,
            &relplan_front::model::CheckOptions::default(),
        )
        .unwrap();
        assert!(!r.diags.has_errors());
        for m in &r.ppddl.problems {
            let (_, rddl) = relplan_task::load::ppddl_to_rddl(m, &Default::default(), &r.sources)
                .unwrap_or_else(|e| panic!("{}: {}", m.problem.name.name, e.message()));
            // Warnings too: the translation declares nothing it does not use.
            let warnings: Vec<String> = rddl
                .diags
                .items
                .iter()
                .map(|d| relplan_front::diag::short(d, &rddl.sources))
                .collect();
            assert!(warnings.is_empty(), "{}: {warnings:?}", m.problem.name.name);
            converted += 1;
            if m.objects.len() > 100 && m.ground_action_count() <= 200_000 {
                let task = relplan_task::ground::ground(&rddl.model, 0)
                    .unwrap_or_else(|_| panic!("{} does not ground", m.problem.name.name));
                assert!(!task.state.is_empty());
                grounded += 1;
            }
        }
    }
    assert_eq!(converted, 145);
    assert!(grounded >= 5, "{grounded}");
}

/// `(:metric minimize (reward))`: the reward is a cost, so the RDDL reward
/// (which planners maximise) is its negation; `maximize` keeps the sign.
#[test]
fn minimized_reward_changes_sign() {
    for (metric, sign) in [("maximize", 1.0), ("minimize", -1.0)] {
        let text = format!(
            "(define (domain d) (:requirements :rewards) (:predicates (p))
               (:action a :effect (and (p) (increase (reward) 3))))
             (define (problem q) (:domain d) (:init) (:metric {metric} (reward)))"
        );
        let m = ppddl_problem("m.pddl", &text);
        let sources = SourceMap::new();
        let (_, rddl) =
            relplan_task::load::ppddl_to_rddl(&m, &Default::default(), &sources).unwrap();
        let task = relplan_task::ground::ground(&rddl.model, 0).unwrap();
        let mut sim = Simulator::new(&task);
        let act = vec![1.0; task.actions.len()];
        let r = sim
            .step(&task.init, &act, &mut relplan_task::sim::rng(1))
            .unwrap();
        assert_eq!(r, 3.0 * sign, "{metric}");
    }
}
