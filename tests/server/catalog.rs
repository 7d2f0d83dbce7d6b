//! The catalog: what a directory serves, and why a part of it is not.

use crate::common::{domain, tmp};
use relplan_server::Catalog;

#[test]
fn a_broken_set_is_reported_with_its_diagnostics_and_the_rest_is_served() {
    let dir = tmp("catalog");
    let good = dir.path().join("a-good");
    let twin = dir.path().join("b-twin");
    let bad = dir.path().join("c-bad");
    for d in [&good, &twin, &bad] {
        std::fs::create_dir_all(d).unwrap();
    }
    for f in ["domain.rddl", "instance1.rddl"] {
        let from = domain("triangle-tireworld").join(f);
        std::fs::copy(&from, good.join(f)).unwrap();
        std::fs::copy(&from, twin.join(f)).unwrap();
    }
    std::fs::write(
        bad.join("d.rddl"),
        "domain broken {\n  pvariables { p : { state-fluent, bool, default = false }; };\n  cpfs { p' = q; };\n  reward = 0;\n}\n",
    )
    .unwrap();
    let (cat, problems) = Catalog::load(dir.path()).unwrap();
    assert!(
        cat.instances.contains_key("triangle_tireworld_1"),
        "{problems:?}"
    );
    assert_eq!(problems.len(), 2, "{problems:?}");
    // The second copy of a name: the first folder's is served.
    assert!(
        problems[0].contains("triangle_tireworld_1") && problems[0].contains("b-twin"),
        "{problems:?}"
    );
    // The broken set: where, what and how many.
    let p = &problems[1];
    assert!(p.contains("c-bad is not served"), "{p}");
    assert!(p.contains("d.rddl:3:15"), "{p}");
    assert!(p.contains("undefined fluent `q`"), "{p}");
    assert!(p.contains("1 error(s)"), "{p}");
}
