//! PROST's planner strings: each configuration PROST names, expanded as
//! PROST's `search_engine.cc` expands it, maps onto relplan's THTS
//! settings; what relplan does not implement is refused by name.

use relplan_plan::prost::{parse, settings, ProstError, Value};
use relplan_plan::thts::{Backup, Config, Initializer, Recommendation};
use std::time::Duration;

fn cfg(s: &str) -> Config {
    settings(s, &Config::default())
        .unwrap_or_else(|e| panic!("{s}: {e}"))
        .config
}

#[test]
fn the_syntax_is_prosts_brackets_and_parameter_pairs() {
    let s =
        parse("[PROST -s 1 -se [THTS -act [UCB1] -init [Expand -h [IDS -sd 15] -iv 5]]]").unwrap();
    assert_eq!(s.name, "PROST");
    assert_eq!(s.params[0], ("-s".into(), Value::Word("1".into())));
    let Value::Spec(se) = &s.params[1].1 else {
        panic!()
    };
    assert_eq!(se.name, "THTS");
    assert_eq!(
        se.to_string(),
        "[THTS -act [UCB1] -init [Expand -h [IDS -sd 15] -iv 5]]"
    );
    for bad in [
        "PROST",
        "[PROST",
        "[PROST -se]",
        "[ -s 1]",
        "[PROST 1]",
        "[IPC2014] x",
    ] {
        assert!(matches!(parse(bad), Err(ProstError::Syntax(_))), "{bad}");
    }
}

#[test]
fn prosts_configurations_map_to_their_ingredients() {
    // IPC2014 = THTS -act [UCB1] -out [UMC] -backup [PB] -init [Expand -h [IDS]].
    let c = settings("[PROST -s 7 -se [IPC2014 -t 0.25]]", &Config::default()).unwrap();
    assert_eq!(c.seed, Some(7));
    let c = c.config;
    assert_eq!(
        (c.backup, c.init),
        (Backup::PartialBellman, Initializer::Ids)
    );
    assert_eq!(c.time_per_decision, Some(Duration::from_millis(250)));
    assert_eq!(c.new_nodes_per_trial, Some(1));
    assert_eq!(c.recommend, Recommendation::BestValue);
    // relplan's `uct` is that configuration: the same ingredients.
    let uct = Config::default();
    assert_eq!(
        (
            uct.backup,
            uct.init,
            uct.recommend,
            uct.new_nodes_per_trial,
            uct.max_search_depth
        ),
        (
            c.backup,
            c.init,
            c.recommend,
            c.new_nodes_per_trial,
            c.max_search_depth
        )
    );
    // IPC2011 = THTS -act [UCB1] -out [MC] -backup [MC]
    //   -init [Expand -h [IDS -sd 15] -iv 5 -hw 1.0] -ndn H -sd 15.
    let c = cfg("[IPC2011]");
    assert_eq!((c.backup, c.init), (Backup::MonteCarlo, Initializer::Ids));
    assert_eq!(
        (c.ids_max_depth, c.init_weight, c.heuristic_weight),
        (15, 5, 1.0)
    );
    assert_eq!(
        (c.new_nodes_per_trial, c.max_search_depth),
        (None, Some(15))
    );
    // UCT = THTS -act [UCB1] -out [MC] -backup [MC]; with PROST's advice
    // for the common variant, -init [Expand -h [RandomWalk]].
    let c = cfg("[UCT -init [Expand -h [RandomWalk]] -rec [MPA]]");
    assert_eq!(
        (c.backup, c.init, c.recommend),
        (
            Backup::MonteCarlo,
            Initializer::RandomWalk,
            Recommendation::MostVisited
        )
    );
    // UCTStar = -out [UMC] -backup [PB]; DP-UCT adds -ndn H.
    assert_eq!(cfg("[UCTStar]").backup, Backup::PartialBellman);
    let c = cfg("[DP-UCT]");
    assert_eq!(
        (c.backup, c.new_nodes_per_trial),
        (Backup::PartialBellman, None)
    );
    // Parameters after a shortcut override its own.
    let c = cfg("[IPC2011 -ndn 3 -sd 5 -r 100 -T TRIALS]");
    assert_eq!(
        (c.new_nodes_per_trial, c.max_search_depth),
        (Some(3), Some(5))
    );
    assert_eq!((c.iterations, c.time_per_decision), (Some(100), None));
    // The full THTS form of the example.
    let c = cfg(
        "[PROST -se [THTS -act [UCB1] -out [MC] -backup [MC] -init [Expand -h [IDS]] -rec [EXPH]]]",
    );
    assert_eq!((c.backup, c.init), (Backup::MonteCarlo, Initializer::Ids));
}

#[test]
fn what_relplan_does_not_implement_is_refused_by_name() {
    for (s, names) in [
        ("[PROST -se [MaxUCT]]", "MaxMC"),
        ("[PROST -se [BFS]]", "BFS"),
        ("[PROST -se [THTS -backup [MaxMC]]]", "MaxMC"),
        ("[PROST -se [THTS -act [EBA]]]", "-act [EBA]"),
        (
            "[PROST -se [THTS -out [MC] -backup [PB]]]",
            "-out [MC] with -backup [PB]",
        ),
        (
            "[PROST -se [THTS -out [UMC] -backup [MC]]]",
            "-out [UMC] with -backup [MC]",
        ),
        ("[PROST -ram 2000000 -se [IPC2014]]", "-ram"),
        ("[PROST -se [IPC2014 -foo 1]]", "-foo"),
        ("[PROST -se [THTS -init [Single -h [IDS]]]]", "Single"),
        ("[PROST -se [IDS]]", "IDS"),
        ("[PROST -se [Lookahead]]", "Lookahead"),
    ] {
        match settings(s, &Config::default()) {
            Err(e @ ProstError::Unsupported(_)) => {
                assert!(e.to_string().contains(names), "{s}: {e}")
            }
            other => panic!("{s}: {other:?}"),
        }
    }
    assert!(matches!(
        settings("[PROST -se [IPC2014 -t soon]]", &Config::default()),
        Err(ProstError::BadValue { .. })
    ));
}
