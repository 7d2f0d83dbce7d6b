//! What the newer RDDL forms mean once grounded and simulated: `~`'s
//! binding, IPPC 2018's instance-held non-fluents, `terminal =`,
//! pyRDDLGym's `termination`, `otherwise` in a Discrete, enum ranges, the
//! factored sums, and the random policy's candidate sets (rddlsim's, in
//! any declaration order). Expected values are worked out by hand from the
//! RDDL semantics written beside them.

use relplan_front::frontend::check_texts;
use relplan_front::model::CheckOptions;
use relplan_task::ground::{self, GroundTask};
use relplan_task::sim::policy::{Noop, Policy, RandomBool};
use relplan_task::sim::run::run;
use relplan_task::sim::{rng, Simulator};

fn ground_text(text: &str) -> GroundTask {
    let r = check_texts(&[("t.rddl", text)], &CheckOptions::default());
    assert!(!r.diags.has_errors(), "{:?}", r.diags.items);
    ground::ground(&r.model, 0).unwrap()
}

/// The reward of one step from the initial state with every action at its default.
fn first_reward(task: &GroundTask) -> f64 {
    let mut sim = Simulator::new(task);
    sim.step(&task.init, &task.noop(), &mut rng(1)).unwrap()
}

fn domain(reward: &str) -> String {
    format!(
        "domain d {{
            pvariables {{
                N : {{ non-fluent, real, default = 2.0 }};
                a : {{ state-fluent, bool, default = false }};
                x : {{ state-fluent, int, default = 0 }};
                go : {{ action-fluent, bool, default = false }};
            }};
            cpfs {{ a' = go; x' = x + 1; }};
            reward = {reward};
        }}
        non-fluents nf {{ domain = d; }}
        instance i {{ domain = d; non-fluents = nf; max-nondef-actions = 1; horizon = 10; discount = 1.0; }}"
    )
}

/// rddl.cup: `NOT EXPR %prec UMINUS`. With `a` false and N = 2, `(~a) < N`
/// is `1 < 2`, true: 5. Read as `~(a < N)` it would be `~(0 < 2)`: 0.
#[test]
fn negation_binds_as_tightly_as_unary_minus() {
    let t = ground_text(&domain("if (~a < N) then 5 else 0"));
    assert_eq!(first_reward(&t), 5.0);
    let t = ground_text(&domain("if (~(a < N)) then 5 else 0"));
    assert_eq!(first_reward(&t), 0.0);
    // `~a * N` is `(~a) * N` = 2, not `~(a * N)` = 1.
    let t = ground_text(&domain("~a * N"));
    assert_eq!(first_reward(&t), 2.0);
}

