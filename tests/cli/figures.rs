//! Figures quoted in `docs/` agree with the results files their commands
//! write (stale numbers are bugs).

use crate::common::root;

/// docs/rddl-newer.md quotes `relplan bench survey`'s summary line, which
/// is made from docs/results/survey/summary.json.
#[test]
fn the_survey_quote_matches_its_results_file() {
    let json: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(root().join("docs/results/survey/summary.json")).unwrap(),
    )
    .unwrap();
    let n = |k: &str| {
        json[k]
            .as_u64()
            .unwrap_or_else(|| panic!("summary.json has no {k}"))
    };
    let line = format!(
        "Survey: {} sets, {} check; {} instances: {} ground and simulate, {} fail, {} time out, {} crash",
        n("sets"),
        n("sets_checked"),
        n("instances"),
        n("simulated"),
        n("failed"),
        n("timeouts"),
        n("crashed")
    );
    let doc = std::fs::read_to_string(root().join("docs/rddl-newer.md")).unwrap();
    assert!(
        doc.contains(&line),
        "docs/rddl-newer.md should say:\n{line}"
    );
    // The csv has a row per refused set and per instance.
    let csv = std::fs::read_to_string(root().join("docs/results/survey/survey.csv")).unwrap();
    let rows = csv.lines().count() - 1;
    let refused = n("sets") - n("sets_checked");
    assert_eq!(rows as u64, refused + n("instances"));
}
