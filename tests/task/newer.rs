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

/// Noop and the random baselines agree with the reference tool of each
/// year on instance 1 and the largest instance of every IPPC 2018 and 2023
/// domain: rddlsim's NoopPolicy and RandomConcurrentPolicy (2018), and
/// pyRDDLGym's default actions and its RandomAgent over every action
/// (2023), whose rule is relplan's `random` there (every action fluent
/// free: each boolean one on with probability 1/2, each real one uniform
/// within its bounds).
#[test]
fn baselines_agree_with_rddlsim_and_pyrddlgym_on_the_newer_corpus() {
    let rows = reference_rows();
    assert!(rows.len() >= 16, "{} reference rows", rows.len());
    let mut failures = Vec::new();
    let mut checked = std::collections::BTreeMap::<String, usize>::new();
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
        // `noop`, `random`, `random-concurrent`, each perhaps with a
        // qualifier: `(illegal)` where the reference tool stopped on a
        // violated precondition, `(differs)` where it is known to differ.
        let (base, qualifier) = match policy.split_once(" (") {
            Some((b, q)) => (b, q.trim_end_matches(')')),
            None => (policy.as_str(), ""),
        };
        let mut pol = relplan_task::sim::policy::by_name(base)
            .unwrap_or_else(|| panic!("unknown policy {base} in the reference file"));
        let task = relplan_task::load::load(&[dom, inst], None).unwrap();
        *checked.entry(policy.clone()).or_default() += 1;
        if qualifier == "illegal" {
            // The reference tool stopped on a violated precondition: so must
            // we (a random policy may take some rounds to get there).
            let rounds = if base == "noop" { 1 } else { 100 };
            match run(&task, pol.as_mut(), rounds, 11) {
                Err(e) => assert!(e.to_string().contains("precondition"), "{domain}: {e}"),
                Ok(s) => failures.push(format!(
                    "{year} {domain} {file}: {policy} ran {rounds} rounds (mean {})",
                    s.mean
                )),
            }
            continue;
        }
        if qualifier == "differs" {
            // rddlsim's double Bernoulli draw under `&`: recorded, not checked.
            continue;
        }
        // A deterministic baseline needs few rounds; the larger instances
        // step slowly in a test build.
        let n = if sd_theirs == 0.0 {
            2
        } else if file == "instance1.rddl" {
            400
        } else {
            50
        };
        let stats = run(&task, pol.as_mut(), n, 11).unwrap();
        let tol = 4.0 * (sd_theirs.powi(2) / n_theirs as f64 + stats.sd.powi(2) / n as f64).sqrt()
            + 1e-6 * theirs.abs().max(1.0);
        if (stats.mean - theirs).abs() > tol {
            failures.push(format!(
                "{year} {domain} {file} {policy}: ours {:.4} (sd {:.4}), theirs {theirs} (sd {sd_theirs}), tolerance {tol:.4}",
                stats.mean, stats.sd
            ));
        }
    }
    let count = |p: &str| checked.get(p).copied().unwrap_or(0);
    assert_eq!(count("noop (illegal)"), 8, "{checked:?}");
    assert_eq!(count("random-concurrent (illegal)"), 8, "{checked:?}");
    assert!(count("random") >= 14, "{checked:?}");
    assert!(count("random-concurrent") >= 5, "{checked:?}");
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

/// rddlsim's RandomConcurrentPolicy visits action fluents in the iteration
/// order of a Java `HashMap` of all pvariables. The expected orders were
/// printed by Java 17 itself: a `HashMap` filled with these names in
/// declaration order, under keys hashed as rddlsim's `PVAR_NAME` (the
/// name with `-` as `_`, lower case), then walked with `entrySet()`.
#[test]
fn random_concurrent_visits_fluents_in_rddlsim_hash_map_order() {
    use relplan_task::sim::policy::java_hash_map_order;
    let cases = [
        (
            "ippc2018/manufacturer",
            "current-price-level SALARY_LOBBYIST good-in-stock-for-sale lobbyist-applies purchase-produce-sell marketing-manager-applies PROCESSED_TO have-marketing-manager PRICE_LEVEL_PROB good-in-stock BUILD_FACTORY_COST PROB_PRODUCTION_MANAGER_APPLIES have-factory construction-progress-factory MAX_NUM_FACTORIES price-trend have-lobbyist PRICE SALARY_MARKETING_MANAGER purchase-produce produce-for-sale hire-production-manager PRICE_TREND_CHANGE_PROB have-production-manager build-factory production-manager-applies hire-marketing-manager hire-lobbyist sell purchase PROB_MARKETING_MANAGER_APPLIES PROB_LOBBYIST_APPLIES SALARY_PRODUCTION_MANAGER produce PRICE_LEVEL_FACTOR MARKETING_MANAGER_BONUS LOBBYIST_BONUS PROB_CONSTRUCTION_DELAY_FACTORY",
        ),
        (
            "ippc2018/cooperativerecon",
            "pictureTaken repair lifeDetected OBJECT_AT GOOD_PIC_REWARD down ADJACENT_LEFT CAMERA_TOOL DETECT_PROB_WITH_SUPPORT ADJACENT_DOWN up ADJACENT_UP waterDetected lifeChecked DETECT_PROB_DAMAGED DETECT_PROB_DAMAGED_WITH_SUPPORT ADJACENT_RIGHT DETECT_PROB WATER_TOOL BAD_PIC_REWARD right DAMAGE_PROB use-tool-on support-agent left damaged waterChecked HAS_TOOL lifeChecked2 LIFE_TOOL agent-at BASE",
        ),
    ];
    for (dir, java) in cases {
        let d = crate::common::corpus(&format!("rddl-newer/{dir}"));
        let task =
            relplan_task::load::load(&[d.join("domain.rddl"), d.join("instance1.rddl")], None)
                .unwrap();
        let names = &task.pvariables;
        assert_eq!(names.len(), java.split(' ').count(), "{dir}");
        let pos = java_hash_map_order(names);
        let mut ours = vec![""; names.len()];
        for (i, &p) in pos.iter().enumerate() {
            ours[p] = names[i].as_str();
        }
        assert_eq!(ours.join(" "), java, "{dir}");
    }
}

