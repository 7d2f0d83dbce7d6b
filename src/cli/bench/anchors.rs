//! The reference figures of `../shared/reference/anchors.md`: speed and
//! planning quality of rddlsim, pyRDDLGym and PROST on these machines.

use std::path::Path;

/// A speed figure from anchors.md: steps per second, `None` where the table
/// has none. Ranges (`4.4k–4.6k`) give their upper end, so ratios are
/// against the reference tool's best.
fn parse_rate(s: &str) -> Option<f64> {
    let s = s.trim();
    let last = s.split('–').next_back()?.trim();
    if last.is_empty() || last == "-" || last == "–" {
        return None;
    }
    let (num, mult) = match last.strip_suffix('k') {
        Some(n) => (n, 1000.0),
        None => (last, 1.0),
    };
    num.trim().parse::<f64>().ok().map(|v| v * mult)
}

/// rddlsim noop, rddlsim random and pyRDDLGym random steps/s by instance name,
/// from the speed table of `anchors.md`.
pub fn speed_anchors(anchors: &Path) -> std::io::Result<Vec<(String, [Option<f64>; 3])>> {
    let text = std::fs::read_to_string(anchors)?;
    let mut out = Vec::new();
    let mut in_table = false;
    for line in text.lines() {
        if line.starts_with("| instance | rddlsim steps/s") {
            in_table = true;
            continue;
        }
        if !in_table {
            continue;
        }
        if !line.starts_with('|') {
            break;
        }
        let cols: Vec<&str> = line.trim_matches('|').split('|').map(str::trim).collect();
        if cols.len() < 4 || cols[0].starts_with("---") {
            continue;
        }
        out.push((
            cols[0].to_string(),
            [
                parse_rate(cols[1]),
                parse_rate(cols[2]),
                parse_rate(cols[3]),
            ],
        ));
    }
    Ok(out)
}

/// One instance's row of the anchors: rddlsim's noop and random means and
/// PROST's mean, where the tables give them.
#[derive(Clone, Debug, Default)]
pub struct QualityAnchor {
    /// The IPPC year the baseline table gives (PROST's table names none; its
    /// runs are on the same files).
    pub year: Option<String>,
    pub noop: Option<f64>,
    pub random: Option<f64>,
    pub prost: Option<f64>,
    /// The standard deviation of PROST's returns, and over how many rounds.
    pub prost_sd: Option<f64>,
    pub prost_rounds: Option<u32>,
}

/// The standard deviation in a cell such as "336.10 ± 13.62" (the PROST
/// table gives mean ± sd).
fn cell_sd(s: &str) -> Option<f64> {
    let m = s.split('±').nth(1)?.trim().replace('−', "-");
    m.split_whitespace().next()?.parse().ok()
}

/// How a mean compares with PROST's: "ahead" or "behind" when the gap is
/// more than two standard errors of the difference, else "level".
pub fn verdict(mean: f64, se: f64, prost: f64, prost_sd: f64, prost_rounds: u32) -> &'static str {
    let sigma = (se * se + prost_sd * prost_sd / prost_rounds.max(1) as f64).sqrt();
    if mean - 2.0 * sigma > prost {
        "ahead"
    } else if mean + 2.0 * sigma < prost {
        "behind"
    } else {
        "level"
    }
}

/// The mean in a cell such as "159.60 ± 6.81 (37.32)", "−41.48 ± 11.82" or "-40.00 ± 0".
fn cell_mean(s: &str) -> Option<f64> {
    let m = s.split('±').next()?.trim().replace('−', "-");
    m.parse().ok()
}

