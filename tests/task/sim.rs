//! The simulator: agreement with rddlsim's figures, seeded
//! reproducibility, the exact next-state distribution, distributions'
//! moments, and legal-action checks.

use crate::common::shared;
use relplan_front::frontend::{check_files, check_texts};
use relplan_front::model::CheckOptions;
use relplan_task::ground::{self, GroundTask};
use relplan_task::sim::policy::{Noop, Policy, RandomBool};
use relplan_task::sim::run::{run, summary};
use relplan_task::sim::{rng, Simulator, Violation};

/// One row of the rddlsim table in `../shared/reference/anchors.md`:
/// (instance, year, noop (mean, sd), random (mean, sd)).
type Row = (String, String, (f64, f64), (f64, f64));

/// Parses "159.60 ± 6.81 (37.32)" or "-40.00 ± 0" into (mean, sd).
fn cell(s: &str) -> (f64, f64) {
    let s = s.trim();
    let mean: f64 = s.split('±').next().unwrap().trim().parse().unwrap();
    let sd = match (s.find('('), s.find(')')) {
        (Some(a), Some(b)) => s[a + 1..b].trim().parse().unwrap(),
        _ => 0.0,
    };
    (mean, sd)
}

fn anchors() -> Vec<Row> {
    let text = std::fs::read_to_string(shared().join("reference/anchors.md")).unwrap();
    let mut rows = Vec::new();
    let mut in_table = false;
    for line in text.lines() {
        if line.starts_with("| instance (IPPC)") {
            in_table = true;
            continue;
        }
        if in_table {
            if !line.starts_with('|') {
                break;
            }
            let cols: Vec<&str> = line.trim_matches('|').split('|').collect();
            if cols.len() < 3 || cols[0].contains("---") {
                continue;
            }
            let name_year = cols[0].trim();
            let (name, year) = name_year.split_once(' ').unwrap();
            let year = year.trim_matches(|c| c == '(' || c == ')').to_string();
            rows.push((name.to_string(), year, cell(cols[1]), cell(cols[2])));
        }
    }
    rows
}

/// Grounds instance 1 of the IPPC year's folder that holds `name`.
fn corpus_task(name: &str, year: &str) -> GroundTask {
    let root = shared().join(format!("corpus/rddl/ippc{year}"));
    for d in std::fs::read_dir(&root).unwrap() {
        let dir = d.unwrap().path().join("mdp");
        let files = vec![dir.join("domain.rddl"), dir.join("instance1.rddl")];
        let text = std::fs::read_to_string(&files[1]).unwrap_or_default();
        if !text.contains(&format!("instance {name}")) {
            continue;
        }
        let r = check_files(&files, &CheckOptions::default()).unwrap();
        return ground::ground(&r.model, 0).unwrap();
    }
    panic!("no corpus instance {name}");
}