/// RandomConcurrentPolicy's rule on a small task: with no constraint and
/// four free actions, each is on with probability 1/2 independently; a
/// limit of max-nondef-actions = 1 keeps the first kept one only; and a
/// precondition `b => a` means b is only kept when a already is.
#[test]
fn random_concurrent_follows_rddlsim_rule() {
    let text = |max: &str, pre: &str| {
        format!(
            "domain d {{
                pvariables {{
                    s : {{ state-fluent, bool, default = false }};
                    a : {{ action-fluent, bool, default = false }};
                    b : {{ action-fluent, bool, default = false }};
                    c : {{ action-fluent, bool, default = false }};
                    e : {{ action-fluent, bool, default = false }};
                }};
                cpfs {{ s' = s; }};
                reward = a + 2 * b + 4 * c + 8 * e;
                action-preconditions {{ {pre} }};
            }}
            non-fluents nf {{ domain = d; }}
            instance i {{ domain = d; non-fluents = nf; {max} horizon = 1; discount = 1.0; }}"
        )
    };
    let draws = |t: &GroundTask, n: usize| {
        let mut pol = relplan_task::sim::policy::RandomConcurrent::default();
        let mut sim = Simulator::new(t);
        let mut r = rng(3);
        let mut out = t.noop();
        (0..n)
            .map(|_| {
                pol.act(&mut sim, &t.init, 1, &mut r, &mut out);
                out.clone()
            })
            .collect::<Vec<_>>()
    };
    let n = 4000;
    // Free: each action on about half the time, all 16 sets seen.
    let t = ground_text(&text("", ""));
    let all = draws(&t, n);
    for i in 0..4 {
        let on = all.iter().filter(|a| a[i] == 1.0).count() as f64 / n as f64;
        assert!((on - 0.5).abs() < 0.04, "action {i}: {on}");
    }
    let sets: std::collections::BTreeSet<Vec<u64>> = all
        .iter()
        .map(|a| a.iter().map(|v| *v as u64).collect())
        .collect();
    assert_eq!(sets.len(), 16);
    // At most one: noop when every coin says "leave it" (1/16), else one.
    let t = ground_text(&text("max-nondef-actions = 1;", ""));
    let one = draws(&t, n);
    assert!(one.iter().all(|a| a.iter().sum::<f64>() <= 1.0));
    let noop = one.iter().filter(|a| a.iter().sum::<f64>() == 0.0).count() as f64 / n as f64;
    assert!((noop - 1.0 / 16.0).abs() < 0.02, "{noop}");
    // `b => a`: b kept only with a on, and both together happen.
    let t = ground_text(&text("", "b => a;"));
    let (ia, ib) = (t.action_index("a").unwrap(), t.action_index("b").unwrap());
    let linked = draws(&t, n);
    assert!(linked.iter().all(|x| x[ib] == 0.0 || x[ia] == 1.0));
    assert!(linked.iter().any(|x| x[ib] == 1.0));
}

