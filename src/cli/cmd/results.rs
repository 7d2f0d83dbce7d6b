//! `relplan results`: a server's results log, summarized.

use crate::error::CliResult;
use anyhow::Context;
use relplan_server::RoundRecord;
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct ResultsArgs {
    /// The JSON-lines log written by `relplan serve --log`.
    pub log: PathBuf,
}

pub fn run(args: ResultsArgs) -> CliResult {
    let (records, bad) = relplan_server::read_log(&args.log)
        .with_context(|| format!("reading {}", args.log.display()))?;
    if records.is_empty() && bad > 0 {
        return Err(crate::error::CliError::Input(format!(
            "{}: none of its {bad} line(s) is a round record of `relplan serve --log`",
            args.log.display()
        )));
    }
    print!("{}", summarize(&records));
    if bad > 0 {
        println!("({bad} line(s) of the log could not be read)");
    }
    Ok(0)
}

/// A summary per client and instance: rounds, mean ± se, turns, errors.
pub fn summarize(records: &[RoundRecord]) -> String {
    let mut groups: std::collections::BTreeMap<(String, String), Vec<&RoundRecord>> =
        std::collections::BTreeMap::new();
    for r in records {
        groups
            .entry((r.client.clone(), r.instance.clone()))
            .or_default()
            .push(r);
    }
    let mut out = format!(
        "{:<20} {:<34} {:>6} {:>20} {:>8} {:>7} {:>20}\n",
        "client", "instance", "rounds", "mean ± se", "turns", "errors", "regret ± se"
    );
    // One round has no standard error (a 0 would claim certainty).
    let se_text = |n: usize, se: f64| {
        if n < 2 {
            "–".to_string()
        } else {
            format!("{se:.4}")
        }
    };
    for ((client, instance), rs) in groups {
        let rewards: Vec<f64> = rs.iter().map(|r| r.reward).collect();
        let (mean, _, se) = relplan_task::sim::run::summary(&rewards);
        // Only when every round of the group was valued.
        let regrets: Option<Vec<f64>> = rs.iter().map(|r| r.regret).collect();
        let regret = match regrets {
            Some(v) if !v.is_empty() => {
                let (m, _, se) = relplan_task::sim::run::summary(&v);
                format!("{m:.4} ± {}", se_text(v.len(), se))
            }
            _ => "–".to_string(),
        };
        out.push_str(&format!(
            "{:<20} {:<34} {:>6} {:>20} {:>8} {:>7} {:>20}\n",
            client,
            instance,
            rs.len(),
            format!("{mean:.4} ± {}", se_text(rs.len(), se)),
            rs.iter().map(|r| r.turns).sum::<u64>(),
            rs.iter().map(|r| r.errors).sum::<u64>(),
            regret
        ));
    }
    out
}
