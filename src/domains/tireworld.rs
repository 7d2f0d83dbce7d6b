//! Triangle Tireworld instances: the triangular road map of the IPPC 2008
//! problems, of any size, in RDDL and in PPDDL.
//!
//! A triangle of size n has sides of m = 2n + 1 locations `l-i-j` (row i,
//! column j, i + j <= m + 1). The car starts at the corner `l-1-1` and must
//! reach the corner `l-1-m`. Odd rows run east (`l-i-j` to `l-i-(j+1)`) and
//! south (`l-i-j` to `l-(i+1)-j`); even rows run north-east (`l-i-j` to
//! `l-(i-1)-(j+1)`) and, from odd columns, south; odd rows below the first
//! run north-east from odd columns. Spares lie everywhere on even rows and at
//! both ends of odd rows below the first, so the short way along row 1 has
//! none and the long way down and back up has them all.

use super::{generated_by, real, Bundled, GenError, Params, PpddlProblem, RddlInstance};
use std::fmt::Write;

/// One Tireworld instance.
#[derive(Clone, Debug)]
pub struct Spec {
    pub size: usize,
    /// Probability that a move ends with a flat tire.
    pub flat_prob: f64,
    /// `None`: the IPPC 2008 setting (0.5); `Some("vmin")`: the thesis's
    /// V-MIN runs (0.35).
    pub variant: Option<&'static str>,
}

impl Spec {
    pub fn new(size: usize) -> Spec {
        Spec {
            size,
            flat_prob: 0.5,
            variant: None,
        }
    }

    pub fn vmin(size: usize) -> Spec {
        Spec {
            size,
            flat_prob: 0.35,
            variant: Some("vmin"),
        }
    }

    pub fn from_params(p: &Params) -> Result<Spec, GenError> {
        let size = p.size_in("triangle-tireworld", "as a size", 1..=30)?;
        match p.variant.as_deref() {
            None | Some("ippc") => Ok(Spec::new(size)),
            Some("vmin") => Ok(Spec::vmin(size)),
            Some(v) => Err(GenError(format!(
                "triangle-tireworld: unknown variant `{v}`; the variants are ippc (flat-tire probability 0.5) and vmin (0.35)"
            ))),
        }
    }

    /// Locations along a side.
    pub fn side(&self) -> usize {
        2 * self.size + 1
    }

    fn suffix(&self) -> String {
        match self.variant {
            Some(v) => format!("{v}_{}", self.size),
            None => self.size.to_string(),
        }
    }
}

fn loc(i: usize, j: usize) -> String {
    format!("l-{i}-{j}")
}

/// The locations, row by row.
pub fn locations(spec: &Spec) -> Vec<(usize, usize)> {
    let m = spec.side();
    let mut v = Vec::new();
    for i in 1..=m {
        for j in 1..=(m + 1 - i) {
            v.push((i, j));
        }
    }
    v
}

/// The one-way roads (from, to).
pub fn roads(spec: &Spec) -> Vec<((usize, usize), (usize, usize))> {
    let m = spec.side();
    let exists = |i: usize, j: usize| i >= 1 && j >= 1 && i + j <= m + 1;
    let mut v = Vec::new();
    for (i, j) in locations(spec) {
        let odd_row = i % 2 == 1;
        let odd_col = j % 2 == 1;
        if odd_row && exists(i, j + 1) {
            v.push(((i, j), (i, j + 1)));
        }
        if (odd_row || odd_col) && exists(i + 1, j) {
            v.push(((i, j), (i + 1, j)));
        }
        if (!odd_row || (i >= 3 && odd_col)) && i > 1 {
            v.push(((i, j), (i - 1, j + 1)));
        }
    }
    v
}

/// The locations with a spare tire.
pub fn spares(spec: &Spec) -> Vec<(usize, usize)> {
    let m = spec.side();
    locations(spec)
        .into_iter()
        .filter(|&(i, j)| i % 2 == 0 || (i >= 3 && (j == 1 || j == m + 1 - i)))
        .collect()
}

/// The horizon: 40 as in IPPC 2014, or more when the long way round with a
/// tire change at every step needs it.
pub fn horizon(spec: &Spec) -> u64 {
    (6 * (spec.side() as u64 - 1)).max(40)
}

fn description(spec: &Spec) -> Vec<String> {
    let m = spec.side();
    vec![
        format!(
            "Triangle Tireworld of size {}: {} locations, {m} along a side; start l-1-1, goal l-1-{m}.",
            spec.size,
            locations(spec).len()
        ),
        format!(
            "Flat-tire probability {} ({}).",
            real(spec.flat_prob),
            if spec.variant == Some("vmin") {
                "the thesis's V-MIN experiments"
            } else {
                "IPPC 2008"
            }
        ),
    ]
}