/// The rddlsim baseline and PROST tables of `anchors.md`, by instance name.
pub fn quality_anchors(anchors: &Path) -> std::io::Result<Vec<(String, QualityAnchor)>> {
    let text = std::fs::read_to_string(anchors)?;
    let mut out: Vec<(String, QualityAnchor)> = Vec::new();
    let mut table = 0;
    let mut prost_rounds = None;
    for line in text.lines() {
        if line.starts_with("| instance (IPPC) | noop") {
            table = 1;
            continue;
        }
        if line.starts_with("| instance | PROST mean") {
            table = 2;
            // "PROST mean ± sd (10 rounds)"
            prost_rounds = line
                .split('(')
                .nth(1)
                .and_then(|r| r.split_whitespace().next())
                .and_then(|n| n.parse().ok());
            continue;
        }
        if !line.starts_with('|') {
            table = 0;
            continue;
        }
        if table == 0 {
            continue;
        }
        let cols: Vec<&str> = line.trim_matches('|').split('|').map(str::trim).collect();
        if cols.len() < 2 || cols[0].starts_with("---") {
            continue;
        }
        let name = cols[0].split_whitespace().next().unwrap_or("").to_string();
        let i = match out.iter().position(|(n, _)| *n == name) {
            Some(i) => i,
            None => {
                out.push((name, QualityAnchor::default()));
                out.len() - 1
            }
        };
        let a = &mut out[i].1;
        if table == 1 && cols.len() >= 3 {
            a.year = cols[0]
                .split_whitespace()
                .nth(1)
                .map(|y| y.trim_matches(|c| c == '(' || c == ')').to_string());
            a.noop = cell_mean(cols[1]);
            a.random = cell_mean(cols[2]);
        } else if table == 2 {
            a.prost = cell_mean(cols[1]);
            a.prost_sd = cell_sd(cols[1]);
            a.prost_rounds = prost_rounds;
        }
    }
    Ok(out)
}

/// The IPPC score: (mean − baseline) / (best − baseline), clipped to [0, 1].
pub fn ippc_score(mean: f64, baseline: f64, best: f64) -> f64 {
    if best <= baseline {
        return if mean >= baseline { 1.0 } else { 0.0 };
    }
    ((mean - baseline) / (best - baseline)).clamp(0.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// PROST's table gives mean ± sd over the rounds its header names;
    /// the baseline table gives mean ± se (sd). Figures as anchors.md
    /// writes them.
    #[test]
    fn anchors_give_prost_means_deviations_and_rounds() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/reference/anchors.md");
        let a = quality_anchors(&path).unwrap();
        let get = |n: &str| {
            a.iter()
                .find(|(m, _)| m == n)
                .map(|(_, a)| a.clone())
                .unwrap()
        };
        let s = get("sysadmin_inst_mdp__1");
        assert_eq!(
            (s.prost, s.prost_sd, s.prost_rounds),
            (Some(336.10), Some(13.62), Some(10))
        );
        assert_eq!((s.noop, s.random), (Some(159.60), Some(222.77)));
        let e = get("elevators_inst_mdp__1");
        assert_eq!((e.prost, e.prost_sd), (Some(-41.48), Some(11.82)));
        let n = get("navigation_inst_mdp__1");
        assert_eq!((n.prost, n.prost_sd), (Some(-8.0), Some(0.0)));
    }

    /// Two standard errors of the difference: with se 3 and PROST's sd
    /// 13.62 over 10 rounds, σ = sqrt(9 + 18.55) = 5.25, so the band is
    /// PROST's 336.1 ± 10.5.
    #[test]
    fn verdict_needs_a_gap_beyond_the_noise() {
        assert_eq!(verdict(320.0, 3.0, 336.1, 13.62, 10), "behind");
        assert_eq!(verdict(330.0, 3.0, 336.1, 13.62, 10), "level");
        assert_eq!(verdict(342.0, 3.0, 336.1, 13.62, 10), "level");
        assert_eq!(verdict(350.0, 3.0, 336.1, 13.62, 10), "ahead");
        // No noise on either side: any gap counts.
        assert_eq!(verdict(-8.0, 0.0, -8.0, 0.0, 10), "level");
        assert_eq!(verdict(-7.9, 0.0, -8.0, 0.0, 10), "ahead");
    }
}