#[test]
fn noop_and_random_agree_with_rddlsim() {
    let rows = anchors();
    assert_eq!(rows.len(), 12, "the anchors table lists twelve instances");
    const N: usize = 2000;
    let failures: Vec<String> = std::thread::scope(|s| {
        let handles: Vec<_> = rows
            .chunks(6)
            .map(|chunk| {
                s.spawn(move || {
                    let mut out = Vec::new();
                    for (name, year, noop, random) in chunk {
                        let task = corpus_task(name, year);
                        for (mut policy, (theirs, sd_theirs)) in
                            [(Box::new(Noop) as Box<dyn Policy>, *noop), (Box::new(RandomBool::new()), *random)]
                        {
                            let stats = run(&task, policy.as_mut(), N, 7).unwrap();
                            // The table has 30 rounds and two decimals.
                            let tol = 4.0 * (sd_theirs.powi(2) / 30.0 + stats.sd.powi(2) / N as f64).sqrt() + 0.005;
                            let diff = (stats.mean - theirs).abs();
                            if diff > tol {
                                out.push(format!(
                                    "{name} {}: ours {:.3} (sd {:.3}), rddlsim {theirs} (sd {sd_theirs}), |diff| {diff:.3} > {tol:.3}",
                                    policy.name(),
                                    stats.mean,
                                    stats.sd
                                ));
                            }
                        }
                    }
                    out
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().unwrap())
            .collect()
    });
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn runs_are_reproducible_for_a_seed() {
    let task = corpus_task("sysadmin_inst_mdp__1", "2011");
    let a = run(&task, &mut RandomBool::new(), 20, 3).unwrap();
    let b = run(&task, &mut RandomBool::new(), 20, 3).unwrap();
    let c = run(&task, &mut RandomBool::new(), 20, 4).unwrap();
    assert_eq!(a.returns, b.returns);
    assert_ne!(a.returns, c.returns);
    // A round does not depend on the rounds before it.
    let longer = run(&task, &mut RandomBool::new(), 40, 3).unwrap();
    assert_eq!(&longer.returns[..20], &a.returns[..]);
}

fn text_task(text: &str) -> GroundTask {
    let r = check_texts(&[("t.rddl", text)], &CheckOptions::default());
    assert!(!r.diags.has_errors(), "{:?}", r.diags.items);
    ground::ground(&r.model, 0).unwrap()
}

const SMALL: &str = "
domain small {
    pvariables {
        p : { state-fluent, bool, default = false };
        q : { state-fluent, bool, default = false };
        r : { state-fluent, bool, default = false };
        a : { action-fluent, bool, default = false };
    };
    cpfs {
        p' = if (a) then Bernoulli(0.3) else KronDelta(p);
        q' = Bernoulli(0.25 + 0.5 * p);
        r' = if (p ^ q) then true else if (a) then Bernoulli(0.9) else false;
    };
    reward = p + q + r;
}
instance small_1 { domain = small; init-state { p; }; max-nondef-actions = 1; horizon = 3; discount = 1.0; }
";

#[test]
fn exact_next_state_probabilities() {
    let task = text_task(SMALL);
    let mut sim = Simulator::new(&task);
    let idx = |n: &str| task.state.iter().position(|f| f.name == n).unwrap();
    let (p, q, r) = (idx("p"), idx("q"), idx("r"));
    let mut state = task.init.clone();
    // From p = 1, q = 0, r = 0, without the action: p stays true, q is
    // Bernoulli(0.75), and r is false (p ^ q is false, a is false).
    let probs = sim.next_state_probabilities(&state, &task.noop()).unwrap();
    assert_eq!((probs[p], probs[q], probs[r]), (1.0, 0.75, 0.0));
    // With the action and q true: p' ~ Bernoulli(0.3), q' ~ Bernoulli(0.75), r' = true.
    state[q] = 1.0;
    let act = vec![1.0];
    let probs = sim.next_state_probabilities(&state, &act).unwrap();
    assert_eq!((probs[p], probs[q], probs[r]), (0.3, 0.75, 1.0));
    // Sampled frequencies agree with them (p = 1, q = 0, a: r' ~ Bernoulli(0.9)).
    state[q] = 0.0;
    let probs = sim.next_state_probabilities(&state, &act).unwrap();
    assert_eq!(probs[r], 0.9);
    let n = 20_000;
    let mut counts = vec![0usize; task.state.len()];
    let mut g = rng(11);
    for _ in 0..n {
        sim.step(&state, &act, &mut g).unwrap();
        for (c, v) in counts.iter_mut().zip(&sim.next) {
            *c += (*v != 0.0) as usize;
        }
    }
    for i in 0..task.state.len() {
        let f = counts[i] as f64 / n as f64;
        let tol = 5.0 * (probs[i] * (1.0 - probs[i]) / n as f64).sqrt() + 1e-12;
        assert!(
            (f - probs[i]).abs() <= tol,
            "{}: {f} vs {}",
            task.state[i].name,
            probs[i]
        );
    }
}

#[test]
fn no_exact_distribution_when_randomness_is_not_at_the_leaves() {
    let task = text_task(&SMALL.replace(
        "q' = Bernoulli(0.25 + 0.5 * p);",
        "q' = Bernoulli(0.5) ^ p;",
    ));
    let mut sim = Simulator::new(&task);
    assert!(sim
        .next_state_probabilities(&task.init, &task.noop())
        .is_none());
}

const DISTS: &str = "
domain dists {
    types { colour : {@red, @green, @blue}; };
    pvariables {
        n : { state-fluent, real, default = 0.0 };
        u : { state-fluent, real, default = 0.0 };
        e : { state-fluent, real, default = 0.0 };
        g : { state-fluent, real, default = 0.0 };
        w : { state-fluent, real, default = 0.0 };
        be : { state-fluent, real, default = 0.0 };
        po : { state-fluent, int, default = 0 };
        bi : { state-fluent, int, default = 0 };
        ge : { state-fluent, int, default = 0 };
        c : { state-fluent, colour, default = @red };
        a : { action-fluent, bool, default = false };
    };
    cpfs {
        n' = Normal(2.0, 9.0);
        u' = Uniform(-1.0, 3.0);
        e' = Exponential(2.0);
        g' = Gamma(3.0, 2.0);
        w' = Weibull(1.0, 2.0);
        be' = Beta(2.0, 6.0);
        po' = Poisson(4.0);
        bi' = Binomial(10, 0.3);
        ge' = Geometric(0.25);
        c' = Discrete(colour, @red : 0.2, @green : 0.5, @blue : 0.3);
    };
    reward = n + u + e + g + w + be + po + bi + ge + a + (c == @red);
}
instance dists_1 { domain = dists; init-state { n = 0.0; }; max-nondef-actions = 1; horizon = 1; discount = 1.0; }
";

#[test]
fn every_distribution_has_its_textbook_mean_and_variance() {
    let task = text_task(DISTS);
    let mut sim = Simulator::new(&task);
    let n = 40_000;
    let mut samples = vec![Vec::with_capacity(n); task.state.len()];
    let mut g = rng(5);
    for _ in 0..n {
        sim.step(&task.init, &task.noop(), &mut g).unwrap();
        for (s, v) in samples.iter_mut().zip(&sim.next) {
            s.push(*v);
        }
    }
    let idx = |name: &str| task.state.iter().position(|f| f.name == name).unwrap();
    // (fluent, mean, variance), from the distributions' definitions.
    let expected = [
        ("n", 2.0, 9.0),
        ("u", 1.0, 16.0 / 12.0),
        ("e", 2.0, 4.0),  // mean 2 (the parameter is the mean)
        ("g", 6.0, 12.0), // shape 3, scale 2
        ("w", 2.0, 4.0),  // shape 1: exponential with scale 2
        ("be", 0.25, 12.0 / (64.0 * 9.0)),
        ("po", 4.0, 4.0),
        ("bi", 3.0, 2.1),
        ("ge", 4.0, 12.0), // trials to the first success: 1/p, (1-p)/p²
    ];
    for (name, mean, var) in expected {
        let (m, sd, _) = summary(&samples[idx(name)]);
        let tol = 5.0 * (var / n as f64).sqrt();
        assert!(
            (m - mean).abs() <= tol,
            "{name}: mean {m}, expected {mean} ± {tol}"
        );
        assert!(
            (sd * sd - var).abs() <= 0.1 * var,
            "{name}: variance {}, expected {var}",
            sd * sd
        );
    }
    let colours = &samples[idx("c")];
    let red = task.symbols.iter().position(|s| s == "@red").unwrap() as f64;
    let green = task.symbols.iter().position(|s| s == "@green").unwrap() as f64;
    let f = |v: f64| colours.iter().filter(|x| **x == v).count() as f64 / n as f64;
    assert!(
        (f(red) - 0.2).abs() < 0.015 && (f(green) - 0.5).abs() < 0.015,
        "{} {}",
        f(red),
        f(green)
    );
}

#[test]
fn illegal_actions_name_the_violated_constraint() {
    let dir = crate::common::root().join("domains/triangle-tireworld");
    let files = vec![dir.join("domain.rddl"), dir.join("instance1.rddl")];
    let r = check_files(&files, &CheckOptions::default()).unwrap();
    let task = ground::ground(&r.model, 0).unwrap();
    let mut sim = Simulator::new(&task);
    let mut acts = task.noop();
    // The car is at l-1-1: moving from l-1-2 is illegal.
    acts[task.action_index("move-car(l-1-2, l-1-3)").unwrap()] = 1.0;
    match sim.check_actions(&task.init, &acts) {
        Err(Violation::Constraint { text, .. }) => {
            assert!(text.contains("move-car(?from, ?to) =>"), "{text}")
        }
        other => panic!("{other:?}"),
    }
    // Two actions at once break max-nondef-actions = 1.
    let mut acts = task.noop();
    acts[task.action_index("move-car(l-1-1, l-1-2)").unwrap()] = 1.0;
    acts[task.action_index("move-car(l-1-1, l-2-1)").unwrap()] = 1.0;
    assert_eq!(
        sim.check_actions(&task.init, &acts),
        Err(Violation::TooManyActions { set: 2, max: 1 })
    );
    // Noop and the two moves out of l-1-1 are the legal choices of the random policy.
    let cands = RandomBool::candidates(&mut sim, &task.init).expect("few legal sets");
    assert_eq!(cands.len(), 3);
}

/// The legal-action enumeration checks only the constraints that read the
/// action it adds; it must find exactly the sets that a full check of each
/// set accepts, on states along random runs (single actions on Tireworld;
/// pairs on Elevators with two elevators, whose constraints read several
/// actions each).
#[test]
fn legal_action_enumeration_matches_checking_every_set() {
    use relplan_task::sim::policy::Policy;
    for (domain, inst) in [
        ("triangle-tireworld", "triangle_tireworld_2"),
        ("elevators", "elevators_6"),
    ] {
        let dir = crate::common::root().join("domains").join(domain);
        let t = relplan_task::load::load(&[dir], Some(inst)).unwrap();
        let mut sim = Simulator::new(&t);
        let mut pol = RandomBool::new();
        let mut r = relplan_task::sim::rng(3);
        let mut s = t.init.clone();
        let mut a = t.noop();
        let max = t.max_nondef_actions.unwrap_or(1) as usize;
        let n = t.actions.len();
        let key = |x: &[f64]| -> Vec<usize> { (0..n).filter(|&i| x[i] != 0.0).collect() };
        for step in 0..120 {
            let mut ours: Vec<Vec<usize>> = RandomBool::candidates(&mut sim, &s)
                .expect("few legal sets")
                .iter()
                .map(|x| key(x))
                .collect();
            let mut brute: Vec<Vec<usize>> = Vec::new();
            let mut sets: Vec<Vec<usize>> = vec![vec![]];
            sets.extend((0..n).map(|i| vec![i]));
            if max >= 2 {
                for i in 0..n {
                    for j in i + 1..n {
                        sets.push(vec![i, j]);
                    }
                }
            }
            for set in sets {
                let mut x = t.noop();
                for &i in &set {
                    x[i] = 1.0;
                }
                if set.is_empty() || sim.check_actions(&s, &x).is_ok() {
                    brute.push(set);
                }
            }
            ours.sort();
            brute.sort();
            assert_eq!(ours, brute, "{inst}, step {step}");
            pol.act(&mut sim, &s, 10, &mut r, &mut a);
            sim.step_checked(&s, &a, &mut r).unwrap();
            s.copy_from_slice(&sim.next);
            if step % 40 == 39 {
                s = t.init.clone();
            }
        }
    }
}

/// Without preconditions and with one action at a time, the random policy
/// chooses directly instead of walking the legal sets; it must choose what
/// the walk would: the pick-th of noop and the legal sets, in their order.
#[test]
fn random_policy_shortcut_chooses_what_the_walk_would() {
    use rand::RngExt;
    use relplan_task::sim::policy::Policy;
    let dir = crate::common::root().join("../shared/corpus/rddl/ippc2011/sysadmin/mdp");
    let t = relplan_task::load::load(&[dir.join("domain.rddl"), dir.join("instance1.rddl")], None)
        .unwrap();
    let mut sim = Simulator::new(&t);
    assert!(!sim.has_preconditions());
    let mut pol = RandomBool::new();
    let mut r = relplan_task::sim::rng(11);
    let mut s = t.init.clone();
    let mut a = t.noop();
    for _ in 0..300 {
        let cands = RandomBool::candidates(&mut sim, &s).expect("few legal sets");
        let mut r2 = r.clone();
        let pick = r2.random_range(0..=(cands.len() as u64 - 1)) as usize;
        pol.act(&mut sim, &s, 10, &mut r, &mut a);
        assert_eq!(a, cands[pick]);
        sim.step_checked(&s, &a, &mut r).unwrap();
        s.copy_from_slice(&sim.next);
    }
}

const VECTORS: &str = "
domain vectors {
    types { col : {@r, @g, @b}; slot : object; };
    pvariables {
        SIZE(slot) : { non-fluent, int, default = 0 };
        share(col) : { state-fluent, real, default = 0.0 };
        n(col) : { state-fluent, int, default = 0 };
        split(slot, col) : { state-fluent, int, default = 0 };
        a : { action-fluent, bool, default = false };
    };
    cpfs {
        share'(?c) = Dirichlet(col, 2.0);
        n'(?c) = Multinomial(col, 10, @r : 0.2, @g : 0.3, @b : 0.5);
        split'(?s, ?c) = Multinomial(col, SIZE(?s), @b : 0.5, @r : 0.5);
    };
    reward = sum_{?c : col} [share(?c) + n(?c)] + sum_{?s : slot, ?c : col} split(?s, ?c);
}
non-fluents vnf { domain = vectors; objects { slot : {s1, s2}; }; non-fluents { SIZE(s1) = 4; SIZE(s2) = 7; }; }
instance vectors_1 { domain = vectors; non-fluents = vnf; max-nondef-actions = 1; horizon = 1; discount = 1.0; }
";

#[test]
fn dirichlet_and_multinomial_samples_have_their_joint_moments() {
    let task = text_task(VECTORS);
    let mut sim = Simulator::new(&task);
    let n = 40_000;
    let idx = |name: &str| task.state.iter().position(|f| f.name == name).unwrap();
    let share = ["share(@r)", "share(@g)", "share(@b)"].map(idx);
    let count = ["n(@r)", "n(@g)", "n(@b)"].map(idx);
    let split1 = ["split(s1, @r)", "split(s1, @g)", "split(s1, @b)"].map(idx);
    let split2 = ["split(s2, @r)", "split(s2, @g)", "split(s2, @b)"].map(idx);
    let mut xs = vec![Vec::with_capacity(n); 6];
    let mut g = rng(7);
    for _ in 0..n {
        sim.step(&task.init, &task.noop(), &mut g).unwrap();
        let v = &sim.next;
        // Each draw is one vector: shares add up to 1, counts to the count.
        let total: f64 = share.iter().map(|&i| v[i]).sum();
        assert!((total - 1.0).abs() < 1e-9, "shares add up to {total}");
        assert!(share.iter().all(|&i| (0.0..=1.0).contains(&v[i])));
        assert_eq!(count.iter().map(|&i| v[i]).sum::<f64>(), 10.0);
        assert_eq!(split1.iter().map(|&i| v[i]).sum::<f64>(), 4.0);
        assert_eq!(split2.iter().map(|&i| v[i]).sum::<f64>(), 7.0);
        assert_eq!(v[split2[1]], 0.0, "@g has no case: probability 0");
        for (k, &i) in share.iter().chain(&count).enumerate() {
            xs[k].push(v[i]);
        }
    }
    let mean = |x: &[f64]| x.iter().sum::<f64>() / x.len() as f64;
    let cov = |x: &[f64], y: &[f64]| {
        let (mx, my) = (mean(x), mean(y));
        x.iter()
            .zip(y)
            .map(|(a, b)| (a - mx) * (b - my))
            .sum::<f64>()
            / (x.len() - 1) as f64
    };
    // Symmetric Dirichlet, K = 3, alpha = 2 (a0 = 6): mean 1/3, variance
    // (K - 1) / (K^2 (a0 + 1)) = 2/63, covariance -alpha^2 / (a0^2 (a0 + 1)) = -1/63.
    for k in 0..3 {
        let (m, var) = (mean(&xs[k]), cov(&xs[k], &xs[k]));
        assert!(
            (m - 1.0 / 3.0).abs() < 5.0 * (2.0 / 63.0 / n as f64).sqrt(),
            "share {k}: mean {m}"
        );
        assert!(
            (var - 2.0 / 63.0).abs() < 0.1 * 2.0 / 63.0,
            "share {k}: variance {var}"
        );
    }
    let c = cov(&xs[0], &xs[2]);
    assert!(
        (c + 1.0 / 63.0).abs() < 0.1 / 63.0,
        "shares r, b: covariance {c}"
    );
    // Multinomial(10; 0.2, 0.3, 0.5): mean 10 p, variance 10 p (1 - p),
    // covariance -10 p_i p_j.
    for (k, p) in [0.2, 0.3, 0.5].into_iter().enumerate() {
        let x = &xs[3 + k];
        let (m, var) = (mean(x), cov(x, x));
        let v = 10.0 * p * (1.0 - p);
        assert!(
            (m - 10.0 * p).abs() < 5.0 * (v / n as f64).sqrt(),
            "count {k}: mean {m}"
        );
        assert!((var - v).abs() < 0.1 * v, "count {k}: variance {var}");
    }
    let c = cov(&xs[3], &xs[5]);
    assert!(
        (c + 1.0).abs() < 0.1,
        "counts r, b: covariance {c}, expected -1"
    );
}

#[test]
fn a_vector_sample_needs_a_fluent_per_member() {
    for (cpf, expected) in [
        (
            "share' = Dirichlet(col, 2.0);",
            "has no parameter of type `col`",
        ),
        (
            "share'(?c) = if (?c == @r) then Dirichlet(col, 2.0) else 0.0;",
            "the cpf reads `?c`",
        ),
    ] {
        let decl = if cpf.starts_with("share'(") {
            "share(col)"
        } else {
            "share"
        };
        let text = format!(
            "domain v {{ types {{ col : {{@r, @g}}; }};
    pvariables {{ {decl} : {{ state-fluent, real, default = 0.0 }}; a : {{ action-fluent, bool, default = false }}; }};
    cpfs {{ {cpf} }}; reward = 0; }}
instance v1 {{ domain = v; max-nondef-actions = 1; horizon = 1; discount = 1.0; }}"
        );
        let r = check_texts(&[("t.rddl", &text)], &CheckOptions::default());
        assert!(!r.diags.has_errors(), "{cpf}: {:?}", r.diags.items);
        let errs = ground::ground(&r.model, 0).expect_err(cpf);
        assert!(
            errs.iter().any(|d| d.message.contains(expected)),
            "{cpf}: {:?}",
            errs.iter().map(|d| &d.message).collect::<Vec<_>>()
        );
    }
}

#[test]
fn a_vector_sample_inside_an_aggregation_is_grounded_per_member() {
    // `max_` over one object is its body, and reads no outer variable:
    // grounding it once and copying it to every member would give each
    // member the first member's formula, and shares that do not add up to 1.
    let text = "
domain v {
    types { col : {@r, @g, @b}; t : object; };
    pvariables {
        share(col) : { state-fluent, real, default = 0.0 };
        a : { action-fluent, bool, default = false };
    };
    cpfs { share'(?c) = max_{?x : t} [Dirichlet(col, 2.0)]; };
    reward = sum_{?c : col} share(?c);
}
non-fluents vnf { domain = v; objects { t : {x1}; }; }
instance v1 { domain = v; non-fluents = vnf; max-nondef-actions = 1; horizon = 1; discount = 1.0; }
";
    let task = text_task(text);
    let mut sim = Simulator::new(&task);
    let mut g = rng(3);
    for _ in 0..200 {
        sim.step(&task.init, &task.noop(), &mut g).unwrap();
        let total: f64 = sim.next.iter().sum();
        assert!((total - 1.0).abs() < 1e-9, "shares add up to {total}");
    }
}

/// The two ways a step indexes its tables (reading each parent, or
/// extracting bits from a packed mirror of the values, the default where
/// the processor has BMI2), and the kernel-by-kernel walk of a step with
/// given interm values, give the same steps on every corpus instance:
/// the same next state, interm and observation values, reward and
/// violations, bit for bit, along random runs and from random states.
#[test]
fn both_table_indices_give_the_same_steps() {
    use rand::RngExt;
    let extracts = Simulator::new(&corpus_task("sysadmin_inst_mdp__1", "2011")).set_bit_index(true);
    if !extracts {
        eprintln!("this processor has no BMI2: only the parent-by-parent index is checked");
    }
    let same = |a: &[f64], b: &[f64]| {
        a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
    };
    let mut n = 0;
    let mut corpus = 0;
    let mut violations = 0;
    // The corpus, and our own domains, whose interm fluents the corpus lacks.
    let roots = [
        shared().join("corpus/rddl"),
        shared().join("corpus/rddl-newer"),
        crate::common::root().join("domains"),
    ];
    for set in relplan_front::frontend::collect_sets(&roots).unwrap() {
        let r = check_files(&set, &CheckOptions::default()).unwrap();
        for i in 0..r.model.instances.len() {
            let task = ground::ground(&r.model, i).unwrap();
            if !set[0].starts_with(&roots[2]) {
                corpus += 1;
            }
            // RecSim's largest instances step in a tenth of a second each.
            let code: usize = task
                .next_cpfs
                .iter()
                .chain(&task.interm_cpfs)
                .map(|c| c.ops.len())
                .sum();
            let steps = if code > 1_000_000 { 3 } else { 60 };
            let mut gather = Simulator::new(&task);
            let mut extract = Simulator::new(&task);
            gather.set_bit_index(false);
            assert_eq!(extract.set_bit_index(true), extracts);
            let mut policy = RandomBool::new();
            let mut pick = rng(7 + n as u64);
            let mut state = task.init.clone();
            let mut actions = task.noop();
            for step in 0..steps {
                if step % 20 == 0 {
                    state.copy_from_slice(&task.init);
                }
                // Every third step from a random state, whatever it is.
                if step % 3 == 2 {
                    for (v, f) in state.iter_mut().zip(&task.state) {
                        if f.range == ground::Range::Bool {
                            *v = pick.random_range(0..2u32) as f64;
                        }
                    }
                }
                policy.act(&mut gather, &state, 40, &mut pick, &mut actions);
                // Now and then an action set that may break the constraints.
                if step % 5 == 4 {
                    for (v, a) in actions.iter_mut().zip(&task.actions) {
                        if a.range == ground::Range::Bool && pick.random_range(0..4u32) == 0 {
                            *v = 1.0;
                        }
                    }
                }
                let seed = pick.random_range(0..u64::MAX);
                let a = gather.step_checked(&state, &actions, &mut rng(seed));
                let b = extract.step_checked(&state, &actions, &mut rng(seed));
                match (&a, &b) {
                    (Ok(x), Ok(y)) => assert!(
                        x.to_bits() == y.to_bits()
                            && same(&gather.next, &extract.next)
                            && same(&gather.interm, &extract.interm)
                            && same(&gather.observ, &extract.observ),
                        "{}: step {step} differs",
                        task.instance
                    ),
                    (Err(x), Err(y)) => {
                        assert_eq!(x.to_string(), y.to_string(), "{}", task.instance);
                        violations += 1;
                    }
                    _ => panic!("{}: step {step}: {a:?} against {b:?}", task.instance),
                }
                // The determinization and the unchecked step as well, and the
                // kernel-by-kernel walk that steps with given interm values
                // take, here with none given: each pair the same reward and
                // next state.
                let agree = |x: Option<f64>, y: Option<f64>, a: &[f64], b: &[f64]| {
                    x.map(f64::to_bits) == y.map(f64::to_bits) && same(a, b)
                };
                let x = gather.step_most_likely(&state, &actions).ok();
                let y = extract.step_most_likely(&state, &actions).ok();
                assert!(
                    agree(x, y, &gather.next, &extract.next),
                    "{}",
                    task.instance
                );
                let x = gather.step(&state, &actions, &mut rng(seed)).ok();
                let y = extract.step(&state, &actions, &mut rng(seed)).ok();
                assert!(
                    agree(x, y, &gather.next, &extract.next),
                    "{}",
                    task.instance
                );
                let z = gather
                    .step_with_interms(&state, &actions, &[], &mut rng(seed))
                    .ok();
                assert!(
                    agree(x, z, &gather.next, &extract.next),
                    "{}",
                    task.instance
                );
                if a.is_ok() {
                    state.copy_from_slice(&extract.next);
                }
            }
            n += 1;
        }
    }
    assert_eq!(corpus, 320 + 160 + 49);
    assert!(n > corpus);
    // The runs reach both kinds of step.
    assert!(violations > 0);
}