pub fn rddl(spec: &Spec) -> Result<String, GenError> {
    let m = spec.side();
    let mut comment = vec![generated_by(&command(spec, "rddl")), String::new()];
    comment.extend(description(spec));
    let mut non_fluents = Vec::new();
    if spec.flat_prob != 0.5 {
        non_fluents.push(format!("FLAT-PROB = {}", real(spec.flat_prob)));
    }
    for (a, b) in roads(spec) {
        non_fluents.push(format!("ROAD({}, {})", loc(a.0, a.1), loc(b.0, b.1)));
    }
    non_fluents.push(format!("GOAL({})", loc(1, m)));
    let mut init = vec![format!("vehicle-at({})", loc(1, 1))];
    for (i, j) in spares(spec) {
        init.push(format!("spare-in({})", loc(i, j)));
    }
    Ok(RddlInstance {
        comment,
        domain: "triangle_tireworld",
        name: format!("triangle_tireworld_{}", spec.suffix()),
        objects: vec![(
            "location",
            locations(spec).iter().map(|&(i, j)| loc(i, j)).collect(),
        )],
        non_fluents,
        init,
        max_nondef: Some(1),
        horizon: horizon(spec),
        discount: 1.0,
    }
    .text())
}

fn command(spec: &Spec, to: &str) -> String {
    let mut c = format!("triangle-tireworld --size {}", spec.size);
    if let Some(v) = spec.variant {
        let _ = write!(c, " --variant {v}");
    }
    let _ = write!(c, " --to {to}");
    c
}

/// The PPDDL domain for one flat-tire probability (PPDDL has no
/// non-fluents, so the probability is written into the domain).
pub fn ppddl_domain(spec: &Spec) -> String {
    let name = ppddl_domain_name(spec);
    let p = real(spec.flat_prob);
    format!(
        r#";; Triangle Tireworld in PPDDL, written for relplan: the same dynamics as
;; domain.rddl. A move may flatten the tire (probability {p}); a spare loaded
;; where one lies replaces a flat later. Every action costs 1 and reaching
;; the goal pays the problem's goal reward (100), once.
;; {generated}
(define (domain {name})
  (:requirements :typing :negative-preconditions :probabilistic-effects :rewards)
  (:types location)
  (:predicates (vehicle-at ?l - location) (spare-in ?l - location)
               (road ?from ?to - location) (has-spare) (not-flattire))
  (:action move-car
    :parameters (?from ?to - location)
    :precondition (and (vehicle-at ?from) (road ?from ?to) (not-flattire))
    :effect (and (vehicle-at ?to) (not (vehicle-at ?from))
                 (probabilistic {p} (not (not-flattire)))
                 (decrease (reward) 1)))
  (:action load-tire
    :parameters (?l - location)
    :precondition (and (vehicle-at ?l) (spare-in ?l) (not (has-spare)))
    :effect (and (has-spare) (not (spare-in ?l)) (decrease (reward) 1)))
  (:action change-tire
    :precondition (and (has-spare) (not (not-flattire)))
    :effect (and (not-flattire) (not (has-spare)) (decrease (reward) 1))))
"#,
        generated = generated_by(&format!(
            "triangle-tireworld --to ppddl --domain-file{}",
            spec.variant
                .map(|v| format!(" --variant {v}"))
                .unwrap_or_default()
        ))
    )
}

pub fn ppddl_domain_name(spec: &Spec) -> String {
    match spec.variant {
        Some(v) => format!("triangle-tireworld-{v}"),
        None => "triangle-tireworld".into(),
    }
}

pub fn ppddl(spec: &Spec) -> Result<String, GenError> {
    let m = spec.side();
    let mut comment = vec![generated_by(&command(spec, "ppddl")), String::new()];
    comment.extend(description(spec));
    let mut init = vec![format!("vehicle-at {}", loc(1, 1)), "not-flattire".into()];
    for (a, b) in roads(spec) {
        init.push(format!("road {} {}", loc(a.0, a.1), loc(b.0, b.1)));
    }
    for (i, j) in spares(spec) {
        init.push(format!("spare-in {}", loc(i, j)));
    }
    Ok(PpddlProblem {
        comment,
        name: match spec.variant {
            Some(v) => format!("triangle-tireworld-{v}-p{}", spec.size),
            None => format!("triangle-tireworld-p{}", spec.size),
        },
        domain: ppddl_domain_name(spec),
        objects: vec![(
            "location",
            locations(spec).iter().map(|&(i, j)| loc(i, j)).collect(),
        )],
        init,
        goal: vec![format!("vehicle-at {}", loc(1, m))],
        goal_reward: 100.0,
    }
    .text())
}

pub fn bundled(out: &mut Vec<Bundled>) {
    let dir = "triangle-tireworld";
    let specs: Vec<Spec> = (1..=10)
        .map(Spec::new)
        .chain([Spec::vmin(1), Spec::vmin(2)])
        .collect();
    for s in &specs {
        let stem = match s.variant {
            Some(v) => format!("-{v}{}", s.size),
            None => format!("{}", s.size),
        };
        out.push(Bundled {
            path: format!("{dir}/instance{stem}.rddl"),
            text: rddl(s).expect("bundled sizes are in range"),
        });
    }
    out.push(Bundled {
        path: format!("{dir}/domain.pddl"),
        text: ppddl_domain(&Spec::new(1)),
    });
    out.push(Bundled {
        path: format!("{dir}/domain-vmin.pddl"),
        text: ppddl_domain(&Spec::vmin(1)),
    });
    for s in &specs {
        let stem = match s.variant {
            Some(v) => format!("{v}-p{:02}", s.size),
            None => format!("p{:02}", s.size),
        };
        out.push(Bundled {
            path: format!("{dir}/{stem}.pddl"),
            text: ppddl(s).expect("bundled sizes are in range"),
        });
    }
}