/// IPPC 2018 gives an instance its own objects and non-fluents (rddlsim's
/// INSTANCE productions with `NON_FLUENTS LCURLY ... RCURLY`), and writes
/// the requirements without `=`.
#[test]
fn an_instance_may_hold_its_non_fluents() {
    let text = "
        domain d {
            requirements { reward-deterministic };
            types { obj : object; };
            pvariables {
                W(obj) : { non-fluent, real, default = 1.0 };
                on(obj) : { state-fluent, bool, default = true };
                go : { action-fluent, bool, default = false };
            };
            cpfs { on'(?o) = on(?o); };
            reward = sum_{?o : obj} [W(?o) * on(?o)];
        }
        instance i {
            domain = d;
            objects { obj : {o1, o2, o3}; };
            non-fluents { W(o1) = 10.0; W(o3) = 100.0; };
            init-state { ~on(o2); };
            horizon = 3;
            discount = 1.0;
        }";
    let t = ground_text(text);
    // o1 (10) and o3 (100) are on, o2 (1) is off: 110 a step.
    assert_eq!(first_reward(&t), 110.0);
}

/// `terminal = e;` is `horizon = terminate-when (e);`; pyRDDLGym's
/// `termination` ends the round too; with both, either ends it. `x` counts
/// the steps from 0, so `x >= 3` ends the round after three steps of
/// reward 1 each.
#[test]
fn terminal_and_termination_end_the_round() {
    let counting = |inst_horizon: &str, sections: &str| {
        let text = format!(
            "domain d {{
                pvariables {{
                    x : {{ state-fluent, int, default = 0 }};
                    go : {{ action-fluent, bool, default = false }};
                }};
                cpfs {{ x' = x + 1; }};
                reward = 1;
                {sections}
            }}
            instance i {{ domain = d; {inst_horizon} discount = 1.0; }}"
        );
        let t = ground_text(&text);
        run(&t, &mut Noop, 2, 1).unwrap().mean
    };
    assert_eq!(counting("horizon = 10;", ""), 10.0);
    assert_eq!(counting("terminal = x >= 3;", ""), 3.0);
    assert_eq!(counting("horizon = terminate-when (x >= 4);", ""), 4.0);
    assert_eq!(counting("horizon = 10;", "termination { x >= 3; };"), 3.0);
    // Two conditions: the first that holds ends the round.
    assert_eq!(
        counting("horizon = 10;", "termination { x >= 7; x == 2; };"),
        2.0
    );
    assert_eq!(
        counting(
            "horizon = terminate-when (x >= 2);",
            "termination { x >= 5; };"
        ),
        2.0
    );
    // The horizon still caps a round whose condition never holds.
    assert_eq!(counting("horizon = 6;", "termination { x < 0; };"), 6.0);
}

/// rddlsim's `otherwise` is one minus the other cases; enum ranges
/// `{@1 .. @3}` are the values @1, @2, @3.
#[test]
fn otherwise_and_enum_ranges() {
    let text = "
        domain d {
            types { lvl : {@1 .. @3}; };
            pvariables {
                P : { non-fluent, real, default = 0.25 };
                l : { state-fluent, lvl, default = @1 };
                go : { action-fluent, bool, default = false };
            };
            cpfs { l' = Discrete(lvl, @1 : P, @2 : 0.5, @3 : otherwise); };
            reward = (l == @3);
        }
        instance i { domain = d; horizon = 2; discount = 1.0; }";
    let t = ground_text(text);
    let mut sim = Simulator::new(&t);
    let mut r = rng(4);
    let mut counts = [0usize; 3];
    const N: usize = 20_000;
    for _ in 0..N {
        sim.step(&t.init, &t.noop(), &mut r).unwrap();
        // An enum fluent's value is the position of its value in the type.
        counts[sim.next[0] as usize] += 1;
    }
    for (c, want) in counts.iter().zip([0.25, 0.5, 0.25]) {
        let got = *c as f64 / N as f64;
        let sd = (want * (1.0 - want) / N as f64).sqrt();
        assert!((got - want).abs() < 4.0 * sd, "{counts:?}");
    }
}

/// A sum over several variables of a product whose factors do not all read
/// every variable is grounded by variable elimination (RecSim's provider
/// satisfaction); it must mean what the plain sum means. Here
/// `total(?p) = sum_{?c, ?i} [pick(?c, ?i) ^ BY(?p, ?i)]` counts, for each
/// provider, the (consumer, item) picks of its items.
#[test]
fn factored_sums_mean_the_plain_sum() {
    let text = "
        domain d {
            types { c : object; i : object; p : object; };
            pvariables {
                BY(p, i) : { non-fluent, bool, default = false };
                pick(c, i) : { state-fluent, bool, default = false };
                total(p) : { state-fluent, int, default = 0 };
                go : { action-fluent, bool, default = false };
            };
            cpfs {
                pick'(?c, ?i) = pick(?c, ?i);
                total'(?p) = sum_{?c : c, ?i : i} [pick(?c, ?i) ^ BY(?p, ?i)];
            };
            reward = sum_{?p : p} [total(?p) * total(?p)];
        }
        non-fluents nf {
            domain = d;
            objects { c : {c1, c2, c3}; i : {i1, i2}; p : {p1, p2}; };
            non-fluents { BY(p1, i1); BY(p2, i2); BY(p2, i1); };
        }
        instance inst {
            domain = d; non-fluents = nf;
            init-state { pick(c1, i1); pick(c2, i1); pick(c3, i2); };
            horizon = 2; discount = 1.0;
        }";
    let t = ground_text(text);
    let mut sim = Simulator::new(&t);
    sim.step(&t.init, &t.noop(), &mut rng(1)).unwrap();
    let next = sim.next.clone();
    let total = |p: &str| {
        let name = format!("total({p})");
        next[t.state.iter().position(|f| f.name == name).unwrap()]
    };
    // p1 owns i1 (picked by c1, c2): 2. p2 owns i1 and i2: 2 + 1 = 3.
    assert_eq!(total("p1"), 2.0);
    assert_eq!(total("p2"), 3.0);
    // The inner sum over consumers is one interm fluent per item, shared
    // by both providers.
    assert_eq!(t.interms.len(), 2, "{:?}", t.interms);
}

/// With `a => b` (a needs b), the legal sets are {}, {b} and {a, b},
/// whichever of the two is declared first: rddlsim's ActionGenerator
/// reaches {a, b} by adding b, then a. The random policy's candidates and
/// its mean follow: reward 40 for {a, b}, 1 for {b}, 0 for noop, so the
/// mean of one step is (0 + 1 + 40) / 3.
#[test]
fn random_candidates_do_not_depend_on_declaration_order() {
    for order in [["a", "b"], ["b", "a"]] {
        let text = format!(
            "domain d {{
                pvariables {{
                    s : {{ state-fluent, bool, default = false }};
                    {} : {{ action-fluent, bool, default = false }};
                    {} : {{ action-fluent, bool, default = false }};
                }};
                cpfs {{ s' = s; }};
                reward = 40 * (a ^ b) + (b ^ ~a);
                action-preconditions {{ a => b; }};
            }}
            instance i {{ domain = d; max-nondef-actions = 2; horizon = 1; discount = 1.0; }}",
            order[0], order[1]
        );
        let t = ground_text(&text);
        let mut sim = Simulator::new(&t);
        let cands = RandomBool::candidates(&mut sim, &t.init).unwrap();
        assert_eq!(cands.len(), 3, "declared {order:?}: {cands:?}");
        let stats = run(&t, &mut RandomBool::new(), 6000, 5).unwrap();
        let want = 41.0 / 3.0;
        // sd of one round is about 18.6; 4 standard errors over 6000 rounds.
        assert!(
            (stats.mean - want).abs() < 4.0 * 18.6 / (6000f64).sqrt(),
            "declared {order:?}: mean {} against {want}",
            stats.mean
        );
    }
}

/// Without max-nondef-actions any number of actions may be on; with 30
/// free actions (2^30 sets) the policy does not enumerate but builds a
/// legal set at random, and stays fast and legal.
#[test]
fn random_on_too_many_sets_builds_a_legal_set() {
    let mut pv = String::new();
    let mut names = Vec::new();
    for k in 0..30 {
        pv.push_str(&format!(
            "g{k} : {{ action-fluent, bool, default = false }};\n"
        ));
        names.push(format!("g{k}"));
    }
    let text = format!(
        "domain d {{
            pvariables {{ s : {{ state-fluent, bool, default = false }}; {pv} }};
            cpfs {{ s' = s; }};
            reward = {};
            action-preconditions {{ ~(g0 ^ g1); }};
        }}
        instance i {{ domain = d; horizon = 20; discount = 1.0; }}",
        names.join(" + ")
    );
    let t = ground_text(&text);
    let mut sim = Simulator::new(&t);
    assert!(RandomBool::candidates(&mut sim, &t.init).is_none());
    let mut pol = RandomBool::new();
    let mut r = rng(9);
    let mut a = t.noop();
    let mut sizes = std::collections::BTreeSet::new();
    for _ in 0..200 {
        pol.act(&mut sim, &t.init, 1, &mut r, &mut a);
        assert!(sim.check_actions(&t.init, &a).is_ok(), "{a:?}");
        sizes.insert(a.iter().filter(|&&v| v != 0.0).count());
    }
    // Sizes are drawn from 0 to 30; 200 draws see many of them.
    assert!(sizes.len() > 10, "{sizes:?}");
}

/// The rows of `tests/data/reference/newer.md`: (year, domain folder,
/// instance file, policy, rounds, mean, sd) measured with rddlsim (2018)
/// and pyRDDLGym (2023).
#[allow(clippy::type_complexity)]
fn reference_rows() -> Vec<(String, String, String, String, usize, f64, f64)> {
    let text = std::fs::read_to_string(crate::common::data("reference/newer.md")).unwrap();
    text.lines()
        .filter(|l| l.starts_with("| 20"))
        .map(|l| {
            let c: Vec<&str> = l.trim_matches('|').split('|').map(str::trim).collect();
            (
                c[0].to_string(),
                c[1].to_string(),
                c[2].to_string(),
                c[4].to_string(),
                c[5].parse().unwrap(),
                c[6].parse().unwrap(),
                c[7].parse().unwrap(),
            )
        })
        .collect()
}

/// Noop agrees with the reference tool of each year on instance 1 and the
/// largest instance of every IPPC 2018 and 2023 domain.
#[test]
fn noop_agrees_with_rddlsim_and_pyrddlgym_on_the_newer_corpus() {
    let rows = reference_rows();
    assert!(rows.len() >= 16, "{} reference rows", rows.len());
    let mut failures = Vec::new();
    let mut illegal = 0;
    for (year, domain, file, policy, n_theirs, theirs, sd_theirs) in rows {
        let dir = crate::common::corpus(&format!("rddl-newer/ippc{year}/{domain}"));
        // Wildlife preserve has a folder per problem: p<k>/instance<k>.rddl.
        let (dom, inst) = if dir.join("domain.rddl").exists() {
            (dir.join("domain.rddl"), dir.join(&file))
        } else {
            let k = file
                .trim_start_matches("instance")
                .trim_end_matches(".rddl");
            let p = dir.join(format!("p{k}"));
            (p.join("domain.rddl"), p.join(&file))
        };
        let task = relplan_task::load::load(&[dom, inst], None).unwrap();
        if policy == "noop (illegal)" {
            // The reference tool stopped on a violated precondition: so must we.
            match run(&task, &mut Noop, 1, 11) {
                Err(e) => assert!(e.to_string().contains("precondition"), "{domain}: {e}"),
                Ok(s) => failures.push(format!(
                    "{year} {domain} {file}: noop ran (mean {})",
                    s.mean
                )),
            }
            illegal += 1;
            continue;
        }
        // A deterministic noop needs few rounds; RecSim's largest steps slowly.
        let n = if sd_theirs == 0.0 { 2 } else { 400 };
        let stats = run(&task, &mut Noop, n, 11).unwrap();
        let tol = 4.0 * (sd_theirs.powi(2) / n_theirs as f64 + stats.sd.powi(2) / n as f64).sqrt()
            + 1e-6 * theirs.abs().max(1.0);
        if policy == "noop (differs)" {
            // rddlsim's double Bernoulli draw under `&`: recorded, not checked.
            continue;
        }
        if (stats.mean - theirs).abs() > tol {
            failures.push(format!(
                "{year} {domain} {file}: ours {:.4} (sd {:.4}), theirs {theirs} (sd {sd_theirs}), tolerance {tol:.4}",
                stats.mean, stats.sd
            ));
        }
    }
    assert_eq!(illegal, 8);
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// Real- and int-valued actions are drawn within the bounds the
/// preconditions give them (`lo <= a <= hi` with constants, as pyRDDLGym
/// derives its action spaces): uniformly when both bounds are finite, a
/// standard normal when there are none; and max-nondef-actions holds.
#[test]
fn random_draws_numeric_actions_within_their_bounds() {
    let text = "
        domain d {
            pvariables {
                LO : { non-fluent, real, default = 2.0 };
                s : { state-fluent, real, default = 0.0 };
                a : { action-fluent, real, default = 0.0 };
                n : { action-fluent, int, default = 0 };
                u : { action-fluent, real, default = 0.0 };
            };
            cpfs { s' = a + n + u; };
            reward = s;
            action-preconditions { a >= LO ^ a <= 5.0; 0 <= n; n <= 3; };
        }
        instance i { domain = d; horizon = 1; discount = 1.0; }";
    let t = ground_text(text);
    let idx = |name: &str| t.action_index(name).unwrap();
    let (ia, iz, iu) = (idx("a"), idx("n"), idx("u"));
    let mut sim = Simulator::new(&t);
    let mut pol = RandomBool::new();
    let mut r = rng(21);
    let mut acts = t.noop();
    const N: usize = 4000;
    let (mut sum_a, mut sum_u, mut sum_u2) = (0.0, 0.0, 0.0);
    let mut ns = [0usize; 4];
    for _ in 0..N {
        pol.act(&mut sim, &t.init, 1, &mut r, &mut acts);
        assert!(sim.check_actions(&t.init, &acts).is_ok(), "{acts:?}");
        assert!((2.0..=5.0).contains(&acts[ia]), "{acts:?}");
        sum_a += acts[ia];
        ns[acts[iz] as usize] += 1;
        sum_u += acts[iu];
        sum_u2 += acts[iu] * acts[iu];
    }
    let n = N as f64;
    // Uniform on [2, 5]: mean 3.5, sd 3 / sqrt(12).
    assert!(
        (sum_a / n - 3.5).abs() < 4.0 * (3.0 / 12f64.sqrt()) / n.sqrt(),
        "{}",
        sum_a / n
    );
    // Uniform on {0, 1, 2, 3}.
    for c in ns {
        let p = c as f64 / n;
        assert!(
            (p - 0.25).abs() < 4.0 * (0.25f64 * 0.75 / n).sqrt(),
            "{ns:?}"
        );
    }
    // Unbounded: a standard normal.
    let (m, var) = (sum_u / n, sum_u2 / n - (sum_u / n).powi(2));
    assert!(
        m.abs() < 4.0 / n.sqrt() && (var - 1.0).abs() < 0.15,
        "{m} {var}"
    );

    // With max-nondef-actions = 1, at most one action leaves its default.
    let t = ground_text(&text.replace("horizon = 1;", "max-nondef-actions = 1; horizon = 1;"));
    let mut sim = Simulator::new(&t);
    let mut pol = RandomBool::new();
    let mut acts = t.noop();
    for _ in 0..200 {
        pol.act(&mut sim, &t.init, 1, &mut r, &mut acts);
        let changed = acts.iter().zip(t.noop()).filter(|(x, d)| **x != *d).count();
        assert!(changed <= 1, "{acts:?}");
    }
}

/// A factored sum in a precondition is written in place, never hoisted
/// into an interm fluent: preconditions are checked without computing
/// interm fluents, so a hoisted sum would read as 0 and allow everything.
#[test]
fn factored_sums_in_preconditions_still_constrain() {
    let text = "
        domain d {
            types { c : object; i : object; p : object; };
            pvariables {
                BY(p, i) : { non-fluent, bool, default = false };
                s : { state-fluent, bool, default = false };
                pick(c, i) : { action-fluent, bool, default = false };
            };
            cpfs { s' = s; };
            reward = 1;
            action-preconditions {
                forall_{?p : p} [(sum_{?c : c, ?i : i} [pick(?c, ?i) ^ BY(?p, ?i)]) <= 1];
            };
        }
        non-fluents nf {
            domain = d;
            objects { c : {c1, c2}; i : {i1, i2}; p : {p1, p2}; };
            non-fluents { BY(p1, i1); BY(p2, i2); };
        }
        instance inst { domain = d; non-fluents = nf; max-nondef-actions = 2; horizon = 2; discount = 1.0; }";
    let t = ground_text(text);
    let mut sim = Simulator::new(&t);
    let set = |names: &[&str]| {
        let mut a = t.noop();
        for n in names {
            a[t.action_index(n).unwrap()] = 1.0;
        }
        a
    };
    // Two picks of p1's item: p1's sum is 2.
    assert!(sim
        .check_actions(&t.init, &set(&["pick(c1, i1)", "pick(c2, i1)"]))
        .is_err());
    // One pick of each provider's item: both sums are 1.
    assert!(sim
        .check_actions(&t.init, &set(&["pick(c1, i1)", "pick(c2, i2)"]))
        .is_ok());
    // And the random policy's incremental checks agree.
    let cands = RandomBool::candidates(&mut sim, &t.init).unwrap();
    for a in &cands {
        assert!(sim.check_actions(&t.init, a).is_ok(), "{a:?}");
    }
    // noop, 4 singletons, and the pairs that do not pick one provider's item twice:
    // of the 6 pairs, (c1 i1, c2 i1) and (c1 i2, c2 i2) are out.
    assert_eq!(cands.len(), 1 + 4 + 4);
}