/// Conjunctions and disjunctions of operands that draw nothing are
/// emitted with early exits (cheapest operand first): on every assignment
/// of their fluents they give the value of the plain conjunction.
#[test]
fn short_circuit_conjunctions_mean_the_plain_ones() {
    let text = "
        domain d {
            types { o : object; };
            pvariables {
                X(o) : { non-fluent, real, default = 0.0 };
                s(o) : { state-fluent, bool, default = false };
                v(o) : { state-fluent, real, default = 0.0 };
                go(o) : { action-fluent, bool, default = false };
            };
            cpfs { s'(?x) = ~s(?x); v'(?x) = v(?x) + 1; };
            reward = (sum_{?x : o} [exists_{?y : o} [sqrt[pow[v(?x) - X(?y), 2] + pow[v(?y), 2]] < 2 ^ go(?y)]])
                   + 10 * (forall_{?x : o} [s(?x) | v(?x) * v(?x) + abs[v(?x) - 1] > 3]);
        }
        non-fluents nf { domain = d; objects { o : {o1, o2, o3}; }; non-fluents { X(o1) = 1.0; X(o2) = -2.0; }; }
        instance i { domain = d; non-fluents = nf; max-nondef-actions = pos-inf; horizon = 1; discount = 1.0; }";
    let t = ground_text(text);
    let ops: Vec<_> = t.reward.iter().flat_map(|c| c.ops.iter()).collect();
    assert!(ops
        .iter()
        .any(|o| matches!(o, relplan_task::ground::Op::JumpIfZero(_))));
    let mut sim = Simulator::new(&t);
    let mut r = rng(9);
    let vals = [-3.0, -1.0, 0.0, 0.5, 1.0, 2.5];
    for k in 0..4000usize {
        let mut state = t.init.clone();
        let mut acts = t.noop();
        let mut bits = k;
        for (i, f) in t.state.iter().enumerate() {
            state[i] = if f.range == relplan_task::ground::Range::Bool {
                let b = (bits & 1) as f64;
                bits >>= 1;
                b
            } else {
                let v = vals[bits % vals.len()];
                bits /= vals.len();
                v
            };
        }
        for a in acts.iter_mut() {
            *a = ((k * 7 + bits) % 3 == 0) as u8 as f64;
            bits /= 2;
        }
        let idx = |name: &str| t.state.iter().position(|f| f.name == name).unwrap();
        let v = |o: &str| state[idx(&format!("v({o})"))];
        let s = |o: &str| state[idx(&format!("s({o})"))] != 0.0;
        let go = |o: &str| acts[t.action_index(&format!("go({o})")).unwrap()] != 0.0;
        let x = |o: &str| match o {
            "o1" => 1.0,
            "o2" => -2.0,
            _ => 0.0,
        };
        let objs = ["o1", "o2", "o3"];
        let exists: f64 = objs
            .iter()
            .map(|xo| {
                objs.iter()
                    .any(|yo| ((v(xo) - x(yo)).powi(2) + v(yo).powi(2)).sqrt() < 2.0 && go(yo))
                    as u8 as f64
            })
            .sum();
        let forall =
            objs.iter()
                .all(|o| s(o) || v(o) * v(o) + (v(o) - 1.0).abs() > 3.0) as u8 as f64;
        let want = exists + 10.0 * forall;
        let got = sim.step(&state, &acts, &mut r).unwrap();
        assert_eq!(got, want, "state {state:?} actions {acts:?}");
    }
}

/// A product with a false (zero) factor grounds to 0, as in Reservoir's
/// `RES_CONNECT(?in, ?r) * outflow(?in)` sums, unless the other factor
/// draws: then it is kept, so its draw is still made.
#[test]
fn zero_factors_fold_unless_the_other_factor_draws() {
    let text = |reward: &str| {
        format!(
            "domain d {{
                types {{ o : object; }};
                pvariables {{
                    C(o) : {{ non-fluent, bool, default = false }};
                    v(o) : {{ state-fluent, real, default = 1.0 }};
                }};
                cpfs {{ v'(?x) = v(?x) + 1; }};
                reward = {reward};
            }}
            non-fluents nf {{ domain = d; objects {{ o : {{o1, o2, o3}}; }}; non-fluents {{ C(o2); }}; }}
            instance i {{ domain = d; non-fluents = nf; horizon = 1; discount = 1.0; }}"
        )
    };
    use relplan_task::ground::Op;
    let t = ground_text(&text("sum_{?x : o} [C(?x) * v(?x)]"));
    let ops: Vec<Op> = t.reward.iter().flat_map(|c| c.ops.clone()).collect();
    // Only o2's term is left.
    assert_eq!(
        ops.iter().filter(|o| matches!(o, Op::State(_))).count(),
        1,
        "{ops:?}"
    );
    assert_eq!(first_reward(&t), 1.0);
    let t = ground_text(&text("sum_{?x : o} [C(?x) * Normal(v(?x), 1)]"));
    let ops: Vec<Op> = t.reward.iter().flat_map(|c| c.ops.clone()).collect();
    assert_eq!(
        ops.iter().filter(|o| matches!(o, Op::Draw(_))).count(),
        3,
        "{ops:?}"
    );
}
